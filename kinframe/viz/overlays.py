"""What a viewer draws over the robot: frame triads, ellipsoids, point clouds, IK targets, ghosts.

:class:`Overlays` holds the drawing methods :class:`kinframe.viz.Viewer` has (``add_frames``,
``add_ellipsoid``, …). The module functions check what a caller passes (axes and lengths, an N×3
array, a Target-like object, times and configurations) and turn it into the arrays the scene
needs, or raise a :class:`~kinframe.exceptions.KinframeError` that says what was wrong; they do
not talk to meshcat. A target is read through ``position`` and ``rotation`` only.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from kinframe.exceptions import ConfigurationError, KinframeError
from kinframe.robot import Robot
from kinframe.viz import shapes
from kinframe.viz.camera import robot_points
from kinframe.viz.drawing import DrawingStyle, RobotDrawing
from kinframe.viz.triads import FrameTriads, draw_axes

__all__ = [
    "BACKGROUND",
    "GHOST_RGB",
    "POINT_RGB",
    "TARGET_RGB",
    "VELOCITY_RGB",
    "Overlays",
    "box_corners",
    "ellipsoid_transform",
    "has_rotation",
    "motion",
    "point",
    "point_cloud",
    "positive",
    "target_pose",
]

GHOST_RGB = (0.2, 0.55, 1.0)
VELOCITY_RGB = (0.1, 0.7, 0.3)
TARGET_RGB = (0.95, 0.2, 0.6)
POINT_RGB = (0.15, 0.35, 0.8)
BACKGROUND = ((0.98, 0.98, 0.99), (0.78, 0.8, 0.84))  # top, bottom (light grey gradient)

_BOX = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)


def positive(value: float, what: str) -> float:
    """``value`` as a float; raises unless it is a finite positive number."""
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise KinframeError(f"{what} must be a positive number, got {value}")
    return value


def point(center: Sequence[float] | np.ndarray, what: str = "a centre") -> np.ndarray:
    """A world point [m] from 3 coordinates (2 for the x–y plane)."""
    p = np.asarray(center, dtype=float).reshape(-1)
    if p.shape == (2,):
        p = np.append(p, 0.0)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise KinframeError(f"{what} is 3 finite coordinates [m], got {center!r}")
    return p


def ellipsoid_transform(
    axes: np.ndarray, lengths: Sequence[float] | np.ndarray, scale: float
) -> np.ndarray:
    """The 4×4 transform that stretches a unit sphere into the ellipsoid (centre at 0).

    Semi-axes ``scale * lengths[i]`` along the orthonormal columns ``axes[:, i]`` (3×3, or 2×2
    for a planar task in the world x–y plane, drawn as a thin disc).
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
        raise KinframeError("ellipsoid axes must be orthonormal columns (e.g. the U of J = U Σ Vᵀ)")
    scale = positive(scale, "ellipsoid scale")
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
    return T


def box_corners(T: np.ndarray) -> np.ndarray:
    """The 8 corners of the cube [−1, 1]³ moved by the 4×4 transform ``T`` (world [m])."""
    return _BOX @ T[:3, :3].T + T[:3, 3]


def point_cloud(
    points: np.ndarray, colors: np.ndarray | Sequence[float] | None
) -> tuple[np.ndarray, np.ndarray]:
    """N×3 positions [m] (N×2 lie in the x–y plane) and N×3 RGB in [0, 1] (one RGB for all)."""
    P = np.atleast_2d(np.asarray(points, dtype=float))
    if P.ndim != 2 or P.shape[1] not in (2, 3) or P.shape[0] == 0:
        raise KinframeError(f"points must be an N×3 (or N×2) array, got shape {P.shape}")
    if P.shape[1] == 2:
        P = np.column_stack((P, np.zeros(len(P))))
    if not np.all(np.isfinite(P)):
        raise KinframeError("points must be finite numbers")
    C = np.asarray(POINT_RGB if colors is None else colors, dtype=float)
    if C.shape == (3,):
        C = np.tile(C, (len(P), 1))
    if C.shape != (len(P), 3):
        raise KinframeError(
            f"colors must be one RGB triple or N×3 (N = {len(P)}), got shape {C.shape}"
        )
    return P, np.clip(C, 0.0, 1.0)


def has_rotation(target: Any) -> bool:
    """True when ``target`` (as for :func:`target_pose`) sets an orientation."""
    if hasattr(target, "position"):
        return getattr(target, "rotation", None) is not None
    return np.asarray(target).shape == (4, 4)


def target_pose(target: Any) -> np.ndarray:
    """A 4×4 world pose from a Target-like object (``position``, optional ``rotation``), a 4×4
    matrix or a 2/3-vector [m]; identity rotation for a position-only target."""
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


