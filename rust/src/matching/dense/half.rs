//! Matching at half resolution: the pair is halved (2 x 2 means), matched with half the
//! disparities on a quarter of the pixels, and the result is brought back to full resolution
//! by a joint (guided) upsampling in the manner of Kopf et al. (2007): each full-resolution
//! pixel takes its disparity from the 4 nearest half-resolution pixels, weighted by distance
//! and by how close their (halved) intensity is to its own, so that values do not blend
//! across image edges, where depth edges are.
//!
//! All arithmetic is integer except one division per pixel (f64, fixed order), so every build
//! and thread count gives the same numbers.

/// Intensity difference at which the range weight halves.
pub const RANGE_SIGMA: u32 = 12;

/// Largest disparity difference (full-resolution pixels) from the strongest neighbour of a
/// neighbour that joins the weighted mean: the others lie across a depth edge.
pub const SAME_SURFACE: f32 = 2.0;

/// Rows and columns of the halved image of an `h x w` one.
pub fn half_dims(h: usize, w: usize) -> (usize, usize) {
    (h.div_ceil(2), w.div_ceil(2))
}

/// The halved image: each pixel the rounded mean of a 2 x 2 block (the last row or column
/// repeated where h or w is odd).
pub fn halve(img: &[u8], h: usize, w: usize, out: &mut [u8]) {
    let (hh, wh) = half_dims(h, w);
    debug_assert!(img.len() == h * w && out.len() == hh * wh);
    for (yh, o) in out.chunks_exact_mut(wh).enumerate() {
        let (y0, y1) = (2 * yh, (2 * yh + 1).min(h - 1));
        let (a, b) = (&img[y0 * w..(y0 + 1) * w], &img[y1 * w..(y1 + 1) * w]);
        for (xh, v) in o.iter_mut().enumerate() {
            let (x0, x1) = (2 * xh, (2 * xh + 1).min(w - 1));
            let s = a[x0] as u32 + a[x1] as u32 + b[x0] as u32 + b[x1] as u32;
            *v = ((s + 2) >> 2) as u8;
        }
    }
}

/// Disparity range (min, count) of the half-resolution search for a full-resolution one:
/// every full disparity d has d / 2 inside it.
pub fn half_range(min_disparity: i32, nd: usize) -> (i32, usize) {
    let max = min_disparity as i64 + nd as i64 - 1;
    let (lo, hi) = (min_disparity.div_euclid(2) as i64, -((-max).div_euclid(2)));
    (lo as i32, (hi - lo + 1) as usize)
}

/// Range weight for an absolute intensity difference: 1024 sigma^2 / (sigma^2 + diff^2).
#[inline(always)]
fn range_weight(diff: u32) -> u32 {
    let s2 = RANGE_SIGMA * RANGE_SIGMA;
    1024 * s2 / (s2 + diff * diff)
}

/// The two half-resolution neighbours of full-resolution coordinate `x`, lower index first,
/// and their bilinear weights out of 4.
#[inline(always)]
fn neighbours(x: usize, n_half: usize) -> [(usize, u32); 2] {
    let k = x / 2;
    let last = n_half - 1;
    if x.is_multiple_of(2) {
        [(k.saturating_sub(1), 1), (k.min(last), 3)]
    } else {
        [(k.min(last), 3), ((k + 1).min(last), 1)]
    }
}

/// Half-resolution results to be upsampled, each `hh x wh` row-major.
pub struct HalfMaps<'a> {
    /// Disparity, half-resolution pixels (NaN = no value).
    pub disparity: &'a [f32],
    pub confidence: &'a [f32],
    pub filled: &'a [bool],
    /// The halved left image.
    pub guide: &'a [u8],
    pub hh: usize,
    pub wh: usize,
}

/// Row `y` of the full-resolution disparity (pixels), confidence and filled mask, from the
/// half-resolution maps guided by the full-resolution left image `guide` (h x w).
///
/// A pixel's neighbours are the 4 nearest half-resolution pixels with a value, weighted by
/// (bilinear weight x 16) x range_weight(|I(p) - I_half(q)|). The strongest (first of equal
/// ones, in row-major order) gives confidence and `filled`; the disparity is the weighted
/// mean of twice the neighbours' disparities within SAME_SURFACE of its own, clamped to the
/// searched range (filled values may lie beyond the pixel's reachable part: border
/// occlusions, see lr_fill.rs); NaN where no disparity reaches inside the right image
/// (see winner::reachable) or no neighbour has a value.
#[allow(clippy::too_many_arguments)]
pub fn upsample_row(
    m: &HalfMaps,
    guide: &[u8],
    w: usize,
    y: usize,
    nd: usize,
    min_disparity: i32,
    disparity: &mut [f32],
    confidence: &mut [f32],
    filled: &mut [bool],
) {
    let rows = neighbours(y, m.hh);
    for x in 0..w {
        let cols = neighbours(x, m.wh);
        let g = guide[y * w + x] as i32;
        let mut cand = [(0u32, f32::NAN, 0usize); 4];
        let mut n = 0;
        for &(yh, wy) in &rows {
            for &(xh, wx) in &cols {
                let i = yh * m.wh + xh;
                let v = m.disparity[i];
                if v.is_nan() {
                    continue;
                }
                let diff = (g - m.guide[i] as i32).unsigned_abs();
                cand[n] = (wy * wx * range_weight(diff), 2.0 * v, i);
                n += 1;
            }
        }
        let (lo, hi) = super::winner::reachable(x, w, nd, min_disparity);
        let mut best = 0;
        for k in 1..n {
            if cand[k].0 > cand[best].0 {
                best = k;
            }
        }
        if n == 0 || hi <= lo {
            disparity[x] = f32::NAN;
            confidence[x] = 0.0;
            filled[x] = false;
            continue;
        }
        let (_, vb, ib) = cand[best];
        let (mut num, mut den) = (0f64, 0f64);
        for &(wq, v, _) in &cand[..n] {
            if (v - vb).abs() <= SAME_SURFACE {
                num += wq as f64 * v as f64;
                den += wq as f64;
            }
        }
        let d = if den > 0.0 { (num / den) as f32 } else { vb };
        let (dlo, dhi) = (min_disparity as f32, (min_disparity as i64 + nd as i64 - 1) as f32);
        disparity[x] = d.clamp(dlo, dhi);
        confidence[x] = m.confidence[ib];
        filled[x] = m.filled[ib];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halving_rounds_the_block_mean_and_repeats_odd_borders() {
        let img = [0u8, 1, 2, 3, 4, 5, 6, 7, 8];
        let mut out = [0u8; 4];
        halve(&img, 3, 3, &mut out);
        // (0+1+3+4+2)>>2 = 2, (2+2+5+5+2)>>2 = 4, (6+7+6+7+2)>>2 = 7, (8*4+2)>>2 = 8
        assert_eq!(out, [2, 4, 7, 8]);
    }

    #[test]
    fn half_range_covers_every_full_disparity() {
        for min in -5..5 {
            for nd in 1..9 {
                let (lo, n) = half_range(min, nd);
                for d in min..min + nd as i32 {
                    let h = d.div_euclid(2);
                    assert!(h >= lo && h < lo + n as i32, "min {min} nd {nd} d {d}");
                }
            }
        }
    }
}
