//! Dense semi-global matching beyond OpenCV's: census cost, 4- or 8-path aggregation with
//! edge-adaptive penalties, sub-pixel winner, left-right check, occlusion-aware hole filling
//! and an edge-aware smoothing of the filled pixels, with a per-pixel confidence.
//!
//! Input: a rectified u8 gray pair (left is the reference). Output: disparity in pixels
//! (float, sub-pixel; NaN only where no disparity of the range reaches inside the right
//! image), confidence in [0, 1] and which pixels were filled rather than matched.

pub mod aggregate;
pub mod census;
pub mod half;
pub mod kernels;
pub mod lr_fill;
pub mod winner;

use crate::cancel;
use crate::error::{same_shape, Result, StereoError};
use aggregate::{AggregateScratch, CostSource, Penalties};
use lr_fill::{NO_VALUE, VALID};
use ndarray::{Array2, ArrayView2};
use rayon::prelude::*;
use winner::Winner;

/// Confidence of a filled pixel relative to a matched one of the same peak ratio.
pub const FILLED_CONFIDENCE: f32 = 0.1;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseParams {
    /// Disparities searched: min_disparity .. min_disparity + num_disparities - 1 pixels.
    pub num_disparities: usize,
    pub min_disparity: i32,
    /// Aggregation paths: 4 or 8.
    pub paths: usize,
    /// Penalties in census bits; see [`aggregate::Penalties`].
    pub penalties: Penalties,
    /// Largest left-right disagreement (pixels) of a valid match.
    pub lr_tolerance: i32,
    /// Fill invalid pixels (occlusions from the background, mismatches by a median).
    pub fill: bool,
    /// WLS smoothness of the final pass over filled pixels (0 = no smoothing).
    pub smooth_lambda: f64,
    /// Match the halved pair and upsample the result guided by the left image (see half.rs).
    pub half_resolution: bool,
}

/// The result of one call.
pub struct DenseOutput {
    pub disparity: Array2<f32>,
    pub confidence: Array2<f32>,
    pub filled: Array2<bool>,
}

/// Buffers kept between calls of one matcher.
#[derive(Default)]
pub struct DenseScratch {
    costs: Vec<u8>,
    s: Vec<u16>,
    aggregate: AggregateScratch,
}

fn check(p: &DenseParams) -> Result<()> {
    let bad = |name, value: String, expected| Err(StereoError::InvalidParameter { name, value, expected });
    if p.num_disparities == 0 || p.num_disparities > 1024 {
        return bad(
            "num_disparities",
            p.num_disparities.to_string(),
            "an integer from 1 to 1024",
        );
    }
    if p.min_disparity.unsigned_abs() > 1 << 20 {
        return bad(
            "min_disparity",
            p.min_disparity.to_string(),
            "an integer of magnitude at most 2^20",
        );
    }
    if p.paths != 4 && p.paths != 8 {
        return bad("paths", p.paths.to_string(), "4 or 8");
    }
    let pen = p.penalties;
    if pen.p1 == 0 || pen.p1 > pen.p2 {
        return bad("p1", pen.p1.to_string(), "an integer from 1 to p2");
    }
    if pen.p2 > aggregate::MAX_P2 {
        return bad("p2", pen.p2.to_string(), "an integer from p1 to 3000");
    }
    if !(pen.edge_scale.is_finite() && pen.edge_scale >= 0.0) {
        return bad("edge_scale", pen.edge_scale.to_string(), "a finite number >= 0");
    }
    if p.lr_tolerance < 0 {
        return bad("lr_tolerance", p.lr_tolerance.to_string(), "an integer >= 0");
    }
    if !(p.smooth_lambda.is_finite() && p.smooth_lambda >= 0.0) {
        return bad("smooth_lambda", p.smooth_lambda.to_string(), "a finite number >= 0");
    }
    Ok(())
}

/// Makes `v` hold `len` elements, refusing (instead of aborting) when they cannot be
/// allocated. Elements kept from an earlier call keep their values (every caller overwrites
/// them all), so a buffer of the right size costs nothing.
fn try_resize<T: Clone>(v: &mut Vec<T>, len: usize, fill: T, name: &'static str) -> Result<()> {
    if len <= v.len() {
        v.truncate(len);
        return Ok(());
    }
    let bytes = len as u128 * std::mem::size_of::<T>() as u128;
    v.try_reserve_exact(len - v.len())
        .map_err(|_| StereoError::OutOfMemory {
            bytes: u64::try_from(bytes).unwrap_or(u64::MAX),
            limit: None,
            what: name,
        })?;
    v.resize(len, fill);
    Ok(())
}

/// Bytes of the cost volumes of an h x w image (u8 matching costs and u16 aggregated costs:
/// what dominates the memory).
pub fn volume_bytes(h: usize, w: usize, nd: usize) -> u128 {
    h as u128 * w as u128 * nd as u128 * 3
}

