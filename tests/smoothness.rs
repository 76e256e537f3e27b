//! The continuity report checked numerically on the generated load chain (the report itself is
//! tested with the generator, in `codegen/tests/smoothness.rs`):
//!
//! - the thesis's τ jumps across the breakpoints of σ where the report says it does, the c3 and
//!   c5 sets' τ and ω̇* do not, across |e_p| = ½, 3/2 nor across |e_v| = 1, 2;
//! - one derivative higher (what a chain on top of τ needs): ∂τ/∂e_p and ∂τ/∂e_v jump with c3
//!   (σ⁗ and Ω₁⁗ jump) and do not with c5;
//! - the Lyapunov identity V̇ = (5.7) of every bounded instance of the registry (c5 included,
//!   which the hand-written references do not implement) at random states.
//!
//! Every instance is reached through the generated registry (`load::eval` on an `Instance`).

use slung_generated::load::{self, AnyParams, Instance, Outputs, State};
use slung_testkit::{assert_all, MaxErr, Rng};

/// The gains of the README's example.
fn params() -> AnyParams<f64> {
    AnyParams {
        g: 9.81,
        m: 1.0,
        m_l: 0.3,
        rope_length: 1.2,
        k_r: 2.0,
        w_r: 1.5,
        k_w: 3.0,
        w_w: 0.8,
        k: 1.0,
        // The observers' bounds (> 0; no observer: zero gains and states).
        d_max: 1.0,
        a_max: 1.0,
        ..AnyParams::default()
    }
}

/// Every output at the state with e_p,x = p and e_v,x = v (the reference at rest at 0; the other
/// axes inside the identity intervals; ω_l ⊥ r_l). r_l has an x component, so that ė_v,x =
/// T_l r_l,x ≠ 0: Ω⁗ enters ∂τ/∂e_v,x only through the term ∂²u/∂e_v² ė_v² of Ü_l.
fn at(inst: Instance, p: f64, v: f64) -> Outputs<f64> {
    let state = State {
        xi_d: [0.0; 3],
        xi_a: [0.0; 3],
        d: [0.0; 3],
        a: [0.0; 3],
        p_l: [p, 0.3, -0.2],
        v_l: [v, -0.4, 0.1],
        r_l: [0.48, 0.36, 0.8],
        omega_l: [0.3, 0.4, -0.36],
    };
    load::eval(inst, &params(), &state, &[[0.0; 3]; 5])
}

/// τ and ω̇* side by side (six numbers).
fn tau_and_omega_star_dot(o: &Outputs<f64>) -> [f64; 6] {
    let (t, w) = (o.tau, o.omega_star_dot);
    [t[0], t[1], t[2], w[0], w[1], w[2]]
}

/// The quantities across a breakpoint b, as a function of the crossing coordinate x (e_p,x with
/// e_v,x = 0.7, or e_v,x with e_p,x = 0.3: no other breakpoint nearby).
fn across(inst: Instance, along_p: bool, x: f64) -> [f64; 6] {
    let o = if along_p {
        at(inst, x, 0.7)
    } else {
        at(inst, 0.3, x)
    };
    tau_and_omega_star_dot(&o)
}

