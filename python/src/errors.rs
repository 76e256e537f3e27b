//! The runtime's typed errors as the Python exceptions of `slung/errors.py`, with the same
//! messages and their fields as attributes.

use pyo3::prelude::*;
use pyo3::IntoPyObjectExt;
use slung_runtime::{ControlError, EstimatorError, ParamError};
use slung_sim::experiment::ExperimentError;

/// An exception of `slung.errors` by class name, with the message and attributes.
fn raise(py: Python<'_>, class: &str, message: String, attrs: &[(&str, Py<PyAny>)]) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let cls = py.import("slung.errors")?.getattr(class)?;
        let e = cls.call1((message.clone(),))?;
        for (name, value) in attrs {
            e.setattr(*name, value)?;
        }
        Ok(PyErr::from_value(e))
    };
    build().unwrap_or_else(|e| e)
}

fn obj<'py, T: IntoPyObjectExt<'py>>(py: Python<'py>, v: T) -> Py<PyAny> {
    v.into_py_any(py).unwrap_or_else(|_| py.None())
}

/// `slung.ParamError` with `name` (the parameter at fault), `value` and `requirement`.
pub fn param(py: Python<'_>, e: ParamError) -> PyErr {
    let (value, requirement) = match e {
        ParamError::Invalid {
            value, requirement, ..
        } => (obj(py, value), obj(py, requirement)),
        ParamError::NoInstance { .. } => (py.None(), py.None()),
    };
    let attrs = [
        ("name", obj(py, e.name())),
        ("value", value),
        ("requirement", requirement),
    ];
    raise(py, "ParamError", e.to_string(), &attrs)
}

/// A parameter refused before it reaches the runtime (a shaping set or interface name).
/// The interface named `name` among `all` (a runtime's `Interface::ALL`, spelt by `name_of`),
/// else `slung.ParamError` naming `interface` and listing the names.
pub fn interface_named<I: Copy>(
    py: Python<'_>,
    all: &[I],
    name_of: fn(I) -> &'static str,
    name: &str,
) -> PyResult<I> {
    all.iter()
        .copied()
        .find(|&i| name_of(i) == name)
        .ok_or_else(|| {
            let names: Vec<&str> = all.iter().map(|&i| name_of(i)).collect();
            param_name(
                py,
                "interface",
                format!("unknown interface `{name}` ({})", names.join(", ")),
            )
        })
}

pub fn param_name(py: Python<'_>, name: &str, message: String) -> PyErr {
    let attrs = [
        ("name", obj(py, name)),
        ("value", py.None()),
        ("requirement", py.None()),
    ];
    raise(py, "ParamError", message, &attrs)
}

/// An experiment refused (`slung.simulate`, `slung.Experiment`): `slung.ParamError` with the
/// library's message, `name` the dotted key where the library names one (None otherwise: an
/// unknown key or a value of the wrong type, which the message names, or a controller that
/// refuses its parameters).
pub fn experiment(py: Python<'_>, e: ExperimentError) -> PyErr {
    let attrs = [
        ("name", obj(py, e.key())),
        ("value", py.None()),
        ("requirement", py.None()),
    ];
    raise(py, "ParamError", e.to_string(), &attrs)
}

/// The subclass of `slung.ControlError` of the variant, with its fields as attributes.
pub fn control(py: Python<'_>, e: ControlError) -> PyErr {
    control_of(py, e, "omega_l")
}

/// [`control`] for a controller whose rope rates are the argument `omega` (the team's: ω_i ⊥ r_i).
#[cfg(feature = "team")]
pub fn control_team(py: Python<'_>, e: ControlError) -> PyErr {
    control_of(py, e, "omega")
}

/// [`control`], `NotPerpendicular`'s `field` the argument of the rope's rate.
fn control_of(py: Python<'_>, e: ControlError, rate: &str) -> PyErr {
    let (class, attrs) = match e {
        ControlError::NonFinite { field, value } => (
            "NonFiniteInput",
            vec![("field", obj(py, field)), ("value", obj(py, value))],
        ),
        ControlError::SingularForce {
            field,
            norm,
            threshold,
        } => (
            "SingularForce",
            vec![
                ("field", obj(py, field)),
                ("norm", obj(py, norm)),
                ("threshold", obj(py, threshold)),
            ],
        ),
        ControlError::NotUnit {
            field,
            norm,
            tolerance,
        } => (
            "NotUnit",
            vec![
                ("field", obj(py, field)),
                ("norm", obj(py, norm)),
                ("tolerance", obj(py, tolerance)),
            ],
        ),
        ControlError::NotRotation {
            deviation,
            det,
            tolerance,
        } => (
            "NotRotation",
            vec![
                ("field", obj(py, "R")),
                ("deviation", obj(py, deviation)),
                ("det", obj(py, det)),
                ("tolerance", obj(py, tolerance)),
            ],
        ),
        ControlError::NotPerpendicular { dot, tolerance } => (
            "NotPerpendicular",
            vec![
                ("field", obj(py, rate)),
                ("dot", obj(py, dot)),
                ("tolerance", obj(py, tolerance)),
            ],
        ),
        ControlError::NonFiniteOutput { field, value } => (
            "NonFiniteOutput",
            vec![("field", obj(py, field)), ("value", obj(py, value))],
        ),
    };
    raise(py, class, e.to_string(), &attrs)
}

/// The rope estimator's refusals: a parameter or a step (`dt`) as `slung.ParamError`, an input
/// as the `slung.ControlError` of its kind, a covariance that is not one as
/// `slung.InvalidCovariance`, a measurement beyond the gate as `slung.MeasurementRejected`
/// (`sensor`, `nis`, `gate`), a singular innovation or a result that is not finite as
/// `slung.EstimatorError`. The filter is unchanged after each.
pub fn estimator(py: Python<'_>, e: EstimatorError) -> PyErr {
    let message = e.to_string();
    match e {
        EstimatorError::Param(p) => param(py, p),
        EstimatorError::Input(c) => control(py, c),
        EstimatorError::Step { dt } => {
            let attrs = [
                ("name", obj(py, "dt")),
                ("value", obj(py, dt)),
                ("requirement", obj(py, "must be finite and > 0")),
            ];
            raise(py, "ParamError", message, &attrs)
        }
        EstimatorError::Covariance {
            asymmetry,
            smallest_eigenvalue,
        } => {
            let attrs = [
                ("asymmetry", obj(py, asymmetry)),
                ("smallest_eigenvalue", obj(py, smallest_eigenvalue)),
            ];
            raise(py, "InvalidCovariance", message, &attrs)
        }
        EstimatorError::Rejected { sensor, nis, gate } => {
            let attrs = [
                ("sensor", obj(py, sensor.to_string())),
                ("nis", obj(py, nis)),
                ("gate", obj(py, gate)),
            ];
            raise(py, "MeasurementRejected", message, &attrs)
        }
        EstimatorError::Singular { sensor } => {
            let attrs = [("sensor", obj(py, sensor.to_string()))];
            raise(py, "EstimatorError", message, &attrs)
        }
        EstimatorError::Diverged { during } => {
            let attrs = [("during", obj(py, during))];
            raise(py, "EstimatorError", message, &attrs)
        }
    }
}
