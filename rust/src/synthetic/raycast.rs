//! Ray casting against the synthetic scene's primitives: infinite planes, rectangles, discs,
//! oriented boxes and capped cylinders, all in one world frame (metres).
//!
//! A scene arrives as rows of `ROW_LEN` f64 (the packed layout below, written by
//! python/stereors/synthetic/primitives.py). A ray is `origin + t * direction`; `t` is in units
//! of the direction's length (the renderer passes directions whose camera-z component is 1, so
//! `t` is the depth). Hits with `t <= T_MIN` are ignored so a ray never hits the surface it
//! starts on, hits beyond `T_MAX` (grazing rays) are misses; the nearest hit wins and ties go
//! to the lower primitive index.

use crate::error::{Result, StereoError};
use crate::parallel::for_each_stripe;
use ndarray::{Array1, ArrayView2};

/// Floats per packed primitive row.
pub const ROW_LEN: usize = 24;
/// Smallest accepted ray parameter (metres for unit-z directions).
pub const T_MIN: f64 = 1e-9;
/// Largest accepted ray parameter: a grazing ray that meets a plane farther than this (or at
/// infinity) counts as a miss, so hit points stay finite.
pub const T_MAX: f64 = 1e12;

// Packed row layout: [0] kind, [1..4] centre, [4..13] frame rows a0 a1 a2 (orthonormal, world
// coordinates; a2 is the normal of flat shapes and the axis of cylinders), [13..16] half sizes,
// [16..19] BGR colour in [0, 1], [19] texture kind, [20] texture scale (m), [21] contrast,
// [22] texture seed, [23] emissive (1 = no shading).
const KIND_PLANE: f64 = 0.0;
const KIND_RECTANGLE: f64 = 1.0;
const KIND_DISC: f64 = 2.0;
const KIND_BOX: f64 = 3.0;
const KIND_CYLINDER: f64 = 4.0;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    Plane,
    Rectangle { half_u: f64, half_v: f64 },
    Disc { radius: f64 },
    Box { half: [f64; 3] },
    Cylinder { radius: f64, half_length: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Primitive {
    pub shape: Shape,
    pub centre: [f64; 3],
    /// Rows are the primitive's local axes in world coordinates.
    pub frame: [[f64; 3]; 3],
    /// The packed row, kept for the material fields the renderer reads.
    pub row: [f64; ROW_LEN],
}

/// One hit: ray parameter, primitive index, world point, unit normal facing the ray, and the
/// point in the primitive's frame (local coordinates, metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub t: f64,
    pub index: usize,
    pub point: [f64; 3],
    pub normal: [f64; 3],
    pub local: [f64; 3],
}

