//! The perturbations of the robustness study as wrappers around a law or a plant:
//!
//! - [`Noisy`]: measurement noise on the positions and velocities the controller sees (the
//!   plant is not touched);
//! - [`Delayed`]: the plant receives the command computed k control periods ago;
//! - [`Windy`] and [`WindLaw`]: external forces on the load and the vehicle (wind), given as a
//!   function of time and applied by the plant, not by the controller, on top of the plant's own
//!   wind ([`crate::disturbance`]). Being a function of time held with the command, it can
//!   switch on mid-run (the sweep's wind step), which the plant's own constant wind cannot.
//!
//! They compose: `WindLaw { law: Delayed::new(Noisy { law: controller, noise }, k), wind }` on
//! `Windy { plant }` is the loop of [`super::run_one`]. [`Delayed`] and [`WindLaw`] are meant for
//! the zero-order-hold loop ([`crate::ControlMode::ZeroOrderHold`]), where the driver
//! evaluates the law once per control period (twice at an instant where the rope changes mode;
//! the second evaluation replaces the first); the wind force is then held over each period
//! like the command.

use super::random::{mix, Rng};
use crate::disturbance::ExternalForces;
use crate::driver::{Law, PerturbedCommand};
use crate::ode::OdeState;
use crate::plant::{Drift, Event, Plant};
use crate::quadrotor::{Quadrotor, QuadrotorState};
use crate::rope::{RopePlant, RopeState};
use crate::rotorcraft::RotorQuadState;
use crate::trajectory::Jet;
use core::cell::RefCell;
use nalgebra::Vector3;
use slung_runtime::error::ControlError;
use slung_runtime::switches::Switches;
use slung_runtime::{Estimate, Estimates};
use std::collections::VecDeque;

// ---------------------------------------------------------------------------------------------
// Measurement noise
// ---------------------------------------------------------------------------------------------

/// The distribution of the measurement noise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoiseKind {
    Gaussian,
    /// Uniform on [−√3 σ, √3 σ] (standard deviation σ, like the Gaussian).
    Uniform,
}

/// Independent noise on each component of the measured positions and velocities, with
/// standard deviations `position` (m) and `velocity` (m/s).
///
/// The noise is a function of (seed, t): the same instant is measured the same way however
/// often the law is evaluated there, and a run is reproducible from its seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasurementNoise {
    pub kind: NoiseKind,
    pub position: f64,
    pub velocity: f64,
    pub seed: u64,
}

/// Measurement errors of the vehicle's and the load's position and velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Errors {
    pub p: Vector3<f64>,
    pub v: Vector3<f64>,
    pub p_l: Vector3<f64>,
    pub v_l: Vector3<f64>,
}

impl MeasurementNoise {
    pub fn is_zero(&self) -> bool {
        self.position == 0.0 && self.velocity == 0.0
    }

    /// The measurement errors at time t.
    pub fn errors(&self, t: f64) -> Errors {
        let mut rng = Rng::new(mix(self.seed) ^ mix(t.to_bits()));
        let kind = self.kind;
        let mut draw = |s: f64| -> Vector3<f64> {
            Vector3::from_fn(|_, _| match kind {
                NoiseKind::Gaussian => s * rng.normal(),
                NoiseKind::Uniform => s * 3f64.sqrt() * rng.symmetric(),
            })
        };
        Errors {
            p: draw(self.position),
            v: draw(self.velocity),
            p_l: draw(self.position),
            v_l: draw(self.velocity),
        }
    }
}

/// A plant state whose positions and velocities can be measured with errors.
pub trait Measured: Sized {
    fn measured(&self, e: &Errors) -> Self;
    /// The load's position (the tracked output).
    fn load_position(&self) -> Vector3<f64>;
}

impl Measured for RopeState {
    fn measured(&self, e: &Errors) -> Self {
        let mut y = *self;
        y.bodies.p += e.p;
        y.bodies.v += e.v;
        y.bodies.p_l += e.p_l;
        y.bodies.v_l += e.v_l;
        y
    }
    fn load_position(&self) -> Vector3<f64> {
        self.bodies.p_l
    }
}

