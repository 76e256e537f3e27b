//! The rope estimator's C ABI (`slung_rope_estimator_*`) called from Rust: what it refuses and
//! how (NULL, a non-finite number anywhere, a rotation or a hook direction that is not one, a
//! corrupt struct: a covariance not symmetric positive semi-definite, a mode it could not have
//! reached, parameters that are not; dt ≤ 0; an outlier), always with the struct and the
//! output left as they were, and the status and the message of each; and (`#[ignore]`, run in
//! release) what rebuilding and checking the filter from the struct costs at each call.

use nalgebra::Vector3;
use slung_c::estimator::*;
use slung_c::{slung_last_error, Status};
use slung_runtime::estimator::{self as rt, Input, Params, RopeEstimator as Filter, Sigmas, State};
use std::ffi::{c_char, CStr};
use std::ptr::{null, null_mut};

fn last_error() -> String {
    let mut buf = [0 as c_char; 512];
    // SAFETY: 512 writable bytes.
    unsafe { slung_last_error(buf.as_mut_ptr(), buf.len()) };
    // SAFETY: slung_last_error NUL-terminates.
    let m = unsafe { CStr::from_ptr(buf.as_ptr()) };
    m.to_str().unwrap().to_string()
}

/// The struct's every bit, NaN included (Debug prints each number to the last bit).
fn bits<T: std::fmt::Debug>(x: &T) -> String {
    format!("{x:?}")
}

fn sigmas() -> RopeEstimatorSigmas {
    RopeEstimatorSigmas {
        p: 0.01,
        v: 0.05,
        rope_angle: 0.05,
        rope_rate: 0.1,
        accel_bias: 0.05,
        thrust_scale: 0.03,
        d: 0.2,
        d_vertical: 0.0,
        vehicle_accel: 0.0,
    }
}

fn params() -> RopeEstimatorParams {
    let mut p = std::mem::MaybeUninit::uninit();
    // SAFETY: a writable struct.
    let st = unsafe { slung_rope_estimator_params_default(9.81, 0.75, 0.15, 1.0, p.as_mut_ptr()) };
    assert_eq!(st, Status::Ok);
    // SAFETY: written on Ok.
    let mut p = unsafe { p.assume_init() };
    p.position_delay = 0.01;
    p
}

fn hanging() -> RopeEstimate {
    let mut x = std::mem::MaybeUninit::uninit();
    // SAFETY: 3 doubles and a writable struct.
    let st =
        unsafe { slung_rope_estimator_state_hanging([0.0, 0.0, 1.5].as_ptr(), x.as_mut_ptr()) };
    assert_eq!(st, Status::Ok);
    // SAFETY: written on Ok.
    unsafe { x.assume_init() }
}

/// A filter at the hanging estimate, with a little motion so that nothing is zero.
fn filter() -> RopeEstimator {
    let mut x = hanging();
    x.v = [0.1, -0.05, 0.0];
    let mut e = std::mem::MaybeUninit::uninit();
    // SAFETY: valid inputs, a writable struct.
    let st = unsafe { slung_rope_estimator_init(&params(), &x, &sigmas(), e.as_mut_ptr()) };
    assert_eq!(st, Status::Ok, "{}", last_error());
    // SAFETY: written on Ok.
    let mut e = unsafe { e.assume_init() };
    let u = hover();
    for _ in 0..5 {
        let mut i = RopeEstimatorInnovation::default();
        // SAFETY: valid pointers.
        unsafe {
            assert_eq!(slung_rope_estimator_predict(&mut e, &u, 0.004), Status::Ok);
            let f = [0.0, 0.0, 9.81];
            let st = slung_rope_estimator_update_accelerometer(&mut e, &u, f.as_ptr(), &mut i);
            assert_eq!(st, Status::Ok);
        }
    }
    e
}

fn hover() -> RopeEstimatorInput {
    RopeEstimatorInput {
        thrust: 0.9 * 9.81,
        rot: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        vehicle_accel: [0.0; 3],
    }
}

/// Every call of the filter, with what it is given; `None` if a pointer is NULL.
#[derive(Clone, Copy, Debug)]
enum Call {
    Predict(f64),
    Accelerometer([f64; 3]),
    Position([f64; 3]),
    Hook([f64; 3]),
    LoadPosition([f64; 3]),
    Load,
    Check,
}

