//! The closed-loop driver: a controller ([`Law`]) on a plant ([`Plant`]), following a
//! [`Trajectory`], recorded as a time series.
//!
//! Two ways to close the loop ([`ControlMode`]):
//! - **Zero-order hold**: the controller runs at the control rate 1/`dt`; its command is held
//!   while the plant is integrated over the period (RK4 substeps or adaptive Dormand–Prince).
//!   ∫V̇ is then the integral of the held V̇, which is not the derivative of V between samples.
//! - **Continuous**: the controller is evaluated inside every Runge–Kutta stage (the
//!   continuous-time closed loop, as in the thesis's simulations) and ∫V̇ is integrated with the
//!   state, so V(t) − V(0) − ∫₀ᵗ V̇ measures only the integration error: the Lyapunov-consistency
//!   check of §6.1. `dt` is then the sampling period of the record.
//!
//! After every step the plant projects its state back onto its constraints (the drift is
//! reported), and events (rope slack and re-tensioning) are located by bisection and logged.
//! In continuous mode the steps also end at the breakpoints of the law's piecewise shaping
//! functions ([`Law::switches`], [`slung_runtime::switches`]): a step across one loses the
//! integrator's order (the c3 set's σ is only C³ there). On the 60 s circle of the Lyapunov
//! test, RK4 at 1 ms / 0.5 ms gives 2.5e-9 / 8.1e-10 without this (order ≈ 1.6) and
//! 5.1e-10 / 3.2e-11 with it (order 4); Dormand–Prince at tol 1e-13 gives 1.6e-13.
//! A controller error or a non-finite state ends the run with a [`SimError`]; the samples up to
//! it are kept ([`simulate_partial`]).

use super::nominal::{LoadInput, NominalLoad, Quad2dInput, Quad2dPlant, Quad3dInput, Quad3dPlant};
use super::ode::{self, Adaptive, Augmented, AugmentedTangent, OdeState, DOPRI5, RK4};
use super::plant::{Drift, Event, EventKind, Plant};
use super::quadrotor::{Quadrotor, RateQuad};
use super::rope::RopePlant;
use super::rotorcraft::{RotorQuad, RotorQuadInput, RotorQuadState};
use super::trajectory::{self, Jet, Trajectory};
use core::cell::Cell;
use core::fmt::Debug;
use nalgebra::Vector3;
use slung_runtime::controller::Reference;
use slung_runtime::error::ControlError;
use slung_runtime::load_quadrotor::{self, FlightCommand, Interface};
use slung_runtime::switches::Switches;
use slung_runtime::{load, quad2d, quad3d, Estimate, Estimates};
use thiserror::Error;

// ---------------------------------------------------------------------------------------------
// Controllers on plants
// ---------------------------------------------------------------------------------------------

/// A controller that can drive plant `P`: how it observes the plant's state, and how its
/// command becomes the plant's input.
pub trait Law<P: Plant> {
    type Command: Copy + Debug;
    /// The command at (t, x) with the law's observers at z, for the reference jet p*(t) …
    /// p*⁽⁶⁾(t) (each controller takes the entries it needs, [`trajectory::truncate`]). The
    /// driver integrates z with the plant at the rates [`Law::estimate`] gives; laws without
    /// observers ignore it.
    fn command(
        &self,
        plant: &P,
        t: f64,
        x: &P::State,
        z: &Estimates,
        jet: &Jet,
    ) -> Result<Self::Command, ControlError>;
    /// The plant input of a command.
    fn input(&self, c: &Self::Command) -> P::Input;
    /// The plant input at (t, x) where nothing else of the command is read (the plant's
    /// event function and its events inside a continuous step): `input(command(…))` unless
    /// the law has a leaner way to it.
    fn flight_input(
        &self,
        plant: &P,
        t: f64,
        x: &P::State,
        z: &Estimates,
        jet: &Jet,
    ) -> Result<P::Input, ControlError> {
        self.command(plant, t, x, z, jet).map(|c| self.input(&c))
    }
    /// (V, V̇) of a command.
    fn lyapunov(c: &Self::Command) -> (f64, f64);
    /// The observers' estimates and rates of a command; `None` for a law without observers.
    fn estimate(_c: &Self::Command) -> Option<Estimate> {
        None
    }
    /// The switching functions of the law at (t, x): where one changes sign the closed-loop
    /// vector field is not smooth, and the continuous mode ends a step there
    /// ([`Switches`]). None by default.
    fn switches(&self, _plant: &P, _t: f64, _x: &P::State, _jet: &Jet) -> Switches {
        Switches::default()
    }
}

/// The reference of a chain that reads the first N entries of the jet.
pub(crate) fn reference<const N: usize>(jet: &Jet) -> Reference<3, N> {
    Reference {
        jet: trajectory::truncate(jet),
    }
}

