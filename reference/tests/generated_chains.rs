//! Numerical checks of the generated controller chains `slung_generated::{quad2d, quad3d, load}`
//! (every position law × shaping set: `linear`, `bounded_thesis`, `bounded_smooth`, `bounded_c3`).
//!
//! For each of the 12 system × law combinations, at `SAMPLES` random physically valid states
//! (seeded; see [`random_errors`] for the mix of large, small and near-breakpoint errors):
//!
//! 1. **Finite differences along the closed loop.** Every time-derivative output against the
//!    central difference (F(x + h f(x), jet + h jet′) − F(x − h f(x), jet − h jet′))/2h of the
//!    quantity it differentiates, where f is the closed-loop vector field at x (computed from
//!    the outputs at x) and jet′ the jet shifted by one order, its top entry kept fixed
//!    ([`shift_jet`]; every differenced quantity uses the jet only up to one below its top
//!    entry, so all its inputs move correctly). Attitudes move along the group: R·exp(±h S(ω)),
//!    r_l ↦ exp(±h S(ω_l)) r_l (Rodrigues, `Rotation3::new`), so R stays a rotation and r_l a
//!    unit vector. Checked: quadcopters U̇ ~ U, ṙ* ~ r*, V̇ ~ V; load U̇_l ~ U_l, Ü_l ~ U̇_l,
//!    ṙ* ~ r*, r̈* ~ ṙ*, ω̇* ~ ω*, V̇ ~ V. Tolerance `FD_TOL` = 1e-6 relative to max(1,
//!    |analytic|), with a rounding allowance where no step can reach that ([`fd_error`]). The
//!    step: a first guess from the rates of the flow ([`argument_rate`], `fd_pairs`), shortened
//!    so that no argument of a piecewise shaping function crosses a breakpoint ([`step_for`]),
//!    then halved while the truncation error estimated from D(h) − D(h/2) (no analytic value
//!    involved) is above FD_TOL/1000 and still falling (`run`).
//! 2. **The Lyapunov identity**: the generator's V̇ (`lyapunov_dot`, dt of V along the chain)
//!    equals the thesis's closed form (`lyapunov_dot_formula`, (2.12), (2.20), (5.7)) to 1e-9
//!    relative to max(1, |closed form|): the test that the backstepping chain is right.
//! 3. **The hand-written reference** `slung_reference::hand`: every output equal to 1e-10 relative
//!    to max(1, |hand value|) (componentwise max over a vector output), the corner of ERRATA
//!    item 4 included and also reported apart ([`HAND_CORNER`]). The hand quad3d has no yaw
//!    input: its ω is compared with the generated ω − s e₃.
//!
//! Also: the typed wrappers `slung_runtime::{quad2d, quad3d, load}::Controller::evaluate` return
//! exactly the outputs of the direct call.
//!
//! Each combination is its own `#[test]` (they run in parallel) and prints one block with the
//! worst error of every check (`cargo test -p slung-reference --test reference
//! generated_chains:: -- --nocapture`). `SAMPLES` states per combination: 5000 in debug builds (a few seconds), 20000
//! with `--release`.

use crate::common::{random_law, Rng, LAW_NAMES};
use nalgebra::{Rotation3, SVector, Vector2, Vector3};
use slung_generated::{load as gl, quad2d as g2, quad3d as g3};
use slung_reference::hand::{
    self, LoadParams, LoadState, PositionLaw, Quad2dParams, Quad2dState, Quad3dParams, Quad3dState,
    Reference, Shaping,
};
use slung_testkit::{amax, assert_all, nan_max, rel_err, rel_err_slice, worse, MaxErr};

// ---------------------------------------------------------------------------------------------
// Configuration
// ---------------------------------------------------------------------------------------------

/// Random states per combination (every check is compared at least this often).
const SAMPLES: usize = if cfg!(debug_assertions) { 5000 } else { 20000 };

const FD_TOL: f64 = 1e-6;
const LYAPUNOV_TOL: f64 = 1e-9;
const HAND_TOL: f64 = 1e-10;

/// The first step along the flow is `FD_SPEED / λ`, λ the rate (1/s) at which the flow moves
/// the differenced quantity across its features (`fd_pairs`, [`argument_rate`]): truncation
/// error about FD_SPEED²/6 ≈ 2e-7 relative, then reduced by halving the step (see `run`).
const FD_SPEED: f64 = 1e-3;

/// At most this many halvings of the step (see `run`).
const FD_MAX_HALVINGS: usize = 30;

/// Rounding allowance of a central difference, in units of ε·max|F±|/h (see [`fd_error`]).
const FD_ROUNDING_ULPS: f64 = 10.0;

/// States in the corner of ERRATA item 4 — some |e_v,i| > 1 with |Ω(e_v,i) + σ(e_p,i)| <
/// HAND_CORNER (e_v,i → ±1 from outside while σ(e_p,i) → ∓1) — are checked like the others and
/// also reported on lines of their own. There the printed Ψ = (e_v + σ)/(Ω + σ) is a ratio of
/// two small numbers whose derivatives cancel catastrophically (an earlier hand reference that
/// used it was off by up to 100 % in Ü_l at |Ω + σ| = 7e-6); the generated chain and
/// `hand::psi` both write Ψ = 1/(1 + (Ω(e_v) − e_v)/(e_v + σ)) with Ω(e_v) − e_v formed without
/// cancellation, and agree there to ~1e-13.
const HAND_CORNER: f64 = 0.1;

/// Breakpoint neighbourhood of the near-breakpoint states.
const NEAR: f64 = 1e-3;

/// ‖U‖ (‖U_l‖) below which a state is rejected: r* = U/‖U‖ needs U ≠ 0.
const MIN_FORCE: f64 = 1.0;

/// Errors of the random states: |e_p| ≤ 50 m, |e_v| ≤ 20 m/s.
const MAX_EP: f64 = 50.0;
const MAX_EV: f64 = 20.0;

// ---------------------------------------------------------------------------------------------
// Random numbers
// ---------------------------------------------------------------------------------------------

/// The kinds of error state drawn by [`random_errors`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// ‖e_p‖ ≤ 50, ‖e_v‖ ≤ 20 in random directions.
    Large,
    /// Components in [−2.5, 2.5] (where the bounded law's breakpoints are).
    Small,
    /// Components of log-uniform size 1e-6 … 1 (near the equilibrium).
    Tiny,
    /// Some components within ±1e-3 of a breakpoint of σ (e_p = ±½, ±3/2), of Ω and Ψ
    /// (e_v = ±1, ±2), or of ρ (Ω(e_v) + σ(e_p) = ±½, ±3/2).
    Breakpoint,
}

const SIGMA_BREAKS: [f64; 4] = [-1.5, -0.5, 0.5, 1.5];
const OMEGA_BREAKS: [f64; 4] = [-2.0, -1.0, 1.0, 2.0];

