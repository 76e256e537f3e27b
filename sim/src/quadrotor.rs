//! Underactuated vehicles with rigid-body attitude dynamics (the thesis's RotorS setting, §6.1):
//! thrust along the body axis R e₃, J ω̇ = τ_b − ω × Jω, and an inner attitude loop.
//!
//! - [`Quadrotor`]: the load on a rope ([`super::rope`]) below such a vehicle. Its input is the
//!   force U the load controller asks for (`Command::vehicle_force`); the inner loop turns the
//!   thrust axis towards b₃* = U/‖U‖ and applies the thrust T = Uᵀ(R e₃), and the yaw
//!   controller u_y = −sin(ψ − ψ*) of §6.2.3 sets the rate about the thrust axis.
//! - [`RateQuad`]: the same vehicle without a load, for the quadcopter controller of
//!   Proposition 2.2: its input is the thrust and body rates of (2.16), tracked by a rate loop.
//!
//! The inner loops run continuously inside the plant (an autopilot much faster than the outer
//! controller), the outer controller at the driver's control rate.
//!
//! For robustness studies the [`Quadrotor`]'s actual inertia can differ from the attitude
//! loop's model of it ([`Quadrotor::with_vehicle_inertia`]), and wind can act on the load and on
//! the vehicle ([`Quadrotor::with_wind`], the `*_with_forces` methods).

use super::disturbance::{Drag, ExternalForces, Wind};
use super::ode::OdeState;
use super::plant::{Drift, Event, Plant};
use super::rope::{Bodies, RopeModel};
use super::so3;
use nalgebra::{Matrix3, SVector, Vector3};
use slung_runtime::error::ParamError;
use slung_runtime::validate;
use slung_runtime::{load, quad3d};

fn e3() -> Vector3<f64> {
    Vector3::z()
}

fn finite3(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Inertia and the gains of the inner loops.
///
/// Attitude (reduced, on S²): the desired body rate perpendicular to the thrust axis is
/// ω*_⊥ = k_att · θ · Rᵀ a, with θ the angle from r = R e₃ to b₃* and a the unit axis of
/// r × b₃*; about the thrust axis ω*_z = k_yaw · (−sin(ψ − ψ*)) (§6.2.3, k_yaw = 1 there).
/// Rate loop: τ_b = J k_rate (ω* − ω) + ω × Jω, so ω̇ = k_rate (ω* − ω).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeLoop {
    /// Inertia J (body frame).
    pub inertia: Matrix3<f64>,
    /// k_att (1/s).
    pub k_att: f64,
    /// k_rate (1/s).
    pub k_rate: f64,
    /// k_yaw (rad/s).
    pub k_yaw: f64,
    /// ψ* (rad).
    pub yaw_ref: f64,
    /// Thrust limit (N); the thrust is also clipped at 0 (rotors do not push).
    pub max_thrust: f64,
}

impl Default for AttitudeLoop {
    /// J = diag(0.01, 0.01, 0.02) kg m² (a 1 kg quadrotor), k_att = 40/s, k_rate = 200/s,
    /// k_yaw = 1, ψ* = 0, no thrust limit.
    ///
    /// With the load controller's suggested gains (k_r = 2, w_r = 1.5, k_ω = 3, w_ω = 0.8,
    /// bounded k = 1) this converges to rounding; a slower inner loop does not: k_att = 20,
    /// k_rate = 100 leaves a limit cycle of ~1e-3 m (tilt ±0.04 rad, ~9 rad/s), k_att = 10,
    /// k_rate = 50 diverges (the thesis's RotorS runs had the same cascade, §6.1).
    fn default() -> Self {
        AttitudeLoop {
            inertia: Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.02)),
            k_att: 40.0,
            k_rate: 200.0,
            k_yaw: 1.0,
            yaw_ref: 0.0,
            max_thrust: f64::INFINITY,
        }
    }
}

