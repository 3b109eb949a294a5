//! Python bindings: extract arrays, run the kernel with the GIL released, map the error,
//! hand the owned result to numpy. No arithmetic and no defaults live here (they are in
//! python/stereors/); dtype dispatch goes through the small enums below.

use crate::error::StereoError as KernelError;
use crate::pool::{self, Stopped};
use crate::{mapping::depth, mapping::edges, mapping::grid, mapping::occupancy, matching::block_matching};
use numpy::{IntoPyArray, PyArray2, PyArray3, PyReadonlyArray2};
use pyo3::exceptions::PyMemoryError;
use pyo3::prelude::*;

mod dense;
mod maps;
mod params;
mod refine;
mod sgbm;
mod shiftable;
mod stereo_bm;
mod synthetic;
mod underside;

// The Python class (stereors.errors.StereoError, a ValueError and a cv2.error) so that
// kernels and Python code raise one type, which pickles as `stereors.StereoError`.
pyo3::import_exception!(stereors.errors, StereoError);

/// Runs `$body` with `$view` bound to the array view of whichever dtype `$arr` holds, with
/// the GIL released. One generic kernel serves every dtype; only this dispatch is repeated.
macro_rules! detach_on_view {
    ($py:expr, $arr:expr, $ty:ident { $($variant:ident),+ }, |$view:ident| $body:expr) => {
        match $arr {
            $( $ty::$variant(a) => {
                let $view = a.as_array();
                run($py, || $body)
            } )+
        }
    };
}

fn to_py(e: KernelError) -> PyErr {
    StereoError::new_err(e.to_string())
}

/// Runs a kernel with the GIL released on this process's thread pool (made anew in a forked
/// child), checking for Ctrl-C meanwhile: a KeyboardInterrupt (or whatever a signal handler
/// raises) stops kernels that check their cancel token and is raised here.
pub(crate) fn run<R: Send>(py: Python<'_>, job: impl FnOnce() -> R + Send) -> PyResult<R> {
    py.detach(|| pool::run_interruptible(job, || Python::attach(|py| py.check_signals().err())))
        .map_err(|stop| match stop {
            Stopped::Interrupted(e) => e,
            Stopped::NoThreads(message) => PyMemoryError::new_err(message),
        })
}