/// e_p, e_v ∈ Rᴺ of a random kind (30 % large, 25 % small, 10 % tiny, 35 % near breakpoints).
fn random_errors<const N: usize>(rng: &mut Rng, law: PositionLaw) -> ([f64; N], [f64; N], Kind) {
    let shaping = match law {
        PositionLaw::Bounded { shaping, .. } => shaping,
        PositionLaw::Linear { .. } => Shaping::Thesis,
    };
    let u = rng.unit();
    if u < 0.30 {
        let e_p = rng.unit_vec::<N>() * (MAX_EP * rng.unit());
        let e_v = rng.unit_vec::<N>() * (MAX_EV * rng.unit());
        return (e_p.into(), e_v.into(), Kind::Large);
    }
    if u < 0.55 {
        return (rng.box_arr(2.5), rng.box_arr(2.5), Kind::Small);
    }
    if u < 0.65 {
        let tiny = |rng: &mut Rng| rng.sign() * 10f64.powf(rng.uniform(-6.0, 0.0));
        let e_p = std::array::from_fn(|_| tiny(rng));
        let e_v = std::array::from_fn(|_| tiny(rng));
        return (e_p, e_v, Kind::Tiny);
    }
    let mut e_p: [f64; N] = rng.box_arr(2.5);
    let mut e_v: [f64; N] = rng.box_arr(2.5);
    loop {
        let mut any = false;
        for i in 0..N {
            match rng.next_u64() % 4 {
                0 => {
                    e_p[i] = rng.pick(&SIGMA_BREAKS) + rng.uniform(-NEAR, NEAR);
                    any = true;
                }
                1 => {
                    e_v[i] = rng.pick(&OMEGA_BREAKS) + rng.uniform(-NEAR, NEAR);
                    any = true;
                }
                2 => {
                    // ρ's argument s = Ω(e_v) + σ(e_p) next to ±½ or ±3/2 (Ω(e_v) = e_v on [−1, 1]).
                    let target = rng.pick(&SIGMA_BREAKS) + rng.uniform(-NEAR, NEAR);
                    let v = target - shaping.sigma(e_p[i]).value;
                    if v.abs() < 1.0 {
                        e_v[i] = v;
                        any = true;
                    }
                }
                _ => {}
            }
        }
        if any {
            return (e_p, e_v, Kind::Breakpoint);
        }
    }
}

/// A random reference jet of `L` derivatives.
fn random_jet<const N: usize, const L: usize>(rng: &mut Rng) -> [[f64; N]; L] {
    std::array::from_fn(|k| rng.box_arr(if k == 0 { 5.0 } else { 2.0 }))
}

fn add<const N: usize>(a: &[f64; N], b: &[f64; N]) -> [f64; N] {
    std::array::from_fn(|i| a[i] + b[i])
}

fn sub<const N: usize>(a: &[f64; N], b: &[f64; N]) -> [f64; N] {
    std::array::from_fn(|i| a[i] - b[i])
}

fn axpy<const N: usize>(a: &[f64; N], h: f64, b: &[f64; N]) -> [f64; N] {
    std::array::from_fn(|i| a[i] + h * b[i])
}

fn norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The jet at t + h to first order: p*⁽ᵏ⁾ + h p*⁽ᵏ⁺¹⁾, the top entry kept fixed.
fn shift_jet<const N: usize, const L: usize>(jet: &[[f64; N]; L], h: f64) -> [[f64; N]; L] {
    std::array::from_fn(|k| {
        if k + 1 < L {
            axpy(&jet[k], h, &jet[k + 1])
        } else {
            jet[k]
        }
    })
}

/// Reference<N> of the hand implementation from a jet.
fn hand_reference<const N: usize, const L: usize>(jet: &[[f64; N]; L]) -> Reference<N> {
    let d: Vec<SVector<f64, N>> = jet.iter().map(|x| SVector::from(*x)).collect();
    Reference::from_derivatives(&d)
}

// ---------------------------------------------------------------------------------------------
// The systems
// ---------------------------------------------------------------------------------------------

/// One generated chain: parameters (the case), state, jet, outputs, closed-loop flow.
trait Chain: Sized + Copy + std::fmt::Debug {
    const NAME: &'static str;
    /// Names of the finite-difference checks (`fd_pairs` returns them in this order).
    const FD_NAMES: &'static [&'static str];
    type State: Copy + std::fmt::Debug;
    type Jet: Copy + std::fmt::Debug;
    type Out: Copy + std::fmt::Debug + PartialEq;

    fn law(&self) -> PositionLaw;
    /// A random candidate (params, state, jet); [`sample`] rejects those with ‖U‖ < 1.
    fn random(rng: &mut Rng, law: PositionLaw) -> (Self, Self::State, Self::Jet, Kind);
    fn eval(&self, x: &Self::State, jet: &Self::Jet) -> Self::Out;
    /// ‖U‖ (or ‖U_l‖).
    fn force_norm(out: &Self::Out) -> f64;
    /// The state moved by h along the closed-loop vector field at x (whose outputs are `out`).
    fn flow(&self, x: &Self::State, out: &Self::Out, h: f64) -> Self::State;
    fn shift(jet: &Self::Jet, h: f64) -> Self::Jet;
    /// e_p, e_v (their components are the arguments of the shaping functions).
    fn errors(x: &Self::State, jet: &Self::Jet) -> (Vec<f64>, Vec<f64>);
    /// (F, Ḟ analytic, rate λ of F) per name of `FD_NAMES`; F is read from outputs by `value`.
    fn fd_pairs(&self, x: &Self::State, jet: &Self::Jet, out: &Self::Out)
        -> Vec<FdPair<Self::Out>>;
    /// (generated V̇, closed form).
    fn lyapunov(out: &Self::Out) -> (f64, f64);
    /// The outputs through the typed wrapper `slung_runtime::<system>::Controller::evaluate`.
    fn wrapper(&self, x: &Self::State, jet: &Self::Jet) -> Self::Out;
    /// (name, generated, hand) for every output.
    fn hand(&self, x: &Self::State, jet: &Self::Jet, out: &Self::Out) -> Vec<HandPair>;
}

struct FdPair<O> {
    value: fn(&O) -> Vec<f64>,
    analytic: Vec<f64>,
    rate: f64,
}

