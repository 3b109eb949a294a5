//! Binding of the StereoSGBM kernel: (H, W, C) uint8 views in, int16 disparities out.

use super::params::PySgbmParams;
use super::{run, to_py};
use crate::matching::sgbm;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use std::sync::{Mutex, TryLockError};

/// The large buffers of one matcher, kept between its calls (as cv2 keeps its buffer). A
/// call finding them in use by another thread works with buffers of its own.
#[pyclass(frozen, module = "stereors._core")]
#[derive(Default)]
pub struct SgbmWorkspace {
    inner: Mutex<sgbm::Workspace>,
}

#[pymethods]
impl SgbmWorkspace {
    #[new]
    fn new() -> Self {
        Self::default()
    }
}

#[pyfunction]
#[pyo3(signature = (left, right, params, workspace=None))]
fn stereo_sgbm<'py>(
    py: Python<'py>,
    left: PyReadonlyArray3<'py, u8>,
    right: PyReadonlyArray3<'py, u8>,
    params: &PySgbmParams,
    workspace: Option<&SgbmWorkspace>,
) -> PyResult<Bound<'py, PyArray2<i16>>> {
    let (l, r) = (left.as_array(), right.as_array());
    let p = params.inner;
    let out = run(py, || {
        let mut own = sgbm::Workspace::default();
        // A poisoned lock only means an earlier call panicked; its buffers are still buffers.
        let mut shared = workspace.and_then(|w| match w.inner.try_lock() {
            Ok(g) => Some(g),
            Err(TryLockError::Poisoned(e)) => Some(e.into_inner()),
            Err(TryLockError::WouldBlock) => None,
        });
        let ws = shared.as_deref_mut().unwrap_or(&mut own);
        sgbm::stereo_sgbm_with(l, r, &p, ws)
    })?
    .map_err(to_py)?;
    Ok(out.into_pyarray(py))
}

pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<SgbmWorkspace>()?;
    m.add_function(wrap_pyfunction!(stereo_sgbm, m)?)
}
