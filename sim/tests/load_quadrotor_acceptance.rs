//! Issue 11's acceptance runs of the load below an ordinary quadrotor on slung's own simulator:
//! m = 0.75 kg, m_l = 0.15 kg, L = 1 m, J = (0.0053, 0.0049, 0.0098) kg m², four rotors of
//! 0–10 N, control at 250 Hz under zero-order hold.
//!
//! - a 1 m setpoint step with the rotor limits: no flip, settled within 1 cm in ≤ 8 s (c5 and
//!   smooth, both interfaces), the fraction of saturated control steps reported;
//! - offsets of 1, 5 and 20 m: converge without a flip;
//! - the rates interface with a slow rate loop (the slowest that meets the circle and step
//!   targets is reported by `rate_loop_study`, ignored by default);
//! - Lyapunov consistency of the torque chain over 60 s on its nominal model (continuous loop,
//!   unlimited rotors): |V(t) − V(0) − ∫V̇| ≤ 1e-11.
//!
//! Every test prints its figures (`-- --nocapture`); run in release (`cargo test --release`).

use crate::common;

use common::{acceptance_params, circle, hanging_at, max_tilt, on_trajectory, opts_250hz, plant};
use nalgebra::Vector3;
use slung_runtime::load_quadrotor::Interface;
use slung_runtime::{Estimates, Shaping};
use slung_sim::driver::{simulate, Method, SimOptions};
use slung_sim::trajectory::Setpoint;
use slung_sim::*;

/// The acceptance gains ([`acceptance_params`]) on an interface.
fn law(shaping: Shaping, interface: Interface) -> QuadrotorLaw {
    common::quadrotor_law(acceptance_params(shaping), interface)
}

/// What a run of the load to a setpoint did.
#[derive(Debug)]
struct Outcome {
    /// The last time the load was farther than 1 cm from p* (s).
    settled: f64,
    max_tilt_deg: f64,
    final_error: f64,
    saturated_fraction: f64,
    slack_events: usize,
}

fn to_setpoint(
    law: &QuadrotorLaw,
    rq: &RotorQuad,
    start: Vector3<f64>,
    target: Vector3<f64>,
    t_end: f64,
) -> Outcome {
    let reference = Setpoint::new(target);
    let run = simulate(rq, law, &reference, hanging_at(start), &opts_250hz(t_end))
        .unwrap_or_else(|e| panic!("{e:?}"));
    assert!(
        (run.summary.t - t_end).abs() < 1e-9,
        "the run ended at {}",
        run.summary.t
    );
    let err = |s: &Sample<RotorQuadState, InterfaceCommand>| (s.state.body.p_l - target).norm();
    let settled = run
        .samples
        .iter()
        .filter(|s| err(s) > 0.01)
        .map(|s| s.t)
        .fold(0.0, f64::max);
    let saturated = run
        .samples
        .iter()
        .filter(|s| rq.saturated(&s.state, &law.input(&s.command)))
        .count();
    Outcome {
        settled,
        max_tilt_deg: max_tilt(&run).to_degrees(),
        final_error: err(run.samples.last().unwrap()),
        saturated_fraction: saturated as f64 / run.samples.len() as f64,
        slack_events: run.summary.slack_count(),
    }
}

const START: Vector3<f64> = Vector3::new(0.0, 0.0, 2.0);

/// The 1 m step: tilt ≤ 28°, settled in ≤ 3.9 s, ≤ 0.1 % of the steps saturated (measured).
fn step(rq: &RotorQuad, shaping: Shaping, interface: Interface) -> Outcome {
    let o = to_setpoint(
        &law(shaping, interface),
        rq,
        START,
        START + Vector3::x(),
        12.0,
    );
    println!(
        "1 m step, {} {interface}, τ_rate {} ms: {o:?}",
        shaping.name(),
        rq.rotors.rate_time_constant * 1e3
    );
    o
}

#[test]
fn setpoint_step_of_one_metre_settles_without_a_flip() {
    let rq = plant(Rotors::default());
    for shaping in [Shaping::Smooth, Shaping::C5] {
        for interface in Interface::ALL {
            let o = step(&rq, shaping, interface);
            assert!(o.max_tilt_deg < 90.0 && o.settled <= 8.0, "{o:?}");
            assert!(o.final_error < 1e-4 && o.slack_events == 0, "{o:?}");
            // The cascade saturated 94 % of the steps of this step on an independent simulator.
            assert!(o.saturated_fraction < 0.01, "{o:?}");
        }
    }
}

/// Settled within 1 cm after 5.8–6.6 s (5 m) and 16.2–17.4 s (20 m), tilt ≤ 27°, no saturation.
#[test]
fn offsets_converge_without_a_flip() {
    let rq = plant(Rotors::default());
    for d in [1.0, 5.0, 20.0] {
        for interface in Interface::ALL {
            let l = law(Shaping::C5, interface);
            let o = to_setpoint(&l, &rq, START + Vector3::x() * d, START, 40.0);
            println!("offset {d} m, c5 {interface}: {o:?}");
            assert!(o.max_tilt_deg < 90.0 && o.final_error < 1e-4, "{o:?}");
        }
    }
}

