"""Thin Python fronts of the Rust pixel kernels, and the input rules they share.

Each function validates its arguments (naming the argument in TypeError / ValueError), takes a
contiguous view of the arrays without copying where it can, and runs its kernel with the GIL
released. Units: pixels for disparity and image coordinates, metres for depth and baseline.
"""

from .depth import disparity_to_depth, reproject_image_to_3d
from .edges import sobel_edges
from .grid import edge_depth, grid_reduce
from .smoothing import bilateral_smooth, wls_filter
from .subpixel import refine_disparity

__all__ = [
    "bilateral_smooth",
    "disparity_to_depth",
    "edge_depth",
    "grid_reduce",
    "refine_disparity",
    "reproject_image_to_3d",
    "sobel_edges",
    "wls_filter",
]
