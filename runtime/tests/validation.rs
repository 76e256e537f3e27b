//! The typed controllers refuse bad parameters and states with typed errors naming the cause,
//! report a slack rope, and never return a non-finite command.

use nalgebra::{Matrix3, Vector2, Vector3};
use slung_runtime::{load, quad2d, quad3d, ControlError, PositionLaw, Shaping};

fn load_params(law: PositionLaw) -> load::Params {
    load::Params {
        observer: slung_runtime::Observer::OFF,
        g: 9.81,
        m: 1.0,
        m_l: 0.3,
        rope_length: 1.2,
        k_r: 2.0,
        w_r: 1.5,
        k_w: 3.0,
        w_w: 0.8,
        law,
    }
}

const BOUNDED: PositionLaw = PositionLaw::Bounded {
    k: 1.0,
    shaping: Shaping::C3,
};

fn hover() -> load::State {
    load::State {
        p_l: Vector3::new(0.1, -0.2, 0.3),
        v_l: Vector3::zeros(),
        r_l: Vector3::z(),
        omega_l: Vector3::new(0.2, -0.1, 0.0),
    }
}

#[test]
fn parameters_are_validated_by_name() {
    let cases = [
        (
            load::Params {
                m: 0.0,
                ..load_params(BOUNDED)
            },
            "m",
        ),
        (
            load::Params {
                m_l: -1.0,
                ..load_params(BOUNDED)
            },
            "m_l",
        ),
        (
            load::Params {
                rope_length: f64::NAN,
                ..load_params(BOUNDED)
            },
            "L",
        ),
        (
            load::Params {
                k_r: 0.0,
                ..load_params(BOUNDED)
            },
            "k_r",
        ),
        (
            load::Params {
                w_r: -2.0,
                ..load_params(BOUNDED)
            },
            "w_r",
        ),
        (
            load::Params {
                k_w: 0.0,
                ..load_params(BOUNDED)
            },
            "k_w",
        ),
        (
            load::Params {
                w_w: 0.0,
                ..load_params(BOUNDED)
            },
            "w_w",
        ),
        (
            load_params(PositionLaw::Bounded {
                k: 0.0,
                shaping: Shaping::Thesis,
            }),
            "k",
        ),
        (load_params(PositionLaw::Linear { k1: -1.0, k2: 1.0 }), "k1"),
        (load_params(PositionLaw::Linear { k1: 1.0, k2: 0.0 }), "k2"),
        // 4k₁ > k₂² fails.
        (load_params(PositionLaw::Linear { k1: 1.0, k2: 2.5 }), "k2"),
    ];
    for (p, name) in cases {
        let e = load::Controller::new(p).unwrap_err();
        assert_eq!(e.name(), name, "{e}");
        assert!(e.to_string().contains(name));
    }
    assert!(load::Controller::new(load_params(PositionLaw::Linear { k1: 1.0, k2: 1.9 })).is_ok());
    let q = quad3d::Params {
        g: 9.81,
        k_r: 2.0,
        w: 0.0,
        yaw_rate: 0.0,
        law: BOUNDED,
    };
    assert_eq!(quad3d::Controller::new(q).unwrap_err().name(), "w");
    let q = quad2d::Params {
        g: 9.81,
        k_r: -2.0,
        w: 1.0,
        law: BOUNDED,
    };
    assert_eq!(quad2d::Controller::new(q).unwrap_err().name(), "k_r");
}

#[test]
fn bad_load_states_give_typed_errors() {
    let c = load::Controller::new(load_params(BOUNDED)).unwrap();
    let r = load::Reference::setpoint(Vector3::zeros());
    let nan = load::State {
        v_l: Vector3::new(0.0, f64::NAN, 0.0),
        ..hover()
    };
    assert!(matches!(
        c.control(&nan, &r),
        Err(ControlError::NonFinite { field: "v_l", .. })
    ));
    let long = load::State {
        r_l: Vector3::new(0.0, 0.0, 1.01),
        ..hover()
    };
    assert!(matches!(
        c.control(&long, &r),
        Err(ControlError::NotUnit { field: "r_l", .. })
    ));
    let spin = load::State {
        omega_l: Vector3::new(0.0, 0.0, 0.5),
        ..hover()
    };
    assert!(matches!(
        c.control(&spin, &r),
        Err(ControlError::NotPerpendicular { .. })
    ));
    let mut bad_ref = r;
    bad_ref.jet[3].x = f64::INFINITY;
    assert!(matches!(
        c.control(&hover(), &bad_ref),
        Err(ControlError::NonFinite { .. })
    ));
}

