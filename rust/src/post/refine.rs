//! Sub-pixel refinement of a disparity map by 1-D Gauss-Newton image alignment.
//!
//! Matchers that pick a whole-pixel winner and fit a parabola to its neighbours' costs pull
//! the result towards whole pixels ("pixel locking", a bias of up to a few tenths of a pixel
//! on a fronto-parallel surface). This kernel starts from each finite disparity d0 and
//! minimises E(d) = sum over the window of (left(u, v) - right(u - d, v))^2, the right row
//! linearly interpolated, by `iterations` Gauss-Newton steps:
//!
//!   e = left(u, v) - r(u - d, v),  g = slope of the interpolant at u - d (right[i+1] - right[i]),
//!   d <- d - clamp(sum(g e) / sum(g^2), -max_step, max_step).
//!
//! Window pixels outside the image, or whose u - d falls outside [0, width - 1], are left out;
//! at u - d = width - 1 the last segment's slope is used. A pixel stops early when sum(g^2)
//! is below 1e-9 (no texture), or after a step smaller than 0.001 px (converged). The result
//! keeps d0 where it moves more than `max_shift` pixels from d0 (the alignment slid to another minimum) and stays NaN where d0 is not
//! finite. Units: pixels. Sums are f64 over the window in row-major order, so the answer
//! does not depend on the thread count.

use crate::error::{Result, StereoError};
use crate::parallel::{for_each_stripe, stripe_rows};
use ndarray::{Array2, ArrayView2};

/// A step smaller than this (pixels) ends the iterations: the result no longer moves.
pub const CONVERGED: f64 = 1e-3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineParams {
    /// Window half-width and half-height, pixels (window is (2 rx + 1) x (2 ry + 1)).
    pub radius_x: usize,
    pub radius_y: usize,
    pub iterations: usize,
    /// Largest Gauss-Newton step, pixels (> 0).
    pub max_step: f64,
    /// Largest accepted distance from the starting disparity, pixels (> 0).
    pub max_shift: f64,
}

fn check(left: &ArrayView2<u8>, right: &ArrayView2<u8>, disparity: &ArrayView2<f32>, p: &RefineParams) -> Result<()> {
    crate::error::same_shape("left", left.dim(), "right", right.dim())?;
    crate::error::same_shape("left", left.dim(), "disparity", disparity.dim())?;
    for (name, v) in [("max_step", p.max_step), ("max_shift", p.max_shift)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(StereoError::InvalidParameter {
                name,
                value: v.to_string(),
                expected: "a finite number > 0",
            });
        }
    }
    for (name, v) in [("radius_x", p.radius_x), ("radius_y", p.radius_y)] {
        if v > 255 {
            return Err(StereoError::InvalidParameter {
                name,
                value: v.to_string(),
                expected: "at most 255 pixels",
            });
        }
    }
    if p.iterations > 100 {
        return Err(StereoError::InvalidParameter {
            name: "iterations",
            value: p.iterations.to_string(),
            expected: "at most 100",
        });
    }
    Ok(())
}

struct Images<'a> {
    left: &'a [u8],
    right: &'a [u8],
    width: usize,
    height: usize,
}

/// One Gauss-Newton step's sums (sum g e, sum g^2) for pixel (x, y) at disparity d.
#[inline]
fn sums(img: &Images, x: usize, y: usize, d: f64, p: &RefineParams) -> (f64, f64) {
    let (w, h) = (img.width, img.height);
    let (mut ge, mut gg) = (0.0f64, 0.0f64);
    let v0 = y.saturating_sub(p.radius_y);
    let v1 = (y + p.radius_y).min(h - 1);
    let u0 = x.saturating_sub(p.radius_x);
    let u1 = (x + p.radius_x).min(w - 1);
    let last = (w - 1) as f64;
    for v in v0..=v1 {
        let lrow = &img.left[v * w..(v + 1) * w];
        let rrow = &img.right[v * w..(v + 1) * w];
        for (u, &lv) in lrow.iter().enumerate().take(u1 + 1).skip(u0) {
            let xs = u as f64 - d;
            if !(0.0..=last).contains(&xs) || w < 2 {
                continue;
            }
            let i = (xs.floor() as usize).min(w - 2);
            let t = xs - i as f64;
            let (a, b) = (rrow[i] as f64, rrow[i + 1] as f64);
            let r = a + (b - a) * t;
            let g = b - a;
            let e = lv as f64 - r;
            ge += g * e;
            gg += g * g;
        }
    }
    (ge, gg)
}

fn refine_pixel(img: &Images, x: usize, y: usize, d0: f32, p: &RefineParams) -> f32 {
    if !d0.is_finite() {
        return d0;
    }
    let start = d0 as f64;
    let mut d = start;
    for _ in 0..p.iterations {
        let (ge, gg) = sums(img, x, y, d, p);
        if gg < 1e-9 {
            break;
        }
        let step = (ge / gg).clamp(-p.max_step, p.max_step);
        d -= step;
        if step.abs() < CONVERGED {
            break;
        }
    }
    if (d - start).abs() > p.max_shift {
        d0
    } else {
        d as f32
    }
}