/// A plant with a load on a rope that the load chain (`load::Controller`) can drive: what
/// the chain sees of its state, and how the chain's command becomes its input. The one
/// [`Law`] impl of the chain below serves every such plant.
pub trait LoadPlant: Plant {
    /// The chain's state (r_l = (p − p_l)/‖p − p_l‖, ω_l = r_l × (ṗ − ṗ_l)/L).
    fn observe(&self, x: &Self::State) -> load::State;
    /// The plant input of the chain's command.
    fn load_input(c: &load::Command) -> Self::Input;
}

impl LoadPlant for NominalLoad {
    /// On the nominal model the state is the controller's own, normalised onto
    /// ‖r_l‖ = 1, ω_l ⊥ r_l (Runge–Kutta stages leave it by O(h²)).
    fn observe(&self, x: &load::State) -> load::State {
        NominalLoad::projected(x)
    }
    fn load_input(c: &load::Command) -> LoadInput {
        LoadInput::from_command(c)
    }
}

impl LoadPlant for RopePlant {
    fn observe(&self, x: &super::rope::RopeState) -> load::State {
        self.model.load_state(&x.bodies)
    }
    fn load_input(c: &load::Command) -> Vector3<f64> {
        c.vehicle_force
    }
}

impl LoadPlant for Quadrotor {
    fn observe(&self, x: &super::quadrotor::QuadrotorState) -> load::State {
        self.load_state(x)
    }
    fn load_input(c: &load::Command) -> Vector3<f64> {
        c.vehicle_force
    }
}

impl LoadPlant for RotorQuad {
    fn observe(&self, x: &RotorQuadState) -> load::State {
        self.load_state(x)
    }
    /// Through the plant's attitude cascade, as on [`Quadrotor`].
    fn load_input(c: &load::Command) -> RotorQuadInput {
        RotorQuadInput::Force(c.vehicle_force)
    }
}

impl<P: LoadPlant> Law<P> for load::Controller {
    type Command = load::Command;
    fn command(
        &self,
        plant: &P,
        _t: f64,
        x: &P::State,
        z: &Estimates,
        jet: &Jet,
    ) -> Result<load::Command, ControlError> {
        self.control_with(&plant.observe(x), z, &reference(jet))
    }
    fn switches(&self, plant: &P, _t: f64, x: &P::State, jet: &Jet) -> Switches {
        load::Controller::switches(self, &plant.observe(x), &reference(jet))
    }
    fn input(&self, c: &load::Command) -> P::Input {
        P::load_input(c)
    }
    fn lyapunov(c: &load::Command) -> (f64, f64) {
        (c.lyapunov, c.lyapunov_dot)
    }
    fn estimate(c: &load::Command) -> Option<Estimate> {
        Some(c.estimate)
    }
}

/// The `load_quadrotor` controller's state of a [`RotorQuad`]: the load chain's state
/// ([`LoadPlant::observe`]) with the vehicle's R and body rate Ω.
pub fn load_quadrotor_state(plant: &RotorQuad, x: &RotorQuadState) -> load_quadrotor::State {
    let s = plant.observe(x);
    load_quadrotor::State {
        p_l: s.p_l,
        v_l: s.v_l,
        r_l: s.r_l,
        omega_l: s.omega_l,
        rot: x.body.rot,
        omega: x.body.omega,
    }
}

/// The `load_quadrotor` controller driving one of the vehicle's interfaces: thrust with body
/// rates for the plant's rate loop, or thrust with body torque.
#[derive(Clone, Copy, Debug)]
pub struct QuadrotorLaw {
    pub controller: load_quadrotor::Controller,
    pub interface: Interface,
}

/// A `load_quadrotor` command with the interface it is for (which V it reports).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InterfaceCommand {
    pub command: load_quadrotor::Command,
    pub interface: Interface,
}

impl Law<RotorQuad> for QuadrotorLaw {
    type Command = InterfaceCommand;
    fn command(
        &self,
        plant: &RotorQuad,
        _t: f64,
        x: &RotorQuadState,
        z: &Estimates,
        jet: &Jet,
    ) -> Result<InterfaceCommand, ControlError> {
        let command =
            self.controller
                .control_with(&load_quadrotor_state(plant, x), z, &reference(jet))?;
        Ok(InterfaceCommand {
            command,
            interface: self.interface,
        })
    }
    fn switches(&self, plant: &RotorQuad, _t: f64, x: &RotorQuadState, jet: &Jet) -> Switches {
        self.controller
            .switches(&load_quadrotor_state(plant, x), &reference(jet))
    }
    fn input(&self, c: &InterfaceCommand) -> RotorQuadInput {
        rotor_input(c.command.flight(c.interface))
    }
    /// Through the interface's command group alone ([`load_quadrotor::Controller::command`]):
    /// the event function needs no V.
    fn flight_input(
        &self,
        plant: &RotorQuad,
        _t: f64,
        x: &RotorQuadState,
        z: &Estimates,
        jet: &Jet,
    ) -> Result<RotorQuadInput, ControlError> {
        let state = load_quadrotor_state(plant, x);
        let (c, _) = self
            .controller
            .command_with(self.interface, &state, z, &reference(jet))?;
        Ok(rotor_input(c))
    }
    /// V and V̇ of the interface: V along Ṙ = R S(Ω*) for rates, V₃ for torque.
    fn lyapunov(c: &InterfaceCommand) -> (f64, f64) {
        let (v, dv, _) = c.command.lyapunov_of(c.interface);
        (v, dv)
    }
    fn estimate(c: &InterfaceCommand) -> Option<Estimate> {
        Some(c.command.estimate)
    }
}

