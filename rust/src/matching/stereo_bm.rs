//! StereoBM, bit-identical to cv2.StereoBM of OpenCV 5.1.0 (docs/dropins.md
//! section 2): prefilter, SAD block matching with texture and uniqueness tests and parabolic
//! sub-pixel refinement, left-right check, valid-region masking and speckle removal.
//!
//! Output: int16 disparities in 1/16 px; FILTERED = 16 (min_disparity - 1) marks invalid
//! pixels. Optionally also float32 pixels (1/256 px resolution, NaN where invalid).
//! Rows are split into stripes for rayon; every stripe reads its own window context, so the
//! numbers do not depend on the stripe or thread count.
//!
//! Where OpenCV is undefined or racy (docs/dropins.md §2.12 b-f) this computes the intended result: true
//! costs for the left-right check in the 32-bit kernel, FILTERED (not uninitialised) rows
//! outside a custom ROI, no int overflow in the uniqueness test. The deterministic part of the
//! minDisparity > 0 row overflow (2.12 a) is reproduced when `row_overflow` is asked for.

use crate::error::{Result, StereoError};
use crate::matching::bm_rows::{Match, RowCtx, RowSums};
use crate::matching::prefilter;
use crate::matching::roi::{valid_disparity_roi, Rect};
use crate::parallel::{for_each_stripe_with, stripe_rows};
use crate::post::speckle::{filter_speckles, SpeckleScratch};
use crate::post::validate_disparity::{validate_row, ValidateScratch};
use ndarray::{Array2, ArrayView2};
use std::sync::Mutex;

pub const PREFILTER_NORMALIZED_RESPONSE: i32 = 0;
pub const PREFILTER_XSOBEL: i32 = 1;

/// cv2.StereoBM's parameters, with its getter names and defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BmParams {
    pub num_disparities: i32,
    pub block_size: i32,
    pub min_disparity: i32,
    pub prefilter_type: i32,
    pub prefilter_size: i32,
    pub prefilter_cap: i32,
    pub texture_threshold: i32,
    pub uniqueness_ratio: i32,
    pub speckle_window_size: i32,
    pub speckle_range: i32,
    pub disp12_max_diff: i32,
    pub roi1: Rect,
    pub roi2: Rect,
}

impl Default for BmParams {
    fn default() -> Self {
        BmParams {
            num_disparities: 64,
            block_size: 21,
            min_disparity: 0,
            prefilter_type: PREFILTER_XSOBEL,
            prefilter_size: 9,
            prefilter_cap: 31,
            texture_threshold: 10,
            uniqueness_ratio: 15,
            speckle_window_size: 0,
            speckle_range: 0,
            disp12_max_diff: -1,
            roi1: Rect::default(),
            roi2: Rect::default(),
        }
    }
}

/// How the output will be used.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ComputeOptions {
    /// Reproduce cv2's minDisparity > 0 overflow into the row below the valid region (what cv2
    /// does when its output rows are contiguous).
    pub row_overflow: bool,
    /// Also return float32 disparities in pixels (1/256 px steps, NaN where invalid).
    pub float_output: bool,
}

pub struct BmOutput {
    pub disparity: Array2<i16>,
    pub disparity_px: Option<Array2<f32>>,
}

fn invalid(name: &'static str, value: i32, expected: &'static str) -> StereoError {
    StereoError::InvalidParameter {
        name,
        value: value.to_string(),
        expected,
    }
}

