use super::*;
use ndarray::Array3;

fn texture(h: usize, w: usize, seed: u64) -> Array3<u8> {
    let mut s = seed;
    Array3::from_shape_fn((h, w, 1), |_| {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 56) as u8
    })
}

fn params(mode: i32) -> SgbmParams {
    SgbmParams {
        min_disparity: 0,
        num_disparities: 16,
        block_size: 3,
        p1: 72,
        p2: 288,
        disp12_max_diff: 1,
        pre_filter_cap: 63,
        uniqueness_ratio: 0,
        speckle_window_size: 0,
        speckle_range: 0,
        mode,
    }
}

#[test]
fn a_pure_shift_is_recovered_in_every_mode() {
    let (h, w, shift) = (24, 64, 5);
    let left = texture(h, w, 7);
    let right = Array3::from_shape_fn((h, w, 1), |(y, x, c)| left[[y, (x + shift).min(w - 1), c]]);
    for mode in 0..4 {
        let d = stereo_sgbm(left.view(), right.view(), &params(mode)).unwrap();
        let inner = d.slice(ndarray::s![4..h - 4, 24..w - 8]);
        let hits = inner
            .iter()
            .filter(|&&v| (v - 16 * shift as i16).abs() <= 8)
            .count();
        assert!(
            hits * 10 >= inner.len() * 9,
            "mode {mode}: {hits} of {}",
            inner.len()
        );
    }
}

#[test]
fn bad_arguments_are_errors_not_panics() {
    let a = texture(8, 40, 1);
    let b = texture(8, 41, 2);
    assert!(stereo_sgbm(a.view(), b.view(), &params(0)).is_err());
    let mut p = params(0);
    p.num_disparities = 0;
    assert!(stereo_sgbm(a.view(), a.view(), &p).is_err());
    p = params(2);
    p.uniqueness_ratio = 100;
    assert!(stereo_sgbm(a.view(), a.view(), &p).is_err());
    p = params(0);
    p.num_disparities = 32; // 40 - 32 <= blockSize/2 is fine, 40-40 is not
    p.block_size = 17;
    assert!(stereo_sgbm(a.view(), a.view(), &p).is_err());
}

#[test]
fn the_median_matches_a_sort() {
    let img = Array2::from_shape_fn((7, 9), |(y, x)| ((y * 31 + x * 17) % 23) as i16 - 11);
    let m = crate::median::median3(img.view());
    for y in 0..7usize {
        for x in 0..9usize {
            let mut v: Vec<i16> = (0..9)
                .map(|k| {
                    img[[
                        (y + k / 3).saturating_sub(1).min(6),
                        (x + k % 3).saturating_sub(1).min(8),
                    ]]
                })
                .collect();
            v.sort();
            assert_eq!(m[[y, x]], v[4]);
        }
    }
}
