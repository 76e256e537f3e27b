//! Benchmark inputs and a quick timer shared by `runtime/benches/` (criterion) and `slung bench`:
//! the generated (f64, f32), hand-written and automatic-differentiation implementations of the
//! same controller, each fed the same varied states, converted to its own types beforehand so
//! that only the controller is timed. Each side computes either the command (state → τ, U, T_l;
//! thrust and ω for the quadcopter) or every output, the Lyapunov diagnostics V, V̇ included.

use crate::hand;
use nalgebra::{Matrix3, Vector3};
use slung_generated as gen;
use slung_runtime::law::{PositionLaw, Shaping};
use slung_runtime::{load, quad3d};
use std::hint::black_box;
use std::time::{Duration, Instant};

/// The team's rates commands against the single vehicle's (behind the `team` feature).
#[cfg(feature = "team")]
pub mod team;

/// A small deterministic generator (xorshift64*), so every run times the same inputs.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.max(1))
    }

    pub fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (x >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    pub fn vector(&mut self, scale: f64) -> Vector3<f64> {
        Vector3::new(
            self.uniform(-scale, scale),
            self.uniform(-scale, scale),
            self.uniform(-scale, scale),
        )
    }

    pub fn unit(&mut self) -> Vector3<f64> {
        loop {
            let v = self.vector(1.0);
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }

    /// A random rotation (from a random unit quaternion).
    pub fn rotation(&mut self) -> Matrix3<f64> {
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            self.uniform(-1.0, 1.0),
            self.uniform(-1.0, 1.0),
            self.uniform(-1.0, 1.0),
            self.uniform(-1.0, 1.0),
        ));
        *q.to_rotation_matrix().matrix()
    }
}

/// The controllers compared by the benchmark.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    LoadBounded,
    LoadLinear,
    Quad3dBounded,
}

impl Case {
    pub const ALL: [Case; 3] = [Case::LoadBounded, Case::LoadLinear, Case::Quad3dBounded];

    pub fn name(self) -> &'static str {
        match self {
            Case::LoadBounded => "load_bounded",
            Case::LoadLinear => "load_linear",
            Case::Quad3dBounded => "quad3d_bounded",
        }
    }

    fn law(self) -> PositionLaw {
        match self {
            Case::LoadLinear => PositionLaw::Linear { k1: 1.2, k2: 1.6 },
            _ => PositionLaw::Bounded {
                k: 1.0,
                shaping: Shaping::Thesis,
            },
        }
    }

    /// Operations per call of the generated function that computes `timed`.
    pub fn operations(self, timed: Timed) -> usize {
        use gen::load::verification::{bounded_thesis as lbv, linear as llv};
        use gen::load::{bounded_thesis as lb, linear as ll};
        use gen::quad3d::{bounded_thesis as qb, verification::bounded_thesis as qbv};
        match (self, timed) {
            (Case::LoadBounded, Timed::Command) => lb::COMMAND_UNOBSERVED_OPERATIONS,
            (Case::LoadBounded, Timed::AllOutputs) => lbv::OPERATIONS,
            (Case::LoadLinear, Timed::Command) => ll::COMMAND_UNOBSERVED_OPERATIONS,
            (Case::LoadLinear, Timed::AllOutputs) => llv::OPERATIONS,
            (Case::Quad3dBounded, Timed::Command) => qb::COMMAND_OPERATIONS,
            (Case::Quad3dBounded, Timed::AllOutputs) => qbv::OPERATIONS,
        }
    }
}

/// What each implementation computes per call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Timed {
    /// The controller from state to command: what a flight computer runs. For the load, the
    /// command without observers (`eval_command_unobserved`), which is what the hand-written
    /// and num-dual sides compute.
    #[default]
    Command,
    /// Every output, with V, V̇ and the closed form of V̇.
    AllOutputs,
}

/// Load states with errors up to a few metres (so the bounded law's branches vary).
pub fn load_inputs(
    case: Case,
    n: usize,
    seed: u64,
) -> Vec<(load::Params, load::State, load::Reference)> {
    let mut rng = Rng::new(seed);
    let params = load::Params {
        observer: slung_runtime::Observer::OFF,
        g: 9.81,
        m: 1.0,
        m_l: 0.3,
        rope_length: 1.2,
        k_r: 2.0,
        w_r: 1.5,
        k_w: 3.0,
        w_w: 0.8,
        law: case.law(),
    };
    (0..n)
        .map(|_| {
            let r_l = (Vector3::z() + rng.vector(0.4)).normalize();
            let w = rng.vector(1.0);
            let state = load::State {
                p_l: rng.vector(3.0),
                v_l: rng.vector(2.0),
                r_l,
                omega_l: w - r_l * r_l.dot(&w),
            };
            let jet = core::array::from_fn(|k| rng.vector(if k == 0 { 1.0 } else { 0.5 }));
            (params, state, load::Reference { jet })
        })
        .collect()
}

