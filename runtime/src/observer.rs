//! The disturbance observers of the load chains (`docs/adaptive.md`): an unknown,
//! slowly varying acceleration d of the load (wind on the load, a wrong load mass, the part of
//! the vehicle's disturbance felt along the rope) and a of the rope (ω̇_l = r_l × (τ + a): wind
//! on the vehicle, a wrong vehicle mass), estimated as
//!
//!   d̂ = π_{d_max}(z_d + K_d v_l),  ż_d = −K_d v̇_l,model
//!   â = π_{a_max}(z_a + K_a ṙ_l),  ż_a = −K_a r̈_l,model
//!
//! so that d̂̇ = π′K_d(d − d̂) and â̇ = π′K_a(a − â)⊥ whatever the controller does, with the
//! smooth projection π_b(ξ) = ξ/√(1 + ‖ξ‖²/b²) keeping ‖d̂‖ < d_max, ‖â‖ < a_max. The chain
//! subtracts d̂ from U_l and â from τ. The observers' states z_d, z_a ([`Estimates`]) are the
//! controller's memory: [`crate::adaptive::AdaptiveController`] carries them between calls,
//! or a simulator integrates their rates ([`Estimate::rate`]) with the plant.

use crate::error::{ControlError, ParamError};
use crate::validate;
use nalgebra::Vector3;

/// The observers' gains and bounds. A gain of 0 turns its estimate off: d̂ = 0 and ż_d = 0
/// (k_d = 0), â = 0 and ż_a = 0 (k_a = 0), whatever the observer's state z, and the chain is
/// [`Observer::OFF`]'s for that estimate; the bound of an estimate that is off is ignored (any
/// value, 0 as in a zeroed C struct included, is accepted and gives the same commands).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observer {
    /// K_d (1/s): the rate at which d̂ follows d (0: no load estimate, d_max ignored).
    pub k_d: f64,
    /// Bound of ‖d̂‖ (m/s²). The bounded law keeps U_l ≠ 0 while its bound on ‖u_pv‖ plus
    /// d_max stays below g − ‖p̈*‖.
    pub d_max: f64,
    /// K_a (1/s): the rate at which â follows a (0: no rope estimate, a_max ignored).
    pub k_a: f64,
    /// Bound of ‖â‖ (1/s²).
    pub a_max: f64,
}

impl Observer {
    /// No estimation: d̂ = â = 0 at every state, the chain of the thesis.
    pub const OFF: Observer = Observer {
        k_d: 0.0,
        d_max: 1.0,
        k_a: 0.0,
        a_max: 1.0,
    };

    /// The gains and bounds of `slung sim --adaptive` and of `slung sweep`'s adaptive law: d̂
    /// and â follow at 5 /s (docs/adaptive.md, "Choosing the gains"), up to 2.5 m/s² (0.5 N
    /// on a 0.3 kg load is 1.67; below the bounded law's margin at k = 1) and 3 /s².
    pub const DEFAULT: Observer = Observer {
        k_d: 5.0,
        d_max: 2.5,
        k_a: 5.0,
        a_max: 3.0,
    };

    /// Whether either observer runs.
    pub fn is_on(&self) -> bool {
        self.k_d != 0.0 || self.k_a != 0.0
    }

    /// Gains finite and ≥ 0; the bound of each estimate whose gain is not 0 finite and > 0
    /// with a normal square (the bound of an estimate that is off is not checked: it is not
    /// used). Every front end (runtime, `slung eval`, Python, C) builds its controllers
    /// through this one check.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, value) in [("k_d", self.k_d), ("k_a", self.k_a)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ParamError::Invalid {
                    name,
                    value,
                    requirement: "must be finite and ≥ 0 (0: no estimate)",
                });
            }
        }
        for (gain, name, value) in [
            (self.k_d, "d_max", self.d_max),
            (self.k_a, "a_max", self.a_max),
        ] {
            if gain == 0.0 {
                continue;
            }
            validate::positive(name, value)?;
            // π divides by the bound's square: one that underflows would turn every estimate
            // into 0/0.
            if !(value * value).is_normal() || value > 1e100 {
                return Err(ParamError::Invalid {
                    name,
                    value,
                    requirement:
                        "must be in [1e-150, 1e100] (the projection divides by its square)",
                });
            }
        }
        Ok(())
    }

    /// The unprojected estimates (ξ_d, ξ_a) = (z_d + K_d v_l, z_a + K_a ṙ_l) the generated
    /// chain reads; 0 for an estimate whose gain is 0 (off, whatever z).
    pub fn xi(
        &self,
        z: &Estimates,
        v_l: &Vector3<f64>,
        r_l_dot: &Vector3<f64>,
    ) -> ([f64; 3], [f64; 3]) {
        let o = self.effective();
        let xi = |k: f64, z: &Vector3<f64>, rate: &Vector3<f64>, bound: f64| {
            let xi = if k == 0.0 {
                Vector3::zeros()
            } else {
                tame(z + rate * k, bound)
            };
            [xi.x, xi.y, xi.z]
        };
        (
            xi(o.k_d, &z.z_d, v_l, o.d_max),
            xi(o.k_a, &z.z_a, r_l_dot, o.a_max),
        )
    }

    /// The observer as the generated chain runs it: the bound of an estimate that is off (gain
    /// 0) replaced by [`Observer::OFF`]'s, so that whatever bound comes with a zero gain the
    /// chain is exactly OFF's for that estimate.
    pub fn effective(&self) -> Observer {
        let bound = |gain: f64, bound: f64, off: f64| if gain == 0.0 { off } else { bound };
        Observer {
            d_max: bound(self.k_d, self.d_max, Observer::OFF.d_max),
            a_max: bound(self.k_a, self.a_max, Observer::OFF.a_max),
            ..*self
        }
    }
}

