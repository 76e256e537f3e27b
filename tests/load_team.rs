//! One load on N ropes below N vehicles (`derivations/load_team.rs`), every instance
//! of N = 2, 3, 4, on random states with random (different) vehicle masses, rope lengths,
//! shares and spread:
//! - the generated V̇ (along the true loop with the load's d and the ropes' a_i) equals the
//!   closed form W_pv − Σ w_r k_r‖r_i × r_i*‖² − Σ w_w k_w‖r_i × (ω_i − ω_i*)‖² plus the
//!   estimates' error terms, and the closed form is ≤ 0 where d = d̂, a_i = â_i;
//! - the tension realization: the vehicle forces U_i put into the coupled equations of N
//!   vehicles and a load on rigid ropes (solved here with nalgebra, independently of the
//!   chain) give back the designed tensions T_i*, the load acceleration a* and the ropes'
//!   ω̇_i = r_i × (τ_i − â_i);
//! - quadrotors (rates and torque interfaces): V̇ of V + Σ w_b(1 − b₃,i·b₃,i*) along the true loop
//!   in which every vehicle thrusts along its own b₃,i (Ṙ_i = R_i S(Ω_i*)) equals
//!   W − Σ w_b k_b‖b₃,i × b₃,i*‖² (+ the error terms), and V̇₃ of V₃ = V + ½w_Ω Σ‖ω_i − ω_i*‖² along
//!   Ṙ_i = R_i S(Ω_i), Ω̇_i = ω̇_des,i equals that − w_Ω k_Ω Σ‖ω_i − ω_i*‖², each ≤ 0 where the
//!   estimates are right, with every vehicle's thrust axis within 0.4 rad of its b₃,i*;
//! - the typed controllers (`slung_runtime::load_team::n*`): each interface's command is the
//!   generated evaluation's, and a NaN state, a rope that is not unit, a rotation that is not
//!   one and a load in free fall are typed errors; a rope with no designed tension is reported
//!   slack;
//! - hover: at rest on the reference with r_i = r_i*, each vehicle's force (and a quadrotor's
//!   thrust, its axis along it) is its weight plus its rope's tension, the tensions carry the
//!   load's weight, and the load does not accelerate.

use nalgebra::{Matrix3, Vector3};
use slung_testkit::rotation::{aligned, mat_mul, small_rotation};
use slung_testkit::{rel_err, MaxErr, Rng};

const STATES: usize = 1000;

fn vec3(rng: &mut Rng, s: f64) -> [f64; 3] {
    [rng.uniform(-s, s), rng.uniform(-s, s), rng.uniform(-s, s)]
}

fn v(a: [f64; 3]) -> Vector3<f64> {
    Vector3::from(a)
}

/// A unit vector within ~35° of up, and a rate ⊥ to it.
fn rope(rng: &mut Rng) -> ([f64; 3], [f64; 3]) {
    let r = v([rng.uniform(-0.7, 0.7), rng.uniform(-0.7, 0.7), 1.0]).normalize();
    let w = v(vec3(rng, 1.0));
    (r.into(), (w - w.dot(&r) * r).into())
}

/// What the coupled equations of the N vehicles on rigid ropes give for forces U_i: the load's
/// acceleration and each rope's tension (N) and ω̇_i, with the load pushed by m_l d.
struct Realized {
    load_acceleration: Vector3<f64>,
    tension: Vec<f64>,
    omega_dot: Vec<Vector3<f64>>,
}

/// (m_l I + Σ m_i r_i r_iᵀ) v̇_l = Σ r_i r_iᵀ(U_i − m_i g e₃) + Σ m_i L_i‖ṙ_i‖² r_i − m_l g e₃ + m_l d,
/// T_i = r_i·(U_i − m_i g e₃ − m_i v̇_l) + m_i L_i‖ṙ_i‖², ω̇_i = r_i × (U_i − m_i g e₃ − m_i v̇_l)/(m_i L_i).
#[allow(clippy::too_many_arguments)]
fn realize(
    g: f64,
    m_l: f64,
    m: &[f64],
    length: &[f64],
    r: &[[f64; 3]],
    omega: &[[f64; 3]],
    force: &[[f64; 3]],
    d: [f64; 3],
) -> Realized {
    let e3 = Vector3::z();
    let mut mass = Matrix3::identity() * m_l;
    let mut rhs = m_l * (v(d) - g * e3);
    for i in 0..m.len() {
        let (ri, rdot) = (v(r[i]), v(omega[i]).cross(&v(r[i])));
        mass += m[i] * ri * ri.transpose();
        rhs += ri * ri.dot(&(v(force[i]) - m[i] * g * e3))
            + m[i] * length[i] * rdot.norm_squared() * ri;
    }
    let a = mass
        .lu()
        .solve(&rhs)
        .expect("the mass matrix is positive definite");
    let mut tension = Vec::new();
    let mut omega_dot = Vec::new();
    for i in 0..m.len() {
        let (ri, rdot) = (v(r[i]), v(omega[i]).cross(&v(r[i])));
        let pull = v(force[i]) - m[i] * g * e3 - m[i] * a;
        tension.push(ri.dot(&pull) + m[i] * length[i] * rdot.norm_squared());
        omega_dot.push(ri.cross(&pull) / (m[i] * length[i]));
    }
    Realized {
        load_acceleration: a,
        tension,
        omega_dot,
    }
}

