//! The matcher of "Grid-Edge-Depth Map Building": winner-take-all SAD block matching on rectified uint8 images.
//!
//! For each left pixel (x, y) the disparity d in [min_disparity, min_disparity + num_disparities)
//! minimising SAD(x, y, d) = sum over the block of |left(x+i, y+j) - right(x+i-d, y+j)| wins;
//! ties go to the smaller d. A pixel whose window, or whose window shifted by any searched d,
//! leaves the image is invalid (NaN). Disparities are in pixels; with `subpixel` the winner is
//! refined by the vertex of the parabola through the costs at d-1, d, d+1 (when both exist).
//!
//! Costs are exact integers (column sums in u16, window sums in u32), so the answer does not
//! depend on how rows are split between threads or on the SIMD level that runs.

use crate::error::{Result, StereoError};
use crate::parallel::{for_each_stripe, stripe_rows};
use ndarray::{Array2, ArrayView2};

/// Largest block side: a column of `block_size` absolute differences must fit in u16.
pub const MAX_BLOCK_SIZE: usize = 255;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SadParams {
    pub num_disparities: usize,
    pub block_size: usize,
    pub min_disparity: i32,
    pub subpixel: bool,
}

/// The columns [x_lo, x_hi] (inclusive) where the window and every shifted window fit.
fn valid_columns(width: usize, p: &SadParams) -> Option<(usize, usize)> {
    let r = (p.block_size / 2) as i64;
    let d_min = p.min_disparity as i64;
    let d_max = d_min + p.num_disparities as i64 - 1;
    let lo = r.max(r + d_max);
    let hi = (width as i64 - 1 - r).min(width as i64 - 1 - r + d_min);
    (lo <= hi).then_some((lo as usize, hi as usize))
}

fn check(left: &ArrayView2<u8>, right: &ArrayView2<u8>, p: &SadParams) -> Result<()> {
    crate::error::same_shape("left", left.dim(), "right", right.dim())?;
    if p.num_disparities == 0 {
        return Err(StereoError::InvalidParameter {
            name: "num_disparities",
            value: p.num_disparities.to_string(),
            expected: "a positive integer",
        });
    }
    if p.block_size.is_multiple_of(2) || p.block_size > MAX_BLOCK_SIZE {
        return Err(StereoError::InvalidParameter {
            name: "block_size",
            value: p.block_size.to_string(),
            expected: "an odd integer from 1 to 255",
        });
    }
    let (h, w) = left.dim();
    if p.block_size > h || p.block_size > w {
        return Err(StereoError::TooSmall {
            name: "left",
            shape: vec![h, w],
            expected: format!("block_size {} must fit in the image", p.block_size),
        });
    }
    // i32 arithmetic on disparities must not overflow.
    if (p.min_disparity as i64 + p.num_disparities as i64).abs() > i32::MAX as i64 / 2 {
        return Err(StereoError::InvalidParameter {
            name: "min_disparity",
            value: p.min_disparity.to_string(),
            expected: "a disparity range that fits in 32 bits",
        });
    }
    Ok(())
}

/// Dense SAD disparity of `left` against `right`, float32 pixels, NaN where invalid.
pub fn sad_disparity(left: ArrayView2<u8>, right: ArrayView2<u8>, p: SadParams) -> Result<Array2<f32>> {
    check(&left, &right, &p)?;
    let (h, w) = left.dim();
    // The disparity, contiguous copies of both images and the column sums of a stripe.
    crate::budget::reserve(crate::budget::image_bytes((h, w), 4 + 2 + 8), "the disparity map")?;
    let mut out = Array2::<f32>::from_elem((h, w), f32::NAN);
    let Some(cols) = valid_columns(w, &p) else {
        return Ok(out);
    };
    let left = left.as_standard_layout();
    let right = right.as_standard_layout();
    let (l, r) = (left.as_slice().unwrap_or(&[]), right.as_slice().unwrap_or(&[]));
    let img = Images {
        left: l,
        right: r,
        width: w,
        height: h,
    };
    let rows = stripe_rows(h, p.block_size);
    let out_slice = out.as_slice_mut().expect("a new array is contiguous");
    for_each_stripe(out_slice, w, rows, |y0, stripe| {
        match_stripe_simd(&img, &p, cols, y0, stripe);
    });
    Ok(out)
}

