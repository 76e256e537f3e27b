//! The typed controllers of `slung-runtime`: each function builds the controller from its
//! parameters (the first bad one is named: `SLUNG_STATUS_INVALID_PARAMS`), checks the state and
//! the reference and computes the command (or says why there is none:
//! `SLUNG_STATUS_CONTROL_FAILED`), with the runtime's own error messages. The structs mirror
//! the runtime's `Params`, `State` and `Command` of each system, matrices row-major.

use crate::{fail, null, Status};
use nalgebra::{Matrix3, SVector, Vector2, Vector3};
use slung_generated::{Law, Shaping};
use slung_runtime::{
    load, load_quadrotor, quad2d, quad3d, ControlError, Estimates as RtEstimates, Observer,
    ParamError, PositionLaw,
};

/// The position law of the typed controllers: `SLUNG_LAW_LINEAR` reads k1, k2 (4 k1 > k2²),
/// `SLUNG_LAW_BOUNDED` reads k and the shaping set; the other laws of the derivations have
/// generated chains (`slung_<system>_eval`) but no typed controller.
pub(crate) fn position_law(
    law: Law,
    k1: f64,
    k2: f64,
    k: f64,
    shaping: Shaping,
) -> Result<PositionLaw, Status> {
    match law {
        Law::Linear => Ok(PositionLaw::Linear { k1, k2 }),
        Law::Bounded => Ok(PositionLaw::Bounded { k, shaping }),
        other => Err(fail(
            Status::InvalidParams,
            format!(
                "invalid parameter `law` = {other}: the typed controllers take `{}` or `{}`",
                Law::Linear,
                Law::Bounded
            ),
        )),
    }
}

pub(crate) fn params_failed(e: ParamError) -> Status {
    fail(Status::InvalidParams, e.to_string())
}

pub(crate) fn control_failed(e: ControlError) -> Status {
    fail(Status::ControlFailed, e.to_string())
}

pub(crate) fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::from(*a)
}

pub(crate) fn a3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn a2(v: &Vector2<f64>) -> [f64; 2] {
    [v.x, v.y]
}

/// R from its nine entries, row-major.
pub(crate) fn matrix(r: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(r)
}

/// The reference jet of `N` rows of `D` numbers at `reference`, or None for NULL.
///
/// # Safety
/// `reference` must be NULL or point to `N` rows of `D` doubles.
pub(crate) unsafe fn jet<const D: usize, const N: usize>(
    reference: *const [f64; D],
) -> Option<[SVector<f64, D>; N]> {
    // SAFETY: the caller guarantees N rows at a non-null `reference`.
    let rows = unsafe { reference.cast::<[[f64; D]; N]>().as_ref() }?;
    Some(core::array::from_fn(|k| SVector::from(rows[k])))
}

/// The observers' states z_d, z_a (zero at the start; advance them with
/// `z += period * z_dot` after each command, as `slung_runtime::AdaptiveController` does).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Estimates {
    pub z_d: [f64; 3],
    pub z_a: [f64; 3],
}

impl Estimates {
    /// NULL is zero.
    fn runtime(e: Option<&Estimates>) -> RtEstimates {
        e.map_or(RtEstimates::ZERO, |e| RtEstimates {
            z_d: v3(&e.z_d),
            z_a: v3(&e.z_a),
        })
    }
}

// ---------------------------------------------------------------------------------------------
// load

/// The load controller's parameters (thesis Chapter 5; names as in the thesis, `rope_length`
/// is L). An observer gain `k_d`, `k_a` at 0 turns its estimate off, and its bound `d_max`,
/// `a_max` is then ignored: a zeroed struct (`= {0}`) with the physical parameters and the law
/// filled in is the thesis's chain. A bound with a gain > 0 must be > 0.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadControlParams {
    pub g: f64,
    pub m: f64,
    pub m_l: f64,
    pub rope_length: f64,
    pub k_r: f64,
    pub w_r: f64,
    pub k_w: f64,
    pub w_w: f64,
    pub law: Law,
    pub k1: f64,
    pub k2: f64,
    pub k: f64,
    pub shaping: Shaping,
    pub k_d: f64,
    pub d_max: f64,
    pub k_a: f64,
    pub a_max: f64,
}

