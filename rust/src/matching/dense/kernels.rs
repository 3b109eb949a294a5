//! The dense matcher's stages one at a time, on whole arrays: what the bindings expose so
//! that each stage can be checked against its plain reference. `dense_disparity` chains the
//! same functions on its kept buffers.

use super::aggregate::{self, AggregateScratch, CostVolume, Penalties};
use super::{census, half, lr_fill, winner, DenseOutput};
use crate::error::{same_shape, Result, StereoError};
use ndarray::{Array2, Array3, ArrayView2, ArrayView3};

fn contiguous_u8(a: ArrayView2<u8>) -> Vec<u8> {
    a.iter().copied().collect()
}

/// Census strings of an image (see census.rs), (H, W) u64.
pub fn census_transform(img: ArrayView2<u8>) -> Array2<u64> {
    let (h, w) = img.dim();
    let mut out = vec![0u64; h * w];
    if h * w > 0 {
        census::census_transform(&contiguous_u8(img), h, w, &mut out);
    }
    Array2::from_shape_vec((h, w), out).unwrap_or_else(|_| Array2::zeros((h, w)))
}

/// Census matching costs, (H, W, nd) u8.
pub fn census_costs(left: ArrayView2<u8>, right: ArrayView2<u8>, nd: usize, min_disparity: i32) -> Result<Array3<u8>> {
    same_shape("left", left.dim(), "right", right.dim())?;
    if nd == 0 || nd > 1024 {
        return Err(StereoError::InvalidParameter {
            name: "num_disparities",
            value: nd.to_string(),
            expected: "an integer from 1 to 1024",
        });
    }
    let (h, w) = left.dim();
    let (cl, cr) = (census_transform(left), census_transform(right));
    let mut out = vec![0u8; h * w * nd];
    for y in 0..h {
        let l: Vec<u64> = cl.row(y).iter().copied().collect();
        let r: Vec<u64> = cr.row(y).iter().rev().copied().collect();
        census::census_cost_row(&l, &r, 0, nd, min_disparity, &mut out[y * w * nd..(y + 1) * w * nd]);
    }
    Array3::from_shape_vec((h, w, nd), out).map_err(|_| StereoError::TooSmall {
        name: "left",
        shape: vec![h, w],
        expected: "a consistent shape".into(),
    })
}

/// Aggregated costs S of a cost volume (H, W, nd) guided by `guide` (H, W), (H, W, nd) u16.
pub fn aggregate_costs(
    costs: ArrayView3<u8>,
    guide: ArrayView2<u8>,
    paths: usize,
    pen: Penalties,
) -> Result<Array3<u16>> {
    let (h, w, nd) = costs.dim();
    same_shape("costs", (h, w), "guide", guide.dim())?;
    if paths != 4 && paths != 8 {
        return Err(StereoError::InvalidParameter {
            name: "paths",
            value: paths.to_string(),
            expected: "4 or 8",
        });
    }
    if pen.p1 == 0
        || pen.p1 > pen.p2
        || pen.p2 > aggregate::MAX_P2
        || !(pen.edge_scale.is_finite() && pen.edge_scale >= 0.0)
    {
        return Err(StereoError::InvalidParameter {
            name: "penalties",
            value: format!("{pen:?}"),
            expected: "1 <= p1 <= p2 <= 3000 and a finite edge_scale >= 0",
        });
    }
    if nd == 0 {
        return Ok(Array3::zeros((h, w, 0)));
    }
    let c: Vec<u8> = costs.iter().copied().collect();
    let g = contiguous_u8(guide);
    let mut s = vec![0u16; h * w * nd];
    let vol = CostVolume {
        costs: &c,
        row_len: w * nd,
    };
    let mut buf = vec![0u8; h * w * nd];
    let scratch = &mut AggregateScratch::default();
    aggregate::aggregate(&vol, &mut buf, &g, (h, w, nd), paths, pen, &mut s, scratch);
    Array3::from_shape_vec((h, w, nd), s).map_err(|_| StereoError::TooSmall {
        name: "costs",
        shape: vec![h, w, nd],
        expected: "a consistent shape".into(),
    })
}

/// Winners of S (H, W, nd): (best index or -1, sub-pixel index, peak ratio, right-view index or -1).
pub type Winners = (Array2<i16>, Array2<f32>, Array2<f32>, Array2<i16>);

pub fn winners(s: ArrayView3<u16>, min_disparity: i32) -> Result<Winners> {
    let (h, w, nd) = s.dim();
    if nd > 1024 {
        // Winner keys hold the index in 16 bits; the matcher never searches more than 1024.
        return Err(StereoError::InvalidParameter {
            name: "aggregated",
            value: format!("{nd} disparities"),
            expected: "at most 1024 disparities (last axis)",
        });
    }
    let mut best = Array2::from_elem((h, w), winner::NONE);
    let mut sub = Array2::from_elem((h, w), f32::NAN);
    let mut ratio = Array2::zeros((h, w));
    let mut right = Array2::from_elem((h, w), winner::NONE);
    if nd == 0 || w == 0 {
        return Ok((best, sub, ratio, right));
    }
    let mut row = vec![
        winner::Winner {
            best: 0,
            subpixel: 0.0,
            ratio: 0.0
        };
        w
    ];
    let mut rrow = vec![0i16; w];
    let mut keys = vec![0u32; w];
    for y in 0..h {
        let sv: Vec<u16> = s.slice(ndarray::s![y, .., ..]).iter().copied().collect();
        winner::winners_row(&sv, nd, min_disparity, &mut row, &mut rrow, &mut keys);
        for x in 0..w {
            best[[y, x]] = row[x].best;
            sub[[y, x]] = row[x].subpixel;
            ratio[[y, x]] = row[x].ratio;
            right[[y, x]] = rrow[x];
        }
    }
    Ok((best, sub, ratio, right))
}

