//! The runs of a surface seen from below: walking down an image column from a surface above
//! the camera, the rows unmatched or matched at the disparity a level plane at the surface's
//! height predicts may lie on the surface, and the first row measured clearly farther than
//! that plane (the background seen past the back edge) ends the run (the plane-and-occlusion
//! reading of a horizontal edge, as in shape from occluding contours).
//!
//! Two kinds of run start: at the last matched row of an obstacle above the camera (the row
//! below it unmatched), at that point's height; and at the top row of a near face with the
//! background measured just above it, at the face's lowest point, accepting rows between the
//! face's disparity and the plane's (a grazing underside smeared by the matcher's window).
//! A pixel's ray is the camera ray ((u - cx) / f, (v - cy) / f, 1) turned into the map frame
//! (p = R ray z + t for camera depth z = f B / d); metres and pixels.
//!
//! The runs are returned as segments (column, start x, y, end x, y); the caller cuts them to
//! their neighbouring columns' and marks the cells. One thread: the walks are short.

use crate::error::{same_shape, Result, StereoError};
use crate::mapping::plane::LABEL_OCCUPIED;
use crate::mapping::range::decide_on_range;
use ndarray::{Array2, ArrayView2};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UndersideParams {
    pub focal_px: f64,
    pub baseline: f64,
    pub cx: f64,
    pub cy: f64,
    /// Camera-to-map rotation (rows: map x, y, z).
    pub rotation: [[f64; 3]; 3],
    /// The left optical centre in the map frame, metres.
    pub translation: [f64; 3],
    /// The robot's (x, y) in the map frame, metres: reaches are measured from it.
    pub robot: [f64; 2],
    /// The camera's height above the floor plus how far above it a run's start must lie, metres.
    pub lowest: f64,
    pub min_height: f64,
    pub max_height: f64,
    pub max_range: f64,
    pub tolerance: f64,
    pub max_depth: f64,
}

fn check(p: &UndersideParams) -> Result<()> {
    let finite = p
        .rotation
        .iter()
        .flatten()
        .chain(&p.translation)
        .chain(&p.robot)
        .all(|v| v.is_finite())
        && [p.focal_px, p.baseline, p.cx, p.cy].iter().all(|v| v.is_finite());
    if !finite || p.focal_px <= 0.0 || p.baseline <= 0.0 {
        return Err(StereoError::InvalidParameter {
            name: "rig",
            value: format!("{p:?}"),
            expected: "finite camera parameters and pose, focal length and baseline > 0",
        });
    }
    for (name, v, expected) in [
        ("lowest", p.lowest, "a finite height in metres"),
        ("min_height", p.min_height, "a finite height in metres"),
        ("max_height", p.max_height, "a finite height in metres"),
        ("tolerance", p.tolerance, "a finite number of pixels >= 0"),
        ("max_range", p.max_range, "a finite number of metres > 0"),
        ("max_depth", p.max_depth, "a finite number of metres > 0"),
    ] {
        let bad = !v.is_finite()
            || (name == "tolerance" && v < 0.0)
            || ((name == "max_range" || name == "max_depth") && v <= 0.0);
        if bad {
            return Err(StereoError::InvalidParameter {
                name,
                value: v.to_string(),
                expected,
            });
        }
    }
    Ok(())
}

/// Map-frame displacement per unit camera depth of pixel (u, v).
#[inline]
fn ray_of(p: &UndersideParams, u: usize, v: usize) -> [f64; 3] {
    let xn = (u as f64 - p.cx) / p.focal_px;
    let yn = (v as f64 - p.cy) / p.focal_px;
    let r = &p.rotation;
    [0, 1, 2].map(|k| r[k][0] * xn + r[k][1] * yn + r[k][2])
}

#[inline]
fn point(ray: [f64; 3], z: f64, t: [f64; 3]) -> [f64; 3] {
    [ray[0] * z + t[0], ray[1] * z + t[1], ray[2] * z + t[2]]
}

/// The valid disparity as f64 (NaN where not finite or not > 0).
#[inline]
fn valid(d: f32) -> f64 {
    if d.is_finite() && d > 0.0 {
        d as f64
    } else {
        f64::NAN
    }
}

