"""Drop-in replacements of OpenCV's stereo matchers: cv2's names, parameters, errors and numbers.

:class:`StereoBM` and :class:`StereoSGBM` give the int16 1/16-pixel disparities of
cv2.StereoBM / cv2.StereoSGBM (OpenCV 5.1) bit for bit; the post-filters
(:func:`filterSpeckles`, :func:`validateDisparity`, :func:`getValidDisparityROI`) likewise.
"""

from .constants import (
    STEREO_BM_PREFILTER_NORMALIZED_RESPONSE,
    STEREO_BM_PREFILTER_XSOBEL,
    STEREO_MATCHER_DISP_SCALE,
    STEREO_MATCHER_DISP_SHIFT,
    STEREO_SGBM_MODE_HH,
    STEREO_SGBM_MODE_HH4,
    STEREO_SGBM_MODE_SGBM,
    STEREO_SGBM_MODE_SGBM_3WAY,
    StereoBM_PREFILTER_NORMALIZED_RESPONSE,
    StereoBM_PREFILTER_XSOBEL,
    StereoMatcher_DISP_SCALE,
    StereoMatcher_DISP_SHIFT,
)
from .postfilter import (
    filter_speckles,
    filterSpeckles,
    get_valid_disparity_roi,
    getValidDisparityROI,
    validate_disparity,
    validateDisparity,
)
from .stereo_bm import StereoBM, StereoBM_create
from .stereo_sgbm import (
    StereoSGBM,
    StereoSGBM_create,
    StereoSGBM_MODE_HH,
    StereoSGBM_MODE_HH4,
    StereoSGBM_MODE_SGBM,
    StereoSGBM_MODE_SGBM_3WAY,
)

__all__ = [
    "STEREO_BM_PREFILTER_NORMALIZED_RESPONSE",
    "STEREO_BM_PREFILTER_XSOBEL",
    "STEREO_MATCHER_DISP_SCALE",
    "STEREO_MATCHER_DISP_SHIFT",
    "STEREO_SGBM_MODE_HH",
    "STEREO_SGBM_MODE_HH4",
    "STEREO_SGBM_MODE_SGBM",
    "STEREO_SGBM_MODE_SGBM_3WAY",
    "StereoBM_PREFILTER_NORMALIZED_RESPONSE",
    "StereoBM_PREFILTER_XSOBEL",
    "StereoMatcher_DISP_SCALE",
    "StereoMatcher_DISP_SHIFT",
    "StereoBM",
    "StereoBM_create",
    "StereoSGBM",
    "StereoSGBM_MODE_HH",
    "StereoSGBM_MODE_HH4",
    "StereoSGBM_MODE_SGBM",
    "StereoSGBM_MODE_SGBM_3WAY",
    "StereoSGBM_create",
    "filterSpeckles",
    "filter_speckles",
    "getValidDisparityROI",
    "get_valid_disparity_roi",
    "validateDisparity",
    "validate_disparity",
]
