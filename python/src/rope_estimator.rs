//! `slung.RopeEstimator`: the runtime's rope estimator (docs/estimation.md) with NumPy arrays
//! in and out, its refusals as `slung.errors` exceptions.

// R is the attitude as the thesis names it.
#![allow(non_snake_case)]

use crate::convert::{array, matrix3, scalar, vector};
use crate::errors;
use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyDictMethods};
use slung_runtime::estimator::{
    self, index, Covariance, Input, Mode, Noise, Params, Sigmas, State, ERROR_DIM,
};

/// Reads the keys of `dict` into the named fields, refusing a key that is none of them.
fn fields<const N: usize>(
    py: Python<'_>,
    dict: Option<&Bound<'_, PyDict>>,
    what: &str,
    mut slots: [(&'static str, &mut f64); N],
) -> PyResult<()> {
    let Some(dict) = dict else { return Ok(()) };
    for (key, value) in dict.iter() {
        let key: String = key.extract()?;
        let Some((_, slot)) = slots.iter_mut().find(|(name, _)| *name == key) else {
            let names: Vec<&str> = slots.iter().map(|(n, _)| *n).collect();
            return Err(errors::param_name(
                py,
                &format!("{what}.{key}"),
                format!("unknown key `{key}` in `{what}` ({})", names.join(", ")),
            ));
        };
        **slot = scalar(&value, &format!("{what}.{key}"))?;
    }
    Ok(())
}

fn noise(py: Python<'_>, dict: Option<&Bound<'_, PyDict>>) -> PyResult<Noise> {
    let mut n = Noise::default();
    fields(py, dict, "noise", n.fields_mut())?;
    Ok(n)
}

fn sigmas(py: Python<'_>, dict: Option<&Bound<'_, PyDict>>) -> PyResult<Sigmas> {
    let mut s = Sigmas::default();
    fields(py, dict, "sigmas", s.fields_mut())?;
    Ok(s)
}

/// The state's keys, in `State`'s order.
const STATE_KEYS: [&str; 8] = [
    "p",
    "v",
    "r_l",
    "omega_l",
    "accel_bias",
    "thrust_scale",
    "d",
    "vehicle_accel",
];

/// A state from a dict of its parts; the parts not given are those of a load hanging at rest
/// below p (p itself defaults to the origin).
fn state(py: Python<'_>, dict: Option<&Bound<'_, PyDict>>) -> PyResult<State> {
    let mut x = State::hanging(Vector3::zeros());
    let Some(dict) = dict else { return Ok(x) };
    for (key, value) in dict.iter() {
        let key: String = key.extract()?;
        let name = format!("state.{key}");
        match key.as_str() {
            "p" => x.p = vector(&value, &name)?,
            "v" => x.v = vector(&value, &name)?,
            "r_l" => x.r_l = vector(&value, &name)?,
            "omega_l" => x.omega_l = vector(&value, &name)?,
            "accel_bias" => x.accel_bias = vector(&value, &name)?,
            "thrust_scale" => x.thrust_scale = scalar(&value, &name)?,
            "d" => x.d = vector(&value, &name)?,
            "vehicle_accel" => x.vehicle_accel = vector(&value, &name)?,
            _ => {
                return Err(errors::param_name(
                    py,
                    &name,
                    format!("unknown key `{key}` in `state` ({})", STATE_KEYS.join(", ")),
                ))
            }
        }
    }
    Ok(x)
}

fn state_dict<'py>(py: Python<'py>, x: &State) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("p", array(py, x.p.as_slice()))?;
    d.set_item("v", array(py, x.v.as_slice()))?;
    d.set_item("r_l", array(py, x.r_l.as_slice()))?;
    d.set_item("omega_l", array(py, x.omega_l.as_slice()))?;
    d.set_item("accel_bias", array(py, x.accel_bias.as_slice()))?;
    d.set_item("thrust_scale", x.thrust_scale)?;
    d.set_item("d", array(py, x.d.as_slice()))?;
    d.set_item("vehicle_accel", array(py, x.vehicle_accel.as_slice()))?;
    Ok(d)
}

