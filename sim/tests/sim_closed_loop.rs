//! The controllers in closed loop with the plants of `slung_sim`:
//!
//! - Lyapunov consistency on the nominal load model (circle, 60 s, continuous-time loop):
//!   max |V(t) − V(0) − ∫₀ᵗ V̇| below the thesis's 1e-11 (§6.1).
//! - Convergence: the load on the nominal model and on the rope plant to a circle, quad3d and
//!   quad2d, and the underactuated quadrotor from offsets of 1, 5 and 20 m along b₁ (100 m is
//!   `#[ignore]`d: 150 s of flight).
//! - Rope: no slack and positive tension on the circle; a downward jerk on the vehicle makes
//!   it slack, the event is counted and logged, and the load recovers.
//! - Failures end the run with a typed error and keep the samples before it.
//! - Speed (`#[ignore]`, release): 60 s at 1 kHz on the nominal load model.
//!
//! Every test prints its figures (`-- --nocapture`).

use nalgebra::{Matrix3, Vector2, Vector3};
use slung_runtime::{load, quad2d, quad3d, ControlError, PositionLaw, Shaping};
use slung_sim::driver::{
    simulate, simulate_partial, ControlMode, Method, Perturbed, Run, SimError, SimOptions,
};
use slung_sim::*;
use slung_testkit::{amax, nan_max};
use std::time::Instant;

const G: f64 = 9.81;
const LAW: PositionLaw = PositionLaw::Bounded {
    k: 1.0,
    shaping: Shaping::C3,
};

fn load_params() -> load::Params {
    load::Params {
        observer: slung_runtime::Observer::OFF,
        g: G,
        m: 1.0,
        m_l: 0.3,
        rope_length: 1.0,
        k_r: 2.0,
        w_r: 1.5,
        k_w: 3.0,
        w_w: 0.8,
        law: LAW,
    }
}

fn load_controller() -> load::Controller {
    load::Controller::new(load_params()).unwrap()
}

/// The circle of Fig. 6.1: radius 1 m, 0.5 rad/s, 2 m up.
fn circle() -> Circle {
    Circle::new(Vector3::new(0.0, 0.0, 2.0), 1.0, 0.5)
}

/// The load 0.87 m off the circle's start, at rest, hanging straight.
fn load_start() -> load::State {
    load::State {
        p_l: Vector3::new(0.5, -0.5, 1.5),
        v_l: Vector3::zeros(),
        r_l: Vector3::z(),
        omega_l: Vector3::zeros(),
    }
}

fn zoh(t_end: f64) -> SimOptions {
    SimOptions {
        t_end,
        dt: 1e-3,
        record_every: 100,
        ..SimOptions::default()
    }
}

fn dopri(tol: f64) -> Method {
    Method::Dopri5(Adaptive::with_tolerances(tol, tol))
}

fn final_error<X, C>(run: &Run<X, C>, pos: impl Fn(&X) -> Vector3<f64>) -> f64 {
    let s = run.samples.last().unwrap();
    (pos(&s.state) - s.reference[0]).norm()
}

// ---------------------------------------------------------------------------------------------
// Lyapunov consistency
// ---------------------------------------------------------------------------------------------

