//! The load on a rope below an ordinary quadrotor with four rotors (for `load_quadrotor`): the
//! vehicle's rigid body (p, v, R, Ω), the rope and the load of [`super::rope`], and the four
//! rotor forces f₁ … f₄ that are all the vehicle can push with.
//!
//! - Allocation ([`Rotors`]): an X configuration, rotors at (±a/√2, ±a/√2, 0) in the body
//!   frame with alternating spin, so [f, M_x, M_y, M_z] = A [f₁ … f₄]. The commanded rotor
//!   forces are A⁻¹ [f, M]; each rotor can give only [0, f_max] ([`Rotors::allocate`] says
//!   what is kept when the command does not fit).
//! - Rotor lag: with a time constant τ_rotor > 0 the actual forces are states,
//!   ḟᵢ = (f_cmd,i − fᵢ)/τ_rotor (f_cmd,i the allocated, feasible command); without lag they
//!   are the allocated command itself.
//! - The vehicle gets the thrust Σ fᵢ along R e₃ and the torque M = A-recomputed from the
//!   actual forces: J Ω̇ = M − Ω × JΩ, Ṙ = R S(Ω); rope and load as in [`super::quadrotor`]
//!   (taut/slack events, projection of R and of the rope).
//!
//! Three inputs ([`RotorQuadInput`], held by the driver over a control period): a thrust and
//! body torque, a thrust and body rates for the plant's first-order rate loop (what the
//! `load_quadrotor` controller outputs), or the force U of the load controller through the
//! attitude cascade of [`AttitudeLoop`] (today's controller on the same plant, for
//! comparison).
//!
//! Wind on the load and on the vehicle: [`RotorQuad::with_wind`] ([`crate::disturbance`]).

use super::disturbance::{Drag, ExternalForces, Wind};
use super::ode::OdeState;
use super::plant::{Drift, Event, Plant};
use super::quadrotor::{
    check_inertia, inverse, rigid_body, AttitudeLoop, QuadrotorState, QuadrotorTangent,
};
use super::rope::RopeModel;
use nalgebra::{Matrix3, Matrix4, SVector, Vector3, Vector4};
use slung_runtime::error::ParamError;
use slung_runtime::load;
use slung_runtime::validate;

/// Body-frame x and y signs of the rotors (front-left, rear-left, rear-right, front-right)
/// and their spin signs κᵢ (M_z = c Σ κᵢ fᵢ): neighbours spin in opposite directions so that
/// equal forces give no yaw moment.
const SIGN_X: [f64; 4] = [1.0, -1.0, -1.0, 1.0];
const SIGN_Y: [f64; 4] = [1.0, 1.0, -1.0, -1.0];
const SPIN: [f64; 4] = [1.0, -1.0, 1.0, -1.0];

/// The rotors and the vehicle's rate loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rotors {
    /// Arm length a (m): rotor centre to body centre.
    pub arm: f64,
    /// c (m): yaw moment per newton of rotor thrust.
    pub yaw_moment: f64,
    /// f_max (N) of one rotor; +∞ allowed (no upper limit). Every rotor gives ≥ 0.
    pub max_force: f64,
    /// τ_rotor (s) of the first-order rotor response; 0 = rotors follow at once.
    pub lag: f64,
    /// τ_rate (s) of the first-order body-rate loop of the `Rates` input.
    pub rate_time_constant: f64,
}

impl Default for Rotors {
    /// a = 0.15 m, c = 0.016 m, f_max = 10 N, no lag, τ_rate = 20 ms.
    fn default() -> Self {
        Rotors {
            arm: 0.15,
            yaw_moment: 0.016,
            max_force: 10.0,
            lag: 0.0,
            rate_time_constant: 0.020,
        }
    }
}

/// The allocation of a demanded thrust and torque to the rotors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Allocation {
    /// A⁻¹ [f, M], unclipped (N).
    pub commanded: [f64; 4],
    /// What the rotors are asked for, each within [0, f_max] (N).
    pub forces: [f64; 4],
    /// Some commanded rotor force lies outside [0, f_max].
    pub saturated: bool,
}