/// The state of (5.3): the load's position and velocity, the unit rope direction (load →
/// vehicle) and the rope's angular velocity ⊥ r_l; world frame, z up.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadControlState {
    pub p_l: [f64; 3],
    pub v_l: [f64; 3],
    pub r_l: [f64; 3],
    pub omega_l: [f64; 3],
}

/// The load controller's command with every intermediate of the chain and what the
/// observers give.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadControlCommand {
    /// U = U⊥ + U∥, the force on the vehicle (N).
    pub vehicle_force: [f64; 3],
    /// τ (5.6).
    pub tau: [f64; 3],
    /// T_l = U_lᵀ r_l (per unit load mass).
    pub tension: f64,
    /// 1 when T_l ≤ 0: the rope would go slack (§5.4).
    pub slack: i32,
    pub r_star: [f64; 3],
    /// U_l and its first two derivatives.
    pub force_l: [f64; 3],
    pub force_l_dot: [f64; 3],
    pub force_l_ddot: [f64; 3],
    pub r_star_dot: [f64; 3],
    pub r_star_ddot: [f64; 3],
    pub omega_star: [f64; 3],
    pub omega_star_dot: [f64; 3],
    /// V (5.5), V̇ from the generator and V̇ in closed form.
    pub lyapunov: f64,
    pub lyapunov_dot: f64,
    pub lyapunov_dot_formula: f64,
    /// d̂, â and the observers' rates ż_d, ż_a.
    pub d_hat: [f64; 3],
    pub a_hat: [f64; 3],
    pub z_d_dot: [f64; 3],
    pub z_a_dot: [f64; 3],
}

impl LoadControlParams {
    fn runtime(&self) -> Result<load::Params, Status> {
        Ok(load::Params {
            g: self.g,
            m: self.m,
            m_l: self.m_l,
            rope_length: self.rope_length,
            k_r: self.k_r,
            w_r: self.w_r,
            k_w: self.k_w,
            w_w: self.w_w,
            law: position_law(self.law, self.k1, self.k2, self.k, self.shaping)?,
            observer: Observer {
                k_d: self.k_d,
                d_max: self.d_max,
                k_a: self.k_a,
                a_max: self.a_max,
            },
        })
    }
}

/// The load controller's command for a state, the observers' states (NULL: zero) and the
/// reference jet p*, ṗ*, p̈*, p⃛*, p⁗* (`reference[k][i]`, component i of the k-th derivative).
///
/// # Safety
/// `params`, `state`, `reference` and `out` must be NULL or point to valid values of their
/// types (`reference` to 5 × 3 doubles); `estimates` may be NULL.
#[no_mangle]
pub unsafe extern "C" fn slung_load_control(
    params: *const LoadControlParams,
    state: *const LoadControlState,
    estimates: *const Estimates,
    reference: *const [f64; 3],
    out: *mut LoadControlCommand,
) -> Status {
    // SAFETY: the caller guarantees each non-null pointer points to a valid value of its type.
    let (params, state, estimates, jet, out) = unsafe {
        (
            params.as_ref(),
            state.as_ref(),
            estimates.as_ref(),
            jet::<3, { load::JET_LEN }>(reference),
            out.as_mut(),
        )
    };
    let (Some(params), Some(state), Some(jet), Some(out)) = (params, state, jet, out) else {
        return null("slung_load_control");
    };
    let params = match params.runtime() {
        Ok(p) => p,
        Err(status) => return status,
    };
    let controller = match load::Controller::new(params) {
        Ok(c) => c,
        Err(e) => return params_failed(e),
    };
    let s = load::State {
        p_l: v3(&state.p_l),
        v_l: v3(&state.v_l),
        r_l: v3(&state.r_l),
        omega_l: v3(&state.omega_l),
    };
    let z = Estimates::runtime(estimates);
    match controller.control_with(&s, &z, &load::Reference { jet }) {
        Ok(c) => {
            *out = LoadControlCommand {
                vehicle_force: a3(&c.vehicle_force),
                tau: a3(&c.tau),
                tension: c.tension,
                slack: i32::from(c.slack),
                r_star: a3(&c.r_star),
                force_l: a3(&c.force_l),
                force_l_dot: a3(&c.force_l_dot),
                force_l_ddot: a3(&c.force_l_ddot),
                r_star_dot: a3(&c.r_star_dot),
                r_star_ddot: a3(&c.r_star_ddot),
                omega_star: a3(&c.omega_star),
                omega_star_dot: a3(&c.omega_star_dot),
                lyapunov: c.lyapunov,
                lyapunov_dot: c.lyapunov_dot,
                lyapunov_dot_formula: c.lyapunov_dot_formula,
                d_hat: a3(&c.estimate.d_hat),
                a_hat: a3(&c.estimate.a_hat),
                z_d_dot: a3(&c.estimate.rate.z_d),
                z_a_dot: a3(&c.estimate.rate.z_a),
            };
            Status::Ok
        }
        Err(e) => control_failed(e),
    }
}

