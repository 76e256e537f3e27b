//! Shaping functions σ, ρ and Ω of the bounded law (4.2), §4.1–4.2.
//!
//! Every set uses σ = ρ and Ω = Ω₁. The odd functions are written for `s ≥ 0` and extended by
//! symmetry: an odd f has an even f′, an odd f″ and an even f‴; its integral is even.

/// A scalar function and its first three derivatives at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derivs3 {
    pub value: f64,
    pub d1: f64,
    pub d2: f64,
    pub d3: f64,
}

impl Derivs3 {
    /// Odd extension: given the derivatives of f at |s|, those of the odd f at s.
    fn odd_at(self, s: f64) -> Self {
        if s >= 0.0 {
            self
        } else {
            Derivs3 {
                value: -self.value,
                d1: self.d1,
                d2: -self.d2,
                d3: self.d3,
            }
        }
    }
}

/// The saturation ρ and its first two derivatives (ρ only needs to be C², §4.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derivs2 {
    pub value: f64,
    pub d1: f64,
    pub d2: f64,
}

impl From<Derivs3> for Derivs2 {
    fn from(d: Derivs3) -> Self {
        Derivs2 {
            value: d.value,
            d1: d.d1,
            d2: d.d2,
        }
    }
}

/// The shaping sets: σ = ρ in each, with Ω = Ω₁.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shaping {
    /// Piecewise polynomial σ of §4.2 (C² only: σ‴ jumps at |s| = ½ and 3/2).
    Thesis,
    /// σ(s) = s/√(1+s²) (§4.2, "more compact expressions").
    Smooth,
    /// A C³ piecewise polynomial (ERRATA item 5): identity on [−½, ½], 1 beyond 3/2.
    C3,
}

/// A shaping set that the derivations define but this hand-written reference does not.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the hand-written reference implements the thesis's shaping sets thesis, smooth and c3, not `{0}`")]
pub struct Unsupported(pub &'static str);

impl TryFrom<slung_runtime::law::Shaping> for Shaping {
    type Error = Unsupported;
    /// By name, so that a set added to the derivations needs no change here.
    fn try_from(s: slung_runtime::law::Shaping) -> Result<Self, Unsupported> {
        Shaping::from_name(s.name()).ok_or(Unsupported(s.name()))
    }
}

impl Shaping {
    /// The name of the set in the derivations and the reference files.
    pub fn name(self) -> &'static str {
        match self {
            Shaping::Thesis => "thesis",
            Shaping::Smooth => "smooth",
            Shaping::C3 => "c3",
        }
    }

    /// The name used in the reference files (`"thesis"`, `"smooth"`, `"c3"`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "thesis" => Some(Shaping::Thesis),
            "smooth" => Some(Shaping::Smooth),
            "c3" => Some(Shaping::C3),
            _ => None,
        }
    }

    /// σ, σ′, σ″, σ‴.
    pub fn sigma(self, s: f64) -> Derivs3 {
        match self {
            Shaping::Thesis => sigma_thesis(s),
            Shaping::Smooth => sigma_smooth(s),
            Shaping::C3 => sigma_c3(s),
        }
    }

    /// ρ, ρ′, ρ″ (ρ = σ in every set).
    pub fn rho(self, s: f64) -> Derivs2 {
        self.sigma(s).into()
    }

    /// ∫₀ˢ σ(ξ) dξ.
    pub fn sigma_integral(self, s: f64) -> f64 {
        match self {
            Shaping::Thesis => sigma_thesis_integral(s),
            Shaping::Smooth => sigma_smooth_integral(s),
            Shaping::C3 => sigma_c3_integral(s),
        }
    }

    /// Ω, Ω′, Ω″, Ω‴ (Ω = Ω₁ in every set).
    pub fn omega(self, s: f64) -> Derivs3 {
        omega_1(s)
    }

    /// Ω(s) − s and its derivatives, formed without cancellation (Ω = Ω₁ in every set).
    pub fn omega_excess(self, s: f64) -> Derivs3 {
        omega_1_excess(s)
    }
}

/// σ of §4.2: s on [−½, ½], ½s⁴ − 2s³ + (9/4)s² + 5/32 on (½, 3/2], 1 beyond; odd.
pub fn sigma_thesis(s: f64) -> Derivs3 {
    let a = s.abs();
    let d = if a <= 0.5 {
        Derivs3 {
            value: a,
            d1: 1.0,
            d2: 0.0,
            d3: 0.0,
        }
    } else if a <= 1.5 {
        Derivs3 {
            value: 0.5 * a.powi(4) - 2.0 * a.powi(3) + 2.25 * a * a + 5.0 / 32.0,
            d1: 2.0 * a.powi(3) - 6.0 * a * a + 4.5 * a,
            d2: 6.0 * a * a - 12.0 * a + 4.5,
            d3: 12.0 * a - 12.0,
        }
    } else {
        Derivs3 {
            value: 1.0,
            d1: 0.0,
            d2: 0.0,
            d3: 0.0,
        }
    };
    d.odd_at(s)
}

/// ∫₀ˢ σ of §4.2 (even): s²/2, then s⁵/10 − s⁴/2 + 3s³/4 + 5s/32 − 3/160, then s − 21/40.
pub fn sigma_thesis_integral(s: f64) -> f64 {
    let a = s.abs();
    if a <= 0.5 {
        0.5 * a * a
    } else if a <= 1.5 {
        a.powi(5) / 10.0 - a.powi(4) / 2.0 + 0.75 * a.powi(3) + 5.0 * a / 32.0 - 3.0 / 160.0
    } else {
        a - 21.0 / 40.0
    }
}

