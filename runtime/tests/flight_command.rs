//! `load_quadrotor`'s lean flight command (`Controller::command`, one generated command group)
//! against the full `control`: the same thrust, body rates and torque on random states of
//! every instance, the same typed errors on bad inputs, and never a NaN command.

use nalgebra::{Matrix3, Rotation3, Vector3};
use slung_runtime::load_quadrotor::{self as lq, FlightCommand, Interface};
use slung_runtime::{ControlError, PositionLaw, Shaping};

/// A small deterministic generator (xorshift64*): the test needs no more.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn vec3(&mut self, r: f64) -> Vector3<f64> {
        Vector3::new(
            self.uniform(-r, r),
            self.uniform(-r, r),
            self.uniform(-r, r),
        )
    }
}

fn params(law: PositionLaw) -> lq::Params {
    lq::Params {
        observer: slung_runtime::Observer::OFF,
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
        yaw: 0.3,
        k_omega: 25.0,
        w_omega: 0.5,
        inertia: [0.0053, 0.0049, 0.0098],
        law,
    }
}

/// Every generated instance of `load_quadrotor`.
fn controllers() -> Vec<lq::Controller> {
    let laws = [
        PositionLaw::Linear { k1: 1.0, k2: 1.2 },
        PositionLaw::Bounded {
            k: 1.0,
            shaping: Shaping::Smooth,
        },
        PositionLaw::Bounded {
            k: 1.0,
            shaping: Shaping::C5,
        },
    ];
    laws.into_iter()
        .map(|law| lq::Controller::new(params(law)).unwrap())
        .collect()
}

/// A rope near the vertical with ω_l ⊥ r_l, a tilted vehicle, a moving reference.
fn random_input(rng: &mut Rng) -> (lq::State, lq::Reference) {
    let r_l = (Vector3::z() + rng.vec3(0.4)).normalize();
    let w = rng.vec3(1.0);
    let state = lq::State {
        p_l: rng.vec3(2.0),
        v_l: rng.vec3(1.0),
        r_l,
        omega_l: w - r_l * r_l.dot(&w),
        rot: Rotation3::from_scaled_axis(rng.vec3(0.5)).into_inner(),
        omega: rng.vec3(2.0),
    };
    let mut reference = lq::Reference::setpoint(rng.vec3(1.0));
    for d in reference.jet.iter_mut().skip(1) {
        *d = rng.vec3(0.3);
    }
    (state, reference)
}

fn vector_of(c: &FlightCommand) -> Vector3<f64> {
    match *c {
        FlightCommand::Rates { body_rates, .. } => body_rates,
        FlightCommand::Torque { torque, .. } => torque,
    }
}

#[test]
fn flight_command_equals_control_on_random_states() {
    let mut rng = Rng(0x5eed_1234_abcd_ef01);
    let mut worst: f64 = 0.0;
    let mut compared = 0;
    for c in controllers() {
        for _ in 0..200 {
            let (s, r) = random_input(&mut rng);
            let Ok(full) = c.control(&s, &r) else {
                continue;
            };
            for interface in Interface::ALL {
                let lean = c.command(interface, &s, &r).unwrap();
                assert_eq!(lean.interface(), interface);
                let expected = match interface {
                    Interface::Rates => full.body_rates,
                    Interface::Torque => full.torque,
                };
                let scale = 1.0 + expected.amax().max(full.thrust.abs());
                let err = (vector_of(&lean) - expected)
                    .amax()
                    .max((lean.thrust() - full.thrust).abs())
                    / scale;
                worst = worst.max(err);
                compared += 1;
            }
        }
    }
    println!("flight command vs control: {compared} commands, max rel. error {worst:.2e}");
    assert!(compared > 1000, "only {compared} commands compared");
    assert!(worst <= 1e-12, "{worst:e}");
}

/// An error as text: the errors carry the offending value, and NaN ≠ NaN.
fn same(e: &ControlError) -> String {
    format!("{e:?}")
}

#[test]
fn flight_command_refuses_what_control_refuses() {
    let c = &controllers()[2];
    let mut rng = Rng(7);
    let (state, reference) = random_input(&mut rng);
    let bad_states = [
        lq::State {
            v_l: Vector3::new(f64::NAN, 0.0, 0.0),
            ..state
        },
        lq::State {
            omega: Vector3::new(0.0, f64::INFINITY, 0.0),
            ..state
        },
        lq::State {
            r_l: state.r_l * 1.1,
            ..state
        },
        lq::State {
            rot: Matrix3::identity() * 1.1,
            ..state
        },
    ];
    for s in &bad_states {
        for interface in Interface::ALL {
            let full = c.control(s, &reference).unwrap_err();
            let lean = c.command(interface, s, &reference).unwrap_err();
            assert_eq!(same(&lean), same(&full), "{interface}");
        }
    }
    let mut nan_reference = reference;
    nan_reference.jet[4].y = f64::NAN;
    for interface in Interface::ALL {
        assert_eq!(
            same(&c.command(interface, &state, &nan_reference).unwrap_err()),
            same(&c.control(&state, &nan_reference).unwrap_err())
        );
    }
}

/// Free fall of the load (U_l = 0, and with it U*): `control` and the lean command both name
/// the singular force, and so they do just above zero (inside the tolerance), where the
/// command is still finite.
#[test]
fn flight_command_refuses_a_singular_force() {
    let falling = lq::Reference {
        jet: core::array::from_fn(|k| {
            if k == 2 {
                Vector3::new(0.0, 0.0, -9.81)
            } else {
                Vector3::zeros()
            }
        }),
    };
    let at_rest = lq::State {
        p_l: Vector3::zeros(),
        v_l: Vector3::zeros(),
        r_l: Vector3::z(),
        omega_l: Vector3::zeros(),
        rot: Matrix3::identity(),
        omega: Vector3::new(0.1, -0.2, 0.3),
    };
    for c in controllers() {
        assert!(matches!(
            c.control(&at_rest, &falling),
            Err(ControlError::SingularForce { .. })
        ));
        for interface in Interface::ALL {
            let e = c.command(interface, &at_rest, &falling).unwrap_err();
            assert!(
                matches!(e, ControlError::SingularForce { .. }),
                "{interface}: {e}"
            );
        }
        let mut nearly = falling;
        nearly.jet[2].z = -9.81 + 1e-4;
        assert!(matches!(
            c.control(&at_rest, &nearly),
            Err(ControlError::SingularForce { .. })
        ));
        for interface in Interface::ALL {
            let e = c.command(interface, &at_rest, &nearly).unwrap_err();
            assert!(
                matches!(e, ControlError::SingularForce { .. }),
                "{interface}: {e}"
            );
        }
    }
}
