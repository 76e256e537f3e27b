//! One load on N ropes below N vehicles (`load_team`, N = 2, 3, 4; `docs/load_team.md`),
//! behind this crate's `team` feature and, in the header, `#if defined(SLUNG_TEAM)`: define it
//! when compiling against a library built with `--features team`.
//!
//! - The typed controllers of `slung_runtime::load_team`: `slung_load_team_n2_command`,
//!   `…_n3_command`, `…_n4_command` (one interface per call, through its generated command
//!   group, with the runtime's checks and messages). Their structs are generic over N in Rust
//!   and one struct per N in C (`SlungLoadTeamControlParams3`, …), arrays sized N.
//! - The generated chains of `load_team_n2`, `_n3`, `_n4` over the generated types, as for
//!   the other systems (`generated`): `slung_load_team_nK_find_instance`, `…_p_star_rows`,
//!   `…_eval` (every output, the V̇ identities among them), `…_eval_force_command`,
//!   `…_eval_rates_command`, `…_eval_torque_command`, and N = 3's `_f32` twin of the rates
//!   command (the member the derivation gives one).

use crate::generated::{evaluate, found};
use crate::typed::{a3, control_failed, jet, matrix, params_failed, position_law, v3};
use crate::{null, Status};
use slung_generated::{load_team_n2, load_team_n3, load_team_n4, Law, Shaping};
use slung_runtime::load_team::{self, n2, n3, n4, Interface, TeamController};
use slung_runtime::{Observer, ParamError, PositionLaw};

/// The parameters of a team of N vehicles (`slung_runtime::load_team::nK::Params`): per
/// vehicle its mass m, rope length L and share of the load; the internal force `spread` (N)
/// that spreads the ropes and the direction `spread_yaw` (rad) of rope 0's; the rope chain's
/// and the quadrotors' gains and J = diag(J₁, J₂, J₃) of every vehicle (as in
/// `SlungLoadQuadrotorControlParams`); the law and the observers (a gain at 0 turns its
/// estimate off and its bound is ignored).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadTeamControlParams<const N: usize> {
    pub g: f64,
    pub m: [f64; N],
    pub m_l: f64,
    pub rope_length: [f64; N],
    pub share: [f64; N],
    pub spread: f64,
    pub spread_yaw: f64,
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

/// The load's position and velocity, each rope's unit direction r_i (load → vehicle i) and
/// rate ω_i ⊥ r_i (world frame, z up), each vehicle's attitude R_i (body → world, row-major;
/// a rotation whatever the interface) and body rate Ω_i (rad/s; read by the torque interface
/// only).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadTeamControlState<const N: usize> {
    pub p_l: [f64; 3],
    pub v_l: [f64; 3],
    pub r: [[f64; 3]; N],
    pub omega: [[f64; 3]; N],
    pub rot: [[f64; 9]; N],
    pub omega_body: [[f64; 3]; N],
}

/// The observers' states: z_d of the load, z_a,i of each rope (zero at the start; advance
/// them with `z += period * z_dot` after each command).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadTeamEstimates<const N: usize> {
    pub z_d: [f64; 3],
    pub z_a: [[f64; 3]; N],
}

/// What the vehicles are commanded with (`slung_runtime::load_team::Interface`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoadTeamInterface {
    /// A force U_i per vehicle (fully actuated vehicles).
    Force = 0,
    /// Thrust f_i and body rates Ω_i* per quadrotor, for its rate loop.
    Rates = 1,
    /// Thrust f_i and body torque M_i per quadrotor.
    Torque = 2,
}

impl LoadTeamInterface {
    fn runtime(self) -> Interface {
        match self {
            LoadTeamInterface::Force => Interface::Force,
            LoadTeamInterface::Rates => Interface::Rates,
            LoadTeamInterface::Torque => Interface::Torque,
        }
    }
}

