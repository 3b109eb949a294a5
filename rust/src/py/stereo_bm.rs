//! Bindings of StereoBM and its shared post-processing (speckles, left-right check, valid ROI).
//! They only translate: take views, run the kernel with the GIL released, map the error.

use super::params::PyBmParams;
use super::{run, to_py};
use crate::matching::roi::{valid_disparity_roi as roi_kernel, Rect};
use crate::matching::stereo_bm::{ComputeOptions, StereoBm};
use crate::post::speckle::{filter_speckles as speckle_kernel, SpeckleScratch};
use crate::post::validate_disparity::validate_disparity as validate_kernel;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2, PyReadwriteArray2};
use pyo3::prelude::*;

type RectTuple = (i64, i64, i64, i64);

fn rect((x, y, width, height): RectTuple) -> Rect {
    Rect::new(x, y, width, height)
}

/// The Rust StereoBM matcher: parameters come with each call; the object keeps a pool of
/// scratch buffers, so threads may share it.
#[pyclass(frozen, module = "stereors._core")]
pub struct StereoBmMatcher {
    inner: StereoBm,
}

#[pymethods]
impl StereoBmMatcher {
    #[new]
    fn new() -> Self {
        StereoBmMatcher { inner: StereoBm::new() }
    }

    #[pyo3(signature = (left, right, params, row_overflow, float_output))]
    #[allow(clippy::type_complexity)]
    fn compute<'py>(
        &self,
        py: Python<'py>,
        left: PyReadonlyArray2<'py, u8>,
        right: PyReadonlyArray2<'py, u8>,
        params: &PyBmParams,
        row_overflow: bool,
        float_output: bool,
    ) -> PyResult<Option<(Bound<'py, PyArray2<i16>>, Option<Bound<'py, PyArray2<f32>>>)>> {
        let p = params.inner;
        let opts = ComputeOptions {
            row_overflow,
            float_output,
        };
        let (l, r) = (left.as_array(), right.as_array());
        let out = run(py, || self.inner.compute(l, r, &p, opts))?.map_err(to_py)?;
        Ok(out.map(|o| (o.disparity.into_pyarray(py), o.disparity_px.map(|f| f.into_pyarray(py)))))
    }
}

/// An image cv2.filterSpeckles accepts.
#[derive(FromPyObject)]
enum SpeckleImage<'py> {
    I16(PyReadwriteArray2<'py, i16>),
    U8(PyReadwriteArray2<'py, u8>),
}

#[pyfunction]
#[pyo3(signature = (img, new_val, max_speckle_size, max_diff))]
fn filter_speckles(
    py: Python<'_>,
    img: SpeckleImage<'_>,
    new_val: i64,
    max_speckle_size: i64,
    max_diff: i64,
) -> PyResult<()> {
    let mut scratch = SpeckleScratch::default();
    match img {
        SpeckleImage::I16(mut a) => {
            let v = a.as_array_mut();
            let nv = new_val as i16; // the Python layer passes a value of the image's type
            run(py, || speckle_kernel(v, nv, max_speckle_size, max_diff, &mut scratch))
        }
        SpeckleImage::U8(mut a) => {
            let v = a.as_array_mut();
            let nv = new_val as u8;
            run(py, || speckle_kernel(v, nv, max_speckle_size, max_diff, &mut scratch))
        }
    }?
    .map_err(to_py)
}

/// A cost map cv2.validateDisparity accepts.
#[derive(FromPyObject)]
enum CostMap<'py> {
    I16(PyReadonlyArray2<'py, i16>),
    I32(PyReadonlyArray2<'py, i32>),
}

#[pyfunction]
#[pyo3(signature = (disparity, cost, min_disparity, number_of_disparities, disp12_max_disp))]
fn validate_disparity(
    py: Python<'_>,
    mut disparity: PyReadwriteArray2<'_, i16>,
    cost: CostMap<'_>,
    min_disparity: i64,
    number_of_disparities: i64,
    disp12_max_disp: i64,
) -> PyResult<()> {
    let d = disparity.as_array_mut();
    match &cost {
        CostMap::I16(c) => {
            let c = c.as_array();
            run(py, || {
                validate_kernel(d, c, min_disparity, number_of_disparities, disp12_max_disp)
            })
        }
        CostMap::I32(c) => {
            let c = c.as_array();
            run(py, || {
                validate_kernel(d, c, min_disparity, number_of_disparities, disp12_max_disp)
            })
        }
    }?
    .map_err(to_py)
}

#[pyfunction]
#[pyo3(signature = (roi1, roi2, min_disparity, number_of_disparities, block_size))]
fn valid_disparity_roi(
    roi1: RectTuple,
    roi2: RectTuple,
    min_disparity: i64,
    number_of_disparities: i64,
    block_size: i64,
) -> RectTuple {
    let r = roi_kernel(rect(roi1), rect(roi2), min_disparity, number_of_disparities, block_size);
    (r.x, r.y, r.width, r.height)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<StereoBmMatcher>()?;
    m.add_function(wrap_pyfunction!(filter_speckles, m)?)?;
    m.add_function(wrap_pyfunction!(validate_disparity, m)?)?;
    m.add_function(wrap_pyfunction!(valid_disparity_roi, m)?)?;
    Ok(())
}
