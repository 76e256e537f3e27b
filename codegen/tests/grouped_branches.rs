//! Selects on the same condition share one `if` (a piecewise function and its derivatives are
//! branched on once), and selects that cannot share one — each group would need the other's
//! value first — are written apart instead of failing.

use slung_codegen::error::SourceFile;
use slung_codegen::regen::generate;

fn generated(name: &str, text: &str) -> String {
    let files = vec![SourceFile::new(format!("t/{name}.rs"), text.into())];
    let gen = generate(files).unwrap_or_else(|e| panic!("{e:?}"));
    gen.files[&format!("{name}.rs")].clone()
}

/// The body of the instance's `eval` (not the system-level dispatch before the modules).
fn eval_body(file: &str) -> &str {
    let module = file.find("\npub mod ").unwrap();
    let start = module + file[module..].find("pub fn eval(").unwrap();
    // The next function: the switching functions (the systems here have no `#[f32]`).
    let end = file[start..].find("pub const SWITCHES").unwrap();
    &file[start..start + end]
}

fn ifs_on(body: &str, cond: &str) -> usize {
    body.matches(&format!("if {cond}")).count()
}

#[test]
fn a_piecewise_function_and_its_derivatives_branch_once() {
    let file = generated(
        "piecewise",
        r#"
/// A piecewise cubic and its first three derivatives.
#[system]
fn piecewise() {
    let x: f64 = input();
    let f = if x < -1.0 { -1.0 } else if x <= 1.0 { x * x * x } else { 1.0 };
    let d1 = grad(f, x);
    let d2 = grad(d1, x);
    let d3 = grad(d2, x);
    output(f);
    output(d1);
    output(d2);
    output(d3);
}
"#,
    );
    let body = eval_body(&file);
    assert_eq!(ifs_on(body, "state.x < -1.0"), 1, "{body}");
    assert_eq!(ifs_on(body, "state.x <= 1.0"), 1, "{body}");
    assert_eq!(body.matches("if ").count(), 2, "{body}");
    assert!(
        body.contains("(f64, f64, f64, f64) = if state.x < -1.0"),
        "the four values come out of one if:\n{body}"
    );
    // The operation table counts the two `if`s.
    let row = file
        .lines()
        .find(|l| l.starts_with("//! | `piecewise::"))
        .unwrap();
    assert_eq!(row.split('|').nth(8).map(str::trim), Some("2"), "{row}");
}

#[test]
fn groups_that_need_each_other_are_written_apart() {
    // a_hi needs b_lo and b_hi needs a_lo: grouping {a_lo, a_hi} and {b_lo, b_hi} would make
    // each `if` wait for the other.
    let file = generated(
        "crossing",
        r#"
/// Two pairs of selects whose groups would need each other.
#[system]
fn crossing() {
    let x: f64 = input();
    let y: f64 = input();
    let a_lo = if x < 0.0 { x } else { 2.0 * x };
    let b_lo = if y < 0.0 { y } else { 3.0 * y };
    let a_hi = if x < 0.0 { 5.0 * b_lo } else { b_lo + 1.0 };
    let b_hi = if y < 0.0 { 7.0 * a_lo } else { a_lo + 2.0 };
    output(a_hi);
    output(b_hi);
}
"#,
    );
    let body = eval_body(&file);
    // Four `if`s on two bound conditions, each value bound before it is read.
    assert_eq!(body.matches("if a_lo_c0").count(), 2, "{body}");
    assert_eq!(body.matches("if b_lo_c0").count(), 2, "{body}");
    let at = |s: &str| {
        body.find(s)
            .unwrap_or_else(|| panic!("{s} missing:\n{body}"))
    };
    assert!(
        at("let a_lo: f64 = if a_lo_c0") < at("7.0 * a_lo"),
        "{body}"
    );
    assert!(
        at("let b_lo: f64 = if b_lo_c0") < at("5.0 * b_lo"),
        "{body}"
    );
}

#[test]
fn time_derivatives_of_a_piecewise_function_share_its_if() {
    // d/dt f(x) = f′(x)·ẋ and d²/dt² f(x) = f″(x)·ẋ² + f′(x)·ẍ: the pieces of f, f′ and f″
    // depend on x alone and come out of the same `if` as f; only the products need ẋ, ẍ.
    let file = generated(
        "oscillator",
        r#"
/// A piecewise function of the position of an oscillator, and its time derivatives.
#[system]
fn oscillator() {
    let x: f64 = state();
    let v: f64 = state();
    dynamics(x, v);
    dynamics(v, -x);
    let f = if x < -1.0 { -1.0 } else if x <= 1.0 { x * x * x } else { 1.0 };
    let f_dot = dt(f);
    let f_ddot = dt(f_dot);
    output(f);
    output(f_dot);
    output(f_ddot);
}
"#,
    );
    let body = eval_body(&file);
    assert_eq!(ifs_on(body, "state.x < -1.0"), 1, "{body}");
    assert_eq!(ifs_on(body, "state.x <= 1.0"), 1, "{body}");
    assert_eq!(body.matches("if ").count(), 2, "{body}");
}
