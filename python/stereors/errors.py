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

import functools
from collections.abc import Callable
from typing import ParamSpec, TypeVar

import cv2

__all__ = ["CannotListenError", "StereoError", "boundary"]

_P = ParamSpec("_P")
_R = TypeVar("_R")


class StereoError(ValueError, cv2.error):
    """A stereo function or kernel rejected its arguments (bad shape, range or parameter), or
    a call would need more memory than can be had (the message gives the size)."""

    __module__ = "stereors"


class CannotListenError(OSError, StereoError):
    """A server (the station, the Foxglove bridge) cannot listen on the host and port it was
    given (in use, not an address of this machine): an OSError as socket code expects, and a
    StereoError (a ValueError) as every bad argument of stereors is."""

    __module__ = "stereors"


def boundary(what: str) -> Callable[[Callable[_P, _R]], Callable[_P, _R]]:
    """Decorator for a public function whose inputs reach OpenCV or duck-typed objects: a
    ``cv2.error`` that is not a StereoError becomes a StereoError, an ``OverflowError`` a
    StereoError and an ``AttributeError`` raised by a wrong kind of argument a TypeError, each
    naming ``what`` (the argument or the call), so only TypeError / ValueError / MemoryError
    leave the public API."""

    def wrap(func: Callable[_P, _R]) -> Callable[_P, _R]:
        @functools.wraps(func)
        def inner(*args: _P.args, **kwargs: _P.kwargs) -> _R:
            try:
                return func(*args, **kwargs)
            except StereoError:
                raise
            except cv2.error as exc:
                detail = getattr(exc, "err", None) or str(exc).strip().splitlines()[-1]
                if getattr(exc, "code", None) == -4:  # cv::Error::StsNoMem
                    raise MemoryError(f"{what}: OpenCV could not allocate ({detail})") from None
                raise StereoError(f"{what}: OpenCV refused the input ({detail})") from None
            except OverflowError as exc:
                notes = " ".join(getattr(exc, "__notes__", ()))
                raise StereoError(f"{what}: a number is out of range ({exc}{' ' + notes if notes else ''})") from None
            except AttributeError as exc:
                raise TypeError(f"{what}: the argument is not of the expected kind ({exc})") from None

        return inner

    return wrap
