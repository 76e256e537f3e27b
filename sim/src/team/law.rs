//! The team controllers (`slung_runtime::load_team::{n2, n3, n4}`) on the team plants, for the
//! driver (issue 23): [`TeamLaw`] drives [`Team`] through the vehicles' rates, torque or force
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
//! - One type per N in the runtime (`n2::Controller`, …): [`TeamController`] is implemented
//!   for the three, so the law is written once, generic over N.

use super::{ForceInput, ForceTeam, Team, TeamInput, TeamState, TeamView};
use crate::driver::Law;
use crate::ode::{OdeState, Tangent};
use crate::plant::{Drift, Event, Plant};
use crate::rotorcraft::RotorQuadInput;
use crate::so3;
use crate::trajectory::{self, Jet};
use core::marker::PhantomData;
use nalgebra::{Matrix3, Vector3};
use slung_runtime::controller::Reference;
use slung_runtime::error::ControlError;
use slung_runtime::load_team::{n2, n3, n4, Interface};
use slung_runtime::{Estimate, Estimates};

// ---------------------------------------------------------------------------------------------
// The observers' states
// ---------------------------------------------------------------------------------------------

/// The team's observers' states (or their rates): z_d of the load, z_a,i of each rope.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamEstimates<const N: usize> {
    pub z_d: Vector3<f64>,
    pub z_a: [Vector3<f64>; N],
}

impl<const N: usize> TeamEstimates<N> {
    pub const ZERO: Self = TeamEstimates {
        z_d: Vector3::new(0.0, 0.0, 0.0),
        z_a: [Vector3::new(0.0, 0.0, 0.0); N],
    };

    fn map(&self, f: impl Fn(f64) -> f64) -> Self {
        TeamEstimates {
            z_d: self.z_d.map(&f),
            z_a: self.z_a.map(|z| z.map(&f)),
        }
    }
}

