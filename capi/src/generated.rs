//! The generated chains of `slung-generated` in `f64` and `f32`, over its own types: for each
//! system `slung_<system>_find_instance` (the instance of a law and a shaping set),
//! `slung_<system>_eval` (every output) and the command groups' `slung_<system>_eval_…command`,
//! each with an `_f32` twin computing in `float` throughout. The parameter, state, output and
//! command structs and the instance enums are the generated ones (`#[repr(C)]`, named after
//! their system; cbindgen reads them from `slung-generated`), so they change with the
//! derivations and nothing here lists their fields or instances.
//!
//! These are the chains alone: unlike the typed controllers they do not check that r_l is a
//! unit vector, R a rotation, the parameters positive. They do refuse a non-finite input and
//! a non-finite output (`SLUNG_STATUS_CONTROL_FAILED`, the element named in the message), so
//! they never give a NaN either; on an error `out` is left as it was.

use crate::{fail, null, Status};
use slung_generated::{load, load_quadrotor, quad2d, quad3d, Law, Shaping};
use slung_runtime::ParamError;

/// `f64` or `f32`.
trait Float: Copy + core::fmt::Display {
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

/// The numbers of a value made of `F`s alone: a generated struct (`#[repr(C)]`, every field
/// `F` or an array of `F`s, as the generator emits them) or an array of them.
fn floats<T, F: Float>(x: &T) -> &[F] {
    const {
        assert!(
            size_of::<T>().is_multiple_of(size_of::<F>()) && align_of::<T>() == align_of::<F>()
        );
    }
    // SAFETY: T is a `#[repr(C)]` struct (or array) of F fields (the generator's layout; the
    // size and alignment are checked above), so its bytes are size_of::<T>() / size_of::<F>()
    // initialised F values without padding.
    unsafe {
        std::slice::from_raw_parts((x as *const T).cast::<F>(), size_of::<T>() / size_of::<F>())
    }
}

/// The index and value of the first non-finite number of `x`.
fn first_non_finite<T, F: Float>(x: &T) -> Option<(usize, F)> {
    floats::<T, F>(x)
        .iter()
        .copied()
        .enumerate()
        .find(|(_, v)| !v.finite())
}

/// Reads the inputs, checks them finite, evaluates, checks the outputs finite and writes them.
///
/// # Safety
/// Each pointer must be NULL or point to a valid value of its type (`p_star` to `N` rows).
unsafe fn evaluate<P, S, R, O, F: Float, const N: usize>(
    function: &str,
    params: *const P,
    state: *const S,
    p_star: *const R,
    out: *mut O,
    eval: impl FnOnce(&P, &S, &[R; N]) -> O,
) -> Status {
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
        ("params", first_non_finite::<P, F>(params)),
        ("state", first_non_finite::<S, F>(state)),
        ("p_star", first_non_finite::<[R; N], F>(p_star)),
    ];
    for (name, bad) in inputs {
        if let Some((i, v)) = bad {
            return fail(
                Status::ControlFailed,
                format!("non-finite input of {function}: element {i} of `{name}` = {v}"),
            );
        }
    }
    let value = eval(params, state, p_star);
    if let Some((i, v)) = first_non_finite::<O, F>(&value) {
        return fail(
            Status::ControlFailed,
            format!("the output of {function} overflowed: element {i} = {v}"),
        );
    }
    *out = value;
    Status::Ok
}

/// Writes the instance found, or names the law and shaping set that have none.
///
/// # Safety
/// `out` must be NULL or point to a writable `I`.
unsafe fn found<I>(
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

/// Every output of a `load` instance in `f64` (`slung_generated::load::eval`), for the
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
    out: *mut load::LoadOutputs<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load::P_STAR_ORDER + 1 }>(
            "slung_load_eval",
            params,
            state,
            p_star,
            out,
            |p, s, j| load::eval(instance, p, s, j),
        )
    }
}

/// Every output of a `load` instance in `f32` (`slung_generated::load::eval_f32`), for the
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
    out: *mut load::LoadOutputs<f32>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f32, { load::P_STAR_ORDER + 1 }>(
            "slung_load_eval_f32",
            params,
            state,
            p_star,
            out,
            |p, s, j| load::eval_f32(instance, p, s, j),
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

/// Every output of a `load_quadrotor` instance in `f64` (`slung_generated::load_quadrotor::eval`), for the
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
    out: *mut load_quadrotor::LoadQuadrotorOutputs<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { load_quadrotor::P_STAR_ORDER + 1 }>(
            "slung_load_quadrotor_eval",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_quadrotor::eval(instance, p, s, j),
        )
    }
}

