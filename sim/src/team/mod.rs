//! A team of N quadrotors carrying one point-mass load on N ropes: the plant the
//! N-vehicle controllers fly.
//!
//! Bodies: the load, a point mass m_l at p_l; vehicle i a rigid body of mass mᵢ and inertia Jᵢ
//! at pᵢ with attitude Rᵢ and body rate Ωᵢ, with the four force-limited rotors, allocation,
//! rotor lag and rate loop of [`RotorQuad`](crate::RotorQuad) ([`Rotors`]); rope i, massless
//! and inextensible, of length Lᵢ from the load to vehicle i, with the direction
//! rᵢ = (pᵢ − p_l)/‖pᵢ − p_l‖. Gravity −g e₃; the non-gravity force on vehicle i is
//! Uᵢ = fᵢ Rᵢ e₃ (its rotors) + its wind, the load feels its own wind ([`TeamWind`]).
//!
//! - A taut rope i keeps ‖pᵢ − p_l‖ = Lᵢ with a tension Tᵢ ≥ 0 (**newtons**, unlike the
//!   per-unit-load-mass tension of the single-rope plants): the load feels Σ Tᵢ rᵢ, vehicle i
//!   feels −Tᵢ rᵢ. The second derivative of each taut constraint,
//!   rᵢ·(p̈ᵢ − p̈_l) = −‖ṗᵢ − ṗ_l‖²/‖pᵢ − p_l‖, is linear in the tensions of the taut set S:
//!   K_SS T_S = q_S with K = diag(1/mᵢ) + G/m_l (G_ij = rᵢ·rⱼ, symmetric positive definite;
//!   [`lcp`]) and qᵢ = rᵢ·(Uᵢ/mᵢ − U_l/m_l) + ‖ṗᵢ − ṗ_l‖²/‖pᵢ − p_l‖ (gravity cancels). As in
//!   [`crate::rope`] each rope's length and stretching speed are then constant along the flow;
//!   the numerical drift is removed after each step by a mass-weighted projection (the centre
//!   of mass and the momentum kept) and reported ([`Drift`]).
//! - A slack rope exerts nothing while ‖pᵢ − p_l‖ < Lᵢ.
//! - Events (one event function for the driver, the minimum over the ropes of Tᵢ/m_l for a
//!   taut rope and Lᵢ(1 + 10⁻¹²) − ‖pᵢ − p_l‖ for a slack one): every rope is resolved at
//!   once ([`Team::resolve`]), so ropes that change at the same instant are handled jointly.
//!   First the impulse: the slack ropes that reach Lᵢ (or lie within 10⁻⁹ Lᵢ of it, closing)
//!   join the taut ones, and the impulses Pᵢ ≥ 0 along rᵢ solve the LCP of the same K with the
//!   separating speeds sᵢ = rᵢ·(vᵢ − v_l): after it every rope with Pᵢ > 0 has sᵢ = 0 and no
//!   rope separates; the impulses are internal, so the total momentum is unchanged. Then the
//!   tensions: the LCP T ≥ 0, K T − q ≥ 0, Tᵀ(K T − q) = 0 over the ropes at their length; the
//!   ones it leaves at zero go slack. Each change is an [`EventKind`] for the driver and a
//!   [`TeamEvent`] (with the rope's index) for [`Team::resolve`]'s caller; the state counts
//!   each rope's slack and re-tension events.
//!
//! Input ([`TeamInput`]): per vehicle a [`RotorQuadInput`] — thrust and body torque, thrust and
//! body rates for the rate loop (what the `load_quadrotor` controllers output), or a force
//! through the vehicle's [`AttitudeLoop`].
//!
//! [`ForceTeam`]: the same ropes and load below fully actuated point-mass vehicles whose input
//! is the force Uᵢ on each (a force-interface controller's `vehicle_force`).
//!
//! What a controller loop calls: [`TeamState::view`] (the controller's coordinates: load,
//! rope directions rᵢ and rope rates ωᵢ = rᵢ × (vᵢ − v_l)/Lᵢ, attitudes and body rates),
//! [`TeamState::from_view`] (back), [`Team::tensions_at`] (Tᵢ, N), [`min_vehicle_separation`],
//! and [`Team::rope_stats`] over a run's samples.
//!
//! [`setup`]: the acceptance team (vehicles, load, ropes and, with the `team` feature, the
//! controllers' gains) that the tests and the experiment's `load_team` fly.
//!
//! [`law`] (feature `team`): the team controllers of `slung_runtime::load_team` on these
//! plants, with their observers' states beside the plant's ([`law::Observed`]).

pub mod force;
#[cfg(feature = "team")]
pub mod law;
pub mod lcp;
pub mod setup;

pub use force::{ForceInput, ForceTeam};
#[cfg(feature = "team")]
pub use law::{
    Observed, ObservedForceTeam, ObservedTeam, TeamCommand, TeamController, TeamEstimates,
    TeamFlight, TeamLaw,
};

