//! The automatic-differentiation chains of `slung_reference::dual` against the generated code.
//!
//! For the load (Chapter 5) and the quadcopter (Proposition 2.2), each position law × shaping
//! set (`linear`, `bounded_thesis`, `bounded_smooth`, `bounded_c3`) at `SAMPLES` random valid
//! states (seeded): errors |e_p| ≤ 50, |e_v| ≤ 20 (large, small, near-breakpoint and
//! near-corner kinds, see [`random_errors`]),
//! r_l a random unit vector with ω_l ⊥ r_l, R a random rotation, random parameters and
//! reference jet; states with ‖U‖ < 1 are rejected. Checked:
//!
//! 1. every output of `dual::{load_outputs, quad3d_outputs}` equals the generated one
//!    (`Controller::evaluate`) to `GENERATED_TOL` relative to max(1, max |component|) of the
//!    generated value;
//! 2. the AD V̇ (`lyapunov_dot`) equals the closed form (`lyapunov_dot_formula`, (2.20),
//!    (5.7)) to `LYAPUNOV_TOL` relative to max(1, |closed form|).
//!
//! Each combination is its own test and prints the worst error of every output
//! (`cargo test -p slung-reference --test reference dual_chains:: -- --nocapture`). The ignored test
//! `time_per_call` prints a rough time per call (`--release -- --ignored --nocapture`).

use crate::common::{random_law, Rng, LAW_NAMES};
use nalgebra::Vector3;
use slung_reference::dual;
use slung_reference::hand;
use slung_runtime::{load, quad3d, PositionLaw};
use slung_testkit::{rel_err, rel_err_slice, Checks};

type DualLoad = dual::WithLaw<load::Params>;
type DualQuad = dual::WithLaw<quad3d::Params>;

const SAMPLES: usize = 2000;
const GENERATED_TOL: f64 = 1e-10;
const LYAPUNOV_TOL: f64 = 1e-9;
const MIN_FORCE: f64 = 1.0;
const MAX_EP: f64 = 50.0;
const MAX_EV: f64 = 20.0;
/// Half-width of the neighbourhoods of the breakpoints that the near-breakpoint states use.
const NEAR: f64 = 1e-3;

// ---------------------------------------------------------------------------------------------
// Random states
// ---------------------------------------------------------------------------------------------

const SIGMA_BREAKS: [f64; 4] = [-1.5, -0.5, 0.5, 1.5];
const OMEGA_BREAKS: [f64; 4] = [-2.0, -1.0, 1.0, 2.0];

/// (e_p, e_v): 35 % large (‖e_p‖ ≤ 50, ‖e_v‖ ≤ 20), 25 % small (components in [−2.5, 2.5],
/// where the breakpoints are), 25 % with components within `NEAR` of a breakpoint of σ or Ω,
/// 15 % with components at the corner of ERRATA item 4 ([`corner`]).
fn random_errors(rng: &mut Rng) -> (Vector3<f64>, Vector3<f64>) {
    let u = rng.unit();
    if u < 0.35 {
        let e_p = rng.unit_vec() * (MAX_EP * rng.unit());
        let e_v = rng.unit_vec() * (MAX_EV * rng.unit());
        return (e_p, e_v);
    }
    let mut e_p = rng.box_vec(2.5);
    let mut e_v = rng.box_vec(2.5);
    if u >= 0.85 {
        for i in 0..3 {
            if i == 0 || rng.unit() < 0.5 {
                (e_p[i], e_v[i]) = corner(rng);
            }
        }
    } else if u >= 0.6 {
        for i in 0..3 {
            match rng.next_u64() % 3 {
                0 => e_p[i] = rng.pick(&SIGMA_BREAKS) + rng.uniform(-NEAR, NEAR),
                1 => e_v[i] = rng.pick(&OMEGA_BREAKS) + rng.uniform(-NEAR, NEAR),
                _ => {}
            }
        }
    }
    (e_p, e_v)
}

/// One axis near the corner of ERRATA item 4: |e_p| ≥ 3/2 (σ = ±1 in `thesis` and `c3`) and
/// e_v beyond ∓1 by 1e-9 … 3e-2, where Ω(e_v) + σ(e_p) → 0 and Ψ is a ratio of two small
/// numbers. Ψ is computed in the cancellation-free form there, so the states need no exclusion.
fn corner(rng: &mut Rng) -> (f64, f64) {
    let s = if rng.unit() < 0.5 { 1.0 } else { -1.0 };
    let p = s * rng.uniform(1.5 - NEAR, 3.0);
    let v = -s * (1.0 + 10f64.powf(rng.uniform(-9.0, -1.5)));
    (p, v)
}

