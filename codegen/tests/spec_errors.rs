//! Every kind of spec error is refused with `file:line:col`, a clear message, exit status 2,
//! and no change to the output folder.

use crate::common::{assert_error, error_of};
use slung_codegen::error::SourceFile;
use slung_codegen::regen::generate;

#[test]
fn algebraic_loop() {
    let src = "#[system]\nfn s() {\n    let x: f64 = state();\n    let tau = dt(x);\n    dynamics(x, tau);\n    output(tau);\n}\n";
    assert_error(src, "4:15", "algebraic loop");
    assert!(error_of(src).contains("dynamics of `x`"));
}

#[test]
fn loop_through_an_intermediate_state() {
    let src = "#[system]\nfn s() {\n    let x: f64 = state();\n    let y: f64 = state();\n    let w = dt(x * y);\n    dynamics(x, y);\n    dynamics(y, w);\n    output(w);\n}\n";
    assert_error(src, "5:13", "algebraic loop");
}

#[test]
fn dt_of_a_state_without_dynamics() {
    let src = "#[system]\nfn s() {\n    let x: f64 = state();\n    let y: f64 = state();\n    dynamics(x, y);\n    let a = dt(dt(x));\n    output(a);\n}\n";
    let e = error_of(src);
    assert!(e.starts_with("derivations/bad.rs:6:"), "{e}");
    assert!(e.contains("state `y`, which has none"), "{e}");
}

#[test]
fn reference_derivative_beyond_supply() {
    let src = "#[system]\nfn s() {\n    let p: f64 = state();\n    let r: f64 = reference(1);\n    dynamics(p, r);\n    let e = dt(dt(p - r));\n    output(e);\n}\n";
    assert_error(src, "6:13", "derivative 2 of the reference `r`");
}

#[test]
fn scalar_vector_mismatch() {
    let src = "#[system]\nfn s() {\n    let p: Vec3 = state();\n    let a = p + 1.0;\n    output(a);\n}\n";
    assert_error(src, "4:13", "shape mismatch: Vec3 + f64");
}

#[test]
fn declared_type_mismatch() {
    let src = "#[system]\nfn s() {\n    let p: Vec3 = state();\n    let a: f64 = p * 2.0;\n    output(a);\n}\n";
    assert_error(src, "4:12", "declared f64 but the value is a Vec3");
}

#[test]
fn dynamics_of_the_wrong_shape() {
    let src = "#[system]\nfn s() {\n    let p: Vec3 = state();\n    dynamics(p, 1.0);\n    output(p);\n}\n";
    assert_error(src, "4:5", "derivative is a f64");
}

#[test]
fn unknown_name() {
    let src = "#[system]\nfn s() {\n    let p: f64 = state();\n    let a = p * gamma;\n    output(a);\n}\n";
    assert_error(src, "4:17", "unknown name `gamma`");
}

#[test]
fn unknown_function() {
    let src =
        "#[system]\nfn s() {\n    let p: f64 = state();\n    let a = tanh(p);\n    output(a);\n}\n";
    assert_error(src, "4:13", "unknown function `tanh`");
}

#[test]
fn wrong_arity_of_a_user_function() {
    let src = "fn f(a: f64, b: f64) -> f64 { a * b }\n#[system]\nfn s() {\n    let p: f64 = state();\n    let a = f(p);\n    output(a);\n}\n";
    assert_error(src, "5:13", "takes 2 argument(s), 1 given");
}

#[test]
fn wrong_arity_of_a_builtin() {
    let src = "#[system]\nfn s() {\n    let p: f64 = state();\n    let a = vec3(p, p);\n    output(a);\n}\n";
    assert_error(src, "4:13", "`vec3` takes 3 argument(s), 2 given");
}

#[test]
fn syntax_error() {
    let src = "#[system]\nfn s() {\n    let p: f64 = state()\n    output(p);\n}\n";
    let e = error_of(src);
    assert!(e.starts_with("derivations/bad.rs:4:"), "{e}");
    assert!(e.contains("syntax error"), "{e}");
}

#[test]
fn recursion_is_refused() {
    let src = "fn f(a: f64) -> f64 { f(a) }\n#[system]\nfn s() {\n    let p: f64 = state();\n    let a = f(p);\n    output(a);\n}\n";
    assert_error(src, "1:23", "calls itself");
}