use super::disturbance::{BodyWind, Wind};
use super::ode::{OdeState, Tangent};
use super::plant::{Drift, Event, EventKind, Plant};
use super::quadrotor::{check_inertia, inverse, rigid_body, AttitudeLoop};
use super::rotorcraft::{Allocation, RotorQuadInput, Rotors};
use super::so3;
use lcp::Mat;
use nalgebra::{Matrix3, SVector, Vector3};
use slung_runtime::error::ParamError;
use slung_runtime::validate;

fn e3() -> Vector3<f64> {
    Vector3::z()
}

fn finite3(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Ropes within this fraction of their length, closing, join a re-tensioning at the same instant.
pub const SIMULTANEOUS: f64 = 1e-9;

/// A slack rope's event fires at ‖pᵢ − p_l‖ = Lᵢ(1 + this): past the rounding of a rope that
/// just went slack at its length (which would otherwise re-tension at once).
pub const RETENSION_MARGIN: f64 = 1e-12;

/// A slack rope closing slower than this (m/s) does not join another rope's re-tensioning.
const CLOSING_MIN: f64 = 1e-9;

// ---------------------------------------------------------------------------------------------
// Parameters
// ---------------------------------------------------------------------------------------------

/// One vehicle of the team and its rope.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleParams {
    /// Mass mᵢ (kg).
    pub m: f64,
    /// Length Lᵢ (m) of its rope.
    pub rope_length: f64,
    /// Inertia Jᵢ (body frame, kg m²).
    pub inertia: Matrix3<f64>,
    pub rotors: Rotors,
    /// The cascade of the `Force` input.
    pub attitude: AttitudeLoop,
}

impl VehicleParams {
    /// A vehicle with the `Force` input's cascade [`AttitudeLoop::default`] at its inertia.
    pub fn new(m: f64, rope_length: f64, inertia: Matrix3<f64>, rotors: Rotors) -> Self {
        VehicleParams {
            m,
            rope_length,
            inertia,
            rotors,
            attitude: AttitudeLoop {
                inertia,
                ..AttitudeLoop::default()
            },
        }
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        validate::positive("m", self.m)?;
        validate::positive("L", self.rope_length)?;
        check_inertia(&self.inertia)?;
        self.rotors.validate()?;
        self.attitude.validate()
    }
}

/// The wind on the load and on each vehicle (N, world frame), functions of time as in
/// [`crate::disturbance`]. [`TeamWind::default`] is calm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamWind<const N: usize> {
    pub load: BodyWind,
    pub vehicles: [BodyWind; N],
}

impl<const N: usize> Default for TeamWind<N> {
    fn default() -> Self {
        TeamWind {
            load: BodyWind::default(),
            vehicles: [BodyWind::default(); N],
        }
    }
}

/// The forces of a [`TeamWind`] at one time (N).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamForces<const N: usize> {
    pub load: Vector3<f64>,
    pub vehicles: [Vector3<f64>; N],
}

impl<const N: usize> TeamForces<N> {
    pub fn zero() -> Self {
        TeamForces {
            load: Vector3::zeros(),
            vehicles: [Vector3::zeros(); N],
        }
    }
}

impl<const N: usize> TeamWind<N> {
    /// The single-vehicle plants' wind with its vehicle part on every vehicle.
    pub fn uniform(wind: &Wind) -> Self {
        TeamWind {
            load: wind.load,
            vehicles: [wind.vehicle; N],
        }
    }

    /// Constant forces (N) on the load and on each vehicle.
    pub fn constant(load: Vector3<f64>, vehicles: [Vector3<f64>; N]) -> Self {
        let body = |constant| BodyWind {
            constant,
            ..BodyWind::default()
        };
        TeamWind {
            load: body(load),
            vehicles: vehicles.map(body),
        }
    }

    /// The forces at t.
    pub fn at(&self, t: f64) -> TeamForces<N> {
        TeamForces {
            load: self.load.at(t),
            vehicles: self.vehicles.map(|w| w.at(t)),
        }
    }

    /// The constant parts alone.
    pub fn steady(&self) -> TeamForces<N> {
        TeamForces {
            load: self.load.constant,
            vehicles: self.vehicles.map(|w| w.constant),
        }
    }

    /// The wind if every part is one the single-vehicle plants accept ([`Wind::checked`]).
    pub fn checked(self) -> Result<Self, ParamError> {
        Wind {
            load: self.load,
            vehicle: BodyWind::default(),
        }
        .checked()?;
        for v in &self.vehicles {
            Wind {
                load: BodyWind::default(),
                vehicle: *v,
            }
            .checked()?;
        }
        Ok(self)
    }
}

// ---------------------------------------------------------------------------------------------
// State
// ---------------------------------------------------------------------------------------------

/// One vehicle's rigid body and its rotors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleState {
    pub p: Vector3<f64>,
    pub v: Vector3<f64>,
    /// R (body to world).
    pub rot: Matrix3<f64>,
    /// Body rate Ω (body frame).
    pub omega: Vector3<f64>,
    /// The actual rotor forces (N): states with rotor lag, ignored without.
    pub rotors: [f64; 4],
}

