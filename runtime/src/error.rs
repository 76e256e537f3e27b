//! Typed errors of the controllers: each carries the offending value.

use thiserror::Error;

/// A parameter that cannot give a working controller.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[error("invalid parameter `{name}` = {value}: {requirement}")]
pub struct ParamError {
    pub name: &'static str,
    pub value: f64,
    pub requirement: &'static str,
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