#[test]
fn lyapunov_consistency_nominal_load_circle() {
    let opts = SimOptions {
        t_end: 60.0,
        dt: 1e-2,
        mode: ControlMode::Continuous,
        method: dopri(1e-13),
        record_every: 1,
        ..SimOptions::default()
    };
    let start = Instant::now();
    let run = simulate(
        &NominalLoad { g: G },
        &load_controller(),
        &circle(),
        load_start(),
        &opts,
    )
    .unwrap();
    let s = &run.summary;
    let err = s.max_lyapunov_error;
    let v0 = run.samples[0].lyapunov;
    println!(
        "Lyapunov consistency, nominal load, circle, 60 s, continuous loop, DOPRI5 tol 1e-13: \
         max |V − V(0) − ∫V̇| = {err:.3e} (V(0) = {v0:.3}; {:.0}× below the thesis's 1e-11); \
         {} steps ({} rejected, {} ended at a breakpoint), {} controller calls, {:.2?}",
        1e-11 / err,
        s.steps,
        s.rejected,
        s.breakpoints,
        s.controller_evaluations,
        start.elapsed()
    );
    assert!(err < 1e-11, "{err:e}");
    // The c3 set's σ breakpoints (|e_p,i| = ½, 3/2) are crossed and were stepped onto.
    assert!(s.breakpoints >= 1);
    // V̇ ≤ 0 along the closed loop: V never increases (to rounding).
    for w in run.samples.windows(2) {
        assert!(
            w[1].lyapunov <= w[0].lyapunov + 1e-12,
            "V rose at t = {}",
            w[1].t
        );
        assert!(w[0].lyapunov_dot <= 1e-12);
    }
    assert!(final_error(&run, |x| x.p_l) < 1e-10);
}

