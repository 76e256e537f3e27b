//! The four-rotor quadrotor with a load ([`RotorQuad`], issue 11):
//!
//! - the mixer: the torque of the forces at the rotor positions of the X configuration;
//! - allocation: A · alloc(f, M) = (f, M) when it fits; saturation flagged, rotors within
//!   [0, f_max], and the roll/pitch torque, then the thrust, kept before the yaw;
//! - under the `Force` input with unlimited rotors and no lag the trajectory is the existing
//!   [`Quadrotor`]'s (rigid body and rope coupling);
//! - the rate loop's and the rotors' first-order responses;
//! - closed loop: the `load_quadrotor` controller on a 1 m circle at 250 Hz, and the cascade
//!   (`load::Controller`) on the same plant;
//! - a slack rope is reported as events.
//!
//! Every test prints its figures (`-- --nocapture`).

use crate::common;

use common::{hanging, inertia, max_tilt, model, on_trajectory, opts_250hz, plant, rmse, Script};
use common::{G, L, M, M_L};
use nalgebra::{Matrix3, Vector3, Vector4};
use slung_runtime::load_quadrotor::Interface;
use slung_runtime::{load, PositionLaw, Shaping};
use slung_sim::driver::{simulate, Law, SimOptions};
use slung_sim::plant::{EventKind, Plant};
use slung_sim::trajectory::Setpoint;
use slung_sim::*;

fn hover_thrust() -> f64 {
    (M + M_L) * G
}

/// A deterministic uniform generator on [0, 1) (xorshift64*).
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

// ---------------------------------------------------------------------------------------------
// Allocation
// ---------------------------------------------------------------------------------------------

#[test]
fn mixer_is_the_x_configuration() {
    let rotors = Rotors::default();
    let (a, c) = (rotors.arm, rotors.yaw_moment);
    let r = rotors.positions();
    let k = rotors.spins();
    for i in 0..4 {
        let next = (i + 1) % 4;
        assert!((r[i].norm() - a).abs() < 1e-15 && r[i].z == 0.0);
        assert!((r[i].x.abs() - r[i].y.abs()).abs() < 1e-15);
        // Neighbours a quarter turn apart, spinning the other way.
        assert!(r[i].dot(&r[next]).abs() < 1e-15 && r[i].cross(&r[next]).z > 0.0);
        assert_eq!(k[i], -k[next]);
    }
    // The torque of the mixer is that of the forces at the rotor positions.
    let mut rng = Rng(0x0bad_5eed_0bad_5eed);
    for _ in 0..100 {
        let f: [f64; 4] = core::array::from_fn(|_| rng.range(0.0, 10.0));
        let (thrust, m) = rotors.wrench(&f);
        let arms: Vector3<f64> = (0..4).map(|i| r[i].cross(&(Vector3::z() * f[i]))).sum();
        let yaw: f64 = (0..4).map(|i| c * k[i] * f[i]).sum();
        let expected = Vector3::new(arms.x, arms.y, yaw);
        assert!((thrust - f.iter().sum::<f64>()).abs() < 1e-13);
        assert!((m - expected).amax() < 1e-14, "{m} vs {expected}");
    }
}

#[test]
fn allocation_inverts_the_mixer_when_it_fits() {
    let rotors = Rotors::default();
    let a = rotors.matrix();
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let mut worst: f64 = 0.0;
    let mut fitted = 0;
    for _ in 0..2000 {
        // Rotor forces inside the limits give a wrench that must fit, and come back.
        let f: [f64; 4] = core::array::from_fn(|_| rng.range(0.0, rotors.max_force));
        let (thrust, torque) = rotors.wrench(&f);
        let alloc = rotors.allocate(thrust, &torque);
        assert!(!alloc.saturated, "{f:?} flagged");
        let w = a * Vector4::from(alloc.forces);
        let err = (w - Vector4::new(thrust, torque.x, torque.y, torque.z)).amax();
        worst = worst.max(err);
        assert_eq!(alloc.forces, alloc.commanded);
        // Random wrenches: the ones that fit come back exactly.
        let thrust = rng.range(-5.0, 45.0);
        let torque = Vector3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-0.2, 0.2),
        );
        let alloc = rotors.allocate(thrust, &torque);
        let w = a * Vector4::from(alloc.forces);
        let back = (w - Vector4::new(thrust, torque.x, torque.y, torque.z)).amax();
        if !alloc.saturated {
            fitted += 1;
            worst = worst.max(back);
        }
    }
    println!("allocation: max |A alloc(w) − w| = {worst:.2e}, {fitted} of 2000 random fitted");
    assert!(worst < 1e-12);
    assert!(fitted > 100);
}

