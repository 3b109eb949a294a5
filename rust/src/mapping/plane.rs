//! Plane fitting for Vyroubalová's ground plane (section 3.2) and the residual rule that
//! splits a disparity map into free and occupied pixels (equation 11).
//!
//! Points are (u, v, d): pixel column, pixel row, disparity in pixels. A plane is
//! n . p = offset with |n| = 1 (equations 5-7); the residual of a point is its signed
//! orthogonal distance n . p - offset (equation 6).
//!
//! RANSAC: hypothesis k (k = 0..iterations-1) draws three point indices from its own
//! SplitMix64 stream seeded with `seed + k * 0x9E3779B97F4A7C15` (wrapping), each index
//! `next() % n`; a degenerate sample (collinear or repeated points, or a plane parallel to the
//! d axis) scores zero inliers. Inliers are scored by the disparity residual
//! |residual / c| <= threshold (the distance along d, not the orthogonal one: in (u, v, d)
//! space u and v span hundreds of pixels and d a few tens, so orthogonal distance would let
//! a plane v = const through a few image rows win). The hypothesis with the most inliers wins,
//! the lowest k on a tie, so the answer does not depend on how hypotheses are spread over
//! threads. The final plane is the least-squares plane of the winner's inliers: through their
//! centroid, with the normal the eigenvector of the smallest eigenvalue of their scatter
//! matrix (equations 8-10), oriented so that c >= 0; the inliers are then re-selected with
//! that plane, within half the threshold, and the least-squares fit repeated, `REFINEMENTS`
//! times (near the horizon the floor and the foot of a wall differ by less than a pixel).
//! A hypothesis whose disparity slope down the image, -b / c, is below `min_slope` (a
//! fronto-parallel obstacle face has slope 0, a floor B cos(pitch) / height) scores zero.

use crate::error::{Result, StereoError};
use crate::parallel::{for_each_stripe, STRIPE_ROWS};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use ndarray::{Array2, ArrayView2};
use rayon::prelude::*;

/// Golden-ratio increment of SplitMix64, also used to space the hypotheses' streams.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// Most RANSAC hypotheses of one fit: far more than any inlier ratio worth fitting needs
/// (99.9 % confidence at 10 % inliers takes about 6900), and a bounded run time.
pub const MAX_ITERATIONS: usize = 100_000;

/// Least-squares refits after RANSAC (inliers re-selected with each refined plane).
pub const REFINEMENTS: usize = 2;

/// SplitMix64 (Steele, Lea, Flood 2014): tiny, fast, and easy to reproduce in a reference.
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GOLDEN);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Unit normal (a, b, c) over (u, v, d).
    pub normal: [f64; 3],
    pub offset: f64,
}

impl Plane {
    pub fn residual(&self, p: [f64; 3]) -> f64 {
        self.normal[0] * p[0] + self.normal[1] * p[1] + self.normal[2] * p[2] - self.offset
    }

    /// Measured minus plane disparity at (u, v): residual / c.
    pub fn disparity_residual(&self, p: [f64; 3]) -> f64 {
        self.residual(p) / self.normal[2]
    }

