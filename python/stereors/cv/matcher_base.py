"""cv::StereoMatcher: the parameters StereoBM and StereoSGBM share (cv2's StereoMatcher
fields plus uniquenessRatio, which both declare), with cv2's getters and
setters (setters store any int without checking, as cv2's do; compute() checks)."""

from __future__ import annotations

from .compat import c_int
from .filestorage import CvFileStorage

__all__ = ["StereoMatcher"]


class StereoMatcher(CvFileStorage):
    """Base of the cv2-shaped matchers (cv2.StereoMatcher's part of their API)."""

    _min_disparity: int
    _num_disparities: int
    _block_size: int
    _speckle_window_size: int
    _speckle_range: int
    _disp12_max_diff: int
    _uniqueness_ratio: int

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
