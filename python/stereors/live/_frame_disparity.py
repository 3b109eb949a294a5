"""The frame's one match, handed to every map step: :class:`FrameDisparity` is the matcher
each map step is built with; it returns the disparity the match stage already computed
when a step asks for the pair that was matched (and the mirrored pair's, for a left-right
check or a right-view map), and matches anything else (an equalised pair, say) with the
frame's matcher. So each map is exactly what the step computes on its own with that
matcher, and no pair is matched twice.
"""

from __future__ import annotations

import threading

import numpy as np

from ..matching.registry import Matcher

__all__ = ["FrameDisparity", "match_pairs"]


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a is b or (a.shape == b.shape and a.dtype == b.dtype and bool(np.array_equal(a, b)))


class FrameDisparity:
    """A :class:`~stereors.matching.Matcher` that returns the disparities already computed
    for this frame's pairs and matches any other pair with ``matcher``.

    The map steps call it from their threads at once; :meth:`bind` sets the frame's pairs
    before they start. A pair it must match is matched under a lock (one matcher object).
    """

    # It hands out the output of a matcher resolve_matcher made (NaN invalid, float32, the
    # pair's shape): the maps' resolve_matcher takes it as it is.
    _stereors_checked = True

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.matcher: Matcher | None = None
        self.known: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self.extra_matches = 0

    def bind(self, matcher: Matcher, known: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> None:
        """The frame's matcher (one :func:`~stereors.matching.resolve_matcher` made) and its
        ``(left, right, disparity)`` results."""
        self.matcher, self.known = matcher, known

    def __call__(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        for lk, rk, d in self.known:
            if _same(left, lk) and _same(right, rk):
                return d.copy()
        with self._lock:
            assert self.matcher is not None
            self.extra_matches += 1
            return self.matcher(left, right)


def match_pairs(
    matcher: Matcher, left: np.ndarray, right: np.ndarray, mirrored: bool
) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    """The left view's disparity of the gray pair and the list :meth:`FrameDisparity.bind`
    takes: the pair and, with ``mirrored``, the mirrored pair a left-right check matches."""
    d = matcher(left, right)
    known = [(left, right, d)]
    if mirrored:
        # The mirrored pair: its left view is the mirrored right image (right_disparity's).
        flipped_l, flipped_r = np.ascontiguousarray(right[:, ::-1]), np.ascontiguousarray(left[:, ::-1])
        known.append((flipped_l, flipped_r, matcher(flipped_l, flipped_r)))
    return d, known
