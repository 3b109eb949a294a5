"""The files the page's buttons download, made in memory from the latest result: the
occupancy map as map_server files (PGM + YAML in a zip), the point cloud as binary PLY, and
the matcher's parameters as an OpenCV FileStorage file the drop-ins read."""

from __future__ import annotations

import io
import tempfile
import zipfile
from pathlib import Path
from typing import Any

from ._adapter import occupancy_of

__all__ = ["map_zip", "matcher_file", "point_cloud_ply"]

MAP_NAME = "stereors_map"


def map_zip(result: Any) -> bytes:
    """``stereors_map.yaml`` and the PGM image it names (map_server's format) of the result's
    occupancy grid, zipped. ValueError when the occupancy step is not running."""
    occ = occupancy_of(result)
    if occ is None:
        raise ValueError("no occupancy map: the occupancy step is not running (start with --steps ... occupancy)")
    grid, _ = occ
    with tempfile.TemporaryDirectory(prefix="stereors-station-") as tmp:
        grid.save(Path(tmp) / f"{MAP_NAME}.yaml")
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            # the YAML and the image it names (saved under a name of its own, see
            # OccupancyGrid.save): everything the save left in the fresh folder
            for p in sorted(Path(tmp).iterdir()):
                z.write(p, p.name)
    return buf.getvalue()


def point_cloud_ply(result: Any, rig: Any, *, max_depth: float) -> bytes:
    """The result's valid pixels as a coloured binary PLY (metres, left camera frame), up to
    ``max_depth`` metres."""
    from ..cloud import point_cloud, save_ply

    points, colours = point_cloud(result.disparity, rig, result.left, max_depth=max_depth)
    with tempfile.TemporaryDirectory(prefix="stereors-station-") as tmp:
        path = save_ply(Path(tmp) / "cloud.ply", points, colours, comment="stereors station point cloud, metres")
        return path.read_bytes()


def matcher_file(pipeline: Any, name: str = "stereors_matcher.yml") -> bytes:
    """``pipeline.save_matcher``'s FileStorage file, read back."""
    with tempfile.TemporaryDirectory(prefix="stereors-station-") as tmp:
        path = Path(tmp) / name
        pipeline.save_matcher(path)
        return path.read_bytes()
