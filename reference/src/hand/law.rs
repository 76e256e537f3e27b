//! Position laws u(e_p, e_v) for a scalar double integrator ė_p = e_v, ė_v = u (§3.2, §4.1),
//! with their Lyapunov functions, applied componentwise to vectors (§4.2, (3.1)).

use nalgebra::SVector;

use super::shaping::Shaping;

/// A scalar function of (p, v) with its gradient and Hessian.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Second {
    pub value: f64,
    pub d_p: f64,
    pub d_v: f64,
    pub d_pp: f64,
    pub d_pv: f64,
    pub d_vv: f64,
}

/// The position law of the double integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PositionLaw {
    /// u = −k1 p − k2 v with V = ½p² + w1 p v + ½w2 v², w1 = k2/(2k1), w2 = 1/k1 (rule 1, §3.2).
    Linear { k1: f64, k2: f64 },
    /// The bounded law (4.2) with V = k∫₀ᵖσ + ½(Ω(v) + σ(p))² (§4.1).
    Bounded { k: f64, shaping: Shaping },
}

impl TryFrom<slung_runtime::law::PositionLaw> for PositionLaw {
    type Error = super::shaping::Unsupported;
    fn try_from(law: slung_runtime::law::PositionLaw) -> Result<Self, Self::Error> {
        Ok(match law {
            slung_runtime::law::PositionLaw::Linear { k1, k2 } => PositionLaw::Linear { k1, k2 },
            slung_runtime::law::PositionLaw::Bounded { k, shaping } => PositionLaw::Bounded {
                k,
                shaping: shaping.try_into()?,
            },
        })
    }
}

/// The other way, for tests that drive the generated chains with the reference's laws: a set
/// the derivations no longer define is refused.
impl TryFrom<PositionLaw> for slung_runtime::law::PositionLaw {
    type Error = super::shaping::Unsupported;
    fn try_from(law: PositionLaw) -> Result<Self, Self::Error> {
        Ok(match law {
            PositionLaw::Linear { k1, k2 } => slung_runtime::law::PositionLaw::Linear { k1, k2 },
            PositionLaw::Bounded { k, shaping } => slung_runtime::law::PositionLaw::Bounded {
                k,
                shaping: slung_runtime::law::Shaping::from_name(shaping.name())
                    .ok_or(super::shaping::Unsupported(shaping.name()))?,
            },
        })
    }
}

impl PositionLaw {
    /// u(p, v) with its first and second partials.
    pub fn control(&self, p: f64, v: f64) -> Second {
        match *self {
            PositionLaw::Linear { k1, k2 } => Second {
                value: -k1 * p - k2 * v,
                d_p: -k1,
                d_v: -k2,
                ..Second::default()
            },
            PositionLaw::Bounded { k, shaping } => bounded_control(k, shaping, p, v),
        }
    }

    /// V(p, v) with its gradient and Hessian.
    pub fn lyapunov(&self, p: f64, v: f64) -> Second {
        match *self {
            PositionLaw::Linear { k1, k2 } => linear_lyapunov(k1, k2, p, v),
            PositionLaw::Bounded { k, shaping } => bounded_lyapunov(k, shaping, p, v),
        }
    }

    /// L_fV = V_p v + V_v u along the closed loop ṗ = v, v̇ = u(p, v).
    pub fn lie_derivative(&self, p: f64, v: f64) -> f64 {
        let lyap = self.lyapunov(p, v);
        lyap.d_p * v + lyap.d_v * self.control(p, v).value
    }

    /// The closed form of L_fV: −k2 V (rule 1, §3.2), or −kσ² − Ω′(Ω+σ)ρ(Ω+σ) (§4.1).
    pub fn lie_derivative_closed_form(&self, p: f64, v: f64) -> f64 {
        match *self {
            PositionLaw::Linear { k2, .. } => -k2 * self.lyapunov(p, v).value,
            PositionLaw::Bounded { k, shaping } => {
                let sigma = shaping.sigma(p).value;
                let omega = shaping.omega(v);
                let s = omega.value + sigma;
                -k * sigma * sigma - omega.d1 * s * shaping.rho(s).value
            }
        }
    }

    /// Upv(e_p, e_v) ∈ Rᴺ applied componentwise, with the diagonals of its Jacobians.
    pub fn vector_control<const N: usize>(
        &self,
        e_p: &SVector<f64, N>,
        e_v: &SVector<f64, N>,
    ) -> VectorSecond<N> {
        VectorSecond::from_fn(|i| self.control(e_p[i], e_v[i]))
    }

