//! Runtime SIMD dispatch. A kernel's inner loops are written once, as plain Rust that the
//! compiler vectorises, in an `#[inline(always)]` function; `multiversion!` declares a
//! dispatcher that runs that function compiled for AVX-512 (BW/VL) or AVX2 when the CPU
//! has them and for the baseline target otherwise. All builds execute the same operations
//! in the same order (no fused multiply-add, no reassociation), so they give identical
//! numbers; the environment variable `STEREORS_SIMD` (`portable`, `avx2`) caps the level
//! so that tests can compare the builds.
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
/// once; afterwards one relaxed load.
#[inline]
pub fn level() -> u8 {
    match LEVEL.load(Ordering::Relaxed) {
        0 => {
            let l = detect();
            LEVEL.store(l, Ordering::Relaxed);
            l
        }
        l => l,
    }
}

fn detect() -> u8 {
    let cap = match std::env::var("STEREORS_SIMD").as_deref() {
        Ok("portable") => PORTABLE,
        Ok("avx2") => AVX2,
        _ => AVX512,
    };
    #[cfg(target_arch = "x86_64")]
    let best = if std::is_x86_feature_detected!("avx512bw") && std::is_x86_feature_detected!("avx512vl") {
        AVX512
    } else if std::is_x86_feature_detected!("avx2") {
        AVX2
    } else {
        PORTABLE
    };
    #[cfg(not(target_arch = "x86_64"))]
    let best = PORTABLE;
    best.min(cap)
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
        $vis fn $name $(<$($g: $bound),+>)? ($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
                unsafe fn with_avx512 $(<$($g: $bound),+>)? ($($arg: $ty),*) $(-> $ret)? {
                    $body($($arg),*)
                }
                #[target_feature(enable = "avx2")]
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
