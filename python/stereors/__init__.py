"""stereors: stereo vision for low-cost robots, with a Rust core.

Kernels (Rust, GIL released, results independent of the thread count):
:func:`sad_disparity`, :func:`disparity_to_depth`, :func:`reproject_image_to_3d`,
:func:`sobel_edges`, :func:`edge_depth`, :func:`grid_reduce`, :func:`fuse_occupancy`.
Units: pixels for disparity, metres for depth and baseline.

Drop-in for cv2 (cv2's names and numbers): :class:`StereoBM` / :func:`StereoBM_create`,
:func:`filterSpeckles`, :func:`validateDisparity`, :func:`getValidDisparityROI`.
"""

from . import synthetic
from ._core import StereoError
from .calibration import (
    CalibrationView,
    RectifiedPair,
    Rectifier,
    RejectedView,
    RejectionReason,
    StereoCalibration,
    calibrate_stereo,
    find_corners,
)
from .dense import DenseResult, DenseStereo
from .depth import disparity_to_depth, reproject_image_to_3d
from .disparity import sad_disparity
from .disparity_filter import bilateral_smooth, wls_filter
from .disparity_post import (
    filter_speckles,
    filterSpeckles,
    get_valid_disparity_roi,
    getValidDisparityROI,
    validate_disparity,
    validateDisparity,
)
from .edges import sobel_edges
from .gap import GapFrame, GapMeasurement, measure_gap
from .matchers import compute_disparity, resolve_matcher
from .objects import ObjectMeasurement, ObjectMeasurements, measure_objects
from .ged import GEDMap, GEDMapper
from .grid import edge_depth, grid_reduce
from .ground import GroundFit, GroundPlane, fit_ground_plane
from .lidar import HokuyoLog, read_hokuyo_log, read_scan_csv
from .matchers import register_matcher
from .occupancy import OccupancyGrid, fuse_occupancy
from .rig import StereoRig
from .stereo_occupancy import StereoOccupancy, StereoOccupancyMapper
from .stereo_bm import StereoBM, StereoBM_create
from .stereo_sgbm import (
    StereoSGBM,
    StereoSGBM_create,
    StereoSGBM_MODE_HH,
    StereoSGBM_MODE_HH4,
    StereoSGBM_MODE_SGBM,
    StereoSGBM_MODE_SGBM_3WAY,
)
from .terrain import DistanceBin, TerrainMapper

__version__ = "0.1.0"

__all__ = [
    "DenseResult",
    "DenseStereo",
    "CalibrationView",
    "RectifiedPair",
    "Rectifier",
    "RejectedView",
    "RejectionReason",
    "StereoCalibration",
    "calibrate_stereo",
    "find_corners",
    "StereoBM",
    "StereoBM_create",
    "StereoError",
    "StereoRig",
    "GEDMap",
    "GEDMapper",
    "GroundFit",
    "GroundPlane",
    "HokuyoLog",
    "OccupancyGrid",
    "StereoOccupancy",
    "StereoOccupancyMapper",
    "bilateral_smooth",
    "fit_ground_plane",
    "read_hokuyo_log",
    "read_scan_csv",
    "register_matcher",
    "wls_filter",
    "StereoSGBM",
    "StereoSGBM_MODE_HH",
    "StereoSGBM_MODE_HH4",
    "StereoSGBM_MODE_SGBM",
    "StereoSGBM_MODE_SGBM_3WAY",
    "StereoSGBM_create",
    "DistanceBin",
    "GapFrame",
    "GapMeasurement",
    "ObjectMeasurement",
    "ObjectMeasurements",
    "TerrainMapper",
    "compute_disparity",
    "disparity_to_depth",
    "measure_gap",
    "measure_objects",
    "resolve_matcher",
    "edge_depth",
    "filterSpeckles",
    "filter_speckles",
    "fuse_occupancy",
    "getValidDisparityROI",
    "get_valid_disparity_roi",
    "grid_reduce",
    "reproject_image_to_3d",
    "sad_disparity",
    "sobel_edges",
    "synthetic",
    "validateDisparity",
    "validate_disparity",
]