type HandPair = (&'static str, Vec<f64>, Vec<f64>);

fn sample<C: Chain>(rng: &mut Rng, law: PositionLaw) -> (C, C::State, C::Jet, Kind, C::Out) {
    loop {
        let (c, x, jet, kind) = C::random(rng, law);
        let out = c.eval(&x, &jet);
        let force = C::force_norm(&out);
        assert!(force.is_finite(), "U = {force} at {c:?} {x:?} {jet:?}");
        if force >= MIN_FORCE {
            return (c, x, jet, kind, out);
        }
    }
}

// ---- quad2d ---------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug)]
struct Quad2d {
    g: f64,
    k_r: f64,
    w: f64,
    law: PositionLaw,
}

type Jet2 = [[f64; 2]; g2::P_STAR_ORDER + 1];

impl Chain for Quad2d {
    const NAME: &'static str = "quad2d";
    const FD_NAMES: &'static [&'static str] = &["dU ~ FD U", "dr* ~ FD r*", "dV ~ FD V"];
    type State = g2::State<f64>;
    type Jet = Jet2;
    type Out = g2::verification::Outputs<f64>;

    fn law(&self) -> PositionLaw {
        self.law
    }

    fn random(rng: &mut Rng, law: PositionLaw) -> (Self, Self::State, Jet2, Kind) {
        let c = Quad2d {
            g: rng.uniform(9.0, 10.0),
            k_r: rng.uniform(0.3, 5.0),
            w: rng.uniform(0.3, 5.0),
            law,
        };
        let jet: Jet2 = random_jet(rng);
        let (e_p, e_v, kind) = random_errors::<2>(rng, law);
        let x = g2::State {
            p: add(&jet[0], &e_p),
            v: add(&jet[1], &e_v),
            theta: rng.uniform(-std::f64::consts::PI, std::f64::consts::PI),
        };
        (c, x, jet, kind)
    }

    fn eval(&self, x: &Self::State, jet: &Jet2) -> Self::Out {
        let (g, k_r, w) = (self.g, self.k_r, self.w);
        match self.law {
            PositionLaw::Linear { k1, k2 } => {
                g2::verification::linear::eval(&g2::linear::Params { g, k_r, w, k1, k2 }, x, jet)
            }
            PositionLaw::Bounded { k, shaping } => match shaping {
                Shaping::Thesis => g2::verification::bounded_thesis::eval(
                    &g2::bounded_thesis::Params { g, k_r, w, k },
                    x,
                    jet,
                ),
                Shaping::Smooth => g2::verification::bounded_smooth::eval(
                    &g2::bounded_smooth::Params { g, k_r, w, k },
                    x,
                    jet,
                ),
                Shaping::C3 => g2::verification::bounded_c3::eval(
                    &g2::bounded_c3::Params { g, k_r, w, k },
                    x,
                    jet,
                ),
            },
        }
    }

    fn force_norm(out: &Self::Out) -> f64 {
        norm(&out.force)
    }

    /// ṗ = v, v̇ = T r − g e₂, θ̇ = ω with r = (−sin θ, cos θ).
    fn flow(&self, x: &Self::State, out: &Self::Out, h: f64) -> Self::State {
        let r = [-x.theta.sin(), x.theta.cos()];
        let dv = [out.thrust * r[0], out.thrust * r[1] - self.g];
        g2::State {
            p: axpy(&x.p, h, &x.v),
            v: axpy(&x.v, h, &dv),
            theta: x.theta + h * out.omega,
        }
    }

    fn shift(jet: &Jet2, h: f64) -> Jet2 {
        shift_jet(jet, h)
    }

    fn errors(x: &Self::State, jet: &Jet2) -> (Vec<f64>, Vec<f64>) {
        (sub(&x.p, &jet[0]).to_vec(), sub(&x.v, &jet[1]).to_vec())
    }

    fn fd_pairs(&self, x: &Self::State, jet: &Jet2, out: &Self::Out) -> Vec<FdPair<Self::Out>> {
        let r = [-x.theta.sin(), x.theta.cos()];
        let de_v = [
            out.thrust * r[0] - jet[2][0],
            out.thrust * r[1] - self.g - jet[2][1],
        ];
        let (e_p, e_v) = Self::errors(x, jet);
        let rates = QuadRates {
            arguments: argument_rate(self.law, &e_p, &e_v, &de_v),
            force: norm(&out.force),
            force_dot: norm(&out.force_dot),
            omega: out.omega.abs(),
        };
        vec![
            FdPair {
                value: |o| o.force.to_vec(),
                analytic: out.force_dot.to_vec(),
                rate: rates.force(),
            },
            FdPair {
                value: |o| o.r_star.to_vec(),
                analytic: out.r_star_dot.to_vec(),
                rate: rates.r_star(),
            },
            FdPair {
                value: |o| vec![o.lyapunov],
                analytic: vec![out.lyapunov_dot],
                rate: rates.lyapunov(),
            },
        ]
    }

    fn lyapunov(out: &Self::Out) -> (f64, f64) {
        (out.lyapunov_dot, out.lyapunov_dot_formula)
    }

    fn wrapper(&self, x: &Self::State, jet: &Jet2) -> Self::Out {
        use slung_runtime::quad2d as w;
        let controller = w::Controller::new(w::Params {
            g: self.g,
            k_r: self.k_r,
            w: self.w,
            law: self.law.try_into().expect("a set the derivations define"),
        })
        .expect("valid params");
        let state = w::State {
            p: Vector2::from(x.p),
            v: Vector2::from(x.v),
            theta: x.theta,
        };
        let reference = w::Reference {
            jet: jet.map(Vector2::from),
        };
        controller.evaluate_verification(&state, &reference)
    }

    fn hand(&self, x: &Self::State, jet: &Jet2, out: &Self::Out) -> Vec<HandPair> {
        let params = Quad2dParams {
            g: self.g,
            k_r: self.k_r,
            w: self.w,
            law: self.law,
        };
        let hx = Quad2dState {
            p: Vector2::from(x.p),
            v: Vector2::from(x.v),
            theta: x.theta,
        };
        let h = hand::quad2d::evaluate(&params, &hx, &hand_reference(jet));
        let o = out;
        vec![
            ("U", o.force.to_vec(), h.u.as_slice().to_vec()),
            ("T", vec![o.thrust], vec![h.t]),
            ("r*", o.r_star.to_vec(), h.r_star.as_slice().to_vec()),
            ("dU", o.force_dot.to_vec(), h.du.as_slice().to_vec()),
            ("dr*", o.r_star_dot.to_vec(), h.dr_star.as_slice().to_vec()),
            ("omega", vec![o.omega], vec![h.omega]),
            ("V", vec![o.lyapunov], vec![h.v]),
            ("dV", vec![o.lyapunov_dot], vec![h.dv]),
            (
                "dV formula",
                vec![o.lyapunov_dot_formula],
                vec![h.dv_formula],
            ),
        ]
    }
}

/// Rates of the quadcopter chains (1/s), see [`step_for`].
struct QuadRates {
    arguments: f64,
    force: f64,
    force_dot: f64,
    omega: f64,
}

impl QuadRates {
    /// U depends on (e_p, e_v) through the shaping functions ([`argument_rate`]) and on p̈*.
    fn force(&self) -> f64 {
        1f64.max(2.0 * self.arguments)
    }
    /// r* = U/‖U‖ turns at |ṙ*| ≤ ‖U̇‖/‖U‖.
    fn r_star(&self) -> f64 {
        self.force().max(2.0 * self.force_dot / self.force)
    }
    /// V also depends on the attitude, which turns at |ω|.
    fn lyapunov(&self) -> f64 {
        self.r_star().max(self.omega)
    }
}

