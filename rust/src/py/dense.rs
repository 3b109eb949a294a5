//! Binding of the dense matcher (dense/): translate only.

use super::{run, to_py};
use crate::matching::dense;
use crate::matching::dense::kernels;
use numpy::{IntoPyArray, PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3};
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

type DenseArrays<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<bool>>,
);

#[pyfunction]
#[pyo3(signature = (left, right, num_disparities, min_disparity, paths, p1, p2, edge_scale, lr_tolerance, fill, smooth_lambda, workspace=None, half_resolution=false))]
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
    half_resolution: bool,
) -> PyResult<DenseArrays<'py>> {
    let (l, r) = (left.as_array(), right.as_array());
    let penalties = dense::aggregate::Penalties { p1, p2, edge_scale };
    let p = dense::DenseParams {
        num_disparities,
        min_disparity,
        paths,
        penalties,
        lr_tolerance,
        fill,
        smooth_lambda,
        half_resolution,
    };
    let out = run(py, || {
        let mut own = dense::DenseScratch::default();
        // A poisoned lock only means an earlier call panicked; its buffers are still buffers.
        let mut shared = workspace.and_then(|w| match w.inner.try_lock() {
            Ok(g) => Some(g),
            Err(TryLockError::Poisoned(e)) => Some(e.into_inner()),
            Err(TryLockError::WouldBlock) => None,
        });
        let ws = shared.as_deref_mut().unwrap_or(&mut own);
        dense::dense_disparity(l, r, &p, ws)
    })?
    .map_err(to_py)?;
    Ok((
        out.disparity.into_pyarray(py),
        out.confidence.into_pyarray(py),
        out.filled.into_pyarray(py),
    ))
}

#[pyfunction]
fn dense_census<'py>(py: Python<'py>, image: PyReadonlyArray2<'py, u8>) -> PyResult<Bound<'py, PyArray2<u64>>> {
    let v = image.as_array();
    Ok(run(py, || kernels::census_transform(v))?.into_pyarray(py))
}

#[pyfunction]
fn dense_costs<'py>(
    py: Python<'py>,
    left: PyReadonlyArray2<'py, u8>,
    right: PyReadonlyArray2<'py, u8>,
    num_disparities: usize,
    min_disparity: i32,
) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let (l, r) = (left.as_array(), right.as_array());
    let out = run(py, || kernels::census_costs(l, r, num_disparities, min_disparity))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn dense_aggregate<'py>(
    py: Python<'py>,
    costs: PyReadonlyArray3<'py, u8>,
    guide: PyReadonlyArray2<'py, u8>,
    paths: usize,
    p1: u16,
    p2: u16,
    edge_scale: f32,
) -> PyResult<Bound<'py, PyArray3<u16>>> {
    let (c, g) = (costs.as_array(), guide.as_array());
    let pen = dense::aggregate::Penalties { p1, p2, edge_scale };
    let out = run(py, || kernels::aggregate_costs(c, g, paths, pen))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

type WinnerArrays<'py> = (
    Bound<'py, PyArray2<i16>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<i16>>,
);

#[pyfunction]
fn dense_winners<'py>(
    py: Python<'py>,
    aggregated: PyReadonlyArray3<'py, u16>,
    min_disparity: i32,
) -> PyResult<WinnerArrays<'py>> {
    let s = aggregated.as_array();
    let (b, sub, r, right) = run(py, || kernels::winners(s, min_disparity))?.map_err(to_py)?;
    Ok((
        b.into_pyarray(py),
        sub.into_pyarray(py),
        r.into_pyarray(py),
        right.into_pyarray(py),
    ))
}

#[pyfunction]
fn dense_lr_states<'py>(
    py: Python<'py>,
    best: PyReadonlyArray2<'py, i16>,
    right: PyReadonlyArray2<'py, i16>,
    num_disparities: usize,
    min_disparity: i32,
    tolerance: i32,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let (b, r) = (best.as_array(), right.as_array());
    let out = run(py, || {
        kernels::lr_states(b, r, num_disparities, min_disparity, tolerance)
    })?
    .map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

/// A filled disparity map and the mask of the pixels that were filled.
type Filled<'py> = (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<bool>>);

#[pyfunction]
fn dense_fill<'py>(
    py: Python<'py>,
    disparity: PyReadonlyArray2<'py, f32>,
    state: PyReadonlyArray2<'py, u8>,
    min_disparity: i32,
) -> PyResult<Filled<'py>> {
    let (d, s) = (disparity.as_array(), state.as_array());
    let (out, filled) = run(py, || kernels::fill_holes(d, s, min_disparity))?.map_err(to_py)?;
    Ok((out.into_pyarray(py), filled.into_pyarray(py)))
}

#[pyfunction]
fn dense_halve<'py>(py: Python<'py>, image: PyReadonlyArray2<'py, u8>) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let v = image.as_array();
    Ok(run(py, || kernels::halve_image(v))?.into_pyarray(py))
}

#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn dense_upsample<'py>(
    py: Python<'py>,
    disparity: PyReadonlyArray2<'py, f32>,
    confidence: PyReadonlyArray2<'py, f32>,
    filled: PyReadonlyArray2<'py, bool>,
    half_guide: PyReadonlyArray2<'py, u8>,
    guide: PyReadonlyArray2<'py, u8>,
    num_disparities: usize,
    min_disparity: i32,
) -> PyResult<DenseArrays<'py>> {
    let (d, c, f) = (disparity.as_array(), confidence.as_array(), filled.as_array());
    let (hg, g) = (half_guide.as_array(), guide.as_array());
    let out = run(py, || kernels::upsample(d, c, f, hg, g, num_disparities, min_disparity))?.map_err(to_py)?;
    Ok((
        out.disparity.into_pyarray(py),
        out.confidence.into_pyarray(py),
        out.filled.into_pyarray(py),
    ))
}

pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<DenseWorkspace>()?;
    m.add_function(wrap_pyfunction!(dense_disparity, m)?)?;
    m.add_function(wrap_pyfunction!(dense_census, m)?)?;
    m.add_function(wrap_pyfunction!(dense_costs, m)?)?;
    m.add_function(wrap_pyfunction!(dense_aggregate, m)?)?;
    m.add_function(wrap_pyfunction!(dense_winners, m)?)?;
    m.add_function(wrap_pyfunction!(dense_lr_states, m)?)?;
    m.add_function(wrap_pyfunction!(dense_fill, m)?)?;
    m.add_function(wrap_pyfunction!(dense_halve, m)?)?;
    m.add_function(wrap_pyfunction!(dense_upsample, m)?)
}
