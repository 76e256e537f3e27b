//! A reference through timed waypoints pᵢ at tᵢ (i = 0 … N): at rest at both ends and held
//! there (p* = p₀ before t₀, p_N after t_N), p*, …, p*⁽⁶⁾ continuous at every knot, every
//! waypoint hit. Two shapes ([`WaypointOptions`]):
//! - at rest at every waypoint (the default): each segment the C⁶ smoothstep from pᵢ to pᵢ₊₁,
//!   so p* runs along the straight legs;
//! - passing through: among the piecewise polynomials of degree 13 with p … p⁽⁶⁾ continuous,
//!   through the waypoints and at rest at the ends, the one that minimizes
//!   J = ∫ ‖p*⁽ʳ⁾(t)‖² dt over [t₀, t_N], r ∈ 4 … 7 (snap … the seventh derivative).
//!
//! Passing through, per axis (the axes decouple): each segment's polynomial is the Hermite
//! interpolant of p, ṗ, …, p⁽⁶⁾ at its two ends (14 values), so the jet is continuous by
//! construction; the unknowns are ṗ … p⁽⁶⁾ at the N − 1 interior knots. With segment i's data
//! dᵢ (its 14 end values in normalized time), its cost is Tᵢ^{1−2r} dᵢᵀ Q_r dᵢ, Q_r = M⁻ᵀ G_r M⁻¹
//! the Gram matrix of the r-th derivatives of the 14 Hermite basis polynomials (G_r that of the
//! monomials, in closed form; M the Hermite conditions). J is then a quadratic in the unknowns
//! coupling only neighbouring knots: its stationarity is a block-tridiagonal system of 6×6
//! blocks, solved by block elimination in O(N) (three right-hand sides, one per axis). The
//! Hessian is positive definite (a variation of zero cost has δ⁽ʳ⁾ ≡ 0: degree < r on each
//! segment and C^{r−1} across the knots, so one polynomial, zero and at rest at t₀, so zero),
//! the elimination needs no pivoting across blocks, and J, strictly convex, has its minimum
//! where it is stationary. For r = 7 the class holds the minimizer over all functions
//! (p⁽¹⁴⁾ = 0 between knots, the natural conditions make it C¹² at the interior knots and
//! p⁽¹³⁾ jumps there); for r < 7 that one would be of degree 2r − 1 between knots, and p* is the
//! minimizer within the degree-13 C⁶ class.
//!
//! Conditioning: every segment is stored in its normalized time τ = (t − tᵢ)/Tᵢ ∈ [0, 1],
//! Tᵢ = tᵢ₊₁ − tᵢ, as q(u) = Σₖ cₖ uᵏ in the centred u = τ − ½ ∈ [−½, ½] (monomials in t over
//! seconds-long segments, or in τ about one end, would have large alternating coefficients),
//! relative to pᵢ; p*⁽ʲ⁾(t) = q⁽ʲ⁾(u)/Tᵢʲ by Horner. The unknowns are scaled to
//! hₖʲ p⁽ʲ⁾(t_k)/j! with hₖ the geometric mean of the two durations at knot k, the equations
//! divided by hₖ^{1−2r} and then equilibrated. After the solve, every knot's position is
//! checked (to 1e-9 of the path's extent) and every derivative bound of the jet must be finite.
//!
//! Timing from a speed limit ([`Waypoints::with_speed_limit_and`]): durations from the leg
//! lengths dᵢ (at rest at the waypoints each leg's fastest smoothstep within v_max and a_max;
//! passing through by a [`TimeAllocation`]), then all scaled by one factor so that the top
//! speed is v_max, or the top acceleration a_max where that needs more time. Scaling every
//! duration by α maps p* to p*(t₀ + (t − t₀)/α) exactly (the normalized polynomials do not
//! change), so the speeds scale by 1/α and the accelerations by 1/α²: one measurement, one
//! scaling. The shape depends on the durations only through their ratios.
//!
//! The defaults, from `cargo run -p slung-sim --release --example waypoint_study` (v_max =
//! 1 m/s, a_max = 1 m/s²; the box of the closed-loop test, 1.5 m legs and 90° turns; 20 random
//! paths of 8 waypoints, legs 0.3–4 m, turns 30–170°, climbs ≤ 35°): dev, the largest distance
//! from the polyline ([`Waypoints::max_deviation`]); rel, the median over the random paths of
//! each one's largest deviation over the shortest adjacent leg; T, the total time under both
//! limits (at v_max alone in brackets); d the leg lengths.
//!
//! | shape, durations          | box dev | box T          | random: worst dev | rel  | ΣT               |
//! |---------------------------|---------|----------------|-------------------|------|------------------|
//! | at rest at every waypoint | 0       | 22.4 s (21.9)  | 0                 | 0    | 712 s (647)      |
//! | r = 4, Tᵢ ∝ √dᵢ           | 0.80 m  | 16.2 s         | 1.6 m             | 1.5  | 602 s            |
//! | r = 4, ∝ dᵢ               | 1.02 m  | 18.5 s         | 18 m              | 3.9  | 1242 s           |
//! | r = 4, trapezoid          | 0.82 m  | 16.5 s         | 2.0 m             | 1.7  | 610 s            |
//! | r = 5, √dᵢ                | 1.09 m  | 20.8 s         | 2.9 m             | 2.2  | 770 s            |
//! | r = 7, √dᵢ                | 2.10 m  | 38.5 s         | 19 m              | 7.5  | 2343 s           |
//! | r = 7, ∝ dᵢ (before)      | 3.23 m  | 58.2 s         | 7125 m            | 42   | 128048 s         |
//!
//! Passing through, every order and allocation swings wide of the corners: at best (snap,
//! √dᵢ) 0.8 m on the box's 1.5 m legs and a median 1.5 times the shortest adjacent leg on the
//! random paths. The box's legs are nearly equal, so no allocation from the lengths changes it
//! there (intermediate waypoints do); rescaling each segment's duration by its own top speed
//! and solving again diverges (3 rounds fail for 2 of the 21 paths at r = 4, all 21 at r = 7).
//! At rest at every waypoint nothing swings and the time is within 8 % (v_max alone) or 18 %
//! (both limits) of the fastest pass-through: that is the default. Passing through, the
//! defaults are the best of the figures: r = 4 and Tᵢ ∝ √dᵢ.
//!
//! CSV form ([`Waypoints::from_csv_reader`], [`Waypoints::from_csv_path`]): rows `t, x, y, z`,
//! an optional header line `t,x,y,z`, lines starting with `#` are comments.

