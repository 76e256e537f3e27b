//! The `f64` functions that core lacks, from `libm`, for builds without `std` (flight
//! computers). With `std` the inherent methods are used, so a std build computes as before.

/// `x.sqrt()`, `x.powi(n)` and `x.asin()` without std: import it as `use crate::float::F64Ext as _;`
/// under `#[cfg(not(feature = "std"))]`.
pub(crate) trait F64Ext {
    fn sqrt(self) -> f64;
    fn powi(self, n: i32) -> f64;
    fn asin(self) -> f64;
}

impl F64Ext for f64 {
    fn sqrt(self) -> f64 {
        libm::sqrt(self)
    }

    /// Exponentiation by squaring, as LLVM expands `powi` by a constant.
    fn powi(self, n: i32) -> f64 {
        let mut base = self;
        let mut e = n.unsigned_abs();
        let mut acc = 1.0;
        while e > 0 {
            if e & 1 == 1 {
                acc *= base;
            }
            base *= base;
            e >>= 1;
        }
        if n < 0 {
            1.0 / acc
        } else {
            acc
        }
    }

    fn asin(self) -> f64 {
        libm::asin(self)
    }
}