#[test]
fn saturation_is_flagged_and_keeps_roll_pitch_then_thrust() {
    let rotors = Rotors::default();
    let f_max = rotors.max_force;
    let mut rng = Rng(0xdead_beef_cafe_f00d);
    let mut saturated = 0;
    let mut thrust_kept = 0;
    for _ in 0..5000 {
        let thrust = rng.range(-10.0, 60.0);
        let torque = Vector3::new(
            rng.range(-3.0, 3.0),
            rng.range(-3.0, 3.0),
            rng.range(-1.0, 1.0),
        );
        let alloc = rotors.allocate(thrust, &torque);
        let outside = alloc.commanded.iter().any(|f| *f < 0.0 || *f > f_max);
        assert_eq!(alloc.saturated, outside);
        assert!(alloc.forces.iter().all(|f| (0.0..=f_max).contains(f)));
        if !alloc.saturated {
            continue;
        }
        saturated += 1;
        let (f, m) = rotors.wrench(&alloc.forces);
        // The roll/pitch torque keeps its direction, and its size when it alone fits.
        let rp = Vector3::new(torque.x, torque.y, 0.0);
        let got = Vector3::new(m.x, m.y, 0.0);
        assert!(got.norm() <= rp.norm() * (1.0 + 1e-12) + 1e-12);
        assert!((got.cross(&rp)).norm() <= 1e-9 * rp.norm().max(1.0));
        let rp_only = rotors.commanded(0.0, &rp);
        let spread = rp_only.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - rp_only.iter().copied().fold(f64::INFINITY, f64::min);
        if spread <= f_max {
            assert!((got - rp).amax() < 1e-12, "roll/pitch {got} for {rp}");
        }
        // The yaw torque is never amplified or reversed.
        assert!(m.z * torque.z >= -1e-15 && m.z.abs() <= torque.z.abs() * (1.0 + 1e-12) + 1e-15);
        // The thrust is kept whenever roll/pitch alone leave room for it.
        let c = thrust / 4.0;
        let fits = rp_only.iter().all(|r| c + r >= 0.0 && c + r <= f_max);
        if spread <= f_max && fits {
            thrust_kept += 1;
            assert!((f - thrust).abs() < 1e-12, "thrust {f} for {thrust}");
        }
    }
    println!("saturation: {saturated} of 5000 saturated, thrust kept in {thrust_kept} of them");
    assert!(saturated > 1000 && thrust_kept > 100);

    // Hover thrust and a yaw torque the rotors cannot give: roll/pitch and thrust exact, yaw
    // reduced to what fits; a plain clip of each rotor would have lost the roll torque.
    let (thrust, torque) = (hover_thrust(), Vector3::new(0.2, 0.0, 0.5));
    let alloc = rotors.allocate(thrust, &torque);
    let (f, m) = rotors.wrench(&alloc.forces);
    let clipped = alloc.commanded.map(|x| x.clamp(0.0, f_max));
    let (_, m_clip) = rotors.wrench(&clipped);
    println!(
        "yaw saturation: commanded {:?}, got f = {f:.4}, M = {m:.4?}; plain clip M = {m_clip:.4?}",
        alloc.commanded
    );
    assert!(alloc.saturated);
    assert!((f - thrust).abs() < 1e-12 && (m.x - 0.2).abs() < 1e-12 && m.y.abs() < 1e-12);
    assert!(m.z > 0.0 && m.z < 0.5);
    assert!(
        (m_clip.x - 0.2).abs() > 1e-3,
        "the plain clip happens to keep roll here"
    );

    // Continuity at the edge of saturation: a wrench just outside the limits gets nearly the
    // commanded forces.
    let edge = [f_max, 3.0, 0.0, 5.0];
    let (thrust, torque) = rotors.wrench(&edge);
    let alloc = rotors.allocate(thrust * (1.0 + 1e-9), &(torque * (1.0 + 1e-9)));
    let gap = (0..4)
        .map(|i| (alloc.forces[i] - edge[i]).abs())
        .fold(0.0, f64::max);
    assert!(gap < 1e-7, "jump of {gap} N at the edge");
}