impl Rotors {
    pub fn validate(&self) -> Result<(), ParamError> {
        validate::positive("arm", self.arm)?;
        validate::positive("yaw_moment", self.yaw_moment)?;
        validate::positive("rate_time_constant", self.rate_time_constant)?;
        if self.max_force.is_nan() || self.max_force <= 0.0 {
            return Err(ParamError::Invalid {
                name: "max_force",
                value: self.max_force,
                requirement: "must be > 0",
            });
        }
        if !(self.lag.is_finite() && self.lag >= 0.0) {
            return Err(ParamError::Invalid {
                name: "lag",
                value: self.lag,
                requirement: "must be finite and ≥ 0",
            });
        }
        Ok(())
    }

    /// a/√2, the rotors' distance from the body x and y axes.
    fn offset(&self) -> f64 {
        self.arm * core::f64::consts::FRAC_1_SQRT_2
    }

    /// The rotor positions in the body frame (front-left, rear-left, rear-right, front-right).
    pub fn positions(&self) -> [Vector3<f64>; 4] {
        let d = self.offset();
        core::array::from_fn(|i| Vector3::new(SIGN_X[i] * d, SIGN_Y[i] * d, 0.0))
    }

    /// The spin signs κᵢ of M_z = c Σ κᵢ fᵢ (neighbours opposite).
    pub fn spins(&self) -> [f64; 4] {
        SPIN
    }

    /// A of [f, M_x, M_y, M_z] = A [f₁ … f₄]: M = Σ rᵢ × (0, 0, fᵢ) + (0, 0, c Σ κᵢ fᵢ).
    pub fn matrix(&self) -> Matrix4<f64> {
        let (d, c) = (self.offset(), self.yaw_moment);
        Matrix4::from_fn(|row, i| match row {
            0 => 1.0,
            1 => d * SIGN_Y[i],
            2 => -d * SIGN_X[i],
            _ => c * SPIN[i],
        })
    }

    /// The thrust f = Σ fᵢ (N) and body torque M (N·m) of rotor forces.
    pub fn wrench(&self, forces: &[f64; 4]) -> (f64, Vector3<f64>) {
        let w = self.matrix() * Vector4::from(*forces);
        (w[0], Vector3::new(w[1], w[2], w[3]))
    }

    /// The parts of A⁻¹ [f, M]: the collective f/4 and the per-rotor shares of roll/pitch and
    /// of yaw. The rows of A are orthogonal (norms² 4, 4d², 4d², 4c²), so A⁻¹ is Aᵀ scaled.
    fn parts(&self, thrust: f64, torque: &Vector3<f64>) -> (f64, [f64; 4], [f64; 4]) {
        let (d, c) = (self.offset(), self.yaw_moment);
        let roll_pitch =
            core::array::from_fn(|i| (SIGN_Y[i] * torque.x - SIGN_X[i] * torque.y) / (4.0 * d));
        let yaw = core::array::from_fn(|i| SPIN[i] * torque.z / (4.0 * c));
        (thrust / 4.0, roll_pitch, yaw)
    }

    /// The unclipped rotor forces A⁻¹ [f, M].
    pub fn commanded(&self, thrust: f64, torque: &Vector3<f64>) -> [f64; 4] {
        let (collective, rp, yaw) = self.parts(thrust, torque);
        core::array::from_fn(|i| collective + rp[i] + yaw[i])
    }

