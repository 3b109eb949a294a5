//! From disparity to maps: depth and reprojection, Sobel edges, grid reduction, ground-plane
//! fitting, depth-noise tails, occupancy fusion, LIDAR log-odds grids and the stereo occupancy grid.

pub mod depth;
pub mod depth_tails;
pub mod edges;
pub mod grid;
pub mod log_odds;
pub mod occupancy;
pub mod plane;
pub mod range;
pub mod stereo_grid;
pub mod uniform_bands;
