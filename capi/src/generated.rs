//! The generated chains of `slung-generated` in `f64` and `f32`, over its own types: for each
//! system `slung_<system>_find_instance` (the instance of a law and a shaping set),
//! `slung_<system>_eval` (every output, the V̇ identities among them: the generated
//! verification part) and the command groups' `slung_<system>_eval_…command`,
//! each with an `_f32` twin computing in `float` throughout where the derivation asks for one
//! (`#[f32]`; `load_quadrotor` is `#[f32(commands)]`: its full `eval`, whose outputs are
//! mostly the V̇ identities, is `f64` only). The parameter, state, output and
//! command structs and the instance enums are the generated ones (`#[repr(C)]`, named after
//! their system; cbindgen reads them from `slung-generated`), so they change with the
//! derivations and nothing here lists their fields or instances.
//!
//! These are the chains alone: unlike the typed controllers they do not check that r_l is a
//! unit vector, R a rotation, the parameters positive. They do refuse a non-finite input and
//! a non-finite output (`SLUNG_STATUS_CONTROL_FAILED`, the field and index named in the
//! message, e.g. `state.p_l[0]`, through the generator's `Fields`), so they never give a NaN
//! either; on an error `out` is left as it was.

use crate::{fail, null, Status};
use slung_generated::{load, load_quadrotor, quad2d, quad3d, Fields, Law, Shaping};
use slung_runtime::ParamError;

/// `f64` or `f32`.
pub(crate) trait Float: Copy + core::fmt::Display {
    fn finite(self) -> bool;
}

impl Float for f64 {
    fn finite(self) -> bool {
        self.is_finite()
    }
}

impl Float for f32 {
    fn finite(self) -> bool {
        self.is_finite()
    }
}

/// The first non-finite number of a generated struct, as `field[index]` (a scalar field by its
/// name alone) with its value: the generator's [`Fields`] lists the fields.
fn first_non_finite<T: Fields<F>, F: Float>(x: &T) -> Option<(String, F)> {
    let mut found = None;
    x.visit(|name, i, v| {
        if found.is_none() && !v.finite() {
            let at = i.map_or_else(|| name.to_string(), |i| format!("{name}[{i}]"));
            found = Some((at, v));
        }
    });
    found
}

/// The first non-finite number of the reference jet, as `p_star[k][i]`.
fn first_non_finite_jet<R: AsRef<[F]>, F: Float>(jet: &[R]) -> Option<(String, F)> {
    jet.iter().enumerate().find_map(|(k, row)| {
        let row = row.as_ref();
        row.iter()
            .position(|v| !v.finite())
            .map(|i| (format!("p_star[{k}][{i}]"), row[i]))
    })
}

/// Reads the inputs, checks them finite, evaluates, checks the outputs finite and writes them.
///
/// # Safety
/// Each pointer must be NULL or point to a valid value of its type (`p_star` to `N` rows).
pub(crate) unsafe fn evaluate<P, S, R, O, F, const N: usize>(
    function: &str,
    params: *const P,
    state: *const S,
    p_star: *const R,
    out: *mut O,
    eval: impl FnOnce(&P, &S, &[R; N]) -> O,
) -> Status
where
    P: Fields<F>,
    S: Fields<F>,
    R: AsRef<[F]>,
    O: Fields<F>,
    F: Float,
{
    // SAFETY: the caller guarantees each non-null pointer points to a valid value of its
    // type, `p_star` to N rows.
    let (params, state, p_star, out) = unsafe {
        (
            params.as_ref(),
            state.as_ref(),
            p_star.cast::<[R; N]>().as_ref(),
            out.as_mut(),
        )
    };
    let (Some(params), Some(state), Some(p_star), Some(out)) = (params, state, p_star, out) else {
        return null(function);
    };
    let inputs = [
        first_non_finite(params).map(|(at, v)| (format!("params.{at}"), v)),
        first_non_finite(state).map(|(at, v)| (format!("state.{at}"), v)),
        first_non_finite_jet(p_star),
    ];
    if let Some((at, v)) = inputs.into_iter().flatten().next() {
        return fail(
            Status::ControlFailed,
            format!("non-finite input of {function}: `{at}` = {v}"),
        );
    }
    let value = eval(params, state, p_star);
    if let Some((at, v)) = first_non_finite(&value) {
        return fail(
            Status::ControlFailed,
            format!("the output of {function} overflowed: `{at}` = {v}"),
        );
    }
    *out = value;
    Status::Ok
}

