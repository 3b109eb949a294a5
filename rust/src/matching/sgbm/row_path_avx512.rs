//! The path along a row (`path::step` from the previous column) with that column kept in
//! AVX-512 registers. In memory, each step's loads of L(q, d-1) and L(q, d+1) straddle the
//! stores of the step before, which the CPU cannot forward: every column of the row then
//! waited for those stores to reach the cache. In registers the neighbours are two lane
//! permutations that run while the previous column's minimum is still being reduced, so
//! a column costs little more than its reduction.
//!
//! Same operations in the same order as `path::paths`, for nd a multiple of 32 up to 128
//! run wholly in cv2's SIMD arithmetic (`Penalties::simd_len == nd`).

#![cfg(target_arch = "x86_64")]

use super::path::{Penalties, MAX_COST};
use std::arch::x86_64::*;

/// Whether `RowRegs` applies to rows of `nd` disparities.
pub fn applies(nd: usize, pen: &Penalties) -> bool {
    crate::simd::level() == crate::simd::AVX512
        && nd.is_multiple_of(32)
        && (32..=128).contains(&nd)
        && pen.simd_len == nd
}

/// L(q, .) of the previous column in K registers of 32 lanes, and M(q).
pub struct RowRegs<const K: usize> {
    l: [__m512i; K],
    m: i16,
}

impl<const K: usize> RowRegs<K> {
    /// From a padded path row (`l[1 + d]` holds d) and its minimum.
    ///
    /// # Safety
    /// The CPU has AVX-512 BW; `l` holds at least 32 K + 1 values.
    #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
    #[inline]
    pub unsafe fn load(l: &[i16], m: i16) -> Self {
        assert!(l.len() > 32 * K);
        RowRegs {
            // SAFETY: in bounds (asserted); unaligned loads.
            l: std::array::from_fn(|i| unsafe { _mm512_loadu_si512(l.as_ptr().add(1 + 32 * i).cast()) }),
            m,
        }
    }

    /// No predecessor (the start of a row): zeros, M = 0, as `path::reset_row`.
    ///
    /// # Safety
    /// The CPU has AVX-512 BW.
    #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
    #[inline]
    pub unsafe fn start() -> Self {
        RowRegs {
            l: [_mm512_setzero_si512(); K],
            m: 0,
        }
    }

    /// Back into a padded path row, and the minimum.
    ///
    /// # Safety
    /// As for `load`.
    #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
    #[inline]
    pub unsafe fn store(&self, l: &mut [i16]) -> i16 {
        assert!(l.len() > 32 * K);
        for (i, v) in self.l.iter().enumerate() {
            // SAFETY: in bounds (asserted); unaligned stores.
            unsafe { _mm512_storeu_si512(l.as_mut_ptr().add(1 + 32 * i).cast(), *v) };
        }
        self.m
    }

    /// One step: L(p) from the registers and C'(p) = `cost`; the registers become L(p).
    /// With `fresh`, `acc = L(p)`, else `acc = sat(acc + L(p))`.
    ///
    /// # Safety
    /// The CPU has AVX-512 BW; `cost` and `acc` hold 32 K values.
    #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
    #[inline]
    pub unsafe fn step(&mut self, cost: &[i16], acc: &mut [i16], fresh: bool, pen: &Penalties) {
        assert!(acc.len() >= 32 * K);
        // SAFETY: the caller's promise.
        unsafe { self.advance(cost, pen) };
        for (i, &l) in self.l.iter().enumerate() {
            // SAFETY: in bounds (asserted); unaligned loads and stores.
            unsafe {
                let a = acc.as_mut_ptr().add(32 * i).cast();
                let s = if fresh {
                    l
                } else {
                    _mm512_adds_epi16(_mm512_loadu_si512(a), l)
                };
                _mm512_storeu_si512(a, s);
            }
        }
    }

    /// One step whose L(p) is written to `out` (nd values).
    ///
    /// # Safety
    /// The CPU has AVX-512 BW; `cost` and `out` hold 32 K values.
    #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
    #[inline]
    pub unsafe fn step_to(&mut self, cost: &[i16], out: &mut [i16], pen: &Penalties) {
        assert!(out.len() >= 32 * K);
        // SAFETY: the caller's promise.
        unsafe { self.advance(cost, pen) };
        for (i, &l) in self.l.iter().enumerate() {
            // SAFETY: in bounds (asserted); unaligned stores.
            unsafe { _mm512_storeu_si512(out.as_mut_ptr().add(32 * i).cast(), l) };
        }
    }

