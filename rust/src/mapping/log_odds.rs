//! Log-odds occupancy mapping: 2D LIDAR scans ray-cast into a grid (Bresenham), the inverse
//! sensor model, and integration of several observations with clamping.
//!
//! Grid geometry (ROS OccupancyGrid layout): cell (i, j) covers world x in
//! origin_x + [j, j+1) * resolution and y in origin_y + [i, i+1) * resolution, metres; row 0
//! is the lowest y. A cell's log-odds l = ln(p / (1 - p)) starts at 0 (p = 0.5, unknown).
//!
//! Inverse sensor model, per scan: every cell a beam passes through before its end is "free",
//! the cell of a return is "occupied"; within one scan occupied wins over free and a cell is
//! updated once (l += hit or l += miss), then clamped to [min, max]. A beam whose range is
//! +inf or beyond max_range frees its cells up to max_range and marks nothing occupied; a NaN
//! or non-positive range is no information and is skipped. Beams are clipped to the grid.

use crate::error::{Result, StereoError};
use ndarray::{Array2, ArrayView1, ArrayView2};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridGeometry {
    pub origin_x: f64,
    pub origin_y: f64,
    /// Metres per cell.
    pub resolution: f64,
    pub rows: usize,
    pub cols: usize,
}

impl GridGeometry {
    pub fn check(&self) -> Result<()> {
        if self.rows == 0 || self.cols == 0 {
            return Err(StereoError::TooSmall {
                name: "grid",
                shape: vec![self.rows, self.cols],
                expected: "at least one cell".into(),
            });
        }
        if !(self.resolution.is_finite() && self.resolution > 0.0) {
            return Err(StereoError::InvalidParameter {
                name: "resolution",
                value: self.resolution.to_string(),
                expected: "a finite number of metres > 0",
            });
        }
        if !(self.origin_x.is_finite() && self.origin_y.is_finite()) {
            return Err(StereoError::InvalidParameter {
                name: "origin",
                value: format!("({}, {})", self.origin_x, self.origin_y),
                expected: "finite",
            });
        }
        Ok(())
    }

    /// Continuous cell coordinates (column, row) of a world point.
    fn to_cell(self, x: f64, y: f64) -> (f64, f64) {
        (
            (x - self.origin_x) / self.resolution,
            (y - self.origin_y) / self.resolution,
        )
    }

    pub fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let (cx, cy) = self.to_cell(x, y);
        // floor(c) >= 0 exactly when c >= 0 (NaN fails), and then the cast (a truncation,
        // saturating) is the floor.
        if !(cx >= 0.0 && cy >= 0.0) {
            return None;
        }
        let (j, i) = (cx as usize, cy as usize);
        (j < self.cols && i < self.rows).then_some((i, j))
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogOddsParams {
    /// Added to a cell seen occupied (> 0).
    pub hit: f32,
    /// Added to a cell seen free (< 0).
    pub miss: f32,
    pub min: f32,
    pub max: f32,
}

impl LogOddsParams {
    pub fn check(&self) -> Result<()> {
        let bad = |name, v: f32, expected| {
            Err(StereoError::InvalidParameter {
                name,
                value: v.to_string(),
                expected,
            })
        };
        if !(self.hit.is_finite() && self.hit > 0.0) {
            return bad("hit", self.hit, "a finite log-odds > 0");
        }
        if !(self.miss.is_finite() && self.miss < 0.0) {
            return bad("miss", self.miss, "a finite log-odds < 0");
        }
        if !(self.min.is_finite() && self.max.is_finite() && self.min < 0.0 && self.max > 0.0) {
            return bad("clamp", self.min, "(min < 0 < max), finite");
        }
        Ok(())
    }
}

/// Clips the segment (x0, y0) -> (x1, y1), in cell coordinates, to [0, cols] x [0, rows]
/// (Liang-Barsky). Returns the parameter interval [t0, t1] inside, if any.
fn clip(x0: f64, y0: f64, x1: f64, y1: f64, cols: f64, rows: f64) -> Option<(f64, f64)> {
    let (dx, dy) = (x1 - x0, y1 - y0);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, x0), (dx, cols - x0), (-dy, y0), (dy, rows - y0)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// The end cells of a traced line: its first cell (column, row), its last, and whether the
/// end point itself is inside the grid. The cells between are a function of these alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TraceEnds {
    pub start: (i64, i64),
    pub end: (i64, i64),
    pub end_inside: bool,
}

