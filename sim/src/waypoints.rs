//! A reference through timed waypoints: the piecewise polynomial p*(t) through pᵢ at tᵢ
//! (i = 0 … N) that minimizes
//!
//! J = ∫ ‖p*⁽⁷⁾(t)‖² dt over [t₀, t_N],
//!
//! at rest at both ends (ṗ*, …, p*⁽⁶⁾ = 0 at t₀ and t_N) and held there: p* = p₀ before t₀
//! and p_N after t_N, so the whole jet, p*⁽⁶⁾ included, is continuous at every knot.
//!
//! The minimizer, per axis (the axes decouple):
//! - between knots the Euler–Lagrange equation p⁽¹⁴⁾ = 0: a polynomial of degree 13 on each
//!   segment [tᵢ, tᵢ₊₁];
//! - at an interior knot only the position is imposed, and the natural conditions of the
//!   variation make p⁽⁷⁾ … p⁽¹²⁾ continuous there: with p … p⁽⁶⁾ continuous (J is finite only
//!   for those) the minimizer is C¹² at the interior knots; p⁽¹³⁾ jumps (the force of the
//!   interpolation constraint);
//! - at the ends p, ṗ … p⁽⁶⁾ are imposed (7 conditions each).
//!
//! Solution: each segment's polynomial is the Hermite interpolant of p, ṗ, …, p⁽⁶⁾ at its two
//! ends (14 values, degree 13), so p … p⁽⁶⁾ are continuous by construction; the unknowns are
//! ṗ … p⁽⁶⁾ at the N − 1 interior knots and the equations p⁽⁷⁾ … p⁽¹²⁾ continuous there: a
//! block-tridiagonal system of 6×6 blocks, solved by block elimination in O(N) (three
//! right-hand sides, one per axis). Integrating by parts seven times,
//! ∂J/∂p⁽ʲ⁾(t_k) = 2 (−1)^{6−j} [p⁽¹³⁻ʲ⁾(t_k⁻) − p⁽¹³⁻ʲ⁾(t_k⁺)], so the system's matrix is the
//! Hessian of J up to row signs, a row order and diagonal scalings. The Hessian is positive
//! definite (a variation with zero quadratic cost has δ⁽⁷⁾ ≡ 0: degree ≤ 6 on each segment,
//! C⁶, zero at the knots and at rest at t₀, so zero), the elimination needs no pivoting
//! across blocks, and J, strictly convex in the unknowns, has its minimum where it is
//! stationary.
//!
//! Conditioning: every segment is stored in its normalized time τ = (t − tᵢ)/Tᵢ ∈ [0, 1],
//! Tᵢ = tᵢ₊₁ − tᵢ, as q(u) = Σₖ cₖ uᵏ in the centred u = τ − ½ ∈ [−½, ½] (monomials in t over
//! seconds-long segments, or in τ about one end, would have large alternating coefficients),
//! relative to pᵢ; p*⁽ʲ⁾(t) = q⁽ʲ⁾(u)/Tᵢʲ by Horner. The unknowns are scaled to
//! hₖʲ p⁽ʲ⁾(t_k)/j! with hₖ the geometric mean of the two durations at knot k, the equations to
//! Taylor coefficients and then equilibrated. After the solve, every knot's position is
//! checked (to 1e-9 of the path's extent) and every derivative bound of the jet must be finite.
//!
//! Time allocation from a speed limit ([`Waypoints::with_speed_limit`]): durations in
//! proportion to the leg lengths, then scaled uniformly so that the largest speed is v_max.
//! Scaling every duration by α maps the minimizer to p(t₀ + (t − t₀)/α) exactly (the
//! normalized polynomials do not change), so the speeds scale by 1/α: one solve at the
//! proportional durations, one measurement of its top speed, one scaling.
//!
//! Shape: the path depends on the durations only through their ratios. The minimizer of so
//! high a derivative turns slowly and swings wide of sharp corners: on a box of 1.5 m legs
//! with 90° turns and durations in proportion to the legs it strays up to 3.2 m from the
//! straight legs, and far more where short and long durations alternate. Intermediate
//! waypoints hold it nearer (on that box, 4 more per leg: 0.76 m; 9 more: 0.18 m).
//!
//! CSV form ([`Waypoints::from_csv_reader`], [`Waypoints::from_csv_path`]): rows `t, x, y, z`,
//! an optional header line `t,x,y,z`, lines starting with `#` are comments.

