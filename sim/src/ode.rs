//! Explicit Runge–Kutta integrators over a small state trait: fixed-step RK4 and the adaptive
//! Dormand–Prince 5(4) pair with rtol/atol error control.
//!
//! A state is an [`OdeState`]: a point `x` with a vector [`Tangent`] space and a retraction
//! x ⊕ δ. On a vector space x ⊕ δ = x + δ and the methods are the textbook ones. A state with a
//! rotation R (Ṙ = R S(ω)) uses R ⊕ δ = R exp(S(δ)) and corrects each stage derivative by
//! `dexp_inv` (the inverse right Jacobian of exp, [`crate::so3::right_jacobian_inv`]): this
//! is the Runge–Kutta–Munthe-Kaas method, which keeps every stage and every step on SO(3) and
//! has the order of the underlying tableau.

use core::fmt::Debug;
use nalgebra::SVector;
use slung_runtime::Estimates;

/// A tangent vector (a derivative, or a step) of an [`OdeState`].
pub trait Tangent: Copy + Debug {
    /// Number of components.
    const DIM: usize;
    fn zero() -> Self;
    /// self += a·x.
    fn axpy(&mut self, a: f64, x: &Self);
    /// Component `i < DIM` (for the error norm).
    fn component(&self, i: usize) -> f64;
}

impl<const N: usize> Tangent for SVector<f64, N> {
    const DIM: usize = N;
    fn zero() -> Self {
        SVector::zeros()
    }
    fn axpy(&mut self, a: f64, x: &Self) {
        *self += x * a;
    }
    fn component(&self, i: usize) -> f64 {
        self[i]
    }
}

/// The observers' states of a controller: a vector space of six components.
impl Tangent for Estimates {
    const DIM: usize = 6;
    fn zero() -> Self {
        Estimates::ZERO
    }
    fn axpy(&mut self, a: f64, x: &Self) {
        *self = self.advanced(x, a);
    }
    fn component(&self, i: usize) -> f64 {
        self.to_array()[i]
    }
}

impl OdeState for Estimates {
    type Tangent = Estimates;
    fn retract(&self, delta: &Estimates) -> Self {
        self.advanced(delta, 1.0)
    }
    fn magnitudes(&self) -> Estimates {
        Estimates::from_array(self.to_array().map(f64::abs))
    }
    fn is_finite(&self) -> bool {
        self.to_array().iter().all(|x| x.is_finite())
    }
}

/// Two states side by side (a plant and its controller's memory).
impl<A: Tangent, B: Tangent> Tangent for (A, B) {
    const DIM: usize = A::DIM + B::DIM;
    fn zero() -> Self {
        (A::zero(), B::zero())
    }
    fn axpy(&mut self, a: f64, x: &Self) {
        self.0.axpy(a, &x.0);
        self.1.axpy(a, &x.1);
    }
    fn component(&self, i: usize) -> f64 {
        if i < A::DIM {
            self.0.component(i)
        } else {
            self.1.component(i - A::DIM)
        }
    }
}

impl<A: OdeState, B: OdeState> OdeState for (A, B) {
    type Tangent = (A::Tangent, B::Tangent);
    fn retract(&self, d: &Self::Tangent) -> Self {
        (self.0.retract(&d.0), self.1.retract(&d.1))
    }
    fn dexp_inv(&self, d: &Self::Tangent, v: Self::Tangent) -> Self::Tangent {
        (self.0.dexp_inv(&d.0, v.0), self.1.dexp_inv(&d.1, v.1))
    }
    fn magnitudes(&self) -> Self::Tangent {
        (self.0.magnitudes(), self.1.magnitudes())
    }
    fn is_finite(&self) -> bool {
        self.0.is_finite() && self.1.is_finite()
    }
}

/// A state of an ODE: a point with a tangent space and a retraction.
pub trait OdeState: Clone + Debug {
    type Tangent: Tangent;
    /// x ⊕ δ (x + δ on a vector space, R exp(S(δ)) on SO(3)).
    fn retract(&self, delta: &Self::Tangent) -> Self;
    /// The stage correction dexp⁻¹_δ(v) of a Lie-group method; the identity on vector spaces.
    fn dexp_inv(&self, _delta: &Self::Tangent, v: Self::Tangent) -> Self::Tangent {
        v
    }
    /// The magnitude of each tangent component of x, for relative error control
    /// (|xᵢ| on a vector space, 1 for a rotation).
    fn magnitudes(&self) -> Self::Tangent;
    /// Every component finite.
    fn is_finite(&self) -> bool;
}