    /// The registers become L(p) from C'(p) = `cost`.
    ///
    /// # Safety
    /// The CPU has AVX-512 BW; `cost` holds 32 K values.
    #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
    #[inline]
    #[allow(clippy::needless_range_loop)] // (chunk i reads chunks i-1 and i+1 too)
    unsafe fn advance(&mut self, cost: &[i16], pen: &Penalties) {
        assert!(cost.len() >= 32 * K);
        let max = _mm512_set1_epi16(MAX_COST);
        let p1 = _mm512_set1_epi16(pen.simd_p1());
        let delta = _mm512_set1_epi16(pen.simd_delta(self.m));
        // lo(d) = L(d-1): lane 31 of the chunk before, then lanes 0..30 of this one;
        // hi(d) = L(d+1): lanes 1..31 of this one, then lane 0 of the chunk after
        // (second operand lanes are numbered 32..63)
        let lo_idx = _mm512_set_epi16(
            62, 61, 60, 59, 58, 57, 56, 55, 54, 53, 52, 51, 50, 49, 48, 47, 46, 45, 44, 43, 42, 41, 40, 39, 38, 37, 36,
            35, 34, 33, 32, 31,
        );
        let hi_idx = _mm512_set_epi16(
            32, 31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17, 16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5,
            4, 3, 2, 1,
        );
        let mut next = [max; K];
        let mut m = max;
        for i in 0..K {
            let before = if i == 0 { max } else { self.l[i - 1] };
            let after = if i + 1 == K { max } else { self.l[i + 1] };
            let lo = _mm512_permutex2var_epi16(before, lo_idx, self.l[i]);
            let hi = _mm512_permutex2var_epi16(self.l[i], hi_idx, after);
            // as in path::chunk: min(L, min(lo, hi) + P1, delta) - delta + C'
            let q = _mm512_min_epi16(self.l[i], _mm512_adds_epi16(_mm512_min_epi16(lo, hi), p1));
            // SAFETY: in bounds (asserted); unaligned load.
            let c = unsafe { _mm512_loadu_si512(cost.as_ptr().add(32 * i).cast()) };
            next[i] = _mm512_adds_epi16(_mm512_subs_epi16(_mm512_min_epi16(q, delta), delta), c);
            m = _mm512_min_epi16(m, next[i]);
        }
        self.l = next;
        self.m = min_lanes(m);
    }
}

/// The smallest of 32 lanes: halving to 8 lanes, then `minpos` (unsigned: flipping the
/// sign bit maps the signed order onto it).
#[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
#[inline]
fn min_lanes(v: __m512i) -> i16 {
    let h = _mm256_min_epi16(_mm512_castsi512_si256(v), _mm512_extracti64x4_epi64::<1>(v));
    let q = _mm_min_epi16(_mm256_castsi256_si128(h), _mm256_extracti128_si256::<1>(h));
    let flip = _mm_set1_epi16(i16::MIN);
    (_mm_cvtsi128_si32(_mm_minpos_epu16(_mm_xor_si128(q, flip))) as i16) ^ i16::MIN
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matching::sgbm::path::{reset_row, step_into};

    #[test]
    fn a_row_in_registers_is_the_row_in_memory() {
        if crate::simd::level() != crate::simd::AVX512 {
            return; // nothing to compare on this CPU
        }
        let mut seed = 3u64;
        let mut next = move |m: u64| {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 33) % m
        };
        for (p1, p2) in [
            (72, 73),
            (8, 32),
            (0, 1),
            (200, 800),
            (100000, 70000),
            (40000, 40001),
            (5, 33000),
        ] {
            for k in 1..=4usize {
                let nd = 32 * k;
                let pen = Penalties {
                    p1,
                    p2,
                    saturating_casts: false,
                    simd_len: nd,
                };
                let w1 = 50;
                let c: Vec<i16> = (0..w1 * nd).map(|_| next(3000) as i16).collect();
                let s0: Vec<i16> = (0..w1 * nd).map(|_| next(30000) as i16).collect();
                for fresh in [false, true] {
                    let (mut a, mut b) = (s0.clone(), s0.clone());
                    let mut prev = vec![0i16; nd + 2];
                    let mut cur = vec![0i16; nd + 2];
                    reset_row(&mut prev);
                    reset_row(&mut cur);
                    let mut m = 0;
                    for x in 0..w1 {
                        let (cx, ax) = (&c[x * nd..(x + 1) * nd], &mut a[x * nd..(x + 1) * nd]);
                        m = if fresh {
                            step_into::<true>(&prev, m, cx, &mut cur, ax, &pen)
                        } else {
                            step_into::<false>(&prev, m, cx, &mut cur, ax, &pen)
                        };
                        std::mem::swap(&mut prev, &mut cur);
                    }
                    let mut start = vec![0i16; nd + 2];
                    reset_row(&mut start);
                    // SAFETY: the test returns early without AVX-512 BW; rows of nd = 32 k values.
                    unsafe {
                        macro_rules! run {
                            ($k:literal) => {{
                                let mut h = RowRegs::<$k>::load(&start, 0);
                                for x in 0..w1 {
                                    h.step(
                                        &c[x * nd..(x + 1) * nd],
                                        &mut b[x * nd..(x + 1) * nd],
                                        fresh,
                                        &pen,
                                    );
                                }
                                let mut last = vec![0i16; nd + 2];
                                reset_row(&mut last);
                                (h.store(&mut last), last)
                            }};
                        }
                        let (mb, last) = match k {
                            1 => run!(1),
                            2 => run!(2),
                            3 => run!(3),
                            _ => run!(4),
                        };
                        assert_eq!(mb, m, "p1 {p1} p2 {p2} nd {nd}");
                        assert_eq!(last, prev, "p1 {p1} p2 {p2} nd {nd}");
                    }
                    assert_eq!(a, b, "p1 {p1} p2 {p2} nd {nd} fresh {fresh}");
                }
            }
        }
    }
}
