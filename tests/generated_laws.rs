//! Numerical checks of the generated shaping functions and double-integrator position laws
//! (`slung_generated::{shaping_functions, double_integrator}`, from `derivations/shaping.rs` and
//! `derivations/position_laws.rs`; thesis §3.2, §4.1, §4.2 with the ERRATA).
//!
//! What is checked, and why:
//!
//! 1. every emitted derivative against central finite differences, at random points and on both
//!    sides of every breakpoint (the generator differentiates symbolically, branches included);
//! 2. continuity across the breakpoints of what §4.2 (and ERRATA item 5) says is continuous, and
//!    the size of the one jump that is expected (σ‴ of the thesis σ);
//! 3. the bound |u| ≤ ρ̄ + kδ + Mσ̄′ of §4.1 (with M of ERRATA item 2), and that it is nearly
//!    attained;
//! 4. V > 0 and L_fV < 0 away from the origin, and the generator's dt(V) equal to the thesis's
//!    closed form of L_fV;
//! 5. the `f32` code against the `f64` code (deviations are printed: `--nocapture`);
//! 6. agreement with the hand-written reference `slung_reference::hand` (for the sets it has:
//!    thesis, smooth, c3; it refuses c5 by design, so those checks iterate its own sets).
//!
//! Summaries are printed with `println!`; run `cargo test -p slung --test slung generated_laws -- --nocapture`
//! to see them. Every check collects its failures and panics at the end with the first few, so a
//! failing run still shows the worst error.
//!
//! One region is left out of the finite-difference, continuity and hand-reference checks (not of
//! the f32 one): the corner of ERRATA item 4, where |e_v| > 1 and Ω(e_v) + σ(e_p) is within
//! [`CORNER`] of zero (e_v → ∓1 with σ(e_p) → ±1, i.e. |e_p| near or above 3/2 for the thesis and
//! c3 sets, |e_p| large for the smooth one). There Ψ is computed as a ratio of two small numbers,
//! so the partials of u lose digits, and so do finite differences of them: neither can serve as a
//! reference. `psi_corner_accuracy` checks the corner instead against values written without
//! cancellation.

use slung_generated::double_integrator as di;
use slung_generated::shaping_functions as sf;
use slung_reference::hand::{PositionLaw, Shaping};
use slung_testkit::{amax, assert_all, nan_max, rel_err, Checks, MaxErr, Rng};

// ---------------------------------------------------------------------------------------------
// Small infrastructure: the seeded RNG and the collector of scaled errors (`slung-testkit`'s
// `Rng` and `MaxErr`), finite differences.
// ---------------------------------------------------------------------------------------------

/// max(1, |x₁|, |x₂|, …): the scale of the relative-or-absolute tolerances used throughout
/// (NaN if any xᵢ is).
fn scale(xs: &[f64]) -> f64 {
    nan_max(1.0, amax(xs))
}

/// Central difference (f(x + h) − f(x − h)) / 2h.
fn central(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
    (f(x + h) - f(x - h)) / (2.0 * h)
}

/// Relative tolerance of the finite-difference checks.
const FD_TOL: f64 = 1e-6;
/// Step of the finite differences at random points, relative to max(1, |x|).
const FD_STEP: f64 = 1e-6;
/// Distance from a breakpoint at which its two sides are differentiated…
const NEAR: f64 = 1e-6;
/// …with this step, so that the stencil stays on one side.
const NEAR_STEP: f64 = 1e-7;
/// Distance from a breakpoint, and step, of the shaping functions' one-sided differences: the
/// c5 σ⁗ (a sum of terms of about 10³ that cancel to 10⁻⁸ next to ±½) is evaluated to about
/// 1e-12 absolute, which a step of 1e-7 would turn into 5e-6 (the law checks keep [`NEAR`]).
const SHAPE_NEAR: f64 = 1e-5;
const SHAPE_NEAR_STEP: f64 = 1e-6;
/// Distance from a breakpoint at which left and right limits are compared.
const LIMIT: f64 = 1e-9;
/// Tolerance of the continuity checks (scaled by max(1, |value|)).
const CONTINUITY_TOL: f64 = 1e-6;
/// Size of the ERRATA-4 corner left out of the derivative, continuity and hand checks:
/// |Ω(e_v) + σ(e_p)| below this with |e_v| > 1. (Finite differences with step 1e-6 of a du/dv
/// whose rounding error grows like ε/|Ω + σ|² stop being a reference somewhat below 1e-2.)
const CORNER: f64 = 1e-2;

/// Breakpoints of the piecewise σ = ρ (thesis and c3 sets; harmless for the smooth set).
const SIGMA_BREAKS: [f64; 4] = [-1.5, -0.5, 0.5, 1.5];
/// Breakpoints of Ω₁ (and, at ±1, of Ψ).
const OMEGA_BREAKS: [f64; 4] = [-2.0, -1.0, 1.0, 2.0];

/// M = max |s/Ω₁′(s)| = 2√39/(26 − 3√39) (ERRATA item 2).
fn m_bound() -> f64 {
    let r39 = 39.0_f64.sqrt();
    2.0 * r39 / (26.0 - 3.0 * r39)
}

/// Where |s/Ω₅′(s)| is largest (s > 0), Ω₅′ = 1 + (s − 1)⁵/120 for s > 1: d/ds (s/Ω₅′) = 0
/// is 120 − 4x⁵ − 5x⁴ = 0 with x = s − 1 (one positive root, found by bisection on [1, 2]).
fn m5_point() -> f64 {
    let f = |x: f64| 4.0 * x.powi(5) + 5.0 * x.powi(4) - 120.0;
    let (mut lo, mut hi) = (1.0, 2.0);
    assert!(f(lo) < 0.0 && f(hi) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    1.0 + 0.5 * (lo + hi)
}

/// M₅ = max |s/Ω₅′(s)| = s/(1 + (s − 1)⁵/120) at [`m5_point`], ≈ 2.4197.
fn m5_bound() -> f64 {
    let s = m5_point();
    s / (1.0 + (s - 1.0).powi(5) / 120.0)
}

// ---------------------------------------------------------------------------------------------
// The shaping sets, behind one type.
// ---------------------------------------------------------------------------------------------

/// A shaping set of `derivations/shaping.rs`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Set {
    Thesis,
    Smooth,
    C3,
    C5,
}

const SETS: [Set; 4] = [Set::Thesis, Set::Smooth, Set::C3, Set::C5];

/// All outputs of `shaping_functions::<set>::eval`, widened to `f64`.
#[derive(Clone, Copy, Debug)]
struct Shape {
    sigma: f64,
    d_sigma: f64,
    d2_sigma: f64,
    d3_sigma: f64,
    d4_sigma: f64,
    d5_sigma: f64,
    sigma_int: f64,
    rho: f64,
    d_rho: f64,
    d2_rho: f64,
    d3_rho: f64,
    d4_rho: f64,
    d5_rho: f64,
    omega: f64,
    d_omega: f64,
    d2_omega: f64,
    d3_omega: f64,
    d4_omega: f64,
    d5_omega: f64,
}

/// Copies a generated `Outputs<f64>` or `Outputs<f32>` into a [`Shape`].
macro_rules! shape_of {
    ($o:expr) => {{
        let o = $o;
        Shape {
            sigma: f64::from(o.sigma),
            d_sigma: f64::from(o.d_sigma),
            d2_sigma: f64::from(o.d2_sigma),
            d3_sigma: f64::from(o.d3_sigma),
            d4_sigma: f64::from(o.d4_sigma),
            d5_sigma: f64::from(o.d5_sigma),
            sigma_int: f64::from(o.sigma_int),
            rho: f64::from(o.rho),
            d_rho: f64::from(o.d_rho),
            d2_rho: f64::from(o.d2_rho),
            d3_rho: f64::from(o.d3_rho),
            d4_rho: f64::from(o.d4_rho),
            d5_rho: f64::from(o.d5_rho),
            omega: f64::from(o.omega),
            d_omega: f64::from(o.d_omega),
            d2_omega: f64::from(o.d2_omega),
            d3_omega: f64::from(o.d3_omega),
            d4_omega: f64::from(o.d4_omega),
            d5_omega: f64::from(o.d5_omega),
        }
    }};
}