    /// The rotor forces for a demanded thrust f and torque M.
    ///
    /// When A⁻¹ [f, M] fits in [0, f_max] it is used as is. Otherwise, in this order of
    /// priority (what keeps the vehicle upright and the load's force first):
    /// 1. the roll/pitch torque: kept, or scaled down as a whole (its direction kept) if even
    ///    it alone needs more than f_max between the rotors;
    /// 2. the thrust: the collective closest to f/4 for which the roll/pitch torque and some
    ///    part of the yaw torque fit;
    /// 3. the yaw torque: the largest fraction s ∈ [0, 1] of it that fits with these.
    ///
    /// Unlike a plain clip of each rotor this never trades roll/pitch torque for yaw or for
    /// thrust, and it is continuous at the edge of saturation (s = 1 and the commanded
    /// collective there). A final clip only removes rounding.
    pub fn allocate(&self, thrust: f64, torque: &Vector3<f64>) -> Allocation {
        let commanded = self.commanded(thrust, torque);
        let f_max = self.max_force;
        let saturated = commanded.iter().any(|f| !(*f >= 0.0 && *f <= f_max));
        if !saturated {
            return Allocation {
                commanded,
                forces: commanded,
                saturated,
            };
        }
        let (collective, mut rp, yaw) = self.parts(thrust, torque);
        let max = |v: &[f64; 4]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = |v: &[f64; 4]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let spread = max(&rp) - min(&rp);
        if spread > f_max {
            let scale = f_max / spread;
            rp.iter_mut().for_each(|x| *x *= scale);
        }
        // The largest yaw fraction for which the rotors' spread still fits in f_max: every
        // pairwise difference is linear in s, and fits at s = 0.
        let mut s_max: f64 = 1.0;
        for i in 0..4 {
            for j in 0..4 {
                let (drp, dy) = (rp[i] - rp[j], yaw[i] - yaw[j]);
                if dy > 0.0 && drp + dy > f_max {
                    s_max = s_max.min(((f_max - drp) / dy).max(0.0));
                }
            }
        }
        let mixed = |s: f64| -> [f64; 4] { core::array::from_fn(|i| rp[i] + s * yaw[i]) };
        // The collectives that fit with some s ∈ [0, s_max]: [min L(s), max U(s)] with the
        // convex L(s) = −minᵢ(rpᵢ + s yawᵢ) and the concave U(s) = f_max − maxᵢ(…), whose
        // extremes lie at the ends or where two rotors' lines cross.
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        let mut candidate = |s: f64| {
            let m = mixed(s);
            lo = lo.min(-min(&m));
            hi = hi.max(f_max - max(&m));
        };
        candidate(0.0);
        candidate(s_max);
        for i in 0..4 {
            for j in (i + 1)..4 {
                let dy = yaw[i] - yaw[j];
                if dy != 0.0 {
                    let s = (rp[j] - rp[i]) / dy;
                    if (0.0..=s_max).contains(&s) {
                        candidate(s);
                    }
                }
            }
        }
        let c = if lo <= hi {
            collective.max(lo).min(hi)
        } else {
            // Only rounding can get here (the interval is one point).
            0.5 * (lo + hi)
        };
        let mut s: f64 = 1.0;
        for i in 0..4 {
            let base = c + rp[i];
            if yaw[i] > 0.0 {
                s = s.min((f_max - base) / yaw[i]);
            } else if yaw[i] < 0.0 {
                s = s.min(base / -yaw[i]);
            }
        }
        let s = s.max(0.0);
        let forces = core::array::from_fn(|i| (c + rp[i] + s * yaw[i]).max(0.0).min(f_max));
        Allocation {
            commanded,
            forces,
            saturated,
        }
    }
}

/// What the driver holds over a control period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RotorQuadInput {
    /// Thrust f (N) and the body torque M (N·m) the rotors are to give, gyroscopic term
    /// included: J Ω̇ = M − Ω × JΩ.
    Torque { thrust: f64, torque: Vector3<f64> },
    /// Thrust f (N) and body rates Ω* (rad/s, body frame) for the first-order rate loop
    /// M = J (Ω* − Ω)/τ_rate + Ω × JΩ (the `load_quadrotor` controller's command).
    Rates {
        thrust: f64,
        body_rates: Vector3<f64>,
    },
    /// The force U (N) of the load controller through the cascade of [`AttitudeLoop`]:
    /// thrust Uᵀ R e₃, the torque of its rate loop towards b₃* = U/‖U‖.
    Force(Vector3<f64>),
}

/// Tangent: (ṗ, v̇, Ω (rotation), Ω̇, ṗ_l, v̇_l) of the body, then ḟ₁ … ḟ₄.
pub type RotorQuadTangent = SVector<f64, 22>;

/// Where the rotor forces start in [`RotorQuadTangent`]: after the body's
/// [`QuadrotorTangent`].
const ROTORS: usize = 18;

/// The body's part of a tangent.
fn body_part(d: &RotorQuadTangent) -> QuadrotorTangent {
    d.fixed_rows::<ROTORS>(0).into_owned()
}