// ---------------------------------------------------------------------------------------------
// load_quadrotor

/// The load below an ordinary quadrotor (`docs/load_quadrotor.md`): the load's parameters, the
/// thrust direction's gain k_b and weight w_b, the heading gain k_yaw (1/s) and heading yaw
/// (rad), the rate loop's gain k_omega and weight w_omega (torque interface), the principal
/// moments of inertia J₁, J₂, J₃ (kg m², body frame), the law and the observers (as in
/// `SlungLoadControlParams`: a gain at 0 turns its estimate off and its bound is ignored).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadQuadrotorControlParams {
    pub g: f64,
    pub m: f64,
    pub m_l: f64,
    pub rope_length: f64,
    pub k_r: f64,
    pub w_r: f64,
    pub k_w: f64,
    pub w_w: f64,
    pub k_b: f64,
    pub w_b: f64,
    pub k_yaw: f64,
    pub yaw: f64,
    pub k_omega: f64,
    pub w_omega: f64,
    pub inertia: [f64; 3],
    pub law: Law,
    pub k1: f64,
    pub k2: f64,
    pub k: f64,
    pub shaping: Shaping,
    pub k_d: f64,
    pub d_max: f64,
    pub k_a: f64,
    pub a_max: f64,
}

/// The load's state (5.3) and the vehicle's attitude R (body → world, row-major) and body
/// rate Ω (rad/s, body frame; the rates interface's command does not depend on it).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadQuadrotorControlState {
    pub p_l: [f64; 3],
    pub v_l: [f64; 3],
    pub r_l: [f64; 3],
    pub omega_l: [f64; 3],
    pub rot: [f64; 9],
    pub omega: [f64; 3],
}

/// Thrust with body rates and torque, and what they come from.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadQuadrotorControlCommand {
    /// f = U*·b₃ (N).
    pub thrust: f64,
    /// Ω* = Rᵀω* (rad/s, body frame; rates interface).
    pub body_rates: [f64; 3],
    /// M = J Rᵀω̇_des + Ω × JΩ (N m, body frame; torque interface).
    pub torque: [f64; 3],
    /// U*, the force the load chain asks of a fully actuated vehicle (§5.3).
    pub force_star: [f64; 3],
    /// U_l (5.3).
    pub force_l: [f64; 3],
    /// T_l* = U_l·r_l (per unit load mass).
    pub tension: f64,
    /// 1 when T_l* ≤ 0: the rope would go slack (§5.4).
    pub slack: i32,
    /// V, V̇ and V̇ in closed form of the rates interface.
    pub lyapunov: f64,
    pub lyapunov_dot: f64,
    pub lyapunov_dot_formula: f64,
    /// V₃, V̇₃ and V̇₃ in closed form of the torque interface.
    pub lyapunov_torque: f64,
    pub lyapunov_torque_dot: f64,
    pub lyapunov_torque_dot_formula: f64,
    /// d̂, â and the observers' rates ż_d, ż_a.
    pub d_hat: [f64; 3],
    pub a_hat: [f64; 3],
    pub z_d_dot: [f64; 3],
    pub z_a_dot: [f64; 3],
}