impl Shape {
    /// (name, value) of every output, for the output-by-output comparisons.
    fn named(&self) -> [(&'static str, f64); 19] {
        [
            ("sigma", self.sigma),
            ("d_sigma", self.d_sigma),
            ("d2_sigma", self.d2_sigma),
            ("d3_sigma", self.d3_sigma),
            ("d4_sigma", self.d4_sigma),
            ("d5_sigma", self.d5_sigma),
            ("sigma_int", self.sigma_int),
            ("rho", self.rho),
            ("d_rho", self.d_rho),
            ("d2_rho", self.d2_rho),
            ("d3_rho", self.d3_rho),
            ("d4_rho", self.d4_rho),
            ("d5_rho", self.d5_rho),
            ("omega", self.omega),
            ("d_omega", self.d_omega),
            ("d2_omega", self.d2_omega),
            ("d3_omega", self.d3_omega),
            ("d4_omega", self.d4_omega),
            ("d5_omega", self.d5_omega),
        ]
    }
}

impl Set {
    fn name(self) -> &'static str {
        match self {
            Set::Thesis => "thesis",
            Set::Smooth => "smooth",
            Set::C3 => "c3",
            Set::C5 => "c5",
        }
    }

    fn eval(self, s: f64) -> Shape {
        match self {
            Set::Thesis => shape_of!(sf::thesis::eval(&sf::thesis::State { s })),
            Set::Smooth => shape_of!(sf::smooth::eval(&sf::smooth::State { s })),
            Set::C3 => shape_of!(sf::c3::eval(&sf::c3::State { s })),
            Set::C5 => shape_of!(sf::c5::eval(&sf::c5::State { s })),
        }
    }

    fn eval_f32(self, s: f32) -> Shape {
        match self {
            Set::Thesis => shape_of!(sf::thesis::eval_f32(&sf::thesis::State { s })),
            Set::Smooth => shape_of!(sf::smooth::eval_f32(&sf::smooth::State { s })),
            Set::C3 => shape_of!(sf::c3::eval_f32(&sf::c3::State { s })),
            Set::C5 => shape_of!(sf::c5::eval_f32(&sf::c5::State { s })),
        }
    }

    /// The same set in the hand-written reference, which implements the thesis's sets only.
    fn hand(self) -> Option<Shaping> {
        Shaping::from_name(self.name())
    }

    /// Ω(v) + σ(p), from the generated shaping functions: the argument of ρ in u, and Ψ's
    /// denominator for |v| > 1.
    fn z(self, p: f64, v: f64) -> f64 {
        self.eval(v).omega + self.eval(p).sigma
    }

    /// n of the set's Ω: Ω(s) = s ± (|s| − 1)ⁿ/n! just beyond ±1 (Ω₁: 4, Ω₅: 6).
    fn omega_order(self) -> i32 {
        match self {
            Set::C5 => 6,
            _ => 4,
        }
    }

    /// The bound of |u| of §4.1, ρ̄ + kδ + Mσ̄′ = 1 + k + M with M = max |s/Ω′(s)|: of Ω₁
    /// (ERRATA item 2) or of Ω₅ ([`m5_bound`]).
    fn m(self) -> f64 {
        match self {
            Set::C5 => m5_bound(),
            _ => m_bound(),
        }
    }

    /// Which polynomial piece of σ (= ρ) the argument falls in, with the derivation's exact
    /// comparisons; the smooth σ has a single piece.
    fn sigma_piece(self, s: f64) -> u8 {
        match self {
            Set::Smooth => 0,
            Set::Thesis | Set::C3 | Set::C5 => piece(s, 1.5, 0.5),
        }
    }
}

/// Piece index of a five-piece odd function with breakpoints ±a, ±b (a < b), using the
/// derivations' comparisons (`s < −b`, `s < −a`, `s ≤ a`, `s ≤ b`).
fn piece(s: f64, b: f64, a: f64) -> u8 {
    if s < -b {
        0
    } else if s < -a {
        1
    } else if s <= a {
        2
    } else if s <= b {
        3
    } else {
        4
    }
}

/// Piece index of Ω₁.
fn omega_piece(s: f64) -> u8 {
    piece(s, 2.0, 1.0)
}

/// A function f of the shaping outputs and the output that should be f′.
struct ShapeChain {
    name: &'static str,
    f: fn(&Shape) -> f64,
    df: fn(&Shape) -> f64,
}

/// Every derivative relation among the shaping outputs (∫σ′ = σ included).
fn shape_chains() -> Vec<ShapeChain> {
    vec![
        ShapeChain {
            name: "sigma_int' = sigma",
            f: |o| o.sigma_int,
            df: |o| o.sigma,
        },
        ShapeChain {
            name: "sigma' = d_sigma",
            f: |o| o.sigma,
            df: |o| o.d_sigma,
        },
        ShapeChain {
            name: "d_sigma' = d2_sigma",
            f: |o| o.d_sigma,
            df: |o| o.d2_sigma,
        },
        ShapeChain {
            name: "d2_sigma' = d3_sigma",
            f: |o| o.d2_sigma,
            df: |o| o.d3_sigma,
        },
        ShapeChain {
            name: "d3_sigma' = d4_sigma",
            f: |o| o.d3_sigma,
            df: |o| o.d4_sigma,
        },
        ShapeChain {
            name: "d4_sigma' = d5_sigma",
            f: |o| o.d4_sigma,
            df: |o| o.d5_sigma,
        },
        ShapeChain {
            name: "rho' = d_rho",
            f: |o| o.rho,
            df: |o| o.d_rho,
        },
        ShapeChain {
            name: "d_rho' = d2_rho",
            f: |o| o.d_rho,
            df: |o| o.d2_rho,
        },
        ShapeChain {
            name: "d2_rho' = d3_rho",
            f: |o| o.d2_rho,
            df: |o| o.d3_rho,
        },
        ShapeChain {
            name: "d3_rho' = d4_rho",
            f: |o| o.d3_rho,
            df: |o| o.d4_rho,
        },
        ShapeChain {
            name: "d4_rho' = d5_rho",
            f: |o| o.d4_rho,
            df: |o| o.d5_rho,
        },
        ShapeChain {
            name: "omega' = d_omega",
            f: |o| o.omega,
            df: |o| o.d_omega,
        },
        ShapeChain {
            name: "d_omega' = d2_omega",
            f: |o| o.d_omega,
            df: |o| o.d2_omega,
        },
        ShapeChain {
            name: "d2_omega' = d3_omega",
            f: |o| o.d2_omega,
            df: |o| o.d3_omega,
        },
        ShapeChain {
            name: "d3_omega' = d4_omega",
            f: |o| o.d3_omega,
            df: |o| o.d4_omega,
        },
        ShapeChain {
            name: "d4_omega' = d5_omega",
            f: |o| o.d4_omega,
            df: |o| o.d5_omega,
        },
    ]
}

/// Random arguments of the shaping functions: two thirds on [−4, 4] (every piece), one third
/// on [−40, 40] (the outer pieces at large arguments).
fn random_shaping_points(seed: u64, n: usize) -> Vec<f64> {
    let mut rng = Rng::from_state(seed);
    (0..n)
        .map(|i| {
            let wide = if i % 3 == 0 { 40.0 } else { 4.0 };
            rng.uniform(-wide, wide)
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// The position laws, behind one type.
// ---------------------------------------------------------------------------------------------

/// Which generated law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Linear,
    Rule2,
    Bounded(Set),
}

const KINDS: [Kind; 6] = [
    Kind::Linear,
    Kind::Rule2,
    Kind::Bounded(Set::Thesis),
    Kind::Bounded(Set::Smooth),
    Kind::Bounded(Set::C3),
    Kind::Bounded(Set::C5),
];

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Linear => "linear",
            Kind::Rule2 => "linear_rule2",
            Kind::Bounded(Set::Thesis) => "bounded_thesis",
            Kind::Bounded(Set::Smooth) => "bounded_smooth",
            Kind::Bounded(Set::C3) => "bounded_c3",
            Kind::Bounded(Set::C5) => "bounded_c5",
        }
    }
}

/// A law with its parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Law {
    Linear { k1: f64, k2: f64 },
    Rule2 { w1: f64, w2: f64, k2: f64 },
    Bounded { set: Set, k: f64 },
}

/// All outputs of `double_integrator::<law>::eval`, widened to `f64`.
#[derive(Clone, Copy, Debug)]
struct LawOut {
    u: f64,
    du_dp: f64,
    du_dv: f64,
    d2u_dp2: f64,
    d2u_dpdv: f64,
    d2u_dv2: f64,
    lyapunov: f64,
    lie_derivative: f64,
    lie_derivative_formula: f64,
}