use crate::trajectory::{Jet, Trajectory, JET_LEN};
use nalgebra::{Const, SMatrix, SVector, Vector3, LU};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use thiserror::Error;

/// The cost's derivative: J = ∫‖p*⁽⁷⁾‖².
const COST_ORDER: usize = JET_LEN;
/// Coefficients of a segment polynomial: degree 2·7 − 1 = 13.
const NCOEF: usize = 2 * COST_ORDER;
/// Derivatives fixed at each end of a segment by the Hermite data: p … p⁽⁶⁾.
const HALF: usize = COST_ORDER;
/// Unknowns per interior knot and axis: ṗ … p⁽⁶⁾.
const FREE: usize = COST_ORDER - 1;
/// Highest derivative of a segment polynomial that is not identically zero.
pub const DEGREE: usize = NCOEF - 1;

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
    lu: LU<f64, Const<NCOEF>, Const<NCOEF>>,
    /// high[s][m − 7]·d = q⁽ᵐ⁾(u_s)/m! for m = 7 … 12: the derivatives whose continuity at an
    /// interior knot makes the minimizer.
    high: [[SVector<f64, NCOEF>; FREE]; 2],
}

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
            let inverse = m.try_inverse()?;
            let high = ENDS.map(|u| {
                core::array::from_fn(|i| {
                    let row = SVector::<f64, NCOEF>::from_fn(|k, _| taylor(HALF + i, u, k));
                    inverse.transpose() * row
                })
            });
            Some(Hermite { lu: m.lu(), high })
        })
        .as_ref()
}

fn solve_failed(index: usize, reason: impl Into<String>) -> WaypointError {
    WaypointError::Solve {
        index,
        reason: reason.into(),
    }
}

/// A reference through timed waypoints, the minimizer of ∫‖p*⁽⁷⁾‖² at rest at both ends (see
/// the module documentation for the mathematics). Before the first waypoint's time it holds
/// the first point, after the last the last one; p*, …, p*⁽⁶⁾ are continuous everywhere.
#[derive(Clone, Debug, PartialEq)]
pub struct Waypoints {
    times: Vec<f64>,
    points: Vec<Vector3<f64>>,
    /// Segment i: the coefficients of q(u) − pᵢ, u = τ − ½, τ = (t − tᵢ)/Tᵢ.
    coefficients: Vec<[Vector3<f64>; NCOEF]>,
}

impl Waypoints {
    /// The minimizer through `waypoints` = [(tᵢ, pᵢ)]: at least 2, times strictly increasing,
    /// everything finite.
    pub fn new(waypoints: &[(f64, Vector3<f64>)]) -> Result<Self, WaypointError> {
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
        let durations: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        if let Some(i) = durations.iter().position(|d| !(d.is_finite() && *d > 0.0)) {
            let reason = format!(
                "the duration from the previous waypoint is {}",
                durations[i]
            );
            return Err(solve_failed(i + 1, reason));
        }
        let hermite = hermite().ok_or_else(|| solve_failed(0, "singular Hermite matrix"))?;
        let knots = knot_derivatives(hermite, &durations, &points)?;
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

    /// The minimizer through `points` from `start_time` on, with durations allocated from the
    /// speed limit `v_max`: first in proportion to the leg lengths, Tᵢ ∝ ‖pᵢ₊₁ − pᵢ‖, then all
    /// scaled by one factor so that the largest speed max ‖ṗ*‖ is v_max (to rounding).
    ///
    /// Two consecutive equal points are refused ([`WaypointError::RepeatedPoint`]): a leg of
    /// zero length gets no duration in proportion to its length, and a loop away from the
    /// point and back would have no length to be timed by. A pause at p is not a repeated
    /// point either (p* is at rest only at its ends): it is one `Waypoints` ending at p at t_a
    /// and another starting there at t_b ≥ t_a, as a + b − p ([`Sum`](crate::trajectory::Sum)
    /// with b [`Offset`](crate::trajectory::Offset) by −p), which is a until t_a, p, then b.
    pub fn with_speed_limit(
        start_time: f64,
        points: &[Vector3<f64>],
        v_max: f64,
    ) -> Result<Self, WaypointError> {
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
        // Leg lengths as durations (at 1 m/s), then the time axis scaled once.
        let timed = |scale: f64| {
            let mut t = start_time;
            let mut out = vec![(t, points[0])];
            for w in points.windows(2) {
                t += scale * (w[1] - w[0]).norm();
                out.push((t, w[1]));
            }
            out
        };
        let proportional = Waypoints::new(&timed(1.0))?;
        Waypoints::new(&timed(proportional.max_speed() / v_max))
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
        let (t0, t1) = self.segments().nth(segment)?;
        let norm = |tau: f64| {
            self.segment_derivative(segment, tau, order)
                .map_or(f64::NAN, |v| v.norm())
        };
        let tau_at = |i: usize| i as f64 / PEAK_SAMPLES as f64;
        let samples: Vec<f64> = (0..=PEAK_SAMPLES).map(|i| norm(tau_at(i))).collect();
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
            for (tau, value) in [(tau_at(i), samples[i]), golden_max(&norm, lo, hi)] {
                if value > best.1 {
                    best = (tau, value);
                }
            }
        }
        Some((t0 + best.0 * (t1 - t0), best.1))
    }

