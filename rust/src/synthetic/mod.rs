//! The synthetic-scene renderer: ray casting against primitives, procedural textures, and
//! supersampled pinhole views with exact depth.

pub mod raycast;
pub mod render;
pub mod texture;
