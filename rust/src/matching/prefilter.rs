//! StereoBM's two prefilters (docs/dropins.md §2.4, 2.5), uint8 in, uint8 out with values in [0, 2 cap]
//! (0 and 2 cap are the clipped responses, cap is "no signal"). Exact integer arithmetic, so
//! the output is bit-identical to cv2's.
//!
//! * XSOBEL: the x-Sobel response with reflect-101 rows, clipped to [-cap, cap] and offset by
//!   cap; columns 0 and W-1, and the whole last row when H is odd, are `cap` (OpenCV filters
//!   rows in pairs and fills a leftover row with the constant).
//! * NORMALIZED_RESPONSE: (N sg - B ss) >> 10 where N is a 5-point weighted sum and B the
//!   `size` x `size` box sum, replicate borders. Where OpenCV reads outside the image or past
//!   its clip table (H < size/2, size 51 and 73..89) this simply clamps.

use crate::window::box_sum_replicate;
use ndarray::ArrayView2;

/// Row `y` of `src` as a slice, copied into `buf` only when the view is strided.
fn row_of<'a>(src: &'a ArrayView2<u8>, y: usize, buf: &'a mut Vec<u8>) -> &'a [u8] {
    let row = src.row(y);
    match row.to_slice() {
        Some(s) => s,
        None => {
            buf.clear();
            buf.extend(row.iter());
            buf
        }
    }
}

/// XSOBEL prefilter of `src` into `out` (row-major, `h * w` bytes). `1 <= cap <= 63`.
pub fn xsobel(src: ArrayView2<u8>, cap: u8, out: &mut [u8]) {
    let (h, w) = src.dim();
    if h == 0 || w == 0 {
        return;
    }
    let (mut b0, mut b1, mut b2) = (Vec::new(), Vec::new(), Vec::new());
    for y in 0..h {
        let orow = &mut out[y * w..(y + 1) * w];
        if h % 2 == 1 && y == h - 1 || h < 2 {
            orow.fill(cap);
            continue;
        }
        let up = if y > 0 { y - 1 } else { 1 };
        let dn = if y + 1 < h { y + 1 } else { h - 2 };
        let (ru, rc, rd) = (
            row_of(&src, up, &mut b0),
            row_of(&src, y, &mut b1),
            row_of(&src, dn, &mut b2),
        );
        orow[0] = cap;
        orow[w - 1] = cap;
        if w >= 3 {
            // Shifted slices instead of indices, so the loop has no bounds checks and vectorises.
            let (lu, lc, ld) = (&ru[..w - 2], &rc[..w - 2], &rd[..w - 2]);
            let (hu, hc, hd) = (&ru[2..], &rc[2..], &rd[2..]);
            for (i, o) in orow[1..w - 1].iter_mut().enumerate() {
                let g =
                    (hu[i] as i16 - lu[i] as i16) + 2 * (hc[i] as i16 - lc[i] as i16) + (hd[i] as i16 - ld[i] as i16);
                *o = (g.clamp(-(cap as i16), cap as i16) + cap as i16) as u8;
            }
        }
    }
}

/// NORMALIZED_RESPONSE prefilter with an odd window `size` (5..=255) into `out`.
/// `box_buf` is scratch for the box sums (resized here).
pub fn normalized_response(src: ArrayView2<u8>, size: usize, cap: u8, out: &mut [u8], box_buf: &mut Vec<i32>) {
    let (h, w) = src.dim();
    if h == 0 || w == 0 {
        return;
    }
    box_buf.clear();
    box_buf.resize(h * w, 0);
    box_sum_replicate(src, size, box_buf);
    let sg0 = (size * size / 8).max(1) as i32;
    let ss = (1024 + sg0) / (2 * sg0);
    let sg = sg0 * ss;
    let cap_i = cap as i32;
    let (mut b0, mut b1, mut b2) = (Vec::new(), Vec::new(), Vec::new());
    for y in 0..h {
        let (ru, rc, rd) = (
            row_of(&src, y.saturating_sub(1), &mut b0),
            row_of(&src, y, &mut b1),
            row_of(&src, (y + 1).min(h - 1), &mut b2),
        );
        let brow = &box_buf[y * w..(y + 1) * w];
        let orow = &mut out[y * w..(y + 1) * w];
        for x in 0..w {
            let (xl, xr) = (x.saturating_sub(1), (x + 1).min(w - 1));
            let n = 4 * rc[x] as i32 + rc[xl] as i32 + rc[xr] as i32 + ru[x] as i32 + rd[x] as i32;
            let v = (n * sg - brow[x] * ss) >> 10;
            orow[x] = (v.clamp(-cap_i, cap_i) + cap_i) as u8;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;

    #[test]
    fn xsobel_of_a_ramp_and_its_borders() {
        // I = 3x: g = 4 * (3 * 2) = 24 inside; cap 31 -> 55.
        let img = Array2::from_shape_fn((5, 6), |(_, x)| (3 * x) as u8);
        let mut out = vec![0u8; 30];
        xsobel(img.view(), 31, &mut out);
        for y in 0..5 {
            for x in 0..6 {
                let want = if y == 4 || x == 0 || x == 5 { 31 } else { 55 };
                assert_eq!(out[y * 6 + x], want, "({y}, {x})");
            }
        }
        xsobel(img.view(), 5, &mut out);
        assert_eq!(out[6 + 2], 10);
    }

    #[test]
    fn xsobel_reads_strided_views() {
        let img = Array2::from_shape_fn((6, 8), |(y, x)| ((y * 37 + x * x * 11) % 256) as u8);
        let t = img.t().to_owned();
        let mut a = vec![0u8; 48];
        let mut b = vec![0u8; 48];
        xsobel(t.view(), 20, &mut a);
        xsobel(img.t(), 20, &mut b);
        assert_eq!(a, b);
    }

    #[test]
    fn normalized_response_of_a_flat_image_is_cap() {
        let img = Array2::from_elem((9, 9), 100u8);
        let mut out = vec![0u8; 81];
        let mut buf = Vec::new();
        normalized_response(img.view(), 5, 31, &mut out, &mut buf);
        // N sg - B ss = 800 sg - 2500 ss with sg0 = 3, ss = 171: (410400 - 427500) >> 10 = -17.
        assert!(out.iter().all(|&v| v == 14), "{:?}", &out[..9]);
    }
}
