/// The derivative at 0 of `f` by the fourth-order central stencil
/// (8(f(h) − f(−h)) − (f(2h) − f(−2h)))/(12h): error O(h⁴) where f is smooth. A derivative
/// along a flow may be taken along the line x + s ẋ (the same derivative at 0).
pub fn central_difference(f: impl Fn(f64) -> f64, h: f64) -> f64 {
    (8.0 * (f(h) - f(-h)) - (f(2.0 * h) - f(-2.0 * h))) / (12.0 * h)
}

#[cfg(test)]
mod tests {
    #[test]
    fn fourth_order() {
        let e = |h: f64| (super::central_difference(f64::exp, h) - 1.0).abs();
        assert!(e(1e-2) < 1e-9 && e(1e-2) / e(2e-2) < 1.0 / 12.0);
    }
}
