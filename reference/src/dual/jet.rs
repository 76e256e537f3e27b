//! Time jets: a quantity along the closed loop near t₀, x(t₀ + ε), as a truncated Taylor series
//! in ε carried by a dual number. `Dual64` holds (x, ẋ), `Dual2_64` holds (x, ẋ, ẍ); any
//! formula evaluated at them returns its own value and time derivatives by the chain rule.

use nalgebra::Vector3;
use num_dual::{Dual2_64, Dual64};

use super::Scalar;

/// ‖v‖ over any scalar type.
pub fn norm<D: Scalar>(v: &Vector3<D>) -> D {
    v.dot(v).sqrt()
}

/// x(t₀ + ε) = x + ẋε.
pub fn first_order(x: &Vector3<f64>, x_dot: &Vector3<f64>) -> Vector3<Dual64> {
    x.zip_map(x_dot, Dual64::new)
}

/// x(t₀ + ε) = x + ẋε + ẍε²/2.
pub fn second_order(
    x: &Vector3<f64>,
    x_dot: &Vector3<f64>,
    x_ddot: &Vector3<f64>,
) -> Vector3<Dual2_64> {
    Vector3::from_fn(|i, _| Dual2_64::new(x[i], x_dot[i], x_ddot[i]))
}

/// The value x(t₀).
pub fn value<D: Scalar>(x: &Vector3<D>) -> Vector3<f64> {
    x.map(|c| c.re())
}

/// ẋ(t₀) from a first-order jet.
pub fn rate(x: &Vector3<Dual64>) -> Vector3<f64> {
    x.map(|c| c.eps)
}

/// (x, ẋ, ẍ) at t₀ from a second-order jet.
pub fn derivatives(x: &Vector3<Dual2_64>) -> [Vector3<f64>; 3] {
    [x.map(|c| c.re), x.map(|c| c.v1), x.map(|c| c.v2)]
}

/// The first-order jet of x from its second-order one: x + ẋε.
pub fn truncate(x: Dual2_64) -> Dual64 {
    Dual64::new(x.re, x.v1)
}

/// [`truncate`] on each component.
pub fn truncate_vec(x: &Vector3<Dual2_64>) -> Vector3<Dual64> {
    x.map(truncate)
}

/// The first-order jet of ẋ from the second-order jet of x: ẋ + ẍε.
pub fn differentiate_vec(x: &Vector3<Dual2_64>) -> Vector3<Dual64> {
    x.map(|c| Dual64::new(c.v1, c.v2))
}
