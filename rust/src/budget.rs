//! Memory checks made before a kernel allocates: a failed allocation in Rust aborts the
//! process ("memory allocation of N bytes failed"), so a kernel first asks whether its
//! buffers can be had and otherwise returns [`StereoError::OutOfMemory`] with the bytes.
//!
//! [`reserve`] asks the allocator for the kernel's whole peak in one block and gives it back
//! untouched (address space only: nothing is written, so no page is used). It fails under a
//! `ulimit -v` / RLIMIT_AS cap, for sizes the kernel's overcommit rule refuses outright, and
//! for sizes no address space holds; the kernel's own, smaller buffers then fit.

use crate::error::{Result, StereoError};

/// The OutOfMemory error of `bytes` for `what` (saturated at u64::MAX).
pub fn out_of_memory(bytes: u128, what: &'static str) -> StereoError {
    StereoError::OutOfMemory {
        bytes: u64::try_from(bytes).unwrap_or(u64::MAX),
        limit: None,
        what,
    }
}

/// Bytes of `per_pixel` bytes for each of the `h x w` pixels (or cells), without overflow.
pub fn image_bytes((h, w): (usize, usize), per_pixel: usize) -> u128 {
    h as u128 * w as u128 * per_pixel as u128
}

/// Checks that `bytes` can be allocated now; `what` names the buffers in the error.
pub fn reserve(bytes: u128, what: &'static str) -> Result<()> {
    // Small requests cannot fail in a way worth a system call.
    if bytes <= 1 << 20 {
        return Ok(());
    }
    let n = usize::try_from(bytes)
        .ok()
        .filter(|&n| n <= isize::MAX as usize)
        .ok_or_else(|| out_of_memory(bytes, what))?;
    let mut probe: Vec<u8> = Vec::new();
    probe.try_reserve_exact(n).map_err(|_| out_of_memory(bytes, what))
}

/// A vector of `len` copies of `fill`, or OutOfMemory naming `what`.
pub fn try_vec<T: Clone>(len: usize, fill: T, what: &'static str) -> Result<Vec<T>> {
    let bytes = len as u128 * std::mem::size_of::<T>() as u128;
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| out_of_memory(bytes, what))?;
    v.resize(len, fill);
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_no_address_space_holds_is_refused_with_its_bytes() {
        let e = reserve(image_bytes((1 << 40, 1 << 40), 4), "the test buffers").unwrap_err();
        assert!(matches!(e, StereoError::OutOfMemory { bytes: u64::MAX, .. }), "{e:?}");
        let e = reserve(1 << 62, "the test buffers").unwrap_err();
        assert!(e.to_string().contains(&format!("({} bytes)", 1u64 << 62)), "{e}");
        assert!(try_vec(usize::MAX / 2, 0u32, "the test vector").is_err());
    }

    #[test]
    fn what_fits_is_allowed() {
        reserve(64 << 20, "the test buffers").unwrap();
        assert_eq!(try_vec(5, 7u8, "v").unwrap(), vec![7u8; 5]);
    }
}
