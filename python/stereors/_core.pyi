# Hand-written stub of the Rust extension (checked by mypy.stubtest in the tests).
# The public, validated API is in the Python modules; these take checked arguments.
from typing import final

import numpy as np
import numpy.typing as npt

from .errors import StereoError as StereoError

def sad_disparity(
    left: npt.NDArray[np.uint8],
    right: npt.NDArray[np.uint8],
    num_disparities: int,
    block_size: int,
    min_disparity: int,
    subpixel: bool,
) -> npt.NDArray[np.float32]: ...
def disparity_to_depth(
    disparity: npt.NDArray[np.float32] | npt.NDArray[np.int16] | npt.NDArray[np.uint8] | npt.NDArray[np.int32],
    focal_px: float,
    baseline: float,
    scale: float,
    invalid: float,
    doffs: float,
) -> npt.NDArray[np.float32]: ...
def reproject_image_to_3d(
    disparity: npt.NDArray[np.float32] | npt.NDArray[np.int16] | npt.NDArray[np.uint8] | npt.NDArray[np.int32],
    q: list[list[float]],
    handle_missing_values: bool,
) -> npt.NDArray[np.float32]: ...
def sobel_edges(image: npt.NDArray[np.uint8], threshold: float | None) -> npt.NDArray[np.bool_]: ...
def edge_depth(depth: npt.NDArray[np.float32], edges: npt.NDArray[np.uint8], far: float) -> npt.NDArray[np.float32]: ...
def grid_reduce(
    values: npt.NDArray[np.float32] | npt.NDArray[np.float64], rows: int, cols: int, reduce: str
) -> npt.NDArray[np.float64]: ...
def fuse_occupancy(
    lidar: npt.NDArray[np.int8], camera: npt.NDArray[np.int8], occupied_thresh: float, free_thresh: float
) -> npt.NDArray[np.int8]: ...
def render_view(
    primitives: npt.NDArray[np.float64],
    rotation: list[list[float]],
    origin: list[float],
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    width: int,
    height: int,
    supersample: int,
    light: list[float],
    ambient: float,
    background: float,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float64], npt.NDArray[np.int32]]: ...
def cast_rays(
    primitives: npt.NDArray[np.float64], origins: npt.NDArray[np.float64], directions: npt.NDArray[np.float64]
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int32]]: ...

# Mapping kernels (rust/src/py/maps.rs).
def wls_filter(
    disparity: npt.NDArray[np.float32],
    guide: npt.NDArray[np.uint8],
    lam: float,
    sigma_color: float,
    iterations: int,
    attenuation: float,
) -> npt.NDArray[np.float32]: ...
def fit_plane_ransac(
    points: npt.NDArray[np.float64], iterations: int, threshold: float, seed: int, min_slope: float
) -> tuple[tuple[float, float, float], float, float, npt.NDArray[np.bool_]]: ...
def fit_plane_lsq(points: npt.NDArray[np.float64]) -> tuple[tuple[float, float, float], float]: ...
def classify_disparity(
    disparity: npt.NDArray[np.float32], normal: list[float], offset: float, low: float, high: float
) -> npt.NDArray[np.uint8]: ...
def integrate_scans(
    log_odds: npt.NDArray[np.float32],
    origin: tuple[float, float],
    resolution: float,
    angles: npt.NDArray[np.float64],
    ranges: npt.NDArray[np.float64],
    poses: npt.NDArray[np.float64],
    max_range: float,
    hit: float,
    miss: float,
    min: float,
    max: float,
) -> npt.NDArray[np.float32]: ...
def integrate_observation(
    log_odds: npt.NDArray[np.float32],
    observation: npt.NDArray[np.int8],
    hit: float,
    miss: float,
    min: float,
    max: float,
) -> npt.NDArray[np.float32]: ...
def log_odds_to_occupancy(log_odds: npt.NDArray[np.float32]) -> npt.NDArray[np.int8]: ...
def stereo_grid(
    disparity: npt.NDArray[np.float32],
    labels: npt.NDArray[np.uint8],
    camera: tuple[float, float, float, float],
    rotation: list[list[float]],
    translation: list[float],
    heights: tuple[float, float],
    max_range: float,
    origin: tuple[float, float],
    resolution: float,
    shape: tuple[int, int],
    min_points: int,
    free_rays: bool,
) -> npt.NDArray[np.int8]: ...
def depth_tail_pixels(
    labels: npt.NDArray[np.uint8],
    disparity: npt.NDArray[np.float32],
    camera: tuple[float, float, float, float],
    rotation: list[list[float]],
    translation: list[float],
    bin_size: float,
    disparity_error: float,
    spread: float,
    ratio: float,
    max_reach: float,
) -> npt.NDArray[np.bool_]: ...
def uniform_bands(
    gray: npt.NDArray[np.uint8],
    disparity: npt.NDArray[np.float32],
    labels: npt.NDArray[np.uint8],
    camera: tuple[float, float, float, float],
    rise_row: list[float],
    camera_z: float,
    lowest: float,
    first_column: int,
    block: int,
    threshold: float,
    reach: int,
    min_length: int,
    tolerance: float,
    step: float,
    max_rows: int,
    max_face: float,
    max_spread: float,
    face_rows: int,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.bool_]]: ...
