//! The load below an ordinary quadrotor, rates interface (`derivations/load_quadrotor.rs`,
//! issue 11): on random states of every instance, the generated V̇ (the time derivative of
//! V = V_l + w_b(1 − b₃·b₃*) along the true closed loop, ΔF = f b₃ − U* included) equals the
//! closed form W − w_b k_b‖b₃ × b₃*‖² ≤ 0, and agrees with a central difference of V along
//! the state's rates (the outputs `load_acceleration`, `rope_acceleration`, `body_rates`).

use slung_generated::load_quadrotor as lq;
use slung_testkit::{rel_err, MaxErr, Rng};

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
        yaw_rate: rng.uniform(-1.0, 1.0),
        k1: rng.uniform(0.5, 2.0),
        k2: rng.uniform(1.0, 1.4),
        k: rng.uniform(0.5, 2.0),
    }
}

fn vec3(rng: &mut Rng, s: f64) -> [f64; 3] {
    [rng.uniform(-s, s), rng.uniform(-s, s), rng.uniform(-s, s)]
}

/// A random state near hover: unit r_l within ~25° of up, ω_l ⊥ r_l, a rotation within ~30°.
fn state(rng: &mut Rng) -> lq::State<f64> {
    let d = [rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), 1.0];
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let r = d.map(|x| x / n);
    let w = vec3(rng, 1.0);
    let dot = w[0] * r[0] + w[1] * r[1] + w[2] * r[2];
    let omega = [w[0] - dot * r[0], w[1] - dot * r[1], w[2] - dot * r[2]];
    let axis = vec3(rng, 1.0);
    let an = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let k = axis.map(|x| x / an);
    let (s, c) = rng.uniform(-0.5, 0.5).sin_cos();
    let kx = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
    let mut rot = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            let kk: f64 = (0..3).map(|l| kx[i][l] * kx[l][j]).sum();
            rot[3 * i + j] = f64::from(u8::from(i == j)) + s * kx[i][j] + (1.0 - c) * kk;
        }
    }
    lq::State {
        p_l: vec3(rng, 2.0),
        v_l: vec3(rng, 1.5),
        r_l: r,
        omega_l: omega,
        rot,
    }
}

fn jet(rng: &mut Rng) -> [[f64; 3]; 6] {
    core::array::from_fn(|k| vec3(rng, if k == 0 { 1.0 } else { 0.5 }))
}

#[test]
fn lyapunov_identity_on_random_states() {
    for inst in lq::Instance::ALL {
        let mut rng = Rng::new(900 + inst as u64);
        let mut identity = MaxErr::new(format!("{}: dt(V) = closed form", inst.name()), 1e-9);
        let mut sign = MaxErr::new(format!("{}: closed form ≤ 0", inst.name()), 0.0);
        for _ in 0..STATES {
            let (p, s, j) = (params(&mut rng), state(&mut rng), jet(&mut rng));
            let o = lq::eval(inst, &p, &s, &j);
            identity.close(o.lyapunov_dot, o.lyapunov_dot_formula, 1.0, || {
                format!("{s:?}")
            });
            sign.add(o.lyapunov_dot_formula.max(0.0), || format!("{s:?}"));
        }
        identity.check();
        sign.check();
    }
}

/// x + h ẋ for the state, and the jet shifted by h (exact: derivatives above the 5th are 0).
fn advance(
    s: &lq::State<f64>,
    o: &lq::Outputs<f64>,
    j: &[[f64; 3]; 6],
    h: f64,
) -> (lq::State<f64>, [[f64; 3]; 6]) {
    let add = |a: [f64; 3], b: [f64; 3]| core::array::from_fn(|i| a[i] + h * b[i]);
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let w = o.body_rates;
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
    };
    let mut fact = [1.0; 6];
    for k in 1..6 {
        fact[k] = fact[k - 1] * k as f64;
    }
    let shifted = core::array::from_fn(|k| {
        core::array::from_fn(|c| {
            (0..6 - k)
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
        for _ in 0..200 {
            let (p, s, j) = (params(&mut rng), state(&mut rng), jet(&mut rng));
            let o = lq::eval(inst, &p, &s, &j);
            let (sp, jp) = advance(&s, &o, &j, h);
            let (sm, jm) = advance(&s, &o, &j, -h);
            let v = |s: &lq::State<f64>, j: &[[f64; 3]; 6]| lq::eval(inst, &p, s, j).lyapunov;
            let central = (v(&sp, &jp) - v(&sm, &jm)) / (2.0 * h);
            fd.add(rel_err(central, o.lyapunov_dot, 1.0), || format!("{s:?}"));
        }
        fd.check();
    }
}

#[test]
fn the_command_is_the_full_evaluation_and_the_thrust_is_along_b3() {
    let mut rng = Rng::new(5);
    for inst in lq::Instance::ALL {
        for _ in 0..50 {
            let (p, s, j) = (params(&mut rng), state(&mut rng), jet(&mut rng));
            let full = lq::eval(inst, &p, &s, &j);
            let cmd = lq::eval_command(inst, &p, &s, &j);
            assert_eq!(cmd.thrust, full.thrust);
            assert_eq!(cmd.body_rates, full.body_rates);
            let b3 = [s.rot[2], s.rot[5], s.rot[8]];
            let f: f64 = (0..3).map(|i| full.force_star[i] * b3[i]).sum();
            assert!(rel_err(full.thrust, f, 1.0) < 1e-12);
        }
    }
}