use crate::trajectory::{Jet, Trajectory, JET_LEN};
use nalgebra::{Const, SMatrix, SVector, Vector3, LU};
use std::io::Read;
use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use thiserror::Error;

/// Derivatives fixed at each end of a segment by the Hermite data: p … p⁽⁶⁾, the jet.
const HALF: usize = JET_LEN;
/// Coefficients of a segment polynomial: degree 2·7 − 1 = 13.
const NCOEF: usize = 2 * HALF;
/// Unknowns per interior knot and axis: ṗ … p⁽⁶⁾.
const FREE: usize = HALF - 1;
/// Highest derivative of a segment polynomial that is not identically zero.
pub const DEGREE: usize = NCOEF - 1;
/// The derivatives r the cost ∫‖p*⁽ʳ⁾‖² may minimize: snap (4) … p⁽⁷⁾.
pub const COST_ORDERS: RangeInclusive<usize> = 4..=7;

/// Relative tolerance of the knot positions after the solve (of the path's extent).
const POSITION_TOLERANCE: f64 = 1e-9;
/// Samples per segment of the search for the largest ‖p*⁽ᵏ⁾‖ ([`Waypoints::peak`]); each local
/// maximum among them is then refined by golden-section search.
const PEAK_SAMPLES: usize = 128;
const GOLDEN_ITERATIONS: usize = 60;

/// What is wrong with a set of waypoints.
#[derive(Debug, Error)]
pub enum WaypointError {
    #[error("a reference through waypoints needs at least 2 waypoints, got {count}")]
    TooFew { count: usize },
    #[error("waypoint {index}: {coordinate} = {value} is not finite")]
    NonFinite {
        index: usize,
        /// `t`, `x`, `y` or `z`.
        coordinate: &'static str,
        value: f64,
    },
    #[error("waypoint {index}: t = {t} is not after the previous waypoint's t = {previous}")]
    TimesNotIncreasing { index: usize, t: f64, previous: f64 },
    #[error(
        "waypoint {index} is the same point as waypoint {}: a leg of zero length gets no \
         duration from a speed limit",
        index - 1
    )]
    RepeatedPoint { index: usize },
    #[error("speed limit v_max = {value} must be finite and > 0")]
    SpeedLimit { value: f64 },
    #[error("start time {value} is not finite")]
    StartTime { value: f64 },
    #[error(
        "cost order {value} is not one of 4 (snap) … 7: the cost ∫‖p*⁽ʳ⁾‖² needs r in 4 ..= 7"
    )]
    CostOrder { value: usize },
    #[error("acceleration limit a_max = {value} must be finite and > 0")]
    AccelerationLimit { value: f64 },
    #[error("the trapezoidal time allocation needs an acceleration limit a_max")]
    TrapezoidWithoutAcceleration,
    /// The interpolation is out of floating-point reach for these times (durations of wildly
    /// different lengths, or so short that the derivatives overflow).
    #[error("the interpolation through the waypoints failed at waypoint {index}: {reason}")]
    Solve { index: usize, reason: String },
    /// A CSV line that is not a row `t, x, y, z` (1-based line number).
    #[error("line {line}: {message}")]
    Csv { line: u64, message: String },
    /// A CSV row whose waypoint is wrong (1-based line number).
    #[error("line {line}: {source}")]
    Line {
        line: u64,
        #[source]
        source: Box<WaypointError>,
    },
    #[error("reading the waypoints: {source}")]
    Read {
        #[source]
        source: std::io::Error,
    },
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// How a reference through waypoints is shaped and, from a speed limit, timed. Serde-free:
/// the configuration layers map their keys to it. The default: at rest at every waypoint,
/// each leg timed by its own limits (the module documentation has the figures it was chosen
/// by).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaypointOptions {
    /// At rest at every waypoint (ṗ* … p*⁽⁶⁾ = 0 there): straight legs, each the C⁶ smoothstep
    /// from one waypoint to the next, timed from a speed limit as the fastest within v_max and
    /// a_max. Otherwise p* passes through the waypoints minimizing ∫‖p*⁽ʳ⁾‖², r =
    /// [`cost_order`](Self::cost_order), timed by [`allocation`](Self::allocation).
    pub stop_at_waypoints: bool,
    /// r of the cost ∫‖p*⁽ʳ⁾‖² when passing through, in [`COST_ORDERS`] (4: snap … 7). Every
    /// order keeps the degree-13 segments and p*, …, p*⁽⁶⁾ continuous at every knot.
    pub cost_order: usize,
    /// How [`Waypoints::with_speed_limit_and`] chooses the durations when passing through,
    /// before its one scaling.
    pub allocation: TimeAllocation,
    /// An acceleration limit: max ‖p̈*‖ ≤ a_max from [`Waypoints::with_speed_limit_and`]
    /// (where it needs more time than v_max), and the trapezoid's of
    /// [`TimeAllocation::Trapezoid`]. Finite and > 0.
    pub a_max: Option<f64>,
}

impl Default for WaypointOptions {
    fn default() -> Self {
        WaypointOptions {
            stop_at_waypoints: true,
            cost_order: 4,
            allocation: TimeAllocation::SquareRoot,
            a_max: None,
        }
    }
}

impl WaypointOptions {
    /// The options' own errors: the cost order out of [`COST_ORDERS`], a_max not finite > 0,
    /// a trapezoid without a_max (whether or not they would be used).
    pub fn check(&self) -> Result<(), WaypointError> {
        if !COST_ORDERS.contains(&self.cost_order) {
            return Err(WaypointError::CostOrder {
                value: self.cost_order,
            });
        }
        if let Some(value) = self.a_max {
            if !(value.is_finite() && value > 0.0) {
                return Err(WaypointError::AccelerationLimit { value });
            }
        }
        if self.allocation == TimeAllocation::Trapezoid && self.a_max.is_none() {
            return Err(WaypointError::TrapezoidWithoutAcceleration);
        }
        Ok(())
    }