/// The body's tangent with the rotors' rates appended.
fn with_rotors(body: &QuadrotorTangent, rotors: [f64; 4]) -> RotorQuadTangent {
    let mut d = RotorQuadTangent::zeros();
    d.fixed_rows_mut::<ROTORS>(0).copy_from(body);
    for (i, r) in rotors.into_iter().enumerate() {
        d[ROTORS + i] = r;
    }
    d
}

/// State of the quadrotor with load: the rigid body, rope and load of the [`Quadrotor`]
/// plant (one type, so both plants integrate, project and fire rope events alike), and the
/// actual rotor forces f₁ … f₄ (N), a state only with rotor lag (without lag they are
/// ignored and stay as they are).
///
/// [`Quadrotor`]: super::quadrotor::Quadrotor
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorQuadState {
    pub body: QuadrotorState,
    pub rotors: [f64; 4],
}

impl RotorQuadState {
    /// A taut rope with the given load state, the vehicle level with yaw ψ, at rest in
    /// rotation, each rotor carrying a quarter of the hover thrust (m + m_l) g.
    pub fn from_load(model: &RopeModel, s: &load::State, yaw: f64) -> Self {
        RotorQuadState {
            body: QuadrotorState::from_load(model, s, yaw),
            rotors: [(model.m + model.m_l) * model.g / 4.0; 4],
        }
    }
}

impl OdeState for RotorQuadState {
    type Tangent = RotorQuadTangent;
    fn retract(&self, d: &RotorQuadTangent) -> Self {
        RotorQuadState {
            body: self.body.retract(&body_part(d)),
            rotors: core::array::from_fn(|i| self.rotors[i] + d[ROTORS + i]),
        }
    }
    fn dexp_inv(&self, d: &RotorQuadTangent, v: RotorQuadTangent) -> RotorQuadTangent {
        let body = self.body.dexp_inv(&body_part(d), body_part(&v));
        with_rotors(&body, core::array::from_fn(|i| v[ROTORS + i]))
    }
    fn magnitudes(&self) -> RotorQuadTangent {
        with_rotors(&self.body.magnitudes(), self.rotors.map(f64::abs))
    }
    fn is_finite(&self) -> bool {
        self.body.is_finite() && self.rotors.iter().all(|x| x.is_finite())
    }
}

/// A quadrotor with four rotors carrying a load on a rope. Input: [`RotorQuadInput`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorQuad {
    pub rope: RopeModel,
    pub rotors: Rotors,
    /// The cascade of the `Force` input (its inertia is the vehicle's unless set otherwise).
    pub attitude: AttitudeLoop,
    /// Vehicle inertia J (body frame).
    inertia: Matrix3<f64>,
    inertia_inv: Matrix3<f64>,
    /// The wind on the load and the vehicle (calm unless set).
    wind: Wind,
    /// The air's drag on both bodies (none unless set).
    drag: Drag,
}

impl RotorQuad {
    /// The plant with inertia J; the `Force` input's cascade is [`AttitudeLoop::default`]
    /// with this J.
    pub fn new(rope: RopeModel, inertia: Matrix3<f64>, rotors: Rotors) -> Result<Self, ParamError> {
        rope.validate()?;
        check_inertia(&inertia)?;
        rotors.validate()?;
        Ok(RotorQuad {
            rope,
            rotors,
            attitude: AttitudeLoop {
                inertia,
                ..AttitudeLoop::default()
            },
            inertia,
            inertia_inv: inverse(&inertia),
            wind: Wind::default(),
            drag: Drag::NONE,
        })
    }

    /// The same plant with the air's drag `drag` on both bodies, from each one's velocity.
    pub fn with_drag(mut self, drag: Drag) -> Result<Self, ParamError> {
        self.drag = drag.checked()?;
        Ok(self)
    }

    /// The plant's drag.
    pub fn drag(&self) -> Drag {
        self.drag
    }

    /// The same plant in the wind `wind` (forces on the load and the vehicle, N).
    pub fn with_wind(mut self, wind: Wind) -> Result<Self, ParamError> {
        self.wind = wind.checked()?;
        Ok(self)
    }