const CALLS: [Call; 7] = [
    Call::Predict(0.004),
    Call::Accelerometer([0.0, 0.0, 9.81]),
    Call::Position([0.0, 0.0, 1.5]),
    Call::Hook([0.0, 0.0, 1.0]),
    Call::LoadPosition([0.0, 0.0, 0.5]),
    Call::Load,
    Call::Check,
];

impl Call {
    fn function(self) -> &'static str {
        match self {
            Call::Predict(_) => "slung_rope_estimator_predict",
            Call::Accelerometer(_) => "slung_rope_estimator_update_accelerometer",
            Call::Position(_) => "slung_rope_estimator_update_position",
            Call::Hook(_) => "slung_rope_estimator_update_hook",
            Call::LoadPosition(_) => "slung_rope_estimator_update_load_position",
            Call::Load => "slung_rope_estimator_load",
            Call::Check => "slung_rope_estimator_check",
        }
    }

    /// Calls it on `e` and `u` (each NULL when None), its measurement NULL when `no_z`, its
    /// output NULL when `no_out`; returns the status and the output's bits.
    fn call(
        self,
        e: Option<&mut RopeEstimator>,
        u: Option<&RopeEstimatorInput>,
        no_z: bool,
        no_out: bool,
    ) -> (Status, String) {
        let e = e.map_or(null_mut(), |e| e as *mut RopeEstimator);
        let u = u.map_or(null(), |u| u as *const RopeEstimatorInput);
        let mut i = RopeEstimatorInnovation {
            residual: [7.0; 3],
            dim: 7,
            nis: 7.0,
            applied: 7,
        };
        let mut l = RopeEstimatorLoad::default();
        let out = if no_out { null_mut() } else { &mut i as *mut _ };
        let load = if no_out { null_mut() } else { &mut l as *mut _ };
        let z = |m: &[f64; 3]| if no_z { null() } else { m.as_ptr() };
        // SAFETY: every pointer is NULL or valid; none overlap.
        let st = unsafe {
            match self {
                Call::Predict(dt) => slung_rope_estimator_predict(e, u, dt),
                Call::Accelerometer(m) => {
                    slung_rope_estimator_update_accelerometer(e, u, z(&m), out)
                }
                Call::Position(m) => slung_rope_estimator_update_position(e, u, z(&m), out),
                Call::Hook(m) => slung_rope_estimator_update_hook(e, u, z(&m), out),
                Call::LoadPosition(m) => slung_rope_estimator_update_load_position(e, z(&m), out),
                Call::Load => slung_rope_estimator_load(e, load),
                Call::Check => slung_rope_estimator_check(e),
            }
        };
        (st, format!("{i:?} {l:?}"))
    }

    fn takes_input(self) -> bool {
        matches!(
            self,
            Call::Predict(_) | Call::Accelerometer(_) | Call::Position(_) | Call::Hook(_)
        )
    }

    fn takes_measurement(self) -> bool {
        matches!(
            self,
            Call::Accelerometer(_) | Call::Position(_) | Call::Hook(_) | Call::LoadPosition(_)
        )
    }

    fn takes_output(self) -> bool {
        !matches!(self, Call::Predict(_) | Call::Check)
    }
}

/// What an untouched output looks like.
fn untouched() -> String {
    Call::Check.call(None, None, false, false).1
}

/// Calls `call` on a copy of `e`: the status and message, with the struct and the output
/// checked unchanged when it fails.
fn refused(call: Call, e: &RopeEstimator, u: &RopeEstimatorInput) -> (Status, String) {
    let mut copy = *e;
    let (st, out) = call.call(Some(&mut copy), Some(u), false, false);
    let message = last_error();
    assert_ne!(st, Status::Ok, "{call:?} accepted");
    assert_eq!(bits(&copy), bits(e), "{call:?} changed the struct");
    assert_eq!(out, untouched(), "{call:?} wrote its output");
    (st, message)
}

