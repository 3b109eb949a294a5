//! Per-row decisions of cv2.StereoSGBM (docs/dropins.md §3.6): winner, uniqueness, sub-pixel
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
fn not_unique(row: &[i16], best: i32, min_s: i16, u: i32, magic: u64) -> bool {
    if u == 0 {
        return false; // S[d] * 100 < minS * 100 is impossible
    }
    let f = 100i32.wrapping_sub(u);
    let rhs = (min_s as i32) * 100;
    if !(1..=65535).contains(&f) {
        let far = |d: usize| (best - d as i32).abs() > 1;
        return (0..row.len()).any(|d| (row[d] as i32).wrapping_mul(f) < rhs && far(d));
    }
    let t = div_ceil_small(rhs, f, magic).clamp(i16::MIN as i32, i16::MAX as i32 + 1);
    if t > i16::MAX as i32 {
        // every cost is below T
        return has_far(row.len(), best);
    }
    any_far_below(row, best, t as i16)
}

/// floor(a / f) for 0 <= a < 2^23 and 0 < f <= 65535, with `magic` = `magic(f)`: the
/// product a * ceil(2^40 / f) / 2^40 overshoots a / f by less than 2^-17, less than the
/// 1/f by which a quotient's fraction stays below 1. (An integer division here was the
/// slowest step of a column's decision.)
#[inline(always)]
fn div_small(a: i32, magic: u64) -> i32 {
    ((a as u64 * magic) >> 40) as i32
}

/// The multiplier of `div_small` for f.
fn magic(f: i32) -> u64 {
    (1u64 << 40).div_ceil(f.clamp(1, 65535) as u64)
}

/// ceil(n / f) for |n| < 2^22 (n = 100 minS) and 0 < f <= 65535.
#[inline(always)]
fn div_ceil_small(n: i32, f: i32, magic: u64) -> i32 {
    if n < 0 {
        -div_small(-n, magic)
    } else {
        div_small(n + f - 1, magic)
    }
}

/// n / f truncated (C division) for |n| < 2^22 and 0 < f <= 65535.
#[inline(always)]
fn div_trunc_small(n: i32, magic: u64) -> i32 {
    if n < 0 {
        -div_small(-n, magic)
    } else {
        div_small(n, magic)
    }
}

/// 3WAY's winner and uniqueness (nd <= 128, u <= 0 or 0 < 100 - u <= 65535) from one
/// `scan`: the winner is the one disparity of minimal cost, or by cv2's lane rule among
/// several; rejected when some disparity more than 1 from it has S[d] < thresh + 1, cast to
/// int16 (cv2's SIMD compare), thresh = 100 minS / (100 - u) truncated.
#[inline(always)]
fn three_way_decision(row: &[i16], u: i32, magic: u64) -> (i32, i16, bool) {
    let t = |m: i16| wrap16(div_trunc_small(100 * m as i32, magic) + 1) as i32;
    let (m, eq, below) = scan(row, t);
    let best = if eq.count_ones() == 1 {
        eq.trailing_zeros() as i32
    } else {
        lane_rule(eq)
    };
    let near = near128(best);
    (best, m, u <= 0 || below & !near == 0)
}

/// MODE_SGBM/HH/HH4's winner and uniqueness (nd <= 128, u = 0 or 0 < 100 - u <= 65535)
/// from one `scan`, as `first_min` and `not_unique`.
#[inline(always)]
fn winner_decision(row: &[i16], u: i32, magic: u64) -> (i32, i16, bool) {
    let f = 100i32.wrapping_sub(u);
    let (m, eq, below) = scan(row, |m| div_ceil_small(100 * m as i32, f, magic));
    let best = if m == MAX_COST { -1 } else { eq.trailing_zeros() as i32 };
    let near = near128(best);
    (best, m, u == 0 || below & !near == 0)
}

/// The bits of d = best - 1 ..= best + 1 within 0..128 (best from -1 to 127).
#[inline(always)]
fn near128(best: i32) -> u128 {
    low_bits((best + 2).clamp(0, 128) as usize) & !low_bits((best - 1).max(0) as usize)
}

