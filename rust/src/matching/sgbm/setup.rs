//! cv2.StereoSGBM's argument checks and silent coercions (spec 3.1), before anything is
//! allocated: the parameters as a cv2 object holds them in, what the mode drivers and the
//! post-filters need out. Disparities in pixels, invalid = 16 * (minDisparity - 1) in 1/16 px.

use super::path::Penalties;
use super::pixel_cost::Geometry;
use super::winner::Decision;
use crate::error::{Result, StereoError};

/// cv2's mode constants; any other value behaves as MODE_SGBM (as in cv2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SgbmMode {
    Sgbm,
    Hh,
    ThreeWay,
    Hh4,
}

impl SgbmMode {
    pub fn from_cv(mode: i32) -> Self {
        match mode {
            1 => SgbmMode::Hh,
            2 => SgbmMode::ThreeWay,
            3 => SgbmMode::Hh4,
            _ => SgbmMode::Sgbm,
        }
    }
}

/// The parameters exactly as a cv2.StereoSGBM object holds them (no coercion yet).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SgbmParams {
    pub min_disparity: i32,
    pub num_disparities: i32,
    pub block_size: i32,
    pub p1: i32,
    pub p2: i32,
    pub disp12_max_diff: i32,
    pub pre_filter_cap: i32,
    pub uniqueness_ratio: i32,
    pub speckle_window_size: i32,
    pub speckle_range: i32,
    pub mode: i32,
}

/// The speckle filter cv2 runs after the median (only when speckleWindowSize > 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct SpeckleRule {
    pub window: i64,
    /// 16 * speckleRange, cast to int16 as cv2's IPP path does.
    pub max_diff: i64,
}

/// Everything the mode drivers need, after cv2's silent coercions.
#[derive(Debug)]
pub(crate) struct Setup {
    pub mode: SgbmMode,
    pub geom: Geometry,
    /// The prefilter cap: max(preFilterCap, 15) | 1.
    pub ftz: i32,
    /// Half window sizes (columns, rows).
    pub sw2: usize,
    pub sh2: usize,
    /// The value C' starts from (P2 wrapped to int16, as cv2 stores it).
    pub p2_init: i16,
    pub pen: Penalties,
    pub decision: Decision,
    /// The raw blockSize (MODE_SGBM_3WAY's stripe overlap uses it).
    pub block_size: i32,
    pub invalid: i16,
    pub speckle: Option<SpeckleRule>,
}

/// What a call will do.
#[derive(Debug)]
pub(crate) enum Plan {
    /// No column has a full disparity range (or the image has no rows): every pixel invalid.
    AllInvalid {
        shape: (usize, usize),
        invalid: i16,
    },
    Match(Box<Setup>),
}

fn bad(name: &'static str, value: String, expected: &'static str) -> StereoError {
    StereoError::InvalidParameter { name, value, expected }
}

