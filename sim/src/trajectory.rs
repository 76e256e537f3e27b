//! Reference trajectories p*(t) with analytic derivatives up to the sixth, p*⁽⁶⁾: the load
//! controller takes p* … p⁗* ([`truncate`] to 5 entries), the quadcopter controllers p* … p⃛*
//! (4 entries); the chain of the load below an ordinary quadrotor will need p*⁽⁵⁾ (rates
//! interface) and p*⁽⁶⁾ (thrust and torque interface). The first five entries are the same,
//! bit for bit, as when the jet ended at p⁗*.
//!
//! Primitives: [`Setpoint`], [`Circle`] (horizontal, the reference of the thesis's Fig. 6.1),
//! [`FigureEight`] (lemniscate of Gerono), all with exact derivatives (closed forms).
//! Composition: [`Blend`] (a smooth transition from one trajectory to another with a polynomial
//! smoothstep of selectable continuity order n: the blend is Cⁿ at its joins and its
//! (n+1)-th derivative jumps there, see [`Smoothstep`]), [`Sequence`] (a chain of blends, e.g.
//! setpoint → setpoint → circle), [`Sum`], [`Offset`], [`TimeShift`]. The default order is
//! [`DEFAULT_SMOOTHSTEP_ORDER`] = 5: p*⁽⁶⁾ jumps at the joins. Transitions that keep the whole
//! jet continuous (C⁶, order [`C6_SMOOTHSTEP_ORDER`]): [`Blend::c6`], [`transition_c6`],
//! [`Sequence::c6`].

use nalgebra::{Vector2, Vector3};
use slung_runtime::error::ParamError;

/// Number of entries in a jet: p*, ṗ*, p̈*, p⃛*, p⁗*, p*⁽⁵⁾, p*⁽⁶⁾.
pub const JET_LEN: usize = 7;

/// p*(t) and its first six time derivatives.
pub type Jet = [Vector3<f64>; JET_LEN];

/// A reference trajectory.
pub trait Trajectory {
    /// p*(t), ṗ*(t), …, p*⁽⁶⁾(t), all analytic.
    fn jet(&self, t: f64) -> Jet;

    fn position(&self, t: f64) -> Vector3<f64> {
        self.jet(t)[0]
    }
}

impl<T: Trajectory + ?Sized> Trajectory for Box<T> {
    fn jet(&self, t: f64) -> Jet {
        (**self).jet(t)
    }
}

impl<T: Trajectory + ?Sized> Trajectory for &T {
    fn jet(&self, t: f64) -> Jet {
        (**self).jet(t)
    }
}

/// The first `N` entries of a jet (the load controller takes five, the quadcopter controllers
/// four).
pub fn truncate<const N: usize>(jet: &Jet) -> [Vector3<f64>; N] {
    core::array::from_fn(|k| jet[k])
}

/// The planar jet of the quad2d model: its b₁ is the 3-D b₁ (x) and its b₂ (up) is b₃ (z).
pub fn planar<const N: usize>(jet: &Jet) -> [Vector2<f64>; N] {
    core::array::from_fn(|k| Vector2::new(jet[k].x, jet[k].z))
}

/// Hold a fixed position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setpoint {
    pub position: Vector3<f64>,
}

impl Setpoint {
    pub fn new(position: Vector3<f64>) -> Self {
        Setpoint { position }
    }
}

impl Trajectory for Setpoint {
    fn jet(&self, _t: f64) -> Jet {
        let mut j = [Vector3::zeros(); JET_LEN];
        j[0] = self.position;
        j
    }
}

/// A horizontal circle: p*(t) = c + ρ (cos(Ωt + φ), sin(Ωt + φ), 0); the height is c_z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    pub center: Vector3<f64>,
    pub radius: f64,
    /// Ω (rad/s); negative runs clockwise.
    pub rate: f64,
    /// φ (rad).
    pub phase: f64,
}

impl Circle {
    pub fn new(center: Vector3<f64>, radius: f64, rate: f64) -> Self {
        Circle {
            center,
            radius,
            rate,
            phase: 0.0,
        }
    }
}

