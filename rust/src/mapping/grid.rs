//! Grid reductions of an image into rows x cols cells ("Grid-Edge-Depth Map Building": 5 x 5) and the
//! edge-depth substitution that feeds them (the GED paper, equation 3).
//!
//! Cells split like numpy.array_split: along an axis of n pixels in k cells, the first n % k
//! cells are one pixel longer. NaN is ignored by every reduction; an all-NaN cell gives NaN
//! (min, max, mean) or 0 (count_finite). Mean sums in f64 in eight fixed lanes per cell.

use crate::error::{Result, StereoError};
use crate::parallel::{for_each_stripe, STRIPE_ROWS};
use ndarray::{Array2, ArrayView2};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reduce {
    Min,
    Max,
    Mean,
    CountFinite,
}

/// A float sample that can be reduced.
pub trait Sample: Copy + Send + Sync {
    fn to_f64(self) -> f64;
}
impl Sample for f32 {
    fn to_f64(self) -> f64 {
        self as f64
    }
}
impl Sample for f64 {
    fn to_f64(self) -> f64 {
        self
    }
}

/// Start of cell `i` of `k` along an axis of `n` (numpy.array_split boundaries).
pub fn cell_start(n: usize, k: usize, i: usize) -> usize {
    i * (n / k) + i.min(n % k)
}

/// Lanes of the per-cell accumulators: independent partial results let the compiler use
/// SIMD (a single running min or sum is a serial chain). The lane count and the order in
/// which lanes are combined are fixed, so the answer never depends on threads.
const LANES: usize = 8;

#[derive(Clone, Copy)]
struct Acc {
    val: [f64; LANES],
    count: [u32; LANES],
}

impl Acc {
    fn new(how: Reduce) -> Self {
        let v = match how {
            Reduce::Min => f64::INFINITY,
            Reduce::Max => f64::NEG_INFINITY,
            Reduce::Mean | Reduce::CountFinite => 0.0,
        };
        Acc {
            val: [v; LANES],
            count: [0; LANES],
        }
    }

    /// Folds one contiguous run of a cell's row into the lanes. The reduction is chosen
    /// outside the loops so each loop is a straight vectorisable body.
    #[inline(always)]
    fn add<T: Sample>(&mut self, run: &[T], how: Reduce) {
        match how {
            // f64::min/max return the other operand when one is NaN: NaN is ignored.
            Reduce::Min => self.fold(run, |acc, v| acc.min(v)),
            Reduce::Max => self.fold(run, |acc, v| acc.max(v)),
            Reduce::Mean => self.fold(run, |acc, v| acc + if v.is_nan() { 0.0 } else { v }),
            Reduce::CountFinite => self.fold(run, |acc, v| acc + v.is_finite() as u8 as f64),
        }
    }

    #[inline(always)]
    fn fold<T: Sample>(&mut self, run: &[T], f: impl Fn(f64, f64) -> f64) {
        let chunks = run.chunks_exact(LANES);
        let tail = chunks.remainder();
        for c in chunks {
            for (l, v) in c.iter().enumerate() {
                let v = v.to_f64();
                self.val[l] = f(self.val[l], v);
                self.count[l] += (!v.is_nan()) as u32;
            }
        }
        for (l, v) in tail.iter().enumerate() {
            let v = v.to_f64();
            self.val[l] = f(self.val[l], v);
            self.count[l] += (!v.is_nan()) as u32;
        }
    }

    fn finish(&self, how: Reduce) -> f64 {
        let n: u64 = self.count.iter().map(|&c| c as u64).sum();
        match how {
            Reduce::CountFinite => self.val.iter().sum::<f64>(),
            _ if n == 0 => f64::NAN,
            Reduce::Min => self.val.iter().copied().fold(f64::INFINITY, f64::min),
            Reduce::Max => self.val.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Reduce::Mean => self.val.iter().sum::<f64>() / n as f64,
        }
    }
}