/// Consistency states (lr_fill.rs) of left winners `best` against right winners `right`.
pub fn lr_states(
    best: ArrayView2<i16>,
    right: ArrayView2<i16>,
    nd: usize,
    min_disparity: i32,
    tolerance: i32,
) -> Result<Array2<u8>> {
    same_shape("best", best.dim(), "right", right.dim())?;
    let (h, w) = best.dim();
    let mut out = Array2::zeros((h, w));
    for y in 0..h {
        let b: Vec<i16> = best.row(y).iter().copied().collect();
        let r: Vec<i16> = right.row(y).iter().copied().collect();
        let mut st = vec![0u8; w];
        lr_fill::check_row(&b, &r, nd, min_disparity, tolerance, &mut st);
        out.row_mut(y).iter_mut().zip(st).for_each(|(o, v)| *o = v);
    }
    Ok(out)
}

/// Filled disparity and the filled mask from disparities (pixels) and their states.
pub fn fill_holes(
    disparity: ArrayView2<f32>,
    state: ArrayView2<u8>,
    min_disparity: i32,
) -> Result<(Array2<f32>, Array2<bool>)> {
    same_shape("disparity", disparity.dim(), "state", state.dim())?;
    if let Some(&bad) = state.iter().find(|&&v| v > lr_fill::NO_VALUE) {
        return Err(StereoError::InvalidParameter {
            name: "state",
            value: bad.to_string(),
            expected: "0 (valid), 1 (occluded), 2 (mismatch) or 3 (no value)",
        });
    }
    let (h, w) = disparity.dim();
    let d: Vec<f32> = disparity.iter().copied().collect();
    let st: Vec<u8> = state.iter().copied().collect();
    let mut out = vec![0f32; h * w];
    let mut filled = vec![false; h * w];
    for y in 0..h {
        lr_fill::fill_row(
            &d,
            &st,
            h,
            w,
            y,
            min_disparity,
            &mut out[y * w..(y + 1) * w],
            &mut filled[y * w..(y + 1) * w],
        );
    }
    let shape_err = |_| StereoError::TooSmall {
        name: "disparity",
        shape: vec![h, w],
        expected: "a consistent shape".into(),
    };
    Ok((
        Array2::from_shape_vec((h, w), out).map_err(shape_err)?,
        Array2::from_shape_vec((h, w), filled).map_err(shape_err)?,
    ))
}

/// The halved image (half.rs), (ceil(H/2), ceil(W/2)).
pub fn halve_image(img: ArrayView2<u8>) -> Array2<u8> {
    let (h, w) = img.dim();
    let (hh, wh) = half::half_dims(h, w);
    let mut out = vec![0u8; hh * wh];
    if h * w > 0 {
        half::halve(&contiguous_u8(img), h, w, &mut out);
    }
    Array2::from_shape_vec((hh, wh), out).unwrap_or_else(|_| Array2::zeros((hh, wh)))
}

/// Full-resolution disparity (pixels), confidence and filled mask from half-resolution ones
/// (disparity in half-resolution pixels), guided by the halved and the full left image.
pub fn upsample(
    disparity: ArrayView2<f32>,
    confidence: ArrayView2<f32>,
    filled: ArrayView2<bool>,
    half_guide: ArrayView2<u8>,
    guide: ArrayView2<u8>,
    nd: usize,
    min_disparity: i32,
) -> Result<DenseOutput> {
    same_shape("disparity", disparity.dim(), "confidence", confidence.dim())?;
    same_shape("disparity", disparity.dim(), "filled", filled.dim())?;
    same_shape("disparity", disparity.dim(), "half_guide", half_guide.dim())?;
    let (h, w) = guide.dim();
    let (hh, wh) = half::half_dims(h, w);
    same_shape("half_guide", half_guide.dim(), "the halved guide", (hh, wh))?;
    if h == 0 || w == 0 {
        return Err(StereoError::TooSmall {
            name: "guide",
            shape: vec![h, w],
            expected: "at least 1 x 1 pixels".into(),
        });
    }
    if nd == 0 || nd > 1024 {
        return Err(StereoError::InvalidParameter {
            name: "num_disparities",
            value: nd.to_string(),
            expected: "an integer from 1 to 1024",
        });
    }
    let d: Vec<f32> = disparity.iter().copied().collect();
    let c: Vec<f32> = confidence.iter().copied().collect();
    let f: Vec<bool> = filled.iter().copied().collect();
    let hg = contiguous_u8(half_guide);
    let g = contiguous_u8(guide);
    let maps = half::HalfMaps {
        disparity: &d,
        confidence: &c,
        filled: &f,
        guide: &hg,
        hh,
        wh,
    };
    let mut od = vec![0f32; h * w];
    let mut oc = vec![0f32; h * w];
    let mut of = vec![false; h * w];
    for y in 0..h {
        let row = y * w..(y + 1) * w;
        half::upsample_row(
            &maps,
            &g,
            w,
            y,
            nd,
            min_disparity,
            &mut od[row.clone()],
            &mut oc[row.clone()],
            &mut of[row],
        );
    }
    let shape_err = |_| StereoError::TooSmall {
        name: "guide",
        shape: vec![h, w],
        expected: "a consistent shape".into(),
    };
    Ok(DenseOutput {
        disparity: Array2::from_shape_vec((h, w), od).map_err(shape_err)?,
        confidence: Array2::from_shape_vec((h, w), oc).map_err(shape_err)?,
        filled: Array2::from_shape_vec((h, w), of).map_err(shape_err)?,
    })
}
