//! Speckle removal on a float disparity map (pixels, NaN invalid), as the map chains run it:
//! the map is quantised to cv2's 1/16 px (clipped to +-2047 px, rounded half to even), its
//! small blobs are painted invalid by [`filter_speckles`], and it is read back in pixels. So
//! the values come out on the 1/16 px grid, as a cv2 matcher's output; one pass each way
//! instead of the half dozen array operations the same steps take in numpy.

use crate::error::Result;
use crate::post::speckle::{filter_speckles, SpeckleScratch};
use ndarray::{Array2, ArrayView2};

/// The value of an invalid pixel in the 1/16 px map (cv2's painted value).
const INVALID: i16 = i16::MIN;

#[inline]
fn quantise(d: f32) -> i16 {
    if d.is_finite() {
        // Within +-2047 * 16 = +-32752: the cast is exact and never hits INVALID. Adding and
        // taking away 1.5 * 2^23 rounds half to even in f32's default rounding (exact below
        // 2^22), as round_ties_even does, without the libm call a baseline x86-64 build makes.
        const SHIFT: f32 = 12_582_912.0;
        let q = d.clamp(-2047.0, 2047.0) * 16.0;
        ((q + SHIFT) - SHIFT) as i16
    } else {
        INVALID
    }
}

/// `disparity` with NaN over each 4-connected blob of at most `max_size` pixels whose
/// neighbours differ by at most `max_diff` sixteenths of a pixel, on the 1/16 px grid.
pub fn drop_speckles(disparity: ArrayView2<f32>, max_size: i64, max_diff: i64) -> Result<Array2<f32>> {
    crate::budget::reserve(crate::budget::image_bytes(disparity.dim(), 6), "the speckle map")?;
    let mut raw = disparity.mapv(quantise);
    filter_speckles(
        raw.view_mut(),
        INVALID,
        max_size,
        max_diff,
        &mut SpeckleScratch::default(),
    )?;
    Ok(raw.mapv(|q| if q == INVALID { f32::NAN } else { q as f32 / 16.0 }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_patch_goes_and_the_rest_is_on_the_sixteenth_grid() {
        let mut d = Array2::<f32>::from_elem((12, 12), 10.03);
        for v in 4..6 {
            for u in 4..6 {
                d[[v, u]] = 30.0;
            }
        }
        d[[0, 0]] = f32::NAN;
        d[[0, 1]] = f32::INFINITY;
        let out = drop_speckles(d.view(), 10, 16).unwrap();
        assert!(out[[4, 4]].is_nan() && out[[5, 5]].is_nan());
        assert!(out[[0, 0]].is_nan() && out[[0, 1]].is_nan());
        assert_eq!(out[[8, 8]], 160.0 / 16.0); // 10.03 * 16 = 160.48 -> 160
                                               // A large blob stays; the painted value is never a real one.
        let big = drop_speckles(d.view(), 3, 16).unwrap();
        assert_eq!(big[[4, 4]], 30.0);
        let clipped = drop_speckles(Array2::from_elem((2, 2), -5000.0f32).view(), 0, 16).unwrap();
        assert_eq!(clipped[[0, 0]], -2047.0);
    }
}
