//! A build without the `team` feature: `slung.LoadTeamController` and `slung.LoadTeamEstimates`
//! exist (so `import slung` and the stubs are the same) and refuse to be built, naming the
//! feature; `slung.TEAM` is False.

use crate::errors;
use pyo3::prelude::*;

const WITHOUT: &str =
    "this build of slung has no team: build it with the `team` feature (the default)";

/// The team's interfaces (`slung.TEAM_INTERFACES`): none in this build.
pub fn interface_names() -> Vec<&'static str> {
    Vec::new()
}

/// Not in this build.
#[pyclass(frozen, module = "slung")]
pub struct LoadTeamController;

#[pymethods]
impl LoadTeamController {
    #[new]
    #[pyo3(signature = (**_kwargs))]
    fn new(py: Python<'_>, _kwargs: Option<&Bound<'_, pyo3::types::PyDict>>) -> PyResult<Self> {
        Err(errors::param_name(py, "vehicles", WITHOUT.into()))
    }
}

/// Not in this build.
#[pyclass(frozen, module = "slung")]
pub struct LoadTeamEstimates;

#[pymethods]
impl LoadTeamEstimates {
    #[new]
    #[pyo3(signature = (*_args, **_kwargs))]
    fn new(
        py: Python<'_>,
        _args: &Bound<'_, pyo3::types::PyTuple>,
        _kwargs: Option<&Bound<'_, pyo3::types::PyDict>>,
    ) -> PyResult<Self> {
        Err(errors::param_name(py, "vehicles", WITHOUT.into()))
    }
}

/// Not in this build.
#[pyclass(frozen, module = "slung")]
pub struct LoadTeamCommand;

/// Not in this build.
#[pyclass(frozen, module = "slung")]
pub struct LoadTeamEstimate;
