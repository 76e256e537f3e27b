//! One load on N ropes below N vehicles (`derivations/load_team.rs`, issue 23), every instance
//! of N = 2, 3, 4, on random states with random (different) vehicle masses, rope lengths,
//! shares and spread:
//! - the generated V̇ (along the true loop with the load's d and the ropes' a_i) equals the
//!   closed form W_pv − Σ w_r k_r‖r_i × r_i*‖² − Σ w_w k_w‖r_i × (ω_i − ω_i*)‖² plus the
//!   estimates' error terms, and the closed form is ≤ 0 where d = d̂, a_i = â_i;
//! - the tension realization: the vehicle forces U_i put into the coupled equations of N
//!   vehicles and a load on rigid ropes (solved here with nalgebra, independently of the
//!   chain) give back the designed tensions T_i*, the load acceleration a* and the ropes'
//!   ω̇_i = r_i × (τ_i − â_i);
//! - hover: at rest on the reference with r_i = r_i*, each vehicle's force is its weight plus
//!   its rope's tension, and the tensions carry the load's weight.

use nalgebra::{Matrix3, Vector3};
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
    ($module:ident, $n:expr, $seed:expr) => {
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
                (p, s, jet)
            }

            #[test]
            fn lyapunov_identity_on_random_states() {
                for inst in team::Instance::ALL {
                    let mut rng = Rng::new($seed + inst as u64);
                    let name = format!("{}::{}", stringify!($module), inst.name());
                    let mut identity = MaxErr::new(format!("{name}: dt(V) = closed form"), 1e-9);
                    let mut sign = MaxErr::new(format!("{name}: closed form ≤ 0"), 0.0);
                    for _ in 0..STATES {
                        let (p, s, j) = sample(&mut rng);
                        let o = team::verification::eval(inst, &p, &s, &j);
                        identity.add(rel_err(o.lyapunov_dot, o.lyapunov_dot_formula, 1.0), || {
                            format!("{s:?}")
                        });
                        let exact = team::State {
                            d: o.d_hat,
                            a: o.a_hat,
                            ..s
                        };
                        let w = team::verification::eval(inst, &p, &exact, &j).lyapunov_dot_formula;
                        sign.add(w.max(0.0), || format!("{exact:?}"));
                    }
                    identity.check();
                    sign.check();
                }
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
                        let o = team::eval(inst, &p, &s, &j);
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
                        let want = v(o.load_acceleration);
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
                    let r_star = team::eval(inst, &p, &s, &jet).r_star;
                    s.r = r_star;
                    let o = team::eval(inst, &p, &s, &jet);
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
                        carried += o.tension[i] * v(s.r[i]);
                    }
                    let weight = p.m_l * p.g * e3;
                    assert!(
                        (carried - weight).norm() < 1e-12 * weight.norm(),
                        "{carried:?}"
                    );
                    assert!(
                        v(o.load_acceleration).norm() < 1e-12,
                        "{:?}",
                        o.load_acceleration
                    );
                }
            }
        }
    };
}

team_tests!(load_team_n2, 2, 2300);
team_tests!(load_team_n3, 3, 3300);
team_tests!(load_team_n4, 4, 4300);