#[test]
fn every_null_pointer_is_refused_with_the_struct_unchanged() {
    let e = filter();
    let u = hover();
    for call in CALLS {
        let mut nulls = vec![(true, false, false, false)];
        if call.takes_input() {
            nulls.push((false, true, false, false));
        }
        if call.takes_measurement() {
            nulls.push((false, false, true, false));
        }
        if call.takes_output() {
            nulls.push((false, false, false, true));
        }
        for (no_e, no_u, no_z, no_out) in nulls {
            let mut copy = e;
            let st = call
                .call(
                    (!no_e).then_some(&mut copy),
                    (!no_u).then_some(&u),
                    no_z,
                    no_out,
                )
                .0;
            assert_eq!(st, Status::NullPointer, "{call:?}");
            let f = call.function();
            assert_eq!(last_error(), format!("a pointer argument of {f} is NULL"));
            assert_eq!(bits(&copy), bits(&e), "{call:?}");
        }
        // And with every pointer valid, it works.
        let mut copy = e;
        assert_eq!(
            call.call(Some(&mut copy), Some(&u), false, false).0,
            Status::Ok
        );
    }
    let mut out = [0.0; 3];
    // SAFETY: NULL pointers are refused; `out` is 3 writable doubles.
    unsafe {
        let p = params();
        let x = hanging();
        let s = sigmas();
        let mut e = e;
        let init = [
            slung_rope_estimator_init(null(), &x, &s, &mut e),
            slung_rope_estimator_init(&p, null(), &s, &mut e),
            slung_rope_estimator_init(&p, &x, null(), &mut e),
            slung_rope_estimator_init(&p, &x, &s, null_mut()),
        ];
        assert_eq!(init, [Status::NullPointer; 4]);
        let st = slung_rope_estimator_params_default(9.81, 1.0, 0.2, 1.0, null_mut());
        assert_eq!(st, Status::NullPointer);
        let st = slung_rope_estimator_state_hanging(out.as_ptr(), null_mut());
        assert_eq!(st, Status::NullPointer);
        let st = slung_rope_estimator_state_hanging(null(), &mut RopeEstimate { ..x });
        assert_eq!(st, Status::NullPointer);
        let st = slung_rope_estimator_hook_direction(0.1, 0.2, null_mut());
        assert_eq!(st, Status::NullPointer);
        let st = slung_rope_estimator_hook_direction(0.1, 0.2, out.as_mut_ptr());
        assert_eq!(st, Status::Ok);
    }
    let r = rt::hook_direction(0.1, 0.2);
    assert_eq!(out, [r.x, r.y, r.z]);
}

/// A NaN in any number the calls read, the struct's or an input's, is refused and named as
/// the C caller wrote it; the struct and the output are left as they were (NaN and all).
#[test]
fn a_non_finite_number_anywhere_is_refused_and_named() {
    let e = filter();
    let u = hover();
    // In the struct: every call names it.
    type Corrupt = fn(&mut RopeEstimator);
    let corrupt: [(Corrupt, &str); 6] = [
        (|e| e.state.p[1] = f64::NAN, "estimator.state.p[1]"),
        (
            |e| e.state.thrust_scale = f64::INFINITY,
            "estimator.state.thrust_scale",
        ),
        (
            |e| e.state.vehicle_accel[2] = f64::NAN,
            "estimator.state.vehicle_accel[2]",
        ),
        (
            |e| e.covariance[3][4] = f64::NAN,
            "estimator.covariance[3][4]",
        ),
        (|e| e.mode.tension = f64::NAN, "estimator.mode.tension"),
        (
            |e| e.mode.streak_pull[0] = f64::NEG_INFINITY,
            "estimator.mode.streak_pull[0]",
        ),
    ];
    for (c, at) in corrupt {
        let mut bad = e;
        c(&mut bad);
        for call in CALLS {
            let (st, m) = refused(call, &bad, &u);
            assert_eq!(st, Status::ControlFailed);
            let f = call.function();
            assert!(
                m.starts_with(&format!("non-finite input of {f}: `{at}` = ")),
                "{m}"
            );
        }
    }
    // In the inputs.
    type Bad = fn(&mut RopeEstimatorInput);
    let bad_inputs: [(Bad, &str); 3] = [
        (|u| u.thrust = f64::NAN, "input.thrust"),
        (|u| u.rot[4] = f64::NAN, "input.rot[4]"),
        (
            |u| u.vehicle_accel[1] = f64::INFINITY,
            "input.vehicle_accel[1]",
        ),
    ];
    for (b, at) in bad_inputs {
        let mut bad = u;
        b(&mut bad);
        for call in CALLS.into_iter().filter(|c| c.takes_input()) {
            let (st, m) = refused(call, &e, &bad);
            assert_eq!(st, Status::ControlFailed);
            let f = call.function();
            assert_eq!(
                m,
                format!("non-finite input of {f}: `{at}` = {}", {
                    let mut v = [0.0; 14];
                    v[0] = bad.thrust;
                    v[1..10].copy_from_slice(&bad.rot);
                    v[10..13].copy_from_slice(&bad.vehicle_accel);
                    v.into_iter().find(|x| !x.is_finite()).unwrap()
                })
            );
        }
    }
    let nan = [0.0, f64::NAN, 0.0];
    for (call, name) in [
        (Call::Accelerometer(nan), "specific_force[1]"),
        (Call::Position(nan), "position[1]"),
        (Call::Hook(nan), "rope_dir_body[1]"),
        (Call::LoadPosition(nan), "load_position[1]"),
        (Call::Predict(f64::NAN), "dt"),
    ] {
        let (st, m) = refused(call, &e, &u);
        assert_eq!(st, Status::ControlFailed);
        assert_eq!(
            m,
            format!("non-finite input of {}: `{name}` = NaN", call.function())
        );
    }
    // SAFETY: valid pointers.
    unsafe {
        let mut out = [7.0; 3];
        let st = slung_rope_estimator_hook_direction(f64::NAN, 0.0, out.as_mut_ptr());
        assert_eq!(st, Status::ControlFailed);
        assert_eq!(
            last_error(),
            "non-finite input of slung_rope_estimator_hook_direction: `about_x` = NaN"
        );
        assert_eq!(out, [7.0; 3]);
        let mut x = hanging();
        let before = bits(&x);
        let st = slung_rope_estimator_state_hanging([0.0, f64::INFINITY, 0.0].as_ptr(), &mut x);
        assert_eq!(st, Status::ControlFailed);
        assert_eq!(
            last_error(),
            "non-finite input of slung_rope_estimator_state_hanging: `p[1]` = inf"
        );
        assert_eq!(bits(&x), before);
    }
}

