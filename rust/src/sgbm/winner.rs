//! Per-row decisions of cv2.StereoSGBM (spec 3.6): winner, uniqueness, sub-pixel
//! refinement, the right-image disparity map and the left-right check. Disparities are
//! int16 in 1/16 px; invalid pixels hold `16 * (minDisparity - 1)`.

use super::path::MAX_COST;
use super::saturate::{lanes, wrap16};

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

/// Lanes of the vertical passes below (one AVX-512 register of int16).
const L: usize = 32;

/// The smallest cost of a column: a vertical minimum over 32-lane chunks, one horizontal
/// reduction, then any rest.
#[inline(always)]
fn min_cost(s: &[i16]) -> i16 {
    let mut acc = [MAX_COST; L];
    let mut i = 0;
    while i + L <= s.len() {
        let ch: &[i16; L] = s[i..i + L].try_into().expect("whole chunk");
        acc = lanes(|j| acc[j].min(ch[j]));
        i += L;
    }
    let mut m = acc.iter().copied().fold(MAX_COST, i16::min);
    for &v in &s[i..] {
        m = m.min(v);
    }
    m
}

/// Bit `j` set where `s[base + j] == v` (`LT`: `< v`), for the (up to) 64 costs from
/// `base`.
#[inline(always)]
fn bits64<const LT: bool>(s: &[i16], base: usize, v: i16) -> u64 {
    let end = (base + 64).min(s.len());
    let mut bits = 0u64;
    let mut i = base;
    while i + L <= end {
        let ch: &[i16; L] = s[i..i + L].try_into().expect("whole chunk");
        bits |= (crate::simd::mask32::<LT>(ch, v) as u64) << (i - base);
        i += L;
    }
    for (j, &x) in s[i..end].iter().enumerate() {
        bits |= ((if LT { x < v } else { x == v }) as u64) << (i - base + j);
    }
    bits
}

/// Whether some disparity lies more than 1 away from `best`.
#[inline(always)]
fn has_far(nd: usize, best: i32) -> bool {
    best - 1 > 0 || best + 2 < nd as i32
}

/// The bits of the 64-disparity word starting at `base` that lie within 1 of `best`.
#[inline(always)]
fn near_bits(best: i32, base: usize) -> u64 {
    let sh = best as i64 - 1 - base as i64;
    match sh {
        0..=63 => 7u64 << sh,
        -2..=-1 => 7u64 >> -sh,
        _ => 0,
    }
}

/// Whether some disparity more than 1 away from `best` has `S[d] < t`.
#[inline(always)]
fn any_far_below(s: &[i16], best: i32, t: i16) -> bool {
    // (plain loops here: iterator adaptors may stay out of line, outside the SIMD build)
    let mut base = 0;
    while base < s.len() {
        if bits64::<true>(s, base, t) & !near_bits(best, base) != 0 {
            return true;
        }
        base += 64;
    }
    false
}

