"""Occupancy grids in the ROS convention (int8: -1 unknown, 0 free ... 100 occupied)."""

from __future__ import annotations

import numpy as np

from . import _core
from ._validate import array_2d, real, same_shape

__all__ = ["fuse_occupancy", "OCCUPIED", "FREE", "UNKNOWN"]

OCCUPIED, FREE, UNKNOWN = 100, 0, -1


def fuse_occupancy(
    lidar: np.ndarray,
    camera: np.ndarray,
    *,
    occupied_thresh: float = 0.65,
    free_thresh: float = 0.196,
) -> np.ndarray:
    """Fuse a LIDAR grid and a stereo-camera grid by seed 002's rule (equation 12).

    Each cell of each grid is read as map_server reads a map: occupied if its probability
    (value / 100) is above ``occupied_thresh``, free if below ``free_thresh``, unknown
    otherwise and for -1. Then the camera's obstacles are added to the LIDAR map:

    * occupied (100) if the LIDAR or the camera says occupied;
    * free (0) if the LIDAR says free and the camera does not say occupied;
    * unknown (-1) otherwise — a camera "free" never frees a cell the LIDAR has not seen.

    Parameters
    ----------
    lidar, camera : numpy.ndarray
        int8 (H, W) grids of equal shape, values -1 or 0..100.
    occupied_thresh, free_thresh : float
        Probabilities in [0, 1], ``free_thresh <= occupied_thresh`` (map_server's defaults).

    Returns
    -------
    numpy.ndarray
        A new int8 (H, W) grid with values in {-1, 0, 100}.

    Examples
    --------
    >>> lidar = np.array([[0, 0, -1, 100]], dtype=np.int8)
    >>> camera = np.array([[-1, 100, -1, -1]], dtype=np.int8)
    >>> fuse_occupancy(lidar, camera)
    array([[  0, 100,  -1, 100]], dtype=int8)
    """
    lid = array_2d(lidar, "lidar", (np.int8,))
    cam = array_2d(camera, "camera", (np.int8,))
    same_shape(lid, "lidar", cam, "camera")
    occ = real(occupied_thresh, "occupied_thresh")
    free = real(free_thresh, "free_thresh")
    for name, v in (("occupied_thresh", occ), ("free_thresh", free)):
        if not 0.0 <= v <= 1.0:
            raise ValueError(f"{name} must be a probability in [0, 1], got {v}")
    if free > occ:
        raise ValueError(f"free_thresh must be at most occupied_thresh = {occ}, got {free}")
    for name, g in (("lidar", lid), ("camera", cam)):
        bad = (g < -1) | (g > 100)
        if bad.any():
            raise ValueError(f"{name} values must be -1 or 0..100, got {int(g[bad][0])}")
    return _core.fuse_occupancy(lid, cam, occ, free)
