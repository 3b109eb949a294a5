//! The depth-noise tail a dense surface throws along its viewing rays (the uncertainty-aware
//! reading of stereo range, Matthies and Shafer, "Error modeling in stereo navigation", 1987).
//!
//! Each obstacle pixel's point (z = f B / d, ray ((u - cx) / f, (v - cy) / f, 1) times z,
//! moved into the robot frame by the first two rows of p = R c + t) has a horizontal distance
//! r; along its image column the points are counted in bins of `bin_size` metres, each bin's
//! support being its count plus its two neighbours'. A pixel is a tail when its bin's support
//! is below `ratio` times the densest support within `spread` depth errors of the bin, the
//! depth error at distance r being r^2 / (f B) times `disparity_error` (the bin centre's r).
//! Points at `max_reach` or beyond are neither examined nor counted.

use crate::error::{same_shape, Result, StereoError};
use crate::mapping::plane::LABEL_OCCUPIED;
use crate::mapping::range::decide_on_range;
use crate::parallel::{for_each_stripe, STRIPE_ROWS};
use ndarray::{Array2, ArrayView2};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TailParams {
    pub focal_px: f64,
    pub baseline: f64,
    pub cx: f64,
    pub cy: f64,
    /// The first two rows (robot x forward, y left) of the camera-to-robot rotation.
    pub rotation: [[f64; 3]; 2],
    /// The left optical centre's robot x and y, metres.
    pub translation: [f64; 2],
    pub bin_size: f64,
    pub disparity_error: f64,
    pub spread: f64,
    pub ratio: f64,
    pub max_reach: f64,
}

fn invalid(name: &'static str, value: f64, expected: &'static str) -> StereoError {
    StereoError::InvalidParameter {
        name,
        value: value.to_string(),
        expected,
    }
}

fn check(p: &TailParams) -> Result<usize> {
    let finite = p.rotation.iter().flatten().chain(&p.translation).all(|v| v.is_finite())
        && [p.focal_px, p.baseline, p.cx, p.cy].iter().all(|v| v.is_finite());
    if !finite || p.focal_px <= 0.0 || p.baseline <= 0.0 {
        return Err(StereoError::InvalidParameter {
            name: "rig",
            value: format!("{p:?}"),
            expected: "finite camera parameters, focal length and baseline > 0",
        });
    }
    if !(p.bin_size.is_finite() && p.bin_size > 0.0) {
        return Err(invalid("bin_size", p.bin_size, "a finite number of metres > 0"));
    }
    for (name, v) in [
        ("disparity_error", p.disparity_error),
        ("spread", p.spread),
        ("ratio", p.ratio),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid(name, v, "a finite number >= 0"));
        }
    }
    let bins = p.max_reach / p.bin_size;
    if !(p.max_reach.is_finite() && p.max_reach > 0.0 && bins <= 1e6) {
        return Err(invalid("max_reach", p.max_reach, "> 0 metres and at most 1e6 bins"));
    }
    // Every counted point lies below max_reach: at most this many bins per column.
    Ok(bins.ceil() as usize + 1)
}

/// The bin of the horizontal distance of the pixel with normalised ray (xn, yn, 1) and
/// disparity d, when it is counted.
#[inline]
fn bin_of(p: &TailParams, fb: f64, xn: f64, yn: f64, d: f32) -> Option<usize> {
    if !(d.is_finite() && d > 0.0) {
        return None;
    }
    let z = fb / d as f64;
    let r = &p.rotation;
    let x = z * (r[0][0] * xn + r[0][1] * yn + r[0][2]) + p.translation[0];
    let y = z * (r[1][0] * xn + r[1][1] * yn + r[1][2]) + p.translation[1];
    // NaN and infinite distances (a subnormal disparity) fail the test too.
    decide_on_range(x, y, |reach| {
        // reach >= 0: the truncating cast is the floor (without a libm call).
        (reach < p.max_reach).then(|| (reach / p.bin_size) as usize)
    })
}

