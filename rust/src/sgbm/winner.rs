//! Per-row decisions of cv2.StereoSGBM (spec 3.6): winner, uniqueness, sub-pixel
//! refinement, the right-image disparity map and the left-right check. Disparities are
//! int16 in 1/16 px; invalid pixels hold `16 * (minDisparity - 1)`.

use super::path::MAX_COST;
use super::saturate::{lanes, min_lanes32, wrap16};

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
/// search starts from MAX_COST and keeps only strictly smaller values). The minimum, then
/// the first lane equal to it: two passes of whole-vector operations.
#[inline(always)]
fn first_min(s: &[i16]) -> (i32, i16) {
    let m = far_fold(s, i32::MIN / 2, MAX_COST, i16::min);
    if m == MAX_COST {
        return (-1, MAX_COST);
    }
    (first_equal(s, m), m)
}

/// The first index holding `v` (`s.len()` if none): the smallest index among equal lanes,
/// by the same masked-minimum pattern as [`far_fold`].
#[inline(always)]
fn first_equal(s: &[i16], v: i16) -> i32 {
    const L: usize = 32;
    let chunks = s.chunks_exact(L);
    let rest = chunks.remainder();
    let mut acc = [i16::MAX; L];
    for (k, ch) in chunks.enumerate() {
        let base = (k * L) as i16;
        let ch: &[i16; L] = ch.try_into().expect("whole chunk");
        acc = lanes(|j| acc[j].min(if ch[j] == v { base + j as i16 } else { i16::MAX }));
    }
    let first = min_lanes32(acc);
    if first != i16::MAX {
        return first as i32;
    }
    let base = s.len() - rest.len();
    rest.iter().position(|&x| x == v).map_or(s.len(), |i| base + i) as i32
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

/// Whether some disparity lies more than 1 away from `best`.
#[inline(always)]
fn has_far(nd: usize, best: i32) -> bool {
    best - 1 > 0 || best + 2 < nd as i32
}

/// `op` folded over the costs at disparities more than 1 away from `best`, starting from
/// `init`: fixed chunks of 32 lanes with the near disparities masked out (one pass of whole
/// vector instructions, where cutting the row around `best` would leave two short loops).
#[inline(always)]
fn far_fold(row: &[i16], best: i32, init: i16, op: impl Fn(i16, i16) -> i16) -> i16 {
    const L: usize = 32;
    // best lies in [-1, nd) with nd <= 4000 (or far below 0: nothing is near), so the
    // bounds fit i16 after clamping
    let (lo, hi) = ((best - 1).max(-2) as i16, (best + 1).max(-2) as i16);
    let mut acc = [init; L];
    let chunks = row.chunks_exact(L);
    let rest = chunks.remainder();
    for (k, ch) in chunks.enumerate() {
        let base = (k * L) as i16;
        let ch: &[i16; L] = ch.try_into().expect("whole chunk");
        acc = lanes(|j| {
            let d = base + j as i16;
            op(acc[j], if d < lo || d > hi { ch[j] } else { init })
        });
    }
    let a: [i16; 16] = lanes(|j| op(acc[j], acc[j + 16]));
    let b: [i16; 8] = lanes(|j| op(a[j], a[j + 8]));
    let c: [i16; 4] = lanes(|j| op(b[j], b[j + 4]));
    let mut r = op(op(c[0], c[2]), op(c[1], c[3]));
    let base = row.len() - rest.len();
    for (i, &v) in rest.iter().enumerate() {
        let d = (base + i) as i32;
        if (d - best).abs() > 1 {
            r = op(r, v);
        }
    }
    r
}

/// The smallest and largest far cost (None if there is no far disparity).
#[inline(always)]
fn far_range(row: &[i16], best: i32) -> Option<(i16, i16)> {
    has_far(row.len(), best).then(|| (far_fold(row, best, i16::MAX, i16::min), far_fold(row, best, i16::MIN, i16::max)))
}

/// The smallest far cost (None if there is no far disparity).
#[inline(always)]
fn far_min(row: &[i16], best: i32) -> Option<i16> {
    has_far(row.len(), best).then(|| far_fold(row, best, i16::MAX, i16::min))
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

/// The winner (first minimum) and its cost, or None when cv2's uniqueness test rejects it.
/// For the usual ratios (0 < 100 - u <= 65535) the test is `S[d] < T` for some far d with
/// T = ceil(100 minS / (100 - u)), decided with the winner's search in one pass that
/// counts the disparities below T; the near ones are then taken off the count.
#[inline(always)]
fn unique_winner(row: &[i16], u: i32) -> Option<(i32, i16)> {
    let nd = row.len();
    let min_s = far_fold(row, i32::MIN / 2, MAX_COST, i16::min);
    let f = 100i32.wrapping_sub(u);
    if u == 0 || min_s == MAX_COST || !(1..=65535).contains(&f) {
        let (best, min_s) = first_min(row);
        return (!not_unique(row, best, min_s, u)).then_some((best, min_s));
    }
    let t = -(-(min_s as i32 * 100)).div_euclid(f);
    if t > i16::MAX as i32 {
        // every cost is below T: unique only when no disparity is far from the winner
        let best = first_equal(row, min_s);
        return (!has_far(nd, best)).then_some((best, min_s));
    }
    let t = t.max(i16::MIN as i32) as i16;
    const L: usize = 32;
    let chunks = row.chunks_exact(L);
    let rest = chunks.remainder();
    let (mut pos, mut below) = ([i16::MAX; L], [0i16; L]);
    for (k, ch) in chunks.enumerate() {
        let base = (k * L) as i16;
        let ch: &[i16; L] = ch.try_into().expect("whole chunk");
        pos = lanes(|j| pos[j].min(if ch[j] == min_s { base + j as i16 } else { i16::MAX }));
        below = lanes(|j| below[j] + (ch[j] < t) as i16);
    }
    let mut best = min_lanes32(pos) as i32;
    let mut count = below.iter().map(|&c| c as i32).sum::<i32>();
    let base = nd - rest.len();
    for (i, &v) in rest.iter().enumerate() {
        if v == min_s && best == i16::MAX as i32 {
            best = (base + i) as i32;
        }
        count += (v < t) as i32;
    }
    let near = (best - 1).max(0) as usize..(best as usize + 2).min(nd);
    count -= row[near].iter().filter(|&&v| v < t).count() as i32;
    (count == 0).then_some((best, min_s))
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
        let (best, min_s) = if dec.three_way {
            let (best, min_s) = lane_min(row);
            // thresh+1 is cast to int16 (cv2's SIMD compare): S[d] < t for some far d
            if u > 0 && far_min(row, best).is_some_and(|mn| mn < wrap16((100 * min_s as i32).wrapping_div(100i32.wrapping_sub(u)) + 1)) {
                return;
            }
            (best, min_s)
        } else {
            match unique_winner(row, u) {
                Some(w) => w,
                None => return,
            }
        };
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