    fn is_degenerate(&self) -> bool {
        self.normal[2].abs() < 1e-9
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RansacParams {
    pub iterations: usize,
    /// Largest |disparity residual| of an inlier, pixels.
    pub threshold: f64,
    pub seed: u64,
    /// Smallest disparity slope down the image, -b / c, of an acceptable plane
    /// (f64::NEG_INFINITY accepts every plane).
    pub min_slope: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct PlaneFit {
    pub plane: Plane,
    /// Inliers of the final plane (|disparity residual| <= threshold) over all points.
    pub inlier_ratio: f64,
    /// Inlier mask of the final plane, one per point.
    pub inliers: Vec<bool>,
}

fn points_of(points: &ArrayView2<f64>) -> Result<Vec<[f64; 3]>> {
    let (n, k) = points.dim();
    if k != 3 {
        return Err(StereoError::TooSmall {
            name: "points",
            shape: vec![n, k],
            expected: "shape (N, 3)".into(),
        });
    }
    let pts: Vec<[f64; 3]> = points.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
    if pts.iter().any(|p| p.iter().any(|v| !v.is_finite())) {
        return Err(StereoError::InvalidParameter {
            name: "points",
            value: "a non-finite value".into(),
            expected: "finite",
        });
    }
    Ok(pts)
}

/// The plane through three points, None when they are (nearly) collinear.
fn plane_through(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> Option<Plane> {
    let (a, b, c) = (Vector3::from(a), Vector3::from(b), Vector3::from(c));
    let n = (b - a).cross(&(c - a));
    let len = n.norm();
    let scale = (b - a).norm() * (c - a).norm();
    // NaN-safe: a NaN length is degenerate too.
    if len.is_nan() || len <= 1e-9 * scale.max(1e-300) {
        return None;
    }
    let n = n / len;
    Some(Plane {
        normal: [n.x, n.y, n.z],
        offset: n.dot(&a),
    })
}

fn is_inlier(plane: &Plane, p: [f64; 3], threshold: f64) -> bool {
    plane.disparity_residual(p).abs() <= threshold
}

fn count_inliers(pts: &[[f64; 3]], plane: &Plane, threshold: f64, min_slope: f64) -> usize {
    if plane.is_degenerate() || -plane.normal[1] / plane.normal[2] < min_slope {
        return 0;
    }
    pts.iter().filter(|&&p| is_inlier(plane, p, threshold)).count()
}

/// Least-squares plane of `pts` (at least 3, not all collinear): smallest eigenvector of
/// the scatter matrix about the centroid, oriented with normal[2] >= 0.
/// The (x, y, z) rows of an (N, 3) array, or an error naming its shape.
pub fn points_from_rows(points: ndarray::ArrayView2<f64>) -> Result<Vec<[f64; 3]>> {
    let (n, k) = points.dim();
    if k != 3 {
        return Err(StereoError::InvalidParameter {
            name: "points",
            value: format!("an array of shape [{n}, {k}]"),
            expected: "an (N, 3) array of x, y, z rows",
        });
    }
    Ok(points.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect())
}

pub fn fit_plane_lsq(pts: &[[f64; 3]]) -> Result<Plane> {
    if pts.len() < 3 {
        return Err(StereoError::TooSmall {
            name: "points",
            shape: vec![pts.len(), 3],
            expected: "at least 3 points".into(),
        });
    }
    let n = pts.len() as f64;
    let mut centroid = Vector3::zeros();
    for p in pts {
        centroid += Vector3::from(*p);
    }
    centroid /= n;
    let mut scatter = Matrix3::zeros();
    for p in pts {
        let q = Vector3::from(*p) - centroid;
        scatter += q * q.transpose();
    }
    let eig = SymmetricEigen::new(scatter);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    // A line (two vanishing eigenvalues) has no unique plane.
    let (smallest, middle) = (eig.eigenvalues[order[0]], eig.eigenvalues[order[1]]);
    let largest = eig.eigenvalues[order[2]];
    if middle.is_nan() || middle <= 1e-12 * largest.max(1e-300) {
        return Err(StereoError::InvalidParameter {
            name: "points",
            value: format!("eigenvalues {smallest:.3e}, {middle:.3e}, {largest:.3e}"),
            expected: "points spanning a plane (not all on one line)",
        });
    }
    let mut normal: Vector3<f64> = eig.eigenvectors.column(order[0]).into_owned();
    normal /= normal.norm();
    if normal.z < 0.0 {
        normal = -normal;
    }
    Ok(Plane {
        normal: [normal.x, normal.y, normal.z],
        offset: normal.dot(&centroid),
    })
}

/// RANSAC for the inlier set, then the least-squares plane of the inliers.
pub fn fit_plane_ransac(points: ArrayView2<f64>, p: RansacParams) -> Result<PlaneFit> {
    let pts = points_of(&points)?;
    if p.iterations == 0 || p.iterations > MAX_ITERATIONS {
        return Err(StereoError::InvalidParameter {
            name: "iterations",
            value: p.iterations.to_string(),
            expected: "from 1 to 100000",
        });
    }
    if !(p.threshold.is_finite() && p.threshold > 0.0) || p.min_slope.is_nan() {
        return Err(StereoError::InvalidParameter {
            name: "threshold",
            value: p.threshold.to_string(),
            expected: "a finite number > 0",
        });
    }
    if pts.len() < 3 {
        return Err(StereoError::TooSmall {
            name: "points",
            shape: vec![pts.len(), 3],
            expected: "at least 3 points".into(),
        });
    }
    let n = pts.len() as u64;
    let stop = crate::cancel::token();
    let best = (0..p.iterations)
        .into_par_iter()
        .map(|k| {
            stop.check();
            let mut rng = SplitMix64::new(p.seed.wrapping_add((k as u64).wrapping_mul(GOLDEN)));
            let idx = [0; 3].map(|_| (rng.next_u64() % n) as usize);
            let count = plane_through(pts[idx[0]], pts[idx[1]], pts[idx[2]])
                .map_or(0, |plane| count_inliers(&pts, &plane, p.threshold, p.min_slope));
            (count, k, idx)
        })
        // Most inliers first, then the lowest k: a total order, so the reduction is
        // independent of the split.
        .reduce(
            || (0, usize::MAX, [0; 3]),
            |a, b| {
                if (b.0, std::cmp::Reverse(b.1)) > (a.0, std::cmp::Reverse(a.1)) {
                    b
                } else {
                    a
                }
            },
        );
    if best.0 < 3 {
        return Err(StereoError::InvalidParameter {
            name: "points",
            value: format!("{} points", pts.len()),
            expected: "points of which at least 3 lie on a plane (every sample was degenerate)",
        });
    }
    let seed_plane =
        plane_through(pts[best.2[0]], pts[best.2[1]], pts[best.2[2]]).ok_or(StereoError::InvalidParameter {
            name: "points",
            value: "a degenerate sample".into(),
            expected: "three points spanning a plane",
        })?;
    let mut plane = seed_plane;
    for round in 0..=REFINEMENTS {
        let t = if round == 0 { p.threshold } else { 0.5 * p.threshold };
        let inliers: Vec<[f64; 3]> = pts.iter().copied().filter(|&q| is_inlier(&plane, q, t)).collect();
        if inliers.len() < 3 {
            break;
        }
        match fit_plane_lsq(&inliers) {
            Ok(refit) if !refit.is_degenerate() => plane = refit,
            _ => break,
        }
    }
    let mask: Vec<bool> = pts.iter().map(|&q| is_inlier(&plane, q, p.threshold)).collect();
    let ratio = mask.iter().filter(|&&m| m).count() as f64 / pts.len() as f64;
    Ok(PlaneFit {
        plane,
        inlier_ratio: ratio,
        inliers: mask,
    })
}

/// Labels of Vyroubalová's obstacle rule (equation 11) on Δd = measured - expected disparity.
pub const LABEL_INVALID: u8 = 0;
pub const LABEL_FREE: u8 = 1;
pub const LABEL_OCCUPIED: u8 = 2;
/// Δd > high: nearer than anything standing on the floor could plausibly be (the paper
/// counts it as free; kept apart so a caller can choose).
pub const LABEL_ABOVE_HIGH: u8 = 3;

/// Per pixel: the expected ground disparity of `plane` at (u, v) = (column, row) is
/// (offset - a u - b v) / c; Δd = d - expected; free when Δd < low, occupied when
/// low <= Δd <= high, LABEL_ABOVE_HIGH when Δd > high; invalid where d is not finite.
pub fn classify_disparity(disparity: ArrayView2<f32>, plane: &Plane, low: f64, high: f64) -> Result<Array2<u8>> {
    crate::budget::reserve(crate::budget::image_bytes(disparity.dim(), 5), "the ground labels")?;
    if plane.normal[2].abs() < 1e-12 || plane.normal.iter().chain([&plane.offset]).any(|v| !v.is_finite()) {
        return Err(StereoError::InvalidParameter {
            name: "plane",
            value: format!("{:?}", plane),
            expected: "a finite plane with a non-zero disparity component",
        });
    }
    if low.is_nan() || high.is_nan() || high < low {
        return Err(StereoError::InvalidParameter {
            name: "high",
            value: high.to_string(),
            expected: "a number >= low",
        });
    }
    let [a, b, c] = plane.normal;
    let (h, w) = disparity.dim();
    let src = disparity.as_standard_layout();
    let src = src.as_slice().unwrap_or(&[]);
    let mut out = Array2::<u8>::zeros((h, w));
    let dst = out.as_slice_mut().expect("a new array is contiguous");
    for_each_stripe(dst, w, STRIPE_ROWS * 4, |y0, stripe| {
        let n = stripe.len();
        for (k, (o, &d)) in stripe.iter_mut().zip(&src[y0 * w..y0 * w + n]).enumerate() {
            if !d.is_finite() {
                continue;
            }
            let (v, u) = ((y0 + k / w) as f64, (k % w) as f64);
            let dd = d as f64 - (plane.offset - a * u - b * v) / c;
            *o = if dd < low {
                LABEL_FREE
            } else if dd <= high {
                LABEL_OCCUPIED
            } else {
                LABEL_ABOVE_HIGH
            };
        }
    });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ground_points(n: usize, seed: u64) -> Array2<f64> {
        let mut rng = SplitMix64::new(seed);
        let mut unit = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let mut out = Array2::<f64>::zeros((n, 3));
        for i in 0..n {
            let (u, v) = (unit() * 320.0, 120.0 + unit() * 120.0);
            let mut d = 0.1 * v - 8.0;
            if i % 4 == 0 {
                d += 5.0 + unit() * 20.0; // a quarter of outliers
            }
            out[[i, 0]] = u;
            out[[i, 1]] = v;
            out[[i, 2]] = d;
        }
        out
    }

    #[test]
    fn recovers_a_plane_through_outliers() {
        let pts = ground_points(2000, 7);
        let fit = fit_plane_ransac(
            pts.view(),
            RansacParams {
                iterations: 100,
                threshold: 0.5,
                seed: 1,
                min_slope: f64::NEG_INFINITY,
            },
        )
        .unwrap();
        let [a, b, c] = fit.plane.normal;
        // d = 0.1 v - 8: expected disparity slope and intercept.
        assert!((-b / c - 0.1).abs() < 1e-9 && (a / c).abs() < 1e-9, "{:?}", fit.plane);
        assert!((fit.plane.offset / c + 8.0).abs() < 1e-7);
        assert!((fit.inlier_ratio - 0.75).abs() < 1e-9);
        let again = fit_plane_ransac(
            pts.view(),
            RansacParams {
                iterations: 100,
                threshold: 0.5,
                seed: 1,
                min_slope: f64::NEG_INFINITY,
            },
        )
        .unwrap();
        assert_eq!(fit, again);
    }

    #[test]
    fn min_slope_skips_fronto_parallel_faces() {
        // A floor (d = 0.1 v - 8) and a bigger wall face at d = 20 (slope 0).
        let floor = ground_points(400, 3);
        // Every fourth point of ground_points is an outlier: keep the floor only.
        let mut pts: Vec<[f64; 3]> = floor
            .rows()
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % 4 != 0)
            .map(|(_, r)| [r[0], r[1], r[2]])
            .collect();
        for k in 0..600 {
            pts.push([(k % 30) as f64 * 3.0, 130.0 + (k / 30) as f64, 20.0]);
        }
        let arr = Array2::from_shape_fn((pts.len(), 3), |(i, j)| pts[i][j]);
        let any = fit_plane_ransac(
            arr.view(),
            RansacParams {
                iterations: 200,
                threshold: 0.5,
                seed: 0,
                min_slope: f64::NEG_INFINITY,
            },
        )
        .unwrap();
        assert!(
            (-any.plane.normal[1] / any.plane.normal[2]).abs() < 1e-6,
            "the wall wins without a slope bound"
        );
        let floor = fit_plane_ransac(
            arr.view(),
            RansacParams {
                iterations: 200,
                threshold: 0.5,
                seed: 0,
                min_slope: 0.01,
            },
        )
        .unwrap();
        assert!((-floor.plane.normal[1] / floor.plane.normal[2] - 0.1).abs() < 1e-9);
    }

    #[test]
    fn degenerate_input_is_an_error() {
        let line = Array2::from_shape_fn((10, 3), |(i, j)| (i * (j + 1)) as f64);
        assert!(fit_plane_ransac(
            line.view(),
            RansacParams {
                iterations: 10,
                threshold: 0.1,
                seed: 0,
                min_slope: f64::NEG_INFINITY
            }
        )
        .is_err());
        let two = Array2::<f64>::zeros((2, 3));
        assert!(fit_plane_ransac(
            two.view(),
            RansacParams {
                iterations: 10,
                threshold: 0.1,
                seed: 0,
                min_slope: f64::NEG_INFINITY
            }
        )
        .is_err());
        let mut nan = ground_points(10, 1);
        nan[[3, 2]] = f64::NAN;
        assert!(fit_plane_ransac(
            nan.view(),
            RansacParams {
                iterations: 10,
                threshold: 0.1,
                seed: 0,
                min_slope: f64::NEG_INFINITY
            }
        )
        .is_err());
    }

    #[test]
    fn residual_rule() {
        let plane = Plane {
            normal: [0.0, 0.0, 1.0],
            offset: 5.0,
        }; // expected d = 5 everywhere
        let d = ndarray::array![[5.0f32, 6.5, 12.0, f32::NAN]];
        let labels = classify_disparity(d.view(), &plane, 1.0, 5.0).unwrap();
        assert_eq!(
            labels,
            ndarray::array![[LABEL_FREE, LABEL_OCCUPIED, LABEL_ABOVE_HIGH, LABEL_INVALID]]
        );
    }
}
