//! Running box sums (the one place window sums over an image live): the sum of a `size` x
//! `size` window centred on each pixel, with replicate borders (rows and columns clamped to
//! the image), in exact integer arithmetic.

use ndarray::ArrayView2;

/// `out[y * w + x]` = sum of `src` over rows `clamp(y + i)` and columns `clamp(x + j)`,
/// `i, j` in `[-size/2, size/2]`. `size` is odd. `out` must hold `h * w` values.
pub fn box_sum_replicate(src: ArrayView2<u8>, size: usize, out: &mut [i32]) {
    let (h, w) = src.dim();
    if h == 0 || w == 0 {
        return;
    }
    let r = (size / 2) as i64;
    let clamp = |v: i64, n: usize| v.clamp(0, n as i64 - 1) as usize;
    // Column sums over the window rows, slid down the image.
    let mut col = vec![0i32; w];
    for i in -r..=r {
        let y = clamp(i, h);
        for (c, &v) in col.iter_mut().zip(src.row(y)) {
            *c += v as i32;
        }
    }
    for y in 0..h {
        if y > 0 {
            let (add, sub) = (clamp(y as i64 + r, h), clamp(y as i64 - r - 1, h));
            if add != sub {
                for ((c, &a), &s) in col.iter_mut().zip(src.row(add)).zip(src.row(sub)) {
                    *c += a as i32 - s as i32;
                }
            }
        }
        let row = &mut out[y * w..(y + 1) * w];
        let mut acc: i32 = (-r..=r).map(|j| col[clamp(j, w)]).sum();
        row[0] = acc;
        for x in 1..w {
            acc += col[clamp(x as i64 + r, w)] - col[clamp(x as i64 - r - 1, w)];
            row[x] = acc;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;

    #[test]
    fn matches_a_direct_sum() {
        let (h, w) = (7, 9);
        let img = Array2::from_shape_fn((h, w), |(y, x)| ((y * 31 + x * 17) % 251) as u8);
        for size in [1usize, 3, 5, 11, 21] {
            let mut out = vec![0; h * w];
            box_sum_replicate(img.view(), size, &mut out);
            let r = (size / 2) as i64;
            for y in 0..h as i64 {
                for x in 0..w as i64 {
                    let mut s = 0i32;
                    for i in -r..=r {
                        for j in -r..=r {
                            s += img[[
                                (y + i).clamp(0, h as i64 - 1) as usize,
                                (x + j).clamp(0, w as i64 - 1) as usize,
                            ]] as i32;
                        }
                    }
                    assert_eq!(out[(y as usize) * w + x as usize], s, "size {size} at ({y}, {x})");
                }
            }
        }
    }
}
