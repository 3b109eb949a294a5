//! Runtime SIMD dispatch. A kernel's inner loops are written once, as plain Rust that the
//! compiler vectorises, in an `#[inline(always)]` function; `multiversion!` declares a
//! dispatcher that runs that function compiled for AVX2 when the CPU has it and for the
//! baseline target otherwise. Both builds execute the same operations in the same order (no
//! fused multiply-add, no reassociation), so they give identical numbers.
//!
//! (A closure cannot be forced inline into a `#[target_feature]` function, hence a macro
//! over named functions.)

/// `multiversion!(fn name<T: Bound>(a: A, b: B) -> R => body_fn);` declares `name`, which
/// calls `body_fn(a, b)` compiled with AVX2 where available. `body_fn` must be
/// `#[inline(always)]`.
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
                #[target_feature(enable = "avx2")]
                unsafe fn with_avx2 $(<$($g: $bound),+>)? ($($arg: $ty),*) $(-> $ret)? {
                    $body($($arg),*)
                }
                if std::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports AVX2 (checked just above), the only
                    // requirement of `with_avx2`; it computes exactly what `$body` does.
                    return unsafe { with_avx2($($arg),*) };
                }
            }
            $body($($arg),*)
        }
    };
}