/// The ends of the Bresenham line from the cell holding (x0, y0) to the cell holding
/// (x1, y1) (world metres), clipped to the grid; None when it misses the grid.
pub fn trace_ends(g: &GridGeometry, x0: f64, y0: f64, x1: f64, y1: f64) -> Option<TraceEnds> {
    if g.rows == 0 || g.cols == 0 || ![x0, y0, x1, y1].iter().all(|v| v.is_finite()) {
        return None;
    }
    let ((ax, ay), (bx, by)) = (g.to_cell(x0, y0), g.to_cell(x1, y1));
    let (cols, rows) = (g.cols as f64, g.rows as f64);
    let (t0, t1) = clip(ax, ay, bx, by, cols, rows)?;
    let end_inside = t1 >= 1.0 && g.cell_of(x1, y1).is_some();
    // floor(v) clamped to [0, n - 1] is the truncation of v clamped there (no libm floor).
    let inside = |v: f64, n: f64| v.clamp(0.0, n - 1.0) as i64;
    let (sx, sy) = (ax + t0 * (bx - ax), ay + t0 * (by - ay));
    let (ex, ey) = (ax + t1 * (bx - ax), ay + t1 * (by - ay));
    Some(TraceEnds {
        start: (inside(sx, cols), inside(sy, rows)),
        end: (inside(ex, cols), inside(ey, rows)),
        end_inside,
    })
}

/// Calls `visit(i, j, is_last)` for the cells of the Bresenham line between `ends`;
/// `is_last` is true only for the end cell, and only when the end point is inside the grid.
pub fn walk(ends: TraceEnds, mut visit: impl FnMut(usize, usize, bool)) {
    let ((mut j, mut i), (j1, i1)) = (ends.start, ends.end);
    let (dj, di) = ((j1 - j).abs(), -(i1 - i).abs());
    let (step_j, step_i) = (if j < j1 { 1 } else { -1 }, if i < i1 { 1 } else { -1 });
    let mut err = dj + di;
    loop {
        let last = j == j1 && i == i1;
        visit(i as usize, j as usize, last && ends.end_inside);
        if last {
            break;
        }
        let e2 = 2 * err;
        if e2 >= di {
            err += di;
            j += step_j;
        }
        if e2 <= dj {
            err += dj;
            i += step_i;
        }
    }
}

/// Calls `visit(i, j, is_last)` for the cells of the Bresenham line from the cell holding
/// (x0, y0) to the cell holding (x1, y1) (world metres), clipped to the grid; `is_last` is
/// true only for the end cell, and only when the end point itself is inside the grid.
pub fn trace(g: &GridGeometry, x0: f64, y0: f64, x1: f64, y1: f64, visit: impl FnMut(usize, usize, bool)) {
    if let Some(ends) = trace_ends(g, x0, y0, x1, y1) {
        walk(ends, visit);
    }
}

const NONE: u8 = 0;
const FREE: u8 = 1;
const OCCUPIED: u8 = 2;

/// One scan's observation of each cell, reset between scans by walking the touched list.
struct Observation {
    state: Vec<u8>,
    touched: Vec<usize>,
}

impl Observation {
    fn mark(&mut self, k: usize, s: u8) {
        if self.state[k] == NONE {
            self.touched.push(k);
        }
        self.state[k] = self.state[k].max(s);
    }

    fn apply(&mut self, l: &mut [f32], p: &LogOddsParams) {
        for &k in &self.touched {
            let delta = if self.state[k] == OCCUPIED { p.hit } else { p.miss };
            l[k] = (l[k] + delta).clamp(p.min, p.max);
            self.state[k] = NONE;
        }
        self.touched.clear();
    }
}

