//! The observers' states z_d, z_a and what the observers give (d̂, â and the states' rates).

use crate::convert::{array, vector};
use numpy::PyArray1;
use pyo3::prelude::*;
use slung_runtime::{Estimate as RtEstimate, Estimates as RtEstimates};

/// The observers' states z_d, z_a (zero at the start; advance them with z + h ż after each
/// command, as `AdaptiveLoadController` does).
#[pyclass(frozen, module = "slung")]
#[derive(Clone, Copy)]
pub struct Estimates(pub RtEstimates);

#[pymethods]
impl Estimates {
    #[new]
    #[pyo3(signature = (z_d = None, z_a = None))]
    fn new(z_d: Option<&Bound<'_, PyAny>>, z_a: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let part = |v: Option<&Bound<'_, PyAny>>, name| match v {
            Some(v) => vector::<3>(v, name),
            None => Ok(nalgebra::Vector3::zeros()),
        };
        Ok(Estimates(RtEstimates {
            z_d: part(z_d, "z_d")?,
            z_a: part(z_a, "z_a")?,
        }))
    }

    #[getter]
    fn z_d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.0.z_d.as_slice())
    }

    #[getter]
    fn z_a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.0.z_a.as_slice())
    }

    /// z + h ż: the states one control period h on.
    fn advanced(&self, rate: &Estimates, h: f64) -> Estimates {
        Estimates(self.0.advanced(&rate.0, h))
    }

    fn __repr__(&self) -> String {
        format!(
            "Estimates(z_d={:?}, z_a={:?})",
            self.0.z_d.as_slice(),
            self.0.z_a.as_slice()
        )
    }
}

/// The observers' states of an `estimates=` argument (None: zero).
pub fn states(obj: Option<&Bound<'_, Estimates>>) -> RtEstimates {
    obj.map_or(RtEstimates::ZERO, |e| e.get().0)
}

/// d̂ (the load's unknown acceleration), â (the rope's) and the rates ż_d, ż_a.
#[pyclass(frozen, module = "slung")]
#[derive(Clone, Copy)]
pub struct Estimate(pub RtEstimate);

#[pymethods]
impl Estimate {
    #[getter]
    fn d_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.0.d_hat.as_slice())
    }

    #[getter]
    fn a_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.0.a_hat.as_slice())
    }

    /// ż_d, ż_a.
    #[getter]
    fn rate(&self) -> Estimates {
        Estimates(self.0.rate)
    }

    fn __repr__(&self) -> String {
        format!(
            "Estimate(d_hat={:?}, a_hat={:?})",
            self.0.d_hat.as_slice(),
            self.0.a_hat.as_slice()
        )
    }
}
