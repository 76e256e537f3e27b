//! Position laws for the double integrator ė_p = e_v, ė_v = u (§3.2, §4.1), generic over the
//! dual type, with their Lyapunov functions V and the closed forms of L_fV; and their
//! componentwise application U_pv, V_pv (§3.1, §4.2). As in `derivations/position_laws.rs`.

use nalgebra::Vector3;
use num_dual::{first_derivative, Dual};

use super::shaping;
use super::Scalar;
use crate::hand::{PositionLaw, Shaping};

/// u(p, v): −k₁p − k₂v (§3.2), or the bounded law (4.2)
/// u = −ρ(Ω(v) + σ(p)) − kΨσ(p)/Ω′(v) − σ′(p)v/Ω′(v).
pub fn u<D: Scalar>(law: &PositionLaw, p: D, v: D) -> D {
    match *law {
        PositionLaw::Linear { k1, k2 } => -p * k1 - v * k2,
        PositionLaw::Bounded { k, shaping } => {
            let (sigma, d_sigma) = shaping::sigma_with_derivative(shaping, p);
            let (omega, d_omega) = shaping::omega_with_derivative(shaping, v);
            -shaping::rho(shaping, omega + sigma)
                - psi_given_sigma(shaping, sigma, v) * sigma * k / d_omega
                - d_sigma * v / d_omega
        }
    }
}

/// Ψ(p, v) of §4.1 with the cases of ERRATA item 1: 1 for |v| ≤ 1, otherwise
/// (v + σ)/(Ω + σ), computed as 1/(1 + (Ω(v) − v)/(v + σ(p))) so that its derivatives do not
/// cancel near the corner |p| ≥ 3/2, v → ∓1 (derivations/ERRATA.md).
pub fn psi<D: Scalar>(shaping: Shaping, p: D, v: D) -> D {
    psi_given_sigma(shaping, shaping::sigma(shaping, p), v)
}

/// Ψ from σ(p) and v.
fn psi_given_sigma<D: Scalar>(shaping: Shaping, sigma: D, v: D) -> D {
    let x = v.re();
    if (-1.0..=1.0).contains(&x) {
        D::from(1.0)
    } else {
        (shaping::omega_excess(shaping, v) / (v + sigma) + 1.0).recip()
    }
}

/// V(p, v): ½p² + w₁pv + ½w₂v² with w₁ = k₂/(2k₁), w₂ = 1/k₁ (rule 1 of §3.2), or
/// k∫₀ᵖσ + ½(Ω(v) + σ(p))² (§4.1).
pub fn lyapunov<D: Scalar>(law: &PositionLaw, p: D, v: D) -> D {
    match *law {
        PositionLaw::Linear { k1, k2 } => {
            let w1 = k2 / (2.0 * k1);
            let w2 = 1.0 / k1;
            p * p * 0.5 + p * v * w1 + v * v * (0.5 * w2)
        }
        PositionLaw::Bounded { k, shaping } => {
            let z = shaping::omega(shaping, v) + shaping::sigma(shaping, p);
            shaping::sigma_int(shaping, p) * k + z * z * 0.5
        }
    }
}

/// ∂V/∂v (p, v), forward-differentiated at `Dual<D>`.
pub fn lyapunov_d_v<D: Scalar>(law: &PositionLaw, p: D, v: D) -> D {
    first_derivative(|v| lyapunov(law, Dual::from_re(p), v), v).1
}

/// The closed form of L_fV: −k₂V (rule 1, §3.2), or −kσ² − Ω′(v) z ρ(z), z = Ω(v) + σ(p)
/// (§4.1).
pub fn lie_derivative<D: Scalar>(law: &PositionLaw, p: D, v: D) -> D {
    match *law {
        PositionLaw::Linear { k2, .. } => -lyapunov(law, p, v) * k2,
        PositionLaw::Bounded { k, shaping } => {
            let sigma = shaping::sigma(shaping, p);
            let (omega, d_omega) = shaping::omega_with_derivative(shaping, v);
            let z = omega + sigma;
            -sigma * sigma * k - d_omega * z * shaping::rho(shaping, z)
        }
    }
}

/// U_pv(e_p, e_v): the law on each axis (§3.1).
pub fn u_pv<D: Scalar>(law: &PositionLaw, e_p: &Vector3<D>, e_v: &Vector3<D>) -> Vector3<D> {
    Vector3::from_fn(|i, _| u(law, e_p[i], e_v[i]))
}

/// V_pv = Σᵢ V(e_p,i, e_v,i) (§3.1).
pub fn v_pv<D: Scalar>(law: &PositionLaw, e_p: &Vector3<D>, e_v: &Vector3<D>) -> D {
    (0..3).fold(D::from(0.0), |sum, i| sum + lyapunov(law, e_p[i], e_v[i]))
}

/// (∂V_pv/∂e_v)ᵀ: V_pv is a sum over the axes, so its gradient in e_v is ∂V/∂v on each axis.
pub fn dv_pv_de_v<D: Scalar>(law: &PositionLaw, e_p: &Vector3<D>, e_v: &Vector3<D>) -> Vector3<D> {
    Vector3::from_fn(|i, _| lyapunov_d_v(law, e_p[i], e_v[i]))
}

/// L_f₁V_pv = Σᵢ L_fV(e_p,i, e_v,i), from the law's closed form.
pub fn lie_v_pv<D: Scalar>(law: &PositionLaw, e_p: &Vector3<D>, e_v: &Vector3<D>) -> D {
    (0..3).fold(D::from(0.0), |sum, i| {
        sum + lie_derivative(law, e_p[i], e_v[i])
    })
}
