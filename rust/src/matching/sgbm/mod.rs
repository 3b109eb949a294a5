//! cv2.StereoSGBM, bit-exact with OpenCV 5.1.0 (docs/dropins.md §3), in
//! four stages: `setup` (cv2's checks and coercions), a per-pixel cost behind
//! [`PixelCost`] (cv2's Birchfield-Tomasi, `pixel_cost`), the aggregation (box sums, then
//! 5-, 8-, 3- or 4-path semi-global aggregation in cv2's saturating int16 arithmetic and the
//! winner/uniqueness/sub-pixel/LR rules), and `post` (a 3x3 median and the shared speckle
//! filter). Output: int16 disparities in 1/16 px, invalid = 16*(minDisparity-1).

// `unsafe` (allowed per module below): AVX-512 intrinsics, the wavefront's rows shared
// between threads (`wavefront::SharedRows`), zeroed allocation and the u32 view of the
// speckle labels. Each block says why it is sound.
mod block_sum;
mod cost;
#[allow(unsafe_code)]
mod full_dp;
#[allow(unsafe_code)]
mod hh4;
#[allow(unsafe_code)]
mod memory;
mod path;
#[allow(unsafe_code)]
mod paths_rows;
mod pixel_cost;
#[allow(unsafe_code)]
mod post;
#[allow(unsafe_code)]
mod row_path_avx2;
#[allow(unsafe_code)]
mod row_path_avx512;
mod saturate;
mod setup;
#[allow(unsafe_code)]
mod sweep;
#[allow(unsafe_code)]
mod three_way;
#[allow(unsafe_code)]
mod wavefront;
#[allow(unsafe_code)]
mod winner;

pub use cost::PixelCost;
pub use memory::Workspace;
pub use pixel_cost::{BirchfieldTomasi, Geometry};
pub use setup::{SgbmMode, SgbmParams};

use crate::error::Result;
use ndarray::{Array2, ArrayView3};
use setup::{Plan, Setup};

/// Disparity map of cv2.StereoSGBM.compute. `left`/`right` are (H, W, channels) uint8 with
/// 1 or 3 channels.
pub fn stereo_sgbm(left: ArrayView3<u8>, right: ArrayView3<u8>, p: &SgbmParams) -> Result<Array2<i16>> {
    stereo_sgbm_with(left, right, p, &mut Workspace::default())
}

/// [`stereo_sgbm`] with the large buffers taken from (and given back to) `ws`.
pub fn stereo_sgbm_with(
    left: ArrayView3<u8>,
    right: ArrayView3<u8>,
    p: &SgbmParams,
    ws: &mut Workspace,
) -> Result<Array2<i16>> {
    let st = match setup::plan(left.dim(), right.dim(), p)? {
        Plan::AllInvalid { shape, invalid } => return Ok(Array2::from_elem(shape, invalid)),
        Plan::Match(st) => st,
    };
    memory::check_memory(&st.geom, st.sh2, st.mode)?;
    let cost = BirchfieldTomasi::new(left, right, st.geom, st.ftz);
    let mut disp = aggregate(&cost, &st, ws)?;
    post::median_and_speckles(&mut disp, &st, ws)?;
    Ok(disp)
}

/// The winners of `cost` aggregated in `st.mode`, before the post-filters.
fn aggregate<C: PixelCost>(cost: &C, st: &Setup, ws: &mut Workspace) -> Result<Array2<i16>> {
    let labels = post::speckle_label_len(st);
    // The whole call runs on a pool thread, so its many small parallel sections are handed
    // between pool threads instead of waking the pool from outside each time.
    rayon::scope(|_| match st.mode {
        SgbmMode::Sgbm => full_dp::run(cost, st, false, ws, labels),
        SgbmMode::Hh => full_dp::run(cost, st, true, ws, labels),
        SgbmMode::Hh4 => hh4::run(cost, st, ws),
        SgbmMode::ThreeWay => three_way::run(cost, st, ws, labels),
    })
}

#[cfg(test)]
mod tests;
