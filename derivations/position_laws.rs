//! Position laws for a scalar double integrator ṗ = v, v̇ = u (thesis §3.2, §4.1).
//!
//! A position law is a module with `u(p, v)`, its Lyapunov function `lyapunov(p, v)` and the
//! thesis's closed form of the Lie derivative, `lie_derivative(p, v)`, which the tests compare
//! with the generator's `dt(lyapunov)`. The controllers apply a law componentwise (§3.1, §4.2).

/// u = −k₁p − k₂v with the Lyapunov function of §3.2's first rule: w₁ = k₂/(2k₁), w₂ = 1/k₁,
/// positive definite iff 4k₁ > k₂², and L_fV = −k₂V.
mod linear {
    const k1: f64 = param();
    const k2: f64 = param();

    fn u(p: f64, v: f64) -> f64 {
        -k1 * p - k2 * v
    }

    fn lyapunov(p: f64, v: f64) -> f64 {
        let w1 = k2 / (2.0 * k1);
        let w2 = 1.0 / k1;
        0.5 * p * p + w1 * p * v + 0.5 * w2 * v * v
    }

    fn lie_derivative(p: f64, v: f64) -> f64 {
        -k2 * lyapunov(p, v)
    }
}

/// §3.2's second rule: choose w₁ > 0, k₂ ∈ (0, 1/w₁), w₂ ≥ w₁/k₂; then k₁ = (1 − w₁k₂)/w₂ and
/// L_fV = −w₁k₁p² − (w₂k₂ − w₁)v².
mod linear_rule2 {
    const w1: f64 = param();
    const w2: f64 = param();
    const k2: f64 = param();

    fn k1() -> f64 {
        (1.0 - w1 * k2) / w2
    }

    fn u(p: f64, v: f64) -> f64 {
        -k1() * p - k2 * v
    }

    fn lyapunov(p: f64, v: f64) -> f64 {
        0.5 * p * p + w1 * p * v + 0.5 * w2 * v * v
    }

    fn lie_derivative(p: f64, v: f64) -> f64 {
        -w1 * k1() * p * p - (w2 * k2 - w1) * v * v
    }
}

/// The bounded law (4.2): u = −ρ(Ω(v) + σ(p)) − kΨ σ(p)/Ω′(v) − σ′(p) v/Ω′(v), with
/// V = k∫₀ᵖσ + ½(Ω(v) + σ(p))² and L_fV = −kσ² − Ω′(Ω+σ)ρ(Ω+σ).
mod bounded {
    const k: f64 = param();

    /// Ψ of §4.1, with the cases as corrected in ERRATA item 1: 1 where Ω is the identity.
    /// Beyond, Ψ = (v + σ)/(Ω + σ) = 1/(1 + (Ω(v) − v)/(v + σ)): the same value, but near the
    /// corner of ERRATA item 4 (|p| ≥ 3/2, v → ∓1) numerator and denominator both vanish and
    /// the printed ratio's derivatives cancel catastrophically; Ω − v and v + σ do not (v + σ
    /// has the sign of v there since |σ| ≤ 1 < |v|).
    fn psi(p: f64, v: f64) -> f64 {
        if v >= -1.0 && v <= 1.0 {
            1.0
        } else {
            1.0 / (1.0 + shaping::omega_excess(v) / (v + shaping::sigma(p)))
        }
    }

    fn u(p: f64, v: f64) -> f64 {
        let sigma = shaping::sigma(p);
        let d_sigma = grad(shaping::sigma(p), p);
        let omega = shaping::omega(v);
        let d_omega = grad(shaping::omega(v), v);
        -shaping::rho(omega + sigma) - k * psi(p, v) * sigma / d_omega - d_sigma * v / d_omega
    }

    fn lyapunov(p: f64, v: f64) -> f64 {
        let z = shaping::omega(v) + shaping::sigma(p);
        k * shaping::sigma_int(p) + 0.5 * z * z
    }

    fn lie_derivative(p: f64, v: f64) -> f64 {
        let sigma = shaping::sigma(p);
        let z = shaping::omega(v) + sigma;
        let d_omega = grad(shaping::omega(v), v);
        -k * sigma * sigma - d_omega * z * shaping::rho(z)
    }
}

/// A scalar double integrator under each position law: the law, its partial derivatives up to
/// the second order (the chains use them through dt), V and L_fV.
#[test_system]
#[f32]
#[system(law(linear, linear_rule2, bounded), shaping(thesis, smooth, c3, c5))]
fn double_integrator() {
    let p: f64 = state();
    let v: f64 = state();
    let u = law::u(p, v);
    dynamics(p, v);
    dynamics(v, u);
    let du_dp = grad(u, p);
    let du_dv = grad(u, v);
    let d2u_dp2 = grad(du_dp, p);
    let d2u_dpdv = grad(du_dp, v);
    let d2u_dv2 = grad(du_dv, v);
    let lyapunov = law::lyapunov(p, v);
    let lie_derivative = dt(lyapunov);
    let lie_derivative_formula = law::lie_derivative(p, v);
    #[continuous]
    output(u);
    #[continuous]
    output(du_dp);
    #[continuous]
    output(du_dv);
    output(d2u_dp2);
    output(d2u_dpdv);
    output(d2u_dv2);
    output(lyapunov);
    #[continuous]
    output(lie_derivative);
    output(lie_derivative_formula);
}

// ------------------------------------------------------------------ componentwise (§3.1, §4.2)

/// U_pv(e_p, e_v): the scalar law applied to each axis of the plane.
fn u_pv2(e_p: Vec2, e_v: Vec2) -> Vec2 {
    vec2(law::u(e_p.x, e_v.x), law::u(e_p.y, e_v.y))
}

/// V_pv = Σᵢ V(e_p,i, e_v,i) in the plane (§3.1).
fn v_pv2(e_p: Vec2, e_v: Vec2) -> f64 {
    law::lyapunov(e_p.x, e_v.x) + law::lyapunov(e_p.y, e_v.y)
}

/// (∂V_pv/∂e_v)ᵀ in the plane.
fn dv_pv_de_v2(e_p: Vec2, e_v: Vec2) -> Vec2 {
    grad(v_pv2(e_p, e_v), e_v)
}

/// L_f1 V_pv in the plane, from the law's closed form.
fn lie_v_pv2(e_p: Vec2, e_v: Vec2) -> f64 {
    law::lie_derivative(e_p.x, e_v.x) + law::lie_derivative(e_p.y, e_v.y)
}

/// U_pv(e_p, e_v): the scalar law applied to each axis.
fn u_pv3(e_p: Vec3, e_v: Vec3) -> Vec3 {
    vec3(
        law::u(e_p.x, e_v.x),
        law::u(e_p.y, e_v.y),
        law::u(e_p.z, e_v.z),
    )
}

/// V_pv = Σᵢ V(e_p,i, e_v,i) (§3.1).
fn v_pv3(e_p: Vec3, e_v: Vec3) -> f64 {
    law::lyapunov(e_p.x, e_v.x) + law::lyapunov(e_p.y, e_v.y) + law::lyapunov(e_p.z, e_v.z)
}

/// (∂V_pv/∂e_v)ᵀ.
fn dv_pv_de_v3(e_p: Vec3, e_v: Vec3) -> Vec3 {
    grad(v_pv3(e_p, e_v), e_v)
}

/// L_f1 V_pv, from the law's closed form.
fn lie_v_pv3(e_p: Vec3, e_v: Vec3) -> f64 {
    law::lie_derivative(e_p.x, e_v.x)
        + law::lie_derivative(e_p.y, e_v.y)
        + law::lie_derivative(e_p.z, e_v.z)
}
