//! Issue 12, first step: the load chain of `derivations/load.rs` with a disturbance estimate d̂
//! (the modular design). The load is pushed by an unknown constant acceleration d; the chain
//! uses U_l = u_pv + g* − d̂ and is designed along an ideal loop where v̇_l = T_l r_l − g e₃ + d̂
//! and d̂ is constant, while an observer (d̂̇ = K(d − d̂) for constant d: d̂ = z + K v_l,
//! ż = −K(T_l r_l − g e₃ + d̂)) drives the estimate in the true loop. Then along the true loop
//!
//!     V̇_l = W + ψ·d̃,   d̃ = d − d̂,   ψ·d̃ = (∂V_l/∂v_l + K ∂V_l/∂d̂)·d̃,
//!
//! with W the closed form (5.7) of the known-disturbance chain: the d̃ terms are all that the
//! estimate adds. The generator checks it here on its own graph, with d as a parameter.
//! (A prototype: when the estimate goes into `derivations/load.rs`, this copy of the chain
//! goes with it.)

mod common;

use slung_codegen::error::SourceFile;
use slung_codegen::lang::{instantiate_all, InputKind, Instance, Program};
use std::path::PathBuf;

const LOAD_OBSERVER: &str = r#"
#[system(law(linear, bounded), shaping(smooth, c5))]
fn load_observer() {
    let g = param();
    let k_r = param();
    let w_r = param();
    let k_w = param();
    let w_w = param();
    let k_d = param(); // observer gain K
    let d1 = param(); // the true disturbance d (plant; only the identity uses it)
    let d2 = param();
    let d3 = param();

    let p_l: Vec3 = state();
    let v_l: Vec3 = state();
    let r_l: Vec3 = state();
    let omega_l: Vec3 = state();
    let d_hat: Vec3 = state();
    let p_star: Vec3 = reference(4);

    let e_p = p_l - p_star;
    let e_v = v_l - dt(p_star);
    let g_star = vec3(0.0, 0.0, g) + dt(dt(p_star));
    let force_l = u_pv3(e_p, e_v) + g_star - d_hat;
    let tension = dot(force_l, r_l);
    let r_star = force_l / norm(force_l);
    let r_star_dot = dt_in(ideal, r_star);
    let omega_star = k_r * cross(r_l, r_star) + cross(r_star, r_star_dot)
        - norm(force_l) / w_r * cross(r_l, dv_pv_de_v3(e_p, e_v));
    let omega_star_dot = dt_in(ideal, omega_star);
    let r_l_dot = cross(omega_l, r_l);
    let omega_err = omega_l - omega_star;
    let tau = w_r / w_w * r_star + cross(r_l_dot, omega_err) + k_w * cross(r_l, omega_err)
        - cross(r_l, omega_star_dot);

    dynamics_in(ideal, v_l, tension * r_l - vec3(0.0, 0.0, g) + d_hat);
    dynamics_in(ideal, d_hat, vec3(0.0, 0.0, 0.0));

    let d = vec3(d1, d2, d3);
    dynamics(p_l, v_l);
    dynamics(v_l, tension * r_l - vec3(0.0, 0.0, g) + d);
    dynamics(r_l, r_l_dot);
    dynamics(omega_l, cross(r_l, tau));
    dynamics(d_hat, k_d * (d - d_hat));

    let lyapunov = v_pv3(e_p, e_v) + w_r * (1.0 - dot(r_l, r_star))
        + 0.5 * w_w * norm_squared(cross(r_l, omega_err));
    let lyapunov_dot = dt(lyapunov);
    let w = lie_v_pv3(e_p, e_v) - w_r * k_r * norm_squared(cross(r_l, r_star))
        - w_w * k_w * norm_squared(cross(r_l, omega_err));
    let d_err = d - d_hat;
    let lyapunov_dot_formula = w + directional(lyapunov, v_l, d_err)
        + k_d * directional(lyapunov, d_hat, d_err);

    output(lyapunov);
    output(lyapunov_dot);
    output(lyapunov_dot_formula);
    output(w);
}
"#;

