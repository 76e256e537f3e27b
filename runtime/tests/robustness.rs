//! Robustness: the typed controllers take any state without misbehaving.
//!
//! Property tests (proptest) of `load`, `quad3d` and `quad2d` `Controller::control` over random
//! inputs: valid moderate states, states near the bounded law's breakpoints, near free fall
//! (‖U‖ → 0), and each of these corrupted — NaN/±inf in any component of any field, huge
//! (1e10 … 1e300, mixed) and tiny magnitudes, r_l not unit, ω_l not ⊥ r_l, R not a rotation
//! (scaled, sheared, reflected, NaN), reference jets with non-finite or huge entries — under
//! random valid parameters (moderate, wide and extreme) of every position law × shaping set.
//!
//! The properties:
//!
//! 1. `control` never panics (run under `catch_unwind` for a clear message).
//! 2. Every `Ok` command has every numeric field finite (tension and the Lyapunov values
//!    included), ‖r*‖ = 1, ‖U‖ ≥ the free-fall threshold and `slack` = (T_l ≤ 0); it is only
//!    given for inputs that are finite, with r_l unit, ω_l ⊥ r_l and R a rotation.
//! 3. Every `Err` is of a sensible kind and tells the truth: `NonFinite` names a field that holds
//!    that non-finite value; `NotUnit`, `NotPerpendicular`, `NotRotation` come only for inputs
//!    that are not (clearly) valid and their numbers violate the tolerance; `SingularForce`
//!    reports a finite ‖U‖ below the threshold of a finite U; `NonFiniteOutput` names an output
//!    that really is non-finite. Invalid inputs are refused by an input check, never by
//!    `SingularForce` or `NonFiniteOutput`.
//! 4. The same input always gives the same answer (a second controller, a second call).
//! 5. Not vacuous: valid moderate states (and those near the breakpoints) take the `Ok` path in
//!    more than 90 % of the cases and never give `NonFiniteOutput` (`psi_corner_regression` keeps
//!    the corner where σ used to round past ∓1); near free fall the answer is `Ok` or `SingularForce`, both
//!    seen. The fuzzed runs must see every error kind of each controller.
//!
//! `found_failures_stay_fixed` keeps the failures the properties found (fixed in `validate.rs`).
//!
//! `PROPTEST_RNG_SEED` fixes the random seed; run with `--nocapture` to see the outcome counts.

use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use slung_runtime::{load, quad2d, quad3d, ControlError, PositionLaw, Shaping, Tolerances};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::fmt::Debug;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// V, and with the verification part the V̇ identities (generated and closed form) that
/// `control` then checks too.
macro_rules! v_outputs {
    ($o:expr, $c:expr, $($arg:expr),*) => {{
        #[allow(unused_mut)]
        let mut v = vec![$o.lyapunov];
        #[cfg(feature = "verification")]
        {
            let f = $c.evaluate_verification($($arg),*);
            v.extend([f.lyapunov_dot, f.lyapunov_dot_formula]);
        }
        v
    }};
}
use std::time::Instant;

/// Cases of each fuzzing property (one per controller).
const FUZZ_CASES: u32 = 5_000;
/// Cases of each valid-input property (three kinds per controller).
const VALID_CASES: u32 = 2_000;

fn config(cases: u32) -> Config {
    Config {
        cases,
        // Only this file may be written: no `proptest-regressions` directory.
        failure_persistence: None,
        ..Config::default()
    }
}

// ---------------------------------------------------------------------------------------------
// Scalars

fn signed(magnitude: BoxedStrategy<f64>) -> BoxedStrategy<f64> {
    (any::<bool>(), magnitude)
        .prop_map(|(negative, m)| if negative { -m } else { m })
        .boxed()
}

/// 10^e for e uniform in [lo, hi).
fn pow10(lo: f64, hi: f64) -> BoxedStrategy<f64> {
    (lo..hi).prop_map(|e| 10f64.powf(e)).boxed()
}

const SPECIAL: [f64; 13] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
    -f64::MIN_POSITIVE,
    5e-324,
    -5e-324,
    0.0,
    -0.0,
    1e300,
    -1e154,
];

/// Any f64, weighted towards the interesting: moderate, huge, tiny, subnormal, NaN, ±inf.
fn wild() -> BoxedStrategy<f64> {
    prop_oneof![
        3 => -10.0..10.0f64,
        2 => signed(pow10(10.0, 300.0)),
        1 => signed(pow10(1.0, 10.0)),
        2 => signed(pow10(-320.0, -6.0)),
        2 => prop::sample::select(SPECIAL.to_vec()),
        1 => proptest::num::f64::ANY,
    ]
    .boxed()
}

/// A factor for errors and jets: huge or tiny, either sign.
fn factor() -> BoxedStrategy<f64> {
    prop_oneof![
        2 => signed(pow10(3.0, 300.0)),
        1 => signed(pow10(-300.0, -3.0)),
        1 => prop::sample::select(vec![1e10, 1e100, 1.3e154, 1e155, 1e200, 1e300, f64::MAX]),
    ]
    .boxed()
}

/// A value for the attitude mutations: near one, small, special or wild.
fn attitude_value() -> BoxedStrategy<f64> {
    prop_oneof![
        2 => signed(pow10(-12.0, -1.0)).prop_map(|e| 1.0 + e),
        2 => signed(pow10(-12.0, -1.0)),
        1 => prop::sample::select(vec![0.0, -1.0, 2.0, 1e-200, 1e10, 1e155, 1e200]),
        2 => wild(),
    ]
    .boxed()
}

/// x moved by k ulps.
fn ulps(x: f64, k: i32) -> f64 {
    (0..k.abs()).fold(x, |y, _| if k > 0 { y.next_up() } else { y.next_down() })
}

/// Breakpoints of the bounded law's pieces: σ at ±½, ±3/2; Ω at ±1, ±2; Ψ at |e_v| = 1.
const BREAKS: [f64; 13] = [
    0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5, 2.0, -2.0, 3.0, -3.0, 5.0, -5.0,
];
const OFFSETS: [f64; 10] = [
    1e-15, -1e-15, 1e-12, -1e-12, 1e-9, -1e-9, 1e-6, -1e-6, 1e-3, -1e-3,
];

fn near_break() -> BoxedStrategy<f64> {
    prop_oneof![
        (prop::sample::select(BREAKS.to_vec()), -4i32..=4).prop_map(|(b, k)| ulps(b, k)),
        (
            prop::sample::select(BREAKS.to_vec()),
            prop::sample::select(OFFSETS.to_vec())
        )
            .prop_map(|(b, o)| b + o),
    ]
    .boxed()
}

