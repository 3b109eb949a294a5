//! Vyroubalová's stereo occupancy grid (section 3.4): pixels labelled by the ground-plane rule
//! are back-projected (z = f B / d, x = (u - cx) z / f, y = (v - cy) z / f, camera frame:
//! x right, y down, z forward, metres) and moved into the robot frame by p = R c + t
//! (x forward, y left, z up, origin on the floor). An obstacle pixel counts in the cell
//! under its point when the point's height z is within [min_height, max_height] and its
//! horizontal range from the camera within max_range; a cell with at least `min_points`
//! such points is occupied (100). With `free_rays`, the cells on the Bresenham line from the
//! camera's cell to each ground pixel's point (within max_range) are free (0) unless
//! occupied. Every other cell is unknown (-1).

use crate::error::{same_shape, Result, StereoError};
use crate::mapping::log_odds::{trace_ends, walk, GridGeometry};
use crate::mapping::plane::{LABEL_FREE, LABEL_OCCUPIED};
use crate::mapping::range::decide_on_range;
use crate::parallel::{for_each_stripe, STRIPE_ROWS};
use ndarray::{Array2, ArrayView2};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StereoProjection {
    pub focal_px: f64,
    pub baseline: f64,
    pub cx: f64,
    pub cy: f64,
    /// Camera-to-robot rotation, row-major.
    pub rotation: [[f64; 3]; 3],
    /// Left optical centre in the robot frame, metres.
    pub translation: [f64; 3],
    pub min_height: f64,
    pub max_height: f64,
    pub max_range: f64,
}

fn check(p: &StereoProjection, g: &GridGeometry, min_points: u32) -> Result<()> {
    g.check()?;
    let finite = p.rotation.iter().flatten().chain(&p.translation).all(|v| v.is_finite())
        && [p.focal_px, p.baseline, p.cx, p.cy, p.min_height]
            .iter()
            .all(|v| v.is_finite());
    if !finite || p.focal_px <= 0.0 || p.baseline <= 0.0 {
        return Err(StereoError::InvalidParameter {
            name: "rig",
            value: format!("{p:?}"),
            expected: "finite camera parameters, focal length and baseline > 0",
        });
    }
    if p.max_height.is_nan() || p.max_height < p.min_height {
        return Err(StereoError::InvalidParameter {
            name: "max_height",
            value: p.max_height.to_string(),
            expected: ">= min_height",
        });
    }
    let cells = p.max_range / g.resolution;
    if p.max_range.is_nan() || p.max_range <= 0.0 || cells.is_nan() || cells > 1e6 {
        return Err(StereoError::InvalidParameter {
            name: "max_range",
            value: p.max_range.to_string(),
            expected: "> 0 metres and at most 1e6 cells",
        });
    }
    if min_points == 0 {
        return Err(StereoError::InvalidParameter {
            name: "min_points",
            value: "0".into(),
            expected: "at least 1",
        });
    }
    Ok(())
}

/// The robot-frame point of pixel (u, v) with disparity d > 0.
#[inline]
fn point(p: &StereoProjection, u: f64, v: f64, d: f64) -> [f64; 3] {
    let z = p.focal_px * p.baseline / d;
    let c = [(u - p.cx) * z / p.focal_px, (v - p.cy) * z / p.focal_px, z];
    let r = &p.rotation;
    let t = &p.translation;
    // Written out (an array map over the rows is not inlined, and this runs per pixel).
    [
        r[0][0] * c[0] + r[0][1] * c[1] + r[0][2] * c[2] + t[0],
        r[1][0] * c[0] + r[1][1] * c[1] + r[1][2] * c[2] + t[1],
        r[2][0] * c[0] + r[2][1] * c[1] + r[2][2] * c[2] + t[2],
    ]
}

/// The point of pixel (u, v) when it has one within `max_range` (horizontal, of the camera).
#[inline]
fn placed(p: &StereoProjection, u: usize, v: usize, d: f32) -> Option<[f64; 3]> {
    if !(d.is_finite() && d > 0.0) {
        return None;
    }
    let q = point(p, u as f64, v as f64, d as f64);
    // A subnormal disparity gives an infinite depth: no point to place.
    let (dx, dy) = (q[0] - p.translation[0], q[1] - p.translation[1]);
    (q[0].is_finite() && q[1].is_finite() && q[2].is_finite() && !decide_on_range(dx, dy, |r| r > p.max_range))
        .then_some(q)
}

/// A pixel whose point counts in no cell.
const NO_CELL: usize = usize::MAX;

