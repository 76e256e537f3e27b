//! Typed errors of the controllers: each carries the offending value.

use thiserror::Error;

use slung_generated::{Law, Shaping};

/// A parameter that cannot give a working controller.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ParamError {
    #[error("invalid parameter `{name}` = {value}: {requirement}")]
    Invalid {
        name: &'static str,
        value: f64,
        requirement: &'static str,
    },
    /// The derivations define the law and the shaping set, but this system's `#[system(…)]`
    /// does not instantiate them together.
    #[error(
        "`{system}` has no instance for law `{law}`{}: add it to the system's lists in derivations/ and run `cargo regen`",
        WithShaping(*shaping)
    )]
    NoInstance {
        system: &'static str,
        law: Law,
        shaping: Option<Shaping>,
    },
}

impl ParamError {
    /// The parameter at fault (`shaping`, or `law` for the linear law, when the system has
    /// no instance).
    pub fn name(&self) -> &'static str {
        match self {
            ParamError::Invalid { name, .. } => name,
            ParamError::NoInstance {
                shaping: Some(_), ..
            } => "shaping",
            ParamError::NoInstance { shaping: None, .. } => "law",
        }
    }
}

/// ` with shaping set `s`` when there is a shaping set, nothing otherwise: the part of
/// [`ParamError::NoInstance`]'s message that depends on it, written without allocating.
struct WithShaping(Option<Shaping>);

impl core::fmt::Display for WithShaping {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.0 {
            Some(s) => write!(f, " with shaping set `{s}`"),
            None => Ok(()),
        }
    }
}

/// Why a control command could not be computed for a state.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ControlError {
    #[error("non-finite input `{field}` = {value}")]
    NonFinite { field: &'static str, value: f64 },
    #[error("‖{field}‖ = {norm:e} is below {threshold:e}: free fall, r* is undefined (§3.3)")]
    SingularForce {
        field: &'static str,
        norm: f64,
        threshold: f64,
    },
    #[error("`{field}` is not a unit vector: ‖{field}‖ = {norm} (tolerance {tolerance:e})")]
    NotUnit {
        field: &'static str,
        norm: f64,
        tolerance: f64,
    },
    #[error("R is not a rotation: max |RᵀR − I| = {deviation:e}, det R = {det} (tolerance {tolerance:e})")]
    NotRotation {
        deviation: f64,
        det: f64,
        tolerance: f64,
    },
    #[error("ω_l is not perpendicular to r_l: ω_l·r_l = {dot:e} (tolerance {tolerance:e})")]
    NotPerpendicular { dot: f64, tolerance: f64 },
    #[error(
        "the command `{field}` overflowed to {value} (state too far from the reference for f64)"
    )]
    NonFiniteOutput { field: &'static str, value: f64 },
}

/// Why the rope estimator refused a call; the filter is then as it was before it.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum EstimatorError {
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A non-finite number, a rotation that is not one, a direction that is not unit.
    #[error(transparent)]
    Input(#[from] ControlError),
    #[error("the step dt = {dt} s must be finite and > 0")]
    Step { dt: f64 },
    #[error("the covariance is not symmetric positive semi-definite: asymmetry {asymmetry:e}, smallest eigenvalue {smallest_eigenvalue:e} (both relative to its largest entry)")]
    Covariance {
        asymmetry: f64,
        smallest_eigenvalue: f64,
    },
    /// An innovation too unlikely for the covariance: an outlier, or a filter gone wrong.
    #[error("{sensor} measurement refused: its NIS {nis:e} is above the gate {gate}")]
    Rejected {
        sensor: crate::estimator::Sensor,
        nis: f64,
        gate: f64,
    },
    #[error("{sensor} update: the innovation covariance is not positive definite")]
    Singular { sensor: crate::estimator::Sensor },
    #[error("{during}: the result is not finite")]
    Diverged { during: &'static str },
}
