"""The control station: a web page served from the robot for a browser at a desk, showing a
running :class:`stereors.live.Pipeline` live (left image, disparity and depth with colour bars,
the GED grid, the occupancy grid with the robot, objects, the gap, the terrain map), a matcher
tuning panel, and downloads of the map, the point cloud and a snapshot.

Needs the ``station`` extra (``pip install stereors[station]``: Starlette, uvicorn,
websockets). Safe by default: it binds ``127.0.0.1``; any other address requires a token on
every HTTP and WebSocket request. From the command line: ``stereors serve SOURCE --rig FILE``.

Examples
--------
>>> from stereors.station import Station
>>> Station.__name__
'Station'
"""

from ._auth import generate_token, is_loopback
from ._server import Station

__all__ = ["Station", "generate_token", "is_loopback"]
