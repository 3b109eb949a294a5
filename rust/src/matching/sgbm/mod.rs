//! cv2.StereoSGBM, bit-exact with OpenCV 5.1.0 (docs/opencv-stereo-spec.md section 3):
//! Birchfield-Tomasi costs, box aggregation, 5-, 8-, 3- or 4-path semi-global
//! aggregation in cv2's saturating int16 arithmetic, winner/uniqueness/sub-pixel/LR rules,
//! then a 3x3 median and the shared speckle filter (`crate::post::speckle`). Output: int16
//! disparities in 1/16 px, invalid = 16*(minDisparity-1).

mod block_sum;
mod full_dp;
mod hh4;
mod path;
mod paths_rows;
mod pixel_cost;
mod row_path_avx512;
mod saturate;
mod sweep;
mod three_way;
mod wavefront;
mod winner;

use crate::error::{Result, StereoError};
use ndarray::{Array2, ArrayView3};
use path::Penalties;
use pixel_cost::Geometry;
use winner::Decision;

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
#[derive(Clone, Copy, Debug)]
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

/// Everything the mode drivers need, after cv2's silent coercions (spec 3.1).
pub(crate) struct Setup {
    geom: Geometry,
    ftz: i32,
    sw2: usize,
    sh2: usize,
    p2_init: i16,
    pen: Penalties,
    decision: Decision,
}

/// Largest cost volume accepted, in bytes (a refusal names the size instead of aborting).
const MAX_VOLUME_BYTES: usize = 16 << 30;

/// A zeroed i16 buffer, or a StereoError naming its size when it cannot be allocated.
pub(crate) fn alloc_i16(len: usize, what: &'static str) -> Result<Vec<i16>> {
    let too_big = || StereoError::InvalidParameter {
        name: "numDisparities",
        value: format!(
            "a {what} buffer of {len} int16 values ({} MiB)",
            len.saturating_mul(2) >> 20
        ),
        expected: "small enough for the cost buffers to fit in memory",
    };
    if len.checked_mul(2).is_none_or(|b| b > MAX_VOLUME_BYTES) {
        return Err(too_big());
    }
    if len == 0 {
        return Ok(Vec::new());
    }
    let layout = std::alloc::Layout::array::<i16>(len).map_err(|_| too_big())?;
    // Zeroed pages straight from the allocator (fresh mappings are zero already, so a large
    // buffer is not written twice).
    // SAFETY: the layout has non-zero size.
    let ptr = unsafe { std::alloc::alloc_zeroed(layout) } as *mut i16;
    if ptr.is_null() {
        return Err(too_big());
    }
    // SAFETY: `ptr` was allocated by the global allocator with the layout of `len` i16s,
    // all initialised (zero); the Vec takes ownership with capacity `len`.
    Ok(unsafe { Vec::from_raw_parts(ptr, len, len) })
}

/// Large buffers kept between the calls of one matcher, as cv2 keeps its buffer in the
/// matcher: a call takes what it needs and gives it back, so repeated calls neither
/// allocate nor fault in fresh pages (the full-image volumes of MODE_HH/HH4 are far above
/// the size the C allocator recycles). Buffers come back holding old values: every user
/// writes before it reads.
#[derive(Default)]
pub struct Workspace {
    spare: Vec<Vec<i16>>,
}

/// Spare buffers a workspace keeps at most (a call takes a handful).
const MAX_SPARE: usize = 8;

impl Workspace {
    /// A buffer of at least `len` values (old contents where reused, zeros where new). A
    /// reused buffer keeps its whole length: cutting it to `len` would make the next call
    /// that needs all of it fill the rest again (for MODE_HH's volumes, hundreds of MB).
    pub(crate) fn take(&mut self, len: usize, what: &'static str) -> Result<Vec<i16>> {
        let fit = (0..self.spare.len())
            .filter(|&i| self.spare[i].len() >= len)
            .min_by_key(|&i| self.spare[i].len());
        match fit {
            Some(i) => Ok(self.spare.swap_remove(i)),
            None => alloc_i16(len, what),
        }
    }

