//! The one error type of the kernels. Each variant carries the offending values so the
//! Python layer can raise a ValueError that names the argument and what was expected.

use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum StereoError {
    /// Two arrays that must have the same shape do not.
    ShapeMismatch {
        left_name: &'static str,
        left: Vec<usize>,
        right_name: &'static str,
        right: Vec<usize>,
    },
    /// A parameter is outside the range the kernel can honour.
    InvalidParameter {
        name: &'static str,
        value: String,
        expected: &'static str,
    },
    /// An array is too small for the requested operation.
    TooSmall {
        name: &'static str,
        shape: Vec<usize>,
        expected: String,
    },
    /// A buffer (or all the buffers of a call) would exceed the memory that can be used.
    /// `bytes` is what was asked for, `limit` what can be given where it is known.
    OutOfMemory {
        bytes: u64,
        limit: Option<u64>,
        what: &'static str,
    },
}

impl fmt::Display for StereoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StereoError::ShapeMismatch {
                left_name,
                left,
                right_name,
                right,
            } => write!(
                f,
                "{left_name} and {right_name} must have the same shape, got {left:?} and {right:?}"
            ),
            StereoError::InvalidParameter { name, value, expected } => {
                write!(f, "{name} must be {expected}, got {value}")
            }
            StereoError::TooSmall { name, shape, expected } => {
                write!(f, "{name} of shape {shape:?} is too small: {expected}")
            }
            StereoError::OutOfMemory { bytes, limit, what } => {
                write!(f, "{what}: {} MiB ({bytes} bytes) requested", bytes >> 20)?;
                match limit {
                    Some(l) => write!(f, ", more than the {} MiB that can be used", l >> 20),
                    None => write!(f, ", which could not be allocated"),
                }
            }
        }
    }
}

impl std::error::Error for StereoError {}

pub type Result<T> = std::result::Result<T, StereoError>;

/// Checks that two 2-D shapes agree.
pub fn same_shape(
    left_name: &'static str,
    left: (usize, usize),
    right_name: &'static str,
    right: (usize, usize),
) -> Result<()> {
    if left == right {
        Ok(())
    } else {
        Err(StereoError::ShapeMismatch {
            left_name,
            left: vec![left.0, left.1],
            right_name,
            right: vec![right.0, right.1],
        })
    }
}
