"""Dense disparity beyond cv2's matchers: census cost, semi-global aggregation with penalties
that adapt to image edges, sub-pixel winner, left-right check, occlusion-aware hole filling
and edge-aware smoothing of the filled pixels, with a per-pixel confidence.

The methods are Hirschmüller's semi-global matching (PAMI 2008) with the census cost of
Zabih & Woodfill (1994) and the weighted-least-squares smoother of Min et al. (2014); the
pixel kernels are in Rust (rust/src/dense/). Unlike the cv2 drop-ins it does not reproduce
OpenCV's numbers: it gives better ones, and a value (flagged ``filled``) almost everywhere.

Disparities are in pixels (float32, NaN only where no disparity of the range can reach the
right image); confidence is in [0, 1].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import cv2
import numpy as np

from .. import _core
from ..kernels.depth import disparity_to_depth
from ..kernels.validate import integer, positive_int, same_shape
from ..rig import StereoRig, focal_and_baseline

__all__ = ["DenseStereo", "DenseResult", "DenseMatcher", "DENSE_PRESETS"]

# Penalties are in census bits (the cost of a pixel pair is the Hamming distance of their
# 9x7 census strings, 0..62). P2 is divided by 1 + |intensity step| / edge_scale along each
# path, never below P1. half_resolution: match the halved pair, upsample guided by the left image.
DENSE_PRESETS: dict[str, dict[str, Any]] = {
    "quality": dict(paths=8, p1=10, p2=120, edge_scale=16.0, smooth_lambda=0.0, half_resolution=False),
    "fast": dict(paths=4, p1=10, p2=120, edge_scale=16.0, smooth_lambda=0.0, half_resolution=True),
}


@dataclass(frozen=True)
class DenseResult:
    """What :meth:`DenseStereo.compute` returns.

    Attributes
    ----------
    disparity : numpy.ndarray
        float32 (H, W) left-view disparity, pixels, sub-pixel; NaN where no disparity of the
        range reaches inside the right image.
    confidence : numpy.ndarray
        float32 (H, W) in [0, 1]: the peak ratio of the aggregated cost (1 - best / second
        best away from the winner) on matched pixels; at most 0.1 on filled pixels; 0 on NaN.
    filled : numpy.ndarray
        bool (H, W): pixels whose value came from hole filling (occlusions, mismatches),
        not from matching.
    """

    disparity: np.ndarray
    confidence: np.ndarray
    filled: np.ndarray

    def depth(self, rig: StereoRig) -> np.ndarray:
        """Depth Z = f B / d, metres (float32 (H, W); NaN where the disparity is NaN or <= 0)."""
        f, b = focal_and_baseline(rig, None)
        return disparity_to_depth(self.disparity, f, b, invalid=np.nan)

    def depth_sigma(self, rig: StereoRig, disparity_sigma: Any = 1.0) -> np.ndarray:
        """Per-pixel depth uncertainty sigma_Z = Z^2 / (f B) * sigma_d, metres (float32 (H, W)).

        Parameters
        ----------
        rig : StereoRig
            The rectified rig (focal length in pixels, baseline in metres).
        disparity_sigma : float or numpy.ndarray
            Standard deviation of the disparity, pixels: one number or an (H, W) array.
        """
        f, b = focal_and_baseline(rig, None)
        sigma = np.asarray(disparity_sigma, dtype=np.float64)
        if sigma.ndim not in (0, 2) or (sigma.ndim == 2 and sigma.shape != self.disparity.shape):
            raise ValueError(
                f"disparity_sigma must be a number or an array of shape {self.disparity.shape}, got shape {sigma.shape}"
            )
        if not np.all(np.isfinite(sigma) & (sigma >= 0)):
            raise ValueError("disparity_sigma must be finite and >= 0 pixels")
        z = self.depth(rig).astype(np.float64)
        return (z * z / (f * b) * sigma).astype(np.float32)


def _gray(image: Any, name: str) -> np.ndarray:
    if not isinstance(image, np.ndarray):
        raise TypeError(f"{name} must be a numpy.ndarray, got {type(image).__name__}")
    if image.dtype != np.uint8:
        raise TypeError(f"{name} must have dtype uint8, got {image.dtype}")
    if image.ndim == 3 and image.shape[2] == 3:
        return cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_BGR2GRAY)
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[:, :, 0]
    if image.ndim != 2:
        raise TypeError(f"{name} must be a gray (H, W) or BGR (H, W, 3) image, got shape {image.shape}")
    if image.size == 0:
        raise ValueError(f"{name} must not be empty, got shape {image.shape}")
    return np.ascontiguousarray(image)


class DenseStereo:
    """Dense semi-global matcher with hole filling and confidence.

    Parameters
    ----------
    num_disparities : int
        Number of disparities searched (1..1024), pixels: ``min_disparity`` to
        ``min_disparity + num_disparities - 1``.
    min_disparity : int
        Smallest disparity searched, pixels.
    preset : {"quality", "fast"}
        ``"quality"`` aggregates along 8 paths at full resolution. ``"fast"`` matches the
        halved pair (2 x 2 means) with half the disparities along 4 paths and upsamples the
        result guided by the left image: several times faster, a little less accurate
        (sub-pixel precision about a pixel where quality's is a fraction; see
        bench/accuracy_matchers.py and bench/bench_dense.py).
    fill : bool
        Fill occlusions and mismatches (``filled`` says where); without it they are NaN.
    lr_tolerance : int
        Largest left-right disagreement of a matched pixel, pixels.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> right = rng.integers(0, 256, (48, 96), dtype=np.uint8)
    >>> left = np.roll(right, 6, axis=1)
    >>> r = DenseStereo(num_disparities=16).compute(left, right)
    >>> float(np.median(r.disparity[:, 20:]))
    6.0
    """

    def __init__(
        self,
        num_disparities: int = 64,
        min_disparity: int = 0,
        preset: Literal["quality", "fast"] = "quality",
        *,
        fill: bool = True,
        lr_tolerance: int = 1,
    ) -> None:
        nd = positive_int(num_disparities, "num_disparities")
        if nd > 1024:
            raise ValueError(f"num_disparities must be from 1 to 1024, got {nd}")
        md = integer(min_disparity, "min_disparity")
        if abs(md) > 2**20:
            raise ValueError(f"min_disparity must be of magnitude at most 2**20, got {md}")
        if not isinstance(preset, str):
            raise TypeError(f"preset must be a str, got {type(preset).__name__}")
        if preset not in DENSE_PRESETS:
            raise ValueError(f"preset must be one of {sorted(DENSE_PRESETS)}, got {preset!r}")
        if not isinstance(fill, bool):
            raise TypeError(f"fill must be a bool, got {type(fill).__name__}")
        tol = integer(lr_tolerance, "lr_tolerance")
        if tol < 0:
            raise ValueError(f"lr_tolerance must be >= 0 pixels, got {tol}")
        self.num_disparities = nd
        self.min_disparity = md
        self.preset = preset
        self.fill = fill
        self.lr_tolerance = tol
        self._workspace = _core.DenseWorkspace()

    def __repr__(self) -> str:
        return (
            f"DenseStereo(num_disparities={self.num_disparities}, min_disparity={self.min_disparity}, "
            f"preset={self.preset!r}, fill={self.fill}, lr_tolerance={self.lr_tolerance})"
        )

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        del state["_workspace"]  # buffers are rebuilt, not sent
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._workspace = _core.DenseWorkspace()

    def compute(self, left: np.ndarray, right: np.ndarray) -> DenseResult:
        """Disparity of a rectified pair.

        Parameters
        ----------
        left, right : numpy.ndarray
            uint8 gray (H, W) or BGR (H, W, 3) images of the same shape, rectified; ``left``
            is the reference view.

        Returns
        -------
        DenseResult
        """
        lg = _gray(left, "left")
        rg = _gray(right, "right")
        same_shape(lg, "left", rg, "right")
        p = DENSE_PRESETS[self.preset]
        d, c, f = _core.dense_disparity(
            lg, rg, self.num_disparities, self.min_disparity, p["paths"], p["p1"], p["p2"],
            p["edge_scale"], self.lr_tolerance, self.fill, p["smooth_lambda"], self._workspace,
            half_resolution=p["half_resolution"],
        )  # fmt: skip
        return DenseResult(disparity=d, confidence=c, filled=f)


@dataclass(frozen=True)
class DenseMatcher:
    """The registry's ``"dense"`` / ``"dense_fast"`` matcher: :class:`DenseStereo` with
    ``preset`` as a :class:`~stereors.matching.Matcher` (float32 disparity, NaN only where no
    value can be given). ``block_size`` is accepted for the factory contract and not used (the
    census window is fixed). The DenseStereo and its buffers are built on first use and
    rebuilt after unpickling, never sent."""

    num_disparities: int
    block_size: int = 5
    preset: Literal["quality", "fast"] = "quality"

    def _stereo(self) -> DenseStereo:
        stereo = self.__dict__.get("_cache")
        if stereo is None:
            stereo = DenseStereo(num_disparities=self.num_disparities, preset=self.preset)
            object.__setattr__(self, "_cache", stereo)
        return stereo

    def __call__(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        return self._stereo().compute(left, right).disparity

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k != "_cache"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