/// Copies a generated `Outputs<f64>` or `Outputs<f32>` into a [`LawOut`].
macro_rules! law_out_of {
    ($o:expr) => {{
        let o = $o;
        LawOut {
            u: f64::from(o.u),
            du_dp: f64::from(o.du_dp),
            du_dv: f64::from(o.du_dv),
            d2u_dp2: f64::from(o.d2u_dp2),
            d2u_dpdv: f64::from(o.d2u_dpdv),
            d2u_dv2: f64::from(o.d2u_dv2),
            lyapunov: f64::from(o.lyapunov),
            lie_derivative: f64::from(o.lie_derivative),
            lie_derivative_formula: f64::from(o.lie_derivative_formula),
        }
    }};
}

/// Evaluates a bounded law module in `f64` (`$f` = `eval`, `$t` = `f64`) or `f32`.
macro_rules! eval_bounded {
    ($m:ident, $f:ident, $t:ty, $k:expr, $p:expr, $v:expr) => {
        law_out_of!(di::$m::$f(
            &di::$m::Params { k: $k as $t },
            &di::$m::State {
                p: $p as $t,
                v: $v as $t,
            }
        ))
    };
}

impl LawOut {
    /// (name, value) of every output.
    fn named(&self) -> [(&'static str, f64); 9] {
        [
            ("u", self.u),
            ("du_dp", self.du_dp),
            ("du_dv", self.du_dv),
            ("d2u_dp2", self.d2u_dp2),
            ("d2u_dpdv", self.d2u_dpdv),
            ("d2u_dv2", self.d2u_dv2),
            ("lyapunov", self.lyapunov),
            ("lie_derivative", self.lie_derivative),
            ("lie_derivative_formula", self.lie_derivative_formula),
        ]
    }
}

impl Law {
    /// Random parameters in the ranges where the thesis's conditions hold with some margin:
    /// linear k₁ ∈ [0.5, 5], k₂ ∈ (0, 2√k₁) (so 4k₁ > k₂²); rule 2 w₁ ∈ [0.1, 2],
    /// k₂ ∈ (0, 1/w₁), w₂ > w₁/k₂ (strictly: at w₂ = w₁/k₂, L_fV = −w₁k₁p² vanishes on the
    /// line p = 0 and is only semi-definite); bounded k ∈ [0.2, 5].
    fn random(kind: Kind, rng: &mut Rng) -> Law {
        match kind {
            Kind::Linear => {
                let k1 = rng.uniform(0.5, 5.0);
                let k2 = 2.0 * k1.sqrt() * rng.uniform(0.02, 0.98);
                Law::Linear { k1, k2 }
            }
            Kind::Rule2 => {
                let w1 = rng.uniform(0.1, 2.0);
                let k2 = rng.uniform(0.02, 0.98) / w1;
                let w2 = w1 / k2 * rng.uniform(1.02, 3.0);
                Law::Rule2 { w1, w2, k2 }
            }
            Kind::Bounded(set) => Law::Bounded {
                set,
                k: rng.uniform(0.2, 5.0),
            },
        }
    }

    /// The same law with its parameters rounded to `f32`, so that `eval` and `eval_f32` see the
    /// same numbers.
    fn rounded_to_f32(self) -> Law {
        let r = |x: f64| f64::from(x as f32);
        match self {
            Law::Linear { k1, k2 } => Law::Linear {
                k1: r(k1),
                k2: r(k2),
            },
            Law::Rule2 { w1, w2, k2 } => Law::Rule2 {
                w1: r(w1),
                w2: r(w2),
                k2: r(k2),
            },
            Law::Bounded { set, k } => Law::Bounded { set, k: r(k) },
        }
    }

    fn eval(&self, p: f64, v: f64) -> LawOut {
        match *self {
            Law::Linear { k1, k2 } => law_out_of!(di::linear::eval(
                &di::linear::Params { k1, k2 },
                &di::linear::State { p, v }
            )),
            Law::Rule2 { w1, w2, k2 } => law_out_of!(di::linear_rule2::eval(
                &di::linear_rule2::Params { w1, k2, w2 },
                &di::linear_rule2::State { p, v }
            )),
            Law::Bounded { set, k } => match set {
                Set::Thesis => eval_bounded!(bounded_thesis, eval, f64, k, p, v),
                Set::Smooth => eval_bounded!(bounded_smooth, eval, f64, k, p, v),
                Set::C3 => eval_bounded!(bounded_c3, eval, f64, k, p, v),
                Set::C5 => eval_bounded!(bounded_c5, eval, f64, k, p, v),
            },
        }
    }

    /// `eval_f32` on the parameters and state rounded to `f32`.
    fn eval_f32(&self, p: f64, v: f64) -> LawOut {
        let (p32, v32) = (p as f32, v as f32);
        match *self {
            Law::Linear { k1, k2 } => law_out_of!(di::linear::eval_f32(
                &di::linear::Params {
                    k1: k1 as f32,
                    k2: k2 as f32
                },
                &di::linear::State { p: p32, v: v32 }
            )),
            Law::Rule2 { w1, w2, k2 } => law_out_of!(di::linear_rule2::eval_f32(
                &di::linear_rule2::Params {
                    w1: w1 as f32,
                    k2: k2 as f32,
                    w2: w2 as f32
                },
                &di::linear_rule2::State { p: p32, v: v32 }
            )),
            Law::Bounded { set, k } => match set {
                Set::Thesis => eval_bounded!(bounded_thesis, eval_f32, f32, k, p, v),
                Set::Smooth => eval_bounded!(bounded_smooth, eval_f32, f32, k, p, v),
                Set::C3 => eval_bounded!(bounded_c3, eval_f32, f32, k, p, v),
                Set::C5 => eval_bounded!(bounded_c5, eval_f32, f32, k, p, v),
            },
        }
    }

    /// The hand-written reference of u (rule 2 is rule 1's u with k₁ = (1 − w₁k₂)/w₂), if it
    /// has the law's shaping set.
    fn hand(&self) -> Option<PositionLaw> {
        Some(match *self {
            Law::Linear { k1, k2 } => PositionLaw::Linear { k1, k2 },
            Law::Rule2 { w1, w2, k2 } => PositionLaw::Linear {
                k1: (1.0 - w1 * k2) / w2,
                k2,
            },
            Law::Bounded { set, k } => PositionLaw::Bounded {
                k,
                shaping: set.hand()?,
            },
        })
    }

    /// The pieces of every branch the law takes at (p, v): σ(p), Ω(v), Ψ (|v| ≤ 1) and
    /// ρ(Ω(v) + σ(p)). A finite-difference stencil is only meaningful inside one piece.
    fn pieces(&self, p: f64, v: f64) -> [u8; 4] {
        match *self {
            Law::Linear { .. } | Law::Rule2 { .. } => [0; 4],
            Law::Bounded { set, .. } => {
                let z = set.z(p, v);
                [
                    set.sigma_piece(p),
                    omega_piece(v),
                    u8::from((-1.0..=1.0).contains(&v)),
                    set.sigma_piece(z),
                ]
            }
        }
    }

    /// |Ω(v) + σ(p)|, the denominator of Ψ, where Ψ is a ratio (bounded law, |v| > 1).
    fn corner_distance(&self, p: f64, v: f64) -> Option<f64> {
        match *self {
            Law::Bounded { set, .. } if v.abs() > 1.0 => Some(set.z(p, v).abs()),
            _ => None,
        }
    }

    /// Whether (p, v) is in the ERRATA-4 corner (|v| > 1, |Ω(v) + σ(p)| < [`CORNER`]).
    fn in_corner(&self, p: f64, v: f64) -> bool {
        self.corner_distance(p, v).is_some_and(|d| d < CORNER)
    }

    /// The thesis's L_fV computed here from the hand-written shaping functions: −k₂V (rule 1),
    /// −w₁k₁p² − (w₂k₂ − w₁)v² (rule 2), −kσ² − Ω′(Ω+σ)ρ(Ω+σ) (bounded); None for a set the
    /// reference lacks.
    fn thesis_lie_derivative(&self, p: f64, v: f64) -> Option<f64> {
        match *self {
            Law::Rule2 { w1, w2, k2 } => {
                let k1 = (1.0 - w1 * k2) / w2;
                Some(-w1 * k1 * p * p - (w2 * k2 - w1) * v * v)
            }
            _ => Some(self.hand()?.lie_derivative_closed_form(p, v)),
        }
    }