/// cv2 3WAY's tie-break among the disparities of minimal cost (bits `eq`): in each of its 8
/// SIMD lanes (d mod 8) the last, then the first of those (see `lane_min`).
fn lane_rule(eq: u128) -> i32 {
    const LANE: u128 = u128::MAX / 255; // bit 0 of every byte
    (0..8)
        .filter_map(|l| {
            let b = eq & (LANE << l);
            (b != 0).then(|| 127 - b.leading_zeros() as i32)
        })
        .min()
        .unwrap_or(0)
}

/// Bits 0..n set.
#[inline(always)]
fn low_bits(n: usize) -> u128 {
    if n >= 128 {
        u128::MAX
    } else {
        (1u128 << n) - 1
    }
}

/// Bit `d` set where `s[d] == v` (`LT`: `< v`), for rows of at most 128 costs.
#[inline(always)]
fn bits128<const LT: bool>(s: &[i16], v: i16) -> u128 {
    let mut bits = 0u128;
    let mut i = 0;
    while i + L <= s.len() {
        let ch: &[i16; L] = s[i..i + L].try_into().expect("whole chunk");
        bits |= (crate::simd::mask32::<LT>(ch, v) as u128) << i;
        i += L;
    }
    for (j, &x) in s[i..].iter().enumerate() {
        bits |= ((if LT { x < v } else { x == v }) as u128) << (i + j);
    }
    bits
}

/// One pass over a column of at most 128 costs: its minimum m, the bits
/// of the disparities attaining it, and the bits of those below `t(m)` (an int threshold:
/// below i16::MIN none is, above i16::MAX every one is).
#[inline(always)]
fn scan(row: &[i16], t: impl Fn(i16) -> i32) -> (i16, u128, u128) {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::level() == crate::simd::AVX512 {
        // SAFETY: the CPU has AVX-512 BW (level); row holds at most 128 costs.
        return unsafe { scan_avx512(row, t) };
    }
    #[cfg(target_arch = "x86_64")]
    if crate::simd::level() == crate::simd::AVX2 && row.len().is_multiple_of(16) {
        // SAFETY: the CPU has AVX2 (level); row holds a multiple of 16 costs, at most 128.
        return unsafe {
            match row.len() / 16 {
                1 => scan_avx2::<1>(row, t),
                2 => scan_avx2::<2>(row, t),
                3 => scan_avx2::<3>(row, t),
                4 => scan_avx2::<4>(row, t),
                5 => scan_avx2::<5>(row, t),
                6 => scan_avx2::<6>(row, t),
                7 => scan_avx2::<7>(row, t),
                _ => scan_avx2::<8>(row, t),
            }
        };
    }
    scan_lanes(row, t)
}

/// `scan` in AVX2 registers for a row of 16 K costs (K <= 8): the K chunks loaded once, a
/// minimum by halving and `minpos`, and each pair of compares packed to bytes for one
/// `movemask` per 32 disparities.
///
/// # Safety
/// The CPU has AVX2; `row` holds 16 K values.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn scan_avx2<const K: usize>(row: &[i16], t: impl Fn(i16) -> i32) -> (i16, u128, u128) {
    use std::arch::x86_64::*;
    assert!(row.len() == 16 * K && K <= 8);
    let p = row.as_ptr();
    // SAFETY: in bounds (asserted); unaligned loads.
    let v: [__m256i; K] = std::array::from_fn(|i| unsafe { _mm256_loadu_si256(p.add(16 * i).cast()) });
    let mut mv = v[0];
    for x in &v[1..] {
        mv = _mm256_min_epi16(mv, *x);
    }
    let m = super::row_path_avx2::min_lanes(mv);
    let mb = _mm256_set1_epi16(m);
    // SAFETY: the CPU has AVX2 (the caller's promise).
    let eq = unsafe { mask_bits(&v, |x| _mm256_cmpeq_epi16(x, mb)) };
    let t = t(m);
    let every = 0u128.wrapping_sub((t > i16::MAX as i32) as u128) & low_bits(row.len());
    let tv = _mm256_set1_epi16(t.clamp(i16::MIN as i32, i16::MAX as i32) as i16);
    // SAFETY: as above.
    let below = unsafe { mask_bits(&v, |x| _mm256_cmpgt_epi16(tv, x)) };
    (m, eq, below | every)
}

