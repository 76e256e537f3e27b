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

/// Ω₅: identity on [−1, 1], s ± (|s| − 1)⁶/720 beyond; five times continuously differentiable
/// (its sixth derivative is the step ±1 at ±1), odd, with Ω₅′ = 1 + (|s| − 1)⁵/120 ≥ 1 and
/// s/Ω₅′ bounded (by 2.4197, at |s| = 2.7746, where 4x⁵ + 5x⁴ = 120 with x = |s| − 1).
fn omega_5(s: f64) -> f64 {
    s + omega_5_excess(s)
}

/// Ω₅(s) − s, a single power of the distance to the identity interval, so it has no
/// cancellation: ±(|s| − 1)⁶/720, i.e. −(s + 1)⁶/720 below −1 and (s − 1)⁶/720 above 1.
fn omega_5_excess(s: f64) -> f64 {
    if s < -1.0 {
        -(s + 1.0).powi(6) / 720.0
    } else if s <= 1.0 {
        0.0
    } else {
        (s - 1.0).powi(6) / 720.0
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

/// A C⁵ set: σ = ρ identity on [−½, ½], ±1 beyond ±3/2, and Ω = Ω₅, so σ, ρ and Ω are all
/// continuous to the fifth derivative. Between ±½ and ±3/2, with t = |s| − ½,
/// σ′ = (1 − t)⁵(1 + 5t + 15t² + 35t³ + 70t⁴) (that is 1 − I_t(5, 5), the regularized
/// incomplete beta function: decreasing from 1 to 0, with ∫₀¹σ′ = ½), so σ rises monotonically
/// from ½ to 1 and its derivatives up to σ⁽⁵⁾ vanish at both joins. For chains that use σ, ρ
/// and Ω to the fifth derivative (U⃛ and U⁗ of the load chain); the load's τ needs only the
/// third.
mod c5 {
    /// σ(½ + t) = ½ + t − 21t⁶ + 60t⁷ − (135/2)t⁸ + 35t⁹ − 7t¹⁰, factored at its sextuple root
    /// t = 1 (the saturation) as 1 − (1 − t)⁶(7t⁴ + 7t³ + (9/2)t² + 2t + ½), so that it cannot
    /// round past 1 there.
    fn rise(t: f64) -> f64 {
        1.0 - (1.0 - t).powi(6) * ((((7.0 * t + 7.0) * t + 4.5) * t + 2.0) * t + 0.5)
    }

    /// ∫₀^(½+t) σ = ⅛ + t/2 + t²/2 − 3t⁷ + (15/2)t⁸ − (15/2)t⁹ + (7/2)t¹⁰ − (7/11)t¹¹; 87/88
    /// at t = 1.
    fn rise_int(t: f64) -> f64 {
        0.125 + 0.5 * t + 0.5 * t.powi(2) - 3.0 * t.powi(7) + 7.5 * t.powi(8) - 7.5 * t.powi(9)
            + 3.5 * t.powi(10)
            - 7.0 / 11.0 * t.powi(11)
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
            87.0 / 88.0 - 1.5 - s
        } else if s < -0.5 {
            rise_int(-s - 0.5)
        } else if s <= 0.5 {
            0.5 * s.powi(2)
        } else if s <= 1.5 {
            rise_int(s - 0.5)
        } else {
            87.0 / 88.0 - 1.5 + s
        }
    }

    fn rho(s: f64) -> f64 {
        sigma(s)
    }

    fn omega(s: f64) -> f64 {
        super::omega_5(s)
    }

    fn omega_excess(s: f64) -> f64 {
        super::omega_5_excess(s)
    }
}

/// Each shaping set with the derivatives the chains use, for tests and plots: σ and ρ to the
/// fifth derivative, Ω to the fifth (the c5 set is required continuous in all of them).
#[test_system]
#[f32]
#[system(shaping(thesis, smooth, c3, c5))]
fn shaping_functions() {
    let s: f64 = input();
    let sigma = shaping::sigma(s);
    let d_sigma = grad(sigma, s);
    let d2_sigma = grad(d_sigma, s);
    let d3_sigma = grad(d2_sigma, s);
    let d4_sigma = grad(d3_sigma, s);
    let d5_sigma = grad(d4_sigma, s);
    let sigma_int = shaping::sigma_int(s);
    let rho = shaping::rho(s);
    let d_rho = grad(rho, s);
    let d2_rho = grad(d_rho, s);
    let d3_rho = grad(d2_rho, s);
    let d4_rho = grad(d3_rho, s);
    let d5_rho = grad(d4_rho, s);
    let omega = shaping::omega(s);
    let d_omega = grad(omega, s);
    let d2_omega = grad(d_omega, s);
    let d3_omega = grad(d2_omega, s);
    let d4_omega = grad(d3_omega, s);
    let d5_omega = grad(d4_omega, s);
    #[continuous(c5)]
    output(sigma);
    #[continuous(c5)]
    output(d_sigma);
    #[continuous(c5)]
    output(d2_sigma);
    #[continuous(c5)]
    output(d3_sigma);
    #[continuous(c5)]
    output(d4_sigma);
    #[continuous(c5)]
    output(d5_sigma);
    #[continuous(c5)]
    output(sigma_int);
    #[continuous(c5)]
    output(rho);
    #[continuous(c5)]
    output(d_rho);
    #[continuous(c5)]
    output(d2_rho);
    #[continuous(c5)]
    output(d3_rho);
    #[continuous(c5)]
    output(d4_rho);
    #[continuous(c5)]
    output(d5_rho);
    #[continuous(c5)]
    output(omega);
    #[continuous(c5)]
    output(d_omega);
    #[continuous(c5)]
    output(d2_omega);
    #[continuous(c5)]
    output(d3_omega);
    #[continuous(c5)]
    output(d4_omega);
    #[continuous(c5)]
    output(d5_omega);
}
