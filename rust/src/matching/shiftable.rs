//! Shiftable-window SAD matching of chosen pixels (Bobick and Intille, "Large occlusion
//! stereo"; Fusiello, Roberto and Trucco, "Efficient stereo with multiple windows", the SMW
//! method).
//!
//! A window centred on a pixel at a depth discontinuity holds both surfaces, and on a nearly
//! uniform face the background's texture decides its match. Here each disparity's cost is
//! the least SAD over nine `b x b` windows that all contain the pixel: centred on it, and
//! shifted by `b / 2` so the pixel sits at each corner and the middle of each side. One of
//! them usually lies on the pixel's own side of the discontinuity.
//!
//! Left reference: left pixel (y, x) matches right pixel (y, x - d). Only windows wholly
//! inside both images count; costs are integer sums, so the result does not depend on the
//! thread count or on the order of evaluation.

use crate::error::{Result, StereoError};
use ndarray::{Array1, ArrayView1, ArrayView2};
use rayon::prelude::*;

/// Largest disparity range searched per pixel (hi - lo + 1).
pub const MAX_RANGE: i64 = 1024;

/// The shiftable-window disparity of each requested pixel.
pub struct ShiftableMatch {
    /// Sub-pixel disparity (parabola through the best cost and its neighbours), pixels;
    /// NaN where no window fits for any disparity of the range.
    pub disparity: Array1<f32>,
    /// The best cost: mean absolute difference over the winning window, grey levels; NaN
    /// where the disparity is NaN.
    pub cost: Array1<f32>,
}

/// The least SAD over the nine shifted windows for one pixel and disparity, or `None` when
/// none of them fits in both images. `local` is scratch of (4r + 2)^2 u32 (an integral image
/// of the absolute differences around the pixel).
fn best_window(
    left: ArrayView2<u8>,
    right: ArrayView2<u8>,
    y: i64,
    x: i64,
    d: i64,
    r: i64,
    local: &mut [u32],
) -> Option<u32> {
    let (h, w) = (left.nrows() as i64, left.ncols() as i64);
    let s = 4 * r + 1; // the region all nine windows cover
    let stride = (s + 1) as usize;
    // Integral image over rows y-2r..=y+2r, cols x-2r..=x+2r; outside either image adds 0
    // (no window that counts reaches there).
    for (i, yy) in (y - 2 * r..=y + 2 * r).enumerate() {
        let mut run = 0u32;
        for (j, xx) in (x - 2 * r..=x + 2 * r).enumerate() {
            if (0..h).contains(&yy) && (0..w).contains(&xx) && xx - d >= 0 && xx - d < w {
                let (a, b) = (
                    left[[yy as usize, xx as usize]],
                    right[[yy as usize, (xx - d) as usize]],
                );
                run += a.abs_diff(b) as u32;
            }
            local[(i + 1) * stride + j + 1] = local[i * stride + j + 1] + run;
        }
    }
    let mut best: Option<u32> = None;
    for oy in [-r, 0, r] {
        for ox in [-r, 0, r] {
            let (cy, cx) = (y + oy, x + ox);
            let fits = cy - r >= 0 && cy + r < h && cx - r - d >= 0 && cx + r < w;
            if !fits {
                continue;
            }
            // Window rows/cols in region coordinates: [i0, i1) x [j0, j1).
            let (i0, j0) = ((oy + r) as usize, (ox + r) as usize);
            let (i1, j1) = (i0 + (2 * r + 1) as usize, j0 + (2 * r + 1) as usize);
            let sum =
                local[i1 * stride + j1] + local[i0 * stride + j0] - local[i0 * stride + j1] - local[i1 * stride + j0];
            best = Some(best.map_or(sum, |b| b.min(sum)));
        }
    }
    best
}

/// The three overlapping band sums [0, 2r], [r, 3r], [2r, 4r] of 4r + 1 values, from the
/// five segments they are made of.
#[inline(always)]
fn bands(v: &[u32], r: usize) -> [u32; 3] {
    let seg = |a: usize, b: usize| -> u32 { v[a..b].iter().sum() };
    let (sa, sb, sc, sd, se) = (
        seg(0, r),
        seg(r, 2 * r),
        v[2 * r],
        seg(2 * r + 1, 3 * r + 1),
        seg(3 * r + 1, 4 * r + 1),
    );
    [sa + sb + sc, sb + sc + sd, sc + sd + se]
}