#[test]
fn dt_inside_a_function() {
    let src = "fn f(a: f64) -> f64 { dt(a) }\n#[system]\nfn s() {\n    let p: f64 = state();\n    let a = f(p);\n    output(a);\n}\n";
    assert_error(src, "1:23", "dt() is only allowed in a system body");
}

#[test]
fn grad_by_an_expression() {
    let src = "#[system]\nfn s() {\n    let p: f64 = state();\n    let q = p * p;\n    let a = grad(q, q);\n    output(a);\n}\n";
    assert_error(src, "5:21", "grad() differentiates with respect to");
}

#[test]
fn missing_else() {
    let src = "fn f(a: f64) -> f64 { if a < 0.0 { 0.0 } }\n#[system]\nfn s() {\n    let p: f64 = state();\n    let a = f(p);\n    output(a);\n}\n";
    assert_error(src, "1:23", "needs an `else`");
}

#[test]
fn duplicate_definitions() {
    let src = "fn f(a: f64) -> f64 { a }\nfn f(a: f64) -> f64 { a }\n#[system]\nfn s() {\n    let p: f64 = state();\n    output(p);\n}\n";
    assert_error(src, "2:4", "function `f` is defined twice");
}

#[test]
fn output_names_are_snake_case() {
    let src = "#[system]\nfn s() {\n    let P: f64 = state();\n    output(P);\n}\n";
    assert_error(src, "3:9", "must be snake_case");
}

#[test]
fn unknown_alias_module() {
    let src = "#[system(law(nowhere))]\nfn s() {\n    let p: f64 = state();\n    output(p);\n}\n";
    assert_error(src, "1:14", "unknown module `nowhere`");
}

/// Built-ins check their shapes the same way called as functions or as methods.
#[test]
fn builtin_shapes_are_checked_in_both_forms() {
    for (expr, col) in [
        ("powi(v, 2)", "13"),
        ("v.powi(2)", "13"),
        ("cross(v, w)", "13"),
    ] {
        let src = format!(
            "#[system]\nfn s() {{\n    let v: Vec3 = state();\n    let w: Vec2 = state();\n    let a = {expr};\n    output(a);\n}}\n"
        );
        let e = error_of(&src);
        assert!(
            e.starts_with(&format!("derivations/bad.rs:5:{col}: ")),
            "{e}"
        );
        assert!(e.contains("shape mismatch"), "{e}");
    }
}

#[test]
fn specialize_errors_name_their_place() {
    let body = "fn s() {\n    let k = param();\n    let x: Vec3 = state();\n    dynamics(x, -k * x);\n    let u = -k * x;\n    #[command]\n    output(u);\n}\n";
    let with = |attr: &str| format!("{attr}\n#[system]\n{body}");
    assert_error(
        &with("#[specialize(off, q = 0)]"),
        "1:19",
        "`q` is neither a parameter nor a state",
    );
    assert_error(
        &with("#[specialize(off, x = 1)]"),
        "1:19",
        "`x` is a Vec3: it can only be specialized to 0",
    );
    assert_error(
        &with("#[specialize(off, k = a)]"),
        "1:23",
        "expected a number",
    );
    assert_error(&with("#[specialize(off)]"), "1:1", "takes no slot");
    assert_error(
        &with("#[specialize(k = 0)]"),
        "1:14",
        "the first item names the specialization",
    );
    assert_error(
        &with("#[specialize(off, k = 0)]\n#[specialize(off, k = 1)]"),
        "2:1",
        "`off` is specialized twice",
    );
}

#[test]
fn a_specialized_command_reads_none_of_its_constants() {
    let src = "#[specialize(off, k = 0)]\n#[system]\nfn s() {\n    let k = param();\n    let c = param();\n    let x: f64 = state();\n    dynamics(x, -k * x);\n    let u = -k * x + c;\n    #[command]\n    output(u);\n}\n";
    let files = vec![SourceFile::new("derivations/s.rs".into(), src.into())];
    let text = generate(files).unwrap().files["s.rs"].clone();
    let start = text.find("    pub fn eval_command_off(").unwrap();
    let body = &text[start..start + text[start..].find("\n    }\n").unwrap()];
    assert!(body.contains("Command { u: params.c }"), "{body}");
    assert!(!body.contains("params.k"), "{body}");
    assert!(text.contains("pub const COMMAND_OFF_OPERATIONS: usize = 0;"));
}
