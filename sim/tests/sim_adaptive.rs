//! The load chains with their disturbance observers (issue 12, docs/adaptive.md) in closed loop:
//! the steady error that wind and mass errors leave with the thesis's law is removed on the
//! rope plant, the underactuated quadrotor and the rotors plant (load_quadrotor); without a
//! disturbance the adaptive law is as good as the thesis's; the estimates stay inside their
//! bounds; and in continuous mode V(t) − V(0) − ∫V̇ stays at the integration error.

use crate::common;

use common::{acceptance_params, quadrotor_law, G, L, M, M_L};
use nalgebra::Vector3;
use slung_runtime::load_quadrotor::{self, Interface};
use slung_runtime::{load, Estimates, Observer, PositionLaw, Shaping};
use slung_sim::disturbance::Wind;
use slung_sim::*;

const OBSERVER: Observer = Observer {
    k_d: 5.0,
    d_max: 2.5,
    k_a: 5.0,
    a_max: 3.0,
};

fn params(observer: Observer) -> load::Params {
    load::Params {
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
        observer,
    }
}

fn controller(observer: Observer) -> load::Controller {
    load::Controller::new(params(observer)).unwrap()
}

/// The plant's model with its masses scaled (plant = model × factor).
fn plant_model(m_l: f64, m: f64) -> RopeModel {
    RopeModel {
        g: G,
        m: M * m,
        m_l: M_L * m_l,
        rope_length: L,
    }
}

/// 20 s from rest 1 m off a setpoint 2 m up, 500 Hz zero-order hold.
fn opts() -> SimOptions {
    SimOptions {
        t_end: 20.0,
        dt: 2e-3,
        method: Method::Rk4 { substeps: 2 },
        record_every: 5,
        ..SimOptions::default()
    }
}

fn setpoint() -> Setpoint {
    Setpoint::new(Vector3::new(0.0, 0.0, 2.0))
}

fn start() -> load::State {
    common::hanging(Vector3::new(1.0, 0.0, 2.0))
}

/// max ‖p_l − p*‖ over the last 20 % of a run.
fn final_error<X, C>(run: &Run<X, C>, p_l: impl Fn(&X) -> Vector3<f64>) -> f64 {
    let t_end = run.samples.last().unwrap().t;
    run.samples
        .iter()
        .filter(|s| s.t >= 0.8 * t_end)
        .map(|s| (p_l(&s.state) - s.reference[0]).norm())
        .fold(0.0, f64::max)
}

/// The final-window error of the thesis's law and of the adaptive law on the rope plant and on
/// the quadrotor with its attitude loop, under `wind` and the plant's masses × (m_l, m).
fn both_plants(wind: Wind, masses: (f64, f64)) -> [(f64, f64); 2] {
    let model = plant_model(masses.0, masses.1);
    let rope = RopePlant::new(model).unwrap().with_wind(wind).unwrap();
    let quad = Quadrotor::new(model, AttitudeLoop::default())
        .unwrap()
        .with_wind(wind)
        .unwrap();
    let on_rope = |obs: Observer| {
        let x0 = RopeState::from_load(&model, &start());
        let run = simulate(&rope, &controller(obs), &setpoint(), x0, &opts()).unwrap();
        let max = run.summary.max_estimate.unwrap();
        assert!(max.0 < OBSERVER.d_max && max.1 < OBSERVER.a_max, "{max:?}");
        final_error(&run, |x: &RopeState| x.bodies.p_l)
    };
    let on_quad = |obs: Observer| {
        let x0 = QuadrotorState::from_load(&model, &start(), 0.0);
        let run = simulate(&quad, &controller(obs), &setpoint(), x0, &opts()).unwrap();
        final_error(&run, |x: &QuadrotorState| x.p_l)
    };
    [
        (on_rope(Observer::OFF), on_rope(OBSERVER)),
        (on_quad(Observer::OFF), on_quad(OBSERVER)),
    ]
}

fn assert_removed(what: &str, errors: [(f64, f64); 2]) {
    for ((thesis, adaptive), plant) in errors.into_iter().zip(["rope", "quadrotor"]) {
        println!("{what}, {plant}: thesis {thesis:.3e} m, adaptive {adaptive:.3e} m");
        assert!(
            thesis > 0.04,
            "{what}, {plant}: the thesis's law already {thesis}"
        );
        assert!(adaptive < 0.02, "{what}, {plant}: adaptive {adaptive}");
    }
}

/// 0.3 N on the 0.15 kg load: d = 2 m/s², inside d_max = 2.5.
#[test]
fn wind_on_the_load_is_compensated() {
    let wind = Wind::new(Vector3::new(0.3, 0.0, 0.0), 0.0, Vector3::zeros(), 0.0);
    assert_removed("0.3 N on the load", both_plants(wind, (1.0, 1.0)));
}

