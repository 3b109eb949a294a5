//! Census transform (Zabih & Woodfill 1994) and its Hamming matching cost.
//!
//! The census of a pixel is one bit per neighbour of a 9 x 7 window (columns x rows, the
//! centre left out: 62 bits in a u64), set where the neighbour is darker than the centre.
//! Pixels outside the image repeat the nearest border pixel. The matching cost of left pixel
//! x at disparity index d (disparity `min_disparity + d`) is the Hamming distance between
//! the left census at x and the right census at x - min_disparity - d, or [`UNREACHABLE`]
//! where that column is outside the right image. Costs are in bits (0..=62).

/// Half width and half height of the census window.
pub const HALF_W: usize = 4;
pub const HALF_H: usize = 3;

/// Cost of a disparity whose right pixel is outside the image: above every census cost, so
/// the winner never picks it, and small enough that aggregation stays far from saturation.
pub const UNREACHABLE: u8 = 64;

/// The census of every pixel of a row-major `h x w` image, into `out` (h * w).
pub fn census_transform(img: &[u8], h: usize, w: usize, out: &mut [u64]) {
    debug_assert!(img.len() == h * w && out.len() == h * w);
    let mut scratch = CensusScratch::default();
    for y in 0..h {
        census_row(img, h, w, y, &mut scratch, &mut out[y * w..(y + 1) * w]);
    }
}

/// Row scratch of the census: the border-replicated source row and 8 byte planes.
#[derive(Default)]
pub struct CensusScratch {
    padded: Vec<u8>,
    planes: Vec<u8>,
}

/// The census of row `y`.
pub fn census_row(img: &[u8], h: usize, w: usize, y: usize, scratch: &mut CensusScratch, out: &mut [u64]) {
    scratch.padded.resize(w + 2 * HALF_W, 0);
    scratch.planes.clear();
    scratch.planes.resize(8 * w, 0);
    census_row_simd(img, h, w, y, &mut scratch.padded, &mut scratch.planes, out)
}

crate::multiversion!(fn census_row_simd(img: &[u8], h: usize, w: usize, y: usize, padded: &mut [u8], planes: &mut [u8], out: &mut [u64]) => census_row_body);

/// Bits are gathered in 8 byte planes (neighbour n goes to bit n % 8 of plane n / 8), so that
/// the comparisons run on bytes, 32 to a vector; the planes are then the bytes of each u64.
#[inline(always)]
fn census_row_body(img: &[u8], h: usize, w: usize, y: usize, padded: &mut [u8], planes: &mut [u8], out: &mut [u64]) {
    let centre = &img[y * w..(y + 1) * w];
    let mut n = 0usize;
    for dy in -(HALF_H as isize)..=(HALF_H as isize) {
        let yy = (y as isize + dy).clamp(0, h as isize - 1) as usize;
        let row = &img[yy * w..(yy + 1) * w];
        // Replicate the border once per row so the inner loop has no branch.
        padded[HALF_W..HALF_W + w].copy_from_slice(row);
        let (first, last) = (row[0], row[w - 1]);
        padded[..HALF_W].iter_mut().for_each(|v| *v = first);
        padded[HALF_W + w..].iter_mut().for_each(|v| *v = last);
        for dx in 0..=2 * HALF_W {
            if dy == 0 && dx == HALF_W {
                continue;
            }
            let nb = &padded[dx..dx + w];
            let plane = &mut planes[(n / 8) * w..(n / 8 + 1) * w];
            let bit = (n % 8) as u32;
            for ((o, &c), &v) in plane.iter_mut().zip(centre).zip(nb) {
                *o |= ((v < c) as u8) << bit;
            }
            n += 1;
        }
    }
    for (x, o) in out.iter_mut().enumerate() {
        let mut bytes = [0u8; 8];
        for (k, b) in bytes.iter_mut().enumerate() {
            *b = planes[k * w + x];
        }
        *o = u64::from_le_bytes(bytes);
    }
}

