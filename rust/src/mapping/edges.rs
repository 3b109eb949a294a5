//! Sobel edges with MATLAB's `edge(I, 'sobel')` semantics (the tool "Grid-Edge-Depth Map Building" used).
//!
//! Gradients: the 3x3 Sobel kernels on the uint8 image with replicated borders, in integers
//! (gx, gy in [-1020, 1020]); MATLAB's magnitude is ((gx^2 + gy^2) / 2040^2) for an image
//! scaled to [0, 1] with the kernel divided by 8, so a MATLAB threshold T is compared as
//! gx^2 + gy^2 > (2040 T)^2. With no threshold, the cutoff is 4x the mean squared magnitude
//! (MATLAB's default), compared exactly in integers: N (gx^2 + gy^2) > 4 sum(gx^2 + gy^2).
//!
//! Thinning (non-maximum suppression) as MATLAB does it: where |gx| >= |gy| a pixel must be
//! a maximum across the row (m > left, m >= right), where |gy| >= |gx| across the column
//! (m > up, m >= down); neighbours outside the image are the pixel itself (replicate), so a
//! border pixel can only be an edge across the other direction.

use crate::error::Result;
use crate::parallel::{for_each_stripe, STRIPE_ROWS};
use ndarray::{Array2, ArrayView2};

/// The Sobel gradients gx, gy of one row with replicated borders: `up`, `mid`, `down` are
/// the rows above, at and below (the same row where the image ends). |gx|, |gy| <= 1020.
#[inline(always)]
fn sobel_row(up: &[u8], mid: &[u8], down: &[u8], gx: &mut [i16], gy: &mut [i16]) {
    let w = mid.len();
    let at = |r: &[u8], x: isize| r[x.clamp(0, w as isize - 1) as usize] as i16;
    let mut border = |x: usize| {
        let (xm, xi, xp) = (x as isize - 1, x as isize, x as isize + 1);
        gx[x] = (at(up, xp) + 2 * at(mid, xp) + at(down, xp)) - (at(up, xm) + 2 * at(mid, xm) + at(down, xm));
        gy[x] = (at(down, xm) + 2 * at(down, xi) + at(down, xp)) - (at(up, xm) + 2 * at(up, xi) + at(up, xp));
    };
    border(0);
    if w > 1 {
        border(w - 1);
    }
    if w > 2 {
        // Interior: columns x-1, x, x+1 as shifted slices, so the loop has no bounds checks
        // and vectorises.
        fn cols(r: &[u8]) -> (&[u8], &[u8], &[u8]) {
            let w = r.len();
            (&r[..w - 2], &r[1..w - 1], &r[2..])
        }
        let ((ul, uc, ur), (ml, _, mr), (dl, dc, dr)) = (cols(up), cols(mid), cols(down));
        let (gxi, gyi) = (&mut gx[1..w - 1], &mut gy[1..w - 1]);
        for i in 0..w - 2 {
            let v = |s: &[u8]| s[i] as i16;
            gxi[i] = (v(ur) + 2 * v(mr) + v(dr)) - (v(ul) + 2 * v(ml) + v(dl));
            gyi[i] = (v(dl) + 2 * v(dc) + v(dr)) - (v(ul) + 2 * v(uc) + v(ur));
        }
    }
}

/// Squared gradient magnitudes gx^2 + gy^2 of one row.
#[inline(always)]
fn magnitude_row(up: &[u8], mid: &[u8], down: &[u8], gx: &mut [i16], gy: &mut [i16], out: &mut [u32]) {
    sobel_row(up, mid, down, gx, gy);
    for ((m, &a), &b) in out.iter_mut().zip(gx.iter()).zip(gy.iter()) {
        let (a, b) = (a as i32, b as i32);
        *m = (a * a + b * b) as u32;
    }
}

crate::multiversion!(fn magnitude_row_simd(up: &[u8], mid: &[u8], down: &[u8], gx: &mut [i16], gy: &mut [i16], out: &mut [u32]) => magnitude_row);

