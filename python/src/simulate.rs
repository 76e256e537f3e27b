//! `slung.simulate` and `slung.Experiment`'s check: a Python dict of the TOML file's keys made
//! into the `toml::Table` that `slung sim` reads, checked into a plan and run by `slung-sim`
//! (the same description, plan, run and summary as the command line), the recorded columns
//! handed to NumPy without a copy.

use crate::errors;
use numpy::PyArray1;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyComplex, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use slung_sim::experiment::{self, Columns, Experiment, ExperimentError, Plan};
use std::sync::Mutex;
use std::time::Instant;

/// Where the description comes from, in the library's messages.
const ORIGIN: &str = "config";

/// A table of the description: a dict with str keys, each value converted.
fn table(dict: &Bound<'_, PyDict>, prefix: &str) -> PyResult<toml::Table> {
    let mut out = toml::Table::new();
    // Over a snapshot of the items: a value's `tolist()` runs Python code, which may change
    // the dict (iterating a dict that changes would panic).
    for item in dict.items().iter() {
        let (k, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item.extract()?;
        let Ok(name) = k.cast::<PyString>() else {
            let at = if prefix.is_empty() {
                "the description".to_owned()
            } else {
                format!("`{prefix}`")
            };
            return Err(PyTypeError::new_err(format!(
                "a key of {at} must be a str, got {} {}",
                type_name(&k),
                k.repr().map(|r| r.to_string()).unwrap_or_default()
            )));
        };
        let name = name.to_str()?.to_owned();
        let key = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        out.insert(name, value(&v, &key)?);
    }
    Ok(out)
}

/// One value of the description at the dotted `key`: bool (before int: a Python bool is an
/// int), int, float, str, a list or tuple of values, a dict (a table); NumPy arrays and
/// scalars through `tolist()`. Anything else is a TypeError naming the key.
fn value(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return match obj.extract::<i64>() {
            Ok(i) => Ok(toml::Value::Integer(i)),
            Err(_) => Err(errors::param_name(
                obj.py(),
                key,
                format!("`{key}` = {obj}: does not fit a 64-bit integer"),
            )),
        };
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_str()?.to_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return Ok(toml::Value::Table(table(d, key)?));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items = obj
            .try_iter()?
            .enumerate()
            .map(|(i, item)| value(&item?, &format!("{key}[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    // A NumPy array or scalar (both have a dtype): its Python numbers, lists for an array.
    if obj.hasattr("dtype")? && obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        if !plain.hasattr("dtype")? {
            return value(&plain, key);
        }
    }
    let what = if obj.is_instance_of::<PyComplex>() {
        " (a complex number has no TOML value)"
    } else {
        ""
    };
    Err(PyTypeError::new_err(format!(
        "`{key}` must be a bool, int, float, str, list or dict (a TOML value), got {} {}{what}",
        type_name(obj),
        obj.repr().map(|r| r.to_string()).unwrap_or_default()
    )))
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default()
}

/// The description checked into a plan; the library's error otherwise.
fn plan(config: toml::Table) -> Result<Plan, ExperimentError> {
    Plan::resolve(Experiment::from_table(config, ORIGIN)?)
}

/// Checks a description (a dict of the TOML file's keys) as `simulate_experiment` would,
/// without running it: `ParamError` naming the dotted key, `TypeError` for a value that has
/// no TOML form.
#[pyfunction]
pub fn check_experiment(py: Python<'_>, config: &Bound<'_, PyDict>) -> PyResult<()> {
    let config = table(config, "")?;
    py.detach(|| plan(config).map(|_| ()))
        .map_err(|e| errors::experiment(py, e))
}

/// The run's progress to a Python callable, called with the GIL re-taken; the first exception
/// it raises is kept (and the callable no longer called) until the run has ended.
struct Callback {
    callable: Option<Py<PyAny>>,
    error: Mutex<Option<PyErr>>,
}

impl experiment::Progress for Callback {
    fn update(&self, done: f64, total: f64) {
        let Some(f) = &self.callable else { return };
        let Ok(mut error) = self.error.lock() else {
            return;
        };
        if error.is_some() {
            return;
        }
        Python::attach(|py| {
            if let Err(e) = f.call1(py, (done, total)) {
                *error = Some(e);
            }
        });
    }
}

/// One run's label, channel names, units and columns.
type RunColumns<'py> = (
    String,
    Vec<String>,
    Vec<&'static str>,
    Vec<Bound<'py, PyArray1<f64>>>,
);

/// Runs a description (a dict of the TOML file's keys) as `slung sim` does, with the GIL
/// released: per run (label, channel names, units, one float64 array per channel), summary.json's
/// document as JSON text, and whether a run ended early. `progress(done_s, total_s)` is called
/// about 400 times; the first exception it raises is raised when the run has ended.
#[pyfunction]
#[pyo3(signature = (config, progress = None))]
pub fn simulate_experiment<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyDict>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<(Vec<RunColumns<'py>>, String, bool)> {
    let start = Instant::now();
    if let Some(p) = &progress {
        if !p.is_callable() {
            return Err(PyTypeError::new_err(format!(
                "`progress` must be callable as progress(done_s, total_s), got {}",
                type_name(p)
            )));
        }
    }
    let config = table(config, "")?;
    let callback = Callback {
        callable: progress.map(Bound::unbind),
        error: Mutex::new(None),
    };
    let mut columns = Columns::default();
    let result = py.detach(|| {
        let outcome = experiment::run(plan(config)?, &mut columns, &callback)?;
        let summary = outcome.summary(&[], 0.0, start.elapsed().as_secs_f64());
        Ok::<_, ExperimentError>((summary.to_string(), outcome.ended_early()))
    });
    if let Some(e) = callback.error.into_inner().ok().flatten() {
        return Err(e);
    }
    let (summary, ended_early) = result.map_err(|e| errors::experiment(py, e))?;
    let runs = columns
        .runs
        .into_iter()
        .map(|run| {
            let (names, units) = run.channels.into_iter().map(|c| (c.name, c.unit)).unzip();
            let arrays = run
                .columns
                .into_iter()
                .map(|c| PyArray1::from_vec(py, c))
                .collect();
            (run.label, names, units, arrays)
        })
        .collect();
    Ok((runs, summary, ended_early))
}
