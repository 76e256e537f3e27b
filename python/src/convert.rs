//! NumPy arrays (or any sequences of numbers) in, NumPy arrays out.

use nalgebra::{SMatrix, SVector};
use numpy::{
    PyArray1, PyArray2, PyArrayDescr, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyComplex, PyFloat, PyInt, PyList, PyString, PyTuple};
use slung_runtime::controller::Reference;

/// Refuses what would become a number only by losing something, with a `TypeError` naming
/// where: complex numbers (their imaginary part; NumPy only warns) and bools (`True` read as
/// 1), as an array's dtype, as a NumPy or Python scalar, or as an element of a list, tuple or
/// object array down to `depth` levels (1 for a vector, 2 for a matrix or a jet). Everything
/// else is left to the extraction after it (which refuses what is not a number).
fn real(obj: &Bound<'_, PyAny>, path: &str, depth: usize) -> PyResult<()> {
    if obj.is_instance_of::<PyFloat>() {
        return Ok(()); // float and np.float64: the common elements first
    }
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        let dtype = a.dtype();
        return match dtype.kind() {
            b'c' | b'b' => Err(PyTypeError::new_err(format!(
                "`{path}` must hold real numbers, got an array of dtype {dtype}{}",
                why(dtype.kind())
            ))),
            b'O' if depth > 0 => elements(obj, path, depth),
            _ => Ok(()),
        };
    }
    let kind = if obj.is_instance_of::<PyBool>() {
        Some(b'b')
    } else if obj.is_instance_of::<PyInt>() {
        None
    } else if obj.is_instance_of::<PyComplex>() {
        Some(b'c') // Python's complex and np.complex128
    } else if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        return if depth > 0 {
            elements(obj, path, depth)
        } else {
            Ok(())
        };
    } else if obj.is_instance_of::<PyString>() {
        None
    } else {
        // Other NumPy scalars (np.bool_, np.complex64, …) carry their dtype.
        obj.getattr(intern!(obj.py(), "dtype"))
            .ok()
            .and_then(|d| d.cast::<PyArrayDescr>().ok().map(|d| d.kind()))
            .filter(|k| matches!(k, b'b' | b'c'))
    };
    match kind {
        Some(k) => Err(PyTypeError::new_err(format!(
            "`{path}` must be a real number, got {} {}{}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default(),
            obj.repr().map(|r| r.to_string()).unwrap_or_default(),
            why(k)
        ))),
        None => Ok(()),
    }
}

/// [`real`] on each element of a sequence.
fn elements(obj: &Bound<'_, PyAny>, path: &str, depth: usize) -> PyResult<()> {
    for (i, x) in obj.try_iter()?.enumerate() {
        real(&x?, &format!("{path}[{i}]"), depth - 1)?;
    }
    Ok(())
}

/// What reading a bool or a complex number as a real one would do.
fn why(kind: u8) -> &'static str {
    if kind == b'c' {
        " (its imaginary part would be dropped)"
    } else {
        " (True would be read as 1)"
    }
}

/// A number: a real Python or NumPy scalar (not a bool, not complex).
pub fn scalar(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(f.value());
    }
    real(obj, name, 0)?;
    obj.extract::<f64>().map_err(|_| {
        PyTypeError::new_err(format!(
            "`{name}` must be a real number, got {}",
            describe(obj)
        ))
    })
}

/// A vector of N numbers: a float64 array read in place, else any sequence of N numbers.
pub fn vector<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<SVector<f64, N>> {
    // Element by element without a borrow of the whole array: NumPy's borrow tracking costs
    // more than the three reads.
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        if a.len() != N {
            return Err(shape_error(
                name,
                &format!("({N},)"),
                &format!("({},)", a.len()),
            ));
        }
        return Ok(match a.to_vec() {
            Ok(v) => SVector::from_column_slice(&v),
            Err(_) => SVector::from_fn(|i, _| a.get_owned([i]).unwrap_or(f64::NAN)),
        });
    }
    real(obj, name, 1)?;
    match obj.extract::<[f64; N]>() {
        Ok(v) => Ok(SVector::from(v)),
        Err(_) => Err(shape_error(name, &format!("({N},)"), &describe(obj))),
    }
}

/// A 3 × 3 matrix (rows first, as NumPy indexes it).
pub fn matrix3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<SMatrix<f64, 3, 3>> {
    if let Ok(a) = obj.cast::<PyArray2<f64>>() {
        if a.shape() != [3, 3] {
            return Err(shape_error(name, "(3, 3)", &format!("{:?}", a.shape())));
        }
        return Ok(match a.to_vec().ok().filter(|_| a.is_c_contiguous()) {
            Some(v) => SMatrix::from_row_slice(&v),
            None => SMatrix::from_fn(|i, j| a.get_owned([i, j]).unwrap_or(f64::NAN)),
        });
    }
    real(obj, name, 2)?;
    match obj.extract::<[[f64; 3]; 3]>() {
        Ok(rows) => Ok(SMatrix::from_fn(|i, j| rows[i][j])),
        Err(_) => Err(shape_error(name, "(3, 3)", &describe(obj))),
    }
}

