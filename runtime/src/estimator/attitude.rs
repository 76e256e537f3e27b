//! A complementary filter for the vehicle's attitude: the gyro's rate integrated on SO(3),
//! pulled towards the attitude estimate the vehicle reports with a first-order cut-off. The
//! rope estimator reads R in every model (the thrust's direction, the accelerometer's frame);
//! an attitude with white jitter makes those models' Jacobians noisy, which the filter would
//! take for information.

use nalgebra::{Matrix3, Rotation3, Vector3};

// Without std, f64's exp is ComplexField's (libm through simba).
#[cfg(not(feature = "std"))]
use nalgebra::ComplexField as _;

/// R̂ ← R̂ exp(½(Ωₖ₋₁ + Ωₖ) dt), then R̂ ← R̂ exp(α log(R̂ᵀ R_measured)) with α = 1 − e^(−2π f_c dt).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeSmoother {
    cutoff_hz: f64,
    /// The smoothed attitude and the gyro's rate at the last call.
    last: Option<(Rotation3<f64>, Vector3<f64>)>,
}

impl AttitudeSmoother {
    /// With the cut-off frequency f_c (Hz): below it the reported attitude, above it the gyro.
    pub fn new(cutoff_hz: f64) -> Self {
        AttitudeSmoother {
            cutoff_hz,
            last: None,
        }
    }

    /// One step of `dt` with the body rate `gyro` (rad/s, body frame), then the pull towards
    /// `measured` (a rotation matrix, body → world, as the rope estimator's inputs are
    /// checked to be); the smoothed attitude. The first call returns `measured` itself.
    pub fn update(
        &mut self,
        gyro: &Vector3<f64>,
        dt: f64,
        measured: &Matrix3<f64>,
    ) -> Matrix3<f64> {
        let measured = Rotation3::from_matrix_unchecked(*measured);
        let next = match self.last {
            None => measured,
            Some((r, previous)) => {
                // The rate over the step by the trapezoid rule: the rate at its end alone
                // leaves a drift of Ω̇ dt/2 that a low cut-off lets pile up.
                let predicted = r * Rotation3::from_scaled_axis((previous + gyro) * (0.5 * dt));
                let alpha = 1.0 - (-core::f64::consts::TAU * self.cutoff_hz * dt).exp();
                let pull = (predicted.inverse() * measured).scaled_axis() * alpha;
                predicted * Rotation3::from_scaled_axis(pull)
            }
        };
        self.last = Some((next, *gyro));
        *next.matrix()
    }
}