fn instances() -> Vec<Instance> {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let mut files: Vec<SourceFile> = ["shaping.rs", "position_laws.rs"]
        .iter()
        .map(|f| {
            let path = format!("derivations/{f}");
            SourceFile::new(
                path.clone(),
                std::fs::read_to_string(root.join(&path)).unwrap(),
            )
        })
        .collect();
    files.push(SourceFile::new(
        "t/load_observer.rs".into(),
        LOAD_OBSERVER.into(),
    ));
    let prog = Program::parse(files).unwrap();
    instantiate_all(&prog)
        .unwrap()
        .into_iter()
        .filter(|i| i.system == "load_observer")
        .collect()
}

/// A small deterministic generator (xorshift), uniform in [−1, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn vec(&mut self, scale: f64) -> [f64; 3] {
        [
            self.next() * scale,
            self.next() * scale,
            self.next() * scale,
        ]
    }
}

struct Sample {
    params: Vec<(&'static str, f64)>,
    states: Vec<[f64; 3]>,
    jet: Vec<[f64; 3]>,
}

fn sample(rng: &mut Rng) -> Sample {
    let unit = |v: [f64; 3]| {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / n, v[1] / n, v[2] / n]
    };
    // The rope hangs within ~0.5 rad of vertical (the chain's domain: U_l ≠ 0, T_l > 0).
    let tilt = rng.vec(0.5);
    let r_l = unit([tilt[0], tilt[1], 1.0]);
    let w = rng.vec(1.0);
    let along = w[0] * r_l[0] + w[1] * r_l[1] + w[2] * r_l[2];
    let omega_l = [
        w[0] - along * r_l[0],
        w[1] - along * r_l[1],
        w[2] - along * r_l[2],
    ];
    Sample {
        params: vec![
            ("g", 9.81),
            ("k_r", 2.0),
            ("w_r", 1.5),
            ("k_w", 3.0),
            ("w_w", 0.8),
            ("k_d", 2.0 + rng.next()),
            ("d1", rng.next()),
            ("d2", rng.next()),
            ("d3", rng.next()),
            ("k", 1.0),
            ("k1", 1.0),
            ("k2", 1.5),
        ],
        states: vec![rng.vec(2.0), rng.vec(2.0), r_l, omega_l, rng.vec(1.0)],
        jet: (0..5).map(|_| rng.vec(1.0)).collect(),
    }
}

fn eval(inst: &Instance, name: &str, s: &Sample) -> Vec<f64> {
    common::output(inst, name, |input| match input {
        InputKind::Param(i) => {
            let name = inst.params[i].name.as_str();
            s.params
                .iter()
                .find(|(p, _)| *p == name)
                .unwrap_or_else(|| panic!("no value for parameter {name}"))
                .1
        }
        InputKind::State(i, c) => s.states[i][c],
        InputKind::Reference { order, comp, .. } => s.jet[order][comp],
    })
}

#[test]
fn the_estimate_adds_only_d_tilde_terms_to_the_chains_lyapunov_rate() {
    let insts = instances();
    assert_eq!(insts.len(), 3); // linear, bounded_smooth, bounded_c5
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for inst in &insts {
        let mut worst = 0.0f64;
        let mut d_tilde_part = 0.0f64;
        for _ in 0..300 {
            let s = sample(&mut rng);
            let dv = eval(inst, "lyapunov_dot", &s)[0];
            let formula = eval(inst, "lyapunov_dot_formula", &s)[0];
            let w = eval(inst, "w", &s)[0];
            assert!(dv.is_finite() && formula.is_finite(), "{}", inst.variant);
            worst = worst.max((dv - formula).abs() / (1.0 + dv.abs()));
            d_tilde_part = d_tilde_part.max((formula - w).abs() / (1.0 + w.abs()));
        }
        println!(
            "{}: |dt(V) − (W + ψ·d̃)| ≤ {worst:.1e} (relative); the d̃ terms reach {d_tilde_part:.2}",
            inst.variant
        );
        assert!(worst < 1e-9, "{}: {worst:e}", inst.variant);
        // The identity is not W alone: the d̃ terms matter, so a formula without them fails.
        assert!(d_tilde_part > 1e-3, "{}: {d_tilde_part:e}", inst.variant);
    }
}