pub fn stereo_grid(
    disparity: ArrayView2<f32>,
    labels: ArrayView2<u8>,
    p: StereoProjection,
    g: GridGeometry,
    min_points: u32,
    free_rays: bool,
) -> Result<Array2<i8>> {
    same_shape("disparity", disparity.dim(), "labels", labels.dim())?;
    check(&p, &g, min_points)?;
    // Counts, free flags and the grid (the shape is the caller's: it may be any size).
    crate::budget::reserve(crate::budget::image_bytes((g.rows, g.cols), 14), "the occupancy grid")?;
    let mut counts = vec![0u32; g.rows * g.cols];
    let mut free = vec![false; g.rows * g.cols];
    let (cam_x, cam_y) = (p.translation[0], p.translation[1]);
    // The obstacle points' cells in parallel stripes of rows (each pixel's own: the same on
    // any number of threads), counted in one sequential scatter.
    let (h, w) = disparity.dim();
    crate::budget::reserve(crate::budget::image_bytes((h, w), 8), "the occupancy grid")?;
    let mut cell_of_pixel = vec![NO_CELL; h * w];
    for_each_stripe(&mut cell_of_pixel, w, STRIPE_ROWS, |first, stripe| {
        for (k, out_row) in stripe.chunks_exact_mut(w).enumerate() {
            let v = first + k;
            let (drow, lrow) = (disparity.row(v), labels.row(v));
            for (u, ((&d, &label), o)) in drow.iter().zip(lrow.iter()).zip(out_row).enumerate() {
                if label != LABEL_OCCUPIED {
                    continue;
                }
                if let Some(q) = placed(&p, u, v, d) {
                    if q[2] >= p.min_height && q[2] <= p.max_height {
                        if let Some((i, j)) = g.cell_of(q[0], q[1]) {
                            *o = i * g.cols + j;
                        }
                    }
                }
            }
        }
    });
    for &c in &cell_of_pixel {
        if c != NO_CELL {
            counts[c] += 1;
        }
    }
    if free_rays {
        // A line's cells depend only on its first and last cell, and the ground pixels' lines
        // nearly all start in the camera's cell: each end cell keeps the first cell of the
        // line last walked to it, and a line walked before is not walked again.
        let mut walked = vec![u64::MAX; g.rows * g.cols];
        for (v, (drow, lrow)) in disparity.rows().into_iter().zip(labels.rows()).enumerate() {
            for (u, (&d, &label)) in drow.iter().zip(lrow.iter()).enumerate() {
                if label == LABEL_FREE {
                    if let Some(ends) = placed(&p, u, v, d).and_then(|q| trace_ends(&g, cam_x, cam_y, q[0], q[1])) {
                        // Both ends are cells of the grid (clamped to it).
                        let end = ends.end.1 as usize * g.cols + ends.end.0 as usize;
                        let start = ends.start.1 as u64 * g.cols as u64 + ends.start.0 as u64;
                        if walked[end] != start {
                            walked[end] = start;
                            walk(ends, |i, j, _| free[i * g.cols + j] = true);
                        }
                    }
                }
            }
        }
    }
    let cells: Vec<i8> = counts
        .iter()
        .zip(&free)
        .map(|(&c, &f)| {
            if c >= min_points {
                100
            } else if f {
                0
            } else {
                -1
            }
        })
        .collect();
    Array2::from_shape_vec((g.rows, g.cols), cells).map_err(|_| StereoError::TooSmall {
        name: "grid",
        shape: vec![g.rows, g.cols],
        expected: "a consistent shape".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wall_ahead_lands_in_its_cell() {
        // Camera looking along robot +x at 0.5 m height: camera (x right, y down, z fwd) ->
        // robot (x fwd, y left, z up).
        let p = StereoProjection {
            focal_px: 100.0,
            baseline: 0.1,
            cx: 10.0,
            cy: 10.0,
            rotation: [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
            translation: [0.0, 0.0, 0.5],
            min_height: 0.05,
            max_height: 2.0,
            max_range: 5.0,
        };
        let g = GridGeometry {
            origin_x: 0.0,
            origin_y: -1.0,
            resolution: 0.1,
            rows: 20,
            cols: 40,
        };
        let d = Array2::<f32>::from_elem((21, 21), 5.0); // z = 2 m
        let labels = Array2::<u8>::from_elem((21, 21), LABEL_OCCUPIED);
        let grid = stereo_grid(d.view(), labels.view(), p, g, 1, false).unwrap();
        // Points at x = 2 m, y from -0.2 to 0.2 m: column 20, rows 8..=12.
        let occupied: Vec<(usize, usize)> = grid
            .indexed_iter()
            .filter(|(_, &v)| v == 100)
            .map(|(ij, _)| ij)
            .collect();
        assert!(
            occupied.iter().all(|&(i, j)| j == 20 && (8..=12).contains(&i)),
            "{occupied:?}"
        );
        assert!(!occupied.is_empty());
        let mut bad = p;
        bad.max_height = 0.0;
        assert!(stereo_grid(d.view(), labels.view(), bad, g, 1, false).is_err());
    }
}
