"""stereors: stereo vision for low-cost robots, with a Rust core.

Kernels (Rust, GIL released, results independent of the thread count):
:func:`sad_disparity`, :func:`disparity_to_depth`, :func:`reproject_image_to_3d`,
:func:`sobel_edges`, :func:`edge_depth`, :func:`grid_reduce`, :func:`fuse_occupancy`.
Units: pixels for disparity, metres for depth and baseline.

Drop-in for cv2 (cv2's names and numbers): :class:`StereoBM` / :func:`StereoBM_create`,
:func:`filterSpeckles`, :func:`validateDisparity`, :func:`getValidDisparityROI`.

Importing stereors is light: each name below loads its module on first use (PEP 562), so a
script that only swaps ``cv2.StereoBM_create`` for ``stereors.StereoBM_create`` pays only for that.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .errors import StereoError

# Public name -> the module (relative to stereors) that defines it.
_LAZY: dict[str, str] = {
    "STEREO_BM_PREFILTER_NORMALIZED_RESPONSE": "cv.constants",
    "STEREO_BM_PREFILTER_XSOBEL": "cv.constants",
    "STEREO_MATCHER_DISP_SCALE": "cv.constants",
    "STEREO_MATCHER_DISP_SHIFT": "cv.constants",
    "STEREO_SGBM_MODE_HH": "cv.constants",
    "STEREO_SGBM_MODE_HH4": "cv.constants",
    "STEREO_SGBM_MODE_SGBM": "cv.constants",
    "STEREO_SGBM_MODE_SGBM_3WAY": "cv.constants",
    "StereoBM_PREFILTER_NORMALIZED_RESPONSE": "cv.constants",
    "StereoBM_PREFILTER_XSOBEL": "cv.constants",
    "StereoMatcher_DISP_SCALE": "cv.constants",
    "StereoMatcher_DISP_SHIFT": "cv.constants",
    "bilateral_smooth": "kernels.smoothing",
    "calibrate_stereo": "calibration",
    "CalibrationView": "calibration",
    "compute_disparity": "matching.registry",
    "DenseResult": "matching.dense",
    "DenseStereo": "matching.dense",
    "disparity_to_depth": "kernels.depth",
    "DistanceBin": "measure.terrain",
    "edge_depth": "kernels.grid",
    "filter_speckles": "cv.postfilter",
    "filterSpeckles": "cv.postfilter",
    "find_corners": "calibration",
    "fit_ground_plane": "maps.ground",
    "fuse_occupancy": "maps.occupancy",
    "GapFrame": "measure.gap",
    "GapMeasurement": "measure.gap",
    "GEDConfig": "maps.ged",
    "GEDMap": "maps.ged",
    "GEDMapper": "maps.ged",
    "get_valid_disparity_roi": "cv.postfilter",
    "getValidDisparityROI": "cv.postfilter",
    "gray_u8": "kernels.gray",
    "grid_reduce": "kernels.grid",
    "GroundFit": "maps.ground",
    "GroundPlane": "maps.ground",
    "HokuyoLog": "maps.lidar",
    "measure_gap": "measure.gap",
    "measure_objects": "measure.objects",
    "ObjectMeasurement": "measure.objects",
    "ObjectMeasurements": "measure.objects",
    "OccupancyGrid": "maps.occupancy",
    "read_hokuyo_log": "maps.lidar",
    "read_scan_csv": "maps.lidar",
    "RectifiedPair": "calibration",
    "Rectifier": "calibration",
    "register_matcher": "matching.registry",
    "RejectedView": "calibration",
    "RejectionReason": "calibration",
    "read_dataset_calibration": "calibration",
    "load_ply": "cloud",
    "point_cloud": "cloud",
    "run": "batch",
    "save_ply": "cloud",
    "sources": "",
    "live": "",
    "station": "",
    "reproject_image_to_3d": "kernels.depth",
    "resolve_matcher": "matching.registry",
    "sad_disparity": "matching.sad",
    "sobel_edges": "kernels.edges",
    "StereoBM": "cv.stereo_bm",
    "StereoBM_create": "cv.stereo_bm",
    "StereoCalibration": "calibration",
    "StereoOccupancy": "maps.stereo_occupancy",
    "StereoOccupancyConfig": "maps.stereo_occupancy",
    "StereoOccupancyMapper": "maps.stereo_occupancy",
    "StereoRig": "rig",
    "StereoSGBM": "cv.stereo_sgbm",
    "StereoSGBM_create": "cv.stereo_sgbm",
    "StereoSGBM_MODE_HH": "cv.stereo_sgbm",
    "StereoSGBM_MODE_HH4": "cv.stereo_sgbm",
    "StereoSGBM_MODE_SGBM": "cv.stereo_sgbm",
    "StereoSGBM_MODE_SGBM_3WAY": "cv.stereo_sgbm",
    "synthetic": "",
    "TerrainMapper": "measure.terrain",
    "validate_disparity": "cv.postfilter",
    "validateDisparity": "cv.postfilter",
    "wls_filter": "kernels.smoothing",
}

__all__ = sorted([*_LAZY, "StereoError"], key=str.lower)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version  # costly: only when asked

    try:
        return version("stereors")
    except PackageNotFoundError:  # a source tree without an installed package
        return "0+unknown"


def __getattr__(name: str) -> Any:
    if name == "__version__":
        globals()[name] = v = _version()
        return v
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'stereors' has no attribute {name!r}")
    value = (
        importlib.import_module(f".{name}", __name__)
        if module == ""
        else getattr(importlib.import_module(f".{module}", __name__), name)
    )
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})


if TYPE_CHECKING:  # the same names, eagerly, for type checkers and IDEs
    from . import live, sources, station, synthetic
    from .batch import run
    from .calibration import (
        CalibrationView,
        RectifiedPair,
        Rectifier,
        RejectedView,
        RejectionReason,
        StereoCalibration,
        calibrate_stereo,
        find_corners,
        read_dataset_calibration,
    )
    from .cloud import load_ply, point_cloud, save_ply
    from .cv.constants import (
        STEREO_BM_PREFILTER_NORMALIZED_RESPONSE,
        STEREO_BM_PREFILTER_XSOBEL,
        STEREO_MATCHER_DISP_SCALE,
        STEREO_MATCHER_DISP_SHIFT,
        STEREO_SGBM_MODE_HH,
        STEREO_SGBM_MODE_HH4,
        STEREO_SGBM_MODE_SGBM,
        STEREO_SGBM_MODE_SGBM_3WAY,
        StereoBM_PREFILTER_NORMALIZED_RESPONSE,
        StereoBM_PREFILTER_XSOBEL,
        StereoMatcher_DISP_SCALE,
        StereoMatcher_DISP_SHIFT,
    )
    from .cv.postfilter import (
        filter_speckles,
        filterSpeckles,
        get_valid_disparity_roi,
        getValidDisparityROI,
        validate_disparity,
        validateDisparity,
    )
    from .cv.stereo_bm import StereoBM, StereoBM_create
    from .cv.stereo_sgbm import (
        StereoSGBM,
        StereoSGBM_create,
        StereoSGBM_MODE_HH,
        StereoSGBM_MODE_HH4,
        StereoSGBM_MODE_SGBM,
        StereoSGBM_MODE_SGBM_3WAY,
    )
    from .kernels.depth import disparity_to_depth, reproject_image_to_3d
    from .kernels.edges import sobel_edges
    from .kernels.gray import gray_u8
    from .kernels.grid import edge_depth, grid_reduce
    from .kernels.smoothing import bilateral_smooth, wls_filter
    from .maps.ged import GEDConfig, GEDMap, GEDMapper
    from .maps.ground import GroundFit, GroundPlane, fit_ground_plane
    from .maps.lidar import HokuyoLog, read_hokuyo_log, read_scan_csv
    from .maps.occupancy import OccupancyGrid, fuse_occupancy
    from .maps.stereo_occupancy import StereoOccupancy, StereoOccupancyConfig, StereoOccupancyMapper
    from .matching.dense import DenseResult, DenseStereo
    from .matching.registry import compute_disparity, register_matcher, resolve_matcher
    from .matching.sad import sad_disparity
    from .measure.gap import GapFrame, GapMeasurement, measure_gap
    from .measure.objects import ObjectMeasurement, ObjectMeasurements, measure_objects
    from .measure.terrain import DistanceBin, TerrainMapper
    from .rig import StereoRig
