//! The calls that the flight build (src/main.rs, for Cortex-M4F/M7, `thumbv7em-none-eabihf`)
//! measures: no std, no allocation. Each `slung_flight_*` function below is one call of a
//! controller on fixed inputs; `flight/count_instructions.py` runs each in an emulated
//! Cortex-M and counts the instructions it executes (docs/flight.md), and checks its result
//! against [`SLUNG_FLIGHT_EXPECTED_BITS`], which the host test below checks on the host.
//!
//! - [`slung_flight_gen_c3_f32`], [`slung_flight_gen_linear_f32`]: the generated f32 load
//!   command (`eval_command_f32`) of the bounded law with the c3 shaping set, and of the
//!   linear law: what a flight loop without nalgebra calls (single-precision FPU).
//! - [`slung_flight_runtime_c3_f64`], [`slung_flight_runtime_linear_f64`]: the typed runtime's
//!   `load::Controller::control` in f64 with its input and output checks (software
//!   double precision on a Cortex-M4F), on a controller built once by [`slung_flight_init`].
//! - [`slung_flight_gen_lq_c5_rates_f32`], [`slung_flight_gen_lq_c5_torque_f32`],
//!   [`slung_flight_gen_lq_smooth_rates_f32`], [`slung_flight_gen_lq_smooth_torque_f32`]: what
//!   flies on a quadrotor, the generated f32 commands of `load_quadrotor` (thrust with body
//!   rates, `eval_rates_command_f32`, or with body torque, `eval_torque_command_f32`) of the
//!   bounded law with the c5 and the smooth shaping sets.
//!
//! - `slung_flight_gen_team_n3_c5_rates_f32` (behind the `team` feature): the generated f32
//!   rates command of three vehicles on one load (`load_team_n3`), bounded law with c5.
//!
//! Each takes the index of its inputs (`case`, see [`CASES`]), returns one number of the
//! command (the load calls the tension T_l, NaN for a runtime error; the quadrotor calls the
//! first component of the body rates or of the torque, the end of their chains) and keeps the
//! whole command alive through `black_box`, so nothing of the call is optimised away.

#![no_std]

use core::hint::black_box;

mod estimator;
pub use estimator::{slung_flight_estimator_period_f64, slung_flight_gen_estimator_models_f32};

// Three vehicles on one load: ~31 MB of generated chains to compile, behind `team`
// (docs/flight.md gives the build time).
#[cfg(feature = "team")]
mod team;
#[cfg(feature = "team")]
pub use team::{slung_flight_gen_team_n3_c5_rates_f32, SLUNG_FLIGHT_TEAM_EXPECTED_BITS};

use nalgebra::Vector3;
use slung_generated::load as gen;
use slung_generated::load_quadrotor as lq;
use slung_runtime::{load, Observer, PositionLaw, Shaping};

const G: f64 = 9.81;
const M: f64 = 1.0;
const M_L: f64 = 0.3;
const ROPE_LENGTH: f64 = 1.2;
const K_R: f64 = 2.0;
const W_R: f64 = 1.5;
const K_W: f64 = 3.0;
const W_W: f64 = 0.8;
const K_BOUNDED: f64 = 1.0;
const K1: f64 = 1.0;
const K2: f64 = 1.5;

/// The inputs of one call: the load's state and the reference jet (p* and its derivatives up
/// to the fourth). r_l is a unit vector and ω_l ⊥ r_l; no operand is zero, as software floating
/// point takes shortcuts on zeros.
pub struct Case {
    pub p_l: [f64; 3],
    pub v_l: [f64; 3],
    pub r_l: [f64; 3],
    pub omega_l: [f64; 3],
    pub jet: [[f64; 3]; load::JET_LEN],
}

const JET: [[f64; 3]; load::JET_LEN] = [
    [0.5, 0.2, -0.1],
    [0.1, 0.3, 0.05],
    [-0.2, 0.05, 0.1],
    [0.01, -0.02, 0.03],
    [0.002, 0.001, -0.003],
];