/// The load's RMS distance from the 1 m circle of period 8 s over its second half.
fn circle_rmse(l: &QuadrotorLaw, rq: &RotorQuad) -> f64 {
    let c = circle(START);
    let run = simulate(rq, l, &c, on_trajectory(&c), &opts_250hz(16.0)).unwrap();
    common::rmse(&run, 8.0)
}

/// RMSE 5.5e-7 m (torque) and 7.5e-5 m (rates, 20 ms rate loop), smooth and c5 alike.
#[test]
fn circle_within_one_millimetre() {
    let rq = plant(Rotors::default());
    for shaping in [Shaping::Smooth, Shaping::C5] {
        for (interface, target) in [(Interface::Torque, 1e-3), (Interface::Rates, 2e-3)] {
            let e = circle_rmse(&law(shaping, interface), &rq);
            println!("circle, {} {interface}: RMSE {e:.3e} m", shaping.name());
            assert!(e <= target, "{e}");
        }
    }
}

/// The rates interface behind a rate loop of 30 ms meets the circle and step targets.
#[test]
fn rates_interface_with_a_30_ms_rate_loop() {
    let rq = plant(Rotors {
        rate_time_constant: 0.030,
        ..Rotors::default()
    });
    for shaping in [Shaping::Smooth, Shaping::C5] {
        let e = circle_rmse(&law(shaping, Interface::Rates), &rq);
        let o = step(&rq, shaping, Interface::Rates);
        println!("τ_rate 30 ms, {}: circle RMSE {e:.3e} m", shaping.name());
        assert!(
            e <= 2e-3 && o.max_tilt_deg < 90.0 && o.settled <= 8.0,
            "{e} {o:?}"
        );
    }
}

/// The slowest rate loop that still meets the circle (≤ 2 mm) and step (no flip, ≤ 8 s)
/// targets, by doubling and bisection of τ_rate (c5; `cargo test --release -- --ignored`).
#[test]
#[ignore]
fn slowest_rate_loop() {
    let meets = |tau: f64| {
        let rq = plant(Rotors {
            rate_time_constant: tau,
            ..Rotors::default()
        });
        let l = law(Shaping::C5, Interface::Rates);
        let e = circle_rmse(&l, &rq);
        let o = to_setpoint(&l, &rq, START, START + Vector3::x(), 12.0);
        let ok = e <= 2e-3 && o.max_tilt_deg < 90.0 && o.settled <= 8.0;
        println!(
            "τ_rate {:.1} ms: circle RMSE {e:.3e} m, step {o:?} → {ok}",
            tau * 1e3
        );
        ok
    };
    let (mut good, mut bad) = (0.02, 0.04);
    while meets(bad) {
        good = bad;
        bad *= 2.0;
    }
    while bad - good > 1e-3 {
        let mid = 0.5 * (good + bad);
        if meets(mid) {
            good = mid;
        } else {
            bad = mid;
        }
    }
    println!(
        "slowest rate loop meeting the targets: τ_rate = {:.0} ms",
        good * 1e3
    );
    assert!(good >= 0.030);
}

/// The torque chain on its own model (a continuous loop, rotors without limits or lag, the
/// taut rope): V(t) − V(0) − ∫V̇ stays within 1e-11 over the 60 s circle.
#[test]
fn lyapunov_consistency_of_the_torque_chain() {
    let rq = plant(Rotors {
        max_force: f64::INFINITY,
        ..Rotors::default()
    });
    let c = circle(START);
    let opts = SimOptions {
        t_end: 60.0,
        dt: 1e-2,
        mode: ControlMode::Continuous,
        method: Method::Dopri5(Adaptive::with_tolerances(1e-13, 1e-13)),
        record_every: 1,
        ..SimOptions::default()
    };
    // Off the circle by 0.3 m, the thrust axis on b₃* and turning at Ω*: from rest, the first
    // torques would ask a rotor to pull (f < 0), which rotors cannot, and the plant would no
    // longer be the chain's model.
    let l = law(Shaping::C5, Interface::Torque);
    let mut x0 = hanging_at(c.jet(0.0)[0] + Vector3::new(0.2, 0.2, -0.1));
    for _ in 0..3 {
        let cmd = l
            .command(&rq, 0.0, &x0, &Estimates::ZERO, &c.jet(0.0))
            .unwrap()
            .command;
        let b3 = cmd.force_star.normalize();
        x0.body.rot = nalgebra::Rotation3::rotation_between(&Vector3::z(), &b3)
            .unwrap()
            .into_inner();
        x0.body.omega = cmd.body_rates;
    }
    let run = simulate(&rq, &l, &c, x0, &opts).unwrap();
    let err = run.summary.max_lyapunov_error;
    let saturated = run
        .samples
        .iter()
        .filter(|s| rq.saturated(&s.state, &l.input(&s.command)))
        .count();
    println!(
        "Lyapunov consistency, torque chain, c5, 60 s circle: {err:.3e} (V(0) = {:.3}, {} steps, {} slack events, {saturated} saturated samples)",
        run.samples[0].lyapunov,
        run.summary.steps,
        run.summary.slack_count()
    );
    assert!(run.summary.events.is_empty() && saturated == 0);
    assert!(err <= 1e-11, "{err}");
}

use slung_sim::driver::{ControlMode, Law};
