"""Browser preview of robots with meshcat: ``kinframe view`` and :class:`Viewer`.

meshcat is the optional extra ``kinframe[viz]``; it is imported only when a viewer starts, and
its absence raises :class:`~kinframe.exceptions.MissingExtraError` then.

* :class:`Viewer` — a robot at ``q`` with frame triads, ellipsoids, point clouds, IK ghosts and
  animated motions, built on ``pinocchio.visualize.MeshcatVisualizer``.
* :class:`MeshcatServer` — a meshcat server process kinframe starts and stops.
* :func:`fit_camera`, :class:`View`, :func:`robot_points`, :class:`CameraPose` — framing the
  view.
* :func:`parse_scene`, :class:`SceneSnapshot` — reading back what a server holds.
* :func:`screenshot`, :class:`Capture` — a PNG of a viewer page from headless Chromium.

One module per part: ``viewer`` (the :class:`Viewer`), ``overlays`` (what it draws over the
robot), ``triads``, ``drawing`` (a robot in a scene), ``shapes`` (meshcat objects), ``camera``,
``capture``, ``connection`` (a client with bounded waits), ``server``, ``scene``, ``errors``.
"""

from kinframe.viz.camera import CameraPose, View, fit_camera, robot_points
from kinframe.viz.capture import Capture, find_chromium, screenshot
from kinframe.viz.errors import (
    BrowserNotFoundError,
    PortInUseError,
    ScreenshotError,
    ServerStartError,
    ViewerConnectionError,
    ViewerError,
)
from kinframe.viz.scene import SceneSnapshot, parse_scene
from kinframe.viz.server import MeshcatServer
from kinframe.viz.viewer import Viewer

__all__ = [
    "BrowserNotFoundError",
    "CameraPose",
    "Capture",
    "MeshcatServer",
    "PortInUseError",
    "SceneSnapshot",
    "ScreenshotError",
    "ServerStartError",
    "View",
    "Viewer",
    "ViewerConnectionError",
    "ViewerError",
    "find_chromium",
    "fit_camera",
    "parse_scene",
    "robot_points",
    "screenshot",
]
