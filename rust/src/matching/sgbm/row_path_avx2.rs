//! `row_path_avx512`'s path along a row in registers, for CPUs with AVX2 but not AVX-512:
//! the previous column's L(q, .) in K registers of 16 lanes, its d-1 and d+1 neighbours
//! made by a 128-bit lane exchange and a byte alignment instead of loads that straddle the
//! previous column's stores (which the CPU cannot forward). Same operations in the same
//! order as `path::paths`, for nd a multiple of 16 from 32 to 128 run wholly in cv2's SIMD
//! arithmetic (`Penalties::simd_len == nd`).

#![cfg(target_arch = "x86_64")]

use super::path::{Penalties, MAX_COST};
use super::row_path_avx512::RowRegs;
use std::arch::x86_64::*;

/// A path along a row held in registers (`RowRegs` on AVX-512, `RowRegs2` on AVX2), so
/// that one driver serves both. Its methods are inlined into the caller, which is compiled
/// for the instruction set of the type.
///
/// # Safety
/// Each method: the CPU has the type's instruction set, and the slices hold the type's
/// number of disparities (`padded` ones one more).
pub trait PathRegs: Sized {
    /// No predecessor.
    unsafe fn start() -> Self;
    /// From a padded path row and its minimum.
    unsafe fn load(padded: &[i16], m: i16) -> Self;
    /// Into a padded path row; the minimum.
    unsafe fn store(&self, padded: &mut [i16]) -> i16;
    /// One step, `acc (+)= L(p)`.
    unsafe fn step(&mut self, cost: &[i16], acc: &mut [i16], fresh: bool, pen: &Penalties);
    /// One step, `out = L(p)`.
    unsafe fn step_to(&mut self, cost: &[i16], out: &mut [i16], pen: &Penalties);
}

macro_rules! path_regs {
    ($t:ident) => {
        impl<const K: usize> PathRegs for $t<K> {
            #[inline(always)]
            unsafe fn start() -> Self {
                // SAFETY: the caller's promise.
                unsafe { $t::start() }
            }
            #[inline(always)]
            unsafe fn load(padded: &[i16], m: i16) -> Self {
                // SAFETY: the caller's promise.
                unsafe { $t::load(padded, m) }
            }
            #[inline(always)]
            unsafe fn store(&self, padded: &mut [i16]) -> i16 {
                // SAFETY: the caller's promise.
                unsafe { $t::store(self, padded) }
            }
            #[inline(always)]
            unsafe fn step(&mut self, cost: &[i16], acc: &mut [i16], fresh: bool, pen: &Penalties) {
                // SAFETY: the caller's promise.
                unsafe { $t::step(self, cost, acc, fresh, pen) }
            }
            #[inline(always)]
            unsafe fn step_to(&mut self, cost: &[i16], out: &mut [i16], pen: &Penalties) {
                // SAFETY: the caller's promise.
                unsafe { $t::step_to(self, cost, out, pen) }
            }
        }
    };
}
path_regs!(RowRegs);
path_regs!(RowRegs2);

/// Two entry points of a driver generic over [`PathRegs`]: `$avx512` (nd = 32 K, K = 1..=4)
/// and `$avx2` (nd = 16 K, K = 2..=8), each compiled for its instruction set and calling
/// `$body::<R>` with the register type of `$nd` disparities.
///
/// The entry points are unsafe: the CPU has the instruction set, and `applies` holds for
/// `$nd` (of the module of that instruction set).
macro_rules! regs_entries {
    ($avx512:ident, $avx2:ident, $body:ident, $nd:expr, ($($arg:ident : $ty:ty),* $(,)?)) => {
        #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
        #[allow(clippy::too_many_arguments)]
        unsafe fn $avx512($($arg: $ty),*) {
            use $crate::matching::sgbm::row_path_avx512::RowRegs;
            // SAFETY: the caller's promise (AVX-512 BW; nd = 32 K with K in 1..=4).
            unsafe {
                match $nd / 32 {
                    1 => $body::<RowRegs<1>>($($arg),*),
                    2 => $body::<RowRegs<2>>($($arg),*),
                    3 => $body::<RowRegs<3>>($($arg),*),
                    _ => $body::<RowRegs<4>>($($arg),*),
                }
            }
        }

        #[target_feature(enable = "avx2")]
        #[allow(clippy::too_many_arguments)]
        unsafe fn $avx2($($arg: $ty),*) {
            use $crate::matching::sgbm::row_path_avx2::RowRegs2;
            // SAFETY: the caller's promise (AVX2; nd = 16 K with K in 2..=8).
            unsafe {
                match $nd / 16 {
                    2 => $body::<RowRegs2<2>>($($arg),*),
                    3 => $body::<RowRegs2<3>>($($arg),*),
                    4 => $body::<RowRegs2<4>>($($arg),*),
                    5 => $body::<RowRegs2<5>>($($arg),*),
                    6 => $body::<RowRegs2<6>>($($arg),*),
                    7 => $body::<RowRegs2<7>>($($arg),*),
                    _ => $body::<RowRegs2<8>>($($arg),*),
                }
            }
        }
    };
}
pub(crate) use regs_entries;

