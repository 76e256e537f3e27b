//! Named flows: `dynamics_in(flow, x, ẋ)` declares other rates for some states and
//! `dt_in(flow, e)` differentiates along them, the other states moving as the system's own
//! dynamics say. A chain designed along an ideal loop (the fully actuated vehicle) can then be
//! used inside a system whose true loop contains it, and differentiated again along the true
//! loop; with plain `dt` the same system is an algebraic loop.

use crate::common;

use slung_codegen::error::SourceFile;
use slung_codegen::lang::{instantiate_all, InputKind, Instance, Program};
use slung_codegen::regen::generate;

/// x, v with the ideal loop v̇ = u = −k x − v and the true loop v̇ = u + c u̇, where u̇ is taken
/// along the ideal loop; `w` is the time derivative of u̇ along the true loop.
const TWO_FLOWS: &str = r#"
#[system]
fn two_flows() {
    let k = param();
    let c = param();
    let x: f64 = state();
    let v: f64 = state();
    let u = -k * x - v;
    let u_dot = dt_in(ideal, u);
    let actual = u + c * u_dot;
    dynamics(x, v);
    dynamics(v, actual);
    dynamics_in(ideal, v, u);
    let w = dt(u_dot);
    let u_dot_true = dt(u);
    output(u_dot);
    output(w);
    output(u_dot_true);
}
"#;

fn files(src: &str) -> Vec<SourceFile> {
    vec![SourceFile::new("t/two_flows.rs".into(), src.into())]
}

fn eval(inst: &Instance, name: &str, k: f64, c: f64, x: f64, v: f64) -> f64 {
    common::output(inst, name, |input| match input {
        InputKind::Param(i, _) if inst.params[i].name == "k" => k,
        InputKind::Param(..) => c,
        InputKind::State(0, _) => x,
        InputKind::State(_, _) => v,
        InputKind::Reference { .. } => f64::NAN,
    })[0]
}

#[test]
fn each_dt_follows_its_flow() {
    let prog = Program::parse(files(TWO_FLOWS)).unwrap();
    let inst = &instantiate_all(&prog).unwrap()[0];
    let (k, c) = (2.0, 0.3);
    for (x, v) in [(0.7, -0.4), (-1.3, 2.1), (0.0, 0.5)] {
        let u = -k * x - v;
        // Along the ideal loop: u̇ = −k v − u.
        let u_dot = -k * v - u;
        assert!((eval(inst, "u_dot", k, c, x, v) - u_dot).abs() < 1e-14);
        // Along the true loop v̇ = u + c u̇: d/dt(−k v − u) = −k v̇ + k v + v̇.
        let v_dot = u + c * u_dot;
        let w = (1.0 - k) * v_dot + k * v;
        assert!((eval(inst, "w", k, c, x, v) - w).abs() < 1e-13, "{x} {v}");
        // dt(u) along the true loop differs from the ideal one by −c u̇.
        let true_u_dot = -k * v - v_dot;
        assert!((eval(inst, "u_dot_true", k, c, x, v) - true_u_dot).abs() < 1e-13);
        assert!((true_u_dot - u_dot).abs() > 1e-3);
    }
}

#[test]
fn the_same_system_with_plain_dt_is_an_algebraic_loop() {
    let src = TWO_FLOWS.replace("dt_in(ideal, u)", "dt(u)");
    let e = generate(files(&src)).err().expect("a loop").to_string();
    assert!(e.contains("algebraic loop"), "{e}");
}

#[test]
fn a_loop_through_a_flow_is_named() {
    let src = r#"
#[system]
fn s() {
    let x: f64 = state();
    let a = dt_in(fast, x);
    dynamics(x, 1.0);
    dynamics_in(fast, x, a);
    output(a);
}
"#;
    let e = generate(files(src)).err().expect("a loop").to_string();
    assert!(e.starts_with("t/two_flows.rs:5:13: "), "{e}");
    assert!(
        e.contains("algebraic loop") && e.contains("`x` in flow `fast`"),
        "{e}"
    );
}

#[test]
fn flow_errors_point_at_the_source() {
    let cases = [
        (
            "let a = dt_in(nowhere, x);\n    dynamics(x, 1.0);",
            "5:13",
            "no `dynamics_in(nowhere, …)`",
        ),
        (
            "let a = dt_in(1.0, x);\n    dynamics(x, 1.0);",
            "5:19",
            "names a flow",
        ),
        (
            "let a = x;\n    dynamics(x, 1.0);\n    dynamics_in(f, x, 2.0);\n    dynamics_in(f, x, 3.0);",
            "8:20",
            "declared twice",
        ),
        (
            "let a = x;\n    dynamics(x, 1.0);\n    dynamics_in(f, a);",
            "7:5",
            "takes a flow name",
        ),
    ];
    for (body, at, words) in cases {
        let src = format!(
            "#[system]\nfn s() {{\n    let x: f64 = state();\n    {body}\n    output(a);\n}}\n"
        );
        let src = src.replacen("fn s() {\n", "fn s() {\n\n", 1);
        let e = generate(files(&src)).err().expect("an error").to_string();
        assert!(
            e.starts_with(&format!("t/two_flows.rs:{at}: ")),
            "{e}\n{src}"
        );
        assert!(e.contains(words), "{e}");
    }
}

#[test]
fn the_emitted_code_compiles_the_flows_away() {
    let gen = generate(files(TWO_FLOWS)).unwrap();
    let text = &gen.files["two_flows.rs"];
    assert!(text.contains("pub fn eval("));
    assert!(!text.contains("ideal"), "a flow is not a runtime value");
}
