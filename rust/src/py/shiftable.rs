//! Binding of the shiftable-window matcher of chosen pixels (matching/shiftable.rs): translate only.

use super::{run, to_py};
use crate::matching::shiftable;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

type Pair<'py> = (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>);

#[pyfunction]
#[pyo3(signature = (left, right, ys, xs, lo, hi, block_size))]
#[allow(clippy::too_many_arguments)]
fn shiftable_disparity<'py>(
    py: Python<'py>,
    left: PyReadonlyArray2<'py, u8>,
    right: PyReadonlyArray2<'py, u8>,
    ys: PyReadonlyArray1<'py, i64>,
    xs: PyReadonlyArray1<'py, i64>,
    lo: PyReadonlyArray1<'py, i64>,
    hi: PyReadonlyArray1<'py, i64>,
    block_size: usize,
) -> PyResult<Pair<'py>> {
    let (l, r) = (left.as_array(), right.as_array());
    let (y, x, a, b) = (ys.as_array(), xs.as_array(), lo.as_array(), hi.as_array());
    let m = run(py, || shiftable::shiftable_disparity(l, r, y, x, a, b, block_size))?.map_err(to_py)?;
    Ok((m.disparity.into_pyarray(py), m.cost.into_pyarray(py)))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(shiftable_disparity, m)?)?;
    Ok(())
}