// ---- quad3d ---------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug)]
struct Quad3d {
    g: f64,
    k_r: f64,
    w: f64,
    yaw_rate: f64,
    law: PositionLaw,
}

type Jet3 = [[f64; 3]; g3::P_STAR_ORDER + 1];

/// r = R e₃ (R row-major).
fn third_column(rot: &[f64; 9]) -> [f64; 3] {
    [rot[2], rot[5], rot[8]]
}

impl Chain for Quad3d {
    const NAME: &'static str = "quad3d";
    const FD_NAMES: &'static [&'static str] = &["dU ~ FD U", "dr* ~ FD r*", "dV ~ FD V"];
    type State = g3::State<f64>;
    type Jet = Jet3;
    type Out = g3::verification::Outputs<f64>;

    fn law(&self) -> PositionLaw {
        self.law
    }

    fn random(rng: &mut Rng, law: PositionLaw) -> (Self, Self::State, Jet3, Kind) {
        let c = Quad3d {
            g: rng.uniform(9.0, 10.0),
            k_r: rng.uniform(0.3, 5.0),
            w: rng.uniform(0.3, 5.0),
            yaw_rate: if rng.unit() < 0.2 {
                0.0
            } else {
                rng.uniform(-3.0, 3.0)
            },
            law,
        };
        let jet: Jet3 = random_jet(rng);
        let (e_p, e_v, kind) = random_errors::<3>(rng, law);
        let x = g3::State {
            p: add(&jet[0], &e_p),
            v: add(&jet[1], &e_v),
            rot: rng.rotation_rows(),
        };
        (c, x, jet, kind)
    }

    fn eval(&self, x: &Self::State, jet: &Jet3) -> Self::Out {
        let (g, k_r, w, yaw_rate) = (self.g, self.k_r, self.w, self.yaw_rate);
        match self.law {
            PositionLaw::Linear { k1, k2 } => g3::verification::linear::eval(
                &g3::linear::Params {
                    g,
                    k_r,
                    w,
                    yaw_rate,
                    k1,
                    k2,
                },
                x,
                jet,
            ),
            PositionLaw::Bounded { k, shaping } => match shaping {
                Shaping::Thesis => g3::verification::bounded_thesis::eval(
                    &g3::bounded_thesis::Params {
                        g,
                        k_r,
                        w,
                        yaw_rate,
                        k,
                    },
                    x,
                    jet,
                ),
                Shaping::Smooth => g3::verification::bounded_smooth::eval(
                    &g3::bounded_smooth::Params {
                        g,
                        k_r,
                        w,
                        yaw_rate,
                        k,
                    },
                    x,
                    jet,
                ),
                Shaping::C3 => g3::verification::bounded_c3::eval(
                    &g3::bounded_c3::Params {
                        g,
                        k_r,
                        w,
                        yaw_rate,
                        k,
                    },
                    x,
                    jet,
                ),
            },
        }
    }

    fn force_norm(out: &Self::Out) -> f64 {
        norm(&out.force)
    }

    /// ṗ = v, v̇ = T r − g e₃, Ṙ = R S(ω): R moves to R exp(h S(ω)).
    fn flow(&self, x: &Self::State, out: &Self::Out, h: f64) -> Self::State {
        let r = third_column(&x.rot);
        let dv = [
            out.thrust * r[0],
            out.thrust * r[1],
            out.thrust * r[2] - self.g,
        ];
        let rot = nalgebra::Matrix3::from_row_slice(&x.rot)
            * Rotation3::new(Vector3::from(out.omega) * h).into_inner();
        g3::State {
            p: axpy(&x.p, h, &x.v),
            v: axpy(&x.v, h, &dv),
            rot: std::array::from_fn(|k| rot[(k / 3, k % 3)]),
        }
    }

    fn shift(jet: &Jet3, h: f64) -> Jet3 {
        shift_jet(jet, h)
    }

    fn errors(x: &Self::State, jet: &Jet3) -> (Vec<f64>, Vec<f64>) {
        (sub(&x.p, &jet[0]).to_vec(), sub(&x.v, &jet[1]).to_vec())
    }

    fn fd_pairs(&self, x: &Self::State, jet: &Jet3, out: &Self::Out) -> Vec<FdPair<Self::Out>> {
        let r = third_column(&x.rot);
        let de_v: [f64; 3] = std::array::from_fn(|i| {
            out.thrust * r[i] - if i == 2 { self.g } else { 0.0 } - jet[2][i]
        });
        let (e_p, e_v) = Self::errors(x, jet);
        let rates = QuadRates {
            arguments: argument_rate(self.law, &e_p, &e_v, &de_v),
            force: norm(&out.force),
            force_dot: norm(&out.force_dot),
            omega: norm(&out.omega),
        };
        vec![
            FdPair {
                value: |o| o.force.to_vec(),
                analytic: out.force_dot.to_vec(),
                rate: rates.force(),
            },
            FdPair {
                value: |o| o.r_star.to_vec(),
                analytic: out.r_star_dot.to_vec(),
                rate: rates.r_star(),
            },
            FdPair {
                value: |o| vec![o.lyapunov],
                analytic: vec![out.lyapunov_dot],
                rate: rates.lyapunov(),
            },
        ]
    }

    fn lyapunov(out: &Self::Out) -> (f64, f64) {
        (out.lyapunov_dot, out.lyapunov_dot_formula)
    }

    /// The hand implementation has the yaw input s = 0: its ω is the generated ω − s e₃ (the
    /// body-frame rate about the thrust axis; nothing else depends on s).
    fn wrapper(&self, x: &Self::State, jet: &Jet3) -> Self::Out {
        use slung_runtime::quad3d as w;
        let controller = w::Controller::new(w::Params {
            g: self.g,
            k_r: self.k_r,
            w: self.w,
            yaw_rate: self.yaw_rate,
            law: self.law.try_into().expect("a set the derivations define"),
        })
        .expect("valid params");
        let state = w::State {
            p: Vector3::from(x.p),
            v: Vector3::from(x.v),
            rot: nalgebra::Matrix3::from_row_slice(&x.rot),
        };
        let reference = w::Reference {
            jet: jet.map(Vector3::from),
        };
        controller.evaluate_verification(&state, &reference)
    }

    fn hand(&self, x: &Self::State, jet: &Jet3, out: &Self::Out) -> Vec<HandPair> {
        let params = Quad3dParams {
            g: self.g,
            k_r: self.k_r,
            w: self.w,
            law: self.law,
        };
        let hx = Quad3dState {
            p: Vector3::from(x.p),
            v: Vector3::from(x.v),
            rot: Quad3dState::rot_from_row_major(&x.rot),
        };
        let h = hand::quad3d::evaluate(&params, &hx, &hand_reference(jet));
        let o = out;
        let omega_no_yaw = vec![o.omega[0], o.omega[1], o.omega[2] - self.yaw_rate];
        vec![
            ("U", o.force.to_vec(), h.u.as_slice().to_vec()),
            ("T", vec![o.thrust], vec![h.t]),
            ("r*", o.r_star.to_vec(), h.r_star.as_slice().to_vec()),
            ("dU", o.force_dot.to_vec(), h.du.as_slice().to_vec()),
            ("dr*", o.r_star_dot.to_vec(), h.dr_star.as_slice().to_vec()),
            ("omega - s e3", omega_no_yaw, h.omega.as_slice().to_vec()),
            ("V", vec![o.lyapunov], vec![h.v]),
            ("dV", vec![o.lyapunov_dot], vec![h.dv]),
            (
                "dV formula",
                vec![o.lyapunov_dot_formula],
                vec![h.dv_formula],
            ),
        ]
    }
}