/// Every output of a `load_quadrotor` instance in `f32` (`slung_generated::load_quadrotor::eval_f32`), for the
/// parameters, the state and the reference jet `p_star`
/// (`slung_load_quadrotor_p_star_rows()` rows of 3).
///
/// # Safety
/// `instance` must be an enumerator of its type; every pointer NULL or valid for its type
/// (`p_star` to its rows).
#[no_mangle]
pub unsafe extern "C" fn slung_load_quadrotor_eval_f32(
    instance: load_quadrotor::LoadQuadrotorInstance,
    params: *const load_quadrotor::LoadQuadrotorAnyParams<f32>,
    state: *const load_quadrotor::LoadQuadrotorState<f32>,
    p_star: *const [f32; 3],
    out: *mut load_quadrotor::LoadQuadrotorOutputs<f32>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f32, { load_quadrotor::P_STAR_ORDER + 1 }>(
            "slung_load_quadrotor_eval_f32",
            params,
            state,
            p_star,
            out,
            |p, s, j| load_quadrotor::eval_f32(instance, p, s, j),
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

/// Every output of a `quad2d` instance in `f64` (`slung_generated::quad2d::eval`), for the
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
    out: *mut quad2d::Quad2dOutputs<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { quad2d::P_STAR_ORDER + 1 }>(
            "slung_quad2d_eval",
            params,
            state,
            p_star,
            out,
            |p, s, j| quad2d::eval(instance, p, s, j),
        )
    }
}

/// Every output of a `quad2d` instance in `f32` (`slung_generated::quad2d::eval_f32`), for the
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
    out: *mut quad2d::Quad2dOutputs<f32>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f32, { quad2d::P_STAR_ORDER + 1 }>(
            "slung_quad2d_eval_f32",
            params,
            state,
            p_star,
            out,
            |p, s, j| quad2d::eval_f32(instance, p, s, j),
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

/// Every output of a `quad3d` instance in `f64` (`slung_generated::quad3d::eval`), for the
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
    out: *mut quad3d::Quad3dOutputs<f64>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f64, { quad3d::P_STAR_ORDER + 1 }>(
            "slung_quad3d_eval",
            params,
            state,
            p_star,
            out,
            |p, s, j| quad3d::eval(instance, p, s, j),
        )
    }
}

/// Every output of a `quad3d` instance in `f32` (`slung_generated::quad3d::eval_f32`), for the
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
    out: *mut quad3d::Quad3dOutputs<f32>,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        evaluate::<_, _, _, _, f32, { quad3d::P_STAR_ORDER + 1 }>(
            "slung_quad3d_eval_f32",
            params,
            state,
            p_star,
            out,
            |p, s, j| quad3d::eval_f32(instance, p, s, j),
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

    /// `floats` reads the generated structs as arrays of F: each must be made of F alone, so
    /// twice as large in f64 as in f32 and without padding (a field of another type, such as
    /// a flag or a count, fails this).
    #[test]
    fn the_generated_structs_are_made_of_floats_alone() {
        macro_rules! check {
            ($($t:ident)::+) => {{
                let (a, b) = (size_of::<$($t)::+<f64>>(), size_of::<$($t)::+<f32>>());
                assert_eq!(a, 2 * b, "{}", stringify!($($t)::+));
                assert_eq!(a % 8, 0);
            }};
        }
        check!(load::LoadAnyParams);
        check!(load::LoadState);
        check!(load::LoadOutputs);
        check!(load::LoadCommand);
        check!(load_quadrotor::LoadQuadrotorAnyParams);
        check!(load_quadrotor::LoadQuadrotorState);
        check!(load_quadrotor::LoadQuadrotorOutputs);
        check!(load_quadrotor::LoadQuadrotorRatesCommand);
        check!(load_quadrotor::LoadQuadrotorTorqueCommand);
        check!(quad2d::Quad2dAnyParams);
        check!(quad2d::Quad2dState);
        check!(quad2d::Quad2dOutputs);
        check!(quad2d::Quad2dCommand);
        check!(quad3d::Quad3dAnyParams);
        check!(quad3d::Quad3dState);
        check!(quad3d::Quad3dOutputs);
        check!(quad3d::Quad3dCommand);
    }

    #[test]
    fn a_non_finite_number_is_found_by_its_index() {
        let mut s = quad2d::State::<f32>::default();
        assert_eq!(first_non_finite::<_, f32>(&s), None);
        s.theta = f32::INFINITY;
        assert_eq!(first_non_finite::<_, f32>(&s), Some((4, f32::INFINITY)));
    }
}