/// Free fall: the reference accelerates at −g e₃ with zero errors, so U_l = 0 and r* is undefined.
#[test]
fn free_fall_is_a_singular_force() {
    let c = load::Controller::new(load_params(BOUNDED)).unwrap();
    let s = load::State {
        p_l: Vector3::zeros(),
        v_l: Vector3::zeros(),
        r_l: Vector3::z(),
        omega_l: Vector3::zeros(),
    };
    let mut r = load::Reference::setpoint(Vector3::zeros());
    r.jet[2] = Vector3::new(0.0, 0.0, -9.81);
    match c.control(&s, &r) {
        Err(ControlError::SingularForce {
            field: "U_l", norm, ..
        }) => assert!(norm < 1e-3),
        other => panic!("expected a singular force, got {other:?}"),
    }
}

/// A rope direction pointing down while the load should be held up: T_l < 0 is reported.
#[test]
fn negative_tension_is_reported_as_slack() {
    let c = load::Controller::new(load_params(BOUNDED)).unwrap();
    let s = load::State {
        r_l: -Vector3::z(),
        ..hover()
    };
    let cmd = c
        .control(&s, &load::Reference::setpoint(Vector3::zeros()))
        .unwrap();
    assert!(cmd.tension < 0.0);
    assert!(cmd.slack);
    let cmd = c
        .control(&hover(), &load::Reference::setpoint(Vector3::zeros()))
        .unwrap();
    assert!(cmd.tension > 0.0 && !cmd.slack);
}

#[test]
fn bad_rotations_are_refused() {
    let c = quad3d::Controller::new(quad3d::Params {
        g: 9.81,
        k_r: 2.0,
        w: 1.5,
        yaw_rate: 0.0,
        law: BOUNDED,
    })
    .unwrap();
    let r = quad3d::Reference::setpoint(Vector3::zeros());
    let scaled = quad3d::State {
        p: Vector3::zeros(),
        v: Vector3::zeros(),
        rot: Matrix3::identity() * 1.1,
    };
    assert!(matches!(
        c.control(&scaled, &r),
        Err(ControlError::NotRotation { .. })
    ));
    let mirrored = quad3d::State {
        rot: Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0)),
        ..scaled
    };
    assert!(
        matches!(c.control(&mirrored, &r), Err(ControlError::NotRotation { det, .. }) if det < 0.0)
    );
    let ok = quad3d::State {
        rot: Matrix3::identity(),
        ..scaled
    };
    let cmd = c.control(&ok, &r).unwrap();
    assert!((cmd.thrust - 9.81).abs() < 1e-12);
}

#[test]
fn quad2d_rejects_non_finite_angles() {
    let c = quad2d::Controller::new(quad2d::Params {
        g: 9.81,
        k_r: 2.0,
        w: 1.5,
        law: BOUNDED,
    })
    .unwrap();
    let s = quad2d::State {
        p: Vector2::zeros(),
        v: Vector2::zeros(),
        theta: f64::NAN,
    };
    let r = quad2d::Reference::setpoint(Vector2::zeros());
    assert!(matches!(
        c.control(&s, &r),
        Err(ControlError::NonFinite { field: "theta", .. })
    ));
}

/// Huge but finite states either give a finite command or a typed error, never NaN.
#[test]
fn huge_states_never_give_a_non_finite_command() {
    let c = load::Controller::new(load_params(PositionLaw::Linear { k1: 1.0, k2: 1.5 })).unwrap();
    for scale in [1e3, 1e50, 1e150, 1e300] {
        let s = load::State {
            p_l: Vector3::new(scale, -scale, scale),
            v_l: Vector3::new(scale, 0.0, 0.0),
            ..hover()
        };
        match c.control(&s, &load::Reference::setpoint(Vector3::zeros())) {
            Ok(cmd) => {
                assert!(cmd
                    .tau
                    .iter()
                    .chain(cmd.vehicle_force.iter())
                    .all(|x| x.is_finite()));
                assert!(cmd.lyapunov.is_finite());
                #[cfg(feature = "verification")]
                assert!(cmd.lyapunov_dot.is_finite());
            }
            Err(e) => assert!(matches!(e, ControlError::NonFiniteOutput { .. }), "{e}"),
        }
    }
}