// ---- load -----------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug)]
struct Load {
    g: f64,
    m: f64,
    m_l: f64,
    rope_length: f64,
    k_r: f64,
    w_r: f64,
    k_w: f64,
    w_w: f64,
    law: PositionLaw,
}

type JetL = [[f64; 3]; gl::P_STAR_ORDER + 1];

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl Chain for Load {
    const NAME: &'static str = "load";
    const FD_NAMES: &'static [&'static str] = &[
        "dU_l ~ FD U_l",
        "ddU_l ~ FD dU_l",
        "dr* ~ FD r*",
        "ddr* ~ FD dr*",
        "domega* ~ FD omega*",
        "dV ~ FD V",
    ];
    type State = gl::State<f64>;
    type Jet = JetL;
    type Out = gl::verification::Outputs<f64>;

    fn law(&self) -> PositionLaw {
        self.law
    }

    fn random(rng: &mut Rng, law: PositionLaw) -> (Self, Self::State, JetL, Kind) {
        let c = Load {
            g: rng.uniform(9.0, 10.0),
            m: rng.uniform(0.3, 3.0),
            m_l: rng.uniform(0.05, 1.0),
            rope_length: rng.uniform(0.3, 3.0),
            k_r: rng.uniform(0.3, 5.0),
            w_r: rng.uniform(0.3, 5.0),
            k_w: rng.uniform(0.3, 5.0),
            w_w: rng.uniform(0.3, 5.0),
            law,
        };
        let jet: JetL = random_jet(rng);
        let (e_p, e_v, kind) = random_errors::<3>(rng, law);
        let r_l = rng.unit_vec::<3>();
        let w = Vector3::from(rng.box_arr::<3>(3.0));
        let omega_l = w - r_l * r_l.dot(&w);
        let x = gl::State {
            xi_d: [0.0; 3],
            xi_a: [0.0; 3],
            d: [0.0; 3],
            a: [0.0; 3],
            p_l: add(&jet[0], &e_p),
            v_l: add(&jet[1], &e_v),
            r_l: r_l.into(),
            omega_l: omega_l.into(),
        };
        (c, x, jet, kind)
    }

    fn eval(&self, x: &Self::State, jet: &JetL) -> Self::Out {
        macro_rules! call {
            ($m:ident { $($f:ident),* }) => {
                gl::verification::$m::eval(
                    &gl::$m::Params {
                        k_d: 0.0,
                        d_max: 1.0,
                        k_a: 0.0,
                        a_max: 1.0,
                        g: self.g,
                        m: self.m,
                        m_l: self.m_l,
                        rope_length: self.rope_length,
                        k_r: self.k_r,
                        w_r: self.w_r,
                        k_w: self.k_w,
                        w_w: self.w_w,
                        $($f),*
                    },
                    x,
                    jet,
                )
            };
        }
        match self.law {
            PositionLaw::Linear { k1, k2 } => call!(linear { k1, k2 }),
            PositionLaw::Bounded { k, shaping } => match shaping {
                Shaping::Thesis => call!(bounded_thesis { k }),
                Shaping::Smooth => call!(bounded_smooth { k }),
                Shaping::C3 => call!(bounded_c3 { k }),
            },
        }
    }

    fn force_norm(out: &Self::Out) -> f64 {
        norm(&out.force_l)
    }

    /// ṗ_l = v_l, v̇_l = T_l r_l − g e₃, ṙ_l = ω_l × r_l (r_l rotated by exp(h S(ω_l))),
    /// ω̇_l = r_l × τ.
    fn flow(&self, x: &Self::State, out: &Self::Out, h: f64) -> Self::State {
        let r = x.r_l;
        let dv = [
            out.tension * r[0],
            out.tension * r[1],
            out.tension * r[2] - self.g,
        ];
        let r_moved = Rotation3::new(Vector3::from(x.omega_l) * h) * Vector3::from(r);
        gl::State {
            xi_d: [0.0; 3],
            xi_a: [0.0; 3],
            d: [0.0; 3],
            a: [0.0; 3],
            p_l: axpy(&x.p_l, h, &x.v_l),
            v_l: axpy(&x.v_l, h, &dv),
            r_l: r_moved.into(),
            omega_l: axpy(&x.omega_l, h, &cross(&r, &out.tau)),
        }
    }

    fn shift(jet: &JetL, h: f64) -> JetL {
        shift_jet(jet, h)
    }

    fn errors(x: &Self::State, jet: &JetL) -> (Vec<f64>, Vec<f64>) {
        (sub(&x.p_l, &jet[0]).to_vec(), sub(&x.v_l, &jet[1]).to_vec())
    }

    fn fd_pairs(&self, x: &Self::State, jet: &JetL, out: &Self::Out) -> Vec<FdPair<Self::Out>> {
        let r = x.r_l;
        let de_v: [f64; 3] = std::array::from_fn(|i| {
            out.tension * r[i] - if i == 2 { self.g } else { 0.0 } - jet[2][i]
        });
        let (e_p, e_v) = Self::errors(x, jet);
        let arguments = argument_rate(self.law, &e_p, &e_v, &de_v);
        let u = norm(&out.force_l);
        let du = norm(&out.force_l_dot);
        let ddu = norm(&out.force_l_ddot);
        let omega_err = norm(&sub(&x.omega_l, &out.omega_star));
        // U_l: as U of the quadcopters.
        let lam_u = 1f64.max(2.0 * arguments).max(du / u);
        // U̇_l also depends on r_l (turning at |ω_l|) through ė_v = T_l r_l − g*.
        let lam_du = lam_u.max(2.0 * norm(&x.omega_l)).max(ddu / du.max(1.0));
        let lam_r = lam_u.max(2.0 * du / u);
        let lam_dr = lam_du
            .max(lam_r)
            .max(norm(&out.r_star_ddot).sqrt())
            .max(ddu / u);
        let lam_omega = lam_dr.max(norm(&out.omega_star_dot) / norm(&out.omega_star).max(1.0));
        // V also depends on ω_l, which moves at |r_l × τ|.
        let lam_v = lam_omega
            .max(norm(&out.tau) / omega_err.max(1.0))
            .max(out.lyapunov_dot.abs() / out.lyapunov.abs().max(1.0));
        vec![
            FdPair {
                value: |o| o.force_l.to_vec(),
                analytic: out.force_l_dot.to_vec(),
                rate: lam_u,
            },
            FdPair {
                value: |o| o.force_l_dot.to_vec(),
                analytic: out.force_l_ddot.to_vec(),
                rate: lam_du,
            },
            FdPair {
                value: |o| o.r_star.to_vec(),
                analytic: out.r_star_dot.to_vec(),
                rate: lam_r,
            },
            FdPair {
                value: |o| o.r_star_dot.to_vec(),
                analytic: out.r_star_ddot.to_vec(),
                rate: lam_dr,
            },
            FdPair {
                value: |o| o.omega_star.to_vec(),
                analytic: out.omega_star_dot.to_vec(),
                rate: lam_omega,
            },
            FdPair {
                value: |o| vec![o.lyapunov],
                analytic: vec![out.lyapunov_dot],
                rate: lam_v,
            },
        ]
    }

    fn lyapunov(out: &Self::Out) -> (f64, f64) {
        (out.lyapunov_dot, out.lyapunov_dot_formula)
    }

    fn wrapper(&self, x: &Self::State, jet: &JetL) -> Self::Out {
        use slung_runtime::load as w;
        let controller = w::Controller::new(w::Params {
            observer: slung_runtime::Observer::OFF,
            g: self.g,
            m: self.m,
            m_l: self.m_l,
            rope_length: self.rope_length,
            k_r: self.k_r,
            w_r: self.w_r,
            k_w: self.k_w,
            w_w: self.w_w,
            law: self.law.try_into().expect("a set the derivations define"),
        })
        .expect("valid params");
        let state = w::State {
            p_l: Vector3::from(x.p_l),
            v_l: Vector3::from(x.v_l),
            r_l: Vector3::from(x.r_l),
            omega_l: Vector3::from(x.omega_l),
        };
        let reference = w::Reference {
            jet: jet.map(Vector3::from),
        };
        controller.evaluate_verification(&state, &slung_runtime::Estimates::ZERO, &reference)
    }

    fn hand(&self, x: &Self::State, jet: &JetL, out: &Self::Out) -> Vec<HandPair> {
        let params = LoadParams {
            g: self.g,
            m: self.m,
            m_l: self.m_l,
            rope_len: self.rope_length,
            k_r: self.k_r,
            w_r: self.w_r,
            k_w: self.k_w,
            w_w: self.w_w,
            law: self.law,
        };
        let hx = LoadState {
            p_l: Vector3::from(x.p_l),
            v_l: Vector3::from(x.v_l),
            r_l: Vector3::from(x.r_l),
            omega_l: Vector3::from(x.omega_l),
        };
        let h = hand::load::evaluate(&params, &hx, &hand_reference(jet));
        let o = out;
        let v = |a: &Vector3<f64>| a.as_slice().to_vec();
        vec![
            ("U_l", o.force_l.to_vec(), v(&h.u_l)),
            ("T_l", vec![o.tension], vec![h.t_l]),
            ("r*", o.r_star.to_vec(), v(&h.r_star)),
            ("dU_l", o.force_l_dot.to_vec(), v(&h.du_l)),
            ("ddU_l", o.force_l_ddot.to_vec(), v(&h.ddu_l)),
            ("dr*", o.r_star_dot.to_vec(), v(&h.dr_star)),
            ("ddr*", o.r_star_ddot.to_vec(), v(&h.ddr_star)),
            ("omega*", o.omega_star.to_vec(), v(&h.omega_star)),
            ("domega*", o.omega_star_dot.to_vec(), v(&h.domega_star)),
            ("tau", o.tau.to_vec(), v(&h.tau)),
            ("U (vehicle)", o.vehicle_force.to_vec(), v(&h.u)),
            ("V", vec![o.lyapunov], vec![h.v]),
            ("dV", vec![o.lyapunov_dot], vec![h.dv]),
            (
                "dV formula",
                vec![o.lyapunov_dot_formula],
                vec![h.dv_formula],
            ),
        ]
    }
}