/// [`best_window`] where the whole region lies inside both images (the caller checks):
/// row slices, no bounds tests per pixel. `scratch` holds at least 4 (4r + 1) u32.
#[allow(clippy::too_many_arguments)]
fn best_window_inside(
    left: &[u8],
    right: &[u8],
    w: usize,
    y: usize,
    x: usize,
    d: usize,
    r: usize,
    scratch: &mut [u32],
) -> u32 {
    let s = 4 * r + 1;
    let (diff, rest) = scratch.split_at_mut(s);
    let (cols, _) = rest.split_at_mut(3 * s);
    for i in 0..s {
        let at = (y + i - 2 * r) * w + x - 2 * r;
        let (a, c) = (&left[at..at + s], &right[at - d..at - d + s]);
        for ((o, &p), &q) in diff.iter_mut().zip(a).zip(c) {
            *o = p.abs_diff(q) as u32;
        }
        // The row's sums over the three column bands, stored column band by column band.
        let band = bands(diff, r);
        for k in 0..3 {
            cols[k * s + i] = band[k];
        }
    }
    let mut best = u32::MAX;
    for k in 0..3 {
        for v in bands(&cols[k * s..(k + 1) * s], r) {
            best = best.min(v);
        }
    }
    best
}

/// One pixel: the winning disparity of [lo, hi] (the smallest among equal costs) and its cost.
fn match_pixel(
    left: ArrayView2<u8>,
    right: ArrayView2<u8>,
    flat: Option<(&[u8], &[u8])>,
    p: (i64, i64),
    lo: i64,
    hi: i64,
    r: i64,
) -> (f32, f32) {
    let (y, x) = p;
    let (h, w) = (left.nrows() as i64, left.ncols() as i64);
    let stride = (4 * r + 2) as usize;
    let mut local = vec![0u32; stride * stride];
    let costs: Vec<Option<u32>> = (lo..=hi)
        .map(|d| {
            let inside = y - 2 * r >= 0 && y + 2 * r < h && x - 2 * r - d >= 0 && x + 2 * r < w;
            match flat {
                // Every window fits: the same sums from row slices.
                Some((a, b)) if inside => {
                    let (wu, yu, xu, du, ru) = (w as usize, y as usize, x as usize, d as usize, r as usize);
                    Some(best_window_inside(a, b, wu, yu, xu, du, ru, &mut local))
                }
                _ => best_window(left, right, y, x, d, r, &mut local),
            }
        })
        .collect();
    let mut win: Option<(usize, u32)> = None;
    for (k, c) in costs.iter().enumerate() {
        if let Some(c) = *c {
            if win.is_none_or(|(_, b)| c < b) {
                win = Some((k, c));
            }
        }
    }
    let Some((k, c)) = win else {
        return (f32::NAN, f32::NAN);
    };
    let area = ((2 * r + 1) * (2 * r + 1)) as f64;
    let mut delta = 0.0f64;
    if k > 0 && k + 1 < costs.len() {
        if let (Some(a), Some(b)) = (costs[k - 1], costs[k + 1]) {
            let (a, c0, b) = (a as f64, c as f64, b as f64);
            let denom = a - 2.0 * c0 + b;
            if denom > 0.0 {
                delta = ((a - b) / (2.0 * denom)).clamp(-0.5, 0.5);
            }
        }
    }
    ((lo as f64 + k as f64 + delta) as f32, (c as f64 / area) as f32)
}

fn invalid(name: &'static str, value: String, expected: &'static str) -> StereoError {
    StereoError::InvalidParameter { name, value, expected }
}