    /// The durations of legs of lengths dᵢ before the one scaling: with rest at the waypoints
    /// each leg's own fastest, max(ŝ′ dᵢ/v_max, √(ŝ″ dᵢ/a_max)) with ŝ′, ŝ″ the largest speed
    /// and acceleration of the unit smoothstep over 1 s; passing through, the allocation's.
    fn durations(&self, lengths: &[f64], v_max: f64) -> Result<Vec<f64>, WaypointError> {
        let a_max = self.a_max;
        if self.stop_at_waypoints {
            let (speed, acceleration) = unit_smoothstep_peaks()?;
            return Ok(lengths
                .iter()
                .map(|&d| {
                    let at_v = speed * d / v_max;
                    a_max.map_or(at_v, |a| at_v.max((acceleration * d / a).sqrt()))
                })
                .collect());
        }
        let duration = |d: f64| match (self.allocation, a_max) {
            (TimeAllocation::Distance, _) => d / v_max,
            (TimeAllocation::SquareRoot, _) => d.sqrt() / v_max,
            (TimeAllocation::Trapezoid, Some(a)) if d >= v_max * v_max / a => d / v_max + v_max / a,
            (TimeAllocation::Trapezoid, Some(a)) => 2.0 * (d / a).sqrt(),
            // Refused by `check`.
            (TimeAllocation::Trapezoid, None) => d / v_max,
        };
        Ok(lengths.iter().map(|&d| duration(d)).collect())
    }
}

/// The largest speed and acceleration of the C⁶ smoothstep from 0 to 1 m over 1 s (ŝ′ =
/// 12012/4096 = 2.93 m/s; ŝ″ = 144144 x (¼ − x²)⁵ at x² = 1/44, x = τ − ½: 13.18 m/s²), by
/// [`Waypoints::peak`] as the final scaling measures them.
fn unit_smoothstep_peaks() -> Result<(f64, f64), WaypointError> {
    static PEAKS: OnceLock<Option<(f64, f64)>> = OnceLock::new();
    let peaks = PEAKS.get_or_init(|| {
        let options = WaypointOptions {
            stop_at_waypoints: true,
            ..WaypointOptions::default()
        };
        let unit = [Vector3::zeros(), Vector3::x()];
        let w = Waypoints::solve(vec![0.0, 1.0], unit.to_vec(), &options).ok()?;
        Some((w.peak(0, 1)?.1, w.peak(0, 2)?.1))
    });
    peaks.ok_or_else(|| solve_failed(1, "the unit smoothstep"))
}

/// The durations of the legs (of lengths dᵢ) when passing through the waypoints, before
/// [`Waypoints::with_speed_limit_and`] scales them all by one factor: only their ratios shape
/// the path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeAllocation {
    /// Tᵢ = dᵢ/v_max.
    Distance,
    /// Tᵢ = √(dᵢ · 1 m)/v_max.
    SquareRoot,
    /// The time of a trapezoidal speed profile at rest at both ends with v_max and a_max:
    /// dᵢ/v_max + v_max/a_max for dᵢ ≥ v_max²/a_max, else 2√(dᵢ/a_max).
    Trapezoid,
}

impl WaypointError {
    /// The waypoint the error is about, if any.
    fn index(&self) -> Option<usize> {
        match self {
            WaypointError::NonFinite { index, .. }
            | WaypointError::TimesNotIncreasing { index, .. }
            | WaypointError::RepeatedPoint { index }
            | WaypointError::Solve { index, .. } => Some(*index),
            _ => None,
        }
    }
}

/// n!/(n − j)!, the factor of the j-th derivative of xⁿ (0 for j > n).
const fn falling(n: usize, j: usize) -> f64 {
    if j > n {
        return 0.0;
    }
    let mut r = 1.0;
    let mut m = 0;
    while m < j {
        r *= (n - m) as f64;
        m += 1;
    }
    r
}

/// FALLING[k][j] = k!/(k − j)!.
const FALLING: [[f64; NCOEF]; NCOEF] = {
    let mut t = [[0.0; NCOEF]; NCOEF];
    let mut k = 0;
    while k < NCOEF {
        let mut j = 0;
        while j < NCOEF {
            t[k][j] = falling(k, j);
            j += 1;
        }
        k += 1;
    }
    t
};

/// FACTORIAL[j] = j!.
const FACTORIAL: [f64; NCOEF] = {
    let mut t = [1.0; NCOEF];
    let mut j = 1;
    while j < NCOEF {
        t[j] = t[j - 1] * j as f64;
        j += 1;
    }
    t
};

/// The ends of a segment in the centred variable u: −½ (start), +½ (end).
const ENDS: [f64; 2] = [-0.5, 0.5];

type Square = SMatrix<f64, NCOEF, NCOEF>;
type Block = SMatrix<f64, FREE, FREE>;
/// A column per axis.
type Rhs = SMatrix<f64, FREE, 3>;
type Data = SMatrix<f64, NCOEF, 3>;
/// The scale hₖ and the scaled derivatives y of an interior knot ([`knot_derivatives`]).
type Knot = Option<(f64, Rhs)>;

/// The Hermite interpolant of degree 13 on u ∈ [−½, ½] in Taylor-scaled form: the data
/// d = (q(−½), q′(−½), …, q⁽⁶⁾(−½)/6!, q(½), …, q⁽⁶⁾(½)/6!) (row r = 7s + j holds q⁽ʲ⁾/j! at
/// end s) determine the coefficients c by M c = d, M[7s + j][k] = C(k, j) u_sᵏ⁻ʲ.
struct Hermite {
    /// For the coefficients: its solutions reproduce the data to rounding, where the exact
    /// inverse's products are off by its cancellations (1e-11 of p⁽⁶⁾ measured).
    lu: LU<f64, Const<NCOEF>, Const<NCOEF>>,
    /// costs[r − 4] = M⁻ᵀ G_r M⁻¹, G_r[a][b] = ∫_{−½}^{½} (uᵃ)⁽ʳ⁾ (uᵇ)⁽ʳ⁾ du: the cost
    /// ∫ (q⁽ʳ⁾)² du = dᵀ costs[r − 4] d of the data d, for r ∈ [`COST_ORDERS`]. M⁻¹ is exact:
    /// its entries are multiples of 2⁻¹³ below 2¹⁴ in magnitude (the basis polynomials'
    /// coefficients), so the inverse from an LU rounded to the nearest multiple is exact, and
    /// M M⁻¹ = I holds exactly in floating point (checked). From the LU's inverse unrounded,
    /// the cancellations in the product (entries of M⁻¹ up to 1638, of G₇ up to 1.4e9, of Q₇
    /// up to 5.8e12) made the solved p⁽⁷⁾ … p⁽¹²⁾ continuity at r = 7 80 times worse (1.7e-7
    /// of the scale against 2.2e-9).
    costs: [Square; 4],
}