/// What the vehicle is commanded with besides the thrust (`slung_runtime`'s
/// `load_quadrotor::Interface`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoadQuadrotorInterface {
    /// Body rates Ω* for the vehicle's rate loop.
    Rates = 0,
    /// Body torque M.
    Torque = 1,
}

impl LoadQuadrotorInterface {
    fn runtime(self) -> load_quadrotor::Interface {
        match self {
            LoadQuadrotorInterface::Rates => load_quadrotor::Interface::Rates,
            LoadQuadrotorInterface::Torque => load_quadrotor::Interface::Torque,
        }
    }
}

/// The command of one interface alone, through its generated command group (a fraction of
/// `slung_load_quadrotor_control`'s work), with what the observers give.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadQuadrotorFlightCommand {
    pub interface: LoadQuadrotorInterface,
    /// f (N).
    pub thrust: f64,
    /// Ω* (rad/s, body frame) on `SLUNG_LOAD_QUADROTOR_INTERFACE_RATES`, M (N m, body frame)
    /// on `SLUNG_LOAD_QUADROTOR_INTERFACE_TORQUE`.
    pub vector: [f64; 3],
    pub d_hat: [f64; 3],
    pub a_hat: [f64; 3],
    pub z_d_dot: [f64; 3],
    pub z_a_dot: [f64; 3],
}

impl LoadQuadrotorControlParams {
    fn runtime(&self) -> Result<load_quadrotor::Params, Status> {
        Ok(load_quadrotor::Params {
            g: self.g,
            m: self.m,
            m_l: self.m_l,
            rope_length: self.rope_length,
            k_r: self.k_r,
            w_r: self.w_r,
            k_w: self.k_w,
            w_w: self.w_w,
            k_b: self.k_b,
            w_b: self.w_b,
            k_yaw: self.k_yaw,
            yaw: self.yaw,
            k_omega: self.k_omega,
            w_omega: self.w_omega,
            inertia: self.inertia,
            law: position_law(self.law, self.k1, self.k2, self.k, self.shaping)?,
            observer: Observer {
                k_d: self.k_d,
                d_max: self.d_max,
                k_a: self.k_a,
                a_max: self.a_max,
            },
        })
    }

    fn controller(&self) -> Result<load_quadrotor::Controller, Status> {
        load_quadrotor::Controller::new(self.runtime()?).map_err(params_failed)
    }
}

impl LoadQuadrotorControlState {
    fn runtime(&self) -> load_quadrotor::State {
        load_quadrotor::State {
            p_l: v3(&self.p_l),
            v_l: v3(&self.v_l),
            r_l: v3(&self.r_l),
            omega_l: v3(&self.omega_l),
            rot: matrix(&self.rot),
            omega: v3(&self.omega),
        }
    }
}

