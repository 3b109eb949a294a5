use super::*;
use ndarray::Array3;

fn texture(h: usize, w: usize, seed: u64) -> Array3<u8> {
    let mut s = seed;
    Array3::from_shape_fn((h, w, 1), |_| {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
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
        let hits = inner.iter().filter(|&&v| (v - 16 * shift as i16).abs() <= 8).count();
        assert!(hits * 10 >= inner.len() * 9, "mode {mode}: {hits} of {}", inner.len());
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
    let mut m = img.clone();
    crate::post::median::median3_in_place(m.view_mut());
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

#[test]
fn the_avx2_and_portable_builds_of_a_path_give_identical_numbers() {
    // `horizontal` dispatches to its AVX2 build where the CPU has it; the loop below runs
    // the same step compiled for the baseline target. Saturating costs and penalties
    // included, and a disparity count with a scalar tail.
    let mut seed = 99u64;
    let mut next = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 33) as i64
    };
    for &(nd, p1, p2) in &[(64usize, 72i32, 288i32), (24, 16000, 64000), (13, 5, 30000)] {
        let w1 = 37;
        let c: Vec<i16> = (0..w1 * nd)
            .map(|_| (next() % 40000 - 5000).clamp(-32768, 32767) as i16)
            .collect();
        let pen = path::Penalties {
            p1,
            p2,
            saturating_casts: false,
            simd_len: nd - nd % 8,
        };
        let mut s_simd = vec![0i16; w1 * nd];
        paths_rows::horizontal(&c, &mut s_simd, nd, true, &pen, &mut Vec::new());
        let mut s_plain = vec![0i16; w1 * nd];
        let (mut prev, mut cur) = (vec![0i16; nd + 2], vec![0i16; nd + 2]);
        path::reset_row(&mut prev);
        path::reset_row(&mut cur);
        let mut m = 0i16;
        for x in 0..w1 {
            m = path::step(
                &prev,
                m,
                &c[x * nd..(x + 1) * nd],
                &mut cur,
                Some(&mut s_plain[x * nd..(x + 1) * nd]),
                &pen,
            );
            std::mem::swap(&mut prev, &mut cur);
        }
        assert_eq!(s_simd, s_plain, "nd {nd}");
    }
}
