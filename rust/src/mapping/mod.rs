//! From disparity to maps: depth and reprojection, Sobel edges, grid reduction, ground-plane
//! fitting, depth-noise tails, occupancy fusion, LIDAR log-odds grids, the stereo occupancy grid
//! and the runs under surfaces seen from below.

pub mod depth;
pub mod depth_tails;
pub mod edges;
pub mod grid;
pub mod log_odds;
pub mod occupancy;
pub mod plane;
pub mod range;
pub mod stereo_grid;
pub mod underside;
pub mod uniform_bands;