/// The rotor plant's input of a `load_quadrotor` flight command.
pub(crate) fn rotor_input(c: FlightCommand) -> RotorQuadInput {
    match c {
        FlightCommand::Rates { thrust, body_rates } => RotorQuadInput::Rates { thrust, body_rates },
        FlightCommand::Torque { thrust, torque } => RotorQuadInput::Torque { thrust, torque },
    }
}

fn quad3d_input(c: &quad3d::Command) -> Quad3dInput {
    Quad3dInput {
        thrust: c.thrust,
        omega: c.omega,
    }
}

impl Law<Quad3dPlant> for quad3d::Controller {
    type Command = quad3d::Command;
    fn command(
        &self,
        _: &Quad3dPlant,
        _t: f64,
        x: &quad3d::State,
        _z: &Estimates,
        jet: &Jet,
    ) -> Result<quad3d::Command, ControlError> {
        self.control(x, &reference(jet))
    }
    fn switches(&self, _: &Quad3dPlant, _t: f64, x: &quad3d::State, jet: &Jet) -> Switches {
        quad3d::Controller::switches(self, x, &reference(jet))
    }
    fn input(&self, c: &quad3d::Command) -> Quad3dInput {
        quad3d_input(c)
    }
    fn lyapunov(c: &quad3d::Command) -> (f64, f64) {
        (c.lyapunov, c.lyapunov_dot)
    }
}

impl Law<RateQuad> for quad3d::Controller {
    type Command = quad3d::Command;
    fn command(
        &self,
        _: &RateQuad,
        _t: f64,
        x: &super::quadrotor::RateQuadState,
        _z: &Estimates,
        jet: &Jet,
    ) -> Result<quad3d::Command, ControlError> {
        self.control(&x.kinematic(), &reference(jet))
    }
    fn switches(
        &self,
        _: &RateQuad,
        _t: f64,
        x: &super::quadrotor::RateQuadState,
        jet: &Jet,
    ) -> Switches {
        quad3d::Controller::switches(self, &x.kinematic(), &reference(jet))
    }
    fn input(&self, c: &quad3d::Command) -> Quad3dInput {
        quad3d_input(c)
    }
    fn lyapunov(c: &quad3d::Command) -> (f64, f64) {
        (c.lyapunov, c.lyapunov_dot)
    }
}

impl Law<Quad2dPlant> for quad2d::Controller {
    type Command = quad2d::Command;
    /// The planar model lives in the b₁–b₃ plane of the 3-D trajectory
    /// ([`trajectory::planar`]).
    fn command(
        &self,
        _: &Quad2dPlant,
        _t: f64,
        x: &quad2d::State,
        _z: &Estimates,
        jet: &Jet,
    ) -> Result<quad2d::Command, ControlError> {
        self.control(
            x,
            &quad2d::Reference {
                jet: trajectory::planar(jet),
            },
        )
    }
    fn switches(&self, _: &Quad2dPlant, _t: f64, x: &quad2d::State, jet: &Jet) -> Switches {
        let reference = quad2d::Reference {
            jet: trajectory::planar(jet),
        };
        quad2d::Controller::switches(self, x, &reference)
    }
    fn input(&self, c: &quad2d::Command) -> Quad2dInput {
        Quad2dInput {
            thrust: c.thrust,
            omega: c.omega,
        }
    }
    fn lyapunov(c: &quad2d::Command) -> (f64, f64) {
        (c.lyapunov, c.lyapunov_dot)
    }
}

/// A law whose plant input is altered by a disturbance script `perturb(t, u) -> u'` (e.g. a
/// downward jerk on the vehicle, a motor cut-out): the controller still sees the true state
/// and computes its command as usual, the plant receives the perturbed input.
pub struct Perturbed<L, F> {
    pub law: L,
    pub perturb: F,
}

/// The command of a [`Perturbed`] law: the controller's command and the input applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerturbedCommand<C, U> {
    pub command: C,
    pub input: U,
}

