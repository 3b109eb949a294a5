"""One SOURCE argument of ``stereors run`` to a source: a folder, a video, a bag, a pair of
globs or videos (``LEFT,RIGHT``), ``camera:0,1`` / ``camera:0`` or ``synthetic:N``."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ..errors import StereoError
from ._bag import bag
from ._camera import camera
from ._folder import folder
from ._frame import StereoSource
from ._rendered import synthetic
from ._video import side_by_side, video

__all__ = ["VIDEO_SUFFIXES", "open_source"]

VIDEO_SUFFIXES = (".mp4", ".avi", ".mkv", ".mov", ".m4v", ".webm")
_BAG_SUFFIXES = (".bag", ".mcap", ".db3")
# Subfolder names of left / right image folders, in the order they are tried.
_SIDE_FOLDERS = (("left", "right"), ("image_2", "image_3"), ("cam0", "cam1"), ("image_0", "image_1"), ("l", "r"))
_IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm")


def _folder_of_pairs(p: Path, **options: Any) -> StereoSource:
    for left, right in _SIDE_FOLDERS:
        if (p / left).is_dir() and (p / right).is_dir():
            return folder(str(p / left / "*"), str(p / right / "*"), **options)
    images = [f.name for f in p.iterdir() if f.suffix.lower() in _IMAGE_SUFFIXES]
    if any("left" in n.lower() for n in images) and any("right" in n.lower() for n in images):
        return folder(str(p / "*left*"), str(p / "*right*"), **options)
    raise StereoError(f"folder {p} holds neither left/ and right/ subfolders nor *left* and *right* images")


def open_source(
    spec: str | os.PathLike[str],
    *,
    topics: tuple[str, str] | None = None,
    layout: str = "side-by-side",
    tolerance: float = 0.005,
    fps: float = 10.0,
    max_frames: int | None = None,
    poses: Any = None,
) -> StereoSource:
    """The source a SOURCE argument names.

    * a ROS 1 bag (``.bag``), a ROS 2 bag folder or its ``.mcap`` / ``.db3`` file: ``topics``
      (left, right) are required;
    * a video file: one stream with both views (``layout`` side-by-side or top-bottom);
    * ``LEFT,RIGHT``: two videos, or two globs / folders of images;
    * a folder with ``left/`` and ``right/`` subfolders (or ``image_2``/``image_3``,
      ``cam0``/``cam1``), or with ``*left*`` and ``*right*`` images;
    * ``camera:L,R`` (two devices) or ``camera:N`` (one side-by-side device);
    * ``synthetic:N``: N rendered frames of the synthetic room.

    ``poses`` (a CSV of x, y, yaw per pair) gives an image folder's frames their poses.
    Raises ``StereoError`` for anything that is none of these, naming it.
    """
    if poses is not None and not (os.path.isdir(spec) or ("," in os.fspath(spec) and not os.path.exists(spec))):
        raise StereoError("--poses is for image folders; videos and bags carry no poses here")
    s = os.fspath(spec)
    if s.startswith("camera:"):
        devs = [int(d) if d.strip().isdigit() else d for d in s[len("camera:") :].split(",")]
        if len(devs) == 2:
            return camera(devs[0], devs[1], max_frames=max_frames)
        return camera(devs[0], side_by_side=True, layout=layout, max_frames=max_frames)
    if s.startswith("synthetic:"):
        n = s[len("synthetic:") :]
        if not n.isdigit() or int(n) < 1:
            raise StereoError(f"synthetic:N needs a frame count N >= 1, got {s!r}")
        return synthetic(int(n), fps=fps)
    p = Path(s)
    is_bag = p.suffix.lower() in _BAG_SUFFIXES or (p.is_dir() and (p / "metadata.yaml").is_file())
    if is_bag:
        if topics is None:
            raise StereoError(f"{s} is a bag: give its image topics with --topics LEFT RIGHT")
        return bag(p, topics[0], topics[1], tolerance=tolerance)
    if "," in s and not p.exists():
        left, right = s.split(",", 1)
        if Path(left).suffix.lower() in VIDEO_SUFFIXES:
            return video(left, right)
        return folder(left, right, fps=fps, poses=poses)
    if p.suffix.lower() in VIDEO_SUFFIXES:
        return side_by_side(p, layout=layout)
    if p.is_dir():
        return _folder_of_pairs(p, fps=fps, poses=poses)
    if not p.exists():
        raise StereoError(f"source {s} does not exist")
    raise StereoError(
        f"source {s} is not a folder, video ({', '.join(VIDEO_SUFFIXES)}) or bag ({', '.join(_BAG_SUFFIXES)})"
    )
