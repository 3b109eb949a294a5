"""stereors.synthetic: stereo scenes with exact ground truth (metres, radians, pixels).

A small ray-casting renderer (the per-pixel work is Rust, GIL released) of rectified stereo
pairs: planes, rectangles, discs, oriented boxes and cylinders with procedural textures fixed
in the world, supersampled anti-aliasing, sensor noise and a gain difference between the
cameras. A render is a :class:`StereoFrame`: images, true disparity and depth, the
:class:`stereors.StereoRig`, and the truth of every object. Ready-made scenes follow the seed
papers: :func:`plane_at`, :func:`room_with_obstacles` (grid-edge-depth map), :func:`gap` (gap width),
:func:`table_above_lidar` (002), :func:`blobs` (003), :func:`turret_sweep` (004) and
:func:`chessboard_views` (calibration). :func:`lidar_scan` simulates a 2D LIDAR. Seeded random
scenes for accuracy on scenes nobody tuned on: :func:`random_room`, :func:`random_table`,
:func:`random_board_views`.

Examples
--------
>>> from stereors import synthetic
>>> frame = synthetic.plane_at(2.0)
>>> frame.left.shape, frame.left.dtype, round(float(frame.depth[0, 0]), 6)
((240, 320), dtype('uint8'), 2.0)
"""

from .camera import StereoCamera, rig_with_fov, seed000_rig
from .chessboard import ChessboardViews, chessboard_views
from .frame import ObjectTruth, StereoFrame
from .lidar import Footprint, LidarScan, lidar_scan, obstacle_footprint
from .primitives import Box, Cylinder, Disc, Plane, Rectangle
from .random_scenes import BOARD_SIZES, WEAK_CONTRAST, random_board_views, random_room, random_table
from .ready_made import ROOM_BOUNDS, blobs, gap, plane_at, room_with_obstacles, table_above_lidar, turret_sweep
from .render import ViewRender, render_stereo, render_view
from .scene import Scene, SceneObject
from .textures import CheckerTexture, Material, NoiseTexture

__all__ = [
    "BOARD_SIZES",
    "Box",
    "CheckerTexture",
    "ChessboardViews",
    "Cylinder",
    "Disc",
    "Footprint",
    "LidarScan",
    "Material",
    "NoiseTexture",
    "ObjectTruth",
    "Plane",
    "ROOM_BOUNDS",
    "Rectangle",
    "Scene",
    "SceneObject",
    "StereoCamera",
    "StereoFrame",
    "ViewRender",
    "WEAK_CONTRAST",
    "blobs",
    "chessboard_views",
    "gap",
    "lidar_scan",
    "obstacle_footprint",
    "plane_at",
    "random_board_views",
    "random_room",
    "random_table",
    "render_stereo",
    "render_view",
    "rig_with_fov",
    "room_with_obstacles",
    "seed000_rig",
    "table_above_lidar",
    "turret_sweep",
]