    /// Keeps `v` for a later call (the smallest spare goes when there are too many).
    pub(crate) fn give(&mut self, v: Vec<i16>) {
        self.spare.push(v);
        if self.spare.len() > MAX_SPARE {
            let i = (0..self.spare.len()).min_by_key(|&i| self.spare[i].len()).unwrap_or(0);
            self.spare.swap_remove(i);
        }
    }
}

/// Memory the machine can give now (Linux: MemAvailable), or None where unknown.
fn available_memory() -> Option<u128> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u128 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Refuses a call whose buffers (estimated per mode, in bytes) cannot fit, naming the size,
/// before anything is allocated: touching more memory than there is would get the process
/// killed instead of raising.
fn check_memory(geom: &Geometry, sh2: usize, mode: SgbmMode) -> Result<()> {
    let row = geom.width1 as u128 * geom.nd as u128 * 2;
    let ring = |batch: u128| (batch + 2 * sh2 as u128 + 2) * row;
    let h = geom.height as u128;
    let paths = 2 * (geom.width1 as u128 + 2) * 3 * (geom.nd as u128 + 2) * 2;
    let bytes = match mode {
        SgbmMode::Sgbm => ring(2) + 4 * row + paths,
        SgbmMode::Hh | SgbmMode::Hh4 => ring(4) + 2 * h * row + paths,
        SgbmMode::ThreeWay => 4 * (ring(1) + 6 * row),
    };
    let limit = available_memory().map_or(MAX_VOLUME_BYTES as u128, |a| (a * 3 / 4).min(MAX_VOLUME_BYTES as u128));
    if bytes > limit {
        return Err(StereoError::InvalidParameter {
            name: "numDisparities",
            value: format!(
                "{} (the cost buffers of this call need {} MiB, at most {} MiB can be used)",
                geom.nd,
                bytes >> 20,
                limit >> 20
            ),
            expected: "small enough for the image size that the cost buffers fit in memory",
        });
    }
    Ok(())
}

fn cv_error(expected: &'static str, value: String, name: &'static str) -> StereoError {
    StereoError::InvalidParameter { name, value, expected }
}

/// Disparity map of cv2.StereoSGBM.compute. `left`/`right` are (H, W, channels) uint8 with
/// 1 or 3 channels.
pub fn stereo_sgbm(left: ArrayView3<u8>, right: ArrayView3<u8>, p: &SgbmParams) -> Result<Array2<i16>> {
    stereo_sgbm_with(left, right, p, &mut Workspace::default())
}

