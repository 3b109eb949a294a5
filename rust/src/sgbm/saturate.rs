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