/// Writes the instance found, or names the law and shaping set that have none.
///
/// # Safety
/// `out` must be NULL or point to a writable `I`.
pub(crate) unsafe fn found<I>(
    function: &str,
    system: &'static str,
    instance: Option<I>,
    law: Law,
    shaping: Shaping,
    out: *mut I,
) -> Status {
    // SAFETY: the caller guarantees a non-null `out` is writable.
    let Some(out) = (unsafe { out.as_mut() }) else {
        return null(function);
    };
    match instance {
        Some(i) => {
            *out = i;
            Status::Ok
        }
        None => fail(
            Status::InvalidParams,
            ParamError::NoInstance {
                system,
                law,
                shaping: Some(shaping),
            }
            .to_string(),
        ),
    }
}

// ---------------------------------------------------------------------------------------------
// load

/// The rows of the reference jet `p_star` that the `load` functions read: p*, ṗ*, … up to
/// the highest derivative the outputs need (`slung_generated::load::P_STAR_ORDER` + 1).
#[no_mangle]
pub extern "C" fn slung_load_p_star_rows() -> usize {
    load::P_STAR_ORDER + 1
}

/// The `load` instance of a law and a shaping set (a law that takes none ignores it).
///
/// # Safety
/// `law` and `shaping` must be enumerators of their types; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn slung_load_find_instance(
    law: Law,
    shaping: Shaping,
    out: *mut load::LoadInstance,
) -> Status {
    let i = load::Instance::find(law, Some(shaping));
    // SAFETY: as this function's.
    unsafe { found("slung_load_find_instance", "load", i, law, shaping, out) }
}

/// Every output of a `load` instance in `f64` (`slung_generated::load::verification::eval`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_load_p_star_rows()` rows of 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_eval(
    instance: load::LoadInstance,
    params: *const load::LoadAnyParams<f64>,
    state: *const load::LoadState<f64>,
    p_star: *const [f64; 3],
    out: *mut load::verification::LoadOutputs<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load::P_STAR_ORDER + 1 }>(
            "slung_load_eval",
            params,
            state,
            p_star,
            out,
            |p, s, j| load::verification::eval(instance, p, s, j),
        )
    }
}

/// Every output of a `load` instance in `f32` (`slung_generated::load::verification::eval_f32`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_load_p_star_rows()` rows of 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_eval_f32(
    instance: load::LoadInstance,
    params: *const load::LoadAnyParams<f32>,
    state: *const load::LoadState<f32>,
    p_star: *const [f32; 3],
    out: *mut load::verification::LoadOutputs<f32>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f32, { load::P_STAR_ORDER + 1 }>(
            "slung_load_eval_f32",
            params,
            state,
            p_star,
            out,
            |p, s, j| load::verification::eval_f32(instance, p, s, j),
        )
    }
}

/// The `#[command]` outputs of a `load` instance in `f64` (`slung_generated::load::eval_command`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_load_p_star_rows()` rows of 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_eval_command(
    instance: load::LoadInstance,
    params: *const load::LoadAnyParams<f64>,
    state: *const load::LoadState<f64>,
    p_star: *const [f64; 3],
    out: *mut load::LoadCommand<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load::P_STAR_ORDER + 1 }>(
            "slung_load_eval_command",
            params,
            state,
            p_star,
            out,
            |p, s, j| load::eval_command(instance, p, s, j),
        )
    }
}

/// The `#[command]` outputs of a `load` instance in `f32` (`slung_generated::load::eval_command_f32`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_load_p_star_rows()` rows of 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_eval_command_f32(
    instance: load::LoadInstance,
    params: *const load::LoadAnyParams<f32>,
    state: *const load::LoadState<f32>,
    p_star: *const [f32; 3],
    out: *mut load::LoadCommand<f32>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f32, { load::P_STAR_ORDER + 1 }>(
            "slung_load_eval_command_f32",
            params,
            state,
            p_star,
            out,
            |p, s, j| load::eval_command_f32(instance, p, s, j),
        )
    }
}

// ---------------------------------------------------------------------------------------------
// load_quadrotor

