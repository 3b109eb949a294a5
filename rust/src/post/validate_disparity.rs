//! Left-right consistency check of a disparity map from its matching costs
//! (cv2.validateDisparity, docs/dropins.md §2.10). Shared by StereoBM and StereoSGBM.
//!
//! Disparities are int16 in 1/16 px; `invalid` = 16 (min_disparity - 1). Per row: every valid
//! left pixel x votes for the right pixel xr = x - round(d) it matched; each right pixel keeps
//! the disparity of its cheapest voter (first voter on ties). A left pixel is then invalidated
//! when both right pixels it may have matched (x - floor(d), x - ceil(d)) hold a disparity
//! that differs from its own by more than 16 disp12_max_diff; a right pixel nobody voted for
//! keeps the left pixel valid.

use crate::error::{Result, StereoError};
use ndarray::{ArrayView2, ArrayViewMut2};

/// Reusable per-row buffers.
#[derive(Default)]
pub struct ValidateScratch {
    best: Vec<i64>,
    d2: Vec<i32>,
}

/// The columns [min_x1, max_x1) a row check visits and the invalid value, as cv2 computes them.
pub fn check_range(width: usize, min_disparity: i64, num_disparities: i64) -> (i64, i64, i64) {
    let min_x1 = (min_disparity + num_disparities).max(0);
    let max_x1 = width as i64 + min_disparity.min(0);
    (min_x1, max_x1, 16 * (min_disparity - 1))
}

/// Checks one row in place. `cost[x]` is read only where `disp[x]` is valid.
pub fn validate_row<C: Copy + Into<i64>>(
    disp: &mut [i16],
    cost: &[C],
    min_disparity: i64,
    num_disparities: i64,
    disp12_max_diff: i64,
    s: &mut ValidateScratch,
) {
    let w = disp.len().min(cost.len());
    let (min_x1, max_x1, inv) = check_range(w, min_disparity, num_disparities);
    let thr = 16 * disp12_max_diff;
    if min_x1 >= max_x1 {
        return;
    }
    let (lo, hi) = (min_x1 as usize, max_x1 as usize);
    s.best.clear();
    s.best.resize(w, i64::MAX);
    s.d2.clear();
    s.d2.resize(w, inv.clamp(i32::MIN as i64, i32::MAX as i64) as i32);
    for (x, dx) in disp.iter_mut().enumerate().take(hi).skip(lo) {
        let d = *dx as i64;
        if d == inv {
            continue;
        }
        let xr = x as i64 - ((d + 8) >> 4);
        if (0..w as i64).contains(&xr) {
            let c: i64 = cost[x].into();
            if c < s.best[xr as usize] {
                s.best[xr as usize] = c;
                s.d2[xr as usize] = d as i32;
            }
        }
    }
    for (x, dx) in disp.iter_mut().enumerate().take(hi).skip(lo) {
        let d = *dx as i64;
        if d == inv {
            continue;
        }
        let mismatched = |xc: i64| {
            (0..w as i64).contains(&xc) && {
                let d2 = s.d2[xc as usize] as i64;
                d2 > inv && (d2 - d).abs() > thr
            }
        };
        if mismatched(x as i64 - (d >> 4)) && mismatched(x as i64 - ((d + 15) >> 4)) {
            *dx = inv as i16;
        }
    }
}

/// cv2.validateDisparity on a whole map, in place.
pub fn validate_disparity<C: Copy + Into<i64>>(
    mut disp: ArrayViewMut2<i16>,
    cost: ArrayView2<C>,
    min_disparity: i64,
    num_disparities: i64,
    disp12_max_diff: i64,
) -> Result<()> {
    crate::error::same_shape("disparity", disp.dim(), "cost", cost.dim())?;
    if num_disparities <= 0 {
        return Err(StereoError::InvalidParameter {
            name: "numberOfDisparities",
            value: num_disparities.to_string(),
            expected: "positive",
        });
    }
    let mut s = ValidateScratch::default();
    let mut drow = Vec::new();
    let mut crow = Vec::new();
    for (mut d, c) in disp.rows_mut().into_iter().zip(cost.rows()) {
        drow.clear();
        drow.extend(d.iter().copied());
        crow.clear();
        crow.extend(c.iter().copied());
        validate_row(
            &mut drow,
            &crow,
            min_disparity,
            num_disparities,
            disp12_max_diff,
            &mut s,
        );
        d.iter_mut().zip(&drow).for_each(|(a, &b)| *a = b);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::arr2;

    #[test]
    fn an_inconsistent_pixel_is_invalidated() {
        // md 0, nd 2: invalid -16, columns 2.. are checked.
        // x=2 (d=1) and x=3 (d=2) both vote for xr=1; x=3 is cheaper, so xr=1 holds d=32.
        // x=2: candidates 2-1=1 (d2 32 vs 16: > thr 0) twice -> invalid.
        let mut d = arr2(&[[-16i16, -16, 16, 32, -16]]);
        let c = arr2(&[[0i32, 0, 9, 3, 0]]);
        validate_disparity(d.view_mut(), c.view(), 0, 2, 0).unwrap();
        assert_eq!(d, arr2(&[[-16, -16, -16, 32, -16]]));
        // With disp12MaxDiff 1 (16 in 1/16 px) both stay.
        let mut d = arr2(&[[-16i16, -16, 16, 32, -16]]);
        validate_disparity(d.view_mut(), c.view(), 0, 2, 1).unwrap();
        assert_eq!(d, arr2(&[[-16, -16, 16, 32, -16]]));
    }

    #[test]
    fn bad_arguments_are_errors() {
        let mut d = arr2(&[[0i16; 4]]);
        let c = arr2(&[[0i16; 3]]);
        assert!(validate_disparity(d.view_mut(), c.view(), 0, 16, 1).is_err());
        let c = arr2(&[[0i16; 4]]);
        assert!(validate_disparity(d.view_mut(), c.view(), 0, 0, 1).is_err());
        // Huge parameters are no panic.
        validate_disparity(
            d.view_mut(),
            c.view(),
            i32::MIN as i64,
            i32::MAX as i64,
            i32::MAX as i64,
        )
        .unwrap();
    }
}
