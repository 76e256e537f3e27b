//! The rope estimator on the flight computer: one filter period of the runtime's f64 filter
//! (predict 2 ms, an accelerometer update, a vehicle position update) and, for the split, the
//! generated f32 models that period evaluates (the process model at RK4's four stages, the
//! accelerometer and the position models).

use core::hint::black_box;

use nalgebra::{Matrix3, Vector3};
use slung_generated::rope_estimator::{self as gen, default as model};
use slung_runtime::estimator::{Input, Params, RopeEstimator, Sigmas, State};

/// The filter's step: a 500 Hz IMU.
const DT: f64 = 0.002;

/// The acceptance vehicle (m 0.75 kg, m_l 0.15 kg, L 1 m) and a 10 ms position latency.
fn params() -> Params {
    let mut p = Params::new(9.81, 0.75, 0.15, 1.0);
    p.position_delay = 0.01;
    p
}

/// Case 0: the load hanging, the vehicle level and still; case 1: the rope 37° off and
/// swinging, the vehicle tilted and moving. Each with the measurements the filter gets.
struct Case {
    state: State,
    thrust: f64,
    specific_force: [f64; 3],
    position: [f64; 3],
}

fn cases() -> [Case; 2] {
    let tilted = Matrix3::from_row_slice(&super::ROT);
    [
        Case {
            state: State::hanging(Vector3::new(0.1, -0.2, 1.5)),
            thrust: 8.83,
            specific_force: [0.01, -0.02, 9.8],
            position: [0.1005, -0.1998, 1.5002],
        },
        Case {
            state: State {
                v: Vector3::new(0.4, -0.3, 0.1),
                r_l: Vector3::new(0.6, 0.0, 0.8),
                omega_l: Vector3::new(0.4, 0.3, -0.3),
                ..State::hanging(Vector3::new(1.0, 0.5, 2.0))
            },
            thrust: 9.4,
            specific_force: (tilted.transpose() * Vector3::new(0.9, 0.1, 10.5)).into(),
            position: [0.997, 0.503, 1.999],
        },
    ]
}

/// The filters at each case, built once by [`init`] (written before any read, by one
/// thread: there is no other).
static mut FILTERS: Option<[RopeEstimator; 2]> = None;

/// Builds the filters (validating the parameters, the state and the covariance).
pub fn init() -> bool {
    let c = cases();
    let cov = RopeEstimator::diagonal(&Sigmas::default());
    let built = match (
        RopeEstimator::new(black_box(params()), c[0].state, cov),
        RopeEstimator::new(black_box(params()), c[1].state, cov),
    ) {
        (Ok(a), Ok(b)) => Some([a, b]),
        _ => None,
    };
    let ok = built.is_some();
    // SAFETY: single-threaded, no interrupt reads FILTERS.
    unsafe { FILTERS = built };
    ok
}

fn input(case: usize, thrust: f64) -> Input {
    let rot = if case == 0 {
        Matrix3::identity()
    } else {
        Matrix3::from_row_slice(&super::ROT)
    };
    Input::new(thrust, rot)
}

/// One filter period on a copy of filter `case`: r_l's first component after it (NaN if a
/// step is refused).
#[no_mangle]
#[inline(never)]
pub extern "C" fn slung_flight_estimator_period_f64(case: usize) -> f64 {
    // SAFETY: single-threaded; FILTERS is only written by init.
    let Some(Some(filters)) = (unsafe { (&raw const FILTERS).as_ref() }) else {
        return f64::NAN;
    };
    let case = case.min(1);
    let c = &cases()[case];
    let mut f = black_box(filters[case].clone());
    let u = input(case, c.thrust);
    let period = f
        .predict(&u, DT)
        .and_then(|()| f.update_accelerometer(&u, &Vector3::from(c.specific_force)))
        .and_then(|_| f.update_position(&u, &Vector3::from(c.position)));
    match period {
        Ok(i) => {
            black_box(i);
            black_box(&f).state().r_l.x
        }
        Err(e) => {
            black_box(e);
            f64::NAN
        }
    }
}

fn f32s(v: [f64; 3]) -> [f32; 3] {
    v.map(|x| x as f32)
}

/// The generated f32 models of one period at case `case`: the process model four times, the
/// accelerometer and the position models; the sum of a component of each.
#[no_mangle]
#[inline(never)]
pub extern "C" fn slung_flight_gen_estimator_models_f32(case: usize) -> f32 {
    let case = case.min(1);
    let c = &cases()[case];
    let x = &c.state;
    let u = input(case, c.thrust);
    let p = params();
    let k = model::Params::<f32> {
        g: p.g as f32,
        m: p.m as f32,
        m_l: p.m_l as f32,
        rope_length: p.rope_length as f32,
        delay: p.position_delay as f32,
    };
    let s = gen::State::<f32> {
        p: f32s(x.p.into()),
        v: f32s(x.v.into()),
        r_l: f32s(x.r_l.into()),
        omega_l: f32s(x.omega_l.into()),
        accel_bias: [0.0; 3],
        thrust_scale: 1.0,
        d: [0.0; 3],
        thrust: u.thrust as f32,
        rot: core::array::from_fn(|i| u.rot[(i / 3, i % 3)] as f32),
        vehicle_accel: [0.0; 3],
    };
    let (k, s) = (black_box(k), black_box(s));
    let mut sum = 0.0;
    for _ in 0..4 {
        sum += black_box(model::eval_process_model_f32(&k, &s)).omega_l_dot[0];
    }
    sum += black_box(model::eval_accelerometer_model_f32(&k, &s)).specific_force_wrt_r_l[0];
    sum + black_box(model::eval_position_model_f32(&k, &s)).position_fix_wrt_r_l[0]
}