/// A team: every vehicle measured with the vehicle's errors, the load with the load's.
#[cfg(feature = "team")]
impl<const N: usize> Measured for (crate::team::TeamState<N>, crate::team::TeamEstimates<N>) {
    fn measured(&self, e: &Errors) -> Self {
        let mut y = *self;
        for v in y.0.vehicles.iter_mut() {
            v.p += e.p;
            v.v += e.v;
        }
        y.0.p_l += e.p_l;
        y.0.v_l += e.v_l;
        y
    }
    fn load_position(&self) -> Vector3<f64> {
        self.0.p_l
    }
}

impl Measured for RotorQuadState {
    fn measured(&self, e: &Errors) -> Self {
        let mut y = *self;
        y.body = y.body.measured(e);
        y
    }
    fn load_position(&self) -> Vector3<f64> {
        self.body.p_l
    }
}

impl Measured for QuadrotorState {
    fn measured(&self, e: &Errors) -> Self {
        let mut y = *self;
        y.p += e.p;
        y.v += e.v;
        y.p_l += e.p_l;
        y.v_l += e.v_l;
        y
    }
    fn load_position(&self) -> Vector3<f64> {
        self.p_l
    }
}

/// A law that sees the plant's state through [`MeasurementNoise`]. The rope direction and rate
/// the load controller uses are then computed from the noisy positions and velocities.
pub struct Noisy<L> {
    pub law: L,
    pub noise: MeasurementNoise,
}

impl<L> Noisy<L> {
    /// The state as measured at t.
    pub fn measure<X: Measured + Clone>(&self, t: f64, x: &X) -> X {
        if self.noise.is_zero() {
            x.clone()
        } else {
            x.measured(&self.noise.errors(t))
        }
    }
}

impl<P, L> Law<P> for Noisy<L>
where
    P: Plant,
    P::State: Measured,
    L: Law<P>,
{
    type Command = L::Command;
    fn command(
        &self,
        plant: &P,
        t: f64,
        x: &P::State,
        z: &Estimates,
        jet: &Jet,
    ) -> Result<L::Command, ControlError> {
        self.law.command(plant, t, &self.measure(t, x), z, jet)
    }
    fn input(&self, c: &L::Command) -> P::Input {
        self.law.input(c)
    }
    fn lyapunov(c: &L::Command) -> (f64, f64) {
        L::lyapunov(c)
    }
    fn estimate(c: &L::Command) -> Option<Estimate> {
        L::estimate(c)
    }
    fn switches(&self, plant: &P, t: f64, x: &P::State, jet: &Jet) -> Switches {
        self.law.switches(plant, t, &self.measure(t, x), jet)
    }
}

// ---------------------------------------------------------------------------------------------
// Control delay
// ---------------------------------------------------------------------------------------------

/// A law whose command reaches the plant `steps` evaluations late: at each control period the
/// plant receives the input computed `steps` periods before (the first input until then).
/// `steps = 0` is the law itself. V and V̇ are those of the fresh command.
pub struct Delayed<L, U> {
    pub law: L,
    pub steps: usize,
    /// (t, input) of the last `steps + 1` evaluations, oldest first.
    history: RefCell<VecDeque<(f64, U)>>,
}

impl<L, U> Delayed<L, U> {
    pub fn new(law: L, steps: usize) -> Self {
        Delayed {
            law,
            steps,
            history: RefCell::new(VecDeque::with_capacity(steps + 2)),
        }
    }
}

