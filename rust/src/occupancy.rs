//! Fusion of a LIDAR occupancy grid with a stereo camera grid (seed 002, equation 12).
//!
//! Grids are int8 in the ROS OccupancyGrid convention: -1 unknown, 0..100 the probability of
//! occupancy in percent. Each cell is first classified as map_server does: occupied when
//! p > occupied_thresh, free when p < free_thresh, unknown otherwise (and for -1). The camera
//! only adds obstacles to the LIDAR map (the paper's "OR"): a cell is occupied (100) if either
//! grid says occupied, free (0) if the LIDAR says free and the camera does not say occupied,
//! and unknown (-1) otherwise — a camera "free" never frees a cell the LIDAR has not seen.

use crate::error::{Result, StereoError};
use ndarray::{Array2, ArrayView2, Zip};

pub const OCCUPIED: i8 = 100;
pub const FREE: i8 = 0;
pub const UNKNOWN: i8 = -1;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// map_server's occupied_thresh, a probability in [0, 1].
    pub occupied: f64,
    /// map_server's free_thresh, a probability in [0, 1].
    pub free: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds { occupied: 0.65, free: 0.196 }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cell {
    Occupied,
    Free,
    Unknown,
}

fn classify(v: i8, t: &Thresholds) -> Cell {
    if v < 0 {
        return Cell::Unknown;
    }
    let p = v as f64 / 100.0;
    if p > t.occupied {
        Cell::Occupied
    } else if p < t.free {
        Cell::Free
    } else {
        Cell::Unknown
    }
}

fn check_values(name: &'static str, g: &ArrayView2<i8>) -> Result<()> {
    match g.iter().find(|&&v| !(-1..=100).contains(&v)) {
        None => Ok(()),
        Some(v) => Err(StereoError::InvalidParameter {
            name,
            value: v.to_string(),
            expected: "a ROS occupancy value: -1 (unknown) or 0..100",
        }),
    }
}

pub fn fuse_occupancy(lidar: ArrayView2<i8>, camera: ArrayView2<i8>, t: Thresholds) -> Result<Array2<i8>> {
    crate::error::same_shape("lidar", lidar.dim(), "camera", camera.dim())?;
    for (name, v) in [("occupied_thresh", t.occupied), ("free_thresh", t.free)] {
        if !(0.0..=1.0).contains(&v) {
            return Err(StereoError::InvalidParameter { name, value: v.to_string(), expected: "a probability in [0, 1]" });
        }
    }
    if t.free > t.occupied {
        return Err(StereoError::InvalidParameter {
            name: "free_thresh",
            value: t.free.to_string(),
            expected: "at most occupied_thresh",
        });
    }
    check_values("lidar", &lidar)?;
    check_values("camera", &camera)?;
    let mut out = Array2::<i8>::zeros(lidar.dim());
    Zip::from(&mut out).and(&lidar).and(&camera).for_each(|o, &l, &c| {
        *o = match (classify(l, &t), classify(c, &t)) {
            (Cell::Occupied, _) | (_, Cell::Occupied) => OCCUPIED,
            (Cell::Free, _) => FREE,
            _ => UNKNOWN,
        };
    });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn equation_12() {
        let lidar = array![[0i8, 0, -1, -1, 100, 0, 50]];
        let camera = array![[-1i8, 100, -1, 100, -1, 0, -1]];
        let fused = fuse_occupancy(lidar.view(), camera.view(), Thresholds::default()).unwrap();
        assert_eq!(fused, array![[0i8, 100, -1, 100, 100, 0, -1]]);
        let bad = array![[0i8, 101 as i8 - 2, -5, 0, 0, 0, 0]];
        assert!(fuse_occupancy(bad.view(), camera.view(), Thresholds::default()).is_err());
    }
}
