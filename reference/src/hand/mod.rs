//! Hand-written reference implementation of the thesis's explicit formulas, over nalgebra.
//!
//! It is an independent check of the generated controllers: every quantity is written the way
//! it is printed in the thesis (equation numbers in the doc comments), with the misprints below
//! corrected. The tests in `reference/tests/hand_reference.rs` check it against the reference
//! cases, the Lyapunov identities, finite differences along the closed loop, and the shaping
//! functions' derivatives.
//!
//! # Misprints (and the test that shows each)
//!
//! Corrected in the implementation:
//!
//! - **Ψ (§4.1), cases swapped** (ERRATA 1). Implemented: Ψ = 1 for |e_v| ≤ 1 and
//!   (e_v + σ(e_p))/(Ω(e_v) + σ(e_p)) otherwise ([`law::psi`]). `printed_psi_breaks_the_identity`:
//!   with the printed Ψ, V_p e_v + V_v u differs from −kσ² − Ω′(Ω+σ)ρ(Ω+σ) by up to 30 % on
//!   e_p ∈ [−3, 3], e_v ∈ [−6, 6] (k = 3), by 1e-15 with the corrected one; with the printed Ψ
//!   `reference_cases_match` fails (relative error 0.38 in dU_l of load_bounded_smooth case 1).
//! - **M (§4.2)** (ERRATA 2): max |s/Ω₁′(s)| = 2√39/(26 − 3√39) ≈ 1.719200 at s = √(13/3), not
//!   2√29/(26 − 3√39) ≈ 1.4825 ([`shaping::omega_1_ratio_bound`]).
//!   `omega_1_ratio_bound_is_the_maximum` (dense scan); `bounded_law_bound` checks |u| ≤ 1 + k + M.
//! - **The thesis σ is only C²** (ERRATA 5): σ‴ jumps by 6 (in magnitude) at |s| = ½ and 3/2,
//!   so Ü_l, ω̇*_l and τ of the load chain jump there (Ü_l by 6e_v³/Ω′(e_v) = 2.058 at e_v = 0.7);
//!   [`Shaping::C3`] removes the jumps. `shaping_continuity`,
//!   `load_chain_continuity_across_sigma_breakpoints`.
//!
//! Misprints with no effect on the implemented formulas:
//!
//! - Proof of Proposition 2.2: ė_θ = −k‖S(r)r*‖² **+** (1/w) ∂V_pv/∂e_v (I − rrᵀ)U (ERRATA 3).
//!   (2.16) is right as printed: `quad3d_lyapunov_identity` (dV by the chain rule = (2.20)).
//! - §4.1 slips (ERRATA 6): "Ψ(e_v) = e_v on [−δ, δ]" means Ω(e_v) = e_v; "for e_v < δ" means
//!   e_v < −δ; "σ(e_v) ∈ [−δ, δ], Ω′(e_p) ≥ 1" has the arguments swapped; in §2.2.1
//!   −wk(r*ᵀS(1)r) lacks its square ((2.12) has it); the saturation example's "−L for s < A"
//!   means s < −A.
//! - §2.3, the expanded Euler-angle matrix: entry (2,3) is printed −cψ sφ + sψ sθ sφ; it is
//!   −cψ sφ + sψ sθ cφ. `euler_matrix_as_printed` (R is an input here, so nothing uses it).
//! - (5.4): "∂Upv/∂u_vl ė_vl" in the last bracket means ∂Upv/∂e_vl ė_vl. The bracket is
//!   ë_v = d/dt Upv + (ṙrᵀ + rṙᵀ)U_l − (I − rrᵀ)U̇_l (= rrᵀU̇_l + (ṙrᵀ + rṙᵀ)U_l − p⃛*; nothing is
//!   missing). `load_finite_differences` (Ü_l against the difference of U̇_l along the flow).
//! - Small: Proposition 2.1 asks p*(t) ∈ R³ (it is R²); §3.2 "ce^{−k₂}" is ce^{−k₂t}; §4.2
//!   writes ∂Ψ(ε, e_v)/∂e_v for ∂Ψ(e_p, e_v)/∂e_v; the OCR of ṙ_l in §5 reads
//!   (I − r_l r_lᵀ/L²)(v − v_l)/L, which is (I − r_l r_lᵀ)(v − v_l)/L.
//!
//! Checked and right as printed: σ, ρ, Ω₁ of §4.2 with their derivatives and ∫σ; the smooth σ's
//! derivatives; the first partials of u and Ψ in §4.2 and the linearisation −(1+k)e_p − 2e_v;
//! rule 1 of §3.2 (L_fV = −k₂V, `law_lie_derivative_identity`) and the general solution P of
//! PA + AᵀP = Q there (by hand); (2.7)–(2.12), (2.15)–(2.20); U̇_l, Ü_l (5.4), ṙ*_l, r̈*_l, ω*_l, ω̇*_l, τ (5.6), V (5.5) and (5.7); the force on
//! the vehicle of §5.3 (`load_vehicle_force_matches_two_body_model`: against (5.1)–(5.2) the rope
//! length is kept and S(r_l)(p̈ − p̈_l)/L = S(r_l)τ).
//!
//! Second partials of u (not printed) are derived here by the product rule and checked against
//! finite differences (`law_partials_match_finite_differences`).

