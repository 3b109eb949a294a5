"""The maps a robot navigates by: the grid-edge-depth obstacle map, the ground plane, stereo
and LIDAR occupancy grids, their fusion, and ROS map_server files.

Distances in metres; grids are ROS int8 occupancy (100 occupied, 0 free, -1 unknown).
"""

from .ged import GEDConfig, GEDMap, GEDMapper
from .ground import GroundFit, GroundPlane, fit_ground_plane
from .lidar import HokuyoLog, read_hokuyo_log, read_scan_csv
from .occupancy import OccupancyGrid, fuse_occupancy
from .stereo_occupancy import StereoOccupancy, StereoOccupancyConfig, StereoOccupancyMapper

__all__ = [
    "GEDConfig",
    "StereoOccupancyConfig",
    "GEDMap",
    "GEDMapper",
    "GroundFit",
    "GroundPlane",
    "HokuyoLog",
    "OccupancyGrid",
    "StereoOccupancy",
    "StereoOccupancyMapper",
    "fit_ground_plane",
    "fuse_occupancy",
    "read_hokuyo_log",
    "read_scan_csv",
]
