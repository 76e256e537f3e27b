//! Shaping functions of the bounded position law (thesis §4.1, §4.2).
//!
//! A shaping set is a module with `sigma` (σ, saturates the position error), `sigma_int`
//! (∫₀ˢσ, for the Lyapunov function), `rho` (ρ, saturates the whole law), `omega` (Ω,
//! identity on [−1, 1], grows faster than linearly beyond) and `omega_excess` (Ω(s) − s). Their derivatives come from
//! `grad`; nothing here is differentiated by hand.

/// Ω₁ of §4.2: identity on [−1, 1], quartic to ±2, cubic beyond; three times continuously
/// differentiable (its fourth derivative is the step function the thesis integrates).
fn omega_1(s: f64) -> f64 {
    s + omega_1_excess(s)
}

/// Ω₁(s) − s, written without cancellation: ±(|s| − 1)⁴/24 for 1 < |s| ≤ 2 (the thesis's
/// quartic (s⁴ − 4s³ + 6s² + 20s + 1)/24 is s + (s − 1)⁴/24), and the thesis's cubic minus s
/// beyond. The bounded law needs it near |s| = 1, where Ω₁(s) − s is tiny (ERRATA item 4).
fn omega_1_excess(s: f64) -> f64 {
    if s < -2.0 {
        (4.0 * s.powi(3) + 18.0 * s.powi(2) + 28.0 * s + 15.0) / 24.0
    } else if s < -1.0 {
        -(s + 1.0).powi(4) / 24.0
    } else if s <= 1.0 {
        0.0
    } else if s <= 2.0 {
        (s - 1.0).powi(4) / 24.0
    } else {
        (4.0 * s.powi(3) - 18.0 * s.powi(2) + 28.0 * s - 15.0) / 24.0
    }
}

/// The thesis's piecewise-polynomial σ = ρ (§4.2): identity on [−½, ½], ±1 beyond ±3/2.
/// Only C²: its third derivative jumps at ±½ and ±3/2 (ERRATA item 5).
mod thesis {
    /// The thesis's quartic ½s⁴ − 2s³ + (9/4)s² + 5/32 on (½, 3/2], written in u = s − 3/2 (its
    /// triple root) as 1 + u³ + ½u⁴: the same polynomial, but it cannot round past 1 next to
    /// the saturation, where Ψ needs v + σ ≠ 0 for |v| > 1.
    fn knee(s: f64) -> f64 {
        let u = s - 1.5;
        1.0 + u.powi(3) + 0.5 * u.powi(4)
    }

    fn sigma(s: f64) -> f64 {
        if s < -1.5 {
            -1.0
        } else if s < -0.5 {
            -knee(-s)
        } else if s <= 0.5 {
            s
        } else if s <= 1.5 {
            knee(s)
        } else {
            1.0
        }
    }

    fn sigma_int(s: f64) -> f64 {
        if s < -1.5 {
            -21.0 / 40.0 - s
        } else if s < -0.5 {
            -0.1 * s.powi(5) - 0.5 * s.powi(4) - 0.75 * s.powi(3) - 5.0 / 32.0 * s - 3.0 / 160.0
        } else if s <= 0.5 {
            0.5 * s.powi(2)
        } else if s <= 1.5 {
            0.1 * s.powi(5) - 0.5 * s.powi(4) + 0.75 * s.powi(3) + 5.0 / 32.0 * s - 3.0 / 160.0
        } else {
            -21.0 / 40.0 + s
        }
    }

    fn rho(s: f64) -> f64 {
        sigma(s)
    }

    fn omega(s: f64) -> f64 {
        super::omega_1(s)
    }

    fn omega_excess(s: f64) -> f64 {
        super::omega_1_excess(s)
    }
}

/// σ = ρ = s/√(1+s²) (§4.2), smooth, strictly inside (−1, 1); Ω = Ω₁.
mod smooth {
    fn sigma(s: f64) -> f64 {
        s / (1.0 + s * s).sqrt()
    }

    fn sigma_int(s: f64) -> f64 {
        (1.0 + s * s).sqrt() - 1.0
    }

    fn rho(s: f64) -> f64 {
        sigma(s)
    }

    fn omega(s: f64) -> f64 {
        super::omega_1(s)
    }

    fn omega_excess(s: f64) -> f64 {
        super::omega_1_excess(s)
    }
}

/// A C³ piecewise-polynomial σ = ρ with the thesis's shape: identity on [−½, ½], ±1 beyond
/// ±3/2; between, with t = |s| − ½, σ = ½ + t − (5/2)t⁴ + 3t⁵ − t⁶, whose derivative
/// (1 − t)³(6t² + 3t + 1) is non-negative. Continuous to the third derivative, so the load's
/// τ (which uses σ‴) is continuous.
mod c3 {
    /// ½ + t − (5/2)t⁴ + 3t⁵ − t⁶ factored at its quadruple root t = 1 (the saturation) as
    /// 1 − (1 − t)⁴(t² + t + ½), so that it cannot round past 1 there.
    fn rise(t: f64) -> f64 {
        1.0 - (1.0 - t).powi(4) * (t * t + t + 0.5)
    }

    fn rise_int(t: f64) -> f64 {
        0.125 + 0.5 * t + 0.5 * t.powi(2) - 0.5 * t.powi(5) + 0.5 * t.powi(6) - t.powi(7) / 7.0
    }

    fn sigma(s: f64) -> f64 {
        if s < -1.5 {
            -1.0
        } else if s < -0.5 {
            -rise(-s - 0.5)
        } else if s <= 0.5 {
            s
        } else if s <= 1.5 {
            rise(s - 0.5)
        } else {
            1.0
        }
    }

    fn sigma_int(s: f64) -> f64 {
        if s < -1.5 {
            55.0 / 56.0 - 1.5 - s
        } else if s < -0.5 {
            rise_int(-s - 0.5)
        } else if s <= 0.5 {
            0.5 * s.powi(2)
        } else if s <= 1.5 {
            rise_int(s - 0.5)
        } else {
            55.0 / 56.0 - 1.5 + s
        }
    }

    fn rho(s: f64) -> f64 {
        sigma(s)
    }

    fn omega(s: f64) -> f64 {
        super::omega_1(s)
    }

    fn omega_excess(s: f64) -> f64 {
        super::omega_1_excess(s)
    }
}

/// Each shaping set with the derivatives the chains use, for tests and plots.
#[test_system]
#[system(shaping(thesis, smooth, c3))]
fn shaping_functions() {
    let s: f64 = input();
    let sigma = shaping::sigma(s);
    let d_sigma = grad(sigma, s);
    let d2_sigma = grad(d_sigma, s);
    let d3_sigma = grad(d2_sigma, s);
    let sigma_int = shaping::sigma_int(s);
    let rho = shaping::rho(s);
    let d_rho = grad(rho, s);
    let d2_rho = grad(d_rho, s);
    let omega = shaping::omega(s);
    let d_omega = grad(omega, s);
    let d2_omega = grad(d_omega, s);
    let d3_omega = grad(d2_omega, s);
    output(sigma);
    output(d_sigma);
    output(d2_sigma);
    output(d3_sigma);
    output(sigma_int);
    output(rho);
    output(d_rho);
    output(d2_rho);
    output(omega);
    output(d_omega);
    output(d2_omega);
    output(d3_omega);
}
