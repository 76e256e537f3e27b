//! Where the controllers' vector fields are not smooth: the breakpoints of the bounded law's
//! piecewise shaping functions, as switching functions whose sign changes the driver locates
//! (a Runge–Kutta step across a kink loses its order; see [`crate::sim::driver`]).
//!
//! Per component i of the errors e_p, e_v (componentwise law, §3.1):
//! - σ of the `thesis` and `c3` sets is piecewise at |e_p,i| = ½ and 3/2;
//! - ρ = σ is applied to z_i = Ω(e_v,i) + σ(e_p,i): piecewise at |z_i| = ½ and 3/2;
//! - Ω = Ω₁ of every set (and hence Ψ) is piecewise at |e_v,i| = 1 and 2.
//!
//! The `smooth` set's σ is analytic, so only the Ω₁ breakpoints remain; the linear law has none.

use crate::hand::{PositionLaw, Shaping};

/// The most switching functions a law reports (3 components × 12).
pub const MAX_SWITCHES: usize = 36;

/// A fixed-capacity list of switching-function values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Switches {
    values: [f64; MAX_SWITCHES],
    len: usize,
}

impl Default for Switches {
    fn default() -> Self {
        Switches {
            values: [0.0; MAX_SWITCHES],
            len: 0,
        }
    }
}

impl Switches {
    pub fn push(&mut self, v: f64) {
        if self.len < MAX_SWITCHES {
            self.values[self.len] = v;
            self.len += 1;
        }
    }

    pub fn values(&self) -> &[f64] {
        &self.values[..self.len]
    }

    /// Whether any value changed sign from `before` (zero counts as positive).
    pub fn crossed_from(&self, before: &Switches) -> bool {
        self.values()
            .iter()
            .zip(before.values())
            .any(|(a, b)| (*a < 0.0) != (*b < 0.0))
    }

    /// The switching functions of a position law at the errors (e_p, e_v) (same length).
    pub fn of_law(law: &PositionLaw, e_p: &[f64], e_v: &[f64]) -> Switches {
        let mut s = Switches::default();
        let PositionLaw::Bounded { shaping, .. } = *law else {
            return s;
        };
        for (&p, &v) in e_p.iter().zip(e_v) {
            for b in [1.0, 2.0] {
                s.push(v - b);
                s.push(v + b);
            }
            if shaping != Shaping::Smooth {
                let z = shaping.omega(v).value + shaping.sigma(p).value;
                for b in [0.5, 1.5] {
                    s.push(p - b);
                    s.push(p + b);
                    s.push(z - b);
                    s.push(z + b);
                }
            }
        }
        s
    }
}