/// The rows of the reference jet `p_star` that the `load_quadrotor` functions read: p*, ṗ*, … up to
/// the highest derivative the outputs need (`slung_generated::load_quadrotor::P_STAR_ORDER` + 1).
#[no_mangle]
pub extern "C" fn slung_load_quadrotor_p_star_rows() -> usize {
    load_quadrotor::P_STAR_ORDER + 1
}

/// The `load_quadrotor` instance of a law and a shaping set (a law that takes none ignores it).
///
/// # Safety
/// `law` and `shaping` must be enumerators of their types; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn slung_load_quadrotor_find_instance(
    law: Law,
    shaping: Shaping,
    out: *mut load_quadrotor::LoadQuadrotorInstance,
) -> Status {
    let i = load_quadrotor::Instance::find(law, Some(shaping));
    // SAFETY: as this function's.
    unsafe {
        found(
            "slung_load_quadrotor_find_instance",
            "load_quadrotor",
            i,
            law,
            shaping,
            out,
        )
    }
}

/// Every output of a `load_quadrotor` instance in `f64` (`slung_generated::load_quadrotor::verification::eval`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_load_quadrotor_p_star_rows()` rows of 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_quadrotor_eval(
    instance: load_quadrotor::LoadQuadrotorInstance,
    params: *const load_quadrotor::LoadQuadrotorAnyParams<f64>,
    state: *const load_quadrotor::LoadQuadrotorState<f64>,
    p_star: *const [f64; 3],
    out: *mut load_quadrotor::verification::LoadQuadrotorOutputs<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_quadrotor::P_STAR_ORDER + 1 }>(
            "slung_load_quadrotor_eval",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_quadrotor::verification::eval(instance, p, s, j),
        )
    }
}

/// The `#[command(rates)]` outputs of a `load_quadrotor` instance in `f64` (`slung_generated::load_quadrotor::eval_rates_command`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_load_quadrotor_p_star_rows()` rows of 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_quadrotor_eval_rates_command(
    instance: load_quadrotor::LoadQuadrotorInstance,
    params: *const load_quadrotor::LoadQuadrotorAnyParams<f64>,
    state: *const load_quadrotor::LoadQuadrotorState<f64>,
    p_star: *const [f64; 3],
    out: *mut load_quadrotor::LoadQuadrotorRatesCommand<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_quadrotor::P_STAR_ORDER + 1 }>(
            "slung_load_quadrotor_eval_rates_command",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_quadrotor::eval_rates_command(instance, p, s, j),
        )
    }
}

/// The `#[command(rates)]` outputs of a `load_quadrotor` instance in `f32` (`slung_generated::load_quadrotor::eval_rates_command_f32`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_load_quadrotor_p_star_rows()` rows of 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_quadrotor_eval_rates_command_f32(
    instance: load_quadrotor::LoadQuadrotorInstance,
    params: *const load_quadrotor::LoadQuadrotorAnyParams<f32>,
    state: *const load_quadrotor::LoadQuadrotorState<f32>,
    p_star: *const [f32; 3],
    out: *mut load_quadrotor::LoadQuadrotorRatesCommand<f32>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f32, { load_quadrotor::P_STAR_ORDER + 1 }>(
            "slung_load_quadrotor_eval_rates_command_f32",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_quadrotor::eval_rates_command_f32(instance, p, s, j),
        )
    }
}

/// The `#[command(torque)]` outputs of a `load_quadrotor` instance in `f64` (`slung_generated::load_quadrotor::eval_torque_command`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_load_quadrotor_p_star_rows()` rows of 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_quadrotor_eval_torque_command(
    instance: load_quadrotor::LoadQuadrotorInstance,
    params: *const load_quadrotor::LoadQuadrotorAnyParams<f64>,
    state: *const load_quadrotor::LoadQuadrotorState<f64>,
    p_star: *const [f64; 3],
    out: *mut load_quadrotor::LoadQuadrotorTorqueCommand<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_quadrotor::P_STAR_ORDER + 1 }>(
            "slung_load_quadrotor_eval_torque_command",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_quadrotor::eval_torque_command(instance, p, s, j),
        )
    }
}

