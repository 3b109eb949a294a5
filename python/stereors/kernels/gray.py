"""The one rule by which every stereors function turns an incoming image into uint8 gray.

uint8 (H, W) passes through, (H, W, 1) is squeezed, (H, W, 3) BGR and (H, W, 4) BGRA are
converted as ``cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)`` / ``COLOR_BGRA2GRAY`` do
(Y = 0.299 R + 0.587 G + 0.114 B, rounded), so a colour image read by ``cv2.imread`` gives the
same matches as the gray one cv2 would make of it. Other dtypes are refused: a float or 16-bit
image has no agreed scale to 0..255, and guessing one would change the matches silently.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

__all__ = ["gray_u8"]


def gray_u8(image: Any, name: str = "image") -> np.ndarray:
    """``image`` as a uint8 (H, W) gray image.

    Parameters
    ----------
    image : numpy.ndarray
        uint8 gray (H, W) or (H, W, 1), BGR (H, W, 3) or BGRA (H, W, 4).
    name : str
        The argument's name, used in error messages.

    Returns
    -------
    numpy.ndarray
        uint8 (H, W); the input itself (or its (H, W) view) when it already is gray, so a
        strided view stays uncopied for the kernels that read strides.

    Raises
    ------
    TypeError
        Not a numpy array, not uint8, or not one of the shapes above.
    ValueError
        An empty image.

    Examples
    --------
    >>> bgr = np.zeros((2, 3, 3), np.uint8); bgr[..., 2] = 255   # pure red
    >>> int(gray_u8(bgr)[0, 0])
    76
    >>> gray_u8(np.zeros((2, 2), np.float32), "left")
    Traceback (most recent call last):
    ...
    TypeError: left must have dtype uint8 (gray, BGR or BGRA), got float32
    """
    if not isinstance(image, np.ndarray):
        raise TypeError(f"{name} must be a numpy.ndarray, got {type(image).__name__}")
    if image.dtype != np.uint8:
        raise TypeError(f"{name} must have dtype uint8 (gray, BGR or BGRA), got {image.dtype}")
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[:, :, 0]
    elif image.ndim == 3 and image.shape[2] in (3, 4) and image.size:
        code = cv2.COLOR_BGR2GRAY if image.shape[2] == 3 else cv2.COLOR_BGRA2GRAY
        return cv2.cvtColor(np.ascontiguousarray(image), code)
    if image.ndim not in (2, 3) or image.ndim == 3 and image.shape[2] not in (3, 4):
        raise TypeError(
            f"{name} must be a gray (H, W) or (H, W, 1), BGR (H, W, 3) or BGRA (H, W, 4) image, got shape {image.shape}"
        )
    if image.size == 0:
        raise ValueError(f"{name} must not be empty, got shape {image.shape}")
    return image