#[test]
fn invalid_parameters_are_refused() {
    let ok = Rotors::default();
    assert!(RotorQuad::new(model(), inertia(), ok).is_ok());
    let bad = [
        Rotors { arm: 0.0, ..ok },
        Rotors {
            yaw_moment: f64::NAN,
            ..ok
        },
        Rotors {
            max_force: 0.0,
            ..ok
        },
        Rotors {
            max_force: f64::NAN,
            ..ok
        },
        Rotors { lag: -0.01, ..ok },
        Rotors {
            lag: f64::INFINITY,
            ..ok
        },
        Rotors {
            rate_time_constant: 0.0,
            ..ok
        },
    ];
    for r in bad {
        assert!(
            RotorQuad::new(model(), inertia(), r).is_err(),
            "{r:?} accepted"
        );
    }
    let mut skew = inertia();
    skew[(0, 1)] = 1e-3;
    assert!(RotorQuad::new(model(), skew, ok).is_err());
    assert!(RotorQuad::new(model(), -inertia(), ok).is_err());
    let rope = RopeModel {
        m_l: 0.0,
        ..model()
    };
    assert!(RotorQuad::new(rope, inertia(), ok).is_err());
    let cascade = AttitudeLoop {
        k_att: -1.0,
        ..AttitudeLoop::default()
    };
    assert!(plant(ok).with_attitude_loop(cascade).is_err());
    // Unlimited rotors are allowed.
    let unlimited = Rotors {
        max_force: f64::INFINITY,
        ..ok
    };
    assert!(RotorQuad::new(model(), inertia(), unlimited).is_ok());
}

// ---------------------------------------------------------------------------------------------
// The rigid body and the rope against the existing Quadrotor plant
// ---------------------------------------------------------------------------------------------

