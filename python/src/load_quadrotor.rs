//! `slung.LoadQuadrotorController` (the load chain on an underactuated quadrotor: thrust
//! with body rates or torque) and `slung.AdaptiveLoadQuadrotorController`.

use crate::adaptive::adaptive_class;
use crate::command::command_class;
use crate::config::{self, Observer, Tolerances};
use crate::convert::{array, matrix3, to_reference, vector};
use crate::errors;
use crate::estimates::{self, Estimate, Estimates};
use numpy::PyArray1;
use pyo3::prelude::*;
use slung_runtime::load_quadrotor::{self as lq, FlightCommand as RtFlight, Interface};

/// The names of the interfaces (`slung.INTERFACES`).
pub fn interface_names() -> Vec<&'static str> {
    Interface::ALL.iter().map(|i| i.name()).collect()
}

fn interface(py: Python<'_>, name: &str) -> PyResult<Interface> {
    errors::interface_named(py, &Interface::ALL, Interface::name, name)
}

command_class! {
    /// Thrust with body rates and torque, and what they come from.
    LoadQuadrotorCommand(lq::Command),
    vectors: [
        /// Ω* = Rᵀω* (rad/s, body frame), for the vehicle's rate loop (rates interface).
        body_rates,
        /// M = J Rᵀω̇_des + Ω × JΩ (N m, body frame; torque interface).
        torque,
        /// U*, the force the load chain asks of a fully actuated vehicle (§5.3).
        force_star,
        /// U_l (5.3).
        force_l,
    ],
    scalars: [
        /// f = U*·b₃ (N).
        thrust,
        /// T_l* = U_l·r_l, the load chain's tension (per unit load mass).
        tension,
        /// V = V_l + w_b(1 − b₃·b₃*) (rates interface).
        lyapunov, lyapunov_dot, lyapunov_dot_formula,
        /// V₃ = V + ½ w_Ω ‖ω − ω*‖² (torque interface).
        lyapunov_torque, lyapunov_torque_dot, lyapunov_torque_dot_formula,
    ],
    flags: [
        /// T_l* ≤ 0: the rope would go slack (§5.4).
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

/// What a flight sends on one interface: the thrust with the body rates or the torque, and
/// what the observers give.
#[pyclass(frozen, module = "slung")]
pub struct FlightCommand {
    command: RtFlight,
    estimate: slung_runtime::Estimate,
}

#[pymethods]
impl FlightCommand {
    /// `rates` or `torque`.
    #[getter]
    fn interface(&self) -> &'static str {
        self.command.interface().name()
    }

    /// f (N).
    #[getter]
    fn thrust(&self) -> f64 {
        self.command.thrust()
    }

    /// Ω* (rad/s, body frame) on the rates interface, M (N m, body frame) on the torque one.
    #[getter]
    fn vector<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        match &self.command {
            RtFlight::Rates { body_rates: v, .. } | RtFlight::Torque { torque: v, .. } => {
                array(py, v.as_slice())
            }
        }
    }

    #[getter]
    fn estimate(&self) -> Estimate {
        Estimate(self.estimate)
    }

    fn __repr__(&self) -> String {
        format!(
            "FlightCommand(interface={:?}, thrust={:?}, vector={:?})",
            self.interface(),
            self.thrust(),
            match &self.command {
                RtFlight::Rates { body_rates: v, .. } | RtFlight::Torque { torque: v, .. } =>
                    v.as_slice().to_vec(),
            }
        )
    }
}

/// The state from the arguments' arrays.
fn state(
    p_l: &Bound<'_, PyAny>,
    v_l: &Bound<'_, PyAny>,
    r_l: &Bound<'_, PyAny>,
    omega_l: &Bound<'_, PyAny>,
    rot: &Bound<'_, PyAny>,
    omega: &Bound<'_, PyAny>,
) -> PyResult<lq::State> {
    Ok(lq::State {
        p_l: vector::<3>(p_l, "p_l")?,
        v_l: vector::<3>(v_l, "v_l")?,
        r_l: vector::<3>(r_l, "r_l")?,
        omega_l: vector::<3>(omega_l, "omega_l")?,
        rot: matrix3(rot, "R")?,
        omega: vector::<3>(omega, "Omega")?,
    })
}

/// The load chain on an underactuated quadrotor: the thrust direction b₃ turned towards U*,
/// commanded as thrust with body rates (for the vehicle's rate loop) or with torque.
#[pyclass(frozen, module = "slung")]
pub struct LoadQuadrotorController(pub lq::Controller);