/// The command of one interface for N vehicles, and what it comes from.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadTeamCommand<const N: usize> {
    pub interface: LoadTeamInterface,
    /// f_i (N) on the rates and torque interfaces; 0 on `SLUNG_LOAD_TEAM_INTERFACE_FORCE`.
    pub thrust: [f64; N],
    /// Per vehicle: U_i (N, world frame) on `SLUNG_LOAD_TEAM_INTERFACE_FORCE`, Ω_i* (rad/s,
    /// body frame) on `…_RATES`, M_i (N m, body frame) on `…_TORQUE`.
    pub vector: [[f64; 3]; N],
    /// U_l, the load chain's force per unit load mass.
    pub force_l: [f64; 3],
    /// μ_i, the force rope i is to carry (N).
    pub cable_force: [[f64; 3]; N],
    /// U_i, the force a fully actuated vehicle i would apply (N).
    pub vehicle_force: [[f64; 3]; N],
    /// T_i* = μ_i·r_i (N), the designed tensions.
    pub tension: [f64; N],
    /// 1 where T_i* ≤ 0: rope i would go slack (reported, not an error).
    pub slack: [i32; N],
    /// d̂, â_i and the observers' rates ż_d, ż_a,i along the interface's own loop.
    pub d_hat: [f64; 3],
    pub a_hat: [[f64; 3]; N],
    pub z_d_dot: [f64; 3],
    pub z_a_dot: [[f64; 3]; N],
}

impl<const N: usize> LoadTeamControlParams<N> {
    fn law(&self) -> Result<PositionLaw, Status> {
        position_law(self.law, self.k1, self.k2, self.k, self.shaping)
    }

    fn observer(&self) -> Observer {
        Observer {
            k_d: self.k_d,
            d_max: self.d_max,
            k_a: self.k_a,
            a_max: self.a_max,
        }
    }
}

/// The runtime's parameters of one N from the C struct (the same fields, generic N).
macro_rules! runtime_params {
    ($module:ident, $p:expr, $law:expr) => {
        $module::Params {
            g: $p.g,
            m: $p.m,
            m_l: $p.m_l,
            rope_length: $p.rope_length,
            share: $p.share,
            spread: $p.spread,
            spread_yaw: $p.spread_yaw,
            k_r: $p.k_r,
            w_r: $p.w_r,
            k_w: $p.k_w,
            w_w: $p.w_w,
            k_b: $p.k_b,
            w_b: $p.w_b,
            k_yaw: $p.k_yaw,
            yaw: $p.yaw,
            k_omega: $p.k_omega,
            w_omega: $p.w_omega,
            inertia: $p.inertia,
            law: $law,
            observer: $p.observer(),
        }
    };
}

/// Reads the inputs, builds the controller with `controller`, computes the command of
/// `interface` and writes it.
///
/// # Safety
/// Each pointer must be NULL or point to a valid value of its type (`reference` to
/// `load_team::JET_LEN` rows of 3); `estimates` may be NULL (zero).
// The entry points' six arguments as they are, with the entry point's name and the builder of
// its N's controller.
#[allow(clippy::too_many_arguments)]
unsafe fn command<const N: usize, C: TeamController<N>>(
    function: &str,
    params: *const LoadTeamControlParams<N>,
    interface: LoadTeamInterface,
    state: *const LoadTeamControlState<N>,
    estimates: *const LoadTeamEstimates<N>,
    reference: *const [f64; 3],
    out: *mut LoadTeamCommand<N>,
    controller: impl FnOnce(&LoadTeamControlParams<N>, PositionLaw) -> Result<C, ParamError>,
) -> Status {
    // SAFETY: the caller guarantees each non-null pointer points to a valid value of its type.
    let (params, state, estimates, jet, out) = unsafe {
        (
            params.as_ref(),
            state.as_ref(),
            estimates.as_ref(),
            jet::<3, { load_team::JET_LEN }>(reference),
            out.as_mut(),
        )
    };
    let (Some(params), Some(state), Some(jet), Some(out)) = (params, state, jet, out) else {
        return null(function);
    };
    let controller = match params.law().map(|law| controller(params, law)) {
        Ok(Ok(c)) => c,
        Ok(Err(e)) => return params_failed(e),
        Err(status) => return status,
    };
    let s = load_team::State {
        p_l: v3(&state.p_l),
        v_l: v3(&state.v_l),
        r: state.r.map(|r| v3(&r)),
        omega: state.omega.map(|w| v3(&w)),
        rot: state.rot.map(|r| matrix(&r)),
        omega_body: state.omega_body.map(|w| v3(&w)),
    };
    let z = estimates.map_or(load_team::Estimates::ZERO, |e| load_team::Estimates {
        z_d: v3(&e.z_d),
        z_a: e.z_a.map(|z| v3(&z)),
    });
    let reference = load_team::Reference { jet };
    let c = match controller.command(interface.runtime(), &s, &z, &reference) {
        Ok(c) => c,
        Err(e) => return control_failed(e),
    };
    let (thrust, vector) = match c.flight {
        load_team::FlightCommand::Force { force } => ([0.0; N], force),
        load_team::FlightCommand::Rates { thrust, body_rates } => (thrust, body_rates),
        load_team::FlightCommand::Torque { thrust, torque } => (thrust, torque),
    };
    let arrays = |v: [nalgebra::Vector3<f64>; N]| v.map(|x| a3(&x));
    *out = LoadTeamCommand {
        interface,
        thrust,
        vector: arrays(vector),
        force_l: a3(&c.force_l),
        cable_force: arrays(c.cable_force),
        vehicle_force: arrays(c.vehicle_force),
        tension: c.tension,
        slack: c.slack.map(i32::from),
        d_hat: a3(&c.estimate.d_hat),
        a_hat: arrays(c.estimate.a_hat),
        z_d_dot: a3(&c.estimate.rate.z_d),
        z_a_dot: arrays(c.estimate.rate.z_a),
    };
    Status::Ok
}