def drop_speckles(disparity: npt.NDArray[np.float32], max_size: int, max_diff: int) -> npt.NDArray[np.float32]: ...
def underside_runs(
    labels: npt.NDArray[np.uint8],
    disparity: npt.NDArray[np.float32],
    camera: tuple[float, float, float, float],
    rotation: list[list[float]],
    translation: list[float],
    robot: list[float],
    heights: tuple[float, float, float],
    max_range: float,
    tolerance: float,
    max_depth: float,
) -> npt.NDArray[np.float64]: ...
def grid_kth_smallest(
    values: npt.NDArray[np.float32] | npt.NDArray[np.float64], rows: int, cols: int, k: int
) -> npt.NDArray[np.float64]: ...
def left_right_check(
    left_disparity: npt.NDArray[np.float32], right_disparity: npt.NDArray[np.float32], tolerance: float
) -> npt.NDArray[np.float32]: ...
def shiftable_disparity(
    left: npt.NDArray[np.uint8],
    right: npt.NDArray[np.uint8],
    ys: npt.NDArray[np.int64],
    xs: npt.NDArray[np.int64],
    lo: npt.NDArray[np.int64],
    hi: npt.NDArray[np.int64],
    block_size: int,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]: ...

@final
class StereoBmMatcher:
    def __init__(self) -> None: ...
    def compute(
        self,
        left: npt.NDArray[np.uint8],
        right: npt.NDArray[np.uint8],
        params: BmParams,
        row_overflow: bool,
        float_output: bool,
    ) -> tuple[npt.NDArray[np.int16], npt.NDArray[np.float32] | None] | None: ...

def filter_speckles(
    img: npt.NDArray[np.int16] | npt.NDArray[np.uint8], new_val: int, max_speckle_size: int, max_diff: int
) -> None: ...
def validate_disparity(
    disparity: npt.NDArray[np.int16],
    cost: npt.NDArray[np.int16] | npt.NDArray[np.int32],
    min_disparity: int,
    number_of_disparities: int,
    disp12_max_disp: int,
) -> None: ...
def valid_disparity_roi(
    roi1: tuple[int, int, int, int],
    roi2: tuple[int, int, int, int],
    min_disparity: int,
    number_of_disparities: int,
    block_size: int,
) -> tuple[int, int, int, int]: ...
def stereo_sgbm(
    left: npt.NDArray[np.uint8],
    right: npt.NDArray[np.uint8],
    params: SgbmParams,
    workspace: SgbmWorkspace | None = None,
) -> npt.NDArray[np.int16]: ...

@final
class SgbmWorkspace:
    def __init__(self) -> None: ...

def refine_disparity(
    left: npt.NDArray[np.uint8],
    right: npt.NDArray[np.uint8],
    disparity: npt.NDArray[np.float32],
    radius_x: int,
    radius_y: int,
    iterations: int,
    max_step: float,
    max_shift: float,
) -> npt.NDArray[np.float32]: ...

