//! Binding of the dense matcher (dense/): translate only.

use super::to_py;
use crate::dense;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use std::sync::{Mutex, TryLockError};

/// The buffers of one DenseStereo, kept between its calls. A call finding them in use by
/// another thread works with buffers of its own.
#[pyclass(frozen, module = "stereors._core")]
#[derive(Default)]
pub struct DenseWorkspace {
    inner: Mutex<dense::DenseScratch>,
}

#[pymethods]
impl DenseWorkspace {
    #[new]
    fn new() -> Self {
        Self::default()
    }
}

type DenseArrays<'py> = (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<bool>>);

#[pyfunction]
#[pyo3(signature = (left, right, num_disparities, min_disparity, paths, p1, p2, edge_scale, lr_tolerance, fill, smooth_lambda, workspace=None))]
#[allow(clippy::too_many_arguments)]
fn dense_disparity<'py>(
    py: Python<'py>,
    left: PyReadonlyArray2<'py, u8>,
    right: PyReadonlyArray2<'py, u8>,
    num_disparities: usize,
    min_disparity: i32,
    paths: usize,
    p1: u16,
    p2: u16,
    edge_scale: f32,
    lr_tolerance: i32,
    fill: bool,
    smooth_lambda: f64,
    workspace: Option<&DenseWorkspace>,
) -> PyResult<DenseArrays<'py>> {
    let (l, r) = (left.as_array(), right.as_array());
    let penalties = dense::aggregate::Penalties { p1, p2, edge_scale };
    let p = dense::DenseParams { num_disparities, min_disparity, paths, penalties, lr_tolerance, fill, smooth_lambda };
    let out = py
        .detach(|| {
            let mut own = dense::DenseScratch::default();
            // A poisoned lock only means an earlier call panicked; its buffers are still buffers.
            let mut shared = workspace.and_then(|w| match w.inner.try_lock() {
                Ok(g) => Some(g),
                Err(TryLockError::Poisoned(e)) => Some(e.into_inner()),
                Err(TryLockError::WouldBlock) => None,
            });
            let ws = shared.as_deref_mut().unwrap_or(&mut own);
            dense::dense_disparity(l, r, &p, ws)
        })
        .map_err(to_py)?;
    Ok((out.disparity.into_pyarray(py), out.confidence.into_pyarray(py), out.filled.into_pyarray(py)))
}

pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<DenseWorkspace>()?;
    m.add_function(wrap_pyfunction!(dense_disparity, m)?)
}
