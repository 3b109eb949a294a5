//! cv2's int16 arithmetic: SIMD adds, subtracts and multiplies saturate, casts wrap.

#[inline(always)]
pub fn sat_add(a: i16, b: i16) -> i16 {
    a.saturating_add(b)
}

#[inline(always)]
pub fn sat_sub(a: i16, b: i16) -> i16 {
    a.saturating_sub(b)
}

#[inline(always)]
pub fn sat_mul(a: i16, k: i32) -> i16 {
    sat16(a as i32 * k)
}

#[inline(always)]
pub fn sat16(v: i32) -> i16 {
    v.clamp(i16::MIN as i32, i16::MAX as i32) as i16
}

/// Two's-complement reinterpretation of the low 16 bits (a C cast to short).
#[inline(always)]
pub fn wrap16(v: i32) -> i16 {
    v as i16
}

/// The smallest of 32 lanes by halving (whole-vector minima and shuffles; a lane-by-lane
/// fold makes the compiler spill the vector and reload it piecewise).
#[inline(always)]
pub fn min_lanes32(v: [i16; 32]) -> i16 {
    let a: [i16; 16] = lanes(|j| v[j].min(v[j + 16]));
    min_lanes8(lanes(|j| a[j].min(a[j + 8])))
}

/// The smallest of 8 lanes by halving.
#[inline(always)]
pub fn min_lanes8(v: [i16; 8]) -> i16 {
    let b: [i16; 4] = lanes(|j| v[j].min(v[j + 4]));
    let c: [i16; 2] = lanes(|j| b[j].min(b[j + 2]));
    c[0].min(c[1])
}

/// An array of lanes from a per-lane expression: a plain counted loop that is always
/// inlined (`std::array::from_fn` is sometimes left as a call, which defeats vectorising).
#[inline(always)]
pub fn lanes<T: Copy + Default, const L: usize>(f: impl Fn(usize) -> T) -> [T; L] {
    let mut v = [T::default(); L];
    for (j, x) in v.iter_mut().enumerate() {
        *x = f(j);
    }
    v
}