/// The denominator of M⁻¹'s entries.
const INVERSE_DENOMINATOR: f64 = 8192.0;

fn hermite() -> Option<&'static Hermite> {
    static HERMITE: OnceLock<Option<Hermite>> = OnceLock::new();
    HERMITE
        .get_or_init(|| {
            let taylor = |m: usize, u: f64, k: usize| {
                if k < m {
                    0.0
                } else {
                    FALLING[k][m] / FACTORIAL[m] * u.powi((k - m) as i32)
                }
            };
            let m = Square::from_fn(|r, k| taylor(r % HALF, ENDS[r / HALF], k));
            let inverse = m
                .try_inverse()?
                .map(|x| (x * INVERSE_DENOMINATOR).round() / INVERSE_DENOMINATOR);
            if m * inverse != Square::identity() {
                return None;
            }
            let costs = core::array::from_fn(|i| {
                let q = inverse.transpose() * gram(*COST_ORDERS.start() + i) * inverse;
                (q + q.transpose()) * 0.5
            });
            Some(Hermite { lu: m.lu(), costs })
        })
        .as_ref()
}

/// G[a][b] = ∫_{−½}^{½} (uᵃ)⁽ʳ⁾ (uᵇ)⁽ʳ⁾ du = a!/(a−r)! · b!/(b−r)! · ∫ uⁿ du, n = a + b − 2r,
/// the integral 2⁻ⁿ/(n + 1) for n even and 0 for n odd (the products of falling factorials are
/// integers below 2⁵³, so each entry is one rounding from exact).
fn gram(r: usize) -> Square {
    Square::from_fn(|a, b| {
        if a < r || b < r || (a + b) % 2 == 1 {
            return 0.0;
        }
        let n = a + b - 2 * r;
        FALLING[a][r] * FALLING[b][r] * 0.5f64.powi(n as i32) / (n + 1) as f64
    })
}

fn solve_failed(index: usize, reason: impl Into<String>) -> WaypointError {
    WaypointError::Solve {
        index,
        reason: reason.into(),
    }
}

/// A reference through timed waypoints, at rest at every waypoint or passing through them as
/// the minimizer of ∫‖p*⁽ʳ⁾‖² (see the module documentation for the mathematics). Before the
/// first waypoint's time it holds the first point, after the last the last one; p*, …, p*⁽⁶⁾
/// are continuous everywhere.
#[derive(Clone, Debug, PartialEq)]
pub struct Waypoints {
    times: Vec<f64>,
    points: Vec<Vector3<f64>>,
    /// Segment i: the coefficients of q(u) − pᵢ, u = τ − ½, τ = (t − tᵢ)/Tᵢ.
    coefficients: Vec<[Vector3<f64>; NCOEF]>,
}

impl Waypoints {
    /// The reference through `waypoints` = [(tᵢ, pᵢ)] with the default options
    /// ([`Waypoints::with_options`]).
    pub fn new(waypoints: &[(f64, Vector3<f64>)]) -> Result<Self, WaypointError> {
        Waypoints::with_options(waypoints, &WaypointOptions::default())
    }

    /// The reference through `waypoints` = [(tᵢ, pᵢ)] shaped by `options` (the cost order,
    /// or rest at every waypoint; the time allocation is not used, the times are given): at
    /// least 2 waypoints, times strictly increasing, everything finite, the options valid.
    pub fn with_options(
        waypoints: &[(f64, Vector3<f64>)],
        options: &WaypointOptions,
    ) -> Result<Self, WaypointError> {
        options.check()?;
        if waypoints.len() < 2 {
            return Err(WaypointError::TooFew {
                count: waypoints.len(),
            });
        }
        for (index, (t, p)) in waypoints.iter().enumerate() {
            check_finite(index, "t", *t)?;
            check_point(index, p)?;
            if index > 0 {
                let previous = waypoints[index - 1].0;
                if *t <= previous {
                    return Err(WaypointError::TimesNotIncreasing {
                        index,
                        t: *t,
                        previous,
                    });
                }
            }
        }
        let times: Vec<f64> = waypoints.iter().map(|w| w.0).collect();
        let points: Vec<Vector3<f64>> = waypoints.iter().map(|w| w.1).collect();
        Waypoints::solve(times, points, options)
    }

    /// The solve for checked waypoints and options.
    fn solve(
        times: Vec<f64>,
        points: Vec<Vector3<f64>>,
        options: &WaypointOptions,
    ) -> Result<Self, WaypointError> {
        let durations: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        if let Some(i) = durations.iter().position(|d| !(d.is_finite() && *d > 0.0)) {
            let reason = format!(
                "the duration from the previous waypoint is {}",
                durations[i]
            );
            return Err(solve_failed(i + 1, reason));
        }
        let hermite = hermite().ok_or_else(|| solve_failed(0, "inexact Hermite basis"))?;
        let knots = if options.stop_at_waypoints {
            vec![None; points.len()]
        } else {
            knot_derivatives(hermite, options.cost_order, &durations, &points)?
        };
        let mut coefficients = Vec::with_capacity(durations.len());
        for (i, &duration) in durations.iter().enumerate() {
            let data = Data::from_fn(|r, axis| {
                let (end, j) = (r / HALF, r % HALF);
                match (end, j) {
                    (0, 0) => 0.0,
                    (_, 0) => points[i + 1][axis] - points[i][axis],
                    _ => knots[i + end].map_or(0.0, |(h, y)| {
                        (duration / h).powi(j as i32) * y[(j - 1, axis)]
                    }),
                }
            });
            let c = hermite
                .lu
                .solve(&data)
                .ok_or_else(|| solve_failed(i + 1, "singular Hermite matrix"))?;
            coefficients.push(core::array::from_fn(|k| c.row(k).transpose()));
        }
        let w = Waypoints {
            times,
            points,
            coefficients,
        };
        w.check()?;
        Ok(w)
    }

