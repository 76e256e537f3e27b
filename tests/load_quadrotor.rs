//! The load below an ordinary quadrotor (`derivations/load_quadrotor.rs`, issue 11), both
//! interfaces, on random states of every instance:
//! - rates: the generated V̇ (the time derivative of V = V_l + w_b(1 − b₃·b₃*) along the true
//!   closed loop with Ṙ = R S(Ω*), ΔF = f b₃ − U* included) equals the closed form
//!   W − w_b k_b‖b₃ × b₃*‖² ≤ 0, and a central difference of V along the state's rates (the
//!   outputs `load_acceleration`, `rope_acceleration`, `body_rates`);
//! - torque: V̇₃ of V₃ = V + ½w_Ω‖ω − ω*‖² along Ṙ = R S(Ω), JΩ̇ = M − Ω × JΩ equals
//!   W − w_b k_b‖b₃ × b₃*‖² − w_Ω k_Ω‖ω − ω*‖² and a central difference of V₃ along the
//!   torque's motion, and the ω̇* inside the torque equals a central difference of ω* = RΩ*.
//!
//! With the disturbance observers of issue 12 (docs/adaptive.md): random gains and bounds,
//! random observer states ξ_d, ξ_a and random true disturbances d, a inside the bounds, the
//! true loop (v̇_l += d, ω̇_l += r_l × (a − â), ξ̇_d = K_d d̃, ξ̇_a = K_a ã⊥) for V̇ and the
//! model (d = d̂, ξ̇ = 0) for the chain's own derivatives; the closed forms then carry the
//! estimates' error terms, and are ≤ 0 where d = d̂, a = â.

use slung_generated::load_quadrotor as lq;
use slung_testkit::rotation::{aligned, mat_mul, small_rotation};
use slung_testkit::{central_difference, rel_err, rel_err_slice, MaxErr, Rng};

const STATES: usize = 1000;

fn params(rng: &mut Rng) -> lq::AnyParams<f64> {
    lq::AnyParams {
        k_d: rng.uniform(0.0, 5.0),
        d_max: rng.uniform(0.5, 3.0),
        k_a: rng.uniform(0.0, 5.0),
        a_max: rng.uniform(0.5, 3.0),
        g: 9.81,
        m: rng.uniform(0.5, 2.0),
        m_l: rng.uniform(0.1, 0.5),
        rope_length: rng.uniform(0.5, 2.0),
        k_r: rng.uniform(0.5, 3.0),
        w_r: rng.uniform(0.5, 3.0),
        k_w: rng.uniform(0.5, 3.0),
        w_w: rng.uniform(0.5, 3.0),
        k_b: rng.uniform(0.5, 3.0),
        w_b: rng.uniform(0.5, 3.0),
        k_yaw: rng.uniform(0.0, 2.0),
        yaw: rng.uniform(-3.0, 3.0),
        k_omega: rng.uniform(0.5, 20.0),
        w_omega: rng.uniform(0.1, 3.0),
        j1: rng.uniform(0.002, 0.02),
        j2: rng.uniform(0.002, 0.02),
        j3: rng.uniform(0.004, 0.04),
        k1: rng.uniform(0.5, 2.0),
        k2: rng.uniform(1.0, 1.4),
        k: rng.uniform(0.5, 2.0),
    }
}

fn vec3(rng: &mut Rng, s: f64) -> [f64; 3] {
    [rng.uniform(-s, s), rng.uniform(-s, s), rng.uniform(-s, s)]
}