/// Small multiples of ¼ (exact differences with the errors above), often 0.
fn dyadic() -> BoxedStrategy<f64> {
    prop_oneof![Just(0.0), (-16i32..=16).prop_map(|i| f64::from(i) / 4.0)].boxed()
}

/// Mostly exactly zero, else tiny or small.
fn small_or_zero() -> BoxedStrategy<f64> {
    prop_oneof![
        4 => Just(0.0),
        1 => Just(-0.0),
        2 => signed(pow10(-320.0, -8.0)),
        2 => signed(pow10(-8.0, -2.0)),
    ]
    .boxed()
}

fn vec_of(s: BoxedStrategy<f64>, n: usize) -> BoxedStrategy<Vec<f64>> {
    prop::collection::vec(s, n).boxed()
}

// ---------------------------------------------------------------------------------------------
// Parameters

fn positive(moderate: bool) -> BoxedStrategy<f64> {
    if moderate {
        (0.2..5.0f64).boxed()
    } else {
        prop_oneof![
            2 => 0.05..20.0f64,
            1 => pow10(-12.0, 12.0),
            1 => pow10(-300.0, 300.0),
        ]
        .boxed()
    }
}

fn gravity(moderate: bool) -> BoxedStrategy<f64> {
    if moderate {
        (5.0..15.0f64).boxed()
    } else {
        prop_oneof![
            2 => 5.0..15.0f64,
            1 => -1e3..1e3f64,
            1 => Just(0.0),
            1 => signed(pow10(-300.0, 300.0)),
        ]
        .boxed()
    }
}

fn any_finite(moderate: bool) -> BoxedStrategy<f64> {
    if moderate {
        (-3.0..3.0f64).boxed()
    } else {
        prop_oneof![2 => -3.0..3.0f64, 1 => Just(0.0), 1 => signed(pow10(-300.0, 300.0))].boxed()
    }
}

/// Every law × shaping set: Linear with 4k₁ > k₂², Bounded with each shaping set of the registry.
fn law(moderate: bool) -> BoxedStrategy<PositionLaw> {
    let shaping = prop::sample::select(Shaping::ALL.to_vec());
    prop_oneof![
        1 => (positive(moderate), 0.02..0.995f64)
            .prop_map(|(k1, f)| PositionLaw::Linear { k1, k2: f * 2.0 * k1.sqrt() }),
        3 => (positive(moderate), shaping)
            .prop_map(|(k, shaping)| PositionLaw::Bounded { k, shaping }),
    ]
    .boxed()
}

// ---------------------------------------------------------------------------------------------
// Inputs as flat vectors: p, v, the attitude (r_l and ω_l; R row-major; θ), then the jet.

#[derive(Clone, Copy, Debug)]
struct Layout {
    dim: usize,
    attitude: usize,
    jet_len: usize,
}

impl Layout {
    fn p(&self) -> usize {
        0
    }
    fn v(&self) -> usize {
        self.dim
    }
    fn att(&self) -> usize {
        2 * self.dim
    }
    fn jet(&self, k: usize) -> usize {
        2 * self.dim + self.attitude + k * self.dim
    }
    fn len(&self) -> usize {
        self.jet(self.jet_len)
    }
}

/// A valid input before mutation.
#[derive(Clone, Debug)]
struct Base {
    p_star: Vec<f64>,
    e_p: Vec<f64>,
    v_star: Vec<f64>,
    e_v: Vec<f64>,
    attitude: Vec<f64>,
    /// p̈*, p⃛*, … flat.
    higher: Vec<f64>,
    /// Free fall: p̈* = δ − g e_up (the vertical is the last axis) with this δ.
    free_fall: Option<Vec<f64>>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Moderate,
    Breakpoint,
    FreeFall,
}

fn base(layout: Layout, kind: Kind, attitude: BoxedStrategy<Vec<f64>>) -> BoxedStrategy<Base> {
    let d = layout.dim;
    let higher_len = d * (layout.jet_len - 2);
    let moderate = |r: f64| vec_of((-r..r).boxed(), d);
    let zeros = |n: usize| Just(vec![0.0; n]).boxed();
    let (p_star, e_p, v_star, e_v, higher, free_fall) = match kind {
        Kind::Moderate => (
            moderate(5.0),
            moderate(3.0),
            moderate(3.0),
            moderate(3.0),
            vec_of((-3.0..3.0f64).boxed(), higher_len),
            Just(None).boxed(),
        ),
        Kind::Breakpoint => (
            vec_of(dyadic(), d),
            vec_of(near_break(), d),
            vec_of(dyadic(), d),
            vec_of(near_break(), d),
            prop_oneof![
                zeros(higher_len),
                vec_of((-3.0..3.0f64).boxed(), higher_len)
            ]
            .boxed(),
            Just(None).boxed(),
        ),
        Kind::FreeFall => {
            // ‖δ‖ around the threshold 1e-3 along an axis, or small/zero components.
            let threshold = (
                prop::sample::select(vec![
                    1e-3,
                    1e-3 * (1.0 + 1e-9),
                    1e-3 * (1.0 - 1e-9),
                    1.001e-3,
                    0.999e-3,
                    2e-3,
                ]),
                0..d,
                any::<bool>(),
            )
                .prop_map(move |(t, axis, negative)| {
                    let mut delta = vec![0.0; d];
                    delta[axis] = if negative { -t } else { t };
                    delta
                });
            (
                moderate(5.0),
                vec_of(small_or_zero(), d),
                moderate(3.0),
                vec_of(small_or_zero(), d),
                prop_oneof![
                    zeros(higher_len),
                    vec_of((-3.0..3.0f64).boxed(), higher_len)
                ]
                .boxed(),
                prop_oneof![vec_of(small_or_zero(), d), threshold.boxed()]
                    .prop_map(Some)
                    .boxed(),
            )
        }
    };
    (p_star, e_p, v_star, e_v, attitude, higher, free_fall)
        .prop_map(
            |(p_star, e_p, v_star, e_v, attitude, higher, free_fall)| Base {
                p_star,
                e_p,
                v_star,
                e_v,
                attitude,
                higher,
                free_fall,
            },
        )
        .boxed()
}

fn any_base(layout: Layout, attitude: fn() -> BoxedStrategy<Vec<f64>>) -> BoxedStrategy<Base> {
    prop_oneof![
        2 => base(layout, Kind::Moderate, attitude()),
        1 => base(layout, Kind::Breakpoint, attitude()),
        1 => base(layout, Kind::FreeFall, attitude()),
    ]
    .boxed()
}