fn invalid(name: &'static str, value: String, expected: &'static str) -> StereoError {
    StereoError::InvalidParameter { name, value, expected }
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn to_local(frame: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [dot(frame[0], v), dot(frame[1], v), dot(frame[2], v)]
}

impl Primitive {
    /// Decodes and checks one packed row: finite values, a known kind, positive sizes and an
    /// orthonormal frame (to 1e-6).
    pub fn from_row(row: &[f64]) -> Result<Primitive> {
        if row.len() != ROW_LEN {
            return Err(StereoError::TooSmall {
                name: "primitives",
                shape: vec![row.len()],
                expected: format!("rows of {ROW_LEN} values"),
            });
        }
        if let Some(v) = row.iter().find(|v| !v.is_finite()) {
            return Err(invalid("primitives", format!("{v}"), "finite numbers"));
        }
        let mut packed = [0.0; ROW_LEN];
        packed.copy_from_slice(row);
        let centre = [row[1], row[2], row[3]];
        let frame = [
            [row[4], row[5], row[6]],
            [row[7], row[8], row[9]],
            [row[10], row[11], row[12]],
        ];
        for i in 0..3 {
            for j in 0..3 {
                let want = if i == j { 1.0 } else { 0.0 };
                if (dot(frame[i], frame[j]) - want).abs() > 1e-6 {
                    return Err(invalid(
                        "primitives",
                        format!("frame {frame:?}"),
                        "an orthonormal frame",
                    ));
                }
            }
        }
        let half = [row[13], row[14], row[15]];
        let positive = |n: usize| -> Result<()> {
            match half[..n].iter().find(|&&h| h <= 0.0) {
                Some(h) => Err(invalid("primitives", format!("half size {h}"), "half sizes > 0")),
                None => Ok(()),
            }
        };
        let shape = match row[0] {
            k if k == KIND_PLANE => Shape::Plane,
            k if k == KIND_RECTANGLE => {
                positive(2)?;
                Shape::Rectangle {
                    half_u: half[0],
                    half_v: half[1],
                }
            }
            k if k == KIND_DISC => {
                positive(1)?;
                Shape::Disc { radius: half[0] }
            }
            k if k == KIND_BOX => {
                positive(3)?;
                Shape::Box { half }
            }
            k if k == KIND_CYLINDER => {
                positive(1)?;
                if half[2] <= 0.0 {
                    return Err(invalid("primitives", format!("half length {}", half[2]), "> 0"));
                }
                Shape::Cylinder {
                    radius: half[0],
                    half_length: half[2],
                }
            }
            k => return Err(invalid("primitives", format!("kind {k}"), "a kind from 0 to 4")),
        };
        Ok(Primitive {
            shape,
            centre,
            frame,
            row: packed,
        })
    }

    /// The nearest hit of the ray with this primitive beyond `T_MIN`, as (t, local normal).
    fn intersect_local(&self, o: [f64; 3], d: [f64; 3]) -> Option<(f64, [f64; 3])> {
        let flat = |o: [f64; 3], d: [f64; 3]| -> Option<f64> {
            if d[2] == 0.0 {
                return None;
            }
            let t = -o[2] / d[2];
            (t > T_MIN).then_some(t)
        };
        match self.shape {
            Shape::Plane => flat(o, d).map(|t| (t, [0.0, 0.0, 1.0])),
            Shape::Rectangle { half_u, half_v } => flat(o, d).and_then(|t| {
                let (u, v) = (o[0] + t * d[0], o[1] + t * d[1]);
                (u.abs() <= half_u && v.abs() <= half_v).then_some((t, [0.0, 0.0, 1.0]))
            }),
            Shape::Disc { radius } => flat(o, d).and_then(|t| {
                let (u, v) = (o[0] + t * d[0], o[1] + t * d[1]);
                (u * u + v * v <= radius * radius).then_some((t, [0.0, 0.0, 1.0]))
            }),
            Shape::Box { half } => intersect_box(o, d, half),
            Shape::Cylinder { radius, half_length } => intersect_cylinder(o, d, radius, half_length),
        }
    }

    pub fn intersect(&self, origin: [f64; 3], direction: [f64; 3]) -> Option<(f64, [f64; 3], [f64; 3])> {
        let rel = [
            origin[0] - self.centre[0],
            origin[1] - self.centre[1],
            origin[2] - self.centre[2],
        ];
        let o = to_local(&self.frame, rel);
        let d = to_local(&self.frame, direction);
        let (t, n_local) = self.intersect_local(o, d)?;
        // (NaN is no hit either)
        if t.is_nan() || t > T_MAX {
            return None;
        }
        let local = [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
        let f = &self.frame;
        let mut n = [0.0; 3];
        for (k, nk) in n.iter_mut().enumerate() {
            *nk = f[0][k] * n_local[0] + f[1][k] * n_local[1] + f[2][k] * n_local[2];
        }
        // Two-sided surfaces: the normal faces the incoming ray.
        if dot(n, direction) > 0.0 {
            n = [-n[0], -n[1], -n[2]];
        }
        Some((t, n, local))
    }
}

/// Slab test. From outside the box the entry face is hit; from inside, the exit face.
fn intersect_box(o: [f64; 3], d: [f64; 3], half: [f64; 3]) -> Option<(f64, [f64; 3])> {
    let (mut t_near, mut t_far) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut axis_near, mut axis_far) = (0usize, 0usize);
    for k in 0..3 {
        if d[k] == 0.0 {
            if o[k].abs() > half[k] {
                return None;
            }
            continue;
        }
        // One division per axis instead of two (the renderer's hottest loop).
        let inv = 1.0 / d[k];
        let t0 = (-half[k] - o[k]) * inv;
        let t1 = (half[k] - o[k]) * inv;
        let (lo, hi) = if t0 < t1 { (t0, t1) } else { (t1, t0) };
        if lo > t_near {
            t_near = lo;
            axis_near = k;
        }
        if hi < t_far {
            t_far = hi;
            axis_far = k;
        }
        if t_near > t_far {
            return None;
        }
    }
    let (t, axis) = if t_near > T_MIN {
        (t_near, axis_near)
    } else if t_far > T_MIN {
        (t_far, axis_far)
    } else {
        return None;
    };
    let mut n = [0.0; 3];
    n[axis] = 1.0;
    Some((t, n))
}

/// A cylinder along local z, capped at z = +-half_length.
fn intersect_cylinder(o: [f64; 3], d: [f64; 3], r: f64, hl: f64) -> Option<(f64, [f64; 3])> {
    let mut best: Option<(f64, [f64; 3])> = None;
    let mut keep = |t: f64, n: [f64; 3]| {
        if t > T_MIN && best.is_none_or(|(b, _)| t < b) {
            best = Some((t, n));
        }
    };
    let a = d[0] * d[0] + d[1] * d[1];
    if a > 0.0 {
        let b = o[0] * d[0] + o[1] * d[1];
        let c = o[0] * o[0] + o[1] * o[1] - r * r;
        let disc = b * b - a * c;
        if disc >= 0.0 {
            let s = disc.sqrt();
            for t in [(-b - s) / a, (-b + s) / a] {
                let z = o[2] + t * d[2];
                if z.abs() <= hl {
                    let (x, y) = (o[0] + t * d[0], o[1] + t * d[1]);
                    keep(t, [x / r, y / r, 0.0]);
                }
            }
        }
    }
    if d[2] != 0.0 {
        for zc in [-hl, hl] {
            let t = (zc - o[2]) / d[2];
            let (x, y) = (o[0] + t * d[0], o[1] + t * d[1]);
            if x * x + y * y <= r * r {
                keep(t, [0.0, 0.0, 1.0]);
            }
        }
    }
    best
}

/// Decodes every row of a packed scene.
pub fn decode_scene(rows: ArrayView2<f64>) -> Result<Vec<Primitive>> {
    if rows.ncols() != ROW_LEN {
        return Err(StereoError::TooSmall {
            name: "primitives",
            shape: rows.shape().to_vec(),
            expected: format!("shape (N, {ROW_LEN})"),
        });
    }
    rows.rows()
        .into_iter()
        .map(|r| Primitive::from_row(&r.to_vec()))
        .collect()
}

/// The nearest hit of one ray in the scene, if any.
pub fn nearest_hit(scene: &[Primitive], origin: [f64; 3], direction: [f64; 3]) -> Option<Hit> {
    nearest_hit_among(scene, 0..scene.len(), origin, direction)
}

/// The nearest hit among the primitives `candidates` (indices into `scene`, ascending so ties
/// still go to the lower index).
pub fn nearest_hit_among(
    scene: &[Primitive],
    candidates: impl IntoIterator<Item = usize>,
    origin: [f64; 3],
    direction: [f64; 3],
) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    for index in candidates {
        if let Some((t, normal, local)) = scene[index].intersect(origin, direction) {
            if best.is_none_or(|b| t < b.t) {
                let point = [
                    origin[0] + t * direction[0],
                    origin[1] + t * direction[1],
                    origin[2] + t * direction[2],
                ];
                best = Some(Hit {
                    t,
                    index,
                    point,
                    normal,
                    local,
                });
            }
        }
    }
    best
}

