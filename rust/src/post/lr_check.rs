//! Left-right consistency check of a disparity map (pixels, NaN invalid).
//!
//! A left pixel (x, y) with disparity d matches the right pixel (x - round(d), y), rounding
//! half away from zero. It is kept when that pixel is inside the image and the right view's
//! disparity there is within `tolerance` of d, or is NaN (nothing to check against: e.g. the
//! right view's border strip that a block matcher cannot search); otherwise it becomes NaN.

use crate::error::{same_shape, Result, StereoError};
use crate::parallel::{for_each_stripe, STRIPE_ROWS};
use ndarray::{Array2, ArrayView2};

pub fn left_right_check(left: ArrayView2<f32>, right: ArrayView2<f32>, tolerance: f32) -> Result<Array2<f32>> {
    same_shape("left_disparity", left.dim(), "right_disparity", right.dim())?;
    crate::budget::reserve(crate::budget::image_bytes(left.dim(), 12), "the checked disparity")?;
    if tolerance.is_nan() || tolerance < 0.0 {
        return Err(StereoError::InvalidParameter {
            name: "tolerance",
            value: tolerance.to_string(),
            expected: "a number of pixels >= 0",
        });
    }
    let (h, w) = left.dim();
    let (l, r) = (left.as_standard_layout(), right.as_standard_layout());
    let (l, r) = (l.as_slice().unwrap_or(&[]), r.as_slice().unwrap_or(&[]));
    let mut out = Array2::<f32>::from_elem((h, w), f32::NAN);
    let dst = out.as_slice_mut().expect("a new array is contiguous");
    // Rows are independent: any split gives the same numbers.
    for_each_stripe(dst, w, STRIPE_ROWS * 4, |y0, stripe| {
        for (k, row) in stripe.chunks_mut(w).enumerate() {
            let y = y0 + k;
            let (lrow, rrow) = (&l[y * w..(y + 1) * w], &r[y * w..(y + 1) * w]);
            for (x, (o, &d)) in row.iter_mut().zip(lrow).enumerate() {
                if !d.is_finite() {
                    continue;
                }
                let xr = x as f64 - (d as f64).round();
                if xr < 0.0 || xr >= w as f64 {
                    continue;
                }
                let other = rrow[xr as usize];
                if other.is_nan() || (d - other).abs() <= tolerance {
                    *o = d;
                }
            }
        }
    });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn keeps_consistent_and_unverifiable_pixels() {
        let left = array![[f32::NAN, 1.0, 1.0, 2.0, 5.0]];
        let right = array![[1.0, 1.0, f32::NAN, 4.0, 1.0]];
        // x=1 -> xr=0 (1 vs 1 ok); x=2 -> xr=1 (ok); x=3 -> xr=1 (2 vs 1: off by 1 > 0.5);
        // x=4 -> xr=-1 (outside).
        let out = left_right_check(left.view(), right.view(), 0.5).unwrap();
        assert!(out[[0, 0]].is_nan() && out[[0, 1]] == 1.0 && out[[0, 2]] == 1.0);
        assert!(out[[0, 3]].is_nan() && out[[0, 4]].is_nan());
        assert!(left_right_check(left.view(), right.view(), -1.0).is_err());
        let short = array![[1.0f32]];
        assert!(left_right_check(left.view(), short.view(), 1.0).is_err());
    }
}
