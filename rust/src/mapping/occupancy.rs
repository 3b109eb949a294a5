//! Fusion of a LIDAR occupancy grid with a stereo camera grid (Vyroubalová, equation 12).
//!
//! Grids are int8 in the ROS OccupancyGrid convention: -1 unknown, 0..100 the probability of
//! occupancy in percent. Each cell is first classified as map_server does: occupied when
//! p > occupied_thresh, free when p < free_thresh, unknown otherwise (and for -1). The camera
//! only adds obstacles to the LIDAR map (the paper's "OR"): a cell is occupied (100) if either
//! grid says occupied, free (0) if the LIDAR says free and the camera does not say occupied,
//! and unknown (-1) otherwise — a camera "free" never frees a cell the LIDAR has not seen.

use crate::error::{Result, StereoError};
use crate::parallel::{for_each_stripe, STRIPE_ROWS};
use ndarray::{Array2, ArrayView2};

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
        Thresholds {
            occupied: 0.65,
            free: 0.196,
        }
    }
}

/// map_server's reading of one cell value v in 0..=100 as p = v / 100, turned into integer
/// bounds once so the per-cell loop is integer compares: occupied iff v >= occupied_from,
/// free iff 0 <= v < free_below (-1 is unknown).
struct Bounds {
    occupied_from: i8,
    free_below: i8,
}

impl Bounds {
    fn new(t: &Thresholds) -> Self {
        let p = |v: i8| v as f64 / 100.0;
        let occupied_from = (0..=100i8).find(|&v| p(v) > t.occupied).unwrap_or(101);
        let free_below = (0..=100i8).find(|&v| p(v) >= t.free).unwrap_or(101);
        Bounds {
            occupied_from,
            free_below,
        }
    }
}

#[inline(always)]
fn fuse_rows(lidar: &[i8], camera: &[i8], b: &Bounds, out: &mut [i8]) {
    for ((o, &lv), &cv) in out.iter_mut().zip(lidar).zip(camera) {
        let occupied = (lv >= b.occupied_from) | (cv >= b.occupied_from);
        let free = (lv >= 0) & (lv < b.free_below);
        *o = if occupied {
            OCCUPIED
        } else if free {
            FREE
        } else {
            UNKNOWN
        };
    }
}

crate::multiversion!(fn fuse_rows_simd(lidar: &[i8], camera: &[i8], b: &Bounds, out: &mut [i8]) => fuse_rows);

fn check_values(name: &'static str, g: &[i8]) -> Result<()> {
    // A branch-free scan first (vectorises), the search for the culprit only on failure.
    if g.iter().fold(false, |bad, &v| bad | !(-1..=100).contains(&v)) {
        let v = g
            .iter()
            .find(|&&v| !(-1..=100).contains(&v))
            .copied()
            .unwrap_or_default();
        return Err(StereoError::InvalidParameter {
            name,
            value: v.to_string(),
            expected: "a ROS occupancy value: -1 (unknown) or 0..100",
        });
    }
    Ok(())
}

pub fn fuse_occupancy(lidar: ArrayView2<i8>, camera: ArrayView2<i8>, t: Thresholds) -> Result<Array2<i8>> {
    crate::error::same_shape("lidar", lidar.dim(), "camera", camera.dim())?;
    crate::budget::reserve(crate::budget::image_bytes(lidar.dim(), 3), "the fused grid")?;
    for (name, v) in [("occupied_thresh", t.occupied), ("free_thresh", t.free)] {
        if !(0.0..=1.0).contains(&v) {
            return Err(StereoError::InvalidParameter {
                name,
                value: v.to_string(),
                expected: "a probability in [0, 1]",
            });
        }
    }
    if t.free > t.occupied {
        return Err(StereoError::InvalidParameter {
            name: "free_thresh",
            value: t.free.to_string(),
            expected: "at most occupied_thresh",
        });
    }
    let (l, c) = (lidar.as_standard_layout(), camera.as_standard_layout());
    let (l, c) = (l.as_slice().unwrap_or(&[]), c.as_slice().unwrap_or(&[]));
    check_values("lidar", l)?;
    check_values("camera", c)?;
    let b = Bounds::new(&t);
    let (h, w) = lidar.dim();
    let mut out = Array2::<i8>::zeros((h, w));
    let dst = out.as_slice_mut().expect("a new array is contiguous");
    for_each_stripe(dst, w, STRIPE_ROWS * 8, |y0, stripe| {
        let (s, n) = (y0 * w, stripe.len());
        fuse_rows_simd(&l[s..s + n], &c[s..s + n], &b, stripe);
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
        let bad = array![[0i8, 99, -5, 0, 0, 0, 0]];
        assert!(fuse_occupancy(bad.view(), camera.view(), Thresholds::default()).is_err());
    }
}