/// The command of both interfaces with every diagnostic, for a state, the observers' states
/// (NULL: zero) and the reference jet p* … p*⁽⁶⁾ (`reference[k][i]`, 7 × 3 doubles).
///
/// # Safety
/// `params`, `state`, `reference` and `out` must be NULL or point to valid values of their
/// types (`reference` to 7 × 3 doubles); `estimates` may be NULL.
#[no_mangle]
pub unsafe extern "C" fn slung_load_quadrotor_control(
    params: *const LoadQuadrotorControlParams,
    state: *const LoadQuadrotorControlState,
    estimates: *const Estimates,
    reference: *const [f64; 3],
    out: *mut LoadQuadrotorControlCommand,
) -> Status {
    // SAFETY: the caller guarantees each non-null pointer points to a valid value of its type.
    let (params, state, estimates, jet, out) = unsafe {
        (
            params.as_ref(),
            state.as_ref(),
            estimates.as_ref(),
            jet::<3, { load_quadrotor::JET_LEN }>(reference),
            out.as_mut(),
        )
    };
    let (Some(params), Some(state), Some(jet), Some(out)) = (params, state, jet, out) else {
        return null("slung_load_quadrotor_control");
    };
    let controller = match params.controller() {
        Ok(c) => c,
        Err(status) => return status,
    };
    let z = Estimates::runtime(estimates);
    let reference = load_quadrotor::Reference { jet };
    match controller.control_with(&state.runtime(), &z, &reference) {
        Ok(c) => {
            *out = LoadQuadrotorControlCommand {
                thrust: c.thrust,
                body_rates: a3(&c.body_rates),
                torque: a3(&c.torque),
                force_star: a3(&c.force_star),
                force_l: a3(&c.force_l),
                tension: c.tension,
                slack: i32::from(c.slack),
                lyapunov: c.lyapunov,
                lyapunov_dot: c.lyapunov_dot,
                lyapunov_dot_formula: c.lyapunov_dot_formula,
                lyapunov_torque: c.lyapunov_torque,
                lyapunov_torque_dot: c.lyapunov_torque_dot,
                lyapunov_torque_dot_formula: c.lyapunov_torque_dot_formula,
                d_hat: a3(&c.estimate.d_hat),
                a_hat: a3(&c.estimate.a_hat),
                z_d_dot: a3(&c.estimate.rate.z_d),
                z_a_dot: a3(&c.estimate.rate.z_a),
            };
            Status::Ok
        }
        Err(e) => control_failed(e),
    }
}

/// The command of one interface (what a flight sends), as `slung_load_quadrotor_control` but
/// through the interface's generated command group.
///
/// # Safety
/// As `slung_load_quadrotor_control`; `interface` must be one of its enumerators.
#[no_mangle]
pub unsafe extern "C" fn slung_load_quadrotor_command(
    params: *const LoadQuadrotorControlParams,
    interface: LoadQuadrotorInterface,
    state: *const LoadQuadrotorControlState,
    estimates: *const Estimates,
    reference: *const [f64; 3],
    out: *mut LoadQuadrotorFlightCommand,
) -> Status {
    // SAFETY: the caller guarantees each non-null pointer points to a valid value of its type.
    let (params, state, estimates, jet, out) = unsafe {
        (
            params.as_ref(),
            state.as_ref(),
            estimates.as_ref(),
            jet::<3, { load_quadrotor::JET_LEN }>(reference),
            out.as_mut(),
        )
    };
    let (Some(params), Some(state), Some(jet), Some(out)) = (params, state, jet, out) else {
        return null("slung_load_quadrotor_command");
    };
    let controller = match params.controller() {
        Ok(c) => c,
        Err(status) => return status,
    };
    let z = Estimates::runtime(estimates);
    let reference = load_quadrotor::Reference { jet };
    match controller.command_with(interface.runtime(), &state.runtime(), &z, &reference) {
        Ok((c, e)) => {
            let vector = match c {
                load_quadrotor::FlightCommand::Rates { body_rates, .. } => body_rates,
                load_quadrotor::FlightCommand::Torque { torque, .. } => torque,
            };
            *out = LoadQuadrotorFlightCommand {
                interface,
                thrust: c.thrust(),
                vector: a3(&vector),
                d_hat: a3(&e.d_hat),
                a_hat: a3(&e.a_hat),
                z_d_dot: a3(&e.rate.z_d),
                z_a_dot: a3(&e.rate.z_a),
            };
            Status::Ok
        }
        Err(e) => control_failed(e),
    }
}

// ---------------------------------------------------------------------------------------------
// quad2d

