//! Sobel edges with MATLAB's `edge(I, 'sobel')` semantics (seed 000 used MATLAB).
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

use crate::parallel::{for_each_stripe, STRIPE_ROWS};
use ndarray::{Array2, ArrayView2};

/// Per pixel: the squared Sobel magnitude gx^2 + gy^2 and whether |gx| >= |gy| / |gy| >= |gx|.
#[derive(Clone, Copy, Default)]
struct Gradient {
    mag: u32,
    x_dominant: bool,
    y_dominant: bool,
}

/// Sobel of one row with replicated borders: `up`, `mid`, `down` are the rows above, at and
/// below (the same row where the image ends). Columns are padded by hand at both ends so the
/// interior loop has no branches.
#[inline(always)]
fn gradient_row(up: &[u8], mid: &[u8], down: &[u8], out: &mut [Gradient]) {
    let w = mid.len();
    let at = |r: &[u8], x: isize| r[x.clamp(0, w as isize - 1) as usize] as i32;
    let mut one = |x: usize, xm: isize, xp: isize| {
        let xi = x as isize;
        let gx = (at(up, xp) + 2 * at(mid, xp) + at(down, xp)) - (at(up, xm) + 2 * at(mid, xm) + at(down, xm));
        let gy = (at(down, xm) + 2 * at(down, xi) + at(down, xp)) - (at(up, xm) + 2 * at(up, xi) + at(up, xp));
        let (ax, ay) = (gx.abs(), gy.abs());
        out[x] = Gradient { mag: (gx * gx + gy * gy) as u32, x_dominant: ax >= ay, y_dominant: ay >= ax };
    };
    one(0, -1, 1);
    if w > 1 {
        one(w - 1, w as isize - 2, w as isize);
    }
    if w > 2 {
        // Interior: the three columns x-1, x, x+1 as shifted slices, so the loop has no
        // bounds checks and vectorises.
        fn cols(r: &[u8]) -> (&[u8], &[u8], &[u8]) {
            let w = r.len();
            (&r[..w - 2], &r[1..w - 1], &r[2..])
        }
        let ((ul, uc, ur), (ml, _, mr), (dl, dc, dr)) = (cols(up), cols(mid), cols(down));
        let outs = &mut out[1..w - 1];
        for i in 0..w - 2 {
            let v = |s: &[u8]| s[i] as i32;
            let gx = (v(ur) + 2 * v(mr) + v(dr)) - (v(ul) + 2 * v(ml) + v(dl));
            let gy = (v(dl) + 2 * v(dc) + v(dr)) - (v(ul) + 2 * v(uc) + v(ur));
            let (ax, ay) = (gx.abs(), gy.abs());
            outs[i] = Gradient { mag: (gx * gx + gy * gy) as u32, x_dominant: ax >= ay, y_dominant: ay >= ax };
        }
    }
}

crate::multiversion!(fn gradient_row_simd(up: &[u8], mid: &[u8], down: &[u8], out: &mut [Gradient]) => gradient_row);

/// Non-maximum suppression of one row of gradients against its neighbours.
#[inline(always)]
fn thin_row(up: &[Gradient], mid: &[Gradient], down: &[Gradient], cutoff: u64, out: &mut [bool]) {
    let w = mid.len();
    for (x, e) in out.iter_mut().enumerate() {
        let p = mid[x];
        let left = mid[x.saturating_sub(1)].mag;
        let right = mid[(x + 1).min(w - 1)].mag;
        // Bitwise `&`/`|`: edges are unpredictable, branches per pixel would stall.
        let across_row = p.x_dominant & (p.mag > left) & (p.mag >= right);
        let across_col = p.y_dominant & (p.mag > up[x].mag) & (p.mag >= down[x].mag);
        *e = ((p.mag as u64) > cutoff) & (across_row | across_col);
    }
}

crate::multiversion!(fn thin_row_simd(up: &[Gradient], mid: &[Gradient], down: &[Gradient], cutoff: u64, out: &mut [bool]) => thin_row);

/// Binary edge mask of a uint8 image. `threshold` is in MATLAB's magnitude units
/// (gradient of the [0, 1] image with Sobel/8); `None` picks MATLAB's automatic cutoff.
pub fn sobel_edges(image: ArrayView2<u8>, threshold: Option<f64>) -> Array2<bool> {
    let (h, w) = image.dim();
    let mut out = Array2::from_elem((h, w), false);
    if h == 0 || w == 0 {
        return out;
    }
    let img = image.as_standard_layout();
    let img = img.as_slice().unwrap_or(&[]);
    let row = |y: usize| &img[y * w..(y + 1) * w];
    let mut g = vec![Gradient::default(); h * w];
    for_each_stripe(&mut g, w, STRIPE_ROWS, |y0, stripe| {
        for (i, out_row) in stripe.chunks_exact_mut(w).enumerate() {
            let y = y0 + i;
            gradient_row_simd(row(y.saturating_sub(1)), row(y), row((y + 1).min(h - 1)), out_row);
        }
    });
    let n = (h * w) as u64;
    let sum: u64 = g.iter().map(|p| p.mag as u64).sum();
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
    for_each_stripe(dst, w, STRIPE_ROWS, |y0, stripe| {
        for (i, out_row) in stripe.chunks_exact_mut(w).enumerate() {
            let y = y0 + i;
            let grow = |y: usize| &g[y * w..(y + 1) * w];
            thin_row_simd(grow(y.saturating_sub(1)), grow(y), grow((y + 1).min(h - 1)), cutoff, out_row);
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vertical_step_gives_one_thin_vertical_line() {
        let img = Array2::from_shape_fn((12, 20), |(_, x)| if x < 10 { 20u8 } else { 200 });
        let e = sobel_edges(img.view(), None);
        for y in 0..12 {
            let cols: Vec<usize> = (0..20).filter(|&x| e[[y, x]]).collect();
            assert_eq!(cols, vec![9], "row {y}");
        }
        // A flat image has no edges, whatever the threshold rule.
        let flat = Array2::from_elem((5, 5), 7u8);
        assert!(!sobel_edges(flat.view(), None).iter().any(|&v| v));
        assert!(!sobel_edges(flat.view(), Some(0.0)).iter().any(|&v| v));
    }
}