#[test]
fn force_input_with_ideal_rotors_is_the_quadrotor_plant() {
    let j = Matrix3::from_diagonal(&Vector3::new(0.01, 0.011, 0.02));
    let attitude = AttitudeLoop {
        inertia: j,
        ..AttitudeLoop::default()
    };
    let quad = Quadrotor::new(model(), attitude).unwrap();
    let rotors = Rotors {
        arm: 0.5,
        yaw_moment: 0.2,
        max_force: f64::INFINITY,
        ..Rotors::default()
    };
    let rq = RotorQuad::new(model(), j, rotors).unwrap();
    // A swinging load, a tilted and turning vehicle, a held force a little off its thrust axis. The
    // long arms and large c keep every rotor above 0 through the inner loop's transient (the
    // lower limit stays even with f_max = ∞).
    let s = load::State {
        p_l: Vector3::new(0.1, -0.2, 1.0),
        v_l: Vector3::new(0.3, 0.1, 0.0),
        r_l: Vector3::new(0.15, -0.1, 1.0).normalize(),
        omega_l: Vector3::zeros(),
    };
    let mut x0 = QuadrotorState::from_load(&model(), &s, 0.02);
    x0.rot = slung_sim::so3::from_euler(0.003, 0.3, 0.02);
    x0.omega = Vector3::new(0.25, -0.2, 0.1);
    let u = Vector3::new(0.3f64.tan() + 0.004, -0.003, 1.0) * hover_thrust();
    let opts = SimOptions {
        t_end: 3.0,
        dt: 1e-3,
        record_every: 10,
        ..SimOptions::default()
    };
    let origin = Setpoint::new(Vector3::zeros());
    let a = simulate(
        &quad,
        &Script(|_, _: &QuadrotorState| u),
        &origin,
        x0,
        &opts,
    )
    .unwrap();
    let input = RotorQuadInput::Force(u);
    let y0 = RotorQuadState {
        body: x0,
        rotors: [0.0; 4],
    };
    let b = simulate(
        &rq,
        &Script(|_, _: &RotorQuadState| input),
        &origin,
        y0,
        &opts,
    )
    .unwrap();
    assert_eq!(a.samples.len(), b.samples.len());
    let mut worst: f64 = 0.0;
    let mut min_rotor = f64::INFINITY;
    let mut max_tilt: f64 = 0.0;
    for (sa, sb) in a.samples.iter().zip(&b.samples) {
        let (x, y) = (&sa.state, &sb.state.body);
        let diffs = [
            (x.p - y.p).amax(),
            (x.v - y.v).amax(),
            (x.rot - y.rot).amax(),
            (x.omega - y.omega).amax(),
            (x.p_l - y.p_l).amax(),
            (x.v_l - y.v_l).amax(),
        ];
        worst = diffs.into_iter().fold(worst, f64::max);
        // The comparison means something only where the rotors did not clip at 0.
        assert!(
            !rq.saturated(&sb.state, &input),
            "saturated at t = {}",
            sb.t
        );
        let f = rq.rotor_forces(&sb.state, &input);
        min_rotor = f.into_iter().fold(min_rotor, f64::min);
        max_tilt = max_tilt.max(RotorQuad::tilt(&sb.state));
    }
    println!(
        "RotorQuad vs Quadrotor: max state difference {worst:.2e} over 3 s, \
         smallest rotor force {min_rotor:.3} N, max tilt {max_tilt:.4} rad"
    );
    assert!(max_tilt > 0.25);
    assert!(worst < 1e-9);
    assert_eq!(a.summary.events, b.summary.events);
}

// ---------------------------------------------------------------------------------------------
// First-order responses
// ---------------------------------------------------------------------------------------------

#[test]
fn rate_loop_and_rotor_lag_are_first_order() {
    let origin = Setpoint::new(Vector3::zeros());
    let rotors = Rotors::default();
    let tau = rotors.rate_time_constant;
    let rq = plant(rotors);
    let omega_cmd = Vector3::new(0.3, -0.2, 0.1);
    let input = RotorQuadInput::Rates {
        thrust: hover_thrust(),
        body_rates: omega_cmd,
    };
    let x0 = RotorQuadState::from_load(&model(), &hanging(Vector3::new(0.0, 0.0, 1.0)), 0.0);
    let opts = SimOptions {
        t_end: tau,
        dt: tau / 200.0,
        ..SimOptions::default()
    };
    let run = simulate(
        &rq,
        &Script(|_, _: &RotorQuadState| input),
        &origin,
        x0,
        &opts,
    )
    .unwrap();
    let end = &run.samples.last().unwrap().state.body;
    let expected = omega_cmd * (1.0 - (-1.0f64).exp());
    let rel = (end.omega - expected).amax() / expected.amax();
    println!(
        "rate loop: Ω(τ_rate) = {:.6?}, expected {expected:.6?}, rel. error {rel:.2e}",
        end.omega
    );
    assert!(run.samples.iter().all(|s| !rq.saturated(&s.state, &input)));
    assert!(rel < 1e-6);

    // Rotor lag: a step of the commanded forces from the hover share.
    let lag = 0.03;
    let rq = plant(Rotors { lag, ..rotors });
    let thrust = 1.2 * hover_thrust();
    let torque = Vector3::new(0.01, -0.02, 0.005);
    let input = RotorQuadInput::Torque { thrust, torque };
    let x0 = RotorQuadState::from_load(&model(), &hanging(Vector3::new(0.0, 0.0, 1.0)), 0.0);
    let f0 = x0.rotors;
    let target = rq.rotors.allocate(thrust, &torque);
    assert!(!target.saturated);
    // At the start the lagged rotors still give the hover thrust, not the command.
    let (f_start, m_start) = rq.applied_wrench(&x0, &input);
    assert!((f_start - hover_thrust()).abs() < 1e-12 && m_start.amax() < 1e-15);
    let opts = SimOptions {
        t_end: lag,
        dt: lag / 200.0,
        ..SimOptions::default()
    };
    let run = simulate(
        &rq,
        &Script(|_, _: &RotorQuadState| input),
        &origin,
        x0,
        &opts,
    )
    .unwrap();
    let end = &run.samples.last().unwrap().state;
    let decay = (-1.0f64).exp();
    let mut worst: f64 = 0.0;
    for ((f, f0), target) in end.rotors.iter().zip(f0).zip(target.forces) {
        let expected = target + (f0 - target) * decay;
        worst = worst.max((f - expected).abs() / (f0 - target).abs());
    }
    println!(
        "rotor lag: f(τ_rotor) = {:.6?}, target {:.6?}, rel. error {worst:.2e}",
        end.rotors, target.forces
    );
    assert!(worst < 1e-6);
    // Without lag the rotor states are ignored: the forces are the allocation at once.
    let rq0 = plant(rotors);
    assert_eq!(rq0.rotor_forces(&x0, &input), target.forces);
}

