//! Bindings of the mapping kernels (wls.rs, plane.rs, log_odds.rs, stereo_grid.rs, depth_tails.rs,
//! the maps' float speckle filter speckle_float.rs, and
//! grid.rs's k-th smallest): translate only.

use super::{run, to_py, FloatImage};
use crate::mapping::depth_tails as tails;
use crate::mapping::log_odds::{GridGeometry, LogOddsParams};
use crate::mapping::stereo_grid as sgrid;
use crate::mapping::uniform_bands as bands;
use crate::{mapping::grid, mapping::log_odds, mapping::plane, post::lr_check, post::speckle_float, post::wls};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

type PlaneOut<'py> = ([f64; 3], f64, f64, Bound<'py, PyArray1<bool>>);

#[pyfunction]
#[pyo3(signature = (disparity, guide, lam, sigma_color, iterations, attenuation))]
fn wls_filter<'py>(
    py: Python<'py>,
    disparity: PyReadonlyArray2<'py, f32>,
    guide: PyReadonlyArray2<'py, u8>,
    lam: f64,
    sigma_color: f64,
    iterations: usize,
    attenuation: f64,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let (d, g) = (disparity.as_array(), guide.as_array());
    let p = wls::WlsParams {
        lambda: lam,
        sigma_color,
        iterations,
        attenuation,
    };
    let out = run(py, || wls::wls_filter(d, g, p))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

#[pyfunction]
#[pyo3(signature = (points, iterations, threshold, seed, min_slope))]
fn fit_plane_ransac<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    iterations: usize,
    threshold: f64,
    seed: u64,
    min_slope: f64,
) -> PyResult<PlaneOut<'py>> {
    let pts = points.as_array();
    let p = plane::RansacParams {
        iterations,
        threshold,
        seed,
        min_slope,
    };
    let fit = run(py, || plane::fit_plane_ransac(pts, p))?.map_err(to_py)?;
    Ok((
        fit.plane.normal,
        fit.plane.offset,
        fit.inlier_ratio,
        fit.inliers.into_pyarray(py),
    ))
}

#[pyfunction]
#[pyo3(signature = (points,))]
fn fit_plane_lsq(py: Python<'_>, points: PyReadonlyArray2<'_, f64>) -> PyResult<([f64; 3], f64)> {
    let pts = plane::points_from_rows(points.as_array()).map_err(to_py)?;
    let fit = run(py, || plane::fit_plane_lsq(&pts))?.map_err(to_py)?;
    Ok((fit.normal, fit.offset))
}

#[pyfunction]
#[pyo3(signature = (disparity, normal, offset, low, high))]
fn classify_disparity<'py>(
    py: Python<'py>,
    disparity: PyReadonlyArray2<'py, f32>,
    normal: [f64; 3],
    offset: f64,
    low: f64,
    high: f64,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let d = disparity.as_array();
    let pl = plane::Plane { normal, offset };
    let out = run(py, || plane::classify_disparity(d, &pl, low, high))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

#[pyfunction]
#[pyo3(signature = (log_odds, origin, resolution, angles, ranges, poses, max_range, hit, miss, min, max))]
#[allow(clippy::too_many_arguments)]
fn integrate_scans<'py>(
    py: Python<'py>,
    log_odds: PyReadonlyArray2<'py, f32>,
    origin: (f64, f64),
    resolution: f64,
    angles: PyReadonlyArray1<'py, f64>,
    ranges: PyReadonlyArray2<'py, f64>,
    poses: PyReadonlyArray2<'py, f64>,
    max_range: f64,
    hit: f32,
    miss: f32,
    min: f32,
    max: f32,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let l = log_odds.as_array();
    let (rows, cols) = l.dim();
    let g = GridGeometry {
        origin_x: origin.0,
        origin_y: origin.1,
        resolution,
        rows,
        cols,
    };
    let p = LogOddsParams { hit, miss, min, max };
    let (a, r, q) = (angles.as_array(), ranges.as_array(), poses.as_array());
    let out = run(py, || log_odds::integrate_scans(l, g, a, r, q, max_range, p))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