/// Dense disparity of a rectified pair; `scratch` keeps the buffers for the next call.
pub fn dense_disparity(
    left: ArrayView2<u8>,
    right: ArrayView2<u8>,
    p: &DenseParams,
    scratch: &mut DenseScratch,
) -> Result<DenseOutput> {
    check(p)?;
    same_shape("left", left.dim(), "right", right.dim())?;
    let (h, w) = left.dim();
    if h == 0 || w == 0 {
        return Err(StereoError::TooSmall {
            name: "left",
            shape: vec![h, w],
            expected: "at least 1 x 1 pixels".into(),
        });
    }
    if p.half_resolution {
        return dense_half(left, right, p, scratch);
    }
    dense_full(left, right, p, scratch)
}

/// [`dense_disparity`] on the halved pair with the halved range, upsampled (half.rs).
fn dense_half(
    left: ArrayView2<u8>,
    right: ArrayView2<u8>,
    p: &DenseParams,
    scratch: &mut DenseScratch,
) -> Result<DenseOutput> {
    let (h, w) = left.dim();
    let (hh, wh) = half::half_dims(h, w);
    let halved = |img: ArrayView2<u8>| -> Result<Array2<u8>> {
        let img = img.as_standard_layout();
        let mut out = Vec::new();
        try_resize(&mut out, hh * wh, 0u8, "the halved images")?;
        half::halve(img.as_slice().unwrap_or(&[]), h, w, &mut out);
        Ok(Array2::from_shape_vec((hh, wh), out).unwrap_or_else(|_| Array2::zeros((hh, wh))))
    };
    let (lh, rh) = (halved(left)?, halved(right)?);
    let (min_h, nd_h) = half::half_range(p.min_disparity, p.num_disparities);
    let ph = DenseParams {
        num_disparities: nd_h,
        min_disparity: min_h,
        half_resolution: false,
        ..*p
    };
    let low = dense_full(lh.view(), rh.view(), &ph, scratch)?;
    let maps = half::HalfMaps {
        disparity: low.disparity.as_slice().unwrap_or(&[]),
        confidence: low.confidence.as_slice().unwrap_or(&[]),
        filled: low.filled.as_slice().unwrap_or(&[]),
        guide: lh.as_slice().unwrap_or(&[]),
        hh,
        wh,
    };
    let guide = left.as_standard_layout();
    let guide = guide.as_slice().unwrap_or(&[]);
    let mut disparity = Array2::<f32>::from_elem((h, w), f32::NAN);
    let mut confidence = Array2::<f32>::zeros((h, w));
    let mut filled = Array2::<bool>::from_elem((h, w), false);
    {
        let d = disparity.as_slice_mut().unwrap_or(&mut []);
        let c = confidence.as_slice_mut().unwrap_or(&mut []);
        let f = filled.as_slice_mut().unwrap_or(&mut []);
        d.par_chunks_mut(w)
            .zip(c.par_chunks_mut(w))
            .zip(f.par_chunks_mut(w))
            .enumerate()
            .for_each(|(y, ((d, c), f))| {
                half::upsample_row(&maps, guide, w, y, p.num_disparities, p.min_disparity, d, c, f);
            });
    }
    Ok(DenseOutput {
        disparity,
        confidence,
        filled,
    })
}