/// A random state of a flying vehicle: unit r_l within ~25° of up, ω_l ⊥ r_l, the thrust axis
/// within 0.4 rad of the direction b₃* = U*/‖U*‖ the chain asks for (U* does not depend on
/// R), any heading, body rates up to 2 rad/s. Far from b₃* the chain's rates reach hundreds
/// of rad/s, where V̇₃ is the difference of terms of 1e16 and no identity holds to 1e-9.
fn sample(rng: &mut Rng, inst: lq::Instance) -> (lq::AnyParams<f64>, lq::State<f64>, Jet) {
    let (p, j) = (params(rng), jet(rng));
    let d = [rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), 1.0];
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let r = d.map(|x| x / n);
    let w = vec3(rng, 1.0);
    let dot = w[0] * r[0] + w[1] * r[1] + w[2] * r[2];
    let omega_l = [w[0] - dot * r[0], w[1] - dot * r[1], w[2] - dot * r[2]];
    // Inside the cube of half-side bound/√3, so inside the projection's ball.
    let within = |rng: &mut Rng, bound: f64| vec3(rng, bound / 3f64.sqrt());
    let mut s = lq::State {
        xi_d: vec3(rng, 2.0 * p.d_max),
        xi_a: vec3(rng, 2.0 * p.a_max),
        d: within(rng, p.d_max),
        a: within(rng, p.a_max),
        p_l: vec3(rng, 1.0),
        v_l: vec3(rng, 1.0),
        r_l: r,
        omega_l,
        rot: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        omega: vec3(rng, 2.0),
    };
    let u = lq::verification::eval(inst, &p, &s, &j).force_star;
    let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    let (c, sn) = rng.uniform(-3.0, 3.0).sin_cos();
    let yaw = [c, -sn, 0.0, sn, c, 0.0, 0.0, 0.0, 1.0];
    let tilt = small_rotation(rng, 0.4);
    s.rot = mat_mul(&aligned(u.map(|x| x / n)), &mat_mul(&yaw, &tilt));
    (p, s, j)
}

type Jet = [[f64; 3]; 7];

fn jet(rng: &mut Rng) -> Jet {
    core::array::from_fn(|k| vec3(rng, if k == 0 { 1.0 } else { 0.5 }))
}

/// dt(V) = closed form ≤ 0 on random states of every instance, for the (V̇, closed form) pair
/// that `pick` reads. Relative errors: away from b₃* the rates reach 1e4 rad/s and V̇₃ −1e9.
fn identity_on_random_states(
    seed: u64,
    what: &str,
    pick: fn(&lq::verification::Outputs<f64>) -> (f64, f64),
) {
    for inst in lq::Instance::ALL {
        let mut rng = Rng::new(seed + inst as u64);
        let mut identity = MaxErr::new(format!("{}: {what} = closed form", inst.name()), 1e-9);
        let mut sign = MaxErr::new(format!("{}: closed form ≤ 0", inst.name()), 0.0);
        for _ in 0..STATES {
            let (p, s, j) = sample(&mut rng, inst);
            let o = lq::verification::eval(inst, &p, &s, &j);
            let (dv, formula) = pick(&o);
            identity.add(rel_err(dv, formula, 1.0), || format!("{s:?}"));
            // Where the estimates are right the closed form is the chain's W-part alone.
            let exact = lq::State {
                d: o.d_hat,
                a: o.a_hat,
                ..s
            };
            let (_, w) = pick(&lq::verification::eval(inst, &p, &exact, &j));
            sign.add(w.max(0.0), || format!("{exact:?}"));
        }
        identity.check();
        sign.check();
    }
}

#[test]
fn lyapunov_identity_on_random_states() {
    identity_on_random_states(900, "dt(V)", |o| (o.lyapunov_dot, o.lyapunov_dot_formula));
}