/// One band of cells: `band_rows` holds its image rows, `cells` its outputs left to right.
#[inline(always)]
fn reduce_band<T: Sample>(band_rows: &[T], w: usize, how: Reduce, cells: &mut [f64]) {
    let cols = cells.len();
    let mut acc = vec![Acc::new(how); cols];
    for row in band_rows.chunks_exact(w) {
        for (j, a) in acc.iter_mut().enumerate() {
            a.add(&row[cell_start(w, cols, j)..cell_start(w, cols, j + 1)], how);
        }
    }
    for (c, a) in cells.iter_mut().zip(&acc) {
        *c = a.finish(how);
    }
}

crate::multiversion!(fn reduce_band_simd<T: Sample>(band_rows: &[T], w: usize, how: Reduce, cells: &mut [f64]) => reduce_band);

pub fn grid_reduce<T: Sample>(values: ArrayView2<T>, rows: usize, cols: usize, how: Reduce) -> Result<Array2<f64>> {
    let (h, w) = values.dim();
    for (name, k, n) in [("rows", rows, h), ("cols", cols, w)] {
        if k == 0 || k > n {
            return Err(StereoError::InvalidParameter {
                name,
                value: k.to_string(),
                expected: if name == "rows" {
                    "between 1 and the image height"
                } else {
                    "between 1 and the image width"
                },
            });
        }
    }
    let src = values.as_standard_layout();
    let src = src.as_slice().unwrap_or(&[]);
    let mut out = Array2::<f64>::zeros((rows, cols));
    let dst = out.as_slice_mut().expect("a new array is contiguous");
    // One task per band of cells; each walks its image rows once, left to right.
    for_each_stripe(dst, cols, 1, |band, cells| {
        let band_rows = &src[cell_start(h, rows, band) * w..cell_start(h, rows, band + 1) * w];
        reduce_band_simd(band_rows, w, how, cells);
    });
    Ok(out)
}

#[inline(always)]
fn edge_depth_rows(depth: &[f32], edges: &[u8], far: f32, out: &mut [f32]) {
    for ((o, &z), &edge) in out.iter_mut().zip(depth).zip(edges) {
        // `&`, not `&&`: no branch per pixel, so the loop vectorises.
        *o = if (edge != 0) & z.is_finite() { z } else { far };
    }
}

crate::multiversion!(fn edge_depth_rows_simd(depth: &[f32], edges: &[u8], far: f32, out: &mut [f32]) => edge_depth_rows);

/// Depth where `edges` is non-zero and the depth is finite, `far` everywhere else.
/// `edges` is a mask of 0 / non-zero bytes (numpy bool viewed as uint8, or cv2's 0 / 255).
pub fn edge_depth(depth: ArrayView2<f32>, edges: ArrayView2<u8>, far: f32) -> Result<Array2<f32>> {
    crate::error::same_shape("depth", depth.dim(), "edges", edges.dim())?;
    let (h, w) = depth.dim();
    crate::budget::reserve(crate::budget::image_bytes((h, w), 9), "the edge depth map")?;
    let mut out = Array2::<f32>::zeros((h, w));
    let d = depth.as_standard_layout();
    let e = edges.as_standard_layout();
    let (d, e) = (d.as_slice().unwrap_or(&[]), e.as_slice().unwrap_or(&[]));
    let dst = out.as_slice_mut().expect("a new array is contiguous");
    for_each_stripe(dst, w, STRIPE_ROWS * 4, |y0, stripe| {
        let (s, n) = (y0 * w, stripe.len());
        edge_depth_rows_simd(&d[s..s + n], &e[s..s + n], far, stripe);
    });
    Ok(out)
}

