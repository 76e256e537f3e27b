//! External forces on the plants' bodies: wind on the load and on the vehicle (N, world frame),
//! each a constant part and a gust, as functions of time; and the air's drag ([`Drag`]), a
//! function of each body's velocity relative to a constant wind velocity.
//!
//! Every plant with a vehicle body ([`crate::RopePlant`], [`crate::Quadrotor`],
//! [`crate::RotorQuad`]) takes a [`Wind`] (`with_wind`) and feels [`Wind::at`] at the time of
//! each integrator stage, so an adaptive or continuous integration sees a smooth force, not one
//! held over a control period. The forces also reach the rope's tension and event function
//! ([`crate::Plant::event_value_at`], [`crate::Plant::tension_at`]).
//!
//! The gust ([`Gust`]) is deterministic: a sum of [`GUST_COMPONENTS`] sinusoids of fixed periods
//! ([`GUST_PERIODS_S`]) whose directions and phases come from a seed, weighted so that its norm
//! never exceeds the amplitude. It is analytic in t (every derivative bounded), and the same seed
//! gives the same gust on every platform.
//!
//! The drag ([`Drag`], `with_drag` on the same plants) is the quadratic drag of each body in an
//! air that moves at w: F = −c ‖v − w‖ (v − w) with c = ½ ρ C_d A (kg/m). It depends on the
//! state, so the plants evaluate it from the velocities of the state they are given, inside
//! every evaluation of the right-hand side (and of the rope's tension and event function), on
//! top of the forces of [`Wind`] or of the ones a caller passes in their place.

use crate::sweep::random::Rng;
use core::f64::consts::TAU;
use nalgebra::Vector3;
use slung_runtime::error::ParamError;

/// The forces on the two bodies besides gravity, the rope and the vehicle's own thrust (N,
/// world frame).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExternalForces {
    /// On the load.
    pub load: Vector3<f64>,
    /// On the vehicle.
    pub vehicle: Vector3<f64>,
}

impl ExternalForces {
    pub const ZERO: ExternalForces = ExternalForces {
        load: Vector3::new(0.0, 0.0, 0.0),
        vehicle: Vector3::new(0.0, 0.0, 0.0),
    };

    /// A force on the load alone.
    pub fn on_load(load: Vector3<f64>) -> Self {
        ExternalForces {
            load,
            vehicle: Vector3::zeros(),
        }
    }

    /// Componentwise sum.
    pub fn plus(&self, o: &ExternalForces) -> ExternalForces {
        ExternalForces {
            load: self.load + o.load,
            vehicle: self.vehicle + o.vehicle,
        }
    }
}

/// The number of sinusoids of a gust.
pub const GUST_COMPONENTS: usize = 4;

/// The periods of the gust's sinusoids (s): incommensurate, from a fast flutter to a slow swell,
/// so that the sum does not repeat within a run.
pub const GUST_PERIODS_S: [f64; GUST_COMPONENTS] = [1.3, 3.7, 7.9, 17.3];

/// The weights of the sinusoids (sum 1: the gust's norm is at most its amplitude); the slower
/// components carry more, as in the spectra of atmospheric turbulence.
pub const GUST_WEIGHTS: [f64; GUST_COMPONENTS] = [0.1, 0.2, 0.3, 0.4];

/// A gust: g(t) = A Σₖ wₖ dₖ sin(2π t/Tₖ + φₖ), with the periods Tₖ of [`GUST_PERIODS_S`],
/// weights wₖ summing to 1, unit directions dₖ and phases φₖ drawn from `seed`; so ‖g(t)‖ ≤ A
/// and ‖ġ(t)‖ ≤ 2π A maxₖ(wₖ/Tₖ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gust {
    /// A (N), ≥ 0; 0 is no gust.
    pub amplitude: f64,
    /// The seed the directions and phases come from.
    pub seed: u64,
    /// wₖ dₖ (unit-free) and φₖ (rad) of each component.
    components: [(Vector3<f64>, f64); GUST_COMPONENTS],
}

