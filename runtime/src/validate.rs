//! Checks shared by the controllers: finite inputs, parameters, unit vectors, rotations.

use crate::error::{ControlError, ParamError};
use crate::law::{Law, PositionLaw, Shaping};
use nalgebra::{Matrix3, SVector, Vector3};

// Without std, f64's sqrt, powi and asin are ComplexField's (libm through simba); with std
// the inherent methods take precedence.
#[cfg(not(feature = "std"))]
use nalgebra::ComplexField as _;

/// Tolerances and thresholds of the input checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// |‖r‖ − 1| allowed for unit vectors (r_l).
    pub unit: f64,
    /// max |RᵀR − I| allowed for rotation matrices.
    pub orthonormal: f64,
    /// |ω_l·r_l| allowed, relative to max(1, ‖ω_l‖).
    pub perpendicular: f64,
    /// ‖U‖ (or ‖U_l‖) below which r* = U/‖U‖ is refused (free fall).
    pub min_force: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            unit: 1e-6,
            orthonormal: 1e-6,
            perpendicular: 1e-6,
            min_force: 1e-3,
        }
    }
}

pub fn positive(name: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParamError::Invalid {
            name,
            value,
            requirement: "must be finite and > 0",
        })
    }
}

pub fn finite_param(name: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ParamError::Invalid {
            name,
            value,
            requirement: "must be finite",
        })
    }
}

/// k₁, k₂ > 0 and 4k₁ > k₂² for the linear law (rule 1 of §3.2); k > 0 for the bounded law.
pub fn law(law: &PositionLaw) -> Result<(), ParamError> {
    match *law {
        PositionLaw::Linear { k1, k2 } => {
            positive("k1", k1)?;
            positive("k2", k2)?;
            if 4.0 * k1 > k2 * k2 {
                Ok(())
            } else {
                Err(ParamError::Invalid {
                    name: "k2",
                    value: k2,
                    requirement: "needs 4·k1 > k2² (rule 1 of §3.2: V positive definite)",
                })
            }
        }
        PositionLaw::Bounded { k, .. } => positive("k", k),
    }
}

/// The generated instance that `find` gave for the law, or why there is none.
pub fn instance<I>(
    system: &'static str,
    law: &PositionLaw,
    found: Option<I>,
) -> Result<I, ParamError> {
    found.ok_or(ParamError::NoInstance {
        system,
        law: law.law(),
        shaping: law.shaping(),
    })
}

/// The generated instance of a law: `find(law, shaping)` of a system's `Instance`.
pub type Find<I> = fn(Law, Option<Shaping>) -> Option<I>;

pub fn finite<const N: usize>(
    field: &'static str,
    v: &SVector<f64, N>,
) -> Result<(), ControlError> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(&value) => Err(ControlError::NonFinite { field, value }),
        None => Ok(()),
    }
}

pub fn finite_scalar(field: &'static str, value: f64) -> Result<(), ControlError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ControlError::NonFinite { field, value })
    }
}

pub fn unit(field: &'static str, v: &Vector3<f64>, tol: &Tolerances) -> Result<(), ControlError> {
    let norm = v.norm();
    if (norm - 1.0).abs() <= tol.unit {
        Ok(())
    } else {
        Err(ControlError::NotUnit {
            field,
            norm,
            tolerance: tol.unit,
        })
    }
}

pub fn rotation(r: &Matrix3<f64>, tol: &Tolerances) -> Result<(), ControlError> {
    if let Some(&value) = r.iter().find(|x| !x.is_finite()) {
        return Err(ControlError::NonFinite { field: "R", value });
    }
    let deviation = (r.transpose() * r - Matrix3::identity()).amax();
    let det = r.determinant();
    if deviation <= tol.orthonormal && det > 0.0 {
        Ok(())
    } else {
        Err(ControlError::NotRotation {
            deviation,
            det,
            tolerance: tol.orthonormal,
        })
    }
}

pub fn perpendicular(
    omega: &Vector3<f64>,
    r: &Vector3<f64>,
    tol: &Tolerances,
) -> Result<(), ControlError> {
    // Compared with ω_l scaled to max |ω_l,i| ≤ 1: unscaled, ‖ω_l‖ overflows to inf for
    // components above ~1e154 and the tolerance with it, so that any ω_l (even one along r_l)
    // passed. Below the scale 1 the computation is the unscaled one.
    let scale = omega.amax().max(1.0);
    let scaled = omega / scale;
    let dot_scaled = scaled.dot(r);
    let tolerance_scaled = tol.perpendicular * scaled.norm().max(1.0 / scale);
    if dot_scaled.abs() <= tolerance_scaled {
        Ok(())
    } else {
        Err(ControlError::NotPerpendicular {
            dot: dot_scaled * scale,
            tolerance: tolerance_scaled * scale,
        })
    }
}

/// ‖force‖ ≥ the threshold. A non-finite component is an overflow of the chain
/// (`NonFiniteOutput`), not free fall: its NaN norm failed `norm >= threshold`.
pub fn min_force(field: &'static str, force: &[f64], tol: &Tolerances) -> Result<(), ControlError> {
    finite_output(field, force)?;
    let norm = force.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm >= tol.min_force {
        Ok(())
    } else {
        Err(ControlError::SingularForce {
            field,
            norm,
            threshold: tol.min_force,
        })
    }
}

/// Every component of an output is finite, or the output's name is the error.
pub fn finite_output(field: &'static str, values: &[f64]) -> Result<(), ControlError> {
    match values.iter().find(|x| !x.is_finite()) {
        Some(&value) => Err(ControlError::NonFiniteOutput { field, value }),
        None => Ok(()),
    }
}
