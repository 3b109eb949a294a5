//! Disparity across a uniform band above the camera from the band's two measured ends, and
//! the flat rows under a flat face whose matched disparity is carried in (the plane-per-segment
//! reading of untextured regions of segment-based stereo: Tao, Sawhney and Kumar, "A global
//! matching framework for stereo computation", ICCV 2001).
//!
//! Weak texture: the sum over `block` columns (clamped at the borders) of |I(u + 1) - I(u - 1)|
//! (0 in the first and last columns) below `threshold * block`. Each flat run of a row at least
//! `min_length` long whose ends (the first obstacle pixel within `reach` outside each end; the
//! right one alone when the run reaches `first_column`) are both nearer than the median of the
//! disparities inside by `tolerance`, and within `tolerance + max_spread * min` of each other,
//! takes their linear interpolation when every point lies `lowest` metres up or more. Down each
//! column a filled run keeps only the rows above its largest shading step (block-wide row sums,
//! at least `step * block`) and is dropped when taller than `max_face` metres. Under a filled
//! run, or a flat measured face above `lowest` (`face_rows` rows at one disparity, the next row
//! farther), the flat rows not as near, on one smoothly shaded surface (raw steps below
//! `step`), ended by a textured row within `max_rows`, are carried.

use crate::error::{same_shape, Result, StereoError};
use crate::mapping::plane::LABEL_OCCUPIED;
use ndarray::{Array2, ArrayView2};
use std::cmp::Ordering;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandParams {
    pub focal_px: f64,
    pub baseline: f64,
    pub cx: f64,
    pub cy: f64,
    /// The third row (robot z, up) of the camera-to-robot rotation.
    pub rise_row: [f64; 3],
    /// The left optical centre's height above the floor, metres.
    pub camera_z: f64,
    /// Least height of a filled point or a face, metres.
    pub lowest: f64,
    pub first_column: i64,
    pub block: usize,
    pub threshold: f64,
    pub reach: usize,
    pub min_length: usize,
    pub tolerance: f64,
    pub step: f64,
    pub max_rows: usize,
    pub max_face: f64,
    pub max_spread: f64,
    pub face_rows: usize,
}

fn invalid(name: &'static str, value: String, expected: &'static str) -> StereoError {
    StereoError::InvalidParameter { name, value, expected }
}

fn check(p: &BandParams) -> Result<()> {
    let camera = [p.focal_px, p.baseline, p.cx, p.cy, p.camera_z, p.lowest];
    if !(camera.iter().chain(&p.rise_row).all(|v| v.is_finite()) && p.focal_px > 0.0 && p.baseline > 0.0) {
        return Err(invalid(
            "rig",
            format!("{p:?}"),
            "finite camera parameters and pose, focal length and baseline > 0",
        ));
    }
    if p.block == 0 || p.block.is_multiple_of(2) || p.block > 255 {
        return Err(invalid(
            "block",
            p.block.to_string(),
            "an odd number of pixels, 1 to 255",
        ));
    }
    for (name, v) in [
        ("reach", p.reach),
        ("min_length", p.min_length),
        ("max_rows", p.max_rows),
    ] {
        if v == 0 {
            return Err(invalid(name, v.to_string(), "an integer >= 1"));
        }
    }
    if p.face_rows == 0 || p.face_rows > 1 << 16 {
        return Err(invalid(
            "face_rows",
            p.face_rows.to_string(),
            "an integer from 1 to 65536",
        ));
    }
    for (name, v) in [
        ("threshold", p.threshold),
        ("step", p.step),
        ("max_face", p.max_face),
        ("max_spread", p.max_spread),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(invalid(name, v.to_string(), "a finite number > 0"));
        }
    }
    if !(p.tolerance.is_finite() && p.tolerance >= 0.0) {
        return Err(invalid("tolerance", p.tolerance.to_string(), "a finite number >= 0"));
    }
    Ok(())
}

/// Sums over `block` columns, borders clamped, of one value per pixel of a row.
fn row_sums(values: &[i64], block: usize) -> Vec<i64> {
    let w = values.len() as i64;
    let k = (block / 2) as i64;
    (0..w)
        .map(|u| (u - k..=u + k).map(|j| values[j.clamp(0, w - 1) as usize]).sum())
        .collect()
}

/// `a < b`, or either is NaN (not `a >= b`).
fn below_or_unknown(a: f64, b: f64) -> bool {
    !matches!(a.partial_cmp(&b), Some(Ordering::Greater | Ordering::Equal))
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) / 2.0
    }
}

