//! The measurement update: Joseph form, gated by the innovation's NIS, committed only when
//! every number of the result is finite; and the injection of the error into the state.

use super::{
    covariance, sphere, ErrorVector, Errors, Models, RopeEstimator, Sensor, State, ERROR_DIM,
};
use crate::error::EstimatorError;
use nalgebra::{SMatrix, SVector};

/// What an update saw: the residual (measurement − prediction) and its normalized square
/// yᵀS⁻¹y (NIS), χ²-distributed with M degrees of freedom when the filter is consistent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Innovation<const M: usize> {
    pub residual: SVector<f64, M>,
    pub nis: f64,
    /// Whether the update was applied: an accelerometer sample that calls for the other
    /// mode of the rope (slack or taut) is held until `mode_samples` in a row have.
    pub applied: bool,
}

impl<Src: Models> RopeEstimator<Src> {
    /// The update by a residual y = z − h(x̂) with Jacobian H and noise covariance R:
    /// S = HPHᵀ + R, K = PHᵀS⁻¹, δx = K y, P = (I − KH) P (I − KH)ᵀ + K R Kᵀ (Joseph's form,
    /// which keeps P symmetric positive semi-definite where the short form loses it to
    /// rounding), then δx injected. Refused, with the filter unchanged, when S is not positive
    /// definite, the NIS exceeds the gate or the result is not finite.
    pub(super) fn update<const M: usize>(
        &mut self,
        residual: SVector<f64, M>,
        h: &SMatrix<f64, M, ERROR_DIM>,
        r: &SMatrix<f64, M, M>,
        sensor: Sensor,
    ) -> Result<Innovation<M>, EstimatorError> {
        self.update_if(residual, h, r, sensor, true)
    }

    /// [`update`](Self::update), or with `apply` false only its innovation (nothing changes).
    pub(super) fn update_if<const M: usize>(
        &mut self,
        residual: SVector<f64, M>,
        h: &SMatrix<f64, M, ERROR_DIM>,
        r: &SMatrix<f64, M, M>,
        sensor: Sensor,
        apply: bool,
    ) -> Result<Innovation<M>, EstimatorError> {
        let p = &self.covariance;
        let ph = p * h.transpose();
        let s = h * ph + r;
        let s = (s + s.transpose()) * 0.5;
        let chol = s.cholesky().ok_or(EstimatorError::Singular { sensor })?;
        let nis = residual.dot(&chol.solve(&residual));
        if !nis.is_finite() {
            return Err(EstimatorError::Diverged { during: "update" });
        }
        if !apply {
            return Ok(Innovation {
                residual,
                nis,
                applied: false,
            });
        }
        if nis > self.params.gate {
            return Err(EstimatorError::Rejected {
                sensor,
                nis,
                gate: self.params.gate,
            });
        }
        let (gain, mut posterior) = covariance::joseph(p, &ph, h, r, &chol);
        let delta = gain * residual;
        // x̂ ⊕ δ, and the covariance carried to the new estimate's error coordinates,
        // P ← J P Jᵀ with J = T(x̂ ⊕ δ) E(x̂) (the reset Jacobian: the tangent bases differ
        // between the two). Committed only when every number is finite.
        let state = self.retract(&delta);
        let block = covariance::reset_block(&self.errors(), &Errors::at(&state));
        covariance::reset(&mut posterior, &block);
        if !posterior.iter().all(|x| x.is_finite()) || !super::finite_state(&state) {
            return Err(EstimatorError::Diverged { during: "update" });
        }
        self.state = state;
        self.covariance = posterior;
        Ok(Innovation {
            residual,
            nis,
            applied: true,
        })
    }

    /// x̂ ⊕ δ: additive for p, v, b_a, s, d; r_l turned by B δθ (exactly unit), ω_l moved by
    /// B δw and made ⊥ the new r_l. The state an error δ describes (see [`RopeEstimator::error_to`], its inverse
    /// to first order).
    pub fn retract(&self, delta: &ErrorVector) -> State {
        use super::index::*;
        let basis = sphere::tangent_basis(&self.state.r_l);
        let mut x = self.state;
        x.p += delta.fixed_rows::<3>(P);
        x.v += delta.fixed_rows::<3>(V);
        x.r_l = sphere::rotate(&x.r_l, &(basis * delta.fixed_rows::<2>(ROPE)));
        let omega = x.omega_l + basis * delta.fixed_rows::<2>(RATE);
        x.omega_l = sphere::tangent_part(&omega, &x.r_l);
        x.accel_bias += delta.fixed_rows::<3>(BIAS);
        x.thrust_scale += delta[SCALE];
        x.d += delta.fixed_rows::<3>(DISTURBANCE);
        x.vehicle_accel += delta.fixed_rows::<3>(VEHICLE);
        x
    }
}
