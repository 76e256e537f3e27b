//! What a controller is configured with: the position law, the shaping set (by the names the
//! derivations give them), the observers and the input checks' tolerances.

use crate::errors;
use pyo3::prelude::*;
use slung_runtime::{Observer as RtObserver, PositionLaw, Shaping, Tolerances as RtTolerances};

/// The names of the shaping sets the derivations define (`slung.SHAPINGS`).
pub fn shaping_names() -> Vec<&'static str> {
    Shaping::ALL.iter().map(|s| s.name()).collect()
}

/// The linear law u = −k1 p − k2 v (rule 1 of §3.2; needs 4k1 > k2²).
#[pyclass(frozen, module = "slung")]
#[derive(Clone, Copy)]
pub struct Linear {
    #[pyo3(get)]
    k1: f64,
    #[pyo3(get)]
    k2: f64,
}

#[pymethods]
impl Linear {
    #[new]
    fn new(k1: f64, k2: f64) -> Self {
        Linear { k1, k2 }
    }

    fn __repr__(&self) -> String {
        format!("Linear(k1={:?}, k2={:?})", self.k1, self.k2)
    }
}

/// The bounded law (4.2) with gain k and a shaping set σ, ρ, Ω (`slung.SHAPINGS`).
#[pyclass(frozen, module = "slung")]
#[derive(Clone, Copy)]
pub struct Bounded {
    #[pyo3(get)]
    k: f64,
    shaping: Shaping,
}

#[pymethods]
impl Bounded {
    #[new]
    fn new(py: Python<'_>, k: f64, shaping: &str) -> PyResult<Self> {
        let s = Shaping::from_name(shaping).ok_or_else(|| {
            errors::param_name(
                py,
                "shaping",
                format!(
                    "unknown shaping set `{shaping}` (the derivations define {})",
                    shaping_names().join(", ")
                ),
            )
        })?;
        Ok(Bounded { k, shaping: s })
    }

    /// The shaping set's name.
    #[getter]
    fn shaping(&self) -> &'static str {
        self.shaping.name()
    }

    fn __repr__(&self) -> String {
        format!("Bounded(k={:?}, shaping={:?})", self.k, self.shaping.name())
    }
}

/// The law of a `law=` argument.
pub fn law(obj: &Bound<'_, PyAny>) -> PyResult<PositionLaw> {
    if let Ok(l) = obj.cast::<Linear>() {
        let l = l.get();
        return Ok(PositionLaw::Linear { k1: l.k1, k2: l.k2 });
    }
    if let Ok(b) = obj.cast::<Bounded>() {
        let b = b.get();
        return Ok(PositionLaw::Bounded {
            k: b.k,
            shaping: b.shaping,
        });
    }
    Err(pyo3::exceptions::PyTypeError::new_err(
        "`law` must be slung.Linear(k1, k2) or slung.Bounded(k, shaping)",
    ))
}

/// The disturbance observers (docs/adaptive.md): gains k_d, k_a (0: no estimate, whatever the
/// observer's state, and its bound is ignored) and the bounds d_max, a_max of the estimates d̂,
/// â.
#[pyclass(frozen, module = "slung")]
#[derive(Clone, Copy)]
pub struct Observer(pub RtObserver);

#[pymethods]
impl Observer {
    #[new]
    #[pyo3(signature = (k_d = RtObserver::DEFAULT.k_d, d_max = RtObserver::DEFAULT.d_max, k_a = RtObserver::DEFAULT.k_a, a_max = RtObserver::DEFAULT.a_max))]
    fn new(k_d: f64, d_max: f64, k_a: f64, a_max: f64) -> Self {
        Observer(RtObserver {
            k_d,
            d_max,
            k_a,
            a_max,
        })
    }

    /// No observers: the thesis's chain.
    #[classattr]
    #[allow(non_snake_case)]
    fn OFF() -> Observer {
        Observer(RtObserver::OFF)
    }

    /// The defaults of `slung sim --adaptive`.
    #[classattr]
    #[allow(non_snake_case)]
    fn DEFAULT() -> Observer {
        Observer(RtObserver::DEFAULT)
    }

    #[getter]
    fn k_d(&self) -> f64 {
        self.0.k_d
    }
    #[getter]
    fn d_max(&self) -> f64 {
        self.0.d_max
    }
    #[getter]
    fn k_a(&self) -> f64 {
        self.0.k_a
    }
    #[getter]
    fn a_max(&self) -> f64 {
        self.0.a_max
    }

    fn __repr__(&self) -> String {
        let o = &self.0;
        format!(
            "Observer(k_d={:?}, d_max={:?}, k_a={:?}, a_max={:?})",
            o.k_d, o.d_max, o.k_a, o.a_max
        )
    }
}

/// The observers of an `observer=` argument (None: off).
pub fn observer(obj: Option<&Bound<'_, Observer>>) -> RtObserver {
    obj.map_or(RtObserver::OFF, |o| o.get().0)
}

/// The tolerances of a controller's input checks (‖r_l‖ = 1, RᵀR = I, ω_l ⊥ r_l) and the
/// force below which r* is undefined.
#[pyclass(frozen, module = "slung")]
#[derive(Clone, Copy)]
pub struct Tolerances(pub RtTolerances);

#[pymethods]
impl Tolerances {
    #[new]
    #[pyo3(signature = (unit = RtTolerances::default().unit, orthonormal = RtTolerances::default().orthonormal, perpendicular = RtTolerances::default().perpendicular, min_force = RtTolerances::default().min_force))]
    fn new(unit: f64, orthonormal: f64, perpendicular: f64, min_force: f64) -> Self {
        Tolerances(RtTolerances {
            unit,
            orthonormal,
            perpendicular,
            min_force,
        })
    }

    #[getter]
    fn unit(&self) -> f64 {
        self.0.unit
    }
    #[getter]
    fn orthonormal(&self) -> f64 {
        self.0.orthonormal
    }
    #[getter]
    fn perpendicular(&self) -> f64 {
        self.0.perpendicular
    }
    #[getter]
    fn min_force(&self) -> f64 {
        self.0.min_force
    }

    fn __repr__(&self) -> String {
        let t = &self.0;
        format!(
            "Tolerances(unit={:?}, orthonormal={:?}, perpendicular={:?}, min_force={:?})",
            t.unit, t.orthonormal, t.perpendicular, t.min_force
        )
    }
}

/// The tolerances of a `tolerances=` argument (None: the runtime's defaults).
pub fn tolerances(obj: Option<&Bound<'_, Tolerances>>) -> RtTolerances {
    obj.map_or_else(RtTolerances::default, |t| t.get().0)
}