fn random_reference<const L: usize>(rng: &mut Rng) -> [Vector3<f64>; L] {
    std::array::from_fn(|k| rng.box_vec(if k == 0 { 5.0 } else { 2.0 }))
}

fn random_load(
    rng: &mut Rng,
    law: hand::PositionLaw,
) -> (load::Controller, DualLoad, load::State, load::Reference) {
    let law: PositionLaw = law.try_into().expect("a set the derivations define");
    loop {
        let params = load::Params {
            observer: slung_runtime::Observer::OFF,
            g: rng.uniform(5.0, 15.0),
            m: rng.uniform(0.3, 3.0),
            m_l: rng.uniform(0.1, 2.0),
            rope_length: rng.uniform(0.3, 3.0),
            k_r: rng.uniform(0.2, 5.0),
            w_r: rng.uniform(0.2, 5.0),
            k_w: rng.uniform(0.2, 5.0),
            w_w: rng.uniform(0.2, 5.0),
            law,
        };
        let reference = load::Reference {
            jet: random_reference(rng),
        };
        let (e_p, e_v) = random_errors(rng);
        let r_l = rng.unit_vec();
        let w = rng.box_vec(3.0);
        let state = load::State {
            p_l: reference.jet[0] + e_p,
            v_l: reference.jet[1] + e_v,
            r_l,
            omega_l: w - r_l * r_l.dot(&w),
        };
        let controller = load::Controller::new(params).expect("valid parameters");
        let force_l = controller
            .evaluate_verification(&state, &slung_runtime::Estimates::ZERO, &reference)
            .force_l;
        if Vector3::from(force_l).norm() >= MIN_FORCE {
            let params = dual::WithLaw::load(params).expect("the thesis's sets");
            return (controller, params, state, reference);
        }
    }
}

