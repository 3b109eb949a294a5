//! stereors' Rust core: pure pixel kernels over ndarray views, with no Python types.
//! The Python bindings live in `py/` behind the `python` feature and only translate.

pub mod block_matching;
pub mod bm_rows;
pub mod dense;
pub mod depth;
pub mod edges;
pub mod error;
pub mod grid;
pub mod log_odds;
pub mod lr_check;
pub mod median;
pub mod occupancy;
pub mod parallel;
pub mod plane;
pub mod prefilter;
pub mod raycast;
pub mod refine;
pub mod render;
pub mod roi;
pub mod sgbm;
pub mod simd;
pub mod speckle;
pub mod stereo_bm;
pub mod stereo_grid;
pub mod texture;
pub mod validate_disparity;
pub mod window;
pub mod wls;

pub use error::{Result, StereoError};

#[cfg(feature = "python")]
mod py;