/// A (20, 20) array of numbers.
fn covariance(obj: &Bound<'_, PyAny>) -> PyResult<Covariance> {
    let wanted = format!("`covariance` must have shape ({ERROR_DIM}, {ERROR_DIM}) of numbers");
    if let Ok(a) = obj.cast::<PyArray2<f64>>() {
        if a.shape() != [ERROR_DIM, ERROR_DIM] {
            return Err(PyValueError::new_err(format!(
                "{wanted}, got {:?}",
                a.shape()
            )));
        }
        return Ok(Covariance::from_fn(|i, j| {
            a.get_owned([i, j]).unwrap_or(f64::NAN)
        }));
    }
    let rows: Vec<Vec<f64>> = obj
        .extract()
        .map_err(|_| PyValueError::new_err(wanted.clone()))?;
    if rows.len() != ERROR_DIM || rows.iter().any(|r| r.len() != ERROR_DIM) {
        return Err(PyValueError::new_err(wanted));
    }
    Ok(Covariance::from_fn(|i, j| rows[i][j]))
}

/// A square matrix as an (N, N) array (nalgebra stores columns, NumPy rows: the
/// transpose's storage is the rows).
fn square<'py, const N: usize>(
    py: Python<'py>,
    m: &nalgebra::SMatrix<f64, N, N>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    array(py, m.transpose().as_slice()).reshape([N, N])
}

fn input(
    thrust: &Bound<'_, PyAny>,
    rot: &Bound<'_, PyAny>,
    vehicle_accel: Option<&Bound<'_, PyAny>>,
) -> PyResult<Input> {
    let mut u = Input::new(scalar(thrust, "thrust")?, matrix3(rot, "R")?);
    if let Some(a) = vehicle_accel {
        u.vehicle_accel = vector(a, "vehicle_accel")?;
    }
    Ok(u)
}

/// What one measurement update saw: the residual (measurement − prediction), its normalized
/// square (NIS, χ² with `len(residual)` degrees of freedom for a consistent filter) and whether
/// it was applied (an accelerometer sample that calls for the other mode of the rope is held).
#[pyclass(frozen, module = "slung")]
pub struct Innovation {
    residual: Vec<f64>,
    #[pyo3(get)]
    nis: f64,
    #[pyo3(get)]
    applied: bool,
}

impl<const M: usize> From<estimator::Innovation<M>> for Innovation {
    fn from(i: estimator::Innovation<M>) -> Self {
        Innovation {
            residual: i.residual.as_slice().to_vec(),
            nis: i.nis,
            applied: i.applied,
        }
    }
}

#[pymethods]
impl Innovation {
    #[getter]
    fn residual<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.residual)
    }

    fn __repr__(&self) -> String {
        format!(
            "Innovation(residual={:?}, nis={:?}, applied={})",
            self.residual,
            self.nis,
            if self.applied { "True" } else { "False" }
        )
    }
}

/// The load as the controllers read it, from the estimate: p_l, v_l, r_l, ω_l (the arguments
/// of a load controller's `control`), d (the load's disturbance acceleration), the rope's
/// tension (N) and whether the rope is slack.
#[pyclass(frozen, module = "slung")]
pub struct EstimatedLoad(estimator::Load);

#[pymethods]
impl EstimatedLoad {
    #[getter]
    fn p_l<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.0.p_l.as_slice())
    }
    #[getter]
    fn v_l<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.0.v_l.as_slice())
    }
    #[getter]
    fn r_l<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.0.r_l.as_slice())
    }
    #[getter]
    fn omega_l<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.0.omega_l.as_slice())
    }
    #[getter]
    fn d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.0.d.as_slice())
    }
    #[getter]
    fn tension(&self) -> f64 {
        self.0.tension
    }
    #[getter]
    fn slack(&self) -> bool {
        self.0.slack
    }

    fn __repr__(&self) -> String {
        let l = &self.0;
        format!(
            "EstimatedLoad(p_l={:?}, v_l={:?}, r_l={:?}, omega_l={:?}, tension={:?}, slack={})",
            l.p_l.as_slice(),
            l.v_l.as_slice(),
            l.r_l.as_slice(),
            l.omega_l.as_slice(),
            l.tension,
            if l.slack { "True" } else { "False" }
        )
    }
}

