"""Stereo matchers behind one contract, ``(left, right) -> float32 disparity px, NaN invalid``
(:class:`Matcher`), built by factories registered under case-insensitive names, and the one
:func:`resolve_matcher` every pipeline and application goes through.
"""

from .builtin import BlockMatcher, SadMatcher, SemiGlobalMatcher, cv_disparities, from_cv2_disparity
from .registry import (
    DEFAULT_MATCHER,
    MATCHERS,
    Matcher,
    MatcherFactory,
    MatcherLike,
    build_matcher,
    compute_disparity,
    drop_speckles,
    get_matcher,
    left_right_check,
    register_matcher,
    resolve_matcher,
    right_disparity,
    unregister_matcher,
)
from .sad import sad_disparity

__all__ = [
    "DEFAULT_MATCHER",
    "MATCHERS",
    "BlockMatcher",
    "Matcher",
    "MatcherFactory",
    "MatcherLike",
    "SadMatcher",
    "SemiGlobalMatcher",
    "build_matcher",
    "compute_disparity",
    "cv_disparities",
    "drop_speckles",
    "from_cv2_disparity",
    "get_matcher",
    "left_right_check",
    "register_matcher",
    "resolve_matcher",
    "right_disparity",
    "sad_disparity",
    "unregister_matcher",
]
