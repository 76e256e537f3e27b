//! The team controllers (`slung_runtime::load_team::{n2, n3, n4}`) on the team plants, for the
//! driver: [`TeamLaw`] drives [`Team`] through the vehicles' rates, torque or force
//! (attitude cascade) inputs, and [`ForceTeam`] through the force interface.
//!
//! - The controller's state is the plant's [`TeamView`]: the load, each rope's direction rᵢ and
//!   rate ωᵢ = rᵢ × (vᵢ − v_l)/Lᵢ, each vehicle's Rᵢ and body rate Ωᵢ.
//! - The observers' states (z_d of the load, z_a,i of each rope, [`TeamEstimates`]) are the
//!   controller's memory. The driver carries one rope's [`Estimates`], so they ride beside
//!   the plant's state instead: [`Observed`] is a plant whose state is (the plant's state, z) and
//!   whose input is (the plant's input, ż). The driver holds the input over a control period
//!   under zero-order hold, so z advances by one forward-Euler step a period, as the driver
//!   advances a single vehicle's observers (and as a flight computer would); in continuous mode
//!   ż is evaluated in every stage. [`Law::estimate`] reports d̂ and the largest âᵢ (for the
//!   run's summary) with a zero rate, so the driver's own states stay zero.
//! - The team controllers compute no V: [`Law::lyapunov`] is (0, 0) (finite: the continuous
//!   mode integrates V̇ with the state, and a NaN would end the run as a non-finite state).
//! - One controller type per N in the runtime (`n2::Controller`, …), one trait over them
//!   (`slung_runtime::load_team::TeamController`) and N-generic state and command types: the
//!   law is written once, generic over N.

use super::{ForceInput, ForceTeam, Team, TeamInput, TeamState, TeamView};
use crate::driver::Law;
use crate::ode::{OdeState, Tangent};
use crate::plant::{Drift, Event, Plant};
use crate::rotorcraft::RotorQuadInput;
use crate::so3;
use crate::trajectory::{self, Jet};
use core::marker::PhantomData;
use nalgebra::{Matrix3, Vector3};
use slung_runtime::error::ControlError;
pub use slung_runtime::load_team::TeamController;
use slung_runtime::load_team::{Command, Estimates, FlightCommand, Interface, Reference, State};
use slung_runtime::Estimate;

// ---------------------------------------------------------------------------------------------
// The observers' states
// ---------------------------------------------------------------------------------------------

/// The team's observers' states (or their rates): z_d of the load, z_a,i of each rope, the
/// runtime's type with the integrators' traits.
pub type TeamEstimates<const N: usize> = Estimates<N>;

fn map_estimates<const N: usize>(z: &Estimates<N>, f: impl Fn(f64) -> f64) -> Estimates<N> {
    Estimates {
        z_d: z.z_d.map(&f),
        z_a: z.z_a.map(|z| z.map(&f)),
    }
}

impl<const N: usize> Tangent for Estimates<N> {
    const DIM: usize = 3 + 3 * N;
    fn zero() -> Self {
        Self::ZERO
    }
    fn axpy(&mut self, a: f64, x: &Self) {
        self.z_d += x.z_d * a;
        for (z, dz) in self.z_a.iter_mut().zip(&x.z_a) {
            *z += dz * a;
        }
    }
    fn component(&self, i: usize) -> f64 {
        if i < 3 {
            self.z_d[i]
        } else {
            self.z_a[(i - 3) / 3][(i - 3) % 3]
        }
    }
}

impl<const N: usize> OdeState for Estimates<N> {
    type Tangent = Self;
    fn retract(&self, delta: &Self) -> Self {
        let mut z = *self;
        z.axpy(1.0, delta);
        z
    }
    fn magnitudes(&self) -> Self {
        map_estimates(self, f64::abs)
    }
    fn is_finite(&self) -> bool {
        (0..Self::DIM).all(|i| self.component(i).is_finite())
    }
}

// ---------------------------------------------------------------------------------------------
// A plant with the controller's memory
// ---------------------------------------------------------------------------------------------

/// A plant `P` with a controller's memory `Z` (a vector space) beside its state: state
/// (x, z), input (u, ż); events, projection and tensions are `P`'s on (x, u).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observed<P, Z> {
    pub plant: P,
    memory: PhantomData<Z>,
}

impl<P, Z> Observed<P, Z> {
    pub fn new(plant: P) -> Self {
        Observed {
            plant,
            memory: PhantomData,
        }
    }
}

