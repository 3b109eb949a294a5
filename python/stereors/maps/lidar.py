"""Readers for real 2D LIDAR recordings, giving scans ready for ``OccupancyGrid.from_scans``.

Angles are radians counter-clockwise from the scanner's heading (ROS LaserScan), ranges are
metres with NaN for "no return" (no information); poses are (x, y, yaw) in metres and radians.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from .._io import read_regular, regular_file

__all__ = ["HokuyoLog", "read_hokuyo_log", "read_scan_csv", "URG04LX"]


@dataclass(frozen=True)
class _Urg04lx:
    """The Hokuyo URG-04LX as the CoreSLAM/BreezySLAM logs describe it."""

    beams: int = 682
    field_of_view: float = math.radians(240.0)
    max_range: float = 5.6  # metres, the sensor's rated reach
    min_range: float = 0.07  # BreezySLAM's detection margin: nearer readings are noise
    offset: float = 0.145  # scanner ahead of the axle centre, metres
    wheel_radius: float = 0.077
    half_axle: float = 0.165
    ticks_per_turn: int = 2000  # encoder ticks per wheel turn

    @property
    def angles(self) -> np.ndarray:
        """Beam angles, radians, first beam at -fov/2 (right), last at +fov/2 (left)."""
        return np.linspace(-self.field_of_view / 2, self.field_of_view / 2, self.beams)


URG04LX = _Urg04lx()


@dataclass(frozen=True)
class HokuyoLog:
    """A CoreSLAM/BreezySLAM log: one scan per line with wheel odometry.

    Attributes
    ----------
    timestamps : numpy.ndarray
        float64 (S,) seconds.
    angles : numpy.ndarray
        float64 (N,) beam angles, radians.
    ranges : numpy.ndarray
        float64 (S, N) metres, NaN for no return (0 in the file) or a reading nearer than the
        sensor's margin.
    wheel_ticks : numpy.ndarray
        int64 (S, 2) cumulative left and right encoder ticks.
    poses : numpy.ndarray
        float64 (S, 3) scanner pose (x, y, yaw) by dead reckoning from the wheels, starting at
        (offset, 0, 0) with the robot's axle centre at the origin facing +x.
    """

    timestamps: np.ndarray
    angles: np.ndarray
    ranges: np.ndarray
    wheel_ticks: np.ndarray
    poses: np.ndarray

    def __len__(self) -> int:
        return int(self.ranges.shape[0])


def _dead_reckoning(ticks: np.ndarray, sensor: _Urg04lx) -> np.ndarray:
    # Differential drive: each wheel rolls r * angle; the heading turns by the difference
    # over the axle length. Poses are of the scanner, `offset` ahead of the axle centre.
    wheel = ticks.astype(np.float64) * (2 * math.pi / sensor.ticks_per_turn) * sensor.wheel_radius
    step = np.diff(wheel, axis=0, prepend=wheel[:1])
    forward = 0.5 * (step[:, 0] + step[:, 1])
    turn = (step[:, 1] - step[:, 0]) / (2 * sensor.half_axle)
    yaw = np.cumsum(turn)
    mid = yaw - 0.5 * turn  # heading halfway through each step
    x = np.cumsum(forward * np.cos(mid))
    y = np.cumsum(forward * np.sin(mid))
    return np.stack([x + sensor.offset * np.cos(yaw), y + sensor.offset * np.sin(yaw), yaw], axis=1)


def read_hokuyo_log(path: str | os.PathLike[str]) -> HokuyoLog:
    """Read a CoreSLAM/BreezySLAM ``.dat`` log (e.g. ``lidar2d_breezyslam_mines/exp1.dat``).

    Each line holds whitespace-separated integers: token 0 the timestamp in microseconds,
    tokens 2 and 3 the left and right wheel encoder ticks, tokens 24 to 24 + 681 the 682 ranges
    of a Hokuyo URG-04LX in millimetres (0 = no return); any token after them is ignored.

    Raises
    ------
    FileNotFoundError
        When ``path`` does not exist.
    ValueError
        Naming the line, when a line is short or holds a non-integer.
    """
    p = regular_file(path, "LIDAR log")
    sensor = URG04LX
    first, need = 24, 24 + sensor.beams
    stamps, ticks, ranges = [], [], []
    text = read_regular(p, "LIDAR log").decode("utf-8", errors="replace")
    if True:
        for number, line in enumerate(text.splitlines(), start=1):
            tokens = line.split()
            if not tokens:
                continue
            if len(tokens) < need:
                raise ValueError(f"LIDAR log {p} line {number}: {len(tokens)} values, need at least {need}")
            try:
                stamps.append(int(tokens[0]))
                ticks.append((int(tokens[2]), int(tokens[3])))
                ranges.append([int(t) for t in tokens[first:need]])
                if max(abs(stamps[-1]), *map(abs, ticks[-1]), *map(abs, ranges[-1])) >= 2**62:
                    raise ValueError
            except ValueError:
                raise ValueError(f"LIDAR log {p} line {number}: values must be integers below 2**62") from None
    if not ranges:
        raise ValueError(f"LIDAR log {p} holds no scan")
    r = np.asarray(ranges, dtype=np.float64) / 1000.0
    r[(r < sensor.min_range)] = np.nan
    tick_arr = np.asarray(ticks, dtype=np.int64)
    return HokuyoLog(
        timestamps=np.asarray(stamps, dtype=np.float64) / 1e6,
        angles=sensor.angles,
        ranges=r,
        wheel_ticks=tick_arr,
        poses=_dead_reckoning(tick_arr, sensor),
    )


def read_scan_csv(path: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray]:
    """Read one scan stored as ``angle,distance`` lines (radians, metres), e.g.
    ``lidar2d_pythonrobotics_scan/lidar01.csv``; returns float64 ``(angles, ranges)``.

    Raises
    ------
    FileNotFoundError, ValueError
        For a missing file, or naming the line that is not two finite numbers.
    """
    p = regular_file(path, "scan file")
    angles, ranges = [], []
    for number, line in enumerate(read_regular(p, "scan file").decode("utf-8", "replace").splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        parts = line.split(",")
        try:
            a, r = (float(v) for v in parts) if len(parts) == 2 else (math.nan, math.nan)
        except ValueError:
            a = r = math.nan
        if not (math.isfinite(a) and math.isfinite(r)):
            raise ValueError(f"scan file {p} line {number}: expected 'angle,distance' numbers, got {line.strip()!r}")
        angles.append(a)
        ranges.append(r)
    if not angles:
        raise ValueError(f"scan file {p} holds no beam")
    return np.asarray(angles), np.asarray(ranges)