/// Quadcopter states with errors up to a few metres.
pub fn quad3d_inputs(
    n: usize,
    seed: u64,
) -> Vec<(quad3d::Params, quad3d::State, quad3d::Reference)> {
    let mut rng = Rng::new(seed);
    let params = quad3d::Params {
        g: 9.81,
        k_r: 2.0,
        w: 1.5,
        yaw_rate: 0.0,
        law: Case::Quad3dBounded.law(),
    };
    (0..n)
        .map(|_| {
            let state = quad3d::State {
                p: rng.vector(3.0),
                v: rng.vector(2.0),
                rot: rng.rotation(),
            };
            let jet = core::array::from_fn(|k| rng.vector(if k == 0 { 1.0 } else { 0.5 }));
            (params, state, quad3d::Reference { jet })
        })
        .collect()
}

/// A load input in the hand-written implementation's types.
pub fn hand_load(
    p: &load::Params,
    s: &load::State,
    r: &load::Reference,
) -> Result<(hand::LoadParams, hand::LoadState, hand::Reference<3>), hand::Unsupported> {
    let params = hand::LoadParams {
        g: p.g,
        m: p.m,
        m_l: p.m_l,
        rope_len: p.rope_length,
        k_r: p.k_r,
        w_r: p.w_r,
        k_w: p.k_w,
        w_w: p.w_w,
        law: p.law.try_into()?,
    };
    let state = hand::LoadState {
        p_l: s.p_l,
        v_l: s.v_l,
        r_l: s.r_l,
        omega_l: s.omega_l,
    };
    Ok((params, state, hand::Reference::from_derivatives(&r.jet)))
}

/// A quadcopter input in the hand-written implementation's types (which has no yaw input).
pub fn hand_quad3d(
    p: &quad3d::Params,
    s: &quad3d::State,
    r: &quad3d::Reference,
) -> Result<(hand::Quad3dParams, hand::Quad3dState, hand::Reference<3>), hand::Unsupported> {
    let params = hand::Quad3dParams {
        g: p.g,
        k_r: p.k_r,
        w: p.w,
        law: p.law.try_into()?,
    };
    let state = hand::Quad3dState {
        p: s.p,
        v: s.v,
        rot: s.rot,
    };
    Ok((params, state, hand::Reference::from_derivatives(&r.jet)))
}

/// Every implementation's inputs for one case, converted beforehand.
pub struct Prepared {
    pub case: Case,
    pub timed: Timed,
    generated: Vec<Generated>,
    hand: Vec<Hand>,
    dual: Vec<Dual>,
}

// Built once per case before timing; the sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum Generated {
    Load(
        gen::load::State<f64>,
        gen::load::State<f32>,
        [[f64; 3]; 5],
        [[f32; 3]; 5],
        LoadParamsGen,
    ),
    Quad(
        gen::quad3d::State<f64>,
        gen::quad3d::State<f32>,
        [[f64; 3]; 4],
        [[f32; 3]; 4],
        QuadParamsGen,
    ),
}

#[derive(Clone, Copy)]
enum LoadParamsGen {
    Bounded(
        gen::load::bounded_thesis::Params<f64>,
        gen::load::bounded_thesis::Params<f32>,
    ),
    Linear(
        gen::load::linear::Params<f64>,
        gen::load::linear::Params<f32>,
    ),
}

type QuadParamsGen = (
    gen::quad3d::bounded_thesis::Params<f64>,
    gen::quad3d::bounded_thesis::Params<f32>,
);

enum Hand {
    Load(hand::LoadParams, hand::LoadState, hand::Reference<3>),
    Quad(hand::Quad3dParams, hand::Quad3dState, hand::Reference<3>),
}

enum Dual {
    Load(DualLoad, load::State, load::Reference),
    Quad(DualQuad, quad3d::State, quad3d::Reference),
}

type DualLoad = crate::dual::WithLaw<load::Params>;
type DualQuad = crate::dual::WithLaw<quad3d::Params>;

fn f32s<const N: usize>(a: [f64; N]) -> [f32; N] {
    a.map(|x| x as f32)
}