#[test]
fn torque_lyapunov_identity_on_random_states() {
    identity_on_random_states(1900, "dt(V₃)", |o| {
        (o.lyapunov_torque_dot, o.lyapunov_torque_dot_formula)
    });
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn mat_vec(r: &[f64; 9], v: [f64; 3]) -> [f64; 3] {
    core::array::from_fn(|i| (0..3).map(|l| r[3 * i + l] * v[l]).sum())
}

/// Ω̇ = J⁻¹(M − Ω × JΩ): what the torque does to the body rate.
fn body_acceleration(p: &lq::AnyParams<f64>, s: &lq::State<f64>, torque: [f64; 3]) -> [f64; 3] {
    let jv = [p.j1, p.j2, p.j3];
    let j_omega = core::array::from_fn(|i| jv[i] * s.omega[i]);
    let gyro = cross(s.omega, j_omega);
    core::array::from_fn(|i| (torque[i] - gyro[i]) / jv[i])
}

/// How the vehicle turns in a flow: at the body rates Ω* (rates) or at the state's Ω,
/// accelerated by the torque (torque).
#[derive(Clone, Copy)]
enum Flow {
    Rates,
    Torque,
}

/// Whom the load and the observers follow: the true disturbances d, a (V̇'s loop) or the
/// estimates (the chain's model, ξ constant).
#[derive(Clone, Copy, PartialEq)]
enum Truth {
    Plant,
    Model,
}

/// x + h ẋ for the state in the flow, and the jet shifted by h (exact: derivatives above the
/// 6th are 0).
fn advance(
    (flow, truth): (Flow, Truth),
    p: &lq::AnyParams<f64>,
    s: &lq::State<f64>,
    o: &lq::verification::Outputs<f64>,
    j: &Jet,
    h: f64,
) -> (lq::State<f64>, Jet) {
    let add = |a: [f64; 3], b: [f64; 3]| core::array::from_fn(|i| a[i] + h * b[i]);
    let sub = |a: [f64; 3], b: [f64; 3]| -> [f64; 3] { core::array::from_fn(|i| a[i] - b[i]) };
    let sum = |a: [f64; 3], b: [f64; 3]| -> [f64; 3] { core::array::from_fn(|i| a[i] + b[i]) };
    let scale = |k: f64, a: [f64; 3]| a.map(|x| k * x);
    let (d_err, a_err) = match truth {
        Truth::Plant => (sub(s.d, o.d_hat), sub(s.a, o.a_hat)),
        Truth::Model => ([0.0; 3], [0.0; 3]),
    };
    let along: f64 = (0..3).map(|i| s.r_l[i] * a_err[i]).sum();
    let a_err_perp = sub(a_err, scale(along, s.r_l));
    let (w, omega) = match flow {
        Flow::Rates => (o.body_rates, s.omega),
        Flow::Torque => (s.omega, add(s.omega, body_acceleration(p, s, o.torque))),
    };
    let skew = [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]];
    let rot = core::array::from_fn(|k| {
        let (i, c) = (k / 3, k % 3);
        let rs: f64 = (0..3).map(|l| s.rot[3 * i + l] * skew[l][c]).sum();
        s.rot[k] + h * rs
    });
    let next = lq::State {
        xi_d: add(s.xi_d, scale(p.k_d, d_err)),
        xi_a: add(s.xi_a, scale(p.k_a, a_err_perp)),
        d: s.d,
        a: s.a,
        p_l: add(s.p_l, s.v_l),
        v_l: add(s.v_l, sum(o.load_acceleration, sum(o.d_hat, d_err))),
        r_l: add(s.r_l, cross(s.omega_l, s.r_l)),
        omega_l: add(s.omega_l, sum(o.rope_acceleration, cross(s.r_l, a_err))),
        rot,
        omega,
    };
    let mut fact = [1.0; 7];
    for k in 1..7 {
        fact[k] = fact[k - 1] * k as f64;
    }
    let shifted = core::array::from_fn(|k| {
        core::array::from_fn(|c| {
            (0..7 - k)
                .map(|i| j[k + i][c] * h.powi(i as i32) / fact[i])
                .sum()
        })
    });
    (next, shifted)
}

#[test]
fn lyapunov_dot_is_the_derivative_along_the_closed_loop() {
    let h = 2e-5;
    for inst in lq::Instance::ALL {
        let mut rng = Rng::new(700 + inst as u64);
        let mut fd = MaxErr::new(
            format!("{}: V̇ against a central difference", inst.name()),
            1e-7,
        );
        for _ in 0..STATES {
            let (p, s, j) = sample(&mut rng, inst);
            let o = lq::verification::eval(inst, &p, &s, &j);
            let v = |t: f64| {
                let (s, j) = advance((Flow::Rates, Truth::Plant), &p, &s, &o, &j, t);
                lq::verification::eval(inst, &p, &s, &j).lyapunov
            };
            fd.add(
                rel_err(central_difference(v, h), o.lyapunov_dot, 1.0),
                || format!("{s:?}"),
            );
        }
        fd.check();
    }
}