/// Costs of pixels `x0..x0 + n` of one row, `n * nd` values (pixel-major, disparity index
/// fastest). `right_rev` is the right census row reversed (`right_rev[j]` = column w-1-j),
/// so that the columns a pixel compares with are contiguous.
pub fn census_cost_row(left: &[u64], right_rev: &[u64], x0: usize, nd: usize, min_disparity: i32, out: &mut [u8]) {
    census_cost_simd(left, right_rev, x0, nd, min_disparity, out)
}

crate::multiversion!(fn census_cost_simd(left: &[u64], right_rev: &[u64], x0: usize, nd: usize, min_disparity: i32, out: &mut [u8]) => census_cost_body);

#[inline(always)]
fn census_cost_body(left: &[u64], right_rev: &[u64], x0: usize, nd: usize, min_disparity: i32, out: &mut [u8]) {
    let w = right_rev.len() as i64;
    for (i, c) in out.chunks_exact_mut(nd).enumerate() {
        let x = (x0 + i) as i64;
        let l = left[x0 + i];
        // Right column of index d: xr = x - min_disparity - d, valid for 0 <= xr < w, i.e.
        // d in [x - min_disparity - (w-1), x - min_disparity]. In right_rev: j = w-1-xr.
        let lo = (x - min_disparity as i64 - (w - 1)).clamp(0, nd as i64) as usize;
        let hi = (x - min_disparity as i64 + 1).clamp(0, nd as i64) as usize;
        c[..lo].iter_mut().for_each(|v| *v = UNREACHABLE);
        if hi > lo {
            let j0 = (w - 1 - (x - min_disparity as i64 - lo as i64)) as usize;
            let r = &right_rev[j0..j0 + (hi - lo)];
            for (v, &rr) in c[lo..hi].iter_mut().zip(r) {
                *v = (l ^ rr).count_ones() as u8;
            }
        }
        c[hi.max(lo)..].iter_mut().for_each(|v| *v = UNREACHABLE);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive_census(img: &[u8], h: usize, w: usize, y: usize, x: usize) -> u64 {
        let at = |yy: isize, xx: isize| {
            let yy = yy.clamp(0, h as isize - 1) as usize;
            let xx = xx.clamp(0, w as isize - 1) as usize;
            img[yy * w + xx]
        };
        let c = img[y * w + x];
        let mut v = 0u64;
        let mut bit = 0;
        for dy in -3isize..=3 {
            for dx in -4isize..=4 {
                if dy == 0 && dx == 0 {
                    continue;
                }
                if at(y as isize + dy, x as isize + dx) < c {
                    v |= 1 << bit;
                }
                bit += 1;
            }
        }
        v
    }

    #[test]
    fn census_matches_the_naive_window_at_borders_and_inside() {
        let (h, w) = (9, 13);
        let img: Vec<u8> = (0..h * w).map(|i| ((i * 37 + i / 7 * 11) % 251) as u8).collect();
        let mut out = vec![0; h * w];
        census_transform(&img, h, w, &mut out);
        for y in 0..h {
            for x in 0..w {
                assert_eq!(out[y * w + x], naive_census(&img, h, w, y, x), "at {y},{x}");
            }
        }
    }

    #[test]
    fn cost_is_the_hamming_distance_or_unreachable() {
        let w = 10;
        let left: Vec<u64> = (0..w as u64).map(|i| i * 0x9E37_79B9).collect();
        let right: Vec<u64> = (0..w as u64).map(|i| i * 0x85EB_CA6B).collect();
        let rev: Vec<u64> = right.iter().rev().copied().collect();
        for dmin in [-3i32, 0, 2] {
            let nd = 16;
            let mut out = vec![0u8; w * nd];
            census_cost_row(&left, &rev, 0, nd, dmin, &mut out);
            for x in 0..w {
                for d in 0..nd {
                    let xr = x as i32 - dmin - d as i32;
                    let want = if (0..w as i32).contains(&xr) {
                        (left[x] ^ right[xr as usize]).count_ones() as u8
                    } else {
                        UNREACHABLE
                    };
                    assert_eq!(out[x * nd + d], want);
                }
            }
        }
    }
}