impl<const N: usize> OdeState for SVector<f64, N> {
    type Tangent = SVector<f64, N>;
    fn retract(&self, delta: &Self::Tangent) -> Self {
        self + delta
    }
    fn magnitudes(&self) -> Self::Tangent {
        self.abs()
    }
    fn is_finite(&self) -> bool {
        self.iter().all(|x| x.is_finite())
    }
}

/// A state with a scalar integral carried along, e.g. ∫V̇ dt next to the closed loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Augmented<X> {
    pub x: X,
    pub integral: f64,
}

/// The tangent of an [`Augmented`] state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AugmentedTangent<T> {
    pub dx: T,
    pub integrand: f64,
}

impl<T: Tangent> Tangent for AugmentedTangent<T> {
    const DIM: usize = T::DIM + 1;
    fn zero() -> Self {
        AugmentedTangent {
            dx: T::zero(),
            integrand: 0.0,
        }
    }
    fn axpy(&mut self, a: f64, x: &Self) {
        self.dx.axpy(a, &x.dx);
        self.integrand += a * x.integrand;
    }
    fn component(&self, i: usize) -> f64 {
        if i < T::DIM {
            self.dx.component(i)
        } else {
            self.integrand
        }
    }
}

impl<X: OdeState> OdeState for Augmented<X> {
    type Tangent = AugmentedTangent<X::Tangent>;
    fn retract(&self, d: &Self::Tangent) -> Self {
        Augmented {
            x: self.x.retract(&d.dx),
            integral: self.integral + d.integrand,
        }
    }
    fn dexp_inv(&self, d: &Self::Tangent, v: Self::Tangent) -> Self::Tangent {
        AugmentedTangent {
            dx: self.x.dexp_inv(&d.dx, v.dx),
            integrand: v.integrand,
        }
    }
    fn magnitudes(&self) -> Self::Tangent {
        AugmentedTangent {
            dx: self.x.magnitudes(),
            integrand: self.integral.abs(),
        }
    }
    fn is_finite(&self) -> bool {
        self.x.is_finite() && self.integral.is_finite()
    }
}

/// An explicit Runge–Kutta tableau with `S` stages and, for embedded pairs, the error weights
/// e = b − b̂.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tableau<const S: usize> {
    pub a: [[f64; S]; S],
    pub b: [f64; S],
    pub c: [f64; S],
    pub e: Option<[f64; S]>,
    /// Order of the propagated solution (b).
    pub order: u32,
    /// Order of the embedded solution (b̂); the step controller's exponent is 1/(this + 1).
    pub embedded_order: u32,
}