crate::multiversion!(fn match_stripe_simd(img: &Images, p: &SadParams, cols: (usize, usize), y0: usize, out: &mut [f32]) => match_stripe);

struct Images<'a> {
    left: &'a [u8],
    right: &'a [u8],
    width: usize,
    height: usize,
}

/// Adds (sign = +1) or removes the absolute differences of image row `y` to the column sums.
/// `col[(x - x_start) * nd + k]` holds the column sum at x for disparity d_min + k; the right
/// row is read reversed so that consecutive k read consecutive bytes (the loop vectorises).
#[inline(always)]
fn accumulate_row(col: &mut [u16], lrow: &[u8], rrev: &[u8], x_start: usize, d_min: i64, nd: usize, add: bool) {
    let w = lrow.len() as i64;
    for (i, c) in col.chunks_exact_mut(nd).enumerate() {
        let x = x_start + i;
        let lv = lrow[x];
        // right(x - d_min - k) == rrev[(w - 1 - x + d_min) + k]
        let base = (w - 1 - x as i64 + d_min) as usize;
        let rr = &rrev[base..base + nd];
        if add {
            for (ck, &rv) in c.iter_mut().zip(rr) {
                *ck = ck.wrapping_add(lv.abs_diff(rv) as u16);
            }
        } else {
            for (ck, &rv) in c.iter_mut().zip(rr) {
                *ck = ck.wrapping_sub(lv.abs_diff(rv) as u16);
            }
        }
    }
}

#[inline(always)]
fn match_stripe(img: &Images, p: &SadParams, cols: (usize, usize), y0: usize, out: &mut [f32]) {
    if 255 * p.block_size * p.block_size <= u16::MAX as usize {
        match_stripe_with::<u16>(img, p, cols, y0, out)
    } else {
        match_stripe_with::<u32>(img, p, cols, y0, out)
    }
}

#[inline(always)]
fn match_stripe_with<C: Cost>(img: &Images, p: &SadParams, (x_lo, x_hi): (usize, usize), y0: usize, out: &mut [f32]) {
    let (w, h) = (img.width, img.height);
    let nd = p.num_disparities;
    let r = p.block_size / 2;
    let d_min = p.min_disparity as i64;
    let stripe_h = out.len() / w;
    // Valid rows of the whole image intersected with this stripe.
    let y_first = y0.max(r);
    let y_last = (y0 + stripe_h).min(h - r); // exclusive
    if y_first >= y_last {
        return;
    }
    let x_start = x_lo - r;
    let ncol = x_hi + r + 1 - x_start;
    let mut col = vec![0u16; ncol * nd];
    let mut rrev = vec![0u8; w];
    let mut win = vec![C::default(); nd];
    fn row(img: &[u8], w: usize, y: usize) -> &[u8] {
        &img[y * w..(y + 1) * w]
    }
    let load_rrev = |rrev: &mut Vec<u8>, y: usize| {
        rrev.copy_from_slice(row(img.right, w, y));
        rrev.reverse();
    };
    for yy in y_first - r..=y_first + r {
        load_rrev(&mut rrev, yy);
        accumulate_row(&mut col, row(img.left, w, yy), &rrev, x_start, d_min, nd, true);
    }
    for y in y_first..y_last {
        if y > y_first {
            load_rrev(&mut rrev, y - r - 1);
            accumulate_row(&mut col, row(img.left, w, y - r - 1), &rrev, x_start, d_min, nd, false);
            load_rrev(&mut rrev, y + r);
            accumulate_row(&mut col, row(img.left, w, y + r), &rrev, x_start, d_min, nd, true);
        }
        let out_row = &mut out[(y - y0) * w..(y - y0 + 1) * w];
        // Window sums at x_lo from the first block_size columns.
        win.iter_mut().for_each(|v| *v = C::default());
        for c in col.chunks_exact(nd).take(p.block_size) {
            for (wk, &ck) in win.iter_mut().zip(c) {
                *wk = wk.add(ck);
            }
        }
        for (x, o) in out_row.iter_mut().enumerate().take(x_hi + 1).skip(x_lo) {
            if x > x_lo {
                let i_in = x + r - x_start;
                let i_out = x - r - 1 - x_start;
                let (c_in, c_out) = (&col[i_in * nd..(i_in + 1) * nd], &col[i_out * nd..(i_out + 1) * nd]);
                for ((wk, &a), &b) in win.iter_mut().zip(c_in).zip(c_out) {
                    *wk = wk.add(a).sub(b);
                }
            }
            *o = winner(&win, d_min, p.subpixel);
        }
    }
}