    /// max ‖ṗ*‖ over the whole trajectory ([`Waypoints::peak`] of every segment).
    pub fn max_speed(&self) -> f64 {
        (0..self.coefficients.len())
            .filter_map(|i| self.peak(i, 1))
            .fold(0.0, |m, (_, v)| m.max(v))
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
/// Equation (k, m), m = 7 … 12, the continuity of p⁽ᵐ⁾ at t_k in Taylor-scaled form:
/// (hₖ/T_{k−1})ᵐ q_{k−1}⁽ᵐ⁾(½)/m! − (hₖ/Tₖ)ᵐ qₖ⁽ᵐ⁾(−½)/m! = 0, where a segment's Hermite
/// data at knot l are (Tᵢ/h_l)ʲ y_l: A_k y_{k−1} + B_k y_k + C_k y_{k+1} = r_k.
fn knot_derivatives(
    hermite: &Hermite,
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
    // The coefficient of y_l^j in the high derivative row `row` of segment i's data at its end
    // `end` (0: knot i, 1: knot i + 1).
    let coupling = |row: &SVector<f64, NCOEF>, i: usize, end: usize| {
        let l = i + end;
        SVector::<f64, FREE>::from_fn(|j, _| {
            row[HALF * end + j + 1] * (durations[i] / h[l]).powi(j as i32 + 1)
        })
    };
    let delta = |i: usize| points[i + 1] - points[i];
    let mut system = Tridiagonal::default();
    for (left, right) in (1..=interior).map(|k| (k - 1, k)) {
        let k = right;
        let mut a = Block::zeros();
        let mut b = Block::zeros();
        let mut c = Block::zeros();
        let mut r = Rhs::zeros();
        for m in 0..FREE {
            let order = (HALF + m) as i32;
            let fl = (h[k] / durations[left]).powi(order);
            let fr = (h[k] / durations[right]).powi(order);
            let at_end = &hermite.high[1][m];
            let at_start = &hermite.high[0][m];
            // The ends' derivatives are zero, not unknowns: no A₁, no C_{N−1}.
            let row_a = if k > 1 {
                coupling(at_end, left, 0) * fl
            } else {
                SVector::zeros()
            };
            let row_b = coupling(at_end, left, 1) * fl - coupling(at_start, right, 0) * fr;
            let row_c = if k < interior {
                coupling(at_start, right, 1) * (-fr)
            } else {
                SVector::zeros()
            };
            // The positions enter only through the segments' steps (a constant has no
            // derivatives), which keeps the offsets of far-away paths out of the sums.
            let rhs = -(delta(left) * (fl * at_end[HALF]) - delta(right) * (fr * at_start[HALF]));
            let scale = row_a.amax().max(row_b.amax()).max(row_c.amax());
            if !(scale.is_finite() && scale > 0.0) {
                return Err(solve_failed(k, format!("equation scale {scale:e}")));
            }
            a.set_row(m, &(row_a / scale).transpose());
            b.set_row(m, &(row_b / scale).transpose());
            c.set_row(m, &(row_c / scale).transpose());
            r.set_row(m, &(rhs / scale).transpose());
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