fn assemble(layout: Layout, g: f64, b: &Base) -> Vec<f64> {
    let d = layout.dim;
    let mut x = vec![0.0; layout.len()];
    for i in 0..d {
        x[layout.p() + i] = b.p_star[i] + b.e_p[i];
        x[layout.v() + i] = b.v_star[i] + b.e_v[i];
        x[layout.jet(0) + i] = b.p_star[i];
        x[layout.jet(1) + i] = b.v_star[i];
    }
    x[layout.att()..layout.att() + layout.attitude].copy_from_slice(&b.attitude);
    x[layout.jet(2)..].copy_from_slice(&b.higher);
    if let Some(delta) = &b.free_fall {
        for (i, &di) in delta.iter().enumerate() {
            let up = if i == d - 1 { g } else { 0.0 };
            x[layout.jet(2) + i] = di - up;
        }
    }
    x
}

/// A corruption of a valid input.
#[derive(Clone, Debug)]
enum Mutation {
    None,
    /// Set a few components of any field (state or jet) to wild values.
    Components(Vec<(Index, f64)>),
    /// Every component wild.
    AllWild(Vec<f64>),
    /// e_p ← a e_p, e_v ← b e_v.
    ScaleErrors(f64, f64),
    /// One derivative of the jet (ṗ* … ) scaled.
    ScaleJet(Index, f64),
    /// A system-specific corruption of the attitude (see `System::mutate_attitude`).
    Attitude {
        kind: usize,
        index: Index,
        value: f64,
    },
}

fn mutation(layout: Layout, attitude_kinds: usize) -> BoxedStrategy<Mutation> {
    prop_oneof![
        3 => Just(Mutation::None),
        3 => prop::collection::vec((any::<Index>(), wild()), 1..=4).prop_map(Mutation::Components),
        1 => vec_of(wild(), layout.len()).prop_map(Mutation::AllWild),
        1 => (factor(), factor()).prop_map(|(a, b)| Mutation::ScaleErrors(a, b)),
        1 => (any::<Index>(), factor()).prop_map(|(k, f)| Mutation::ScaleJet(k, f)),
        3 => (0..attitude_kinds, any::<Index>(), attitude_value())
            .prop_map(|(kind, index, value)| Mutation::Attitude { kind, index, value }),
    ]
    .boxed()
}

fn apply<S: System>(x: &mut [f64], m: &Mutation) {
    let l = S::LAYOUT;
    match m {
        Mutation::None => {}
        Mutation::Components(c) => {
            for (i, value) in c {
                x[i.index(l.len())] = *value;
            }
        }
        Mutation::AllWild(values) => x.copy_from_slice(values),
        Mutation::ScaleErrors(a, b) => {
            for i in 0..l.dim {
                let (p, p_star) = (l.p() + i, l.jet(0) + i);
                x[p] = x[p_star] + (x[p] - x[p_star]) * a;
                let (v, v_star) = (l.v() + i, l.jet(1) + i);
                x[v] = x[v_star] + (x[v] - x[v_star]) * b;
            }
        }
        Mutation::ScaleJet(k, f) => {
            let start = l.jet(1 + k.index(l.jet_len - 1));
            for xi in &mut x[start..start + l.dim] {
                *xi *= f;
            }
        }
        Mutation::Attitude { kind, index, value } => S::mutate_attitude(
            &mut x[l.att()..l.att() + l.attitude],
            *kind,
            index.index(l.attitude),
            *value,
        ),
    }
}

// ---------------------------------------------------------------------------------------------
// Numerics for the oracle

/// ‖x‖ without overflow or underflow.
fn robust_norm(x: &[f64]) -> f64 {
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    scale * x.iter().map(|v| (v / scale).powi(2)).sum::<f64>().sqrt()
}