/// Largest componentwise difference of f at b + 1e-9 and b − 1e-9.
fn jump(f: impl Fn(f64) -> [f64; 6], b: f64) -> f64 {
    let (l, r) = (f(b - 1e-9), f(b + 1e-9));
    l.iter()
        .zip(&r)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// Step of the one-sided differences.
const H: f64 = 1e-5;

/// The one-sided derivatives of f at b (second-order one-sided differences from b ± 1e-9, step
/// [`H`], each stencil on one side), and their largest componentwise difference.
fn slope_jump(f: impl Fn(f64) -> [f64; 6], b: f64) -> f64 {
    let side = |dir: f64| {
        let x0 = b + dir * 1e-9;
        let (f0, f1, f2) = (f(x0), f(x0 + dir * H), f(x0 + 2.0 * dir * H));
        let mut d = [0.0; 6];
        for i in 0..6 {
            d[i] = dir * (-3.0 * f0[i] + 4.0 * f1[i] - f2[i]) / (2.0 * H);
        }
        d
    };
    let (l, r) = (side(-1.0), side(1.0));
    l.iter()
        .zip(&r)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// The breakpoints of σ (in e_p) and of Ω₁ (in e_v; Ω₅ has only ±1, so ±2 is no breakpoint of
/// c5, checked all the same).
const SIGMA_BREAKS: [f64; 4] = [-1.5, -0.5, 0.5, 1.5];
const OMEGA_BREAKS: [f64; 4] = [-2.0, -1.0, 1.0, 2.0];

/// τ evaluated on both sides of each breakpoint of σ: continuous with c3 and c5, jumping with
/// thesis (σ‴ jumps, ERRATA item 5).
#[test]
fn tau_numerically_across_the_breakpoints() {
    for b in SIGMA_BREAKS {
        let thesis = jump(|x| across(Instance::BoundedThesis, true, x), b);
        assert!(
            thesis > 1e-2,
            "thesis τ jumps by only {thesis} at e_p = {b}"
        );
        for inst in [Instance::BoundedC3, Instance::BoundedC5] {
            let j = jump(|x| across(inst, true, x), b);
            assert!(j < 1e-6, "{} τ jumps by {j} at e_p = {b}", inst.name());
        }
    }
}

/// τ and ω̇* of c3 and c5 are continuous across |e_v| = 1, 2 too (τ uses Ω to Ω‴, and Ω₁ is C³).
#[test]
fn tau_and_omega_star_dot_across_the_omega_breakpoints() {
    for inst in [Instance::BoundedC3, Instance::BoundedC5] {
        for b in OMEGA_BREAKS {
            let j = jump(|x| across(inst, false, x), b);
            println!("  {}: jump of τ, ω̇* across e_v = {b}: {j:.2e}", inst.name());
            assert!(j < 1e-6, "{} jumps by {j} at e_v = {b}", inst.name());
        }
    }
}

/// One derivative higher: ∂τ/∂e_p and ∂ω̇*/∂e_p jump across |e_p| = ½, 3/2 with c3 (σ⁗ jumps by
/// 60 there) and ∂/∂e_v across |e_v| = 1, 2 (Ω₁⁗ jumps by 1); with c5 (σ and Ω₅ C⁵) neither
/// does. The one-sided derivatives are second-order differences with step 1e-5, whose
/// truncation error (about h²·f‴, f‴ holding σ⁽⁶⁾ ≈ 1.5e4 at the joins) stays below 1e-5: c3
/// jumps by 1.2 to 2.3, c5 by less than 2e-7 (printed with `--nocapture`).
#[test]
fn derivatives_of_tau_jump_with_c3_and_not_with_c5() {
    let mut results = Vec::new();
    let mut c5 = MaxErr::new("c5: jump of ∂(τ, ω̇*)/∂e at the breakpoints", 1e-5);
    let mut c3 = MaxErr::new("c3: ∂(τ, ω̇*)/∂e jumps at every breakpoint", 0.0);
    for (along_p, breaks) in [(true, SIGMA_BREAKS), (false, OMEGA_BREAKS)] {
        let what = if along_p { "e_p" } else { "e_v" };
        for b in breaks {
            let j5 = slope_jump(|x| across(Instance::BoundedC5, along_p, x), b);
            let j3 = slope_jump(|x| across(Instance::BoundedC3, along_p, x), b);
            println!("  slope jump at {what} = {b:4}: c3 {j3:.3e}, c5 {j5:.3e}");
            c5.add(j5, || format!("{what} = {b}: {j5:e}"));
            c3.holds(j3 > 1e-2, || format!("{what} = {b}: only {j3:e}"));
        }
    }
    results.push(c5.report());
    results.push(c3.report());
    assert_all(results);
}

/// The generator's V̇ (`lyapunov_dot`) equals the closed form (5.7) (`lyapunov_dot_formula`) to
/// 1e-9 relative to max(1, |closed form|) for every bounded instance, at 2000 random states
/// each: random gains, errors on [−4, 4] per axis (every piece of σ, Ω, Ψ, ρ), a random
/// reference jet, r_l unit, ω_l ⊥ r_l.
#[test]
fn lyapunov_identity_for_every_bounded_instance() {
    let mut results = Vec::new();
    for inst in Instance::ALL {
        if inst.shaping().is_none() {
            continue;
        }
        let mut check = MaxErr::new(format!("V̇ = (5.7) load::{}", inst.name()), 1e-9);
        let mut rng = Rng::from_state(0x5EED_00C5);
        for _ in 0..2000 {
            let params = AnyParams {
                g: rng.uniform(9.0, 10.0),
                m: rng.uniform(0.3, 3.0),
                m_l: rng.uniform(0.05, 1.0),
                rope_length: rng.uniform(0.3, 3.0),
                k_r: rng.uniform(0.3, 5.0),
                w_r: rng.uniform(0.3, 5.0),
                k_w: rng.uniform(0.3, 5.0),
                w_w: rng.uniform(0.3, 5.0),
                k: rng.uniform(0.3, 3.0),
                d_max: 1.0,
                a_max: 1.0,
                ..AnyParams::default()
            };
            let mut jet = [[0.0; 3]; 5];
            for row in &mut jet {
                *row = rng.box_arr::<3>(1.0);
            }
            let (e_p, e_v) = (rng.box_arr::<3>(4.0), rng.box_arr::<3>(4.0));
            let r_l = rng.unit_vec::<3>();
            let w = rng.box_vec::<3>(3.0);
            let omega_l = w - r_l * r_l.dot(&w);
            let state = State {
                xi_d: [0.0; 3],
                xi_a: [0.0; 3],
                d: [0.0; 3],
                a: [0.0; 3],
                p_l: [0, 1, 2].map(|i| jet[0][i] + e_p[i]),
                v_l: [0, 1, 2].map(|i| jet[1][i] + e_v[i]),
                r_l: r_l.into(),
                omega_l: omega_l.into(),
            };
            let o = load::verification::eval(inst, &params, &state, &jet);
            let scale = o.lyapunov_dot_formula.abs().max(1.0);
            check.close(o.lyapunov_dot, o.lyapunov_dot_formula, scale, || {
                format!("e_p={e_p:?} e_v={e_v:?}: {:e}", o.lyapunov_dot)
            });
        }
        results.push(check.report());
    }
    assert_all(results);
}