// ---------------------------------------------------------------------------------------------
// Closed loop
// ---------------------------------------------------------------------------------------------

/// The load's circle: 1 m radius, period 8 s, around (0, 0, 2).
fn circle() -> Circle {
    common::circle(Vector3::new(0.0, 0.0, 2.0))
}

/// The load on the circle with its velocity, hanging straight below a level vehicle.
fn on_circle() -> RotorQuadState {
    on_trajectory(&circle())
}

#[test]
fn load_quadrotor_controller_follows_a_circle_on_the_rotors() {
    for (shaping, interface) in [
        (Shaping::Smooth, Interface::Rates),
        (Shaping::C5, Interface::Rates),
        (Shaping::Smooth, Interface::Torque),
        (Shaping::C5, Interface::Torque),
    ] {
        // The load's default rope weights, softer thrust-direction and rate gains.
        let params = slung_runtime::load_quadrotor::Params {
            w_r: 1.5,
            w_w: 0.8,
            k_b: 6.0,
            w_b: 2.0,
            k_omega: 20.0,
            ..common::acceptance_params(shaping)
        };
        let controller = common::quadrotor_law(params, interface);
        let rq = plant(Rotors::default());
        let run = simulate(&rq, &controller, &circle(), on_circle(), &opts_250hz(16.0)).unwrap();
        let e = rmse(&run, 8.0);
        let saturated: Vec<f64> = run
            .samples
            .iter()
            .filter(|s| rq.saturated(&s.state, &controller.input(&s.command)))
            .map(|s| s.t)
            .collect();
        println!(
            "load_quadrotor ({shaping:?}, {interface}) on RotorQuad, 250 Hz: load RMSE over 8–16 s {e:.3e} m, \
             max tilt {:.3} rad, saturated at t = {saturated:?} s ({} samples), {} rope events",
            max_tilt(&run),
            run.samples.len(),
            run.summary.events.len()
        );
        assert!(run.summary.events.is_empty());
        // Measured 1.58e-5 m with Smooth and C5 (max tilt 0.39 rad; the rotors saturate only in the
        // first samples, while the level vehicle turns onto the circle).
        assert!(e < 1e-4, "{shaping:?}, {interface}: RMSE {e}");
        assert!(saturated.iter().all(|t| *t < 1.0));
    }
}