/// The `#[command(torque)]` outputs of a `load_quadrotor` instance in `f32` (`slung_generated::load_quadrotor::eval_torque_command_f32`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_load_quadrotor_p_star_rows()` rows of 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_quadrotor_eval_torque_command_f32(
    instance: load_quadrotor::LoadQuadrotorInstance,
    params: *const load_quadrotor::LoadQuadrotorAnyParams<f32>,
    state: *const load_quadrotor::LoadQuadrotorState<f32>,
    p_star: *const [f32; 3],
    out: *mut load_quadrotor::LoadQuadrotorTorqueCommand<f32>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f32, { load_quadrotor::P_STAR_ORDER + 1 }>(
            "slung_load_quadrotor_eval_torque_command_f32",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_quadrotor::eval_torque_command_f32(instance, p, s, j),
        )
    }
}

// ---------------------------------------------------------------------------------------------
// quad2d

/// The rows of the reference jet `p_star` that the `quad2d` functions read: p*, ṗ*, … up to
/// the highest derivative the outputs need (`slung_generated::quad2d::P_STAR_ORDER` + 1).
#[no_mangle]
pub extern "C" fn slung_quad2d_p_star_rows() -> usize {
    quad2d::P_STAR_ORDER + 1
}

/// The `quad2d` instance of a law and a shaping set (a law that takes none ignores it).
///
/// # Safety
/// `law` and `shaping` must be enumerators of their types; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn slung_quad2d_find_instance(
    law: Law,
    shaping: Shaping,
    out: *mut quad2d::Quad2dInstance,
) -> Status {
    let i = quad2d::Instance::find(law, Some(shaping));
    // SAFETY: as this function's.
    unsafe { found("slung_quad2d_find_instance", "quad2d", i, law, shaping, out) }
}

/// Every output of a `quad2d` instance in `f64` (`slung_generated::quad2d::verification::eval`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_quad2d_p_star_rows()` rows of 2).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_quad2d_eval(
    instance: quad2d::Quad2dInstance,
    params: *const quad2d::Quad2dAnyParams<f64>,
    state: *const quad2d::Quad2dState<f64>,
    p_star: *const [f64; 2],
    out: *mut quad2d::verification::Quad2dOutputs<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { quad2d::P_STAR_ORDER + 1 }>(
            "slung_quad2d_eval",
            params,
            state,
            p_star,
            out,
            |p, s, j| quad2d::verification::eval(instance, p, s, j),
        )
    }
}

/// Every output of a `quad2d` instance in `f32` (`slung_generated::quad2d::verification::eval_f32`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_quad2d_p_star_rows()` rows of 2).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_quad2d_eval_f32(
    instance: quad2d::Quad2dInstance,
    params: *const quad2d::Quad2dAnyParams<f32>,
    state: *const quad2d::Quad2dState<f32>,
    p_star: *const [f32; 2],
    out: *mut quad2d::verification::Quad2dOutputs<f32>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f32, { quad2d::P_STAR_ORDER + 1 }>(
            "slung_quad2d_eval_f32",
            params,
            state,
            p_star,
            out,
            |p, s, j| quad2d::verification::eval_f32(instance, p, s, j),
        )
    }
}

/// The `#[command]` outputs of a `quad2d` instance in `f64` (`slung_generated::quad2d::eval_command`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_quad2d_p_star_rows()` rows of 2).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_quad2d_eval_command(
    instance: quad2d::Quad2dInstance,
    params: *const quad2d::Quad2dAnyParams<f64>,
    state: *const quad2d::Quad2dState<f64>,
    p_star: *const [f64; 2],
    out: *mut quad2d::Quad2dCommand<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { quad2d::P_STAR_ORDER + 1 }>(
            "slung_quad2d_eval_command",
            params,
            state,
            p_star,
            out,
            |p, s, j| quad2d::eval_command(instance, p, s, j),
        )
    }
}

/// The `#[command]` outputs of a `quad2d` instance in `f32` (`slung_generated::quad2d::eval_command_f32`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_quad2d_p_star_rows()` rows of 2).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_quad2d_eval_command_f32(
    instance: quad2d::Quad2dInstance,
    params: *const quad2d::Quad2dAnyParams<f32>,
    state: *const quad2d::Quad2dState<f32>,
    p_star: *const [f32; 2],
    out: *mut quad2d::Quad2dCommand<f32>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f32, { quad2d::P_STAR_ORDER + 1 }>(
            "slung_quad2d_eval_command_f32",
            params,
            state,
            p_star,
            out,
            |p, s, j| quad2d::eval_command_f32(instance, p, s, j),
        )
    }
}

// ---------------------------------------------------------------------------------------------
// quad3d