/// What the runtime's filter refuses is refused with its words and the C ABI's status: a
/// rotation or a hook direction that is not one, dt ≤ 0, an outlier; and a corrupt struct —
/// r_l not unit, ω_l not ⊥ r_l, a covariance asymmetric or with a negative eigenvalue, a mode
/// the filter could not have reached, a parameter that is not one.
#[test]
fn what_the_filter_refuses_is_refused_with_the_struct_unchanged() {
    let e = filter();
    let u = hover();
    let check = |call: Call, e: &RopeEstimator, u: &RopeEstimatorInput, st: Status, m: &str| {
        let (status, message) = refused(call, e, u);
        assert_eq!(status, st, "{call:?}: {message}");
        assert!(message.starts_with(m), "{call:?}: {message}");
    };
    let hook = Call::Hook([0.0, 0.1, 1.0]);
    check(
        hook,
        &e,
        &u,
        Status::ControlFailed,
        "`rope_dir_body` is not a unit vector",
    );
    let mut tilted = u;
    tilted.rot[1] = 0.1;
    for call in CALLS.into_iter().filter(|c| c.takes_input()) {
        check(
            call,
            &e,
            &tilted,
            Status::ControlFailed,
            "R is not a rotation",
        );
    }
    for dt in [0.0, -0.004] {
        let m = format!("the step dt = {dt} s must be finite and > 0");
        check(Call::Predict(dt), &e, &u, Status::ControlFailed, &m);
    }
    let outlier = Call::Position([5.0, 0.0, 1.5]);
    check(
        outlier,
        &e,
        &u,
        Status::Rejected,
        "position measurement refused: its NIS",
    );

    type Corrupt = fn(&mut RopeEstimator);
    let corrupt: [(Corrupt, Status, &str); 9] = [
        (
            |e| e.state.r_l = [0.0, 0.1, 1.0],
            Status::ControlFailed,
            "`r_l` is not a unit vector",
        ),
        (
            |e| e.state.omega_l = [0.0, 0.0, 0.5],
            Status::ControlFailed,
            "ω_l is not perpendicular to r_l",
        ),
        (
            |e| e.covariance[0][1] += 1e-3,
            Status::ControlFailed,
            "the covariance is not symmetric positive semi-definite",
        ),
        (
            |e| e.covariance[2][2] = -1e-3,
            Status::ControlFailed,
            "the covariance is not symmetric positive semi-definite",
        ),
        (
            |e| e.mode.slack = 2,
            Status::InvalidParams,
            "invalid parameter `mode.slack` = 2: must be 0 (taut) or 1 (slack)",
        ),
        (
            |e| e.mode.streak = 5,
            Status::InvalidParams,
            "invalid parameter `streak` = 5: must be below mode_samples",
        ),
        (
            |e| e.mode.tension = -1.0,
            Status::InvalidParams,
            "invalid parameter `tension` = -1",
        ),
        (
            |e| e.params.m = -1.0,
            Status::InvalidParams,
            "invalid parameter `m` = -1",
        ),
        (
            |e| e.params.mode_samples = 0,
            Status::InvalidParams,
            "invalid parameter `mode_samples` = 0",
        ),
    ];
    for (c, st, m) in corrupt {
        let mut bad = e;
        c(&mut bad);
        for call in CALLS {
            check(call, &bad, &u, st, m);
        }
    }
}