fn all_finite(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// Clearly valid below this relative deviation, clearly invalid above `INVALID`: in between
/// (2× the tolerance around the tolerance) either answer is fine.
const VALID: f64 = 0.5e-6;
const INVALID: f64 = 2e-6;

// ---------------------------------------------------------------------------------------------
// The systems

/// The command, flattened, and what the checks need of it.
struct Summary {
    fields: Vec<(&'static str, f64)>,
    r_star: Vec<f64>,
    force: Vec<f64>,
    /// (T_l, slack) for the load.
    tension: Option<(f64, bool)>,
}

struct Call {
    result: Result<Summary, ControlError>,
    /// `Debug` of the whole result, for determinism.
    repr: String,
    /// Outputs of `evaluate`, under the names `control` uses in `NonFiniteOutput`.
    outputs: Vec<(&'static str, Vec<f64>)>,
}

trait System {
    const NAME: &'static str;
    const LAYOUT: Layout;
    /// Name of the force whose norm is checked (`SingularForce`).
    const FORCE: &'static str;
    const ATTITUDE_KINDS: usize;
    /// Error kinds a thorough fuzzing run must see.
    const KINDS: &'static [&'static str];
    type Params: Clone + Copy + Debug + 'static;
    fn params(moderate: bool) -> BoxedStrategy<Self::Params>;
    fn gravity(p: &Self::Params) -> f64;
    /// A valid attitude.
    fn attitude() -> BoxedStrategy<Vec<f64>>;
    fn mutate_attitude(att: &mut [f64], kind: usize, index: usize, value: f64);
    fn call(p: &Self::Params, x: &[f64]) -> Result<Call, String>;
    /// The components of an input field, by the name `NonFinite` uses.
    fn input_field(x: &[f64], name: &str) -> Option<Vec<f64>>;
    /// (clearly valid, clearly invalid) of a finite attitude.
    fn structure(att: &[f64]) -> (bool, bool);
    /// Checks an error of the structural kinds (not unit, not ⊥, not a rotation).
    fn check_structural(e: &ControlError, x: &[f64]) -> Result<(), String>;
}

fn v3(x: &[f64]) -> Vector3<f64> {
    Vector3::new(x[0], x[1], x[2])
}

fn v2(x: &[f64]) -> Vector2<f64> {
    Vector2::new(x[0], x[1])
}

fn push<'a>(
    f: &mut Vec<(&'static str, f64)>,
    name: &'static str,
    v: impl IntoIterator<Item = &'a f64>,
) {
    f.extend(v.into_iter().map(|&x| (name, x)));
}

fn tolerances() -> Tolerances {
    Tolerances::default()
}

// --- load

struct Load;

fn load_input(x: &[f64]) -> (load::State, load::Reference) {
    let l = Load::LAYOUT;
    let state = load::State {
        p_l: v3(&x[0..3]),
        v_l: v3(&x[3..6]),
        r_l: v3(&x[6..9]),
        omega_l: v3(&x[9..12]),
    };
    let jet = core::array::from_fn(|k| v3(&x[l.jet(k)..]));
    (state, load::Reference { jet })
}

/// (r_l clearly unit, clearly not unit, ω_l clearly ⊥, clearly not ⊥) of finite r_l, ω_l.
fn load_structure(att: &[f64]) -> (bool, bool, bool, bool) {
    let r = v3(&att[0..3]);
    let w = v3(&att[3..6]);
    let n = robust_norm(r.as_slice());
    let (r_good, r_bad) = ((n - 1.0).abs() <= VALID, (n - 1.0).abs() > INVALID);
    // |ω·r| / max(1, ‖ω‖), scaled so that nothing overflows.
    let scale = w.amax().max(1.0);
    let ws = w / scale;
    let rel = ws.dot(&r).abs() / (1.0 / scale).max(ws.norm());
    (r_good, r_bad, rel <= VALID, rel > INVALID)
}

impl System for Load {
    const NAME: &'static str = "load";
    const LAYOUT: Layout = Layout {
        dim: 3,
        attitude: 6,
        jet_len: load::JET_LEN,
    };
    const FORCE: &'static str = "U_l";
    const ATTITUDE_KINDS: usize = 5;
    const KINDS: &'static [&'static str] = &[
        "Ok",
        "NonFinite",
        "NotUnit",
        "NotPerpendicular",
        "SingularForce",
        "NonFiniteOutput",
    ];
    type Params = load::Params;

    fn params(moderate: bool) -> BoxedStrategy<load::Params> {
        (
            gravity(moderate),
            positive(moderate),
            positive(moderate),
            positive(moderate),
            positive(moderate),
            positive(moderate),
            positive(moderate),
            positive(moderate),
            law(moderate),
        )
            .prop_map(
                |(g, m, m_l, rope_length, k_r, w_r, k_w, w_w, law)| load::Params {
                    observer: slung_runtime::Observer::OFF,
                    g,
                    m,
                    m_l,
                    rope_length,
                    k_r,
                    w_r,
                    k_w,
                    w_w,
                    law,
                },
            )
            .boxed()
    }

    fn gravity(p: &load::Params) -> f64 {
        p.g
    }

    fn attitude() -> BoxedStrategy<Vec<f64>> {
        (0.0..PI, 0.0..2.0 * PI, prop::array::uniform3(-5.0..5.0f64))
            .prop_map(|(theta, phi, a)| {
                let r = Vector3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                );
                let a = Vector3::from(a);
                let w = a - r * a.dot(&r);
                vec![r.x, r.y, r.z, w.x, w.y, w.z]
            })
            .boxed()
    }

    /// 0: r_l scaled; 1: ω_l tilted towards r_l; 2: ω_l scaled; 3: one component of r_l moved;
    /// 4: ω_l parallel to r_l.
    fn mutate_attitude(att: &mut [f64], kind: usize, index: usize, value: f64) {
        let r = v3(&att[0..3]);
        let w = v3(&att[3..6]);
        let (r, w) = match kind {
            0 => (r * value, w),
            1 => (r, w + r * value),
            2 => (r, w * value),
            3 => {
                let mut r = r;
                r[index % 3] += value;
                (r, w)
            }
            _ => (r, r * value),
        };
        att[0..3].copy_from_slice(r.as_slice());
        att[3..6].copy_from_slice(w.as_slice());
    }

    fn call(p: &load::Params, x: &[f64]) -> Result<Call, String> {
        let c = load::Controller::new(*p).map_err(|e| format!("valid parameters refused: {e}"))?;
        let (s, r) = load_input(x);
        let result = c.control(&s, &r);
        let repr = format!("{result:?}");
        let o = c.evaluate(&s, &slung_runtime::Estimates::ZERO, &r);
        let outputs = vec![
            ("U_l", o.force_l.to_vec()),
            ("r_star", o.r_star.to_vec()),
            ("dU_l", o.force_l_dot.to_vec()),
            ("ddU_l", o.force_l_ddot.to_vec()),
            ("dr_star", o.r_star_dot.to_vec()),
            ("ddr_star", o.r_star_ddot.to_vec()),
            ("omega_star", o.omega_star.to_vec()),
            ("domega_star", o.omega_star_dot.to_vec()),
            ("tau", o.tau.to_vec()),
            ("U", o.vehicle_force.to_vec()),
            ("T_l", vec![o.tension]),
            ("V", vec![o.lyapunov]),
        ];
        // With the verification part, the V̇ identities that `control` then checks too.
        #[cfg(feature = "verification")]
        let outputs = {
            let f = c.evaluate_verification(&s, &slung_runtime::Estimates::ZERO, &r);
            let mut outputs = outputs;
            outputs.push(("dV", vec![f.lyapunov_dot]));
            outputs.push(("dV_formula", vec![f.lyapunov_dot_formula]));
            outputs
        };
        let result = result.map(|c| {
            let mut f = Vec::new();
            push(&mut f, "vehicle_force", &c.vehicle_force);
            push(&mut f, "tau", &c.tau);
            push(&mut f, "tension", [&c.tension]);
            push(&mut f, "r_star", &c.r_star);
            push(&mut f, "force_l", &c.force_l);
            push(&mut f, "force_l_dot", &c.force_l_dot);
            push(&mut f, "force_l_ddot", &c.force_l_ddot);
            push(&mut f, "r_star_dot", &c.r_star_dot);
            push(&mut f, "r_star_ddot", &c.r_star_ddot);
            push(&mut f, "omega_star", &c.omega_star);
            push(&mut f, "omega_star_dot", &c.omega_star_dot);
            push(&mut f, "lyapunov", [&c.lyapunov]);
            #[cfg(feature = "verification")]
            {
                push(&mut f, "lyapunov_dot", [&c.lyapunov_dot]);
                push(&mut f, "lyapunov_dot_formula", [&c.lyapunov_dot_formula]);
            }
            Summary {
                fields: f,
                r_star: c.r_star.as_slice().to_vec(),
                force: c.force_l.as_slice().to_vec(),
                tension: Some((c.tension, c.slack)),
            }
        });
        Ok(Call {
            result,
            repr,
            outputs,
        })
    }

    fn input_field(x: &[f64], name: &str) -> Option<Vec<f64>> {
        let l = Self::LAYOUT;
        let names = ["p_l", "v_l", "r_l", "omega_l"];
        let jet = ["p*", "dp*", "ddp*", "dddp*", "ddddp*"];
        let start = if let Some(i) = names.iter().position(|&n| n == name) {
            3 * i
        } else {
            l.jet(jet.iter().position(|&n| n == name)?)
        };
        Some(x[start..start + 3].to_vec())
    }

    fn structure(att: &[f64]) -> (bool, bool) {
        let (r_good, r_bad, w_good, w_bad) = load_structure(att);
        (r_good && w_good, r_bad || w_bad)
    }

    fn check_structural(e: &ControlError, x: &[f64]) -> Result<(), String> {
        let tol = tolerances();
        // The load checks every field for finiteness first.
        if !all_finite(x) {
            return Err("a structural error for a non-finite input".into());
        }
        let (r_good, r_bad, w_good, _) = load_structure(&x[6..12]);
        match *e {
            ControlError::NotUnit {
                field,
                norm,
                tolerance,
            } => {
                if field != "r_l" || tolerance != tol.unit {
                    return Err("NotUnit names the wrong field or tolerance".into());
                }
                if r_good {
                    return Err("NotUnit for a unit r_l".into());
                }
                if (norm - 1.0).abs() <= tolerance {
                    return Err("NotUnit with a norm within the tolerance".into());
                }
                Ok(())
            }
            ControlError::NotPerpendicular { dot, tolerance } => {
                if r_bad {
                    return Err("NotPerpendicular before NotUnit for a non-unit r_l".into());
                }
                if w_good {
                    return Err("NotPerpendicular for ω_l ⊥ r_l".into());
                }
                if !tolerance.is_finite() || dot.abs() <= tolerance {
                    return Err("NotPerpendicular with |dot| within a (finite) tolerance".into());
                }
                Ok(())
            }
            _ => Err("an error kind the load does not give".into()),
        }
    }
}