/// The filled disparity (NaN where nothing is filled) and the carried rows.
pub fn uniform_bands(
    gray: ArrayView2<'_, u8>,
    disparity: ArrayView2<'_, f32>,
    labels: ArrayView2<'_, u8>,
    p: &BandParams,
) -> Result<(Array2<f32>, Array2<bool>)> {
    same_shape("gray", gray.dim(), "disparity", disparity.dim())?;
    same_shape("labels", labels.dim(), "disparity", disparity.dim())?;
    check(p)?;
    let (h, w) = disparity.dim();
    let fb = p.focal_px * p.baseline;
    let block = p.block as i64;
    let d = disparity.mapv(|v| if v.is_finite() && v > 0.0 { v as f64 } else { f64::NAN });
    let near = Array2::from_shape_fn((h, w), |(v, u)| {
        labels[(v, u)] == LABEL_OCCUPIED && d[(v, u)].is_finite()
    });
    let mut weak = Array2::from_elem((h, w), false);
    let mut smooth = Array2::<i64>::zeros((h, w));
    for v in 0..h {
        let diffs: Vec<i64> = (0..w)
            .map(|u| {
                if u == 0 || u + 1 >= w {
                    0
                } else {
                    (gray[(v, u + 1)] as i64 - gray[(v, u - 1)] as i64).abs()
                }
            })
            .collect();
        for (u, s) in row_sums(&diffs, p.block).into_iter().enumerate() {
            weak[(v, u)] = (s as f64) < p.threshold * block as f64;
        }
        let row: Vec<i64> = (0..w).map(|u| gray[(v, u)] as i64).collect();
        for (u, s) in row_sums(&row, p.block).into_iter().enumerate() {
            smooth[(v, u)] = s;
        }
    }
    let [r0, r1, r2] = p.rise_row;
    let rise = Array2::from_shape_fn((h, w), |(v, u)| {
        r0 * ((u as f64 - p.cx) / p.focal_px) + r1 * ((v as f64 - p.cy) / p.focal_px) + r2
    });
    let mut out = Array2::from_elem((h, w), f32::NAN);
    for v in 0..h {
        let mut u = 0;
        while u < w {
            if !weak[(v, u)] {
                u += 1;
                continue;
            }
            let a = u;
            while u < w && weak[(v, u)] {
                u += 1;
            }
            fill_run(&mut out, &d, &near, &rise, p, fb, v, a, u);
        }
    }
    front_face_only(&mut out, &smooth, p, fb);
    let flat = Array2::from_shape_fn((h, w), |i| near[i] && weak[i]);
    let mut faces = Array2::from_shape_fn((h, w), |(v, u)| {
        let height = rise[(v, u)] * (fb / d[(v, u)]) + p.camera_z;
        // The next row farther (or unmatched): the face's bottom.
        flat[(v, u)] && height >= p.lowest && v + 1 < h && below_or_unknown(d[(v + 1, u)], d[(v, u)] - p.tolerance)
    });
    for k in 1..p.face_rows {
        for v in 0..h {
            for u in 0..w {
                faces[(v, u)] &= v >= k && flat[(v - k, u)] && (d[(v - k, u)] - d[(v, u)]).abs() <= p.tolerance;
            }
        }
    }
    let carried = carried_below(&out, &faces, &d, &weak, gray, p);
    Ok((out, carried))
}

#[allow(clippy::too_many_arguments)]
fn fill_run(
    out: &mut Array2<f32>,
    d: &Array2<f64>,
    near: &Array2<bool>,
    rise: &Array2<f64>,
    p: &BandParams,
    fb: f64,
    v: usize,
    a: usize,
    b: usize,
) {
    let w = d.ncols();
    if b - a < p.min_length || rise[(v, a)] <= 1e-9 {
        return;
    }
    let left = (a.saturating_sub(p.reach)..a).rev().find(|&u| near[(v, u)]);
    let right = (b..(b + p.reach).min(w)).find(|&u| near[(v, u)]);
    let Some(right) = right else { return };
    let (ul, dl) = match left {
        Some(l) => (l as f64, d[(v, l)]),
        None if (a as i64) <= p.first_column => (a as f64 - 1.0, d[(v, right)]),
        None => return,
    };
    let dr = d[(v, right)];
    let mut seen: Vec<f64> = (a..b).map(|u| d[(v, u)]).filter(|x| x.is_finite()).collect();
    if !seen.is_empty() && median(&mut seen) > dl.min(dr) - p.tolerance {
        return;
    }
    if (dl - dr).abs() > p.tolerance + p.max_spread * dl.min(dr) {
        return;
    }
    let span = (right as f64 - ul).max(1.0);
    let fills: Vec<f64> = (a..b).map(|u| dl + (dr - dl) * ((u as f64 - ul) / span)).collect();
    let above = (a..b)
        .zip(&fills)
        .all(|(u, &f)| rise[(v, u)] * (fb / f) + p.camera_z >= p.lowest);
    if above {
        for (u, f) in (a..b).zip(fills) {
            out[(v, u)] = f as f32;
        }
    }
}

