//! 3x3 median filter of an int16 image with replicated borders (cv2.medianBlur, ksize 3).
//! In place, in bands of rows.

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

/// Filters `img` in place, keeping copies of only a few source rows (the matchers' peak
/// memory stays at one disparity map). A contiguous image is cut into bands of rows that
/// run in parallel, each given copies of the source rows just outside it; each row is
/// vectorised. The result is a function of the source image alone, so it is the same on
/// any thread count.
pub fn median3_in_place(mut img: ArrayViewMut2<i16>) {
    let (h, w) = img.dim();
    if h == 0 || w == 0 {
        return;
    }
    // bands of at least 32 rows (fewer rows are not worth a thread)
    let bands = rayon::current_num_threads().min(h / 32).max(1);
    let Some(data) = img.as_slice_mut() else {
        // a strided view: filtered on a contiguous copy
        let mut rows: Vec<i16> = img.iter().copied().collect();
        median_bands(&mut rows, w, bands);
        img.iter_mut().zip(rows).for_each(|(d, s)| *d = s);
        return;
    };
    median_bands(data, w, bands);
}

/// `median3_in_place` on contiguous rows of `w`, in `bands` bands.
fn median_bands(data: &mut [i16], w: usize, bands: usize) {
    let h = data.len() / w;
    if bands <= 1 {
        return median_band(data, w, None, None);
    }
    let band_rows = h.div_ceil(bands);
    // each band's neighbour rows, copied before any band changes them
    let edges: Vec<(Option<Vec<i16>>, Option<Vec<i16>>)> = (0..h.div_ceil(band_rows))
        .map(|k| {
            let (a, b) = (k * band_rows, ((k + 1) * band_rows).min(h));
            let row = |y: usize| data[y * w..(y + 1) * w].to_vec();
            ((a > 0).then(|| row(a - 1)), (b < h).then(|| row(b)))
        })
        .collect();
    use rayon::prelude::*;
    data.par_chunks_mut(band_rows * w).zip(&edges).for_each(|(band, (up, down))| median_band(band, w, up.as_deref(), down.as_deref()));
}

/// The median of the rows `band` (rows of `w`) in place; `above` and `below` are the source
/// rows just outside it, None at the image's top and bottom (borders replicate).
fn median_band(band: &mut [i16], w: usize, above: Option<&[i16]>, below: Option<&[i16]>) {
    let h = band.len() / w;
    let mut prev: Vec<i16> = above.unwrap_or(&band[..w]).to_vec();
    let mut current = vec![0i16; w];
    let mut next = vec![0i16; w];
    let mut out = vec![0i16; w];
    for y in 0..h {
        current.copy_from_slice(&band[y * w..(y + 1) * w]);
        let down: &[i16] = if y + 1 < h {
            next.copy_from_slice(&band[(y + 1) * w..(y + 2) * w]);
            &next
        } else {
            below.unwrap_or(&current)
        };
        median_row(&prev, &current, down, &mut out);
        band[y * w..(y + 1) * w].copy_from_slice(&out);
        std::mem::swap(&mut prev, &mut current);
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
        for x in 0..w {
            out[x] = at(x);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_give_the_plain_median() {
        let mut seed = 1u64;
        let mut next = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 48) as i16 % 50
        };
        for (h, w) in [(1, 1), (1, 7), (5, 1), (31, 9), (64, 3), (97, 40), (200, 17)] {
            let src: Vec<i16> = (0..h * w).map(|_| next()).collect();
            let at = |y: i64, x: i64| src[(y.clamp(0, h as i64 - 1) as usize) * w + x.clamp(0, w as i64 - 1) as usize];
            let want: Vec<i16> = (0..h * w)
                .map(|i| {
                    let (y, x) = ((i / w) as i64, (i % w) as i64);
                    let mut v: Vec<i16> = (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (dy, dx))).map(|(dy, dx)| at(y + dy, x + dx)).collect();
                    v.sort();
                    v[4]
                })
                .collect();
            for bands in [1, 2, 3, 7] {
                let mut got = src.clone();
                median_bands(&mut got, w, bands);
                assert_eq!(got, want, "{h}x{w} in {bands} bands");
            }
        }
    }
}
