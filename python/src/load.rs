//! `slung.LoadController` (thesis Chapter 5, with the observers of docs/adaptive.md) and
//! `slung.AdaptiveLoadController`.

use crate::adaptive::adaptive_class;
use crate::command::command_class;
use crate::config::{self, Observer, Tolerances};
use crate::convert::{array, to_reference, vector};
use crate::errors;
use crate::estimates::{self, Estimate, Estimates};
use numpy::PyArray1;
use pyo3::prelude::*;
use slung_runtime::load;

command_class! {
    /// The load controller's command and every intermediate of the chain.
    LoadCommand(load::Command),
    vectors: [
        /// U = U⊥ + U∥, the force on the vehicle (§5.3).
        vehicle_force,
        /// τ (5.6).
        tau,
        /// r* = U_l/‖U_l‖.
        r_star,
        /// U_l.
        force_l, force_l_dot, force_l_ddot, r_star_dot, r_star_ddot, omega_star, omega_star_dot,
    ],
    scalars: [
        /// T_l = U_lᵀ r_l.
        tension,
        /// V (5.5).
        lyapunov,
        /// V̇ from the generator.
        lyapunov_dot,
        /// V̇ in closed form.
        lyapunov_dot_formula,
    ],
    flags: [
        /// T_l ≤ 0: the rope would go slack and the model (5.3) no longer holds (§5.4).
        slack,
    ],
    extra: {
        /// d̂, â and the observers' rates.
        #[getter]
        fn estimate(&self) -> Estimate {
            Estimate(self.0.estimate)
        }
    }
}

/// The state of (5.3) from the arguments' arrays.
pub fn state(
    p_l: &Bound<'_, PyAny>,
    v_l: &Bound<'_, PyAny>,
    r_l: &Bound<'_, PyAny>,
    omega_l: &Bound<'_, PyAny>,
) -> PyResult<load::State> {
    Ok(load::State {
        p_l: vector::<3>(p_l, "p_l")?,
        v_l: vector::<3>(v_l, "v_l")?,
        r_l: vector::<3>(r_l, "r_l")?,
        omega_l: vector::<3>(omega_l, "omega_l")?,
    })
}

/// The load controller of thesis Chapter 5: the load's position tracked through the rope's
/// direction, the vehicle's force as the command.
#[pyclass(frozen, module = "slung")]
pub struct LoadController(pub load::Controller);

#[pymethods]
impl LoadController {
    #[new]
    #[pyo3(signature = (*, g, m, m_l, rope_length, k_r, w_r, k_w, w_w, law, observer = None, tolerances = None))]
    fn new(
        py: Python<'_>,
        g: f64,
        m: f64,
        m_l: f64,
        rope_length: f64,
        k_r: f64,
        w_r: f64,
        k_w: f64,
        w_w: f64,
        law: &Bound<'_, PyAny>,
        observer: Option<&Bound<'_, Observer>>,
        tolerances: Option<&Bound<'_, Tolerances>>,
    ) -> PyResult<Self> {
        let params = load::Params {
            g,
            m,
            m_l,
            rope_length,
            k_r,
            w_r,
            k_w,
            w_w,
            law: config::law(law)?,
            observer: config::observer(observer),
        };
        let c = load::Controller::new(params).map_err(|e| errors::param(py, e))?;
        Ok(LoadController(
            c.with_tolerances(config::tolerances(tolerances)),
        ))
    }

    /// Rows of the reference: p*, ṗ*, p̈*, p⃛*, p⁗*.
    #[classattr]
    const JET_LEN: usize = load::JET_LEN;

    /// The generated instance that evaluates the chain (`linear`, `bounded_c3`, …).
    #[getter]
    fn instance(&self) -> &'static str {
        self.0.instance().name()
    }

    /// The command for a state (load position, velocity, unit rope direction load → vehicle,
    /// rope angular velocity ⊥ r_l), the reference (JET_LEN, 3) or a position (3,), and the
    /// observers' states (None: zero).
    #[pyo3(signature = (p_l, v_l, r_l, omega_l, reference, estimates = None))]
    fn control(
        &self,
        py: Python<'_>,
        p_l: &Bound<'_, PyAny>,
        v_l: &Bound<'_, PyAny>,
        r_l: &Bound<'_, PyAny>,
        omega_l: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
        estimates: Option<&Bound<'_, Estimates>>,
    ) -> PyResult<LoadCommand> {
        let s = state(p_l, v_l, r_l, omega_l)?;
        let reference = to_reference(reference)?;
        self.0
            .control_with(&s, &estimates::states(estimates), &reference)
            .map(LoadCommand)
            .map_err(|e| errors::control(py, e))
    }

    /// The values of the chain's switching functions at this state (x − c of every comparison
    /// the generated code branches on, those of σ, ρ, Ω): a sign change between two steps
    /// means a piece boundary was crossed, where an ODE solver should stop.
    fn switches<'py>(
        &self,
        py: Python<'py>,
        p_l: &Bound<'_, PyAny>,
        v_l: &Bound<'_, PyAny>,
        r_l: &Bound<'_, PyAny>,
        omega_l: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = state(p_l, v_l, r_l, omega_l)?;
        let reference = to_reference(reference)?;
        Ok(array(py, self.0.switches(&s, &reference).values()))
    }

    /// Seconds per call of the Rust `control` alone on these inputs (mean of `calls`, inputs
    /// and result through `black_box`): what `benches/overhead.py` subtracts to get the
    /// binding's own cost.
    #[pyo3(signature = (p_l, v_l, r_l, omega_l, reference, calls))]
    fn _seconds_per_call(
        &self,
        py: Python<'_>,
        p_l: &Bound<'_, PyAny>,
        v_l: &Bound<'_, PyAny>,
        r_l: &Bound<'_, PyAny>,
        omega_l: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
        calls: u32,
    ) -> PyResult<f64> {
        use std::hint::black_box;
        let s = state(p_l, v_l, r_l, omega_l)?;
        let reference = to_reference(reference)?;
        let c = &self.0;
        let z = slung_runtime::Estimates::ZERO;
        let calls = calls.max(1);
        let seconds = py.detach(|| {
            let t0 = std::time::Instant::now();
            for _ in 0..calls {
                let _ = black_box(c.control_with(black_box(&s), &z, black_box(&reference)));
            }
            t0.elapsed().as_secs_f64()
        });
        Ok(seconds / f64::from(calls))
    }
}

adaptive_class! {
    /// A load controller with its observers' states, advanced by one Euler step of `period`
    /// after each command.
    AdaptiveLoadController(load::Controller, LoadController),
    step: {
        /// The command at this control step, then the observers one period on; on an error
        /// nothing changes.
        fn step(
            &mut self,
            py: Python<'_>,
            p_l: &Bound<'_, PyAny>,
            v_l: &Bound<'_, PyAny>,
            r_l: &Bound<'_, PyAny>,
            omega_l: &Bound<'_, PyAny>,
            reference: &Bound<'_, PyAny>,
        ) -> PyResult<LoadCommand> {
            let s = state(p_l, v_l, r_l, omega_l)?;
            let reference = to_reference(reference)?;
            self.0
                .step(&s, &reference)
                .map(LoadCommand)
                .map_err(|e| errors::control(py, e))
        }
    }
}