/// The planar quadcopter controller's parameters (thesis Proposition 2.1): g, the attitude
/// gain k_r of (2.8), the weight w, the law.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad2dControlParams {
    pub g: f64,
    pub k_r: f64,
    pub w: f64,
    pub law: Law,
    pub k1: f64,
    pub k2: f64,
    pub k: f64,
    pub shaping: Shaping,
}

/// Position, velocity and the angle θ from b₂ to the thrust direction r = (−sin θ, cos θ).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad2dControlState {
    pub p: [f64; 2],
    pub v: [f64; 2],
    pub theta: f64,
}

/// Thrust and rate with every intermediate.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Quad2dControlCommand {
    /// T = rᵀU.
    pub thrust: f64,
    /// ω = θ̇ (2.8).
    pub omega: f64,
    /// U (2.7).
    pub force: [f64; 2],
    pub force_dot: [f64; 2],
    pub r_star: [f64; 2],
    pub r_star_dot: [f64; 2],
    pub lyapunov: f64,
    pub lyapunov_dot: f64,
    pub lyapunov_dot_formula: f64,
}

/// The planar quadcopter's command for a state and the reference jet p*, ṗ*, p̈*, p⃛*
/// (`reference[k][i]`, 4 × 2 doubles).
///
/// # Safety
/// Each pointer must be NULL or point to a valid value of its type (`reference` to 4 × 2
/// doubles).
#[no_mangle]
pub unsafe extern "C" fn slung_quad2d_control(
    params: *const Quad2dControlParams,
    state: *const Quad2dControlState,
    reference: *const [f64; 2],
    out: *mut Quad2dControlCommand,
) -> Status {
    // SAFETY: the caller guarantees each non-null pointer points to a valid value of its type.
    let (params, state, jet, out) = unsafe {
        (
            params.as_ref(),
            state.as_ref(),
            jet::<2, { quad2d::JET_LEN }>(reference),
            out.as_mut(),
        )
    };
    let (Some(p), Some(state), Some(jet), Some(out)) = (params, state, jet, out) else {
        return null("slung_quad2d_control");
    };
    let law = match position_law(p.law, p.k1, p.k2, p.k, p.shaping) {
        Ok(l) => l,
        Err(status) => return status,
    };
    let params = quad2d::Params {
        g: p.g,
        k_r: p.k_r,
        w: p.w,
        law,
    };
    let controller = match quad2d::Controller::new(params) {
        Ok(c) => c,
        Err(e) => return params_failed(e),
    };
    let s = quad2d::State {
        p: Vector2::from(state.p),
        v: Vector2::from(state.v),
        theta: state.theta,
    };
    match controller.control(&s, &quad2d::Reference { jet }) {
        Ok(c) => {
            *out = Quad2dControlCommand {
                thrust: c.thrust,
                omega: c.omega,
                force: a2(&c.force),
                force_dot: a2(&c.force_dot),
                r_star: a2(&c.r_star),
                r_star_dot: a2(&c.r_star_dot),
                lyapunov: c.lyapunov,
                lyapunov_dot: c.lyapunov_dot,
                lyapunov_dot_formula: c.lyapunov_dot_formula,
            };
            Status::Ok
        }
        Err(e) => control_failed(e),
    }
}

// ---------------------------------------------------------------------------------------------
// quad3d

/// The quadcopter controller's parameters (thesis Proposition 2.2): g, the attitude gain k_r
/// of (2.16), the weight w, the free rate `yaw_rate` about the thrust axis, the law.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad3dControlParams {
    pub g: f64,
    pub k_r: f64,
    pub w: f64,
    pub yaw_rate: f64,
    pub law: Law,
    pub k1: f64,
    pub k2: f64,
    pub k: f64,
    pub shaping: Shaping,
}

/// Position, velocity and attitude R (body → world, row-major).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad3dControlState {
    pub p: [f64; 3],
    pub v: [f64; 3],
    pub rot: [f64; 9],
}