    /// The plant's wind.
    pub fn wind(&self) -> Wind {
        self.wind
    }

    /// The rope's equivalent vehicle force at x under u and the external forces `ext` (and the
    /// drag at x).
    fn equivalent(
        &self,
        x: &RotorQuadState,
        u: &RotorQuadInput,
        ext: &ExternalForces,
    ) -> Vector3<f64> {
        let bodies = x.body.bodies();
        let ext = self.drag.added_to(ext, &bodies.v_l, &bodies.v);
        self.rope.equivalent_force(&self.thrust_force(x, u), &ext)
    }

    /// The same plant with another cascade for the `Force` input (its inertia may differ from
    /// the vehicle's: a mismatched model).
    pub fn with_attitude_loop(mut self, attitude: AttitudeLoop) -> Result<Self, ParamError> {
        attitude.validate()?;
        self.attitude = attitude;
        Ok(self)
    }

    /// The vehicle's inertia J.
    pub fn inertia(&self) -> Matrix3<f64> {
        self.inertia
    }

    /// The thrust f (N) and torque M (N·m) the input asks of the rotors at x.
    pub fn demanded_wrench(&self, x: &RotorQuadState, u: &RotorQuadInput) -> (f64, Vector3<f64>) {
        let b = &x.body;
        let loops = (self.rotors.rate_time_constant, &self.attitude);
        demanded_wrench(&self.inertia, loops, &b.rot, &b.omega, u)
    }

    /// The allocation of the demanded thrust and torque at x.
    pub fn allocation(&self, x: &RotorQuadState, u: &RotorQuadInput) -> Allocation {
        let (thrust, torque) = self.demanded_wrench(x, u);
        self.rotors.allocate(thrust, &torque)
    }

    /// The commanded (unclipped) rotor forces A⁻¹ [f, M] at x (N).
    pub fn commanded_rotor_forces(&self, x: &RotorQuadState, u: &RotorQuadInput) -> [f64; 4] {
        self.allocation(x, u).commanded
    }

    /// Whether some commanded rotor force lies outside [0, f_max] at x.
    pub fn saturated(&self, x: &RotorQuadState, u: &RotorQuadInput) -> bool {
        self.allocation(x, u).saturated
    }

    /// The rotor forces acting at x (N): the lagged states, or without lag the allocation.
    pub fn rotor_forces(&self, x: &RotorQuadState, u: &RotorQuadInput) -> [f64; 4] {
        if self.rotors.lag > 0.0 {
            x.rotors
        } else {
            self.allocation(x, u).forces
        }
    }

    /// The thrust f = Σ fᵢ (N) and torque M (N·m) the rotors actually apply at x.
    pub fn applied_wrench(&self, x: &RotorQuadState, u: &RotorQuadInput) -> (f64, Vector3<f64>) {
        self.rotors.wrench(&self.rotor_forces(x, u))
    }

    /// The tilt: the angle between the thrust axis R e₃ and e₃ (rad).
    pub fn tilt(x: &RotorQuadState) -> f64 {
        x.body.rot[(2, 2)].clamp(-1.0, 1.0).acos()
    }

    /// The force the rotors apply on the vehicle, (Σ fᵢ) R e₃ (N).
    pub fn thrust_force(&self, x: &RotorQuadState, u: &RotorQuadInput) -> Vector3<f64> {
        x.body.rot.column(2).into_owned() * self.applied_wrench(x, u).0
    }

    /// The controller's load state (r_l = (p − p_l)/‖p − p_l‖, ω_l = r_l × (ṗ − ṗ_l)/L).
    pub fn load_state(&self, x: &RotorQuadState) -> load::State {
        self.rope.load_state(&x.body.bodies())
    }
}

