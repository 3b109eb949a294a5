//! Disparity to depth and to 3-D points.
//!
//! `disparity_to_depth`: Z = f * B / (d + doffs) in the unit of B (metres by convention), with
//! d in pixels (a raw value divided by `scale`, e.g. 16 for cv2's fixed-point maps) and doffs
//! the x-difference of the principal points (Middlebury 2014's `doffs`, 0 for rigs rectified
//! with CALIB_ZERO_DISPARITY), computed in float32 as (f B scale) / (raw + doffs scale):
//! within about 1 ulp of the exact quotient when doffs = 0. Any d that is not > 0 (zero,
//! negative, NaN: how matchers mark invalid pixels), or with d + doffs not > 0, gives the
//! caller's `invalid` value.
//!
//! `reproject_to_3d`: cv2.reprojectImageTo3D's arithmetic (OpenCV 5): the disparity is
//! converted to float32, [X Y Z W] = Q [x y d 1] in double precision, X, Y, Z are rounded to
//! float32 and then multiplied by 1/W (double) and rounded again. With `handle_missing`, pixels whose disparity equals the map's minimum
//! (within FLT_EPSILON) get Z = 10000, cv2's "big Z".

use crate::error::{Result, StereoError};
use crate::parallel::{for_each_stripe, STRIPE_ROWS};
use ndarray::{Array2, Array3, ArrayView2};

/// A disparity sample type: how it turns into cv2's float disparity.
pub trait DisparitySample: Copy + Send + Sync {
    /// The value as cv2 converts it to a float32 disparity map.
    fn to_f32(self) -> f32;
    /// The value in double precision, exactly, for the depth formula.
    fn to_f64(self) -> f64;
}