pub mod law;
pub mod load;
pub mod quad2d;
pub mod quad3d;
pub mod shaping;

use nalgebra::{Matrix3, SVector, Vector3};

pub use law::{psi, PositionLaw, Second, VectorSecond};
pub use load::{LoadCommand, LoadOutputs, LoadParams, LoadRates, LoadState};
pub use quad2d::{Quad2dOutputs, Quad2dParams, Quad2dRates, Quad2dState};
pub use quad3d::{Quad3dCommand, Quad3dOutputs, Quad3dParams, Quad3dRates, Quad3dState};
pub use shaping::{Derivs2, Derivs3, Shaping, Unsupported};

/// The desired trajectory's jet at one time: p*, ṗ*, p̈*, p⃛*, p⁗* (the quadcopter chains use
/// the first four; the load chain all five).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference<const N: usize> {
    pub pos: SVector<f64, N>,
    pub vel: SVector<f64, N>,
    pub acc: SVector<f64, N>,
    pub jerk: SVector<f64, N>,
    pub snap: SVector<f64, N>,
}

impl<const N: usize> Reference<N> {
    /// From up to five derivatives in order p*, ṗ*, p̈*, …; missing ones are zero.
    pub fn from_derivatives(derivatives: &[SVector<f64, N>]) -> Self {
        let get = |k: usize| derivatives.get(k).copied().unwrap_or_else(SVector::zeros);
        Reference {
            pos: get(0),
            vel: get(1),
            acc: get(2),
            jerk: get(3),
            snap: get(4),
        }
    }

    /// The jet at time t + h to first order: p*⁽ᵏ⁾ + h p*⁽ᵏ⁺¹⁾, with the top derivative
    /// (index `top`, 3 for p⃛*, 4 for p⁗*) kept fixed and those above it zero.
    pub fn shifted(&self, h: f64, top: usize) -> Self {
        let d = [self.pos, self.vel, self.acc, self.jerk, self.snap];
        let next = |k: usize| {
            if k < top {
                d[k] + d[k + 1] * h
            } else if k == top {
                d[k]
            } else {
                SVector::zeros()
            }
        };
        Reference {
            pos: next(0),
            vel: next(1),
            acc: next(2),
            jerk: next(3),
            snap: next(4),
        }
    }
}

/// An output value: a scalar or a vector.
#[derive(Clone, Debug, PartialEq)]
pub enum OutputValue {
    Scalar(f64),
    Vector(Vec<f64>),
}

impl OutputValue {
    /// The components (one for a scalar).
    pub fn components(&self) -> Vec<f64> {
        match self {
            OutputValue::Scalar(x) => vec![*x],
            OutputValue::Vector(v) => v.clone(),
        }
    }
}

impl From<f64> for OutputValue {
    fn from(x: f64) -> Self {
        OutputValue::Scalar(x)
    }
}

impl<const N: usize> From<&SVector<f64, N>> for OutputValue {
    fn from(v: &SVector<f64, N>) -> Self {
        OutputValue::Vector(v.iter().copied().collect())
    }
}

/// The skew-symmetric matrix S(a) with S(a) b = a × b.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    a.cross_matrix()
}
