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
use rayon::prelude::*;
use std::borrow::Cow;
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

/// Sums over `block` columns, borders clamped, of one value per pixel of a row, into `out`
/// (a running sum: each step adds the column entering the window and takes off the one
/// leaving it).
fn row_sums_into(values: &[i64], block: usize, out: &mut [i64]) {
    let w = values.len();
    if w == 0 {
        return;
    }
    let k = (block / 2) as i64;
    let at = |j: i64| values[j.clamp(0, w as i64 - 1) as usize];
    let mut sum: i64 = (-k..=k).map(at).sum();
    out[0] = sum;
    for u in 1..w {
        let u = u as i64;
        sum += at(u + k) - at(u - k - 1);
        out[u as usize] = sum;
    }
}

#[cfg(test)]
fn row_sums(values: &[i64], block: usize) -> Vec<i64> {
    let mut out = vec![0; values.len()];
    row_sums_into(values, block, &mut out);
    out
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

/// The per-pixel fields of one image, row-major `h x w`.
struct Fields<'a> {
    w: usize,
    p: &'a BandParams,
    fb: f64,
    /// Disparity, NaN where unmatched or not positive.
    d: Vec<f64>,
    /// Obstacle pixels with a disparity: a run's possible ends.
    near: Vec<bool>,
    /// Weak texture along the row.
    weak: Vec<bool>,
    /// Block-wide row sums of the grey level.
    smooth: Vec<i64>,
}

impl Fields<'_> {
    /// The robot-z (up) component of the ray through pixel (v, u), per metre of depth.
    fn rise(&self, v: usize, u: usize) -> f64 {
        let [r0, r1, r2] = self.p.rise_row;
        let f = self.p.focal_px;
        r0 * ((u as f64 - self.p.cx) / f) + r1 * ((v as f64 - self.p.cy) / f) + r2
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
    if h == 0 || w == 0 {
        return Ok((Array2::from_elem((h, w), f32::NAN), Array2::from_elem((h, w), false)));
    }
    let g = row_major(&gray);
    let d: Vec<f64> = row_major(&disparity)
        .iter()
        .map(|&v| if v.is_finite() && v > 0.0 { v as f64 } else { f64::NAN })
        .collect();
    let near = row_major(&labels)
        .iter()
        .zip(&d)
        .map(|(&l, x)| l == LABEL_OCCUPIED && x.is_finite())
        .collect();
    let (weak, smooth) = texture(&g, w, p);
    let f = Fields {
        w,
        p,
        fb: p.focal_px * p.baseline,
        d,
        near,
        weak,
        smooth,
    };
    let mut out = vec![f32::NAN; h * w];
    out.par_chunks_mut(w).enumerate().for_each(|(v, row)| {
        let weak = &f.weak[v * w..(v + 1) * w];
        let mut u = 0;
        while u < w {
            if !weak[u] {
                u += 1;
                continue;
            }
            let a = u;
            while u < w && weak[u] {
                u += 1;
            }
            fill_run(row, &f, v, a, u);
        }
    });
    front_face_only(&mut out, &f);
    let faces = face_bottoms(&f, h);
    let carried = carried_below(&out, &faces, &f, &g, h);
    // Both buffers hold h * w values, so the shapes always fit.
    let shape_err = |_| StereoError::InvalidParameter {
        name: "disparity",
        value: format!("{h}x{w}"),
        expected: "an image of h * w pixels",
    };
    Ok((
        Array2::from_shape_vec((h, w), out).map_err(shape_err)?,
        Array2::from_shape_vec((h, w), carried).map_err(shape_err)?,
    ))
}

/// The image's pixels in row-major order: borrowed when it is C-contiguous already.
fn row_major<'a, T: Copy>(a: &'a ArrayView2<'_, T>) -> Cow<'a, [T]> {
    match a.as_slice() {
        Some(s) => Cow::Borrowed(s),
        None => Cow::Owned(a.iter().copied().collect()),
    }
}

/// Weak texture and block-wide grey sums of each row (rows in parallel).
fn texture(g: &[u8], w: usize, p: &BandParams) -> (Vec<bool>, Vec<i64>) {
    let mut weak = vec![false; g.len()];
    let mut smooth = vec![0i64; g.len()];
    let limit = p.threshold * p.block as f64;
    weak.par_chunks_mut(w)
        .zip(smooth.par_chunks_mut(w))
        .zip(g.par_chunks(w))
        .for_each_init(
            || (vec![0i64; w], vec![0i64; w]),
            |(values, sums), ((weak, smooth), row)| {
                values[0] = 0;
                values[w - 1] = 0;
                for u in 1..w.saturating_sub(1) {
                    values[u] = (row[u + 1] as i64 - row[u - 1] as i64).abs();
                }
                row_sums_into(values, p.block, sums);
                for (k, &s) in weak.iter_mut().zip(sums.iter()) {
                    *k = (s as f64) < limit;
                }
                for (x, &c) in values.iter_mut().zip(row) {
                    *x = c as i64;
                }
                row_sums_into(values, p.block, smooth);
            },
        );
    (weak, smooth)
}