/// ξ scaled down along itself where ‖ξ‖ ≥ 1e100 × bound: π(ξ) = bound · ξ/‖ξ‖ there to
/// 1e-200, but ‖ξ‖²/bound² would overflow and π give 0. Non-finite ξ is left to fail the
/// command's output checks.
fn tame(xi: Vector3<f64>, bound: f64) -> Vector3<f64> {
    let (m, cap) = (xi.amax(), 1e100 * bound);
    if m.is_finite() && m > cap {
        xi * (cap / m)
    } else {
        xi
    }
}

/// The observers' states z_d (m/s²) and z_a (1/s²), or their rates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Estimates {
    pub z_d: Vector3<f64>,
    pub z_a: Vector3<f64>,
}

impl Estimates {
    /// Both states zero: d̂ = π(K_d v_l), â = π(K_a ṙ_l) (zero for a load at rest).
    pub const ZERO: Estimates = Estimates {
        z_d: Vector3::new(0.0, 0.0, 0.0),
        z_a: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Every component finite, or the first that is not (`z_d`, `z_a`).
    pub fn check(&self) -> Result<(), ControlError> {
        validate::finite("z_d", &self.z_d)?;
        validate::finite("z_a", &self.z_a)
    }

    /// self + h·rate: one forward-Euler step of the observers over a control period.
    pub fn advanced(&self, rate: &Estimates, h: f64) -> Estimates {
        Estimates {
            z_d: self.z_d + rate.z_d * h,
            z_a: self.z_a + rate.z_a * h,
        }
    }

    /// The six components, z_d then z_a.
    pub fn to_array(&self) -> [f64; 6] {
        let (d, a) = (&self.z_d, &self.z_a);
        [d.x, d.y, d.z, a.x, a.y, a.z]
    }

    pub fn from_array(v: [f64; 6]) -> Estimates {
        Estimates {
            z_d: Vector3::new(v[0], v[1], v[2]),
            z_a: Vector3::new(v[3], v[4], v[5]),
        }
    }
}

/// What the observers give with a command.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Estimate {
    /// d̂, the load's disturbance acceleration (m/s², world frame; ‖d̂‖ < d_max).
    pub d_hat: Vector3<f64>,
    /// â, the rope's (1/s², world frame; ‖â‖ < a_max).
    pub a_hat: Vector3<f64>,
    /// (ż_d, ż_a), the observers' states' rates at this state.
    pub rate: Estimates,
}

impl Estimate {
    /// From the generated outputs d_hat, a_hat, z_d_dot, z_a_dot, each checked finite.
    pub(crate) fn from_outputs(
        d_hat: &[f64; 3],
        a_hat: &[f64; 3],
        z_d_dot: &[f64; 3],
        z_a_dot: &[f64; 3],
    ) -> Result<Estimate, ControlError> {
        for (name, v) in [
            ("d_hat", d_hat),
            ("a_hat", a_hat),
            ("z_d_dot", z_d_dot),
            ("z_a_dot", z_a_dot),
        ] {
            validate::finite_output(name, v)?;
        }
        let v = |a: &[f64; 3]| Vector3::from(*a);
        Ok(Estimate {
            d_hat: v(d_hat),
            a_hat: v(a_hat),
            rate: Estimates {
                z_d: v(z_d_dot),
                z_a: v(z_a_dot),
            },
        })
    }
}