impl AttitudeLoop {
    pub fn validate(&self) -> Result<(), ParamError> {
        validate::positive("k_att", self.k_att)?;
        validate::positive("k_rate", self.k_rate)?;
        validate::finite_param("k_yaw", self.k_yaw)?;
        validate::finite_param("yaw_ref", self.yaw_ref)?;
        if self.max_thrust.is_nan() || self.max_thrust <= 0.0 {
            return Err(ParamError::Invalid {
                name: "max_thrust",
                value: self.max_thrust,
                requirement: "must be > 0",
            });
        }
        check_inertia(&self.inertia)
    }

    /// The desired body rate that turns R e₃ towards b₃* and yaws towards ψ*.
    pub fn desired_rate(&self, rot: &Matrix3<f64>, b3_star: &Vector3<f64>) -> Vector3<f64> {
        let r = rot.column(2).into_owned();
        let c = r.cross(b3_star);
        let s = c.norm();
        let angle = s.atan2(r.dot(b3_star));
        // θ a, with θ/sin θ → 1 as s → 0 (the cross product itself is then the error).
        let err = if s > 1e-9 { c * (angle / s) } else { c };
        let mut w = rot.transpose() * err * self.k_att;
        w.z = -self.k_yaw * (so3::yaw(rot) - self.yaw_ref).sin();
        w
    }

    /// The body torque of the rate loop for the desired rate ω*.
    pub fn torque(&self, omega: &Vector3<f64>, omega_star: &Vector3<f64>) -> Vector3<f64> {
        let j = self.inertia;
        j * ((omega_star - omega) * self.k_rate) + omega.cross(&(j * omega))
    }

    /// Thrust T = Uᵀ(R e₃), clipped to [0, max_thrust].
    pub fn thrust(&self, rot: &Matrix3<f64>, force: &Vector3<f64>) -> f64 {
        force
            .dot(&rot.column(2).into_owned())
            .clamp(0.0, self.max_thrust)
    }

    /// ω̇ = J⁻¹(τ_b − ω × Jω).
    fn angular_acceleration(
        &self,
        inertia_inv: &Matrix3<f64>,
        omega: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> Vector3<f64> {
        rigid_body(&self.inertia, inertia_inv, omega, tau)
    }
}

/// ω̇ = J⁻¹(τ_b − ω × Jω).
pub(crate) fn rigid_body(
    inertia: &Matrix3<f64>,
    inertia_inv: &Matrix3<f64>,
    omega: &Vector3<f64>,
    tau: &Vector3<f64>,
) -> Vector3<f64> {
    inertia_inv * (tau - omega.cross(&(inertia * omega)))
}

pub(crate) fn check_inertia(j: &Matrix3<f64>) -> Result<(), ParamError> {
    let symmetric = (j - j.transpose()).amax() <= 1e-12 * j.amax();
    let positive = j.cholesky().is_some();
    if !(symmetric && positive && j.iter().all(|x| x.is_finite())) {
        return Err(ParamError::Invalid {
            name: "inertia",
            value: j.determinant(),
            requirement: "must be symmetric positive definite",
        });
    }
    Ok(())
}

pub(crate) fn inverse(j: &Matrix3<f64>) -> Matrix3<f64> {
    j.try_inverse().unwrap_or_else(Matrix3::identity)
}

// ---------------------------------------------------------------------------------------------
// Quadrotor with a load on a rope
// ---------------------------------------------------------------------------------------------

/// Tangent: (ṗ, v̇, ω (rotation), ω̇, ṗ_l, v̇_l).
pub type QuadrotorTangent = SVector<f64, 18>;

/// State of the quadrotor with load: vehicle p, v, R, body rate ω; load p_l, v_l; rope mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadrotorState {
    pub p: Vector3<f64>,
    pub v: Vector3<f64>,
    pub rot: Matrix3<f64>,
    pub omega: Vector3<f64>,
    pub p_l: Vector3<f64>,
    pub v_l: Vector3<f64>,
    pub taut: bool,
}

impl QuadrotorState {
    pub fn bodies(&self) -> Bodies {
        Bodies {
            p: self.p,
            v: self.v,
            p_l: self.p_l,
            v_l: self.v_l,
        }
    }

    fn set_bodies(&mut self, b: &Bodies) {
        self.p = b.p;
        self.v = b.v;
        self.p_l = b.p_l;
        self.v_l = b.v_l;
    }

