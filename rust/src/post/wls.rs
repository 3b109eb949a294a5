//! Edge-aware weighted-least-squares smoothing of a disparity map guided by an image
//! (Vyroubalová's post-filter; the fast global smoother of Min et al. 2014, the solver behind
//! cv2.ximgproc's DisparityWLSFilter).
//!
//! One 1-D pass over a line of n samples f (a row or a column) solves
//!   (1 + lam (w[i-1] + w[i])) u[i] - lam w[i-1] u[i-1] - lam w[i] u[i+1] = f[i]
//! with w[i] = exp(-|g[i] - g[i+1]| / sigma_color) the affinity of neighbours i, i+1 in the
//! guide g (0..255 intensities) and w[-1] = w[n-1] = 0: a tridiagonal system, solved exactly by
//! the Thomas algorithm in f64. An iteration is a pass over every row, then over every column;
//! `iterations` iterations run with lam = lambda, lambda * attenuation, lambda * attenuation^2...
//!
//! Invalid disparities (NaN) carry no information: the map is filtered as
//! smooth(confidence * d) / smooth(confidence) with confidence 1 on valid pixels, 0 on invalid
//! ones (cv2's confidence-weighted form), so holes are filled from their neighbours along the
//! guide's edges. Where the smoothed confidence is below `MIN_CONFIDENCE` the output is NaN.
//! Units: disparity in pixels in, pixels out.

use crate::error::{same_shape, Result, StereoError};
use crate::parallel::{for_each_stripe, STRIPE_ROWS};
use ndarray::{Array2, ArrayView2};

/// Smoothed confidence below which a pixel is left invalid: no valid disparity is close
/// enough, along the guide, to say anything about it.
pub const MIN_CONFIDENCE: f64 = 1e-3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WlsParams {
    /// Smoothness weight (cv2's lambda, 8000 by default there).
    pub lambda: f64,
    /// Guide intensity difference scale, 0..255 units (cv2's sigma_color, 1.5 there).
    pub sigma_color: f64,
    /// Row + column passes (3 in cv2).
    pub iterations: usize,
    /// Factor on lambda after each iteration (0.25 in cv2).
    pub attenuation: f64,
}

fn check(p: &WlsParams) -> Result<()> {
    let bad = |name, value: f64, expected| {
        Err(StereoError::InvalidParameter {
            name,
            value: value.to_string(),
            expected,
        })
    };
    if !(p.lambda.is_finite() && p.lambda >= 0.0) {
        return bad("lambda", p.lambda, "a finite number >= 0");
    }
    if !(p.sigma_color.is_finite() && p.sigma_color > 0.0) {
        return bad("sigma_color", p.sigma_color, "a finite number > 0");
    }
    if !(p.attenuation.is_finite() && p.attenuation > 0.0 && p.attenuation <= 1.0) {
        return bad("attenuation", p.attenuation, "a number in (0, 1]");
    }
    if p.iterations == 0 || p.iterations > 100 {
        return Err(StereoError::InvalidParameter {
            name: "iterations",
            value: p.iterations.to_string(),
            expected: "an integer from 1 to 100",
        });
    }
    Ok(())
}

