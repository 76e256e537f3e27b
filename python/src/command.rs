//! The Python classes of the runtime's commands: read-only attributes (NumPy arrays for
//! vectors, floats, bools) and `to_dict()`, declared once per command by [`command_class!`].

/// A frozen class over a runtime command type: a getter per listed field and `to_dict()`;
/// `extra` methods go into the same `#[pymethods]` block (PyO3 allows one per class).
macro_rules! command_class {
    (
        $(#[$doc:meta])*
        $name:ident($inner:ty),
        vectors: [$($(#[$vdoc:meta])* $v:ident),* $(,)?],
        scalars: [$($(#[$sdoc:meta])* $s:ident),* $(,)?],
        flags: [$($(#[$fdoc:meta])* $f:ident),* $(,)?],
        extra: { $($extra:tt)* }
    ) => {
        $(#[$doc])*
        #[pyo3::pyclass(frozen, module = "slung")]
        #[derive(Clone, Copy)]
        pub struct $name(pub $inner);

        #[pyo3::pymethods]
        impl $name {
            $(
                $(#[$vdoc])*
                #[getter]
                fn $v<'py>(&self, py: pyo3::Python<'py>) -> pyo3::Bound<'py, numpy::PyArray1<f64>> {
                    crate::convert::array(py, self.0.$v.as_slice())
                }
            )*
            $(
                $(#[$sdoc])*
                #[getter]
                fn $s(&self) -> f64 {
                    self.0.$s
                }
            )*
            $(
                $(#[$fdoc])*
                #[getter]
                fn $f(&self) -> bool {
                    self.0.$f
                }
            )*

            /// Every attribute by name (vectors as NumPy arrays).
            #[allow(clippy::wrong_self_convention)] // PyO3 methods take &self
            fn to_dict<'py>(&self, py: pyo3::Python<'py>) -> pyo3::PyResult<pyo3::Bound<'py, pyo3::types::PyDict>> {
                use pyo3::types::PyDictMethods;
                let d = pyo3::types::PyDict::new(py);
                $( d.set_item(stringify!($v), crate::convert::array(py, self.0.$v.as_slice()))?; )*
                $( d.set_item(stringify!($s), self.0.$s)?; )*
                $( d.set_item(stringify!($f), self.0.$f)?; )*
                Ok(d)
            }

            fn __repr__(&self) -> String {
                let mut parts: Vec<String> = Vec::new();
                $( parts.push(format!("{}={:?}", stringify!($v), self.0.$v.as_slice())); )*
                $( parts.push(format!("{}={:?}", stringify!($s), self.0.$s)); )*
                $( parts.push(format!("{}={:?}", stringify!($f), self.0.$f)); )*
                format!("{}({})", stringify!($name), parts.join(", "))
            }

            $($extra)*
        }
    };
}
pub(crate) use command_class;
