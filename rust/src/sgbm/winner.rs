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
/// search starts from MAX_COST and keeps only strictly smaller values). One pass over 16
/// lanes that each keep their first minimum, then a reduction over lanes.
#[inline(always)]
fn first_min(s: &[i16]) -> (i32, i16) {
    const L: usize = 16;
    let mut val = [MAX_COST; L];
    let mut pos = [i16::MAX; L];
    let chunks = s.chunks_exact(L);
    let rest = chunks.remainder();
    for (k, ch) in chunks.enumerate() {
        for l in 0..L {
            let lt = ch[l] < val[l];
            val[l] = if lt { ch[l] } else { val[l] };
            pos[l] = if lt { (k * L + l) as i16 } else { pos[l] };
        }
    }
    let mut m = val.iter().copied().fold(MAX_COST, i16::min);
    let mut p = (0..L).filter(|&l| val[l] == m && m < MAX_COST).map(|l| pos[l]).min().unwrap_or(i16::MAX) as i32;
    let base = s.len() - rest.len();
    for (i, &v) in rest.iter().enumerate() {
        if v < m {
            m = v;
            p = (base + i) as i32;
        }
    }
    if m == MAX_COST {
        return (-1, MAX_COST);
    }
    (p, m)
}

/// 3WAY's winner on 8 int16 lanes: per lane the largest index attaining the lane
/// minimum, then the smallest such index among lanes attaining the global minimum.
#[inline(always)]
fn lane_min(s: &[i16]) -> (i32, i16) {
    const LANES: usize = 8;
    let mut cost = [MAX_COST; LANES];
    let mut pos = [0i16; LANES];
    // 3WAY runs with numDisparities % 8 == 0 only, so every chunk is whole.
    for (base, chunk) in s.chunks_exact(LANES).enumerate() {
        let b = (base * LANES) as i16;
        for l in 0..LANES {
            // cv2: cost = min(cost, v); pos = (cost == v) ? base : pos
            let le = chunk[l] <= cost[l];
            cost[l] = if le { chunk[l] } else { cost[l] };
            pos[l] = if le { b } else { pos[l] };
        }
    }
    let m = cost.iter().copied().min().unwrap_or(MAX_COST);
    let best = (0..LANES)
        .filter(|&l| cost[l] == m)
        .map(|l| pos[l] as i32 + l as i32)
        .min()
        .unwrap_or(0);
    (best, m)
}

#[inline(always)]
fn slice_min(v: &[i16]) -> i16 {
    v.iter().copied().fold(i16::MAX, i16::min)
}

#[inline(always)]
fn slice_max(v: &[i16]) -> i16 {
    v.iter().copied().fold(i16::MIN, i16::max)
}

/// The costs at disparities more than 1 away from `best`: the parts below and above.
#[inline(always)]
fn far_parts(row: &[i16], best: i32) -> (&[i16], &[i16]) {
    let nd = row.len() as i32;
    let (a, b) = ((best - 1).clamp(0, nd) as usize, (best + 2).clamp(0, nd) as usize);
    (&row[..a], &row[b..])
}

/// The smallest and largest far cost (None if there is no far disparity).
#[inline(always)]
fn far_range(row: &[i16], best: i32) -> Option<(i16, i16)> {
    let (lo, hi) = far_parts(row, best);
    if lo.is_empty() && hi.is_empty() {
        return None;
    }
    Some((slice_min(lo).min(slice_min(hi)), slice_max(lo).max(slice_max(hi))))
}

/// The smallest far cost (None if there is no far disparity).
#[inline(always)]
fn far_min(row: &[i16], best: i32) -> Option<i16> {
    let (lo, hi) = far_parts(row, best);
    (!(lo.is_empty() && hi.is_empty())).then(|| slice_min(lo).min(slice_min(hi)))
}

/// cv2's uniqueness test: some disparity more than 1 from `best` has
/// `S[d] * (100 - u) < minS * 100` (int arithmetic). For |100 - u| <= 65535 the product
/// cannot overflow, so the test only needs the far minimum (or maximum when 100 - u < 0).
#[inline(always)]
fn not_unique(row: &[i16], best: i32, min_s: i16, u: i32) -> bool {
    if u == 0 {
        return false; // S[d] * 100 < minS * 100 is impossible
    }
    let f = 100i32.wrapping_sub(u);
    let rhs = (min_s as i32) * 100;
    let far = |d: usize| (best - d as i32).abs() > 1;
    if f.unsigned_abs() > 65535 {
        return (0..row.len()).any(|d| (row[d] as i32).wrapping_mul(f) < rhs && far(d));
    }
    if f >= 0 {
        far_min(row, best).is_some_and(|mn| (mn as i32) * f < rhs)
    } else {
        far_range(row, best).is_some_and(|(_, mx)| (mx as i32) * f < rhs)
    }
}

