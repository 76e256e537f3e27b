//! `jacobian(e, x)`: the matrix of partials ∂eᵢ/∂xⱼ (a row-major Mat3 for a Vec3 by a Vec3),
//! `grad` for the shapes grad takes, against central differences; `#[model(name)]` groups,
//! emitted as `NameModel` / `eval_name_model`; and what is refused, with file:line:col.

use crate::common;

use slung_codegen::error::SourceFile;
use slung_codegen::lang::{InputKind, Instance};
use slung_codegen::regen::generate;

/// A vector and a scalar of x ∈ R³ and s, their Jacobians, and the same through `grad` and
/// `directional` where those apply.
const SRC: &str = r#"
#[system]
fn s() {
    let k = param();
    let x: Vec3 = state();
    let s: f64 = state();
    let w = cross(x, vec3(1.0, 2.0, 3.0)) * norm_squared(x) + k * s * x + vec3(sin(x.z), x.x * x.y, s * s);
    let e = k * norm(x) * x.x + dot(x, x) * x.y * sin(x.z) * s;
    let w_wrt_x = jacobian(w, x);
    let w_wrt_s = jacobian(w, s);
    let e_wrt_x = jacobian(e, x);
    let e_wrt_s = jacobian(e, s);
    let e_grad = grad(e, x);
    let w_along_y = directional(w, x, vec3(0.0, 1.0, 0.0));
    #[model(first)]
    output(w_wrt_x);
    #[model(first, second)]
    output(w_wrt_s);
    #[model(second)]
    output(e_wrt_x);
    output(e_wrt_s);
    output(e_grad);
    output(w_along_y);
    output(w);
    output(e);
}
"#;

fn eval(inst: &Instance, name: &str, x: [f64; 3], s: f64) -> Vec<f64> {
    common::output(inst, name, |input| match input {
        InputKind::Param(..) => 0.7,
        InputKind::State(0, c) => x[c],
        InputKind::State(_, _) => s,
        InputKind::Reference { .. } => f64::NAN,
    })
}

#[test]
fn jacobians_equal_central_differences() {
    let inst = common::instance(SRC);
    let (x, s) = ([0.4, -1.3, 0.8], 1.7);
    let h = 1e-6;
    let w_wrt_x = eval(&inst, "w_wrt_x", x, s);
    let e_wrt_x = eval(&inst, "e_wrt_x", x, s);
    assert_eq!((w_wrt_x.len(), e_wrt_x.len()), (9, 3));
    for j in 0..3 {
        let (mut xp, mut xm) = (x, x);
        xp[j] += h;
        xm[j] -= h;
        let dw: Vec<f64> = (0..3)
            .map(|i| (eval(&inst, "w", xp, s)[i] - eval(&inst, "w", xm, s)[i]) / (2.0 * h))
            .collect();
        for i in 0..3 {
            // Row i, column j: row-major like every Mat3.
            let got = w_wrt_x[3 * i + j];
            assert!(
                (got - dw[i]).abs() < 1e-7 * (1.0 + dw[i].abs()),
                "∂w{i}/∂x{j}: {got} vs {}",
                dw[i]
            );
        }
        let de = (eval(&inst, "e", xp, s)[0] - eval(&inst, "e", xm, s)[0]) / (2.0 * h);
        assert!(
            (e_wrt_x[j] - de).abs() < 1e-7 * (1.0 + de.abs()),
            "∂e/∂x{j}"
        );
    }
    let w_wrt_s = eval(&inst, "w_wrt_s", x, s);
    let e_wrt_s = eval(&inst, "e_wrt_s", x, s)[0];
    let (wp, wm) = (eval(&inst, "w", x, s + h), eval(&inst, "w", x, s - h));
    for i in 0..3 {
        let dw = (wp[i] - wm[i]) / (2.0 * h);
        assert!(
            (w_wrt_s[i] - dw).abs() < 1e-7 * (1.0 + dw.abs()),
            "∂w{i}/∂s"
        );
    }
    let de = (eval(&inst, "e", x, s + h)[0] - eval(&inst, "e", x, s - h)[0]) / (2.0 * h);
    assert!((e_wrt_s - de).abs() < 1e-7 * (1.0 + de.abs()));
    // The same numbers as grad and directional (one graph: the same nodes).
    assert_eq!(e_wrt_x, eval(&inst, "e_grad", x, s));
    let column_y: Vec<f64> = (0..3).map(|i| w_wrt_x[3 * i + 1]).collect();
    assert_eq!(column_y, eval(&inst, "w_along_y", x, s));
}

#[test]
fn model_groups_are_emitted_alone_with_their_names() {
    let files = vec![SourceFile::new("t/s.rs".into(), SRC.into())];
    let text = &generate(files).unwrap().files["s.rs"];
    for name in [
        "pub struct SFirstModel<F>",
        "pub struct SSecondModel<F>",
        "pub fn eval_first_model(",
        "pub fn eval_second_model(",
        "pub const FIRST_MODEL_OPERATIONS: usize",
        "pub const SECOND_MODEL_OPERATIONS: usize",
    ] {
        assert!(text.contains(name), "no `{name}` in the generated file");
    }
    assert!(!text.contains("eval_first_command"));
}

fn error_of(src: &str) -> String {
    let files = vec![SourceFile::new("derivations/bad.rs".into(), src.into())];
    match generate(files) {
        Ok(_) => panic!("expected an error for:\n{src}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn what_jacobian_and_model_refuse() {
    let body = |line: &str| {
        format!("#[system]\nfn s() {{\n    let x: Vec3 = state();\n    let y: Vec2 = state();\n{line}\n}}\n")
    };
    for (line, at, words) in [
        (
            "    let j = jacobian(y, x);\n    output(j);",
            "5:13",
            "the jacobian of a Vec2 by a Vec3 has no type",
        ),
        (
            "    let j = grad(x, x);\n    output(j);",
            "5:13",
            "jacobian(e, x)",
        ),
        (
            "    let j = jacobian(x, x + x);\n    output(j);",
            "5:25",
            "differentiates with respect to a function argument or a state",
        ),
        (
            "    let j = jacobian(x);\n    output(j);",
            "5:13",
            "jacobian",
        ),
        ("    #[model]\n    output(x);", "5:5", "a model is named"),
        ("    #[model(Process)]\n    output(x);", "5:5", "snake_case"),
        (
            "    #[modle(process)]\n    output(x);",
            "5:5",
            "unknown attribute of an output",
        ),
    ] {
        let e = error_of(&body(line));
        assert!(
            e.starts_with(&format!("derivations/bad.rs:{at}: ")),
            "{line}: wrong location in {e:?}, expected {at}"
        );
        assert!(e.contains(words), "{line}: {e:?} does not say {words:?}");
    }
}