/// State of the team: the load, the vehicles, each rope's mode and its event counts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamState<const N: usize> {
    pub p_l: Vector3<f64>,
    pub v_l: Vector3<f64>,
    pub vehicles: [VehicleState; N],
    /// Whether rope i is taut (the mode of the hybrid system).
    pub taut: [bool; N],
    /// How often rope i went slack.
    pub slack_events: [u32; N],
    /// How often rope i re-tensioned.
    pub retensions: [u32; N],
}

/// The controller's coordinates of the team: the load, each rope's direction and rate, each
/// vehicle's attitude and body rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamView<const N: usize> {
    pub p_l: Vector3<f64>,
    pub v_l: Vector3<f64>,
    /// rᵢ = (pᵢ − p_l)/‖pᵢ − p_l‖ (= (pᵢ − p_l)/Lᵢ when taut).
    pub r: [Vector3<f64>; N],
    /// ωᵢ = rᵢ × (vᵢ − v_l)/Lᵢ (⊥ rᵢ).
    pub omega_rope: [Vector3<f64>; N],
    pub rot: [Matrix3<f64>; N],
    pub omega: [Vector3<f64>; N],
}

impl<const N: usize> TeamState<N> {
    /// The controller's view ([`TeamView`]).
    pub fn view(&self, team: &Team<N>) -> TeamView<N> {
        let r: [Vector3<f64>; N] =
            core::array::from_fn(|i| (self.vehicles[i].p - self.p_l).normalize());
        TeamView {
            p_l: self.p_l,
            v_l: self.v_l,
            r,
            omega_rope: core::array::from_fn(|i| {
                r[i].cross(&(self.vehicles[i].v - self.v_l)) / team.vehicles[i].rope_length
            }),
            rot: self.vehicles.map(|v| v.rot),
            omega: self.vehicles.map(|v| v.omega),
        }
    }

    /// Taut ropes in the given view: pᵢ = p_l + Lᵢ rᵢ, vᵢ = v_l + Lᵢ ωᵢ × rᵢ, each vehicle's
    /// rotors carrying a quarter of (mᵢ + m_l/N) g (the hover share of a vertical rope; the
    /// rotor states matter only with lag).
    pub fn from_view(team: &Team<N>, s: &TeamView<N>) -> Self {
        TeamState {
            p_l: s.p_l,
            v_l: s.v_l,
            vehicles: core::array::from_fn(|i| {
                let l = team.vehicles[i].rope_length;
                let r = s.r[i].normalize();
                VehicleState {
                    p: s.p_l + r * l,
                    v: s.v_l + s.omega_rope[i].cross(&r) * l,
                    rot: s.rot[i],
                    omega: s.omega[i],
                    rotors: [(team.vehicles[i].m + team.m_l / N as f64) * team.g / 4.0; 4],
                }
            }),
            taut: [true; N],
            slack_events: [0; N],
            retensions: [0; N],
        }
    }

    /// The total linear momentum m_l v_l + Σ mᵢ vᵢ (kg m/s).
    pub fn momentum(&self, team: &Team<N>) -> Vector3<f64> {
        self.vehicles
            .iter()
            .zip(&team.vehicles)
            .fold(self.v_l * team.m_l, |acc, (v, p)| acc + v.v * p.m)
    }

    /// ‖pᵢ − p_l‖ of each rope (m).
    pub fn distances(&self) -> [f64; N] {
        self.vehicles.map(|v| (v.p - self.p_l).norm())
    }

    /// The separating speed rᵢ·(vᵢ − v_l) of each rope (m/s).
    pub fn separating_speeds(&self) -> [f64; N] {
        self.vehicles.map(|v| {
            let z = v.p - self.p_l;
            z.dot(&(v.v - self.v_l)) / z.norm()
        })
    }
}

/// The smallest distance between two vehicles at x (m; +∞ for fewer than two).
pub fn min_vehicle_separation<const N: usize>(x: &TeamState<N>) -> f64 {
    let mut min = f64::INFINITY;
    for i in 0..N {
        for j in (i + 1)..N {
            min = min.min((x.vehicles[i].p - x.vehicles[j].p).norm());
        }
    }
    min
}

/// One vehicle's part of a tangent: (ṗ, v̇, Ω (rotation), Ω̇, ḟ₁ … ḟ₄).
pub type VehicleTangent = SVector<f64, 16>;

/// Tangent of the team: the load's (ṗ_l, v̇_l), then each vehicle's [`VehicleTangent`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamTangent<const N: usize> {
    pub load: SVector<f64, 6>,
    pub vehicles: [VehicleTangent; N],
}

impl<const N: usize> Tangent for TeamTangent<N> {
    const DIM: usize = 6 + 16 * N;
    fn zero() -> Self {
        TeamTangent {
            load: SVector::zeros(),
            vehicles: [VehicleTangent::zeros(); N],
        }
    }
    fn axpy(&mut self, a: f64, x: &Self) {
        self.load += x.load * a;
        for (v, xv) in self.vehicles.iter_mut().zip(&x.vehicles) {
            *v += xv * a;
        }
    }
    fn component(&self, i: usize) -> f64 {
        if i < 6 {
            self.load[i]
        } else {
            self.vehicles[(i - 6) / 16][(i - 6) % 16]
        }
    }
}