/// Solves one line in place for two right-hand sides (value and confidence), which share
/// the matrix. `w[i]` links samples i and i+1 (length n - 1); `scratch` is n long.
///
/// Thomas algorithm written without a subtraction: with L[i] = lam w[i-1] and R[i] = lam w[i]
/// the off-diagonals, the pivot is E[i] + R[i] where the excess E[i] = 1 + (L[i] E[i-1]) /
/// (L[i] + E[i-1]) (E[0] = 1) is a sum of positive terms. The textbook form
/// 1 + L + R - L^2 / pivot loses the 1 against lam once lam is near 1e16 (the Laplacian
/// alone is singular) and divides by zero; this one stays exact for any finite lam.
fn solve_line(w: &[f64], lam: f64, a: &mut [f64], b: &mut [f64], scratch: &mut [f64]) {
    let n = a.len();
    if n < 2 {
        return;
    }
    // Forward sweep: c[i] = R[i] / pivot, rhs'[i] = rhs[i] / pivot + (L[i] / pivot) rhs'[i-1].
    let mut excess = 1.0;
    for i in 0..n {
        let left = if i > 0 { lam * w[i - 1] } else { 0.0 };
        let right = if i + 1 < n { lam * w[i] } else { 0.0 };
        if i > 0 {
            // L E / (L + E) as E / (E / L + 1): no overflow for huge L, 0 for L = 0.
            excess = 1.0 + excess / (excess / left + 1.0);
        }
        let pivot = excess + right;
        scratch[i] = right / pivot;
        if i > 0 {
            let k = left / pivot;
            a[i] = a[i] / pivot + k * a[i - 1];
            b[i] = b[i] / pivot + k * b[i - 1];
        } else {
            a[i] /= pivot;
            b[i] /= pivot;
        }
    }
    for i in (0..n - 1).rev() {
        a[i] += scratch[i] * a[i + 1];
        b[i] += scratch[i] * b[i + 1];
    }
}

/// Affinities between horizontal neighbours of every row, (h, w-1), and of vertical
/// neighbours of every column as rows of the transposed image, (w, h-1).
fn affinities(guide: &[u8], h: usize, w: usize, sigma: f64) -> (Vec<f64>, Vec<f64>) {
    let lut: Vec<f64> = (0..256).map(|d| (-(d as f64) / sigma).exp()).collect();
    let at = |y: usize, x: usize| guide[y * w + x] as i32;
    let mut horizontal = Vec::with_capacity(h * w.saturating_sub(1));
    for y in 0..h {
        for x in 0..w.saturating_sub(1) {
            horizontal.push(lut[(at(y, x) - at(y, x + 1)).unsigned_abs() as usize]);
        }
    }
    let mut vertical = Vec::with_capacity(w * h.saturating_sub(1));
    for x in 0..w {
        for y in 0..h.saturating_sub(1) {
            vertical.push(lut[(at(y, x) - at(y + 1, x)).unsigned_abs() as usize]);
        }
    }
    (horizontal, vertical)
}

/// Pairs (value, confidence) per sample, so one stripe holds both right-hand sides.
type Pair = [f64; 2];

/// One pass over every line of a (lines, n) image of pairs, each line independent.
fn pass(img: &mut [Pair], n: usize, w: &[f64], lam: f64) {
    let links = n.saturating_sub(1);
    // Lines are independent: any split gives the same numbers.
    for_each_stripe(img, n, STRIPE_ROWS, |first, stripe| {
        let mut a = vec![0.0; n];
        let mut b = vec![0.0; n];
        let mut scratch = vec![0.0; n];
        for (k, line) in stripe.chunks_mut(n).enumerate() {
            let y = first + k;
            for (i, p) in line.iter().enumerate() {
                a[i] = p[0];
                b[i] = p[1];
            }
            solve_line(&w[y * links..(y + 1) * links], lam, &mut a, &mut b, &mut scratch);
            for (i, p) in line.iter_mut().enumerate() {
                *p = [a[i], b[i]];
            }
        }
    });
}

fn transpose(src: &[Pair], h: usize, w: usize) -> Vec<Pair> {
    let mut out = vec![[0.0; 2]; h * w];
    for y in 0..h {
        for x in 0..w {
            out[x * h + y] = src[y * w + x];
        }
    }
    out
}

