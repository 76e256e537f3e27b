//! The test kit shared by every test of the workspace that compares numbers.
//!
//! - [`rel_err`], [`rel_err_slice`], [`scaled_err`]: relative errors that are NaN when either
//!   side has a NaN (`f64::max`, and nalgebra's `amax`, drop a NaN, so an error folded with
//!   them scores a NaN output as 0);
//! - [`nan_max`], [`amax`]: the NaN-propagating maximum they are built on; [`within`]
//!   (err ≤ tol, false for NaN) and [`worse`] (NaN is worse than any number);
//! - [`MaxErr`]: the worst error of a named check over many samples, with where it happened,
//!   failing on any error above its tolerance and on any NaN; [`Checks`], the named checks of
//!   one test; [`assert_all`] reports several results;
//! - [`assert_close!`], [`assert_all_close!`]: one comparison, failing on NaN;
//! - [`central_difference`]: a fourth-order central difference of a derivative at 0;
//! - [`Rng`]: the seeded xorshift64* generator of the tests (the same seed gives the same
//!   samples in every file);
//! - [`rotation`]: random small rotations, one with a given thrust axis, their product.
//!
//! ```
//! use slung_testkit::{assert_close, rel_err, MaxErr, Rng};
//!
//! let mut rng = Rng::new(7);
//! let mut check = MaxErr::new("sin² + cos² = 1", 1e-15);
//! for i in 0..1000 {
//!     let x = rng.uniform(-10.0, 10.0);
//!     let one = x.sin().powi(2) + x.cos().powi(2);
//!     check.add(rel_err(one, 1.0, 1.0), || format!("sample {i}: x = {x}"));
//! }
//! check.check(); // prints the worst error; panics if one is above 1e-15 or NaN
//! assert_close!(2.0_f64.sqrt().powi(2), 2.0, 1e-15);
//!
//! check.add(rel_err(f64::NAN, 1.0, 1.0), || "a NaN output".into());
//! assert!(check.worst().is_nan() && check.result().is_err());
//! ```

mod err;
mod fd;
mod rng;
pub mod rotation;

pub use err::{
    amax, assert_all, nan_max, rel_err, rel_err_slice, scaled_err, within, worse, Checks, MaxErr,
};
pub use fd::central_difference;
pub use rng::Rng;

/// Asserts `rel_err(actual, expected, 1.0) <= tol`, i.e. |a − e| ≤ tol·max(1, |e|): fails when
/// either side is NaN. An optional format string and arguments describe the point.
#[macro_export]
macro_rules! assert_close {
    ($actual:expr, $expected:expr, $tol:expr $(,)?) => {
        $crate::assert_close!($actual, $expected, $tol, "")
    };
    ($actual:expr, $expected:expr, $tol:expr, $($arg:tt)+) => {{
        let (actual, expected, tol): (f64, f64, f64) = ($actual, $expected, $tol);
        let err = $crate::rel_err(actual, expected, 1.0);
        if !$crate::within(err, tol) {
            panic!(
                "assert_close!({}, {}) failed: {actual:e} against {expected:e}, relative error \
                 {err:e} > {tol:e} {}",
                stringify!($actual),
                stringify!($expected),
                format_args!($($arg)+)
            );
        }
    }};
}

/// Asserts `rel_err_slice(actual, expected, 1.0) <= tol` for two slices of the same length:
/// max |aᵢ − eᵢ| ≤ tol·max(1, max |eᵢ|), failing when any component is NaN.
#[macro_export]
macro_rules! assert_all_close {
    ($actual:expr, $expected:expr, $tol:expr $(,)?) => {
        $crate::assert_all_close!($actual, $expected, $tol, "")
    };
    ($actual:expr, $expected:expr, $tol:expr, $($arg:tt)+) => {{
        let (actual, expected, tol): (&[f64], &[f64], f64) = (&$actual[..], &$expected[..], $tol);
        let err = $crate::rel_err_slice(actual, expected, 1.0);
        if !$crate::within(err, tol) {
            panic!(
                "assert_all_close!({}, {}) failed: {actual:?} against {expected:?}, relative \
                 error {err:e} > {tol:e} {}",
                stringify!($actual),
                stringify!($expected),
                format_args!($($arg)+)
            );
        }
    }};
}