/// Non-maximum suppression of one row: `m_up`, `m`, `m_down` are the magnitudes of the rows
/// above, at and below; the gradients of this row are recomputed from the image rows.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn thin_row(
    rows: (&[u8], &[u8], &[u8]),
    m_up: &[u32],
    m: &[u32],
    m_down: &[u32],
    cutoff: u64,
    gx: &mut [i16],
    gy: &mut [i16],
    out: &mut [bool],
) {
    let w = m.len();
    sobel_row(rows.0, rows.1, rows.2, gx, gy);
    // Bitwise `&`/`|`: edges are unpredictable, branches per pixel would stall.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn edge(p: u32, left: u32, right: u32, up: u32, down: u32, gx: i16, gy: i16, cutoff: u64) -> bool {
        let (ax, ay) = (gx.unsigned_abs(), gy.unsigned_abs());
        let across_row = (ax >= ay) & (p > left) & (p >= right);
        let across_col = (ay >= ax) & (p > up) & (p >= down);
        ((p as u64) > cutoff) & (across_row | across_col)
    }
    let at =
        |x: usize, left: usize, right: usize| edge(m[x], m[left], m[right], m_up[x], m_down[x], gx[x], gy[x], cutoff);
    out[0] = at(0, 0, 1.min(w - 1));
    if w > 1 {
        out[w - 1] = at(w - 1, w - 2, w - 1);
    }
    if w > 2 {
        // Interior as equal-length shifted slices: no bounds checks, the loop vectorises.
        let n = w - 2;
        let (ml, mc, mr) = (&m[..n], &m[1..n + 1], &m[2..n + 2]);
        let (mu, md, gxc, gyc) = (&m_up[1..n + 1], &m_down[1..n + 1], &gx[1..n + 1], &gy[1..n + 1]);
        for (i, o) in out[1..n + 1].iter_mut().enumerate() {
            *o = edge(mc[i], ml[i], mr[i], mu[i], md[i], gxc[i], gyc[i], cutoff);
        }
    }
}

crate::multiversion!(fn thin_row_simd(rows: (&[u8], &[u8], &[u8]), m_up: &[u32], m: &[u32], m_down: &[u32], cutoff: u64, gx: &mut [i16], gy: &mut [i16], out: &mut [bool]) => thin_row);

/// Binary edge mask of a uint8 image. `threshold` is in MATLAB's magnitude units
/// (gradient of the [0, 1] image with Sobel/8); `None` picks MATLAB's automatic cutoff.
pub fn sobel_edges(image: ArrayView2<u8>, threshold: Option<f64>) -> Result<Array2<bool>> {
    let (h, w) = image.dim();
    // The edge map, the u32 magnitudes and a contiguous copy of the image.
    crate::budget::reserve(
        crate::budget::image_bytes((h, w), 6),
        "the edge map and its gradient magnitudes",
    )?;
    let mut out = Array2::from_elem((h, w), false);
    if h == 0 || w == 0 {
        return Ok(out);
    }
    let img = image.as_standard_layout();
    let img = img.as_slice().unwrap_or(&[]);
    let row = |y: usize| &img[y * w..(y + 1) * w];
    let rows_at = |y: usize| (row(y.saturating_sub(1)), row(y), row((y + 1).min(h - 1)));
    let mut mag = vec![0u32; h * w];
    for_each_stripe(&mut mag, w, STRIPE_ROWS, |y0, stripe| {
        let (mut gx, mut gy) = (vec![0i16; w], vec![0i16; w]);
        for (i, out_row) in stripe.chunks_exact_mut(w).enumerate() {
            let (u, m, d) = rows_at(y0 + i);
            magnitude_row_simd(u, m, d, &mut gx, &mut gy, out_row);
        }
    });
    let n = (h * w) as u64;
    let sum: u64 = mag.iter().map(|&m| m as u64).sum();
    // For an integer m, m > x exactly when m > floor(x): one integer cutoff serves both
    // MATLAB's automatic rule (n m > 4 sum) and an explicit threshold (m > (2040 t)^2).
    let cutoff: u64 = match threshold {
        Some(t) => {
            let c = t * 2040.0;
            (c * c).floor().min(u64::MAX as f64) as u64
        }
        None => (4 * sum) / n,
    };
    let dst = out.as_slice_mut().expect("a new array is contiguous");
    let mrow = |y: usize| &mag[y * w..(y + 1) * w];
    for_each_stripe(dst, w, STRIPE_ROWS, |y0, stripe| {
        let (mut gx, mut gy) = (vec![0i16; w], vec![0i16; w]);
        for (i, out_row) in stripe.chunks_exact_mut(w).enumerate() {
            let y = y0 + i;
            let (mu, m, md) = (mrow(y.saturating_sub(1)), mrow(y), mrow((y + 1).min(h - 1)));
            thin_row_simd(rows_at(y), mu, m, md, cutoff, &mut gx, &mut gy, out_row);
        }
    });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vertical_step_gives_one_thin_vertical_line() {
        let img = Array2::from_shape_fn((12, 20), |(_, x)| if x < 10 { 20u8 } else { 200 });
        let e = sobel_edges(img.view(), None).unwrap();
        for y in 0..12 {
            let cols: Vec<usize> = (0..20).filter(|&x| e[[y, x]]).collect();
            assert_eq!(cols, vec![9], "row {y}");
        }
        // A flat image has no edges, whatever the threshold rule.
        let flat = Array2::from_elem((5, 5), 7u8);
        assert!(!sobel_edges(flat.view(), None).unwrap().iter().any(|&v| v));
        assert!(!sobel_edges(flat.view(), Some(0.0)).unwrap().iter().any(|&v| v));
    }
}
