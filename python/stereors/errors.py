"""stereors' one error type.

:class:`StereoError` is what stereors raises when an argument is out of range or a kernel
refuses its input. It is a ``ValueError`` (so ordinary Python code catches it) and a
``cv2.error`` (so code written for cv2's matchers, ``except cv2.error:``, keeps working when
the factory is swapped to stereors). The drop-ins fill cv2's attributes ``code``, ``err``,
``func``, ``file`` and ``line``.

This module imports nothing of stereors: the Rust extension raises this class, so it must be
importable before anything else.
"""

from __future__ import annotations

import cv2

__all__ = ["StereoError"]


class StereoError(ValueError, cv2.error):
    """A stereo function or kernel rejected its arguments (bad shape, range or parameter), or
    a call would need more memory than can be had (the message gives the size)."""

    __module__ = "stereors"