    /// ẋ of the rigid body, rope and load: the vehicle's and the load's accelerations a, a_l
    /// and the body's angular acceleration Ω̇ (what each plant's forces give).
    pub(crate) fn tangent(
        &self,
        a: &Vector3<f64>,
        a_l: &Vector3<f64>,
        omega_dot: &Vector3<f64>,
    ) -> QuadrotorTangent {
        let mut d = QuadrotorTangent::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&self.v);
        d.fixed_rows_mut::<3>(3).copy_from(a);
        d.fixed_rows_mut::<3>(6).copy_from(&self.omega);
        d.fixed_rows_mut::<3>(9).copy_from(omega_dot);
        d.fixed_rows_mut::<3>(12).copy_from(&self.v_l);
        d.fixed_rows_mut::<3>(15).copy_from(a_l);
        d
    }

    /// Back onto SO(3) and, with a taut rope, onto ‖p − p_l‖ = L with no stretching speed.
    pub(crate) fn project(&mut self, rope: &RopeModel) -> Drift {
        let before = self.rot;
        let so3 = so3::reorthonormalise(&mut self.rot);
        let rot_change = (self.rot - before).amax();
        let mut drift = if self.taut {
            let mut b = self.bodies();
            let d = rope.project(&mut b, true);
            self.set_bodies(&b);
            d
        } else {
            Drift::default()
        };
        drift.so3 = so3;
        drift.projection = drift.projection.max(rot_change);
        drift
    }

    /// The rope's event function under the (equivalent) vehicle force `force`.
    pub(crate) fn event_value(&self, rope: &RopeModel, force: &Vector3<f64>) -> f64 {
        rope.event_value(&self.bodies(), force, self.taut)
    }

    /// A rope event (slack or re-tensioning) under the (equivalent) vehicle force `force`.
    pub(crate) fn rope_event(
        &mut self,
        rope: &RopeModel,
        t: f64,
        force: &Vector3<f64>,
        log: &mut Vec<Event>,
    ) {
        let mut b = self.bodies();
        let mut taut = self.taut;
        rope.apply_event(t, &mut b, &mut taut, force, log);
        self.set_bodies(&b);
        self.taut = taut;
    }

    /// The rope tension under the (equivalent) vehicle force `force`; 0 when slack.
    pub(crate) fn tension(&self, rope: &RopeModel, force: &Vector3<f64>) -> f64 {
        if self.taut {
            rope.tension(&self.bodies(), force)
        } else {
            0.0
        }
    }

    /// A taut rope with the given load state, the vehicle level with yaw ψ and at rest in
    /// rotation.
    pub fn from_load(model: &RopeModel, s: &load::State, yaw: f64) -> Self {
        let b = model.bodies_from_load(s);
        QuadrotorState {
            p: b.p,
            v: b.v,
            rot: so3::from_euler(0.0, 0.0, yaw),
            omega: Vector3::zeros(),
            p_l: b.p_l,
            v_l: b.v_l,
            taut: true,
        }
    }
}

impl OdeState for QuadrotorState {
    type Tangent = QuadrotorTangent;
    fn retract(&self, d: &QuadrotorTangent) -> Self {
        QuadrotorState {
            p: self.p + d.fixed_rows::<3>(0),
            v: self.v + d.fixed_rows::<3>(3),
            rot: self.rot * so3::exp(&d.fixed_rows::<3>(6).into_owned()),
            omega: self.omega + d.fixed_rows::<3>(9),
            p_l: self.p_l + d.fixed_rows::<3>(12),
            v_l: self.v_l + d.fixed_rows::<3>(15),
            taut: self.taut,
        }
    }
    fn dexp_inv(&self, d: &QuadrotorTangent, v: QuadrotorTangent) -> QuadrotorTangent {
        let mut out = v;
        let w = so3::right_jacobian_inv(
            &d.fixed_rows::<3>(6).into_owned(),
            &v.fixed_rows::<3>(6).into_owned(),
        );
        out.fixed_rows_mut::<3>(6).copy_from(&w);
        out
    }
    fn magnitudes(&self) -> QuadrotorTangent {
        let mut m = QuadrotorTangent::repeat(1.0);
        m.fixed_rows_mut::<3>(0).copy_from(&self.p.abs());
        m.fixed_rows_mut::<3>(3).copy_from(&self.v.abs());
        m.fixed_rows_mut::<3>(9).copy_from(&self.omega.abs());
        m.fixed_rows_mut::<3>(12).copy_from(&self.p_l.abs());
        m.fixed_rows_mut::<3>(15).copy_from(&self.v_l.abs());
        m
    }
    fn is_finite(&self) -> bool {
        finite3(&self.p)
            && finite3(&self.v)
            && self.rot.iter().all(|x| x.is_finite())
            && finite3(&self.omega)
            && finite3(&self.p_l)
            && finite3(&self.v_l)
    }
}