/// The checks of cv2's compute, in its order (the Python layer raises cv2's own messages first).
pub fn check(left: &ArrayView2<u8>, right: &ArrayView2<u8>, p: &BmParams) -> Result<()> {
    crate::error::same_shape("left", left.dim(), "right", right.dim())?;
    let odd_in = |v: i32, lo: i32, hi: i32| v >= lo && v <= hi && v % 2 == 1;
    if p.prefilter_type != PREFILTER_NORMALIZED_RESPONSE && p.prefilter_type != PREFILTER_XSOBEL {
        return Err(invalid("preFilterType", p.prefilter_type, "0 or 1"));
    }
    if !odd_in(p.prefilter_size, 5, 255) {
        return Err(invalid("preFilterSize", p.prefilter_size, "odd, within 5..255"));
    }
    if !(1..=63).contains(&p.prefilter_cap) {
        return Err(invalid("preFilterCap", p.prefilter_cap, "within 1..63"));
    }
    let (h, w) = left.dim();
    if !odd_in(p.block_size, 5, 255) || p.block_size as usize >= h.min(w) {
        return Err(invalid(
            "blockSize",
            p.block_size,
            "odd, within 5..255 and smaller than the image",
        ));
    }
    if p.num_disparities <= 0 || p.num_disparities % 16 != 0 {
        return Err(invalid(
            "numDisparities",
            p.num_disparities,
            "positive and divisible by 16",
        ));
    }
    if p.texture_threshold < 0 {
        return Err(invalid("textureThreshold", p.texture_threshold, "non-negative"));
    }
    if p.uniqueness_ratio < 0 {
        return Err(invalid("uniquenessRatio", p.uniqueness_ratio, "non-negative"));
    }
    Ok(())
}

/// Per-stripe scratch.
#[derive(Default)]
struct Stripe {
    sums: RowSums,
    decisions: Vec<Option<Match>>,
    cost: Vec<i32>,
    fine: Vec<i32>,
    overflow: Vec<i16>,
    overflow_fine: Vec<i32>,
    validate: ValidateScratch,
}

/// Per-call buffers, kept in the matcher's pool between calls.
#[derive(Default)]
struct Workspace {
    left: Vec<u8>,
    right: Vec<u8>,
    box_left: Vec<i32>,
    box_right: Vec<i32>,
    lcol: Vec<u32>,
    rcol: Vec<u32>,
    stripes: Vec<Stripe>,
    speckle: SpeckleScratch,
}

/// A matcher: parameters are passed per call; the object only keeps a pool of buffers, so any
/// number of threads may call `compute` on one matcher at once (each call takes its own
/// workspace from the pool, or a new one).
#[derive(Default)]
pub struct StereoBm {
    pool: Mutex<Vec<Workspace>>,
}

impl StereoBm {
    pub fn new() -> Self {
        Self::default()
    }

    /// Disparity of `left` against `right`. `Ok(None)` when the valid region is empty, where
    /// cv2 writes nothing at all into its output.
    pub fn compute(
        &self,
        left: ArrayView2<u8>,
        right: ArrayView2<u8>,
        p: &BmParams,
        opts: ComputeOptions,
    ) -> Result<Option<BmOutput>> {
        check(&left, &right, p)?;
        // The disparity, its 1/256 px values and float copy, the costs and pre-filtered images.
        crate::budget::reserve(
            crate::budget::image_bytes(left.dim(), 2 + 4 + 4 + 4 + 2),
            "the disparity map",
        )?;
        let mut ws = self
            .pool
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .pop()
            .unwrap_or_default();
        let out = run(&mut ws, left, right, p, opts);
        self.pool.lock().unwrap_or_else(|e| e.into_inner()).push(ws);
        out
    }
}

fn sat16(v: i64) -> i16 {
    v.clamp(i16::MIN as i64, i16::MAX as i64) as i16
}

/// Float pixels from the x16 map and the 1/256 values: NaN where FILTERED.
fn to_pixels(disp: &[i16], fine: &[i32], filtered: i16, (h, w): (usize, usize)) -> Array2<f32> {
    let v = disp
        .iter()
        .zip(fine)
        .map(|(&d, &f)| if d == filtered { f32::NAN } else { f as f32 / 256.0 })
        .collect();
    Array2::from_shape_vec((h, w), v).unwrap_or_else(|_| Array2::from_elem((h, w), f32::NAN))
}