def motion(robot: Robot, t: Any, Q: np.ndarray | None) -> tuple[np.ndarray, list[np.ndarray]]:
    """Times [s] (strictly increasing) and the configurations of a motion, checked.

    ``t`` and ``Q`` are N times and N×nq configurations, or ``t`` is an object with ``t`` and
    ``q`` arrays (a trajectory) and ``Q`` is ``None``.
    """
    if Q is None:
        if not (hasattr(t, "t") and hasattr(t, "q")):
            raise KinframeError(
                "animate() needs times and configurations: animate(t, Q), or an object "
                "with .t and .q arrays"
            )
        t, Q = t.t, t.q
    times = np.asarray(t, dtype=float).reshape(-1)
    configs = [robot.check_q(q) for q in np.atleast_2d(np.asarray(Q, dtype=float))]
    if len(configs) != len(times) or len(times) == 0:
        raise ConfigurationError(
            f"animate(): {len(times)} times but {len(configs)} configurations",
            expected=len(times),
            got=len(configs),
        )
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
        raise KinframeError("animation times must be finite and strictly increasing [s]")
    return times, configs


class Overlays:
    """The overlays of :class:`~kinframe.viz.Viewer`: frame triads, ellipsoids, point clouds,
    IK targets and ghost robots (the methods ``Viewer`` has from this class).

    Each overlay lives under ``<root>/<kind>/<name>`` and records the points it covers, so the
    camera keeps it in view (:meth:`_set_extent`).
    """

    if TYPE_CHECKING:  # provided by Viewer
        robot: Robot
        meshcat: Any
        root: str
        size: float
        q: np.ndarray
        visuals: bool
        drawing: RobotDrawing
        _style: DrawingStyle
        _triads: FrameTriads
        _extents: dict[str, np.ndarray]

        def _reframe(self) -> None: ...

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
        names = self._triads.names(frames)
        length = 0.15 * self.size if length is None else positive(length, "triad length")
        self._triads.add(names, length)
        self._triads.place(self.q)
        self._reframe()
        return names

    def add_ellipsoid(  # noqa: PLR0913  the public keywords of README and examples, each independent
        self,
        axes: np.ndarray,
        lengths: Sequence[float] | np.ndarray,
        *,
        frame: str | None = None,
        center: Sequence[float] | np.ndarray | None = None,
        scale: float = 1.0,
        rgb: Sequence[float] = VELOCITY_RGB,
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
        T = ellipsoid_transform(axes, lengths, scale)
        if center is None:
            T[:3, 3] = self.robot.position(self.q, frame)
        else:
            T[:3, 3] = point(center)
        node = self.meshcat[f"{self.root}/ellipsoids/{name}"]
        node.set_object(shapes.ellipsoid(rgb, opacity))
        node.set_transform(T)
        self._set_extent(f"ellipsoids/{name}", box_corners(T))
        return T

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
        P, C = point_cloud(points, colors)
        size = 0.01 * self.size if size is None else positive(size, "point size")
        self.meshcat[f"{self.root}/points/{name}"].set_object(shapes.point_cloud(P, C, size))
        self._set_extent(f"points/{name}", np.vstack([P.min(axis=0), P.max(axis=0)]))
        return len(P)

    def add_target(
        self,
        target: Any,
        *,
        radius: float | None = None,
        rgb: Sequence[float] = TARGET_RGB,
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
        T = target_pose(target)
        radius = 0.03 * self.size if radius is None else positive(radius, "target radius")
        base = f"{self.root}/targets/{name}"
        self.meshcat[base].delete()
        self.meshcat[base].set_transform(T)
        self.meshcat[f"{base}/marker"].set_object(shapes.sphere(radius, rgb, 0.8))
        extent = radius  # how far the marker reaches from the target's position [m]
        if has_rotation(target):
            extent = 4 * radius
            draw_axes(self.meshcat, base, extent, radius / 5)
        self._set_extent(f"targets/{name}", T[:3, 3] + extent * np.vstack([-np.eye(3), np.eye(3)]))
        return T

    def add_ghosts(
        self,
        configurations: Iterable[Any],
        *,
        rgb: Sequence[float] = GHOST_RGB,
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
        style = DrawingStyle(
            self.visuals,
            skeleton=bool(self.drawing.links),
            rgba=(*rgb[:3], opacity),
            bar_radius=self._style.bar_radius,
            moving_only=True,  # the base is the robot's own: a ghost base would only hide it
            inflate=1.01,  # a hair larger: no flicker where ghost and robot coincide
        )
        base = f"{self.root}/ghosts/{name}"
        self.meshcat[base].delete()
        for k, q in enumerate(qs):
            RobotDrawing(self.robot, self.meshcat, f"{base}/{k}", style).display(q)
        self._extents.pop(f"ghosts/{name}", None)
        if qs:
            self._set_extent(f"ghosts/{name}", self._outline(qs))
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
            self._triads.forget(name.partition("/")[2])

    def _outline(self, qs: Sequence[np.ndarray]) -> np.ndarray:
        """Points that outline the robot at each of ``qs`` (world frame [m])."""
        visuals = self.drawing.has_geometry
        return np.vstack([robot_points(self.robot, q, visuals=visuals) for q in qs])

    def _set_extent(self, key: str, points: np.ndarray) -> None:
        self._extents[key] = np.asarray(points, dtype=float).reshape(-1, 3)
        self._reframe()