/// The reference of a `reference=` argument: the desired position and its K − 1 derivatives
/// as a (K, N) array, or a position alone, shape (N,), to hold (its derivatives zero).
pub fn to_reference<const N: usize, const K: usize>(
    obj: &Bound<'_, PyAny>,
) -> PyResult<Reference<N, K>> {
    jet(obj).map(|jet| Reference { jet })
}

fn jet<const N: usize, const K: usize>(obj: &Bound<'_, PyAny>) -> PyResult<[SVector<f64, N>; K]> {
    let wanted = format!("({K}, {N}) (the desired position and its derivatives up to order {}) or ({N},) (a position to hold)", K - 1);
    let mut out = [SVector::<f64, N>::zeros(); K];
    if let Ok(a) = obj.cast::<PyArray2<f64>>() {
        if a.shape() != [K, N] {
            return Err(shape_error(
                "reference",
                &wanted,
                &format!("{:?}", a.shape()),
            ));
        }
        // C order (NumPy's default) in one copy; any other layout element by element.
        let rows = a.to_vec().ok().filter(|_| a.is_c_contiguous());
        for (k, d) in out.iter_mut().enumerate() {
            *d = match &rows {
                Some(v) => SVector::from_column_slice(&v[k * N..(k + 1) * N]),
                None => SVector::from_fn(|i, _| a.get_owned([k, i]).unwrap_or(f64::NAN)),
            };
        }
        return Ok(out);
    }
    real(obj, "reference", 2)?;
    if let Ok(p) = vector::<N>(obj, "reference") {
        out[0] = p;
        return Ok(out);
    }
    match obj.extract::<Vec<[f64; N]>>() {
        Ok(rows) if rows.len() == K => {
            for (d, row) in out.iter_mut().zip(rows) {
                *d = SVector::from(row);
            }
            Ok(out)
        }
        _ => Err(shape_error("reference", &wanted, &describe(obj))),
    }
}

fn describe(obj: &Bound<'_, PyAny>) -> String {
    match obj.getattr("shape") {
        Ok(shape) => format!("shape {shape}"),
        Err(_) => format!(
            "a {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ),
    }
}

fn shape_error(name: &str, wanted: &str, got: &str) -> PyErr {
    PyValueError::new_err(format!(
        "`{name}` must have shape {wanted} of numbers, got {got}"
    ))
}

/// A new float64 array holding the numbers.
pub fn array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// N vectors of 3, one per vehicle or rope: an (N, 3) float64 array, else any sequence of N
/// sequences of 3 numbers.
#[cfg(feature = "team")]
pub fn rows<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[SVector<f64, 3>; N]> {
    let wanted = format!("({N}, 3)");
    if let Ok(a) = obj.cast::<PyArray2<f64>>() {
        if a.shape() != [N, 3] {
            return Err(shape_error(name, &wanted, &format!("{:?}", a.shape())));
        }
        return Ok(core::array::from_fn(|i| {
            SVector::from_fn(|j, _| a.get_owned([i, j]).unwrap_or(f64::NAN))
        }));
    }
    real(obj, name, 2)?;
    match obj.extract::<[[f64; 3]; N]>() {
        Ok(v) => Ok(v.map(SVector::from)),
        Err(_) => Err(shape_error(name, &wanted, &describe(obj))),
    }
}

/// N 3 × 3 matrices (rows first): an (N, 3, 3) float64 array, else nested sequences.
#[cfg(feature = "team")]
pub fn matrices<const N: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<[SMatrix<f64, 3, 3>; N]> {
    let wanted = format!("({N}, 3, 3)");
    if let Ok(a) = obj.cast::<numpy::PyArray3<f64>>() {
        if a.shape() != [N, 3, 3] {
            return Err(shape_error(name, &wanted, &format!("{:?}", a.shape())));
        }
        return Ok(core::array::from_fn(|k| {
            SMatrix::from_fn(|i, j| a.get_owned([k, i, j]).unwrap_or(f64::NAN))
        }));
    }
    real(obj, name, 3)?;
    match obj.extract::<[[[f64; 3]; 3]; N]>() {
        Ok(m) => Ok(m.map(|rows| SMatrix::from_fn(|i, j| rows[i][j]))),
        Err(_) => Err(shape_error(name, &wanted, &describe(obj))),
    }
}

/// A per-vehicle parameter: one number for every vehicle, or n numbers.
#[cfg(feature = "team")]
pub fn per_vehicle(obj: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<f64>> {
    if obj.is_instance_of::<PyFloat>()
        || obj.is_instance_of::<PyInt>()
        || obj.is_instance_of::<PyBool>()
    {
        return Ok(vec![scalar(obj, name)?; n]);
    }
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        if a.ndim() == 0 {
            return Ok(vec![scalar(obj, name)?; n]);
        }
    }
    real(obj, name, 1)?;
    match obj.extract::<Vec<f64>>() {
        Ok(v) if v.len() == n => Ok(v),
        _ => Err(PyValueError::new_err(format!(
            "`{name}` must be one number for every vehicle or {n} numbers (shape ({n},)), got {}",
            describe(obj)
        ))),
    }
}

/// A new float64 array of shape (rows.len(), 3).
#[cfg(feature = "team")]
pub fn array2<'py>(py: Python<'py>, rows: &[[f64; 3]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_slice(py, rows.as_flattened()).reshape([rows.len(), 3])
}