impl<P, L, F> Law<P> for Perturbed<L, F>
where
    P: Plant,
    L: Law<P>,
    F: Fn(f64, P::Input) -> P::Input,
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
        let input = (self.perturb)(t, self.law.input(&command));
        Ok(PerturbedCommand { command, input })
    }
    fn input(&self, c: &Self::Command) -> P::Input {
        c.input
    }
    fn flight_input(
        &self,
        plant: &P,
        t: f64,
        x: &P::State,
        z: &Estimates,
        jet: &Jet,
    ) -> Result<P::Input, ControlError> {
        let u = self.law.flight_input(plant, t, x, z, jet)?;
        Ok((self.perturb)(t, u))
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
// Options, records, errors
// ---------------------------------------------------------------------------------------------

/// How the controller is connected to the plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlMode {
    /// Evaluated every `dt`, the command held in between.
    ZeroOrderHold,
    /// Evaluated inside every integrator stage (continuous-time closed loop).
    Continuous,
}

/// The integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Classical RK4 with `substeps` equal steps per `dt`.
    Rk4 { substeps: usize },
    /// Dormand–Prince 5(4) with error control; `Adaptive::h_max` caps the step.
    Dopri5(Adaptive),
}

/// Options of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// Duration (s).
    pub t_end: f64,
    /// Control period under zero-order hold; sampling period in continuous mode (s).
    pub dt: f64,
    pub mode: ControlMode,
    pub method: Method,
    /// Record every n-th sample (≥ 1); the last sample is always recorded.
    pub record_every: usize,
    /// Width of the time bracket an event is located to (s).
    pub event_tolerance: f64,
    /// More events than this end the run ([`SimError::TooManyEvents`]).
    pub max_events: usize,
}

impl Default for SimOptions {
    /// 10 s at 1 kHz, zero-order hold, one RK4 step per period, every sample recorded.
    fn default() -> Self {
        SimOptions {
            t_end: 10.0,
            dt: 1e-3,
            mode: ControlMode::ZeroOrderHold,
            method: Method::Rk4 { substeps: 1 },
            record_every: 1,
            event_tolerance: 1e-10,
            max_events: 10_000,
        }
    }
}

/// Event functions within this of zero count as on the surface (not yet crossed).
const EVENT_SLACK: f64 = 1e-9;

/// One recorded sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<X, C> {
    pub t: f64,
    /// The plant state.
    pub state: X,
    /// The law's observers' states z_d, z_a (zero for a law without observers).
    pub estimates: Estimates,
    /// p*(t) … p*⁽⁶⁾(t).
    pub reference: Jet,
    /// The controller's command at this sample (the held one under zero-order hold).
    pub command: C,
    /// V at (t, x(t)).
    pub lyapunov: f64,
    /// V̇ at (t, x(t)) (along the controller's model).
    pub lyapunov_dot: f64,
    /// V(0) + ∫₀ᵗ V̇ dt.
    pub lyapunov_integral: f64,
    /// The plant's rope tension per unit load mass (m/s²), zero while slack; for the nominal
    /// load model the commanded T_l; `None` without a rope.
    pub tension: Option<f64>,
}

/// A slack interval of the rope.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlackInterval {
    /// Which rope (0 on the single-rope plants).
    pub rope: usize,
    pub start: f64,
    /// `None` if the rope was still slack at the end of the run.
    pub end: Option<f64>,
}

impl SlackInterval {
    pub fn duration(&self, t_end: f64) -> f64 {
        self.end.unwrap_or(t_end) - self.start
    }
}

/// Counters and extremes of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// Time reached.
    pub t: f64,
    /// Accepted integrator steps (including the partial steps at events).
    pub steps: usize,
    /// Rejected adaptive steps.
    pub rejected: usize,
    /// Calls of the controller.
    pub controller_evaluations: usize,
    /// max over the samples of |V(t) − V(0) − ∫₀ᵗ V̇|.
    pub max_lyapunov_error: f64,
    /// Worst constraint drift before projection, over all steps.
    pub drift: Drift,
    /// Every event, in order.
    pub events: Vec<Event>,
    /// Steps ended at a breakpoint of the law (continuous mode).
    pub breakpoints: usize,
    /// The smallest rope tension (per unit load mass) over the samples with a taut rope.
    pub min_taut_tension: Option<f64>,
    /// max ‖d̂‖ and max ‖â‖ over every control step, for a law with observers.
    pub max_estimate: Option<(f64, f64)>,
}

impl Summary {
    /// Number of times the rope went slack.
    pub fn slack_count(&self) -> usize {
        self.events
            .iter()
            .filter(|e| matches!(e.kind, EventKind::Slack { .. }))
            .count()
    }

    /// The slack intervals (start, end) from the event log, rope by rope: a re-tension ends
    /// its own rope's last interval.
    pub fn slack_intervals(&self) -> Vec<SlackInterval> {
        let mut out: Vec<SlackInterval> = Vec::new();
        for e in &self.events {
            match e.kind {
                EventKind::Slack { .. } => out.push(SlackInterval {
                    rope: e.rope,
                    start: e.t,
                    end: None,
                }),
                EventKind::Retension { .. } => {
                    if let Some(last) = out.iter_mut().rev().find(|i| i.rope == e.rope) {
                        if last.end.is_none() {
                            last.end = Some(e.t);
                        }
                    }
                }
            }
        }
        out
    }
}