/// The classical fourth-order method.
pub const RK4: Tableau<4> = Tableau {
    a: [
        [0.0, 0.0, 0.0, 0.0],
        [0.5, 0.0, 0.0, 0.0],
        [0.0, 0.5, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ],
    b: [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
    c: [0.0, 0.5, 0.5, 1.0],
    e: None,
    order: 4,
    embedded_order: 0,
};

/// Dormand–Prince 5(4) (Hairer, Nørsett & Wanner, Table II.5.2), propagating the fifth-order
/// solution. The FSAL property is not used: the driver projects the state after each step.
pub const DOPRI5: Tableau<7> = Tableau {
    a: [
        [0.0; 7],
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
            0.0,
            0.0,
        ],
        [
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
            0.0,
        ],
    ],
    b: [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
        0.0,
    ],
    c: [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0],
    e: Some([
        35.0 / 384.0 - 5179.0 / 57600.0,
        0.0,
        500.0 / 1113.0 - 7571.0 / 16695.0,
        125.0 / 192.0 - 393.0 / 640.0,
        -2187.0 / 6784.0 + 92097.0 / 339200.0,
        11.0 / 84.0 - 187.0 / 2100.0,
        -1.0 / 40.0,
    ]),
    order: 5,
    embedded_order: 4,
};

/// One step of size h from (t, x): the new state and the local error estimate
/// h Σ eᵢ kᵢ (zero for a tableau without an embedded pair).
pub fn rk_step<X, E, F, const S: usize>(
    tab: &Tableau<S>,
    f: &mut F,
    t: f64,
    x: &X,
    h: f64,
) -> Result<(X, X::Tangent), E>
where
    X: OdeState,
    F: FnMut(f64, &X) -> Result<X::Tangent, E>,
{
    let mut k = [X::Tangent::zero(); S];
    for i in 0..S {
        if i == 0 {
            k[0] = f(t, x)?;
            continue;
        }
        let mut delta = X::Tangent::zero();
        for (j, kj) in k.iter().enumerate().take(i) {
            let a = tab.a[i][j];
            if a != 0.0 {
                delta.axpy(h * a, kj);
            }
        }
        let xi = x.retract(&delta);
        let v = f(t + tab.c[i] * h, &xi)?;
        k[i] = x.dexp_inv(&delta, v);
    }
    let mut delta = X::Tangent::zero();
    for (b, ki) in tab.b.iter().zip(&k) {
        if *b != 0.0 {
            delta.axpy(h * b, ki);
        }
    }
    let mut err = X::Tangent::zero();
    if let Some(e) = &tab.e {
        for (e, ki) in e.iter().zip(&k) {
            if *e != 0.0 {
                err.axpy(h * e, ki);
            }
        }
    }
    Ok((x.retract(&delta), err))
}

/// One classical RK4 step.
pub fn rk4_step<X, E, F>(f: &mut F, t: f64, x: &X, h: f64) -> Result<X, E>
where
    X: OdeState,
    F: FnMut(f64, &X) -> Result<X::Tangent, E>,
{
    rk_step(&RK4, f, t, x, h).map(|(x, _)| x)
}

/// The scaled RMS norm of an error estimate (Hairer, Nørsett & Wanner (II.4.11)):
/// √(Σ (errᵢ / (atol + rtol·max(|x₀ᵢ|, |x₁ᵢ|)))² / n). A step is accepted when it is ≤ 1.
pub fn error_norm<X: OdeState>(err: &X::Tangent, x0: &X, x1: &X, rtol: f64, atol: f64) -> f64 {
    let m0 = x0.magnitudes();
    let m1 = x1.magnitudes();
    let n = X::Tangent::DIM;
    let mut sum = 0.0;
    for i in 0..n {
        let scale = atol + rtol * m0.component(i).max(m1.component(i));
        let r = err.component(i) / scale;
        sum += r * r;
    }
    (sum / n as f64).sqrt()
}

/// Tolerances and step-size limits of the adaptive Dormand–Prince integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptive {
    pub rtol: f64,
    pub atol: f64,
    /// First trial step.
    pub h_init: f64,
    /// A step below this is an error ([`IntegrateError::StepSizeTooSmall`]).
    pub h_min: f64,
    pub h_max: f64,
    /// Safety factor of the step-size controller.
    pub safety: f64,
    /// Bounds on the step-size ratio per step.
    pub fac_min: f64,
    pub fac_max: f64,
}

impl Default for Adaptive {
    fn default() -> Self {
        Adaptive {
            rtol: 1e-8,
            atol: 1e-10,
            h_init: 1e-3,
            h_min: 1e-12,
            h_max: f64::INFINITY,
            safety: 0.9,
            fac_min: 0.2,
            fac_max: 5.0,
        }
    }
}

impl Adaptive {
    pub fn with_tolerances(rtol: f64, atol: f64) -> Self {
        Adaptive {
            rtol,
            atol,
            ..Adaptive::default()
        }
    }

    /// Whether the settings can work (positive tolerances and step limits).
    pub fn is_valid(&self) -> bool {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        (pos(self.rtol) || pos(self.atol))
            && self.rtol >= 0.0
            && self.atol >= 0.0
            && pos(self.h_init)
            && pos(self.h_min)
            && self.h_max > 0.0
            && pos(self.safety)
            && pos(self.fac_min)
            && self.fac_max > 1.0
    }