    /// V_pv(e_p, e_v) = Σᵢ V(e_p,i, e_v,i) with gradient and (diagonal) Hessian blocks.
    pub fn vector_lyapunov<const N: usize>(
        &self,
        e_p: &SVector<f64, N>,
        e_v: &SVector<f64, N>,
    ) -> VectorSecond<N> {
        VectorSecond::from_fn(|i| self.lyapunov(e_p[i], e_v[i]))
    }

    /// L_f1V_pv = ∂V_pv/∂e_p e_v + ∂V_pv/∂e_v Upv.
    pub fn vector_lie_derivative<const N: usize>(
        &self,
        e_p: &SVector<f64, N>,
        e_v: &SVector<f64, N>,
    ) -> f64 {
        (0..N).map(|i| self.lie_derivative(e_p[i], e_v[i])).sum()
    }
}

/// A componentwise function of (e_p, e_v) ∈ Rᴺ × Rᴺ: the i-th entries of `value`, `d_p`, …
/// are those of the scalar function of (e_p,i, e_v,i), so the Jacobians are `diag(d_p)` etc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VectorSecond<const N: usize> {
    pub value: SVector<f64, N>,
    pub d_p: SVector<f64, N>,
    pub d_v: SVector<f64, N>,
    pub d_pp: SVector<f64, N>,
    pub d_pv: SVector<f64, N>,
    pub d_vv: SVector<f64, N>,
}

impl<const N: usize> VectorSecond<N> {
    fn from_fn(f: impl Fn(usize) -> Second) -> Self {
        let parts: [Second; N] = std::array::from_fn(f);
        let pick = |g: fn(&Second) -> f64| SVector::<f64, N>::from_fn(|i, _| g(&parts[i]));
        VectorSecond {
            value: pick(|s| s.value),
            d_p: pick(|s| s.d_p),
            d_v: pick(|s| s.d_v),
            d_pp: pick(|s| s.d_pp),
            d_pv: pick(|s| s.d_pv),
            d_vv: pick(|s| s.d_vv),
        }
    }

    /// Sum of the values (for V_pv).
    pub fn total(&self) -> f64 {
        self.value.sum()
    }

    /// The time derivative along (ė_p, ė_v): d_p ∘ ė_p + d_v ∘ ė_v.
    pub fn rate(&self, de_p: &SVector<f64, N>, de_v: &SVector<f64, N>) -> SVector<f64, N> {
        self.d_p.component_mul(de_p) + self.d_v.component_mul(de_v)
    }

    /// d/dt(∂f/∂e_p) = f_pp ∘ ė_p + f_pv ∘ ė_v (the componentwise form printed after (5.4)).
    pub fn d_p_rate(&self, de_p: &SVector<f64, N>, de_v: &SVector<f64, N>) -> SVector<f64, N> {
        self.d_pp.component_mul(de_p) + self.d_pv.component_mul(de_v)
    }

    /// d/dt(∂f/∂e_v) = f_pv ∘ ė_p + f_vv ∘ ė_v.
    pub fn d_v_rate(&self, de_p: &SVector<f64, N>, de_v: &SVector<f64, N>) -> SVector<f64, N> {
        self.d_pv.component_mul(de_p) + self.d_vv.component_mul(de_v)
    }
}

/// V = ½p² + w1 p v + ½w2 v² with w1 = k2/(2k1), w2 = 1/k1 (rule 1, §3.2).
fn linear_lyapunov(k1: f64, k2: f64, p: f64, v: f64) -> Second {
    let w1 = k2 / (2.0 * k1);
    let w2 = 1.0 / k1;
    Second {
        value: 0.5 * p * p + w1 * p * v + 0.5 * w2 * v * v,
        d_p: p + w1 * v,
        d_v: w1 * p + w2 * v,
        d_pp: 1.0,
        d_pv: w1,
        d_vv: w2,
    }
}

/// V = k∫₀ᵖσ + ½(Ω(v) + σ(p))² (§4.1).
fn bounded_lyapunov(k: f64, shaping: Shaping, p: f64, v: f64) -> Second {
    let sigma = shaping.sigma(p);
    let omega = shaping.omega(v);
    let s = omega.value + sigma.value;
    Second {
        value: k * shaping.sigma_integral(p) + 0.5 * s * s,
        d_p: k * sigma.value + s * sigma.d1,
        d_v: s * omega.d1,
        d_pp: k * sigma.d1 + sigma.d1 * sigma.d1 + s * sigma.d2,
        d_pv: sigma.d1 * omega.d1,
        d_vv: omega.d1 * omega.d1 + s * omega.d2,
    }
}