/// [`Team`] with the team controller's observers.
pub type ObservedTeam<const N: usize> = Observed<Team<N>, TeamEstimates<N>>;
/// [`ForceTeam`] with the team controller's observers.
pub type ObservedForceTeam<const N: usize> = Observed<ForceTeam<N>, TeamEstimates<N>>;

impl<P, Z> Plant for Observed<P, Z>
where
    P: Plant,
    Z: OdeState<Tangent = Z> + Tangent + Copy,
{
    type State = (P::State, Z);
    type Input = (P::Input, Z);
    const HAS_EVENTS: bool = P::HAS_EVENTS;

    fn derivative(
        &self,
        t: f64,
        x: &Self::State,
        u: &Self::Input,
    ) -> <Self::State as OdeState>::Tangent {
        (self.plant.derivative(t, &x.0, &u.0), u.1)
    }
    fn project(&self, x: &mut Self::State) -> Drift {
        self.plant.project(&mut x.0)
    }
    fn event_value(&self, x: &Self::State, u: &Self::Input) -> Option<f64> {
        self.plant.event_value(&x.0, &u.0)
    }
    fn event_value_at(&self, t: f64, x: &Self::State, u: &Self::Input) -> Option<f64> {
        self.plant.event_value_at(t, &x.0, &u.0)
    }
    fn apply_event(&self, t: f64, x: &mut Self::State, u: &Self::Input, log: &mut Vec<Event>) {
        self.plant.apply_event(t, &mut x.0, &u.0, log)
    }
    fn tension(&self, x: &Self::State, u: &Self::Input) -> Option<f64> {
        self.plant.tension(&x.0, &u.0)
    }
    fn tension_at(&self, t: f64, x: &Self::State, u: &Self::Input) -> Option<f64> {
        self.plant.tension_at(t, &x.0, &u.0)
    }
    fn rope_taut(&self, x: &Self::State) -> Option<bool> {
        self.plant.rope_taut(&x.0)
    }
}

// ---------------------------------------------------------------------------------------------
// The controllers, whatever N
// ---------------------------------------------------------------------------------------------

/// What the vehicles are sent, whatever N.
pub type TeamFlight<const N: usize> = FlightCommand<N>;
/// A team command, whatever N.
pub type TeamCommand<const N: usize> = Command<N>;

/// The controller's view of the plant's state.
fn controller_state<const N: usize>(x: &TeamView<N>) -> State<N> {
    State {
        p_l: x.p_l,
        v_l: x.v_l,
        r: x.r,
        omega: x.omega_rope,
        rot: x.rot,
        omega_body: x.omega,
    }
}

/// The command of `interface` at the plant's view x, the observers at z, on the jet.
fn team_command<C: TeamController<N>, const N: usize>(
    controller: &C,
    interface: Interface,
    x: &TeamView<N>,
    z: &Estimates<N>,
    jet: &Jet,
) -> Result<Command<N>, ControlError> {
    let reference = Reference {
        jet: trajectory::truncate(jet),
    };
    controller.command(interface, &controller_state(x), z, &reference)
}

// ---------------------------------------------------------------------------------------------
// The law
// ---------------------------------------------------------------------------------------------

/// A team controller driving one interface of the vehicles: on [`ObservedTeam`] rates and
/// torque go to each vehicle's rate loop and rotors, force through its attitude cascade
/// ([`RotorQuadInput::Force`]); on [`ObservedForceTeam`] the force interface's U_i are applied
/// (the other interfaces apply their `vehicle_force`).
#[derive(Clone, Copy, Debug)]
pub struct TeamLaw<C> {
    pub controller: C,
    pub interface: Interface,
}

impl<C> TeamLaw<C> {
    pub fn new(controller: C, interface: Interface) -> Self {
        TeamLaw {
            controller,
            interface,
        }
    }

    /// A state at (p_l, v_l) settled onto the controller's hover: every rope along its
    /// rᵢ* = μᵢ/‖μᵢ‖ with ωᵢ = 0 (the vehicles move with the load), each vehicle's b₃ along
    /// its Uᵢ with b₁ in the x–z plane of b₃ (heading 0) and Ωᵢ its commanded rate (rates
    /// interface; zero otherwise), by a few fixed-point passes of the command at t = 0.
    pub fn settled<const N: usize>(
        &self,
        team: &Team<N>,
        p_l: Vector3<f64>,
        v_l: Vector3<f64>,
        jet: &Jet,
    ) -> Result<TeamState<N>, ControlError>
    where
        C: TeamController<N>,
    {
        let mut view = TeamView {
            p_l,
            v_l,
            r: [Vector3::z(); N],
            omega_rope: [Vector3::zeros(); N],
            rot: [Matrix3::identity(); N],
            omega: [Vector3::zeros(); N],
        };
        for _ in 0..4 {
            let c = team_command(
                &self.controller,
                self.interface,
                &view,
                &Estimates::ZERO,
                jet,
            )?;
            for i in 0..N {
                view.r[i] = c.cable_force[i].normalize();
                view.rot[i] = heading_zero(&c.vehicle_force[i]);
                view.omega[i] = match c.flight {
                    FlightCommand::Rates { body_rates, .. } => body_rates[i],
                    _ => Vector3::zeros(),
                };
            }
        }
        Ok(TeamState::from_view(team, &view))
    }
}

