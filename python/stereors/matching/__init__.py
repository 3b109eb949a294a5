"""Stereo matchers behind one contract, ``(left, right) -> float32 disparity px, NaN invalid``,
and the registry every pipeline resolves them through.
"""

from .registry import (
    MATCHERS,
    Matcher,
    NamedMatcher,
    compute_disparity,
    drop_speckles,
    from_cv2_disparity,
    get_matcher,
    left_right_check,
    register_matcher,
    resolve_matcher,
    right_disparity,
)
from .sad import sad_disparity

__all__ = [
    "MATCHERS",
    "Matcher",
    "NamedMatcher",
    "compute_disparity",
    "drop_speckles",
    "from_cv2_disparity",
    "get_matcher",
    "left_right_check",
    "register_matcher",
    "resolve_matcher",
    "right_disparity",
    "sad_disparity",
]