fn load_generated(p: &load::Params, s: &load::State, r: &load::Reference) -> Generated {
    let arr = |v: &Vector3<f64>| [v.x, v.y, v.z];
    let s64 = gen::load::State {
        xi_d: [0.0; 3],
        xi_a: [0.0; 3],
        d: [0.0; 3],
        a: [0.0; 3],
        p_l: arr(&s.p_l),
        v_l: arr(&s.v_l),
        r_l: arr(&s.r_l),
        omega_l: arr(&s.omega_l),
    };
    let s32 = gen::load::State {
        xi_d: [0.0; 3],
        xi_a: [0.0; 3],
        d: [0.0; 3],
        a: [0.0; 3],
        p_l: f32s(s64.p_l),
        v_l: f32s(s64.v_l),
        r_l: f32s(s64.r_l),
        omega_l: f32s(s64.omega_l),
    };
    let j64: [[f64; 3]; 5] = core::array::from_fn(|k| arr(&r.jet[k]));
    let j32 = j64.map(f32s);
    // The generated parameters of variant `$m` in float type `$t`, with the law's fields.
    macro_rules! params {
        ($m:ident, $t:ty, $($f:ident),*) => {
            gen::load::$m::Params::<$t> {
                k_d: 0.0,
                d_max: 1.0,
                k_a: 0.0,
                a_max: 1.0,
                g: p.g as $t,
                m: p.m as $t,
                m_l: p.m_l as $t,
                rope_length: p.rope_length as $t,
                k_r: p.k_r as $t,
                w_r: p.w_r as $t,
                k_w: p.k_w as $t,
                w_w: p.w_w as $t,
                $($f: $f as $t),*
            }
        };
    }
    let params = match p.law {
        PositionLaw::Linear { k1, k2 } => {
            LoadParamsGen::Linear(params!(linear, f64, k1, k2), params!(linear, f32, k1, k2))
        }
        PositionLaw::Bounded { k, .. } => LoadParamsGen::Bounded(
            params!(bounded_thesis, f64, k),
            params!(bounded_thesis, f32, k),
        ),
    };
    Generated::Load(s64, s32, j64, j32, params)
}

fn quad_generated(p: &quad3d::Params, s: &quad3d::State, r: &quad3d::Reference) -> Generated {
    let arr = |v: &Vector3<f64>| [v.x, v.y, v.z];
    let rot: [f64; 9] = core::array::from_fn(|k| s.rot[(k / 3, k % 3)]);
    let s64 = gen::quad3d::State {
        p: arr(&s.p),
        v: arr(&s.v),
        rot,
    };
    let s32 = gen::quad3d::State {
        p: f32s(s64.p),
        v: f32s(s64.v),
        rot: f32s(rot),
    };
    let j64: [[f64; 3]; 4] = core::array::from_fn(|k| arr(&r.jet[k]));
    let k = match p.law {
        PositionLaw::Bounded { k, .. } => k,
        PositionLaw::Linear { .. } => 1.0,
    };
    let g = gen::quad3d::bounded_thesis::Params {
        g: p.g,
        k_r: p.k_r,
        w: p.w,
        yaw_rate: p.yaw_rate,
        k,
    };
    let f = gen::quad3d::bounded_thesis::Params {
        g: g.g as f32,
        k_r: g.k_r as f32,
        w: g.w as f32,
        yaw_rate: g.yaw_rate as f32,
        k: k as f32,
    };
    Generated::Quad(s64, s32, j64, j64.map(f32s), (g, f))
}

impl Prepared {
    /// `n` inputs of the case for every side; the references refuse a shaping set they do
    /// not implement.
    pub fn new(case: Case, timed: Timed, n: usize) -> Result<Self, hand::Unsupported> {
        let mut generated = Vec::new();
        let mut hands = Vec::new();
        let mut dual = Vec::new();
        match case {
            Case::Quad3dBounded => {
                for (p, s, r) in quad3d_inputs(n, 7) {
                    generated.push(quad_generated(&p, &s, &r));
                    let (hp, hs, hr) = hand_quad3d(&p, &s, &r)?;
                    hands.push(Hand::Quad(hp, hs, hr));
                    dual.push(Dual::Quad(DualQuad::quad3d(p)?, s, r));
                }
            }
            _ => {
                for (p, s, r) in load_inputs(case, n, 11) {
                    generated.push(load_generated(&p, &s, &r));
                    let (hp, hs, hr) = hand_load(&p, &s, &r)?;
                    hands.push(Hand::Load(hp, hs, hr));
                    dual.push(Dual::Load(DualLoad::load(p)?, s, r));
                }
            }
        }
        Ok(Prepared {
            case,
            timed,
            generated,
            hand: hands,
            dual,
        })
    }

    pub fn len(&self) -> usize {
        self.generated.len()
    }