/// The rotation with b₃ along `b` and b₁ the unit projection of e₁ onto b₃'s normal plane.
fn heading_zero(b: &Vector3<f64>) -> Matrix3<f64> {
    let b3 = b.normalize();
    let b1 = (Vector3::x() - b3 * b3.x).normalize();
    let b2 = b3.cross(&b1);
    let mut r = Matrix3::from_columns(&[b1, b2, b3]);
    so3::reorthonormalise(&mut r);
    r
}

/// The rotor plant's inputs of a team flight command.
pub fn rotor_inputs<const N: usize>(flight: &TeamFlight<N>) -> TeamInput<N> {
    match *flight {
        FlightCommand::Force { force } => force.map(RotorQuadInput::Force),
        FlightCommand::Rates { thrust, body_rates } => {
            core::array::from_fn(|i| RotorQuadInput::Rates {
                thrust: thrust[i],
                body_rates: body_rates[i],
            })
        }
        FlightCommand::Torque { thrust, torque } => {
            core::array::from_fn(|i| RotorQuadInput::Torque {
                thrust: thrust[i],
                torque: torque[i],
            })
        }
    }
}

/// d̂ and the largest âᵢ, with a zero rate (the driver's own observer states stay zero).
fn summary_estimate<const N: usize>(c: &TeamCommand<N>) -> Estimate {
    let a_hat = c
        .estimate
        .a_hat
        .iter()
        .copied()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap_or_else(Vector3::zeros);
    Estimate {
        d_hat: c.estimate.d_hat,
        a_hat,
        rate: slung_runtime::Estimates::ZERO,
    }
}

/// The shared part of both plants' laws: the command at the view of the team state.
fn command_on<C: TeamController<N>, const N: usize>(
    law: &TeamLaw<C>,
    team: &Team<N>,
    x: &(TeamState<N>, TeamEstimates<N>),
    jet: &Jet,
) -> Result<TeamCommand<N>, ControlError> {
    team_command(&law.controller, law.interface, &x.0.view(team), &x.1, jet)
}

impl<C: TeamController<N>, const N: usize> Law<ObservedTeam<N>> for TeamLaw<C> {
    type Command = TeamCommand<N>;
    fn command(
        &self,
        plant: &ObservedTeam<N>,
        _t: f64,
        x: &(TeamState<N>, TeamEstimates<N>),
        _z: &slung_runtime::Estimates,
        jet: &Jet,
    ) -> Result<TeamCommand<N>, ControlError> {
        command_on(self, &plant.plant, x, jet)
    }
    fn input(&self, c: &TeamCommand<N>) -> (TeamInput<N>, TeamEstimates<N>) {
        (rotor_inputs(&c.flight), c.estimate.rate)
    }
    /// Not computed by the team controllers: zero.
    fn lyapunov(_c: &TeamCommand<N>) -> (f64, f64) {
        (0.0, 0.0)
    }
    fn estimate(c: &TeamCommand<N>) -> Option<Estimate> {
        Some(summary_estimate(c))
    }
}

impl<C: TeamController<N>, const N: usize> Law<ObservedForceTeam<N>> for TeamLaw<C> {
    type Command = TeamCommand<N>;
    fn command(
        &self,
        plant: &ObservedForceTeam<N>,
        _t: f64,
        x: &(TeamState<N>, TeamEstimates<N>),
        _z: &slung_runtime::Estimates,
        jet: &Jet,
    ) -> Result<TeamCommand<N>, ControlError> {
        command_on(self, &plant.plant.team, x, jet)
    }
    fn input(&self, c: &TeamCommand<N>) -> (ForceInput<N>, TeamEstimates<N>) {
        let force = match c.flight {
            FlightCommand::Force { force } => force,
            _ => c.vehicle_force,
        };
        (force, c.estimate.rate)
    }
    fn lyapunov(_c: &TeamCommand<N>) -> (f64, f64) {
        (0.0, 0.0)
    }
    fn estimate(c: &TeamCommand<N>) -> Option<Estimate> {
        Some(summary_estimate(c))
    }
}