/// Per cell, the k-th smallest (k >= 1) non-NaN value, NaN when the cell holds fewer: a
/// minimum that ignores up to k - 1 isolated outliers (the robust GED cell value).
pub fn grid_kth_smallest<T: Sample>(values: ArrayView2<T>, rows: usize, cols: usize, k: usize) -> Result<Array2<f64>> {
    if k == 0 {
        return Err(StereoError::InvalidParameter {
            name: "k",
            value: "0".into(),
            expected: "at least 1",
        });
    }
    let (h, w) = values.dim();
    for (name, n, size) in [("rows", rows, h), ("cols", cols, w)] {
        if n == 0 || n > size {
            return Err(StereoError::InvalidParameter {
                name,
                value: n.to_string(),
                expected: if name == "rows" {
                    "between 1 and the image height"
                } else {
                    "between 1 and the image width"
                },
            });
        }
    }
    let src = values.as_standard_layout();
    let src = src.as_slice().unwrap_or(&[]);
    let mut out = Array2::<f64>::zeros((rows, cols));
    let dst = out.as_slice_mut().expect("a new array is contiguous");
    for_each_stripe(dst, cols, 1, |band, cells| {
        let (y0, y1) = (cell_start(h, rows, band), cell_start(h, rows, band + 1));
        let mut buf = Vec::new();
        for (j, c) in cells.iter_mut().enumerate() {
            let (x0, x1) = (cell_start(w, cols, j), cell_start(w, cols, j + 1));
            buf.clear();
            for y in y0..y1 {
                buf.extend(
                    src[y * w + x0..y * w + x1]
                        .iter()
                        .map(|v| v.to_f64())
                        .filter(|v| !v.is_nan()),
                );
            }
            *c = if buf.len() < k {
                f64::NAN
            } else {
                *buf.select_nth_unstable_by(k - 1, f64::total_cmp).1
            };
        }
    });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn cells_split_like_array_split() {
        assert_eq!(
            (0..=3).map(|i| cell_start(10, 3, i)).collect::<Vec<_>>(),
            vec![0, 4, 7, 10]
        );
        let v = Array2::from_shape_fn((5, 7), |(y, x)| (y * 7 + x) as f32);
        let m = grid_reduce(v.view(), 2, 3, Reduce::Min).unwrap();
        assert_eq!(m, array![[0.0, 3.0, 5.0], [21.0, 24.0, 26.0]]);
        let c = grid_reduce(v.view(), 5, 7, Reduce::CountFinite).unwrap();
        assert!(c.iter().all(|&n| n == 1.0));
        assert!(grid_reduce(v.view(), 6, 1, Reduce::Min).is_err());
        assert!(grid_reduce(v.view(), 1, 0, Reduce::Min).is_err());
    }

    #[test]
    fn nan_is_ignored_and_edges_pick_depth() {
        let v = array![[f32::NAN, 2.0], [f32::NAN, f32::INFINITY]];
        let mean = grid_reduce(v.view(), 1, 2, Reduce::Mean).unwrap();
        assert!(mean[[0, 0]].is_nan());
        assert_eq!(mean[[0, 1]], f64::INFINITY);
        let count = grid_reduce(v.view(), 1, 2, Reduce::CountFinite).unwrap();
        assert_eq!(count, array![[0.0, 1.0]]);
        let e = array![[1u8, 255], [0, 1]];
        let z = edge_depth(v.view(), e.view(), 5.0).unwrap();
        assert_eq!(z, array![[5.0, 2.0], [5.0, 5.0]]);
    }

    #[test]
    fn kth_smallest_skips_outliers() {
        let v = array![[9.0f32, 1.0, 7.0, 7.0], [f32::NAN, 3.0, 7.0, f32::NAN]];
        assert_eq!(grid_kth_smallest(v.view(), 1, 2, 1).unwrap(), array![[1.0, 7.0]]);
        assert_eq!(grid_kth_smallest(v.view(), 1, 2, 2).unwrap(), array![[3.0, 7.0]]);
        let four = grid_kth_smallest(v.view(), 1, 2, 4).unwrap();
        assert!(four[[0, 0]].is_nan() && four[[0, 1]].is_nan());
        assert!(grid_kth_smallest(v.view(), 1, 2, 0).is_err());
        assert!(grid_kth_smallest(v.view(), 3, 2, 1).is_err());
    }
}