impl<const N: usize> OdeState for TeamState<N> {
    type Tangent = TeamTangent<N>;
    fn retract(&self, d: &TeamTangent<N>) -> Self {
        let mut x = *self;
        x.p_l += d.load.fixed_rows::<3>(0);
        x.v_l += d.load.fixed_rows::<3>(3);
        for (v, dv) in x.vehicles.iter_mut().zip(&d.vehicles) {
            v.p += dv.fixed_rows::<3>(0);
            v.v += dv.fixed_rows::<3>(3);
            v.rot *= so3::exp(&dv.fixed_rows::<3>(6).into_owned());
            v.omega += dv.fixed_rows::<3>(9);
            for k in 0..4 {
                v.rotors[k] += dv[12 + k];
            }
        }
        x
    }
    fn dexp_inv(&self, d: &TeamTangent<N>, v: TeamTangent<N>) -> TeamTangent<N> {
        let mut out = v;
        for (o, dv) in out.vehicles.iter_mut().zip(&d.vehicles) {
            let w = so3::right_jacobian_inv(
                &dv.fixed_rows::<3>(6).into_owned(),
                &o.fixed_rows::<3>(6).into_owned(),
            );
            o.fixed_rows_mut::<3>(6).copy_from(&w);
        }
        out
    }
    fn magnitudes(&self) -> TeamTangent<N> {
        let mut load = SVector::<f64, 6>::zeros();
        load.fixed_rows_mut::<3>(0).copy_from(&self.p_l.abs());
        load.fixed_rows_mut::<3>(3).copy_from(&self.v_l.abs());
        TeamTangent {
            load,
            vehicles: self.vehicles.map(|v| {
                let mut m = VehicleTangent::repeat(1.0);
                m.fixed_rows_mut::<3>(0).copy_from(&v.p.abs());
                m.fixed_rows_mut::<3>(3).copy_from(&v.v.abs());
                m.fixed_rows_mut::<3>(9).copy_from(&v.omega.abs());
                for k in 0..4 {
                    m[12 + k] = v.rotors[k].abs();
                }
                m
            }),
        }
    }
    fn is_finite(&self) -> bool {
        finite3(&self.p_l)
            && finite3(&self.v_l)
            && self.vehicles.iter().all(|v| {
                finite3(&v.p)
                    && finite3(&v.v)
                    && v.rot.iter().all(|x| x.is_finite())
                    && finite3(&v.omega)
                    && v.rotors.iter().all(|x| x.is_finite())
            })
    }
}

// ---------------------------------------------------------------------------------------------
// The plant
// ---------------------------------------------------------------------------------------------

/// What the driver holds over a control period: one [`RotorQuadInput`] per vehicle.
pub type TeamInput<const N: usize> = [RotorQuadInput; N];

/// A rope event with the rope it happened to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamEvent {
    pub t: f64,
    pub rope: usize,
    /// As for the single rope, but the Slack event's tension is per unit load mass Tᵢ/m_l of
    /// the taut model at the event, and a Retension's impulse is this rope's Pᵢ (N·s) of the
    /// joint solve.
    pub kind: EventKind,
}

/// Per-rope figures over a run ([`Team::rope_stats`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RopeStats {
    /// The least and the largest tension (N) over the samples at which the rope was taut.
    pub min_tension: f64,
    pub max_tension: f64,
    /// Samples at which the rope was slack.
    pub slack_samples: usize,
    /// Slack and re-tension events by the last sample (the state's counters).
    pub slack_events: u32,
    pub retensions: u32,
}

/// What one vehicle's rotors do at a state.
struct Applied {
    allocation: Allocation,
    /// (Σ fᵢ) R e₃ (N).
    force: Vector3<f64>,
    /// The torque of the actual rotor forces (N·m).
    torque: Vector3<f64>,
}

/// The rope geometry at a state: directions, lengths and K = diag(1/mᵢ) + G/m_l.
struct Geometry<const N: usize> {
    r: [Vector3<f64>; N],
    d: [f64; N],
    k: Mat<N>,
}

/// N quadrotors carrying a point-mass load on N ropes. Input: [`TeamInput`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Team<const N: usize> {
    pub g: f64,
    /// Load mass m_l (kg).
    pub m_l: f64,
    pub vehicles: [VehicleParams; N],
    inertia_inv: [Matrix3<f64>; N],
    wind: TeamWind<N>,
}

impl<const N: usize> Team<N> {
    pub fn new(g: f64, m_l: f64, vehicles: [VehicleParams; N]) -> Result<Self, ParamError> {
        validate::finite_param("g", g)?;
        validate::positive("m_l", m_l)?;
        if N == 0 {
            return Err(ParamError::Invalid {
                name: "vehicles",
                value: 0.0,
                requirement: "must be at least one",
            });
        }
        for v in &vehicles {
            v.validate()?;
        }
        Ok(Team {
            g,
            m_l,
            vehicles,
            inertia_inv: vehicles.map(|v| inverse(&v.inertia)),
            wind: TeamWind::default(),
        })
    }

