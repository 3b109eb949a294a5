//! Criterion benches of the hot kernels on a synthetic 640x480 textured pair (a smoothed
//! pseudo-random texture seen with an 11 px shift): SAD block matching, StereoBM and
//! StereoSGBM MODE_SGBM with cv2's typical parameters (Birchfield-Tomasi cost, no census).
//! `cargo bench` runs them; the Python side-by-side comparisons with cv2 are in bench/.

use criterion::{criterion_group, criterion_main, Criterion};
use ndarray::{Array2, Array3};
use std::hint::black_box;
use stereors::matching::block_matching::{sad_disparity, SadParams};
use stereors::matching::sgbm::{stereo_sgbm_with, SgbmParams, Workspace};
use stereors::matching::stereo_bm::{BmParams, ComputeOptions, StereoBm};

const H: usize = 480;
const W: usize = 640;
const SHIFT: usize = 11;

/// Left and right images: xorshift noise box-blurred over 3 columns, the right one shifted.
fn pair() -> (Array2<u8>, Array2<u8>) {
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let noise = Array2::from_shape_fn((H, W + SHIFT + 2), |_| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 56) as u32
    });
    let blur = |y: usize, x: usize| ((noise[[y, x]] + noise[[y, x + 1]] + noise[[y, x + 2]]) / 3) as u8;
    let left = Array2::from_shape_fn((H, W), |(y, x)| blur(y, x));
    let right = Array2::from_shape_fn((H, W), |(y, x)| blur(y, x + SHIFT));
    (left, right)
}

fn sad(c: &mut Criterion) {
    let (l, r) = pair();
    let p = SadParams { num_disparities: 64, block_size: 9, min_disparity: 0, subpixel: true };
    c.bench_function("sad_disparity 640x480 nd64 bs9", |b| {
        b.iter(|| sad_disparity(black_box(l.view()), black_box(r.view()), p))
    });
}

fn stereo_bm(c: &mut Criterion) {
    let (l, r) = pair();
    let bm = StereoBm::new();
    let p = BmParams { num_disparities: 64, block_size: 15, ..BmParams::default() };
    let opts = ComputeOptions { row_overflow: true, float_output: false };
    c.bench_function("StereoBM 640x480 nd64 bs15", |b| {
        b.iter(|| bm.compute(black_box(l.view()), black_box(r.view()), &p, opts))
    });
}

fn stereo_sgbm(c: &mut Criterion) {
    let (l, r) = pair();
    let (l3, r3) = (l.insert_axis(ndarray::Axis(2)), r.insert_axis(ndarray::Axis(2)));
    let (l3, r3): (Array3<u8>, Array3<u8>) = (l3.to_owned(), r3.to_owned());
    let bs = 5;
    let p = SgbmParams {
        min_disparity: 0,
        num_disparities: 64,
        block_size: bs,
        p1: 8 * bs * bs,
        p2: 32 * bs * bs,
        disp12_max_diff: 1,
        pre_filter_cap: 63,
        uniqueness_ratio: 10,
        speckle_window_size: 100,
        speckle_range: 2,
        mode: 0,
    };
    let mut ws = Workspace::default();
    c.bench_function("StereoSGBM MODE_SGBM 640x480 nd64 bs5", |b| {
        b.iter(|| stereo_sgbm_with(black_box(l3.view()), black_box(r3.view()), &p, &mut ws))
    });
}

criterion_group! {
    name = kernels;
    // the machine is shared: fewer, longer samples than criterion's default 100
    config = Criterion::default().sample_size(20);
    targets = sad, stereo_bm, stereo_sgbm
}
criterion_main!(kernels);
