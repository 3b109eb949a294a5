"""``stereors.StereoBM``: a drop-in for ``cv2.StereoBM`` (OpenCV 5.1.0) with identical int16
output, computed by the Rust kernel with the GIL released, on all cores.

The API is cv2's on purpose (camelCase getters and setters, ``compute(left, right,
disparity=None)``, ``create``/``StereoBM_create``, FileStorage ``save``/``write``/``read``), so
replacing ``cv2.StereoBM_create`` with ``stereors.StereoBM_create`` changes nothing but the time.

Output: int16 disparity in 1/16 px (``DISP_SCALE``); invalid pixels are
``16 * (minDisparity - 1)``. :meth:`StereoBM.compute_float` gives float32 pixels with NaN.

Divergences from cv2, where cv2's own result is undefined or racy (docs/dropins.md §2.12):

* preFilterCap > 31 or blockSize > 21 with disp12MaxDiff >= 0: cv2 reads its 16-bit cost
  buffer with 32-bit costs (stale, call-dependent data); stereors uses the true costs.
* An empty valid region (e.g. a 16-pixel-wide image with numDisparities 16 and blockSize 9):
  cv2 leaves a fresh output uninitialised; stereors returns it all invalid (a supplied
  ``disparity`` array keeps its contents, as in cv2).
* Custom ROI1/ROI2 with several threads: cv2 leaves rows of stripes outside the valid region
  uninitialised; stereors sets them invalid, as single-threaded cv2 does.
* minDisparity > 0: cv2 writes the "virtual" columns of each valid row past the row end.
  stereors reproduces the deterministic part (the row below the valid region, columns
  0..minDisparity-1, when the output rows are contiguous); the racy writes at cv2's internal
  stripe boundaries are invalid here (cv2's usual outcome).
* NORMALIZED_RESPONSE outside cv2's defined domain (image height < preFilterSize/2,
  preFilterSize 51 or 73..89 with extreme contrast): stereors clamps.
* A huge uniquenessRatio that overflows cv2's int arithmetic: stereors computes exactly.
* Disparities whose x16 value does not fit int16 (minDisparity below about -2047 or
  minDisparity + numDisparities above about 2047, on images wider than that): cv2 mixes
  wrapped and saturated values; stereors saturates the invalid value and wraps disparities.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from .. import _core
from .compat import c_int, cv_error, image_size, output_layout_ok, rect
from .constants import DISP_SCALE, DISP_SHIFT, PREFILTER_NORMALIZED_RESPONSE, PREFILTER_XSOBEL
from .matcher_base import StereoMatcher, factory_doc

__all__ = [
    "DISP_SCALE",
    "DISP_SHIFT",
    "PREFILTER_NORMALIZED_RESPONSE",
    "PREFILTER_XSOBEL",
    "StereoBM",
    "StereoBM_create",
]


_NAME = "StereoMatcher.BM"
# The kernel's parameter tuple (see _core.pyi).
# FileStorage keys in cv2's order, with the attribute each one stores.
_FIELDS = (
    ("minDisparity", "_min_disparity"),
    ("numDisparities", "_num_disparities"),
    ("blockSize", "_block_size"),
    ("speckleWindowSize", "_speckle_window_size"),
    ("speckleRange", "_speckle_range"),
    ("disp12MaxDiff", "_disp12_max_diff"),
    ("preFilterType", "_prefilter_type"),
    ("preFilterSize", "_prefilter_size"),
    ("preFilterCap", "_prefilter_cap"),
    ("textureThreshold", "_texture_threshold"),
    ("uniquenessRatio", "_uniqueness_ratio"),
)


class StereoBM(StereoMatcher):
    """Block matching stereo correspondence, output identical to ``cv2.StereoBM``.

    Parameters
    ----------
    numDisparities : int
        Disparities searched (a positive multiple of 16); <= 0 means 64, as in cv2.
    blockSize : int
        Odd SAD window side, 5..255 pixels, smaller than the image.

    Notes
    -----
    Setters store any int without checking; :meth:`compute` checks in cv2's order and raises
    :class:`stereors.StereoError` with cv2's message (attributes ``code``, ``err``, ``func``).
    One object may be shared by several threads calling :meth:`compute` at once.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> right = rng.integers(0, 256, (60, 120), dtype=np.uint8)
    >>> left = np.roll(right, 6, axis=1)
    >>> d = StereoBM.create(16, 9).compute(left, right)
    >>> int(np.median(d[d >= 0])) // DISP_SCALE
    6
    """

    PREFILTER_NORMALIZED_RESPONSE = PREFILTER_NORMALIZED_RESPONSE
    PREFILTER_XSOBEL = PREFILTER_XSOBEL
    DISP_SHIFT = DISP_SHIFT
    DISP_SCALE = DISP_SCALE

    _CV_NAME = _NAME
    _CV_FIELDS = _FIELDS

    def __init__(self, numDisparities: int = 0, blockSize: int = 21) -> None:
        nd = c_int(numDisparities, "numDisparities")
        self._num_disparities = nd if nd > 0 else 64
        self._block_size = c_int(blockSize, "blockSize")
        self._min_disparity = 0
        self._prefilter_type = PREFILTER_XSOBEL
        self._prefilter_size = 9
        self._prefilter_cap = 31
        self._texture_threshold = 10
        self._uniqueness_ratio = 15
        self._speckle_window_size = 0
        self._speckle_range = 0
        self._disp12_max_diff = -1
        self._roi1 = (0, 0, 0, 0)
        self._roi2 = (0, 0, 0, 0)
        self._fresh_buffers()

    _BUFFERS = ("_core",)

    def _fresh_buffers(self) -> None:
        self._core = _core.StereoBmMatcher()

    @staticmethod
    def create(numDisparities: int = 0, blockSize: int = 21) -> StereoBM:
        """A new matcher (cv2.StereoBM.create)."""
        return StereoBM(numDisparities, blockSize)

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={getattr(self, a)}" for k, a in _FIELDS)
        return f"StereoBM({fields}, ROI1={self._roi1}, ROI2={self._roi2})"

    # -- compute -------------------------------------------------------------------------

    def _checked(self, left: Any, right: Any) -> tuple[np.ndarray, np.ndarray, _core.BmParams]:
        """cv2's checks of compute, in its order and with its messages."""
        lsize, lok, lview = image_size(left, "left", "compute")
        rsize, rok, rview = image_size(right, "right", "compute")
        if lsize != rsize:
            raise cv_error(-209, "All the images must have the same size", "compute")
        if not (lok and rok) or lview is None or rview is None:
            raise cv_error(-210, "Both input images must have CV_8UC1", "compute", type_error=True)
        w, h = lsize
        if self._prefilter_type not in (PREFILTER_NORMALIZED_RESPONSE, PREFILTER_XSOBEL):
            raise cv_error(-211, "preFilterType must be = CV_STEREO_BM_NORMALIZED_RESPONSE", "compute")
        pfs = self._prefilter_size
        if pfs < 5 or pfs > 255 or pfs % 2 == 0:
            raise cv_error(-211, "preFilterSize must be odd and be within 5..255", "compute")
        if not 1 <= self._prefilter_cap <= 63:
            raise cv_error(-211, "preFilterCap must be within 1..63", "compute")
        bs = self._block_size
        if bs < 5 or bs > 255 or bs % 2 == 0 or bs >= min(w, h):
            raise cv_error(
                -211,
                "SADWindowSize must be odd, be within 5..255 and be not larger than image width or height",
                "compute",
            )
        nd = self._num_disparities
        if nd <= 0 or nd % 16 != 0:
            raise cv_error(-211, "numDisparities must be positive and divisible by 16", "compute")
        if self._texture_threshold < 0:
            raise cv_error(-211, "texture threshold must be non-negative", "compute")
        if self._uniqueness_ratio < 0:
            raise cv_error(-211, "uniqueness ratio must be non-negative", "compute")
        params = _core.BmParams(
            num_disparities=nd,
            block_size=bs,
            min_disparity=self._min_disparity,
            prefilter_type=self._prefilter_type,
            prefilter_size=pfs,
            prefilter_cap=self._prefilter_cap,
            texture_threshold=self._texture_threshold,
            uniqueness_ratio=self._uniqueness_ratio,
            speckle_window_size=self._speckle_window_size,
            speckle_range=self._speckle_range,
            disp12_max_diff=self._disp12_max_diff,
            roi1=self._roi1,
            roi2=self._roi2,
        )
        return lview, rview, params

    def _filtered(self) -> int:
        return int(np.clip(16 * (self._min_disparity - 1), -32768, 32767))

    def compute(self, left: np.ndarray, right: np.ndarray, disparity: np.ndarray | None = None) -> np.ndarray:
        """Disparity of ``left`` against ``right`` (cv2.StereoBM.compute).

        Parameters
        ----------
        left, right : numpy.ndarray
            Rectified 8-bit gray images of equal size, (H, W) or (H, W, 1); any strides.
        disparity : numpy.ndarray, optional
            An int16 (H, W) or (H, W, 1) array is filled in place and returned; any other array
            is left untouched and a new one is returned (cv2's rule).

        Returns
        -------
        numpy.ndarray
            int16 (H, W) disparity in 1/16 px (``DISP_SCALE``); invalid pixels are
            ``16 * (minDisparity - 1)``.
        """
        lview, rview, params = self._checked(left, right)
        h, w = lview.shape
        target = self._output(disparity, (h, w))
        # cv2's minDisparity > 0 row overflow is visible only in contiguous output rows.
        contiguous = target is None or target.strides[0] == w * 2
        res = self._core.compute(lview, rview, params, contiguous, False)
        if target is None:
            return res[0] if res is not None else np.full((h, w), self._filtered(), np.int16)
        if res is not None:
            target[...] = res[0]
        assert disparity is not None
        return disparity

    def compute_float(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        """Disparity in pixels as float32, NaN where invalid.

        The same decisions as :meth:`compute` (texture, uniqueness, left-right check and
        speckle filter on the 1/16 px map), with the sub-pixel step kept at 1/256 px (cv2's
        CV_32F output path, which cv2 offers only to C++ callers without post-filters).
        """
        lview, rview, params = self._checked(left, right)
        res = self._core.compute(lview, rview, params, True, True)
        if res is None or res[1] is None:
            return np.full(lview.shape, np.nan, np.float32)
        return res[1]

    @staticmethod
    def _output(disparity: Any, shape: tuple[int, int]) -> np.ndarray | None:
        """The 2-D int16 view to fill in place, or None for a new array (cv2's output rules)."""
        if disparity is None:
            return None
        if not isinstance(disparity, np.ndarray):
            raise cv_error(-5, "disparity is not a numpy array, neither a scalar", "compute", type_error=True)
        if not disparity.flags.writeable:
            raise cv_error(
                -5,
                "disparity marked as output argument, but provided NumPy array marked as readonly",
                "compute",
                type_error=True,
            )
        if not output_layout_ok(disparity):
            raise cv_error(
                -5, "Layout of the output array disparity is incompatible with cv::Mat", "compute", type_error=True
            )
        if disparity.dtype != np.int16:
            return None
        if disparity.shape == shape:
            return disparity
        if disparity.shape == (*shape, 1):
            return disparity[:, :, 0]
        return None

    # -- getters and setters (cv2's: setters store without checking) ----------------------

    def getPreFilterType(self) -> int:
        return self._prefilter_type

    def setPreFilterType(self, preFilterType: int) -> None:
        self._prefilter_type = c_int(preFilterType, "preFilterType")

    def getPreFilterSize(self) -> int:
        return self._prefilter_size

    def setPreFilterSize(self, preFilterSize: int) -> None:
        self._prefilter_size = c_int(preFilterSize, "preFilterSize")

    def getPreFilterCap(self) -> int:
        return self._prefilter_cap

    def setPreFilterCap(self, preFilterCap: int) -> None:
        self._prefilter_cap = c_int(preFilterCap, "preFilterCap")

    def getTextureThreshold(self) -> int:
        return self._texture_threshold

    def setTextureThreshold(self, textureThreshold: int) -> None:
        self._texture_threshold = c_int(textureThreshold, "textureThreshold")

    def getSmallerBlockSize(self) -> int:
        return 0  # cv2's getter always answers 0

    def setSmallerBlockSize(self, blockSize: int) -> None:
        c_int(blockSize, "blockSize")  # cv2's setter does nothing

    def getROI1(self) -> tuple[int, int, int, int]:
        return self._roi1

    def setROI1(self, roi1: Any) -> None:
        self._roi1 = rect(roi1, "roi1")

    def getROI2(self) -> tuple[int, int, int, int]:
        return self._roi2

    def setROI2(self, roi2: Any) -> None:
        self._roi2 = rect(roi2, "roi2")

    # -- cv::Algorithm (write/save/load from CvFileStorage) ----------------------------

    def read(self, fn: cv2.FileNode) -> None:
        """Read the parameters from a ``cv2.FileNode`` written by cv2 or :meth:`write`
        (as cv2, ROI1 and ROI2 are reset; a missing key reads as 0)."""
        super().read(fn)
        self._roi1 = self._roi2 = (0, 0, 0, 0)


def StereoBM_create(numDisparities: int = 0, blockSize: int = 21) -> StereoBM:
    """A new :class:`StereoBM` (cv2.StereoBM_create)."""
    return StereoBM(numDisparities, blockSize)


StereoBM.create.__doc__ = factory_doc(StereoBM, "A new matcher (cv2.StereoBM.create).")
StereoBM_create.__doc__ = factory_doc(StereoBM, "A new :class:`StereoBM` (cv2.StereoBM_create).")
