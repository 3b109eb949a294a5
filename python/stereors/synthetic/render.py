"""Rendering of synthetic scenes: one pinhole view (any pose, any intrinsics) or a rectified
stereo pair with ground truth.

The ray casting runs in Rust (rust/src/synthetic/render.rs, GIL released): each pixel's colour is the
mean of supersample^2 rays (anti-aliasing); depth and object come from the pixel-centre ray.
Sensor noise (Gaussian, grey levels) and a gain difference between the cameras are applied
here, after rendering, from a seeded generator.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from .. import _core
from ..kernels.validate import integer, positive_finite, real
from .camera import StereoCamera, image_size
from .frame import ObjectTruth, StereoFrame
from .scene import Scene

__all__ = ["ViewRender", "render_view", "render_stereo", "DEFAULT_SUPERSAMPLE"]

DEFAULT_SUPERSAMPLE = 2


@dataclass(frozen=True)
class ViewRender:
    """One rendered view: float32 (H, W, 3) BGR colour in 0..1 (unclipped), float64 (H, W)
    camera-z depth in metres (NaN = no hit) and int32 (H, W) object index (-1 = no hit)."""

    colour: np.ndarray
    depth: np.ndarray
    object_ids: np.ndarray
    primitive_ids: np.ndarray


def _scene(scene: Any) -> Scene:
    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a synthetic.Scene, got {type(scene).__name__}")
    return scene


def _supersample(value: Any) -> int:
    s = integer(value, "supersample")
    if not 1 <= s <= 16:
        raise ValueError(f"supersample must be an integer from 1 to 16, got {s}")
    return s


def render_view(
    scene: Scene,
    rotation: np.ndarray,
    origin: np.ndarray,
    *,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    width: int,
    height: int,
    supersample: int = DEFAULT_SUPERSAMPLE,
) -> ViewRender:
    """Render ``scene`` through a pinhole camera at ``origin`` (world, metres) whose
    camera-to-world rotation is ``rotation`` (3x3; camera x right, y down, z forward).

    ``fx, fy, cx, cy`` are pixels; ``width, height`` the image size in pixels.
    """
    scene = _scene(scene)
    rot = np.asarray(rotation, dtype=np.float64)
    if rot.shape != (3, 3) or not np.all(np.isfinite(rot)):
        raise ValueError(f"rotation must be a finite 3x3 matrix, got shape {rot.shape}")
    if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-6):
        raise ValueError("rotation must be orthonormal")
    org = np.asarray(origin, dtype=np.float64).reshape(-1)
    if org.shape != (3,) or not np.all(np.isfinite(org)):
        raise ValueError(f"origin must be a finite 3-vector in metres, got {origin!r}")
    fx, fy = positive_finite(fx, "fx"), positive_finite(fy, "fy")
    cx, cy = real(cx, "cx"), real(cy, "cy")
    for name, v in (("cx", cx), ("cy", cy)):
        if not math.isfinite(v):
            raise ValueError(f"{name} must be finite, got {v}")
    w, h = image_size(width, height)
    scene.check_viewpoint(org, "camera")
    rows, owner = scene.packed()
    colour, depth, prim = _core.render_view(
        rows,
        rot.tolist(),
        org.tolist(),
        fx,
        fy,
        cx,
        cy,
        w,
        h,
        _supersample(supersample),
        list(scene.light),
        scene.ambient,
        scene.background,
    )
    objects = np.where(prim >= 0, owner[np.clip(prim, 0, None)], -1).astype(np.int32)
    return ViewRender(colour=colour, depth=depth, object_ids=objects, primitive_ids=prim)


def _to_u8(colour: np.ndarray, gain: float, noise: float, rng: np.random.Generator) -> np.ndarray:
    v = colour.astype(np.float64) * (255.0 * gain)
    if noise > 0:
        v = v + rng.normal(0.0, noise, v.shape)
    return np.clip(np.rint(v), 0, 255).astype(np.uint8)


def _occluded(depth_l: np.ndarray, depth_r: np.ndarray, disparity: np.ndarray) -> np.ndarray:
    # The left pixel's point lands at column x - d of the same row in the right image; it is
    # hidden there if that column is outside the image or shows something clearly nearer.
    h, w = depth_l.shape
    xs = np.arange(w)[None, :] - np.nan_to_num(disparity, nan=0.0)
    xr = np.rint(xs).astype(np.int64)
    inside = (xr >= 0) & (xr < w)
    zr = depth_r[np.arange(h)[:, None], np.clip(xr, 0, w - 1)]
    nearer = np.nan_to_num(zr, nan=np.inf) < depth_l * 0.98
    return np.isfinite(depth_l) & (~inside | nearer)


def _object_truth(scene: Scene, camera: StereoCamera, ids: np.ndarray, depth: np.ndarray) -> tuple[ObjectTruth, ...]:
    origin, rot = camera.left_origin, camera.rotation
    counts = np.bincount(ids[ids >= 0].ravel(), minlength=len(scene.objects))
    out = []
    for i, o in enumerate(scene.objects):
        b = o.bounds()
        centre, size = ((b[0] + b[1]) / 2, b[1] - b[0]) if b else (np.full(3, np.nan), np.full(3, np.nan))
        q = o.nearest_point(origin)
        rel = (q - origin) @ rot  # camera frame: x right, z forward
        visible = depth[ids == i]
        out.append(
            ObjectTruth(
                name=o.name,
                kind=o.kind,
                centre=centre,
                size=size,
                nearest_depth=o.nearest_depth(origin, rot),
                range=float(np.linalg.norm(q - origin)),
                bearing=float(math.atan2(-rel[0], rel[2])),
                pixels=int(counts[i]),
                visible_depth=float(visible.min()) if visible.size else math.nan,
            )
        )
    return tuple(out)


def render_stereo(
    scene: Scene,
    camera: StereoCamera,
    *,
    supersample: int = DEFAULT_SUPERSAMPLE,
    noise: float = 0.0,
    right_gain: float = 1.0,
    seed: int = 0,
    truth: dict[str, Any] | None = None,
) -> StereoFrame:
    """Render the rectified pair of ``camera`` looking at ``scene``, with ground truth.

    Parameters
    ----------
    scene : Scene
        What to draw.
    camera : StereoCamera
        Rig intrinsics (pixels), baseline (metres) and pose.
    supersample : int
        Rays per pixel along each axis (1..16); 2 gives 4 rays per pixel.
    noise : float
        Standard deviation of Gaussian sensor noise, grey levels (0..255 scale), >= 0.
    right_gain : float
        Brightness gain of the right camera relative to the left (> 0).
    seed : int
        Seeds the sensor noise.
    truth : dict, optional
        Scene-specific truth to attach to the frame.

    Returns
    -------
    StereoFrame

    Warns
    -----
    RuntimeWarning
        If the left camera sees nothing of the scene (all-NaN ground truth).
    """
    scene = _scene(scene)
    if not isinstance(camera, StereoCamera):
        raise TypeError(f"camera must be a synthetic.StereoCamera, got {type(camera).__name__}")
    noise_sd = real(noise, "noise")
    if not (math.isfinite(noise_sd) and noise_sd >= 0):
        raise ValueError(f"noise must be a finite standard deviation >= 0 grey levels, got {noise_sd}")
    gain = positive_finite(right_gain, "right_gain")
    rng = np.random.default_rng(integer(seed, "seed"))
    rig, rot = camera.rig, camera.rotation
    scene.check_viewpoint(camera.left_origin, "camera (left optical centre)")
    scene.check_viewpoint(camera.right_origin, "camera (right optical centre)")
    f, cx, cy, w, h = rig.focal_px, rig.cx, rig.cy, rig.width, rig.height
    left = render_view(
        scene, rot, camera.left_origin, fx=f, fy=f, cx=cx, cy=cy, width=w, height=h, supersample=supersample
    )
    right = render_view(
        scene, rot, camera.right_origin, fx=f, fy=f, cx=cx, cy=cy, width=w, height=h, supersample=supersample
    )
    if not np.isfinite(left.depth).any():
        warnings.warn(
            "the left camera sees nothing of the scene: ground truth is all NaN", RuntimeWarning, stacklevel=2
        )
    with np.errstate(divide="ignore"):
        disparity = (rig.focal_px * rig.baseline / left.depth).astype(np.float32)
    left_bgr = _to_u8(left.colour, 1.0, noise_sd, rng)
    right_bgr = _to_u8(right.colour, gain, noise_sd, rng)
    textured_prims = scene.textured_primitives()
    textured = (left.primitive_ids >= 0) & textured_prims[np.clip(left.primitive_ids, 0, None)]
    return StereoFrame(
        left=cv2.cvtColor(left_bgr, cv2.COLOR_BGR2GRAY),
        right=cv2.cvtColor(right_bgr, cv2.COLOR_BGR2GRAY),
        left_bgr=left_bgr,
        right_bgr=right_bgr,
        disparity=disparity,
        depth=left.depth.astype(np.float32),
        rig=rig,
        camera=camera,
        scene=scene,
        object_ids=left.object_ids,
        textured=textured,
        occluded=_occluded(left.depth, right.depth, disparity.astype(np.float64)),
        objects=_object_truth(scene, camera, left.object_ids, left.depth),
        truth=dict(truth or {}),
    )
