"""The camera geometry a live pipeline works with: the rig it matches with (the one given:
a rectified rig, a calibration whose rectifier each frame goes through, or a file; else the
source's own), the check that the source's frames are of the size that rig was made for,
and the camera's mounting (height, pitch) when the source knows it and the user gave none."""

from __future__ import annotations

import math
import os
from typing import Any

from ..rig import StereoRig

__all__ = ["check_source_size", "rig_and_rectifier", "with_source_mounting"]


def rig_and_rectifier(value: Any, source: Any) -> tuple[StereoRig, Any]:
    """The rectified rig and the Rectifier (None when the frames are rectified already)."""
    from ..calibration import Rectifier, StereoCalibration

    if value is None:
        value = getattr(source, "rig", None)
        if value is None:
            raise ValueError("a rig is needed: the source carries none (give --rig FILE, or rig_or_calibration)")
    if isinstance(value, str | os.PathLike):
        from ..calibration.rig_files import load_rig

        value = load_rig(os.fspath(value))
    if isinstance(value, StereoCalibration):
        return value.rig, Rectifier(value)
    if isinstance(value, StereoRig):
        return value, None
    raise TypeError(
        f"rig_or_calibration must be a StereoRig, a StereoCalibration or a file path, got {type(value).__name__}"
    )


def check_source_size(source: Any, rig: StereoRig, rectifier: Any) -> None:
    """ValueError when the source says its frame size and it is not the rig's (or, with a
    rectifier, the calibration's); a source that does not say is checked frame by frame."""
    w, h = getattr(source, "width", None), getattr(source, "height", None)
    if not (isinstance(w, int) and isinstance(h, int)):
        return
    want = rectifier.calibration.image_size if rectifier is not None else (rig.width, rig.height)
    if (w, h) != tuple(want):
        raise ValueError(f"the rig is for {want[0]}x{want[1]} images but the source delivers {w}x{h} frames")


def with_source_mounting(step_params: dict[str, dict[str, Any]], source: Any) -> dict[str, dict[str, Any]]:
    """``step_params`` with the source's mounting (:attr:`stereors.sources.StereoSource.mounting`)
    as the occupancy step's ``camera_height`` / ``pitch`` (degrees) when the user gave
    neither: a known floor plane instead of one fitted per frame, which a view with little
    floor in it (a small synthetic frame, a robot close to a wall) does not give."""
    mounting = getattr(source, "mounting", None)
    occupancy = step_params.get("occupancy", {})
    if mounting is None or "camera_height" in occupancy or "pitch" in occupancy:
        return step_params
    height, pitch = mounting
    return {**step_params, "occupancy": {**occupancy, "camera_height": float(height), "pitch": math.degrees(pitch)}}