/// The rows of the reference jet `p_star` that the `quad3d` functions read: p*, ṗ*, … up to
/// the highest derivative the outputs need (`slung_generated::quad3d::P_STAR_ORDER` + 1).
#[no_mangle]
pub extern "C" fn slung_quad3d_p_star_rows() -> usize {
    quad3d::P_STAR_ORDER + 1
}

/// The `quad3d` instance of a law and a shaping set (a law that takes none ignores it).
///
/// # Safety
/// `law` and `shaping` must be enumerators of their types; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn slung_quad3d_find_instance(
    law: Law,
    shaping: Shaping,
    out: *mut quad3d::Quad3dInstance,
) -> Status {
    let i = quad3d::Instance::find(law, Some(shaping));
    // SAFETY: as this function's.
    unsafe { found("slung_quad3d_find_instance", "quad3d", i, law, shaping, out) }
}

/// Every output of a `quad3d` instance in `f64` (`slung_generated::quad3d::verification::eval`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_quad3d_p_star_rows()` rows of 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_quad3d_eval(
    instance: quad3d::Quad3dInstance,
    params: *const quad3d::Quad3dAnyParams<f64>,
    state: *const quad3d::Quad3dState<f64>,
    p_star: *const [f64; 3],
    out: *mut quad3d::verification::Quad3dOutputs<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { quad3d::P_STAR_ORDER + 1 }>(
            "slung_quad3d_eval",
            params,
            state,
            p_star,
            out,
            |p, s, j| quad3d::verification::eval(instance, p, s, j),
        )
    }
}

/// Every output of a `quad3d` instance in `f32` (`slung_generated::quad3d::verification::eval_f32`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_quad3d_p_star_rows()` rows of 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_quad3d_eval_f32(
    instance: quad3d::Quad3dInstance,
    params: *const quad3d::Quad3dAnyParams<f32>,
    state: *const quad3d::Quad3dState<f32>,
    p_star: *const [f32; 3],
    out: *mut quad3d::verification::Quad3dOutputs<f32>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f32, { quad3d::P_STAR_ORDER + 1 }>(
            "slung_quad3d_eval_f32",
            params,
            state,
            p_star,
            out,
            |p, s, j| quad3d::verification::eval_f32(instance, p, s, j),
        )
    }
}

/// The `#[command]` outputs of a `quad3d` instance in `f64` (`slung_generated::quad3d::eval_command`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_quad3d_p_star_rows()` rows of 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_quad3d_eval_command(
    instance: quad3d::Quad3dInstance,
    params: *const quad3d::Quad3dAnyParams<f64>,
    state: *const quad3d::Quad3dState<f64>,
    p_star: *const [f64; 3],
    out: *mut quad3d::Quad3dCommand<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { quad3d::P_STAR_ORDER + 1 }>(
            "slung_quad3d_eval_command",
            params,
            state,
            p_star,
            out,
            |p, s, j| quad3d::eval_command(instance, p, s, j),
        )
    }
}

/// The `#[command]` outputs of a `quad3d` instance in `f32` (`slung_generated::quad3d::eval_command_f32`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_quad3d_p_star_rows()` rows of 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_quad3d_eval_command_f32(
    instance: quad3d::Quad3dInstance,
    params: *const quad3d::Quad3dAnyParams<f32>,
    state: *const quad3d::Quad3dState<f32>,
    p_star: *const [f32; 3],
    out: *mut quad3d::Quad3dCommand<f32>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f32, { quad3d::P_STAR_ORDER + 1 }>(
            "slung_quad3d_eval_command_f32",
            params,
            state,
            p_star,
            out,
            |p, s, j| quad3d::eval_command_f32(instance, p, s, j),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_finite_number_is_found_by_its_index() {
        let mut s = quad2d::State::<f32>::default();
        assert_eq!(first_non_finite::<_, f32>(&s), None);
        s.theta = f32::INFINITY;
        assert_eq!(
            first_non_finite(&s),
            Some(("theta".to_string(), f32::INFINITY))
        );
        s.v[1] = f32::NAN;
        let (at, v) = first_non_finite::<_, f32>(&s).unwrap();
        assert!(at == "v[1]" && v.is_nan());
        let jet = [[0.0f64; 3], [0.0, 0.0, f64::NEG_INFINITY]];
        assert_eq!(
            first_non_finite_jet(&jet),
            Some(("p_star[1][2]".to_string(), f64::NEG_INFINITY))
        );
    }
}