/// The refined disparity (float32 pixels) of `disparity` for the rectified pair.
pub fn refine_disparity(
    left: ArrayView2<u8>,
    right: ArrayView2<u8>,
    disparity: ArrayView2<f32>,
    p: RefineParams,
) -> Result<Array2<f32>> {
    check(&left, &right, &disparity, &p)?;
    let (h, w) = left.dim();
    crate::budget::reserve(crate::budget::image_bytes((h, w), 16), "the refined disparity")?;
    let mut out = Array2::<f32>::from_elem((h, w), f32::NAN);
    if h == 0 || w == 0 {
        return Ok(out);
    }
    let left = left.as_standard_layout();
    let right = right.as_standard_layout();
    let disparity = disparity.as_standard_layout();
    let (Some(l), Some(r), Some(d)) = (left.as_slice(), right.as_slice(), disparity.as_slice()) else {
        return Err(StereoError::TooSmall {
            name: "left",
            shape: vec![h, w],
            expected: "a contiguous image".into(),
        });
    };
    let img = Images {
        left: l,
        right: r,
        width: w,
        height: h,
    };
    let Some(out_slice) = out.as_slice_mut() else {
        return Err(StereoError::TooSmall {
            name: "disparity",
            shape: vec![h, w],
            expected: "a contiguous map".into(),
        });
    };
    for_each_stripe(out_slice, w, stripe_rows(h, 1), |y0, stripe| {
        for (k, row) in stripe.chunks_mut(w).enumerate() {
            let y = y0 + k;
            for (x, o) in row.iter_mut().enumerate() {
                *o = refine_pixel(&img, x, y, d[y * w + x], &p);
            }
        }
    });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;

    fn params() -> RefineParams {
        RefineParams {
            radius_x: 3,
            radius_y: 2,
            iterations: 8,
            max_step: 0.5,
            max_shift: 1.5,
        }
    }

    /// A smooth texture sampled at x - shift: a known sub-pixel disparity.
    fn shifted(h: usize, w: usize, shift: f64) -> Array2<u8> {
        Array2::from_shape_fn((h, w), |(y, x)| {
            let xf = x as f64 - shift;
            (128.0 + 60.0 * (0.7 * xf).sin() + 40.0 * (0.31 * xf + 0.5 * y as f64).cos()).round() as u8
        })
    }

    #[test]
    fn recovers_a_sub_pixel_shift_from_a_whole_pixel_start() {
        let right = shifted(20, 60, 0.0);
        let left = shifted(20, 60, 5.3);
        let start = Array2::from_elem((20, 60), 5.0f32);
        let out = refine_disparity(left.view(), right.view(), start.view(), params()).unwrap();
        let centre = out[[10, 30]];
        assert!((centre - 5.3).abs() < 0.05, "got {centre}");
    }

    #[test]
    fn nan_stays_nan_and_flat_images_keep_the_start() {
        let flat = Array2::from_elem((8, 8), 100u8);
        let mut start = Array2::from_elem((8, 8), 2.0f32);
        start[[0, 0]] = f32::NAN;
        let out = refine_disparity(flat.view(), flat.view(), start.view(), params()).unwrap();
        assert!(out[[0, 0]].is_nan());
        assert_eq!(out[[4, 4]], 2.0);
    }

    #[test]
    fn bad_parameters_and_shapes_are_errors() {
        let a = Array2::<u8>::zeros((4, 5));
        let d = Array2::<f32>::zeros((4, 5));
        let b = Array2::<u8>::zeros((4, 6));
        assert!(refine_disparity(a.view(), b.view(), d.view(), params()).is_err());
        assert!(refine_disparity(a.view(), a.view(), Array2::<f32>::zeros((3, 5)).view(), params()).is_err());
        let mut p = params();
        p.max_step = f64::NAN;
        assert!(refine_disparity(a.view(), a.view(), d.view(), p).is_err());
        let mut p = params();
        p.radius_x = 1000;
        assert!(refine_disparity(a.view(), a.view(), d.view(), p).is_err());
    }

    #[test]
    fn tiny_and_empty_images_do_not_panic() {
        let one = Array2::<u8>::zeros((1, 1));
        let d = Array2::from_elem((1, 1), 0.5f32);
        let out = refine_disparity(one.view(), one.view(), d.view(), params()).unwrap();
        assert_eq!(out[[0, 0]], 0.5);
        let empty = Array2::<u8>::zeros((0, 3));
        let de = Array2::<f32>::zeros((0, 3));
        assert!(refine_disparity(empty.view(), empty.view(), de.view(), params())
            .unwrap()
            .is_empty());
    }

    #[test]
    fn huge_disparities_are_skipped_not_read_out_of_bounds() {
        let a = shifted(6, 10, 0.0);
        let d = Array2::from_elem((6, 10), 1e30f32);
        let out = refine_disparity(a.view(), a.view(), d.view(), params()).unwrap();
        assert_eq!(out[[3, 5]], 1e30);
        let d = Array2::from_elem((6, 10), -1e30f32);
        let out = refine_disparity(a.view(), a.view(), d.view(), params()).unwrap();
        assert_eq!(out[[3, 5]], -1e30);
    }
}
