"""What the cv2-shaped drop-ins (StereoBM, later StereoSGBM) share: cv2-style errors, cv2's
argument coercions for ints and rectangles, and its rules for numpy arrays passed as images
and as pre-allocated outputs.

Errors are :class:`stereors.StereoError` (a ``ValueError``) carrying cv2's own text, with the
attributes ``code``, ``err`` and ``func`` that ``cv2.error`` has; :class:`StereoTypeError`
(also a ``TypeError``) is used where the argument has the wrong type or dtype.
"""

from __future__ import annotations

import numbers
import sys
from typing import Any

import numpy as np

from ..errors import StereoError

__all__ = [
    "StereoTypeError",
    "cv_error",
    "not_an_array",
    "c_int",
    "rect",
    "image_size",
    "output_layout_ok",
]

_CODE_NAMES = {
    -5: "Bad argument",
    -209: "Sizes of input arguments do not match",
    -210: "Unsupported format or combination of formats",
    -211: "One of the arguments' values is out of range",
    -215: "Assertion failed",
}

_INT_MIN, _INT_MAX = -(2**31), 2**31 - 1


class StereoTypeError(StereoError, TypeError):
    """A cv2-compatible error about an argument's type or dtype (both StereoError and TypeError)."""


def cv_error(code: int, err: str, func: str, *, type_error: bool = False, hint: str = "") -> StereoError:
    """A StereoError whose text is cv2's ``(code:name) err in function 'func'``."""
    text = f"({code}:{_CODE_NAMES.get(code, 'Error')}) {err} in function '{func}'"
    if hint:
        text += f" ({hint})"
    e: StereoError = (StereoTypeError if type_error else StereoError)(text)
    e.code, e.err, e.func, e.msg = code, err, func, text
    # cv2.error's file and line name the C++ check; ours name the Python line that raised.
    caller = sys._getframe(1)
    if caller.f_code.co_name == "not_an_array":
        caller = caller.f_back or caller
    e.file, e.line = caller.f_code.co_filename, caller.f_lineno
    return e


def not_an_array(value: Any, name: str) -> StereoError:
    """cv2's error for an image argument that is not a numpy array: its argument conversion
    fails with Bad argument (-5); ours also names the argument. A cv2.error and a TypeError."""
    return cv_error(
        -5,
        f"Overload resolution failed: {name} must be a numpy.ndarray (a uint8 image), got {type(value).__name__}",
        "compute",
        type_error=True,
    )


def c_int(value: Any, name: str) -> int:
    """cv2's conversion of a Python argument to a C int: integers (numpy ones too) that fit in
    32 bits; ``None`` is 0 as in cv2; bools and floats are refused."""
    if value is None:
        return 0
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"Argument '{name}' must be integer, not bool")
    if not isinstance(value, numbers.Integral):
        raise TypeError(f"Argument '{name}' is required to be an integer, got {type(value).__name__}")
    v = int(value)
    if not _INT_MIN <= v <= _INT_MAX:
        raise ValueError(f"Argument '{name}': integer {v} won't fit into a C int")
    return v


def rect(value: Any, name: str) -> tuple[int, int, int, int]:
    """A cv::Rect from a sequence of 4 integers (x, y, width, height); ``None`` is (0, 0, 0, 0)."""
    if value is None:
        return (0, 0, 0, 0)
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise TypeError(
            f"Can't parse '{name}'. Expected a sequence of 4 integers (x, y, width, height), got {type(value).__name__}"
        )
    items = list(value)
    if len(items) != 4:
        raise TypeError(f"Can't parse '{name}'. Expected sequence length 4, got {len(items)}")
    out = []
    for i, v in enumerate(items):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral):
            raise TypeError(f"Can't parse '{name}'. Sequence item with index {i} has a wrong type")
        out.append(c_int(v, name))
    return (out[0], out[1], out[2], out[3])


def image_size(value: Any, name: str, func: str) -> tuple[tuple[int, int], bool, np.ndarray | None]:
    """How cv2 sees an input image: ((width, height), is CV_8UC1, 2-D uint8 view or None).

    ``None`` is an empty image; a 1-D array of N values is N x 1; (H, W, C) has C channels.
    Arrays of more than 3 dimensions fail cv2's ``m->dims <= 2`` assertion.
    """
    if value is None:
        return (0, 0), True, np.zeros((0, 0), np.uint8)
    if not isinstance(value, np.ndarray):
        raise not_an_array(value, name)
    if value.ndim > 3:
        raise cv_error(-215, "m->dims <= 2", "size_", type_error=True, hint=f"{name} has shape {value.shape}")
    if value.ndim == 0:
        raise TypeError(f"{name} must be an image array, got a 0-d array")
    a = value.reshape(value.shape[0], 1) if value.ndim == 1 else value
    shape = tuple(a.shape)
    size = (shape[1], shape[0])
    single = len(shape) == 2 or shape[2] == 1
    if not (single and a.dtype == np.uint8):
        return size, False, None
    return size, True, a if a.ndim == 2 else a[:, :, 0]


def output_layout_ok(a: np.ndarray) -> bool:
    """Whether cv2 can wrap ``a`` as a Mat without a copy (else it refuses an output array):
    native byte order and contiguous elements (and channels) within each row."""
    if not a.dtype.isnative:
        return False
    if a.ndim == 0 or a.ndim > 3 or a.size == 0:
        return True  # nothing to wrap (cv2 does not use these as the output)
    item = a.dtype.itemsize
    if a.ndim == 3 and a.shape[2] > 1 and a.strides[2] != item:
        return False
    inner = item * (a.shape[2] if a.ndim == 3 else 1)
    if a.ndim >= 2 and a.shape[1] > 1 and a.strides[1] != inner:
        return False
    if a.ndim == 1 and a.shape[0] > 1 and a.strides[0] != item:
        return False
    return True