/// Thrust and body rates with every intermediate.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Quad3dControlCommand {
    /// T = rᵀU.
    pub thrust: f64,
    /// Body-frame angular velocity (2.16).
    pub omega: [f64; 3],
    /// U (2.15).
    pub force: [f64; 3],
    pub force_dot: [f64; 3],
    pub r_star: [f64; 3],
    pub r_star_dot: [f64; 3],
    pub lyapunov: f64,
    pub lyapunov_dot: f64,
    pub lyapunov_dot_formula: f64,
}

/// The quadcopter's command for a state and the reference jet p*, ṗ*, p̈*, p⃛*
/// (`reference[k][i]`, 4 × 3 doubles).
///
/// # Safety
/// Each pointer must be NULL or point to a valid value of its type (`reference` to 4 × 3
/// doubles).
#[no_mangle]
pub unsafe extern "C" fn slung_quad3d_control(
    params: *const Quad3dControlParams,
    state: *const Quad3dControlState,
    reference: *const [f64; 3],
    out: *mut Quad3dControlCommand,
) -> Status {
    // SAFETY: the caller guarantees each non-null pointer points to a valid value of its type.
    let (params, state, jet, out) = unsafe {
        (
            params.as_ref(),
            state.as_ref(),
            jet::<3, { quad3d::JET_LEN }>(reference),
            out.as_mut(),
        )
    };
    let (Some(p), Some(state), Some(jet), Some(out)) = (params, state, jet, out) else {
        return null("slung_quad3d_control");
    };
    let law = match position_law(p.law, p.k1, p.k2, p.k, p.shaping) {
        Ok(l) => l,
        Err(status) => return status,
    };
    let params = quad3d::Params {
        g: p.g,
        k_r: p.k_r,
        w: p.w,
        yaw_rate: p.yaw_rate,
        law,
    };
    let controller = match quad3d::Controller::new(params) {
        Ok(c) => c,
        Err(e) => return params_failed(e),
    };
    let s = quad3d::State {
        p: v3(&state.p),
        v: v3(&state.v),
        rot: matrix(&state.rot),
    };
    match controller.control(&s, &quad3d::Reference { jet }) {
        Ok(c) => {
            *out = Quad3dControlCommand {
                thrust: c.thrust,
                omega: a3(&c.omega),
                force: a3(&c.force),
                force_dot: a3(&c.force_dot),
                r_star: a3(&c.r_star),
                r_star_dot: a3(&c.r_star_dot),
                lyapunov: c.lyapunov,
                lyapunov_dot: c.lyapunov_dot,
                lyapunov_dot_formula: c.lyapunov_dot_formula,
            };
            Status::Ok
        }
        Err(e) => control_failed(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The C enum mirrors the runtime's interfaces: one added there fails this until
    /// `LoadQuadrotorInterface` has it too.
    #[test]
    fn the_c_interface_enum_is_every_runtime_interface() {
        let c = [
            LoadQuadrotorInterface::Rates,
            LoadQuadrotorInterface::Torque,
        ];
        assert_eq!(c.map(|i| i.runtime()), load_quadrotor::Interface::ALL);
        for (k, i) in c.into_iter().enumerate() {
            assert_eq!(i as usize, k);
        }
    }

    /// Every law the derivations define either gives a typed law or is refused by name.
    #[test]
    fn every_law_gives_a_position_law_or_an_error_naming_it() {
        for law in Law::ALL {
            match position_law(law, 1.0, 1.0, 1.0, Shaping::ALL[0]) {
                Ok(p) => assert_eq!(p.law(), law),
                Err(status) => {
                    assert_eq!(status, Status::InvalidParams);
                    let mut buf = [0 as std::ffi::c_char; 256];
                    // SAFETY: 256 writable bytes.
                    unsafe { crate::slung_last_error(buf.as_mut_ptr(), buf.len()) };
                    // SAFETY: slung_last_error NUL-terminates.
                    let m = unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) };
                    let m = m.to_str().unwrap_or_default();
                    assert!(m.contains(&format!("`law` = {law}")), "{m}");
                }
            }
        }
    }
}