/// Where a ray meets the level plane at `height`, and the camera depth there; None when it
/// no longer rises to it or the point lies beyond the run's or the map's reach.
#[inline]
fn meets_plane(p: &UndersideParams, ray: [f64; 3], height: f64, reach0: f64) -> Option<([f64; 3], f64)> {
    let up = ray[2];
    if up <= 1e-9 {
        return None;
    }
    let z = (height - p.translation[2]) / up;
    let q = point(ray, z, p.translation);
    // The test is monotone in the reach: hypot's decision, mostly without calling it.
    let beyond = |reach: f64| reach - reach0 > p.max_depth || reach > p.max_range;
    if decide_on_range(q[0] - p.robot[0], q[1] - p.robot[1], beyond) {
        return None;
    }
    Some((q, z))
}

/// The map (x, y) where a run down column `u` from below row `v` ends, for a surface at `height`.
fn run_end(p: &UndersideParams, d: &ArrayView2<f32>, u: usize, v: usize, height: f64, reach0: f64) -> Option<[f64; 2]> {
    let fb = p.focal_px * p.baseline;
    let mut last = None;
    for row in v + 1..d.nrows() {
        let (q, z) = meets_plane(p, ray_of(p, u, row), height, reach0)?;
        let plane_d = fb / z;
        let measured = valid(d[[row, u]]);
        if measured.is_nan() || (measured - plane_d).abs() <= p.tolerance {
            last = Some([q[0], q[1]]);
            continue;
        }
        // Seen past the back edge ends the run; something nearer is a vertical face.
        return if measured < plane_d - p.tolerance { last } else { None };
    }
    None
}

/// Like [`run_end`], down from the top row `v` of a near face: first the face's own rows
/// (their lowest point gives the plane's height), then rows unmatched or between the face's
/// disparity and the plane's.
fn face_run_end(p: &UndersideParams, d: &ArrayView2<f32>, u: usize, v: usize, reach0: f64) -> Option<[f64; 2]> {
    let fb = p.focal_px * p.baseline;
    let face_d = valid(d[[v, u]]);
    let mut height = f64::NAN;
    let mut last = None;
    for row in v..d.nrows() {
        let measured = valid(d[[row, u]]);
        let ray = ray_of(p, u, row);
        let on_face = !measured.is_nan() && (measured - face_d).abs() <= p.tolerance;
        if last.is_none() && on_face {
            let q = point(ray, fb / measured, p.translation);
            if q[2] < p.lowest {
                return None; // the face reaches down to the camera: not an underside
            }
            height = q[2];
            continue;
        }
        let (q, z) = meets_plane(p, ray, height, reach0)?;
        let plane_d = fb / z;
        if measured.is_nan() || (plane_d - p.tolerance <= measured && measured <= face_d + p.tolerance) {
            last = Some([q[0], q[1]]);
            continue;
        }
        return if measured < plane_d - p.tolerance { last } else { None };
    }
    None
}

/// The point of a start pixel and its reach from the robot, when it may start a run.
fn start_point(p: &UndersideParams, u: usize, v: usize, d: f64) -> Option<([f64; 3], f64)> {
    let q = point(ray_of(p, u, v), p.focal_px * p.baseline / d, p.translation);
    let reach = (q[0] - p.robot[0]).hypot(q[1] - p.robot[1]);
    let keep = q[2] > p.lowest && q[2] >= p.min_height && q[2] <= p.max_height && reach <= p.max_range;
    keep.then_some((q, reach))
}