/// Fills the weak run `a..b` of row `v` (`row` is the output's row) from its two ends.
fn fill_run(row: &mut [f32], f: &Fields<'_>, v: usize, a: usize, b: usize) {
    let (p, w) = (f.p, f.w);
    if b - a < p.min_length || f.rise(v, a) <= 1e-9 {
        return;
    }
    let d = &f.d[v * w..(v + 1) * w];
    let near = &f.near[v * w..(v + 1) * w];
    let left = (a.saturating_sub(p.reach)..a).rev().find(|&u| near[u]);
    let right = (b..(b + p.reach).min(w)).find(|&u| near[u]);
    let Some(right) = right else { return };
    let (ul, dl) = match left {
        Some(l) => (l as f64, d[l]),
        None if (a as i64) <= p.first_column => (a as f64 - 1.0, d[right]),
        None => return,
    };
    let dr = d[right];
    let mut seen: Vec<f64> = d[a..b].iter().copied().filter(|x| x.is_finite()).collect();
    if !seen.is_empty() && median(&mut seen) > dl.min(dr) - p.tolerance {
        return;
    }
    if (dl - dr).abs() > p.tolerance + p.max_spread * dl.min(dr) {
        return;
    }
    let span = (right as f64 - ul).max(1.0);
    let fill = |u: usize| dl + (dr - dl) * ((u as f64 - ul) / span);
    let above = (a..b).all(|u| f.rise(v, u) * (f.fb / fill(u)) + p.camera_z >= p.lowest);
    if above {
        for (u, out) in (a..b).zip(&mut row[a..b]) {
            *out = fill(u) as f32;
        }
    }
}

/// Down each column of a filled run: only the rows above its largest shading step, and
/// nothing when taller than `max_face` metres.
fn front_face_only(out: &mut [f32], f: &Fields<'_>) {
    let (p, w) = (f.p, f.w);
    let h = out.len() / w;
    let step = p.step * p.block as f64;
    let at = |v: usize, u: usize| v * w + u;
    for u in 0..w {
        let mut v = 0;
        while v < h {
            if !out[at(v, u)].is_finite() {
                v += 1;
                continue;
            }
            let a = v;
            while v < h && out[at(v, u)].is_finite() {
                v += 1;
            }
            let mut b = v;
            if b - a < 2 {
                continue;
            }
            // The first largest step between consecutive rows of the run.
            let (mut k, mut best) = (0, -1);
            for r in a..b - 1 {
                let jump = (f.smooth[at(r + 1, u)] - f.smooth[at(r, u)]).abs();
                if jump > best {
                    (k, best) = (r - a, jump);
                }
            }
            if best as f64 >= step {
                for r in a + k + 1..b {
                    out[at(r, u)] = f32::NAN;
                }
                b = a + k + 1;
            }
            let least = (a..b).map(|r| out[at(r, u)]).fold(f32::INFINITY, f32::min);
            if (b - a) as f64 * f.fb / least as f64 / p.focal_px > p.max_face {
                for r in a..b {
                    out[at(r, u)] = f32::NAN;
                }
            }
        }
    }
}

/// The bottoms of flat measured faces above `lowest`: `face_rows` rows at one disparity
/// (within `tolerance`), the next row farther or unmatched.
fn face_bottoms(f: &Fields<'_>, h: usize) -> Vec<bool> {
    let (p, w, d) = (f.p, f.w, &f.d);
    let flat = |i: usize| f.near[i] && f.weak[i];
    let mut faces = vec![false; h * w];
    faces.par_chunks_mut(w).enumerate().for_each(|(v, row)| {
        for (u, face) in row.iter_mut().enumerate() {
            let i = v * w + u;
            if !flat(i) {
                continue;
            }
            let height = f.rise(v, u) * (f.fb / d[i]) + p.camera_z;
            *face = height >= p.lowest
                && v + 1 < h
                && below_or_unknown(d[i + w], d[i] - p.tolerance)
                && (1..p.face_rows).all(|k| v >= k && flat(i - k * w) && (d[i - k * w] - d[i]).abs() <= p.tolerance);
        }
    });
    faces
}

fn carried_below(out: &[f32], faces: &[bool], f: &Fields<'_>, gray: &[u8], h: usize) -> Vec<bool> {
    let (p, w, d, weak) = (f.p, f.w, &f.d, &f.weak);
    let at = |v: usize, u: usize| v * w + u;
    let mut carried = vec![false; h * w];
    for v in 0..h.saturating_sub(1) {
        for u in 0..w {
            let filled = out[at(v, u)].is_finite();
            if !((filled && !out[at(v + 1, u)].is_finite()) || faces[at(v, u)]) {
                continue;
            }
            let near = if filled { out[at(v, u)] as f64 } else { d[at(v, u)] };
            let mut r = v + 1;
            while r < h
                && r - v <= p.max_rows
                && weak[at(r, u)]
                && !out[at(r, u)].is_finite()
                && below_or_unknown(d[at(r, u)], near - p.tolerance)
            {
                if r > v + 1 && (gray[at(r, u)] as f64 - gray[at(r - 1, u)] as f64).abs() >= p.step {
                    break;
                }
                r += 1;
            }
            if r < h && r - v <= p.max_rows && !weak[at(r, u)] {
                for c in v + 1..r {
                    carried[at(c, u)] = true;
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
    fn row_sums_equal_the_clamped_window_sums() {
        let values: Vec<i64> = (0..11).map(|i| (i * 37 % 13) as i64 - 4).collect();
        for w in [1, 2, 5, 11] {
            for block in [1, 3, 5, 9, 25] {
                let row = &values[..w];
                let k = (block / 2) as i64;
                let naive: Vec<i64> = (0..w as i64)
                    .map(|u| (u - k..=u + k).map(|j| row[j.clamp(0, w as i64 - 1) as usize]).sum())
                    .collect();
                assert_eq!(row_sums(row, block), naive, "w {w} block {block}");
            }
        }
        assert!(row_sums(&[], 5).is_empty());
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