impl DisparitySample for f32 {
    fn to_f32(self) -> f32 {
        self
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
}
impl DisparitySample for i16 {
    fn to_f32(self) -> f32 {
        self as f32
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
}
impl DisparitySample for u8 {
    fn to_f32(self) -> f32 {
        self as f32
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
}
impl DisparitySample for i32 {
    fn to_f32(self) -> f32 {
        self as f32
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
}

fn positive_finite(name: &'static str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(StereoError::InvalidParameter {
            name,
            value: v.to_string(),
            expected: "a finite number > 0",
        })
    }
}

/// Z = (f B scale) / (raw + doffs scale) in float32: one rounding of the constant and one of
/// the division (plus one of the sum when doffs != 0; adding 0.0 is exact), so within about
/// 1 ulp of the exact depth (float32 division runs 8 lanes at a time, twice the lanes and
/// half the latency of float64).
#[inline(always)]
fn depth_rows<T: DisparitySample>(src: &[T], dst: &mut [f32], fb_scale: f32, offset: f32, invalid: f32) {
    for (o, &raw) in dst.iter_mut().zip(src) {
        let d = raw.to_f32();
        let den = d + offset;
        *o = if d > 0.0 && den > 0.0 { fb_scale / den } else { invalid };
    }
}

crate::multiversion!(fn depth_rows_simd<T: DisparitySample>(src: &[T], dst: &mut [f32], fb_scale: f32, offset: f32, invalid: f32) => depth_rows);

/// Depth Z = focal_px * baseline / (raw / scale + doffs) per pixel, float32; `invalid` where
/// d <= 0, d + doffs <= 0 or d is NaN.
pub fn disparity_to_depth<T: DisparitySample>(
    disparity: ArrayView2<T>,
    focal_px: f64,
    baseline: f64,
    scale: f64,
    invalid: f32,
    doffs: f64,
) -> Result<Array2<f32>> {
    // The depth map and a contiguous copy of the disparity.
    crate::budget::reserve(
        crate::budget::image_bytes(disparity.dim(), 4 + std::mem::size_of::<T>()),
        "the depth map",
    )?;
    positive_finite("focal_px", focal_px)?;
    positive_finite("baseline", baseline)?;
    positive_finite("scale", scale)?;
    let offset = (doffs * scale) as f32;
    if !offset.is_finite() {
        return Err(StereoError::InvalidParameter {
            name: "doffs",
            value: doffs.to_string(),
            expected: "a finite number of pixels",
        });
    }
    let fb_scale = (focal_px * baseline * scale) as f32;
    if !fb_scale.is_finite() || fb_scale <= 0.0 {
        return Err(StereoError::InvalidParameter {
            name: "focal_px",
            value: format!("{focal_px} (with baseline {baseline}, scale {scale})"),
            expected: "such that focal_px * baseline * scale is a normal float32",
        });
    }
    let (h, w) = disparity.dim();
    let mut out = Array2::<f32>::zeros((h, w));
    let src = disparity.as_standard_layout();
    let src = src.as_slice().unwrap_or(&[]);
    let dst = out.as_slice_mut().expect("a new array is contiguous");
    for_each_stripe(dst, w, STRIPE_ROWS * 4, |y0, stripe| {
        let start = y0 * w;
        depth_rows_simd(&src[start..start + stripe.len()], stripe, fb_scale, offset, invalid);
    });
    Ok(out)
}

/// Rows of points from rows of disparities, the first being image row `y0`.
#[inline(always)]
fn reproject_rows<T: DisparitySample>(
    src: &[T],
    dst: &mut [f32],
    w: usize,
    y0: usize,
    q: &[[f64; 4]; 4],
    min_disparity: f64,
) {
    // Planar scratch rows (X, Y, Z) keep the arithmetic loop vectorisable; they are
    // interleaved into the H x W x 3 output afterwards.
    let mut planes = vec![0f32; 3 * w];
    for (i, (row, srow)) in dst.chunks_exact_mut(w * 3).zip(src.chunks_exact(w)).enumerate() {
        let y = (y0 + i) as f64;
        let (px, rest) = planes.split_at_mut(w);
        let (py, pz) = rest.split_at_mut(w);
        // One homogeneous coordinate is cv2's Matx product, summed left to right from 0.0
        // (the order and the starting zero decide the last bit and the sign of zero).
        let dot = |r: &[f64; 4], x: f64, d: f64| 0.0 + r[0] * x + r[1] * y + r[2] * d + r[3];
        for (x, (((ox, oy), oz), &raw)) in px
            .iter_mut()
            .zip(py.iter_mut())
            .zip(pz.iter_mut())
            .zip(srow)
            .enumerate()
        {
            let (x, d) = (x as f64, raw.to_f32() as f64);
            // cv2 stores X, Y, Z as float first, then scales them by 1/W in double.
            let inv_w = 1.0 / dot(&q[3], x, d);
            *ox = ((dot(&q[0], x, d) as f32) as f64 * inv_w) as f32;
            *oy = ((dot(&q[1], x, d) as f32) as f64 * inv_w) as f32;
            let z = ((dot(&q[2], x, d) as f32) as f64 * inv_w) as f32;
            *oz = if (d - min_disparity).abs() <= f32::EPSILON as f64 {
                MISSING_Z as f32
            } else {
                z
            };
        }
        for (x, p) in row.chunks_exact_mut(3).enumerate() {
            p[0] = px[x];
            p[1] = py[x];
            p[2] = pz[x];
        }
    }
}

crate::multiversion!(fn reproject_rows_simd<T: DisparitySample>(src: &[T], dst: &mut [f32], w: usize, y0: usize, q: &[[f64; 4]; 4], min_disparity: f64) => reproject_rows);

/// cv2's big Z for missing values.
pub const MISSING_Z: f64 = 10000.0;

/// cv2.reprojectImageTo3D: H x W x 3 float32 points from a disparity map and a 4x4 Q.
pub fn reproject_to_3d<T: DisparitySample + PartialOrd>(
    disparity: ArrayView2<T>,
    q: &[[f64; 4]; 4],
    handle_missing: bool,
) -> Result<Array3<f32>> {
    let (h, w) = disparity.dim();
    // The (H, W, 3) points and a contiguous copy of the disparity.
    crate::budget::reserve(
        crate::budget::image_bytes((h, w), 12 + std::mem::size_of::<T>()),
        "the 3-D points",
    )?;
    let src = disparity.as_standard_layout();
    let src = src.as_slice().unwrap_or(&[]);
    // cv2 finds the minimum of the map in its own type (minMaxIdx), then compares in double.
    let min_disparity = if handle_missing {
        src.iter()
            .copied()
            .filter(|v| v.partial_cmp(v).is_some())
            .map(|v| v.to_f64())
            .fold(f64::INFINITY, f64::min)
    } else {
        f32::MAX as f64
    };
    let mut out = Array3::<f32>::zeros((h, w, 3));
    let dst = out.as_slice_mut().expect("a new array is contiguous");
    for_each_stripe(dst, w * 3, STRIPE_ROWS, |y0, stripe| {
        let rows = stripe.len() / (w * 3);
        reproject_rows_simd(&src[y0 * w..(y0 + rows) * w], stripe, w, y0, q, min_disparity);
    });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn depth_times_disparity_is_f_times_b() {
        let d = array![[1.0f32, 2.0, 0.0], [-1.0, f32::NAN, 64.0]];
        let z = disparity_to_depth(d.view(), 428.0, 0.07, 1.0, f32::INFINITY, 0.0).unwrap();
        assert_eq!(z[[0, 0]], (428.0f64 * 0.07) as f32);
        assert!((z[[0, 1]] as f64 - 428.0 * 0.07 / 2.0).abs() < 1e-6);
        assert!(z[[0, 2]].is_infinite() && z[[1, 0]].is_infinite() && z[[1, 1]].is_infinite());
        let raw = array![[16i16, 32, -16]];
        let z16 = disparity_to_depth(raw.view(), 428.0, 0.07, 16.0, -1.0, 0.0).unwrap();
        assert_eq!(z16[[0, 0]], z[[0, 0]]);
        assert_eq!(z16[[0, 2]], -1.0);
        assert!(disparity_to_depth(d.view(), 0.0, 0.07, 1.0, 0.0, 0.0).is_err());
        assert!(disparity_to_depth(d.view(), 428.0, f64::NAN, 1.0, 0.0, 0.0).is_err());
        assert!(disparity_to_depth(d.view(), 428.0, 0.07, 1.0, 0.0, f64::INFINITY).is_err());
    }

    #[test]
    fn doffs_shifts_the_disparity_of_the_depth() {
        // Middlebury 2014: Z = f B / (d + doffs); invalid stays invalid, d + doffs <= 0 too.
        let d = array![[40.0f32, 0.0, 2.0]];
        let z = disparity_to_depth(d.view(), 999.421, 193.001, 1.0, -1.0, 32.778).unwrap();
        assert!((z[[0, 0]] as f64 - 999.421 * 193.001 / 72.778).abs() < 1e-3);
        assert_eq!(z[[0, 1]], -1.0);
        let raw = array![[640i16, 16]];
        let z16 = disparity_to_depth(raw.view(), 999.421, 193.001, 16.0, -1.0, -1.5).unwrap();
        assert!((z16[[0, 0]] as f64 - 999.421 * 193.001 / 38.5).abs() < 1e-2);
        assert_eq!(z16[[0, 1]], -1.0);
    }

    #[test]
    fn reprojection_follows_q() {
        let (f, b, cx, cy) = (400.0, 0.1, 10.0, 5.0);
        let q = [
            [1.0, 0.0, 0.0, -cx],
            [0.0, 1.0, 0.0, -cy],
            [0.0, 0.0, 0.0, f],
            [0.0, 0.0, 1.0 / b, 0.0],
        ];
        let d = Array2::from_elem((4, 6), 8.0f32);
        let p = reproject_to_3d(d.view(), &q, false).unwrap();
        let z = f * b / 8.0;
        assert!((p[[2, 3, 2]] as f64 - z).abs() < 1e-5);
        assert!((p[[2, 3, 0]] as f64 - (3.0 - cx) * z / f).abs() < 1e-6);
        let missing = reproject_to_3d(d.view(), &q, true).unwrap();
        assert!(missing.iter().skip(2).step_by(3).all(|&v| v == 10000.0));
    }
}
