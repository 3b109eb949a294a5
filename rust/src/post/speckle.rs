//! Speckle removal (cv2.filterSpeckles): 4-connected blobs of similar disparity that are at
//! most `max_size` pixels are painted `new_val`. Two neighbours belong to one blob iff neither
//! is `new_val` and their values differ by at most `max_diff` (same units as the image, e.g.
//! 1/16 px for StereoBM output). The relation is symmetric, so the result does not depend on
//! the scan order. Shared by StereoBM and StereoSGBM; single-threaded (a flood fill).

use crate::error::{Result, StereoError};
use ndarray::ArrayViewMut2;

/// Pixel types the filter accepts (cv2: CV_16SC1 and CV_8UC1).
pub trait SpeckleValue: Copy + PartialEq + Send + Sync {
    fn widen(self) -> i64;
}
impl SpeckleValue for i16 {
    #[inline(always)]
    fn widen(self) -> i64 {
        self as i64
    }
}
impl SpeckleValue for u8 {
    #[inline(always)]
    fn widen(self) -> i64 {
        self as i64
    }
}

/// Reusable buffers of the flood fill (kept by a matcher between calls).
#[derive(Default)]
pub struct SpeckleScratch {
    label: Vec<u32>,
    small: Vec<bool>,
    stack: Vec<u32>,
}

/// Filters `img` in place. `max_diff` < 0 makes every pixel its own blob.
pub fn filter_speckles<T: SpeckleValue>(
    img: ArrayViewMut2<T>,
    new_val: T,
    max_size: i64,
    max_diff: i64,
    scratch: &mut SpeckleScratch,
) -> Result<()> {
    filter_speckles_with(img, new_val, max_size, max_diff, None, scratch)
}

/// [`filter_speckles`] with the per-pixel labels in `labels` (any contents; at least one
/// per pixel, or the scratch's own are used) in place of the scratch's own: a caller holding a large idle buffer lends it, as cv2's
/// StereoSGBM lends its matcher buffer, so the filter adds no memory of its own.
pub fn filter_speckles_with<T: SpeckleValue>(
    mut img: ArrayViewMut2<T>,
    new_val: T,
    max_size: i64,
    max_diff: i64,
    labels: Option<&mut [u32]>,
    scratch: &mut SpeckleScratch,
) -> Result<()> {
    let (h, w) = img.dim();
    if h == 0 || w == 0 {
        return Ok(());
    }
    // The labels and the flood-fill stack (one entry per pixel at worst).
    crate::budget::reserve(crate::budget::image_bytes((h, w), 4 + 8), "the speckle labels")?;
    // Pixel indices and labels are u32.
    let n = match h.checked_mul(w) {
        Some(n) if n < u32::MAX as usize => n,
        _ => {
            return Err(StereoError::TooSmall {
                name: "img",
                shape: vec![h, w],
                expected: "fewer than 2**32 pixels".into(),
            })
        }
    };
    let SpeckleScratch { label, small, stack } = scratch;
    let labels = match labels {
        Some(l) if l.len() >= n => {
            l[..n].fill(0);
            &mut l[..n]
        }
        _ => {
            label.clear();
            label.resize(n, 0);
            &mut label[..]
        }
    };
    let mut run = |data: &mut [T]| fill(data, w, new_val, max_size, max_diff, labels, small, stack);
    match img.as_slice_mut() {
        Some(data) => run(data),
        None => {
            // A strided view is filtered on a contiguous copy, then written back.
            let mut data: Vec<T> = img.iter().copied().collect();
            run(&mut data);
            img.iter_mut().zip(data).for_each(|(dst, src)| *dst = src);
        }
    }
    Ok(())
}