impl Trajectory for Circle {
    fn jet(&self, t: f64) -> Jet {
        let th = self.rate * t + self.phase;
        let (s, c) = th.sin_cos();
        // d^k/dt^k (cos θ, sin θ) = Ω^k (cos(θ + kπ/2), sin(θ + kπ/2)): the pair rotates by a
        // quarter turn per derivative.
        let mut j = [Vector3::zeros(); JET_LEN];
        let mut scale = self.radius;
        let (mut x, mut y) = (c, s);
        for (k, d) in j.iter_mut().enumerate() {
            *d = Vector3::new(scale * x, scale * y, 0.0);
            if k == 0 {
                *d += self.center;
            }
            (x, y) = (-y, x);
            scale *= self.rate;
        }
        j
    }
}

/// A horizontal figure eight (lemniscate of Gerono):
/// p*(t) = c + (a sin θ, b sin θ cos θ, 0) = c + (a sin θ, (b/2) sin 2θ, 0), θ = Ωt + φ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FigureEight {
    pub center: Vector3<f64>,
    /// Half-length a along b₁.
    pub a: f64,
    /// b: the half-width along b₂ is b/2.
    pub b: f64,
    pub rate: f64,
    pub phase: f64,
}

impl FigureEight {
    pub fn new(center: Vector3<f64>, a: f64, b: f64, rate: f64) -> Self {
        FigureEight {
            center,
            a,
            b,
            rate,
            phase: 0.0,
        }
    }
}

impl Trajectory for FigureEight {
    fn jet(&self, t: f64) -> Jet {
        let th = self.rate * t + self.phase;
        let mut j = [Vector3::zeros(); JET_LEN];
        // d^k/dt^k sin(wt + φ) = w^k sin(wt + φ + kπ/2).
        let (s1, c1) = th.sin_cos();
        let (s2, c2) = (2.0 * th).sin_cos();
        let (mut x1, mut y1) = (s1, c1); // (sin, cos) of θ + kπ/2
        let (mut x2, mut y2) = (s2, c2);
        let mut w1 = 1.0;
        let mut w2 = 1.0;
        for (k, d) in j.iter_mut().enumerate() {
            *d = Vector3::new(self.a * w1 * x1, 0.5 * self.b * w2 * x2, 0.0);
            if k == 0 {
                *d += self.center;
            }
            (x1, y1) = (y1, -x1);
            (x2, y2) = (y2, -x2);
            w1 *= self.rate;
            w2 *= 2.0 * self.rate;
        }
        j
    }
}

/// Highest supported smoothstep continuity order.
pub const MAX_SMOOTHSTEP_ORDER: usize = 10;

/// The polynomial smoothstep of order n: S(x) = 0 for x ≤ 0, 1 for x ≥ 1 and on [0, 1] the
/// polynomial of degree 2n + 1 whose first n derivatives vanish at both ends, so S is Cⁿ:
/// S(x) = Σₖ₌₀ⁿ (−1)ᵏ C(n+k, k) C(2n+1, n−k) x^{n+k+1}.
///
/// Exactly Cⁿ and no more: S⁽ⁿ⁺¹⁾ jumps at 0 from 0 to (2n+1)!/n! and at 1 from
/// (−1)ⁿ (2n+1)!/n! to 0 (S⁽ⁿ⁺²⁾, …, S⁽²ⁿ⁺¹⁾ jump as well). A [`Blend`] of duration D
/// from a to b therefore has p*, …, p*⁽ⁿ⁾ continuous at its joins, and p*⁽ⁿ⁺¹⁾ jumps by
/// J = (2n+1)!/(n! Dⁿ⁺¹) (b(t) − a(t)) at t = start and by (−1)ⁿ⁺¹ J at t = start + D (for
/// setpoints b − a is the step between them). The default order n = 5 (degree 11) is C⁵:
/// p*⁽⁵⁾ is continuous and p*⁽⁶⁾ jumps by 332640/D⁶ (b − a) at both ends (81.2 per metre for
/// D = 4 s); n = 4 (degree 9) would let p*⁽⁵⁾ jump by 15120/D⁵ (b − a). The load controller's
/// p⁗* needs n ≥ 4; the whole jet to p*⁽⁶⁾ needs n ≥ [`C6_SMOOTHSTEP_ORDER`] = 6 (degree 13,
/// [`Smoothstep::c6`]; then p*⁽⁷⁾, outside the jet, jumps).
///
/// The monomial form has large alternating coefficients (rounding of 1e-12 and worse for
/// n ≥ 5); it is evaluated instead in the equivalent, cancellation-free forms
/// S(x) = Σ_{k=n+1}^{2n+1} C(2n+1, k) xᵏ (1 − x)^{2n+1−k} (the regularised incomplete beta
/// function I_x(n+1, n+1)) and S′(x) = K xⁿ(1 − x)ⁿ, K = (2n+1)!/(n!)², whose derivatives
/// follow by the Leibniz rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Smoothstep {
    order: usize,
    /// K = (2n+1)!/(n!)².
    k: f64,
}

