//! The load chain with its disturbance observers (`derivations/load.rs`, issue 12,
//! docs/adaptive.md), every instance, on random states with random gains and bounds, random
//! observer states ξ_d, ξ_a and random true disturbances d, a inside the bounds:
//! - along the true loop (v̇_l = T_l r_l − g e₃ + d, ω̇_l = r_l × τ + r_l × (a − â),
//!   ξ̇_d = K_d d̃, ξ̇_a = K_a ã⊥) the generated V̇ equals the closed form (5.7) plus the
//!   estimates' error terms, and a central difference of V; where d = d̂, a = â the closed form
//!   is (5.7) alone, ≤ 0;
//! - along the chain's model (d = d̂, ξ constant) U̇_l, Ü_l, ṙ*, r̈*, ω̇* equal central
//!   differences of U_l, U̇_l, r*, ṙ*, ω*;
//! - the estimates stay inside their bounds and the observers' rates are those of the design.

use slung_generated::load as gl;
use slung_testkit::{central_difference, rel_err, rel_err_slice, MaxErr, Rng};

const STATES: usize = 1000;

type Jet = [[f64; 3]; 5];

fn vec3(rng: &mut Rng, s: f64) -> [f64; 3] {
    [rng.uniform(-s, s), rng.uniform(-s, s), rng.uniform(-s, s)]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| a[i] * b[i]).sum()
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn params(rng: &mut Rng) -> gl::AnyParams<f64> {
    gl::AnyParams {
        g: 9.81,
        m: rng.uniform(0.5, 2.0),
        m_l: rng.uniform(0.1, 0.5),
        rope_length: rng.uniform(0.5, 2.0),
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

/// A rope within ~22° of vertical, ω_l ⊥ r_l, ξ up to twice the bounds (where the projection
/// bends), d and a inside the cube of half-side bound/√3 (inside the bounds' balls).
fn sample(rng: &mut Rng) -> (gl::AnyParams<f64>, gl::State<f64>, Jet) {
    let p = params(rng);
    let t = [rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), 1.0];
    let r = t.map(|x| x / norm(t));
    let w = vec3(rng, 1.0);
    let along = dot(w, r);
    let within = |rng: &mut Rng, bound: f64| vec3(rng, bound / 3f64.sqrt());
    let s = gl::State {
        p_l: vec3(rng, 1.0),
        v_l: vec3(rng, 1.0),
        r_l: r,
        omega_l: core::array::from_fn(|i| w[i] - along * r[i]),
        xi_d: vec3(rng, 2.0 * p.d_max),
        xi_a: vec3(rng, 2.0 * p.a_max),
        d: within(rng, p.d_max),
        a: within(rng, p.a_max),
    };
    let j = core::array::from_fn(|k| vec3(rng, if k == 0 { 1.0 } else { 0.5 }));
    (p, s, j)
}

/// Whom the load and the observers follow: the true disturbances (V̇'s loop) or the estimates
/// (the chain's model, ξ constant).
#[derive(Clone, Copy, PartialEq)]
enum Truth {
    Plant,
    Model,
}

/// x + h ẋ in the loop, and the jet shifted by h (exact: p*⁽⁵⁾ = 0).
fn advance(
    truth: Truth,
    p: &gl::AnyParams<f64>,
    s: &gl::State<f64>,
    o: &gl::verification::Outputs<f64>,
    j: &Jet,
    h: f64,
) -> (gl::State<f64>, Jet) {
    let add = |a: [f64; 3], b: [f64; 3]| -> [f64; 3] { core::array::from_fn(|i| a[i] + h * b[i]) };
    let sum = |a: [f64; 3], b: [f64; 3]| -> [f64; 3] { core::array::from_fn(|i| a[i] + b[i]) };
    let (d_err, a_err) = match truth {
        Truth::Plant => (
            core::array::from_fn(|i| s.d[i] - o.d_hat[i]),
            core::array::from_fn(|i| s.a[i] - o.a_hat[i]),
        ),
        Truth::Model => ([0.0; 3], [0.0; 3]),
    };
    let along = dot(s.r_l, a_err);
    let a_err_perp: [f64; 3] = core::array::from_fn(|i| a_err[i] - along * s.r_l[i]);
    let accel: [f64; 3] = core::array::from_fn(|i| {
        o.tension * s.r_l[i] - if i == 2 { p.g } else { 0.0 } + o.d_hat[i] + d_err[i]
    });
    let next = gl::State {
        p_l: add(s.p_l, s.v_l),
        v_l: add(s.v_l, accel),
        r_l: add(s.r_l, cross(s.omega_l, s.r_l)),
        omega_l: add(s.omega_l, sum(cross(s.r_l, o.tau), cross(s.r_l, a_err))),
        xi_d: add(s.xi_d, d_err.map(|x| p.k_d * x)),
        xi_a: add(s.xi_a, a_err_perp.map(|x| p.k_a * x)),
        d: s.d,
        a: s.a,
    };
    let shifted = core::array::from_fn(|k| {
        core::array::from_fn(|c| {
            let mut fact = 1.0;
            let mut acc = 0.0;
            for i in 0..5 - k {
                if i > 0 {
                    fact *= i as f64;
                }
                acc += j[k + i][c] * h.powi(i as i32) / fact;
            }
            acc
        })
    });
    (next, shifted)
}

#[test]
fn lyapunov_rate_is_the_closed_form_with_the_estimates_error_terms() {
    for inst in gl::Instance::ALL {
        let mut rng = Rng::new(4100 + inst as u64);
        let name = inst.name();
        let mut identity = MaxErr::new(format!("{name}: dt(V) = closed form"), 1e-9);
        let mut sign = MaxErr::new(format!("{name}: (5.7) ≤ 0 where d = d̂, a = â"), 0.0);
        let mut fd = MaxErr::new(format!("{name}: V̇ against a central difference"), 1e-7);
        let mut terms = 0.0f64;
        for _ in 0..STATES {
            let (p, s, j) = sample(&mut rng);
            let o = gl::verification::eval(inst, &p, &s, &j);
            identity.add(rel_err(o.lyapunov_dot, o.lyapunov_dot_formula, 1.0), || {
                format!("{s:?}")
            });
            let exact = gl::State {
                d: o.d_hat,
                a: o.a_hat,
                ..s
            };
            let w = gl::verification::eval(inst, &p, &exact, &j).lyapunov_dot_formula;
            sign.add(w.max(0.0), || format!("{exact:?}"));
            terms = terms.max((o.lyapunov_dot_formula - w).abs() / (1.0 + w.abs()));
            let v = |t: f64| {
                let (s, j) = advance(Truth::Plant, &p, &s, &o, &j, t);
                gl::verification::eval(inst, &p, &s, &j).lyapunov
            };
            fd.add(
                rel_err(central_difference(v, 2e-5), o.lyapunov_dot, 1.0),
                || format!("{s:?}"),
            );
        }
        identity.check();
        sign.check();
        fd.check();
        println!("{name}: the estimates' error terms reach {terms:.2} (relative to 1 + |W|)");
        // Without them the identity would fail: they are not negligible.
        assert!(terms > 0.1, "{name}: {terms}");
    }
}

/// An output of the chain, picked from the outputs.
type Pick = fn(&gl::verification::Outputs<f64>) -> [f64; 3];

#[test]
fn the_chains_derivatives_are_along_its_model() {
    let h = 2e-5;
    for inst in gl::Instance::ALL {
        let mut rng = Rng::new(5100 + inst as u64);
        // The thesis's σ is C² only (ERRATA item 5): Ü_l, r̈*, ω̇* have kinks where σ‴ jumps,
        // and a stencil across one is off by O(h · jump).
        let tol = if inst.name() == "bounded_thesis" {
            1e-6
        } else {
            1e-7
        };
        let mut fd = MaxErr::new(
            format!(
                "{}: U̇_l, Ü_l, ṙ*, r̈*, ω̇* against central differences",
                inst.name()
            ),
            tol,
        );
        for _ in 0..STATES {
            let (p, s, j) = sample(&mut rng);
            let o = gl::verification::eval(inst, &p, &s, &j);
            let at = |t: f64| {
                let (s, j) = advance(Truth::Model, &p, &s, &o, &j, t);
                gl::verification::eval(inst, &p, &s, &j)
            };
            let pairs: [(Pick, [f64; 3]); 5] = [
                (|o| o.force_l, o.force_l_dot),
                (|o| o.force_l_dot, o.force_l_ddot),
                (|o| o.r_star, o.r_star_dot),
                (|o| o.r_star_dot, o.r_star_ddot),
                (|o| o.omega_star, o.omega_star_dot),
            ];
            for (value, rate) in pairs {
                let scale = 1.0 + rate.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                let numeric: [f64; 3] =
                    core::array::from_fn(|i| central_difference(|t| value(&at(t))[i], h));
                fd.add(rel_err_slice(&numeric, &rate, scale), || format!("{s:?}"));
            }
        }
        fd.check();
    }
}

#[test]
fn estimates_stay_inside_their_bounds_and_observers_follow_the_design() {
    let mut rng = Rng::new(77);
    for inst in gl::Instance::ALL {
        let mut rates = MaxErr::new(format!("{}: ż_d, ż_a", inst.name()), 1e-12);
        for _ in 0..STATES {
            let (p, mut s, j) = sample(&mut rng);
            // Far outside as well: the projection holds whatever ξ is.
            if rng.unit() < 0.3 {
                s.xi_d = vec3(&mut rng, 1e6);
                s.xi_a = vec3(&mut rng, 1e6);
            }
            let o = gl::verification::eval(inst, &p, &s, &j);
            assert!(norm(o.d_hat) < p.d_max && norm(o.a_hat) < p.a_max, "{s:?}");
            // ż_d = −K_d v̇_l and ż_a = −K_a r̈_l along the model.
            let v_dot: [f64; 3] = core::array::from_fn(|i| {
                o.tension * s.r_l[i] - if i == 2 { p.g } else { 0.0 } + o.d_hat[i]
            });
            let r_dot = cross(s.omega_l, s.r_l);
            let r_ddot: [f64; 3] = core::array::from_fn(|i| {
                cross(cross(s.r_l, o.tau), s.r_l)[i] + cross(s.omega_l, r_dot)[i]
            });
            let want_d = v_dot.map(|x| -p.k_d * x);
            let want_a = r_ddot.map(|x| -p.k_a * x);
            rates.add(rel_err_slice(&o.z_d_dot, &want_d, 1.0), || format!("{s:?}"));
            rates.add(rel_err_slice(&o.z_a_dot, &want_a, 1.0), || format!("{s:?}"));
        }
        rates.check();
    }
}

/// With no observer (gains and ξ zero) the chain is the thesis's: d̂ = â = 0, ż = 0, and the
/// command does not depend on the bounds.
#[test]
fn without_observers_the_chain_is_the_theses() {
    let mut rng = Rng::new(91);
    for inst in gl::Instance::ALL {
        for _ in 0..200 {
            let (mut p, mut s, j) = sample(&mut rng);
            (p.k_d, p.k_a) = (0.0, 0.0);
            (s.xi_d, s.xi_a, s.d, s.a) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
            let o = gl::verification::eval(inst, &p, &s, &j);
            assert_eq!((o.d_hat, o.a_hat), ([0.0; 3], [0.0; 3]));
            assert_eq!((o.z_d_dot, o.z_a_dot), ([0.0; 3], [0.0; 3]));
            let other = gl::AnyParams {
                d_max: p.d_max * 7.0,
                a_max: p.a_max * 0.1,
                ..p
            };
            assert_eq!(gl::verification::eval(inst, &other, &s, &j).tau, o.tau);
        }
    }
}