/// Lyapunov consistency per integrator (release: `cargo test --release -p slung-sim
/// --test sim -- --ignored --nocapture sim_closed_loop::`).
#[test]
#[ignore]
fn lyapunov_consistency_table() {
    let rk4 = |n| Method::Rk4 { substeps: n };
    for (name, method, dt) in [
        ("RK4 h = 2 ms", rk4(1), 2e-3),
        ("RK4 h = 1 ms", rk4(1), 1e-3),
        ("RK4 h = 0.5 ms", rk4(1), 5e-4),
        ("RK4 h = 0.25 ms", rk4(1), 2.5e-4),
        ("DOPRI5 tol 1e-10", dopri(1e-10), 1e-2),
        ("DOPRI5 tol 1e-12", dopri(1e-12), 1e-2),
        ("DOPRI5 tol 1e-13", dopri(1e-13), 1e-2),
        ("DOPRI5 tol 1e-14", dopri(1e-14), 1e-2),
    ] {
        let opts = SimOptions {
            t_end: 60.0,
            dt,
            mode: ControlMode::Continuous,
            method,
            record_every: 1000,
            ..SimOptions::default()
        };
        let start = Instant::now();
        let run = simulate(
            &NominalLoad { g: G },
            &load_controller(),
            &circle(),
            load_start(),
            &opts,
        )
        .unwrap();
        println!(
            "{name:>18}: max |V − V(0) − ∫V̇| = {:.3e}, {:>7} controller calls, {:.1?}",
            run.summary.max_lyapunov_error,
            run.summary.controller_evaluations,
            start.elapsed()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Convergence
// ---------------------------------------------------------------------------------------------

#[test]
fn load_on_nominal_model_converges_to_the_circle() {
    let run = simulate(
        &NominalLoad { g: G },
        &load_controller(),
        &circle(),
        load_start(),
        &zoh(60.0),
    )
    .unwrap();
    let e = final_error(&run, |x| x.p_l);
    let e30 = run
        .samples
        .iter()
        .find(|s| s.t >= 30.0)
        .map(|s| (s.state.p_l - s.reference[0]).norm())
        .unwrap();
    println!(
        "nominal load, circle, 1 kHz zero-order hold: |e_p| {e30:.2e} at 30 s, {e:.2e} at 60 s; \
         V(60) = {:.2e}; drift ≤ {:.1e}",
        run.samples.last().unwrap().lyapunov,
        run.summary.drift.constraint.max(run.summary.drift.rate)
    );
    assert!(e < 1e-5, "{e:e}");
    assert!(run.summary.min_taut_tension.unwrap() > 0.0);
}

#[test]
fn load_on_rope_plant_converges_to_the_circle() {
    let p = load_params();
    let model = RopeModel::from_params(&p);
    let plant = RopePlant::new(model).unwrap();
    let x0 = RopeState::from_load(&model, &load_start());
    let run = simulate(&plant, &load_controller(), &circle(), x0, &zoh(60.0)).unwrap();
    let e = final_error(&run, |x| x.bodies.p_l);
    let d = run.summary.drift;
    println!(
        "rope plant, circle, 1 kHz zero-order hold: |e_p| {e:.2e} at 60 s; no slack ({} events); \
         tension ≥ {:.3} m/s²; per-step drift |‖z‖ − L| ≤ {:.1e} m, |zᵀż|/L ≤ {:.1e} m/s",
        run.summary.events.len(),
        run.summary.min_taut_tension.unwrap(),
        d.constraint,
        d.rate
    );
    assert!(e < 1e-5, "{e:e}");
    assert_eq!(run.summary.slack_count(), 0);
    assert!(run.summary.min_taut_tension.unwrap() > 0.0);
    assert!(run.samples.iter().all(|s| s.tension.unwrap() > 0.0));
    assert!(d.constraint < 1e-12 && d.rate < 1e-10);

    // Continuous loop: the taut rope plant is the model (5.3) exactly, so V − ∫V̇ holds to the
    // integration error here too.
    let opts = SimOptions {
        t_end: 60.0,
        dt: 1e-2,
        mode: ControlMode::Continuous,
        method: dopri(1e-10),
        record_every: 100,
        ..SimOptions::default()
    };
    let run = simulate(&plant, &load_controller(), &circle(), x0, &opts).unwrap();
    let e = final_error(&run, |x| x.bodies.p_l);
    println!(
        "rope plant, circle, continuous loop (DOPRI5 1e-10): |e_p| {e:.2e} at 60 s; \
         max |V − V(0) − ∫V̇| = {:.2e}",
        run.summary.max_lyapunov_error
    );
    assert!(e < 1e-10, "{e:e}");
    assert!(run.summary.max_lyapunov_error < 1e-8);
}

#[test]
fn integrators_agree_under_zero_order_hold() {
    // The same held commands integrated by one RK4 step, four RK4 substeps and adaptive
    // Dormand–Prince per control period: the runs agree to the integrators' accuracy.
    let run = |method| {
        let opts = SimOptions {
            method,
            ..zoh(10.0)
        };
        simulate(
            &NominalLoad { g: G },
            &load_controller(),
            &circle(),
            load_start(),
            &opts,
        )
        .unwrap()
    };
    let a = run(Method::Rk4 { substeps: 1 });
    let b = run(Method::Rk4 { substeps: 4 });
    let c = run(dopri(1e-12));
    let diff = |x: &Run<load::State, load::Command>, y: &Run<load::State, load::Command>| {
        x.samples
            .iter()
            .zip(&y.samples)
            .map(|(p, q)| amax((p.state.p_l - q.state.p_l).as_slice()))
            .fold(0.0, nan_max)
    };
    let (ab, bc) = (diff(&a, &b), diff(&b, &c));
    println!(
        "zero-order hold, 10 s: RK4 ×1 vs ×4 substeps {ab:.1e} m, RK4 ×4 vs DOPRI5 {bc:.1e} m \
         ({} DOPRI5 steps for 10000 periods)",
        c.summary.steps
    );
    assert_eq!(a.samples.len(), 101);
    assert!(ab < 1e-9 && bc < 1e-11, "{ab:e} {bc:e}");
}

#[test]
fn quad3d_converges_on_the_kinematic_and_rigid_body_models() {
    let c = quad3d::Controller::new(quad3d::Params {
        g: G,
        k_r: 2.0,
        w: 1.5,
        yaw_rate: 0.0,
        law: LAW,
    })
    .unwrap();
    let x0 = quad3d::State {
        p: Vector3::new(1.0, -1.0, 1.0),
        v: Vector3::zeros(),
        rot: Matrix3::identity(),
    };
    let run = simulate(&Quad3dPlant { g: G }, &c, &circle(), x0, &zoh(60.0)).unwrap();
    let e = final_error(&run, |x| x.p);
    println!(
        "quad3d, circle, 1 kHz zero-order hold: |e_p| {e:.2e} at 60 s, SO(3) drift per step {:.1e}",
        run.summary.drift.so3
    );
    assert!(e < 1e-5, "{e:e}");
    assert!(run.summary.drift.so3 < 1e-12);

    let plant = RateQuad::new(G, AttitudeLoop::default()).unwrap();
    let x0 = RateQuadState {
        p: x0.p,
        v: x0.v,
        rot: x0.rot,
        omega: Vector3::zeros(),
    };
    let run = simulate(&plant, &c, &circle(), x0, &zoh(60.0)).unwrap();
    let e = final_error(&run, |x| x.p);
    println!("quad3d on the rate-controlled rigid body: |e_p| {e:.2e} at 60 s");
    assert!(e < 1e-4, "{e:e}");
}

#[test]
fn quad2d_converges_to_a_figure_eight() {
    let c = quad2d::Controller::new(quad2d::Params {
        g: G,
        k_r: 2.0,
        w: 1.5,
        law: LAW,
    })
    .unwrap();
    let x0 = quad2d::State {
        p: Vector2::new(2.0, 0.0),
        v: Vector2::zeros(),
        theta: 0.3,
    };
    // In the b₁–b₃ plane the figure eight's b₂ motion drops out: x*(t) = a sin Ωt at 2 m.
    let eight = FigureEight::new(Vector3::new(0.0, 0.0, 2.0), 1.0, 1.0, 0.5);
    let run = simulate(&Quad2dPlant { g: G }, &c, &eight, x0, &zoh(40.0)).unwrap();
    let s = run.samples.last().unwrap();
    let e = (s.state.p - Vector2::new(s.reference[0].x, s.reference[0].z)).norm();
    println!("quad2d, figure eight, 1 kHz zero-order hold: |e_p| {e:.2e} at 40 s");
    assert!(e < 1e-5, "{e:e}");
}

/// The RotorS experiment of Fig. 6.2: the load starts `offset` m along b₁ from a setpoint.
fn quadrotor_from_offset(offset: f64, t_end: f64) -> (f64, f64) {
    let p = load_params();
    let model = RopeModel::from_params(&p);
    let plant = Quadrotor::new(model, AttitudeLoop::default()).unwrap();
    let target = Vector3::new(0.0, 0.0, 2.0);
    let s = load::State {
        p_l: target + Vector3::x() * offset,
        ..load_start()
    };
    let x0 = QuadrotorState::from_load(&model, &s, 0.0);
    let start = Instant::now();
    let run = simulate(
        &plant,
        &load_controller(),
        &Setpoint::new(target),
        x0,
        &zoh(t_end),
    )
    .unwrap();
    let e = final_error(&run, |x| x.p_l);
    let within_cm = run
        .samples
        .iter()
        .rev()
        .find(|s| (s.state.p_l - target).norm() > 0.01)
        .map_or(0.0, |s| s.t);
    let max_tilt = run
        .samples
        .iter()
        .map(|s| s.state.rot[(2, 2)].clamp(-1.0, 1.0).acos())
        .fold(0.0, nan_max);
    println!(
        "quadrotor from {offset} m along b₁: within 1 cm after {within_cm:.1} s, |e_p| {e:.2e} \
         at {t_end} s, max tilt {:.1}°, {} slack events, SO(3) drift {:.1e}, rope drift {:.1e}, \
         {:.2?}",
        max_tilt.to_degrees(),
        run.summary.slack_count(),
        run.summary.drift.so3,
        run.summary.drift.constraint,
        start.elapsed()
    );
    assert_eq!(run.summary.slack_count(), 0);
    assert!(run.summary.drift.so3 < 1e-12);
    (e, within_cm)
}

#[test]
fn quadrotor_converges_from_1_m() {
    let (e, _) = quadrotor_from_offset(1.0, 30.0);
    assert!(e < 1e-6, "{e:e}");
}

#[test]
fn quadrotor_converges_from_5_m() {
    let (e, _) = quadrotor_from_offset(5.0, 40.0);
    assert!(e < 1e-6, "{e:e}");
}

#[test]
fn quadrotor_converges_from_20_m() {
    let (e, _) = quadrotor_from_offset(20.0, 45.0);
    assert!(e < 1e-6, "{e:e}");
}

#[test]
#[ignore]
fn quadrotor_converges_from_100_m() {
    let (e, _) = quadrotor_from_offset(100.0, 150.0);
    assert!(e < 1e-6, "{e:e}");
}

// ---------------------------------------------------------------------------------------------
// Slack
// ---------------------------------------------------------------------------------------------

#[test]
fn downward_jerk_makes_the_rope_slack() {
    // Hovering at a setpoint; for 0.3 s from t = 2 s the vehicle is pushed down by 20 N on top
    // of the controller's force. The rope goes slack at once, is re-tensioned by an impulse
    // when the controller pulls the vehicle back up, and the load returns to the setpoint.
    let p = load_params();
    let model = RopeModel::from_params(&p);
    let plant = RopePlant::new(model).unwrap();
    let target = Vector3::new(0.0, 0.0, 2.0);
    let x0 = RopeState::from_load(
        &model,
        &load::State {
            p_l: target,
            ..load_start()
        },
    );
    let law = Perturbed {
        law: load_controller(),
        perturb: |t: f64, u: Vector3<f64>| {
            if (2.0..2.3).contains(&t) {
                u - Vector3::z() * 20.0
            } else {
                u
            }
        },
    };
    let opts = SimOptions {
        record_every: 1,
        ..zoh(30.0)
    };
    let run = simulate(&plant, &law, &Setpoint::new(target), x0, &opts).unwrap();
    let s = &run.summary;
    let intervals = s.slack_intervals();
    println!(
        "downward jerk: {} slack event(s): {intervals:?}",
        s.slack_count()
    );
    for e in &s.events {
        println!("  t = {:.6} s: {:?}", e.t, e.kind);
    }
    let e = final_error(&run, |x| x.bodies.p_l);
    println!(
        "  |e_p| {e:.2e} at 30 s; per-step drift |‖z‖ − L| ≤ {:.1e}, |zᵀż|/L ≤ {:.1e}",
        s.drift.constraint, s.drift.rate
    );
    assert_eq!(s.slack_count(), 1);
    assert_eq!(intervals.len(), 1);
    assert!((intervals[0].start - 2.0).abs() < 1e-12);
    let end = intervals[0].end.expect("re-tensioned");
    assert!(end > 2.3 && end < 3.0, "{end}");
    assert!(matches!(
        s.events[1].kind,
        EventKind::Retension { closing_speed, .. } if closing_speed > 0.1
    ));
    // Tension positive whenever the rope is taut, zero while slack.
    for smp in &run.samples {
        let t = smp.tension.unwrap();
        if smp.state.taut {
            assert!(t > 0.0, "t = {}: {t}", smp.t);
        } else {
            assert!(smp.t >= 2.0 && smp.t <= end && t == 0.0);
        }
    }
    assert!(e < 1e-6, "{e:e}");
    assert!(s.drift.constraint < 1e-12 && s.drift.rate < 1e-10);
}

// ---------------------------------------------------------------------------------------------
// Failures
// ---------------------------------------------------------------------------------------------

#[test]
fn a_failing_controller_ends_the_run_with_a_typed_error() {
    // A too slow inner attitude loop (k_att = 10/s, k_rate = 50/s) cannot follow the load
    // controller: the swing grows until the controller's outputs overflow.
    let p = load_params();
    let model = RopeModel::from_params(&p);
    let slow = AttitudeLoop {
        k_att: 10.0,
        k_rate: 50.0,
        ..AttitudeLoop::default()
    };
    let plant = Quadrotor::new(model, slow).unwrap();
    let target = Vector3::new(0.0, 0.0, 2.0);
    let x0 = QuadrotorState::from_load(
        &model,
        &load::State {
            p_l: target + Vector3::x(),
            ..load_start()
        },
        0.0,
    );
    let (run, err) = simulate_partial(
        &plant,
        &load_controller(),
        &Setpoint::new(target),
        x0,
        &zoh(10.0),
    );
    println!(
        "slow inner loop: {err:?} after {} samples",
        run.samples.len()
    );
    let Some(SimError::Control { t, source }) = err else {
        panic!("expected a controller error, got {err:?}");
    };
    assert!(matches!(
        source,
        ControlError::NonFiniteOutput { .. } | ControlError::SingularForce { .. }
    ));
    assert!(t > 0.0 && t < 10.0);
    assert!(!run.samples.is_empty() && run.samples.last().unwrap().t <= t);

    // A non-finite initial state is refused.
    let mut bad = load_start();
    bad.v_l.x = f64::NAN;
    let r = simulate(
        &NominalLoad { g: G },
        &load_controller(),
        &circle(),
        bad,
        &zoh(1.0),
    );
    assert!(matches!(r, Err(SimError::NonFiniteState { .. })), "{r:?}");

    // Invalid options.
    let r = simulate(
        &NominalLoad { g: G },
        &load_controller(),
        &circle(),
        load_start(),
        &SimOptions {
            dt: 0.0,
            ..zoh(1.0)
        },
    );
    assert!(
        matches!(r, Err(SimError::InvalidOption { name: "dt", .. })),
        "{r:?}"
    );
}

// ---------------------------------------------------------------------------------------------
// Speed
// ---------------------------------------------------------------------------------------------

/// `cargo test --release -p slung-sim --test sim -- --ignored --nocapture sim_closed_loop::speed`
#[test]
#[ignore]
fn speed_60_s_at_1_khz() {
    let ctrl = load_controller();
    let plant = NominalLoad { g: G };
    let opts = SimOptions {
        t_end: 60.0,
        dt: 1e-3,
        record_every: 1,
        ..SimOptions::default()
    };
    // Warm up, then take the best of five.
    simulate(&plant, &ctrl, &circle(), load_start(), &opts).unwrap();
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let start = Instant::now();
        let run = simulate(&plant, &ctrl, &circle(), load_start(), &opts).unwrap();
        best = best.min(start.elapsed().as_secs_f64());
        assert_eq!(run.samples.len(), 60_001);
    }
    println!(
        "60 s at 1 kHz, nominal load model, bounded c3 controller every step, every sample \
         recorded: {:.1} ms ({:.2} µs per step)",
        best * 1e3,
        best / 60_000.0 * 1e6
    );
    let continuous = SimOptions {
        mode: ControlMode::Continuous,
        record_every: 1000,
        ..opts
    };
    let start = Instant::now();
    simulate(&plant, &ctrl, &circle(), load_start(), &continuous).unwrap();
    println!(
        "  same, continuous loop (controller in each of the 4 RK4 stages): {:.1} ms",
        start.elapsed().as_secs_f64() * 1e3
    );
    let model = RopeModel::from_params(&load_params());
    let quad = Quadrotor::new(model, AttitudeLoop::default()).unwrap();
    let x0 = QuadrotorState::from_load(&model, &load_start(), 0.0);
    let start = Instant::now();
    simulate(&quad, &ctrl, &circle(), x0, &opts).unwrap();
    println!(
        "  same on the quadrotor with rope: {:.1} ms",
        start.elapsed().as_secs_f64() * 1e3
    );
    if !cfg!(debug_assertions) {
        assert!(best < 0.5, "{best} s");
    }
}
