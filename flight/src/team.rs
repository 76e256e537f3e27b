//! Three vehicles on one load (`load_team_n3`, behind this crate's `team` feature): the
//! generated f32 rates command (thrust and body rates per vehicle, `eval_rates_command_f32`)
//! of the bounded law with the c5 shaping set, as each vehicle's flight computer would run it
//! for the team (the controller is centralized: every vehicle's command reads every rope).
//! Like the single vehicle's `slung_flight_gen_lq_c5_rates_f32`, with the observers off and
//! the same load states, jet and attitude: rope i and vehicle i are the single vehicle's
//! turned about the vertical by 2πi/3.

use core::hint::black_box;

use slung_generated::load_team_n3 as team;
use slung_runtime::Observer;

use crate::{f32s, CASES, G, JET_TAIL, K_BOUNDED, K_R, K_W, OMEGA, ROT};
use crate::{LQ_INERTIA, LQ_K_B, LQ_K_OMEGA, LQ_K_YAW, LQ_ROPE_LENGTH, LQ_W_B, LQ_W_OMEGA};
use crate::{LQ_M, LQ_W_R, LQ_W_W, LQ_YAW};

/// The vehicles.
const N: usize = 3;
/// A 1 kg load, which no single 0.75 kg vehicle of this build would carry (sim/tests/sim_team.rs).
const TEAM_M_L: f64 = 1.0;
/// s = tan 30° · m_l g / N: the ropes 30° from vertical at hover, as in sim/tests/sim_team.rs.
const TEAM_SPREAD: f64 = 0.577_350_269_189_625_8 * TEAM_M_L * G / N as f64;

/// cos and sin of 2πi/3, i = 0, 1, 2.
const TURN: [(f64, f64); N] = [
    (1.0, 0.0),
    (-0.5, 0.866_025_403_784_438_6),
    (-0.5, -0.866_025_403_784_438_6),
];

const fn turned(i: usize, v: [f64; 3]) -> [f64; 3] {
    let (c, s) = TURN[i];
    [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
}

/// Vehicle i's attitude: the single vehicle's turned about the vertical, Rz(2πi/3) R,
/// row-major.
const fn turned_rot(i: usize) -> [f32; 9] {
    let mut out = [0.0; 9];
    let mut col = 0;
    while col < 3 {
        let v = turned(i, [ROT[col], ROT[3 + col], ROT[6 + col]]);
        out[col] = v[0] as f32;
        out[3 + col] = v[1] as f32;
        out[6 + col] = v[2] as f32;
        col += 1;
    }
    out
}

const fn state_f32(case: usize) -> team::State<f32> {
    let c = &CASES[case];
    let mut s = team::State {
        p_l: f32s(c.p_l),
        v_l: f32s(c.v_l),
        r: [[0.0; 3]; N],
        omega: [[0.0; 3]; N],
        // The observers off, as for the single vehicle: ξ = 0, d and a unknown.
        xi_d: [0.0; 3],
        xi_a: [[0.0; 3]; N],
        rot: [[0.0; 9]; N],
        omega_body: [[0.0; 3]; N],
        d: [0.0; 3],
        a: [[0.0; 3]; N],
    };
    let mut i = 0;
    while i < N {
        s.r[i] = f32s(turned(i, c.r_l));
        s.omega[i] = f32s(turned(i, c.omega_l));
        s.rot[i] = turned_rot(i);
        s.omega_body[i] = f32s(OMEGA[case]);
        i += 1;
    }
    s
}

const fn jet_f32(case: usize) -> [[f32; 3]; team::P_STAR_ORDER + 1] {
    let j = &CASES[case].jet;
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

static STATES_F32: [team::State<f32>; 2] = [state_f32(0), state_f32(1)];
static JETS_F32: [[[f32; 3]; team::P_STAR_ORDER + 1]; 2] = [jet_f32(0), jet_f32(1)];

static PARAMS_C5_F32: team::bounded_c5::Params<f32> = team::bounded_c5::Params {
    g: G as f32,
    m: [LQ_M as f32; N],
    m_l: TEAM_M_L as f32,
    rope_length: [LQ_ROPE_LENGTH as f32; N],
    share: [1.0; N],
    spread: TEAM_SPREAD as f32,
    spread_yaw: 0.0,
    k_r: K_R as f32,
    w_r: LQ_W_R as f32,
    k_w: K_W as f32,
    w_w: LQ_W_W as f32,
    k_d: Observer::OFF.k_d as f32,
    d_max: Observer::OFF.d_max as f32,
    k_a: Observer::OFF.k_a as f32,
    a_max: Observer::OFF.a_max as f32,
    k_b: LQ_K_B as f32,
    w_b: LQ_W_B as f32,
    k_yaw: LQ_K_YAW as f32,
    yaw: LQ_YAW as f32,
    k_omega: LQ_K_OMEGA as f32,
    w_omega: LQ_W_OMEGA as f32,
    j1: LQ_INERTIA[0] as f32,
    j2: LQ_INERTIA[1] as f32,
    j3: LQ_INERTIA[2] as f32,
    k: K_BOUNDED as f32,
};

/// The generated f32 rates command of three vehicles, bounded law with c5; returns the last
/// vehicle's first body rate (the end of the chain, which reads every rope).
#[no_mangle]
#[inline(never)]
pub extern "C" fn slung_flight_gen_team_n3_c5_rates_f32(case: usize) -> f32 {
    let case = case.min(CASES.len() - 1);
    let cmd = team::bounded_c5::eval_rates_command_f32(
        black_box(&PARAMS_C5_F32),
        black_box(&STATES_F32[case]),
        black_box(&JETS_F32[case]),
    );
    black_box(cmd).body_rates[N - 1][0]
}

/// What [`slung_flight_gen_team_n3_c5_rates_f32`] returns on the host for cases 0 and 1, as
/// `to_bits` (widened): `flight/count_instructions.py` wants the same from the emulated calls
/// when the ELF has the call (a build with `--features team`), and the host test checks it.
#[no_mangle]
#[used]
pub static SLUNG_FLIGHT_TEAM_EXPECTED_BITS: [[u64; 2]; 1] = [[0xC10684A5, 0x416488E8]];
