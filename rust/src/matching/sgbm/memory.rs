//! SGBM's large int16 buffers: refused with their size (in bytes) before they are touched
//! when they cannot fit, allocated zeroed, and kept between the calls of one matcher.

use super::pixel_cost::Geometry;
use super::setup::SgbmMode;
use crate::error::{Result, StereoError};

/// Largest cost volume accepted, in bytes (a refusal names the size instead of aborting).
const MAX_VOLUME_BYTES: u64 = 16 << 30;

fn out_of_memory(bytes: u64, what: &'static str) -> StereoError {
    StereoError::OutOfMemory {
        bytes,
        limit: None,
        what,
    }
}

/// A zeroed i16 buffer, or a StereoError naming its size when it cannot be allocated.
pub(crate) fn alloc_i16(len: usize, what: &'static str) -> Result<Vec<i16>> {
    let bytes = (len as u64).saturating_mul(2);
    if bytes > MAX_VOLUME_BYTES {
        return Err(StereoError::OutOfMemory {
            bytes,
            limit: Some(MAX_VOLUME_BYTES),
            what,
        });
    }
    if len == 0 {
        return Ok(Vec::new());
    }
    let layout = std::alloc::Layout::array::<i16>(len).map_err(|_| out_of_memory(bytes, what))?;
    // Zeroed pages straight from the allocator (fresh mappings are zero already, so a large
    // buffer is not written twice).
    // SAFETY: the layout has non-zero size (len > 0).
    let ptr = unsafe { std::alloc::alloc_zeroed(layout) } as *mut i16;
    if ptr.is_null() {
        return Err(out_of_memory(bytes, what));
    }
    // SAFETY: `ptr` was allocated by the global allocator with the layout of `len` i16s,
    // all initialised (zero); the Vec takes ownership with capacity `len`.
    Ok(unsafe { Vec::from_raw_parts(ptr, len, len) })
}

/// Bytes of a page: a load whose address matches a pending store's in the low 12 bits
/// waits for it ("4K aliasing"), and the L1 cache sets repeat at this period.
const PAGE: usize = 4096;

/// Values a row buffer is allocated beyond its rows, so that it can start on a page
/// boundary ([`page_start`]).
pub(crate) const PAGE_SLACK: usize = PAGE / 2;

/// Row stride (in i16) of SGBM's rows of `n` values: rows a page or longer are padded to a
/// multiple of a quarter page that is not a whole number of pages. Rows read and written
/// side by side (a cost row and its sums, two box-sum rows, rows of two threads) then start
/// 0, 1, 2 or 3 quarter pages apart within a page: never just below a pending store of
/// another stream (a load then waits for the store, see [`PAGE`]), and consecutive rows
/// spread over different cache sets.
pub(crate) fn row_stride(n: usize) -> usize {
    if n * 2 < PAGE {
        return n;
    }
    let quarter = PAGE / 4 / 2;
    let s = n.div_ceil(quarter) * quarter;
    if (s * 2).is_multiple_of(PAGE) {
        s + quarter
    } else {
        s
    }
}

/// The part of `buf` from its first page boundary (`buf` has [`PAGE_SLACK`] values more
/// than it needs for this): where a buffer starts within a page then does not depend on
/// the allocator (the row placement of [`row_stride`] holds between buffers too).
pub(crate) fn page_start(buf: &mut [i16]) -> &mut [i16] {
    let misaligned = buf.as_ptr() as usize % PAGE;
    let skip = if misaligned == 0 { 0 } else { (PAGE - misaligned) / 2 };
    let skip = skip.min(buf.len());
    &mut buf[skip..]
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
fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}

/// Bytes of the buffers a call of `mode` needs (estimated from the image and search size).
pub(crate) fn estimate_bytes(geom: &Geometry, sh2: usize, mode: SgbmMode) -> u128 {
    let row = row_stride(geom.width1 * geom.nd) as u128 * 2;
    let ring = |batch: u128| (batch + 2 * sh2 as u128 + 2) * row;
    let h = geom.height as u128;
    let paths = 2 * (geom.width1 as u128 + 2) * 3 * (geom.nd as u128 + 2) * 2;
    match mode {
        SgbmMode::Sgbm => ring(2) + 4 * row + paths,
        SgbmMode::Hh | SgbmMode::Hh4 => ring(4) + 2 * h * row + paths,
        SgbmMode::ThreeWay => 4 * (ring(1) + 6 * row),
    }
}

/// Refuses a call whose buffers cannot fit, naming the size, before anything is allocated:
/// touching more memory than there is would get the process killed instead of raising.
pub(crate) fn check_memory(geom: &Geometry, sh2: usize, mode: SgbmMode) -> Result<()> {
    let bytes = estimate_bytes(geom, sh2, mode);
    let limit = available_memory().map_or(MAX_VOLUME_BYTES, |a| (a.saturating_mul(3) / 4).min(MAX_VOLUME_BYTES));
    if bytes > limit as u128 {
        return Err(StereoError::OutOfMemory {
            bytes: bytes.min(u64::MAX as u128) as u64,
            limit: Some(limit),
            what: "the cost buffers of this call",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_huge_buffer_is_refused_with_its_size() {
        let err = alloc_i16(usize::MAX / 4, "test volume").unwrap_err();
        match &err {
            StereoError::OutOfMemory { bytes, what, .. } => {
                assert_eq!((*bytes, *what), ((usize::MAX / 4) as u64 * 2, "test volume"));
            }
            other => panic!("expected OutOfMemory, got {other:?}"),
        }
        assert!(err.to_string().contains("MiB"), "{err}");
        let g = Geometry {
            height: 8,
            width: 300_000,
            channels: 1,
            min_d: 0,
            nd: 1024,
            min_x1: 1024,
            width1: 298_976,
        };
        assert!(matches!(
            check_memory(&g, 1, SgbmMode::Hh4),
            Err(StereoError::OutOfMemory { .. })
        ));
        let small = Geometry {
            width: 2000,
            width1: 976,
            ..g
        };
        assert!(check_memory(&small, 1, SgbmMode::Sgbm).is_ok());
    }

    #[test]
    fn long_rows_start_at_different_quarter_pages() {
        for n in [100, 2047, 2048, 36_864, 147_456, 147_457, 300_001] {
            let s = row_stride(n);
            assert!(s >= n && s < n + PAGE, "{n} -> {s}");
            if n * 2 >= PAGE {
                assert_eq!(s * 2 % (PAGE / 4), 0, "{n} -> {s}");
                assert_ne!(s * 2 % PAGE, 0, "{n} -> {s}");
            }
        }
        let mut v = vec![0i16; 10_000];
        let p = page_start(&mut v[1..]);
        assert_eq!(p.as_ptr() as usize % PAGE, 0);
        assert!(p.len() + PAGE_SLACK >= 9_999);
    }

    #[test]
    fn a_workspace_hands_back_the_smallest_fitting_buffer() {
        let mut ws = Workspace::default();
        ws.give(vec![1; 10]);
        ws.give(vec![2; 4]);
        assert_eq!(ws.take(3, "t").unwrap(), vec![2; 4]);
        assert_eq!(ws.take(3, "t").unwrap(), vec![1; 10]);
        assert_eq!(ws.take(3, "t").unwrap(), vec![0; 3]);
    }
}