/// Writes decisions as OpenCV stores them: the x16 value (a C cast to int16, which wraps only
/// for extreme disparities), the cost, and optionally the 1/256 px value.
fn store_decisions(
    decisions: &[Option<Match>],
    max_disp: i64,
    filtered: i16,
    out: &mut [i16],
    cost: &mut [i32],
    fine: Option<&mut [i32]>,
) {
    match fine {
        None => {
            for ((m, o), c) in decisions.iter().zip(out.iter_mut()).zip(cost.iter_mut()) {
                match m {
                    Some(m) => {
                        *o = ((m.fine(max_disp) + 15) >> 4) as i16;
                        *c = m.cost as i32;
                    }
                    None => *o = filtered,
                }
            }
        }
        Some(fine) => {
            for (((m, o), c), f) in decisions
                .iter()
                .zip(out.iter_mut())
                .zip(cost.iter_mut())
                .zip(fine.iter_mut())
            {
                match m {
                    Some(m) => {
                        *f = m.fine(max_disp) as i32;
                        *o = ((*f as i64 + 15) >> 4) as i16;
                        *c = m.cost as i32;
                    }
                    None => *o = filtered,
                }
            }
        }
    }
}

fn shape_error(h: usize, w: usize) -> StereoError {
    StereoError::TooSmall {
        name: "left",
        shape: vec![h, w],
        expected: "an image whose pixels can be counted".into(),
    }
}

