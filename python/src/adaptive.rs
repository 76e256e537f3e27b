//! The adaptive controllers' classes: a controller with its observers' states, advanced by
//! one Euler step of `period` after each command (`slung_runtime::AdaptiveController`).

/// A class over `AdaptiveController<$controller>` built from the Python controller class
/// `$wrapper`; `step` (which differs per system) goes into the same `#[pymethods]` block.
macro_rules! adaptive_class {
    (
        $(#[$doc:meta])*
        $name:ident($controller:ty, $wrapper:ty),
        step: { $($step:tt)* }
    ) => {
        $(#[$doc])*
        #[pyo3::pyclass(module = "slung")]
        pub struct $name(slung_runtime::AdaptiveController<$controller>);

        #[pyo3::pymethods]
        impl $name {
            #[new]
            fn new(py: pyo3::Python<'_>, controller: &$wrapper, period: f64) -> pyo3::PyResult<Self> {
                slung_runtime::AdaptiveController::new(controller.0, period)
                    .map($name)
                    .map_err(|e| crate::errors::param(py, e))
            }

            $($step)*

            /// The observers' states z_d, z_a (settable, e.g. from the last flight's).
            #[getter]
            fn get_estimates(&self) -> crate::estimates::Estimates {
                crate::estimates::Estimates(*self.0.estimates())
            }

            #[setter]
            fn set_estimates(&mut self, z: &crate::estimates::Estimates) {
                self.0.set_estimates(z.0);
            }

            #[getter]
            fn period(&self) -> f64 {
                self.0.period()
            }

            /// Back to z = 0.
            fn reset(&mut self) {
                self.0.reset();
            }
        }
    };
}
pub(crate) use adaptive_class;