impl Gust {
    pub const NONE: Gust = Gust {
        amplitude: 0.0,
        seed: 0,
        components: [(Vector3::new(0.0, 0.0, 0.0), 0.0); GUST_COMPONENTS],
    };

    /// The gust of amplitude A (N) from `seed`.
    pub fn new(amplitude: f64, seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let components = core::array::from_fn(|k| {
            let d = rng.unit_vector() * GUST_WEIGHTS[k];
            (d, TAU * rng.uniform())
        });
        Gust {
            amplitude,
            seed,
            components,
        }
    }

    /// g(t) (N).
    pub fn at(&self, t: f64) -> Vector3<f64> {
        if self.amplitude == 0.0 {
            return Vector3::zeros();
        }
        let mut g = Vector3::zeros();
        for (k, (d, phase)) in self.components.iter().enumerate() {
            g += d * (TAU * t / GUST_PERIODS_S[k] + phase).sin();
        }
        g * self.amplitude
    }
}

impl Default for Gust {
    fn default() -> Self {
        Gust::NONE
    }
}

/// A force for a while (N, world frame): on from `start` for `duration` seconds (a jerk of
/// the vehicle, a slung load's snatch).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Push {
    pub start: f64,
    pub duration: f64,
    pub force: Vector3<f64>,
}

impl Push {
    /// The force at t: `force` on [start, start + duration), zero elsewhere.
    pub fn at(&self, t: f64) -> Vector3<f64> {
        if t >= self.start && t < self.start + self.duration {
            self.force
        } else {
            Vector3::zeros()
        }
    }
}

/// The wind on one body: a constant force, a gust on top of it, and a push.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyWind {
    /// The constant force (N, world frame).
    pub constant: Vector3<f64>,
    pub gust: Gust,
    pub push: Push,
}

impl BodyWind {
    /// The force at t (N).
    pub fn at(&self, t: f64) -> Vector3<f64> {
        self.constant + self.gust.at(t) + self.push.at(t)
    }
}

/// The wind on the load and on the vehicle. [`Wind::default`] is calm.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wind {
    pub load: BodyWind,
    pub vehicle: BodyWind,
}

impl Wind {
    /// The seeds of the two bodies' gusts in [`Wind::new`] (different, so that the gusts differ).
    pub const LOAD_GUST_SEED: u64 = 1;
    pub const VEHICLE_GUST_SEED: u64 = 2;

    /// Constant forces (N) and gust amplitudes (N) on the load and on the vehicle, the gusts from
    /// [`Wind::LOAD_GUST_SEED`] and [`Wind::VEHICLE_GUST_SEED`].
    pub fn new(
        load: Vector3<f64>,
        load_gust: f64,
        vehicle: Vector3<f64>,
        vehicle_gust: f64,
    ) -> Self {
        Wind {
            load: BodyWind {
                constant: load,
                gust: Gust::new(load_gust, Wind::LOAD_GUST_SEED),
                push: Push::default(),
            },
            vehicle: BodyWind {
                constant: vehicle,
                gust: Gust::new(vehicle_gust, Wind::VEHICLE_GUST_SEED),
                push: Push::default(),
            },
        }
    }

    /// The forces at t (N).
    pub fn at(&self, t: f64) -> ExternalForces {
        ExternalForces {
            load: self.load.at(t),
            vehicle: self.vehicle.at(t),
        }
    }

    /// The constant parts alone (the mean over time: the gusts average out).
    pub fn steady(&self) -> ExternalForces {
        ExternalForces {
            load: self.load.constant,
            vehicle: self.vehicle.constant,
        }
    }

    /// The wind if the plants accept it (finite, gust amplitudes and push durations ≥ 0).
    pub fn checked(self) -> Result<Wind, ParamError> {
        match self.invalid_value() {
            None => Ok(self),
            Some(value) => Err(ParamError::Invalid {
                name: "wind",
                value,
                requirement: "must be finite, with gust amplitudes ≥ 0",
            }),
        }
    }

