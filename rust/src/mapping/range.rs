//! The horizontal range of a point, sqrt(x^2 + y^2), for a decision that only depends on
//! it through a monotone step (a bin, a cut-off): `f64::hypot` (libm's, a few times dearer
//! than a square root) is computed only when the cheap root lies too close to a step for
//! the two to be certain to agree, so the decision is always hypot's.

/// `decide(x.hypot(y))`, for a `decide` that is monotone (non-decreasing) in the range.
#[inline]
pub fn decide_on_range<T: PartialEq>(x: f64, y: f64, decide: impl Fn(f64) -> T) -> T {
    let s = x * x + y * y;
    // Away from overflow and underflow, the root is within a few ulp (1e-15 relative) of
    // hypot; a step between r (1 - 1e-12) and r (1 + 1e-12) sends the case to hypot.
    if s.is_finite() && s > 1e-290 {
        let r = s.sqrt();
        let lo = decide(r * (1.0 - 1e-12));
        if lo == decide(r * (1.0 + 1e-12)) {
            return lo;
        }
    }
    decide(x.hypot(y))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_and_cut_offs_are_those_of_hypot() {
        let mut state = 0x2545F4914F6CDD1Du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let bin = 0.05;
        let floor_bin = |r: f64| (r < 6.0).then(|| (r / bin).floor() as i64);
        for k in 0..200_000 {
            let (x, y) = if k % 2 == 0 {
                (next() * 8.0 - 4.0, next() * 8.0 - 4.0)
            } else {
                // On a bin edge: (3k, 4k) has range 5k exactly.
                let m = (next() * 20.0).floor() * bin / 5.0;
                (3.0 * m, 4.0 * m)
            };
            assert_eq!(decide_on_range(x, y, floor_bin), floor_bin(x.hypot(y)), "{x} {y}");
        }
        for (x, y) in [
            (f64::NAN, 1.0),
            (f64::INFINITY, 0.0),
            (1e200, 1e200),
            (1e-200, 0.0),
            (0.0, 0.0),
        ] {
            assert_eq!(decide_on_range(x, y, floor_bin), floor_bin(x.hypot(y)));
            assert_eq!(decide_on_range(x, y, |r| r > 3.0), x.hypot(y) > 3.0);
        }
    }
}