/// [`dense_disparity`] at the pair's own resolution.
fn dense_full(
    left: ArrayView2<u8>,
    right: ArrayView2<u8>,
    p: &DenseParams,
    scratch: &mut DenseScratch,
) -> Result<DenseOutput> {
    let stop = cancel::token();
    let (h, w) = left.dim();
    let nd = p.num_disparities;
    let cells = h.checked_mul(w).and_then(|n| n.checked_mul(nd));
    let Some(cells) = cells.filter(|&c| c <= isize::MAX as usize / 2) else {
        return Err(StereoError::OutOfMemory {
            bytes: u64::try_from(volume_bytes(h, w, nd)).unwrap_or(u64::MAX),
            limit: None,
            what: "the cost volumes",
        });
    };
    let l = left.as_standard_layout();
    let r = right.as_standard_layout();
    let (l, r) = (l.as_slice().unwrap_or(&[]), r.as_slice().unwrap_or(&[]));
    try_resize(&mut scratch.s, cells, 0u16, "the aggregated cost volume")?;
    try_resize(&mut scratch.costs, cells, 0u8, "the matching cost volume")?;
    let mut wins = vec![
        Winner {
            best: winner::NONE,
            subpixel: f32::NAN,
            ratio: 0.0
        };
        h * w
    ];
    let mut right_best = vec![winner::NONE; h * w];
    {
        // The census strings are needed only for the costs: dropped before the winners.
        let (mut cl, mut cr) = (Vec::new(), Vec::new());
        try_resize(&mut cl, h * w, 0u64, "the census of the left image")?;
        try_resize(&mut cr, h * w, 0u64, "the census of the right image")?;
        census_both(l, r, h, w, &mut cl, &mut cr);
        let source = CensusCosts {
            left: &cl,
            right_rev: &cr,
            w,
            nd,
            min_disparity: p.min_disparity,
        };
        let outs: Vec<_> = wins.chunks_mut(w).zip(right_best.chunks_mut(w)).collect();
        aggregate::aggregate_then(
            &source,
            &mut scratch.costs,
            l,
            (h, w, nd),
            p.paths,
            p.penalties,
            &mut scratch.s,
            &mut scratch.aggregate,
            outs,
            |_, srow, (wr, rr)| {
                let mut keys = vec![0u32; w];
                winner::winners_row(srow, nd, p.min_disparity, wr, rr, &mut keys);
            },
        );
    }
    stop.check();
    let mut state = vec![NO_VALUE; h * w];
    let best: Vec<i16> = wins.iter().map(|m| m.best).collect();
    state.par_chunks_mut(w).enumerate().for_each(|(y, st)| {
        lr_fill::check_row(
            &best[y * w..(y + 1) * w],
            &right_best[y * w..(y + 1) * w],
            nd,
            p.min_disparity,
            p.lr_tolerance,
            st,
        );
    });
    let matched: Vec<f32> = wins.iter().map(|m| m.subpixel + p.min_disparity as f32).collect();
    let mut disparity = Array2::<f32>::from_elem((h, w), f32::NAN);
    let mut filled = Array2::<bool>::from_elem((h, w), false);
    {
        let out = disparity.as_slice_mut().unwrap_or(&mut []);
        let fl = filled.as_slice_mut().unwrap_or(&mut []);
        out.par_chunks_mut(w)
            .zip(fl.par_chunks_mut(w))
            .enumerate()
            .for_each(|(y, (o, f))| {
                if p.fill {
                    lr_fill::fill_row(&matched, &state, h, w, y, p.min_disparity, o, f);
                } else {
                    for x in 0..w {
                        o[x] = if state[y * w + x] == VALID {
                            matched[y * w + x]
                        } else {
                            f32::NAN
                        };
                    }
                }
            });
    }
    stop.check();
    let confidence = confidence_map(&wins, &state, filled.as_slice().unwrap_or(&[]), h, w);
    if p.smooth_lambda > 0.0 && p.fill {
        disparity = smooth_filled(disparity, &filled, left, p.smooth_lambda)?;
    }
    Ok(DenseOutput {
        disparity,
        confidence,
        filled,
    })
}

/// Census costs of a row, from the census strings of both images.
struct CensusCosts<'a> {
    left: &'a [u64],
    right_rev: &'a [u64],
    w: usize,
    nd: usize,
    min_disparity: i32,
}

impl CostSource for CensusCosts<'_> {
    fn fill_row(&self, y: usize, out: &mut [u8]) {
        let row = y * self.w..(y + 1) * self.w;
        let (l, r) = (&self.left[row.clone()], &self.right_rev[row]);
        census::census_cost_row(l, r, 0, self.nd, self.min_disparity, out);
    }
    fn max_cost(&self) -> u8 {
        census::UNREACHABLE
    }
}

fn census_both(l: &[u8], r: &[u8], h: usize, w: usize, cl: &mut [u64], cr_rev: &mut [u64]) {
    // Rows in parallel; each row's census is independent of the others.
    cl.par_chunks_mut(w)
        .enumerate()
        .for_each_init(census::CensusScratch::default, |sc, (y, out)| {
            census::census_row(l, h, w, y, sc, out)
        });
    cr_rev
        .par_chunks_mut(w)
        .enumerate()
        .for_each_init(census::CensusScratch::default, |sc, (y, out)| {
            census::census_row(r, h, w, y, sc, out);
            out.reverse();
        });
}

/// Confidence: the peak ratio, halved when the two views disagree by a pixel, scaled by
/// FILLED_CONFIDENCE on filled pixels, 0 where there is no value.
fn confidence_map(wins: &[Winner], state: &[u8], filled: &[bool], h: usize, w: usize) -> Array2<f32> {
    let c: Vec<f32> = (0..h * w)
        .map(|i| {
            let ratio = wins[i].ratio.clamp(0.0, 1.0);
            if state[i] == VALID {
                ratio
            } else if filled.get(i).copied().unwrap_or(false) {
                FILLED_CONFIDENCE * ratio
            } else {
                0.0
            }
        })
        .collect();
    Array2::from_shape_vec((h, w), c).unwrap_or_else(|_| Array2::zeros((h, w)))
}

/// Edge-aware smoothing of the filled pixels: a WLS pass (Min et al. 2014) guided by the left
/// image in which matched pixels keep their values and filled ones take the smoothed field.
fn smooth_filled(d: Array2<f32>, filled: &Array2<bool>, guide: ArrayView2<u8>, lambda: f64) -> Result<Array2<f32>> {
    let source = ndarray::Zip::from(&d)
        .and(filled)
        .map_collect(|&v, &f| if f { f32::NAN } else { v });
    let params = crate::post::wls::WlsParams {
        lambda,
        sigma_color: 4.0,
        iterations: 3,
        attenuation: 0.25,
    };
    let smooth = crate::post::wls::wls_filter(source.view(), guide, params)?;
    Ok(ndarray::Zip::from(&d)
        .and(filled)
        .and(&smooth)
        .map_collect(|&v, &f, &s| if f && s.is_finite() { s } else { v }))
}