// --- quad3d

struct Quad3d;

fn quad3d_input(x: &[f64]) -> (quad3d::State, quad3d::Reference) {
    let l = Quad3d::LAYOUT;
    let state = quad3d::State {
        p: v3(&x[0..3]),
        v: v3(&x[3..6]),
        rot: Matrix3::from_row_slice(&x[6..15]),
    };
    let jet = core::array::from_fn(|k| v3(&x[l.jet(k)..]));
    (state, quad3d::Reference { jet })
}

fn rotation_deviation(r: &Matrix3<f64>) -> (f64, f64) {
    let deviation = (r.transpose() * r - Matrix3::identity())
        .iter()
        .fold(0.0f64, |m, v| {
            if v.is_nan() {
                f64::INFINITY
            } else {
                m.max(v.abs())
            }
        });
    (deviation, r.determinant())
}

impl System for Quad3d {
    const NAME: &'static str = "quad3d";
    const LAYOUT: Layout = Layout {
        dim: 3,
        attitude: 9,
        jet_len: quad3d::JET_LEN,
    };
    const FORCE: &'static str = "U";
    const ATTITUDE_KINDS: usize = 5;
    const KINDS: &'static [&'static str] = &[
        "Ok",
        "NonFinite",
        "NotRotation",
        "SingularForce",
        "NonFiniteOutput",
    ];
    type Params = quad3d::Params;

    fn params(moderate: bool) -> BoxedStrategy<quad3d::Params> {
        (
            gravity(moderate),
            positive(moderate),
            positive(moderate),
            any_finite(moderate),
            law(moderate),
        )
            .prop_map(|(g, k_r, w, yaw_rate, law)| quad3d::Params {
                g,
                k_r,
                w,
                yaw_rate,
                law,
            })
            .boxed()
    }

    fn gravity(p: &quad3d::Params) -> f64 {
        p.g
    }

    fn attitude() -> BoxedStrategy<Vec<f64>> {
        prop::array::uniform3(-3.2..3.2f64)
            .prop_map(|a| {
                let m = Rotation3::new(Vector3::from(a)).into_inner();
                m.transpose().as_slice().to_vec()
            })
            .boxed()
    }

    /// 0: R scaled; 1: one entry moved; 2: reflected (a column negated, −R, two rows swapped);
    /// 3: sheared R(I + s eᵢeⱼᵀ); 4: every entry the same value.
    fn mutate_attitude(att: &mut [f64], kind: usize, index: usize, value: f64) {
        let r = Matrix3::from_row_slice(att);
        let r = match kind {
            0 => r * value,
            1 => {
                let mut r = r;
                r[(index / 3, index % 3)] += value;
                r
            }
            2 => match index % 3 {
                0 => r * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0)),
                1 => -r,
                _ => {
                    let mut r = r;
                    r.swap_rows(0, 2);
                    r
                }
            },
            3 => {
                let mut shear = Matrix3::identity();
                shear[(index / 3, index % 3)] += value;
                r * shear
            }
            _ => Matrix3::repeat(value),
        };
        att.copy_from_slice(r.transpose().as_slice());
    }

    fn call(p: &quad3d::Params, x: &[f64]) -> Result<Call, String> {
        let c =
            quad3d::Controller::new(*p).map_err(|e| format!("valid parameters refused: {e}"))?;
        let (s, r) = quad3d_input(x);
        let result = c.control(&s, &r);
        let repr = format!("{result:?}");
        let o = c.evaluate(&s, &r);
        let outputs = vec![
            ("U", o.force.to_vec()),
            ("dU", o.force_dot.to_vec()),
            ("r_star", o.r_star.to_vec()),
            ("dr_star", o.r_star_dot.to_vec()),
            ("omega", o.omega.to_vec()),
            ("T", vec![o.thrust]),
            ("V", v_outputs!(o, c, &s, &r)),
        ];
        let result = result.map(|c| {
            let mut f = Vec::new();
            push(&mut f, "thrust", [&c.thrust]);
            push(&mut f, "omega", &c.omega);
            push(&mut f, "force", &c.force);
            push(&mut f, "force_dot", &c.force_dot);
            push(&mut f, "r_star", &c.r_star);
            push(&mut f, "r_star_dot", &c.r_star_dot);
            push(&mut f, "lyapunov", [&c.lyapunov]);
            #[cfg(feature = "verification")]
            {
                push(&mut f, "lyapunov_dot", [&c.lyapunov_dot]);
                push(&mut f, "lyapunov_dot_formula", [&c.lyapunov_dot_formula]);
            }
            Summary {
                fields: f,
                r_star: c.r_star.as_slice().to_vec(),
                force: c.force.as_slice().to_vec(),
                tension: None,
            }
        });
        Ok(Call {
            result,
            repr,
            outputs,
        })
    }

    fn input_field(x: &[f64], name: &str) -> Option<Vec<f64>> {
        match name {
            "p" => Some(x[0..3].to_vec()),
            "v" => Some(x[3..6].to_vec()),
            "R" => Some(x[6..15].to_vec()),
            "reference" => Some(x[Self::LAYOUT.jet(0)..].to_vec()),
            _ => None,
        }
    }

    fn structure(att: &[f64]) -> (bool, bool) {
        let (deviation, det) = rotation_deviation(&Matrix3::from_row_slice(att));
        (
            deviation <= VALID && det > 0.0,
            deviation > INVALID || det.is_nan() || det <= 0.0,
        )
    }

    fn check_structural(e: &ControlError, x: &[f64]) -> Result<(), String> {
        let tol = tolerances();
        // p, v and R are checked for finiteness before R's structure.
        if !all_finite(&x[0..15]) {
            return Err("NotRotation for a non-finite p, v or R".into());
        }
        match *e {
            ControlError::NotRotation {
                deviation,
                det,
                tolerance,
            } => {
                if tolerance != tol.orthonormal {
                    return Err("NotRotation with the wrong tolerance".into());
                }
                if Self::structure(&x[6..15]).0 {
                    return Err("NotRotation for a rotation".into());
                }
                if deviation <= tolerance && det > 0.0 {
                    return Err("NotRotation whose numbers are those of a rotation".into());
                }
                Ok(())
            }
            _ => Err("an error kind quad3d does not give".into()),
        }
    }
}

