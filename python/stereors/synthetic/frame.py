"""What a synthetic render returns: the stereo pair with its exact ground truth.

Images are uint8; depth is the left camera's z in metres and disparity f * B / z in pixels,
both float32 with NaN where the pixel-centre ray hits nothing. Object truth is measured
from the left (reference) camera.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..rig import StereoRig
from .camera import StereoCamera
from .scene import Scene

__all__ = ["StereoFrame", "ObjectTruth"]


@dataclass(frozen=True)
class ObjectTruth:
    """Where one scene object is, seen from the left camera.

    Attributes
    ----------
    name, kind : str
        As in the scene.
    centre, size : numpy.ndarray
        World-frame centre and extents (x, y, z) of its axis-aligned bounds, metres (NaN for an
        unbounded plane).
    nearest_depth : float
        Smallest camera-z of the object, metres (whether in view or not; -inf for a plane).
    range : float
        Euclidean distance from the left optical centre to the object's nearest point, metres.
    bearing : float
        Horizontal angle of that nearest point from the rig's heading, radians (+ = left).
    pixels : int
        Left-image pixels whose centre ray hits the object.
    visible_depth : float
        Smallest ground-truth depth over those pixels, metres (NaN if not in view).
    """

    name: str
    kind: str
    centre: np.ndarray
    size: np.ndarray
    nearest_depth: float
    range: float
    bearing: float
    pixels: int
    visible_depth: float


@dataclass(frozen=True)
class StereoFrame:
    """A rendered rectified stereo pair and its ground truth.

    Attributes
    ----------
    left, right : numpy.ndarray
        uint8 (H, W) gray images (cv2's BGR-to-gray weights).
    left_bgr, right_bgr : numpy.ndarray
        uint8 (H, W, 3) colour images.
    disparity : numpy.ndarray
        float32 (H, W) true left disparity, pixels; NaN where nothing is hit.
    depth : numpy.ndarray
        float32 (H, W) true left depth (camera z), metres; NaN where nothing is hit.
    rig : StereoRig
        The rectified rig; its ``Q`` is what cv2.stereoRectify gives for it.
    camera : StereoCamera
        The rig's pose in the world.
    scene : Scene
        What was rendered.
    object_ids : numpy.ndarray
        int32 (H, W) index into ``scene.objects`` of the object at each left pixel; -1 none.
    textured : numpy.ndarray
        bool (H, W): the left pixel shows a textured surface.
    occluded : numpy.ndarray
        bool (H, W): the left pixel's surface point is hidden from (or outside) the right view.
    objects : tuple of ObjectTruth
        Truth of every scene object, in scene order.
    truth : dict
        What the ready-made scene knows besides (gap width, LIDAR scan, blob sizes, ...).
    """

    left: np.ndarray
    right: np.ndarray
    left_bgr: np.ndarray
    right_bgr: np.ndarray
    disparity: np.ndarray
    depth: np.ndarray
    rig: StereoRig
    camera: StereoCamera
    scene: Scene
    object_ids: np.ndarray
    textured: np.ndarray
    occluded: np.ndarray
    objects: tuple[ObjectTruth, ...]
    truth: dict[str, Any] = field(default_factory=dict)

    def object(self, name: str) -> ObjectTruth:
        """The truth of the object called ``name``."""
        for o in self.objects:
            if o.name == name:
                return o
        raise KeyError(name)

    def mask(self, name: str) -> np.ndarray:
        """bool (H, W): left pixels showing the object called ``name``."""
        names = [o.name for o in self.scene.objects]
        if name not in names:
            raise KeyError(name)
        return self.object_ids == names.index(name)
