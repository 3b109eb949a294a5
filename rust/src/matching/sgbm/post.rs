//! cv2.StereoSGBM's post-processing of the winners: a 3x3 median, then (speckleWindowSize >
//! 0) the shared speckle filter with 16 * speckleRange as the difference, invalid pixels set
//! to 16 * (minDisparity - 1). Disparities in 1/16 px.

use super::memory::Workspace;
use super::setup::Setup;
use crate::error::Result;
use ndarray::Array2;

/// i16s of a buffer that holds one u32 label per pixel (whatever its alignment), or 0 when
/// no speckle filter runs. The drivers make one of their buffers at least this long, so
/// the filter finds it idle.
pub(crate) fn speckle_label_len(st: &Setup) -> usize {
    let (h, w) = (st.geom.height, st.geom.width);
    if st.speckle.is_some() {
        h.saturating_mul(w).saturating_mul(2).saturating_add(2)
    } else {
        0
    }
}

pub(crate) fn median_and_speckles(disp: &mut Array2<i16>, st: &Setup, ws: &mut Workspace) -> Result<()> {
    crate::post::median::median3_in_place(disp.view_mut());
    let Some(rule) = st.speckle else {
        return Ok(());
    };
    // The labels go in a spare buffer of the matcher (MODE_HH/HH4's volumes are idle by
    // now), as cv2 lends its matcher buffer to its speckle filter.
    let mut lend = ws.take(speckle_label_len(st), "speckle labels")?;
    // SAFETY: every bit pattern is a valid u32; align_to_mut keeps the part of the
    // buffer that is aligned for u32: of 2 * pixels + 2 i16s, at least one per pixel.
    let (_, labels, _) = unsafe { lend.align_to_mut::<u32>() };
    let filtered = crate::post::speckle::filter_speckles_with(
        disp.view_mut(),
        st.invalid,
        rule.window,
        rule.max_diff,
        Some(labels),
        &mut Default::default(),
    );
    ws.give(lend);
    filtered
}