/// The command of one interface of a team of 2 vehicles (`load_team::n2::Controller`), for
/// the parameters, the state, the observers' states (NULL: zero) and the reference jet p* …
/// p*⁽⁶⁾ (`reference[k][i]`, 7 × 3 doubles).
///
/// # Safety
/// `params`, `state`, `reference` and `out` must be NULL or point to valid values of their
/// types (`reference` to 7 × 3 doubles); `estimates` may be NULL; `interface` must be one of
/// its enumerators.
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n2_command(
    params: *const LoadTeamControlParams<2>,
    interface: LoadTeamInterface,
    state: *const LoadTeamControlState<2>,
    estimates: *const LoadTeamEstimates<2>,
    reference: *const [f64; 3],
    out: *mut LoadTeamCommand<2>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        command(
            "slung_load_team_n2_command",
            params,
            interface,
            state,
            estimates,
            reference,
            out,
            |p, law| n2::Controller::new(runtime_params!(n2, p, law)),
        )
    }
}

/// As `slung_load_team_n2_command`, for a team of 3 (`load_team::n3::Controller`).
///
/// # Safety
/// As `slung_load_team_n2_command`'s.
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n3_command(
    params: *const LoadTeamControlParams<3>,
    interface: LoadTeamInterface,
    state: *const LoadTeamControlState<3>,
    estimates: *const LoadTeamEstimates<3>,
    reference: *const [f64; 3],
    out: *mut LoadTeamCommand<3>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        command(
            "slung_load_team_n3_command",
            params,
            interface,
            state,
            estimates,
            reference,
            out,
            |p, law| n3::Controller::new(runtime_params!(n3, p, law)),
        )
    }
}

/// As `slung_load_team_n2_command`, for a team of 4 (`load_team::n4::Controller`).
///
/// # Safety
/// As `slung_load_team_n2_command`'s.
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n4_command(
    params: *const LoadTeamControlParams<4>,
    interface: LoadTeamInterface,
    state: *const LoadTeamControlState<4>,
    estimates: *const LoadTeamEstimates<4>,
    reference: *const [f64; 3],
    out: *mut LoadTeamCommand<4>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        command(
            "slung_load_team_n4_command",
            params,
            interface,
            state,
            estimates,
            reference,
            out,
            |p, law| n4::Controller::new(runtime_params!(n4, p, law)),
        )
    }
}

// ---------------------------------------------------------------------------------------------
// load_team_n2

/// The rows of the reference jet `p_star` that the `load_team_n2` functions read: p*, ṗ*, … up to
/// the highest derivative the outputs need (`slung_generated::load_team_n2::P_STAR_ORDER` + 1).
#[no_mangle]
pub extern "C" fn slung_load_team_n2_p_star_rows() -> usize {
    load_team_n2::P_STAR_ORDER + 1
}

/// The `load_team_n2` instance of a law and a shaping set (a law that takes none ignores it).
///
/// # Safety
/// `law` and `shaping` must be enumerators of their types; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n2_find_instance(
    law: Law,
    shaping: Shaping,
    out: *mut load_team_n2::LoadTeamN2Instance,
) -> Status {
    let i = load_team_n2::Instance::find(law, Some(shaping));
    // SAFETY: as this function's.
    unsafe {
        found(
            "slung_load_team_n2_find_instance",
            "load_team_n2",
            i,
            law,
            shaping,
            out,
        )
    }
}