    /// The same plant in the wind `wind` (N).
    pub fn with_wind(mut self, wind: TeamWind<N>) -> Result<Self, ParamError> {
        self.wind = wind.checked()?;
        Ok(self)
    }

    /// The plant's wind.
    pub fn wind(&self) -> TeamWind<N> {
        self.wind
    }

    /// The total mass m_l + Σ mᵢ (kg).
    pub fn total_mass(&self) -> f64 {
        self.vehicles.iter().map(|v| v.m).sum::<f64>() + self.m_l
    }

    /// The thrust f (N) and torque M (N·m) input u asks of vehicle i's rotors at x (as
    /// [`RotorQuad::demanded_wrench`](crate::RotorQuad::demanded_wrench)).
    pub fn demanded_wrench(
        &self,
        i: usize,
        x: &VehicleState,
        u: &RotorQuadInput,
    ) -> (f64, Vector3<f64>) {
        let vp = &self.vehicles[i];
        let loops = (vp.rotors.rate_time_constant, &vp.attitude);
        crate::rotorcraft::demanded_wrench(&vp.inertia, loops, &x.rot, &x.omega, u)
    }

    /// The allocation of vehicle i's demanded wrench at x.
    pub fn allocation(&self, i: usize, x: &VehicleState, u: &RotorQuadInput) -> Allocation {
        let (thrust, torque) = self.demanded_wrench(i, x, u);
        self.vehicles[i].rotors.allocate(thrust, &torque)
    }

    /// Vehicle i's rotor forces acting at x (N): the lagged states, or the allocation.
    pub fn rotor_forces(&self, i: usize, x: &VehicleState, u: &RotorQuadInput) -> [f64; 4] {
        if self.vehicles[i].rotors.lag > 0.0 {
            x.rotors
        } else {
            self.allocation(i, x, u).forces
        }
    }

    /// Whether some commanded rotor force of vehicle i lies outside [0, f_max] at x.
    pub fn saturated(&self, i: usize, x: &VehicleState, u: &RotorQuadInput) -> bool {
        self.allocation(i, x, u).saturated
    }

    /// Each vehicle's allocation and the wrench its rotors apply at x (once per evaluation).
    fn applied(&self, x: &TeamState<N>, u: &TeamInput<N>) -> [Applied; N] {
        core::array::from_fn(|i| {
            let v = &x.vehicles[i];
            let rotors = &self.vehicles[i].rotors;
            let allocation = self.allocation(i, v, &u[i]);
            let forces = if rotors.lag > 0.0 {
                v.rotors
            } else {
                allocation.forces
            };
            let (thrust, torque) = rotors.wrench(&forces);
            Applied {
                allocation,
                force: v.rot.column(2) * thrust,
                torque,
            }
        })
    }

    /// The rotors' force on each vehicle, (Σ fᵢ) Rᵢ e₃ (N).
    pub fn thrust_forces(&self, x: &TeamState<N>, u: &TeamInput<N>) -> [Vector3<f64>; N] {
        self.applied(x, u).map(|a| a.force)
    }

    /// The non-gravity, non-rope force on each vehicle: rotors and wind (N).
    fn vehicle_forces(
        &self,
        x: &TeamState<N>,
        u: &TeamInput<N>,
        ext: &TeamForces<N>,
    ) -> [Vector3<f64>; N] {
        let thrust = self.thrust_forces(x, u);
        core::array::from_fn(|i| thrust[i] + ext.vehicles[i])
    }

    fn geometry(&self, x: &TeamState<N>) -> Geometry<N> {
        let z: [Vector3<f64>; N] = core::array::from_fn(|i| x.vehicles[i].p - x.p_l);
        let d = z.map(|z| z.norm());
        let r: [Vector3<f64>; N] = core::array::from_fn(|i| z[i] / d[i]);
        let k = core::array::from_fn(|i| {
            core::array::from_fn(|j| {
                let diag = if i == j {
                    1.0 / self.vehicles[i].m
                } else {
                    0.0
                };
                diag + r[i].dot(&r[j]) / self.m_l
            })
        });
        Geometry { r, d, k }
    }

    /// q of K T = q: rᵢ·(Uᵢ/mᵢ − U_l/m_l) + ‖ṗᵢ − ṗ_l‖²/‖pᵢ − p_l‖.
    fn tension_rhs(
        &self,
        x: &TeamState<N>,
        geo: &Geometry<N>,
        forces: &[Vector3<f64>; N],
        load_force: &Vector3<f64>,
    ) -> [f64; N] {
        let a_l = load_force / self.m_l;
        core::array::from_fn(|i| {
            let zd = x.vehicles[i].v - x.v_l;
            geo.r[i].dot(&(forces[i] / self.vehicles[i].m - a_l)) + zd.norm_squared() / geo.d[i]
        })
    }

    /// The tensions (N) of the taut model at x (negative where a taut rope would have to push,
    /// just before its slack event; 0 for a slack rope) under the external forces `ext`.
    pub fn tensions_with_forces(
        &self,
        x: &TeamState<N>,
        u: &TeamInput<N>,
        ext: &TeamForces<N>,
    ) -> [f64; N] {
        self.tensions_under(x, &self.vehicle_forces(x, u, ext), &ext.load)
    }

