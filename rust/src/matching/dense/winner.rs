//! Winner-takes-all on the aggregated cost S, with a parabola through the winner and its
//! neighbours for the sub-pixel position, the peak ratio for confidence, and the right view's
//! winner read from the same S (Hirschmüller 2008, §2.6: D_r(x - d) = argmin_d S(x, d)).
//!
//! Disparity index d stands for disparity `min_disparity + d` pixels. Only indices whose right
//! pixel x - min_disparity - d is inside the image count; a pixel with none gets `NONE`.

/// Marks a pixel without any reachable disparity.
pub const NONE: i16 = -1;

/// The left winner of one pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Winner {
    /// Winning disparity index, or NONE.
    pub best: i16,
    /// Sub-pixel disparity index (best + parabola offset in (-0.5, 0.5]); NaN with NONE.
    pub subpixel: f32,
    /// 1 - S_best / S_second, S_second the least S at least 2 indices from the winner; 0 where
    /// no such index exists.
    pub ratio: f32,
}

/// Disparity indices of pixel x that reach inside a right image of width w.
#[inline(always)]
pub fn reachable(x: usize, w: usize, nd: usize, min_disparity: i32) -> (usize, usize) {
    let x = x as i64;
    let lo = (x - min_disparity as i64 - (w as i64 - 1)).clamp(0, nd as i64) as usize;
    let hi = (x - min_disparity as i64 + 1).clamp(0, nd as i64) as usize;
    (lo, hi.max(lo))
}

/// Left winners of one row (`s` is w * nd) into `out` (w), right winners into `right` (w,
/// NONE where no left pixel reaches). `keys` is w u32 of scratch.
pub fn winners_row(s: &[u16], nd: usize, min_disparity: i32, out: &mut [Winner], right: &mut [i16], keys: &mut [u32]) {
    winners_row_simd(s, nd, min_disparity, out, right, keys)
}

crate::multiversion!(fn winners_row_simd(s: &[u16], nd: usize, min_disparity: i32, out: &mut [Winner], right: &mut [i16], keys: &mut [u32]) => winners_row_body);

#[inline(always)]
fn winners_row_body(s: &[u16], nd: usize, min_disparity: i32, out: &mut [Winner], right: &mut [i16], keys: &mut [u32]) {
    let w = out.len();
    keys.iter_mut().for_each(|k| *k = u32::MAX);
    for (x, o) in out.iter_mut().enumerate() {
        let (lo, hi) = reachable(x, w, nd, min_disparity);
        let sv = &s[x * nd..(x + 1) * nd];
        *o = left_winner(sv, lo, hi);
        if hi > lo {
            // Right pixel of index d is xr = x - min_disparity - d; keys are kept in reversed
            // column order (j = w - 1 - xr) so that they are contiguous in d. A key packs S
            // above the index: the least key is the least S, ties to the smaller index.
            let j0 = (w as i64 - 1 - (x as i64 - min_disparity as i64 - lo as i64)) as usize;
            let ks = &mut keys[j0..j0 + (hi - lo)];
            for (idx, (k, &v)) in (lo as u32..).zip(ks.iter_mut().zip(&sv[lo..hi])) {
                *k = (*k).min(((v as u32) << 16) | idx);
            }
        }
    }
    for (xr, r) in right.iter_mut().enumerate() {
        let k = keys[w - 1 - xr];
        *r = if k == u32::MAX { NONE } else { (k & 0xFFFF) as i16 };
    }
}

#[inline(always)]
fn left_winner(sv: &[u16], lo: usize, hi: usize) -> Winner {
    if hi <= lo {
        return Winner {
            best: NONE,
            subpixel: f32::NAN,
            ratio: 0.0,
        };
    }
    let min_of = |v: &[u16]| v.iter().copied().fold(u16::MAX, u16::min);
    // One vector pass: a key packs S above the index, so the least key is the least S at
    // the first index that has it.
    // (A u32 counter keeps the index lanes 32 bits wide.)
    let mut key = u32::MAX;
    for (idx, &v) in (lo as u32..).zip(&sv[lo..hi]) {
        key = key.min(((v as u32) << 16) | idx);
    }
    let (s1, best) = ((key >> 16) as u16, (key & 0xFFFF) as usize);
    // The least S at least 2 indices from the winner, on either side.
    let below = if best >= lo + 2 {
        min_of(&sv[lo..best - 1])
    } else {
        u16::MAX
    };
    let above = if best + 2 < hi {
        min_of(&sv[best + 2..hi])
    } else {
        u16::MAX
    };
    let s2 = below.min(above);
    let ratio = if s2 == u16::MAX || s2 == 0 {
        0.0
    } else {
        1.0 - s1 as f32 / s2 as f32
    };
    let mut sub = best as f32;
    if best > lo && best + 1 < hi {
        let (a, b, c) = (sv[best - 1] as f32, s1 as f32, sv[best + 1] as f32);
        let denom = a + c - 2.0 * b;
        if denom > 0.0 {
            sub += (a - c) / (2.0 * denom);
        }
    }
    Winner {
        best: best as i16,
        subpixel: sub,
        ratio,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn right_winner_is_the_argmin_along_the_diagonal() {
        let (w, nd) = (12, 5);
        let s: Vec<u16> = (0..w * nd).map(|i| ((i * 7919) % 97) as u16).collect();
        for dmin in [-2, 0, 3] {
            let mut out = vec![
                Winner {
                    best: 0,
                    subpixel: 0.0,
                    ratio: 0.0
                };
                w
            ];
            let mut right = vec![0i16; w];
            let mut keys = vec![0u32; w];
            winners_row(&s, nd, dmin, &mut out, &mut right, &mut keys);
            for (xr, &got) in right.iter().enumerate() {
                let mut want: Option<(u16, usize)> = None;
                for d in 0..nd {
                    let x = xr as i32 + dmin + d as i32;
                    if (0..w as i32).contains(&x) {
                        let v = s[x as usize * nd + d];
                        if want.is_none_or(|(b, _)| v < b) {
                            want = Some((v, d));
                        }
                    }
                }
                assert_eq!(got, want.map_or(NONE, |(_, d)| d as i16), "xr {xr} dmin {dmin}");
            }
        }
    }
}