/// init and params_default check what they are given.
#[test]
fn init_and_the_default_parameters_check_what_they_are_given() {
    let mut e = filter();
    let before = bits(&e);
    let init = |p: &RopeEstimatorParams, x: &RopeEstimate, s: &RopeEstimatorSigmas, e: &mut _| {
        // SAFETY: valid pointers.
        let st = unsafe { slung_rope_estimator_init(p, x, s, e) };
        (st, last_error())
    };
    let mut s = sigmas();
    s.rope_angle = -0.1;
    let (st, m) = init(&params(), &hanging(), &s, &mut e);
    assert_eq!(st, Status::InvalidParams);
    assert_eq!(
        m,
        "invalid parameter `sigmas.rope_angle` = -0.1: must be finite and ≥ 0"
    );
    let mut x = hanging();
    x.r_l = [0.0, 0.0, 2.0];
    let (st, m) = init(&params(), &x, &sigmas(), &mut e);
    assert_eq!(st, Status::ControlFailed);
    assert!(
        m.starts_with("`r_l` is not a unit vector: ‖r_l‖ = 2"),
        "{m}"
    );
    x.r_l = [0.0, f64::NAN, 1.0];
    let (st, m) = init(&params(), &x, &sigmas(), &mut e);
    assert_eq!(st, Status::ControlFailed);
    assert_eq!(
        m,
        "non-finite input of slung_rope_estimator_init: `state.r_l[1]` = NaN"
    );
    let mut p = params();
    p.noise.accel = 0.0;
    let (st, m) = init(&p, &hanging(), &sigmas(), &mut e);
    assert_eq!(st, Status::InvalidParams);
    assert!(m.starts_with("invalid parameter `noise.accel` = 0"), "{m}");
    assert_eq!(bits(&e), before, "a refused init wrote the struct");

    let mut p = params();
    let kept = bits(&p);
    // SAFETY: a writable struct.
    let st = unsafe { slung_rope_estimator_params_default(9.81, 0.0, 0.15, 1.0, &mut p) };
    assert_eq!(st, Status::InvalidParams);
    assert!(last_error().starts_with("invalid parameter `m` = 0"));
    assert_eq!(bits(&p), kept);

    // A fresh filter: the runtime's, taut with the load's weight as its tension.
    let (st, _) = init(&params(), &hanging(), &sigmas(), &mut e);
    assert_eq!(st, Status::Ok);
    let mut rp = Params::new(9.81, 0.75, 0.15, 1.0);
    rp.position_delay = 0.01;
    let s = sigmas();
    let rs = Sigmas {
        p: s.p,
        v: s.v,
        rope_angle: s.rope_angle,
        rope_rate: s.rope_rate,
        accel_bias: s.accel_bias,
        thrust_scale: s.thrust_scale,
        d: s.d,
        d_vertical: s.d_vertical,
        vehicle_accel: s.vehicle_accel,
    };
    let f = Filter::new(
        rp,
        State::hanging(Vector3::new(0.0, 0.0, 1.5)),
        Filter::diagonal(&rs),
    )
    .unwrap();
    for i in 0..20 {
        for j in 0..20 {
            assert_eq!(e.covariance[i][j], f.covariance()[(i, j)]);
        }
    }
    assert_eq!(e.mode.slack, 0);
    assert_eq!(e.mode.tension, 0.15 * 9.81);
    assert_eq!((e.mode.streak, e.mode.streak_pull), (0, [0.0; 3]));
}

