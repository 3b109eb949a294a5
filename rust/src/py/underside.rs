//! Binding of the underside-run kernel (mapping/underside.rs): translate only.

use super::{run, to_py};
use crate::mapping::underside as us;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

#[pyfunction]
#[pyo3(signature = (labels, disparity, camera, rotation, translation, robot, heights, max_range, tolerance, max_depth))]
#[allow(clippy::too_many_arguments)]
fn underside_runs<'py>(
    py: Python<'py>,
    labels: PyReadonlyArray2<'py, u8>,
    disparity: PyReadonlyArray2<'py, f32>,
    camera: (f64, f64, f64, f64),
    rotation: [[f64; 3]; 3],
    translation: [f64; 3],
    robot: [f64; 2],
    heights: (f64, f64, f64),
    max_range: f64,
    tolerance: f64,
    max_depth: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (l, d) = (labels.as_array(), disparity.as_array());
    let (focal_px, baseline, cx, cy) = camera;
    let (lowest, min_height, max_height) = heights;
    let p = us::UndersideParams {
        focal_px,
        baseline,
        cx,
        cy,
        rotation,
        translation,
        robot,
        lowest,
        min_height,
        max_height,
        max_range,
        tolerance,
        max_depth,
    };
    let out = run(py, || us::underside_runs(l, d, &p))?.map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(underside_runs, m)?)?;
    Ok(())
}
