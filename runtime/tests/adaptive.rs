//! `AdaptiveController`: the command with the current observer states, then one Euler step of
//! them; typed errors for bad estimates, gains, bounds and periods, and nothing changed by a
//! failed step. A zero gain turns its estimate off: its bound is then not required (a zeroed
//! parameter struct, the idiomatic defaults in C, is accepted), and the commands are those of
//! `Observer::OFF` for that estimate, bit for bit, whatever the bound and the observer's state.

use nalgebra::{Matrix3, Vector3};
use slung_runtime::load_quadrotor::{self as lq, Interface};
use slung_runtime::{
    load, AdaptiveController, ControlError, Estimate, Estimates, Observer, ParamError, PositionLaw,
    Shaping,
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

fn lq_params(observer: Observer) -> lq::Params {
    lq::Params {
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
        observer,
    }
}

fn lq_state() -> lq::State {
    let s = state();
    lq::State {
        p_l: s.p_l,
        v_l: s.v_l,
        r_l: s.r_l,
        omega_l: s.omega_l,
        rot: Matrix3::identity(),
        omega: Vector3::new(0.1, 0.0, -0.2),
    }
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
    let c = lq::Controller::new(lq_params(OBSERVER)).unwrap();
    let qs = lq_state();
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

/// Bounds that a zero gain ignores: 0 (a zeroed struct), others valid and invalid.
const IGNORED: [f64; 6] = [0.0, -1.0, 0.5, 7.0, f64::NAN, f64::INFINITY];

/// Observer states that move the estimates when their gains are on.
const Z: Estimates = Estimates {
    z_d: Vector3::new(0.3, -0.1, 0.2),
    z_a: Vector3::new(0.0, 0.4, -0.1),
};

/// [`OBSERVER`] with the load estimate off (k_d = 0, bound `b`), and the same with
/// `Observer::OFF`'s gain and bound; likewise the rope estimate; and both off.
fn offs(b: f64) -> [(Observer, Observer); 3] {
    let off = Observer::OFF;
    [
        (
            Observer {
                k_d: 0.0,
                d_max: b,
                ..OBSERVER
            },
            Observer {
                k_d: off.k_d,
                d_max: off.d_max,
                ..OBSERVER
            },
        ),
        (
            Observer {
                k_a: 0.0,
                a_max: b,
                ..OBSERVER
            },
            Observer {
                k_a: off.k_a,
                a_max: off.a_max,
                ..OBSERVER
            },
        ),
        (
            Observer {
                k_d: 0.0,
                d_max: b,
                k_a: 0.0,
                a_max: b,
            },
            off,
        ),
    ]
}

/// z with the states of the estimates that `o` turns off set to zero.
fn without_off_states(o: &Observer, z: &Estimates) -> Estimates {
    let keep = |k: f64, v: Vector3<f64>| if k == 0.0 { Vector3::zeros() } else { v };
    Estimates {
        z_d: keep(o.k_d, z.z_d),
        z_a: keep(o.k_a, z.z_a),
    }
}

/// The estimates that `o` turns off are zero, and so are their states' rates.
fn assert_off(o: &Observer, e: &Estimate) {
    if o.k_d == 0.0 {
        assert_eq!(
            (e.d_hat, e.rate.z_d),
            (Vector3::zeros(), Vector3::zeros()),
            "{o:?}"
        );
    }
    if o.k_a == 0.0 {
        assert_eq!(
            (e.a_hat, e.rate.z_a),
            (Vector3::zeros(), Vector3::zeros()),
            "{o:?}"
        );
    }
}

#[test]
fn a_zeroed_observer_is_accepted_and_a_bound_is_required_only_with_its_gain() {
    let zeroed = Observer {
        k_d: 0.0,
        d_max: 0.0,
        k_a: 0.0,
        a_max: 0.0,
    };
    load::Controller::new(params(zeroed)).unwrap();
    lq::Controller::new(lq_params(zeroed)).unwrap();
    for b in IGNORED {
        for (o, _) in offs(b) {
            load::Controller::new(params(o)).unwrap_or_else(|e| panic!("{o:?}: {e}"));
            lq::Controller::new(lq_params(o)).unwrap_or_else(|e| panic!("{o:?}: {e}"));
        }
    }
    // With its gain on, a bound is checked as before.
    for (o, name, value) in [
        (
            Observer {
                d_max: 0.0,
                k_a: 0.0,
                ..OBSERVER
            },
            "d_max",
            "0",
        ),
        (
            Observer {
                a_max: f64::NAN,
                k_d: 0.0,
                ..OBSERVER
            },
            "a_max",
            "NaN",
        ),
    ] {
        let message = format!("invalid parameter `{name}` = {value}: must be finite and > 0");
        let e = load::Controller::new(params(o)).unwrap_err();
        assert_eq!((e.name(), e.to_string()), (name, message.clone()));
        let e = lq::Controller::new(lq_params(o)).unwrap_err();
        assert_eq!((e.name(), e.to_string()), (name, message));
    }
}

#[test]
fn a_zero_gain_gives_the_commands_of_observer_off_for_that_estimate_load() {
    let (s, r) = (state(), reference());
    let with_on = load::Controller::new(params(OBSERVER))
        .unwrap()
        .control_with(&s, &Z, &r)
        .unwrap();
    for b in IGNORED {
        for (zero, off) in offs(b) {
            let c = load::Controller::new(params(zero)).unwrap();
            let want = load::Controller::new(params(off))
                .unwrap()
                .control_with(&s, &without_off_states(&zero, &Z), &r)
                .unwrap();
            let got = c.control_with(&s, &Z, &r).unwrap();
            assert_eq!(got, want, "{zero:?}");
            assert_ne!(got, with_on, "{zero:?}: the estimate matters here");
            assert_off(&zero, &got.estimate);
        }
        // Both off: the thesis's chain, as `control` gives it without estimates.
        let [.., (both, _)] = offs(b);
        let c = load::Controller::new(params(both)).unwrap();
        let plain = load::Controller::new(params(Observer::OFF)).unwrap();
        assert_eq!(
            c.control_with(&s, &Z, &r).unwrap(),
            plain.control(&s, &r).unwrap()
        );
    }
}

#[test]
fn a_zero_gain_gives_the_commands_of_observer_off_for_that_estimate_load_quadrotor() {
    let (s, r) = (
        lq_state(),
        lq::Reference::setpoint(Vector3::new(0.0, 0.0, 2.0)),
    );
    let with_on = lq::Controller::new(lq_params(OBSERVER))
        .unwrap()
        .control_with(&s, &Z, &r)
        .unwrap();
    for b in IGNORED {
        for (zero, off) in offs(b) {
            let c = lq::Controller::new(lq_params(zero)).unwrap();
            let o = lq::Controller::new(lq_params(off)).unwrap();
            let z_off = without_off_states(&zero, &Z);
            let got = c.control_with(&s, &Z, &r).unwrap();
            assert_eq!(got, o.control_with(&s, &z_off, &r).unwrap(), "{zero:?}");
            assert_ne!(got, with_on, "{zero:?}: the estimate matters here");
            assert_off(&zero, &got.estimate);
            for interface in Interface::ALL {
                assert_eq!(
                    c.command_with(interface, &s, &Z, &r).unwrap(),
                    o.command_with(interface, &s, &z_off, &r).unwrap(),
                    "{zero:?} {interface:?}"
                );
            }
        }
    }
}
