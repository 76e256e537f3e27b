//! What the thesis guarantees for a run, before it is flown (§3.3, §4.1, §5.4).
//!
//! The controllers need U = g e₃ + p̈*(t) + U_pv(e_p, e_v) ≠ 0 (U_l for the load; g e₂ in the
//! plane), with b(t) := g e₃ + p̈*(t):
//!
//! - **Linear law** U_pv = −k1 e_p − k2 e_v: U = 0 needs A x = b with A = [k1 I, k2 I],
//!   x = (e_p, e_v). The least V_pv = ½ xᵀ P x on that plane (P = [[I, w1 I], [w1 I, w2 I]],
//!   w1 = k2/(2k1), w2 = 1/k1, so per axis V = ½p² + w1 p v + ½w2 v²) is
//!   c(t) = ½ bᵀ (A P⁻¹ Aᵀ)⁻¹ b. V ≥ V_pv and V does not increase, so V(0) < inf_t c(t) keeps
//!   U ≠ 0 for all time (the thesis writes sup; only the infimum is safe).
//! - **Bounded law** (4.2): per axis |u| ≤ ρ̄ + kδ + M σ̄′ with ρ̄ = δ = σ̄′ = 1 for the shaping
//!   sets here and M = max |s/Ω₁′(s)| = 2√39/(26 − 3√39) (ERRATA 2), so ‖U_pv‖ ≤ √n (1 + k + M);
//!   if that is below inf_t ‖b(t)‖, U ≠ 0 from every initial state.
//! - **Load, positive tension** (§5.4): the summand w_r(1 − r_lᵀ r*_l) of V stays below V, so
//!   V(0) < w_r keeps r_lᵀ r*_l > 0, hence T_l > 0.
//!
//! All three are sufficient conditions: a run can keep U ≠ 0 and a taut rope without them.

use crate::Trajectory;
use nalgebra::{DMatrix, DVector, Vector3};
use serde_json::{json, Value};
use slung_runtime::sizing::ShapingBounds;
use slung_runtime::PositionLaw;

/// b(t) = g e_up + p̈*(t) over the run, sampled every `dt` (n = 3, or the b₁–b₃ plane for n = 2).
pub fn b_samples(
    traj: &dyn Trajectory,
    g: f64,
    t_end: f64,
    dt: f64,
    n: usize,
) -> Vec<(f64, DVector<f64>)> {
    let steps = (t_end / dt).ceil().max(0.0) as usize;
    (0..=steps)
        .map(|k| {
            let t = (k as f64 * dt).min(t_end);
            let a: Vector3<f64> = traj.jet(t)[2];
            let b = if n == 2 {
                DVector::from_vec(vec![a.x, g + a.z])
            } else {
                DVector::from_vec(vec![a.x, a.y, g + a.z])
            };
            (t, b)
        })
        .collect()
}

/// (A P⁻¹ Aᵀ)⁻¹ of the linear law in n dimensions.
pub fn linear_weight(k1: f64, k2: f64, n: usize) -> DMatrix<f64> {
    let w1 = k2 / (2.0 * k1);
    let w2 = 1.0 / k1;
    let i = DMatrix::<f64>::identity(n, n);
    let mut a = DMatrix::<f64>::zeros(n, 2 * n);
    a.view_mut((0, 0), (n, n)).copy_from(&(&i * k1));
    a.view_mut((0, n), (n, n)).copy_from(&(&i * k2));
    let mut p = DMatrix::<f64>::zeros(2 * n, 2 * n);
    p.view_mut((0, 0), (n, n)).copy_from(&i);
    p.view_mut((0, n), (n, n)).copy_from(&(&i * w1));
    p.view_mut((n, 0), (n, n)).copy_from(&(&i * w1));
    p.view_mut((n, n), (n, n)).copy_from(&(&i * w2));
    let p_inv = p
        .try_inverse()
        .expect("P is positive definite when 4 k1 > k2²");
    (&a * p_inv * a.transpose())
        .try_inverse()
        .expect("A P⁻¹ Aᵀ is positive definite")
}

