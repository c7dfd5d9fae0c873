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
``frames/<frame>/{x,y,z}``, ``ellipsoids/<name>``, ``points/<name>``, ``targets/<name>`` and
``ghosts/<name>/<k>/...``. Two viewers with different roots can share one server.
"""

from __future__ import annotations

import webbrowser
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from kinframe.exceptions import ConfigurationError, KinframeError
from kinframe.robot import Robot
from kinframe.viz import _deps, shapes
from kinframe.viz.camera import (
    DEFAULT_FOV_DEG,
    CameraPose,
    fit_camera,
    is_flat,
    robot_points,
)
from kinframe.viz.connection import connect
from kinframe.viz.drawing import RobotDrawing
from kinframe.viz.scene import SceneSnapshot, parse_scene
from kinframe.viz.server import MeshcatServer

__all__ = ["WORLD", "Viewer"]

#: Frame name accepted by :meth:`Viewer.add_frames` for the world origin.
WORLD = "world"

_GHOST_RGB = (0.2, 0.55, 1.0)
_VELOCITY_RGB = (0.1, 0.7, 0.3)
_TARGET_RGB = (0.95, 0.2, 0.6)
_POINT_RGB = (0.15, 0.35, 0.8)
_BACKGROUND = ((0.98, 0.98, 0.99), (0.78, 0.8, 0.84))  # top, bottom (light grey gradient)


class Viewer:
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

    def __init__(
        self,
        robot: Robot,
        *,
        zmq_url: str | None = None,
        port: int | None = None,
        host: str = "127.0.0.1",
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
        self._window = None
        try:
            self._window = connect(zmq_url, timeout)
            #: The underlying ``meshcat.Visualizer`` (root ``/meshcat``), for anything else.
            self.meshcat = meshcat.Visualizer(window=self._window)
            self.meshcat[self.root].delete()  # start from a clean subtree
            q0 = robot.neutral()
            self.size = _robot_size(robot, q0, visuals)
            self.drawing = RobotDrawing(
                robot,
                self.meshcat,
                f"{self.root}/robot",
                visuals=visuals,
                skeleton=skeleton,
                bar_radius=0.008 * self.size,
            )
        except BaseException:
            self.close()
            raise
        self.visuals = visuals
        self.q = q0
        self.camera: CameraPose | None = None
        self._auto_camera = True  # re-frame when overlays are added, until set_camera()
        self._framing: dict[str, float | None] = {}
        # Shown triads: name → axis length [m]; the world triad is the frame "world" unless the
        # model has a frame of that name.
        self._frames: dict[str, float] = {}
        self._extents: dict[str, np.ndarray] = {}  # overlay path → points it covers [m]
        self.set_background(*_BACKGROUND)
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
        return self._window.web_url

    @property
    def zmq_url(self) -> str:
        """The meshcat server's ZMQ address (pass it to another viewer to share the server)."""
        return self._window.zmq_url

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

    # -- the robot -----------------------------------------------------------------------------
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
        if self._frames:
            self._place_frames(q)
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
            elevation_deg, azimuth_deg: view direction [deg] (see ``fit_camera``).
            fov_deg: vertical field of view [deg].
        """
        self._framing = {
            "aspect": aspect,
            "elevation_deg": elevation_deg,
            "azimuth_deg": azimuth_deg,
            "fov_deg": fov_deg,
        }
        self._auto_camera = True
        return self._frame()

    def _frame(self) -> CameraPose:
        outline = robot_points(self.robot, self.q, visuals=self.drawing.has_geometry)
        # The robot alone decides the planar view: overlays (triads' z axes) stick out of it.
        flat = self.robot.planar or is_flat(outline)
        points = [outline, *self._extents.values()]
        if self._frames:
            points.append(self._triad_points(self.q))
        pose = fit_camera(np.vstack(points), flat=flat, **self._framing)
        pose.apply(self.meshcat)
        self.camera = pose
        return pose

    def _reframe(self) -> None:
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

    # -- overlays ------------------------------------------------------------------------------
    def add_frames(
        self, frames: Iterable[str] | str = "all", *, length: float | None = None
    ) -> list[str]:
        """Draw x/y/z triads (red, green, blue) at frames, posed with the robot.

        Args:
            frames: frame names, ``"world"`` for the world origin, or ``"all"`` for every frame
                of the model (the chapter's world, base, wrist and tool frames of Figure 3.5 are
                ``["world", "base_link", <wrist>, "tool"]``).
            length: axis length [m]; default 15 % of the robot's size.

        Returns:
            The names drawn.

        Raises:
            FrameNotFoundError: a name is not a frame of the robot (the message lists them).
        """
        if isinstance(frames, str):
            names = self.robot.frame_names if frames == "all" else [frames]
        else:
            names = list(frames)
        for name in names:
            if not self._is_world(name):
                self.robot.frame_id(name)  # FrameNotFoundError with close matches
        length = 0.15 * self.size if length is None else _positive(length, "triad length")
        radius = length / 30
        for name in names:
            for axis, rgb in zip("xyz", shapes.AXIS_COLORS, strict=True):
                node = self.meshcat[self._frame_path(name, axis)]
                node.set_object(shapes.bar(radius, rgb))
                end = np.zeros(3)
                end["xyz".index(axis)] = length
                node.set_transform(shapes.segment_transform(np.zeros(3), end))
        self._frames.update(dict.fromkeys(names, length))
        self._place_frames(self.q)
        self._reframe()
        return list(names)

    def _is_world(self, name: str) -> bool:
        return name == WORLD and WORLD not in self.robot.frame_names

    def _frame_path(self, name: str, axis: str | None = None) -> str:
        path = f"{self.root}/frames/{name.replace('/', '_')}"
        return path if axis is None else f"{path}/{axis}"

    def _frame_transforms(self, q: np.ndarray) -> dict[str, np.ndarray]:
        placements = self.robot.frame_placements(q) if self._frames else {}
        return {
            self._frame_path(name): np.eye(4) if self._is_world(name) else placements[name].copy()
            for name in self._frames
        }

    def _triad_points(self, q: np.ndarray) -> np.ndarray:
        """Origins and axis tips of the shown triads at ``q`` (world frame [m])."""
        tips = np.vstack([np.zeros(3), np.eye(3)])
        transforms = self._frame_transforms(q).values()
        return np.vstack(
            [
                (length * tips) @ T[:3, :3].T + T[:3, 3]
                for length, T in zip(self._frames.values(), transforms, strict=True)
            ]
        )

    def _place_frames(self, q: np.ndarray) -> None:
        for path, T in self._frame_transforms(q).items():
            self.meshcat[path].set_transform(T)

    def add_ellipsoid(
        self,
        axes: np.ndarray,
        lengths: Sequence[float] | np.ndarray,
        *,
        frame: str | None = None,
        center: Sequence[float] | np.ndarray | None = None,
        scale: float = 1.0,
        rgb: Sequence[float] = _VELOCITY_RGB,
        opacity: float = 0.4,
        name: str = "ellipsoid",
    ) -> np.ndarray:
        """Draw a velocity or force ellipsoid (Section 3.6.1) at a frame or a point.

        The ellipsoid has semi-axes ``scale * lengths[i]`` along the unit directions
        ``axes[:, i]``. With J = U Σ Vᵀ, the velocity ellipsoid {J θ̇ : ‖θ̇‖ ≤ 1} has the
        columns of U as axes and the singular values σᵢ (the square roots of the eigenvalues of
        J Jᵀ) as lengths; the force ellipsoid {f : ‖Jᵀ f‖ ≤ 1} has the same axes and lengths
        1/σᵢ.

        Args:
            axes: 3×3 (or 2×2 for a planar task, in the world x–y plane) matrix whose columns
                are orthonormal principal directions, world frame.
            lengths: 3 (or 2) non-negative semi-axis lengths [m per unit].
            frame: frame whose origin at the shown configuration is the centre (default: the
                robot's end-effector frame) — ignored when ``center`` is given.
            center: centre in the world frame [m] (3 values, or 2 for the x–y plane).
            scale: factor on the lengths [m per unit] to size the drawing.
            rgb, opacity: colour in [0, 1] and opacity.
            name: overlay name; drawing again with the same name replaces it.

        Returns:
            The 4×4 node transform sent (rotation × diag(scaled lengths), centre).
        """
        axes = np.atleast_2d(np.asarray(axes, dtype=float))
        lengths = np.asarray(lengths, dtype=float).reshape(-1)
        n = axes.shape[0]
        if axes.shape not in ((2, 2), (3, 3)) or lengths.shape != (n,):
            raise KinframeError(
                f"an ellipsoid needs a 3×3 (or planar 2×2) axes matrix and as many lengths; got "
                f"axes {axes.shape} and {lengths.shape[0]} lengths"
            )
        if not (np.all(np.isfinite(axes)) and np.all(np.isfinite(lengths))):
            raise KinframeError("ellipsoid axes and lengths must be finite numbers")
        if np.any(lengths < 0):
            raise KinframeError(f"ellipsoid lengths must be ≥ 0, got {lengths.tolist()}")
        if not np.allclose(axes.T @ axes, np.eye(n), atol=1e-6):
            raise KinframeError(
                "ellipsoid axes must be orthonormal columns (e.g. the U of J = U Σ Vᵀ)"
            )
        scale = _positive(scale, "ellipsoid scale")
        R = np.eye(3)
        R[:n, :n] = axes
        if np.linalg.det(R) < 0:  # a reflection draws the same ellipsoid: keep a rotation
            R[:, n - 1] *= -1
        radii = np.zeros(3)
        radii[:n] = scale * lengths
        if n == 2:
            # The planar ellipse, drawn as a thin disc in the x–y plane.
            radii[2] = 0.02 * max(float(radii[:2].max()), 1e-6)
        # three.js cannot decompose a zero scale: keep a hair of thickness (singular J).
        radii = np.maximum(radii, 1e-6 * max(float(radii.max()), 1e-3))
        T = np.eye(4)
        T[:3, :3] = R * radii
        T[:3, 3] = self._point(center, frame)
        node = self.meshcat[f"{self.root}/ellipsoids/{name}"]
        node.set_object(shapes.ellipsoid(rgb, opacity))
        node.set_transform(T)
        box = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
        self._set_extent(f"ellipsoids/{name}", box @ T[:3, :3].T + T[:3, 3])
        return T

    def _point(self, center, frame: str | None) -> np.ndarray:
        if center is None:
            return self.robot.position(self.q, frame)
        p = np.asarray(center, dtype=float).reshape(-1)
        if p.shape == (2,):
            p = np.append(p, 0.0)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise KinframeError(f"a centre is 3 finite coordinates [m], got {center!r}")
        return p

    def add_point_cloud(
        self,
        points: np.ndarray,
        colors: np.ndarray | Sequence[float] | None = None,
        *,
        size: float | None = None,
        name: str = "workspace",
    ) -> int:
        """Draw points (e.g. a sampled workspace) in the world frame.

        Args:
            points: N×3 positions [m] (N×2 for the x–y plane).
            colors: N×3 RGB in [0, 1] per point, or one RGB for all (default blue).
            size: side of each point's square [m]; default 1 % of the robot's size.
            name: overlay name; drawing again with the same name replaces it.

        Returns:
            The number of points drawn.
        """
        P = np.atleast_2d(np.asarray(points, dtype=float))
        if P.ndim != 2 or P.shape[1] not in (2, 3) or P.shape[0] == 0:
            raise KinframeError(f"points must be an N×3 (or N×2) array, got shape {P.shape}")
        if P.shape[1] == 2:
            P = np.column_stack((P, np.zeros(len(P))))
        if not np.all(np.isfinite(P)):
            raise KinframeError("points must be finite numbers")
        C = np.asarray(_POINT_RGB if colors is None else colors, dtype=float)
        if C.shape == (3,):
            C = np.tile(C, (len(P), 1))
        if C.shape != (len(P), 3):
            raise KinframeError(
                f"colors must be one RGB triple or N×3 (N = {len(P)}), got shape {C.shape}"
            )
        size = 0.01 * self.size if size is None else _positive(size, "point size")
        self.meshcat[f"{self.root}/points/{name}"].set_object(
            shapes.point_cloud(P, np.clip(C, 0.0, 1.0), size)
        )
        self._set_extent(f"points/{name}", np.vstack([P.min(axis=0), P.max(axis=0)]))
        return len(P)

    def add_target(
        self,
        target: Any,
        *,
        radius: float | None = None,
        rgb: Sequence[float] = _TARGET_RGB,
        name: str = "target",
    ) -> np.ndarray:
        """Mark an IK target: a sphere at its position, plus a triad when it has an orientation.

        Args:
            target: an object with ``position`` (and optionally ``rotation``), such as
                :class:`kinframe.ik.Target`; a 4×4 world pose; or a 3-vector (2 for the plane)
                [m].
            radius: sphere radius [m]; default 3 % of the robot's size.
            name: overlay name.

        Returns:
            The 4×4 world pose drawn (identity rotation for a position-only target).
        """
        T = _target_pose(target)
        radius = 0.03 * self.size if radius is None else _positive(radius, "target radius")
        base = f"{self.root}/targets/{name}"
        self.meshcat[base].delete()
        self.meshcat[base].set_transform(T)
        self.meshcat[f"{base}/marker"].set_object(shapes.sphere(radius, rgb, 0.8))
        if _has_rotation(target):
            for axis, axis_rgb in zip("xyz", shapes.AXIS_COLORS, strict=True):
                end = np.zeros(3)
                end["xyz".index(axis)] = 4 * radius
                node = self.meshcat[f"{base}/{axis}"]
                node.set_object(shapes.bar(radius / 5, axis_rgb))
                node.set_transform(shapes.segment_transform(np.zeros(3), end))
        reach = 4 * radius if _has_rotation(target) else radius
        self._set_extent(f"targets/{name}", T[:3, 3] + reach * np.vstack([-np.eye(3), np.eye(3)]))
        return T

    def add_ghosts(
        self,
        configurations: Iterable[Any],
        *,
        rgb: Sequence[float] = _GHOST_RGB,
        opacity: float = 0.35,
        name: str = "ghosts",
    ) -> int:
        """Draw semi-transparent copies of the robot, one per configuration (IK branches).

        Args:
            configurations: joint vectors, or objects with a ``q`` array.
            rgb, opacity: colour in [0, 1] and opacity of the copies.
            name: overlay name; drawing again with the same name replaces the copies.

        Returns:
            The number of copies drawn.
        """
        qs = [self.robot.check_q(getattr(c, "q", c)) for c in configurations]
        if not 0.0 < opacity <= 1.0:
            raise KinframeError(f"opacity must be in (0, 1], got {opacity}")
        base = f"{self.root}/ghosts/{name}"
        self.meshcat[base].delete()
        rgba = (*map(float, rgb[:3]), float(opacity))
        for k, q in enumerate(qs):
            RobotDrawing(
                self.robot,
                self.meshcat,
                f"{base}/{k}",
                visuals=self.visuals,
                skeleton=bool(self.drawing.links),
                rgba=rgba,
                bar_radius=0.008 * self.size,
                moving_only=True,  # the base is the robot's own: a ghost base would only hide it
                inflate=1.01,  # a hair larger: no flicker where ghost and robot coincide
            ).display(q)
        self._extents.pop(f"ghosts/{name}", None)
        if qs:
            visuals = self.drawing.has_geometry
            points = [robot_points(self.robot, q, visuals=visuals) for q in qs]
            self._set_extent(f"ghosts/{name}", np.vstack(points))
        return len(qs)

    def show_ik(self, target: Any, solutions: Any, *, name: str = "ik") -> int:
        """Draw an IK query: the target marker and every solution as a ghost robot.

        Args:
            target: as for :meth:`add_target`.
            solutions: an object with ``solutions`` (such as :class:`kinframe.ik.IKResult`) or
                a sequence of joint vectors.
            name: overlay name of the target and the ghosts.

        Returns:
            The number of solutions drawn.
        """
        self.add_target(target, name=name)
        qs = getattr(solutions, "solutions", solutions)
        return self.add_ghosts(list(qs), name=name)

    def remove(self, name: str) -> None:
        """Delete a part of the scene by its path under the root (``"ellipsoids/ellipsoid"``)."""
        name = name.strip("/")
        self.meshcat[f"{self.root}/{name}"].delete()
        for key in [k for k in self._extents if k == name or k.startswith(name + "/")]:
            del self._extents[key]
        if name == "frames" or name.startswith("frames/"):
            frame = name.partition("/")[2]
            self._frames = {k: v for k, v in self._frames.items() if frame and k != frame}

    def _set_extent(self, key: str, points: np.ndarray) -> None:
        self._extents[key] = np.asarray(points, dtype=float).reshape(-1, 3)
        self._reframe()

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
        if Q is None:
            if not (hasattr(t, "t") and hasattr(t, "q")):
                raise KinframeError(
                    "animate() needs times and configurations: animate(t, Q), or an object "
                    "with .t and .q arrays"
                )
            t, Q = t.t, t.q
        times = np.asarray(t, dtype=float).reshape(-1)
        configs = [self.robot.check_q(q) for q in np.atleast_2d(np.asarray(Q, dtype=float))]
        if len(configs) != len(times) or len(times) == 0:
            raise ConfigurationError(
                f"animate(): {len(times)} times but {len(configs)} configurations",
                expected=len(times),
                got=len(configs),
            )
        if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
            raise KinframeError("animation times must be finite and strictly increasing [s]")
        fps = _positive(fps, "fps")
        animation_mod = _deps.require("meshcat.animation")
        animation = animation_mod.Animation(default_framerate=fps)
        for time_s, q in zip(times, configs, strict=True):
            # Fractional frames keep the times exact: meshcat divides keyframe times by fps.
            frame = animation.at_frame(self.meshcat, float((time_s - times[0]) * fps))
            for path, T in self.drawing.transforms(q).items():
                frame[path].set_transform(T)
                if "/skeleton/" in path:  # bars stretch, and meshcat's transform keys drop scale
                    scale = np.linalg.norm(T[:3, :3], axis=0).tolist()
                    frame[path].set_property("scale", "vector3", scale)
            for path, T in self._frame_transforms(q).items():
                frame[path].set_transform(T)
        self.meshcat.set_animation(animation, play=play, repetitions=int(repetitions))
        self.show(configs[0])  # the static pose, seen before playing and if the clip is removed
        # Frame the whole motion, not only its first pose (a sample of 12 poses is enough).
        visuals = self.drawing.has_geometry
        sample = np.unique(np.linspace(0, len(configs) - 1, 12).round().astype(int))
        points = [robot_points(self.robot, configs[k], visuals=visuals) for k in sample]
        self._set_extent("animation", np.vstack(points))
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
        **kwargs: Any,
    ) -> Path:
        """Save a PNG of the viewer page with headless Chromium (:func:`~kinframe.viz.screenshot`).

        Args:
            path: the PNG file to write.
            width, height: image size [px]; frame the camera for this aspect first
                (``frame_camera(aspect=width / height)``) if it is not 4:3.
            grid: keep meshcat's ground grid. Off by default: Chromium's software renderer
                drops every grid line that passes behind the camera, which leaves half a grid.
            **kwargs: passed on to :func:`kinframe.viz.capture.screenshot`.
        """
        from kinframe.viz.capture import meshcat_ready, screenshot

        if not grid:
            self.meshcat["/Grid"].set_property("visible", False)
        try:
            ready = meshcat_ready(self.scene().commands)
            return screenshot(self.url, path, width=width, height=height, ready=ready, **kwargs)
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


def _positive(value: float, what: str) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise KinframeError(f"{what} must be a positive number, got {value}")
    return value


def _has_rotation(target: Any) -> bool:
    if hasattr(target, "position"):
        return getattr(target, "rotation", None) is not None
    return np.asarray(target).shape == (4, 4)


def _target_pose(target: Any) -> np.ndarray:
    """A 4×4 world pose from a Target-like object, a 4×4 matrix or a 2/3-vector."""
    T = np.eye(4)
    if hasattr(target, "position"):
        p = np.asarray(target.position, dtype=float).reshape(-1)
        R = getattr(target, "rotation", None)
        if R is not None:
            T[:3, :3] = np.asarray(R, dtype=float)
    else:
        arr = np.asarray(target, dtype=float)
        if arr.shape == (4, 4):
            return arr.copy()
        p = arr.reshape(-1)
    if p.shape == (2,):
        p = np.append(p, 0.0)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise KinframeError(
            f"a target is a position (3 values [m], 2 in the plane), a 4×4 pose or an object "
            f"with .position; got {target!r}"
        )
    T[:3, 3] = p
    return T