    /// The reference through `points` from `start_time` on with the default options
    /// ([`Waypoints::with_speed_limit_and`]).
    ///
    /// Two consecutive equal points are refused ([`WaypointError::RepeatedPoint`]): a leg of
    /// zero length gets no duration from its length, and a loop away from the point and back
    /// would have no length to be timed by. A pause at p is not a repeated point either: it
    /// is one `Waypoints` ending at p at t_a and another starting there at t_b ≥ t_a, as
    /// a + b − p ([`Sum`](crate::trajectory::Sum) with b
    /// [`Offset`](crate::trajectory::Offset) by −p), which is a until t_a, p, then b (or
    /// [`WaypointOptions::stop_at_waypoints`], at rest at every waypoint for an instant).
    pub fn with_speed_limit(
        start_time: f64,
        points: &[Vector3<f64>],
        v_max: f64,
    ) -> Result<Self, WaypointError> {
        Waypoints::with_speed_limit_and(start_time, points, v_max, &WaypointOptions::default())
    }

    /// The reference through `points` from `start_time` on, shaped by `options`, with
    /// durations from the speed limit `v_max` (at rest at the waypoints each leg's fastest
    /// smoothstep within v_max and a_max; passing through by [`WaypointOptions::allocation`]),
    /// then all scaled by one factor so that the largest speed max ‖ṗ*‖ is v_max (to rounding),
    /// or, with [`WaypointOptions::a_max`], the largest acceleration max ‖p̈*‖ a_max where that
    /// needs more time.
    ///
    /// Scaling every duration by α maps the reference to p(t₀ + (t − t₀)/α) exactly (the
    /// normalized polynomials do not change), so the speeds scale by 1/α and the accelerations
    /// by 1/α²: one solve at the allocated durations, one measurement, one scaling.
    pub fn with_speed_limit_and(
        start_time: f64,
        points: &[Vector3<f64>],
        v_max: f64,
        options: &WaypointOptions,
    ) -> Result<Self, WaypointError> {
        options.check()?;
        if !start_time.is_finite() {
            return Err(WaypointError::StartTime { value: start_time });
        }
        if !(v_max.is_finite() && v_max > 0.0) {
            return Err(WaypointError::SpeedLimit { value: v_max });
        }
        if points.len() < 2 {
            return Err(WaypointError::TooFew {
                count: points.len(),
            });
        }
        for (index, p) in points.iter().enumerate() {
            check_point(index, p)?;
            if index > 0 && *p == points[index - 1] {
                return Err(WaypointError::RepeatedPoint { index });
            }
        }
        let solve = |durations: &[f64], scale: f64| {
            let mut t = start_time;
            let mut times = vec![t];
            for d in durations {
                t += scale * d;
                times.push(t);
            }
            Waypoints::solve(times, points.to_vec(), options)
        };
        let lengths: Vec<f64> = points.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
        let durations = options.durations(&lengths, v_max)?;
        let allocated = solve(&durations, 1.0)?;
        let mut scale = allocated.max_speed() / v_max;
        if let Some(a_max) = options.a_max {
            scale = scale.max((allocated.max_acceleration() / a_max).sqrt());
        }
        solve(&durations, scale)
    }

    /// Waypoints from CSV rows `t, x, y, z` (see [`Waypoints::from_csv_path`]).
    pub fn from_csv_reader(mut reader: impl Read) -> Result<Self, WaypointError> {
        let mut text = Vec::new();
        reader
            .read_to_end(&mut text)
            .map_err(|source| WaypointError::Read { source })?;
        Waypoints::from_csv_bytes(&text)
    }

    /// Waypoints from a CSV file of rows `t, x, y, z`: an optional header line `t,x,y,z`,
    /// lines starting with `#` are comments, empty lines are skipped, spaces around the
    /// fields are allowed; errors name the line.
    pub fn from_csv_path(path: impl AsRef<Path>) -> Result<Self, WaypointError> {
        let path = path.as_ref();
        let text = std::fs::read(path).map_err(|source| WaypointError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Waypoints::from_csv_bytes(&text)
    }

    fn from_csv_bytes(text: &[u8]) -> Result<Self, WaypointError> {
        let lines = Lines::new(text);
        let mut rows = csv::ReaderBuilder::new()
            .has_headers(false)
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(text);
        let header = ["t", "x", "y", "z"];
        let mut waypoints = Vec::new();
        let mut row_lines = Vec::new();
        for (n, record) in rows.records().enumerate() {
            let record = record.map_err(|e| WaypointError::Csv {
                line: e.position().map_or(0, |p| lines.of_record(p.byte())),
                message: e.to_string(),
            })?;
            let line = record.position().map_or(0, |p| lines.of_record(p.byte()));
            if n == 0
                && record.len() == 4
                && record
                    .iter()
                    .zip(header)
                    .all(|(f, h)| f.eq_ignore_ascii_case(h))
            {
                continue;
            }
            if record.len() != 4 {
                return Err(WaypointError::Csv {
                    line,
                    message: format!("expected 4 fields t, x, y, z, found {}", record.len()),
                });
            }
            let mut v = [0.0; 4];
            for ((field, name), v) in record.iter().zip(header).zip(&mut v) {
                *v = field.parse().map_err(|_| WaypointError::Csv {
                    line,
                    message: format!("{name} = {field:?} is not a number"),
                })?;
            }
            waypoints.push((v[0], Vector3::new(v[1], v[2], v[3])));
            row_lines.push(line);
        }
        Waypoints::new(&waypoints).map_err(|e| match e.index().and_then(|i| row_lines.get(i)) {
            Some(&line) => WaypointError::Line {
                line,
                source: Box::new(e),
            },
            None => e,
        })
    }

    /// The waypoints (tᵢ, pᵢ).
    pub fn waypoints(&self) -> impl ExactSizeIterator<Item = (f64, Vector3<f64>)> + '_ {
        self.times.iter().copied().zip(self.points.iter().copied())
    }