/// The per-axis bound ρ̄ + kδ + M σ̄′ of the bounded law and its constants
/// ([`ShapingBounds::of`]: known for thesis, smooth, c3 and c5; the tests below check them
/// against the generated functions).
pub fn bounded_axis_bound(k: f64, c: &ShapingBounds) -> (f64, [(&'static str, f64); 4]) {
    (
        c.axis_bound(k),
        [
            ("rho_bar", c.rho_bar),
            ("delta", c.sigma_bar),
            ("sigma_prime_bar", c.d_sigma_bar),
            ("M", c.omega_ratio),
        ],
    )
}

/// What was observed along the run, to set beside the guarantees.
#[derive(Clone, Copy, Debug, Default)]
pub struct Observed {
    /// V at t = 0.
    pub v0: f64,
    /// max ‖U_pv‖ and min ‖U‖ (U_l for the load) over the samples (m/s²).
    pub max_upv: f64,
    pub min_force: f64,
    /// Smallest tension (N), for the load.
    pub min_tension_n: Option<f64>,
}

/// The guarantees object of summary.json. With the disturbance observers (`d_max`: the bound
/// of ‖d̂‖, docs/adaptive.md) U_l = U_pv + g e₃ + p̈* − d̂: the bounded law's condition becomes
/// B + d_max < inf ‖b‖; the linear law's sublevel argument and the tension argument of §5.4
/// (V decreasing) do not cover the estimates' transient, so they give no guarantee then.
pub fn evaluate(
    law: &PositionLaw,
    b: &[(f64, DVector<f64>)],
    w_r: Option<f64>,
    observed: &Observed,
    d_max: Option<f64>,
) -> Value {
    let n = b.first().map_or(3, |s| s.1.len());
    let (b_inf, b_inf_at) = b
        .iter()
        .map(|(t, b)| (b.norm(), *t))
        .fold((f64::INFINITY, 0.0), |m, x| if x.0 < m.0 { x } else { m });
    let v0 = observed.v0;
    let mut out = serde_json::Map::new();
    out.insert("law".into(), json!(law.name()));
    out.insert("dimension".into(), json!(n));
    out.insert("inf_b_norm".into(), json!(b_inf));
    out.insert("inf_b_norm_at_s".into(), json!(b_inf_at));
    out.insert("v0".into(), json!(v0));
    out.insert("observed_max_upv_norm".into(), json!(observed.max_upv));
    out.insert("observed_min_force_norm".into(), json!(observed.min_force));
    let constants = law.shaping().and_then(ShapingBounds::of);
    let nonzero = match (*law, constants) {
        (PositionLaw::Linear { k1, k2 }, _) => {
            let w = linear_weight(k1, k2, n);
            let (c_inf, c_at) = b
                .iter()
                .map(|(t, b)| (0.5 * b.dot(&(&w * b)), *t))
                .fold((f64::INFINITY, 0.0), |m, x| if x.0 < m.0 { x } else { m });
            let holds = v0 < c_inf && d_max.is_none();
            out.insert(
                "linear".into(),
                json!({
                    "k1": k1, "k2": k2, "w1": k2 / (2.0 * k1), "w2": 1.0 / k1,
                    "c_inf": c_inf, "c_inf_at_s": c_at,
                    "v0_below_c_inf": holds,
                }),
            );
            out.insert("bounded".into(), Value::Null);
            if d_max.is_some() {
                out.insert(
                    "note".into(),
                    json!(
                        "with the observers the linear law's sublevel argument does not bound U_l"
                    ),
                );
                out.insert("force_nonzero_guaranteed".into(), Value::Null);
                return finish(out, w_r, observed, v0, d_max);
            }
            holds
        }
        (PositionLaw::Bounded { k, shaping }, None) => {
            // The constants ρ̄, δ, σ̄′, M are proved for the thesis's sets only; a set of the
            // user's gets no guarantee rather than a wrong one.
            out.insert("linear".into(), Value::Null);
            out.insert(
                "bounded".into(),
                json!({
                    "k": k,
                    "shaping": shaping.name(),
                    "bound_below_inf_b": null,
                    "note": "the bound's constants are known for the shaping sets thesis, smooth, c3 and c5 only",
                }),
            );
            out.insert("force_nonzero_guaranteed".into(), Value::Null);
            return finish(out, w_r, observed, v0, d_max);
        }
        (PositionLaw::Bounded { k, .. }, Some(c)) => {
            let (axis, constants) = bounded_axis_bound(k, &c);
            let norm = (n as f64).sqrt() * axis;
            let holds = norm + d_max.unwrap_or(0.0) < b_inf;
            let mut m = serde_json::Map::new();
            m.insert("k".into(), json!(k));
            m.insert("d_max".into(), json!(d_max));
            for (name, v) in constants {
                m.insert(name.into(), json!(v));
            }
            m.insert("per_axis_bound".into(), json!(axis));
            m.insert("upv_norm_bound".into(), json!(norm));
            m.insert("bound_below_inf_b".into(), json!(holds));
            out.insert("linear".into(), Value::Null);
            out.insert("bounded".into(), Value::Object(m));
            holds
        }
    };
    out.insert("force_nonzero_guaranteed".into(), json!(nonzero));
    finish(out, w_r, observed, v0, d_max)
}

/// The tension part of the guarantees (§5.4), which holds for every law.
fn finish(
    mut out: serde_json::Map<String, Value>,
    w_r: Option<f64>,
    observed: &Observed,
    v0: f64,
    d_max: Option<f64>,
) -> Value {
    out.insert(
        "tension".into(),
        match w_r {
            Some(w_r) => json!({
                "w_r": w_r,
                "v0_below_w_r": v0 < w_r,
                "observed_min_tension_n": observed.min_tension_n,
            }),
            None => Value::Null,
        },
    );
    // Along the true loop V̇ = W + ψ·(d̃, ã): V need not decrease while the estimates
    // converge, and V(0) < w_r no longer keeps 1 − r_l·r* below 1.
    out.insert(
        "tension_positive_guaranteed".into(),
        match w_r {
            Some(w_r) if d_max.is_none() => json!(v0 < w_r),
            _ => Value::Null,
        },
    );
    Value::Object(out)
}