/// Every output of a `load_team_n2` instance in `f64` (`slung_generated::load_team_n2::verification::eval`), for the
/// parameters, the state and the reference jet `p_star` (`slung_load_team_n2_p_star_rows()` rows of
/// 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n2_eval(
    instance: load_team_n2::LoadTeamN2Instance,
    params: *const load_team_n2::LoadTeamN2AnyParams<f64>,
    state: *const load_team_n2::LoadTeamN2State<f64>,
    p_star: *const [f64; 3],
    out: *mut load_team_n2::verification::LoadTeamN2Outputs<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_team_n2::P_STAR_ORDER + 1 }>(
            "slung_load_team_n2_eval",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_team_n2::verification::eval(instance, p, s, j),
        )
    }
}

/// The `#[command(force)]` outputs of a `load_team_n2` instance in `f64` (`slung_generated::load_team_n2::eval_force_command`), for the
/// parameters, the state and the reference jet `p_star` (`slung_load_team_n2_p_star_rows()` rows of
/// 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n2_eval_force_command(
    instance: load_team_n2::LoadTeamN2Instance,
    params: *const load_team_n2::LoadTeamN2AnyParams<f64>,
    state: *const load_team_n2::LoadTeamN2State<f64>,
    p_star: *const [f64; 3],
    out: *mut load_team_n2::LoadTeamN2ForceCommand<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_team_n2::P_STAR_ORDER + 1 }>(
            "slung_load_team_n2_eval_force_command",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_team_n2::eval_force_command(instance, p, s, j),
        )
    }
}

/// The `#[command(rates)]` outputs of a `load_team_n2` instance in `f64` (`slung_generated::load_team_n2::eval_rates_command`), for the
/// parameters, the state and the reference jet `p_star` (`slung_load_team_n2_p_star_rows()` rows of
/// 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n2_eval_rates_command(
    instance: load_team_n2::LoadTeamN2Instance,
    params: *const load_team_n2::LoadTeamN2AnyParams<f64>,
    state: *const load_team_n2::LoadTeamN2State<f64>,
    p_star: *const [f64; 3],
    out: *mut load_team_n2::LoadTeamN2RatesCommand<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_team_n2::P_STAR_ORDER + 1 }>(
            "slung_load_team_n2_eval_rates_command",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_team_n2::eval_rates_command(instance, p, s, j),
        )
    }
}

/// The `#[command(torque)]` outputs of a `load_team_n2` instance in `f64` (`slung_generated::load_team_n2::eval_torque_command`), for the
/// parameters, the state and the reference jet `p_star` (`slung_load_team_n2_p_star_rows()` rows of
/// 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n2_eval_torque_command(
    instance: load_team_n2::LoadTeamN2Instance,
    params: *const load_team_n2::LoadTeamN2AnyParams<f64>,
    state: *const load_team_n2::LoadTeamN2State<f64>,
    p_star: *const [f64; 3],
    out: *mut load_team_n2::LoadTeamN2TorqueCommand<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_team_n2::P_STAR_ORDER + 1 }>(
            "slung_load_team_n2_eval_torque_command",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_team_n2::eval_torque_command(instance, p, s, j),
        )
    }
}

// ---------------------------------------------------------------------------------------------
// load_team_n3

/// The rows of the reference jet `p_star` that the `load_team_n3` functions read: p*, ṗ*, … up to
/// the highest derivative the outputs need (`slung_generated::load_team_n3::P_STAR_ORDER` + 1).
#[no_mangle]
pub extern "C" fn slung_load_team_n3_p_star_rows() -> usize {
    load_team_n3::P_STAR_ORDER + 1
}

/// The `load_team_n3` instance of a law and a shaping set (a law that takes none ignores it).
///
/// # Safety
/// `law` and `shaping` must be enumerators of their types; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n3_find_instance(
    law: Law,
    shaping: Shaping,
    out: *mut load_team_n3::LoadTeamN3Instance,
) -> Status {
    let i = load_team_n3::Instance::find(law, Some(shaping));
    // SAFETY: as this function's.
    unsafe {
        found(
            "slung_load_team_n3_find_instance",
            "load_team_n3",
            i,
            law,
            shaping,
            out,
        )
    }
}