    /// The knot times t₀ < … < t_N.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The waypoints' positions p₀ … p_N.
    pub fn points(&self) -> &[Vector3<f64>] {
        &self.points
    }

    /// The segments (tᵢ, tᵢ₊₁), i = 0 … N − 1: segment i runs from waypoint i to i + 1.
    pub fn segments(&self) -> impl ExactSizeIterator<Item = (f64, f64)> + '_ {
        self.times.windows(2).map(|w| (w[0], w[1]))
    }

    /// The segment that t lies in (tᵢ ≤ t < tᵢ₊₁; the last one includes its end), None
    /// outside [t₀, t_N] and for NaN.
    pub fn segment_at(&self, t: f64) -> Option<usize> {
        if !(self.start() <= t && t <= self.end()) {
            return None;
        }
        let after = self.times.partition_point(|&x| x <= t);
        Some(after.saturating_sub(1).min(self.coefficients.len() - 1))
    }

    /// t₀: the trajectory holds p₀ before it.
    pub fn start(&self) -> f64 {
        self.times[0]
    }

    /// t_N: the trajectory holds p_N after it.
    pub fn end(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    /// p*⁽ᵏ⁾ of segment `segment` at normalized time τ ∈ [0, 1] (t = tᵢ + τ Tᵢ), for any k
    /// (zero above [`DEGREE`]); at τ = 0 and 1 these are the one-sided limits at the knots.
    /// None for a segment that does not exist. Above k = 6 the value may overflow for
    /// extremely short segments.
    #[doc(hidden)]
    pub fn segment_derivative(
        &self,
        segment: usize,
        tau: f64,
        order: usize,
    ) -> Option<Vector3<f64>> {
        let c = self.coefficients.get(segment)?;
        let duration = self.times[segment + 1] - self.times[segment];
        let u = tau - 0.5;
        let mut acc = Vector3::zeros();
        for k in (order..NCOEF).rev() {
            acc = acc * u + c[k] * FALLING[k][order];
        }
        let value = acc * duration.powi(-(order as i32));
        Some(if order == 0 {
            value + self.points[segment]
        } else {
            value
        })
    }

    /// The largest ‖p*⁽ᵏ⁾‖ over segment `segment` (ends included) and where (t, value): a
    /// sampling of the segment at 129 points, each local maximum among them refined by
    /// golden-section search. For a pre-flight check: the acceleration (k = 2) a segment asks
    /// for against a thrust or tilt limit. None for a segment that does not exist.
    pub fn peak(&self, segment: usize, order: usize) -> Option<(f64, f64)> {
        self.segment_max(segment, |tau| {
            self.segment_derivative(segment, tau, order)
                .map_or(f64::NAN, |v| v.norm())
        })
    }

    /// max ‖ṗ*‖ over the whole trajectory ([`Waypoints::peak`] of every segment).
    pub fn max_speed(&self) -> f64 {
        self.max_over_segments(|i| self.peak(i, 1))
    }

    /// max ‖p̈*‖ over the whole trajectory ([`Waypoints::peak`] of every segment).
    pub fn max_acceleration(&self) -> f64 {
        self.max_over_segments(|i| self.peak(i, 2))
    }

    /// How far segment `segment` strays from the polyline through the waypoints, and where
    /// (t, distance): the largest distance from p*(t) to the nearest point of any straight
    /// leg pᵢpᵢ₊₁, found as [`Waypoints::peak`] finds its maxima. None for a segment that does
    /// not exist.
    pub fn deviation(&self, segment: usize) -> Option<(f64, f64)> {
        self.segment_max(segment, |tau| {
            self.segment_derivative(segment, tau, 0)
                .map_or(f64::NAN, |p| self.distance_to_legs(segment, p))
        })
    }

    /// The largest distance of p* from the polyline through the waypoints
    /// ([`Waypoints::deviation`] of every segment); 0 with rest at every waypoint (straight
    /// legs).
    pub fn max_deviation(&self) -> f64 {
        self.max_over_segments(|i| self.deviation(i))
    }

    fn max_over_segments(&self, f: impl Fn(usize) -> Option<(f64, f64)>) -> f64 {
        (0..self.coefficients.len())
            .filter_map(f)
            .fold(0.0, |m, (_, v)| m.max(v))
    }

    /// The distance from p to the nearest leg, starting from leg `own` (the bound that lets
    /// the others be skipped by their bounding spheres).
    fn distance_to_legs(&self, own: usize, p: Vector3<f64>) -> f64 {
        let leg = |i: usize| (self.points[i], self.points[i + 1]);
        let (a, b) = leg(own);
        let mut best = distance_to_leg(p, a, b);
        for i in 0..self.coefficients.len() {
            let (a, b) = leg(i);
            let (centre, radius) = ((a + b) * 0.5, 0.5 * (b - a).norm());
            if i != own && (p - centre).norm() - radius < best {
                best = best.min(distance_to_leg(p, a, b));
            }
        }
        best
    }

    /// The maximum of f(τ) over segment `segment` as (t, value): a sampling at 129 points,
    /// each local maximum among them refined by golden-section search.
    fn segment_max(&self, segment: usize, f: impl Fn(f64) -> f64) -> Option<(f64, f64)> {
        let (t0, t1) = self.segments().nth(segment)?;
        let tau_at = |i: usize| i as f64 / PEAK_SAMPLES as f64;
        let samples: Vec<f64> = (0..=PEAK_SAMPLES).map(|i| f(tau_at(i))).collect();
        let mut best = (0.0, samples[0]);
        for i in 0..=PEAK_SAMPLES {
            let left = if i == 0 {
                f64::NEG_INFINITY
            } else {
                samples[i - 1]
            };
            let right = samples.get(i + 1).copied().unwrap_or(f64::NEG_INFINITY);
            if !(samples[i] >= left && samples[i] >= right) {
                continue;
            }
            let lo = tau_at(i.saturating_sub(1));
            let hi = tau_at((i + 1).min(PEAK_SAMPLES));
            for (tau, value) in [(tau_at(i), samples[i]), golden_max(&f, lo, hi)] {
                if value > best.1 {
                    best = (tau, value);
                }
            }
        }
        Some((t0 + best.0 * (t1 - t0), best.1))
    }

    /// The checks after the solve: every knot's position to [`POSITION_TOLERANCE`] of the
    /// path's extent, and a finite bound Σₖ k!/(k−j)! ‖cₖ‖∞ 2^{j−k}/Tʲ on every |p*⁽ʲ⁾|, j ≤ 6,
    /// so that no jet overflows to infinity or NaN.
    fn check(&self) -> Result<(), WaypointError> {
        // The path's extent, or its distance from the origin where that is larger (p + Δ
        // rounds to the ulp of p).
        let extent = self
            .points
            .iter()
            .map(|p| (p - self.points[0]).amax().max(p.amax()))
            .fold(0.0, f64::max);
        for (i, c) in self.coefficients.iter().enumerate() {
            for (tau, index) in [(0.0, i), (1.0, i + 1)] {
                let p = self.segment_derivative(i, tau, 0).unwrap_or_default();
                let miss = (p - self.points[index]).amax();
                if miss.is_nan() || miss > POSITION_TOLERANCE * extent {
                    return Err(solve_failed(
                        index,
                        format!("missed by {miss:e} m (path extent {extent:e} m)"),
                    ));
                }
            }
            let duration = self.times[i + 1] - self.times[i];
            let bound = |j: usize| {
                (j..NCOEF)
                    .map(|k| FALLING[k][j] * c[k].amax() * 0.5f64.powi((k - j) as i32))
                    .sum::<f64>()
                    * duration.powi(-(j as i32))
            };
            if let Some(j) = (0..JET_LEN).find(|&j| !bound(j).is_finite()) {
                return Err(solve_failed(
                    i + 1,
                    format!("p*⁽{j}⁾ overflows on the {duration:e} s from the previous one"),
                ));
            }
        }
        Ok(())
    }
}

