//! `directional(e, x, d)`: the derivative of e along the direction d of x, (∂e/∂x)·d, equal to
//! `dot(grad(e, x), d)` for scalar e and to the column of partials times d for vector e, in
//! fewer operations.

use crate::common;

use slung_codegen::error::SourceFile;
use slung_codegen::lang::{InputKind, Instance};
use slung_codegen::regen::generate;

/// e(x, y) with x, d ∈ R³, a nonlinear scalar and a vector, their directional derivatives and
/// what grad gives for the scalar.
const SRC: &str = r#"
#[system]
fn s() {
    let k = param();
    let x: Vec3 = state();
    let d: Vec3 = state();
    let e = k * norm(x) * x.x + dot(x, x) * x.y * sin(x.z);
    let w = cross(x, d) * norm_squared(x) + k * x;
    let along = directional(e, x, d);
    let along_grad = dot(grad(e, x), d);
    let w_along = directional(w, x, d);
    output(along);
    output(along_grad);
    output(w_along);
    output(e);
    output(w);
}
"#;

fn eval(inst: &Instance, name: &str, k: f64, x: [f64; 3], d: [f64; 3]) -> Vec<f64> {
    common::output(inst, name, |input| match input {
        InputKind::Param(..) => k,
        InputKind::State(0, c) => x[c],
        InputKind::State(_, c) => d[c],
        InputKind::Reference { .. } => f64::NAN,
    })
}

#[test]
fn directional_derivatives_equal_central_differences_and_grad() {
    let inst = common::instance(SRC);
    let k = 0.7;
    for (x, d) in [
        ([0.3, -1.2, 0.8], [1.0, 0.5, -0.2]),
        ([-2.0, 0.1, 1.5], [-0.3, 0.9, 0.4]),
        ([0.05, 0.7, -0.6], [0.0, 0.0, 1.0]),
    ] {
        let h = 1e-6;
        let at = |s: f64| -> [f64; 3] { core::array::from_fn(|i| x[i] + s * d[i]) };
        let along = eval(&inst, "along", k, x, d)[0];
        let fd = (eval(&inst, "e", k, at(h), d)[0] - eval(&inst, "e", k, at(-h), d)[0]) / (2.0 * h);
        assert!((along - fd).abs() < 1e-7 * (1.0 + fd.abs()), "{along} {fd}");
        let by_grad = eval(&inst, "along_grad", k, x, d)[0];
        assert!(
            (along - by_grad).abs() < 1e-13 * (1.0 + along.abs()),
            "{along} {by_grad}"
        );
        let w_along = eval(&inst, "w_along", k, x, d);
        for i in 0..3 {
            // d stays put: only x moves along d.
            let fd =
                (eval(&inst, "w", k, at(h), d)[i] - eval(&inst, "w", k, at(-h), d)[i]) / (2.0 * h);
            assert!(
                (w_along[i] - fd).abs() < 1e-7 * (1.0 + fd.abs()),
                "{i}: {w_along:?} {fd}"
            );
        }
    }
}

#[test]
fn a_directional_derivative_costs_less_than_the_gradient_it_replaces() {
    let inst = common::instance(SRC);
    let ops = |name: &str| {
        let out = inst.outputs.iter().find(|o| o.name == name).unwrap();
        inst.graph.live(&out.value.c).len()
    };
    assert!(
        ops("along") < ops("along_grad"),
        "{} {}",
        ops("along"),
        ops("along_grad")
    );
}

fn error_of(body: &str) -> String {
    let src = format!(
        "#[system]\nfn s() {{\n    let x: Vec3 = state();\n    let y: f64 = state();\n    {body}\n}}\n"
    );
    let files = vec![SourceFile::new("t/s.rs".into(), src)];
    generate(files).err().expect("an error").to_string()
}

#[test]
fn directional_errors_point_at_the_argument() {
    let e = error_of("let a = directional(norm(x), x, y);\n    output(a);");
    assert!(e.starts_with("t/s.rs:5:37: "), "{e}");
    assert!(
        e.contains("the direction is a f64 but the variable is a Vec3"),
        "{e}"
    );
    let e = error_of("let a = directional(y, x + x, x);\n    output(a);");
    assert!(e.starts_with("t/s.rs:5:28: "), "{e}");
    assert!(
        e.contains("directional() differentiates with respect to"),
        "{e}"
    );
    let e = error_of("let a = directional(y, x);\n    output(a);");
    assert!(e.starts_with("t/s.rs:5:"), "{e}");
}

/// Several variable–direction pairs in one call: the sum of the single directional
/// derivatives, in one sweep.
const PAIRS: &str = r#"
#[system]
fn s() {
    let k = param();
    let x: Vec3 = state();
    let d: Vec3 = state();
    let y: f64 = state();
    let e = k * norm(x) * x.x * y + dot(x, d) * sin(y);
    let both = directional(e, x, d, y, k * x.z);
    let sum = directional(e, x, d) + directional(e, y, k * x.z);
    output(both);
    output(sum);
}
"#;

#[test]
fn several_pairs_are_the_sum_of_single_directions() {
    let inst = common::instance(PAIRS);
    let (k, x, d, y) = (0.7, [0.3, -1.2, 0.8], [1.0, 0.5, -0.2], 0.4);
    let at = |name: &str| {
        common::output(&inst, name, |input| match input {
            InputKind::Param(..) => k,
            InputKind::State(0, c) => x[c],
            InputKind::State(1, c) => d[c],
            InputKind::State(_, _) => y,
            InputKind::Reference { .. } => f64::NAN,
        })[0]
    };
    let (both, sum) = (at("both"), at("sum"));
    assert!(
        (both - sum).abs() < 1e-13 * (1.0 + sum.abs()),
        "{both} {sum}"
    );
    assert!(sum.abs() > 0.1, "{sum}");
    // Never more than the two calls (on the load_quadrotor chain's V̇ terms, four calls to one
    // took its evaluation from 28,140 to 20,819 operations; here hash-consing already shares
    // the two sweeps).
    let ops = |name: &str| {
        let out = inst.outputs.iter().find(|o| o.name == name).unwrap();
        inst.graph.live(&out.value.c).len()
    };
    assert!(ops("both") <= ops("sum"), "{} {}", ops("both"), ops("sum"));
}

#[test]
fn pairs_must_be_whole_and_distinct() {
    let e = error_of("let a = directional(y, x, x, y);\n    output(a);");
    assert!(
        e.contains("variable–direction pairs (3, 5, … arguments), 4 given"),
        "{e}"
    );
    let e = error_of("let a = directional(y, x, x, x, x);\n    output(a);");
    assert!(e.starts_with("t/s.rs:5:34: "), "{e}");
    assert!(e.contains("already given a direction"), "{e}");
}