/// The WLS-filtered disparity (pixels, NaN where no valid disparity reaches).
pub fn wls_filter(disparity: ArrayView2<f32>, guide: ArrayView2<u8>, p: WlsParams) -> Result<Array2<f32>> {
    same_shape("disparity", disparity.dim(), "guide", guide.dim())?;
    check(&p)?;
    let (h, w) = disparity.dim();
    // Three (value, confidence) planes at once (the image, its transpose, the next image),
    // two affinity planes, the guide copy and the output.
    crate::budget::reserve(
        crate::budget::image_bytes((h, w), 3 * 16 + 2 * 8 + 1 + 4),
        "the WLS buffers",
    )?;
    if h == 0 || w == 0 {
        return Ok(Array2::zeros((h, w)));
    }
    let g = guide.as_standard_layout();
    let g = g.as_slice().unwrap_or(&[]);
    let (wh, wv) = affinities(g, h, w, p.sigma_color);
    let mut img: Vec<Pair> = disparity
        .iter()
        .map(|&d| if d.is_finite() { [d as f64, 1.0] } else { [0.0, 0.0] })
        .collect();
    let mut lam = p.lambda;
    let stop = crate::cancel::token();
    for _ in 0..p.iterations {
        stop.check();
        pass(&mut img, w, &wh, lam);
        let mut t = transpose(&img, h, w);
        pass(&mut t, h, &wv, lam);
        img = transpose(&t, w, h);
        lam *= p.attenuation;
    }
    let out: Vec<f32> = img
        .iter()
        .map(|&[a, b]| if b >= MIN_CONFIDENCE { (a / b) as f32 } else { f32::NAN })
        .collect();
    Array2::from_shape_vec((h, w), out).map_err(|_| StereoError::TooSmall {
        name: "disparity",
        shape: vec![h, w],
        expected: "a consistent shape".to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> WlsParams {
        WlsParams {
            lambda: 100.0,
            sigma_color: 5.0,
            iterations: 3,
            attenuation: 0.25,
        }
    }

    #[test]
    fn constant_disparity_stays_constant_and_holes_fill() {
        let mut d = Array2::<f32>::from_elem((20, 30), 7.5);
        d[[5, 5]] = f32::NAN;
        d[[10, 20]] = f32::NAN;
        let g = Array2::<u8>::from_shape_fn((20, 30), |(y, x)| ((x * 7 + y * 3) % 256) as u8);
        let out = wls_filter(d.view(), g.view(), params()).unwrap();
        assert!(out.iter().all(|&v| (v - 7.5).abs() < 1e-4), "{out:?}");
    }

    #[test]
    fn edges_of_the_guide_stop_the_smoothing() {
        // Two disparity plateaus with noise; the guide has an edge exactly where they meet.
        let (h, w) = (16, 40);
        let d = Array2::<f32>::from_shape_fn((h, w), |(y, x)| {
            let base = if x < 20 { 10.0 } else { 30.0 };
            base + if (x + y) % 2 == 0 { 1.0 } else { -1.0 }
        });
        let g = Array2::<u8>::from_shape_fn((h, w), |(_, x)| if x < 20 { 40 } else { 200 });
        let p = WlsParams {
            lambda: 1000.0,
            sigma_color: 2.0,
            iterations: 3,
            attenuation: 0.25,
        };
        let out = wls_filter(d.view(), g.view(), p).unwrap();
        for y in 0..h {
            assert!((out[[y, 5]] - 10.0).abs() < 0.2 && (out[[y, 34]] - 30.0).abs() < 0.2);
            assert!((out[[y, 19]] - 10.0).abs() < 0.5 && (out[[y, 20]] - 30.0).abs() < 0.5);
        }
    }

    #[test]
    fn bad_parameters_and_all_invalid() {
        let d = Array2::<f32>::from_elem((4, 4), f32::NAN);
        let g = Array2::<u8>::zeros((4, 4));
        assert!(wls_filter(d.view(), g.view(), params())
            .unwrap()
            .iter()
            .all(|v| v.is_nan()));
        for bad in [
            WlsParams {
                lambda: -1.0,
                ..params()
            },
            WlsParams {
                sigma_color: 0.0,
                ..params()
            },
            WlsParams {
                iterations: 0,
                ..params()
            },
            WlsParams {
                attenuation: 1.5,
                ..params()
            },
        ] {
            assert!(wls_filter(d.view(), g.view(), bad).is_err());
        }
        let g2 = Array2::<u8>::zeros((4, 5));
        assert!(wls_filter(d.view(), g2.view(), params()).is_err());
    }
}