    /// The step-size factor after a step with scaled error `err` (order-5 pair: exponent 1/5).
    pub fn factor(&self, err: f64) -> f64 {
        if err == 0.0 {
            return self.fac_max;
        }
        (self.safety * err.powf(-1.0 / 5.0)).clamp(self.fac_min, self.fac_max)
    }

    /// Try one Dormand–Prince step of size h: `Ok(Step)` with the new state if accepted (error
    /// norm ≤ 1), and in either case the suggested next step size.
    pub fn try_step<X, E, F>(&self, f: &mut F, t: f64, x: &X, h: f64) -> Result<Trial<X>, E>
    where
        X: OdeState,
        F: FnMut(f64, &X) -> Result<X::Tangent, E>,
    {
        let (x1, err) = rk_step(&DOPRI5, f, t, x, h)?;
        let norm = if x1.is_finite() {
            error_norm(&err, x, &x1, self.rtol, self.atol)
        } else {
            f64::INFINITY
        };
        let norm = if norm.is_nan() { f64::INFINITY } else { norm };
        let h_next = (h * self.factor(norm)).min(self.h_max);
        Ok(Trial {
            accepted: norm <= 1.0,
            x: x1,
            error: norm,
            h_next,
        })
    }
}

/// The result of one trial step of an adaptive method.
#[derive(Clone, Debug)]
pub struct Trial<X> {
    pub accepted: bool,
    /// The new state (meaningful only if accepted).
    pub x: X,
    /// The scaled error norm.
    pub error: f64,
    /// The suggested size of the next step (or of the retry).
    pub h_next: f64,
}

/// Why an integration stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IntegrateError<E> {
    /// The vector field failed.
    Field(E),
    /// The state became non-finite at time t.
    NonFinite { t: f64 },
    /// The adaptive step fell below h_min at time t.
    StepSizeTooSmall { t: f64, h: f64 },
}

impl<E> From<E> for IntegrateError<E> {
    fn from(e: E) -> Self {
        IntegrateError::Field(e)
    }
}

/// Counters of an integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    pub accepted: usize,
    pub rejected: usize,
    pub evaluations: usize,
}

/// Integrate from (t0, x0) to t1 with `n` RK4 steps of equal size.
pub fn integrate_rk4<X, E, F>(
    f: &mut F,
    t0: f64,
    x0: &X,
    t1: f64,
    n: usize,
) -> Result<X, IntegrateError<E>>
where
    X: OdeState,
    F: FnMut(f64, &X) -> Result<X::Tangent, E>,
{
    let n = n.max(1);
    let h = (t1 - t0) / n as f64;
    let mut x = x0.clone();
    for i in 0..n {
        let t = t0 + i as f64 * h;
        x = rk4_step(f, t, &x, h)?;
        if !x.is_finite() {
            return Err(IntegrateError::NonFinite { t: t + h });
        }
    }
    Ok(x)
}

/// Integrate from (t0, x0) to t1 (> t0) with the adaptive Dormand–Prince 5(4) pair, landing
/// exactly on t1.
pub fn integrate_dopri5<X, E, F>(
    opts: &Adaptive,
    f: &mut F,
    t0: f64,
    x0: &X,
    t1: f64,
) -> Result<(X, Stats), IntegrateError<E>>
where
    X: OdeState,
    F: FnMut(f64, &X) -> Result<X::Tangent, E>,
{
    let mut stats = Stats::default();
    let mut t = t0;
    let mut x = x0.clone();
    let mut h = opts.h_init.min(opts.h_max);
    while t < t1 {
        let last = t + h >= t1;
        let step = if last { t1 - t } else { h };
        let trial = opts.try_step(f, t, &x, step)?;
        stats.evaluations += DOPRI5.b.len();
        if trial.accepted {
            stats.accepted += 1;
            x = trial.x;
            t = if last { t1 } else { t + step };
            if !x.is_finite() {
                return Err(IntegrateError::NonFinite { t });
            }
        } else {
            stats.rejected += 1;
        }
        h = trial.h_next;
        if h < opts.h_min && t < t1 {
            return Err(IntegrateError::StepSizeTooSmall { t, h });
        }
    }
    Ok((x, stats))
}
