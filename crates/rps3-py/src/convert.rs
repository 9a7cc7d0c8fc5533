//! numpy ↔ nalgebra conversion helpers. Shapes are checked by the Python
//! layer before the call; these re-check and answer with ValueError.

use nalgebra::Matrix3;
use nalgebra::Vector3;
use numpy::ndarray::{Array2, ArrayView2};
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use rps3_core::kinematics::{LegLengths, Pose};

/// Rows of an (N, 3) array as vectors.
pub fn rows(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Vector3<f64>>> {
    let v: ArrayView2<'_, f64> = a.as_array();
    if v.ncols() != 3 {
        return Err(crate::errors::argument(format!(
            "{name} must have shape (N, 3), got {:?}",
            v.shape()
        )));
    }
    Ok(v.rows()
        .into_iter()
        .map(|r| Vector3::new(r[0], r[1], r[2]))
        .collect())
}

/// Rows of an (N, 3) array as poses `(z, alpha, beta)`.
pub fn pose_rows(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Pose>> {
    Ok(rows(name, a)?.into_iter().map(Pose::from_vector).collect())
}

/// Rows of an (N, 3) array as leg lengths.
pub fn length_rows(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<LegLengths>> {
    Ok(rows(name, a)?
        .into_iter()
        .map(LegLengths::from_vector)
        .collect())
}

/// Vectors (or poses, or leg lengths) as an (N, 3) array.
pub fn to_array2<'py, V: Copy + Into<Vector3<f64>>>(
    py: Python<'py>,
    v: &[V],
) -> Bound<'py, PyArray2<f64>> {
    let mut a = Array2::<f64>::zeros((v.len(), 3));
    for (i, x) in v.iter().enumerate() {
        let x: Vector3<f64> = (*x).into();
        for k in 0..3 {
            a[(i, k)] = x[k];
        }
    }
    a.into_pyarray(py)
}

/// A 3×3 matrix as a (3, 3) array.
pub fn matrix(m: &Matrix3<f64>) -> Array2<f64> {
    Array2::from_shape_fn((3, 3), |(r, c)| m[(r, c)])
}

/// Fixed-width rows as an (N, W) array.
pub fn to_array2_rows<'py, const W: usize>(
    py: Python<'py>,
    v: &[[f64; W]],
    _width: usize,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((v.len(), W), |(i, k)| v[i][k]).into_pyarray(py)
}