impl Default for Smoothstep {
    /// Order [`DEFAULT_SMOOTHSTEP_ORDER`] (C⁵, degree 11: p*⁽⁶⁾ jumps at the joins).
    fn default() -> Self {
        Smoothstep::of_order(DEFAULT_SMOOTHSTEP_ORDER)
    }
}

fn binomial(n: usize, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    let mut r = 1.0;
    for i in 0..k {
        r = r * (n - i) as f64 / (i + 1) as f64;
    }
    r.round()
}

/// n!/(n − j)! (the j-th derivative factor of xⁿ), zero for j > n.
fn falling(n: usize, j: usize) -> f64 {
    if j > n {
        return 0.0;
    }
    (0..j).map(|m| (n - m) as f64).product()
}

impl Smoothstep {
    /// Smoothstep of continuity order `n` (1 ≤ n ≤ [`MAX_SMOOTHSTEP_ORDER`]).
    pub fn new(order: usize) -> Result<Self, ParamError> {
        if !(1..=MAX_SMOOTHSTEP_ORDER).contains(&order) {
            return Err(ParamError::Invalid {
                name: "smoothstep order",
                value: order as f64,
                requirement: "must be between 1 and 10",
            });
        }
        Ok(Smoothstep::of_order(order))
    }

    /// The continuity order n: S is Cⁿ, S⁽ⁿ⁺¹⁾ jumps at 0 and 1.
    pub fn order(&self) -> usize {
        self.order
    }

    /// Order [`C6_SMOOTHSTEP_ORDER`] (degree 13): C⁶, the whole jet stays continuous.
    pub fn c6() -> Self {
        Smoothstep::of_order(C6_SMOOTHSTEP_ORDER)
    }

    fn of_order(n: usize) -> Self {
        Smoothstep {
            order: n,
            k: (2 * n + 1) as f64 * binomial(2 * n, n),
        }
    }

    /// S and its first six derivatives at x (those above 2n + 1 are zero).
    pub fn eval(&self, x: f64) -> [f64; JET_LEN] {
        let mut out = [0.0; JET_LEN];
        if x <= 0.0 {
            return out;
        }
        if x >= 1.0 {
            out[0] = 1.0;
            return out;
        }
        let n = self.order;
        let y = 1.0 - x;
        let m = 2 * n + 1;
        out[0] = (n + 1..=m)
            .map(|k| binomial(m, k) * x.powi(k as i32) * y.powi((m - k) as i32))
            .sum();
        // S^(d) = K (d−1)-th derivative of xⁿ yⁿ = K Σ_j C(d−1, j) (xⁿ)^(j) (yⁿ)^(d−1−j),
        // with (yⁿ)^(i) = (−1)ⁱ n!/(n−i)! y^{n−i}.
        for (d, o) in out.iter_mut().enumerate().skip(1) {
            let mut acc = 0.0;
            for j in 0..d {
                let i = d - 1 - j;
                if j > n || i > n {
                    continue;
                }
                let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                acc += binomial(d - 1, j)
                    * falling(n, j)
                    * x.powi((n - j) as i32)
                    * sign
                    * falling(n, i)
                    * y.powi((n - i) as i32);
            }
            *o = self.k * acc;
        }
        out
    }
}

/// A smooth transition from `from` to `to` over [start, start + duration]:
/// p*(t) = (1 − s(t)) from(t) + s(t) to(t), s(t) = S((t − start)/duration), derivatives by the
/// Leibniz rule. Before `start` it is `from`, after the end `to`.
pub struct Blend<A, B> {
    pub from: A,
    pub to: B,
    pub start: f64,
    pub duration: f64,
    pub step: Smoothstep,
}