/// Down each column of a filled run: only the rows above its largest shading step, and
/// nothing when taller than `max_face` metres.
fn front_face_only(out: &mut Array2<f32>, smooth: &Array2<i64>, p: &BandParams, fb: f64) {
    let (h, w) = out.dim();
    let step = p.step * p.block as f64;
    for u in 0..w {
        let mut v = 0;
        while v < h {
            if !out[(v, u)].is_finite() {
                v += 1;
                continue;
            }
            let a = v;
            while v < h && out[(v, u)].is_finite() {
                v += 1;
            }
            let mut b = v;
            if b - a < 2 {
                continue;
            }
            // The first largest step between consecutive rows of the run.
            let (mut k, mut best) = (0, -1);
            for r in a..b - 1 {
                let jump = (smooth[(r + 1, u)] - smooth[(r, u)]).abs();
                if jump > best {
                    (k, best) = (r - a, jump);
                }
            }
            if best as f64 >= step {
                for r in a + k + 1..b {
                    out[(r, u)] = f32::NAN;
                }
                b = a + k + 1;
            }
            let least = (a..b).map(|r| out[(r, u)]).fold(f32::INFINITY, f32::min);
            if (b - a) as f64 * fb / least as f64 / p.focal_px > p.max_face {
                for r in a..b {
                    out[(r, u)] = f32::NAN;
                }
            }
        }
    }
}

fn carried_below(
    out: &Array2<f32>,
    faces: &Array2<bool>,
    d: &Array2<f64>,
    weak: &Array2<bool>,
    gray: ArrayView2<'_, u8>,
    p: &BandParams,
) -> Array2<bool> {
    let (h, w) = out.dim();
    let mut carried = Array2::from_elem((h, w), false);
    for v in 0..h.saturating_sub(1) {
        for u in 0..w {
            let filled = out[(v, u)].is_finite();
            if !((filled && !out[(v + 1, u)].is_finite()) || faces[(v, u)]) {
                continue;
            }
            let near = if filled { out[(v, u)] as f64 } else { d[(v, u)] };
            let mut r = v + 1;
            while r < h
                && r - v <= p.max_rows
                && weak[(r, u)]
                && !out[(r, u)].is_finite()
                && below_or_unknown(d[(r, u)], near - p.tolerance)
            {
                if r > v + 1 && (gray[(r, u)] as f64 - gray[(r - 1, u)] as f64).abs() >= p.step {
                    break;
                }
                r += 1;
            }
            if r < h && r - v <= p.max_rows && !weak[(r, u)] {
                for c in v + 1..r {
                    carried[(c, u)] = true;
                }
            }
        }
    }
    carried
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> BandParams {
        BandParams {
            focal_px: 428.0,
            baseline: 0.07,
            cx: 159.5,
            cy: 119.5,
            rise_row: [0.0, -1.0, 0.0],
            camera_z: 0.4,
            lowest: 0.43,
            first_column: 0,
            block: 5,
            threshold: 8.0,
            reach: 4,
            min_length: 6,
            tolerance: 1.0,
            step: 8.0,
            max_rows: 12,
            max_face: 0.08,
            max_spread: 0.2,
            face_rows: 3,
        }
    }

    /// A striped wall at 7 px with a flat band in rows 40-44, columns 100-199, ends at 16 px.
    fn scene() -> (Array2<u8>, Array2<f32>, Array2<u8>) {
        let mut gray = Array2::from_shape_fn((240, 320), |(v, u)| if (u / 2 + v) % 2 == 0 { 0 } else { 200 });
        let mut d = Array2::from_elem((240, 320), 7.0f32);
        for v in 40..45 {
            for u in 100..200 {
                gray[(v, u)] = 120;
            }
            for u in 96..100 {
                d[(v, u)] = 16.0;
            }
            for u in 200..204 {
                d[(v, u)] = 16.0;
            }
            for u in (100..103).chain(197..200) {
                d[(v, u)] = f32::NAN;
            }
        }
        (gray, d, Array2::from_elem((240, 320), LABEL_OCCUPIED))
    }

    #[test]
    fn a_flat_band_between_two_near_ends_takes_their_disparity() {
        let (gray, d, labels) = scene();
        let (band, carried) = uniform_bands(gray.view(), d.view(), labels.view(), &params()).unwrap();
        for v in 40..45 {
            for u in 103..197 {
                assert!((band[(v, u)] - 16.0).abs() < 1e-5, "({v}, {u}): {}", band[(v, u)]);
            }
        }
        assert!(band[(39, 150)].is_nan() && band[(45, 150)].is_nan());
        assert!(!carried.iter().any(|&c| c));
    }

    #[test]
    fn bad_parameters_and_shapes_are_errors() {
        let (gray, d, labels) = scene();
        let mut p = params();
        p.block = 4;
        assert!(uniform_bands(gray.view(), d.view(), labels.view(), &p).is_err());
        let mut p = params();
        p.focal_px = f64::NAN;
        assert!(uniform_bands(gray.view(), d.view(), labels.view(), &p).is_err());
        let small = Array2::<u8>::zeros((2, 2));
        assert!(uniform_bands(small.view(), d.view(), labels.view(), &params()).is_err());
    }

    #[test]
    fn tiny_images_do_not_panic() {
        for (h, w) in [(1, 1), (1, 5), (3, 1), (2, 9)] {
            let gray = Array2::<u8>::zeros((h, w));
            let d = Array2::from_elem((h, w), 5.0f32);
            let labels = Array2::from_elem((h, w), LABEL_OCCUPIED);
            let mut p = params();
            p.min_length = 1;
            p.first_column = 10;
            assert!(uniform_bands(gray.view(), d.view(), labels.view(), &p).is_ok());
        }
    }
}