/// A struct the caller fills in itself (a covariance of its own, a mode kept from a run) is
/// a filter as good as init's: `check` accepts it and the calls run on it.
#[test]
fn a_struct_filled_in_by_the_caller_is_a_filter() {
    let mut e = filter();
    for (i, row) in e.covariance.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = if i == j { 1e-4 } else { 1e-6 };
        }
    }
    e.mode = RopeEstimatorMode {
        slack: 1,
        tension: 0.0,
        streak: 2,
        streak_pull: [0.1, 0.0, 1.0],
    };
    // SAFETY: a valid struct.
    assert_eq!(unsafe { slung_rope_estimator_check(&e) }, Status::Ok);
    let u = hover();
    let mut i = RopeEstimatorInnovation::default();
    let f = [0.0, 0.0, 9.81];
    // SAFETY: valid pointers.
    let st = unsafe { slung_rope_estimator_update_accelerometer(&mut e, &u, f.as_ptr(), &mut i) };
    assert_eq!(st, Status::Ok, "{}", last_error());
    // The third sample of the pull in a row, of 5: held.
    assert_eq!((e.mode.slack, e.mode.streak, i.applied), (1, 3, 0));
}

/// The runtime's filter of a struct (the C ABI's conversion, written again here).
fn runtime_filter(e: &RopeEstimator) -> Filter {
    let p = e.params;
    let n = p.noise;
    let mut params = Params::new(p.g, p.m, p.m_l, p.rope_length);
    params.position_delay = p.position_delay;
    params.noise = rt::Noise {
        accel: n.accel,
        position: n.position,
        hook: n.hook,
        load_position: n.load_position,
        vehicle_accel: n.vehicle_accel,
        load_accel: n.load_accel,
        accel_bias_walk: n.accel_bias_walk,
        thrust_scale_walk: n.thrust_scale_walk,
        disturbance_walk: n.disturbance_walk,
        disturbance_walk_vertical: n.disturbance_walk_vertical,
        vehicle_accel_walk: n.vehicle_accel_walk,
        slack_rope_rate: n.slack_rope_rate,
    };
    (params.slack_tension, params.mode_samples, params.gate) =
        (p.slack_tension, p.mode_samples, p.gate);
    (params.retension_angle, params.retension_rate) = (p.retension_angle, p.retension_rate);
    let x = e.state;
    let v = Vector3::from;
    let state = State {
        p: v(x.p),
        v: v(x.v),
        r_l: v(x.r_l),
        omega_l: v(x.omega_l),
        accel_bias: v(x.accel_bias),
        thrust_scale: x.thrust_scale,
        d: v(x.d),
        vehicle_accel: v(x.vehicle_accel),
    };
    let covariance = rt::Covariance::from_fn(|i, j| e.covariance[i][j]);
    let mode = rt::Mode {
        slack: e.mode.slack == 1,
        tension: e.mode.tension,
        streak: e.mode.streak,
        streak_pull: v(e.mode.streak_pull),
    };
    Filter::new(params, state, covariance)
        .unwrap()
        .with_mode(mode)
        .unwrap()
}

/// The struct's numbers as the runtime filter holds them.
fn same_as(e: &RopeEstimator, f: &Filter) -> bool {
    let x = f.state();
    let a = |v: &Vector3<f64>| [v.x, v.y, v.z];
    let m = f.mode();
    e.state.p == a(&x.p)
        && e.state.v == a(&x.v)
        && e.state.r_l == a(&x.r_l)
        && e.state.omega_l == a(&x.omega_l)
        && e.state.accel_bias == a(&x.accel_bias)
        && e.state.thrust_scale == x.thrust_scale
        && e.state.d == a(&x.d)
        && e.state.vehicle_accel == a(&x.vehicle_accel)
        && (0..20).all(|i| (0..20).all(|j| e.covariance[i][j] == f.covariance()[(i, j)]))
        && (e.mode.slack == 1, e.mode.tension, e.mode.streak) == (m.slack, m.tension, m.streak)
        && e.mode.streak_pull == a(&m.streak_pull)
}