/// Which register driver applies to `nd` disparities on this CPU, if any.
#[derive(Clone, Copy, PartialEq)]
pub enum RegsLevel {
    Avx512,
    Avx2,
}

pub fn regs_level(nd: usize, pen: &Penalties) -> Option<RegsLevel> {
    if super::row_path_avx512::applies(nd, pen) {
        Some(RegsLevel::Avx512)
    } else if applies(nd, pen) {
        Some(RegsLevel::Avx2)
    } else {
        None
    }
}

/// Whether `RowRegs2` applies to rows of `nd` disparities (and AVX-512 does not).
pub fn applies(nd: usize, pen: &Penalties) -> bool {
    crate::simd::level() == crate::simd::AVX2 && nd.is_multiple_of(16) && (32..=128).contains(&nd) && pen.simd_len == nd
}

/// L(q, .) of the previous column in K registers of 16 lanes, and M(q).
pub struct RowRegs2<const K: usize> {
    l: [__m256i; K],
    m: i16,
}

impl<const K: usize> RowRegs2<K> {
    /// From a padded path row (`l[1 + d]` holds d) and its minimum.
    ///
    /// # Safety
    /// The CPU has AVX2; `l` holds at least 16 K + 1 values.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub unsafe fn load(l: &[i16], m: i16) -> Self {
        assert!(l.len() > 16 * K);
        RowRegs2 {
            // SAFETY: in bounds (asserted); unaligned loads.
            l: std::array::from_fn(|i| unsafe { _mm256_loadu_si256(l.as_ptr().add(1 + 16 * i).cast()) }),
            m,
        }
    }

    /// No predecessor (the start of a row): zeros, M = 0, as `path::reset_row`.
    ///
    /// # Safety
    /// The CPU has AVX2.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub unsafe fn start() -> Self {
        RowRegs2 {
            l: [_mm256_setzero_si256(); K],
            m: 0,
        }
    }

    /// Back into a padded path row, and the minimum.
    ///
    /// # Safety
    /// As for `load`.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub unsafe fn store(&self, l: &mut [i16]) -> i16 {
        assert!(l.len() > 16 * K);
        for (i, v) in self.l.iter().enumerate() {
            // SAFETY: in bounds (asserted); unaligned stores.
            unsafe { _mm256_storeu_si256(l.as_mut_ptr().add(1 + 16 * i).cast(), *v) };
        }
        self.m
    }

    /// One step: L(p) from the registers and C'(p) = `cost`; the registers become L(p).
    /// With `fresh`, `acc = L(p)`, else `acc = sat(acc + L(p))`.
    ///
    /// # Safety
    /// The CPU has AVX2; `cost` and `acc` hold 16 K values.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub unsafe fn step(&mut self, cost: &[i16], acc: &mut [i16], fresh: bool, pen: &Penalties) {
        assert!(acc.len() >= 16 * K);
        // SAFETY: the caller's promise.
        unsafe { self.advance(cost, pen) };
        for (i, &l) in self.l.iter().enumerate() {
            // SAFETY: in bounds (asserted); unaligned loads and stores.
            unsafe {
                let a = acc.as_mut_ptr().add(16 * i).cast();
                let s = if fresh {
                    l
                } else {
                    _mm256_adds_epi16(_mm256_loadu_si256(a), l)
                };
                _mm256_storeu_si256(a, s);
            }
        }
    }

    /// One step whose L(p) is written to `out` (nd values).
    ///
    /// # Safety
    /// The CPU has AVX2; `cost` and `out` hold 16 K values.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub unsafe fn step_to(&mut self, cost: &[i16], out: &mut [i16], pen: &Penalties) {
        assert!(out.len() >= 16 * K);
        // SAFETY: the caller's promise.
        unsafe { self.advance(cost, pen) };
        for (i, &l) in self.l.iter().enumerate() {
            // SAFETY: in bounds (asserted); unaligned stores.
            unsafe { _mm256_storeu_si256(out.as_mut_ptr().add(16 * i).cast(), l) };
        }
    }

    /// The registers become L(p) from C'(p) = `cost`.
    ///
    /// # Safety
    /// The CPU has AVX2; `cost` holds 16 K values.
    #[target_feature(enable = "avx2")]
    #[inline]
    #[allow(clippy::needless_range_loop)] // (chunk i reads chunks i-1 and i+1 too)
    unsafe fn advance(&mut self, cost: &[i16], pen: &Penalties) {
        assert!(cost.len() >= 16 * K);
        let max = _mm256_set1_epi16(MAX_COST);
        let p1 = _mm256_set1_epi16(pen.simd_p1());
        let delta = _mm256_set1_epi16(pen.simd_delta(self.m));
        let mut next = [max; K];
        let mut m = max;
        for i in 0..K {
            let cur = self.l[i];
            let before = if i == 0 { max } else { self.l[i - 1] };
            let after = if i + 1 == K { max } else { self.l[i + 1] };
            // lo(d) = L(d-1): the last lane of `before`, then lanes 0..14; per 128-bit half,
            // alignr takes the 16 bytes ending 2 bytes into the half from the one below it
            let lo = _mm256_alignr_epi8::<14>(cur, _mm256_permute2x128_si256::<0x21>(before, cur));
            // hi(d) = L(d+1): lanes 1..15, then the first lane of `after`
            let hi = _mm256_alignr_epi8::<2>(_mm256_permute2x128_si256::<0x21>(cur, after), cur);
            // as in path::chunk: min(L, min(lo, hi) + P1, delta) - delta + C'
            let q = _mm256_min_epi16(cur, _mm256_adds_epi16(_mm256_min_epi16(lo, hi), p1));
            // SAFETY: in bounds (asserted); unaligned load.
            let c = unsafe { _mm256_loadu_si256(cost.as_ptr().add(16 * i).cast()) };
            next[i] = _mm256_adds_epi16(_mm256_subs_epi16(_mm256_min_epi16(q, delta), delta), c);
            m = _mm256_min_epi16(m, next[i]);
        }
        self.l = next;
        self.m = min_lanes(m);
    }
}

