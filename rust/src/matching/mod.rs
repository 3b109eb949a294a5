//! Disparity by matching: the SAD block matcher, the cv2.StereoBM and cv2.StereoSGBM
//! reproductions, and what they share (prefilters, the valid-disparity region).

pub mod block_matching;
pub mod dense;
// AVX2 intrinsics behind runtime detection (each block says why it is sound)
#[allow(unsafe_code)]
pub mod bm_rows;
pub mod prefilter;
pub mod roi;
pub mod sgbm;
pub mod shiftable;
pub mod stereo_bm;
