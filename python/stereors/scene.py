"""A built-in stereo scene that needs no download: fronto-parallel textured layers.

The scene is exact by construction: every layer sits at a whole-pixel disparity, its
texture is fixed to the layer (so both views see the same surface), and the right view is
the left one with each layer shifted by its disparity, occlusions included. Depths are in
metres, disparities in pixels, for the seed-000 rig (f = 428 px, B = 0.07 m at 320 x 240).
The richer renderer (``stereors.synthetic``) replaces this as the demo scene when it lands.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from .rig import StereoRig

__all__ = ["LayerScene", "layered_scene", "SEED000_RIG"]

SEED000_RIG = StereoRig(focal_px=428.0, baseline=0.07, cx=159.5, cy=119.5, width=320, height=240)


@dataclass(frozen=True)
class LayerScene:
    """A rendered pair with its ground truth.

    Attributes
    ----------
    left, right : numpy.ndarray
        uint8 (H, W) rectified gray images.
    disparity : numpy.ndarray
        float32 (H, W) true left disparity, pixels.
    depth : numpy.ndarray
        float32 (H, W) true depth, metres.
    rig : StereoRig
        The rectified rig that took the pair.
    objects : list of dict
        Each layer: ``name``, ``disparity`` (px), ``depth`` (m), ``box`` (x0, y0, x1, y1) in
        left-image pixels (x1, y1 exclusive).
    """

    left: np.ndarray
    right: np.ndarray
    disparity: np.ndarray
    depth: np.ndarray
    rig: StereoRig
    objects: list[dict] = field(default_factory=list)


def _texture(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    # Blocky noise blurred a little: strong, non-repeating texture that block matching locks on.
    coarse = rng.integers(0, 256, (h // 2 + 1, w // 2 + 1)).astype(np.float32)
    fine = cv2.resize(coarse, (w + (w % 2), h + (h % 2)), interpolation=cv2.INTER_LINEAR)[:h, :w]
    fine = 0.7 * fine + 0.3 * rng.integers(0, 256, (h, w))
    return np.clip(fine, 0, 255).astype(np.uint8)


def layered_scene(rig: StereoRig = SEED000_RIG, *, seed: int = 0) -> LayerScene:
    """A back wall at 3 m and two boxes (chair- and table-sized) at about 1.5 m and 0.94 m."""
    rng = np.random.default_rng(seed)
    h, w = rig.height, rig.width
    fb = rig.focal_px * rig.baseline
    sx, sy = w / 320.0, h / 240.0
    layers = [
        ("back wall", max(1, round(fb / 3.0)), (0, 0, w, h)),
        ("box", max(2, round(fb / 1.5)), (int(40 * sx), int(80 * sy), int(130 * sx), int(200 * sy))),
        ("chair", max(3, round(fb / 0.94)), (int(190 * sx), int(110 * sy), int(280 * sx), int(230 * sy))),
    ]
    dmax = max(d for _, d, _ in layers)
    left = np.zeros((h, w), np.uint8)
    right = np.zeros((h, w), np.uint8)
    disparity = np.zeros((h, w), np.float32)
    objects = []
    for name, d, (x0, y0, x1, y1) in layers:
        tex = _texture(rng, h, w + dmax)
        mask = np.zeros((h, w + dmax), bool)
        # The wall extends past the right edge so the right view sees it everywhere.
        mask[y0:y1, x0 : (w + dmax if x1 == w else x1)] = True
        left[mask[:, :w]] = tex[:, :w][mask[:, :w]]
        disparity[mask[:, :w]] = d
        # The right view at column xr sees the layer point the left view sees at xr + d.
        rmask = mask[:, d : d + w]
        right[rmask] = tex[:, d : d + w][rmask]
        objects.append({"name": name, "disparity": float(d), "depth": fb / d, "box": (x0, y0, x1, y1)})
    depth = (fb / disparity).astype(np.float32)
    return LayerScene(left=left, right=right, disparity=disparity, depth=depth, rig=rig, objects=objects)
