//! 3x3 median filter of an int16 image with replicated borders (cv2.medianBlur, ksize 3).
//! In place, row by row.

use ndarray::ArrayViewMut2;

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

/// Filters `img` in place, keeping copies of only two source rows (the matchers' peak
/// memory stays at one disparity map). Rows are done in order; each is vectorised.
pub fn median3_in_place(mut img: ArrayViewMut2<i16>) {
    let (h, w) = img.dim();
    if h == 0 || w == 0 {
        return;
    }
    let mut above: Vec<i16> = img.row(0).to_vec();
    let mut current = vec![0i16; w];
    let mut below = vec![0i16; w];
    let mut out = vec![0i16; w];
    for y in 0..h {
        current.iter_mut().zip(img.row(y)).for_each(|(d, &s)| *d = s);
        let down = if y + 1 < h {
            below.iter_mut().zip(img.row(y + 1)).for_each(|(d, &s)| *d = s);
            &below
        } else {
            &current
        };
        let up = if y == 0 { &current } else { &above };
        median_row(up, &current, down, &mut out);
        img.row_mut(y).iter_mut().zip(&out).for_each(|(d, &s)| *d = s);
        std::mem::swap(&mut above, &mut current);
    }
}

crate::multiversion!(fn median_row(up: &[i16], mid: &[i16], down: &[i16], out: &mut [i16]) => median_row_body);

/// One output row from its three (border-replicated) source rows.
#[inline(always)]
fn median_row_body(up: &[i16], mid: &[i16], down: &[i16], out: &mut [i16]) {
    let w = out.len().min(up.len()).min(mid.len()).min(down.len());
    let at = |x: usize| {
        let (a, b) = (x.saturating_sub(1), (x + 1).min(w - 1));
        median9([up[a], up[x], up[b], mid[a], mid[x], mid[b], down[a], down[x], down[b]])
    };
    if w < 3 {
        for (x, o) in out.iter_mut().enumerate().take(w) {
            *o = at(x);
        }
        return;
    }
    out[0] = at(0);
    out[w - 1] = at(w - 1);
    // Interior: shifted slices of equal length, so the min/max network vectorises.
    let n = w - 2;
    let (u0, u1, u2) = (&up[..n], &up[1..n + 1], &up[2..n + 2]);
    let (m0, m1, m2) = (&mid[..n], &mid[1..n + 1], &mid[2..n + 2]);
    let (d0, d1, d2) = (&down[..n], &down[1..n + 1], &down[2..n + 2]);
    let o = &mut out[1..n + 1];
    for i in 0..n {
        o[i] = median9([u0[i], u1[i], u2[i], m0[i], m1[i], m2[i], d0[i], d1[i], d2[i]]);
    }
}