/// One period (predict, the accelerometer, a position fix) on a struct.
fn period(e: &mut RopeEstimator, k: usize) {
    let u = hover();
    let wobble = 0.02 * (k as f64 * 0.3).sin();
    let f = [wobble, -wobble, 9.81 + wobble];
    let z = [0.0, 0.01 * wobble, 1.5];
    let mut i = RopeEstimatorInnovation::default();
    // SAFETY: valid pointers.
    unsafe {
        assert_eq!(slung_rope_estimator_predict(e, &u, 0.004), Status::Ok);
        let st = slung_rope_estimator_update_accelerometer(e, &u, f.as_ptr(), &mut i);
        assert_eq!(st, Status::Ok, "{}", last_error());
        let st = slung_rope_estimator_update_position(e, &u, z.as_ptr(), &mut i);
        assert_eq!(st, Status::Ok, "{}", last_error());
    }
}

/// The same period on the runtime's filter.
fn runtime_period(f: &mut Filter, k: usize) {
    let u = hover();
    let ru = Input::new(u.thrust, nalgebra::Matrix3::identity());
    let wobble = 0.02 * (k as f64 * 0.3).sin();
    f.predict(&ru, 0.004).unwrap();
    f.update_accelerometer(&ru, &Vector3::new(wobble, -wobble, 9.81 + wobble))
        .unwrap();
    f.update_position(&ru, &Vector3::new(0.0, 0.01 * wobble, 1.5))
        .unwrap();
}

/// A struct that is what the last call on this thread wrote runs on the filter that wrote
/// it: the results are the runtime's filter's kept from call to call, bit for bit. Checked in
/// full at every call instead (each call on a thread of its own, which has kept nothing), the
/// results differ from those only in the last bits (a rebuild renormalises r_l and ω_l).
/// Several structs on one thread each run on their own filter.
#[test]
fn a_struct_the_library_wrote_runs_on_its_kept_filter_bit_for_bit() {
    let mut start = std::mem::MaybeUninit::uninit();
    // SAFETY: valid inputs, a writable struct.
    let st =
        unsafe { slung_rope_estimator_init(&params(), &hanging(), &sigmas(), start.as_mut_ptr()) };
    assert_eq!(st, Status::Ok);
    // SAFETY: written on Ok.
    let start = unsafe { start.assume_init() };
    let mut kept = runtime_filter(&start);
    let mut e = start;
    // A struct checked in full at every call: each call on a fresh thread.
    let mut rebuilt = start;
    // Another filter interleaved on this thread (a thread keeps two), as the runtime's.
    let mut others = [start];
    others[0].state.p[1] = 1e-3;
    let mut other_filters = others.map(|o| runtime_filter(&o));
    let mut worst: f64 = 0.0;
    for k in 0..200 {
        period(&mut e, k);
        runtime_period(&mut kept, k);
        assert!(same_as(&e, &kept), "period {k}");
        for (o, f) in others.iter_mut().zip(&mut other_filters) {
            period(o, k);
            runtime_period(f, k);
        }
        std::thread::scope(|s| {
            s.spawn(|| period(&mut rebuilt, k));
        });
        let a = rebuilt.covariance.iter().flatten();
        let b = e.covariance.iter().flatten();
        let c = rebuilt.state.r_l.iter().chain(&rebuilt.state.p);
        let d = e.state.r_l.iter().chain(&e.state.p);
        for (x, y) in a.chain(c).zip(b.chain(d)) {
            worst = worst.max((x - y).abs());
        }
    }
    // The other filter, rebuilt from its struct at its first call only (an edited copy),
    // kept after it: to the last bits of the runtime's.
    for (o, f) in others.iter().zip(&other_filters) {
        for (x, y) in o.state.p.iter().zip(&f.state().p) {
            assert!((x - y).abs() < 1e-12, "{x} {y}");
        }
    }
    assert!(worst < 1e-12, "rebuilt at every call: {worst:e} off");
    println!("rebuilt at every call against kept: {worst:e}");
    // A struct the caller edits is the caller's: the next call runs on what it holds.
    let mut edited = e;
    edited.state.p[0] += 2e-3;
    edited.params.gate = 50.0;
    let mut f = runtime_filter(&edited);
    period(&mut edited, 0);
    runtime_period(&mut f, 0);
    assert!(same_as(&edited, &f));
    assert_eq!(edited.params.gate, 50.0);
}