    /// The tensions (N) of the taut model under the vehicles' non-rope forces Uᵢ and the
    /// load's U_l (N).
    pub fn tensions_under(
        &self,
        x: &TeamState<N>,
        forces: &[Vector3<f64>; N],
        load_force: &Vector3<f64>,
    ) -> [f64; N] {
        let geo = self.geometry(x);
        let q = self.tension_rhs(x, &geo, forces, load_force);
        lcp::solve_on(&geo.k, &x.taut, &q)
    }

    /// [`Team::tensions_with_forces`] in the plant's wind at t.
    pub fn tensions_at(&self, t: f64, x: &TeamState<N>, u: &TeamInput<N>) -> [f64; N] {
        self.tensions_with_forces(x, u, &self.wind.at(t))
    }

    /// The accelerations (p̈_l, [p̈ᵢ]) under u and `ext`.
    pub fn accelerations_with_forces(
        &self,
        x: &TeamState<N>,
        u: &TeamInput<N>,
        ext: &TeamForces<N>,
    ) -> (Vector3<f64>, [Vector3<f64>; N]) {
        self.accelerations_from(x, &self.vehicle_forces(x, u, ext), &ext.load)
    }

    /// The accelerations (p̈_l, [p̈ᵢ]) under the vehicles' non-rope forces Uᵢ and the load's
    /// U_l (N).
    pub fn accelerations_from(
        &self,
        x: &TeamState<N>,
        forces: &[Vector3<f64>; N],
        load_force: &Vector3<f64>,
    ) -> (Vector3<f64>, [Vector3<f64>; N]) {
        let geo = self.geometry(x);
        let q = self.tension_rhs(x, &geo, forces, load_force);
        let t = lcp::solve_on(&geo.k, &x.taut, &q);
        let pull = (0..N).fold(Vector3::zeros(), |acc, i| acc + geo.r[i] * t[i]);
        let a_l = (load_force + pull) / self.m_l - e3() * self.g;
        let a = core::array::from_fn(|i| {
            (forces[i] - geo.r[i] * t[i]) / self.vehicles[i].m - e3() * self.g
        });
        (a_l, a)
    }

    /// ẋ under u and the external forces `ext` (they replace the plant's wind:
    /// [`Plant::derivative`] is this with the wind at t).
    pub fn derivative_with_forces(
        &self,
        x: &TeamState<N>,
        u: &TeamInput<N>,
        ext: &TeamForces<N>,
    ) -> TeamTangent<N> {
        let applied = self.applied(x, u);
        let forces = core::array::from_fn(|i| applied[i].force + ext.vehicles[i]);
        let (a_l, a) = self.accelerations_from(x, &forces, &ext.load);
        let mut load = SVector::<f64, 6>::zeros();
        load.fixed_rows_mut::<3>(0).copy_from(&x.v_l);
        load.fixed_rows_mut::<3>(3).copy_from(&a_l);
        let vehicles = core::array::from_fn(|i| {
            let vp = &self.vehicles[i];
            let v = &x.vehicles[i];
            let dw = rigid_body(
                &vp.inertia,
                &self.inertia_inv[i],
                &v.omega,
                &applied[i].torque,
            );
            let mut d = VehicleTangent::zeros();
            d.fixed_rows_mut::<3>(0).copy_from(&v.v);
            d.fixed_rows_mut::<3>(3).copy_from(&a[i]);
            d.fixed_rows_mut::<3>(6).copy_from(&v.omega);
            d.fixed_rows_mut::<3>(9).copy_from(&dw);
            let lag = vp.rotors.lag;
            if lag > 0.0 {
                for k in 0..4 {
                    d[12 + k] = (applied[i].allocation.forces[k] - v.rotors[k]) / lag;
                }
            }
            d
        });
        TeamTangent { load, vehicles }
    }

    /// Move the bodies along the ropes of `set` (mass-weighted: vehicle i by −λᵢ rᵢ/mᵢ, the
    /// load by Σ λⱼ rⱼ/m_l, so the centre of mass stays) until each has ‖pᵢ − p_l‖ = Lᵢ
    /// (Newton on K λ = d − L, K at the current directions).
    fn project_positions(&self, x: &mut TeamState<N>, set: &[bool; N]) {
        for _ in 0..4 {
            let geo = self.geometry(x);
            let err: [f64; N] = core::array::from_fn(|i| {
                if set[i] {
                    geo.d[i] - self.vehicles[i].rope_length
                } else {
                    0.0
                }
            });
            let worst = (0..N)
                .map(|i| err[i].abs() / self.vehicles[i].rope_length)
                .fold(0.0, f64::max);
            if worst <= 2.0 * f64::EPSILON {
                return;
            }
            let lambda = lcp::solve_on(&geo.k, set, &err);
            self.apply_along(x, &geo, &lambda, false);
        }
    }