/// A recorded run.
#[derive(Clone, Debug, PartialEq)]
pub struct Run<X, C> {
    pub samples: Vec<Sample<X, C>>,
    pub summary: Summary,
}

/// Why a run ended early, or could not start.
#[derive(Clone, Copy, Debug, PartialEq, Error)]
pub enum SimError {
    #[error("the controller failed at t = {t} s: {source}")]
    Control {
        t: f64,
        #[source]
        source: ControlError,
    },
    #[error("the state became non-finite at t = {t} s")]
    NonFiniteState { t: f64 },
    #[error("the adaptive step fell to {h:e} s at t = {t} s")]
    StepSizeTooSmall { t: f64, h: f64 },
    #[error("more than {max} events by t = {t} s")]
    TooManyEvents { t: f64, max: usize },
    #[error("invalid option `{name}` = {value}: {requirement}")]
    InvalidOption {
        name: &'static str,
        value: f64,
        requirement: &'static str,
    },
}

impl SimOptions {
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |name, value, requirement| {
            Err(SimError::InvalidOption {
                name,
                value,
                requirement,
            })
        };
        if !(self.t_end.is_finite() && self.t_end >= 0.0) {
            return bad("t_end", self.t_end, "must be finite and ≥ 0");
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return bad("dt", self.dt, "must be finite and > 0");
        }
        if self.record_every == 0 {
            return bad("record_every", 0.0, "must be ≥ 1");
        }
        if !(self.event_tolerance.is_finite() && self.event_tolerance > 0.0) {
            return bad(
                "event_tolerance",
                self.event_tolerance,
                "must be finite and > 0",
            );
        }
        match self.method {
            Method::Rk4 { substeps: 0 } => bad("substeps", 0.0, "must be ≥ 1"),
            Method::Dopri5(a) if !a.is_valid() => bad(
                "adaptive",
                a.rtol,
                "needs rtol, atol ≥ 0 (one > 0), h_init, h_min > 0, fac_max > 1",
            ),
            _ => Ok(()),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The engine
// ---------------------------------------------------------------------------------------------

/// What the stepping loop needs from the closed loop, for a state type Y.
trait Hooks<Y: OdeState> {
    fn field(&self, t: f64, y: &Y) -> Result<Y::Tangent, SimError>;
    fn event_value(&self, t: f64, y: &Y) -> Result<Option<f64>, SimError>;
    fn apply_event(&self, t: f64, y: &mut Y, log: &mut Vec<Event>) -> Result<(), SimError>;
    fn project(&self, y: &mut Y) -> Drift;
    /// Switching functions of the vector field (none under a held input).
    fn switches(&self, _t: f64, _y: &Y) -> Switches {
        Switches::default()
    }
}

/// The plant and the observers' states under a held input and held observer rates ż (so
/// that z advances by one forward-Euler step per period, as on a flight computer).
struct Held<'a, P: Plant> {
    plant: &'a P,
    u: P::Input,
    z_rate: Estimates,
}

/// The plant's state with the law's observers' states.
type Observed<X> = (X, Estimates);

impl<P: Plant> Hooks<Observed<P::State>> for Held<'_, P> {
    fn field(
        &self,
        t: f64,
        y: &Observed<P::State>,
    ) -> Result<<Observed<P::State> as OdeState>::Tangent, SimError> {
        Ok((self.plant.derivative(t, &y.0, &self.u), self.z_rate))
    }
    fn event_value(&self, t: f64, y: &Observed<P::State>) -> Result<Option<f64>, SimError> {
        Ok(self.plant.event_value_at(t, &y.0, &self.u))
    }
    fn apply_event(
        &self,
        t: f64,
        y: &mut Observed<P::State>,
        log: &mut Vec<Event>,
    ) -> Result<(), SimError> {
        self.plant.apply_event(t, &mut y.0, &self.u, log);
        Ok(())
    }
    fn project(&self, y: &mut Observed<P::State>) -> Drift {
        self.plant.project(&mut y.0)
    }
}

/// The continuous closed loop with ∫V̇.
struct Closed<'a, P: Plant, L: Law<P>, T: Trajectory + ?Sized> {
    plant: &'a P,
    law: &'a L,
    traj: &'a T,
    evaluations: Cell<usize>,
}

impl<P: Plant, L: Law<P>, T: Trajectory + ?Sized> Closed<'_, P, L, T> {
    /// One evaluation of the law at t on the reference there, counted.
    fn evaluate<R>(
        &self,
        t: f64,
        law: impl FnOnce(&Jet) -> Result<R, ControlError>,
    ) -> Result<R, SimError> {
        self.evaluations.set(self.evaluations.get() + 1);
        law(&self.traj.jet(t)).map_err(|source| SimError::Control { t, source })
    }

    fn command(&self, t: f64, y: &Observed<P::State>) -> Result<L::Command, SimError> {
        self.evaluate(t, |jet| self.law.command(self.plant, t, &y.0, &y.1, jet))
    }

    /// The plant input alone ([`Law::flight_input`]), where no V is read.
    fn input(&self, t: f64, y: &Observed<P::State>) -> Result<P::Input, SimError> {
        self.evaluate(t, |jet| {
            self.law.flight_input(self.plant, t, &y.0, &y.1, jet)
        })
    }
}

