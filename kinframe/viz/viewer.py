"""The browser preview: a robot in meshcat, with frames, ellipsoids, point clouds, ghosts, motions.

::

    from kinframe import load_robot
    from kinframe.viz import Viewer

    robot = load_robot("planar_2r")
    viewer = Viewer(robot)                  # starts a meshcat server (or zmq_url="tcp://...")
    viewer.show([0.3, 1.2])                 # the robot at q, camera framed on it
    print(viewer.url)                       # open it in a browser
    viewer.add_frames(["base_link", "tool"])
    viewer.add_ellipsoid(axes, lengths, frame="tool")
    viewer.animate(t, Q)                    # play / pause / time slider in the browser
    viewer.close()

Everything kinframe draws lives under ``/meshcat/<root>`` (``root="kinframe"``):
``robot/visuals/<geometry>`` (pinocchio's MeshcatVisualizer), ``robot/skeleton/<bar>``,
``frames/<frame>/{x,y,z}``, ``ellipsoids/<name>``, ``points/<name>``, ``targets/<name>``,
``ghosts/<name>/<k>/...``, ``scene/<obstacle>`` and ``robot/collisions/<geometry>``
(:mod:`~kinframe.viz.obstacles`). Two viewers with different roots can share one server.

The parts: :mod:`~kinframe.viz.drawing` draws a robot, :mod:`~kinframe.viz.triads` the frame
triads, :mod:`~kinframe.viz.overlays` checks the overlays' geometry, :mod:`~kinframe.viz.camera`
frames the view, :mod:`~kinframe.viz.obstacles` draws obstacles, collision geometry and what
collides; this module holds them together.
"""

from __future__ import annotations

import webbrowser
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from kinframe.robot import Robot
from kinframe.viz import _deps, obstacles, overlays
from kinframe.viz.camera import DEFAULT_FOV_DEG, CameraPose, View, fit_camera, is_flat, robot_points
from kinframe.viz.capture import Capture, meshcat_ready, screenshot
from kinframe.viz.connection import connect
from kinframe.viz.drawing import DrawingStyle, RobotDrawing
from kinframe.viz.scene import SceneSnapshot, parse_scene
from kinframe.viz.server import LOCAL_HOST, MeshcatServer
from kinframe.viz.triads import WORLD, FrameTriads

__all__ = ["WORLD", "Viewer"]