/// Along the torque's motion: V̇₃ against a central difference of V₃, and the ω̇* the torque
/// is built from, ω̇_des + k_Ω(ω − ω*) − (w_b/w_Ω) b₃ × b₃* with ω̇_des = RΩ̇, against a
/// central difference of ω* = RΩ*.
#[test]
fn torque_chain_derivatives_against_central_differences() {
    let h = 2e-5;
    for inst in lq::Instance::ALL {
        let mut rng = Rng::new(1700 + inst as u64);
        let mut fd_v = MaxErr::new(
            format!("{}: V̇₃ against a central difference", inst.name()),
            1e-7,
        );
        let mut fd_w = MaxErr::new(
            format!("{}: ω̇* against a central difference", inst.name()),
            1e-7,
        );
        for _ in 0..STATES {
            let (p, s, j) = sample(&mut rng, inst);
            let o = lq::verification::eval(inst, &p, &s, &j);
            let v3 = |t: f64| {
                let (s, j) = advance((Flow::Torque, Truth::Plant), &p, &s, &o, &j, t);
                lq::verification::eval(inst, &p, &s, &j).lyapunov_torque
            };
            fd_v.add(
                rel_err(central_difference(v3, h), o.lyapunov_torque_dot, 1.0),
                || format!("{s:?}"),
            );

            // The chain's own derivatives are along its model.
            let rate_star_at = |t: f64, i: usize| {
                let (s, j) = advance((Flow::Torque, Truth::Model), &p, &s, &o, &j, t);
                mat_vec(&s.rot, lq::verification::eval(inst, &p, &s, &j).body_rates)[i]
            };
            let w = mat_vec(&s.rot, o.body_rates);
            let rate = mat_vec(&s.rot, s.omega);
            let n = o.force_star.iter().map(|x| x * x).sum::<f64>().sqrt();
            let b3_star = o.force_star.map(|x| x / n);
            let e = cross([s.rot[2], s.rot[5], s.rot[8]], b3_star);
            let rate_dot_des = mat_vec(&s.rot, body_acceleration(&p, &s, o.torque));
            let scale = 1.0 + w.iter().map(|x| x.abs()).fold(0.0, f64::max);
            for i in 0..3 {
                let from_torque =
                    rate_dot_des[i] + p.k_omega * (rate[i] - w[i]) - p.w_b / p.w_omega * e[i];
                let fd = central_difference(|t| rate_star_at(t, i), h);
                fd_w.add(rel_err(fd, from_torque, scale), || format!("{s:?}"));
            }
        }
        fd_v.check();
        fd_w.check();
    }
}

#[test]
fn the_command_is_the_full_evaluation_and_the_thrust_is_along_b3() {
    let mut rng = Rng::new(5);
    for inst in lq::Instance::ALL {
        for _ in 0..50 {
            let (p, s, j) = sample(&mut rng, inst);
            let full = lq::verification::eval(inst, &p, &s, &j);
            // The same graph, emitted alone: a reciprocal shared in `eval` but used once in a
            // command is a division there, so the last bits may differ.
            let rates = lq::eval_rates_command(inst, &p, &s, &j);
            assert!(rel_err(rates.thrust, full.thrust, 1.0) < 1e-13);
            assert!(rel_err_slice(&rates.body_rates, &full.body_rates, 1.0) < 1e-13);
            let torque = lq::eval_torque_command(inst, &p, &s, &j);
            assert!(rel_err(torque.thrust, full.thrust, 1.0) < 1e-13);
            assert!(rel_err_slice(&torque.torque, &full.torque, 1.0) < 1e-13);
            let b3 = [s.rot[2], s.rot[5], s.rot[8]];
            let f: f64 = (0..3).map(|i| full.force_star[i] * b3[i]).sum();
            assert!(rel_err(full.thrust, f, 1.0) < 1e-12);
        }
    }
}