    /// Impulses (with `velocities`; position shifts without) λᵢ along the ropes: vehicle i by
    /// −λᵢ rᵢ/mᵢ, the load by Σ λⱼ rⱼ/m_l.
    fn apply_along(
        &self,
        x: &mut TeamState<N>,
        geo: &Geometry<N>,
        lambda: &[f64; N],
        velocities: bool,
    ) {
        let mut load = Vector3::zeros();
        for (i, (v, &l)) in x.vehicles.iter_mut().zip(lambda).enumerate() {
            if l == 0.0 {
                continue;
            }
            let j = geo.r[i] * l;
            load += j;
            if velocities {
                v.v -= j / self.vehicles[i].m;
            } else {
                v.p -= j / self.vehicles[i].m;
            }
        }
        if velocities {
            x.v_l += load / self.m_l;
        } else {
            x.p_l += load / self.m_l;
        }
    }

    /// Remove the separating speeds of the ropes of `set` by internal impulses (any sign: a
    /// projection, momentum kept); returns the largest one before.
    fn project_velocities(&self, x: &mut TeamState<N>, set: &[bool; N]) -> f64 {
        let geo = self.geometry(x);
        let s = x.separating_speeds();
        let s: [f64; N] = core::array::from_fn(|i| if set[i] { s[i] } else { 0.0 });
        let p = lcp::solve_on(&geo.k, set, &s);
        self.apply_along(x, &geo, &p, true);
        s.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    /// Back onto SO(3) and the taut ropes' constraints; the drift before.
    pub fn project_state(&self, x: &mut TeamState<N>) -> Drift {
        let before = *x;
        let mut so3_err: f64 = 0.0;
        let mut rot_change: f64 = 0.0;
        for v in x.vehicles.iter_mut() {
            let r0 = v.rot;
            so3_err = so3_err.max(so3::reorthonormalise(&mut v.rot));
            rot_change = rot_change.max((v.rot - r0).amax());
        }
        let d = x.distances();
        let constraint = (0..N)
            .filter(|&i| x.taut[i])
            .map(|i| (d[i] - self.vehicles[i].rope_length).abs())
            .fold(0.0, f64::max);
        let taut = x.taut;
        self.project_positions(x, &taut);
        let rate = self.project_velocities(x, &taut);
        let mut projection = rot_change.max((x.p_l - before.p_l).amax());
        projection = projection.max((x.v_l - before.v_l).amax());
        for (a, b) in x.vehicles.iter().zip(&before.vehicles) {
            projection = projection.max((a.p - b.p).amax()).max((a.v - b.v).amax());
        }
        Drift {
            constraint,
            rate,
            so3: so3_err,
            projection,
        }
    }

    /// Each rope's event value: Tᵢ/m_l (m/s²) if taut, Lᵢ(1 + 10⁻¹²) − ‖pᵢ − p_l‖ (m) if slack.
    pub fn event_values(
        &self,
        x: &TeamState<N>,
        u: &TeamInput<N>,
        ext: &TeamForces<N>,
    ) -> [f64; N] {
        self.event_values_under(x, &self.vehicle_forces(x, u, ext), &ext.load)
    }

    /// [`Team::event_values`] under the vehicles' non-rope forces Uᵢ and the load's U_l (N).
    pub fn event_values_under(
        &self,
        x: &TeamState<N>,
        forces: &[Vector3<f64>; N],
        load_force: &Vector3<f64>,
    ) -> [f64; N] {
        let t = self.tensions_under(x, forces, load_force);
        let d = x.distances();
        core::array::from_fn(|i| {
            if x.taut[i] {
                t[i] / self.m_l
            } else {
                self.vehicles[i].rope_length * (1.0 + RETENSION_MARGIN) - d[i]
            }
        })
    }

    /// Resolve every rope at x at once (an event of any of them): the joint re-tensioning
    /// impulse of the ropes that reached their length, then the tensions' complementarity
    /// (module docs). Appends what changed, rope by rope.
    pub fn resolve(
        &self,
        t: f64,
        x: &mut TeamState<N>,
        u: &TeamInput<N>,
        ext: &TeamForces<N>,
        log: &mut Vec<TeamEvent>,
    ) {
        // The forces do not depend on the velocities the impulses change.
        let forces = self.vehicle_forces(x, u, ext);
        self.resolve_under(t, x, &forces, &ext.load, log);
    }

    /// [`Team::resolve`] under the vehicles' non-rope forces Uᵢ and the load's U_l (N).
    pub fn resolve_under(
        &self,
        t: f64,
        x: &mut TeamState<N>,
        forces: &[Vector3<f64>; N],
        load_force: &Vector3<f64>,
        log: &mut Vec<TeamEvent>,
    ) {
        let was_taut = x.taut;
        let d = x.distances();
        let s = x.separating_speeds();
        let mut joining = [false; N];
        for i in 0..N {
            let l = self.vehicles[i].rope_length;
            joining[i] = !x.taut[i]
                && (d[i] > l * (1.0 + RETENSION_MARGIN)
                    || (d[i] >= l * (1.0 - SIMULTANEOUS) && s[i] > CLOSING_MIN));
        }
        // The ropes at their length with no separating speed, for the tensions.
        let mut at_length = x.taut;
        if joining.iter().any(|&j| j) {
            let candidates: [bool; N] = core::array::from_fn(|i| x.taut[i] || joining[i]);
            self.project_positions(x, &candidates);
            let geo = self.geometry(x);
            let s = x.separating_speeds();
            let s: [f64; N] = core::array::from_fn(|i| if candidates[i] { s[i] } else { 0.0 });
            let sol = lcp::lcp(&geo.k, &s, &candidates, &candidates);
            self.apply_along(x, &geo, &sol.x, true);
            let tol = 1e-12 * s.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
            for i in 0..N {
                at_length[i] = candidates[i] && (sol.active[i] || sol.w[i] <= tol);
                if joining[i] && at_length[i] {
                    x.retensions[i] += 1;
                    log.push(TeamEvent {
                        t,
                        rope: i,
                        kind: EventKind::Retension {
                            closing_speed: s[i],
                            impulse: sol.x[i],
                        },
                    });
                } else if was_taut[i] && !at_length[i] {
                    // Jerked towards its vehicle by the others' impulses.
                    x.slack_events[i] += 1;
                    log.push(TeamEvent {
                        t,
                        rope: i,
                        kind: EventKind::Slack { tension: 0.0 },
                    });
                }
            }
            // Rounding of the impulses, on the ropes that stay at their length.
            self.project_velocities(x, &at_length);
        }
        let geo = self.geometry(x);
        let q = self.tension_rhs(x, &geo, forces, load_force);
        let model = lcp::solve_on(&geo.k, &at_length, &q);
        let sol = lcp::lcp(&geo.k, &q, &at_length, &at_length);
        for i in 0..N {
            let taut = at_length[i] && sol.active[i];
            if at_length[i] && !taut {
                x.slack_events[i] += 1;
                log.push(TeamEvent {
                    t,
                    rope: i,
                    kind: EventKind::Slack {
                        tension: model[i] / self.m_l,
                    },
                });
            }
            x.taut[i] = taut;
        }
    }

    /// Per-rope figures over a run's samples (time, state, the input held there).
    pub fn rope_stats<'a>(
        &self,
        samples: impl IntoIterator<Item = (f64, &'a TeamState<N>, &'a TeamInput<N>)>,
    ) -> [RopeStats; N] {
        let mut stats = [RopeStats {
            min_tension: f64::INFINITY,
            max_tension: f64::NEG_INFINITY,
            slack_samples: 0,
            slack_events: 0,
            retensions: 0,
        }; N];
        for (t, x, u) in samples {
            let tension = self.tensions_at(t, x, u);
            for (i, s) in stats.iter_mut().enumerate() {
                if x.taut[i] {
                    s.min_tension = s.min_tension.min(tension[i]);
                    s.max_tension = s.max_tension.max(tension[i]);
                } else {
                    s.slack_samples += 1;
                }
                s.slack_events = x.slack_events[i];
                s.retensions = x.retensions[i];
            }
        }
        stats
    }
}

