"""Stereo input from recordings: every source is an iterable of :class:`Frame` (index,
timestamp, left, right, optional pose), in order.

* :func:`folder` - two sets of image files, paired by sorted order or by the number in the names;
* :func:`video` / :func:`side_by_side` - two video files, or one holding both views;
* :func:`bag` - ROS 1 and ROS 2 bags (MCAP, sqlite3) with two image topics and CameraInfo;
* :func:`camera` - live USB cameras;
* :func:`synthetic` - rendered frames of the synthetic room along a path.

A source is a small picklable description that opens its files when iterated, so a worker
process can read its own slice: :meth:`StereoSource.frames` ``(start, stop)``.
"""

from ._bag import BagSource, bag, pair_stamps
from ._camera import CameraSource, camera
from ._folder import FolderSource, folder, read_image
from ._frame import Frame, StereoSource
from ._open import open_source
from ._rendered import SyntheticSource, synthetic
from ._ros_image import decode_image, rig_from_camera_info
from ._video import SideBySideSource, VideoSource, side_by_side, split_pair, video

__all__ = [
    "BagSource",
    "CameraSource",
    "FolderSource",
    "Frame",
    "SideBySideSource",
    "StereoSource",
    "SyntheticSource",
    "VideoSource",
    "bag",
    "camera",
    "decode_image",
    "folder",
    "open_source",
    "pair_stamps",
    "read_image",
    "rig_from_camera_info",
    "side_by_side",
    "split_pair",
    "synthetic",
    "video",
]