/// The checks of cv2's compute (and stereors' refusals where cv2 is undefined), then its
/// coercions. `left`/`right` are (H, W, channels).
pub(crate) fn plan(left: (usize, usize, usize), right: (usize, usize, usize), p: &SgbmParams) -> Result<Plan> {
    let (h, w, cn) = left;
    if left != right {
        return Err(StereoError::ShapeMismatch {
            left_name: "left",
            left: vec![left.0, left.1, left.2],
            right_name: "right",
            right: vec![right.0, right.1, right.2],
        });
    }
    if cn != 1 && cn != 3 {
        let expected = "1 or 3 (cv2 reads other channel counts with a 3-channel stride)";
        return Err(bad("image channels", cn.to_string(), expected));
    }
    let mode = SgbmMode::from_cv(p.mode);
    let three_way = mode == SgbmMode::ThreeWay;
    if p.num_disparities <= 0 {
        return Err(bad("numDisparities", p.num_disparities.to_string(), "> 0"));
    }
    let nd = p.num_disparities as usize;
    if three_way && !nd.is_multiple_of(8) {
        let expected = "a multiple of 8 in MODE_SGBM_3WAY (cv2's scalar tail for other values is not reproduced)";
        return Err(bad("numDisparities", nd.to_string(), expected));
    }
    if three_way && p.uniqueness_ratio == 100 {
        let expected = "!= 100 in MODE_SGBM_3WAY (cv2 divides by zero and crashes)";
        return Err(bad("uniquenessRatio", "100".into(), expected));
    }
    let min_d = p.min_disparity;
    // Disparities and their 1/16 px values must fit cv2's int16 output.
    if !(-2000..=2000).contains(&min_d) || min_d as i64 + nd as i64 > 2000 {
        let expected = "such that minDisparity and minDisparity+numDisparities lie in [-2000, 2000]";
        return Err(bad("minDisparity", format!("{min_d} and {nd}"), expected));
    }
    let sw = if three_way {
        if p.block_size > 0 {
            p.block_size / 2
        } else {
            1
        }
    } else {
        (if p.block_size > 0 { p.block_size } else { 5 }) / 2
    } as usize;
    let max_d = min_d + nd as i32;
    // cv2 5.1.0 (PR #27305), modes 0 and 1 only.
    if matches!(mode, SgbmMode::Sgbm | SgbmMode::Hh) && (w as i64 - max_d as i64) <= sw as i64 {
        return Err(StereoError::TooSmall {
            name: "left",
            shape: vec![h, w],
            expected: "Your input images are too small for your window size and max disparity, and will result in non-deterministic SGBM results (width - (minDisparity + numDisparities) must exceed blockSize/2)".into(),
        });
    }
    let min_x1 = max_d.max(0) as i64;
    let max_x1 = w as i64 + min_d.min(0) as i64;
    let width1 = max_x1 - min_x1;
    let invalid = (16 * (min_d - 1)) as i16;
    if width1 <= 0 || h == 0 {
        if three_way && h > 0 {
            let expected = "smaller than the image width in MODE_SGBM_3WAY (cv2 crashes or fails to allocate)";
            return Err(bad(
                "minDisparity+numDisparities",
                format!("{min_d}+{nd} for width {w}"),
                expected,
            ));
        }
        return Ok(Plan::AllInvalid { shape: (h, w), invalid });
    }
    let width1 = width1 as usize;
    if matches!(mode, SgbmMode::Sgbm | SgbmMode::Hh | SgbmMode::ThreeWay) && sw >= width1 {
        // cv2 reads past its cost row here (undefined behaviour).
        return Err(StereoError::TooSmall {
            name: "left",
            shape: vec![h, w],
            expected: format!("blockSize/2 = {sw} must be below the {width1} columns with a full disparity range"),
        });
    }
    let p1 = if p.p1 > 0 { p.p1 } else { 2 };
    let p2 = (if p.p2 > 0 { p.p2 } else { 5 }).max(p1.wrapping_add(1));
    let min_x1 = min_x1 as usize;
    let geom = Geometry {
        height: h,
        width: w,
        channels: cn,
        min_d,
        nd,
        min_x1,
        width1,
    };
    Ok(Plan::Match(Box::new(Setup {
        mode,
        geom,
        ftz: p.pre_filter_cap.max(15) | 1,
        sw2: sw,
        sh2: sw,
        p2_init: p2 as i16,
        pen: Penalties {
            p1,
            p2,
            saturating_casts: three_way,
            simd_len: nd - nd % 8,
        },
        decision: Decision {
            min_d,
            nd,
            min_x1,
            width1,
            width: w,
            uniqueness: if p.uniqueness_ratio >= 0 {
                p.uniqueness_ratio
            } else {
                10
            },
            disp12_max_diff: if p.disp12_max_diff > 0 { p.disp12_max_diff } else { 1 },
            three_way,
        },
        block_size: p.block_size,
        invalid,
        speckle: (p.speckle_window_size > 0).then(|| SpeckleRule {
            window: p.speckle_window_size as i64,
            max_diff: 16i32.wrapping_mul(p.speckle_range) as i16 as i64,
        }),
    })))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(mode: i32) -> SgbmParams {
        SgbmParams {
            min_disparity: 0,
            num_disparities: 16,
            block_size: 3,
            p1: 0,
            p2: 0,
            disp12_max_diff: 0,
            pre_filter_cap: 0,
            uniqueness_ratio: -1,
            speckle_window_size: 0,
            speckle_range: 0,
            mode,
        }
    }

    fn setup(dims: (usize, usize, usize), p: &SgbmParams) -> Box<Setup> {
        match plan(dims, dims, p) {
            Ok(Plan::Match(s)) => s,
            other => panic!("expected a match plan, got {other:?}"),
        }
    }

    fn param_error(r: Result<Plan>) -> &'static str {
        match r {
            Err(StereoError::InvalidParameter { name, .. }) => name,
            other => panic!("expected an InvalidParameter error, got {other:?}"),
        }
    }

    #[test]
    fn unset_parameters_take_cv2s_defaults() {
        let s = setup((10, 40, 1), &params(0));
        assert_eq!((s.pen.p1, s.pen.p2, s.p2_init), (2, 5, 5));
        assert_eq!(s.ftz, 15);
        assert_eq!((s.decision.uniqueness, s.decision.disp12_max_diff), (10, 1));
        assert_eq!((s.sw2, s.sh2), (1, 1));
        assert_eq!(s.speckle, None);
        // blockSize <= 0: 5 in MODE_SGBM, a 3x3 window in 3WAY
        let s = setup(
            (10, 40, 1),
            &SgbmParams {
                block_size: 0,
                ..params(0)
            },
        );
        assert_eq!(s.sw2, 2);
        let s = setup(
            (10, 40, 1),
            &SgbmParams {
                block_size: 0,
                ..params(2)
            },
        );
        assert_eq!(s.sw2, 1);
    }

    #[test]
    fn coercions_follow_cv2() {
        let p = SgbmParams {
            p1: 100,
            p2: 50,
            pre_filter_cap: 40,
            speckle_window_size: 9,
            speckle_range: 4096,
            ..params(0)
        };
        let s = setup((10, 40, 3), &p);
        assert_eq!((s.pen.p1, s.pen.p2), (100, 101)); // P2 raised to P1 + 1
        assert_eq!(s.ftz, 41); // odd
                               // 16 * 4096 wraps to int16 zero
        assert_eq!(s.speckle, Some(SpeckleRule { window: 9, max_diff: 0 }));
        assert_eq!(s.invalid, -16);
        assert_eq!(SgbmMode::from_cv(7), SgbmMode::Sgbm);
        let s = setup(
            (10, 40, 1),
            &SgbmParams {
                min_disparity: -4,
                ..params(3)
            },
        );
        assert_eq!((s.geom.min_x1, s.geom.width1, s.invalid), (12, 24, -80));
        assert!(!s.pen.saturating_casts && setup((10, 40, 1), &params(2)).pen.saturating_casts);
    }

    #[test]
    fn refusals_name_the_parameter() {
        let d = (10, 40, 1);
        assert_eq!(
            param_error(plan(
                d,
                d,
                &SgbmParams {
                    num_disparities: 0,
                    ..params(0)
                }
            )),
            "numDisparities"
        );
        assert_eq!(
            param_error(plan(
                d,
                d,
                &SgbmParams {
                    num_disparities: 12,
                    ..params(2)
                }
            )),
            "numDisparities"
        );
        assert_eq!(
            param_error(plan(
                d,
                d,
                &SgbmParams {
                    uniqueness_ratio: 100,
                    ..params(2)
                }
            )),
            "uniquenessRatio"
        );
        assert_eq!(
            param_error(plan(
                d,
                d,
                &SgbmParams {
                    min_disparity: -2001,
                    ..params(0)
                }
            )),
            "minDisparity"
        );
        assert_eq!(
            param_error(plan(
                d,
                d,
                &SgbmParams {
                    min_disparity: 1990,
                    ..params(0)
                }
            )),
            "minDisparity"
        );
        assert_eq!(
            param_error(plan((10, 40, 2), (10, 40, 2), &params(0))),
            "image channels"
        );
        let wide = SgbmParams {
            min_disparity: 30,
            ..params(2)
        };
        assert_eq!(param_error(plan(d, d, &wide)), "minDisparity+numDisparities");
        assert!(matches!(
            plan(d, (10, 41, 1), &params(0)),
            Err(StereoError::ShapeMismatch { .. })
        ));
        // 40 - 32 > 8 = blockSize/2 passes cv2's check, the 8 full-range columns do not
        let big = SgbmParams {
            num_disparities: 32,
            block_size: 17,
            ..params(0)
        };
        assert!(matches!(plan(d, d, &big), Err(StereoError::TooSmall { .. })));
    }

    #[test]
    fn an_empty_search_is_all_invalid() {
        // MODE_HH4 has no small-image check: no full-range column, every pixel invalid
        let p = SgbmParams {
            min_disparity: 30,
            ..params(3)
        };
        assert!(matches!(
            plan((4, 40, 1), (4, 40, 1), &p),
            Ok(Plan::AllInvalid {
                shape: (4, 40),
                invalid: 464
            })
        ));
        assert!(matches!(
            plan((0, 40, 1), (0, 40, 1), &params(3)),
            Ok(Plan::AllInvalid { .. })
        ));
    }
}
