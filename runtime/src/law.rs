//! What a controller is configured with: the position law of §3.2/§4.1 with its gains, and
//! for the bounded law the shaping set σ, ρ, Ω. The shaping sets are those the derivations
//! define ([`Shaping`] is generated: a new set in `derivations/shaping.rs` appears here after
//! `cargo regen`).

pub use slung_generated::{Law, Shaping};

/// The position law u(e_p, e_v) of the double integrator, applied componentwise (§3.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PositionLaw {
    /// u = −k1 p − k2 v (rule 1 of §3.2; needs 4k1 > k2²).
    Linear { k1: f64, k2: f64 },
    /// The bounded law (4.2) with gain k and the shaping set σ, ρ, Ω.
    Bounded { k: f64, shaping: Shaping },
}

impl PositionLaw {
    /// The law's module in the derivations.
    pub fn law(&self) -> Law {
        match self {
            PositionLaw::Linear { .. } => Law::Linear,
            PositionLaw::Bounded { .. } => Law::Bounded,
        }
    }

    /// The shaping set, for the bounded law.
    pub fn shaping(&self) -> Option<Shaping> {
        match *self {
            PositionLaw::Linear { .. } => None,
            PositionLaw::Bounded { shaping, .. } => Some(shaping),
        }
    }

    /// `linear` or `bounded`.
    pub fn name(&self) -> &'static str {
        self.law().name()
    }

    /// The gains by name, as the generated `AnyParams` take them (those of the other laws 0:
    /// no instance of those laws reads them).
    pub fn gains(&self) -> LawGains {
        match *self {
            PositionLaw::Linear { k1, k2 } => LawGains {
                k1,
                k2,
                ..LawGains::default()
            },
            PositionLaw::Bounded { k, .. } => LawGains {
                k,
                ..LawGains::default()
            },
        }
    }
}

/// The gains of every position law, by the names of their `param()`s in the derivations.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LawGains {
    pub k1: f64,
    pub k2: f64,
    pub k: f64,
}
