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