impl<const N: usize> Plant for Team<N> {
    type State = TeamState<N>;
    type Input = TeamInput<N>;
    const HAS_EVENTS: bool = true;

    fn derivative(&self, t: f64, x: &TeamState<N>, u: &TeamInput<N>) -> TeamTangent<N> {
        self.derivative_with_forces(x, u, &self.wind.at(t))
    }

    fn project(&self, x: &mut TeamState<N>) -> Drift {
        self.project_state(x)
    }

    /// Under the steady wind; the driver calls [`Plant::event_value_at`].
    fn event_value(&self, x: &TeamState<N>, u: &TeamInput<N>) -> Option<f64> {
        let v = self.event_values(x, u, &self.wind.steady());
        Some(v.into_iter().fold(f64::INFINITY, f64::min))
    }

    fn event_value_at(&self, t: f64, x: &TeamState<N>, u: &TeamInput<N>) -> Option<f64> {
        let v = self.event_values(x, u, &self.wind.at(t));
        Some(v.into_iter().fold(f64::INFINITY, f64::min))
    }

    fn apply_event(&self, t: f64, x: &mut TeamState<N>, u: &TeamInput<N>, log: &mut Vec<Event>) {
        let mut events = Vec::new();
        self.resolve(t, x, u, &self.wind.at(t), &mut events);
        log.extend(events.iter().map(|e| Event {
            t: e.t,
            kind: e.kind,
            rope: e.rope,
        }));
    }

    /// The least rope tension per unit load mass (m/s², the trait's unit), a slack rope
    /// counting 0; under the steady wind.
    fn tension(&self, x: &TeamState<N>, u: &TeamInput<N>) -> Option<f64> {
        let t = self.tensions_with_forces(x, u, &self.wind.steady());
        Some(t.into_iter().fold(f64::INFINITY, f64::min) / self.m_l)
    }

    fn tension_at(&self, t: f64, x: &TeamState<N>, u: &TeamInput<N>) -> Option<f64> {
        let t = self.tensions_at(t, x, u);
        Some(t.into_iter().fold(f64::INFINITY, f64::min) / self.m_l)
    }

    /// Whether every rope is taut.
    fn rope_taut(&self, x: &TeamState<N>) -> Option<bool> {
        Some(x.taut.iter().all(|&t| t))
    }
}