/// Every output of a `load_team_n3` instance in `f64` (`slung_generated::load_team_n3::verification::eval`), for the
/// parameters, the state and the reference jet `p_star` (`slung_load_team_n3_p_star_rows()` rows of
/// 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n3_eval(
    instance: load_team_n3::LoadTeamN3Instance,
    params: *const load_team_n3::LoadTeamN3AnyParams<f64>,
    state: *const load_team_n3::LoadTeamN3State<f64>,
    p_star: *const [f64; 3],
    out: *mut load_team_n3::verification::LoadTeamN3Outputs<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_team_n3::P_STAR_ORDER + 1 }>(
            "slung_load_team_n3_eval",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_team_n3::verification::eval(instance, p, s, j),
        )
    }
}

/// The `#[command(force)]` outputs of a `load_team_n3` instance in `f64` (`slung_generated::load_team_n3::eval_force_command`), for the
/// parameters, the state and the reference jet `p_star` (`slung_load_team_n3_p_star_rows()` rows of
/// 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n3_eval_force_command(
    instance: load_team_n3::LoadTeamN3Instance,
    params: *const load_team_n3::LoadTeamN3AnyParams<f64>,
    state: *const load_team_n3::LoadTeamN3State<f64>,
    p_star: *const [f64; 3],
    out: *mut load_team_n3::LoadTeamN3ForceCommand<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_team_n3::P_STAR_ORDER + 1 }>(
            "slung_load_team_n3_eval_force_command",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_team_n3::eval_force_command(instance, p, s, j),
        )
    }
}

/// The `#[command(rates)]` outputs of a `load_team_n3` instance in `f64` (`slung_generated::load_team_n3::eval_rates_command`), for the
/// parameters, the state and the reference jet `p_star` (`slung_load_team_n3_p_star_rows()` rows of
/// 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n3_eval_rates_command(
    instance: load_team_n3::LoadTeamN3Instance,
    params: *const load_team_n3::LoadTeamN3AnyParams<f64>,
    state: *const load_team_n3::LoadTeamN3State<f64>,
    p_star: *const [f64; 3],
    out: *mut load_team_n3::LoadTeamN3RatesCommand<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_team_n3::P_STAR_ORDER + 1 }>(
            "slung_load_team_n3_eval_rates_command",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_team_n3::eval_rates_command(instance, p, s, j),
        )
    }
}

/// The `#[command(rates)]` outputs of a `load_team_n3` instance in `f32` (`slung_generated::load_team_n3::eval_rates_command_f32`), for the
/// parameters, the state and the reference jet `p_star` (`slung_load_team_n3_p_star_rows()` rows of
/// 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n3_eval_rates_command_f32(
    instance: load_team_n3::LoadTeamN3Instance,
    params: *const load_team_n3::LoadTeamN3AnyParams<f32>,
    state: *const load_team_n3::LoadTeamN3State<f32>,
    p_star: *const [f32; 3],
    out: *mut load_team_n3::LoadTeamN3RatesCommand<f32>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f32, { load_team_n3::P_STAR_ORDER + 1 }>(
            "slung_load_team_n3_eval_rates_command_f32",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_team_n3::eval_rates_command_f32(instance, p, s, j),
        )
    }
}

/// The `#[command(torque)]` outputs of a `load_team_n3` instance in `f64` (`slung_generated::load_team_n3::eval_torque_command`), for the
/// parameters, the state and the reference jet `p_star` (`slung_load_team_n3_p_star_rows()` rows of
/// 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n3_eval_torque_command(
    instance: load_team_n3::LoadTeamN3Instance,
    params: *const load_team_n3::LoadTeamN3AnyParams<f64>,
    state: *const load_team_n3::LoadTeamN3State<f64>,
    p_star: *const [f64; 3],
    out: *mut load_team_n3::LoadTeamN3TorqueCommand<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_team_n3::P_STAR_ORDER + 1 }>(
            "slung_load_team_n3_eval_torque_command",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_team_n3::eval_torque_command(instance, p, s, j),
        )
    }
}

// ---------------------------------------------------------------------------------------------
// load_team_n4

/// The rows of the reference jet `p_star` that the `load_team_n4` functions read: p*, ṗ*, … up to
/// the highest derivative the outputs need (`slung_generated::load_team_n4::P_STAR_ORDER` + 1).
#[no_mangle]
pub extern "C" fn slung_load_team_n4_p_star_rows() -> usize {
    load_team_n4::P_STAR_ORDER + 1
}