/// Integrates scans into a copy of `log_odds`. `angles` (N,) are beam angles relative to
/// the sensor heading, radians; `ranges` (S, N) metres; `poses` (S, 3) sensor x, y (metres)
/// and yaw (radians) in the grid's frame.
pub fn integrate_scans(
    log_odds: ArrayView2<f32>,
    geometry: GridGeometry,
    angles: ArrayView1<f64>,
    ranges: ArrayView2<f64>,
    poses: ArrayView2<f64>,
    max_range: f64,
    p: LogOddsParams,
) -> Result<Array2<f32>> {
    geometry.check()?;
    p.check()?;
    let (rows, cols) = log_odds.dim();
    crate::budget::reserve(crate::budget::image_bytes((rows, cols), 4), "the log-odds grid")?;
    if (rows, cols) != (geometry.rows, geometry.cols) {
        return Err(StereoError::ShapeMismatch {
            left_name: "log_odds",
            left: vec![rows, cols],
            right_name: "geometry",
            right: vec![geometry.rows, geometry.cols],
        });
    }
    let (scans, beams) = ranges.dim();
    if beams != angles.len() {
        return Err(StereoError::ShapeMismatch {
            left_name: "ranges",
            left: vec![scans, beams],
            right_name: "angles",
            right: vec![angles.len()],
        });
    }
    if poses.dim() != (scans, 3) {
        return Err(StereoError::ShapeMismatch {
            left_name: "poses",
            left: poses.shape().to_vec(),
            right_name: "ranges",
            right: vec![scans, 3],
        });
    }
    if poses.iter().any(|v| !v.is_finite()) {
        return Err(StereoError::InvalidParameter {
            name: "poses",
            value: "a non-finite value".into(),
            expected: "finite x, y, yaw",
        });
    }
    if angles.iter().any(|v| !v.is_finite()) {
        return Err(StereoError::InvalidParameter {
            name: "angles",
            value: "a non-finite value".into(),
            expected: "finite radians",
        });
    }
    if !(max_range.is_finite() && max_range > 0.0) || max_range / geometry.resolution > 1e6 {
        return Err(StereoError::InvalidParameter {
            name: "max_range",
            value: max_range.to_string(),
            expected: "finite, > 0 and at most 1e6 cells",
        });
    }
    let mut out = log_odds.as_standard_layout().into_owned();
    let l = out
        .as_slice_mut()
        .expect("an owned standard-layout array is contiguous");
    let mut obs = Observation {
        state: vec![NONE; rows * cols],
        touched: Vec::new(),
    };
    for s in 0..scans {
        let (x, y, yaw) = (poses[[s, 0]], poses[[s, 1]], poses[[s, 2]]);
        for b in 0..beams {
            let r = ranges[[s, b]];
            if r.is_nan() || r <= 0.0 {
                continue;
            }
            let hit = r <= max_range;
            let reach = if hit { r } else { max_range };
            let a = yaw + angles[b];
            let (ex, ey) = (x + reach * a.cos(), y + reach * a.sin());
            trace(&geometry, x, y, ex, ey, |i, j, last| {
                obs.mark(i * cols + j, if last && hit { OCCUPIED } else { FREE });
            });
        }
        obs.apply(l, &p);
    }
    Ok(out)
}

/// Adds one observation grid (ROS int8: 100 occupied, 0 free, -1 unknown; values are
/// read as occupied when > 50, free when < 50) to a copy of `log_odds`, clamped.
pub fn integrate_observation(
    log_odds: ArrayView2<f32>,
    observation: ArrayView2<i8>,
    p: LogOddsParams,
) -> Result<Array2<f32>> {
    p.check()?;
    crate::error::same_shape("log_odds", log_odds.dim(), "observation", observation.dim())?;
    crate::budget::reserve(crate::budget::image_bytes(log_odds.dim(), 4), "the log-odds grid")?;
    let mut out = log_odds.as_standard_layout().into_owned();
    ndarray::Zip::from(&mut out).and(&observation).for_each(|l, &o| {
        if o > 50 {
            *l = (*l + p.hit).clamp(p.min, p.max);
        } else if (0..50).contains(&o) {
            *l = (*l + p.miss).clamp(p.min, p.max);
        }
    });
    Ok(out)
}

