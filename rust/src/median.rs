//! 3x3 median filter of an int16 image with replicated borders (cv2.medianBlur, ksize 3).
//! Rows are filtered in parallel stripes; every output pixel is a pure function of its
//! neighbourhood, so the thread count never changes the result.

use crate::parallel::{for_each_stripe, stripe_rows};
use ndarray::{Array2, ArrayView2};

#[inline(always)]
fn sort2(a: &mut i16, b: &mut i16) {
    let (lo, hi) = ((*a).min(*b), (*a).max(*b));
    *a = lo;
    *b = hi;
}

/// Median of 9 values with a fixed network (Paeth's), branch-free.
#[inline(always)]
fn median9(mut p: [i16; 9]) -> i16 {
    let [a, b, c, d, e, f, g, h, i] = &mut p;
    sort2(b, c);
    sort2(e, f);
    sort2(h, i);
    sort2(a, b);
    sort2(d, e);
    sort2(g, h);
    sort2(b, c);
    sort2(e, f);
    sort2(h, i);
    // max of the minima, min of the maxima, median of the medians
    let lo = (*a).max(*d).max(*g);
    let hi = (*c).min(*f).min(*i);
    let (mut x, mut y, mut z) = (*b, *e, *h);
    sort2(&mut x, &mut y);
    sort2(&mut y, &mut z);
    sort2(&mut x, &mut y);
    let mut m = [lo, y, hi];
    let [u, v, w] = &mut m;
    sort2(u, v);
    sort2(v, w);
    sort2(u, v);
    m[1]
}

pub fn median3(img: ArrayView2<i16>) -> Array2<i16> {
    let (h, w) = img.dim();
    let mut out = Array2::<i16>::zeros((h, w));
    if h == 0 || w == 0 {
        return out;
    }
    let Some(dst) = out.as_slice_mut() else {
        return out;
    };
    for_each_stripe(dst, w, stripe_rows(h, 3), |y0, stripe| {
        for (i, row) in stripe.chunks_mut(w).enumerate() {
            let y = y0 + i;
            let ys = [y.saturating_sub(1), y, (y + 1).min(h - 1)];
            for (x, o) in row.iter_mut().enumerate() {
                let xs = [x.saturating_sub(1), x, (x + 1).min(w - 1)];
                let mut p = [0i16; 9];
                for (k, v) in p.iter_mut().enumerate() {
                    *v = img[[ys[k / 3], xs[k % 3]]];
                }
                *o = median9(p);
            }
        }
    });
    out
}
