//! Grid reductions of an image into rows x cols cells (seed 000's 5 x 5 grid) and the
//! edge-depth substitution that feeds them (seed 000, equation 3).
//!
//! Cells split like numpy.array_split: along an axis of n pixels in k cells, the first n % k
//! cells are one pixel longer. NaN is ignored by every reduction; an all-NaN cell gives NaN
//! (min, max, mean) or 0 (count_finite). Mean sums in f64 in row-major order.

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
    let mut out = Array2::<f64>::zeros((rows, cols));
    for i in 0..rows {
        for j in 0..cols {
            let cell = values.slice(ndarray::s![
                cell_start(h, rows, i)..cell_start(h, rows, i + 1),
                cell_start(w, cols, j)..cell_start(w, cols, j + 1)
            ]);
            let mut acc = match how {
                Reduce::Min => f64::INFINITY,
                Reduce::Max => f64::NEG_INFINITY,
                Reduce::Mean | Reduce::CountFinite => 0.0,
            };
            let mut count = 0usize;
            for v in cell.iter().map(|v| v.to_f64()).filter(|v| !v.is_nan()) {
                count += 1;
                match how {
                    Reduce::Min => acc = acc.min(v),
                    Reduce::Max => acc = acc.max(v),
                    Reduce::Mean => acc += v,
                    Reduce::CountFinite => acc += v.is_finite() as u8 as f64,
                }
            }
            out[[i, j]] = match how {
                Reduce::CountFinite => acc,
                _ if count == 0 => f64::NAN,
                Reduce::Mean => acc / count as f64,
                _ => acc,
            };
        }
    }
    Ok(out)
}

/// Depth where `edges` is true and the depth is finite, `far` everywhere else.
pub fn edge_depth(depth: ArrayView2<f32>, edges: ArrayView2<bool>, far: f32) -> Result<Array2<f32>> {
    crate::error::same_shape("depth", depth.dim(), "edges", edges.dim())?;
    let (h, w) = depth.dim();
    let mut out = Array2::<f32>::zeros((h, w));
    let d = depth.as_standard_layout();
    let e = edges.as_standard_layout();
    let (d, e) = (d.as_slice().unwrap_or(&[]), e.as_slice().unwrap_or(&[]));
    let dst = out.as_slice_mut().expect("a new array is contiguous");
    for_each_stripe(dst, w, STRIPE_ROWS * 4, |y0, stripe| {
        let s = y0 * w;
        for ((o, &z), &edge) in stripe.iter_mut().zip(&d[s..]).zip(&e[s..]) {
            *o = if edge && z.is_finite() { z } else { far };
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
        assert_eq!((0..=3).map(|i| cell_start(10, 3, i)).collect::<Vec<_>>(), vec![0, 4, 7, 10]);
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
        let e = array![[true, true], [false, true]];
        let z = edge_depth(v.view(), e.view(), 5.0).unwrap();
        assert_eq!(z, array![[5.0, 2.0], [5.0, 5.0]]);
    }
}