# pyo3 lists every function and class it adds to the module.
__all__ = [
    "DenseWorkspace",
    "dense_aggregate",
    "dense_census",
    "dense_costs",
    "dense_disparity",
    "dense_fill",
    "dense_halve",
    "dense_lr_states",
    "dense_upsample",
    "dense_winners",
    "BmParams",
    "SgbmParams",
    "SgbmWorkspace",
    "StereoBmMatcher",
    "StereoError",
    "cast_rays",
    "classify_disparity",
    "disparity_to_depth",
    "edge_depth",
    "filter_speckles",
    "fit_plane_lsq",
    "fit_plane_ransac",
    "fuse_occupancy",
    "grid_kth_smallest",
    "grid_reduce",
    "integrate_observation",
    "integrate_scans",
    "left_right_check",
    "log_odds_to_occupancy",
    "refine_disparity",
    "render_view",
    "reproject_image_to_3d",
    "sad_disparity",
    "shiftable_disparity",
    "sobel_edges",
    "stereo_grid",
    "depth_tail_pixels",
    "uniform_bands",
    "drop_speckles",
    "underside_runs",
    "stereo_sgbm",
    "valid_disparity_roi",
    "validate_disparity",
    "wls_filter",
]

@final
class DenseWorkspace:
    def __init__(self) -> None: ...

def dense_disparity(
    left: npt.NDArray[np.uint8],
    right: npt.NDArray[np.uint8],
    num_disparities: int,
    min_disparity: int,
    paths: int,
    p1: int,
    p2: int,
    edge_scale: float,
    lr_tolerance: int,
    fill: bool,
    smooth_lambda: float,
    workspace: DenseWorkspace | None = None,
    half_resolution: bool = False,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[np.bool_]]: ...
def dense_census(image: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint64]: ...
def dense_costs(
    left: npt.NDArray[np.uint8], right: npt.NDArray[np.uint8], num_disparities: int, min_disparity: int
) -> npt.NDArray[np.uint8]: ...
def dense_aggregate(
    costs: npt.NDArray[np.uint8], guide: npt.NDArray[np.uint8], paths: int, p1: int, p2: int, edge_scale: float
) -> npt.NDArray[np.uint16]: ...
def dense_winners(
    aggregated: npt.NDArray[np.uint16], min_disparity: int
) -> tuple[npt.NDArray[np.int16], npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[np.int16]]: ...
def dense_lr_states(
    best: npt.NDArray[np.int16], right: npt.NDArray[np.int16], num_disparities: int, min_disparity: int, tolerance: int
) -> npt.NDArray[np.uint8]: ...
def dense_fill(
    disparity: npt.NDArray[np.float32], state: npt.NDArray[np.uint8], min_disparity: int
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.bool_]]: ...
def dense_halve(image: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]: ...
def dense_upsample(
    disparity: npt.NDArray[np.float32],
    confidence: npt.NDArray[np.float32],
    filled: npt.NDArray[np.bool_],
    half_guide: npt.NDArray[np.uint8],
    guide: npt.NDArray[np.uint8],
    num_disparities: int,
    min_disparity: int,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[np.bool_]]: ...

@final
class SgbmParams:
    def __new__(
        cls,
        *,
        min_disparity: int,
        num_disparities: int,
        block_size: int,
        p1: int,
        p2: int,
        disp12_max_diff: int,
        pre_filter_cap: int,
        uniqueness_ratio: int,
        speckle_window_size: int,
        speckle_range: int,
        mode: int,
    ) -> SgbmParams: ...

@final
class BmParams:
    def __new__(
        cls,
        *,
        num_disparities: int,
        block_size: int,
        min_disparity: int,
        prefilter_type: int,
        prefilter_size: int,
        prefilter_cap: int,
        texture_threshold: int,
        uniqueness_ratio: int,
        speckle_window_size: int,
        speckle_range: int,
        disp12_max_diff: int,
        roi1: tuple[int, int, int, int],
        roi2: tuple[int, int, int, int],
    ) -> BmParams: ...