    pub fn is_empty(&self) -> bool {
        self.generated.is_empty()
    }

    /// The generated f64 function on input `i`. Every implementation's whole result goes through
    /// `black_box`, so no part of it can be optimised away even where the call is inlined.
    #[inline]
    pub fn generated_f64(&self, i: usize) -> f64 {
        use gen::load::verification::{bounded_thesis as lbv, linear as llv};
        use gen::load::{bounded_thesis as lb, linear as ll};
        use gen::quad3d::{bounded_thesis as qb, verification::bounded_thesis as qbv};
        let all = self.timed == Timed::AllOutputs;
        match &self.generated[i] {
            Generated::Load(s, _, j, _, params) => {
                let (s, j) = (black_box(s), black_box(j));
                let (tau, force, dv) = match (params, all) {
                    (LoadParamsGen::Bounded(p, _), true) => {
                        load_all(black_box(lbv::eval(black_box(p), s, j)))
                    }
                    (LoadParamsGen::Linear(p, _), true) => {
                        load_all(black_box(llv::eval(black_box(p), s, j)))
                    }
                    (LoadParamsGen::Bounded(p, _), false) => {
                        load_command(black_box(lb::eval_command_unobserved(black_box(p), s, j)))
                    }
                    (LoadParamsGen::Linear(p, _), false) => {
                        load_command(black_box(ll::eval_command_unobserved(black_box(p), s, j)))
                    }
                };
                tau + force + dv
            }
            Generated::Quad(s, _, j, _, (p, _)) => {
                let (p, s, j) = (black_box(p), black_box(s), black_box(j));
                if all {
                    let o = black_box(qbv::eval(p, s, j));
                    o.omega[0] + o.thrust + o.lyapunov_dot
                } else {
                    let o = black_box(qb::eval_command(p, s, j));
                    o.omega[0] + o.thrust
                }
            }
        }
    }

    #[inline]
    pub fn generated_f32(&self, i: usize) -> f64 {
        use gen::load::verification::{bounded_thesis as lbv, linear as llv};
        use gen::load::{bounded_thesis as lb, linear as ll};
        use gen::quad3d::{bounded_thesis as qb, verification::bounded_thesis as qbv};
        let all = self.timed == Timed::AllOutputs;
        match &self.generated[i] {
            Generated::Load(_, s, _, j, params) => {
                let (s, j) = (black_box(s), black_box(j));
                let (tau, force, dv) = match (params, all) {
                    (LoadParamsGen::Bounded(_, p), true) => {
                        load_all(black_box(lbv::eval_f32(black_box(p), s, j)))
                    }
                    (LoadParamsGen::Linear(_, p), true) => {
                        load_all(black_box(llv::eval_f32(black_box(p), s, j)))
                    }
                    (LoadParamsGen::Bounded(_, p), false) => load_command(black_box(
                        lb::eval_command_unobserved_f32(black_box(p), s, j),
                    )),
                    (LoadParamsGen::Linear(_, p), false) => load_command(black_box(
                        ll::eval_command_unobserved_f32(black_box(p), s, j),
                    )),
                };
                f64::from(tau + force + dv)
            }
            Generated::Quad(_, s, _, j, (_, p)) => {
                let (p, s, j) = (black_box(p), black_box(s), black_box(j));
                if all {
                    let o = black_box(qbv::eval_f32(p, s, j));
                    f64::from(o.omega[0] + o.thrust + o.lyapunov_dot)
                } else {
                    let o = black_box(qb::eval_command_f32(p, s, j));
                    f64::from(o.omega[0] + o.thrust)
                }
            }
        }
    }

    #[inline]
    pub fn hand(&self, i: usize) -> f64 {
        let all = self.timed == Timed::AllOutputs;
        match &self.hand[i] {
            Hand::Load(p, s, r) => {
                let (p, s, r) = (black_box(p), black_box(s), black_box(r));
                if all {
                    let o = black_box(hand::load::evaluate(p, s, r));
                    o.tau[0] + o.u[2] + o.dv
                } else {
                    let o = black_box(hand::load::command(p, s, r));
                    o.tau[0] + o.vehicle_force[2] + o.tension
                }
            }
            Hand::Quad(p, s, r) => {
                let (p, s, r) = (black_box(p), black_box(s), black_box(r));
                if all {
                    let o = black_box(hand::quad3d::evaluate(p, s, r));
                    o.omega[0] + o.t + o.dv
                } else {
                    let o = black_box(hand::quad3d::command(p, s, r));
                    o.omega[0] + o.thrust
                }
            }
        }
    }