fn random_quad3d(
    rng: &mut Rng,
    law: hand::PositionLaw,
) -> (
    quad3d::Controller,
    DualQuad,
    quad3d::State,
    quad3d::Reference,
) {
    let law: PositionLaw = law.try_into().expect("a set the derivations define");
    loop {
        let params = quad3d::Params {
            g: rng.uniform(5.0, 15.0),
            k_r: rng.uniform(0.2, 5.0),
            w: rng.uniform(0.2, 5.0),
            yaw_rate: rng.uniform(-2.0, 2.0),
            law,
        };
        let reference = quad3d::Reference {
            jet: random_reference(rng),
        };
        let (e_p, e_v) = random_errors(rng);
        let state = quad3d::State {
            p: reference.jet[0] + e_p,
            v: reference.jet[1] + e_v,
            rot: rng.rotation(),
        };
        let controller = quad3d::Controller::new(params).expect("valid parameters");
        let force = controller.evaluate_verification(&state, &reference).force;
        if Vector3::from(force).norm() >= MIN_FORCE {
            let params = dual::WithLaw::quad3d(params).expect("the thesis's sets");
            return (controller, params, state, reference);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Worst errors
// ---------------------------------------------------------------------------------------------

/// num-dual against generated, output by output, to [`GENERATED_TOL`].
fn compare(
    report: &mut Checks,
    fields: &[(&'static str, &[f64], &[f64])],
    at: impl Fn() -> String,
) {
    for (name, actual, expected) in fields {
        let err = rel_err_slice(actual, expected, 1.0);
        report.add(name, GENERATED_TOL, err, &at);
    }
}

// ---------------------------------------------------------------------------------------------
// The checks
// ---------------------------------------------------------------------------------------------

fn check_load(law_index: usize) {
    let mut rng = Rng::new(500 + law_index as u64);
    let mut report = Checks::new(format!("load::{} ({SAMPLES} states)", LAW_NAMES[law_index]));
    for _ in 0..SAMPLES {
        let law = random_law(&mut rng, law_index);
        let (controller, params, state, reference) = random_load(&mut rng, law);
        let g =
            controller.evaluate_verification(&state, &slung_runtime::Estimates::ZERO, &reference);
        let d = dual::load_outputs(&params, &state, &reference);
        let at = || format!("{params:?} {state:?} {reference:?}");
        let fields: [(&'static str, &[f64], &[f64]); 14] = [
            ("force_l", &d.force_l, &g.force_l),
            ("tension", &[d.tension], &[g.tension]),
            ("r_star", &d.r_star, &g.r_star),
            ("force_l_dot", &d.force_l_dot, &g.force_l_dot),
            ("force_l_ddot", &d.force_l_ddot, &g.force_l_ddot),
            ("r_star_dot", &d.r_star_dot, &g.r_star_dot),
            ("r_star_ddot", &d.r_star_ddot, &g.r_star_ddot),
            ("omega_star", &d.omega_star, &g.omega_star),
            ("omega_star_dot", &d.omega_star_dot, &g.omega_star_dot),
            ("tau", &d.tau, &g.tau),
            ("vehicle_force", &d.vehicle_force, &g.vehicle_force),
            ("lyapunov", &[d.lyapunov], &[g.lyapunov]),
            ("lyapunov_dot", &[d.lyapunov_dot], &[g.lyapunov_dot]),
            (
                "lyapunov_dot_formula",
                &[d.lyapunov_dot_formula],
                &[g.lyapunov_dot_formula],
            ),
        ];
        compare(&mut report, &fields, at);
        let identity = rel_err(d.lyapunov_dot, d.lyapunov_dot_formula, 1.0);
        report.add("V̇ (AD) = (5.7)", LYAPUNOV_TOL, identity, at);
    }
    report.check();
}

fn check_quad3d(law_index: usize) {
    let mut rng = Rng::new(300 + law_index as u64);
    let mut report = Checks::new(format!(
        "quad3d::{} ({SAMPLES} states)",
        LAW_NAMES[law_index]
    ));
    for _ in 0..SAMPLES {
        let law = random_law(&mut rng, law_index);
        let (controller, params, state, reference) = random_quad3d(&mut rng, law);
        let g = controller.evaluate_verification(&state, &reference);
        let d = dual::quad3d_outputs(&params, &state, &reference);
        let at = || format!("{params:?} {state:?} {reference:?}");
        let fields: [(&'static str, &[f64], &[f64]); 9] = [
            ("force", &d.force, &g.force),
            ("thrust", &[d.thrust], &[g.thrust]),
            ("r_star", &d.r_star, &g.r_star),
            ("force_dot", &d.force_dot, &g.force_dot),
            ("r_star_dot", &d.r_star_dot, &g.r_star_dot),
            ("omega", &d.omega, &g.omega),
            ("lyapunov", &[d.lyapunov], &[g.lyapunov]),
            ("lyapunov_dot", &[d.lyapunov_dot], &[g.lyapunov_dot]),
            (
                "lyapunov_dot_formula",
                &[d.lyapunov_dot_formula],
                &[g.lyapunov_dot_formula],
            ),
        ];
        compare(&mut report, &fields, at);
        let identity = rel_err(d.lyapunov_dot, d.lyapunov_dot_formula, 1.0);
        report.add("V̇ (AD) = (2.20)", LYAPUNOV_TOL, identity, at);
    }
    report.check();
}

#[test]
fn load_linear() {
    check_load(0);
}

#[test]
fn load_bounded_thesis() {
    check_load(1);
}

#[test]
fn load_bounded_smooth() {
    check_load(2);
}

#[test]
fn load_bounded_c3() {
    check_load(3);
}

#[test]
fn quad3d_linear() {
    check_quad3d(0);
}

#[test]
fn quad3d_bounded_thesis() {
    check_quad3d(1);
}

#[test]
fn quad3d_bounded_smooth() {
    check_quad3d(2);
}

#[test]
fn quad3d_bounded_c3() {
    check_quad3d(3);
}

/// A rough time per call of `dual::load_outputs` and of the generated chain, load with the
/// bounded law and the thesis's σ: the best of 5 rounds of 10 000 calls. Run with
/// `cargo test --release -p slung-reference --test reference dual_chains:: -- --ignored --nocapture`.
#[test]
#[ignore]
fn time_per_call() {
    use std::hint::black_box;
    use std::time::Instant;
    const CALLS: usize = 10_000;
    let mut rng = Rng::new(7);
    let cases: Vec<_> = (0..64)
        .map(|_| {
            let law = random_law(&mut rng, 1);
            random_load(&mut rng, law)
        })
        .collect();
    let best_ns = |f: &dyn Fn(usize) -> f64| {
        (0..5)
            .map(|_| {
                let start = Instant::now();
                let mut sum = 0.0;
                for i in 0..CALLS {
                    sum += f(i);
                }
                black_box(sum);
                start.elapsed().as_nanos() as f64 / CALLS as f64
            })
            .fold(f64::INFINITY, f64::min)
    };
    let dual_ns = best_ns(&|i| {
        let (_, params, state, reference) = &cases[i % cases.len()];
        black_box(dual::load_outputs(
            black_box(params),
            black_box(state),
            black_box(reference),
        ))
        .tau[0]
    });
    let generated_ns = best_ns(&|i| {
        let (controller, _, state, reference) = &cases[i % cases.len()];
        black_box(black_box(controller).evaluate_verification(
            black_box(state),
            &slung_runtime::Estimates::ZERO,
            black_box(reference),
        ))
        .tau[0]
    });
    println!(
        "load::bounded_thesis: dual {:.2} µs/call, generated {:.2} µs/call",
        dual_ns / 1e3,
        generated_ns / 1e3
    );
}

/// Every field of the rope estimator's models (values and Jacobians) with num-dual
/// (`dual::rope_estimator::DualModels`) against the generated ones, at random states: an
/// independent check of the generated Jacobians, and the condition for the benchmark's two
/// filters to be the same filter.
#[test]
fn the_rope_estimators_num_dual_models_equal_the_generated_ones() {
    use slung_generated::registry::Fields;
    use slung_generated::rope_estimator::{self as gen, default as model};
    use slung_reference::dual::rope_estimator::DualModels;
    use slung_runtime::estimator::{Generated, Models};

    fn fields<F: Fields<f64>>(o: &F) -> Vec<(String, f64)> {
        let mut v = Vec::new();
        o.visit(|name, i, x| {
            v.push((
                format!("{name}{}", i.map_or(String::new(), |i| format!("[{i}]"))),
                x,
            ))
        });
        v
    }
    fn compare<F: Fields<f64>>(checks: &mut Checks, model: &str, a: &F, b: &F, at: usize) {
        for ((name, x), (_, y)) in fields(a).into_iter().zip(fields(b)) {
            checks.add(
                &format!("{model}.{name}"),
                1e-12,
                rel_err(x, y, 1.0),
                || format!("sample {at}"),
            );
        }
    }
    let mut rng = Rng::new(41);
    let mut checks = Checks::new("rope estimator models: num-dual against generated");
    for at in 0..500 {
        let k = model::Params {
            g: 9.81,
            m: rng.uniform(0.3, 3.0),
            m_l: rng.uniform(0.05, 2.0),
            rope_length: rng.uniform(0.3, 3.0),
            delay: rng.uniform(0.0, 0.1),
        };
        let r = rng.unit_vec::<3>();
        let w = rng.box_vec::<3>(2.0);
        let rot = rng.rotation();
        let x = gen::State {
            p: rng.box_arr(5.0),
            v: rng.box_arr(3.0),
            r_l: r.into(),
            omega_l: (w - r * r.dot(&w)).into(),
            accel_bias: rng.box_arr(0.3),
            thrust_scale: rng.uniform(0.8, 1.2),
            d: rng.box_arr(2.0),
            thrust: rng.uniform(0.0, 40.0),
            rot: core::array::from_fn(|i| rot[(i / 3, i % 3)]),
            vehicle_accel: rng.box_arr(2.0),
        };
        compare(
            &mut checks,
            "process",
            &DualModels::process(&k, &x),
            &Generated::process(&k, &x),
            at,
        );
        compare(
            &mut checks,
            "slack",
            &DualModels::slack(&k, &x),
            &Generated::slack(&k, &x),
            at,
        );
        compare(
            &mut checks,
            "accelerometer",
            &DualModels::accelerometer(&k, &x),
            &Generated::accelerometer(&k, &x),
            at,
        );
        compare(
            &mut checks,
            "position",
            &DualModels::position(&k, &x),
            &Generated::position(&k, &x),
            at,
        );
        compare(
            &mut checks,
            "hook",
            &DualModels::hook(&k, &x),
            &Generated::hook(&k, &x),
            at,
        );
        compare(
            &mut checks,
            "load",
            &DualModels::load(&k, &x),
            &Generated::load(&k, &x),
            at,
        );
    }
    checks.check();
}