    /// V from the hand-written reference (rule 2's V, ½p² + w₁pv + ½w₂v², written out here).
    fn thesis_lyapunov(&self, p: f64, v: f64) -> Option<f64> {
        match *self {
            Law::Rule2 { w1, w2, .. } => Some(0.5 * p * p + w1 * p * v + 0.5 * w2 * v * v),
            _ => Some(self.hand()?.lyapunov(p, v).value),
        }
    }

    fn describe(&self) -> String {
        match *self {
            Law::Linear { k1, k2 } => format!("linear k1={k1:.6} k2={k2:.6}"),
            Law::Rule2 { w1, w2, k2 } => format!("rule2 w1={w1:.6} w2={w2:.6} k2={k2:.6}"),
            Law::Bounded { set, k } => format!("bounded_{} k={k:.6}", set.name()),
        }
    }
}

/// Random (law, p, v): fresh parameters at every point; two thirds of the states on
/// [−4, 4]² (every piece of σ, Ω, Ψ, ρ), one third on [−30, 30]².
fn random_law_cases(kind: Kind, seed: u64, n: usize) -> Vec<(Law, f64, f64)> {
    let mut rng = Rng::from_state(seed);
    (0..n)
        .map(|i| {
            let law = Law::random(kind, &mut rng);
            let wide = if i % 3 == 0 { 30.0 } else { 4.0 };
            (law, rng.uniform(-wide, wide), rng.uniform(-wide, wide))
        })
        .collect()
}

/// Points (p, v) on both sides (at distance [`NEAR`]) of every breakpoint of a bounded law:
/// p next to σ's, v next to Ω's and Ψ's (v = ±1), both at once, and (p, v) next to the curves
/// Ω(v) + σ(p) = ±½, ±3/2 where ρ switches (taken with |v| < 0.9, where Ω(v) = v).
fn breakpoint_states(set: Set, rng: &mut Rng) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for b in SIGMA_BREAKS {
        for side in [-1.0, 1.0] {
            for _ in 0..40 {
                out.push((b + side * NEAR, rng.uniform(-4.0, 4.0)));
            }
        }
    }
    for b in OMEGA_BREAKS {
        for side in [-1.0, 1.0] {
            for _ in 0..40 {
                out.push((rng.uniform(-4.0, 4.0), b + side * NEAR));
            }
        }
    }
    for bp in SIGMA_BREAKS {
        for bv in OMEGA_BREAKS {
            for sp in [-1.0, 1.0] {
                for sv in [-1.0, 1.0] {
                    out.push((bp + sp * NEAR, bv + sv * NEAR));
                }
            }
        }
    }
    for c in SIGMA_BREAKS {
        let mut found = 0;
        while found < 40 {
            let p = rng.uniform(-3.0, 3.0);
            let v = c - set.eval(p).sigma;
            if v.abs() < 0.9 {
                found += 1;
                out.push((p, v - NEAR));
                out.push((p, v + NEAR));
            }
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// 1. Finite differences.
// ---------------------------------------------------------------------------------------------

/// Compares every derivative output of one shaping set with central differences of the output
/// it differentiates, at `s` with step `h`.
fn check_shape_derivatives(check: &mut MaxErr, set: Set, s: f64, h: f64) {
    let here = set.eval(s);
    for chain in shape_chains() {
        let fd = central(|x| (chain.f)(&set.eval(x)), s, h);
        let want = (chain.df)(&here);
        let sc = scale(&[want, (chain.f)(&here)]);
        check.close(want, fd, sc, || {
            format!("{} s={s:.17e} h={h:e}: {}", set.name(), chain.name)
        });
    }
}

/// Every emitted derivative of σ, ρ, Ω (and ∫σ) against central differences: ≥ 2000 random
/// points per set (step 1e-6·max(1, |s|), skipping the rare stencil that straddles a
/// breakpoint), and both sides of ±½, ±3/2, ±1, ±2 at distance 1e-5 with step 1e-6.
#[test]
fn shaping_derivatives_match_finite_differences() {
    let mut results = Vec::new();
    for set in SETS {
        let mut check = MaxErr::new(format!("FD shaping_functions::{}", set.name()), FD_TOL);
        let mut skipped = 0;
        let points = random_shaping_points(0x5EED_0001, 3000);
        for &s in &points {
            let h = FD_STEP * scale(&[s]);
            let straddles = set.sigma_piece(s - h) != set.sigma_piece(s + h)
                || omega_piece(s - h) != omega_piece(s + h);
            if straddles {
                skipped += 1;
                continue;
            }
            check_shape_derivatives(&mut check, set, s, h);
        }
        assert!(skipped < points.len() / 100, "skipped {skipped} points");
        let before = check.count();
        for b in SIGMA_BREAKS.iter().chain(&OMEGA_BREAKS) {
            for side in [-1.0, 1.0] {
                check_shape_derivatives(&mut check, set, b + side * SHAPE_NEAR, SHAPE_NEAR_STEP);
            }
        }
        println!(
            "  ({} random points, {skipped} skipped; {} checks next to breakpoints)",
            points.len(),
            check.count() - before
        );
        results.push(check.report());
    }
    assert_all(results);
}

/// A derivative relation of the law: `df` should be d`f`/d(direction).
struct LawChain {
    name: &'static str,
    f: fn(&LawOut) -> f64,
    df: fn(&LawOut) -> f64,
    along_p: bool,
}

/// du/dp, du/dv from u; the second partials from the first (d2u_dpdv both ways).
fn law_chains() -> Vec<LawChain> {
    vec![
        LawChain {
            name: "du_dp = d(u)/dp",
            f: |o| o.u,
            df: |o| o.du_dp,
            along_p: true,
        },
        LawChain {
            name: "du_dv = d(u)/dv",
            f: |o| o.u,
            df: |o| o.du_dv,
            along_p: false,
        },
        LawChain {
            name: "d2u_dp2 = d(du_dp)/dp",
            f: |o| o.du_dp,
            df: |o| o.d2u_dp2,
            along_p: true,
        },
        LawChain {
            name: "d2u_dpdv = d(du_dp)/dv",
            f: |o| o.du_dp,
            df: |o| o.d2u_dpdv,
            along_p: false,
        },
        LawChain {
            name: "d2u_dpdv = d(du_dv)/dp",
            f: |o| o.du_dv,
            df: |o| o.d2u_dpdv,
            along_p: true,
        },
        LawChain {
            name: "d2u_dv2 = d(du_dv)/dv",
            f: |o| o.du_dv,
            df: |o| o.d2u_dv2,
            along_p: false,
        },
    ]
}

/// Compares the partials of u with central differences at (p, v) with steps (hp, hv), and
/// `lie_derivative` with the central difference of V along the vector field (v, u). Returns
/// false (checking nothing) if a stencil straddles a breakpoint.
fn check_law_derivatives(check: &mut MaxErr, law: &Law, p: f64, v: f64, hp: f64, hv: f64) -> bool {
    let here = law.eval(p, v);
    // Time step so that the flow stencil moves (p, v) by about max(hp, hv).
    let ht = hp.max(hv) / scale(&[v, here.u]);
    let stencil = [
        (p - hp, v),
        (p + hp, v),
        (p, v - hv),
        (p, v + hv),
        (p - ht * v, v - ht * here.u),
        (p + ht * v, v + ht * here.u),
    ];
    let centre = law.pieces(p, v);
    if stencil.iter().any(|&(a, b)| law.pieces(a, b) != centre) {
        return false;
    }
    let at = |what: &str| format!("{} p={p:.17e} v={v:.17e}: {what}", law.describe());
    for chain in law_chains() {
        let fd = if chain.along_p {
            central(|x| (chain.f)(&law.eval(x, v)), p, hp)
        } else {
            central(|x| (chain.f)(&law.eval(p, x)), v, hv)
        };
        let want = (chain.df)(&here);
        check.close(
            want,
            fd,
            scale(&[want, (chain.f)(&here)]),
            || at(chain.name),
        );
    }
    let fd = central(|t| law.eval(p + t * v, v + t * here.u).lyapunov, 0.0, ht);
    check.close(
        here.lie_derivative,
        fd,
        scale(&[here.lie_derivative, here.lyapunov]),
        || at("lie_derivative = dV/dt along (v, u)"),
    );
    true
}

/// du_dp, du_dv against differences of u, the second partials against differences of the
/// first ones, and dt(V) against the difference of V along the flow, for every law: 3000
/// random points with random parameters, and for the bounded laws both sides of every
/// breakpoint in p, in v, in both, and of the curves where ρ switches.
#[test]
fn law_derivatives_match_finite_differences() {
    let mut results = Vec::new();
    for kind in KINDS {
        let mut check = MaxErr::new(format!("FD double_integrator::{}", kind.name()), FD_TOL);
        let cases = random_law_cases(kind, 0x5EED_0002, 3000);
        let mut skipped = 0;
        let mut corner = 0;
        for (law, p, v) in &cases {
            let (hp, hv) = (FD_STEP * scale(&[*p]), FD_STEP * scale(&[*v]));
            if law.in_corner(*p, *v) {
                corner += 1;
            } else if !check_law_derivatives(&mut check, law, *p, *v, hp, hv) {
                skipped += 1;
            }
        }
        assert!(
            skipped + corner < cases.len() / 100,
            "skipped {skipped} + {corner} points"
        );
        let mut near = 0;
        if let Kind::Bounded(set) = kind {
            let mut rng = Rng::from_state(0x5EED_0003);
            for (p, v) in breakpoint_states(set, &mut rng) {
                let law = Law::random(kind, &mut rng);
                if law.in_corner(p, v) {
                    corner += 1;
                } else if check_law_derivatives(&mut check, &law, p, v, NEAR_STEP, NEAR_STEP) {
                    near += 1;
                } else {
                    skipped += 1;
                }
            }
            assert!(near > 900, "only {near} breakpoint points checked");
        }
        println!(
            "  ({} random points, {near} next to breakpoints, {skipped} skipped, {corner} in the \
             ERRATA-4 corner)",
            cases.len()
        );
        results.push(check.report());
    }
    assert_all(results);
}

// ---------------------------------------------------------------------------------------------
// 2. Continuity.
// ---------------------------------------------------------------------------------------------

/// The jump |f(b⁺) − f(b⁻)| of a shaping output at a breakpoint, from the polynomials: the
/// thesis σ = ρ (1 + u³ + ½u⁴ with u = s − 3/2 between the identity and ±1) has σ‴ = 6 + 12u,
/// σ⁗ = 12; the c3 one (½ + t − (5/2)t⁴ + 3t⁵ − t⁶, t = |s| − ½) σ⁗ = −60 + 360t − 360t²,
/// σ⁽⁵⁾ = 360 − 720t; Ω₁ has Ω⁗ = 1 on 1 < |s| ≤ 2 and 0 elsewhere. The c5 set jumps nowhere
/// below the sixth derivative.
fn expected_jump(set: Set, name: &str, b: f64) -> f64 {
    let at_sigma = SIGMA_BREAKS.contains(&b);
    let order = |base: &str| {
        name.strip_suffix(base)
            .and_then(|d| d.strip_prefix('d'))
            .and_then(|d| d.strip_suffix('_'))
            .map(|d| if d.is_empty() { 1 } else { d.parse().unwrap() })
    };
    let sigma_order = order("sigma").or(order("rho"));
    match (set, sigma_order, order("omega")) {
        (Set::Thesis, Some(3), _) if at_sigma => 6.0,
        (Set::Thesis, Some(4), _) if at_sigma => 12.0,
        (Set::C3, Some(4), _) if at_sigma => 60.0,
        (Set::C3, Some(5), _) if at_sigma => 360.0,
        (Set::Thesis | Set::Smooth | Set::C3, _, Some(4)) if !at_sigma => 1.0,
        _ => 0.0,
    }
}

/// Left and right limits (at b ∓ 1e-12) of the shaping outputs at every breakpoint. §4.2: σ = ρ
/// C² (thesis), so σ, σ′, σ″, ∫σ, ρ, ρ′, ρ″ continuous and — ERRATA item 5 — σ‴ jumps by 6 in
/// magnitude at ±½ and ±3/2; the smooth σ continuous everywhere; the c3 σ continuous up to σ‴;
/// Ω₁ continuous up to Ω‴ at ±1, ±2; the c5 σ = ρ and Ω₅ continuous up to the fifth
/// derivative; every jump beyond that of the size [`expected_jump`] gives. (1e-12, not the
/// 1e-9 of the other checks: c5's σ⁽⁵⁾ moves by σ⁽⁶⁾·1e-9 ≈ 1.5e-5 within 1e-9 of ±½.)
#[test]
fn shaping_continuity_at_breakpoints() {
    let mut results = Vec::new();
    for set in SETS {
        let mut check = MaxErr::new(
            format!("continuity shaping_functions::{}", set.name()),
            CONTINUITY_TOL,
        );
        for b in SIGMA_BREAKS.iter().chain(&OMEGA_BREAKS) {
            let left = set.eval(b - 1e-12);
            let right = set.eval(b + 1e-12);
            for ((name, l), (_, r)) in left.named().into_iter().zip(right.named()) {
                let at = || {
                    format!(
                        "{} at s={b}: {name} left {l:.12e} right {r:.12e}",
                        set.name()
                    )
                };
                check.close(
                    (r - l).abs(),
                    expected_jump(set, name, *b),
                    scale(&[l, r]),
                    at,
                );
            }
        }
        results.push(check.report());
    }
    assert_all(results);
}

/// The shape of every set, from the generated functions: σ′ ∈ [0, 1] (σ monotone, and σ̄′ = 1
/// in the bound), |σ| ≤ 1, |ρ| ≤ 1, Ω′ ≥ 1, σ and Ω odd, Ω the identity on [−1, 1], on 800,001
/// points over [−40, 40]; for the piecewise sets σ(±s) = ±1 exactly for |s| ≥ 3/2, checked on
/// the 200 floating-point numbers next to ±3/2 on each side (where σ written in powers of s
/// rounds past ±1, ERRATA "New").
#[test]
fn shaping_sets_are_monotone_saturations() {
    let mut results = Vec::new();
    for set in SETS {
        let mut check = MaxErr::new(format!("shape of {}", set.name()), 0.0);
        for s in grid(-40.0, 40.0, 800_001) {
            let (o, m) = (set.eval(s), set.eval(-s));
            let at = || {
                format!(
                    "s={s:e}: σ={:e} σ′={:e} Ω′={:e}",
                    o.sigma, o.d_sigma, o.d_omega
                )
            };
            check.holds((0.0..=1.0).contains(&o.d_sigma), at);
            check.holds(o.sigma.abs() <= 1.0 && o.rho.abs() <= 1.0, at);
            check.holds(o.d_omega >= 1.0, at);
            check.holds(m.sigma == -o.sigma && m.omega == -o.omega, at);
            if s.abs() <= 1.0 {
                check.holds(o.omega == s, at);
            }
        }
        if set != Set::Smooth {
            for sign in [1.0, -1.0] {
                let mut s = 1.5_f64;
                let mut inner = 1.5_f64;
                for _ in 0..200 {
                    for x in [s, inner] {
                        let o = set.eval(sign * x);
                        check.holds(o.sigma.abs() <= 1.0, || {
                            format!("σ({}) = {:e}", sign * x, o.sigma)
                        });
                        if x >= 1.5 {
                            check.holds(o.sigma == sign, || {
                                format!("σ({}) = {:e}", sign * x, o.sigma)
                            });
                        }
                    }
                    s = s.next_up();
                    inner = inner.next_down();
                }
            }
        }
        results.push(check.report());
    }
    assert_all(results);
}

/// Left and right limits of u and its partials across the breakpoints of the bounded laws
/// (p across ±½, ±3/2 with random v; v across ±1, ±2 with random p; across the ρ curves). u
/// and its first partials are continuous for every set, and so are the second partials for the
/// smooth, c3 and c5 sets. With the thesis σ (only C², ERRATA item 5) d2u_dp2 contains −σ‴(p)v/Ω′(v)
/// and so jumps by 6|v|/Ω′(v) across |p| = ½, 3/2; everything else stays continuous.
#[test]
fn law_continuity_at_breakpoints() {
    let mut results = Vec::new();
    for set in SETS {
        let mut check = MaxErr::new(
            format!("continuity double_integrator::bounded_{}", set.name()),
            CONTINUITY_TOL,
        );
        let mut rng = Rng::from_state(0x5EED_0004);
        let mut crossings: Vec<(f64, f64, bool)> = Vec::new(); // (p, v, across p?)
        for b in SIGMA_BREAKS {
            for _ in 0..100 {
                crossings.push((b, rng.uniform(-4.0, 4.0), true));
            }
        }
        for b in OMEGA_BREAKS {
            for _ in 0..100 {
                crossings.push((rng.uniform(-4.0, 4.0), b, false));
            }
        }
        for c in SIGMA_BREAKS {
            for _ in 0..100 {
                let p = rng.uniform(-3.0, 3.0);
                let v = c - set.eval(p).sigma;
                if v.abs() < 0.9 {
                    crossings.push((p, v, false));
                }
            }
        }
        let mut corner = 0;
        for (p, v, across_p) in crossings {
            let law = Law::random(Kind::Bounded(set), &mut rng);
            // Both limits lose their digits in the ERRATA-4 corner (see `psi_corner_accuracy`).
            if law.in_corner(p, v - LIMIT) || law.in_corner(p, v + LIMIT) {
                corner += 1;
                continue;
            }
            let (l, r) = if across_p {
                (law.eval(p - LIMIT, v), law.eval(p + LIMIT, v))
            } else {
                (law.eval(p, v - LIMIT), law.eval(p, v + LIMIT))
            };
            let omega_prime = set.eval(v).d_omega;
            for ((name, a), (_, b)) in l.named().into_iter().zip(r.named()) {
                let expected_jump = if set == Set::Thesis && across_p && name == "d2u_dp2" {
                    6.0 * v.abs() / omega_prime
                } else {
                    0.0
                };
                check.close((b - a).abs(), expected_jump, scale(&[a, b]), || {
                    format!(
                        "{} p={p} v={v} across {}: {name} {a:.12e} | {b:.12e}",
                        law.describe(),
                        if across_p { "p" } else { "v" }
                    )
                });
            }
        }
        println!("  ({corner} crossings in the ERRATA-4 corner left out)");
        results.push(check.report());
    }
    assert_all(results);
}

// ---------------------------------------------------------------------------------------------
// 3. The bound of §4.1.
// ---------------------------------------------------------------------------------------------

/// A grid of `n` points over [lo, hi] (both ends included).
fn grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> + Clone {
    (0..n).map(move |i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
}

/// The states of the bound and Lyapunov scans: a 401 × 401 grid over [−60, 60]², fine grids
/// over [−3, 3] × [−3, 3] and, along the whole v range, narrow bands around every breakpoint of
/// σ in p and of Ω (and Ψ) in v, plus bands around v = ±√(13/3), where |v/Ω₁′(v)| = M, and
/// around the point where |v/Ω₅′(v)| = M₅.
fn scan_states() -> Vec<(f64, f64)> {
    let mut states = Vec::new();
    let coarse = grid(-60.0, 60.0, 401);
    for p in coarse.clone() {
        for v in coarse.clone() {
            states.push((p, v));
        }
    }
    for p in grid(-3.0, 3.0, 241) {
        for v in grid(-3.0, 3.0, 241) {
            states.push((p, v));
        }
    }
    let m_point = (13.0_f64 / 3.0).sqrt();
    let m5 = m5_point();
    for b in SIGMA_BREAKS {
        for p in grid(b - 0.01, b + 0.01, 21) {
            for v in grid(-60.0, 60.0, 601) {
                states.push((p, v));
            }
        }
    }
    for b in OMEGA_BREAKS.iter().chain(&[-m_point, m_point, -m5, m5]) {
        for v in grid(b - 0.01, b + 0.01, 21) {
            for p in grid(-60.0, 60.0, 601) {
                states.push((p, v));
            }
        }
    }
    states
}

/// The scan values of k for the bounded laws.
const SCAN_K: [f64; 4] = [0.2, 1.0, 2.5, 5.0];

/// M = 2√39/(26 − 3√39) is max |s/Ω₁′(s)| (a dense scan of the generated Ω′ attains it to 1e-9
/// and never exceeds it), and the hand-written reference uses the same constant.
#[test]
fn omega_ratio_bound_is_errata_m() {
    let m = m_bound();
    assert!((m - 1.719_200).abs() < 1e-6, "M = {m}");
    assert!((m - slung_reference::hand::shaping::omega_1_ratio_bound()).abs() < 1e-15);
    let mut worst: f64 = 0.0;
    for s in grid(-100.0, 100.0, 2_000_001) {
        worst = nan_max(worst, (s / Set::Thesis.eval(s).d_omega).abs());
    }
    println!("max |s/Ω₁′(s)| over the scan = {worst:.9}, M = {m:.9}");
    assert!(worst <= m * (1.0 + 1e-15), "scan exceeds M: {worst}");
    assert!(worst > m - 1e-9, "scan does not reach M: {worst}");
}

/// §4.1: |u| ≤ ρ̄ + kδ + Mσ̄′ with ρ̄ = δ = σ̄′ = 1 and M of ERRATA item 2 (M₅ for Ω₅), over ~1.4 million
/// states per set and k; and the bound is not vacuous: the largest |u| seen is above half of it.
#[test]
fn bounded_law_respects_the_bound() {
    let mut results = Vec::new();
    let states = scan_states();
    for set in SETS {
        for k in SCAN_K {
            let law = Law::Bounded { set, k };
            let bound = 1.0 + k + set.m();
            let mut check = MaxErr::new(format!("bound bounded_{} k={k}", set.name()), 0.0);
            let mut max_u: f64 = 0.0;
            let mut max_at = (0.0, 0.0);
            for &(p, v) in &states {
                let u = law.eval(p, v).u;
                if u.abs() > max_u {
                    max_u = u.abs();
                    max_at = (p, v);
                }
                check.holds(u.abs() <= bound * (1.0 + 1e-12), || {
                    format!("p={p} v={v}: |u| = {} > bound {bound}", u.abs())
                });
            }
            println!(
                "  bounded_{} k={k}: max |u| = {max_u:.6} at (p, v) = ({:.4}, {:.4}), bound \
                 1 + k + M = {bound:.6} ({:.1} %)",
                set.name(),
                max_at.0,
                max_at.1,
                100.0 * max_u / bound
            );
            check.holds(max_u > 0.5 * bound, || {
                format!("max |u| = {max_u} is below half the bound {bound}")
            });
            results.push(check.report());
        }
    }
    assert_all(results);
}

// ---------------------------------------------------------------------------------------------
// 4. The Lyapunov function.
// ---------------------------------------------------------------------------------------------

/// Radius of the ball around the origin left out of the definiteness checks.
const BALL: f64 = 1e-3;

/// The laws of the Lyapunov scan: four random parameter sets of each linear rule, and every
/// bounded set with every k of [`SCAN_K`].
fn scan_laws() -> Vec<Law> {
    let mut rng = Rng::from_state(0x5EED_0005);
    let mut laws = Vec::new();
    for kind in [Kind::Linear, Kind::Rule2] {
        for _ in 0..4 {
            laws.push(Law::random(kind, &mut rng));
        }
    }
    for set in SETS {
        for k in SCAN_K {
            laws.push(Law::Bounded { set, k });
        }
    }
    laws
}

/// V > 0 and the generator's L_fV = dt(V) < 0 outside a ball of radius 1e-3 (states of the
/// bound scan plus a fine grid over [−0.05, 0.05]²), and dt(V) equal to the thesis's closed
/// form `lie_derivative_formula` to 1e-12 relative (−k₂V, −w₁k₁p² − (w₂k₂ − w₁)v²,
/// −kσ² − Ω′(Ω+σ)ρ(Ω+σ)).
#[test]
fn lyapunov_function_decreases() {
    let mut results = Vec::new();
    let mut states = scan_states();
    for p in grid(-0.05, 0.05, 201) {
        for v in grid(-0.05, 0.05, 201) {
            states.push((p, v));
        }
    }
    states.retain(|&(p, v)| p.hypot(v) >= BALL);
    for law in scan_laws() {
        let mut signs = MaxErr::new(format!("V > 0, L_fV < 0 for {}", law.describe()), 0.0);
        let mut identity =
            MaxErr::new(format!("dt(V) = closed form for {}", law.describe()), 1e-12);
        for &(p, v) in &states {
            let o = law.eval(p, v);
            let at = || {
                format!(
                    "p={p} v={v}: V={:e} L_fV={:e}",
                    o.lyapunov, o.lie_derivative
                )
            };
            signs.holds(o.lyapunov > 0.0, at);
            signs.holds(o.lie_derivative < 0.0, at);
            identity.close(
                o.lie_derivative,
                o.lie_derivative_formula,
                scale(&[o.lie_derivative_formula]),
                at,
            );
        }
        results.push(signs.report());
        results.push(identity.report());
    }
    assert_all(results);
}

/// The same identity at random states with random parameters, and the generated closed form
/// against the one computed here from the hand-written shaping functions, to 1e-12.
#[test]
fn lie_derivative_identity_at_random_points() {
    let mut results = Vec::new();
    for kind in KINDS {
        let mut check = MaxErr::new(format!("L_fV identity {}", kind.name()), 1e-12);
        for (law, p, v) in random_law_cases(kind, 0x5EED_0006, 5000) {
            let o = law.eval(p, v);
            let at = || format!("{} p={p} v={v}", law.describe());
            // Scaled by the hand-written closed form where the reference has the set, by the
            // generated one where it does not (c5).
            let thesis = law.thesis_lie_derivative(p, v);
            let sc = scale(&[thesis.unwrap_or(o.lie_derivative_formula)]);
            check.close(o.lie_derivative, o.lie_derivative_formula, sc, at);
            if let Some(thesis) = thesis {
                check.close(o.lie_derivative_formula, thesis, sc, at);
            }
        }
        results.push(check.report());
    }
    assert_all(results);
}

// ---------------------------------------------------------------------------------------------
// 5. f32.
// ---------------------------------------------------------------------------------------------

/// Bound on the f32 deviation |x₃₂ − x₆₄| / max(1, |x₆₄|).
const F32_TOL: f64 = 1e-3;

/// Records the f32 deviations |x₃₂ − x₆₄| / max(1, |x₆₄|) of one point, output by output, at
/// [`F32_TOL`]; `at` describes the point.
fn note_deviations(
    checks: &mut Checks,
    named32: &[(&'static str, f64)],
    named64: &[(&'static str, f64)],
    at: impl Fn() -> String,
) {
    for ((name, a), (_, b)) in named32.iter().zip(named64) {
        checks.add(name, F32_TOL, rel_err(*a, *b, 1.0), || {
            format!("{} (f32 {a:e}, f64 {b:e})", at())
        });
    }
}

/// `eval_f32` against `eval` at the random points of the finite-difference tests (inputs and
/// parameters rounded to f32 first, so only the arithmetic differs): the largest deviation of
/// every output, relative to max(1, |x|), printed and kept below 1e-3 at every point. For the
/// bounded laws a second line (information only) leaves out the band |e_v| > 1,
/// |Ω(e_v) + σ(e_p)| < 0.1 around the ERRATA-4 corner, where f32 loses most (see
/// `psi_corner_accuracy`).
#[test]
fn f32_matches_f64() {
    let mut results = Vec::new();
    for set in SETS {
        let mut dev = Checks::new(format!("f32 shaping_functions::{}", set.name()));
        for s in random_shaping_points(0x5EED_0001, 3000) {
            let s32 = s as f32;
            note_deviations(
                &mut dev,
                &set.eval_f32(s32).named(),
                &set.eval(f64::from(s32)).named(),
                || format!("s={s32}"),
            );
        }
        results.push(dev.report());
    }
    for kind in KINDS {
        let mut dev = Checks::new(format!("f32 double_integrator::{}", kind.name()));
        let mut outside = Checks::new(format!(
            "f32 double_integrator::{} outside the corner band (not asserted)",
            kind.name()
        ));
        for (law, p, v) in random_law_cases(kind, 0x5EED_0002, 3000) {
            let law = law.rounded_to_f32();
            let (p, v) = (f64::from(p as f32), f64::from(v as f32));
            let (o32, o64) = (law.eval_f32(p, v).named(), law.eval(p, v).named());
            let at = || format!("{} p={p} v={v}", law.describe());
            note_deviations(&mut dev, &o32, &o64, at);
            if law.corner_distance(p, v).unwrap_or(f64::INFINITY) >= 0.1 {
                note_deviations(&mut outside, &o32, &o64, at);
            }
        }
        results.push(dev.report());
        if matches!(kind, Kind::Bounded(_)) {
            // Information only: not asserted.
            let _ = outside.report();
        }
    }
    assert_all(results);
}

// ---------------------------------------------------------------------------------------------
// 6. The hand-written reference.
// ---------------------------------------------------------------------------------------------

/// Tolerance of the comparison with `slung_reference::hand` (scaled by max(1, |x|)).
const HAND_TOL: f64 = 1e-10;

/// σ, σ′, σ″, σ‴, ∫σ, ρ, ρ′, ρ″, Ω, Ω′, Ω″, Ω‴ against `slung_reference::hand::shaping` at the
/// random points and next to every breakpoint.
#[test]
fn shaping_matches_hand_reference() {
    let mut results = Vec::new();
    // The reference's own sets (it refuses the others, c5, by design).
    for (set, hand) in SETS.iter().filter_map(|&set| Some((set, set.hand()?))) {
        let mut check = MaxErr::new(format!("hand shaping::{}", set.name()), HAND_TOL);
        let mut points = random_shaping_points(0x5EED_0007, 3000);
        for b in SIGMA_BREAKS.iter().chain(&OMEGA_BREAKS) {
            points.extend([b - NEAR, b + NEAR, b - LIMIT, b + LIMIT, *b]);
        }
        for s in points {
            let g = set.eval(s);
            let (sig, rho, om) = (hand.sigma(s), hand.rho(s), hand.omega(s));
            let pairs = [
                ("sigma", g.sigma, sig.value),
                ("d_sigma", g.d_sigma, sig.d1),
                ("d2_sigma", g.d2_sigma, sig.d2),
                ("d3_sigma", g.d3_sigma, sig.d3),
                ("sigma_int", g.sigma_int, hand.sigma_integral(s)),
                ("rho", g.rho, rho.value),
                ("d_rho", g.d_rho, rho.d1),
                ("d2_rho", g.d2_rho, rho.d2),
                ("omega", g.omega, om.value),
                ("d_omega", g.d_omega, om.d1),
                ("d2_omega", g.d2_omega, om.d2),
                ("d3_omega", g.d3_omega, om.d3),
            ];
            for (name, got, want) in pairs {
                check.close(got, want, scale(&[want]), || format!("s={s:.17e}: {name}"));
            }
        }
        results.push(check.report());
    }
    assert_all(results);
}

/// u, its first and second partials, V and L_fV against `slung_reference::hand::law` (rule 2 is
/// the hand-written rule 1 with k₁ = (1 − w₁k₂)/w₂ for u, and its V written out here) at random
/// points and, for the bounded laws, next to the breakpoints, the ERRATA-4 corner included (both
/// sides write Ψ without cancellation; [`psi_corner_accuracy`] checks them there against exact
/// values).
#[test]
fn laws_match_hand_reference() {
    let mut results = Vec::new();
    for kind in KINDS {
        if matches!(kind, Kind::Bounded(set) if set.hand().is_none()) {
            continue;
        }
        let mut check = MaxErr::new(format!("hand law {}", kind.name()), HAND_TOL);
        let mut cases = random_law_cases(kind, 0x5EED_0008, 3000);
        if let Kind::Bounded(set) = kind {
            let mut rng = Rng::from_state(0x5EED_0009);
            for (p, v) in breakpoint_states(set, &mut rng) {
                cases.push((Law::random(kind, &mut rng), p, v));
            }
        }
        for (law, p, v) in cases {
            // The reference's own sets only (it refuses the others, c5, by design).
            let (Some(hand), Some(lyapunov), Some(lie)) = (
                law.hand(),
                law.thesis_lyapunov(p, v),
                law.thesis_lie_derivative(p, v),
            ) else {
                continue;
            };
            let g = law.eval(p, v);
            let h = hand.control(p, v);
            let pairs = [
                ("u", g.u, h.value),
                ("du_dp", g.du_dp, h.d_p),
                ("du_dv", g.du_dv, h.d_v),
                ("d2u_dp2", g.d2u_dp2, h.d_pp),
                ("d2u_dpdv", g.d2u_dpdv, h.d_pv),
                ("d2u_dv2", g.d2u_dv2, h.d_vv),
                ("lyapunov", g.lyapunov, lyapunov),
                ("lie_derivative_formula", g.lie_derivative_formula, lie),
            ];
            for (name, got, want) in pairs {
                check.close(got, want, scale(&[want]), || {
                    format!("{} p={p:.17e} v={v:.17e}: {name}", law.describe())
                });
            }
            if !matches!(law, Law::Rule2 { .. }) {
                let want = hand.lie_derivative(p, v);
                check.close(g.lie_derivative, want, scale(&[want]), || {
                    format!("{} p={p} v={v}: lie_derivative", law.describe())
                });
            }
        }
        results.push(check.report());
    }
    assert_all(results);
}

// ---------------------------------------------------------------------------------------------
// The ERRATA-4 corner.
// ---------------------------------------------------------------------------------------------

/// u, du/dv and d²u/dv² of the bounded law at p > 3/2 (σ = 1, σ′ = σ″ = 0) and v = −1 − x,
/// 0 < x ≤ 0.3, for a set whose Ω is s ± (|s| − 1)ⁿ/n! just beyond ±1 (Ω₁: n = 4, Ω₅: n = 6),
/// written in x so that nothing cancels: with a = xⁿ⁻¹, Ω(v) = −1 − x − xⁿ/n!,
/// Ω′(v) = 1 + a/(n − 1)!, Ω + σ = −(x + xⁿ/n!) (within ±½, where ρ is the identity),
/// Ψ = x/(x + xⁿ/n!) = 1/(1 + a/n!), so u = x + xⁿ/n! − k/g with
/// g = (1 + a/n!)(1 + a/(n − 1)!) = 1 + Aa + Ba², A = 1/n! + 1/(n − 1)!, B = 1/(n!(n − 1)!).
fn corner_reference(n: i32, k: f64, x: f64) -> (f64, f64, f64) {
    let fact = |m: i32| (1..=m).map(f64::from).product::<f64>();
    let (f_n, f_n1, f_n2) = (fact(n), fact(n - 1), fact(n - 2));
    let (a_coef, b_coef) = (1.0 / f_n + 1.0 / f_n1, 1.0 / (f_n * f_n1));
    let nf = f64::from(n);
    let a = x.powi(n - 1);
    let a1 = (nf - 1.0) * x.powi(n - 2);
    let a2 = (nf - 1.0) * (nf - 2.0) * x.powi(n - 3);
    let g = 1.0 + a_coef * a + b_coef * a * a;
    let g1 = a_coef * a1 + 2.0 * b_coef * a * a1;
    let g2 = a_coef * a2 + 2.0 * b_coef * (a1 * a1 + a * a2);
    let u = x + x * a / f_n - k / g;
    // d/dv = −d/dx.
    let du_dv = -(1.0 + a / f_n1 + k * g1 / (g * g));
    let d2u_dv2 = x.powi(n - 2) / f_n2 + k * (g2 * g - 2.0 * g1 * g1) / (g * g * g);
    (u, du_dv, d2u_dv2)
}

/// The corner of ERRATA item 4: |p| > 3/2, so σ(p) = ±1, and v → ∓1 from outside [−1, 1],
/// where Ψ = (v + σ)/(Ω(v) + σ) is a ratio of two small numbers. This is an ordinary state (the
/// load 1.5 m away, approaching at just over 1 m/s), so the generated u and its v-partials must
/// be as accurate there as elsewhere. Compared with the cancellation-free [`corner_reference`]
/// at distances x = 0.3 … 1e-9 (and mirrored, u(−p, −v) = −u(p, v)): f64 to 1e-6, f32 to 1e-3,
/// both relative to max(1, |x|) like the rest of the file; the hand-written reference to 1e-10
/// too (for its own sets). The table of errors is printed.
#[test]
fn psi_corner_accuracy() {
    let mut results = Vec::new();
    let distances = [
        0.3, 0.1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9,
    ];
    for set in [Set::Thesis, Set::C3, Set::C5] {
        let n = set.omega_order();
        for k in [0.2, 2.0, 5.0] {
            let law = Law::Bounded { set, k };
            let title = |prec: &str| format!("corner {prec} bounded_{} k={k}", set.name());
            let mut in_f64 = MaxErr::new(title("f64"), FD_TOL);
            let mut in_f32 = MaxErr::new(title("f32"), F32_TOL);
            let mut by_hand = MaxErr::new(title("hand"), HAND_TOL);
            for p in [1.6, 4.0, 50.0] {
                for x in distances {
                    // mirror = −1: the point (−p, 1 + x), where u and d²u/dv² change sign and
                    // du/dv does not.
                    for mirror in [1.0, -1.0] {
                        let v = mirror * (-1.0 - x);
                        let g = law.eval(mirror * p, v);
                        check_corner_point(&mut in_f64, n, k, x, mirror, &g, p);
                        // f32: the exact values at the f32-rounded k and v.
                        let v32 = f64::from(v as f32);
                        let g32 = law.rounded_to_f32().eval_f32(mirror * p, v32);
                        let k32 = f64::from(k as f32);
                        let x32 = -1.0 - mirror * v32;
                        check_corner_point(&mut in_f32, n, k32, x32, mirror, &g32, p);
                        let Some(hand) = law.hand() else {
                            continue;
                        };
                        let h = hand.control(mirror * p, v);
                        let h = LawOut {
                            u: h.value,
                            du_dv: h.d_v,
                            d2u_dv2: h.d_vv,
                            ..g
                        };
                        check_corner_point(&mut by_hand, n, k, x, mirror, &h, p);
                    }
                }
            }
            if k == 2.0 {
                print_corner_table(&law, &distances);
            }
            results.push(in_f64.report());
            results.push(in_f32.report());
            if set.hand().is_some() {
                results.push(by_hand.report());
            }
        }
    }
    assert_all(results);
}

/// Compares u, du/dv, d²u/dv² at (mirror·p, mirror·(−1 − x)) with [`corner_reference`] of
/// order n.
fn check_corner_point(
    check: &mut MaxErr,
    n: i32,
    k: f64,
    x: f64,
    mirror: f64,
    got: &LawOut,
    p: f64,
) {
    let (u, du_dv, d2u_dv2) = corner_reference(n, k, x);
    let pairs = [
        ("u", got.u, mirror * u),
        ("du_dv", got.du_dv, du_dv),
        ("d2u_dv2", got.d2u_dv2, mirror * d2u_dv2),
    ];
    for (name, got, want) in pairs {
        check.close(got, want, scale(&[want]), || {
            format!(
                "p={} v={}(1+{x:.3e}): {name} = {got:.9e}, exact {want:.9e}",
                mirror * p,
                if mirror > 0.0 { "-" } else { "+" }
            )
        });
    }
}

/// Prints, for p = 4, the errors of the generated du/dv and d²u/dv² (f64 and f32) and of the
/// hand-written reference (NaN for a set it lacks) against [`corner_reference`], by distance
/// from v = −1.
fn print_corner_table(law: &Law, distances: &[f64]) {
    let Law::Bounded { k, set } = *law else {
        return;
    };
    let n = set.omega_order();
    println!(
        "  {}: error against the exact value at p = 4, v = −1 − x",
        law.describe()
    );
    println!(
        "      x      | du_dv f64  d2u_dv2 f64 | du_dv f32  d2u_dv2 f32 | du_dv hand d2u_dv2 hand"
    );
    for &x in distances {
        let v = -1.0 - x;
        let (_, du, d2u) = corner_reference(n, k, x);
        let g = law.eval(4.0, v);
        let h = law.hand().map(|h| h.control(4.0, v));
        let v32 = f64::from(v as f32);
        let (_, du32, d2u32) = corner_reference(n, f64::from(k as f32), -1.0 - v32);
        let g32 = law.rounded_to_f32().eval_f32(4.0, v32);
        println!(
            "    {x:8.1e} | {:9.2e}  {:9.2e}   | {:9.2e}  {:9.2e}   | {:9.2e}  {:9.2e}",
            (g.du_dv - du).abs(),
            (g.d2u_dv2 - d2u).abs(),
            (g32.du_dv - du32).abs(),
            (g32.d2u_dv2 - d2u32).abs(),
            h.map_or(f64::NAN, |h| (h.d_v - du).abs()),
            h.map_or(f64::NAN, |h| (h.d_vv - d2u).abs())
        );
    }
}