impl RotorQuad {
    /// ẋ under the input u and the external forces `ext` (N; they replace the plant's wind:
    /// [`Plant::derivative`] is this with the wind at t; the drag, from x's velocities, is
    /// added to them).
    pub fn derivative_with_forces(
        &self,
        x: &RotorQuadState,
        u: &RotorQuadInput,
        ext: &ExternalForces,
    ) -> RotorQuadTangent {
        let allocation = self.allocation(x, u);
        let lag = self.rotors.lag;
        let forces = if lag > 0.0 {
            x.rotors
        } else {
            allocation.forces
        };
        let (thrust, torque) = self.rotors.wrench(&forces);
        let body = &x.body;
        let force = body.rot.column(2).into_owned() * thrust;
        let bodies = body.bodies();
        let ext = self.drag.added_to(ext, &bodies.v_l, &bodies.v);
        let (a, a_l) = self
            .rope
            .accelerations_under(&bodies, &force, &ext, body.taut);
        let dw = rigid_body(&self.inertia, &self.inertia_inv, &body.omega, &torque);
        let rotor_rates = if lag > 0.0 {
            core::array::from_fn(|i| (allocation.forces[i] - x.rotors[i]) / lag)
        } else {
            [0.0; 4]
        };
        with_rotors(&body.tangent(&a, &a_l, &dw), rotor_rates)
    }
}

impl Plant for RotorQuad {
    type State = RotorQuadState;
    type Input = RotorQuadInput;
    const HAS_EVENTS: bool = true;

    fn derivative(&self, t: f64, x: &RotorQuadState, u: &RotorQuadInput) -> RotorQuadTangent {
        self.derivative_with_forces(x, u, &self.wind.at(t))
    }

    fn project(&self, x: &mut RotorQuadState) -> Drift {
        x.body.project(&self.rope)
    }

    /// Under the steady wind (no time); the driver calls [`Plant::event_value_at`].
    fn event_value(&self, x: &RotorQuadState, u: &RotorQuadInput) -> Option<f64> {
        let force = self.equivalent(x, u, &self.wind.steady());
        Some(x.body.event_value(&self.rope, &force))
    }

    fn event_value_at(&self, t: f64, x: &RotorQuadState, u: &RotorQuadInput) -> Option<f64> {
        let force = self.equivalent(x, u, &self.wind.at(t));
        Some(x.body.event_value(&self.rope, &force))
    }

    fn apply_event(
        &self,
        t: f64,
        x: &mut RotorQuadState,
        u: &RotorQuadInput,
        log: &mut Vec<Event>,
    ) {
        let force = self.equivalent(x, u, &self.wind.at(t));
        x.body.rope_event(&self.rope, t, &force, log);
    }

    /// Under the steady wind (no time); the driver calls [`Plant::tension_at`].
    fn tension(&self, x: &RotorQuadState, u: &RotorQuadInput) -> Option<f64> {
        let force = self.equivalent(x, u, &self.wind.steady());
        Some(x.body.tension(&self.rope, &force))
    }

    fn tension_at(&self, t: f64, x: &RotorQuadState, u: &RotorQuadInput) -> Option<f64> {
        let force = self.equivalent(x, u, &self.wind.at(t));
        Some(x.body.tension(&self.rope, &force))
    }

    fn rope_taut(&self, x: &RotorQuadState) -> Option<bool> {
        Some(x.body.taut)
    }
}

/// The thrust f (N) and torque M (N·m) that input `u` asks of a vehicle's rotors: its own
/// torque, the rate loop's (time constant τ) for body rates, or the attitude loop's for a force;
/// at attitude `rot` and body rate `omega`, inertia `j`. Shared by every plant with rotors.
pub(crate) fn demanded_wrench(
    j: &Matrix3<f64>,
    (tau, attitude): (f64, &AttitudeLoop),
    rot: &Matrix3<f64>,
    omega: &Vector3<f64>,
    u: &RotorQuadInput,
) -> (f64, Vector3<f64>) {
    match *u {
        RotorQuadInput::Torque { thrust, torque } => (thrust, torque),
        RotorQuadInput::Rates { thrust, body_rates } => {
            let torque = j * ((body_rates - omega) / tau) + omega.cross(&(j * omega));
            (thrust, torque)
        }
        RotorQuadInput::Force(force) => {
            let n = force.norm();
            let b3_star = if n > 0.0 {
                force / n
            } else {
                rot.column(2).into_owned()
            };
            let w_star = attitude.desired_rate(rot, &b3_star);
            (
                attitude.thrust(rot, &force),
                attitude.torque(omega, &w_star),
            )
        }
    }
}
