//! The worked example of `derivations/README.md` generates, has the documented signature, and
//! its derivatives are right (evaluated on the generator's own graph).

use crate::common;

use slung_codegen::error::SourceFile;
use slung_codegen::lang::{instantiate_all, InputKind, Instance, Program};
use slung_codegen::regen::generate;
use std::path::PathBuf;

fn example() -> String {
    let readme = std::fs::read_to_string(
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).join("derivations/README.md"),
    )
    .unwrap();
    let start = readme
        .find("## A worked example")
        .expect("worked example section");
    let rest = &readme[start..];
    let code = &rest[rest.find("```rust\n").unwrap() + 8..];
    code[..code.find("```").unwrap()].to_string()
}

fn files() -> Vec<SourceFile> {
    vec![SourceFile::new("example/spring.rs".into(), example())]
}

#[test]
fn example_generates_the_documented_signature() {
    let gen = generate(files()).unwrap();
    let text = &gen.files["spring.rs"];
    for want in [
        "pub struct Params<F>",
        "pub c: F,",
        "pub const X_STAR_ORDER: usize = 3;",
        "pub fn eval(",
        "x_star: &[f64; 4],",
        ") -> Outputs<f64> {",
        "pub fn eval_f32(",
        "x_star: &[f32; 4],",
        "libm::sqrt(",
        "libm::sqrtf(",
        // The names of the derivation: `let`s, a function's result, numbered temporaries.
        "let e = state.x - x_star[0];",
        "let e_v = state.v - x_star[1];",
        "let sat = ",
        "let u_t0 = ",
        "Outputs { u, du, stiffness }",
    ] {
        assert!(text.contains(want), "generated spring.rs lacks {want:?}");
    }
}

/// Evaluates an output of the instance at the given state, parameters and jet.
fn eval(inst: &Instance, name: &str, params: [f64; 3], state: [f64; 2], jet: &[f64]) -> f64 {
    let names = ["c", "k", "d"];
    common::output(inst, name, |input| match input {
        InputKind::Param(i, _) => {
            params[names
                .iter()
                .position(|&p| p == inst.params[i].name)
                .unwrap()]
        }
        InputKind::State(s, _) => state[s],
        InputKind::Reference { order, .. } => jet[order],
    })[0]
}

#[test]
fn example_derivatives_match_finite_differences() {
    let prog = Program::parse(files()).unwrap();
    let inst = &instantiate_all(&prog).unwrap()[0];
    let params = [2.0, 1.5, 0.7];
    let (x, v) = (0.8, -0.3);
    let jet = [0.2, 0.1, -0.4, 0.25];
    let h = 1e-6;
    // The closed loop: ẋ = v, v̇ = −c x + u.
    let u = eval(inst, "u", params, [x, v], &jet);
    let f = [v, -params[0] * x + u];
    let at = |s: f64| {
        let state = [x + s * f[0], v + s * f[1]];
        let shifted: Vec<f64> = (0..3).map(|k| jet[k] + s * jet[k + 1]).collect();
        eval(inst, "u", params, state, &shifted)
    };
    let fd = (at(h) - at(-h)) / (2.0 * h);
    let du = eval(inst, "du", params, [x, v], &jet);
    assert!((du - fd).abs() < 1e-6, "du = {du}, finite difference {fd}");
    let fd_x = (eval(inst, "u", params, [x + h, v], &jet)
        - eval(inst, "u", params, [x - h, v], &jet))
        / (2.0 * h);
    let stiffness = eval(inst, "stiffness", params, [x, v], &jet);
    assert!(
        (stiffness - fd_x).abs() < 1e-6,
        "∂u/∂x = {stiffness}, finite difference {fd_x}"
    );
    // And the closed form −k sat′(e) = −k (1 + e²)^(−3/2).
    let e = x - jet[0];
    assert!((stiffness + params[1] * (1.0 + e * e).powf(-1.5)).abs() < 1e-12);
}