/// The first disparity of minimal cost; -1 if every cost is saturated (cv2's SIMD
/// search starts from MAX_COST and keeps only strictly smaller values).
#[inline(always)]
fn first_min(s: &[i16]) -> (i32, i16) {
    let m = min_cost(s);
    if m == MAX_COST {
        return (-1, m);
    }
    let mut base = 0;
    loop {
        let e = bits64::<false>(s, base, m);
        if e != 0 || base + 64 >= s.len() {
            // (e != 0 always holds by the last word: m is one of the costs)
            return ((base + e.trailing_zeros() as usize) as i32, m);
        }
        base += 64;
    }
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

/// Whether cv2's uniqueness test rejects `best`: some disparity more than 1 from it has
/// `S[d] * (100 - u) < minS * 100` (int arithmetic). For 0 < 100 - u <= 65535 that is
/// `S[d] < T` with T = ceil(100 minS / (100 - u)), one compare per disparity.
#[inline(always)]
fn not_unique(row: &[i16], best: i32, min_s: i16, u: i32) -> bool {
    if u == 0 {
        return false; // S[d] * 100 < minS * 100 is impossible
    }
    let f = 100i32.wrapping_sub(u);
    let rhs = (min_s as i32) * 100;
    if !(1..=65535).contains(&f) {
        let far = |d: usize| (best - d as i32).abs() > 1;
        return (0..row.len()).any(|d| (row[d] as i32).wrapping_mul(f) < rhs && far(d));
    }
    let t = -(-rhs).div_euclid(f);
    let t = t.clamp(i16::MIN as i32, i16::MAX as i32 + 1);
    if t > i16::MAX as i32 {
        // every cost is below T
        return has_far(row.len(), best);
    }
    let t = t as i16;
    any_far_below(row, best, t)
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
        // one spare slot past the row takes the updates that fall outside it
        map.disp2.clear();
        map.disp2.resize(w + 1, inv);
        map.cost2.clear();
        map.cost2.resize(w + 1, MAX_COST);
        RowDecider { dec, map, out }
    }

    /// Column `x` (0-based among the computed columns) with its summed costs `row`. A
    /// column the uniqueness test rejects keeps the invalid value. A winner whose right
    /// column lies outside the image updates a spare slot past the row, so that the update
    /// needs no branch.
    #[inline(always)]
    pub fn column(&mut self, x: usize, row: &[i16]) {
        let (dec, nd, w, u) = (self.dec, self.dec.nd, self.dec.width, self.dec.uniqueness);
        let (best, min_s, unique) = if dec.three_way {
            let (best, min_s) = lane_min(row);
            // thresh+1 is cast to int16 (cv2's SIMD compare): S[d] < t for some far d
            let t = wrap16((100 * min_s as i32).checked_div(100i32.wrapping_sub(u)).unwrap_or(0) + 1);
            (best, min_s, u <= 0 || !any_far_below(row, best, t))
        } else {
            let (best, min_s) = first_min(row);
            (best, min_s, !not_unique(row, best, min_s, u))
        };
        if !unique {
            return;
        }
        let x2 = (x + dec.min_x1) as i64 - best as i64 - dec.min_d as i64;
        let slot = if (0..w as i64).contains(&x2) { x2 as usize } else { w };
        let (c2, d2) = (self.map.cost2[slot], self.map.disp2[slot]);
        let better = c2 > min_s;
        self.map.cost2[slot] = if better { min_s } else { c2 };
        self.map.disp2[slot] = if better { wrap16(best + dec.min_d) } else { d2 };
        // sub-pixel from the clamped neighbours, kept only when best has both
        let b = best.clamp(1, (nd as i32 - 2).max(1)) as usize;
        let at = |i: usize| row[i.min(nd - 1)] as i32;
        let (sm, s0, sp) = (at(b - 1), at(b), at(b + 1));
        let den = (sm + sp - 2 * s0).max(1);
        let frac = ((sm - sp) * 16 + den) / (den * 2);
        let d = best * 16 + if 0 < best && best < nd as i32 - 1 { frac } else { 0 };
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of every length up to 200 with few distinct values (many ties), some saturated.
    fn rows() -> Vec<Vec<i16>> {
        let mut seed = 99u64;
        let mut next = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 33) as i32
        };
        (1..=200)
            .flat_map(|n| (0..6).map(move |k| (n, k)))
            .map(|(n, k)| (0..n).map(|_| if k == 5 { MAX_COST } else { (300 + next() % (3 + 40 * k)) as i16 }).collect())
            .collect()
    }

    #[test]
    fn the_winner_search_is_cv2s_scalar_loop() {
        for row in rows() {
            let (mut best, mut m) = (-1i32, MAX_COST);
            for (d, &v) in row.iter().enumerate() {
                if v < m {
                    (best, m) = (d as i32, v);
                }
            }
            assert_eq!(first_min(&row), (best, m), "{row:?}");
        }
    }

    #[test]
    fn the_uniqueness_test_is_cv2s_scalar_loop() {
        for row in rows() {
            let (best, m) = first_min(&row);
            for u in [0, 1, 5, 10, 15, 50, 99, 100, 150] {
                let f = 100 - u;
                let cv2 = u > 0 && (0..row.len()).any(|d| (row[d] as i32) * f < m as i32 * 100 && (best - d as i32).abs() > 1);
                assert_eq!(not_unique(&row, best, m, u), cv2, "u {u}, {row:?}");
            }
        }
    }
}