// --- quad2d

struct Quad2d;

fn quad2d_input(x: &[f64]) -> (quad2d::State, quad2d::Reference) {
    let l = Quad2d::LAYOUT;
    let state = quad2d::State {
        p: v2(&x[0..2]),
        v: v2(&x[2..4]),
        theta: x[4],
    };
    let jet = core::array::from_fn(|k| v2(&x[l.jet(k)..]));
    (state, quad2d::Reference { jet })
}

impl System for Quad2d {
    const NAME: &'static str = "quad2d";
    const LAYOUT: Layout = Layout {
        dim: 2,
        attitude: 1,
        jet_len: quad2d::JET_LEN,
    };
    const FORCE: &'static str = "U";
    const ATTITUDE_KINDS: usize = 3;
    const KINDS: &'static [&'static str] = &["Ok", "NonFinite", "SingularForce", "NonFiniteOutput"];
    type Params = quad2d::Params;

    fn params(moderate: bool) -> BoxedStrategy<quad2d::Params> {
        (
            gravity(moderate),
            positive(moderate),
            positive(moderate),
            law(moderate),
        )
            .prop_map(|(g, k_r, w, law)| quad2d::Params { g, k_r, w, law })
            .boxed()
    }

    fn gravity(p: &quad2d::Params) -> f64 {
        p.g
    }

    fn attitude() -> BoxedStrategy<Vec<f64>> {
        prop_oneof![-PI..PI, -100.0..100.0f64]
            .prop_map(|t| vec![t])
            .boxed()
    }

    /// 0: θ set; 1: θ moved; 2: θ scaled.
    fn mutate_attitude(att: &mut [f64], kind: usize, _index: usize, value: f64) {
        att[0] = match kind {
            0 => value,
            1 => att[0] + value,
            _ => att[0] * value,
        };
    }

    fn call(p: &quad2d::Params, x: &[f64]) -> Result<Call, String> {
        let c =
            quad2d::Controller::new(*p).map_err(|e| format!("valid parameters refused: {e}"))?;
        let (s, r) = quad2d_input(x);
        let result = c.control(&s, &r);
        let repr = format!("{result:?}");
        let o = c.evaluate(&s, &r);
        let outputs = vec![
            ("U", o.force.to_vec()),
            ("dU", o.force_dot.to_vec()),
            ("r_star", o.r_star.to_vec()),
            ("dr_star", o.r_star_dot.to_vec()),
            ("T", vec![o.thrust, o.omega]),
            ("V", v_outputs!(o, c, &s, &r)),
        ];
        let result = result.map(|c| {
            let mut f = Vec::new();
            push(&mut f, "thrust", [&c.thrust]);
            push(&mut f, "omega", [&c.omega]);
            push(&mut f, "force", &c.force);
            push(&mut f, "force_dot", &c.force_dot);
            push(&mut f, "r_star", &c.r_star);
            push(&mut f, "r_star_dot", &c.r_star_dot);
            push(&mut f, "lyapunov", [&c.lyapunov]);
            #[cfg(feature = "verification")]
            {
                push(&mut f, "lyapunov_dot", [&c.lyapunov_dot]);
                push(&mut f, "lyapunov_dot_formula", [&c.lyapunov_dot_formula]);
            }
            Summary {
                fields: f,
                r_star: c.r_star.as_slice().to_vec(),
                force: c.force.as_slice().to_vec(),
                tension: None,
            }
        });
        Ok(Call {
            result,
            repr,
            outputs,
        })
    }

    fn input_field(x: &[f64], name: &str) -> Option<Vec<f64>> {
        match name {
            "p" => Some(x[0..2].to_vec()),
            "v" => Some(x[2..4].to_vec()),
            "theta" => Some(vec![x[4]]),
            "reference" => Some(x[Self::LAYOUT.jet(0)..].to_vec()),
            _ => None,
        }
    }

    fn structure(_att: &[f64]) -> (bool, bool) {
        (true, false)
    }

    fn check_structural(_e: &ControlError, _x: &[f64]) -> Result<(), String> {
        Err("an error kind quad2d does not give".into())
    }
}

// ---------------------------------------------------------------------------------------------
// The property

fn kind_name(r: &Result<Summary, ControlError>) -> &'static str {
    match r {
        Ok(_) => "Ok",
        Err(ControlError::NonFinite { .. }) => "NonFinite",
        Err(ControlError::SingularForce { .. }) => "SingularForce",
        Err(ControlError::NotUnit { .. }) => "NotUnit",
        Err(ControlError::NotRotation { .. }) => "NotRotation",
        Err(ControlError::NotPerpendicular { .. }) => "NotPerpendicular",
        Err(ControlError::NonFiniteOutput { .. }) => "NonFiniteOutput",
    }
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "(non-string panic payload)".into()
    }
}