/// The observers' rates of a command (zero without observers).
fn observer_rate<P: Plant, L: Law<P>>(c: &L::Command) -> Estimates {
    L::estimate(c).map_or(Estimates::ZERO, |e| e.rate)
}

type AugTangent<X> = AugmentedTangent<<X as OdeState>::Tangent>;

impl<P: Plant, L: Law<P>, T: Trajectory + ?Sized> Hooks<Augmented<Observed<P::State>>>
    for Closed<'_, P, L, T>
{
    fn field(
        &self,
        t: f64,
        y: &Augmented<Observed<P::State>>,
    ) -> Result<AugTangent<Observed<P::State>>, SimError> {
        let c = self.command(t, &y.x)?;
        let u = self.law.input(&c);
        Ok(AugmentedTangent {
            dx: (
                self.plant.derivative(t, &y.x.0, &u),
                observer_rate::<P, L>(&c),
            ),
            integrand: L::lyapunov(&c).1,
        })
    }
    fn event_value(
        &self,
        t: f64,
        y: &Augmented<Observed<P::State>>,
    ) -> Result<Option<f64>, SimError> {
        if !P::HAS_EVENTS {
            return Ok(None);
        }
        let u = self.input(t, &y.x)?;
        Ok(self.plant.event_value_at(t, &y.x.0, &u))
    }
    fn apply_event(
        &self,
        t: f64,
        y: &mut Augmented<Observed<P::State>>,
        log: &mut Vec<Event>,
    ) -> Result<(), SimError> {
        let u = self.input(t, &y.x)?;
        self.plant.apply_event(t, &mut y.x.0, &u, log);
        Ok(())
    }
    fn project(&self, y: &mut Augmented<Observed<P::State>>) -> Drift {
        self.plant.project(&mut y.x.0)
    }
    fn switches(&self, t: f64, y: &Augmented<Observed<P::State>>) -> Switches {
        self.law.switches(self.plant, t, &y.x.0, &self.traj.jet(t))
    }
}

/// One step of the method without error control (for the bisection of events).
fn plain_step<Y: OdeState, H: Hooks<Y>>(
    method: &Method,
    hooks: &H,
    t: f64,
    y: &Y,
    h: f64,
) -> Result<Y, SimError> {
    let mut f = |t: f64, y: &Y| hooks.field(t, y);
    Ok(match method {
        Method::Rk4 { .. } => ode::rk_step(&RK4, &mut f, t, y, h)?.0,
        Method::Dopri5(_) => ode::rk_step(&DOPRI5, &mut f, t, y, h)?.0,
    })
}

struct Stepper {
    method: Method,
    /// Current adaptive step.
    h: f64,
}

