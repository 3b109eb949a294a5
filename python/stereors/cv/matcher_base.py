"""cv::StereoMatcher: the parameters StereoBM and StereoSGBM share (cv2's StereoMatcher
fields plus uniquenessRatio, which both declare), with cv2's getters and
setters (setters store any int without checking, as cv2's do; compute() checks)."""

from __future__ import annotations

import inspect

from .compat import c_int
from .filestorage import CvFileStorage

__all__ = ["StereoMatcher", "factory_doc"]


class StereoMatcher(CvFileStorage):
    """Base of the cv2-shaped matchers (cv2.StereoMatcher's part of their API)."""

    _min_disparity: int
    _num_disparities: int
    _block_size: int
    _speckle_window_size: int
    _speckle_range: int
    _disp12_max_diff: int
    _uniqueness_ratio: int
    # Attributes that hold kernel buffers (a cache, rebuilt by _fresh_buffers after
    # unpickling or copying): a matcher crosses a process boundary as its parameters only.
    _BUFFERS: tuple[str, ...] = ()

    def _fresh_buffers(self) -> None:
        """Give the matcher new, empty kernel buffers."""

    def __getstate__(self) -> dict[str, object]:
        return {k: v for k, v in self.__dict__.items() if k not in self._BUFFERS}

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._fresh_buffers()

    def getMinDisparity(self) -> int:
        return self._min_disparity

    def setMinDisparity(self, minDisparity: int) -> None:
        self._min_disparity = c_int(minDisparity, "minDisparity")

    def getNumDisparities(self) -> int:
        return self._num_disparities

    def setNumDisparities(self, numDisparities: int) -> None:
        self._num_disparities = c_int(numDisparities, "numDisparities")

    def getBlockSize(self) -> int:
        return self._block_size

    def setBlockSize(self, blockSize: int) -> None:
        self._block_size = c_int(blockSize, "blockSize")

    def getSpeckleWindowSize(self) -> int:
        return self._speckle_window_size

    def setSpeckleWindowSize(self, speckleWindowSize: int) -> None:
        self._speckle_window_size = c_int(speckleWindowSize, "speckleWindowSize")

    def getSpeckleRange(self) -> int:
        return self._speckle_range

    def setSpeckleRange(self, speckleRange: int) -> None:
        self._speckle_range = c_int(speckleRange, "speckleRange")

    def getUniquenessRatio(self) -> int:
        return self._uniqueness_ratio

    def setUniquenessRatio(self, uniquenessRatio: int) -> None:
        self._uniqueness_ratio = c_int(uniquenessRatio, "uniquenessRatio")

    def getDisp12MaxDiff(self) -> int:
        return self._disp12_max_diff

    def setDisp12MaxDiff(self, disp12MaxDiff: int) -> None:
        self._disp12_max_diff = c_int(disp12MaxDiff, "disp12MaxDiff")


def factory_doc(cls: type, summary: str) -> str:
    """``summary`` followed by the Parameters (and what follows) of ``cls``'s docstring: the
    factories take the class's parameters, and ``help(stereors.StereoSGBM_create)`` should
    show them as cv2's does."""
    doc = inspect.getdoc(cls) or ""
    at = doc.find("Parameters\n")
    return summary if at < 0 else f"{summary}\n\n{doc[at:]}"