fn run(
    ws: &mut Workspace,
    left: ArrayView2<u8>,
    right: ArrayView2<u8>,
    p: &BmParams,
    opts: ComputeOptions,
) -> Result<Option<BmOutput>> {
    let (h, w) = left.dim();
    let (nd, md) = (p.num_disparities as i64, p.min_disparity as i64);
    let bs = p.block_size as usize;
    let max_disp = md + nd - 1;
    let (lofs, rofs) = (max_disp.max(0), (-max_disp).max(0));
    let width1 = w as i64 - rofs - nd + 1;
    let filtered = sat16(16 * (md - 1));
    let all_filtered = || BmOutput {
        disparity: Array2::from_elem((h, w), filtered),
        disparity_px: opts.float_output.then(|| Array2::from_elem((h, w), f32::NAN)),
    };
    if lofs >= w as i64 || rofs >= w as i64 || width1 < 1 {
        return Ok(Some(all_filtered()));
    }
    let (lofs, width1, nd_u) = (lofs as usize, width1 as usize, nd as usize);

    let full = Rect::new(0, 0, w as i64, h as i64);
    let r1 = if p.roi1.is_empty() { full } else { p.roi1 };
    let r2 = if p.roi2.is_empty() { full } else { p.roi2 };
    let v = valid_disparity_roi(r1, r2, md, nd, bs as i64).intersect(&full);
    if v.is_empty() {
        return Ok(None);
    }
    let (x0, x1, y0, y1) = (
        v.x as usize,
        (v.x + v.width) as usize,
        v.y as usize,
        (v.y + v.height) as usize,
    );

    let cap = p.prefilter_cap as u8;
    let Workspace {
        left: pl,
        right: pr,
        box_left,
        box_right,
        lcol,
        rcol,
        stripes,
        speckle,
    } = ws;
    for buf in [&mut *pl, &mut *pr] {
        buf.clear();
        buf.resize(h * w, 0);
    }
    let pfs = p.prefilter_size as usize;
    let xsobel = p.prefilter_type == PREFILTER_XSOBEL;
    rayon::join(
        || {
            if xsobel {
                prefilter::xsobel(left, cap, pl)
            } else {
                prefilter::normalized_response(left, pfs, cap, pl, box_left)
            }
        },
        || {
            if xsobel {
                prefilter::xsobel(right, cap, pr)
            } else {
                prefilter::normalized_response(right, pfs, cap, pr, box_right)
            }
        },
    );

    // Window-centre columns lofs - bs/2 .. lofs + width1 + bs/2 - 1.
    let ncols = width1 + bs - 1;
    lcol.clear();
    rcol.clear();
    for i in 0..ncols {
        let c = (lofs + i) as i64 - (bs / 2) as i64;
        lcol.push(c.clamp(0, w as i64 - 1) as u32);
        rcol.push((c - max_disp).clamp(0, (w - nd_u) as i64) as u32);
    }
    let ctx = RowCtx {
        left: pl,
        right: pr,
        width: w,
        height: h,
        nd: nd_u,
        block: bs,
        cap,
        lcol,
        rcol,
        width1,
        max_disp,
        texture_threshold: p.texture_threshold as i64,
        uniqueness_ratio: p.uniqueness_ratio as i64,
        // Without a left-right check and virtual columns (md > 0), only columns inside V
        // survive: the decisions of the others would be overwritten with FILTERED.
        decide_cols: if p.disp12_max_diff < 0 && md <= 0 {
            x0.saturating_sub(lofs)..x1.saturating_sub(lofs)
        } else {
            0..width1
        },
    };
    let overflow_cols = if md > 0 { md as usize } else { 0 };
    let float_output = opts.float_output;

    // The output is handed to the caller, so it is the one buffer allocated per call.
    let mut disp = vec![filtered; h * w];
    let rows_per_stripe = stripe_rows(h, bs);
    for_each_stripe_with(&mut disp, w, rows_per_stripe, stripes, |ys, rows, st| {
        let nrows = rows.len() / w;
        let (a, b) = (ys.max(y0), (ys + nrows).min(y1));
        if a >= b {
            return; // rows outside V stay FILTERED
        }
        st.decisions.clear();
        st.decisions.resize(width1, None);
        st.cost.clear();
        st.cost.resize(w, 0);
        if float_output {
            st.fine.clear();
            st.fine.resize(nrows * w, 0);
            st.overflow_fine.clear();
            st.overflow_fine.resize(nrows * overflow_cols, 0);
        }
        st.overflow.clear();
        st.overflow.resize(nrows * overflow_cols, filtered);
        st.sums.prime(&ctx, a);
        for y in a..b {
            st.sums.row(&ctx, y, y > a, &mut st.decisions);
            let r = y - ys;
            let out = &mut rows[r * w..(r + 1) * w];
            // Decisions of image columns lofs.. and of the virtual columns past W (md > 0).
            let inside = width1.min(w - lofs);
            let (real, virt) = st.decisions.split_at(inside);
            let fine_row = if float_output {
                Some(&mut st.fine[r * w..(r + 1) * w])
            } else {
                None
            };
            store_decisions(
                real,
                max_disp,
                filtered,
                &mut out[lofs..lofs + inside],
                &mut st.cost[lofs..lofs + inside],
                fine_row.map(|f| &mut f[lofs..lofs + inside]),
            );
            if !virt.is_empty() {
                let o = r * overflow_cols;
                let fine_virt = if float_output {
                    Some(&mut st.overflow_fine[o..o + virt.len()])
                } else {
                    None
                };
                let mut cost_virt = vec![0i32; virt.len()];
                store_decisions(
                    virt,
                    max_disp,
                    filtered,
                    &mut st.overflow[o..o + virt.len()],
                    &mut cost_virt,
                    fine_virt,
                );
            }
            if p.disp12_max_diff >= 0 {
                validate_row(out, &st.cost, md, nd, p.disp12_max_diff as i64, &mut st.validate);
            }
            out[..x0].fill(filtered);
            out[x1..].fill(filtered);
        }
    });

    let mut fine_all = if float_output {
        let mut f = vec![0i32; h * w];
        for (i, st) in stripes.iter().enumerate() {
            let start = i * rows_per_stripe * w;
            if start < f.len() {
                let n = st.fine.len().min(f.len() - start);
                f[start..start + n].copy_from_slice(&st.fine[..n]);
            }
        }
        f
    } else {
        Vec::new()
    };
    if opts.row_overflow && overflow_cols > 0 {
        // Each valid row's virtual columns W..W+md-1 land in the next row's first columns:
        // visible in the row below V, and inside V where V starts left of md.
        for y in y0..y1.min(h - 1) {
            let (si, r) = (y / rows_per_stripe, y % rows_per_stripe);
            let Some(st) = stripes.get(si) else { continue };
            for c in 0..overflow_cols.min(w) {
                if y + 1 == y1 || (x0..x1).contains(&c) {
                    disp[(y + 1) * w + c] = st.overflow[r * overflow_cols + c];
                    if float_output {
                        fine_all[(y + 1) * w + c] = st.overflow_fine[r * overflow_cols + c];
                    }
                }
            }
        }
    }
    let mut disparity = Array2::from_shape_vec((h, w), disp).map_err(|_| shape_error(h, w))?;
    if p.speckle_range >= 0 && p.speckle_window_size > 0 {
        filter_speckles(
            disparity.view_mut(),
            filtered,
            p.speckle_window_size as i64,
            p.speckle_range as i64,
            speckle,
        )?;
    }
    // After the speckle filter: the pixels it removed are NaN in pixels too.
    let disparity_px = float_output.then(|| {
        let d = disparity.as_slice().unwrap_or(&[]);
        to_pixels(d, &fine_all, filtered, (h, w))
    });
    Ok(Some(BmOutput {
        disparity,
        disparity_px,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Smooth pseudo-random texture (xorshift, box-blurred) so that matches are meaningful.
    fn texture(h: usize, w: usize, seed: u64) -> Array2<u8> {
        let mut s = seed.wrapping_mul(0x9E3779B97F4A7C15) | 1;
        let noise = Array2::from_shape_fn((h, w + 2), |_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 56) as u32
        });
        Array2::from_shape_fn((h, w), |(y, x)| {
            ((noise[[y, x]] + noise[[y, x + 1]] + noise[[y, x + 2]]) / 3) as u8
        })
    }

    fn shifted(img: &Array2<u8>, k: usize) -> Array2<u8> {
        let (h, w) = img.dim();
        Array2::from_shape_fn((h, w), |(y, x)| img[[y, (x + k).min(w - 1)]])
    }

    fn run_both(left: &Array2<u8>, right: &Array2<u8>, p: &BmParams) -> (Array2<i16>, Array2<i16>) {
        let bm = StereoBm::new();
        let opts = ComputeOptions {
            row_overflow: true,
            float_output: false,
        };
        let fast = bm
            .compute(left.view(), right.view(), p, opts)
            .unwrap()
            .unwrap()
            .disparity;
        crate::simd::set_cap(Some(crate::simd::PORTABLE));
        let portable = bm
            .compute(left.view(), right.view(), p, opts)
            .unwrap()
            .unwrap()
            .disparity;
        crate::simd::set_cap(None);
        (fast, portable)
    }

    #[test]
    fn simd_and_portable_row_passes_agree() {
        // Every register-held width (nd = 16 .. 128), the memory-held one (nd = 160), both lane
        // types (bs 41 with cap 63 needs u32 window sums), and identical images (the minimum at
        // the last index, disparity 0).
        for (i, &(nd, bs, cap, uniq)) in [
            (16, 5, 31, 15),
            (32, 9, 20, 15),
            (48, 21, 31, 5),
            (64, 11, 63, 15),
            (80, 7, 31, 50),
            (96, 15, 31, 15),
            (112, 9, 1, 15),
            (128, 15, 31, 10),
            (160, 9, 31, 15),
            (64, 41, 63, 15),
        ]
        .iter()
        .enumerate()
        {
            let left = texture(50, 220, i as u64);
            for right in [shifted(&left, 7), left.clone(), texture(50, 220, 99)] {
                let p = BmParams {
                    num_disparities: nd,
                    block_size: bs,
                    prefilter_cap: cap,
                    uniqueness_ratio: uniq,
                    texture_threshold: 0,
                    ..BmParams::default()
                };
                let (fast, portable) = run_both(&left, &right, &p);
                assert_eq!(fast, portable, "nd {nd} bs {bs} cap {cap}");
            }
        }
    }

    #[test]
    fn a_shift_of_k_pixels_gives_disparity_k() {
        let right = texture(60, 200, 5);
        let left = Array2::from_shape_fn((60, 200), |(y, x)| right[[y, x.saturating_sub(9)]]);
        let p = BmParams {
            num_disparities: 32,
            block_size: 9,
            ..BmParams::default()
        };
        let d = StereoBm::new()
            .compute(left.view(), right.view(), &p, ComputeOptions::default())
            .unwrap()
            .unwrap()
            .disparity;
        let valid: Vec<i16> = d.iter().copied().filter(|&v| v >= 0).collect();
        assert!(valid.len() > 60 * 100);
        // Sub-pixel refinement may move a value by less than half a pixel.
        assert!(valid.iter().filter(|&&v| (v - 9 * 16).abs() < 8).count() * 10 > valid.len() * 9);
    }

    #[test]
    fn bad_parameters_are_errors_and_degenerate_searches_are_all_invalid() {
        let a = texture(20, 30, 1);
        let bm = StereoBm::new();
        let o = ComputeOptions::default();
        // valid on a 20x30 image; each case below breaks exactly one parameter
        let ok = BmParams {
            num_disparities: 16,
            block_size: 5,
            ..BmParams::default()
        };
        assert!(bm.compute(a.view(), a.view(), &ok, o).is_ok());
        for (p, name) in [
            (
                BmParams {
                    num_disparities: 24,
                    ..ok
                },
                "numDisparities",
            ),
            (
                BmParams {
                    num_disparities: 0,
                    ..ok
                },
                "numDisparities",
            ),
            (BmParams { block_size: 4, ..ok }, "blockSize"),
            (BmParams { block_size: 21, ..ok }, "blockSize"), // not below the 20 rows
            (BmParams { prefilter_cap: 0, ..ok }, "preFilterCap"),
            (
                BmParams {
                    prefilter_size: 256,
                    ..ok
                },
                "preFilterSize",
            ),
            (
                BmParams {
                    prefilter_type: 3,
                    ..ok
                },
                "preFilterType",
            ),
            (
                BmParams {
                    texture_threshold: -1,
                    ..ok
                },
                "textureThreshold",
            ),
            (
                BmParams {
                    uniqueness_ratio: -1,
                    ..ok
                },
                "uniquenessRatio",
            ),
        ] {
            match bm.compute(a.view(), a.view(), &p, o) {
                Err(StereoError::InvalidParameter { name: got, .. }) => assert_eq!(got, name, "{p:?}"),
                Err(e) => panic!("{name}: expected an InvalidParameter error, got {e}"),
                Ok(_) => panic!("{name}: {p:?} was accepted"),
            }
        }
        let b = texture(20, 31, 1);
        assert!(bm
            .compute(
                a.view(),
                b.view(),
                &BmParams {
                    block_size: 5,
                    ..BmParams::default()
                },
                o
            )
            .is_err());
        // 64 disparities on a 30-pixel-wide image: everything FILTERED, no panic.
        let d = bm
            .compute(
                a.view(),
                a.view(),
                &BmParams {
                    block_size: 5,
                    ..BmParams::default()
                },
                o,
            )
            .unwrap()
            .unwrap()
            .disparity;
        assert!(d.iter().all(|&v| v == -16));
        let p = BmParams {
            block_size: 5,
            num_disparities: i32::MAX - 15,
            min_disparity: i32::MIN,
            ..BmParams::default()
        };
        assert!(bm.compute(a.view(), a.view(), &p, o).is_ok());
    }
}
