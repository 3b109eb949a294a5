"""The ground plane (Vyroubalová, section 3.2) and obstacle rule (equation 11), in disparity space.

Points are (u, v, d): pixel column, pixel row, disparity in pixels, taken from the lower part
of the disparity map. RANSAC finds the inliers, the least-squares plane of the inliers (the
smallest eigenvector of their scatter matrix) is the ground. For a rectified rig of focal
length f (pixels), principal point (cx, cy) and baseline B (metres), a floor at height h
below the camera whose downward unit normal in the camera frame (x right, y down, z forward)
is n has the disparity d(u, v) = (B / h) (n_x (u - cx) + n_y (v - cy) + n_z f), so the plane
gives back h and n: the camera's height above the floor, its pitch (downward tilt,
asin n_z) and roll.

The robot frame of the mapping modules: x forward, y left, z up, origin on the floor below
the left camera.

References
----------
.. [1] J. Vyroubalová, "LIDAR and stereo camera data fusion in mobile robot mapping" (RANSAC
   and least-squares ground plane in the disparity map, equation 11's obstacle rule).
.. [2] M. A. Fischler and R. C. Bolles, "Random Sample Consensus: A Paradigm for Model Fitting
   with Applications to Image Analysis and Automated Cartography", Communications of the ACM,
   1981.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _core
from ..errors import boundary
from ..kernels.validate import array_2d, integer, positive_finite, real
from ..rig import StereoRig

# The kernel's bound on RANSAC hypotheses (a bounded run time; see fit_ground_plane).
MAX_RANSAC_ITERATIONS = 100_000
# Planes too steep to be a floor set aside before the fit gives up (see fit_ground_plane).
_WALL_RETRIES = 2

__all__ = [
    "GroundPlane",
    "GroundFit",
    "fit_ground_plane",
    "ground_from_pose",
    "FREE",
    "OBSTACLE",
    "ABOVE_HIGH",
    "INVALID",
]

# Labels of classify(): the Rust kernel's (rust/src/mapping/plane.rs).
INVALID, FREE, OBSTACLE, ABOVE_HIGH = 0, 1, 2, 3


@dataclass(frozen=True)
class GroundPlane:
    """A ground plane a u + b v + c d = offset in disparity space, with the camera pose it implies.

    Attributes
    ----------
    normal : tuple of float
        Unit normal (a, b, c) over (u, v, d), c > 0.
    offset : float
        Plane offset, pixels.
    inlier_ratio : float
        Fraction of the fitted points within the RANSAC threshold of the plane.
    camera_height : float
        Height of the left camera's optical centre above the floor, metres.
    pitch : float
        Downward tilt of the optical axis, radians (positive = looking down).
    roll : float
        Rotation about the optical axis, radians (positive when the floor's downward
        direction leans towards image +x).
    down : tuple of float
        Unit vector pointing down (towards the floor) in the camera frame.
    rig : StereoRig
        The rig the disparity came from.
    """

    normal: tuple[float, float, float]
    offset: float
    inlier_ratio: float
    camera_height: float
    pitch: float
    roll: float
    down: tuple[float, float, float]
    rig: StereoRig

    def __post_init__(self) -> None:
        if not isinstance(self.rig, StereoRig):
            raise TypeError(f"rig must be a stereors.StereoRig, got {type(self.rig).__name__}")
        for name in ("normal", "down"):
            v = getattr(self, name)
            if not isinstance(v, (tuple, list, np.ndarray)) or len(v) != 3:
                raise TypeError(f"{name} must be 3 numbers, got {v!r}")
            if not all(math.isfinite(real(x, name)) for x in v):
                raise ValueError(f"{name} must be finite, got {v!r}")
        if not math.isfinite(real(self.offset, "offset")):
            raise ValueError(f"offset must be finite, got {self.offset!r}")

    def expected_disparity(self, shape: tuple[int, int] | None = None) -> np.ndarray:
        """float32 (H, W) disparity the floor would have at each pixel (<= 0 above the horizon)."""
        h, w = shape if shape is not None else (self.rig.height, self.rig.width)
        a, b, c = self.normal
        v, u = np.mgrid[0:h, 0:w]
        return ((self.offset - a * u - b * v) / c).astype(np.float32)

    def classify(self, disparity: np.ndarray, *, low: float = 1.0, high: float = math.inf) -> np.ndarray:
        """Vyroubalová's obstacle rule (equation 11) on Δd = measured - expected ground disparity.

        Returns uint8 labels: ``FREE`` (Δd < low: the floor), ``OBSTACLE`` (low <= Δd <= high),
        ``ABOVE_HIGH`` (Δd > high, which the paper also counts as free: nearer than its
        disparity could be trusted) and ``INVALID`` (no disparity). The default ``high`` keeps
        everything above ``low``; heights are checked later, in the occupancy projection.
        """
        d = array_2d(disparity, "disparity", (np.float32,))
        lo, hi = real(low, "low"), real(high, "high")
        if math.isnan(lo) or math.isnan(hi) or hi < lo:
            raise ValueError(f"high must be >= low = {lo}, got {hi}")
        return _core.classify_disparity(d, list(self.normal), self.offset, lo, hi)

    def camera_to_robot(self) -> tuple[np.ndarray, np.ndarray]:
        """(R, t): a left-camera point c (metres) is R @ c + t in the robot frame (x forward,
        y left, z up, origin on the floor below the left camera)."""
        up = -np.asarray(self.down)
        forward = np.array([0.0, 0.0, 1.0]) - up[2] * up
        forward /= np.linalg.norm(forward)
        left = np.cross(up, forward)
        return np.stack([forward, left, up]), np.array([0.0, 0.0, self.camera_height])


@dataclass(frozen=True)
class GroundFit:
    """The result of :func:`fit_ground_plane`: ``plane`` when ``found``, else ``reason`` says why not."""

    found: bool
    plane: GroundPlane | None
    reason: str
    points: int

    def require(self) -> GroundPlane:
        """The plane, or a ``ValueError`` saying why there is none."""
        if self.plane is None:
            raise ValueError(f"no ground plane found: {self.reason}")
        return self.plane


def _from_plane(normal: np.ndarray, offset: float, ratio: float, rig: StereoRig) -> GroundPlane | str:
    a, b, c = normal
    alpha, beta, gamma = -a / c, -b / c, offset / c  # d = alpha u + beta v + gamma
    scaled = np.array([alpha, beta, (gamma + alpha * rig.cx + beta * rig.cy) / rig.focal_px])
    norm = float(np.linalg.norm(scaled))
    if beta <= 0 or norm == 0:
        return "the best plane's disparity does not grow towards the image bottom: not a floor"
    height = rig.baseline / norm
    down = scaled / norm
    return GroundPlane(
        normal=(float(a), float(b), float(c)),
        offset=float(offset),
        inlier_ratio=float(ratio),
        camera_height=float(height),
        pitch=float(math.asin(max(-1.0, min(1.0, down[2])))),
        roll=float(math.atan2(down[0], down[1])),
        down=(float(down[0]), float(down[1]), float(down[2])),
        rig=rig,
    )


@boundary("fit_ground_plane")
def fit_ground_plane(
    disparity: np.ndarray,
    rig: StereoRig,
    *,
    lower_fraction: float = 0.5,
    iterations: int = 200,
    threshold: float = 0.5,
    seed: int = 0,
    max_camera_height: float = 3.0,
    max_points: int = 20000,
    min_inlier_ratio: float = 0.3,
    max_pitch: float = math.radians(45.0),
) -> GroundFit:
    """Fit the ground plane to the lower part of a disparity map (RANSAC + least squares).

    Parameters
    ----------
    disparity : numpy.ndarray
        float32 (H, W) left disparity in pixels, NaN where invalid.
    rig : StereoRig
        The rectified rig (focal length, principal point, baseline).
    lower_fraction : float
        Part of the image, from the bottom, whose valid pixels are fitted (0, 1].
    iterations : int
        RANSAC hypotheses, 1 to 100000 (99.9 % confidence at 10 % inliers needs about 6900).
    threshold : float
        Inlier bound on |measured - plane disparity|, pixels (> 0); the least-squares
        refinements re-select inliers within half of it.
    seed : int
        Seed of RANSAC's deterministic generator (>= 0): same input, same plane.
    max_camera_height : float
        Highest camera the fit accepts, metres (> 0). A floor seen from height h has a
        disparity slope down the image of B cos(pitch) / h; planes sloping less than half
        of B / max_camera_height (fronto-parallel faces of obstacles and walls have slope 0)
        are not floors and never win.
    max_points : int
        At most this many points are fitted, taken on a regular stride (>= 3).
    min_inlier_ratio : float
        Below this inlier fraction the fit is reported as not found.
    max_pitch : float
        Steepest downward or upward tilt of the camera the fit accepts, radians in (0, pi/2].
        When a camera sees little floor (a wall close behind a table), the best plane
        through the lower image can be a wall's, which reads as a camera looking steeply
        down; no floor is better than that one.

    Returns
    -------
    GroundFit
        ``found=False`` with a ``reason`` (never an exception) when there are too few valid
        disparities, every sample is degenerate, the inliers are too few, or the plane is not
        a floor seen from above.

    Examples
    --------
    >>> rig = StereoRig(focal_px=428.0, baseline=0.07, cx=159.5, cy=119.5, width=320, height=240)
    >>> v = np.arange(240, dtype=np.float32)[:, None].repeat(320, 1)
    >>> d = np.where(v > 125, 0.07 / 0.3 * (v - 119.5), np.nan).astype(np.float32)
    >>> g = fit_ground_plane(d, rig).require()
    >>> round(g.camera_height, 3), round(math.degrees(g.pitch), 3)
    (0.3, 0.0)
    """
    d = array_2d(disparity, "disparity", (np.float32,))
    if not isinstance(rig, StereoRig):
        raise TypeError(f"rig must be a StereoRig, got {type(rig).__name__}")
    frac = positive_finite(lower_fraction, "lower_fraction")
    if frac > 1:
        raise ValueError(f"lower_fraction must be in (0, 1], got {frac}")
    its = integer(iterations, "iterations")
    if not 1 <= its <= MAX_RANSAC_ITERATIONS:
        raise ValueError(f"iterations must be from 1 to {MAX_RANSAC_ITERATIONS}, got {its}")
    thr = positive_finite(threshold, "threshold")
    s = integer(seed, "seed")
    if not 0 <= s < 2**64:
        raise ValueError(f"seed must be in [0, 2**64), got {s}")
    cap = integer(max_points, "max_points")
    if cap < 3:
        raise ValueError(f"max_points must be >= 3, got {cap}")
    min_slope = 0.5 * rig.baseline / positive_finite(max_camera_height, "max_camera_height")
    pitch_cap = positive_finite(max_pitch, "max_pitch")
    if pitch_cap > math.pi / 2:
        raise ValueError(f"max_pitch must be in (0, pi/2] radians, got {pitch_cap}")
    ratio_min = real(min_inlier_ratio, "min_inlier_ratio")
    if not 0 <= ratio_min <= 1:
        raise ValueError(f"min_inlier_ratio must be in [0, 1], got {ratio_min}")

    h = d.shape[0]
    top = int(math.floor(h * (1 - frac)))
    rows, cols = np.nonzero(np.isfinite(d[top:]) & (d[top:] > 0))
    rows = rows + top
    if rows.size < 3:
        return GroundFit(
            False, None, f"only {rows.size} valid disparities in the lower {frac:.0%} of the image", int(rows.size)
        )
    stride = max(1, -(-rows.size // cap))
    rows, cols = rows[::stride], cols[::stride]
    pts = np.stack([cols, rows, d[rows, cols]], axis=1).astype(np.float64)
    n_all = int(pts.shape[0])
    # Sequential RANSAC: a plane too steep to be a floor (a wall filling much of the lower
    # image) has its inliers set aside and the rest fitted again; the floor under it is often
    # the next plane.
    for _ in range(1 + _WALL_RETRIES):
        try:
            normal, offset, ratio, _ = _core.fit_plane_ransac(pts, its, thr, s, min_slope)
        except ValueError as exc:
            return GroundFit(False, None, f"no plane through the valid disparities: {exc}", n_all)
        if ratio < ratio_min:
            return GroundFit(
                False, None, f"only {ratio:.1%} of the points lie on the best plane (< {ratio_min:.0%})", n_all
            )
        plane = _from_plane(np.asarray(normal), offset, ratio, rig)
        if isinstance(plane, str):
            return GroundFit(False, None, plane, n_all)
        if abs(plane.pitch) <= pitch_cap:
            return GroundFit(True, plane, "", n_all)
        steep = plane.pitch
        a, b, c = plane.normal
        rest = np.abs(pts @ np.array([a, b, c]) - plane.offset) / abs(c) > thr
        if rest.sum() < 3:
            break
        pts = pts[rest]
    why = f"the best plane means a camera pitched {math.degrees(steep):.0f} degrees: a wall, not a floor"
    return GroundFit(False, None, why, n_all)


def ground_from_pose(rig: StereoRig, camera_height: float, pitch: float, roll: float = 0.0) -> GroundPlane:
    """The ground plane of a camera ``camera_height`` metres above a flat floor, tilted down by
    ``pitch`` radians and turned by ``roll`` radians about its optical axis (positive when the
    floor's downward direction leans towards image +x, as :attr:`GroundPlane.roll`)."""
    if not isinstance(rig, StereoRig):
        raise TypeError(f"rig must be a stereors.StereoRig, got {type(rig).__name__}")
    h = positive_finite(camera_height, "camera_height")
    p = real(pitch, "pitch")
    if not -math.pi / 2 < p < math.pi / 2:
        raise ValueError(f"pitch must be in (-pi/2, pi/2) radians, got {p}")
    r = real(roll, "roll")
    if not -math.pi / 2 < r < math.pi / 2:
        raise ValueError(f"roll must be in (-pi/2, pi/2) radians, got {r}")
    down = np.array([math.cos(p) * math.sin(r), math.cos(p) * math.cos(r), math.sin(p)])
    # d = (B / h) (n . (u - cx, v - cy, f)) = alpha u + beta v + gamma.
    alpha, beta = rig.baseline * down[0] / h, rig.baseline * down[1] / h
    gamma = rig.baseline / h * (down[2] * rig.focal_px - down[0] * rig.cx - down[1] * rig.cy)
    n = np.array([-alpha, -beta, 1.0])
    scale = float(np.linalg.norm(n))
    return GroundPlane(
        normal=tuple(float(v) for v in n / scale),  # type: ignore[arg-type]
        offset=gamma / scale,
        inlier_ratio=math.nan,
        camera_height=h,
        pitch=p,
        roll=r,
        down=(float(down[0]), float(down[1]), float(down[2])),
        rig=rig,
    )