impl<P, L> Law<P> for Delayed<L, P::Input>
where
    P: Plant,
    L: Law<P>,
{
    type Command = PerturbedCommand<L::Command, P::Input>;
    fn command(
        &self,
        plant: &P,
        t: f64,
        x: &P::State,
        z: &Estimates,
        jet: &Jet,
    ) -> Result<Self::Command, ControlError> {
        let command = self.law.command(plant, t, x, z, jet)?;
        let fresh = self.law.input(&command);
        let mut h = self.history.borrow_mut();
        // A second evaluation at the same instant replaces the first.
        if h.back().is_some_and(|(tb, _)| *tb == t) {
            h.pop_back();
        }
        h.push_back((t, fresh));
        while h.len() > self.steps + 1 {
            h.pop_front();
        }
        let input = h.front().map_or(fresh, |(_, u)| *u);
        Ok(PerturbedCommand { command, input })
    }
    fn input(&self, c: &Self::Command) -> P::Input {
        c.input
    }
    fn lyapunov(c: &Self::Command) -> (f64, f64) {
        L::lyapunov(&c.command)
    }
    fn estimate(c: &Self::Command) -> Option<Estimate> {
        L::estimate(&c.command)
    }
    fn switches(&self, plant: &P, t: f64, x: &P::State, jet: &Jet) -> Switches {
        self.law.switches(plant, t, x, jet)
    }
}

// ---------------------------------------------------------------------------------------------
// Wind on the load
// ---------------------------------------------------------------------------------------------

/// A plant with a load on a rope and a vehicle that can take external forces on both bodies
/// besides its own wind ([`crate::disturbance`]).
pub trait ForcedPlant: Plant {
    /// The plant's own wind at t (N).
    fn wind_at(&self, t: f64) -> ExternalForces;
    /// The constant part of the plant's wind (N).
    fn steady_wind(&self) -> ExternalForces;
    /// ẋ under the external forces `ext` (in place of the plant's wind).
    fn derivative_with_forces(
        &self,
        x: &Self::State,
        u: &Self::Input,
        ext: &ExternalForces,
    ) -> <Self::State as OdeState>::Tangent;
    fn event_value_with_forces(
        &self,
        x: &Self::State,
        u: &Self::Input,
        ext: &ExternalForces,
    ) -> Option<f64>;
    fn apply_event_with_forces(
        &self,
        t: f64,
        x: &mut Self::State,
        u: &Self::Input,
        ext: &ExternalForces,
        log: &mut Vec<Event>,
    );
    fn tension_with_forces(
        &self,
        x: &Self::State,
        u: &Self::Input,
        ext: &ExternalForces,
    ) -> Option<f64>;
}

/// The name the sweep had for [`ForcedPlant`] when it took a force on the load alone.
pub use ForcedPlant as LoadForcePlant;

macro_rules! forced_plant {
    ($plant:ty) => {
        impl ForcedPlant for $plant {
            fn wind_at(&self, t: f64) -> ExternalForces {
                self.wind().at(t)
            }
            fn steady_wind(&self) -> ExternalForces {
                self.wind().steady()
            }
            fn derivative_with_forces(
                &self,
                x: &Self::State,
                u: &Self::Input,
                ext: &ExternalForces,
            ) -> <Self::State as OdeState>::Tangent {
                <$plant>::derivative_with_forces(self, x, u, ext)
            }
            fn event_value_with_forces(
                &self,
                x: &Self::State,
                u: &Self::Input,
                ext: &ExternalForces,
            ) -> Option<f64> {
                <$plant>::event_value_with_forces(self, x, u, ext)
            }
            fn apply_event_with_forces(
                &self,
                t: f64,
                x: &mut Self::State,
                u: &Self::Input,
                ext: &ExternalForces,
                log: &mut Vec<Event>,
            ) {
                <$plant>::apply_event_with_forces(self, t, x, u, ext, log)
            }
            fn tension_with_forces(
                &self,
                x: &Self::State,
                u: &Self::Input,
                ext: &ExternalForces,
            ) -> Option<f64> {
                <$plant>::tension_with_forces(self, x, u, ext)
            }
        }
    };
}

forced_plant!(RopePlant);
forced_plant!(Quadrotor);

/// The input of a [`Windy`] plant: the inner plant's input and the forces on the load and on
/// the vehicle (N), on top of the plant's own wind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindInput<U> {
    pub input: U,
    pub load_force: Vector3<f64>,
    pub vehicle_force: Vector3<f64>,
}