/// Log-odds to ROS int8: round(100 p) with p = 1 / (1 + exp(-l)); -1 where l == 0 (never
/// observed, or evidence exactly balanced).
pub fn log_odds_to_occupancy(log_odds: ArrayView2<f32>) -> Array2<i8> {
    log_odds.mapv(|l| {
        if l == 0.0 || l.is_nan() {
            -1
        } else {
            (100.0 / (1.0 + (-(l as f64)).exp())).round() as i8
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{array, Array1};

    fn geometry(rows: usize, cols: usize) -> GridGeometry {
        GridGeometry {
            origin_x: 0.0,
            origin_y: 0.0,
            resolution: 1.0,
            rows,
            cols,
        }
    }

    #[test]
    fn bresenham_visits_a_connected_line_and_clips() {
        let g = geometry(10, 10);
        let mut cells = vec![];
        trace(&g, 0.5, 0.5, 7.5, 3.5, |i, j, last| cells.push((i, j, last)));
        assert_eq!(cells.first(), Some(&(0, 0, false)));
        assert_eq!(cells.last(), Some(&(3, 7, true)));
        assert_eq!(cells.len(), 8);
        // A beam leaving the grid: no end cell, and nothing outside is visited.
        let mut out = vec![];
        trace(&g, 5.5, 5.5, 50.5, 5.5, |i, j, last| out.push((i, j, last)));
        assert_eq!(out.len(), 5);
        assert!(out.iter().all(|&(i, j, last)| i == 5 && j < 10 && !last));
        let mut none = 0;
        trace(&g, -5.0, -5.0, -1.0, -20.0, |_, _, _| none += 1);
        trace(&g, 0.5, 0.5, f64::NAN, 3.0, |_, _, _| none += 1);
        trace(&geometry(0, 4), 0.5, 0.5, 2.5, 0.5, |_, _, _| none += 1);
        assert_eq!(none, 0);
        let empty = Array2::<f32>::zeros((0, 4));
        let p = LogOddsParams {
            hit: 0.9,
            miss: -0.4,
            min: -2.0,
            max: 3.5,
        };
        let r = integrate_scans(
            empty.view(),
            geometry(0, 4),
            Array1::from(vec![0.0]).view(),
            array![[1.0]].view(),
            array![[0.5, 0.5, 0.0]].view(),
            8.0,
            p,
        );
        assert!(r.is_err());
    }

    #[test]
    fn one_beam_frees_its_path_and_marks_its_end() {
        let g = geometry(1, 10);
        let l = Array2::<f32>::zeros((1, 10));
        let p = LogOddsParams {
            hit: 0.9,
            miss: -0.4,
            min: -2.0,
            max: 3.5,
        };
        let out = integrate_scans(
            l.view(),
            g,
            Array1::from(vec![0.0]).view(),
            array![[5.0]].view(),
            array![[0.5, 0.5, 0.0]].view(),
            8.0,
            p,
        )
        .unwrap();
        assert_eq!(
            out.row(0).to_vec(),
            vec![-0.4, -0.4, -0.4, -0.4, -0.4, 0.9, 0.0, 0.0, 0.0, 0.0]
        );
        let occ = log_odds_to_occupancy(out.view());
        assert_eq!(occ.row(0).to_vec(), vec![40, 40, 40, 40, 40, 71, -1, -1, -1, -1]);
        let bad_pose = array![[f64::NAN, 0.5, 0.0]];
        assert!(integrate_scans(
            l.view(),
            g,
            Array1::from(vec![0.0]).view(),
            array![[5.0]].view(),
            bad_pose.view(),
            8.0,
            p
        )
        .is_err());
    }
}