/// A quadrotor (thrust along R e₃, rigid-body attitude with the inner loop of
/// [`AttitudeLoop`]) carrying a load on a rope. Input: the commanded force U.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quadrotor {
    pub rope: RopeModel,
    pub attitude: AttitudeLoop,
    /// The vehicle's actual inertia (`attitude.inertia` unless set otherwise).
    inertia: Matrix3<f64>,
    inertia_inv: Matrix3<f64>,
    /// The wind on the load and the vehicle (calm unless set).
    wind: Wind,
    /// The air's drag on both bodies (none unless set).
    drag: Drag,
}

impl Quadrotor {
    pub fn new(rope: RopeModel, attitude: AttitudeLoop) -> Result<Self, ParamError> {
        rope.validate()?;
        attitude.validate()?;
        Ok(Quadrotor {
            rope,
            attitude,
            inertia: attitude.inertia,
            inertia_inv: inverse(&attitude.inertia),
            wind: Wind::default(),
            drag: Drag::NONE,
        })
    }

    /// The same quadrotor with the air's drag `drag` on both bodies, from each one's velocity.
    pub fn with_drag(mut self, drag: Drag) -> Result<Self, ParamError> {
        self.drag = drag.checked()?;
        Ok(self)
    }

    /// The plant's drag.
    pub fn drag(&self) -> Drag {
        self.drag
    }

    /// The same quadrotor in the wind `wind` (forces on the load and the vehicle, N).
    pub fn with_wind(mut self, wind: Wind) -> Result<Self, ParamError> {
        self.wind = wind.checked()?;
        Ok(self)
    }

    /// The plant's wind.
    pub fn wind(&self) -> Wind {
        self.wind
    }

    /// The same quadrotor whose actual inertia is `inertia` while the rate loop's torque still
    /// uses its model `attitude.inertia` (a mismatched inertia): J ω̇ = τ_b − ω × Jω with the
    /// true J, τ_b from the model.
    pub fn with_vehicle_inertia(mut self, inertia: Matrix3<f64>) -> Result<Self, ParamError> {
        check_inertia(&inertia)?;
        self.inertia = inertia;
        self.inertia_inv = inverse(&inertia);
        Ok(self)
    }

    /// The vehicle's actual inertia.
    pub fn vehicle_inertia(&self) -> Matrix3<f64> {
        self.inertia
    }

    /// ẋ under the commanded force u and the external forces `ext` (N; they replace the
    /// plant's wind: [`Plant::derivative`] is this with the wind at t; the drag, from x's
    /// velocities, is added to them).
    pub fn derivative_with_forces(
        &self,
        x: &QuadrotorState,
        u: &Vector3<f64>,
        ext: &ExternalForces,
    ) -> QuadrotorTangent {
        let force = self.thrust_force(x, u);
        let bodies = x.bodies();
        let ext = self.drag.added_to(ext, &bodies.v_l, &bodies.v);
        let (a, a_l) = self.rope.accelerations_under(&bodies, &force, &ext, x.taut);
        let n = u.norm();
        let b3_star = if n > 0.0 {
            u / n
        } else {
            x.rot.column(2).into_owned()
        };
        let w_star = self.attitude.desired_rate(&x.rot, &b3_star);
        let tau = self.attitude.torque(&x.omega, &w_star);
        let dw = rigid_body(&self.inertia, &self.inertia_inv, &x.omega, &tau);
        x.tangent(&a, &a_l, &dw)
    }