/// Case 0: near the reference (every shaping function on its inner piece); case 1: 2 m away
/// and moving off, e_p = (2, −1.7, 1.1) (the bounded law's σ saturated on x and y, on its
/// rising piece on z).
pub const CASES: [Case; 2] = [
    Case {
        p_l: [0.3, -0.2, 0.1],
        v_l: [0.1, 0.05, -0.2],
        r_l: [0.6, 0.0, 0.8],
        omega_l: [0.4, 0.3, -0.3],
        jet: JET,
    },
    Case {
        p_l: [2.5, -1.5, 1.0],
        v_l: [0.8, -0.6, 0.4],
        r_l: [0.0, 0.6, 0.8],
        omega_l: [0.5, 0.4, -0.3],
        jet: JET,
    },
];

const fn f32s(v: [f64; 3]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

const fn state_f32(c: &Case) -> gen::State<f32> {
    gen::State {
        p_l: f32s(c.p_l),
        v_l: f32s(c.v_l),
        r_l: f32s(c.r_l),
        omega_l: f32s(c.omega_l),
        // The observers off (Observer::OFF): ξ = 0; the plant's d, a unknown to the controller.
        xi_d: [0.0; 3],
        xi_a: [0.0; 3],
        d: [0.0; 3],
        a: [0.0; 3],
    }
}

const fn jet_f32(c: &Case) -> [[f32; 3]; load::JET_LEN] {
    let j = &c.jet;
    [f32s(j[0]), f32s(j[1]), f32s(j[2]), f32s(j[3]), f32s(j[4])]
}

static STATES_F32: [gen::State<f32>; 2] = [state_f32(&CASES[0]), state_f32(&CASES[1])];
static JETS_F32: [[[f32; 3]; load::JET_LEN]; 2] = [jet_f32(&CASES[0]), jet_f32(&CASES[1])];

static PARAMS_C3_F32: gen::bounded_c3::Params<f32> = gen::bounded_c3::Params {
    g: G as f32,
    m: M as f32,
    m_l: M_L as f32,
    rope_length: ROPE_LENGTH as f32,
    k_r: K_R as f32,
    w_r: W_R as f32,
    k_w: K_W as f32,
    w_w: W_W as f32,
    k_d: Observer::OFF.k_d as f32,
    d_max: Observer::OFF.d_max as f32,
    k_a: Observer::OFF.k_a as f32,
    a_max: Observer::OFF.a_max as f32,
    k: K_BOUNDED as f32,
};

static PARAMS_LINEAR_F32: gen::linear::Params<f32> = gen::linear::Params {
    g: G as f32,
    m: M as f32,
    m_l: M_L as f32,
    rope_length: ROPE_LENGTH as f32,
    k_r: K_R as f32,
    w_r: W_R as f32,
    k_w: K_W as f32,
    w_w: W_W as f32,
    k_d: Observer::OFF.k_d as f32,
    d_max: Observer::OFF.d_max as f32,
    k_a: Observer::OFF.k_a as f32,
    a_max: Observer::OFF.a_max as f32,
    k1: K1 as f32,
    k2: K2 as f32,
};

/// The generated f32 load command, bounded law (4.2) with the c3 shaping set.
#[no_mangle]
#[inline(never)]
pub extern "C" fn slung_flight_gen_c3_f32(case: usize) -> f32 {
    let case = case.min(CASES.len() - 1);
    let cmd = gen::bounded_c3::eval_command_f32(
        black_box(&PARAMS_C3_F32),
        black_box(&STATES_F32[case]),
        black_box(&JETS_F32[case]),
    );
    black_box(cmd).tension
}

/// The generated f32 load command, linear law.
#[no_mangle]
#[inline(never)]
pub extern "C" fn slung_flight_gen_linear_f32(case: usize) -> f32 {
    let case = case.min(CASES.len() - 1);
    let cmd = gen::linear::eval_command_f32(
        black_box(&PARAMS_LINEAR_F32),
        black_box(&STATES_F32[case]),
        black_box(&JETS_F32[case]),
    );
    black_box(cmd).tension
}

// The load_quadrotor calls' parameters: the acceptance vehicle and gains of sim/tests/common/
// (a 0.75 kg quadrotor, a 0.15 kg load on 1 m; k, k_r, k_w as for the load above), with the
// heading ψ* = 0.3 of runtime/tests/flight_command.rs (no operand zero).
const LQ_M: f64 = 0.75;
const LQ_M_L: f64 = 0.15;
const LQ_ROPE_LENGTH: f64 = 1.0;
const LQ_W_R: f64 = 15.0;
const LQ_W_W: f64 = 1.0;
const LQ_K_B: f64 = 10.0;
const LQ_W_B: f64 = 3.0;
const LQ_K_YAW: f64 = 1.0;
const LQ_YAW: f64 = 0.3;
const LQ_K_OMEGA: f64 = 25.0;
const LQ_W_OMEGA: f64 = 0.5;
const LQ_INERTIA: [f64; 3] = [0.0053, 0.0049, 0.0098];

/// The vehicle's attitude in both cases (row-major): the rotation of the unit quaternion
/// (20, 1, 2, 6)/21, tilted 12°, every entry non-zero.
pub(crate) const ROT: [f64; 9] = [
    361.0 / 441.0,
    -236.0 / 441.0,
    92.0 / 441.0,
    244.0 / 441.0,
    367.0 / 441.0,
    -16.0 / 441.0,
    -68.0 / 441.0,
    64.0 / 441.0,
    431.0 / 441.0,
];

/// The vehicle's body rates of cases 0 and 1.
const OMEGA: [[f64; 3]; 2] = [[0.2, -0.15, 0.1], [0.8, -0.6, 0.4]];

/// p*⁽⁵⁾ and p*⁽⁶⁾, which the quadrotor's chains need beyond the load's jet.
const JET_TAIL: [[f64; 3]; 2] = [[0.0004, -0.0002, 0.0001], [0.00005, 0.00003, -0.00002]];

const fn lq_state_f32(case: usize) -> lq::State<f32> {
    let c = &CASES[case];
    let mut rot = [0.0; 9];
    let mut i = 0;
    while i < 9 {
        rot[i] = ROT[i] as f32;
        i += 1;
    }
    lq::State {
        p_l: f32s(c.p_l),
        v_l: f32s(c.v_l),
        r_l: f32s(c.r_l),
        omega_l: f32s(c.omega_l),
        rot,
        omega: f32s(OMEGA[case]),
        // The observers off, as for the load.
        xi_d: [0.0; 3],
        xi_a: [0.0; 3],
        d: [0.0; 3],
        a: [0.0; 3],
    }
}

const fn lq_jet_f32(c: &Case) -> [[f32; 3]; lq::P_STAR_ORDER + 1] {
    let j = &c.jet;
    [
        f32s(j[0]),
        f32s(j[1]),
        f32s(j[2]),
        f32s(j[3]),
        f32s(j[4]),
        f32s(JET_TAIL[0]),
        f32s(JET_TAIL[1]),
    ]
}

static LQ_STATES_F32: [lq::State<f32>; 2] = [lq_state_f32(0), lq_state_f32(1)];
static LQ_JETS_F32: [[[f32; 3]; lq::P_STAR_ORDER + 1]; 2] =
    [lq_jet_f32(&CASES[0]), lq_jet_f32(&CASES[1])];

/// The parameters of a bounded `load_quadrotor` instance in f32 (every bounded instance has
/// the same fields).
macro_rules! lq_bounded_params_f32 {
    ($instance:ident) => {
        lq::$instance::Params {
            g: G as f32,
            m: LQ_M as f32,
            m_l: LQ_M_L as f32,
            rope_length: LQ_ROPE_LENGTH as f32,
            k_r: K_R as f32,
            w_r: LQ_W_R as f32,
            k_w: K_W as f32,
            w_w: LQ_W_W as f32,
            k_b: LQ_K_B as f32,
            w_b: LQ_W_B as f32,
            k_yaw: LQ_K_YAW as f32,
            yaw: LQ_YAW as f32,
            k_omega: LQ_K_OMEGA as f32,
            w_omega: LQ_W_OMEGA as f32,
            j1: LQ_INERTIA[0] as f32,
            j2: LQ_INERTIA[1] as f32,
            j3: LQ_INERTIA[2] as f32,
            k_d: Observer::OFF.k_d as f32,
            d_max: Observer::OFF.d_max as f32,
            k_a: Observer::OFF.k_a as f32,
            a_max: Observer::OFF.a_max as f32,
            k: K_BOUNDED as f32,
        }
    };
}

static PARAMS_LQ_C5_F32: lq::bounded_c5::Params<f32> = lq_bounded_params_f32!(bounded_c5);
static PARAMS_LQ_SMOOTH_F32: lq::bounded_smooth::Params<f32> =
    lq_bounded_params_f32!(bounded_smooth);

/// One measured call of a generated f32 `load_quadrotor` command: `$eval` of `$instance` with
/// `$params` on the inputs of `case`, returning the first component of `$out`.
macro_rules! lq_command_f32 {
    ($(#[$doc:meta])* $name:ident: $instance:ident::$eval:ident($params:ident).$out:ident) => {
        $(#[$doc])*
        #[no_mangle]
        #[inline(never)]
        pub extern "C" fn $name(case: usize) -> f32 {
            let case = case.min(CASES.len() - 1);
            let cmd = lq::$instance::$eval(
                black_box(&$params),
                black_box(&LQ_STATES_F32[case]),
                black_box(&LQ_JETS_F32[case]),
            );
            black_box(cmd).$out[0]
        }
    };
}

lq_command_f32! {
    /// The generated f32 quadrotor command with body rates, bounded law with the c5 shaping set.
    slung_flight_gen_lq_c5_rates_f32:
        bounded_c5::eval_rates_command_f32(PARAMS_LQ_C5_F32).body_rates
}
lq_command_f32! {
    /// The generated f32 quadrotor command with body torque, bounded law with c5.
    slung_flight_gen_lq_c5_torque_f32:
        bounded_c5::eval_torque_command_f32(PARAMS_LQ_C5_F32).torque
}
lq_command_f32! {
    /// The generated f32 quadrotor command with body rates, bounded law with the smooth set.
    slung_flight_gen_lq_smooth_rates_f32:
        bounded_smooth::eval_rates_command_f32(PARAMS_LQ_SMOOTH_F32).body_rates
}
lq_command_f32! {
    /// The generated f32 quadrotor command with body torque, bounded law with the smooth set.
    slung_flight_gen_lq_smooth_torque_f32:
        bounded_smooth::eval_torque_command_f32(PARAMS_LQ_SMOOTH_F32).torque
}

fn params(law: PositionLaw) -> load::Params {
    load::Params {
        g: G,
        m: M,
        m_l: M_L,
        rope_length: ROPE_LENGTH,
        k_r: K_R,
        w_r: W_R,
        k_w: K_W,
        w_w: W_W,
        law,
        observer: Observer::OFF,
    }
}

/// The controllers, built once by [`slung_flight_init`] (written before any read, by one
/// thread: there is no other).
static mut CONTROLLERS: Option<[load::Controller; 2]> = None;

/// Builds the two runtime controllers (validating their parameters); false if either is
/// rejected.
#[no_mangle]
#[inline(never)]
pub extern "C" fn slung_flight_init() -> bool {
    let bounded = PositionLaw::Bounded {
        k: K_BOUNDED,
        shaping: Shaping::C3,
    };
    let linear = PositionLaw::Linear { k1: K1, k2: K2 };
    let built = match (
        load::Controller::new(black_box(params(bounded))),
        load::Controller::new(black_box(params(linear))),
    ) {
        (Ok(b), Ok(l)) => Some([b, l]),
        _ => None,
    };
    // SAFETY: single-threaded, no interrupt reads CONTROLLERS.
    unsafe { CONTROLLERS = built };
    estimator::init() && built.is_some()
}

fn runtime_control(which: usize, case: usize) -> f64 {
    // SAFETY: single-threaded; CONTROLLERS is only written by slung_flight_init.
    let Some(Some(controllers)) = (unsafe { (&raw const CONTROLLERS).as_ref() }) else {
        return f64::NAN;
    };
    let c = &CASES[case.min(CASES.len() - 1)];
    let state = load::State {
        p_l: Vector3::from(c.p_l),
        v_l: Vector3::from(c.v_l),
        r_l: Vector3::from(c.r_l),
        omega_l: Vector3::from(c.omega_l),
    };
    let reference = load::Reference {
        jet: c.jet.map(Vector3::from),
    };
    match controllers[which].control(black_box(&state), black_box(&reference)) {
        Ok(cmd) => black_box(cmd).tension,
        Err(e) => {
            black_box(e);
            f64::NAN
        }
    }
}

/// The runtime's `load::Controller::control` in f64, bounded law with c3.
#[no_mangle]
#[inline(never)]
pub extern "C" fn slung_flight_runtime_c3_f64(case: usize) -> f64 {
    runtime_control(0, case)
}

/// The runtime's `load::Controller::control` in f64, linear law.
#[no_mangle]
#[inline(never)]
pub extern "C" fn slung_flight_runtime_linear_f64(case: usize) -> f64 {
    runtime_control(1, case)
}

/// The number that each call returns on the host, as `to_bits` (the f32 ones widened):
/// `[gen_c3_f32, gen_linear_f32, runtime_c3_f64, runtime_linear_f64, gen_lq_c5_rates_f32,
/// gen_lq_c5_torque_f32, gen_lq_smooth_rates_f32, gen_lq_smooth_torque_f32,
/// estimator_period_f64, gen_estimator_models_f32]`, each for case 0 and 1.
/// `flight/count_instructions.py` reads it from the ELF and wants the same bits from the
/// emulated calls; `cargo test --target x86_64-unknown-linux-gnu` (in flight/) checks it on
/// the host and prints the bits to put here when the generated chains change.
#[no_mangle]
#[used]
pub static SLUNG_FLIGHT_EXPECTED_BITS: [[u64; 2]; 10] = [
    [0x41020C4B, 0x40F007E6],
    [0x41011688, 0x4107CEDA],
    [0x40204189374BC6A8, 0x401E00FC83DFD594],
    [0x402022D0E560418A, 0x4020F9DB22D0E560],
    [0xC1D889DE, 0xC162021A],
    [0xC0739647, 0xBFE44391],
    [0xC1D84EDB, 0xC15827C2],
    [0xC06739F7, 0xC006B2BE],
    [0xBF6117551C8C277B, 0x3FE553424CEBC1C6],
    [0xBFFB2D52, 0xBE9AF334],
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_host_computes_the_expected_results() {
        assert!(slung_flight_init());
        let host: [[u64; 2]; 10] = core::array::from_fn(|call| {
            core::array::from_fn(|case| match call {
                0 => slung_flight_gen_c3_f32(case).to_bits() as u64,
                1 => slung_flight_gen_linear_f32(case).to_bits() as u64,
                2 => slung_flight_runtime_c3_f64(case).to_bits(),
                3 => slung_flight_runtime_linear_f64(case).to_bits(),
                4 => slung_flight_gen_lq_c5_rates_f32(case).to_bits() as u64,
                5 => slung_flight_gen_lq_c5_torque_f32(case).to_bits() as u64,
                6 => slung_flight_gen_lq_smooth_rates_f32(case).to_bits() as u64,
                7 => slung_flight_gen_lq_smooth_torque_f32(case).to_bits() as u64,
                8 => slung_flight_estimator_period_f64(case).to_bits(),
                _ => slung_flight_gen_estimator_models_f32(case).to_bits() as u64,
            })
        });
        assert_eq!(
            host, SLUNG_FLIGHT_EXPECTED_BITS,
            "SLUNG_FLIGHT_EXPECTED_BITS should be {host:#x?}"
        );
    }

    #[cfg(feature = "team")]
    #[test]
    fn the_host_computes_the_expected_team_results() {
        let host: [[u64; 2]; 1] = [core::array::from_fn(|case| {
            slung_flight_gen_team_n3_c5_rates_f32(case).to_bits() as u64
        })];
        assert_eq!(
            host, SLUNG_FLIGHT_TEAM_EXPECTED_BITS,
            "SLUNG_FLIGHT_TEAM_EXPECTED_BITS should be {host:#x?}"
        );
    }
}