#[pyfunction]
#[pyo3(signature = (log_odds, observation, hit, miss, min, max))]
fn integrate_observation<'py>(
    py: Python<'py>,
    log_odds: PyReadonlyArray2<'py, f32>,
    observation: PyReadonlyArray2<'py, i8>,
    hit: f32,
    miss: f32,
    min: f32,
    max: f32,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let (l, o) = (log_odds.as_array(), observation.as_array());
    let p = LogOddsParams { hit, miss, min, max };
    let out = run(py, || log_odds::integrate_observation(l, o, p))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

#[pyfunction]
#[pyo3(signature = (log_odds,))]
fn log_odds_to_occupancy<'py>(
    py: Python<'py>,
    log_odds: PyReadonlyArray2<'py, f32>,
) -> PyResult<Bound<'py, PyArray2<i8>>> {
    let l = log_odds.as_array();
    Ok(run(py, || log_odds::log_odds_to_occupancy(l))?.into_pyarray(py))
}

#[pyfunction]
#[pyo3(signature = (disparity, labels, camera, rotation, translation, heights, max_range, origin, resolution, shape, min_points, free_rays))]
#[allow(clippy::too_many_arguments)]
fn stereo_grid<'py>(
    py: Python<'py>,
    disparity: PyReadonlyArray2<'py, f32>,
    labels: PyReadonlyArray2<'py, u8>,
    camera: (f64, f64, f64, f64),
    rotation: [[f64; 3]; 3],
    translation: [f64; 3],
    heights: (f64, f64),
    max_range: f64,
    origin: (f64, f64),
    resolution: f64,
    shape: (usize, usize),
    min_points: u32,
    free_rays: bool,
) -> PyResult<Bound<'py, PyArray2<i8>>> {
    let (d, l) = (disparity.as_array(), labels.as_array());
    let (focal_px, baseline, cx, cy) = camera;
    let p = sgrid::StereoProjection {
        focal_px,
        baseline,
        cx,
        cy,
        rotation,
        translation,
        min_height: heights.0,
        max_height: heights.1,
        max_range,
    };
    let g = GridGeometry {
        origin_x: origin.0,
        origin_y: origin.1,
        resolution,
        rows: shape.0,
        cols: shape.1,
    };
    let out = run(py, || sgrid::stereo_grid(d, l, p, g, min_points, free_rays))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

#[pyfunction]
#[pyo3(signature = (labels, disparity, camera, rotation, translation, bin_size, disparity_error, spread, ratio, max_reach))]
#[allow(clippy::too_many_arguments)]
fn depth_tail_pixels<'py>(
    py: Python<'py>,
    labels: PyReadonlyArray2<'py, u8>,
    disparity: PyReadonlyArray2<'py, f32>,
    camera: (f64, f64, f64, f64),
    rotation: [[f64; 3]; 2],
    translation: [f64; 2],
    bin_size: f64,
    disparity_error: f64,
    spread: f64,
    ratio: f64,
    max_reach: f64,
) -> PyResult<Bound<'py, PyArray2<bool>>> {
    let (l, d) = (labels.as_array(), disparity.as_array());
    let (focal_px, baseline, cx, cy) = camera;
    let p = tails::TailParams {
        focal_px,
        baseline,
        cx,
        cy,
        rotation,
        translation,
        bin_size,
        disparity_error,
        spread,
        ratio,
        max_reach,
    };
    let out = run(py, || tails::depth_tail_pixels(l, d, &p))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

type BandsOut<'py> = (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<bool>>);