/// [`stereo_sgbm`] with the large buffers taken from (and given back to) `ws`.
pub fn stereo_sgbm_with(
    left: ArrayView3<u8>,
    right: ArrayView3<u8>,
    p: &SgbmParams,
    ws: &mut Workspace,
) -> Result<Array2<i16>> {
    let (h, w, cn) = left.dim();
    if left.dim() != right.dim() {
        let (a, b) = (left.dim(), right.dim());
        return Err(StereoError::ShapeMismatch {
            left_name: "left",
            left: vec![a.0, a.1, a.2],
            right_name: "right",
            right: vec![b.0, b.1, b.2],
        });
    }
    if cn != 1 && cn != 3 {
        return Err(cv_error(
            "1 or 3 (cv2 reads other channel counts with a 3-channel stride)",
            cn.to_string(),
            "image channels",
        ));
    }
    let mode = SgbmMode::from_cv(p.mode);
    if p.num_disparities <= 0 {
        return Err(cv_error("> 0", p.num_disparities.to_string(), "numDisparities"));
    }
    let nd = p.num_disparities as usize;
    if mode == SgbmMode::ThreeWay && nd % 8 != 0 {
        return Err(cv_error(
            "a multiple of 8 in MODE_SGBM_3WAY (cv2's scalar tail for other values is not reproduced)",
            nd.to_string(),
            "numDisparities",
        ));
    }
    if mode == SgbmMode::ThreeWay && p.uniqueness_ratio == 100 {
        return Err(cv_error(
            "!= 100 in MODE_SGBM_3WAY (cv2 divides by zero and crashes)",
            "100".into(),
            "uniquenessRatio",
        ));
    }
    let min_d = p.min_disparity;
    // Disparities and their 1/16 px values must fit cv2's int16 output.
    if !(-2000..=2000).contains(&min_d) || min_d as i64 + nd as i64 > 2000 {
        return Err(cv_error(
            "such that minDisparity and minDisparity+numDisparities lie in [-2000, 2000]",
            format!("{min_d} and {nd}"),
            "minDisparity",
        ));
    }
    let sw = if mode == SgbmMode::ThreeWay {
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
    let invalid = 16 * (min_d - 1);
    if width1 <= 0 || h == 0 {
        if mode == SgbmMode::ThreeWay && h > 0 {
            return Err(cv_error(
                "smaller than the image width in MODE_SGBM_3WAY (cv2 crashes or fails to allocate)",
                format!("{min_d}+{nd} for width {w}"),
                "minDisparity+numDisparities",
            ));
        }
        return Ok(Array2::from_elem((h, w), invalid as i16));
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
    check_memory(
        &Geometry {
            height: h,
            width: w,
            channels: cn,
            min_d,
            nd,
            min_x1: min_x1 as usize,
            width1,
        },
        sw,
        mode,
    )?;
    let p1 = if p.p1 > 0 { p.p1 } else { 2 };
    let p2 = (if p.p2 > 0 { p.p2 } else { 5 }).max(p1.wrapping_add(1));
    let geom = Geometry {
        height: h,
        width: w,
        channels: cn,
        min_d,
        nd,
        min_x1: min_x1 as usize,
        width1,
    };
    let st = Setup {
        geom,
        ftz: p.pre_filter_cap.max(15) | 1,
        sw2: sw,
        sh2: sw,
        p2_init: p2 as i16,
        pen: Penalties {
            p1,
            p2,
            saturating_casts: mode == SgbmMode::ThreeWay,
            simd_len: nd - nd % 8,
        },
        decision: Decision {
            min_d,
            nd,
            min_x1: min_x1 as usize,
            width1,
            width: w,
            uniqueness: if p.uniqueness_ratio >= 0 {
                p.uniqueness_ratio
            } else {
                10
            },
            disp12_max_diff: if p.disp12_max_diff > 0 { p.disp12_max_diff } else { 1 },
            three_way: mode == SgbmMode::ThreeWay,
        },
    };
    // i16s of a buffer that holds one u32 label per pixel (whatever its alignment)
    let speckle_labels = if p.speckle_window_size > 0 {
        h.saturating_mul(w).saturating_mul(2).saturating_add(2)
    } else {
        0
    };
    // The whole call runs on a pool thread, so its many small parallel sections are handed
    // between pool threads instead of waking the pool from outside each time.
    let raw = rayon::scope(|_| match mode {
        SgbmMode::Sgbm => full_dp::run(left, right, &st, false, ws, speckle_labels),
        SgbmMode::Hh => full_dp::run(left, right, &st, true, ws, speckle_labels),
        SgbmMode::Hh4 => hh4::run(left, right, &st, ws),
        SgbmMode::ThreeWay => three_way::run(left, right, &st, p.block_size, ws, speckle_labels),
    })?;
    let mut disp = raw;
    crate::post::median::median3_in_place(disp.view_mut());
    if p.speckle_window_size > 0 {
        // cv2 passes 16*speckleRange as the difference; its IPP path casts it to int16.
        let max_diff = wrap16_i64(16i32.wrapping_mul(p.speckle_range));
        let new_val = invalid as i16;
        // The labels go in a spare buffer of the matcher (MODE_HH/HH4's volumes are idle by
        // now), as cv2 lends its matcher buffer to its speckle filter.
        let mut lend = ws.take(speckle_labels, "speckle labels")?;
        // SAFETY: every bit pattern is a valid u32; align_to_mut keeps the part of the
        // buffer that is aligned for u32: of 2 * pixels + 2 i16s, at least one per pixel.
        let (_, labels, _) = unsafe { lend.align_to_mut::<u32>() };
        let filtered = crate::post::speckle::filter_speckles_with(
            disp.view_mut(),
            new_val,
            p.speckle_window_size as i64,
            max_diff,
            Some(labels),
            &mut Default::default(),
        );
        ws.give(lend);
        filtered?;
    }
    Ok(disp)
}

fn wrap16_i64(v: i32) -> i64 {
    v as i16 as i64
}

#[cfg(test)]
mod tests;