/// Shiftable-window SAD disparities of the pixels (`ys[i]`, `xs[i]`) of the left view, each
/// searched over the integer disparities `lo[i]..=hi[i]`.
///
/// # Errors
/// `ShapeMismatch` when the images or the four pixel arrays differ in shape;
/// `InvalidParameter` for an even or zero `block_size`, a pixel outside the image, or a range
/// with `lo < 0`, `lo > hi`, `hi` not below the image width or more than [`MAX_RANGE`]
/// disparities.
pub fn shiftable_disparity(
    left: ArrayView2<u8>,
    right: ArrayView2<u8>,
    ys: ArrayView1<i64>,
    xs: ArrayView1<i64>,
    lo: ArrayView1<i64>,
    hi: ArrayView1<i64>,
    block_size: usize,
) -> Result<ShiftableMatch> {
    if left.dim() != right.dim() {
        return Err(StereoError::ShapeMismatch {
            left_name: "left",
            left: left.shape().to_vec(),
            right_name: "right",
            right: right.shape().to_vec(),
        });
    }
    for (name, a) in [("xs", &xs), ("lo", &lo), ("hi", &hi)] {
        if a.len() != ys.len() {
            return Err(StereoError::ShapeMismatch {
                left_name: "ys",
                left: vec![ys.len()],
                right_name: name,
                right: vec![a.len()],
            });
        }
    }
    if block_size.is_multiple_of(2) || block_size > 255 {
        return Err(invalid(
            "block_size",
            block_size.to_string(),
            "an odd number from 1 to 255",
        ));
    }
    let (h, w) = (left.nrows() as i64, left.ncols() as i64);
    for i in 0..ys.len() {
        if !(0..h).contains(&ys[i]) || !(0..w).contains(&xs[i]) {
            return Err(invalid(
                "ys, xs",
                format!("({}, {}) for an image of {h} x {w}", ys[i], xs[i]),
                "pixel coordinates inside the image",
            ));
        }
        // hi < w: no window fits a larger disparity, and the column arithmetic stays small.
        if lo[i] < 0 || lo[i] > hi[i] || hi[i] >= w || hi[i] - lo[i] >= MAX_RANGE {
            return Err(invalid(
                "lo, hi",
                format!("{}..={} for an image {w} wide", lo[i], hi[i]),
                "0 <= lo <= hi < the image width, at most 1024 disparities per pixel",
            ));
        }
    }
    let r = (block_size / 2) as i64;
    let flat = left.as_slice().zip(right.as_slice());
    let out: Vec<(f32, f32)> = (0..ys.len())
        .into_par_iter()
        .map(|i| match_pixel(left, right, flat, (ys[i], xs[i]), lo[i], hi[i], r))
        .collect();
    Ok(ShiftableMatch {
        disparity: out.iter().map(|p| p.0).collect(),
        cost: out.iter().map(|p| p.1).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{arr1, Array2};

    fn textured(h: usize, w: usize, seed: u32) -> Array2<u8> {
        Array2::from_shape_fn((h, w), |(y, x)| {
            let v = (x as u32).wrapping_mul(2654435761) ^ (y as u32).wrapping_mul(40503) ^ seed;
            (v.wrapping_mul(2246822519) >> 24) as u8
        })
    }

    #[test]
    fn a_shifted_image_gives_its_shift() {
        let right = textured(20, 40, 7);
        let left = Array2::from_shape_fn((20, 40), |(y, x)| right[[y, x.saturating_sub(5)]]);
        let m = shiftable_disparity(
            left.view(),
            right.view(),
            arr1(&[10]).view(),
            arr1(&[20]).view(),
            arr1(&[0]).view(),
            arr1(&[10]).view(),
            5,
        )
        .unwrap();
        assert_eq!(m.disparity[0].round(), 5.0); // a parabola's vertex, within half a pixel
        assert_eq!(m.cost[0], 0.0);
    }

    #[test]
    fn the_window_on_the_pixels_side_wins_at_a_corner() {
        // A textured rectangle at disparity 6 before a textured background at disparity 2:
        // a window centred on the rectangle's top-right corner holds mostly background and
        // reads 2; the window shifted down-left lies on the rectangle and reads 6.
        let (h, w) = (24, 48);
        let (ftex, btex) = (textured(h, w + 8, 3), textured(h, w + 8, 11));
        let fg = |y: usize, x: usize| (6..18).contains(&y) && (14..30).contains(&x);
        let left = Array2::from_shape_fn((h, w), |(y, x)| if fg(y, x) { ftex[[y, x]] } else { btex[[y, x]] });
        let right = Array2::from_shape_fn((h, w), |(y, x)| {
            if fg(y, x + 6) {
                ftex[[y, x + 6]]
            } else {
                btex[[y, x + 2]]
            }
        });
        let one = |y: i64, x: i64| {
            let (ys, xs, lo, hi) = (arr1(&[y]), arr1(&[x]), arr1(&[0]), arr1(&[10]));
            shiftable_disparity(left.view(), right.view(), ys.view(), xs.view(), lo.view(), hi.view(), 5).unwrap()
        };
        assert_eq!(one(6, 29).disparity[0].round(), 6.0);
        assert_eq!(one(6, 29).cost[0], 0.0);
        assert_eq!(one(3, 40).disparity[0].round(), 2.0);
    }

    #[test]
    fn no_fitting_window_is_nan_and_bad_input_is_an_error() {
        let img = textured(10, 10, 1);
        let m = shiftable_disparity(
            img.view(),
            img.view(),
            arr1(&[5]).view(),
            arr1(&[1]).view(),
            arr1(&[9]).view(),
            arr1(&[9]).view(),
            3,
        )
        .unwrap();
        assert!(m.disparity[0].is_nan() && m.cost[0].is_nan());
        let bad = |ys: i64, lo: i64, hi: i64, b: usize| {
            shiftable_disparity(
                img.view(),
                img.view(),
                arr1(&[ys]).view(),
                arr1(&[1]).view(),
                arr1(&[lo]).view(),
                arr1(&[hi]).view(),
                b,
            )
            .is_err()
        };
        assert!(bad(10, 0, 1, 3) && bad(0, -1, 1, 3) && bad(0, 2, 1, 3) && bad(0, 0, 1, 4) && bad(0, 0, 2000, 3));
        let short = shiftable_disparity(
            img.view(),
            img.view(),
            arr1(&[1, 2]).view(),
            arr1(&[1]).view(),
            arr1(&[0]).view(),
            arr1(&[0]).view(),
            3,
        );
        assert!(short.is_err());
    }
}