/// Runs the controller on one input and checks properties 1–4; returns the outcome's kind.
fn check<S: System>(p: &S::Params, x: &[f64]) -> Result<&'static str, String> {
    let guarded = || {
        catch_unwind(AssertUnwindSafe(|| S::call(p, x)))
            .map_err(|e| format!("`control` panicked: {}", panic_message(&*e)))?
    };
    let call = guarded()?;
    let again = guarded()?;
    if call.repr != again.repr {
        return Err(format!(
            "not deterministic: {} then {}",
            call.repr, again.repr
        ));
    }
    let tol = tolerances();
    let l = S::LAYOUT;
    let finite = all_finite(x);
    let att = &x[l.att()..l.att() + l.attitude];
    let (good_structure, bad_structure) = if all_finite(att) {
        S::structure(att)
    } else {
        (false, true)
    };
    let invalid = !finite || bad_structure;
    let kind = kind_name(&call.result);
    let fail = |why: &str| Err(format!("{why}: {}", call.repr));
    match &call.result {
        Ok(c) => {
            if invalid {
                return fail("Ok for an invalid input");
            }
            if let Some((name, value)) = c.fields.iter().find(|(_, v)| !v.is_finite()) {
                return fail(&format!("non-finite `{name}` = {value} in an Ok command"));
            }
            let n = robust_norm(&c.r_star);
            if (n - 1.0).abs() > 1e-9 {
                return fail(&format!("‖r*‖ = {n} in an Ok command"));
            }
            let f = robust_norm(&c.force);
            if f < tol.min_force * (1.0 - 1e-12) {
                return fail(&format!("‖{}‖ = {f:e} below the threshold", S::FORCE));
            }
            if let Some((tension, slack)) = c.tension {
                if slack != (tension <= 0.0) {
                    return fail("slack is not T_l ≤ 0");
                }
            }
        }
        Err(ControlError::NonFinite { field, value }) => {
            if value.is_finite() {
                return fail("NonFinite with a finite value");
            }
            let Some(v) = S::input_field(x, field) else {
                return fail("NonFinite names no input field");
            };
            let same = |c: &f64| (c.is_nan() && value.is_nan()) || c == value;
            if !v.iter().any(same) {
                return fail("NonFinite names a field without that value");
            }
        }
        Err(ControlError::SingularForce {
            field,
            norm,
            threshold,
        }) => {
            if invalid {
                return fail("SingularForce for an invalid input");
            }
            if *field != S::FORCE || *threshold != tol.min_force {
                return fail("SingularForce names the wrong field or threshold");
            }
            if !norm.is_finite() || *norm < 0.0 || *norm >= *threshold {
                return fail("SingularForce with a norm that is not finite and below threshold");
            }
            let force = &call.outputs.iter().find(|(n, _)| n == field).unwrap().1;
            if !all_finite(force) || robust_norm(force) > *threshold * (1.0 + 1e-12) {
                return fail(&format!(
                    "SingularForce for a force {force:?} that is not small and finite"
                ));
            }
        }
        Err(ControlError::NonFiniteOutput { field, value }) => {
            if invalid {
                return fail("NonFiniteOutput for an invalid input");
            }
            if value.is_finite() {
                return fail("NonFiniteOutput with a finite value");
            }
            let Some((_, out)) = call.outputs.iter().find(|(n, _)| n == field) else {
                return fail("NonFiniteOutput names no output");
            };
            if all_finite(out) {
                return fail(&format!("NonFiniteOutput for a finite output {out:?}"));
            }
        }
        Err(e) => {
            if finite && good_structure {
                return fail("a structural error for a valid input");
            }
            if let Err(why) = S::check_structural(e, x) {
                return fail(&why);
            }
        }
    }
    Ok(kind)
}

type Counts = RefCell<BTreeMap<&'static str, usize>>;

fn report(title: &str, counts: &Counts, start: Instant) {
    println!(
        "{title}: {} cases in {:.2} s: {:?}",
        counts.borrow().values().sum::<usize>(),
        start.elapsed().as_secs_f64(),
        counts.borrow()
    );
}

/// Properties 1–4 over any input: valid bases (moderate, breakpoints, free fall) corrupted,
/// under wide and extreme valid parameters; every error kind must be seen.
fn fuzz<S: System>() {
    let start = Instant::now();
    let strategy = (
        S::params(false),
        any_base(S::LAYOUT, S::attitude),
        mutation(S::LAYOUT, S::ATTITUDE_KINDS),
    );
    let counts = Counts::default();
    let mut runner = TestRunner::new(config(FUZZ_CASES));
    let result = runner.run(&strategy, |(params, base, m)| {
        let mut x = assemble(S::LAYOUT, S::gravity(&params), &base);
        apply::<S>(&mut x, &m);
        let kind = check::<S>(&params, &x)
            .map_err(|why| TestCaseError::fail(format!("{why}\n  params {params:?}\n  x {x:?}")))?;
        *counts.borrow_mut().entry(kind).or_default() += 1;
        Ok(())
    });
    if let Err(e) = result {
        panic!("{}: {e}", S::NAME);
    }
    report(&format!("{} fuzz", S::NAME), &counts, start);
    for kind in S::KINDS {
        assert!(
            counts.borrow().contains_key(kind),
            "{}: no `{kind}` in {FUZZ_CASES} fuzzed cases: {:?}",
            S::NAME,
            counts.borrow()
        );
    }
}

/// Valid inputs with moderate parameters of one base kind: properties 1–4, and the outcome
/// shares of property 5.
fn valid<S: System>(kind: Kind) {
    let start = Instant::now();
    let strategy = (S::params(true), base(S::LAYOUT, kind, S::attitude()));
    let counts = Counts::default();
    let mut runner = TestRunner::new(config(VALID_CASES));
    let result = runner.run(&strategy, |(params, base)| {
        let x = assemble(S::LAYOUT, S::gravity(&params), &base);
        let outcome = check::<S>(&params, &x);
        let kind_seen = outcome
            .map_err(|why| TestCaseError::fail(format!("{why}\n  params {params:?}\n  x {x:?}")))?;
        // Valid moderate inputs: never an input error, never an overflow.
        if !["Ok", "SingularForce"].contains(&kind_seen) {
            return Err(TestCaseError::fail(format!(
                "{kind_seen} for a valid {kind:?} input\n  params {params:?}\n  x {x:?}"
            )));
        }
        *counts.borrow_mut().entry(kind_seen).or_default() += 1;
        Ok(())
    });
    if let Err(e) = result {
        panic!("{} {kind:?}: {e}", S::NAME);
    }
    report(&format!("{} valid {kind:?}", S::NAME), &counts, start);
    let counts = counts.borrow();
    let total = counts.values().sum::<usize>() as f64;
    let ok = counts.get("Ok").copied().unwrap_or(0) as f64;
    match kind {
        Kind::FreeFall => assert!(
            counts.contains_key("Ok") && counts.contains_key("SingularForce"),
            "{}: near free fall both Ok and SingularForce must occur: {counts:?}",
            S::NAME
        ),
        _ => assert!(
            ok > 0.9 * total,
            "{}: only {ok} of {total} valid {kind:?} inputs took the Ok path: {counts:?}",
            S::NAME
        ),
    }
}

#[test]
fn load_takes_any_input() {
    fuzz::<Load>();
}

#[test]
fn quad3d_takes_any_input() {
    fuzz::<Quad3d>();
}

#[test]
fn quad2d_takes_any_input() {
    fuzz::<Quad2d>();
}

#[test]
fn load_valid_inputs_succeed() {
    valid::<Load>(Kind::Moderate);
    valid::<Load>(Kind::Breakpoint);
    valid::<Load>(Kind::FreeFall);
}

#[test]
fn quad3d_valid_inputs_succeed() {
    valid::<Quad3d>(Kind::Moderate);
    valid::<Quad3d>(Kind::Breakpoint);
    valid::<Quad3d>(Kind::FreeFall);
}

#[test]
fn quad2d_valid_inputs_succeed() {
    valid::<Quad2d>(Kind::Moderate);
    valid::<Quad2d>(Kind::Breakpoint);
    valid::<Quad2d>(Kind::FreeFall);
}