/// A window-sum lane: u16 when 255 * block_size^2 fits (block_size <= 15), else u32.
/// Narrower lanes double the disparities handled per SIMD instruction.
trait Cost: Copy + Ord + Default + Into<u32> + Send {
    fn add(self, c: u16) -> Self;
    fn sub(self, c: u16) -> Self;
    /// Index of the first minimum.
    fn first_min(costs: &[Self]) -> usize;
}

/// First minimum by a min-reduction over (cost << 32 | index) keys: one branch-free pass that
/// vectorises (a running argmin or an early-exit search does not), ties to the smaller index.
#[inline(always)]
fn first_min_packed64(costs: &[u32]) -> usize {
    let key = costs
        .iter()
        .enumerate()
        .map(|(k, &c)| ((c as u64) << 32) | k as u64)
        .fold(u64::MAX, u64::min);
    (key & 0xffff_ffff) as usize
}

impl Cost for u16 {
    #[inline(always)]
    fn first_min(costs: &[Self]) -> usize {
        if costs.len() <= 1 << 16 {
            // 16-bit costs and indices pack into one u32 key: twice the lanes of u64.
            let key = costs
                .iter()
                .enumerate()
                .map(|(k, &c)| ((c as u32) << 16) | k as u32)
                .fold(u32::MAX, u32::min);
            (key & 0xffff) as usize
        } else {
            let best = costs.iter().copied().fold(u16::MAX, u16::min);
            costs.iter().position(|&c| c == best).unwrap_or(0)
        }
    }
    #[inline(always)]
    fn add(self, c: u16) -> Self {
        self.wrapping_add(c)
    }
    #[inline(always)]
    fn sub(self, c: u16) -> Self {
        self.wrapping_sub(c)
    }
}
impl Cost for u32 {
    #[inline(always)]
    fn first_min(costs: &[Self]) -> usize {
        if costs.len() <= 1 << 8 {
            // Window sums stay below 255 * 255^2 < 2^24 (block_size <= 255), so with up to 256
            // disparities cost and index pack into one u32 key (AVX2 has no u64 minimum).
            let key = costs
                .iter()
                .enumerate()
                .map(|(k, &c)| (c << 8) | k as u32)
                .fold(u32::MAX, u32::min);
            (key & 0xff) as usize
        } else {
            first_min_packed64(costs)
        }
    }
    #[inline(always)]
    fn add(self, c: u16) -> Self {
        self.wrapping_add(c as u32)
    }
    #[inline(always)]
    fn sub(self, c: u16) -> Self {
        self.wrapping_sub(c as u32)
    }
}