/// Ψ(p, v) = 1 for |v| ≤ 1, (v + σ(p))/(Ω(v) + σ(p)) otherwise (§4.1 with ERRATA item 1:
/// the printed cases are swapped), with its partials.
///
/// Near the corner of ERRATA item 4 (σ = ∓1, v → ±1) numerator and denominator both vanish and
/// the printed quotient rule cancels catastrophically (1 − ΨΩ′ with Ψ, Ω′ → 1). Written in
/// N = v + σ, E = Ω(v) − v formed directly and D = N + E (N and E have the sign of v there), with
/// 1 − Ψ = E/D, nothing cancels.
pub fn psi(shaping: Shaping, p: f64, v: f64) -> Second {
    if v.abs() <= 1.0 {
        return Second {
            value: 1.0,
            ..Second::default()
        };
    }
    let sigma = shaping.sigma(p);
    let excess = shaping.omega_excess(v);
    let n = v + sigma.value;
    let inv_d = 1.0 / (n + excess.value);
    let value = n * inv_d;
    let one_minus = excess.value * inv_d;
    // D_p = N_p = σ′, D_pp = N_pp = σ″, N_v = 1, D_v = 1 + E′, D_vv = E″, N_pv = D_pv = 0;
    // Ψ_x = (N_x − ΨD_x)/D, Ψ_xy = (N_xy − Ψ_y D_x − Ψ_x D_y − ΨD_xy)/D.
    let (s1, s2) = (sigma.d1, sigma.d2);
    let d_v = 1.0 + excess.d1;
    let psi_p = s1 * one_minus * inv_d;
    let psi_v = (one_minus - value * excess.d1) * inv_d;
    Second {
        value,
        d_p: psi_p,
        d_v: psi_v,
        d_pp: (s2 * one_minus - 2.0 * psi_p * s1) * inv_d,
        d_pv: (-psi_v * s1 - psi_p * d_v) * inv_d,
        d_vv: (-2.0 * psi_v * d_v - value * excess.d2) * inv_d,
    }
}

/// u = −ρ(Ω(v) + σ(p)) − kΨσ(p)/Ω′(v) − σ′(p)v/Ω′(v) (4.2), with partials (first ones as
/// printed in §4.2, second ones by the product rule on the three terms).
fn bounded_control(k: f64, shaping: Shaping, p: f64, v: f64) -> Second {
    let sigma = shaping.sigma(p);
    let omega = shaping.omega(v);
    let rho = shaping.rho(omega.value + sigma.value);
    let psi = psi(shaping, p, v);
    // q = 1/Ω′(v) and its v-derivatives.
    let q = 1.0 / omega.d1;
    let q_v = -omega.d2 * q * q;
    let q_vv = -omega.d3 * q * q + 2.0 * omega.d2 * omega.d2 * q * q * q;

    // −ρ(s), s = Ω(v) + σ(p).
    let a = Second {
        value: -rho.value,
        d_p: -rho.d1 * sigma.d1,
        d_v: -rho.d1 * omega.d1,
        d_pp: -rho.d2 * sigma.d1 * sigma.d1 - rho.d1 * sigma.d2,
        d_pv: -rho.d2 * sigma.d1 * omega.d1,
        d_vv: -rho.d2 * omega.d1 * omega.d1 - rho.d1 * omega.d2,
    };
    // −kΨσq.
    let (sg, sg_p, sg_pp) = (sigma.value, sigma.d1, sigma.d2);
    let b = Second {
        value: -k * psi.value * sg * q,
        d_p: -k * (psi.d_p * sg + psi.value * sg_p) * q,
        d_v: -k * sg * (psi.d_v * q + psi.value * q_v),
        d_pp: -k * (psi.d_pp * sg + 2.0 * psi.d_p * sg_p + psi.value * sg_pp) * q,
        d_pv: -k * ((psi.d_pv * sg + psi.d_v * sg_p) * q + (psi.d_p * sg + psi.value * sg_p) * q_v),
        d_vv: -k * sg * (psi.d_vv * q + 2.0 * psi.d_v * q_v + psi.value * q_vv),
    };
    // −σ′(p) v q.
    let c = Second {
        value: -sigma.d1 * v * q,
        d_p: -sigma.d2 * v * q,
        d_v: -sigma.d1 * (q + v * q_v),
        d_pp: -sigma.d3 * v * q,
        d_pv: -sigma.d2 * (q + v * q_v),
        d_vv: -sigma.d1 * (2.0 * q_v + v * q_vv),
    };
    Second {
        value: a.value + b.value + c.value,
        d_p: a.d_p + b.d_p + c.d_p,
        d_v: a.d_v + b.d_v + c.d_v,
        d_pp: a.d_pp + b.d_pp + c.d_pp,
        d_pv: a.d_pv + b.d_pv + c.d_pv,
        d_vv: a.d_vv + b.d_vv + c.d_vv,
    }
}