// ---------------------------------------------------------------------------------------------
// Finite differences
// ---------------------------------------------------------------------------------------------

/// The arguments of the piecewise shaping functions at (e_p, e_v), each with its breakpoints:
/// σ(e_p,i) (thesis, c3: ±½, ±3/2), Ω(e_v,i) and Ψ (every bounded set: ±1, ±2), ρ(Ω(e_v,i) +
/// σ(e_p,i)) (thesis, c3: ±½, ±3/2). The smooth σ = ρ have none; the linear law none at all.
fn shaping_arguments(law: PositionLaw, e_p: &[f64], e_v: &[f64]) -> Vec<(f64, &'static [f64])> {
    let PositionLaw::Bounded { shaping, .. } = law else {
        return Vec::new();
    };
    let mut args = Vec::new();
    for (&p, &v) in e_p.iter().zip(e_v) {
        args.push((v, &OMEGA_BREAKS[..]));
        if shaping != Shaping::Smooth {
            args.push((p, &SIGMA_BREAKS[..]));
            let s = shaping.omega(v).value + shaping.sigma(p).value;
            args.push((s, &SIGMA_BREAKS[..]));
        }
    }
    args
}

/// The largest step ≤ h0 for which no shaping argument crosses (or touches) a breakpoint
/// between x − h f and x + h f, or `None` if that is below h0·1e-4 (the state then sits within
/// ~1e-4 of its own motion per step from a breakpoint, and the difference would be mostly
/// rounding). A central difference that straddles a breakpoint would compare a one-sided
/// derivative with the average of the two sides: thesis σ‴ jumps there (ERRATA 5), so Ü_l,
/// ω̇*_l, τ jump, and the second derivative of every other quantity does.
fn step_for<C: Chain>(c: &C, x: &C::State, jet: &C::Jet, out: &C::Out, h0: f64) -> Option<f64> {
    let law = c.law();
    if matches!(law, PositionLaw::Linear { .. }) {
        return Some(h0);
    }
    let at = |h: f64| {
        let (e_p, e_v) = if h == 0.0 {
            C::errors(x, jet)
        } else {
            C::errors(&c.flow(x, out, h), &C::shift(jet, h))
        };
        shaping_arguments(law, &e_p, &e_v)
    };
    let centre = at(0.0);
    let mut h = h0;
    while h >= h0 * 1e-4 {
        let (plus, minus) = (at(h), at(-h));
        let mut shrink = 1.0_f64;
        for ((&(a0, breaks), &(ap, _)), &(am, _)) in centre.iter().zip(&plus).zip(&minus) {
            for &b in breaks {
                let side = (a0 - b).signum();
                let straddles = a0 == b || (ap - b).signum() != side || (am - b).signum() != side;
                if straddles {
                    let moved = (ap - a0).abs().max((am - a0).abs());
                    shrink = shrink.min(0.25 * (a0 - b).abs() / moved);
                }
            }
        }
        if shrink == 1.0 {
            return Some(h);
        }
        h *= shrink;
    }
    None
}