/// σ(s) = s/√(1+s²) with σ′ = (1+s²)^(−3/2), σ″ = −3s(1+s²)^(−5/2),
/// σ‴ = (12s² − 3)(1+s²)^(−7/2) (§4.2).
pub fn sigma_smooth(s: f64) -> Derivs3 {
    let q = 1.0 + s * s;
    let root = q.sqrt();
    Derivs3 {
        value: s / root,
        d1: 1.0 / (q * root),
        d2: -3.0 * s / (q * q * root),
        d3: (12.0 * s * s - 3.0) / (q * q * q * root),
    }
}

/// ∫₀ˢ s/√(1+s²) = √(1+s²) − 1, written as s²/(√(1+s²) + 1) to keep digits near 0.
pub fn sigma_smooth_integral(s: f64) -> f64 {
    s * s / ((1.0 + s * s).sqrt() + 1.0)
}

/// C³ σ: s on [−½, ½]; with t = s − ½, ½ + t − (5/2)t⁴ + 3t⁵ − t⁶ on (½, 3/2]; 1 beyond; odd.
pub fn sigma_c3(s: f64) -> Derivs3 {
    let a = s.abs();
    let d = if a <= 0.5 {
        Derivs3 {
            value: a,
            d1: 1.0,
            d2: 0.0,
            d3: 0.0,
        }
    } else if a <= 1.5 {
        let t = a - 0.5;
        let u = 1.0 - t;
        Derivs3 {
            value: 0.5 + t - 2.5 * t.powi(4) + 3.0 * t.powi(5) - t.powi(6),
            d1: 1.0 - 10.0 * t.powi(3) + 15.0 * t.powi(4) - 6.0 * t.powi(5),
            d2: -30.0 * t * t * u * u,
            d3: -60.0 * t * u * (1.0 - 2.0 * t),
        }
    } else {
        Derivs3 {
            value: 1.0,
            d1: 0.0,
            d2: 0.0,
            d3: 0.0,
        }
    };
    d.odd_at(s)
}

/// ∫₀ˢ of the C³ σ (even): s²/2; 1/8 + t/2 + t²/2 − t⁵/2 + t⁶/2 − t⁷/7; 55/56 + (s − 3/2).
pub fn sigma_c3_integral(s: f64) -> f64 {
    let a = s.abs();
    if a <= 0.5 {
        0.5 * a * a
    } else if a <= 1.5 {
        let t = a - 0.5;
        0.125 + 0.5 * t + 0.5 * t * t - 0.5 * t.powi(5) + 0.5 * t.powi(6) - t.powi(7) / 7.0
    } else {
        55.0 / 56.0 + (a - 1.5)
    }
}

/// Ω₁ of §4.2 and its derivatives: s on [−1, 1], (s⁴ − 4s³ + 6s² + 20s + 1)/24 on (1, 2],
/// (4s³ − 18s² + 52s − 15)/24 beyond 2; odd. Ω₁ is C³ (Ω₁⁗ is piecewise constant).
pub fn omega_1(s: f64) -> Derivs3 {
    let a = s.abs();
    let d = if a <= 1.0 {
        Derivs3 {
            value: a,
            d1: 1.0,
            d2: 0.0,
            d3: 0.0,
        }
    } else if a <= 2.0 {
        Derivs3 {
            value: (a.powi(4) - 4.0 * a.powi(3) + 6.0 * a * a + 20.0 * a + 1.0) / 24.0,
            d1: (5.0 + 3.0 * a - 3.0 * a * a + a.powi(3)) / 6.0,
            d2: 0.5 * (a - 1.0) * (a - 1.0),
            d3: a - 1.0,
        }
    } else {
        Derivs3 {
            value: (4.0 * a.powi(3) - 18.0 * a * a + 52.0 * a - 15.0) / 24.0,
            d1: (13.0 - 9.0 * a + 3.0 * a * a) / 6.0,
            d2: a - 1.5,
            d3: 1.0,
        }
    };
    d.odd_at(s)
}

/// Ω₁(s) − s and its derivatives: 0 on [−1, 1], (|s| − 1)⁴/24 on (1, 2] (the quartic of
/// [`omega_1`] is s + (s − 1)⁴/24 there), (4|s|³ − 18s² + 28|s| − 15)/24 beyond; odd. Near
/// |s| = 1 this is tiny, and subtracting s from Ω₁ would leave only rounding (ERRATA item 4).
pub fn omega_1_excess(s: f64) -> Derivs3 {
    let a = s.abs();
    let d = if a <= 1.0 {
        Derivs3 {
            value: 0.0,
            d1: 0.0,
            d2: 0.0,
            d3: 0.0,
        }
    } else if a <= 2.0 {
        let b = a - 1.0;
        Derivs3 {
            value: b.powi(4) / 24.0,
            d1: b.powi(3) / 6.0,
            d2: 0.5 * b * b,
            d3: b,
        }
    } else {
        Derivs3 {
            value: (4.0 * a.powi(3) - 18.0 * a * a + 28.0 * a - 15.0) / 24.0,
            d1: (3.0 * a * a - 9.0 * a + 7.0) / 6.0,
            d2: a - 1.5,
            d3: 1.0,
        }
    };
    d.odd_at(s)
}

/// M = max |s/Ω₁′(s)|, attained at s = √(13/3): 2√39/(26 − 3√39) (ERRATA item 2).
pub fn omega_1_ratio_bound() -> f64 {
    let r39 = 39.0_f64.sqrt();
    2.0 * r39 / (26.0 - 3.0 * r39)
}
