//! The load below an ordinary quadrotor (`derivations/load_quadrotor.rs`, issue 11), both
//! interfaces, on random states of every instance:
//! - rates: the generated V̇ (the time derivative of V = V_l + w_b(1 − b₃·b₃*) along the true
//!   closed loop with Ṙ = R S(Ω*), ΔF = f b₃ − U* included) equals the closed form
//!   W − w_b k_b‖b₃ × b₃*‖² ≤ 0, and a central difference of V along the state's rates (the
//!   outputs `load_acceleration`, `rope_acceleration`, `body_rates`);
//! - torque: V̇₃ of V₃ = V + ½w_Ω‖ω − ω*‖² along Ṙ = R S(Ω), JΩ̇ = M − Ω × JΩ equals
//!   W − w_b k_b‖b₃ × b₃*‖² − w_Ω k_Ω‖ω − ω*‖² and a central difference of V₃ along the
//!   torque's motion, and the ω̇* inside the torque equals a central difference of ω* = RΩ*.

use slung_generated::load_quadrotor as lq;
use slung_testkit::{rel_err, rel_err_slice, MaxErr, Rng};

const STATES: usize = 1000;

fn params(rng: &mut Rng) -> lq::AnyParams<f64> {
    lq::AnyParams {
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

/// A rotation by a random angle in [−a, a] about a random axis (Rodrigues), row-major.
fn small_rotation(rng: &mut Rng, a: f64) -> [f64; 9] {
    let axis = vec3(rng, 1.0);
    let an = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let k = axis.map(|x| x / an);
    let (s, c) = rng.uniform(-a, a).sin_cos();
    let kx = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
    core::array::from_fn(|n| {
        let (i, j) = (n / 3, n % 3);
        let kk: f64 = (0..3).map(|l| kx[i][l] * kx[l][j]).sum();
        f64::from(u8::from(i == j)) + s * kx[i][j] + (1.0 - c) * kk
    })
}

fn mat_mul(a: &[f64; 9], b: &[f64; 9]) -> [f64; 9] {
    core::array::from_fn(|n| {
        let (i, j) = (n / 3, n % 3);
        (0..3).map(|l| a[3 * i + l] * b[3 * l + j]).sum()
    })
}

/// A rotation whose thrust axis R e₃ is `b3` and whose b₁ is as near e₁ as it can be.
fn aligned(b3: [f64; 3]) -> [f64; 9] {
    let d = b3[0];
    let b1 = [1.0 - d * b3[0], -d * b3[1], -d * b3[2]];
    let n = (b1[0] * b1[0] + b1[1] * b1[1] + b1[2] * b1[2]).sqrt();
    let b1 = b1.map(|x| x / n);
    let b2 = cross(b3, b1);
    [
        b1[0], b2[0], b3[0], b1[1], b2[1], b3[1], b1[2], b2[2], b3[2],
    ]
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
    let mut s = lq::State {
        p_l: vec3(rng, 1.0),
        v_l: vec3(rng, 1.0),
        r_l: r,
        omega_l,
        rot: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        omega: vec3(rng, 2.0),
    };
    let u = lq::eval(inst, &p, &s, &j).force_star;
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
fn identity_on_random_states(seed: u64, what: &str, pick: fn(&lq::Outputs<f64>) -> (f64, f64)) {
    for inst in lq::Instance::ALL {
        let mut rng = Rng::new(seed + inst as u64);
        let mut identity = MaxErr::new(format!("{}: {what} = closed form", inst.name()), 1e-9);
        let mut sign = MaxErr::new(format!("{}: closed form ≤ 0", inst.name()), 0.0);
        for _ in 0..STATES {
            let (p, s, j) = sample(&mut rng, inst);
            let (dv, formula) = pick(&lq::eval(inst, &p, &s, &j));
            identity.add(rel_err(dv, formula, 1.0), || format!("{s:?}"));
            sign.add(formula.max(0.0), || format!("{s:?}"));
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

/// x + h ẋ for the state in the flow, and the jet shifted by h (exact: derivatives above the
/// 6th are 0).
fn advance(
    flow: Flow,
    p: &lq::AnyParams<f64>,
    s: &lq::State<f64>,
    o: &lq::Outputs<f64>,
    j: &Jet,
    h: f64,
) -> (lq::State<f64>, Jet) {
    let add = |a: [f64; 3], b: [f64; 3]| core::array::from_fn(|i| a[i] + h * b[i]);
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
        p_l: add(s.p_l, s.v_l),
        v_l: add(s.v_l, o.load_acceleration),
        r_l: add(s.r_l, cross(s.omega_l, s.r_l)),
        omega_l: add(s.omega_l, o.rope_acceleration),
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
    let h = 1e-5;
    for inst in lq::Instance::ALL {
        let mut rng = Rng::new(700 + inst as u64);
        let mut fd = MaxErr::new(
            format!("{}: V̇ against a central difference", inst.name()),
            1e-5,
        );
        for _ in 0..STATES {
            let (p, s, j) = sample(&mut rng, inst);
            let o = lq::eval(inst, &p, &s, &j);
            let (sp, jp) = advance(Flow::Rates, &p, &s, &o, &j, h);
            let (sm, jm) = advance(Flow::Rates, &p, &s, &o, &j, -h);
            let v = |s: &lq::State<f64>, j: &Jet| lq::eval(inst, &p, s, j).lyapunov;
            let central = (v(&sp, &jp) - v(&sm, &jm)) / (2.0 * h);
            fd.add(rel_err(central, o.lyapunov_dot, 1.0), || format!("{s:?}"));
        }
        fd.check();
    }
}

/// Along the torque's motion: V̇₃ against a central difference of V₃, and the ω̇* the torque
/// is built from, ω̇_des + k_Ω(ω − ω*) − (w_b/w_Ω) b₃ × b₃* with ω̇_des = RΩ̇, against a
/// central difference of ω* = RΩ*.
#[test]
fn torque_chain_derivatives_against_central_differences() {
    let h = 1e-5;
    for inst in lq::Instance::ALL {
        let mut rng = Rng::new(1700 + inst as u64);
        let mut fd_v = MaxErr::new(
            format!("{}: V̇₃ against a central difference", inst.name()),
            1e-5,
        );
        let mut fd_w = MaxErr::new(
            format!("{}: ω̇* against a central difference", inst.name()),
            1e-5,
        );
        for _ in 0..STATES {
            let (p, s, j) = sample(&mut rng, inst);
            let o = lq::eval(inst, &p, &s, &j);
            let (sp, jp) = advance(Flow::Torque, &p, &s, &o, &j, h);
            let (sm, jm) = advance(Flow::Torque, &p, &s, &o, &j, -h);
            let (op, om) = (lq::eval(inst, &p, &sp, &jp), lq::eval(inst, &p, &sm, &jm));
            let central = (op.lyapunov_torque - om.lyapunov_torque) / (2.0 * h);
            fd_v.add(rel_err(central, o.lyapunov_torque_dot, 1.0), || {
                format!("{s:?}")
            });

            let rate_star =
                |s: &lq::State<f64>, o: &lq::Outputs<f64>| mat_vec(&s.rot, o.body_rates);
            let (wp, wm, w) = (rate_star(&sp, &op), rate_star(&sm, &om), rate_star(&s, &o));
            let rate = mat_vec(&s.rot, s.omega);
            let n = o.force_star.iter().map(|x| x * x).sum::<f64>().sqrt();
            let b3_star = o.force_star.map(|x| x / n);
            let e = cross([s.rot[2], s.rot[5], s.rot[8]], b3_star);
            let rate_dot_des = mat_vec(&s.rot, body_acceleration(&p, &s, o.torque));
            let scale = 1.0 + w.iter().map(|x| x.abs()).fold(0.0, f64::max);
            for i in 0..3 {
                let from_torque =
                    rate_dot_des[i] + p.k_omega * (rate[i] - w[i]) - p.w_b / p.w_omega * e[i];
                let central = (wp[i] - wm[i]) / (2.0 * h);
                fd_w.add(rel_err(central, from_torque, scale), || format!("{s:?}"));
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
            let full = lq::eval(inst, &p, &s, &j);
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