impl<const N: usize> Tangent for TeamEstimates<N> {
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

impl<const N: usize> OdeState for TeamEstimates<N> {
    type Tangent = Self;
    fn retract(&self, delta: &Self) -> Self {
        let mut z = *self;
        z.axpy(1.0, delta);
        z
    }
    fn magnitudes(&self) -> Self {
        self.map(f64::abs)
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

/// What the vehicles are sent (the runtime's `FlightCommand` of every N).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TeamFlight<const N: usize> {
    /// U_i (N, world frame).
    Force([Vector3<f64>; N]),
    /// f_i (N) with Ω_i* (rad/s, body frame).
    Rates {
        thrust: [f64; N],
        body_rates: [Vector3<f64>; N],
    },
    /// f_i (N) with M_i (N m, body frame).
    Torque {
        thrust: [f64; N],
        torque: [Vector3<f64>; N],
    },
}

/// A team command (the runtime's `Command` of every N) with the interface it is for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamCommand<const N: usize> {
    pub flight: TeamFlight<N>,
    /// U_l, the load chain's force per unit load mass (m/s²).
    pub force_l: Vector3<f64>,
    /// μ_i, the force rope i is to carry (N).
    pub cable_force: [Vector3<f64>; N],
    /// U_i, the force a fully actuated vehicle i would apply (N).
    pub vehicle_force: [Vector3<f64>; N],
    /// T_i* (N), the designed tensions.
    pub tension: [f64; N],
    /// T_i* ≤ 0.
    pub slack: [bool; N],
    pub d_hat: Vector3<f64>,
    pub a_hat: [Vector3<f64>; N],
    /// ż of the observers.
    pub rate: TeamEstimates<N>,
}

/// A team controller of N vehicles (`slung_runtime::load_team::nN::Controller`).
pub trait TeamController<const N: usize> {
    /// The command of `interface` at the plant's view x, the observers at z, on the jet.
    fn team_command(
        &self,
        interface: Interface,
        x: &TeamView<N>,
        z: &TeamEstimates<N>,
        jet: &Jet,
    ) -> Result<TeamCommand<N>, ControlError>;
}

macro_rules! team_controller {
    ($m:ident) => {
        impl TeamController<{ $m::N }> for $m::Controller {
            fn team_command(
                &self,
                interface: Interface,
                x: &TeamView<{ $m::N }>,
                z: &TeamEstimates<{ $m::N }>,
                jet: &Jet,
            ) -> Result<TeamCommand<{ $m::N }>, ControlError> {
                let state = $m::State {
                    p_l: x.p_l,
                    v_l: x.v_l,
                    r: x.r,
                    omega: x.omega_rope,
                    rot: x.rot,
                    omega_body: x.omega,
                };
                let z = $m::Estimates {
                    z_d: z.z_d,
                    z_a: z.z_a,
                };
                let reference = Reference {
                    jet: trajectory::truncate(jet),
                };
                let c = self.command(interface, &state, &z, &reference)?;
                let flight = match c.flight {
                    $m::FlightCommand::Force { force } => TeamFlight::Force(force),
                    $m::FlightCommand::Rates { thrust, body_rates } => {
                        TeamFlight::Rates { thrust, body_rates }
                    }
                    $m::FlightCommand::Torque { thrust, torque } => {
                        TeamFlight::Torque { thrust, torque }
                    }
                };
                Ok(TeamCommand {
                    flight,
                    force_l: c.force_l,
                    cable_force: c.cable_force,
                    vehicle_force: c.vehicle_force,
                    tension: c.tension,
                    slack: c.slack,
                    d_hat: c.estimate.d_hat,
                    a_hat: c.estimate.a_hat,
                    rate: TeamEstimates {
                        z_d: c.estimate.rate.z_d,
                        z_a: c.estimate.rate.z_a,
                    },
                })
            }
        }
    };
}

team_controller!(n2);
team_controller!(n3);
team_controller!(n4);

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
            let c =
                self.controller
                    .team_command(self.interface, &view, &TeamEstimates::ZERO, jet)?;
            for i in 0..N {
                view.r[i] = c.cable_force[i].normalize();
                view.rot[i] = heading_zero(&c.vehicle_force[i]);
                view.omega[i] = match c.flight {
                    TeamFlight::Rates { body_rates, .. } => body_rates[i],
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
        TeamFlight::Force(force) => force.map(RotorQuadInput::Force),
        TeamFlight::Rates { thrust, body_rates } => {
            core::array::from_fn(|i| RotorQuadInput::Rates {
                thrust: thrust[i],
                body_rates: body_rates[i],
            })
        }
        TeamFlight::Torque { thrust, torque } => core::array::from_fn(|i| RotorQuadInput::Torque {
            thrust: thrust[i],
            torque: torque[i],
        }),
    }
}

/// d̂ and the largest âᵢ, with a zero rate (the driver's own observer states stay zero).
fn summary_estimate<const N: usize>(c: &TeamCommand<N>) -> Estimate {
    let a_hat = c
        .a_hat
        .iter()
        .copied()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap_or_else(Vector3::zeros);
    Estimate {
        d_hat: c.d_hat,
        a_hat,
        rate: Estimates::ZERO,
    }
}

/// The shared part of both plants' laws: the command at the view of the team state.
fn command_on<C: TeamController<N>, const N: usize>(
    law: &TeamLaw<C>,
    team: &Team<N>,
    x: &(TeamState<N>, TeamEstimates<N>),
    jet: &Jet,
) -> Result<TeamCommand<N>, ControlError> {
    law.controller
        .team_command(law.interface, &x.0.view(team), &x.1, jet)
}

impl<C: TeamController<N>, const N: usize> Law<ObservedTeam<N>> for TeamLaw<C> {
    type Command = TeamCommand<N>;
    fn command(
        &self,
        plant: &ObservedTeam<N>,
        _t: f64,
        x: &(TeamState<N>, TeamEstimates<N>),
        _z: &Estimates,
        jet: &Jet,
    ) -> Result<TeamCommand<N>, ControlError> {
        command_on(self, &plant.plant, x, jet)
    }
    fn input(&self, c: &TeamCommand<N>) -> (TeamInput<N>, TeamEstimates<N>) {
        (rotor_inputs(&c.flight), c.rate)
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
        _z: &Estimates,
        jet: &Jet,
    ) -> Result<TeamCommand<N>, ControlError> {
        command_on(self, &plant.plant.team, x, jet)
    }
    fn input(&self, c: &TeamCommand<N>) -> (ForceInput<N>, TeamEstimates<N>) {
        let force = match c.flight {
            TeamFlight::Force(force) => force,
            _ => c.vehicle_force,
        };
        (force, c.rate)
    }
    fn lyapunov(_c: &TeamCommand<N>) -> (f64, f64) {
        (0.0, 0.0)
    }
    fn estimate(c: &TeamCommand<N>) -> Option<Estimate> {
        Some(summary_estimate(c))
    }
}