    /// The num-dual implementation.
    #[inline]
    pub fn num_dual(&self, i: usize) -> f64 {
        let all = self.timed == Timed::AllOutputs;
        match &self.dual[i] {
            Dual::Load(p, s, r) => {
                let (p, s, r) = (black_box(p), black_box(s), black_box(r));
                if all {
                    let o = black_box(crate::dual::load_outputs(p, s, r));
                    o.tau[0] + o.vehicle_force[2] + o.lyapunov_dot
                } else {
                    let o = black_box(crate::dual::load_command(p, s, r));
                    o.tau[0] + o.vehicle_force[2] + o.tension
                }
            }
            Dual::Quad(p, s, r) => {
                let (p, s, r) = (black_box(p), black_box(s), black_box(r));
                if all {
                    let o = black_box(crate::dual::quad3d_outputs(p, s, r));
                    o.omega[0] + o.thrust + o.lyapunov_dot
                } else {
                    let o = black_box(crate::dual::quad3d_command(p, s, r));
                    o.omega[0] + o.thrust
                }
            }
        }
    }
}

/// (τ₁, U₃, V̇) of the load's outputs: one value per part of the chain, so none is elided.
fn load_all<F: Copy>(o: gen::load::verification::Outputs<F>) -> (F, F, F) {
    (o.tau[0], o.vehicle_force[2], o.lyapunov_dot)
}

/// (τ₁, U₃, T_l) of the load's command.
fn load_command<F: Copy>(o: gen::load::Command<F>) -> (F, F, F) {
    (o.tau[0], o.vehicle_force[2], o.tension)
}

/// Nanoseconds per call of `f` cycling through `n` inputs: the median of `trials` runs, each at
/// least `per_trial` long.
pub fn time_ns(n: usize, per_trial: Duration, trials: usize, f: impl Fn(usize) -> f64) -> f64 {
    let mut results = Vec::with_capacity(trials);
    let mut sink = 0.0;
    for _ in 0..trials {
        let start = Instant::now();
        let mut calls = 0u64;
        while start.elapsed() < per_trial {
            for i in 0..n {
                sink += f(black_box(i));
            }
            calls += n as u64;
        }
        results.push(start.elapsed().as_nanos() as f64 / calls as f64);
    }
    black_box(sink);
    median(results)
}

/// ns/call of each implementation on one case, measured in one run on the same inputs, and the
/// ratios of generated f64 to the others.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    pub generated_f64: f64,
    pub generated_f32: f64,
    pub hand: f64,
    pub num_dual: f64,
    /// Median over rounds of generated f64 / hand within the round.
    pub generated_over_hand: f64,
    /// Median over rounds of generated f64 / num-dual within the round.
    pub generated_over_num_dual: f64,
}