/// The cost of a call through the C struct against the runtime's filter kept in Rust: with
/// the struct the last call wrote (it runs on the kept filter), and checked in full at every
/// call (one bit of p changed before each); and the parts of the full check
/// (`slung_rope_estimator_check`: the finiteness pass, the runtime's `new` and `with_mode`, whose
/// positive semi-definiteness check is a Cholesky factorisation; the covariance's symmetric
/// eigenvalues, what it used to take, for scale). Release only:
/// `cargo test -p slung-c --release --test capi estimator:: -- --ignored --nocapture`.
#[test]
#[ignore = "timing; run in release"]
fn the_cost_of_checking_the_struct_at_every_call() {
    use std::hint::black_box;
    use std::time::Instant;
    const N: usize = 20_000;
    let time = |label: &str, f: &mut dyn FnMut(usize)| -> f64 {
        for k in 0..N / 10 {
            f(k);
        }
        let t = Instant::now();
        for k in 0..N {
            f(k);
        }
        let us = t.elapsed().as_secs_f64() * 1e6 / N as f64;
        println!("{label:<62} {us:8.3} µs");
        us
    };
    let e0 = filter();
    let mut kept = runtime_filter(&e0);
    let rust = time(
        "a period (3 calls), the runtime's filter in Rust",
        &mut |k| {
            runtime_period(black_box(&mut kept), k);
        },
    );
    let mut e = e0;
    let fast = time("a period through the C ABI, the struct kept", &mut |k| {
        period(black_box(&mut e), k);
    });
    let mut e = e0;
    let full = time(
        "a period through the C ABI, checked in full at each call",
        &mut |k| {
            let u = hover();
            let f = [0.0, 0.0, 9.81];
            let z = [0.0, 0.0, 1.5];
            let mut i = RopeEstimatorInnovation::default();
            let flip = |e: &mut RopeEstimator| {
                e.state.p[0] = f64::from_bits(e.state.p[0].to_bits() ^ (k as u64 & 1 | 2));
            };
            // SAFETY: valid pointers.
            unsafe {
                flip(&mut e);
                assert_eq!(slung_rope_estimator_predict(&mut e, &u, 0.004), Status::Ok);
                flip(&mut e);
                let st = slung_rope_estimator_update_accelerometer(&mut e, &u, f.as_ptr(), &mut i);
                assert_eq!(st, Status::Ok);
                flip(&mut e);
                let st = slung_rope_estimator_update_position(&mut e, &u, z.as_ptr(), &mut i);
                assert_eq!(st, Status::Ok);
            }
        },
    );
    let check = time(
        "slung_rope_estimator_check (the full check alone)",
        &mut |_| {
            // SAFETY: a valid struct.
            assert_eq!(
                unsafe { slung_rope_estimator_check(black_box(&e0)) },
                Status::Ok
            );
        },
    );
    let parts = runtime_filter(&e0);
    let (rp, rx, rcov, rmode) = (
        *parts.params(),
        *parts.state(),
        *parts.covariance(),
        parts.mode(),
    );
    let new = time("  of which the runtime's new + with_mode", &mut |_| {
        let f = Filter::new(black_box(rp), black_box(rx), black_box(rcov)).unwrap();
        black_box(f.with_mode(rmode).unwrap());
    });
    let eigen = time(
        "  the covariance's symmetric eigenvalues, for scale",
        &mut |_| {
            black_box(black_box(rcov).symmetric_eigenvalues());
        },
    );
    let chol = time("  (a Cholesky factorization of it, for scale)", &mut |_| {
        black_box(black_box(rcov).cholesky());
    });
    let mut l = RopeEstimatorLoad::default();
    let load_kept = time("slung_rope_estimator_load, the struct kept", &mut |_| {
        // SAFETY: valid pointers.
        assert_eq!(
            unsafe { slung_rope_estimator_load(black_box(&e), &mut l) },
            Status::Ok
        );
    });
    let load_rust = time("the runtime's load", &mut |_| {
        black_box(black_box(&kept).load());
    });
    println!(
        "\nper call: the runtime's filter {:.3} µs; the C ABI +{:.3} µs with the struct kept \
         ({:.0} %), +{:.3} µs checked in full ({:.0} %); the check {check:.3} µs, the \
         runtime's new {new:.3} µs, its eigenvalues {eigen:.3} µs (Cholesky {chol:.3} µs); \
         load {load_rust:.3} µs in Rust, {load_kept:.3} µs through the C ABI",
        rust / 3.0,
        (fast - rust) / 3.0,
        100.0 * (fast - rust) / rust,
        (full - rust) / 3.0,
        100.0 * (full - rust) / rust,
    );
}
