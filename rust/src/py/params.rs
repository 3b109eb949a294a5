//! The matchers' parameter structs as Python objects: built once with named fields (keyword
//! arguments, cv2's meaning, no defaults: those live in python/stereors/cv/), handed to the
//! compute calls whole instead of long tuples of ints.

use crate::matching::roi::Rect;
use crate::matching::sgbm::SgbmParams;
use crate::matching::stereo_bm::BmParams;
use pyo3::prelude::*;

type RectTuple = (i64, i64, i64, i64);

/// cv2.StereoSGBM's parameters, as the object holds them (the kernel applies cv2's coercions).
#[pyclass(frozen, module = "stereors._core", name = "SgbmParams")]
pub struct PySgbmParams {
    pub(super) inner: SgbmParams,
}

#[pymethods]
impl PySgbmParams {
    #[new]
    #[pyo3(signature = (*, min_disparity, num_disparities, block_size, p1, p2, disp12_max_diff, pre_filter_cap, uniqueness_ratio, speckle_window_size, speckle_range, mode))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        min_disparity: i32,
        num_disparities: i32,
        block_size: i32,
        p1: i32,
        p2: i32,
        disp12_max_diff: i32,
        pre_filter_cap: i32,
        uniqueness_ratio: i32,
        speckle_window_size: i32,
        speckle_range: i32,
        mode: i32,
    ) -> Self {
        let inner = SgbmParams {
            min_disparity,
            num_disparities,
            block_size,
            p1,
            p2,
            disp12_max_diff,
            pre_filter_cap,
            uniqueness_ratio,
            speckle_window_size,
            speckle_range,
            mode,
        };
        PySgbmParams { inner }
    }

    fn __repr__(&self) -> String {
        format!("SgbmParams({:?})", self.inner)
    }
}

/// cv2.StereoBM's parameters and its two valid-pixel rectangles (x, y, width, height).
#[pyclass(frozen, module = "stereors._core", name = "BmParams")]
pub struct PyBmParams {
    pub(super) inner: BmParams,
}

#[pymethods]
impl PyBmParams {
    #[new]
    #[pyo3(signature = (*, num_disparities, block_size, min_disparity, prefilter_type, prefilter_size, prefilter_cap, texture_threshold, uniqueness_ratio, speckle_window_size, speckle_range, disp12_max_diff, roi1, roi2))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        num_disparities: i32,
        block_size: i32,
        min_disparity: i32,
        prefilter_type: i32,
        prefilter_size: i32,
        prefilter_cap: i32,
        texture_threshold: i32,
        uniqueness_ratio: i32,
        speckle_window_size: i32,
        speckle_range: i32,
        disp12_max_diff: i32,
        roi1: RectTuple,
        roi2: RectTuple,
    ) -> Self {
        let rect = |(x, y, w, h): RectTuple| Rect::new(x, y, w, h);
        let inner = BmParams {
            num_disparities,
            block_size,
            min_disparity,
            prefilter_type,
            prefilter_size,
            prefilter_cap,
            texture_threshold,
            uniqueness_ratio,
            speckle_window_size,
            speckle_range,
            disp12_max_diff,
            roi1: rect(roi1),
            roi2: rect(roi2),
        };
        PyBmParams { inner }
    }

    fn __repr__(&self) -> String {
        format!("BmParams({:?})", self.inner)
    }
}

pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySgbmParams>()?;
    m.add_class::<PyBmParams>()
}