/// The smallest of 16 lanes: halving to 8 lanes, then `minpos` (unsigned: flipping the
/// sign bit maps the signed order onto it).
#[target_feature(enable = "avx2")]
#[inline]
pub(super) fn min_lanes(v: __m256i) -> i16 {
    let q = _mm_min_epi16(_mm256_castsi256_si128(v), _mm256_extracti128_si256::<1>(v));
    let flip = _mm_set1_epi16(i16::MIN);
    (_mm_cvtsi128_si32(_mm_minpos_epu16(_mm_xor_si128(q, flip))) as i16) ^ i16::MIN
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matching::sgbm::path::{reset_row, step_into};

    #[test]
    fn a_row_in_avx2_registers_is_the_row_in_memory() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return; // nothing to compare on this CPU
        }
        let mut seed = 5u64;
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
            for k in 2..=8usize {
                let nd = 16 * k;
                let pen = Penalties {
                    p1,
                    p2,
                    saturating_casts: k % 2 == 0,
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
                    // SAFETY: the test returns early without AVX2; rows of nd = 16 k values.
                    unsafe {
                        macro_rules! run {
                            ($k:literal) => {{
                                let mut h = RowRegs2::<$k>::load(&start, 0);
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
                            2 => run!(2),
                            3 => run!(3),
                            4 => run!(4),
                            5 => run!(5),
                            6 => run!(6),
                            7 => run!(7),
                            _ => run!(8),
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
