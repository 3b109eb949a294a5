//! Per-row decisions of cv2.StereoSGBM (spec 3.6): winner, uniqueness, sub-pixel
//! refinement, the right-image disparity map and the left-right check. Disparities are
//! int16 in 1/16 px; invalid pixels hold `16 * (minDisparity - 1)`.

use super::path::MAX_COST;
use super::saturate::wrap16;

/// Parameters of the decisions, already coerced as cv2 does.
#[derive(Clone, Copy, Debug)]
pub struct Decision {
    pub min_d: i32,
    pub nd: usize,
    pub min_x1: usize,
    pub width1: usize,
    pub width: usize,
    pub uniqueness: i32,
    pub disp12_max_diff: i32,
    /// 3WAY: lane tie-break, inclusive threshold uniqueness, bounds-checked right map.
    pub three_way: bool,
}

impl Decision {
    pub fn invalid(&self) -> i32 {
        16 * (self.min_d - 1)
    }
}

/// Reusable right-map buffers.
#[derive(Default)]
pub struct RightMap {
    disp2: Vec<i16>,
    cost2: Vec<i16>,
}

/// The first disparity of minimal cost; -1 if every cost is saturated (cv2's SIMD
/// search starts from MAX_COST and keeps only strictly smaller values).
fn first_min(s: &[i16]) -> (i32, i16) {
    let m = s.iter().copied().min().unwrap_or(MAX_COST);
    if m == MAX_COST {
        return (-1, MAX_COST);
    }
    (s.iter().position(|&v| v == m).map_or(-1, |p| p as i32), m)
}

/// 3WAY's winner on 8 int16 lanes: per lane the largest index attaining the lane
/// minimum, then the smallest such index among lanes attaining the global minimum.
fn lane_min(s: &[i16]) -> (i32, i16) {
    const LANES: usize = 8;
    let mut cost = [MAX_COST; LANES];
    let mut pos = [0i32; LANES];
    for (base, chunk) in s.chunks(LANES).enumerate() {
        for (l, &v) in chunk.iter().enumerate() {
            cost[l] = cost[l].min(v);
            if cost[l] == v {
                pos[l] = (base * LANES) as i32;
            }
        }
    }
    let m = cost.iter().copied().min().unwrap_or(MAX_COST);
    let best = (0..LANES)
        .filter(|&l| cost[l] == m)
        .map(|l| pos[l] + l as i32)
        .min()
        .unwrap_or(0);
    (best, m)
}

/// Fills `out` (one output row of `width` pixels) from the summed path costs `s`
/// (`width1 * nd`, column-major in disparity).
pub fn decide_row(s: &[i16], out: &mut [i16], dec: &Decision, map: &mut RightMap) {
    let (nd, w) = (dec.nd, dec.width);
    let inv = dec.invalid();
    out.fill(wrap16(inv));
    map.disp2.clear();
    map.disp2.resize(w, wrap16(inv));
    map.cost2.clear();
    map.cost2.resize(w, MAX_COST);
    let u = dec.uniqueness;
    for x in (0..dec.width1).rev() {
        let row = &s[x * nd..(x + 1) * nd];
        let (best, min_s) = if dec.three_way {
            lane_min(row)
        } else {
            first_min(row)
        };
        let far = |d: usize| (best - d as i32).abs() > 1;
        let ambiguous = if dec.three_way {
            if u > 0 {
                let thresh = (100 * min_s as i32).wrapping_div(100i32.wrapping_sub(u));
                let t = wrap16(thresh + 1);
                (0..nd).any(|d| row[d] < t && far(d))
            } else {
                false
            }
        } else {
            (0..nd).any(|d| {
                (row[d] as i32).wrapping_mul(100i32.wrapping_sub(u)) < (min_s as i32) * 100
                    && far(d)
            })
        };
        if ambiguous {
            continue;
        }
        let x2 = (x + dec.min_x1) as i64 - best as i64 - dec.min_d as i64;
        if (0..w as i64).contains(&x2) && map.cost2[x2 as usize] > min_s {
            map.cost2[x2 as usize] = min_s;
            map.disp2[x2 as usize] = wrap16(best + dec.min_d);
        }
        let d = if 0 < best && best < nd as i32 - 1 {
            let b = best as usize;
            let (sm, s0, sp) = (row[b - 1] as i32, row[b] as i32, row[b + 1] as i32);
            let den = (sm + sp - 2 * s0).max(1);
            best * 16 + ((sm - sp) * 16 + den) / (den * 2)
        } else {
            best * 16
        };
        out[x + dec.min_x1] = wrap16(d + dec.min_d * 16);
    }
    // Left-right check in whole pixels; a right pixel without a match still counts as
    // matched when its initial value passes `>= minD` (cv2's quirk for minD >= 2).
    let fails = |xc: i64, dc: i32| {
        (0..w as i64).contains(&xc) && {
            let d2 = map.disp2[xc as usize] as i32;
            d2 >= dec.min_d && (d2 - dc).abs() > dec.disp12_max_diff
        }
    };
    for x in dec.min_x1..dec.min_x1 + dec.width1 {
        let d1 = out[x] as i32;
        if d1 == inv {
            continue;
        }
        let (lo, hi) = (d1 >> 4, (d1 + 15) >> 4);
        if fails(x as i64 - lo as i64, lo) && fails(x as i64 - hi as i64, hi) {
            out[x] = wrap16(inv);
        }
    }
}