/// Bit `16 i + j` set where lane j of `f(v[i])` is all ones. Two compares are packed to
/// bytes for one `movemask` per 32 lanes (packs interleaves the 128-bit halves, so the
/// 64-bit quarters are put back in order 0, 2, 1, 3 first).
///
/// # Safety
/// The CPU has AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn mask_bits<const K: usize>(
    v: &[std::arch::x86_64::__m256i; K],
    f: impl Fn(std::arch::x86_64::__m256i) -> std::arch::x86_64::__m256i,
) -> u128 {
    use std::arch::x86_64::*;
    let mut b = 0u128;
    let mut i = 0;
    while i < K {
        let lo = f(v[i]);
        let hi = if i + 1 < K { f(v[i + 1]) } else { _mm256_setzero_si256() };
        let bytes = _mm256_permute4x64_epi64(_mm256_packs_epi16(lo, hi), 0b11_01_10_00);
        b |= (_mm256_movemask_epi8(bytes) as u32 as u128) << (16 * i);
        i += 2;
    }
    b
}

/// `scan` on any level.
#[inline(always)]
fn scan_lanes(row: &[i16], t: impl Fn(i16) -> i32) -> (i16, u128, u128) {
    let m = min_cost(row);
    let t = t(m);
    let every = 0u128.wrapping_sub((t > i16::MAX as i32) as u128) & low_bits(row.len());
    let below = bits128::<true>(row, t.clamp(i16::MIN as i32, i16::MAX as i32) as i16);
    (m, bits128::<false>(row, m), below | every)
}

/// `scan` in AVX-512 registers: four chunks of 32 lanes, the lanes past the row masked off
/// (read as MAX, never compared), and a minimum by halving and `minpos`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
unsafe fn scan_avx512(row: &[i16], t: impl Fn(i16) -> i32) -> (i16, u128, u128) {
    use std::arch::x86_64::*;
    let n = row.len();
    let live = |i: usize| -> __mmask32 { low_bits(n.saturating_sub(i * L).min(L)) as u32 };
    let (p, max) = (row.as_ptr(), _mm512_set1_epi16(MAX_COST));
    // SAFETY: lanes are read only where their mask bit is set, i.e. inside `row`; masked-off
    // lanes touch no memory.
    let (v0, v1, v2, v3) = unsafe {
        (
            _mm512_mask_loadu_epi16(max, live(0), p),
            _mm512_mask_loadu_epi16(max, live(1), p.wrapping_add(L)),
            _mm512_mask_loadu_epi16(max, live(2), p.wrapping_add(2 * L)),
            _mm512_mask_loadu_epi16(max, live(3), p.wrapping_add(3 * L)),
        )
    };
    let m4 = _mm512_min_epi16(_mm512_min_epi16(v0, v1), _mm512_min_epi16(v2, v3));
    let m2 = _mm256_min_epi16(_mm512_castsi512_si256(m4), _mm512_extracti64x4_epi64::<1>(m4));
    let m1 = _mm_min_epi16(_mm256_castsi256_si128(m2), _mm256_extracti128_si256::<1>(m2));
    // minpos orders lanes as unsigned: flipping the sign bit maps the signed order onto it
    let flip = _mm_set1_epi16(i16::MIN);
    let m = (_mm_cvtsi128_si32(_mm_minpos_epu16(_mm_xor_si128(m1, flip))) as i16) ^ i16::MIN;
    let join = |a: __mmask32, b: __mmask32, c: __mmask32, d: __mmask32| {
        a as u128 | (b as u128) << 32 | (c as u128) << 64 | (d as u128) << 96
    };
    let mv = _mm512_set1_epi16(m);
    let eq = join(
        _mm512_mask_cmpeq_epi16_mask(live(0), v0, mv),
        _mm512_mask_cmpeq_epi16_mask(live(1), v1, mv),
        _mm512_mask_cmpeq_epi16_mask(live(2), v2, mv),
        _mm512_mask_cmpeq_epi16_mask(live(3), v3, mv),
    );
    let t = t(m);
    let every = 0u128.wrapping_sub((t > i16::MAX as i32) as u128) & low_bits(row.len());
    let tv = _mm512_set1_epi16(t.clamp(i16::MIN as i32, i16::MAX as i32) as i16);
    let below = join(
        _mm512_mask_cmplt_epi16_mask(live(0), v0, tv),
        _mm512_mask_cmplt_epi16_mask(live(1), v1, tv),
        _mm512_mask_cmplt_epi16_mask(live(2), v2, tv),
        _mm512_mask_cmplt_epi16_mask(live(3), v3, tv),
    );
    (m, eq, below | every)
}

