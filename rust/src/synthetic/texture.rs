//! Procedural surface textures of the synthetic scenes, fixed to the surface so every camera
//! sees the same pattern: solid value noise evaluated at the world point (metres) and a
//! checkerboard in a rectangle's own coordinates. A texture returns a brightness factor that
//! multiplies the surface colour; 1 is the plain colour.

/// Octaves of the noise: (feature size as a fraction of the texture scale, weight). Three
/// octaves give texture from the scale down to a quarter of it, so a surface stays
/// matchable from near to far.
const OCTAVES: [(f64, f64); 3] = [(1.0, 0.5), (0.5, 0.3), (0.25, 0.2)];
/// Stretches the noise (whose spread is small after interpolation and octave summing) so
/// contrast 1 uses most of the 0..2 factor range.
const NOISE_GAIN: f64 = 2.5;

const K: [u64; 4] = [
    0x9E37_79B9_7F4A_7C15,
    0xC2B2_AE3D_27D4_EB4F,
    0x1656_67B1_9E37_79F9,
    0xD6E8_FEB8_6659_FD93,
];

/// The final mixing of a lattice hash into a value in [0, 1).
fn finish(mut h: u64) -> f64 {
    h ^= h >> 32;
    h = h.wrapping_mul(K[3]);
    h ^= h >> 29;
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// A pseudo-random value in [0, 1) for an integer lattice point (splitmix-style mixing; the
/// same wrapping u64 arithmetic is easy to repeat in numpy).
pub fn lattice_value(i: i64, j: i64, k: i64, seed: u64) -> f64 {
    finish(
        (i as u64).wrapping_mul(K[0])
            ^ (j as u64).wrapping_mul(K[1])
            ^ (k as u64).wrapping_mul(K[2])
            ^ seed.wrapping_mul(K[3]),
    )
}

/// A fixed rotation of the noise lattice (rows), so that no world axis, and hence no wall or
/// floor, lines up with it and shows its grid.
const LATTICE: [[f64; 3]; 3] = [[0.8, 0.36, -0.48], [-0.6, 0.48, -0.64], [0.0, 0.8, 0.6]];

/// Lattice coordinates are clamped to +-2^62 (NaN to 0) so they convert to i64 and step by
/// one without overflow, however far a grazing hit lands.
const LATTICE_LIMIT: f64 = 4_611_686_018_427_387_904.0;

/// Value noise at `p` (lattice units) with smoothstep interpolation, in [0, 1).
pub fn value_noise(p: [f64; 3], seed: u64) -> f64 {
    let p = p.map(|v| {
        if v.is_nan() {
            0.0
        } else {
            v.clamp(-LATTICE_LIMIT, LATTICE_LIMIT)
        }
    });
    let base = [p[0].floor(), p[1].floor(), p[2].floor()];
    let fade = |t: f64| t * t * (3.0 - 2.0 * t);
    let f = [fade(p[0] - base[0]), fade(p[1] - base[1]), fade(p[2] - base[2])];
    let b = [base[0] as i64, base[1] as i64, base[2] as i64];
    // lattice_value's products, shared by the eight corners (xor is order-free, so every
    // corner hashes exactly as lattice_value would).
    let axis = |n: usize| {
        [
            (b[n] as u64).wrapping_mul(K[n]),
            (b[n].wrapping_add(1) as u64).wrapping_mul(K[n]),
        ]
    };
    let (hx, hy, hz) = (axis(0), axis(1), axis(2));
    let hs = seed.wrapping_mul(K[3]);
    let mut acc = 0.0;
    for corner in 0..8 {
        let (dx, dy, dz) = (corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
        let w = (if dx == 1 { f[0] } else { 1.0 - f[0] })
            * (if dy == 1 { f[1] } else { 1.0 - f[1] })
            * (if dz == 1 { f[2] } else { 1.0 - f[2] });
        acc += w * finish(hx[dx] ^ hy[dy] ^ hz[dz] ^ hs);
    }
    acc
}

/// Brightness factor of solid noise with features of `scale` metres, in [0, 2].
pub fn noise_factor(point: [f64; 3], scale: f64, contrast: f64, seed: u64) -> f64 {
    let mut n = 0.0;
    for (octave, (size, weight)) in OCTAVES.iter().enumerate() {
        let s = scale * size;
        let q = [point[0] / s, point[1] / s, point[2] / s];
        let r = &LATTICE;
        let p = [
            r[0][0] * q[0] + r[0][1] * q[1] + r[0][2] * q[2],
            r[1][0] * q[0] + r[1][1] * q[1] + r[1][2] * q[2],
            r[2][0] * q[0] + r[2][1] * q[1] + r[2][2] * q[2],
        ];
        n += weight * value_noise(p, seed.wrapping_add(octave as u64));
    }
    (1.0 + contrast * NOISE_GAIN * (2.0 * n - 1.0)).clamp(0.0, 2.0)
}

/// Brightness factor of a checkerboard of `square`-metre squares whose first square starts at
/// the rectangle's (-half_u, -half_v) corner: 1 on even squares, 1 - contrast on odd ones.
pub fn checker_factor(local: [f64; 3], half_u: f64, half_v: f64, square: f64, contrast: f64) -> f64 {
    let i = ((local[0] + half_u) / square).floor() as i64;
    let j = ((local[1] + half_v) / square).floor() as i64;
    if (i + j).rem_euclid(2) == 0 {
        1.0
    } else {
        1.0 - contrast
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_deterministic_bounded_and_seeded() {
        let p = [0.31, -1.7, 2.05];
        assert_eq!(noise_factor(p, 0.02, 0.6, 3), noise_factor(p, 0.02, 0.6, 3));
        assert_ne!(noise_factor(p, 0.02, 0.6, 3), noise_factor(p, 0.02, 0.6, 4));
        for k in 0..1000 {
            let q = [k as f64 * 0.0137, (k as f64 * 0.71).sin(), -0.3];
            let v = noise_factor(q, 0.05, 1.0, 0);
            assert!((0.0..=2.0).contains(&v));
            assert!((0.0..1.0).contains(&value_noise(q, 1)));
        }
        assert_eq!(noise_factor(p, 0.02, 0.0, 3), 1.0);
    }

    #[test]
    fn noise_equals_lattice_values_on_lattice_points() {
        assert_eq!(value_noise([2.0, -3.0, 5.0], 7), lattice_value(2, -3, 5, 7));
        assert_eq!(value_noise([-1.0, 0.0, 4.0], 9), lattice_value(-1, 0, 4, 9));
        let far = value_noise([1e300, f64::NEG_INFINITY, f64::NAN], 1);
        assert_eq!(far, lattice_value(1 << 62, -(1 << 62), 0, 1));
    }

    #[test]
    fn checker_alternates() {
        let f = |u: f64, v: f64| checker_factor([u, v, 0.0], 0.1, 0.1, 0.05, 1.0);
        assert_eq!(f(-0.09, -0.09), 1.0);
        assert_eq!(f(-0.04, -0.09), 0.0);
        assert_eq!(f(-0.04, -0.04), 1.0);
    }
}