    /// The rope's equivalent vehicle force at x under u and `ext` (and the drag at x).
    fn equivalent(
        &self,
        x: &QuadrotorState,
        u: &Vector3<f64>,
        ext: &ExternalForces,
    ) -> Vector3<f64> {
        let bodies = x.bodies();
        let ext = self.drag.added_to(ext, &bodies.v_l, &bodies.v);
        self.rope.equivalent_force(&self.thrust_force(x, u), &ext)
    }

    /// [`Plant::event_value`] under the external forces `ext`.
    pub fn event_value_with_forces(
        &self,
        x: &QuadrotorState,
        u: &Vector3<f64>,
        ext: &ExternalForces,
    ) -> Option<f64> {
        Some(x.event_value(&self.rope, &self.equivalent(x, u, ext)))
    }

    /// [`Plant::apply_event`] under the external forces `ext`.
    pub fn apply_event_with_forces(
        &self,
        t: f64,
        x: &mut QuadrotorState,
        u: &Vector3<f64>,
        ext: &ExternalForces,
        log: &mut Vec<Event>,
    ) {
        let force = self.equivalent(x, u, ext);
        x.rope_event(&self.rope, t, &force, log);
    }

    /// [`Plant::tension`] under the external forces `ext`.
    pub fn tension_with_forces(
        &self,
        x: &QuadrotorState,
        u: &Vector3<f64>,
        ext: &ExternalForces,
    ) -> Option<f64> {
        Some(x.tension(&self.rope, &self.equivalent(x, u, ext)))
    }

    /// The force the rotors actually apply: T R e₃ with T = Uᵀ(R e₃) clipped.
    pub fn thrust_force(&self, x: &QuadrotorState, u: &Vector3<f64>) -> Vector3<f64> {
        x.rot.column(2).into_owned() * self.attitude.thrust(&x.rot, u)
    }

    /// The controller's load state (r_l = (p − p_l)/‖p − p_l‖, ω_l = r_l × (ṗ − ṗ_l)/L).
    pub fn load_state(&self, x: &QuadrotorState) -> load::State {
        self.rope.load_state(&x.bodies())
    }
}

impl Plant for Quadrotor {
    type State = QuadrotorState;
    type Input = Vector3<f64>;
    const HAS_EVENTS: bool = true;

    fn derivative(&self, t: f64, x: &QuadrotorState, u: &Vector3<f64>) -> QuadrotorTangent {
        self.derivative_with_forces(x, u, &self.wind.at(t))
    }

    fn project(&self, x: &mut QuadrotorState) -> Drift {
        x.project(&self.rope)
    }

    /// Under the steady wind (no time); the driver calls [`Plant::event_value_at`].
    fn event_value(&self, x: &QuadrotorState, u: &Vector3<f64>) -> Option<f64> {
        self.event_value_with_forces(x, u, &self.wind.steady())
    }

    fn event_value_at(&self, t: f64, x: &QuadrotorState, u: &Vector3<f64>) -> Option<f64> {
        self.event_value_with_forces(x, u, &self.wind.at(t))
    }

    fn apply_event(&self, t: f64, x: &mut QuadrotorState, u: &Vector3<f64>, log: &mut Vec<Event>) {
        self.apply_event_with_forces(t, x, u, &self.wind.at(t), log);
    }

    /// Under the steady wind (no time); the driver calls [`Plant::tension_at`].
    fn tension(&self, x: &QuadrotorState, u: &Vector3<f64>) -> Option<f64> {
        self.tension_with_forces(x, u, &self.wind.steady())
    }

    fn tension_at(&self, t: f64, x: &QuadrotorState, u: &Vector3<f64>) -> Option<f64> {
        self.tension_with_forces(x, u, &self.wind.at(t))
    }

    fn rope_taut(&self, x: &QuadrotorState) -> Option<bool> {
        Some(x.taut)
    }
}

// ---------------------------------------------------------------------------------------------
// Quadrotor without a load, body rates tracked by a rate loop
// ---------------------------------------------------------------------------------------------