/// A plant with external forces on its load and vehicle, carried by the input ([`WindInput`])
/// so that they are held with the command and the rope's event function sees them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Windy<P> {
    pub plant: P,
}

impl<P: ForcedPlant> Windy<P> {
    /// The plant's own wind (at t, or its steady part) with the input's force on the load.
    fn forces(&self, t: Option<f64>, u: &WindInput<P::Input>) -> ExternalForces {
        let own = t.map_or_else(|| self.plant.steady_wind(), |t| self.plant.wind_at(t));
        own.plus(&ExternalForces {
            load: u.load_force,
            vehicle: u.vehicle_force,
        })
    }
}

impl<P: ForcedPlant> Plant for Windy<P> {
    type State = P::State;
    type Input = WindInput<P::Input>;
    const HAS_EVENTS: bool = P::HAS_EVENTS;

    fn derivative(&self, t: f64, x: &P::State, u: &Self::Input) -> <P::State as OdeState>::Tangent {
        self.plant
            .derivative_with_forces(x, &u.input, &self.forces(Some(t), u))
    }
    fn project(&self, x: &mut P::State) -> Drift {
        self.plant.project(x)
    }
    fn event_value(&self, x: &P::State, u: &Self::Input) -> Option<f64> {
        self.plant
            .event_value_with_forces(x, &u.input, &self.forces(None, u))
    }
    fn event_value_at(&self, t: f64, x: &P::State, u: &Self::Input) -> Option<f64> {
        self.plant
            .event_value_with_forces(x, &u.input, &self.forces(Some(t), u))
    }
    fn apply_event(&self, t: f64, x: &mut P::State, u: &Self::Input, log: &mut Vec<Event>) {
        let ext = self.forces(Some(t), u);
        self.plant
            .apply_event_with_forces(t, x, &u.input, &ext, log)
    }
    fn tension(&self, x: &P::State, u: &Self::Input) -> Option<f64> {
        self.plant
            .tension_with_forces(x, &u.input, &self.forces(None, u))
    }
    fn tension_at(&self, t: f64, x: &P::State, u: &Self::Input) -> Option<f64> {
        self.plant
            .tension_with_forces(x, &u.input, &self.forces(Some(t), u))
    }
    fn rope_taut(&self, x: &P::State) -> Option<bool> {
        self.plant.rope_taut(x)
    }
}

/// A law on the inner plant, driving a [`Windy`] plant whose bodies feel `wind(t)` (N). The
/// controller does not know about the wind.
pub struct WindLaw<L, W> {
    pub law: L,
    pub wind: W,
}

impl<P, L, W> Law<Windy<P>> for WindLaw<L, W>
where
    P: ForcedPlant,
    L: Law<P>,
    W: Fn(f64) -> ExternalForces,
{
    type Command = PerturbedCommand<L::Command, WindInput<P::Input>>;
    fn command(
        &self,
        plant: &Windy<P>,
        t: f64,
        x: &P::State,
        z: &Estimates,
        jet: &Jet,
    ) -> Result<Self::Command, ControlError> {
        let command = self.law.command(&plant.plant, t, x, z, jet)?;
        let wind = (self.wind)(t);
        let input = WindInput {
            input: self.law.input(&command),
            load_force: wind.load,
            vehicle_force: wind.vehicle,
        };
        Ok(PerturbedCommand { command, input })
    }
    fn input(&self, c: &Self::Command) -> WindInput<P::Input> {
        c.input
    }
    fn lyapunov(c: &Self::Command) -> (f64, f64) {
        L::lyapunov(&c.command)
    }
    fn estimate(c: &Self::Command) -> Option<Estimate> {
        L::estimate(&c.command)
    }
    fn switches(&self, plant: &Windy<P>, t: f64, x: &P::State, jet: &Jet) -> Switches {
        self.law.switches(&plant.plant, t, x, jet)
    }
}