/// The flood fill over `data` (rows of `w`), with `label` zeroed, one per pixel.
#[allow(clippy::too_many_arguments)]
fn fill<T: SpeckleValue>(
    data: &mut [T],
    w: usize,
    new_val: T,
    max_size: i64,
    max_diff: i64,
    label: &mut [u32],
    small: &mut Vec<bool>,
    stack: &mut Vec<u32>,
) {
    let n = data.len();
    let h = n / w;
    small.clear();
    small.push(false); // label 0 = not yet visited
    let mut next_label: u32 = 1;
    for start in 0..n {
        if data[start] == new_val {
            continue;
        }
        if label[start] != 0 {
            if small[label[start] as usize] {
                data[start] = new_val;
            }
            continue;
        }
        let lab = next_label;
        next_label += 1;
        label[start] = lab;
        stack.clear();
        stack.push(start as u32);
        let mut count: i64 = 0;
        while let Some(p) = stack.pop() {
            count += 1;
            let p = p as usize;
            let (y, x) = (p / w, p % w);
            let v = data[p].widen();
            let mut visit = |q: usize| {
                if label[q] == 0 && data[q] != new_val && (data[q].widen() - v).abs() <= max_diff {
                    label[q] = lab;
                    stack.push(q as u32);
                }
            };
            if y > 0 {
                visit(p - w);
            }
            if y + 1 < h {
                visit(p + w);
            }
            if x > 0 {
                visit(p - 1);
            }
            if x + 1 < w {
                visit(p + 1);
            }
        }
        let is_small = count <= max_size;
        small.push(is_small);
        if is_small {
            data[start] = new_val;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{arr2, Array2};

    #[test]
    fn lent_labels_with_old_contents_give_the_same_result() {
        let img = Array2::from_shape_fn((9, 13), |(y, x)| ((y * 7 + x * 3) % 5) as i16 * 4);
        let mut own = img.clone();
        filter_speckles(own.view_mut(), 0, 3, 4, &mut SpeckleScratch::default()).unwrap();
        for lent_len in [img.len(), img.len() + 5, img.len() - 1] {
            let mut lent = vec![0xdead_beef_u32; lent_len];
            let mut got = img.clone();
            filter_speckles_with(got.view_mut(), 0, 3, 4, Some(&mut lent), &mut SpeckleScratch::default()).unwrap();
            assert_eq!(got, own, "lent {lent_len}");
        }
        assert_ne!(own, img, "the case must filter something");
    }

    #[test]
    fn small_blobs_go_large_ones_stay() {
        let mut a = arr2(&[[5i16, 5, 0, 9], [5, 5, 0, 0], [0, 0, 0, 7]]);
        filter_speckles(a.view_mut(), 0, 1, 0, &mut SpeckleScratch::default()).unwrap();
        assert_eq!(a, arr2(&[[5, 5, 0, 0], [5, 5, 0, 0], [0, 0, 0, 0]]));
    }

    #[test]
    fn max_diff_links_close_values() {
        let mut a = arr2(&[[10i16, 12, 14, 30]]);
        filter_speckles(a.view_mut(), -1, 2, 2, &mut SpeckleScratch::default()).unwrap();
        assert_eq!(a, arr2(&[[10, 12, 14, -1]]));
        let mut b = arr2(&[[10i16, 10]]);
        filter_speckles(b.view_mut(), -1, 1, -1, &mut SpeckleScratch::default()).unwrap();
        assert_eq!(b, arr2(&[[-1, -1]]));
    }

    #[test]
    fn strided_views_are_filtered_in_place() {
        let mut a = Array2::<u8>::zeros((4, 6));
        a[[0, 0]] = 3;
        a[[2, 4]] = 3;
        a[[2, 2]] = 3;
        let mut t = a.clone().reversed_axes();
        filter_speckles(t.view_mut(), 0, 0, 0, &mut SpeckleScratch::default()).unwrap();
        assert!(t.iter().all(|&v| v == 3 || v == 0));
        filter_speckles(t.view_mut(), 0, 1, 0, &mut SpeckleScratch::default()).unwrap();
        assert!(t.iter().all(|&v| v == 0));
    }
}