/// The winning disparity for one pixel's costs: the first minimum, optionally refined.
#[inline(always)]
fn winner<C: Cost>(cost: &[C], d_min: i64, subpixel: bool) -> f32 {
    let best = C::first_min(cost);
    let best_cost = cost[best];
    let d = (d_min + best as i64) as f64;
    if subpixel && best > 0 && best + 1 < cost.len() {
        let (c0, c1, c2) = (
            cost[best - 1].into() as f64,
            best_cost.into() as f64,
            cost[best + 1].into() as f64,
        );
        // c0 > c1 (first minimum) and c2 >= c1, so the denominator is positive.
        let denom = c0 - 2.0 * c1 + c2;
        (d + (c0 - c2) / (2.0 * denom)) as f32
    } else {
        d as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;

    /// Deterministic pseudo-random texture (xorshift), no external crates.
    fn texture(h: usize, w: usize, seed: u64) -> Array2<u8> {
        let mut s = seed.wrapping_mul(0x9E3779B97F4A7C15) | 1;
        Array2::from_shape_fn((h, w), |_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 56) as u8
        })
    }

    fn naive(left: &Array2<u8>, right: &Array2<u8>, p: &SadParams) -> Array2<f32> {
        let (h, w) = left.dim();
        let r = (p.block_size / 2) as i64;
        let mut out = Array2::from_elem((h, w), f32::NAN);
        for y in r..h as i64 - r {
            for x in 0..w as i64 {
                if x - r < 0 || x + r >= w as i64 {
                    continue;
                }
                let mut costs = Vec::new();
                let mut ok = true;
                for k in 0..p.num_disparities as i64 {
                    let d = p.min_disparity as i64 + k;
                    if x - d - r < 0 || x - d + r >= w as i64 {
                        ok = false;
                        break;
                    }
                    let mut c = 0u32;
                    for j in -r..=r {
                        for i in -r..=r {
                            let a = left[[(y + j) as usize, (x + i) as usize]];
                            let b = right[[(y + j) as usize, (x + i - d) as usize]];
                            c += a.abs_diff(b) as u32;
                        }
                    }
                    costs.push(c);
                }
                if ok {
                    out[[y as usize, x as usize]] = winner::<u32>(&costs, p.min_disparity as i64, p.subpixel);
                }
            }
        }
        out
    }

    fn same(a: &Array2<f32>, b: &Array2<f32>) -> bool {
        a.iter()
            .zip(b.iter())
            .all(|(x, y)| (x.is_nan() && y.is_nan()) || x == y)
    }

    #[test]
    fn matches_naive_sad_over_parameters() {
        for &(h, w, nd, bs, md, sub) in &[
            (20, 30, 5, 3, 0, false),
            (17, 41, 8, 5, -3, true),
            (9, 9, 1, 9, 0, false),
            (40, 23, 4, 1, 2, true),
            (33, 50, 12, 7, -6, true),
            (40, 60, 4, 17, 1, true), // u32 window sums
        ] {
            let left = texture(h, w, 1);
            let right = texture(h, w, 2);
            let p = SadParams {
                num_disparities: nd,
                block_size: bs,
                min_disparity: md,
                subpixel: sub,
            };
            let got = sad_disparity(left.view(), right.view(), p).unwrap();
            assert!(
                same(&got, &naive(&left, &right, &p)),
                "case {h}x{w} nd{nd} bs{bs} md{md}"
            );
        }
    }

    #[test]
    fn shifted_texture_gives_its_shift() {
        let (h, w, k) = (30, 80, 7usize);
        let right = texture(h, w, 3);
        let left = Array2::from_shape_fn((h, w), |(y, x)| right[[y, x.saturating_sub(k)]]);
        let p = SadParams {
            num_disparities: 16,
            block_size: 5,
            min_disparity: 0,
            subpixel: false,
        };
        let d = sad_disparity(left.view(), right.view(), p).unwrap();
        let valid: Vec<f32> = d.iter().copied().filter(|v| !v.is_nan()).collect();
        assert!(!valid.is_empty());
        assert!(valid.iter().all(|&v| v == k as f32));
    }

    #[test]
    fn the_thread_count_does_not_change_the_answer() {
        let left = texture(130, 170, 5);
        let right = texture(130, 170, 6);
        let p = SadParams {
            num_disparities: 24,
            block_size: 9,
            min_disparity: -4,
            subpixel: true,
        };
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| sad_disparity(left.view(), right.view(), p).unwrap())
        };
        let one = run(1);
        for threads in [2, 3, 8] {
            assert!(same(&one, &run(threads)), "{threads} threads");
        }
    }

    #[test]
    fn bad_parameters_are_errors_not_panics() {
        let a = texture(10, 10, 1);
        let b = texture(10, 11, 1);
        let p = SadParams {
            num_disparities: 4,
            block_size: 3,
            min_disparity: 0,
            subpixel: false,
        };
        assert!(sad_disparity(a.view(), b.view(), p).is_err());
        assert!(sad_disparity(a.view(), a.view(), SadParams { block_size: 4, ..p }).is_err());
        assert!(sad_disparity(a.view(), a.view(), SadParams { block_size: 11, ..p }).is_err());
        assert!(sad_disparity(
            a.view(),
            a.view(),
            SadParams {
                num_disparities: 0,
                ..p
            }
        )
        .is_err());
        // A search wider than the image is valid input: everything is NaN.
        let d = sad_disparity(
            a.view(),
            a.view(),
            SadParams {
                num_disparities: 40,
                ..p
            },
        )
        .unwrap();
        assert!(d.iter().all(|v| v.is_nan()));
    }
}