/// The rope estimator: an error-state EKF over the vehicle's p, v, the rope's r_l ∈ S² and
/// ω_l, the accelerometer's bias, the thrust scale, the load's disturbance d and the vehicle's
/// unexplained acceleration, from the vehicle's own accelerometer and position fixes (and
/// optionally a hook encoder or a load position fix). A refused call (non-finite input, an
/// innovation beyond the gate) raises and leaves the filter as it was.
#[pyclass(module = "slung")]
#[derive(Clone)]
pub struct RopeEstimator(estimator::RopeEstimator);

fn estimator_error(py: Python<'_>, e: slung_runtime::EstimatorError) -> PyErr {
    errors::estimator(py, e)
}

#[pymethods]
impl RopeEstimator {
    /// The dimension of the error state (and of the covariance).
    #[classattr]
    const ERROR_DIM: usize = ERROR_DIM;

    #[new]
    #[pyo3(signature = (
        g, m, m_l, rope_length, *, position_delay = 0.0, noise = None, slack_tension = None,
        mode_samples = 5, gate = 100.0, retension_angle = 0.1, retension_rate = 1.0,
        state = None, sigmas = None, covariance = None
    ))]
    fn new(
        py: Python<'_>,
        g: f64,
        m: f64,
        m_l: f64,
        rope_length: f64,
        position_delay: f64,
        noise: Option<&Bound<'_, PyDict>>,
        slack_tension: Option<f64>,
        mode_samples: u32,
        gate: f64,
        retension_angle: f64,
        retension_rate: f64,
        state: Option<&Bound<'_, PyDict>>,
        sigmas: Option<&Bound<'_, PyDict>>,
        covariance: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mut params = Params::new(g, m, m_l, rope_length);
        params.position_delay = position_delay;
        params.noise = self::noise(py, noise)?;
        if let Some(t) = slack_tension {
            params.slack_tension = t;
        }
        params.mode_samples = mode_samples;
        params.gate = gate;
        params.retension_angle = retension_angle;
        params.retension_rate = retension_rate;
        let x = self::state(py, state)?;
        let p = match (sigmas, covariance) {
            (Some(_), Some(_)) => {
                return Err(errors::param_name(
                    py,
                    "covariance",
                    "give `sigmas` or `covariance`, not both".into(),
                ))
            }
            (_, Some(c)) => self::covariance(c)?,
            (s, None) => estimator::RopeEstimator::diagonal(&self::sigmas(py, s)?),
        };
        estimator::RopeEstimator::new(params, x, p)
            .map(RopeEstimator)
            .map_err(|e| estimator_error(py, e))
    }

    /// One step of `dt` s with the vehicle's thrust f (N), attitude R (body → world) and a
    /// known force per unit mass on it (m/s², default zero) held.
    #[pyo3(signature = (thrust, R, dt, vehicle_accel = None))]
    fn predict(
        &mut self,
        py: Python<'_>,
        thrust: &Bound<'_, PyAny>,
        R: &Bound<'_, PyAny>,
        dt: f64,
        vehicle_accel: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let u = input(thrust, R, vehicle_accel)?;
        self.0.predict(&u, dt).map_err(|e| estimator_error(py, e))
    }

    /// The accelerometer's specific force (body frame, m/s²).
    #[pyo3(signature = (thrust, R, specific_force, vehicle_accel = None))]
    fn update_accelerometer(
        &mut self,
        py: Python<'_>,
        thrust: &Bound<'_, PyAny>,
        R: &Bound<'_, PyAny>,
        specific_force: &Bound<'_, PyAny>,
        vehicle_accel: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Innovation> {
        let u = input(thrust, R, vehicle_accel)?;
        let z = vector::<3>(specific_force, "specific_force")?;
        self.0
            .update_accelerometer(&u, &z)
            .map(Innovation::from)
            .map_err(|e| estimator_error(py, e))
    }

    /// A fix of the vehicle's position (m), taken `position_delay` s before now.
    #[pyo3(signature = (thrust, R, position, vehicle_accel = None))]
    fn update_position(
        &mut self,
        py: Python<'_>,
        thrust: &Bound<'_, PyAny>,
        R: &Bound<'_, PyAny>,
        position: &Bound<'_, PyAny>,
        vehicle_accel: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Innovation> {
        let u = input(thrust, R, vehicle_accel)?;
        let z = vector::<3>(position, "position")?;
        self.0
            .update_position(&u, &z)
            .map(Innovation::from)
            .map_err(|e| estimator_error(py, e))
    }

    /// A hook encoder's unit rope direction in the body frame (`hook_direction` of two
    /// encoder angles), with the vehicle's attitude R.
    fn update_hook(
        &mut self,
        py: Python<'_>,
        R: &Bound<'_, PyAny>,
        rope_dir_body: &Bound<'_, PyAny>,
    ) -> PyResult<Innovation> {
        let u = Input::new(0.0, matrix3(R, "R")?);
        let z = vector::<3>(rope_dir_body, "rope_dir_body")?;
        self.0
            .update_hook(&u, &z)
            .map(Innovation::from)
            .map_err(|e| estimator_error(py, e))
    }

    /// A fix of the load's position (m).
    fn update_load_position(
        &mut self,
        py: Python<'_>,
        load_position: &Bound<'_, PyAny>,
    ) -> PyResult<Innovation> {
        let z = vector::<3>(load_position, "load_position")?;
        self.0
            .update_load_position(&z)
            .map(Innovation::from)
            .map_err(|e| estimator_error(py, e))
    }

    /// The load from the estimate (what a load controller reads).
    #[getter]
    fn load(&self) -> EstimatedLoad {
        EstimatedLoad(self.0.load())
    }

    /// The estimate as a dict: p, v, r_l, omega_l, accel_bias, d, vehicle_accel (arrays) and
    /// thrust_scale.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        state_dict(py, self.0.state())
    }

    /// The covariance of the error state, (20, 20); its blocks are at `index()`.
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        square(py, self.0.covariance())
    }

    /// The covariance of the load's position p_l = p − L r_l, (3, 3).
    fn load_position_covariance<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        square(py, &self.0.load_position_covariance())
    }

    /// Whether the last accelerometer sample found the rope slack.
    #[getter]
    fn is_slack(&self) -> bool {
        self.0.is_slack()
    }

    /// The rope's mode besides the state: slack, tension (N), streak (samples in a row that
    /// called for the other mode) and streak_pull (their summed pull, N).
    #[getter]
    fn mode<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = self.0.mode();
        let d = PyDict::new(py);
        d.set_item("slack", m.slack)?;
        d.set_item("tension", m.tension)?;
        d.set_item("streak", m.streak)?;
        d.set_item("streak_pull", array(py, m.streak_pull.as_slice()))?;
        Ok(d)
    }

    /// The filter with the mode set (a dict as `mode` gives; absent keys keep theirs).
    fn with_mode(&self, py: Python<'_>, mode: &Bound<'_, PyDict>) -> PyResult<RopeEstimator> {
        let mut m: Mode = self.0.mode();
        for (key, value) in mode.iter() {
            let key: String = key.extract()?;
            match key.as_str() {
                "slack" => m.slack = value.extract()?,
                "tension" => m.tension = scalar(&value, "mode.tension")?,
                "streak" => m.streak = value.extract()?,
                "streak_pull" => m.streak_pull = vector(&value, "mode.streak_pull")?,
                _ => {
                    return Err(errors::param_name(
                        py,
                        &format!("mode.{key}"),
                        format!(
                            "unknown key `{key}` in `mode` (slack, tension, streak, streak_pull)"
                        ),
                    ))
                }
            }
        }
        self.0
            .clone()
            .with_mode(m)
            .map(RopeEstimator)
            .map_err(|e| estimator_error(py, e))
    }

    /// The normalized estimation error squared eᵀP⁻¹e of a true state (a dict as `state`
    /// takes), over the error components [start, start + dim) (default: all 20); None when
    /// that block of the covariance is singular (a part held fixed).
    #[pyo3(signature = (truth, start = 0, dim = 20))]
    fn nees(
        &self,
        py: Python<'_>,
        truth: &Bound<'_, PyDict>,
        start: usize,
        dim: usize,
    ) -> PyResult<Option<f64>> {
        let t = self::state(py, Some(truth))?;
        if start + dim > ERROR_DIM || dim == 0 {
            return Err(PyValueError::new_err(format!(
                "components [{start}, {}) are not within the {ERROR_DIM} of the error state",
                start + dim
            )));
        }
        let e = self.0.error_to(&t).rows(start, dim).into_owned();
        let p = self
            .0
            .covariance()
            .view((start, start), (dim, dim))
            .into_owned();
        Ok(p.cholesky().map(|c| e.dot(&c.solve(&e))))
    }

    /// Where each part of the error state starts: {"p": 0, "v": 3, "rope": 6, "rate": 8,
    /// "accel_bias": 10, "thrust_scale": 13, "d": 14, "vehicle_accel": 17}.
    #[staticmethod]
    fn index<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, i) in [
            ("p", index::P),
            ("v", index::V),
            ("rope", index::ROPE),
            ("rate", index::RATE),
            ("accel_bias", index::BIAS),
            ("thrust_scale", index::SCALE),
            ("d", index::DISTURBANCE),
            ("vehicle_accel", index::VEHICLE),
        ] {
            d.set_item(name, i)?;
        }
        Ok(d)
    }

    fn copy(&self) -> RopeEstimator {
        self.clone()
    }

    fn __copy__(&self) -> RopeEstimator {
        self.clone()
    }

    fn __repr__(&self) -> String {
        let x = self.0.state();
        format!(
            "RopeEstimator(p={:?}, r_l={:?}, slack={})",
            x.p.as_slice(),
            x.r_l.as_slice(),
            if self.0.is_slack() { "True" } else { "False" }
        )
    }
}