#[pymethods]
impl LoadQuadrotorController {
    #[new]
    #[pyo3(signature = (*, g, m, m_l, rope_length, k_r, w_r, k_w, w_w, k_b, w_b, k_omega, w_omega, inertia, law, k_yaw = 0.0, yaw = 0.0, observer = None, tolerances = None))]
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
        k_b: f64,
        w_b: f64,
        k_omega: f64,
        w_omega: f64,
        inertia: &Bound<'_, PyAny>,
        law: &Bound<'_, PyAny>,
        k_yaw: f64,
        yaw: f64,
        observer: Option<&Bound<'_, Observer>>,
        tolerances: Option<&Bound<'_, Tolerances>>,
    ) -> PyResult<Self> {
        let inertia: [f64; 3] = vector::<3>(inertia, "inertia")?.into();
        let params = lq::Params {
            g,
            m,
            m_l,
            rope_length,
            k_r,
            w_r,
            k_w,
            w_w,
            k_b,
            w_b,
            k_yaw,
            yaw,
            k_omega,
            w_omega,
            inertia,
            law: config::law(law)?,
            observer: config::observer(observer),
        };
        let c = lq::Controller::new(params).map_err(|e| errors::param(py, e))?;
        Ok(LoadQuadrotorController(
            c.with_tolerances(config::tolerances(tolerances)),
        ))
    }

    /// Rows of the reference: p* and its derivatives up to the sixth.
    #[classattr]
    const JET_LEN: usize = lq::JET_LEN;

    /// The generated instance that evaluates the chain.
    #[getter]
    fn instance(&self) -> &'static str {
        self.0.instance().name()
    }

    /// Every output of the chain (both interfaces) for a state (the load's, the attitude R
    /// body → world and the body rate Ω), the reference (JET_LEN, 3) or a position (3,), and
    /// the observers' states (None: zero).
    #[pyo3(signature = (p_l, v_l, r_l, omega_l, R, Omega, reference, estimates = None))]
    #[allow(non_snake_case)]
    fn control(
        &self,
        py: Python<'_>,
        p_l: &Bound<'_, PyAny>,
        v_l: &Bound<'_, PyAny>,
        r_l: &Bound<'_, PyAny>,
        omega_l: &Bound<'_, PyAny>,
        R: &Bound<'_, PyAny>,
        Omega: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
        estimates: Option<&Bound<'_, Estimates>>,
    ) -> PyResult<LoadQuadrotorCommand> {
        let s = state(p_l, v_l, r_l, omega_l, R, Omega)?;
        let reference = to_reference(reference)?;
        self.0
            .control_with(&s, &estimates::states(estimates), &reference)
            .map(LoadQuadrotorCommand)
            .map_err(|e| errors::control(py, e))
    }

    /// The values of the chain's switching functions at this state (x − c of every comparison
    /// the generated code branches on, those of σ, ρ, Ω): a sign change between two steps
    /// means a piece boundary was crossed, where an ODE solver should stop.
    #[allow(non_snake_case)]
    fn switches<'py>(
        &self,
        py: Python<'py>,
        p_l: &Bound<'_, PyAny>,
        v_l: &Bound<'_, PyAny>,
        r_l: &Bound<'_, PyAny>,
        omega_l: &Bound<'_, PyAny>,
        R: &Bound<'_, PyAny>,
        Omega: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = state(p_l, v_l, r_l, omega_l, R, Omega)?;
        let reference = to_reference(reference)?;
        Ok(array(py, self.0.switches(&s, &reference).values()))
    }

    /// The command of one interface (`rates` or `torque`) alone, through its generated
    /// command group: a fraction of `control`'s work, with the same checks.
    #[pyo3(signature = (interface, p_l, v_l, r_l, omega_l, R, Omega, reference, estimates = None))]
    #[allow(non_snake_case)]
    fn command(
        &self,
        py: Python<'_>,
        interface: &str,
        p_l: &Bound<'_, PyAny>,
        v_l: &Bound<'_, PyAny>,
        r_l: &Bound<'_, PyAny>,
        omega_l: &Bound<'_, PyAny>,
        R: &Bound<'_, PyAny>,
        Omega: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
        estimates: Option<&Bound<'_, Estimates>>,
    ) -> PyResult<FlightCommand> {
        let i = self::interface(py, interface)?;
        let s = state(p_l, v_l, r_l, omega_l, R, Omega)?;
        let reference = to_reference(reference)?;
        self.0
            .command_with(i, &s, &estimates::states(estimates), &reference)
            .map(|(command, estimate)| FlightCommand { command, estimate })
            .map_err(|e| errors::control(py, e))
    }
}

adaptive_class! {
    /// A quadrotor load controller with its observers' states, advanced by one Euler step
    /// of `period` after each command.
    AdaptiveLoadQuadrotorController(lq::Controller, LoadQuadrotorController),
    step: {
        /// The flight command of an interface at this control step, then the observers one
        /// period on; on an error nothing changes.
        #[allow(non_snake_case)]
        fn step(
            &mut self,
            py: Python<'_>,
            interface: &str,
            p_l: &Bound<'_, PyAny>,
            v_l: &Bound<'_, PyAny>,
            r_l: &Bound<'_, PyAny>,
            omega_l: &Bound<'_, PyAny>,
            R: &Bound<'_, PyAny>,
            Omega: &Bound<'_, PyAny>,
            reference: &Bound<'_, PyAny>,
        ) -> PyResult<FlightCommand> {
            let i = self::interface(py, interface)?;
            let s = state(p_l, v_l, r_l, omega_l, R, Omega)?;
            let reference = to_reference(reference)?;
            self.0
                .step(i, &s, &reference)
                .map(|(command, estimate)| FlightCommand { command, estimate })
                .map_err(|e| errors::control(py, e))
        }
    }
}