/// bool (H, W): the `LABEL_OCCUPIED` pixels that are the depth-noise tail of a denser
/// surface on their image column.
pub fn depth_tail_pixels(labels: ArrayView2<u8>, disparity: ArrayView2<f32>, p: &TailParams) -> Result<Array2<bool>> {
    same_shape("labels", labels.dim(), "disparity", disparity.dim())?;
    let max_bins = check(p)?;
    let (h, w) = labels.dim();
    let fb = p.focal_px * p.baseline;
    crate::budget::reserve(crate::budget::image_bytes((h, w), 5), "the depth-tail bins")?;
    // Each pixel's bin (u32::MAX: not counted).
    const NONE: u32 = u32::MAX;
    let mut bins = vec![NONE; h * w];
    // Each column's ray component (the same for all pixels of it); the rows in parallel
    // stripes (a pixel's bin is its own: the same on any number of threads).
    let xn: Vec<f64> = (0..w).map(|u| (u as f64 - p.cx) / p.focal_px).collect();
    for_each_stripe(&mut bins, w, STRIPE_ROWS, |first, stripe| {
        for (k, out_row) in stripe.chunks_exact_mut(w).enumerate() {
            let v = first + k;
            let yn = (v as f64 - p.cy) / p.focal_px;
            let (lrow, drow) = (labels.row(v), disparity.row(v));
            for (u, ((&label, &d), o)) in lrow.iter().zip(drow.iter()).zip(out_row).enumerate() {
                if label == LABEL_OCCUPIED {
                    // b < max_bins <= 1e6 + 2: it fits.
                    if let Some(b) = bin_of(p, fb, xn[u], yn, d) {
                        *o = b.min(max_bins) as u32;
                    }
                }
            }
        }
    });
    let nb = bins.iter().filter(|&&b| b != NONE).max().map_or(0, |&b| b as usize + 1);
    if nb == 0 {
        return Ok(Array2::from_elem((h, w), false));
    }
    crate::budget::reserve(crate::budget::image_bytes((w, nb), 13), "the depth-tail bins")?;
    // Bin-major tables (bin b, column u at b * w + u): a row of pixels on one surface reads
    // and writes neighbouring entries.
    let mut counts = vec![0u32; nb * w];
    for row in bins.chunks_exact(w) {
        for (u, &b) in row.iter().enumerate() {
            if b != NONE {
                counts[b as usize * w + u] += 1;
            }
        }
    }
    // A bin's support counts its neighbours too: one surface straddling a bin boundary is
    // not a dense bin beside a sparse one.
    let mut support = counts.clone();
    for b in 0..nb {
        let row = &mut support[b * w..(b + 1) * w];
        if b > 0 {
            row.iter_mut()
                .zip(&counts[(b - 1) * w..b * w])
                .for_each(|(s, &c)| *s += c);
        }
        if b + 1 < nb {
            row.iter_mut()
                .zip(&counts[(b + 1) * w..(b + 2) * w])
                .for_each(|(s, &c)| *s += c);
        }
    }
    let ratio = p.ratio as f32;
    let mut tail = vec![false; nb * w];
    let mut densest = vec![0u32; w];
    for b in 0..nb {
        // The densest support within the bin's reach (its centre's depth error), per column.
        let centre = (b as f64 + 0.5) * p.bin_size;
        let r = (p.spread * p.disparity_error * (centre * centre) / fb / p.bin_size).ceil();
        // A reach past the column's ends is the window clipped there.
        let r = if r >= nb as f64 { nb } else { r.max(0.0) as usize };
        let (lo, hi) = (b.saturating_sub(r), (b + r).min(nb - 1));
        densest.copy_from_slice(&support[lo * w..(lo + 1) * w]);
        for k in lo + 1..=hi {
            densest
                .iter_mut()
                .zip(&support[k * w..(k + 1) * w])
                .for_each(|(m, &s)| *m = (*m).max(s));
        }
        // Counts below 2^24 are exact in f32; the threshold is taken in f32 and compared in
        // f64 (the same arithmetic as the numpy reference).
        let row = &support[b * w..(b + 1) * w];
        for ((t, &s), &m) in tail[b * w..(b + 1) * w].iter_mut().zip(row).zip(&densest) {
            *t = (s as f64) < (ratio * m as f32) as f64;
        }
    }
    let mut out = vec![false; h * w];
    for_each_stripe(&mut out, w, STRIPE_ROWS, |first, stripe| {
        for (k, out_row) in stripe.chunks_exact_mut(w).enumerate() {
            let row = &bins[(first + k) * w..(first + k + 1) * w];
            for (u, (o, &b)) in out_row.iter_mut().zip(row).enumerate() {
                *o = b != NONE && tail[b as usize * w + u];
            }
        }
    });
    Array2::from_shape_vec((h, w), out).map_err(|_| StereoError::TooSmall {
        name: "labels",
        shape: vec![h, w],
        expected: "a consistent shape".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> TailParams {
        // Camera looking along robot +x: camera (x right, y down, z fwd) -> robot (x fwd, y left).
        TailParams {
            focal_px: 100.0,
            baseline: 0.1,
            cx: 10.0,
            cy: 10.0,
            rotation: [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]],
            translation: [0.0, 0.0],
            bin_size: 0.05,
            disparity_error: 0.5,
            spread: 2.0,
            ratio: 0.15,
            max_reach: 20.0,
        }
    }

    #[test]
    fn a_lone_point_before_a_dense_wall_is_a_tail() {
        // A wall at 2 m (d = 5) over 20 rows of column 10, and one pixel at 1.9 m in it.
        let mut d = Array2::<f32>::from_elem((21, 21), f32::NAN);
        let mut labels = Array2::<u8>::zeros((21, 21));
        for v in 0..20 {
            d[[v, 10]] = 5.0;
            labels[[v, 10]] = LABEL_OCCUPIED;
        }
        d[[20, 10]] = 10.0 / 1.9;
        labels[[20, 10]] = LABEL_OCCUPIED;
        let out = depth_tail_pixels(labels.view(), d.view(), &params()).unwrap();
        assert!(out[[20, 10]]);
        assert_eq!(out.iter().filter(|&&t| t).count(), 1);
        // Far beyond the wall's error the same point is a surface of its own.
        d[[20, 10]] = 10.0 / 1.0;
        let out = depth_tail_pixels(labels.view(), d.view(), &params()).unwrap();
        assert!(!out.iter().any(|&t| t));
    }

    #[test]
    fn bad_parameters_are_errors() {
        let d = Array2::<f32>::from_elem((4, 4), 5.0);
        let labels = Array2::<u8>::from_elem((4, 4), LABEL_OCCUPIED);
        for bad in [
            TailParams {
                bin_size: 0.0,
                ..params()
            },
            TailParams {
                spread: f64::NAN,
                ..params()
            },
            TailParams {
                ratio: -1.0,
                ..params()
            },
            TailParams {
                max_reach: f64::INFINITY,
                ..params()
            },
            TailParams {
                max_reach: 1e9,
                ..params()
            },
            TailParams {
                focal_px: 0.0,
                ..params()
            },
        ] {
            assert!(depth_tail_pixels(labels.view(), d.view(), &bad).is_err(), "{bad:?}");
        }
        let small = Array2::<u8>::zeros((3, 4));
        assert!(depth_tail_pixels(small.view(), d.view(), &params()).is_err());
    }
}
