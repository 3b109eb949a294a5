"""``stereors.StereoSGBM``: a drop-in for ``cv2.StereoSGBM`` (OpenCV 5.1.0) with identical int16
output in all four modes, computed by the Rust kernel with the GIL released, on all cores.

The API is cv2's on purpose (camelCase getters and setters, ``compute(left, right,
disparity=None)``, ``create``/``StereoSGBM_create``, the ``MODE_*`` constants, FileStorage
``save``/``write``/``read``/``load``), so replacing ``cv2.StereoSGBM_create`` with
``stereors.StereoSGBM_create`` changes nothing but the time.

Output: int16 disparity in 1/16 px (``DISP_SCALE``); invalid pixels are
``16 * (minDisparity - 1)``. :meth:`StereoSGBM.compute_float` gives float32 pixels with NaN.

As in cv2, parameters are not validated when set; at compute time they are coerced as cv2
does (P1 <= 0 means 2, P2 is at least P1 + 1, disp12MaxDiff <= 0 means 1 so the left-right
check is always on, preFilterCap is raised to 15 and made odd, ...; docs/dropins.md §3.1).

Where cv2 crashes, reads garbage or has undefined behaviour, stereors raises
:class:`stereors.StereoError` instead:

* images with 2, 4 or more channels (cv2 reads them with a 3-channel stride);
* uniquenessRatio == 100 in MODE_SGBM_3WAY (cv2 divides by zero and kills the process);
* numDisparities < 0 (cv2: an out-of-memory error), or minDisparity + numDisparities
  outside [-2000, 2000] (1/16 px values that no longer fit int16);
* blockSize/2 not below the number of columns with a full disparity range in MODE_SGBM,
  MODE_HH and MODE_SGBM_3WAY (cv2 reads past its cost row; 5.1.0 rejects most such cases
  itself for MODE_SGBM/HH), and an empty column range in 3WAY (minDisparity +
  numDisparities >= width: cv2 crashes with a segmentation fault or an out-of-memory error);
* MODE_SGBM_3WAY with numDisparities not a multiple of 8: cv2's scalar tail for the last
  disparities (which differs from its SIMD code) is not reproduced.

Exactness limits: MODE_HH4 reproduces cv2's multi-threaded column split (8 ranges), which
is what cv2 uses with more than one thread; with ``cv2.setNumThreads(1)`` cv2 can differ from
itself once the cost sums saturate. With numDisparities not a multiple of 8 (MODE_SGBM, HH,
HH4), the last ``numDisparities % 8`` disparities follow cv2's scalar code exactly while its
sums fit int16.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import _core
from ..errors import StereoError
from .compat import c_int, cv_error, not_an_array
from .constants import (
    DISP_SCALE,
    DISP_SHIFT,
    MODE_HH,
    MODE_HH4,
    MODE_SGBM,
    MODE_SGBM_3WAY,
    StereoSGBM_MODE_HH,
    StereoSGBM_MODE_HH4,
    StereoSGBM_MODE_SGBM,
    StereoSGBM_MODE_SGBM_3WAY,
)
from .matcher_base import StereoMatcher, factory_doc
from .stereo_bm import StereoBM

__all__ = [
    "StereoSGBM",
    "StereoSGBM_MODE_HH",
    "StereoSGBM_MODE_HH4",
    "StereoSGBM_MODE_SGBM",
    "StereoSGBM_MODE_SGBM_3WAY",
    "StereoSGBM_create",
]


_INPUT_ASSERTION = "left.size() == right.size() && left.type() == right.type() && left.depth() == CV_8U"
_SGBM_FUNC = "void cv::computeDisparitySGBM(const Mat&, const Mat&, Mat&, const StereoSGBMParams&)"


def _image(value: Any, name: str) -> np.ndarray:
    """An input image as cv2 sees it, viewed as (H, W, channels) without copying: ``None`` is
    an empty image, which fails cv2's input assertion (-215); other non-arrays fail as cv2's
    argument conversion does (-5). Both errors are also TypeErrors naming the argument."""
    if value is None:
        raise cv_error(-215, _INPUT_ASSERTION, "compute", type_error=True, hint=f"{name} is None, an empty image")
    if not isinstance(value, np.ndarray):
        raise not_an_array(value, name)
    if value.ndim == 0 or value.ndim > 3:
        raise cv_error(-215, "m->dims <= 2", "size_", type_error=True, hint=f"{name} has shape {value.shape}")
    if value.ndim == 1:
        return value.reshape(-1, 1, 1)
    return value[:, :, None] if value.ndim == 2 else value


class StereoSGBM(StereoMatcher):
    """Semi-global block matching, output identical to ``cv2.StereoSGBM``.

    Parameters
    ----------
    minDisparity : int
        Smallest disparity searched, pixels.
    numDisparities : int
        Number of disparities searched (pixels); need not be a multiple of 16.
    blockSize : int
        Matching window side, pixels (<= 0 means 5, or 3 in MODE_SGBM_3WAY; even sizes act
        as the next smaller odd one).
    P1, P2 : int
        Smoothness penalties for a disparity change of 1 and of more than 1 between
        neighbours (cost units; typical: ``8*cn*blockSize**2`` and ``32*cn*blockSize**2``).
    disp12MaxDiff : int
        Largest left-right disagreement kept, whole pixels (<= 0 means 1).
    preFilterCap : int
        Clip of the x-derivative cost plane (raised to at least 15 and made odd).
    uniquenessRatio : int
        Margin in percent by which the best cost must beat the others (< 0 means 10).
    speckleWindowSize, speckleRange : int
        Blobs of at most ``speckleWindowSize`` pixels whose neighbours differ by at most
        ``speckleRange`` pixels are invalidated (0 turns the filter off).
    mode : int
        ``MODE_SGBM`` (5 paths), ``MODE_HH`` (8 paths), ``MODE_SGBM_3WAY`` (3 paths, 4 row
        stripes) or ``MODE_HH4`` (4 paths); other values act as MODE_SGBM.

    Notes
    -----
    One object may be shared by several threads calling :meth:`compute` at once.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> right = rng.integers(0, 256, (60, 120), dtype=np.uint8)
    >>> left = np.roll(right, 6, axis=1)
    >>> d = StereoSGBM.create(0, 16, 5, P1=200, P2=800).compute(left, right)
    >>> int(np.median(d[d >= 0])) // DISP_SCALE
    6
    """

    MODE_SGBM = MODE_SGBM
    MODE_HH = MODE_HH
    MODE_SGBM_3WAY = MODE_SGBM_3WAY
    MODE_HH4 = MODE_HH4
    DISP_SHIFT = DISP_SHIFT
    DISP_SCALE = DISP_SCALE

    _CV_NAME = "StereoMatcher.SGBM"
    _CV_FIELDS = (
        ("minDisparity", "_min_disparity"),
        ("numDisparities", "_num_disparities"),
        ("blockSize", "_block_size"),
        ("speckleWindowSize", "_speckle_window_size"),
        ("speckleRange", "_speckle_range"),
        ("disp12MaxDiff", "_disp12_max_diff"),
        ("preFilterCap", "_pre_filter_cap"),
        ("uniquenessRatio", "_uniqueness_ratio"),
        ("P1", "_p1"),
        ("P2", "_p2"),
        ("mode", "_mode"),
    )

    def __init__(
        self,
        minDisparity: int = 0,
        numDisparities: int = 16,
        blockSize: int = 3,
        P1: int = 0,
        P2: int = 0,
        disp12MaxDiff: int = 0,
        preFilterCap: int = 0,
        uniquenessRatio: int = 0,
        speckleWindowSize: int = 0,
        speckleRange: int = 0,
        mode: int = MODE_SGBM,
    ) -> None:
        self._min_disparity = c_int(minDisparity, "minDisparity")
        self._num_disparities = c_int(numDisparities, "numDisparities")
        self._block_size = c_int(blockSize, "blockSize")
        self._p1 = c_int(P1, "P1")
        self._p2 = c_int(P2, "P2")
        self._disp12_max_diff = c_int(disp12MaxDiff, "disp12MaxDiff")
        self._pre_filter_cap = c_int(preFilterCap, "preFilterCap")
        self._uniqueness_ratio = c_int(uniquenessRatio, "uniquenessRatio")
        self._speckle_window_size = c_int(speckleWindowSize, "speckleWindowSize")
        self._speckle_range = c_int(speckleRange, "speckleRange")
        self._mode = c_int(mode, "mode")
        self._fresh_buffers()

    # buffers kept between calls, as cv2 keeps its buffer in the matcher
    _BUFFERS = ("_workspace",)

    def _fresh_buffers(self) -> None:
        self._workspace = _core.SgbmWorkspace()

    @staticmethod
    def create(
        minDisparity: int = 0,
        numDisparities: int = 16,
        blockSize: int = 3,
        P1: int = 0,
        P2: int = 0,
        disp12MaxDiff: int = 0,
        preFilterCap: int = 0,
        uniquenessRatio: int = 0,
        speckleWindowSize: int = 0,
        speckleRange: int = 0,
        mode: int = MODE_SGBM,
    ) -> StereoSGBM:
        """A new matcher (cv2.StereoSGBM.create)."""
        return StereoSGBM(
            minDisparity, numDisparities, blockSize, P1, P2, disp12MaxDiff, preFilterCap,
            uniquenessRatio, speckleWindowSize, speckleRange, mode,
        )  # fmt: skip

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={getattr(self, a)}" for k, a in self._CV_FIELDS)
        return f"StereoSGBM({fields})"

    # -- compute -------------------------------------------------------------------------

    def _invalid(self) -> int:
        v = (16 * (self._min_disparity - 1)) & 0xFFFF
        return v - 0x10000 if v >= 0x8000 else v

    def _disparity(self, left: Any, right: Any) -> np.ndarray:
        """cv2's checks in its order and with its messages, then the kernel."""
        lv, rv = _image(left, "left"), _image(right, "right")
        if lv.shape != rv.shape or lv.dtype != rv.dtype or lv.dtype != np.uint8:
            raise cv_error(-215, _INPUT_ASSERTION, "compute", type_error=lv.dtype != np.uint8 or rv.dtype != np.uint8)
        h, w, cn = lv.shape
        md, nd = self._min_disparity, self._num_disparities
        bs = self._block_size
        if self._mode not in (MODE_SGBM_3WAY, MODE_HH4):
            sw2 = (bs if bs > 0 else 5) // 2
            if w - (md + nd) <= sw2:
                raise cv_error(
                    -2,
                    "> Your input images are too small for your window size and max disparity, and will result in "
                    "non-deterministic SGBM results (expected: 'width - (params.minDisparity + params.numDisparities) "
                    "> params.calcSADWindowSize().width/2'), where\n>     'width - (params.minDisparity + "
                    f"params.numDisparities)' is {w - (md + nd)}\n> must be greater than\n>     "
                    f"'params.calcSADWindowSize().width/2' is {sw2}\n",
                    _SGBM_FUNC,
                )
        if nd == 0:
            raise cv_error(-215, "count > 0", "allocate")
        if cn not in (1, 3):
            raise StereoError(f"left and right must have 1 or 3 channels, got {cn} (cv2 reads other counts as garbage)")
        params = _core.SgbmParams(
            min_disparity=md,
            num_disparities=nd,
            block_size=bs,
            p1=self._p1,
            p2=self._p2,
            disp12_max_diff=self._disp12_max_diff,
            pre_filter_cap=self._pre_filter_cap,
            uniqueness_ratio=self._uniqueness_ratio,
            speckle_window_size=self._speckle_window_size,
            speckle_range=self._speckle_range,
            mode=self._mode,
        )
        return _core.stereo_sgbm(lv, rv, params, self._workspace)

    def compute(self, left: np.ndarray, right: np.ndarray, disparity: np.ndarray | None = None) -> np.ndarray:
        """Disparity of ``left`` against ``right`` (cv2.StereoSGBM.compute).

        Parameters
        ----------
        left, right : numpy.ndarray
            Rectified uint8 images of equal shape: (H, W), (H, W, 1) or (H, W, 3); any strides.
        disparity : numpy.ndarray, optional
            An int16 (H, W) or (H, W, 1) array is filled in place and returned; any other array
            is left untouched and a new one is returned (cv2's rule).

        Returns
        -------
        numpy.ndarray
            int16 (H, W) disparity in 1/16 px (``DISP_SCALE``); invalid pixels are
            ``16 * (minDisparity - 1)``.
        """
        res = self._disparity(left, right)
        target = StereoBM._output(disparity, res.shape)
        if target is None:
            return res
        target[...] = res
        assert disparity is not None
        return disparity

    def compute_float(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        """Disparity in pixels as float32 (the int16 result / 16), NaN where invalid."""
        res = self._disparity(left, right)
        out = res.astype(np.float32) / np.float32(DISP_SCALE)
        out[res == self._invalid()] = np.nan
        return out

    # -- getters and setters (cv2's: setters store without checking) ----------------------

    def getP1(self) -> int:
        return self._p1

    def setP1(self, P1: int) -> None:
        self._p1 = c_int(P1, "P1")

    def getP2(self) -> int:
        return self._p2

    def setP2(self, P2: int) -> None:
        self._p2 = c_int(P2, "P2")

    def getPreFilterCap(self) -> int:
        return self._pre_filter_cap

    def setPreFilterCap(self, preFilterCap: int) -> None:
        self._pre_filter_cap = c_int(preFilterCap, "preFilterCap")

    def getMode(self) -> int:
        return self._mode

    def setMode(self, mode: int) -> None:
        self._mode = c_int(mode, "mode")


# cv2's module-level alias of the factory (one definition, two names, as in cv2).
StereoSGBM_create = StereoSGBM.create
StereoSGBM.create.__doc__ = factory_doc(StereoSGBM, "A new matcher (cv2.StereoSGBM.create, also StereoSGBM_create).")