/// Measures every implementation in rounds: each round times each side once, back to back, so
/// that machine noise hits all sides alike. Times are medians over rounds; each ratio is the
/// median of the ratios within a round, which a slow stretch of the machine shared by the two
/// sides of a round does not move.
pub fn measure(
    case: Case,
    timed: Timed,
    per_trial: Duration,
    trials: usize,
) -> Result<Timing, hand::Unsupported> {
    let p = Prepared::new(case, timed, 64)?;
    let n = p.len();
    let mut t = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    for _ in 0..trials.max(1) {
        t[0].push(time_ns(n, per_trial, 1, |i| p.generated_f64(i)));
        t[1].push(time_ns(n, per_trial, 1, |i| p.generated_f32(i)));
        t[2].push(time_ns(n, per_trial, 1, |i| p.hand(i)));
        t[3].push(time_ns(n, per_trial, 1, |i| p.num_dual(i)));
    }
    let ratios = |k: usize| -> Vec<f64> { t[0].iter().zip(&t[k]).map(|(g, o)| g / o).collect() };
    Ok(Timing {
        generated_over_hand: median(ratios(2)),
        generated_over_num_dual: median(ratios(3)),
        generated_f64: median(t[0].clone()),
        generated_f32: median(t[1].clone()),
        hand: median(t[2].clone()),
        num_dual: median(t[3].clone()),
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The chains below an ordinary quadrotor against the load chain they extend (the targets: the
/// rates interface at most 4×, the torque interface at most 12× the load command's time):
/// the generated commands of `load::bounded_smooth` and `load_quadrotor::bounded_smooth`
/// (thrust with body rates, thrust with torque) on the same load states, timed in the same
/// rounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Growth {
    /// ns per call of the load command (τ, U, T_l).
    pub load: f64,
    /// ns per call of the rates command (f, Ω*).
    pub load_quadrotor_rates: f64,
    /// ns per call of the torque command (f, M).
    pub load_quadrotor_torque: f64,
    /// Median over rounds of the within-round ratio rates / load.
    pub rates_ratio: f64,
    /// Median over rounds of the within-round ratio torque / load.
    pub torque_ratio: f64,
}

/// Operations per call of the three commands of [`Growth`]: load, rates, torque.
pub fn growth_operations() -> (usize, usize, usize) {
    (
        gen::load::bounded_smooth::COMMAND_OPERATIONS,
        gen::load_quadrotor::bounded_smooth::RATES_COMMAND_OPERATIONS,
        gen::load_quadrotor::bounded_smooth::TORQUE_COMMAND_OPERATIONS,
    )
}

type QuadJet = [[f64; 3]; gen::load_quadrotor::P_STAR_ORDER + 1];

type GrowthInput = (
    gen::load::bounded_smooth::Params<f64>,
    gen::load::State<f64>,
    [[f64; 3]; 5],
    gen::load_quadrotor::bounded_smooth::Params<f64>,
    gen::load_quadrotor::State<f64>,
    QuadJet,
);

fn growth_inputs(n: usize) -> Vec<GrowthInput> {
    let mut rng = Rng::new(23);
    let arr = |v: &Vector3<f64>| [v.x, v.y, v.z];
    load_inputs(Case::LoadBounded, n, 11)
        .into_iter()
        .map(|(p, s, r)| {
            let k = 1.0;
            let load = gen::load::bounded_smooth::Params {
                k_d: 0.0,
                d_max: 1.0,
                k_a: 0.0,
                a_max: 1.0,
                g: p.g,
                m: p.m,
                m_l: p.m_l,
                rope_length: p.rope_length,
                k_r: p.k_r,
                w_r: p.w_r,
                k_w: p.k_w,
                w_w: p.w_w,
                k,
            };
            let quad = gen::load_quadrotor::bounded_smooth::Params {
                k_d: 0.0,
                d_max: 1.0,
                k_a: 0.0,
                a_max: 1.0,
                g: p.g,
                m: p.m,
                m_l: p.m_l,
                rope_length: p.rope_length,
                k_r: p.k_r,
                w_r: p.w_r,
                k_w: p.k_w,
                w_w: p.w_w,
                k_b: 2.0,
                w_b: 1.0,
                k_yaw: 1.0,
                yaw: 0.3,
                k_omega: 10.0,
                w_omega: 0.5,
                j1: 0.0053,
                j2: 0.0049,
                j3: 0.0098,
                k,
            };
            let ls = gen::load::State {
                xi_d: [0.0; 3],
                xi_a: [0.0; 3],
                d: [0.0; 3],
                a: [0.0; 3],
                p_l: arr(&s.p_l),
                v_l: arr(&s.v_l),
                r_l: arr(&s.r_l),
                omega_l: arr(&s.omega_l),
            };
            let rot = rng.rotation();
            let qs = gen::load_quadrotor::State {
                xi_d: [0.0; 3],
                xi_a: [0.0; 3],
                d: [0.0; 3],
                a: [0.0; 3],
                p_l: ls.p_l,
                v_l: ls.v_l,
                r_l: ls.r_l,
                omega_l: ls.omega_l,
                rot: core::array::from_fn(|k| rot[(k / 3, k % 3)]),
                omega: arr(&rng.vector(1.0)),
            };
            let j5: [[f64; 3]; 5] = core::array::from_fn(|k| arr(&r.jet[k]));
            let jq: QuadJet =
                core::array::from_fn(|k| if k < 5 { j5[k] } else { arr(&rng.vector(0.2)) });
            (load, ls, j5, quad, qs, jq)
        })
        .collect()
}

/// Times the three commands of [`Growth`] in `trials` rounds of `per_trial` each.
pub fn measure_growth(per_trial: Duration, trials: usize) -> Growth {
    let inputs = growth_inputs(64);
    let n = inputs.len();
    let load = |i: usize| {
        let (p, s, j, ..) = &inputs[i];
        let c = black_box(gen::load::bounded_smooth::eval_command(p, s, j));
        c.tension + c.tau[0] + c.vehicle_force[2]
    };
    let rates = |i: usize| {
        let (.., p, s, j) = &inputs[i];
        let c = black_box(gen::load_quadrotor::bounded_smooth::eval_rates_command(
            p, s, j,
        ));
        c.thrust + c.body_rates[0] + c.body_rates[2]
    };
    let torque = |i: usize| {
        let (.., p, s, j) = &inputs[i];
        let c = black_box(gen::load_quadrotor::bounded_smooth::eval_torque_command(
            p, s, j,
        ));
        c.thrust + c.torque[0] + c.torque[2]
    };
    let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..trials.max(1) {
        a.push(time_ns(n, per_trial, 1, load));
        b.push(time_ns(n, per_trial, 1, rates));
        c.push(time_ns(n, per_trial, 1, torque));
    }
    let rates_ratio = median(b.iter().zip(&a).map(|(q, l)| q / l).collect());
    let torque_ratio = median(c.iter().zip(&a).map(|(q, l)| q / l).collect());
    Growth {
        load: median(a),
        load_quadrotor_rates: median(b),
        load_quadrotor_torque: median(c),
        rates_ratio,
        torque_ratio,
    }
}

/// One period of the rope estimator (predict 2 ms, an accelerometer update, a position
/// update) with the generated models against the same filter with num-dual Jacobians
/// ([`crate::dual::rope_estimator::DualModels`]), on the same filters and measurements.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorTiming {
    /// ns per period, generated models.
    pub generated: f64,
    /// ns per period, num-dual models.
    pub num_dual: f64,
    /// Median over rounds of the within-round ratio generated / num-dual.
    pub ratio: f64,
    /// The models alone (what differs between the two: the process model four times, the
    /// accelerometer and the position models), ns per period, generated and num-dual, and
    /// the median of their within-round ratios.
    pub models_generated: f64,
    pub models_num_dual: f64,
    pub models_ratio: f64,
    /// Operations of one call of each generated model the period evaluates (process × 4
    /// stages, accelerometer, position).
    pub model_operations: usize,
}

/// The period's filters and measurements: 32 filters at swinging states with their
/// (noise-free) accelerometer and position readings.
pub struct EstimatorPeriod {
    filters: Vec<slung_runtime::estimator::RopeEstimator>,
    dual: Vec<slung_runtime::estimator::RopeEstimator<crate::dual::rope_estimator::DualModels>>,
    inputs: Vec<(slung_runtime::estimator::Input, Vector3<f64>, Vector3<f64>)>,
    models: Vec<(
        gen::rope_estimator::default::Params<f64>,
        gen::rope_estimator::State<f64>,
    )>,
}

/// The period's step (s): the IMU's 500 Hz.
pub const ESTIMATOR_DT: f64 = 0.002;

impl EstimatorPeriod {
    pub fn new(n: usize) -> Result<Self, slung_runtime::EstimatorError> {
        use slung_runtime::estimator::{Input, Params, RopeEstimator, Sigmas, State};
        let mut rng = Rng::new(31);
        let params = {
            let mut p = Params::new(9.81, 0.75, 0.15, 1.0);
            p.position_delay = 0.01;
            p
        };
        let model = slung_runtime::estimator::model_params(&params);
        let mut out = EstimatorPeriod {
            filters: Vec::new(),
            dual: Vec::new(),
            inputs: Vec::new(),
            models: Vec::new(),
        };
        for _ in 0..n {
            let r_l = (Vector3::z() + rng.vector(0.3)).normalize();
            let w = rng.vector(1.0);
            let state = State {
                v: rng.vector(1.0),
                r_l,
                omega_l: w - r_l * r_l.dot(&w),
                ..State::hanging(rng.vector(2.0))
            };
            let tilt = nalgebra::Rotation3::from_scaled_axis(rng.vector(0.2));
            let input = Input::new(rng.uniform(7.0, 11.0), *tilt.matrix());
            let cov = RopeEstimator::diagonal(&Sigmas::default());
            let filter = RopeEstimator::new(params, state, cov)?;
            let x = slung_runtime::estimator::model_state(&state, &input);
            let acc = gen::rope_estimator::default::eval_accelerometer_model(&model, &x);
            let pos = gen::rope_estimator::default::eval_position_model(&model, &x);
            let readings = (
                input,
                Vector3::from(acc.specific_force),
                Vector3::from(pos.position_fix),
            );
            // Both sides run once here, so that a refusal is an error of the benchmark and
            // not a cheap early return inside the timing.
            let dual = RopeEstimator::with_models(params, state, cov)?;
            period(&mut filter.clone(), &readings)?;
            period(&mut dual.clone(), &readings)?;
            out.filters.push(filter);
            out.dual.push(dual);
            out.inputs.push(readings);
            out.models.push((model, x));
        }
        Ok(out)
    }

    pub fn len(&self) -> usize {
        self.inputs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.inputs.is_empty()
    }

    /// One period of filter i with the generated models; a sum of the result's numbers.
    pub fn generated(&self, i: usize) -> f64 {
        let mut f = self.filters[i].clone();
        checksum(period(&mut f, &self.inputs[i]).map(|()| (*f.state(), f.covariance()[(6, 6)])))
    }

    /// The same with the num-dual models.
    pub fn num_dual(&self, i: usize) -> f64 {
        let mut f = self.dual[i].clone();
        checksum(period(&mut f, &self.inputs[i]).map(|()| (*f.state(), f.covariance()[(6, 6)])))
    }

    /// The models a period evaluates, alone, with `M`'s: a sum of one Jacobian entry of each.
    pub fn models<M: slung_runtime::estimator::Models>(&self, i: usize) -> f64 {
        let (k, x) = &self.models[i];
        let mut sum = 0.0;
        for _ in 0..4 {
            sum += black_box(M::process(k, x)).omega_l_dot_wrt_r_l[1];
        }
        sum += black_box(M::accelerometer(k, x)).specific_force_wrt_r_l[1];
        sum + black_box(M::position(k, x)).position_fix_wrt_r_l[1]
    }
}

fn period<M: slung_runtime::estimator::Models>(
    f: &mut slung_runtime::estimator::RopeEstimator<M>,
    (input, acc, pos): &(slung_runtime::estimator::Input, Vector3<f64>, Vector3<f64>),
) -> Result<(), slung_runtime::EstimatorError> {
    f.predict(input, ESTIMATOR_DT)?;
    f.update_accelerometer(input, acc)?;
    f.update_position(input, pos)?;
    Ok(())
}

fn checksum(
    r: Result<(slung_runtime::estimator::State, f64), slung_runtime::EstimatorError>,
) -> f64 {
    match r {
        Ok((x, p)) => x.p.x + x.r_l.x + x.omega_l.y + p,
        Err(_) => f64::NAN,
    }
}

/// Times [`EstimatorPeriod`]'s two sides in `trials` rounds of `per_trial` each.
pub fn measure_estimator(
    per_trial: Duration,
    trials: usize,
) -> Result<EstimatorTiming, slung_runtime::EstimatorError> {
    use gen::rope_estimator::default as model;
    let p = EstimatorPeriod::new(32)?;
    let n = p.len();
    use crate::dual::rope_estimator::DualModels;
    use slung_runtime::estimator::Generated;
    let [mut a, mut b, mut c, mut d] = [(); 4].map(|()| Vec::new());
    for _ in 0..trials.max(1) {
        a.push(time_ns(n, per_trial, 1, |i| p.generated(i)));
        b.push(time_ns(n, per_trial, 1, |i| p.num_dual(i)));
        c.push(time_ns(n, per_trial, 1, |i| p.models::<Generated>(i)));
        d.push(time_ns(n, per_trial, 1, |i| p.models::<DualModels>(i)));
    }
    let ratio = |x: &[f64], y: &[f64]| median(x.iter().zip(y).map(|(g, d)| g / d).collect());
    Ok(EstimatorTiming {
        ratio: ratio(&a, &b),
        models_ratio: ratio(&c, &d),
        generated: median(a),
        num_dual: median(b),
        models_generated: median(c),
        models_num_dual: median(d),
        model_operations: 4 * model::PROCESS_MODEL_OPERATIONS
            + model::ACCELEROMETER_MODEL_OPERATIONS
            + model::POSITION_MODEL_OPERATIONS,
    })
}

/// The vehicle counts of [`TeamGrowth`].
pub const TEAM_SIZES: [usize; 3] = [2, 3, 4];

/// The targets for the time of N vehicles' rates command over the single vehicle's, N = 2, 3,
/// 4 (none set for N = 2).
pub const TEAM_TARGETS: [Option<f64>; 3] = [None, Some(3.5), Some(4.5)];

/// The rates commands of N = 2, 3, 4 vehicles on one load (`load_team_nK::bounded_c5`)
/// against the single vehicle's (`load_quadrotor::bounded_c5`), observers on, on the same
/// inputs in the same rounds ([`team`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamGrowth {
    /// ns per call of the single vehicle's rates command.
    pub single: f64,
    /// ns per call of each team's, N = 2, 3, 4.
    pub team: [f64; 3],
    /// Median over rounds of each within-round ratio team / single.
    pub ratios: [f64; 3],
    pub single_operations: usize,
    pub team_operations: [usize; 3],
}

/// [`team::measure`], or None when this crate is built without its `team` feature (the
/// generated team is not compiled in).
pub fn measure_team_growth(per_trial: Duration, trials: usize) -> Option<TeamGrowth> {
    #[cfg(feature = "team")]
    return Some(team::measure(per_trial, trials));
    #[cfg(not(feature = "team"))]
    {
        let _ = (per_trial, trials);
        None
    }
}
