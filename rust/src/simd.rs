//! Runtime SIMD dispatch. A kernel's inner loops are written once, as plain Rust that the
//! compiler vectorises, in an `#[inline(always)]` function; `multiversion!` declares a
//! dispatcher that runs that function compiled for AVX-512 (BW/VL) or AVX2 when the CPU
//! has them and for the baseline target otherwise. All builds execute the same operations
//! in the same order (no fused multiply-add, no reassociation), so they give identical
//! numbers; the environment variable `STEREORS_SIMD` (`portable`, `avx2`) caps the level
//! so that tests can compare the builds. [`level`] is the one switch: every kernel with a
//! vector path (StereoBM's row passes, SAD, StereoSGBM, the prefilters) asks it.
//!
//! (A closure cannot be forced inline into a `#[target_feature]` function, hence a macro
//! over named functions.)

use std::sync::atomic::{AtomicU8, Ordering};

/// Instruction-set levels of the dispatch.
pub const PORTABLE: u8 = 1;
pub const AVX2: u8 = 2;
pub const AVX512: u8 = 3;

static LEVEL: AtomicU8 = AtomicU8::new(0);

/// The level kernels run at: the best the CPU has, capped by `STEREORS_SIMD`. Detected
/// once; afterwards one relaxed load, inlined (a call inside a vector loop makes the
/// compiler save the vector registers around it).
#[inline(always)]
pub fn level() -> u8 {
    match LEVEL.load(Ordering::Relaxed) {
        0 => detect_once(),
        l => l,
    }
}

#[cold]
#[inline(never)]
fn detect_once() -> u8 {
    let l = detect();
    LEVEL.store(l, Ordering::Relaxed);
    l
}

fn detect() -> u8 {
    let cap = match std::env::var("STEREORS_SIMD").as_deref() {
        Ok("portable") => PORTABLE,
        Ok("avx2") => AVX2,
        _ => AVX512,
    };
    best_of_cpu().min(cap)
}

/// The best level the CPU runs. AVX2 includes POPCNT (StereoBM's AVX2 row pass counts mask
/// bits with it); every CPU with AVX2 has it, but it is checked, not assumed.
fn best_of_cpu() -> u8 {
    #[cfg(target_arch = "x86_64")]
    {
        let avx2 = std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("popcnt");
        if avx2 && std::is_x86_feature_detected!("avx512bw") && std::is_x86_feature_detected!("avx512vl") {
            AVX512
        } else if avx2 {
            AVX2
        } else {
            PORTABLE
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    PORTABLE
}

/// Tests compare the builds in one process: from now on kernels run at `cap` (at most what
/// the CPU has), or at `STEREORS_SIMD`'s level again with `None`. Any level gives the same
/// numbers, so a kernel running meanwhile on another thread is unaffected.
#[cfg(test)]
pub(crate) fn set_cap(cap: Option<u8>) {
    let l = match cap {
        Some(c) => best_of_cpu().min(c),
        None => detect(),
    };
    LEVEL.store(l, Ordering::Relaxed);
}

/// `multiversion!(fn name<T: Bound>(a: A, b: B) -> R => body_fn);` declares `name`, which
/// calls `body_fn(a, b)` compiled for the best instruction set available (`level`).
/// `body_fn` must be `#[inline(always)]`.
#[macro_export]
macro_rules! multiversion {
    (
        $vis:vis fn $name:ident $(<$($g:ident : $bound:path),+>)? ($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)?
        => $body:path
    ) => {
        #[inline]
        #[allow(clippy::too_many_arguments)]
        // the dispatch itself: target-feature functions are unsafe to call
        #[allow(unsafe_code)]
        $vis fn $name $(<$($g: $bound),+>)? ($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn with_avx512 $(<$($g: $bound),+>)? ($($arg: $ty),*) $(-> $ret)? {
                    $body($($arg),*)
                }
                #[target_feature(enable = "avx2")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn with_avx2 $(<$($g: $bound),+>)? ($($arg: $ty),*) $(-> $ret)? {
                    $body($($arg),*)
                }
                match $crate::simd::level() {
                    // SAFETY: `level` reports AVX-512 BW/VL only where the CPU has them,
                    // the only requirement of `with_avx512`; it computes what `$body` does.
                    $crate::simd::AVX512 => return unsafe { with_avx512($($arg),*) },
                    // SAFETY: likewise for AVX2.
                    $crate::simd::AVX2 => return unsafe { with_avx2($($arg),*) },
                    _ => {}
                }
            }
            $body($($arg),*)
        }
    };
}

/// Bit `j` set where `v[j] == x` (`LT`: `v[j] < x`). The compiler turns a plain loop of
/// this into a vector OR-reduction rather than a mask move, so the levels that have one
/// use it directly; all levels give the same bits.
#[inline(always)]
pub fn mask32<const LT: bool>(v: &[i16; 32], x: i16) -> u32 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        let l = level();
        if l == AVX512 {
            // SAFETY: the CPU has AVX-512 BW (level), the load is of 64 valid bytes.
            unsafe {
                let a = _mm512_loadu_si512(v.as_ptr().cast());
                let b = _mm512_set1_epi16(x);
                return if LT {
                    _mm512_cmplt_epi16_mask(a, b)
                } else {
                    _mm512_cmpeq_epi16_mask(a, b)
                };
            }
        }
        if l == AVX2 {
            // SAFETY: the CPU has AVX2 (level), the loads are of 2 x 32 valid bytes.
            unsafe {
                let b = _mm256_set1_epi16(x);
                let cmp = |p: *const i16| {
                    let a = _mm256_loadu_si256(p.cast());
                    if LT {
                        _mm256_cmpgt_epi16(b, a)
                    } else {
                        _mm256_cmpeq_epi16(a, b)
                    }
                };
                let (lo, hi) = (cmp(v.as_ptr()), cmp(v.as_ptr().add(16)));
                // packs interleaves 128-bit halves: reorder the 64-bit quarters to 0, 2, 1, 3
                let bytes = _mm256_permute4x64_epi64(_mm256_packs_epi16(lo, hi), 0b11_01_10_00);
                return _mm256_movemask_epi8(bytes) as u32;
            }
        }
    }
    let mut m = 0u32;
    for (j, &a) in v.iter().enumerate() {
        m |= ((if LT { a < x } else { a == x }) as u32) << j;
    }
    m
}

#[cfg(test)]
mod tests {
    #[test]
    fn lane_masks_are_the_lane_comparisons() {
        let mut v = [0i16; 32];
        for k in 0..200i32 {
            for (j, x) in v.iter_mut().enumerate() {
                *x = ((j as i32 * 7919 + k * 104729) % 9 - 4) as i16 * if k % 3 == 0 { 8191 } else { 1 };
            }
            for x in [-4i16, 0, 3, i16::MIN, i16::MAX] {
                let (mut eq, mut lt) = (0u32, 0u32);
                for (j, &a) in v.iter().enumerate() {
                    eq |= ((a == x) as u32) << j;
                    lt |= ((a < x) as u32) << j;
                }
                assert_eq!(super::mask32::<false>(&v, x), eq);
                assert_eq!(super::mask32::<true>(&v, x), lt);
            }
        }
    }
}
