//! NumPy ⇄ fixed-size Rust arrays at the boundary: shape checks here, finiteness via env-core.

use nalgebra::{Isometry3, Matrix3, Vector3};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayLikeDyn};
use pyo3::prelude::*;

use crate::errors::{self, IntoPyResult};

/// Any array-like accepted as float64 input (lists, tuples, arrays of any numeric dtype).
type ArrayIn<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

/// A 1-D input of exactly `N` finite values, e.g. `q` of shape `(7,)`, from any float array-like.
///
/// # Errors
/// `InvalidInputError` (a `ValueError`) naming `name` when the value is not convertible to float64,
/// has the wrong shape or contains a NaN/inf.
pub fn vector<const N: usize>(
    py: Python<'_>,
    name: &'static str,
    value: &Bound<'_, PyAny>,
) -> PyResult<[f64; N]> {
    let array: ArrayIn<'_> = value
        .extract()
        .map_err(|e| errors::conversion_error(py, name, &[N], e))?;
    let view = array.as_array();
    if view.shape() != [N] {
        return Err(errors::shape_error(py, name, &[N], view.shape()));
    }
    let mut out = [0.0; N];
    for (o, v) in out.iter_mut().zip(view.iter()) {
        *o = *v;
    }
    env_core::error::check_finite(name, &out, N).py_err(py)?;
    Ok(out)
}

/// A 2-D input of exactly `R × C` finite values (e.g. a 4×4 pose), from any float array-like.
///
/// # Errors
/// `InvalidInputError` naming `name` for a wrong shape, a non-float value or a NaN/inf.
pub fn matrix<const R: usize, const C: usize>(
    py: Python<'_>,
    name: &'static str,
    value: &Bound<'_, PyAny>,
) -> PyResult<[[f64; C]; R]> {
    let array: ArrayIn<'_> = value
        .extract()
        .map_err(|e| errors::conversion_error(py, name, &[R, C], e))?;
    let view = array.as_array();
    if view.shape() != [R, C] {
        return Err(errors::shape_error(py, name, &[R, C], view.shape()));
    }
    let mut out = [[0.0; C]; R];
    let mut flat = Vec::with_capacity(R * C);
    for (k, v) in view.iter().enumerate() {
        out[k / C][k % C] = *v;
        flat.push(*v);
    }
    env_core::error::check_finite(name, &flat, R * C).py_err(py)?;
    Ok(out)
}

/// Like [`vector`], with `default` when the argument is omitted (`None`).
pub fn vector_or<const N: usize>(
    py: Python<'_>,
    name: &'static str,
    value: Option<&Bound<'_, PyAny>>,
    default: [f64; N],
) -> PyResult<[f64; N]> {
    match value {
        Some(v) => vector(py, name, v),
        None => Ok(default),
    }
}

/// `(N,)` float64 array.
pub fn array1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    Array1::from(v.to_vec()).into_pyarray(py)
}

/// `(R, C)` float64 array from any nalgebra-indexable matrix.
pub fn array2<'py>(
    py: Python<'py>,
    (rows, cols): (usize, usize),
    at: impl Fn(usize, usize) -> f64,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((rows, cols), |(i, j)| at(i, j)).into_pyarray(py)
}

/// The 4×4 homogeneous matrix of a pose given by rotation and origin.
pub fn homogeneous(r: &Matrix3<f64>, p: &Vector3<f64>, i: usize, j: usize) -> f64 {
    match (i, j) {
        (0..=2, 0..=2) => r[(i, j)],
        (0..=2, 3) => p[i],
        (3, 3) => 1.0,
        _ => 0.0,
    }
}

/// `(4, 4)` float64 array of an isometry.
pub fn pose<'py>(py: Python<'py>, x: &Isometry3<f64>) -> Bound<'py, PyArray2<f64>> {
    let r = x.rotation.to_rotation_matrix().into_inner();
    let p = x.translation.vector;
    array2(py, (4, 4), |i, j| homogeneous(&r, &p, i, j))
}

/// `(K, 4, 4)` float64 array of K poses.
pub fn poses<'py>(
    py: Python<'py>,
    rotations: &[Matrix3<f64>],
    origins: &[Vector3<f64>],
) -> Bound<'py, PyArray3<f64>> {
    Array3::from_shape_fn((rotations.len(), 4, 4), |(k, i, j)| {
        homogeneous(&rotations[k], &origins[k], i, j)
    })
    .into_pyarray(py)
}