/// f64 (N, 5): the runs (image column, start x, start y, end x, end y), first those from the
/// last matched row of a surface (row-major order of their start), then those from the top
/// row of a near face.
pub fn underside_runs(labels: ArrayView2<u8>, disparity: ArrayView2<f32>, p: &UndersideParams) -> Result<Array2<f64>> {
    same_shape("labels", labels.dim(), "disparity", disparity.dim())?;
    check(p)?;
    let (h, w) = labels.dim();
    let mut rows: Vec<[f64; 5]> = Vec::new();
    let is_start = |v: usize, u: usize| labels[[v, u]] == LABEL_OCCUPIED && !valid(disparity[[v, u]]).is_nan();
    let mut push = |u: usize, q: [f64; 3], end: Option<[f64; 2]>| {
        if let Some(e) = end {
            rows.push([u as f64, q[0], q[1], e[0], e[1]]);
        }
    };
    // The last matched row of a surface: the row below it unmatched. With no such row in
    // view there is no unmatched underside, and no face run is looked for either.
    let mut any_end = false;
    for v in 0..h.saturating_sub(1) {
        for u in 0..w {
            if is_start(v, u) && valid(disparity[[v + 1, u]]).is_nan() {
                any_end = true;
                let d = valid(disparity[[v, u]]);
                if let Some((q, reach0)) = start_point(p, u, v, d) {
                    push(u, q, run_end(p, &disparity, u, v, q[2], reach0));
                }
            }
        }
    }
    // The top row of a near face: the row above it matched farther.
    for v in (1..h.saturating_sub(1)).filter(|_| any_end) {
        for u in 0..w {
            let d = valid(disparity[[v, u]]);
            let above = valid(disparity[[v - 1, u]]);
            if is_start(v, u) && above < d - p.tolerance {
                if let Some((q, reach0)) = start_point(p, u, v, d) {
                    push(u, q, face_run_end(p, &disparity, u, v, reach0));
                }
            }
        }
    }
    let n = rows.len();
    Ok(Array2::from_shape_vec((n, 5), rows.into_iter().flatten().collect()).unwrap_or_else(|_| Array2::zeros((0, 5))))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;

    /// A camera 0.3 m up looking along the map's x axis (camera z forward, x right, y down).
    fn params() -> UndersideParams {
        UndersideParams {
            focal_px: 50.0,
            baseline: 0.1,
            cx: 10.0,
            cy: 10.0,
            rotation: [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
            translation: [0.0, 0.0, 0.3],
            robot: [0.0, 0.0],
            lowest: 0.33,
            min_height: 0.05,
            max_height: 2.0,
            max_range: 3.0,
            tolerance: 1.0,
            max_depth: 1.5,
        }
    }

    #[test]
    fn tabletop_edge_then_background_makes_a_run() {
        let p = params();
        let (h, w) = (21, 21);
        let mut labels = Array2::from_elem((h, w), 1u8);
        let mut d = Array2::from_elem((h, w), f32::NAN);
        // The front edge of a tabletop 0.5 m up, 1 m ahead: row v with depth 1 m.
        // y = (v - cy) / f * z; height 0.5 = 0.3 - y => y = -0.2 => v = cy - 0.2 * f / 1 = 0.
        let (v, u) = (0, 10);
        labels[[v, u]] = LABEL_OCCUPIED;
        d[[v, u]] = 5.0; // f B / 1 m
                         // Rows below stay unmatched until the background (disparity 1, 5 m) at row 4.
        d[[4, u]] = 1.0;
        let runs = underside_runs(labels.view(), d.view(), &p).unwrap();
        assert_eq!(runs.nrows(), 1);
        assert_eq!(runs[[0, 0]], 10.0);
        assert!((runs[[0, 1]] - 1.0).abs() < 1e-12, "{runs:?}");
        assert!(runs[[0, 3]] > 1.0, "{runs:?}");
    }

    #[test]
    fn no_ending_row_no_run_and_bad_input_errors() {
        let p = params();
        let mut labels = Array2::from_elem((21, 21), 1u8);
        let mut d = Array2::from_elem((21, 21), f32::NAN);
        labels[[0, 10]] = LABEL_OCCUPIED;
        d[[0, 10]] = 5.0;
        assert_eq!(underside_runs(labels.view(), d.view(), &p).unwrap().nrows(), 0);
        let small = Array2::from_elem((2, 2), 0u8);
        assert!(underside_runs(small.view(), d.view(), &p).is_err());
        let empty_l = Array2::<u8>::zeros((0, 0));
        let empty_d = Array2::<f32>::zeros((0, 0));
        assert_eq!(underside_runs(empty_l.view(), empty_d.view(), &p).unwrap().nrows(), 0);
        for bad in [
            UndersideParams { focal_px: 0.0, ..p },
            UndersideParams { tolerance: -1.0, ..p },
            UndersideParams {
                max_depth: f64::NAN,
                ..p
            },
            UndersideParams {
                robot: [f64::INFINITY, 0.0],
                ..p
            },
        ] {
            assert!(underside_runs(labels.view(), d.view(), &bad).is_err(), "{bad:?}");
        }
    }
}