class Viewer(overlays.Overlays, obstacles.CollisionOverlays):
    """A robot shown in meshcat, with overlays, from Python or a notebook.

    Args:
        robot: the robot to show.
        zmq_url: address of a running meshcat server (``meshcat-server`` prints it); ``None``
            starts a server owned by this viewer and stopped by :meth:`close`.
        port: web port when starting a server (``None``: the first free one from 7000).
        host: address the server it starts serves the page on (default 127.0.0.1, this
            machine only; see :class:`~kinframe.viz.server.MeshcatServer`).
        open: open the viewer page in the default web browser.
        visuals: draw the robot's visual geometry (``robot.visual_model``, whose meshes are
            found as :mod:`kinframe.packages` describes). Without geometry (``False``, or a URDF
            with no ``<visual>``), the robot is drawn as bars between frame origins with a triad
            at every link frame, and no mesh is looked for.
        skeleton: draw those bars; ``None`` does so when no geometry is drawn.
        root: scene path under ``/meshcat`` for everything this viewer draws.
        timeout: seconds to wait for any reply of the server before raising.

    Raises:
        ViewerConnectionError: no server answers at ``zmq_url`` within ``timeout``.
        PortInUseError: ``port`` is taken.
        MissingExtraError: meshcat is not installed (``pip install 'kinframe[viz]'``).
        MeshNotFoundError: with ``visuals``, a mesh of the URDF cannot be found or loaded.
    """

    def __init__(  # noqa: PLR0913  the public keywords of README and examples, each independent
        self,
        robot: Robot,
        *,
        zmq_url: str | None = None,
        port: int | None = None,
        host: str = LOCAL_HOST,
        open: bool = False,
        visuals: bool = True,
        skeleton: bool | None = None,
        root: str = "kinframe",
        timeout: float = 5.0,
    ) -> None:
        meshcat = _deps.require("meshcat")
        self.robot = robot
        self.root = root.strip("/")
        self.server: MeshcatServer | None = None
        if zmq_url is None:
            self.server = MeshcatServer(port=port, host=host)
            zmq_url = self.server.zmq_url
        self._window: Any = None
        try:
            self._window = connect(zmq_url, timeout)
            #: The underlying ``meshcat.Visualizer`` (root ``/meshcat``), for anything else.
            self.meshcat = meshcat.Visualizer(window=self._window)
            self.meshcat[self.root].delete()  # start from a clean subtree
            self.q = robot.neutral()
            self.size = _robot_size(robot, self.q, visuals)
            self._style = DrawingStyle(
                visuals=visuals, skeleton=skeleton, bar_radius=0.008 * self.size
            )
            self.drawing = RobotDrawing(robot, self.meshcat, f"{self.root}/robot", self._style)
            self._collision = obstacles.CollisionView(robot, self.meshcat, self.root, self.drawing)
        except BaseException:
            self.close()
            raise
        self.visuals = visuals
        self.camera: CameraPose | None = None
        self._auto_camera = True  # re-frame when overlays are added, until set_camera()
        self._view = View()
        self._triads = FrameTriads(robot, self.meshcat, self.root)
        self._extents: dict[str, np.ndarray] = {}  # overlay path → points it covers [m]
        self.set_background(*overlays.BACKGROUND)
        # meshcat's 0.5 m world axes are out of scale for most robots: add_frames(["world"])
        # draws a triad sized to the robot instead.
        self.meshcat["/Axes"].set_property("visible", False)
        if not self.drawing.has_geometry:
            # Bars alone do not show orientation: add a triad at every link (body) frame.
            links = [f.name for f in robot.model.frames if f.type == pin.FrameType.BODY]
            self.add_frames(links)
        if open:
            self.open()

    # -- connection ----------------------------------------------------------------------------
    @property
    def url(self) -> str:
        """The viewer page, e.g. ``http://127.0.0.1:7000/static/``."""
        return str(self._window.web_url)

    @property
    def zmq_url(self) -> str:
        """The meshcat server's ZMQ address (pass it to another viewer to share the server)."""
        return str(self._window.zmq_url)

    def open(self) -> None:
        """Open the viewer page in the default web browser."""
        webbrowser.open(self.url, new=2)

    def close(self) -> None:
        """Disconnect; stop the server if this viewer started it (idempotent)."""
        if self._window is not None:
            self._window.close()
        if self.server is not None:
            self.server.stop()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Viewer({self.robot.name!r}, {self.url})"

    # -- the robot and the camera --------------------------------------------------------------
    def show(
        self, q: Sequence[float] | np.ndarray | None = None, *, frame_camera: bool | None = None
    ) -> Viewer:
        """Pose the robot (and its frame triads) at ``q`` [rad or m]; neutral when ``None``.

        The camera is framed on the first call (``frame_camera=None``), on every call with
        ``True``, never with ``False``: a loop of ``show`` calls does not make the view jump.
        """
        q = self.robot.neutral() if q is None else self.robot.check_q(q)
        self.q = q
        self.drawing.display(q)
        self._collision.place(q)
        self._collision.update(q)  # what collides at q is drawn red (check_collisions)
        self._triads.place(q)
        if frame_camera or (frame_camera is None and self.camera is None):
            self._frame()
        return self

    def frame_camera(
        self,
        *,
        aspect: float = 4 / 3,
        elevation_deg: float | None = None,
        azimuth_deg: float | None = None,
        fov_deg: float = DEFAULT_FOV_DEG,
    ) -> CameraPose:
        """Point the camera so that the robot at the shown ``q`` and the overlays fill the view.

        The outline is every frame origin, the corners of the geometry's bounding boxes
        (:func:`~kinframe.viz.camera.robot_points`), the triads, ghosts, targets, ellipsoids and
        point clouds; :func:`~kinframe.viz.camera.fit_camera` picks the view direction unless
        given. Later overlays re-frame the camera with the same options, until
        :meth:`set_camera` fixes it.

        Args:
            aspect: width / height of the browser window (or screenshot) to fit.
            elevation_deg, azimuth_deg: view direction [deg] (see :class:`~kinframe.viz.View`).
            fov_deg: vertical field of view [deg].
        """
        self._view = View(aspect, fov_deg, elevation_deg, azimuth_deg)
        self._auto_camera = True
        return self._frame()

    def _frame(self) -> CameraPose:
        outline = robot_points(self.robot, self.q, visuals=self.drawing.has_geometry)
        # The robot alone decides the planar view: overlays (triads' z axes) stick out of it.
        flat = self.robot.planar or is_flat(outline)
        points = [outline, *self._extents.values()]
        if self._triads:
            points.append(self._triads.points(self.q))
        pose = fit_camera(np.vstack(points), self._view, flat=flat)
        pose.apply(self.meshcat)
        self.camera = pose
        return pose

    def _reframe(self) -> None:
        """Frame the camera again after an overlay changed, unless it was fixed."""
        if self._auto_camera and self.camera is not None:
            self._frame()

    def set_camera(self, pose: CameraPose) -> None:
        """Fix the camera at ``pose`` (world frame [m]); overlays no longer re-frame it."""
        pose.apply(self.meshcat)
        self.camera = pose
        self._auto_camera = False

    def set_background(self, top: Sequence[float], bottom: Sequence[float]) -> None:
        """Background gradient colours (RGB in [0, 1]) from the top to the bottom of the page."""
        self.meshcat["/Background"].set_property("top_color", [float(c) for c in top[:3]])
        self.meshcat["/Background"].set_property("bottom_color", [float(c) for c in bottom[:3]])

    def set_visible(self, name: str, visible: bool) -> None:
        """Show or hide a part of the scene by its path under the root (``"robot"``, …)."""
        self.meshcat[f"{self.root}/{name.strip('/')}"].set_property("visible", bool(visible))

    # -- motion --------------------------------------------------------------------------------
    def animate(
        self,
        t: Any,
        Q: np.ndarray | None = None,
        *,
        fps: float = 30.0,
        play: bool = True,
        repetitions: int = 1,
    ) -> int:
        """Send a motion as a meshcat animation (play, pause and a time slider in the browser).

        Args:
            t: times [s], strictly increasing (N values); or an object with ``t`` and ``q``
                arrays (a trajectory), in which case ``Q`` is omitted.
            Q: N×nq configurations [rad or m].
            fps: keyframe rate meshcat uses to map frames to seconds (timing stays exact).
            play: start playing at once.
            repetitions: times to play it.

        Returns:
            The number of keyframes sent.
        """
        times, configs = overlays.motion(self.robot, t, Q)
        fps = overlays.positive(fps, "fps")
        animation = _deps.require("meshcat.animation").Animation(default_framerate=fps)
        for time_s, q in zip(times, configs, strict=True):
            # Fractional frames keep the times exact: meshcat divides keyframe times by fps.
            frame = animation.at_frame(self.meshcat, float((time_s - times[0]) * fps))
            moved = {**self.drawing.transforms(q), **self._collision.transforms(q)}
            for path, T in moved.items():
                frame[path].set_transform(T)
                if "/skeleton/" in path:  # bars stretch, and meshcat's transform keys drop scale
                    scale = np.linalg.norm(T[:3, :3], axis=0).tolist()
                    frame[path].set_property("scale", "vector3", scale)
            for path, T in self._triads.transforms(q).items():
                frame[path].set_transform(T)
        self.meshcat.set_animation(animation, play=play, repetitions=int(repetitions))
        self.show(configs[0])  # the static pose, seen before playing and if the clip is removed
        # Frame the whole motion, not only its first pose (a sample of 12 poses is enough).
        sample = np.unique(np.linspace(0, len(configs) - 1, 12).round().astype(int))
        self._set_extent("animation", self._outline([configs[k] for k in sample]))
        return len(configs)

    # -- read back -----------------------------------------------------------------------------
    def scene(self) -> SceneSnapshot:
        """What the server holds now (objects, transforms, properties, animated paths)."""
        return parse_scene(self._window.get_scene())

    def save_html(self, path: str | Path) -> Path:
        """Write the scene as one standalone HTML file (viewable offline)."""
        path = Path(path)
        path.write_text(self._window.get_scene(), encoding="utf-8")
        return path

    def screenshot(
        self,
        path: str | Path,
        *,
        width: int = 800,
        height: int = 600,
        grid: bool = False,
        timeout: float = 60.0,
    ) -> Path:
        """Save a PNG of the viewer page with headless Chromium (:func:`~kinframe.viz.screenshot`).

        Args:
            path: the PNG file to write.
            width, height: image size [px]; frame the camera for this aspect first
                (``frame_camera(aspect=width / height)``) if it is not 4:3.
            grid: keep meshcat's ground grid. Off by default: Chromium's software renderer
                drops every grid line that passes behind the camera, which leaves half a grid.
            timeout: wall-clock limit of the capture [s].
        """
        if not grid:
            self.meshcat["/Grid"].set_property("visible", False)
        try:
            ready = meshcat_ready(self.scene().commands)
            return screenshot(self.url, path, Capture(width, height, ready, timeout=timeout))
        finally:
            if not grid:
                self.meshcat["/Grid"].set_property("visible", True)

    @property
    def paths(self) -> dict[str, list[str]]:
        """Full scene paths of the robot's geometry and skeleton bars."""
        prefix = self.meshcat.path.lower()
        return {
            "geometry": [f"{prefix}/{p}" for p in self.drawing.geometry_paths],
            "skeleton": [f"{prefix}/{p}" for p in self.drawing.skeleton_paths],
        }


def _robot_size(robot: Robot, q: np.ndarray, visuals: bool) -> float:
    """The largest extent of the robot at ``q`` [m] (at least 5 cm), to size the overlays."""
    has_geometry = visuals and robot.visual_model.ngeoms > 0
    P = robot_points(robot, q, visuals=has_geometry)
    return max(float(np.max(P.max(axis=0) - P.min(axis=0))), 0.05)
