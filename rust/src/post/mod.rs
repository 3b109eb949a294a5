//! Post-processing of disparity maps: speckle removal, the 3x3 median, left-right consistency,
//! cv2.validateDisparity, sub-pixel refinement and the edge-aware (WLS) smoother.

pub mod lr_check;
pub mod median;
pub mod refine;
pub mod speckle;
pub mod speckle_float;
pub mod validate_disparity;
pub mod wls;
