//! The native module `slung._native` of the Python package `slung` (python/slung/): the
//! runtime's typed controllers with NumPy arrays in and out, the typed errors as the
//! exceptions of `slung.errors`, `evaluate_line`, the answer of one `slung eval` line, and
//! `simulate_experiment`, a `slung sim` experiment run on a dict of its TOML file's keys.

// A Python method takes the state's parts as its arguments, as the thesis names them.
#![allow(clippy::too_many_arguments)]

mod adaptive;
mod command;
mod config;
mod convert;
mod errors;
mod estimates;
mod load;
mod load_quadrotor;
#[cfg(feature = "team")]
mod load_team;
#[cfg(not(feature = "team"))]
#[path = "load_team_off.rs"]
mod load_team;
mod quad;
mod rope_estimator;
mod simulate;

use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// The answer to one `slung eval` line (protocol `PROTOCOL`, docs/eval.md), as a JSON line.
#[pyfunction]
#[pyo3(signature = (line, no_echo = false))]
fn evaluate_line(py: Python<'_>, line: &str, no_echo: bool) -> String {
    py.detach(|| slung_eval::answer_json(line, no_echo))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("PROTOCOL", slung_eval::PROTOCOL)?;
    m.add("SHAPINGS", PyTuple::new(m.py(), config::shaping_names())?)?;
    m.add(
        "INTERFACES",
        PyTuple::new(m.py(), load_quadrotor::interface_names())?,
    )?;
    // Whether this build has the team (the `team` feature, on by default).
    m.add("TEAM", cfg!(feature = "team"))?;
    m.add(
        "TEAM_INTERFACES",
        PyTuple::new(m.py(), load_team::interface_names())?,
    )?;
    m.add_function(wrap_pyfunction!(evaluate_line, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::check_experiment, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate_experiment, m)?)?;
    m.add_class::<config::Linear>()?;
    m.add_class::<config::Bounded>()?;
    m.add_class::<config::Observer>()?;
    m.add_class::<config::Tolerances>()?;
    m.add_class::<estimates::Estimates>()?;
    m.add_class::<estimates::Estimate>()?;
    m.add_class::<load::LoadController>()?;
    m.add_class::<load::LoadCommand>()?;
    m.add_class::<load::AdaptiveLoadController>()?;
    m.add_class::<load_quadrotor::LoadQuadrotorController>()?;
    m.add_class::<load_quadrotor::LoadQuadrotorCommand>()?;
    m.add_class::<load_quadrotor::FlightCommand>()?;
    m.add_class::<load_quadrotor::AdaptiveLoadQuadrotorController>()?;
    m.add_class::<load_team::LoadTeamController>()?;
    m.add_class::<load_team::LoadTeamCommand>()?;
    m.add_class::<load_team::LoadTeamEstimate>()?;
    m.add_class::<load_team::LoadTeamEstimates>()?;
    m.add_class::<rope_estimator::RopeEstimator>()?;
    m.add_class::<rope_estimator::Innovation>()?;
    m.add_class::<rope_estimator::EstimatedLoad>()?;
    m.add_class::<rope_estimator::AttitudeSmoother>()?;
    m.add_function(wrap_pyfunction!(rope_estimator::hook_direction, m)?)?;
    m.add_class::<quad::Quad2dController>()?;
    m.add_class::<quad::Quad2dCommand>()?;
    m.add_class::<quad::Quad3dController>()?;
    m.add_class::<quad::Quad3dCommand>()?;
    Ok(())
}
