//! The shaping functions of the bounded law (§4.1, §4.2), generic over the dual type: σ, ∫₀ˢσ,
//! ρ (= σ in every set) and Ω (= Ω₁) of the sets `thesis`, `smooth` and `c3` of
//! `derivations/shaping.rs`. Only the values are written; σ′, Ω′ and every higher derivative
//! come from evaluating them at dual numbers ([`sigma_with_derivative`],
//! [`omega_with_derivative`]). The pieces are chosen by the real part, so all dual components
//! follow the piece the value lies in.

use num_dual::first_derivative;

use super::Scalar;
use crate::hand::Shaping;

/// σ(s) of the set.
pub fn sigma<D: Scalar>(shaping: Shaping, s: D) -> D {
    match shaping {
        Shaping::Thesis => thesis::sigma(s),
        Shaping::Smooth => smooth::sigma(s),
        Shaping::C3 => c3::sigma(s),
    }
}

/// ∫₀ˢ σ, for the Lyapunov function V = k∫₀ᵖσ + ½(Ω(v) + σ(p))² (§4.1).
pub fn sigma_int<D: Scalar>(shaping: Shaping, s: D) -> D {
    match shaping {
        Shaping::Thesis => thesis::sigma_int(s),
        Shaping::Smooth => smooth::sigma_int(s),
        Shaping::C3 => c3::sigma_int(s),
    }
}

/// ρ(s), the saturation of the whole law: ρ = σ in every set (§4.2).
pub fn rho<D: Scalar>(shaping: Shaping, s: D) -> D {
    sigma(shaping, s)
}

/// Ω(s): Ω₁ in every set.
pub fn omega<D: Scalar>(_shaping: Shaping, s: D) -> D {
    omega_1(s)
}

/// Ω(s) − s, without cancellation (Ψ needs it near |s| = 1).
pub fn omega_excess<D: Scalar>(_shaping: Shaping, s: D) -> D {
    omega_1_excess(s)
}

/// (σ(s), σ′(s)) by forward differentiation at `Dual<D>`.
pub fn sigma_with_derivative<D: Scalar>(shaping: Shaping, s: D) -> (D, D) {
    first_derivative(|x| sigma(shaping, x), s)
}

/// (Ω(s), Ω′(s)) by forward differentiation at `Dual<D>`.
pub fn omega_with_derivative<D: Scalar>(shaping: Shaping, s: D) -> (D, D) {
    first_derivative(|x| omega(shaping, x), s)
}

/// Ω₁ of §4.2: identity on [−1, 1], quartic to ±2, cubic beyond; C³.
pub fn omega_1<D: Scalar>(s: D) -> D {
    s + omega_1_excess(s)
}

/// Ω₁(s) − s: ±(|s| − 1)⁴/24 for 1 < |s| ≤ 2 (the thesis's quartic
/// (s⁴ − 4s³ + 6s² + 20s + 1)/24 is s + (s − 1)⁴/24), the thesis's cubic minus s beyond.
pub fn omega_1_excess<D: Scalar>(s: D) -> D {
    let x = s.re();
    if x < -2.0 {
        (s.powi(3) * 4.0 + s.powi(2) * 18.0 + s * 28.0 + 15.0) / 24.0
    } else if x < -1.0 {
        -(s + 1.0).powi(4) / 24.0
    } else if x <= 1.0 {
        D::from(0.0)
    } else if x <= 2.0 {
        (s - 1.0).powi(4) / 24.0
    } else {
        (s.powi(3) * 4.0 - s.powi(2) * 18.0 + s * 28.0 - 15.0) / 24.0
    }
}

/// The thesis's piecewise-polynomial σ (§4.2): identity on [−½, ½], ±1 beyond ±3/2; only C²
/// (ERRATA item 5).
pub mod thesis {
    use super::Scalar;

    pub fn sigma<D: Scalar>(s: D) -> D {
        let x = s.re();
        if x < -1.5 {
            D::from(-1.0)
        } else if x < -0.5 {
            -s.powi(4) * 0.5 - s.powi(3) * 2.0 - s.powi(2) * 2.25 - 5.0 / 32.0
        } else if x <= 0.5 {
            s
        } else if x <= 1.5 {
            s.powi(4) * 0.5 - s.powi(3) * 2.0 + s.powi(2) * 2.25 + 5.0 / 32.0
        } else {
            D::from(1.0)
        }
    }

    pub fn sigma_int<D: Scalar>(s: D) -> D {
        let x = s.re();
        if x < -1.5 {
            -s - 21.0 / 40.0
        } else if x < -0.5 {
            -s.powi(5) * 0.1 - s.powi(4) * 0.5 - s.powi(3) * 0.75 - s * (5.0 / 32.0) - 3.0 / 160.0
        } else if x <= 0.5 {
            s.powi(2) * 0.5
        } else if x <= 1.5 {
            s.powi(5) * 0.1 - s.powi(4) * 0.5 + s.powi(3) * 0.75 + s * (5.0 / 32.0) - 3.0 / 160.0
        } else {
            s - 21.0 / 40.0
        }
    }
}

/// σ(s) = s/√(1+s²) (§4.2), smooth, strictly inside (−1, 1).
pub mod smooth {
    use super::Scalar;

    pub fn sigma<D: Scalar>(s: D) -> D {
        s / (s * s + 1.0).sqrt()
    }

    /// √(1+s²) − 1, written as s²/(√(1+s²) + 1) to keep its digits near 0.
    pub fn sigma_int<D: Scalar>(s: D) -> D {
        s * s / ((s * s + 1.0).sqrt() + 1.0)
    }
}

/// The C³ σ of `derivations/shaping.rs`: identity on [−½, ½], ±1 beyond ±3/2, and between,
/// with t = |s| − ½, ±(½ + t − (5/2)t⁴ + 3t⁵ − t⁶).
pub mod c3 {
    use super::Scalar;

    fn rise<D: Scalar>(t: D) -> D {
        t + 0.5 - t.powi(4) * 2.5 + t.powi(5) * 3.0 - t.powi(6)
    }

    fn rise_int<D: Scalar>(t: D) -> D {
        t * 0.5 + 0.125 + t.powi(2) * 0.5 - t.powi(5) * 0.5 + t.powi(6) * 0.5 - t.powi(7) / 7.0
    }

    pub fn sigma<D: Scalar>(s: D) -> D {
        let x = s.re();
        if x < -1.5 {
            D::from(-1.0)
        } else if x < -0.5 {
            -rise(-s - 0.5)
        } else if x <= 0.5 {
            s
        } else if x <= 1.5 {
            rise(s - 0.5)
        } else {
            D::from(1.0)
        }
    }

    pub fn sigma_int<D: Scalar>(s: D) -> D {
        let x = s.re();
        if x < -1.5 {
            -s + (55.0 / 56.0 - 1.5)
        } else if x < -0.5 {
            rise_int(-s - 0.5)
        } else if x <= 0.5 {
            s.powi(2) * 0.5
        } else if x <= 1.5 {
            rise_int(s - 0.5)
        } else {
            s + (55.0 / 56.0 - 1.5)
        }
    }
}
