//! stereors' Rust core: pure pixel kernels over ndarray views, with no Python types.
//! The Python bindings live in `py/` behind the `python` feature and only translate.
//!
//! Layers: `matching` (disparity) and `post` (its filters) feed `mapping` (depth, edges,
//! grids, planes, occupancy); `synthetic` renders test scenes. `parallel`, `simd`, `window`
//! and `error` are shared by all of them.

pub mod budget;
pub mod cancel;
pub mod error;
pub mod mapping;
pub mod matching;
pub mod parallel;
// the per-process pool behind an atomic pointer (its block says why it is sound)
#[allow(unsafe_code)]
pub mod pool;
pub mod post;
// the runtime SIMD dispatch and its lane masks (each block says why it is sound)
#[allow(unsafe_code)]
pub mod simd;
pub mod synthetic;
pub mod window;

pub use error::{Result, StereoError};

#[cfg(feature = "python")]
mod py;