impl Stepper {
    /// Integrate y from t0 to t1, with projections and events.
    fn advance<Y: OdeState, H: Hooks<Y>>(
        &mut self,
        hooks: &H,
        opts: &SimOptions,
        t0: f64,
        t1: f64,
        y: &mut Y,
        summary: &mut Summary,
    ) -> Result<(), SimError> {
        let mut t = t0;
        let mut g0 = hooks.event_value(t, y)?;
        let mut s0 = hooks.switches(t, y);
        let nominal = match self.method {
            Method::Rk4 { substeps } => (t1 - t0) / substeps as f64,
            Method::Dopri5(_) => f64::NAN,
        };
        while t < t1 {
            // A mode that contradicts its own event function (e.g. a taut rope with negative
            // tension at the start): switch now.
            if let Some(g) = g0 {
                if g < -EVENT_SLACK {
                    self.fire(hooks, opts, t, y, summary)?;
                    g0 = hooks.event_value(t, y)?;
                    s0 = hooks.switches(t, y);
                }
            }
            let remaining = t1 - t;
            let (h, last) = match self.method {
                Method::Rk4 { .. } => {
                    if remaining <= nominal * (1.0 + 1e-9) {
                        (remaining, true)
                    } else {
                        (nominal, false)
                    }
                }
                Method::Dopri5(_) => {
                    if self.h >= remaining * (1.0 - 1e-12) {
                        (remaining, true)
                    } else {
                        (self.h, false)
                    }
                }
            };
            let y1 = match self.method {
                Method::Rk4 { .. } => {
                    let mut f = |t: f64, y: &Y| hooks.field(t, y);
                    ode::rk_step(&RK4, &mut f, t, y, h)?.0
                }
                Method::Dopri5(a) => {
                    let mut f = |t: f64, y: &Y| hooks.field(t, y);
                    let trial = a.try_step(&mut f, t, y, h)?;
                    if !trial.accepted {
                        summary.rejected += 1;
                        self.h = trial.h_next;
                        if self.h < a.h_min {
                            return Err(SimError::StepSizeTooSmall { t, h: self.h });
                        }
                        continue;
                    }
                    // A step shortened to land on t1 says little about the next one.
                    self.h = if last {
                        trial.h_next.max(self.h).min(a.h_max)
                    } else {
                        trial.h_next
                    };
                    trial.x
                }
            };
            let t_new = if last { t1 } else { t + h };
            if !y1.is_finite() {
                return Err(SimError::NonFiniteState { t: t_new });
            }
            summary.steps += 1;
            let g1 = hooks.event_value(t_new, &y1)?;
            let s1 = hooks.switches(t_new, &y1);
            let fired = |g: Option<f64>| matches!((g0, g), (Some(a), Some(b)) if a >= -EVENT_SLACK && b < 0.0);
            if fired(g1) || s1.crossed_from(&s0) {
                // Bisect the step for the first state past the earliest crossing (of the event
                // function or of a switching function).
                let (mut lo, mut hi) = (0.0, h);
                let (mut y_hi, mut g_hi, mut s_hi) = (y1, g1, s1);
                while hi - lo > opts.event_tolerance {
                    let mid = 0.5 * (lo + hi);
                    let y_mid = plain_step(&self.method, hooks, t, y, mid)?;
                    let g_mid = hooks.event_value(t + mid, &y_mid)?;
                    let s_mid = hooks.switches(t + mid, &y_mid);
                    if fired(g_mid) || s_mid.crossed_from(&s0) {
                        hi = mid;
                        (y_hi, g_hi, s_hi) = (y_mid, g_mid, s_mid);
                    } else {
                        lo = mid;
                    }
                }
                let t_ev = if hi == h { t_new } else { t + hi };
                *y = y_hi;
                summary.drift = summary.drift.max(hooks.project(y));
                if fired(g_hi) {
                    self.fire(hooks, opts, t_ev, y, summary)?;
                    g0 = hooks.event_value(t_ev, y)?;
                } else {
                    summary.breakpoints += 1;
                    g0 = g_hi;
                }
                t = t_ev;
                s0 = s_hi;
            } else {
                *y = y1;
                summary.drift = summary.drift.max(hooks.project(y));
                t = t_new;
                g0 = g1;
                s0 = s1;
            }
        }
        Ok(())
    }

    fn fire<Y: OdeState, H: Hooks<Y>>(
        &self,
        hooks: &H,
        opts: &SimOptions,
        t: f64,
        y: &mut Y,
        summary: &mut Summary,
    ) -> Result<(), SimError> {
        hooks.apply_event(t, y, &mut summary.events)?;
        if summary.events.len() > opts.max_events {
            return Err(SimError::TooManyEvents {
                t,
                max: opts.max_events,
            });
        }
        Ok(())
    }
}

fn initial_step(method: &Method, dt: f64) -> f64 {
    match method {
        Method::Rk4 { .. } => dt,
        Method::Dopri5(a) => a.h_init.min(a.h_max).min(dt),
    }
}

/// Run `law` on `plant` from x0 along `traj`; the run up to the error on failure.
///
/// Never panics on a failing controller or a diverging state: the returned error says what
/// stopped the run and when, and the run holds every sample before it.
pub fn simulate_partial<P, L, T>(
    plant: &P,
    law: &L,
    traj: &T,
    x0: P::State,
    opts: &SimOptions,
) -> (Run<P::State, L::Command>, Option<SimError>)
where
    P: Plant,
    L: Law<P>,
    T: Trajectory + ?Sized,
{
    simulate_partial_observed(plant, law, traj, x0, Estimates::ZERO, opts)
}

/// [`simulate_partial`] with the law's observers starting at `z0` instead of zero (e.g. a
/// previous flight's estimates).
pub fn simulate_partial_observed<P, L, T>(
    plant: &P,
    law: &L,
    traj: &T,
    x0: P::State,
    z0: Estimates,
    opts: &SimOptions,
) -> (Run<P::State, L::Command>, Option<SimError>)
where
    P: Plant,
    L: Law<P>,
    T: Trajectory + ?Sized,
{
    let mut samples = Vec::new();
    let mut record = |s| samples.push(s);
    let (summary, error) = simulate_streamed(plant, law, traj, x0, z0, opts, &mut record);
    (Run { samples, summary }, error)
}

/// [`simulate_partial_observed`] handing each recorded sample to `record` instead of keeping
/// it: memory stays bounded however long the run (the caller decides what to keep).
pub fn simulate_streamed<P, L, T>(
    plant: &P,
    law: &L,
    traj: &T,
    x0: P::State,
    z0: Estimates,
    opts: &SimOptions,
    record: &mut dyn FnMut(Sample<P::State, L::Command>),
) -> (Summary, Option<SimError>)
where
    P: Plant,
    L: Law<P>,
    T: Trajectory + ?Sized,
{
    let mut summary = Summary::default();
    let error = run_into(plant, law, traj, (x0, z0), opts, &mut summary, record).err();
    (summary, error)
}