/// The unit rope direction in the body frame of a two-axis encoder at the hook (rad): the rope
/// turned by `about_x` about b₁, then by `about_y` about the turned b₂ (+b₃ at zero).
#[pyfunction]
pub fn hook_direction<'py>(
    py: Python<'py>,
    about_x: f64,
    about_y: f64,
) -> Bound<'py, PyArray1<f64>> {
    array(py, estimator::hook_direction(about_x, about_y).as_slice())
}

/// The vehicle's attitude for the rope estimator: the gyro's rate integrated on SO(3), pulled
/// towards the attitude the vehicle reports below the cut-off `cutoff_hz` (white attitude
/// jitter in the filter's Jacobians would otherwise read as information). `update` takes the
/// body rate (rad/s), the step (s) and the reported R, and returns the smoothed R; the first
/// call returns the reported R itself.
#[pyclass(module = "slung")]
#[derive(Clone)]
pub struct AttitudeSmoother(estimator::AttitudeSmoother);

#[pymethods]
impl AttitudeSmoother {
    #[new]
    fn new(py: Python<'_>, cutoff_hz: f64) -> PyResult<Self> {
        slung_runtime::validate::positive("cutoff_hz", cutoff_hz)
            .map_err(|e| errors::param(py, e))?;
        Ok(AttitudeSmoother(estimator::AttitudeSmoother::new(
            cutoff_hz,
        )))
    }

    fn update<'py>(
        &mut self,
        py: Python<'py>,
        gyro: &Bound<'_, PyAny>,
        dt: f64,
        R: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let w = vector::<3>(gyro, "gyro")?;
        let rot = matrix3(R, "R")?;
        slung_runtime::validate::finite("gyro", &w).map_err(|e| errors::control(py, e))?;
        slung_runtime::validate::rotation(&rot, &slung_runtime::Tolerances::default())
            .map_err(|e| errors::control(py, e))?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(estimator_error(
                py,
                slung_runtime::EstimatorError::Step { dt },
            ));
        }
        square(py, &self.0.update(&w, dt, &rot))
    }
}