/// min over the components with |e_v,i| > 1 of |Ω(e_v,i) + σ(e_p,i)| (∞ if none).
fn corner_distance(law: PositionLaw, e_p: &[f64], e_v: &[f64]) -> f64 {
    let PositionLaw::Bounded { shaping, .. } = law else {
        return f64::INFINITY;
    };
    e_p.iter()
        .zip(e_v)
        .filter(|(_, v)| v.abs() > 1.0)
        .map(|(&p, &v)| (shaping.omega(v).value + shaping.sigma(p).value).abs())
        .fold(f64::INFINITY, f64::min)
}

/// The fastest rate (1/s) at which the flow moves an argument of the shaping functions across
/// their features (of size ~1): e_p,i (σ) moves at e_v,i, e_v,i (Ω, Ψ) at ė_v,i, and
/// s_i = Ω(e_v,i) + σ(e_p,i) (ρ) at Ω′ė_v,i + σ′e_v,i. Near the ERRATA-4 corner (|e_v,i| > 1, Ω + σ small)
/// Ψ − 1 = −(Ω(e_v) − e_v)/(Ω(e_v) + σ(e_p)): its derivatives scale with powers of 1/(Ω + σ), so
/// its features have the size |Ω + σ|, and the rate is |d(Ω + σ)/dt|/|Ω + σ|.
fn argument_rate(law: PositionLaw, e_p: &[f64], e_v: &[f64], de_v: &[f64]) -> f64 {
    let mut rate = amax(e_v).max(amax(de_v));
    let PositionLaw::Bounded { shaping, .. } = law else {
        return rate;
    };
    for ((&p, &v), &dv) in e_p.iter().zip(e_v).zip(de_v) {
        let (sigma, omega) = (shaping.sigma(p), shaping.omega(v));
        let ds = (omega.d1 * dv).abs() + (sigma.d1 * v).abs();
        rate = rate.max(ds);
        if v.abs() > 1.0 {
            rate = rate.max(ds / (omega.value + sigma.value).abs());
        }
    }
    rate
}

/// The error of a central difference (F₊ − F₋)/2h against the analytic derivative a:
/// max |fd − a| / max(1, |a|, ρ/FD_TOL), where ρ = FD_ROUNDING_ULPS · ε · max|F±| / h bounds
/// what rounding alone makes the difference wrong by (F itself is evaluated to a few ulps, and
/// the difference divides that by h; measured, the pure rounding error stays below ~4 ε|F|/h).
/// With ρ/FD_TOL in the scale the check reads |fd − a| ≤ FD_TOL·max(1, |a|) or |fd − a| ≤ ρ.
/// The second form only takes over where the plain relative check is unattainable with any h:
/// where F is many orders of magnitude larger than its rate of change times its time scale.
/// That is V of the quadcopters at large |e_v| with small w, where the attitude turns at
/// ω ∝ ‖U‖/w · ∂V/∂e_v ≈ 1e6–1e7 rad/s: e.g. |e_v| = 19, w = 0.30, V ≈ 5e5, V̇ ≈ −1.6e5: the step
/// must be ~1e-10 s for the truncation error, and then ε|V|/h ≈ 1.3, so the difference is off
/// by ~2.5 (1.5e-5 relative) from rounding alone. The plain relative error (`plain`) is printed
/// too, with how often ρ took over (`rounding-limited`).
struct FdErr {
    scaled: f64,
    plain: f64,
    rounding_limited: bool,
}

/// (F₊ − F₋)/2h.
fn central((plus, minus): &(Vec<f64>, Vec<f64>), h: f64) -> Vec<f64> {
    plus.iter()
        .zip(minus)
        .map(|(p, q)| (p - q) / (2.0 * h))
        .collect()
}