#[pyfunction]
#[pyo3(signature = (gray, disparity, labels, camera, rise_row, camera_z, lowest, first_column, block, threshold, reach, min_length, tolerance, step, max_rows, max_face, max_spread, face_rows))]
#[allow(clippy::too_many_arguments)]
fn uniform_bands<'py>(
    py: Python<'py>,
    gray: PyReadonlyArray2<'py, u8>,
    disparity: PyReadonlyArray2<'py, f32>,
    labels: PyReadonlyArray2<'py, u8>,
    camera: (f64, f64, f64, f64),
    rise_row: [f64; 3],
    camera_z: f64,
    lowest: f64,
    first_column: i64,
    block: usize,
    threshold: f64,
    reach: usize,
    min_length: usize,
    tolerance: f64,
    step: f64,
    max_rows: usize,
    max_face: f64,
    max_spread: f64,
    face_rows: usize,
) -> PyResult<BandsOut<'py>> {
    let (g, d, l) = (gray.as_array(), disparity.as_array(), labels.as_array());
    let (focal_px, baseline, cx, cy) = camera;
    let p = bands::BandParams {
        focal_px,
        baseline,
        cx,
        cy,
        rise_row,
        camera_z,
        lowest,
        first_column,
        block,
        threshold,
        reach,
        min_length,
        tolerance,
        step,
        max_rows,
        max_face,
        max_spread,
        face_rows,
    };
    let (band, carried) = run(py, || bands::uniform_bands(g, d, l, &p))?.map_err(to_py)?;
    Ok((band.into_pyarray(py), carried.into_pyarray(py)))
}

#[pyfunction]
#[pyo3(signature = (disparity, max_size, max_diff))]
fn drop_speckles<'py>(
    py: Python<'py>,
    disparity: PyReadonlyArray2<'py, f32>,
    max_size: i64,
    max_diff: i64,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let d = disparity.as_array();
    let out = run(py, || speckle_float::drop_speckles(d, max_size, max_diff))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

#[pyfunction]
#[pyo3(signature = (left_disparity, right_disparity, tolerance))]
fn left_right_check<'py>(
    py: Python<'py>,
    left_disparity: PyReadonlyArray2<'py, f32>,
    right_disparity: PyReadonlyArray2<'py, f32>,
    tolerance: f32,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let (l, r) = (left_disparity.as_array(), right_disparity.as_array());
    let out = run(py, || lr_check::left_right_check(l, r, tolerance))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

#[pyfunction]
#[pyo3(signature = (values, rows, cols, k))]
fn grid_kth_smallest<'py>(
    py: Python<'py>,
    values: FloatImage<'py>,
    rows: usize,
    cols: usize,
    k: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let out = match &values {
        FloatImage::F32(a) => {
            let v = a.as_array();
            run(py, || grid::grid_kth_smallest(v, rows, cols, k))
        }
        FloatImage::F64(a) => {
            let v = a.as_array();
            run(py, || grid::grid_kth_smallest(v, rows, cols, k))
        }
    }?
    .map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(wls_filter, m)?)?;
    m.add_function(wrap_pyfunction!(fit_plane_ransac, m)?)?;
    m.add_function(wrap_pyfunction!(fit_plane_lsq, m)?)?;
    m.add_function(wrap_pyfunction!(classify_disparity, m)?)?;
    m.add_function(wrap_pyfunction!(integrate_scans, m)?)?;
    m.add_function(wrap_pyfunction!(integrate_observation, m)?)?;
    m.add_function(wrap_pyfunction!(log_odds_to_occupancy, m)?)?;
    m.add_function(wrap_pyfunction!(stereo_grid, m)?)?;
    m.add_function(wrap_pyfunction!(depth_tail_pixels, m)?)?;
    m.add_function(wrap_pyfunction!(uniform_bands, m)?)?;
    m.add_function(wrap_pyfunction!(drop_speckles, m)?)?;
    m.add_function(wrap_pyfunction!(grid_kth_smallest, m)?)?;
    m.add_function(wrap_pyfunction!(left_right_check, m)?)?;
    Ok(())
}
