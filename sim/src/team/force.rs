//! The team with fully actuated vehicles: point masses whose input is the force Uᵢ on each
//! (the `vehicle_force` of a force-interface controller), the N-rope counterpart of
//! [`RopePlant`](crate::RopePlant). Ropes, load, wind, events and projection are
//! [`Team`]'s; the vehicles' attitudes, body rates and rotor states are carried unchanged.

use super::{Team, TeamEvent, TeamForces, TeamState, TeamTangent, VehicleParams, VehicleTangent};
use crate::plant::{Drift, Event, Plant};
use crate::rotorcraft::Rotors;
use nalgebra::{Matrix3, SVector, Vector3};
use slung_runtime::error::ParamError;

/// What the driver holds: the force Uᵢ on each vehicle besides gravity, the rope and the wind
/// (N, world frame).
pub type ForceInput<const N: usize> = [Vector3<f64>; N];

/// N fully actuated vehicles carrying a point-mass load on N ropes: mᵢ p̈ᵢ = Uᵢ + wᵢ − mᵢ g e₃
/// − Tᵢ rᵢ, m_l p̈_l = Σ Tᵢ rᵢ + w_l − m_l g e₃.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceTeam<const N: usize> {
    /// The masses, ropes and wind (its vehicles' inertias and rotors are not used).
    pub team: Team<N>,
}

impl<const N: usize> ForceTeam<N> {
    pub fn new(team: Team<N>) -> Self {
        ForceTeam { team }
    }

    /// Point masses mᵢ on ropes of lengths Lᵢ below which hangs m_l.
    pub fn point_masses(
        g: f64,
        m_l: f64,
        masses: [f64; N],
        rope_lengths: [f64; N],
    ) -> Result<Self, ParamError> {
        let inertia = Matrix3::identity() * 0.01;
        let vehicles = core::array::from_fn(|i| {
            VehicleParams::new(masses[i], rope_lengths[i], inertia, Rotors::default())
        });
        Team::new(g, m_l, vehicles).map(ForceTeam::new)
    }

    /// Uᵢ plus the vehicles' wind at t, and the load's.
    fn forces(&self, t: f64, u: &ForceInput<N>) -> (ForceInput<N>, Vector3<f64>) {
        Self::plus(u, &self.team.wind().at(t))
    }

    /// Uᵢ plus the steady wind, and the load's.
    fn steady_forces(&self, u: &ForceInput<N>) -> (ForceInput<N>, Vector3<f64>) {
        Self::plus(u, &self.team.wind().steady())
    }

    fn plus(u: &ForceInput<N>, w: &TeamForces<N>) -> (ForceInput<N>, Vector3<f64>) {
        (core::array::from_fn(|i| u[i] + w.vehicles[i]), w.load)
    }

    /// The tensions (N) of the taut model at x under u in the wind at t.
    pub fn tensions_at(&self, t: f64, x: &TeamState<N>, u: &ForceInput<N>) -> [f64; N] {
        let (f, l) = self.forces(t, u);
        self.team.tensions_under(x, &f, &l)
    }

    /// [`Team::resolve`] for this plant.
    pub fn resolve(
        &self,
        t: f64,
        x: &mut TeamState<N>,
        u: &ForceInput<N>,
        log: &mut Vec<TeamEvent>,
    ) {
        let (f, l) = self.forces(t, u);
        self.team.resolve_under(t, x, &f, &l, log);
    }

    /// The least tension per unit load mass under (Uᵢ + wᵢ, w_l).
    fn least_tension(&self, x: &TeamState<N>, (f, l): (ForceInput<N>, Vector3<f64>)) -> f64 {
        let tension = self.team.tensions_under(x, &f, &l);
        tension.into_iter().fold(f64::INFINITY, f64::min) / self.team.m_l
    }

    fn least_event_value(&self, x: &TeamState<N>, (f, l): (ForceInput<N>, Vector3<f64>)) -> f64 {
        let v = self.team.event_values_under(x, &f, &l);
        v.into_iter().fold(f64::INFINITY, f64::min)
    }
}

impl<const N: usize> Plant for ForceTeam<N> {
    type State = TeamState<N>;
    type Input = ForceInput<N>;
    const HAS_EVENTS: bool = true;

    fn derivative(&self, t: f64, x: &TeamState<N>, u: &ForceInput<N>) -> TeamTangent<N> {
        let (f, l) = self.forces(t, u);
        let (a_l, a) = self.team.accelerations_from(x, &f, &l);
        let mut load = SVector::<f64, 6>::zeros();
        load.fixed_rows_mut::<3>(0).copy_from(&x.v_l);
        load.fixed_rows_mut::<3>(3).copy_from(&a_l);
        let vehicles = core::array::from_fn(|i| {
            let mut d = VehicleTangent::zeros();
            d.fixed_rows_mut::<3>(0).copy_from(&x.vehicles[i].v);
            d.fixed_rows_mut::<3>(3).copy_from(&a[i]);
            d
        });
        TeamTangent { load, vehicles }
    }

    fn project(&self, x: &mut TeamState<N>) -> Drift {
        self.team.project_state(x)
    }

    /// Under the steady wind; the driver calls [`Plant::event_value_at`].
    fn event_value(&self, x: &TeamState<N>, u: &ForceInput<N>) -> Option<f64> {
        Some(self.least_event_value(x, self.steady_forces(u)))
    }

    fn event_value_at(&self, t: f64, x: &TeamState<N>, u: &ForceInput<N>) -> Option<f64> {
        Some(self.least_event_value(x, self.forces(t, u)))
    }

    fn apply_event(&self, t: f64, x: &mut TeamState<N>, u: &ForceInput<N>, log: &mut Vec<Event>) {
        let mut events = Vec::new();
        self.resolve(t, x, u, &mut events);
        log.extend(events.iter().map(|e| Event {
            t: e.t,
            kind: e.kind,
            rope: e.rope,
        }));
    }

    /// The least rope tension per unit load mass (m/s²), a slack rope counting 0; under the
    /// steady wind.
    fn tension(&self, x: &TeamState<N>, u: &ForceInput<N>) -> Option<f64> {
        Some(self.least_tension(x, self.steady_forces(u)))
    }

    fn tension_at(&self, t: f64, x: &TeamState<N>, u: &ForceInput<N>) -> Option<f64> {
        Some(self.least_tension(x, self.forces(t, u)))
    }

    fn rope_taut(&self, x: &TeamState<N>) -> Option<bool> {
        Some(x.taut.iter().all(|&t| t))
    }
}
