"""Argument checks shared by the public API.

Every public function calls these first, so a wrong argument raises a ``TypeError``
(wrong type, dtype or number of dimensions) or a ``ValueError`` (wrong shape, range or
value) that names the argument and says what was expected, before any kernel runs.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from ..errors import StereoError

__all__ = [
    "StereoError",
    "array_2d",
    "image_u8",
    "integer",
    "odd_block",
    "positive_finite",
    "positive_int",
    "real",
    "same_shape",
    "flag",
]


def _native(arr: np.ndarray) -> np.ndarray:
    # The kernels read native-endian memory; a byte-swapped array is converted once.
    if not arr.dtype.isnative:
        return arr.astype(arr.dtype.newbyteorder("="))
    return arr


def array_2d(value: Any, name: str, dtypes: tuple[type, ...], *, allow_channel: bool = True) -> np.ndarray:
    """Return ``value`` as a 2-D native-endian array of one of ``dtypes``.

    Non-contiguous and Fortran-ordered arrays are accepted as they are (the kernels read
    strided views and copy only when they must). With ``allow_channel`` (the default, as the
    README promises), a (H, W, 1) array is
    taken as (H, W).
    """
    if not isinstance(value, np.ndarray):
        raise TypeError(f"{name} must be a numpy.ndarray, got {type(value).__name__}")
    if value.dtype.type not in dtypes:
        wanted = " or ".join(np.dtype(t).name for t in dtypes)
        raise TypeError(f"{name} must have dtype {wanted}, got {value.dtype}")
    if allow_channel and value.ndim == 3 and value.shape[2] == 1:
        value = value[:, :, 0]
    if value.ndim != 2:
        shape = "(H, W) or (H, W, 1)" if allow_channel else "(H, W)"
        raise TypeError(f"{name} must be a 2-D array of shape {shape}, got {value.ndim}-D shape {value.shape}")
    if value.size == 0:
        raise StereoError(f"{name} must not be empty, got shape {value.shape}")
    return _native(value)


def image_u8(value: Any, name: str) -> np.ndarray:
    """A uint8 gray image from gray (H, W) / (H, W, 1), BGR or BGRA input
    (:func:`stereors.kernels.gray.gray_u8`'s rule)."""
    from .gray import gray_u8

    return array_2d(gray_u8(value, name), name, (np.uint8,))


def same_shape(a: np.ndarray, a_name: str, b: np.ndarray, b_name: str) -> None:
    if a.shape != b.shape:
        raise StereoError(f"{a_name} and {b_name} must have the same shape, got {a.shape} and {b.shape}")


def integer(value: Any, name: str) -> int:
    """A Python or numpy integer (not a bool, not a float)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}")
    return int(value)


def positive_int(value: Any, name: str) -> int:
    v = integer(value, name)
    if v <= 0:
        raise StereoError(f"{name} must be a positive integer, got {v}")
    return v


def odd_block(value: Any, name: str, *, maximum: int) -> int:
    v = integer(value, name)
    if v < 1 or v % 2 == 0 or v > maximum:
        raise StereoError(f"{name} must be an odd integer from 1 to {maximum}, got {v}")
    return v


def real(value: Any, name: str) -> float:
    """A real number (int or float, not a bool); may be inf or NaN."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    try:
        return float(value)
    except OverflowError:  # an int beyond the float range (2**1024 and up)
        raise StereoError(f"{name} is too large for a float (beyond 1.8e308)") from None


def positive_finite(value: Any, name: str) -> float:
    v = real(value, name)
    if not math.isfinite(v) or v <= 0:
        raise StereoError(f"{name} must be a finite number > 0, got {v}")
    return v


def flag(value: Any, name: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be a bool, got {type(value).__name__}")
    return bool(value)


class ReadOnlyArrays:
    """Mixin for frozen result classes whose arrays are read-only: pickling keeps them
    read-only (numpy restores every array writeable, which would let a "frozen" object be
    changed in place after it crossed a process boundary)."""

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["__readonly__"] = [k for k, v in state.items() if isinstance(v, np.ndarray) and not v.flags.writeable]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        readonly = state.pop("__readonly__", ())
        self.__dict__.update(state)
        for k in readonly:
            self.__dict__[k].setflags(write=False)