/// The `load_team_n4` instance of a law and a shaping set (a law that takes none ignores it).
///
/// # Safety
/// `law` and `shaping` must be enumerators of their types; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n4_find_instance(
    law: Law,
    shaping: Shaping,
    out: *mut load_team_n4::LoadTeamN4Instance,
) -> Status {
    let i = load_team_n4::Instance::find(law, Some(shaping));
    // SAFETY: as this function's.
    unsafe {
        found(
            "slung_load_team_n4_find_instance",
            "load_team_n4",
            i,
            law,
            shaping,
            out,
        )
    }
}

/// Every output of a `load_team_n4` instance in `f64` (`slung_generated::load_team_n4::verification::eval`), for the
/// parameters, the state and the reference jet `p_star` (`slung_load_team_n4_p_star_rows()` rows of
/// 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n4_eval(
    instance: load_team_n4::LoadTeamN4Instance,
    params: *const load_team_n4::LoadTeamN4AnyParams<f64>,
    state: *const load_team_n4::LoadTeamN4State<f64>,
    p_star: *const [f64; 3],
    out: *mut load_team_n4::verification::LoadTeamN4Outputs<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_team_n4::P_STAR_ORDER + 1 }>(
            "slung_load_team_n4_eval",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_team_n4::verification::eval(instance, p, s, j),
        )
    }
}

/// The `#[command(force)]` outputs of a `load_team_n4` instance in `f64` (`slung_generated::load_team_n4::eval_force_command`), for the
/// parameters, the state and the reference jet `p_star` (`slung_load_team_n4_p_star_rows()` rows of
/// 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n4_eval_force_command(
    instance: load_team_n4::LoadTeamN4Instance,
    params: *const load_team_n4::LoadTeamN4AnyParams<f64>,
    state: *const load_team_n4::LoadTeamN4State<f64>,
    p_star: *const [f64; 3],
    out: *mut load_team_n4::LoadTeamN4ForceCommand<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_team_n4::P_STAR_ORDER + 1 }>(
            "slung_load_team_n4_eval_force_command",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_team_n4::eval_force_command(instance, p, s, j),
        )
    }
}

/// The `#[command(rates)]` outputs of a `load_team_n4` instance in `f64` (`slung_generated::load_team_n4::eval_rates_command`), for the
/// parameters, the state and the reference jet `p_star` (`slung_load_team_n4_p_star_rows()` rows of
/// 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n4_eval_rates_command(
    instance: load_team_n4::LoadTeamN4Instance,
    params: *const load_team_n4::LoadTeamN4AnyParams<f64>,
    state: *const load_team_n4::LoadTeamN4State<f64>,
    p_star: *const [f64; 3],
    out: *mut load_team_n4::LoadTeamN4RatesCommand<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_team_n4::P_STAR_ORDER + 1 }>(
            "slung_load_team_n4_eval_rates_command",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_team_n4::eval_rates_command(instance, p, s, j),
        )
    }
}

/// The `#[command(torque)]` outputs of a `load_team_n4` instance in `f64` (`slung_generated::load_team_n4::eval_torque_command`), for the
/// parameters, the state and the reference jet `p_star` (`slung_load_team_n4_p_star_rows()` rows of
/// 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_team_n4_eval_torque_command(
    instance: load_team_n4::LoadTeamN4Instance,
    params: *const load_team_n4::LoadTeamN4AnyParams<f64>,
    state: *const load_team_n4::LoadTeamN4State<f64>,
    p_star: *const [f64; 3],
    out: *mut load_team_n4::LoadTeamN4TorqueCommand<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_team_n4::P_STAR_ORDER + 1 }>(
            "slung_load_team_n4_eval_torque_command",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_team_n4::eval_torque_command(instance, p, s, j),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The C enum mirrors the runtime's interfaces: one added there fails this until
    /// `LoadTeamInterface` has it too.
    #[test]
    fn the_c_interface_enum_is_every_runtime_interface() {
        let c = [
            LoadTeamInterface::Force,
            LoadTeamInterface::Rates,
            LoadTeamInterface::Torque,
        ];
        assert_eq!(c.map(|i| i.runtime()), Interface::ALL);
        for (k, i) in c.into_iter().enumerate() {
            assert_eq!(i as usize, k);
        }
    }
}