/// Decisions for one output row, fed column by column from right to left (so a mode can
/// decide each column while its path sums are still in cache), then finished with the
/// left-right check.
pub struct RowDecider<'a> {
    dec: &'a Decision,
    map: &'a mut RightMap,
    out: &'a mut [i16],
    /// `magic(100 - u)`.
    magic: u64,
    /// 3WAY decides through `three_way_decision`, the other modes through
    /// `winner_decision`.
    three_way_scan: bool,
    winner_scan: bool,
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
        let f = 100i32.wrapping_sub(dec.uniqueness);
        let three_way_scan = dec.three_way && dec.nd <= 128 && (dec.uniqueness <= 0 || (1..=65535).contains(&f));
        let winner_scan = !dec.three_way && dec.nd <= 128 && (dec.uniqueness == 0 || (1..=65535).contains(&f));
        RowDecider {
            dec,
            map,
            out,
            magic: magic(f),
            three_way_scan,
            winner_scan,
        }
    }

    /// Column `x` (0-based among the computed columns) with its summed costs `row`. A
    /// column the uniqueness test rejects keeps the invalid value. A winner whose right
    /// column lies outside the image updates a spare slot past the row, so that the update
    /// needs no branch.
    #[inline(always)]
    pub fn column(&mut self, x: usize, row: &[i16]) {
        let (dec, nd, w, u) = (self.dec, self.dec.nd, self.dec.width, self.dec.uniqueness);
        let (best, min_s, unique) = if self.winner_scan {
            winner_decision(row, u, self.magic)
        } else if self.three_way_scan {
            three_way_decision(row, u, self.magic)
        } else if dec.three_way {
            let (best, min_s) = lane_min(row);
            // thresh+1 is cast to int16 (cv2's SIMD compare): S[d] < t for some far d
            let t = wrap16((100 * min_s as i32).checked_div(100i32.wrapping_sub(u)).unwrap_or(0) + 1);
            (best, min_s, u <= 0 || !any_far_below(row, best, t))
        } else {
            let (best, min_s) = first_min(row);
            (best, min_s, !not_unique(row, best, min_s, u, self.magic))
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

crate::multiversion!(pub fn decide_block(s: &[i16], xa: usize, xe: usize, row: &mut RowDecider<'_>) => decide_block_body);

/// Columns `xe - 1` down to `xa` of a row in progress (a block of a sweep from the right,
/// decided while its sums are in cache; blocks from right to left visit the columns in the
/// order of a whole row's).
#[inline(always)]
fn decide_block_body(s: &[i16], xa: usize, xe: usize, row: &mut RowDecider<'_>) {
    let nd = row.dec.nd;
    for x in (xa..xe).rev() {
        row.column(x, &s[x * nd..(x + 1) * nd]);
    }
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
            .map(|(n, k)| {
                (0..n)
                    .map(|_| {
                        if k == 5 {
                            MAX_COST
                        } else {
                            (300 + next() % (3 + 40 * k)) as i16
                        }
                    })
                    .collect()
            })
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
                let cv2 = u > 0
                    && (0..row.len()).any(|d| (row[d] as i32) * f < m as i32 * 100 && (best - d as i32).abs() > 1);
                assert_eq!(not_unique(&row, best, m, u, magic(f)), cv2, "u {u}, {row:?}");
            }
        }
    }

    #[test]
    fn small_divisions_are_the_integer_ones() {
        for f in (1..=300).chain([999, 1000, 4096, 32767, 32768, 65534, 65535]) {
            let k = magic(f);
            for m in i16::MIN..=i16::MAX {
                let n = m as i32 * 100;
                assert_eq!(div_ceil_small(n, f, k), n / f + (n % f > 0) as i32, "ceil {n} / {f}");
                assert_eq!(div_trunc_small(n, k), n / f, "trunc {n} / {f}");
            }
        }
    }

    #[test]
    fn a_scan_is_the_lane_loops() {
        for row in rows().into_iter().filter(|r| r.len() <= 128) {
            for dt in [-40000, -5, 0, 1, 7, 40000] {
                let t = |m: i16| m as i32 + dt;
                let m = row.iter().copied().fold(MAX_COST, i16::min);
                let bits =
                    |f: &dyn Fn(i16) -> bool| row.iter().enumerate().fold(0u128, |b, (d, &v)| b | (f(v) as u128) << d);
                let want = (m, bits(&|v| v == m), bits(&|v| (v as i32) < t(m)));
                assert_eq!(scan(&row, t), want, "{row:?} {dt}");
                assert_eq!(scan_lanes(&row, t), want, "{row:?} {dt}");
            }
        }
    }

    #[test]
    fn three_way_decisions_from_a_scan_are_cv2s_lane_loops() {
        for row in rows().into_iter().filter(|r| r.len() <= 128 && r.len() % 8 == 0) {
            for u in [0, 1, 5, 10, 15, 50, 99, -20] {
                let (best, m) = lane_min(&row);
                let t = wrap16((100 * m as i32) / (100 - u) + 1);
                let unique = u <= 0 || !any_far_below(&row, best, t);
                assert_eq!(
                    three_way_decision(&row, u, magic(100 - u)),
                    (best, m, unique),
                    "u {u}, {row:?}"
                );
            }
        }
    }

    #[test]
    fn winner_decisions_from_a_scan_are_cv2s_loops() {
        for row in rows().into_iter().filter(|r| r.len() <= 128) {
            for u in [0, 1, 5, 10, 15, 50, 99, -20] {
                let (best, m) = first_min(&row);
                let unique = !not_unique(&row, best, m, u, magic(100 - u));
                assert_eq!(
                    winner_decision(&row, u, magic(100 - u)),
                    (best, m, unique),
                    "u {u}, {row:?}"
                );
            }
        }
    }

    #[test]
    fn decisions_from_a_scan_hold_for_wide_rows_and_minima_at_the_ends() {
        let mut seed = 7u64;
        let mut next = move |m: u64| {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 33) % m) as i32
        };
        for n in [8usize, 64, 96, 120, 127, 128] {
            for k in 0..3000 {
                let base = next(30000);
                let mut row: Vec<i16> = (0..n).map(|_| (base + next(2700)).min(32767) as i16).collect();
                // put the minimum at either end, or next to it, now and then
                let at = [0, 1, n - 2, n - 1][k % 4];
                if k % 3 == 0 {
                    row[at] = (base - 1) as i16;
                }
                for u in [0, 5, 10, 50] {
                    let (best, m) = first_min(&row);
                    let cv2 = u > 0
                        && (0..n).any(|d| (row[d] as i32) * (100 - u) < m as i32 * 100 && (best - d as i32).abs() > 1);
                    assert_eq!(
                        winner_decision(&row, u, magic(100 - u)),
                        (best, m, !cv2),
                        "u {u} {row:?}"
                    );
                    if n % 8 == 0 {
                        let (best, m) = lane_min(&row);
                        let t = wrap16((100 * m as i32) / (100 - u) + 1);
                        let unique = u <= 0 || !(0..n).any(|d| row[d] < t && (best - d as i32).abs() > 1);
                        assert_eq!(
                            three_way_decision(&row, u, magic(100 - u)),
                            (best, m, unique),
                            "3WAY u {u} {row:?}"
                        );
                    }
                }
            }
        }
    }
}