/// Tangent: (ṗ, v̇, ω (rotation), ω̇).
pub type RateQuadTangent = SVector<f64, 12>;

/// State of the rate-controlled quadrotor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateQuadState {
    pub p: Vector3<f64>,
    pub v: Vector3<f64>,
    pub rot: Matrix3<f64>,
    /// Body rate ω (a state here, an input of the kinematic model of §2.3).
    pub omega: Vector3<f64>,
}

impl RateQuadState {
    /// The state the quad3d controller sees.
    pub fn kinematic(&self) -> quad3d::State {
        quad3d::State {
            p: self.p,
            v: self.v,
            rot: self.rot,
        }
    }
}

impl OdeState for RateQuadState {
    type Tangent = RateQuadTangent;
    fn retract(&self, d: &RateQuadTangent) -> Self {
        RateQuadState {
            p: self.p + d.fixed_rows::<3>(0),
            v: self.v + d.fixed_rows::<3>(3),
            rot: self.rot * so3::exp(&d.fixed_rows::<3>(6).into_owned()),
            omega: self.omega + d.fixed_rows::<3>(9),
        }
    }
    fn dexp_inv(&self, d: &RateQuadTangent, v: RateQuadTangent) -> RateQuadTangent {
        let mut out = v;
        let w = so3::right_jacobian_inv(
            &d.fixed_rows::<3>(6).into_owned(),
            &v.fixed_rows::<3>(6).into_owned(),
        );
        out.fixed_rows_mut::<3>(6).copy_from(&w);
        out
    }
    fn magnitudes(&self) -> RateQuadTangent {
        let mut m = RateQuadTangent::repeat(1.0);
        m.fixed_rows_mut::<3>(0).copy_from(&self.p.abs());
        m.fixed_rows_mut::<3>(3).copy_from(&self.v.abs());
        m.fixed_rows_mut::<3>(9).copy_from(&self.omega.abs());
        m
    }
    fn is_finite(&self) -> bool {
        finite3(&self.p)
            && finite3(&self.v)
            && self.rot.iter().all(|x| x.is_finite())
            && finite3(&self.omega)
    }
}

/// A quadrotor of mass m with rigid-body attitude dynamics whose rate loop
/// (τ_b = J k_rate (ω_cmd − ω) + ω × Jω) tracks the body rates of the quad3d controller;
/// thrust T (per unit mass, as in §2.3) along R e₃. Input: [`super::nominal::Quad3dInput`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateQuad {
    pub g: f64,
    pub attitude: AttitudeLoop,
    inertia_inv: Matrix3<f64>,
}

impl RateQuad {
    pub fn new(g: f64, attitude: AttitudeLoop) -> Result<Self, ParamError> {
        validate::finite_param("g", g)?;
        attitude.validate()?;
        Ok(RateQuad {
            g,
            attitude,
            inertia_inv: inverse(&attitude.inertia),
        })
    }
}

impl Plant for RateQuad {
    type State = RateQuadState;
    type Input = super::nominal::Quad3dInput;

    fn derivative(&self, _t: f64, x: &RateQuadState, u: &Self::Input) -> RateQuadTangent {
        let thrust = u.thrust.clamp(0.0, self.attitude.max_thrust);
        let a = x.rot.column(2).into_owned() * thrust - e3() * self.g;
        let tau = self.attitude.torque(&x.omega, &u.omega);
        let dw = self
            .attitude
            .angular_acceleration(&self.inertia_inv, &x.omega, &tau);
        let mut d = RateQuadTangent::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&x.v);
        d.fixed_rows_mut::<3>(3).copy_from(&a);
        d.fixed_rows_mut::<3>(6).copy_from(&x.omega);
        d.fixed_rows_mut::<3>(9).copy_from(&dw);
        d
    }

    fn project(&self, x: &mut RateQuadState) -> Drift {
        let before = x.rot;
        let so3 = so3::reorthonormalise(&mut x.rot);
        Drift {
            so3,
            projection: (x.rot - before).amax(),
            ..Drift::default()
        }
    }
}