/// The smoothstep order used by the convenience constructors ([`Blend::new`], [`transition`],
/// [`Sequence::new`], [`Sequence::setpoints`]): C⁵, p*⁽⁶⁾ jumps at the joins.
pub const DEFAULT_SMOOTHSTEP_ORDER: usize = 5;

/// The lowest smoothstep order whose transitions keep every entry of the jet continuous: C⁶
/// (the degree-13 smoothstep), what the chain of the load below a quadrotor with a thrust and
/// torque interface needs.
pub const C6_SMOOTHSTEP_ORDER: usize = JET_LEN - 1;

impl<A: Trajectory, B: Trajectory> Blend<A, B> {
    /// A blend of order [`DEFAULT_SMOOTHSTEP_ORDER`] (C⁵).
    pub fn new(from: A, to: B, start: f64, duration: f64) -> Result<Self, ParamError> {
        Self::with_order(from, to, start, duration, DEFAULT_SMOOTHSTEP_ORDER)
    }

    /// A blend of order [`C6_SMOOTHSTEP_ORDER`]: the whole jet, p*⁽⁶⁾ included, is continuous
    /// at the joins.
    pub fn c6(from: A, to: B, start: f64, duration: f64) -> Result<Self, ParamError> {
        Self::with_order(from, to, start, duration, C6_SMOOTHSTEP_ORDER)
    }

    pub fn with_order(
        from: A,
        to: B,
        start: f64,
        duration: f64,
        order: usize,
    ) -> Result<Self, ParamError> {
        check_duration(duration)?;
        if !start.is_finite() {
            return Err(ParamError::Invalid {
                name: "blend start",
                value: start,
                requirement: "must be finite",
            });
        }
        Ok(Blend {
            from,
            to,
            start,
            duration,
            step: Smoothstep::new(order)?,
        })
    }
}

fn check_duration(duration: f64) -> Result<(), ParamError> {
    if duration.is_finite() && duration > 0.0 {
        Ok(())
    } else {
        Err(ParamError::Invalid {
            name: "transition duration",
            value: duration,
            requirement: "must be finite and > 0",
        })
    }
}

/// (1 − s) a + s b with all derivatives, s given as a jet.
fn blend_jets(a: &Jet, b: &Jet, s: &[f64; JET_LEN]) -> Jet {
    let mut out = *a;
    for k in 0..JET_LEN {
        for j in 0..=k {
            if s[j] != 0.0 {
                out[k] += (b[k - j] - a[k - j]) * (binomial(k, j) * s[j]);
            }
        }
    }
    out
}

fn step_jet(step: &Smoothstep, start: f64, duration: f64, t: f64) -> [f64; JET_LEN] {
    let mut s = step.eval((t - start) / duration);
    let mut scale = 1.0;
    for d in s.iter_mut().skip(1) {
        scale /= duration;
        *d *= scale;
    }
    s
}

impl<A: Trajectory, B: Trajectory> Trajectory for Blend<A, B> {
    fn jet(&self, t: f64) -> Jet {
        if t <= self.start {
            return self.from.jet(t);
        }
        if t >= self.start + self.duration {
            return self.to.jet(t);
        }
        let s = step_jet(&self.step, self.start, self.duration, t);
        blend_jets(&self.from.jet(t), &self.to.jet(t), &s)
    }
}

/// A smooth transition between two setpoints, of order [`DEFAULT_SMOOTHSTEP_ORDER`] (C⁵).
pub fn transition(
    from: Vector3<f64>,
    to: Vector3<f64>,
    start: f64,
    duration: f64,
) -> Result<Blend<Setpoint, Setpoint>, ParamError> {
    Blend::new(Setpoint::new(from), Setpoint::new(to), start, duration)
}

/// A transition between two setpoints whose whole jet is continuous (C⁶, [`Blend::c6`]).
pub fn transition_c6(
    from: Vector3<f64>,
    to: Vector3<f64>,
    start: f64,
    duration: f64,
) -> Result<Blend<Setpoint, Setpoint>, ParamError> {
    Blend::c6(Setpoint::new(from), Setpoint::new(to), start, duration)
}

/// A chain of trajectories, each blended in from the one before over its transition window.
/// Segment i (i ≥ 1) takes over during [startᵢ, startᵢ + durationᵢ]; the windows must be in
/// order and must not overlap.
pub struct Sequence {
    first: Box<dyn Trajectory>,
    segments: Vec<(f64, f64, Box<dyn Trajectory>)>,
    step: Smoothstep,
}