/// Decisions for one output row, fed column by column from right to left (so a mode can
/// decide each column while its path sums are still in cache), then finished with the
/// left-right check.
pub struct RowDecider<'a> {
    dec: &'a Decision,
    map: &'a mut RightMap,
    out: &'a mut [i16],
}

impl<'a> RowDecider<'a> {
    pub fn new(dec: &'a Decision, map: &'a mut RightMap, out: &'a mut [i16]) -> Self {
        let (w, inv) = (dec.width, wrap16(dec.invalid()));
        out.fill(inv);
        map.disp2.clear();
        map.disp2.resize(w, inv);
        map.cost2.clear();
        map.cost2.resize(w, MAX_COST);
        RowDecider { dec, map, out }
    }

    /// Column `x` (0-based among the computed columns) with its summed costs `row`.
    #[inline(always)]
    pub fn column(&mut self, x: usize, row: &[i16]) {
        let (dec, nd, w, u) = (self.dec, self.dec.nd, self.dec.width, self.dec.uniqueness);
        let (best, min_s) = if dec.three_way { lane_min(row) } else { first_min(row) };
        let ambiguous = if dec.three_way {
            // thresh+1 is cast to int16 (cv2's SIMD compare): S[d] < t for some far d
            u > 0 && far_min(row, best).is_some_and(|mn| mn < wrap16((100 * min_s as i32).wrapping_div(100i32.wrapping_sub(u)) + 1))
        } else {
            not_unique(row, best, min_s, u)
        };
        if ambiguous {
            return;
        }
        let x2 = (x + dec.min_x1) as i64 - best as i64 - dec.min_d as i64;
        if (0..w as i64).contains(&x2) && self.map.cost2[x2 as usize] > min_s {
            self.map.cost2[x2 as usize] = min_s;
            self.map.disp2[x2 as usize] = wrap16(best + dec.min_d);
        }
        let d = if 0 < best && best < nd as i32 - 1 {
            let b = best as usize;
            let (sm, s0, sp) = (row[b - 1] as i32, row[b] as i32, row[b + 1] as i32);
            let den = (sm + sp - 2 * s0).max(1);
            best * 16 + ((sm - sp) * 16 + den) / (den * 2)
        } else {
            best * 16
        };
        self.out[x + dec.min_x1] = wrap16(d + dec.min_d * 16);
    }

    /// Left-right check in whole pixels; a right pixel without a match still counts as
    /// matched when its initial value passes `>= minD` (cv2's quirk for minD >= 2).
    pub fn finish(self) {
        let (dec, w, inv) = (self.dec, self.dec.width, self.dec.invalid());
        let disp2 = &self.map.disp2;
        let fails = |xc: i64, dc: i32| {
            (0..w as i64).contains(&xc) && {
                let d2 = disp2[xc as usize] as i32;
                d2 >= dec.min_d && (d2 - dc).abs() > dec.disp12_max_diff
            }
        };
        for x in dec.min_x1..dec.min_x1 + dec.width1 {
            let d1 = self.out[x] as i32;
            if d1 == inv {
                continue;
            }
            let (lo, hi) = (d1 >> 4, (d1 + 15) >> 4);
            if fails(x as i64 - lo as i64, lo) && fails(x as i64 - hi as i64, hi) {
                self.out[x] = wrap16(inv);
            }
        }
    }
}

crate::multiversion!(pub fn decide_row(s: &[i16], out: &mut [i16], dec: &Decision, map: &mut RightMap) => decide_row_body);

/// Fills `out` (one output row of `width` pixels) from the summed path costs `s`
/// (`width1 * nd`, column-major in disparity).
#[inline(always)]
fn decide_row_body(s: &[i16], out: &mut [i16], dec: &Decision, map: &mut RightMap) {
    let nd = dec.nd;
    let mut row = RowDecider::new(dec, map, out);
    for x in (0..dec.width1).rev() {
        row.column(x, &s[x * nd..(x + 1) * nd]);
    }
    row.finish();
}