/// A disparity map in any of the dtypes cv2.reprojectImageTo3D accepts.
#[derive(FromPyObject)]
enum Disparity<'py> {
    F32(PyReadonlyArray2<'py, f32>),
    I16(PyReadonlyArray2<'py, i16>),
    U8(PyReadonlyArray2<'py, u8>),
    I32(PyReadonlyArray2<'py, i32>),
}

/// A float image for grid reductions (the one float dispatch enum of the bindings).
#[derive(FromPyObject)]
pub(crate) enum FloatImage<'py> {
    F32(PyReadonlyArray2<'py, f32>),
    F64(PyReadonlyArray2<'py, f64>),
}

#[pyfunction]
#[pyo3(signature = (left, right, num_disparities, block_size, min_disparity, subpixel))]
fn sad_disparity<'py>(
    py: Python<'py>,
    left: PyReadonlyArray2<'py, u8>,
    right: PyReadonlyArray2<'py, u8>,
    num_disparities: usize,
    block_size: usize,
    min_disparity: i32,
    subpixel: bool,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let (l, r) = (left.as_array(), right.as_array());
    let params = block_matching::SadParams {
        num_disparities,
        block_size,
        min_disparity,
        subpixel,
    };
    let out = run(py, || block_matching::sad_disparity(l, r, params))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

#[pyfunction]
#[pyo3(signature = (disparity, focal_px, baseline, scale, invalid, doffs))]
fn disparity_to_depth<'py>(
    py: Python<'py>,
    disparity: Disparity<'py>,
    focal_px: f64,
    baseline: f64,
    scale: f64,
    invalid: f32,
    doffs: f64,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let out = detach_on_view!(py, &disparity, Disparity { F32, I16, U8, I32 }, |v| {
        depth::disparity_to_depth(v, focal_px, baseline, scale, invalid, doffs)
    })?
    .map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

#[pyfunction]
#[pyo3(signature = (disparity, q, handle_missing_values))]
fn reproject_image_to_3d<'py>(
    py: Python<'py>,
    disparity: Disparity<'py>,
    q: [[f64; 4]; 4],
    handle_missing_values: bool,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let out = detach_on_view!(py, &disparity, Disparity { F32, I16, U8, I32 }, |v| {
        depth::reproject_to_3d(v, &q, handle_missing_values)
    })?
    .map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

#[pyfunction]
#[pyo3(signature = (image, threshold))]
fn sobel_edges<'py>(
    py: Python<'py>,
    image: PyReadonlyArray2<'py, u8>,
    threshold: Option<f64>,
) -> PyResult<Bound<'py, PyArray2<bool>>> {
    let v = image.as_array();
    Ok(run(py, || edges::sobel_edges(v, threshold))?
        .map_err(to_py)?
        .into_pyarray(py))
}

#[pyfunction]
#[pyo3(signature = (depth, edges, far))]
fn edge_depth<'py>(
    py: Python<'py>,
    depth: PyReadonlyArray2<'py, f32>,
    edges: PyReadonlyArray2<'py, u8>,
    far: f32,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let (d, e) = (depth.as_array(), edges.as_array());
    let out = run(py, || grid::edge_depth(d, e, far))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

#[pyfunction]
#[pyo3(signature = (values, rows, cols, reduce))]
fn grid_reduce<'py>(
    py: Python<'py>,
    values: FloatImage<'py>,
    rows: usize,
    cols: usize,
    reduce: &str,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let how = match reduce {
        "min" => grid::Reduce::Min,
        "max" => grid::Reduce::Max,
        "mean" => grid::Reduce::Mean,
        "count_finite" => grid::Reduce::CountFinite,
        other => {
            return Err(StereoError::new_err(format!(
                "reduce must be one of 'min', 'max', 'mean', 'count_finite', got {other:?}"
            )))
        }
    };
    let out = detach_on_view!(py, &values, FloatImage { F32, F64 }, |v| grid::grid_reduce(
        v, rows, cols, how
    ))?
    .map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

#[pyfunction]
#[pyo3(signature = (lidar, camera, occupied_thresh, free_thresh))]
fn fuse_occupancy<'py>(
    py: Python<'py>,
    lidar: PyReadonlyArray2<'py, i8>,
    camera: PyReadonlyArray2<'py, i8>,
    occupied_thresh: f64,
    free_thresh: f64,
) -> PyResult<Bound<'py, PyArray2<i8>>> {
    let (l, c) = (lidar.as_array(), camera.as_array());
    let t = occupancy::Thresholds {
        occupied: occupied_thresh,
        free: free_thresh,
    };
    let out = run(py, || occupancy::fuse_occupancy(l, c, t))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("StereoError", m.py().get_type::<StereoError>())?;
    m.add_function(wrap_pyfunction!(sad_disparity, m)?)?;
    m.add_function(wrap_pyfunction!(disparity_to_depth, m)?)?;
    m.add_function(wrap_pyfunction!(reproject_image_to_3d, m)?)?;
    m.add_function(wrap_pyfunction!(sobel_edges, m)?)?;
    m.add_function(wrap_pyfunction!(edge_depth, m)?)?;
    m.add_function(wrap_pyfunction!(grid_reduce, m)?)?;
    m.add_function(wrap_pyfunction!(fuse_occupancy, m)?)?;
    synthetic::register(m)?;
    maps::register(m)?;
    shiftable::register(m)?;
    sgbm::register(m)?;
    params::register(m)?;
    refine::register(m)?;
    dense::register(m)?;
    stereo_bm::register(m)?;
    underside::register(m)?;
    Ok(())
}
