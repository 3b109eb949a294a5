"""Reading a rig from whatever file a user names: a stereors calibration (FileStorage YAML),
a small rig YAML (``focal_px, baseline, cx, cy, width, height`` and optionally ``doffs``;
pixels and metres), or a data set's calibration file (Middlebury / ETH3D ``calib.txt``,
KITTI ``calib_cam_to_cam.txt``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2

from .._io import read_regular, regular_file
from ..errors import StereoError
from ..rig import StereoRig
from ._result import StereoCalibration
from .datasets import read_dataset_calibration

__all__ = ["load_rig"]


def load_rig(path: str | Path) -> Any:
    """A :class:`~stereors.StereoCalibration` or :class:`~stereors.StereoRig` from ``path``:
    a stereors calibration file, a rig YAML, or a data set's calibration file."""
    import yaml  # type: ignore[import-untyped]

    p = regular_file(path, "rig file")
    try:
        return StereoCalibration.load(p)
    except StereoError as exc:
        if "not a stereors calibration file" not in str(exc) and "FileStorage" not in str(exc):
            raise
    except cv2.error:
        pass
    names = ("focal_px", "baseline", "cx", "cy", "width", "height")
    try:
        fields = yaml.safe_load(read_regular(p, "rig file").decode("utf-8", errors="replace"))
    except yaml.YAMLError:
        fields = None
    if isinstance(fields, dict) and all(n in fields for n in names):
        extra = {"doffs": fields["doffs"]} if "doffs" in fields else {}
        return StereoRig(**{n: fields[n] for n in names}, **extra)
    if isinstance(fields, dict) and any(n in fields for n in names):
        missing = [n for n in names if n not in fields]
        raise ValueError(f"rig file {str(p)!r} is a rig YAML without {', '.join(missing)}")
    return read_dataset_calibration(p)
