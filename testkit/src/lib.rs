//! The test kit shared by every test of the workspace that compares numbers.
//!
//! - [`rel_err`], [`rel_err_slice`], [`scaled_err`]: relative errors that are NaN when either
//!   side has a NaN
//!   (`f64::max` drops a NaN, so an error folded with it scores a NaN output as 0);
//! - [`nan_max`], [`amax`]: the NaN-propagating maximum they are built on, and [`within`]
//!   (err ≤ tol, false for NaN) and [`worse`] (NaN worse than any number);
//! - [`MaxErr`]: the worst error of a named check over many samples, with where it happened,
//!   failing on any error above its tolerance and on any NaN; [`assert_all`] reports several;
//! - [`assert_close!`], [`assert_all_close!`]: one comparison, failing on NaN;
//! - [`Rng`]: the seeded xorshift64* generator of the tests (the same seed gives the same
//!   samples in every file).

mod err;
mod rng;

pub use err::{
    amax, assert_all, nan_max, rel_err, rel_err_slice, scaled_err, within, worse, MaxErr,
};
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