/// The line numbers of a CSV text. The csv reader gives a record's position as where its
/// reading began, before the comment and empty lines it skipped; the record's own line is the
/// first one from there that is neither.
struct Lines<'a> {
    text: &'a [u8],
    /// Byte offsets of the lines' starts.
    starts: Vec<usize>,
}

impl<'a> Lines<'a> {
    fn new(text: &'a [u8]) -> Self {
        let newlines = text.iter().enumerate().filter(|(_, b)| **b == b'\n');
        let starts = core::iter::once(0)
            .chain(newlines.map(|(i, _)| i + 1))
            .collect();
        Lines { text, starts }
    }

    /// The 1-based line of the record whose reading began at `byte`.
    fn of_record(&self, byte: u64) -> u64 {
        let mut line = self.starts.partition_point(|&s| s as u64 <= byte);
        while let Some(&start) = self.starts.get(line - 1) {
            let end = self.starts.get(line).copied().unwrap_or(self.text.len());
            let content = &self.text[start..end];
            let content = content.strip_suffix(b"\n").unwrap_or(content);
            let content = content.strip_suffix(b"\r").unwrap_or(content);
            if !(content.is_empty() || content.starts_with(b"#")) {
                break;
            }
            line += 1;
        }
        line as u64
    }
}

fn check_finite(index: usize, coordinate: &'static str, value: f64) -> Result<(), WaypointError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(WaypointError::NonFinite {
            index,
            coordinate,
            value,
        })
    }
}

fn check_point(index: usize, p: &Vector3<f64>) -> Result<(), WaypointError> {
    for (coordinate, value) in ["x", "y", "z"].into_iter().zip(p.iter()) {
        check_finite(index, coordinate, *value)?;
    }
    Ok(())
}

/// The distance from p to the straight leg from a to b.
fn distance_to_leg(p: Vector3<f64>, a: Vector3<f64>, b: Vector3<f64>) -> f64 {
    let ab = b - a;
    let s = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    if s.is_nan() {
        (p - a).norm()
    } else {
        (p - (a + ab * s)).norm()
    }
}