impl Sequence {
    /// A sequence whose transitions are of order [`DEFAULT_SMOOTHSTEP_ORDER`] (C⁵).
    pub fn new(first: Box<dyn Trajectory>) -> Self {
        Sequence {
            first,
            segments: Vec::new(),
            step: Smoothstep::default(),
        }
    }

    /// A sequence whose transitions keep the whole jet continuous (C⁶,
    /// [`C6_SMOOTHSTEP_ORDER`]).
    pub fn c6(first: Box<dyn Trajectory>) -> Self {
        Sequence {
            step: Smoothstep::c6(),
            ..Sequence::new(first)
        }
    }

    /// Use a smoothstep of another order for every transition.
    pub fn with_order(mut self, order: usize) -> Result<Self, ParamError> {
        self.step = Smoothstep::new(order)?;
        Ok(self)
    }

    /// Blend `next` in over [start, start + duration].
    pub fn then(
        mut self,
        start: f64,
        duration: f64,
        next: Box<dyn Trajectory>,
    ) -> Result<Self, ParamError> {
        check_duration(duration)?;
        let earliest = self
            .segments
            .last()
            .map_or(f64::NEG_INFINITY, |s| s.0 + s.1);
        if !(start.is_finite() && start >= earliest) {
            return Err(ParamError::Invalid {
                name: "sequence start",
                value: start,
                requirement: "must be finite and not before the end of the previous transition",
            });
        }
        self.segments.push((start, duration, next));
        Ok(self)
    }

    /// A chain of setpoints: hold `points[0]`, then move to each next point over `duration`,
    /// holding each for `hold` (the first move starts at `hold`). Order
    /// [`DEFAULT_SMOOTHSTEP_ORDER`]; `.with_order(C6_SMOOTHSTEP_ORDER)` for C⁶.
    pub fn setpoints(
        points: &[Vector3<f64>],
        hold: f64,
        duration: f64,
    ) -> Result<Self, ParamError> {
        let Some(first) = points.first() else {
            return Err(ParamError::Invalid {
                name: "setpoints",
                value: 0.0,
                requirement: "needs at least one point",
            });
        };
        let mut seq = Sequence::new(Box::new(Setpoint::new(*first)));
        let mut t = hold;
        for p in &points[1..] {
            seq = seq.then(t, duration, Box::new(Setpoint::new(*p)))?;
            t += duration + hold;
        }
        Ok(seq)
    }
}

impl Trajectory for Sequence {
    fn jet(&self, t: f64) -> Jet {
        // The last segment whose window has been entered, and the one before it.
        let active = self.segments.iter().rposition(|s| t > s.0);
        let Some(i) = active else {
            return self.first.jet(t);
        };
        let (start, duration, ref next) = self.segments[i];
        if t >= start + duration {
            return next.jet(t);
        }
        let prev = if i == 0 {
            self.first.jet(t)
        } else {
            self.segments[i - 1].2.jet(t)
        };
        let s = step_jet(&self.step, start, duration, t);
        blend_jets(&prev, &next.jet(t), &s)
    }
}

/// The sum of trajectories (e.g. a circle plus a slow drift).
pub struct Sum(pub Vec<Box<dyn Trajectory>>);

impl Trajectory for Sum {
    fn jet(&self, t: f64) -> Jet {
        let mut out = [Vector3::zeros(); JET_LEN];
        for tr in &self.0 {
            for (o, d) in out.iter_mut().zip(tr.jet(t)) {
                *o += d;
            }
        }
        out
    }
}

/// A trajectory moved by a constant offset.
pub struct Offset<T> {
    pub inner: T,
    pub offset: Vector3<f64>,
}

impl<T: Trajectory> Trajectory for Offset<T> {
    fn jet(&self, t: f64) -> Jet {
        let mut j = self.inner.jet(t);
        j[0] += self.offset;
        j
    }
}

/// A trajectory delayed by `delay`: p*(t) = inner(t − delay).
pub struct TimeShift<T> {
    pub inner: T,
    pub delay: f64,
}

impl<T: Trajectory> Trajectory for TimeShift<T> {
    fn jet(&self, t: f64) -> Jet {
        self.inner.jet(t - self.delay)
    }
}