/// 0.5 N on the 0.15 kg load is d = 3.3 m/s², beyond d_max = 2.5: the estimate stops just
/// inside its bound (`both_plants` checks it) and the rest is a steady error, smaller than the
/// thesis's law's.
#[test]
fn a_disturbance_beyond_the_bound_is_compensated_up_to_it() {
    let wind = Wind::new(Vector3::new(0.5, 0.0, 0.0), 0.0, Vector3::zeros(), 0.0);
    for (thesis, adaptive) in both_plants(wind, (1.0, 1.0)) {
        assert!(
            adaptive > 0.05 && adaptive < 0.5 * thesis,
            "{thesis} {adaptive}"
        );
    }
}

#[test]
fn wind_on_the_vehicle_is_compensated() {
    let wind = Wind::new(Vector3::zeros(), 0.0, Vector3::new(0.0, 1.0, 0.0), 0.0);
    assert_removed("1 N on the vehicle", both_plants(wind, (1.0, 1.0)));
}

#[test]
fn mass_errors_are_compensated() {
    let calm = Wind::default();
    assert_removed("load mass × 1.3", both_plants(calm, (1.3, 1.0)));
    assert_removed("load mass × 0.7", both_plants(calm, (0.7, 1.0)));
    assert_removed("vehicle mass × 1.1", both_plants(calm, (1.0, 1.1)));
    assert_removed("vehicle mass × 0.9", both_plants(calm, (1.0, 0.9)));
}

/// Without a disturbance the observers see only what the zero-order hold and the attitude loop
/// change, and the load still lands on the setpoint.
#[test]
fn calm_runs_are_as_good_as_the_theses() {
    for (thesis, adaptive) in both_plants(Wind::default(), (1.0, 1.0)) {
        assert!(thesis < 1e-4 && adaptive < 1e-4, "{thesis} {adaptive}");
    }
}

/// The load_quadrotor chain on the rotors plant under both winds, rates and torque interfaces.
#[test]
fn load_quadrotor_compensates_wind_on_the_rotors_plant() {
    let wind = Wind::new(
        Vector3::new(0.3, 0.0, 0.0),
        0.0,
        Vector3::new(0.0, 0.5, 0.0),
        0.0,
    );
    let plant = common::plant(Rotors::default()).with_wind(wind).unwrap();
    for interface in Interface::ALL {
        let errors = [Observer::OFF, OBSERVER].map(|observer| {
            let p = load_quadrotor::Params {
                observer,
                ..acceptance_params(Shaping::C5)
            };
            let law = quadrotor_law(p, interface);
            let x0 = common::hanging_at(Vector3::new(1.0, 0.0, 2.0));
            let run = simulate(&plant, &law, &setpoint(), x0, &common::opts_250hz(20.0)).unwrap();
            final_error(&run, |x: &RotorQuadState| x.body.p_l)
        });
        println!(
            "load_quadrotor {interface}: thesis {:.3e}, adaptive {:.3e}",
            errors[0], errors[1]
        );
        assert!(
            errors[0] > 0.04 && errors[1] < 0.02,
            "{interface}: {errors:?}"
        );
    }
}

/// In continuous mode the driver integrates the observers' states with the plant, and the
/// generated V̇ (along the true loop, with d = a = 0 on the nominal model) is the derivative of
/// V: |V(t) − V(0) − ∫V̇| is the integrator's error alone.
#[test]
fn lyapunov_consistency_with_the_observers() {
    let circle = Circle::new(Vector3::new(0.0, 0.0, 2.0), 1.0, 0.5);
    let x0 = load::State {
        p_l: Vector3::new(0.5, -0.5, 1.5),
        ..start()
    };
    let opts = SimOptions {
        t_end: 20.0,
        dt: 1e-2,
        mode: ControlMode::Continuous,
        method: Method::Dopri5(ode::Adaptive {
            rtol: 1e-12,
            atol: 1e-12,
            ..ode::Adaptive::default()
        }),
        ..SimOptions::default()
    };
    // Wrong estimates at the start (d̂ ≈ (0.5, −0.3, 0.2), â ≈ (−0.4, 0.6, 0)) that the
    // observers unlearn: the estimates' error terms of V̇ are then far from zero.
    let z0 = Estimates {
        z_d: Vector3::new(0.5, -0.3, 0.2),
        z_a: Vector3::new(-0.4, 0.6, 0.0),
    };
    let ctrl = controller(OBSERVER);
    let run = simulate_observed(&NominalLoad { g: G }, &ctrl, &circle, x0, z0, &opts).unwrap();
    let first = run.samples[0].command.estimate.d_hat.norm();
    let last = run.samples.last().unwrap().command.estimate.d_hat.norm();
    println!(
        "max |V − V(0) − ∫V̇| = {:.2e}; ‖d̂‖ {first:.2e} → {last:.2e}",
        run.summary.max_lyapunov_error
    );
    assert!(first > 0.5 && last < 1e-6, "{first} {last}");
    assert!(run.summary.max_lyapunov_error < 1e-11);
}