    /// Whether every part is finite and the gust amplitudes are ≥ 0 (what the plants accept).
    pub fn is_valid(&self) -> bool {
        self.invalid_value().is_none()
    }

    /// The first value that is not finite, or a negative gust amplitude.
    pub fn invalid_value(&self) -> Option<f64> {
        [&self.load, &self.vehicle].iter().find_map(|b| {
            let a = b.gust.amplitude;
            let p = &b.push;
            b.constant
                .iter()
                .chain(p.force.iter())
                .chain([p.start].iter())
                .copied()
                .find(|x| !x.is_finite())
                .or((!(a.is_finite() && a >= 0.0)).then_some(a))
                .or((!(p.duration.is_finite() && p.duration >= 0.0)).then_some(p.duration))
        })
    }
}

/// Quadratic drag in a moving air: on a body of velocity v, F = −c ‖v − w‖ (v − w) (N), with
/// the air's velocity w (m/s, world frame, constant) and the body's drag c = ½ ρ C_d A (kg/m).
/// [`Drag::NONE`] (the default) is no drag: the plants then add nothing, bit for bit.
///
/// At sea level ρ = 1.225 kg/m³; a 0.15 kg load ~20 cm across (C_d ≈ 0.5, A ≈ 0.033 m²) has
/// c ≈ 0.01 kg/m, a 0.75 kg quadrotor's frame and arms (C_d ≈ 1, A ≈ 0.03 m²) c ≈ 0.02 kg/m:
/// in a 2 m/s wind, at rest, 0.04 N on the load and 0.08 N on the vehicle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Drag {
    /// w (m/s, world frame).
    pub air: Vector3<f64>,
    /// c of the load (kg/m, ≥ 0).
    pub load: f64,
    /// c of the vehicle (kg/m, ≥ 0).
    pub vehicle: f64,
}

impl Drag {
    pub const NONE: Drag = Drag {
        air: Vector3::new(0.0, 0.0, 0.0),
        load: 0.0,
        vehicle: 0.0,
    };

    /// −c ‖v − w‖ (v − w) (N): the drag on a body of velocity v and drag c in the air w.
    pub fn force(c: f64, v: &Vector3<f64>, air: &Vector3<f64>) -> Vector3<f64> {
        let rel = v - air;
        rel * (-c * rel.norm())
    }

    /// Whether neither body has drag (the air's velocity is then irrelevant).
    pub fn is_none(&self) -> bool {
        self.load == 0.0 && self.vehicle == 0.0
    }

    /// The drag on the load (velocity v_l) and on the vehicle (v).
    pub fn forces(&self, v_load: &Vector3<f64>, v_vehicle: &Vector3<f64>) -> ExternalForces {
        ExternalForces {
            load: Drag::force(self.load, v_load, &self.air),
            vehicle: Drag::force(self.vehicle, v_vehicle, &self.air),
        }
    }

    /// `ext` with the drag at these velocities added (`ext` itself, unchanged, without drag).
    pub fn added_to(
        &self,
        ext: &ExternalForces,
        v_load: &Vector3<f64>,
        v_vehicle: &Vector3<f64>,
    ) -> ExternalForces {
        if self.is_none() {
            *ext
        } else {
            ext.plus(&self.forces(v_load, v_vehicle))
        }
    }

    /// The drag if the plants accept it (w finite, c finite and ≥ 0).
    pub fn checked(self) -> Result<Drag, ParamError> {
        let bad_c = [self.load, self.vehicle]
            .into_iter()
            .find(|c| !(c.is_finite() && *c >= 0.0));
        match self.air.iter().copied().find(|x| !x.is_finite()).or(bad_c) {
            None => Ok(self),
            Some(value) => Err(ParamError::Invalid {
                name: "drag",
                value,
                requirement: "the air's velocity must be finite, the drags finite and ≥ 0",
            }),
        }
    }
}
