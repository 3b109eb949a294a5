//! Bindings of the synthetic-scene kernels (raycast.rs, render.rs): translate only.

use super::{run, to_py};
use crate::{synthetic::raycast, synthetic::render};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2};
use pyo3::prelude::*;

type Rendered<'py> = (
    Bound<'py, PyArray3<f32>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<i32>>,
);
type RayHits<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<i32>>);

#[pyfunction]
#[pyo3(signature = (primitives, rotation, origin, fx, fy, cx, cy, width, height, supersample, light, ambient, background))]
#[allow(clippy::too_many_arguments)]
fn render_view<'py>(
    py: Python<'py>,
    primitives: PyReadonlyArray2<'py, f64>,
    rotation: [[f64; 3]; 3],
    origin: [f64; 3],
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    width: usize,
    height: usize,
    supersample: usize,
    light: [f64; 3],
    ambient: f64,
    background: f64,
) -> PyResult<Rendered<'py>> {
    let rows = primitives.as_array();
    let view = render::View {
        rotation,
        origin,
        fx,
        fy,
        cx,
        cy,
        width,
        height,
        supersample,
        light,
        ambient,
        background,
    };
    let out = run(py, || render::render_view(rows, &view))?.map_err(to_py)?;
    Ok((
        out.colour.into_pyarray(py),
        out.depth.into_pyarray(py),
        out.index.into_pyarray(py),
    ))
}

#[pyfunction]
#[pyo3(signature = (primitives, origins, directions))]
fn cast_rays<'py>(
    py: Python<'py>,
    primitives: PyReadonlyArray2<'py, f64>,
    origins: PyReadonlyArray2<'py, f64>,
    directions: PyReadonlyArray2<'py, f64>,
) -> PyResult<RayHits<'py>> {
    let (rows, o, d) = (primitives.as_array(), origins.as_array(), directions.as_array());
    let (t, index) = run(py, || raycast::cast_rays(rows, o, d))?.map_err(to_py)?;
    Ok((t.into_pyarray(py), index.into_pyarray(py)))
}

pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(render_view, m)?)?;
    m.add_function(wrap_pyfunction!(cast_rays, m)?)?;
    Ok(())
}
