//! `AdaptiveController`: the command with the current observer states, then one Euler step of
//! them; typed errors for bad estimates, gains, bounds and periods, and nothing changed by a
//! failed step.

use nalgebra::{Matrix3, Vector3};
use slung_runtime::load_quadrotor::{self as lq, Interface};
use slung_runtime::{
    load, AdaptiveController, ControlError, Estimates, Observer, ParamError, PositionLaw, Shaping,
};

const OBSERVER: Observer = Observer {
    k_d: 4.0,
    d_max: 2.0,
    k_a: 3.0,
    a_max: 2.5,
};

fn params(observer: Observer) -> load::Params {
    load::Params {
        g: 9.81,
        m: 1.0,
        m_l: 0.3,
        rope_length: 1.2,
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

fn state() -> load::State {
    let r = Vector3::new(0.1, -0.05, 1.0).normalize();
    let w = Vector3::new(0.2, 0.3, 0.0);
    load::State {
        p_l: Vector3::new(0.3, -0.2, 1.8),
        v_l: Vector3::new(0.2, 0.1, -0.1),
        r_l: r,
        omega_l: w - r * r.dot(&w),
    }
}

fn reference() -> load::Reference {
    load::Reference::setpoint(Vector3::new(0.0, 0.0, 2.0))
}

#[test]
fn a_step_is_the_command_then_one_euler_step() {
    let c = load::Controller::new(params(OBSERVER)).unwrap();
    let mut a = AdaptiveController::new(c, 0.01).unwrap();
    let z0 = Estimates {
        z_d: Vector3::new(0.3, -0.1, 0.2),
        z_a: Vector3::new(0.0, 0.4, 0.0),
    };
    a.set_estimates(z0);
    let cmd = a.step(&state(), &reference()).unwrap();
    assert_eq!(cmd, c.control_with(&state(), &z0, &reference()).unwrap());
    assert_eq!(*a.estimates(), z0.advanced(&cmd.estimate.rate, 0.01));
    assert_ne!(cmd.estimate.rate, Estimates::ZERO);
    // The estimates are inside their bounds and differ from zero; reset goes back to z = 0.
    assert!(cmd.estimate.d_hat.norm() < OBSERVER.d_max && cmd.estimate.d_hat.norm() > 0.1);
    a.reset();
    assert_eq!(*a.estimates(), Estimates::ZERO);
    // Without observers a step changes nothing and the command is the thesis's.
    let plain = load::Controller::new(params(Observer::OFF)).unwrap();
    let mut b = AdaptiveController::new(plain, 0.01).unwrap();
    let cmd = b.step(&state(), &reference()).unwrap();
    assert_eq!(*b.estimates(), Estimates::ZERO);
    assert_eq!(cmd, plain.control(&state(), &reference()).unwrap());
}

/// However large z grows (a disturbance beyond the bound winds it up), d̂ stays on the bound's
/// sphere in z's direction: ‖ξ‖²/d_max² would overflow, so the runtime scales ξ first.
#[test]
fn wound_up_estimates_stay_on_their_bound() {
    let c = load::Controller::new(params(OBSERVER)).unwrap();
    for z in [1e3, 1e160, 1e300] {
        let big = Estimates {
            z_d: Vector3::new(z, -0.5 * z, 0.0),
            ..Estimates::ZERO
        };
        let d = c
            .control_with(&state(), &big, &reference())
            .unwrap()
            .estimate
            .d_hat;
        let unit = Vector3::new(1.0, -0.5, 0.0).normalize();
        assert!(d.norm() <= OBSERVER.d_max, "{z}: {d}");
        // K_d v_l tilts ξ by ~1e-3 at z = 1e3; beyond, z alone sets the direction.
        let tol = if z < 1e10 { 1e-2 } else { 1e-12 };
        assert!((d - unit * OBSERVER.d_max).norm() < tol, "{z}: {d}");
    }
}

#[test]
fn bad_estimates_are_typed_errors_and_change_nothing() {
    let c = load::Controller::new(params(OBSERVER)).unwrap();
    let mut a = AdaptiveController::new(c, 0.01).unwrap();
    let bad = Estimates {
        z_a: Vector3::new(0.0, f64::NAN, 0.0),
        ..Estimates::ZERO
    };
    a.set_estimates(bad);
    let e = a.step(&state(), &reference()).unwrap_err();
    assert!(
        matches!(e, ControlError::NonFinite { field: "z_a", .. }),
        "{e}"
    );
    assert!(
        a.estimates().z_a.y.is_nan(),
        "the failed step kept the estimates"
    );
    // A failing state: the estimates stay as they were.
    a.set_estimates(Estimates::ZERO);
    let s = load::State {
        r_l: Vector3::new(0.0, 0.0, 2.0),
        ..state()
    };
    assert!(a.step(&s, &reference()).is_err());
    assert_eq!(*a.estimates(), Estimates::ZERO);
}

#[test]
fn bad_gains_bounds_and_periods_are_refused_by_name() {
    for (observer, name) in [
        (
            Observer {
                k_d: -1.0,
                ..OBSERVER
            },
            "k_d",
        ),
        (
            Observer {
                k_a: f64::NAN,
                ..OBSERVER
            },
            "k_a",
        ),
        (
            Observer {
                d_max: 0.0,
                ..OBSERVER
            },
            "d_max",
        ),
        (
            Observer {
                a_max: f64::INFINITY,
                ..OBSERVER
            },
            "a_max",
        ),
        (
            Observer {
                d_max: 1e-200,
                ..OBSERVER
            },
            "d_max",
        ),
    ] {
        let e = load::Controller::new(params(observer)).unwrap_err();
        assert_eq!(e.name(), name, "{e}");
    }
    let c = load::Controller::new(params(OBSERVER)).unwrap();
    for h in [0.0, -0.01, f64::NAN] {
        let e: ParamError = AdaptiveController::new(c, h).unwrap_err();
        assert_eq!(e.name(), "period");
    }
}

/// The quadrotor chain's flight command carries the same estimates as its full evaluation.
#[test]
fn load_quadrotor_steps_through_its_command_group() {
    let p = lq::Params {
        g: 9.81,
        m: 0.75,
        m_l: 0.15,
        rope_length: 1.0,
        k_r: 2.0,
        w_r: 15.0,
        k_w: 3.0,
        w_w: 1.0,
        k_b: 10.0,
        w_b: 3.0,
        k_yaw: 1.0,
        yaw: 0.0,
        k_omega: 25.0,
        w_omega: 0.5,
        inertia: [0.0053, 0.0049, 0.0098],
        law: PositionLaw::Bounded {
            k: 1.0,
            shaping: Shaping::C5,
        },
        observer: OBSERVER,
    };
    let c = lq::Controller::new(p).unwrap();
    let s = state();
    let qs = lq::State {
        p_l: s.p_l,
        v_l: s.v_l,
        r_l: s.r_l,
        omega_l: s.omega_l,
        rot: Matrix3::identity(),
        omega: Vector3::new(0.1, 0.0, -0.2),
    };
    let r = lq::Reference::setpoint(Vector3::new(0.0, 0.0, 2.0));
    let z0 = Estimates {
        z_d: Vector3::new(0.2, 0.1, 0.0),
        ..Estimates::ZERO
    };
    let full = c.control_with(&qs, &z0, &r).unwrap();
    for interface in Interface::ALL {
        let mut a = AdaptiveController::new(c, 0.004).unwrap();
        a.set_estimates(z0);
        let (cmd, estimate) = a.step(interface, &qs, &r).unwrap();
        let rel = |x: &Vector3<f64>, y: &Vector3<f64>| (x - y).norm() / (1.0 + y.norm());
        assert!(rel(&estimate.d_hat, &full.estimate.d_hat) < 1e-14);
        assert!(rel(&estimate.rate.z_a, &full.estimate.rate.z_a) < 1e-12);
        assert!((cmd.thrust() - full.thrust).abs() < 1e-12 * full.thrust);
        assert_eq!(*a.estimates(), z0.advanced(&estimate.rate, 0.004));
    }
}
