//! Left-right consistency and hole filling (Hirschmüller 2008, §2.6 and §3.3-style filling).
//!
//! A pixel whose winner d disagrees with the right view's winner at x - d by more than the
//! tolerance is invalid: an occlusion where the right pixel belongs to a nearer surface
//! (its disparity is larger), a mismatch otherwise. Occlusions take the background value,
//! the smaller of the nearest valid disparities to the left and right on the same row;
//! mismatches take the median of the nearest valid disparities in the 8 directions. Where the
//! nearest valid disparity to the right would put the pixel outside the right image, the
//! pixel is occluded by the image border and that disparity continues the surface instead. Only
//! pixels valid after the check are used as sources. Disparities in pixels, NaN = no value.

// The row kernels take their rows and scratch as separate slices (so the borrows stay
// disjoint) and their parameters by value; the SIMD dispatch macro repeats the signature.
#![allow(clippy::too_many_arguments)]

/// Pixel states after the consistency check.
pub const VALID: u8 = 0;
pub const OCCLUDED: u8 = 1;
pub const MISMATCH: u8 = 2;
/// No disparity reaches inside the right image: no value can be given.
pub const NO_VALUE: u8 = 3;

/// How far (pixels) a mismatch looks for valid neighbours along each of the 8 directions.
pub const MEDIAN_REACH: usize = 48;

/// States of one row: `best` and `right` are winner indices (negative = none), `tolerance`
/// in disparity indices, `nd` the number of indices. A winner at the largest index that
/// reaches inside the right image, where that is not the end of the range, is an occlusion
/// by the image border: the true match may lie outside the right image.
pub fn check_row(best: &[i16], right: &[i16], nd: usize, min_disparity: i32, tolerance: i32, state: &mut [u8]) {
    let w = best.len();
    for (x, st) in state.iter_mut().enumerate() {
        let b = best[x];
        let (_, hi) = super::winner::reachable(x, w, nd, min_disparity);
        *st = if b < 0 {
            NO_VALUE
        } else if hi < nd && b as usize + 1 == hi {
            OCCLUDED
        } else {
            let xr = x as i64 - min_disparity as i64 - b as i64;
            if xr < 0 || xr >= w as i64 || right[xr as usize] < 0 {
                NO_VALUE
            } else {
                let r = right[xr as usize] as i32;
                if (r - b as i32).abs() <= tolerance {
                    VALID
                } else if r > b as i32 {
                    OCCLUDED
                } else {
                    MISMATCH
                }
            }
        };
    }
}

/// Fills row y of `out` (w) from `disp` (h x w, pixels; read where `state` is VALID).
/// Returns nothing; `filled[x]` is set where a value was filled in.
pub fn fill_row(
    disp: &[f32],
    state: &[u8],
    h: usize,
    w: usize,
    y: usize,
    min_disparity: i32,
    out: &mut [f32],
    filled: &mut [bool],
) {
    let row = &disp[y * w..(y + 1) * w];
    let st = &state[y * w..(y + 1) * w];
    // Nearest valid to the left of each pixel, then to the right.
    let mut left_near = vec![f32::NAN; w];
    let mut last = f32::NAN;
    for x in 0..w {
        left_near[x] = last;
        if st[x] == VALID {
            last = row[x];
        }
    }
    last = f32::NAN;
    for x in (0..w).rev() {
        let right_near = last;
        if st[x] == VALID {
            last = row[x];
        }
        filled[x] = false;
        out[x] = match st[x] {
            VALID => row[x],
            NO_VALUE => f32::NAN,
            s => {
                let border = right_near > (x as i64 - min_disparity as i64) as f32;
                let v = if border {
                    right_near
                } else if s == OCCLUDED {
                    background(left_near[x], right_near)
                } else {
                    median8(disp, state, h, w, x, y)
                };
                let v = if v.is_nan() {
                    background(left_near[x], right_near)
                } else {
                    v
                };
                filled[x] = !v.is_nan();
                v
            }
        };
    }
}

fn background(a: f32, b: f32) -> f32 {
    match (a.is_nan(), b.is_nan()) {
        (true, true) => f32::NAN,
        (true, false) => b,
        (false, true) => a,
        (false, false) => a.min(b),
    }
}

fn median8(disp: &[f32], state: &[u8], h: usize, w: usize, x: usize, y: usize) -> f32 {
    const DIRS: [(isize, isize); 8] = [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (-1, 1), (1, 1)];
    let mut found = [0f32; 8];
    let mut n = 0;
    for (dx, dy) in DIRS {
        let (mut xx, mut yy) = (x as isize, y as isize);
        for _ in 0..MEDIAN_REACH {
            xx += dx;
            yy += dy;
            if xx < 0 || yy < 0 || xx >= w as isize || yy >= h as isize {
                break;
            }
            let i = yy as usize * w + xx as usize;
            if state[i] == VALID {
                found[n] = disp[i];
                n += 1;
                break;
            }
        }
    }
    if n == 0 {
        return f32::NAN;
    }
    let f = &mut found[..n];
    f.sort_by(f32::total_cmp);
    // The lower middle for an even count: a value that exists, not a blend across an edge.
    f[(n - 1) / 2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn occlusion_takes_the_background_side() {
        let disp = [1.0f32, 1.0, 0.0, 0.0, 2.0, 2.0];
        let state = [VALID, VALID, OCCLUDED, OCCLUDED, VALID, VALID];
        let mut out = [0f32; 6];
        let mut filled = [false; 6];
        fill_row(&disp, &state, 1, 6, 0, 0, &mut out, &mut filled);
        assert_eq!(out, [1.0, 1.0, 1.0, 1.0, 2.0, 2.0]);
        assert_eq!(filled, [false, false, true, true, false, false]);
    }
}