fn quadrotor_params(law: PositionLaw) -> slung_runtime::load_quadrotor::Params {
    slung_runtime::load_quadrotor::Params {
        observer: slung_runtime::Observer::OFF,
        g: 9.81,
        m: 0.75,
        m_l: 0.15,
        rope_length: 1.0,
        k_r: 2.0,
        w_r: 1.5,
        k_w: 3.0,
        w_w: 0.8,
        k_b: 2.0,
        w_b: 1.0,
        k_yaw: 1.0,
        yaw: 0.0,
        k_omega: 10.0,
        w_omega: 0.5,
        inertia: [0.0053, 0.0049, 0.0098],
        law,
    }
}

/// The load below a quadrotor (both interfaces): bad parameters and states by name, a system
/// without the requested instance says so, and a valid state gives the generated command.
#[test]
fn load_quadrotor_is_validated_like_the_others() {
    use slung_runtime::load_quadrotor as lq;
    let smooth = PositionLaw::Bounded {
        k: 1.0,
        shaping: Shaping::Smooth,
    };
    let bad = lq::Params {
        k_b: -1.0,
        ..quadrotor_params(smooth)
    };
    assert_eq!(lq::Controller::new(bad).unwrap_err().name(), "k_b");
    let flat = lq::Params {
        inertia: [0.0053, 0.0, 0.0098],
        ..quadrotor_params(smooth)
    };
    assert_eq!(lq::Controller::new(flat).unwrap_err().name(), "J2");
    let missing = lq::Controller::new(quadrotor_params(BOUNDED)).unwrap_err();
    assert!(
        matches!(missing, slung_runtime::ParamError::NoInstance { .. }),
        "{missing}"
    );
    let c = lq::Controller::new(quadrotor_params(smooth)).unwrap();
    let state = lq::State {
        p_l: Vector3::new(0.2, 0.0, 0.0),
        v_l: Vector3::zeros(),
        r_l: Vector3::z(),
        omega_l: Vector3::zeros(),
        rot: Matrix3::identity(),
        omega: Vector3::new(0.1, -0.2, 0.3),
    };
    let reference = lq::Reference::setpoint(Vector3::zeros());
    let cmd = c.control(&state, &reference).unwrap();
    let o = c.evaluate(&state, &slung_runtime::Estimates::ZERO, &reference);
    assert_eq!(cmd.thrust, o.thrust);
    assert_eq!(cmd.body_rates, Vector3::from(o.body_rates));
    assert_eq!(cmd.torque, Vector3::from(o.torque));
    assert!(!cmd.slack);
    #[cfg(feature = "verification")]
    {
        assert!(cmd.lyapunov_dot_formula <= 0.0);
        assert!(cmd.lyapunov_torque_dot_formula <= cmd.lyapunov_dot_formula);
    }
    let spinning = lq::State {
        omega: Vector3::new(0.0, f64::INFINITY, 0.0),
        ..state
    };
    assert!(matches!(
        c.control(&spinning, &reference),
        Err(ControlError::NonFinite { field: "Omega", .. })
    ));
    let nan = lq::State {
        v_l: Vector3::new(f64::NAN, 0.0, 0.0),
        ..state
    };
    assert!(matches!(
        c.control(&nan, &reference),
        Err(ControlError::NonFinite { field: "v_l", .. })
    ));
    let skewed = lq::State {
        rot: Matrix3::identity() * 1.1,
        ..state
    };
    assert!(matches!(
        c.control(&skewed, &reference),
        Err(ControlError::NotRotation { .. })
    ));
    // Free fall of the load (U_l = 0): a typed error, not a NaN command.
    let falling = lq::Reference {
        jet: [
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::new(0.0, 0.0, -9.81),
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::zeros(),
        ],
    };
    let at_rest = lq::State {
        p_l: Vector3::zeros(),
        ..state
    };
    assert!(matches!(
        c.control(&at_rest, &falling),
        Err(ControlError::SingularForce { .. })
    ));
}