/// Regression, found by `*_valid_inputs_succeed` (Breakpoint): the chains compute Ψ (|e_v| > 1)
/// as 1/(1 + (Ω(e_v) − e_v)/(σ(e_p) + e_v)), exact only while σ + e_v ≠ 0, i.e. |σ| ≤ 1. The
/// thesis's σ polynomial, expanded in s, rounded past ∓1 next to e_p = ∓3/2
/// (σ(−1.5 + 1 ulp) = −1 − 8.9e-16), so with e_v = −σ the denominator was exactly 0 and a valid
/// state was refused with `NonFiniteOutput`. `derivations/shaping.rs` now writes the pieces in
/// the distance to the saturation (thesis: 1 + u³ + ½u⁴, u = s − 3/2; C3: 1 − (1 − t)⁴(t² + t + ½)),
/// which cannot round past 1.
#[test]
fn psi_corner_regression() {
    let cases = [
        (Shaping::Thesis, -1.4999999999999998, 1.0000000000000009),
        (Shaping::C3, -1.4999999999999993, 1.0000000000000002),
    ];
    for (shaping, e_p, e_v) in cases {
        let law = PositionLaw::Bounded { k: 1.0, shaping };
        let load = load::Controller::new(load::Params {
            observer: slung_runtime::Observer::OFF,
            g: 9.81,
            m: 1.0,
            m_l: 0.3,
            rope_length: 1.0,
            k_r: 1.0,
            w_r: 1.0,
            k_w: 1.0,
            w_w: 1.0,
            law,
        })
        .unwrap();
        let s = load::State {
            p_l: Vector3::new(0.0, 0.0, e_p),
            v_l: Vector3::new(0.0, 0.0, e_v),
            r_l: Vector3::z(),
            omega_l: Vector3::zeros(),
        };
        let r = load::Reference::setpoint(Vector3::zeros());
        let load = load.control(&s, &r).map(|_| ());
        let quad3d = quad3d::Controller::new(quad3d::Params {
            g: 9.81,
            k_r: 1.0,
            w: 1.0,
            yaw_rate: 0.0,
            law,
        })
        .unwrap();
        let s = quad3d::State {
            p: Vector3::new(0.0, 0.0, e_p),
            v: Vector3::new(0.0, 0.0, e_v),
            rot: Matrix3::identity(),
        };
        let quad3d = quad3d
            .control(&s, &quad3d::Reference::setpoint(Vector3::zeros()))
            .map(|_| ());
        let quad2d = quad2d::Controller::new(quad2d::Params {
            g: 9.81,
            k_r: 1.0,
            w: 1.0,
            law,
        })
        .unwrap();
        let s = quad2d::State {
            p: Vector2::new(e_p, 0.0),
            v: Vector2::new(e_v, 0.0),
            theta: 0.0,
        };
        let quad2d = quad2d
            .control(&s, &quad2d::Reference::setpoint(Vector2::zeros()))
            .map(|_| ());
        assert!(
            load.is_ok() && quad3d.is_ok() && quad2d.is_ok(),
            "{shaping:?}, e_p = {e_p:?}, e_v = {e_v:?}: load {load:?}, quad3d {quad3d:?}, quad2d {quad2d:?}"
        );
    }
}

/// The failures the properties found, fixed in `validate.rs`, as fixed cases.
#[test]
fn found_failures_stay_fixed() {
    // 1. ω_l not ⊥ r_l but accepted: ‖ω_l‖ overflowed to inf, and the tolerance with it
    //    (then NonFiniteOutput "ddU_l" = −inf). Found as ω_l = (f64::MAX, 0, 0).
    let c = load::Controller::new(load::Params {
        observer: slung_runtime::Observer::OFF,
        g: 5.0,
        m: 0.05,
        m_l: 0.05,
        rope_length: 0.05,
        k_r: 0.05,
        w_r: 0.05,
        k_w: 0.05,
        w_w: 0.05,
        law: PositionLaw::Linear {
            k1: 0.05,
            k2: 0.00894427190999916,
        },
    })
    .unwrap();
    let r_l = Vector3::new(
        -0.03298123400949944,
        -0.33289462716672913,
        0.9423870783317941,
    );
    for omega_l in [
        Vector3::new(f64::MAX, 0.0, 0.0),
        r_l * 1e200,
        Vector3::new(1e155, -1e155, 1e154),
    ] {
        let s = load::State {
            p_l: Vector3::zeros(),
            v_l: Vector3::zeros(),
            r_l,
            omega_l,
        };
        let e = c.control(&s, &load::Reference::setpoint(Vector3::zeros()));
        assert!(
            matches!(e, Err(ControlError::NotPerpendicular { dot, tolerance })
                if dot.abs() > tolerance && tolerance.is_finite()),
            "ω_l = {omega_l:?}: {e:?}"
        );
    }
    // Huge but perpendicular: accepted by the check (then an overflow of the chain, or Ok).
    let s = load::State {
        p_l: Vector3::zeros(),
        v_l: Vector3::zeros(),
        r_l: Vector3::z(),
        omega_l: Vector3::new(1e200, -1e200, 0.0),
    };
    let e = c.control(&s, &load::Reference::setpoint(Vector3::zeros()));
    assert!(
        !matches!(e, Err(ControlError::NotPerpendicular { .. })),
        "{e:?}"
    );

    // 2. A NaN force from an overflow reported as free fall: SingularForce { norm: NaN }.
    //    Found with the bounded law (thesis) at e_v = 1e300 (quad2d) and 9.75e251 (quad3d).
    let law = PositionLaw::Bounded {
        k: 0.05,
        shaping: Shaping::Thesis,
    };
    let c = quad2d::Controller::new(quad2d::Params {
        g: 5.0,
        k_r: 0.05,
        w: 0.05,
        law,
    })
    .unwrap();
    let s = quad2d::State {
        p: Vector2::zeros(),
        v: Vector2::new(0.0, 1e300),
        theta: 0.0,
    };
    let e = c.control(&s, &quad2d::Reference::setpoint(Vector2::zeros()));
    assert!(
        matches!(e, Err(ControlError::NonFiniteOutput { field: "U", .. })),
        "{e:?}"
    );
    let c = quad3d::Controller::new(quad3d::Params {
        g: 5.0,
        k_r: 0.05,
        w: 0.05,
        yaw_rate: 0.0,
        law,
    })
    .unwrap();
    let s = quad3d::State {
        p: Vector3::zeros(),
        v: Vector3::new(9.752370787138086e251, 0.0, 0.0),
        rot: Matrix3::identity(),
    };
    let e = c.control(&s, &quad3d::Reference::setpoint(Vector3::zeros()));
    assert!(
        matches!(e, Err(ControlError::NonFiniteOutput { field: "U", .. })),
        "{e:?}"
    );
}