/// Run `law` on `plant` from x0 along `traj` ([`simulate_partial`] without the partial run).
pub fn simulate<P, L, T>(
    plant: &P,
    law: &L,
    traj: &T,
    x0: P::State,
    opts: &SimOptions,
) -> Result<Run<P::State, L::Command>, SimError>
where
    P: Plant,
    L: Law<P>,
    T: Trajectory + ?Sized,
{
    simulate_observed(plant, law, traj, x0, Estimates::ZERO, opts)
}

/// [`simulate`] with the law's observers starting at `z0`.
pub fn simulate_observed<P, L, T>(
    plant: &P,
    law: &L,
    traj: &T,
    x0: P::State,
    z0: Estimates,
    opts: &SimOptions,
) -> Result<Run<P::State, L::Command>, SimError>
where
    P: Plant,
    L: Law<P>,
    T: Trajectory + ?Sized,
{
    match simulate_partial_observed(plant, law, traj, x0, z0, opts) {
        (run, None) => Ok(run),
        (_, Some(e)) => Err(e),
    }
}

fn run_into<P, L, T>(
    plant: &P,
    law: &L,
    traj: &T,
    (x0, z0): (P::State, Estimates),
    opts: &SimOptions,
    summary: &mut Summary,
    record: &mut dyn FnMut(Sample<P::State, L::Command>),
) -> Result<(), SimError>
where
    P: Plant,
    L: Law<P>,
    T: Trajectory + ?Sized,
{
    opts.validate()?;
    let closed = Closed {
        plant,
        law,
        traj,
        evaluations: Cell::new(0),
    };
    let (mut x, mut z) = (x0, z0);
    summary.drift = plant.project(&mut x);
    if !x.is_finite() {
        return Err(SimError::NonFiniteState { t: 0.0 });
    }
    let n = (opts.t_end / opts.dt - 1e-9).ceil().max(0.0) as usize;
    let grid = |k: usize| (k as f64 * opts.dt).min(opts.t_end);
    let mut stepper = Stepper {
        method: opts.method,
        h: initial_step(&opts.method, opts.dt),
    };
    let mut integral = f64::NAN;
    let result = (|| {
        for k in 0..=n {
            let t = grid(k);
            let jet = traj.jet(t);
            let mut y = (x, z);
            let mut c = closed.command(t, &y)?;
            // A new command can contradict the plant's mode (e.g. a taut rope whose tension
            // turns negative under it): switch before recording.
            if plant
                .event_value_at(t, &y.0, &law.input(&c))
                .is_some_and(|g| g < -EVENT_SLACK)
            {
                plant.apply_event(t, &mut y.0, &law.input(&c), &mut summary.events);
                if summary.events.len() > opts.max_events {
                    return Err(SimError::TooManyEvents {
                        t,
                        max: opts.max_events,
                    });
                }
                c = closed.command(t, &y)?;
            }
            (x, z) = y;
            let (v, v_dot) = L::lyapunov(&c);
            if let Some(e) = L::estimate(&c) {
                let (d, a) = summary.max_estimate.unwrap_or((0.0, 0.0));
                summary.max_estimate = Some((d.max(e.d_hat.norm()), a.max(e.a_hat.norm())));
            }
            if k == 0 {
                integral = v;
            }
            let s = &mut *summary;
            s.t = t;
            s.max_lyapunov_error = s.max_lyapunov_error.max((v - integral).abs());
            let u = law.input(&c);
            let tension = plant.tension_at(t, &x, &u);
            if let Some(tn) = tension {
                if plant.rope_taut(&x) != Some(false) {
                    s.min_taut_tension = Some(s.min_taut_tension.map_or(tn, |m: f64| m.min(tn)));
                }
            }
            if k % opts.record_every == 0 || k == n {
                record(Sample {
                    t,
                    state: x.clone(),
                    estimates: z,
                    reference: jet,
                    command: c,
                    lyapunov: v,
                    lyapunov_dot: v_dot,
                    lyapunov_integral: integral,
                    tension,
                });
            }
            if k == n {
                break;
            }
            let t1 = grid(k + 1);
            match opts.mode {
                ControlMode::ZeroOrderHold => {
                    let held = Held {
                        plant,
                        u,
                        z_rate: observer_rate::<P, L>(&c),
                    };
                    let mut y = (x, z);
                    stepper.advance(&held, opts, t, t1, &mut y, summary)?;
                    (x, z) = y;
                    integral += v_dot * (t1 - t);
                }
                ControlMode::Continuous => {
                    let mut y = Augmented {
                        x: (x, z),
                        integral,
                    };
                    stepper.advance(&closed, opts, t, t1, &mut y, summary)?;
                    (x, z) = y.x;
                    integral = y.integral;
                }
            }
            summary.t = t1;
        }
        Ok(())
    })();
    summary.controller_evaluations = closed.evaluations.get();
    result
}