/// The maximum of f on [lo, hi] by golden-section search (f unimodal there), with its value.
fn golden_max(f: &impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> (f64, f64) {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut a = hi - r * (hi - lo);
    let mut b = lo + r * (hi - lo);
    let (mut fa, mut fb) = (f(a), f(b));
    for _ in 0..GOLDEN_ITERATIONS {
        if fa >= fb {
            hi = b;
            (b, fb) = (a, fa);
            a = hi - r * (hi - lo);
            fa = f(a);
        } else {
            lo = a;
            (a, fa) = (b, fb);
            b = lo + r * (hi - lo);
            fb = f(b);
        }
    }
    if fa >= fb {
        (a, fa)
    } else {
        (b, fb)
    }
}

/// The solved derivatives at the interior knots k = 1 … N − 1, as (hₖ, y) with
/// y[(j − 1, axis)] = hₖʲ p⁽ʲ⁾(t_k)/j!, hₖ = √(T_{k−1} Tₖ); None at the two ends, where they
/// are zero.
///
/// Segment i's cost is Tᵢ^{1−2r} dᵢᵀ Q dᵢ (Q = [`Hermite::costs`]) with its data
/// dᵢ = (0, Dᵢ₀ yᵢ, Δpᵢ, Dᵢ₁ yᵢ₊₁), D_{is} = diag((Tᵢ/h_{i+s})ʲ), j = 1 … 6. Equation (k, m) is
/// ∂J/∂y_k^m = 0 (divided by 2 hₖ^{1−2r}): with L = k − 1, R = k, w_i = (Tᵢ/hₖ)^{1−2r} and
/// Q_{ss'} the 6×6 block of Q between the derivatives at ends s and s′, q_s its column of the
/// position at the segment's end,
/// A_k = w_L D_{L1} Q₁₀ D_{L0}, B_k = w_L D_{L1} Q₁₁ D_{L1} + w_R D_{R0} Q₀₀ D_{R0},
/// C_k = w_R D_{R0} Q₀₁ D_{R1}, r_k = −(w_L D_{L1} q₁ Δp_Lᵀ + w_R D_{R0} q₀ Δp_Rᵀ);
/// each row is then divided by its largest coefficient.
fn knot_derivatives(
    hermite: &Hermite,
    cost_order: usize,
    durations: &[f64],
    points: &[Vector3<f64>],
) -> Result<Vec<Knot>, WaypointError> {
    let segments = durations.len();
    let interior = segments - 1;
    let h: Vec<f64> = (0..=segments)
        .map(|k| {
            if k == 0 || k == segments {
                1.0
            } else {
                (durations[k - 1] * durations[k]).sqrt()
            }
        })
        .collect();
    let q = &hermite.costs[cost_order - COST_ORDERS.start()];
    let block =
        |s: usize, s2: usize| Block::from_fn(|a, b| q[(HALF * s + a + 1, HALF * s2 + b + 1)]);
    let (q00, q01, q10, q11) = (block(0, 0), block(0, 1), block(1, 0), block(1, 1));
    let column = |s: usize| SVector::<f64, FREE>::from_fn(|a, _| q[(HALF * s + a + 1, HALF)]);
    let (q0, q1) = (column(0), column(1));
    // D_{is}: the data of segment i at its end s from the scaled unknowns of knot i + s.
    let scaling = |i: usize, end: usize| {
        Block::from_diagonal(&SVector::<f64, FREE>::from_fn(|j, _| {
            (durations[i] / h[i + end]).powi(j as i32 + 1)
        }))
    };
    let weight = 1 - 2 * cost_order as i32;
    let delta = |i: usize| (points[i + 1] - points[i]).transpose();
    let mut system = Tridiagonal::default();
    for (left, right) in (1..=interior).map(|k| (k - 1, k)) {
        let k = right;
        let wl = (durations[left] / h[k]).powi(weight);
        let wr = (durations[right] / h[k]).powi(weight);
        let (dl0, dl1, dr0, dr1) = (
            scaling(left, 0),
            scaling(left, 1),
            scaling(right, 0),
            scaling(right, 1),
        );
        // The ends' derivatives are zero, not unknowns: no A₁, no C_{N−1}.
        let mut a = if k > 1 {
            dl1 * q10 * dl0 * wl
        } else {
            Block::zeros()
        };
        let mut b = dl1 * q11 * dl1 * wl + dr0 * q00 * dr0 * wr;
        let mut c = if k < interior {
            dr0 * q01 * dr1 * wr
        } else {
            Block::zeros()
        };
        // The positions enter only through the segments' steps (a constant has no
        // derivatives), which keeps the offsets of far-away paths out of the sums.
        let mut r = -(dl1 * q1 * delta(left) * wl + dr0 * q0 * delta(right) * wr);
        for m in 0..FREE {
            let scale = a.row(m).amax().max(b.row(m).amax()).max(c.row(m).amax());
            if !(scale.is_finite() && scale > 0.0) {
                return Err(solve_failed(k, format!("equation scale {scale:e}")));
            }
            for matrix in [&mut a, &mut b, &mut c] {
                matrix.row_mut(m).unscale_mut(scale);
            }
            r.row_mut(m).unscale_mut(scale);
        }
        system.rows.push((a, b, c));
        system.rhs.push(r);
    }
    let y = system.solve()?;
    let mut knots = vec![None; segments + 1];
    for (k, y) in y.into_iter().enumerate() {
        knots[k + 1] = Some((h[k + 1], y));
    }
    Ok(knots)
}

/// A block-tridiagonal system Aₖ y_{k−1} + Bₖ yₖ + Cₖ yₖ₊₁ = rₖ (A of the first and C of the
/// last row zero).
#[derive(Default)]
struct Tridiagonal {
    rows: Vec<(Block, Block, Block)>,
    rhs: Vec<Rhs>,
}

impl Tridiagonal {
    /// y with M y = r by block elimination: forward Sₖ = Bₖ − Aₖ Xₖ₋₁, Xₖ = Sₖ⁻¹ Cₖ,
    /// zₖ = Sₖ⁻¹ (rₖ − Aₖ zₖ₋₁) (S₁ = B₁, z₁ = S₁⁻¹ r₁), backward yₖ = zₖ − Xₖ yₖ₊₁.
    fn solve(&self) -> Result<Vec<Rhs>, WaypointError> {
        let mut steps: Vec<(Block, Rhs)> = Vec::with_capacity(self.rows.len());
        for (k, ((a, b, c), r)) in self.rows.iter().zip(&self.rhs).enumerate() {
            let (s, g) = match steps.last() {
                Some((x, z)) => (b - a * x, r - a * z),
                None => (*b, *r),
            };
            let lu = s.lu();
            let (Some(x), Some(z)) = (lu.solve(c), lu.solve(&g)) else {
                return Err(solve_failed(k + 1, "singular block"));
            };
            steps.push((x, z));
        }
        let mut y = Vec::with_capacity(steps.len());
        let mut next = Rhs::zeros();
        for (x, z) in steps.iter().rev() {
            next = z - x * next;
            y.push(next);
        }
        y.reverse();
        Ok(y)
    }
}

impl Trajectory for Waypoints {
    /// Horner on the segment's polynomial in u with the chain factors 1/Tᵢʲ; the holds outside
    /// [t₀, t_N]; NaN for t = NaN.
    fn jet(&self, t: f64) -> Jet {
        let mut jet = [Vector3::zeros(); JET_LEN];
        if t.is_nan() {
            return [Vector3::repeat(f64::NAN); JET_LEN];
        }
        if t <= self.start() {
            jet[0] = self.points[0];
            return jet;
        }
        if t >= self.end() {
            jet[0] = self.points[self.points.len() - 1];
            return jet;
        }
        let i = self.segment_at(t).unwrap_or(0);
        let tau = ((t - self.times[i]) / (self.times[i + 1] - self.times[i])).clamp(0.0, 1.0);
        for (order, d) in jet.iter_mut().enumerate() {
            *d = self.segment_derivative(i, tau, order).unwrap_or_default();
        }
        jet
    }
}
