//! `slung.Quad2dController` and `slung.Quad3dController`: the quadcopter chains of thesis
//! Chapters 2–4 (no load).

use crate::command::command_class;
use crate::config::{self, Tolerances};
use crate::convert::{array, matrix3, scalar, to_reference, vector};
use crate::errors;
use numpy::PyArray1;
use pyo3::prelude::*;
use slung_runtime::{quad2d, quad3d};

command_class! {
    /// The planar quadcopter's thrust and rate, with every intermediate.
    Quad2dCommand(quad2d::Command),
    vectors: [
        /// U (2.7).
        force, force_dot, r_star, r_star_dot,
    ],
    scalars: [
        /// T = rᵀU.
        thrust,
        /// ω = θ̇ (2.8).
        omega,
        lyapunov, lyapunov_dot, lyapunov_dot_formula,
    ],
    flags: [],
    extra: {}
}

command_class! {
    /// The quadcopter's thrust and body rates, with every intermediate.
    Quad3dCommand(quad3d::Command),
    vectors: [
        /// Body-frame angular velocity (2.16).
        omega,
        /// U (2.15).
        force, force_dot, r_star, r_star_dot,
    ],
    scalars: [
        /// T = rᵀU.
        thrust,
        lyapunov, lyapunov_dot, lyapunov_dot_formula,
    ],
    flags: [],
    extra: {}
}

/// The planar quadcopter of thesis Chapter 2 (§2.1): position (y, z), thrust and pitch rate.
#[pyclass(frozen, module = "slung")]
pub struct Quad2dController(quad2d::Controller);

#[pymethods]
impl Quad2dController {
    #[new]
    #[pyo3(signature = (*, g, k_r, w, law, tolerances = None))]
    fn new(
        py: Python<'_>,
        g: f64,
        k_r: f64,
        w: f64,
        law: &Bound<'_, PyAny>,
        tolerances: Option<&Bound<'_, Tolerances>>,
    ) -> PyResult<Self> {
        let params = quad2d::Params {
            g,
            k_r,
            w,
            law: config::law(law)?,
        };
        let c = quad2d::Controller::new(params).map_err(|e| errors::param(py, e))?;
        Ok(Quad2dController(
            c.with_tolerances(config::tolerances(tolerances)),
        ))
    }

    /// Rows of the reference: p* and its derivatives.
    #[classattr]
    const JET_LEN: usize = quad2d::JET_LEN;

    #[getter]
    fn instance(&self) -> &'static str {
        self.0.instance().name()
    }

    /// The command for a state (position, velocity, pitch θ) and a reference (JET_LEN, 2)
    /// or a position (2,).
    fn control(
        &self,
        py: Python<'_>,
        p: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        theta: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
    ) -> PyResult<Quad2dCommand> {
        let s = quad2d::State {
            p: vector::<2>(p, "p")?,
            v: vector::<2>(v, "v")?,
            theta: scalar(theta, "theta")?,
        };
        let reference = to_reference(reference)?;
        self.0
            .control(&s, &reference)
            .map(Quad2dCommand)
            .map_err(|e| errors::control(py, e))
    }

    /// The values of the chain's switching functions at this state (x − c of every comparison
    /// the generated code branches on, those of σ, ρ, Ω): a sign change between two steps
    /// means a piece boundary was crossed, where an ODE solver should stop.
    fn switches<'py>(
        &self,
        py: Python<'py>,
        p: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        theta: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = quad2d::State {
            p: vector::<2>(p, "p")?,
            v: vector::<2>(v, "v")?,
            theta: scalar(theta, "theta")?,
        };
        let reference = to_reference(reference)?;
        Ok(array(py, self.0.switches(&s, &reference).values()))
    }
}

/// The quadcopter in space of thesis Chapter 2 (§2.2): thrust and body rates.
#[pyclass(frozen, module = "slung")]
pub struct Quad3dController(quad3d::Controller);

#[pymethods]
impl Quad3dController {
    #[new]
    #[pyo3(signature = (*, g, k_r, w, law, yaw_rate = 0.0, tolerances = None))]
    fn new(
        py: Python<'_>,
        g: f64,
        k_r: f64,
        w: f64,
        law: &Bound<'_, PyAny>,
        yaw_rate: f64,
        tolerances: Option<&Bound<'_, Tolerances>>,
    ) -> PyResult<Self> {
        let params = quad3d::Params {
            g,
            k_r,
            w,
            yaw_rate,
            law: config::law(law)?,
        };
        let c = quad3d::Controller::new(params).map_err(|e| errors::param(py, e))?;
        Ok(Quad3dController(
            c.with_tolerances(config::tolerances(tolerances)),
        ))
    }

    /// Rows of the reference: p* and its derivatives.
    #[classattr]
    const JET_LEN: usize = quad3d::JET_LEN;

    #[getter]
    fn instance(&self) -> &'static str {
        self.0.instance().name()
    }

    /// The command for a state (position, velocity, R body → world) and a reference
    /// (JET_LEN, 3) or a position (3,).
    #[allow(non_snake_case)]
    fn control(
        &self,
        py: Python<'_>,
        p: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        R: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
    ) -> PyResult<Quad3dCommand> {
        let s = quad3d::State {
            p: vector::<3>(p, "p")?,
            v: vector::<3>(v, "v")?,
            rot: matrix3(R, "R")?,
        };
        let reference = to_reference(reference)?;
        self.0
            .control(&s, &reference)
            .map(Quad3dCommand)
            .map_err(|e| errors::control(py, e))
    }

    /// The values of the chain's switching functions at this state (x − c of every comparison
    /// the generated code branches on, those of σ, ρ, Ω): a sign change between two steps
    /// means a piece boundary was crossed, where an ODE solver should stop.
    #[allow(non_snake_case)]
    fn switches<'py>(
        &self,
        py: Python<'py>,
        p: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        R: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = quad3d::State {
            p: vector::<3>(p, "p")?,
            v: vector::<3>(v, "v")?,
            rot: matrix3(R, "R")?,
        };
        let reference = to_reference(reference)?;
        Ok(array(py, self.0.switches(&s, &reference).values()))
    }
}