impl Primitive {
    /// Corners of a convex hull of the primitive (world frame), or None if it is unbounded.
    pub fn hull_corners(&self) -> Option<Vec<[f64; 3]>> {
        let h = match self.shape {
            Shape::Plane => return None,
            Shape::Rectangle { half_u, half_v } => [half_u, half_v, 0.0],
            Shape::Disc { radius } => [radius, radius, 0.0],
            Shape::Box { half } => half,
            Shape::Cylinder { radius, half_length } => [radius, radius, half_length],
        };
        let f = &self.frame;
        let mut out = Vec::with_capacity(8);
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let l = [sx * h[0], sy * h[1], sz * h[2]];
                    let mut p = self.centre;
                    for (k, pk) in p.iter_mut().enumerate() {
                        *pk += f[0][k] * l[0] + f[1][k] * l[1] + f[2][k] * l[2];
                    }
                    out.push(p);
                }
            }
        }
        Some(out)
    }
}

/// Ray parameter (NaN for no hit) and primitive index (-1 for no hit) of each of N rays.
pub fn cast_rays(
    rows: ArrayView2<f64>,
    origins: ArrayView2<f64>,
    directions: ArrayView2<f64>,
) -> Result<(Array1<f64>, Array1<i32>)> {
    let scene = decode_scene(rows)?;
    if origins.ncols() != 3 || origins.shape() != directions.shape() {
        return Err(StereoError::ShapeMismatch {
            left_name: "origins",
            left: origins.shape().to_vec(),
            right_name: "directions",
            right: directions.shape().to_vec(),
        });
    }
    if origins.iter().chain(directions.iter()).any(|v| !v.is_finite()) {
        return Err(invalid("origins", "a non-finite value".into(), "finite rays"));
    }
    if directions.rows().into_iter().any(|d| d.iter().all(|&v| v == 0.0)) {
        return Err(invalid("directions", "a zero vector".into(), "non-zero directions"));
    }
    let n = origins.nrows();
    let mut out = vec![(f64::NAN, -1i32); n];
    // One ray per "row" of width 1; 256 rays per stripe keeps rayon's overhead small.
    for_each_stripe(&mut out, 1, 256, |first, stripe| {
        for (k, slot) in stripe.iter_mut().enumerate() {
            let i = first + k;
            let o = [origins[[i, 0]], origins[[i, 1]], origins[[i, 2]]];
            let d = [directions[[i, 0]], directions[[i, 1]], directions[[i, 2]]];
            if let Some(h) = nearest_hit(&scene, o, d) {
                *slot = (h.t, h.index as i32);
            }
        }
    });
    Ok((out.iter().map(|p| p.0).collect(), out.iter().map(|p| p.1).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{arr2, Array2};

    const IDENTITY: [f64; 9] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];

    fn row(kind: f64, centre: [f64; 3], half: [f64; 3]) -> Vec<f64> {
        let mut r = vec![kind];
        r.extend_from_slice(&centre);
        r.extend_from_slice(&IDENTITY);
        r.extend_from_slice(&half);
        r.extend_from_slice(&[0.5; 3]);
        r.extend_from_slice(&[0.0, 0.01, 0.0, 0.0, 0.0]);
        r
    }

    fn scene(rows: &[Vec<f64>]) -> Array2<f64> {
        let flat: Vec<f64> = rows.concat();
        Array2::from_shape_vec((rows.len(), ROW_LEN), flat).unwrap()
    }

    #[test]
    fn box_in_front_is_hit_on_its_near_face() {
        let s = scene(&[row(KIND_BOX, [0.0, 0.0, 2.0], [0.5, 0.5, 0.25])]);
        let (t, id) = cast_rays(
            s.view(),
            arr2(&[[0.0, 0.0, 0.0]]).view(),
            arr2(&[[0.0, 0.0, 1.0]]).view(),
        )
        .unwrap();
        assert!((t[0] - 1.75).abs() < 1e-12);
        assert_eq!(id[0], 0);
    }

    #[test]
    fn nearest_primitive_wins_and_misses_are_nan() {
        let s = scene(&[
            row(KIND_PLANE, [0.0, 0.0, 3.0], [0.0; 3]),
            row(KIND_DISC, [0.0, 0.0, 1.0], [0.1, 0.0, 0.0]),
        ]);
        let o = arr2(&[[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.0, 0.0]]);
        let d = arr2(&[[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]);
        let (t, id) = cast_rays(s.view(), o.view(), d.view()).unwrap();
        assert_eq!((t[0], id[0]), (1.0, 1));
        assert_eq!((t[1], id[1]), (3.0, 0));
        assert!(t[2].is_nan() && id[2] == -1);
    }

    #[test]
    fn cylinder_side_and_cap() {
        let s = scene(&[row(KIND_CYLINDER, [0.0, 0.0, 0.0], [0.1, 0.0, 0.5])]);
        let o = arr2(&[[-1.0, 0.0, 0.0], [0.0, 0.0, 2.0]]);
        let d = arr2(&[[1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]);
        let (t, _) = cast_rays(s.view(), o.view(), d.view()).unwrap();
        assert!((t[0] - 0.9).abs() < 1e-12 && (t[1] - 1.5).abs() < 1e-12);
    }

    #[test]
    fn bad_rows_are_rejected() {
        let mut r = row(KIND_BOX, [0.0; 3], [0.5, -0.1, 0.5]);
        assert!(Primitive::from_row(&r).is_err());
        r[13..16].copy_from_slice(&[0.5, 0.5, 0.5]);
        r[4] = 2.0;
        assert!(Primitive::from_row(&r).is_err());
        r[4] = 1.0;
        r[0] = 9.0;
        assert!(Primitive::from_row(&r).is_err());
        r[0] = f64::NAN;
        assert!(Primitive::from_row(&r).is_err());
        let s = scene(&[row(KIND_PLANE, [0.0; 3], [0.0; 3])]);
        assert!(cast_rays(
            s.view(),
            arr2(&[[0.0, 0.0, 1.0]]).view(),
            arr2(&[[0.0, 0.0, 0.0]]).view()
        )
        .is_err());
    }
}