macro_rules! team_tests {
    ($module:ident, $typed:ident, $n:expr, $seed:expr) => {
        mod $module {
            use super::*;
            use slung_generated::$module as team;

            const N: usize = $n;

            fn params(rng: &mut Rng) -> team::AnyParams<f64> {
                team::AnyParams {
                    g: 9.81,
                    m: core::array::from_fn(|_| rng.uniform(0.5, 2.0)),
                    m_l: rng.uniform(0.3, 2.0),
                    rope_length: core::array::from_fn(|_| rng.uniform(0.5, 2.0)),
                    share: core::array::from_fn(|_| rng.uniform(0.5, 1.5)),
                    spread: rng.uniform(0.0, 3.0),
                    spread_yaw: rng.uniform(-3.0, 3.0),
                    k_r: rng.uniform(0.5, 3.0),
                    w_r: rng.uniform(0.5, 3.0),
                    k_w: rng.uniform(0.5, 3.0),
                    w_w: rng.uniform(0.5, 3.0),
                    k_d: rng.uniform(0.0, 5.0),
                    d_max: rng.uniform(0.5, 3.0),
                    k_a: rng.uniform(0.0, 5.0),
                    a_max: rng.uniform(0.5, 3.0),
                    k1: rng.uniform(0.5, 2.0),
                    k2: rng.uniform(1.0, 1.4),
                    k: rng.uniform(0.5, 2.0),
                    k_b: rng.uniform(0.5, 3.0),
                    w_b: rng.uniform(0.5, 3.0),
                    k_yaw: rng.uniform(0.0, 2.0),
                    yaw: rng.uniform(-3.0, 3.0),
                    k_omega: rng.uniform(0.5, 20.0),
                    w_omega: rng.uniform(0.1, 3.0),
                    j1: rng.uniform(0.002, 0.02),
                    j2: rng.uniform(0.002, 0.02),
                    j3: rng.uniform(0.004, 0.04),
                }
            }

            /// The typed controller's parameters of the generated ones, with a law and observers.
            fn typed_params(
                g: &team::AnyParams<f64>,
                law: slung_runtime::PositionLaw,
                observer: slung_runtime::Observer,
            ) -> slung_runtime::load_team::$typed::Params {
                slung_runtime::load_team::$typed::Params {
                    g: g.g,
                    m: g.m,
                    m_l: g.m_l,
                    rope_length: g.rope_length,
                    share: g.share,
                    spread: g.spread,
                    spread_yaw: g.spread_yaw,
                    k_r: g.k_r,
                    w_r: g.w_r,
                    k_w: g.k_w,
                    w_w: g.w_w,
                    k_b: g.k_b,
                    w_b: g.w_b,
                    k_yaw: g.k_yaw,
                    yaw: g.yaw,
                    k_omega: g.k_omega,
                    w_omega: g.w_omega,
                    inertia: [g.j1, g.j2, g.j3],
                    law,
                    observer,
                }
            }

            type Jet = [[f64; 3]; team::P_STAR_ORDER + 1];

            fn sample(rng: &mut Rng) -> (team::AnyParams<f64>, team::State<f64>, Jet) {
                let p = params(rng);
                let within = |rng: &mut Rng, bound: f64| vec3(rng, bound / 3f64.sqrt());
                let mut s = team::State {
                    p_l: vec3(rng, 1.0),
                    v_l: vec3(rng, 1.0),
                    xi_d: vec3(rng, 2.0 * p.d_max),
                    d: within(rng, p.d_max),
                    ..Default::default()
                };
                for i in 0..N {
                    (s.r[i], s.omega[i]) = rope(rng);
                    s.xi_a[i] = vec3(rng, 2.0 * p.a_max);
                    s.a[i] = within(rng, p.a_max);
                }
                let jet = core::array::from_fn(|k| vec3(rng, if k == 0 { 1.0 } else { 0.5 }));
                // Each thrust axis near the direction b₃,i* = U_i/‖U_i‖ (U_i does not depend
                // on R), any heading, body rates up to 2 rad/s (tests/load_quadrotor.rs).
                let force =
                    team::verification::eval(team::Instance::ALL[0], &p, &s, &jet).vehicle_force;
                for (i, u) in force.iter().enumerate() {
                    let n = v(*u).norm();
                    let (c, sn) = rng.uniform(-3.0, 3.0).sin_cos();
                    let yaw = [c, -sn, 0.0, sn, c, 0.0, 0.0, 0.0, 1.0];
                    let tilt = small_rotation(rng, 0.4);
                    s.rot[i] = mat_mul(&aligned(u.map(|x| x / n)), &mat_mul(&yaw, &tilt));
                    s.omega_body[i] = vec3(rng, 2.0);
                }
                (p, s, jet)
            }

            /// dt(V) = closed form ≤ 0 on random states of every instance, for the pair that
            /// `pick` reads.
            fn identity_on_random_states(
                seed: u64,
                what: &str,
                pick: fn(&team::verification::Outputs<f64>) -> (f64, f64),
            ) {
                for inst in team::Instance::ALL {
                    let mut rng = Rng::new(seed + inst as u64);
                    let name = format!("{}::{}", stringify!($module), inst.name());
                    let mut identity = MaxErr::new(format!("{name}: {what} = closed form"), 1e-9);
                    let mut sign = MaxErr::new(format!("{name}: closed form ≤ 0"), 0.0);
                    for _ in 0..STATES {
                        let (p, s, j) = sample(&mut rng);
                        let o = team::verification::eval(inst, &p, &s, &j);
                        let (dv, formula) = pick(&o);
                        identity.add(rel_err(dv, formula, 1.0), || format!("{s:?}"));
                        let exact = team::State {
                            d: o.d_hat,
                            a: o.a_hat,
                            ..s
                        };
                        let (_, w) = pick(&team::verification::eval(inst, &p, &exact, &j));
                        sign.add(w.max(0.0), || format!("{exact:?}"));
                    }
                    identity.check();
                    sign.check();
                }
            }

            #[test]
            fn lyapunov_identity_on_random_states() {
                identity_on_random_states($seed, "dt(V)", |o| {
                    (o.lyapunov_dot, o.lyapunov_dot_formula)
                });
            }

            #[test]
            fn rates_lyapunov_identity_on_random_states() {
                identity_on_random_states($seed + 10, "dt(V₂)", |o| {
                    (o.lyapunov_rates_dot, o.lyapunov_rates_dot_formula)
                });
            }

            #[test]
            fn torque_lyapunov_identity_on_random_states() {
                identity_on_random_states($seed + 20, "dt(V₃)", |o| {
                    (o.lyapunov_torque_dot, o.lyapunov_torque_dot_formula)
                });
            }

            #[test]
            fn the_coupled_tensions_are_the_designed_ones() {
                for inst in team::Instance::ALL {
                    let mut rng = Rng::new($seed + 100 + inst as u64);
                    let name = format!("{}::{}", stringify!($module), inst.name());
                    let mut tension = MaxErr::new(format!("{name}: T_i = T_i*"), 1e-12);
                    let mut load = MaxErr::new(format!("{name}: v̇_l = a*"), 1e-12);
                    let mut rope = MaxErr::new(format!("{name}: ω̇_i = r_i × (τ_i − â_i)"), 1e-12);
                    for _ in 0..STATES {
                        let (p, s, j) = sample(&mut rng);
                        let o = team::verification::eval(inst, &p, &s, &j);
                        // The plant's load disturbance is the estimate (the model's d = d̂).
                        let got = realize(
                            p.g,
                            p.m_l,
                            &p.m,
                            &p.rope_length,
                            &s.r,
                            &s.omega,
                            &o.vehicle_force,
                            o.d_hat,
                        );
                        let scale = o.tension.iter().fold(1.0f64, |a, t| a.max(t.abs()));
                        for i in 0..N {
                            tension.add((got.tension[i] - o.tension[i]).abs() / scale, || {
                                format!("rope {i}: {s:?}")
                            });
                            let want = v(s.r[i]).cross(&(v(o.tau[i]) - v(o.a_hat[i])));
                            rope.add(
                                (got.omega_dot[i] - want).norm() / want.norm().max(1.0),
                                || format!("rope {i}"),
                            );
                        }
                        let want = v(o.acceleration_star);
                        load.add(
                            (got.load_acceleration - want).norm() / want.norm().max(1.0),
                            || format!("{s:?}"),
                        );
                    }
                    tension.check();
                    load.check();
                    rope.check();
                }
            }

            #[test]
            fn the_typed_controller_commands_what_the_chain_computes() {
                use slung_runtime::load_team::{$typed as typed, Interface};
                use slung_runtime::{ControlError, Observer, PositionLaw, Shaping};
                let mut rng = Rng::new($seed + 300);
                for law in [
                    PositionLaw::Linear { k1: 1.1, k2: 1.2 },
                    PositionLaw::Bounded {
                        k: 1.3,
                        shaping: Shaping::C5,
                    },
                ] {
                    for observer in [Observer::OFF, Observer::DEFAULT] {
                        let (g, s, j) = sample(&mut rng);
                        let params = typed_params(&g, law, observer);
                        let c = typed::Controller::new(params).unwrap();
                        let state = typed::State {
                            p_l: v(s.p_l),
                            v_l: v(s.v_l),
                            r: s.r.map(v),
                            omega: s.omega.map(v),
                            rot: s.rot.map(|m| Matrix3::from_row_slice(&m)),
                            omega_body: s.omega_body.map(v),
                        };
                        let z = typed::Estimates {
                            z_d: v(vec3(&mut rng, 0.5)),
                            z_a: core::array::from_fn(|_| v(vec3(&mut rng, 0.5))),
                        };
                        let reference = typed::Reference { jet: j.map(v) };
                        // The generated evaluation at the ξ the observers' states give.
                        let o = observer.effective();
                        let mut gs = s;
                        gs.d = [0.0; 3];
                        gs.a = [[0.0; 3]; N];
                        let tame = |z: Vector3<f64>, rate: Vector3<f64>, k: f64| -> [f64; 3] {
                            if k == 0.0 {
                                [0.0; 3]
                            } else {
                                (z + rate * k).into()
                            }
                        };
                        gs.xi_d = tame(z.z_d, v(s.v_l), o.k_d);
                        for i in 0..N {
                            gs.xi_a[i] = tame(z.z_a[i], v(s.omega[i]).cross(&v(s.r[i])), o.k_a);
                        }
                        let mut gp = g;
                        let k = law.gains();
                        (gp.k1, gp.k2, gp.k) = (k.k1, k.k2, k.k);
                        (gp.k_d, gp.d_max, gp.k_a, gp.a_max) = (o.k_d, o.d_max, o.k_a, o.a_max);
                        let inst = c.instance();
                        let full = team::verification::eval(inst, &gp, &gs, &j);
                        for interface in Interface::ALL {
                            let cmd = c.command(interface, &state, &z, &reference).unwrap();
                            let close = |a: &[f64], b: &[f64]| {
                                a.iter()
                                    .zip(b)
                                    .all(|(x, y)| (x - y).abs() <= 1e-12 * (1.0 + y.abs()))
                            };
                            match cmd.flight {
                                typed::FlightCommand::Force { force } => {
                                    for i in 0..N {
                                        assert!(close(force[i].as_slice(), &full.vehicle_force[i]));
                                    }
                                }
                                typed::FlightCommand::Rates { thrust, body_rates } => {
                                    assert!(close(&thrust, &full.thrust));
                                    for i in 0..N {
                                        assert!(close(
                                            body_rates[i].as_slice(),
                                            &full.body_rates[i]
                                        ));
                                    }
                                }
                                typed::FlightCommand::Torque { thrust, torque } => {
                                    assert!(close(&thrust, &full.thrust));
                                    for i in 0..N {
                                        assert!(close(torque[i].as_slice(), &full.torque[i]));
                                    }
                                }
                            }
                            assert!(close(&cmd.tension, &full.tension), "{interface}");
                            assert_eq!(cmd.slack, full.tension.map(|t| t <= 0.0));
                            assert!(close(cmd.estimate.d_hat.as_slice(), &full.d_hat));
                        }
                        // Refusals, typed.
                        let mut nan = state;
                        nan.omega[N - 1].x = f64::NAN;
                        let e = c
                            .command(Interface::Rates, &nan, &z, &reference)
                            .unwrap_err();
                        assert!(
                            matches!(e, ControlError::NonFinite { field: "omega", .. }),
                            "{e}"
                        );
                        let mut long = state;
                        long.r[0] *= 1.1;
                        let e = c
                            .command(Interface::Force, &long, &z, &reference)
                            .unwrap_err();
                        assert!(matches!(e, ControlError::NotUnit { .. }), "{e}");
                        let mut skew = state;
                        skew.rot[N - 1] *= 1.1;
                        let e = c
                            .command(Interface::Torque, &skew, &z, &reference)
                            .unwrap_err();
                        assert!(matches!(e, ControlError::NotRotation { .. }), "{e}");
                    }
                }
                // Free fall: U_l = 0 (the reference falls with g, at rest on it, no observers).
                let (g, _, _) = sample(&mut rng);
                let params =
                    typed_params(&g, PositionLaw::Linear { k1: 1.0, k2: 1.5 }, Observer::OFF);
                let c = typed::Controller::new(params).unwrap();
                let mut reference = typed::Reference::setpoint(Vector3::zeros());
                reference.jet[2] = Vector3::new(0.0, 0.0, -g.g);
                let state = typed::State {
                    p_l: Vector3::zeros(),
                    v_l: Vector3::zeros(),
                    r: [Vector3::z(); N],
                    omega: [Vector3::zeros(); N],
                    rot: [Matrix3::identity(); N],
                    omega_body: [Vector3::zeros(); N],
                };
                let e = c
                    .command(
                        Interface::Rates,
                        &state,
                        &typed::Estimates::ZERO,
                        &reference,
                    )
                    .unwrap_err();
                assert!(
                    matches!(e, ControlError::SingularForce { field: "U_l", .. }),
                    "{e}"
                );
                // Bad parameters are refused by name.
                let e = typed::Controller::new(typed::Params {
                    m_l: -1.0,
                    ..params
                })
                .unwrap_err();
                assert!(e.to_string().contains("m_l"), "{e}");
            }

            #[test]
            fn at_hover_each_vehicle_carries_its_weight_and_its_rope() {
                let mut rng = Rng::new($seed + 200);
                for inst in team::Instance::ALL {
                    let p = params(&mut rng);
                    let jet: Jet =
                        core::array::from_fn(|k| if k == 0 { [0.3, -0.2, 2.0] } else { [0.0; 3] });
                    let mut s = team::State {
                        p_l: jet[0],
                        ..Default::default()
                    };
                    // r_i* does not depend on r: read it at any state, then hang the ropes there.
                    let r_star = team::verification::eval(inst, &p, &s, &jet).r_star;
                    s.r = r_star;
                    // Each quadrotor's thrust axis along its force.
                    let force = team::verification::eval(inst, &p, &s, &jet).vehicle_force;
                    for (rot, u) in s.rot.iter_mut().zip(force) {
                        *rot = aligned(v(u).normalize().into());
                    }
                    let o = team::verification::eval(inst, &p, &s, &jet);
                    let e3 = Vector3::z();
                    let mut carried = Vector3::zeros();
                    for i in 0..N {
                        let want = o.tension[i] * v(s.r[i]) + p.m[i] * p.g * e3;
                        let err = (v(o.vehicle_force[i]) - want).norm();
                        assert!(
                            err < 1e-12 * want.norm(),
                            "{}: vehicle {i}: {:?} vs {want:?}",
                            inst.name(),
                            o.vehicle_force[i]
                        );
                        assert!(o.tension[i] > 0.0);
                        assert!((o.thrust[i] - want.norm()).abs() < 1e-12 * want.norm());
                        carried += o.tension[i] * v(s.r[i]);
                    }
                    let weight = p.m_l * p.g * e3;
                    assert!(
                        (carried - weight).norm() < 1e-12 * weight.norm(),
                        "{carried:?}"
                    );
                    for a in [o.acceleration_star, o.load_acceleration] {
                        assert!(v(a).norm() < 1e-12, "{a:?}");
                    }
                }
            }
        }
    };
}

team_tests!(load_team_n2, n2, 2, 2300);
team_tests!(load_team_n3, n3, 3, 3300);
team_tests!(load_team_n4, n4, 4, 4300);
