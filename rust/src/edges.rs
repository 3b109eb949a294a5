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

/// Squared Sobel magnitude gx^2 + gy^2 and the two gradients' absolute values.
struct Gradients {
    mag: Vec<u32>,
    agx: Vec<u16>,
    agy: Vec<u16>,
}

fn gradients(img: &[u8], h: usize, w: usize) -> Gradients {
    let mut mag = vec![0u32; h * w];
    let mut agx = vec![0u16; h * w];
    let mut agy = vec![0u16; h * w];
    let px = |y: usize, x: usize| img[y * w + x] as i32;
    let fill = |y0: usize, stripe: &mut [(u32, u16, u16)]| {
        for (i, row) in stripe.chunks_exact_mut(w).enumerate() {
            let y = y0 + i;
            let (ym, yp) = (y.saturating_sub(1), (y + 1).min(h - 1));
            for (x, out) in row.iter_mut().enumerate() {
                let (xm, xp) = (x.saturating_sub(1), (x + 1).min(w - 1));
                let gx = (px(ym, xp) + 2 * px(y, xp) + px(yp, xp)) - (px(ym, xm) + 2 * px(y, xm) + px(yp, xm));
                let gy = (px(yp, xm) + 2 * px(yp, x) + px(yp, xp)) - (px(ym, xm) + 2 * px(ym, x) + px(ym, xp));
                *out = ((gx * gx + gy * gy) as u32, gx.unsigned_abs() as u16, gy.unsigned_abs() as u16);
            }
        }
    };
    let mut packed = vec![(0u32, 0u16, 0u16); h * w];
    for_each_stripe(&mut packed, w, STRIPE_ROWS, fill);
    for (i, &(m, a, b)) in packed.iter().enumerate() {
        mag[i] = m;
        agx[i] = a;
        agy[i] = b;
    }
    Gradients { mag, agx, agy }
}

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
    let g = gradients(img, h, w);
    let n = (h * w) as u64;
    let sum: u64 = g.mag.iter().map(|&m| m as u64).sum();
    let above = |m: u32| -> bool {
        match threshold {
            Some(t) => {
                let c = t * 2040.0;
                (m as f64) > c * c
            }
            None => (m as u64) * n > 4 * sum,
        }
    };
    let dst = out.as_slice_mut().expect("a new array is contiguous");
    for_each_stripe(dst, w, STRIPE_ROWS, |y0, stripe| {
        for (i, row) in stripe.chunks_exact_mut(w).enumerate() {
            let y = y0 + i;
            let (ym, yp) = (y.saturating_sub(1), (y + 1).min(h - 1));
            for (x, e) in row.iter_mut().enumerate() {
                let k = y * w + x;
                let m = g.mag[k];
                if !above(m) {
                    continue;
                }
                let (xm, xp) = (x.saturating_sub(1), (x + 1).min(w - 1));
                let across_row = g.agx[k] >= g.agy[k] && m > g.mag[y * w + xm] && m >= g.mag[y * w + xp];
                let across_col = g.agy[k] >= g.agx[k] && m > g.mag[ym * w + x] && m >= g.mag[yp * w + x];
                *e = across_row || across_col;
            }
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