fn sub_vec(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

/// What rounding alone can make a central difference wrong by (see [`fd_error`]).
fn rounding_floor((plus, minus): &(Vec<f64>, Vec<f64>), h: f64) -> f64 {
    FD_ROUNDING_ULPS * f64::EPSILON * nan_max(amax(plus), amax(minus)) / h
}

fn fd_error(plus: &[f64], minus: &[f64], h: f64, analytic: &[f64]) -> FdErr {
    let pair = (plus.to_vec(), minus.to_vec());
    let fd = central(&pair, h);
    // max(1, |a|) and, where rounding takes over, ρ/FD_TOL (NaN if anything is NaN).
    let base = nan_max(1.0, amax(analytic));
    let floor = nan_max(1.0, rounding_floor(&pair, h) / FD_TOL);
    FdErr {
        scaled: rel_err_slice(&fd, analytic, floor),
        plain: rel_err_slice(&fd, analytic, 1.0),
        rounding_limited: floor > base,
    }
}

// ---------------------------------------------------------------------------------------------
// Statistics
// ---------------------------------------------------------------------------------------------

/// Worst error of one check over the samples (a [`MaxErr`]), with the worst plain relative error
/// beside it (see [`FdErr`]), how often the rounding floor took over and how many samples were
/// skipped.
struct Stat {
    err: MaxErr,
    worst_plain: f64,
    rounding_limited: usize,
    skipped: usize,
}

impl Stat {
    fn new(name: impl Into<String>, tol: f64) -> Self {
        Stat {
            err: MaxErr::new(name, tol),
            worst_plain: 0.0,
            rounding_limited: 0,
            skipped: 0,
        }
    }
    /// A check that may see no sample (the corner states need not occur).
    fn allow_empty(self) -> Self {
        Stat {
            err: self.err.allow_empty(),
            ..self
        }
    }
    fn add(&mut self, err: f64, plain: f64, at: impl FnOnce() -> String) {
        self.err.add(err, at);
        self.worst_plain = nan_max(self.worst_plain, plain);
    }
    fn line(&self) -> String {
        let mut s = format!("  {}", self.err.summary());
        if self.worst_plain != self.err.worst() {
            s += &format!(", plain {:9.2e}", self.worst_plain);
        }
        if self.rounding_limited > 0 {
            s += &format!(", rounding-limited {}", self.rounding_limited);
        }
        if self.skipped > 0 {
            s += &format!(", skipped {}", self.skipped);
        }
        s
    }
}

// ---------------------------------------------------------------------------------------------
// The runner
// ---------------------------------------------------------------------------------------------

fn run<C: Chain>(law_index: usize, seed: u64) {
    let mut rng = Rng::new(seed);
    let title = format!("{} {}", C::NAME, LAW_NAMES[law_index]);
    let mut fd: Vec<Stat> = C::FD_NAMES
        .iter()
        .map(|n| Stat::new(format!("FD {n}"), FD_TOL))
        .collect();
    let mut lyap = Stat::new("dV = dV formula", LYAPUNOV_TOL);
    let mut hand_stats: Vec<Stat> = Vec::new();
    let mut wrapper = Stat::new("wrapper = generated", 0.0);
    // The ERRATA-4 corner on lines of its own (see HAND_CORNER).
    let mut fd_corner = Stat::new("FD, corner states", FD_TOL).allow_empty();
    let mut hand_corner = Stat::new("hand, corner states", HAND_TOL).allow_empty();
    let mut kinds = [0usize; 4];
    let mut samples = 0;
    while fd.iter().map(|s| s.err.count()).min().unwrap() < SAMPLES || samples < SAMPLES {
        assert!(
            samples < 2 * SAMPLES,
            "{title}: too many finite differences skipped"
        );
        samples += 1;
        let law = random_law(&mut rng, law_index);
        let (c, x, jet, kind, out) = sample::<C>(&mut rng, law);
        kinds[kind as usize] += 1;
        let corner = {
            let (e_p, e_v) = C::errors(&x, &jet);
            corner_distance(law, &e_p, &e_v)
        };
        let at = || format!("corner {corner:e} {kind:?} {c:?} state {x:?} jet {jet:?}");

        // 1. Finite differences along the closed loop.
        let mut fd_worst_here = (0.0_f64, 0.0_f64, String::new());
        for (stat, pair) in fd.iter_mut().zip(c.fd_pairs(&x, &jet, &out)) {
            let h0 = FD_SPEED / pair.rate;
            let Some(mut h) = step_for(&c, &x, &jet, &out, h0) else {
                stat.skipped += 1;
                continue;
            };
            let at_step = |h: f64| {
                let plus = c.eval(&c.flow(&x, &out, h), &C::shift(&jet, h));
                let minus = c.eval(&c.flow(&x, &out, -h), &C::shift(&jet, -h));
                ((pair.value)(&plus), (pair.value)(&minus))
            };
            // Halve the step while the truncation error of the central difference, estimated
            // from the differences at h and h/2 (Richardson: D(h) − D(h/2) ≈ ¾Ch², the error of
            // D(h/2) ≈ ¼Ch²), is above FD_TOL/1000 and still decreasing (once it grows, rounding
            // dominates: keep the previous step). The estimate uses no analytic value.
            let mut coarse = at_step(h);
            let mut fine = at_step(h / 2.0);
            let mut previous = f64::INFINITY;
            for _ in 0..FD_MAX_HALVINGS {
                let d_fine = central(&fine, h / 2.0);
                let estimate = amax(&sub_vec(&central(&coarse, h), &d_fine)) / 3.0;
                if estimate <= 1e-3 * FD_TOL * 1f64.max(amax(&d_fine)) {
                    break;
                }
                if estimate >= previous {
                    fine = coarse;
                    h *= 2.0;
                    break;
                }
                previous = estimate;
                h /= 2.0;
                coarse = fine;
                fine = at_step(h / 2.0);
            }
            let h = h / 2.0;
            let (fp, fm) = fine;
            let e = fd_error(&fp, &fm, h, &pair.analytic);
            if e.rounding_limited {
                stat.rounding_limited += 1;
            }
            let describe = || {
                format!(
                    "h = {h:e} (h0 = {h0:e}): analytic {:?}, FD {:?}; {}",
                    pair.analytic,
                    central(&(fp.clone(), fm.clone()), h),
                    at()
                )
            };
            if corner < HAND_CORNER && worse(e.scaled, fd_worst_here.0) {
                fd_worst_here = (e.scaled, e.plain, describe());
            }
            stat.add(e.scaled, e.plain, describe);
        }
        if corner < HAND_CORNER {
            let (scaled, plain, where_) = fd_worst_here;
            fd_corner.add(scaled, plain, || where_);
        }

        // 2. The Lyapunov identity.
        let (dv, dv_formula) = C::lyapunov(&out);
        let e = rel_err(dv, dv_formula, 1.0);
        lyap.add(e, e, || {
            format!("dV {dv:e}, formula {dv_formula:e}; {}", at())
        });

        // The typed wrapper passes the same numbers to the same generated function.
        let through_wrapper = c.wrapper(&x, &jet);
        let differs = if through_wrapper == out { 0.0 } else { 1.0 };
        wrapper.add(differs, differs, || {
            format!("wrapper {through_wrapper:?}, direct {out:?}; {}", at())
        });

        // 3. The hand-written implementation.
        let pairs = c.hand(&x, &jet, &out);
        if hand_stats.is_empty() {
            hand_stats = pairs
                .iter()
                .map(|(n, _, _)| Stat::new(format!("hand {n}"), HAND_TOL))
                .collect();
        }
        let mut hand_worst_here = (0.0_f64, String::new());
        for (stat, (name, generated, by_hand)) in hand_stats.iter_mut().zip(&pairs) {
            let e = rel_err_slice(generated, by_hand, 1.0);
            let describe = || {
                format!(
                    "{name}: generated {generated:?}, hand {by_hand:?}; {}",
                    at()
                )
            };
            if corner < HAND_CORNER && worse(e, hand_worst_here.0) {
                hand_worst_here = (e, describe());
            }
            stat.add(e, e, describe);
        }
        if corner < HAND_CORNER {
            let (e, where_) = hand_worst_here;
            hand_corner.add(e, e, || where_);
        }
    }

    let mut report = format!(
        "{title}: {samples} states (large {}, small {}, tiny {}, near breakpoints {})\n",
        kinds[Kind::Large as usize],
        kinds[Kind::Small as usize],
        kinds[Kind::Tiny as usize],
        kinds[Kind::Breakpoint as usize]
    );
    let all: Vec<&Stat> = fd
        .iter()
        .chain([&lyap, &wrapper])
        .chain(&hand_stats)
        .chain([&fd_corner, &hand_corner])
        .collect();
    for s in &all {
        report += &s.line();
        report.push('\n');
    }
    println!("{report}");
    assert_all(
        all.iter()
            .map(|s| s.err.result().map_err(|e| format!("{title}: {e}"))),
    );
}

macro_rules! combination {
    ($name:ident, $chain:ty, $law:expr, $seed:expr) => {
        #[test]
        fn $name() {
            run::<$chain>($law, $seed);
        }
    };
}

combination!(quad2d_linear, Quad2d, 0, 201);
combination!(quad2d_bounded_thesis, Quad2d, 1, 202);
combination!(quad2d_bounded_smooth, Quad2d, 2, 203);
combination!(quad2d_bounded_c3, Quad2d, 3, 204);
combination!(quad3d_linear, Quad3d, 0, 301);
combination!(quad3d_bounded_thesis, Quad3d, 1, 302);
combination!(quad3d_bounded_smooth, Quad3d, 2, 303);
combination!(quad3d_bounded_c3, Quad3d, 3, 304);
combination!(load_linear, Load, 0, 401);
combination!(load_bounded_thesis, Load, 1, 402);
combination!(load_bounded_smooth, Load, 2, 403);
combination!(load_bounded_c3, Load, 3, 404);

/// The jet shift used by the finite differences keeps the top entry fixed.
#[test]
fn jet_shift_keeps_the_top_entry() {
    let jet = [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0]];
    let s = shift_jet(&jet, 0.5);
    assert_eq!(s, [[2.5, 4.0], [5.5, 7.0], [8.5, 10.0], [7.0, 8.0]]);
}
