//! Binding of the sub-pixel disparity refinement (refine.rs): translate only.

use super::{run, to_py};
use crate::post::refine;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

#[pyfunction]
#[pyo3(signature = (left, right, disparity, radius_x, radius_y, iterations, max_step, max_shift))]
#[allow(clippy::too_many_arguments)]
fn refine_disparity<'py>(
    py: Python<'py>,
    left: PyReadonlyArray2<'py, u8>,
    right: PyReadonlyArray2<'py, u8>,
    disparity: PyReadonlyArray2<'py, f32>,
    radius_x: usize,
    radius_y: usize,
    iterations: usize,
    max_step: f64,
    max_shift: f64,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let (l, r, d) = (left.as_array(), right.as_array(), disparity.as_array());
    let p = refine::RefineParams {
        radius_x,
        radius_y,
        iterations,
        max_step,
        max_shift,
    };
    let out = run(py, || refine::refine_disparity(l, r, d, p))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(refine_disparity, m)?)?;
    Ok(())
}