#[test]
fn cascade_stays_bounded_on_the_rotors() {
    let params = load::Params {
        observer: slung_runtime::Observer::OFF,
        g: G,
        m: M,
        m_l: M_L,
        rope_length: L,
        k_r: 2.0,
        w_r: 1.5,
        k_w: 3.0,
        w_w: 0.8,
        law: PositionLaw::Bounded {
            k: 1.0,
            shaping: Shaping::C3,
        },
    };
    let controller = load::Controller::new(params).unwrap();
    let rq = plant(Rotors::default());
    let run = simulate(&rq, &controller, &circle(), on_circle(), &opts_250hz(16.0)).unwrap();
    let e = rmse(&run, 8.0);
    let worst = run
        .samples
        .iter()
        .map(|s| (s.state.body.p_l - s.reference[0]).norm())
        .fold(0.0, f64::max);
    let saturated = run
        .samples
        .iter()
        .filter(|s| rq.saturated(&s.state, &RotorQuadInput::Force(s.command.vehicle_force)))
        .count();
    println!(
        "load::Controller (cascade) on RotorQuad, 250 Hz: RMSE over 8–16 s {e:.3e} m, max error \
         {worst:.3e} m, max tilt {:.3} rad, {saturated} of {} samples saturated, {} rope events",
        max_tilt(&run),
        run.samples.len(),
        run.summary.events.len()
    );
    // Measured: RMSE 5.5e-4 m over 8–16 s, max error 0.155 m, max tilt 0.47 rad.
    assert!(worst < 0.5 && max_tilt(&run) < 1.0 && e < 5e-3);
}

// ---------------------------------------------------------------------------------------------
// Slack
// ---------------------------------------------------------------------------------------------

#[test]
fn a_slack_rope_is_reported_as_events() {
    // Rotors cannot push, so cutting the thrust alone leaves the rope just taut (both bodies
    // fall together, λ = μ‖ż‖²/L² ≥ 0). A roll torque that turns the thrust axis past the
    // horizontal does push the vehicle towards the load: Fᵀz < 0 and the rope goes slack.
    let rq = plant(Rotors::default());
    let j_x = inertia()[(0, 0)];
    // A PD roll loop on the torque that holds the vehicle rolled by 2.5 rad (143°).
    let flip = |_: f64, x: &RotorQuadState| {
        let roll = x.body.rot[(2, 1)].atan2(x.body.rot[(2, 2)]);
        RotorQuadInput::Torque {
            thrust: 0.5 * hover_thrust(),
            torque: Vector3::new(
                j_x * (100.0 * (2.5 - roll) - 20.0 * x.body.omega.x),
                0.0,
                0.0,
            ),
        }
    };
    let x0 = RotorQuadState::from_load(&model(), &hanging(Vector3::new(0.0, 0.0, 1.0)), 0.0);
    let opts = SimOptions {
        t_end: 1.0,
        dt: 1e-3,
        ..SimOptions::default()
    };
    let origin = Setpoint::new(Vector3::zeros());
    let run = simulate(&rq, &Script(flip), &origin, x0, &opts).unwrap();
    let first = run.summary.events.first().copied().expect("no rope event");
    let slack_samples = run
        .samples
        .iter()
        .filter(|s| rq.rope_taut(&s.state) == Some(false))
        .count();
    let tilt_at_slack = run
        .samples
        .iter()
        .find(|s| s.t >= first.t)
        .map(|s| RotorQuad::tilt(&s.state))
        .unwrap_or(f64::NAN);
    println!(
        "slack: first event {first:?}, tilt there {tilt_at_slack:.3} rad, {} events, \
         {slack_samples} slack samples, intervals {:?}",
        run.summary.events.len(),
        run.summary.slack_intervals()
    );
    assert!(matches!(first.kind, EventKind::Slack { tension } if tension <= 0.0));
    assert!(first.t > 0.0 && tilt_at_slack > core::f64::consts::FRAC_PI_2 * 0.9);
    assert!(run.summary.slack_count() >= 1 && slack_samples > 0);
    // Measured: slack at 0.262 s (tilt 1.85 rad), taut again at 0.420 s.
    assert!(run.summary.events.iter().any(
        |e| matches!(e.kind, EventKind::Retension { closing_speed, .. } if closing_speed > 0.0)
    ));
    for s in run.samples.iter().filter(|s| !s.state.body.taut) {
        assert_eq!(s.tension, Some(0.0));
    }
}
