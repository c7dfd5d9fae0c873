"""Frame the camera on a robot: its extent at ``q`` and a perspective view that fits it.

meshcat's default camera is a three.js perspective camera with a 75° vertical field of view;
:meth:`CameraPose.apply` narrows it (45° by default: less distortion of the parts closest to the
camera) and places it. The camera lives under ``/Cameras/default/rotated`` (a node turned +90°
about x: three.js is y-up, meshcat's world is z-up). Its orbit controls always look at, and turn
around, the origin of the page's scene, and meshcat 0.3.2 has no command to move that point.
:meth:`CameraPose.apply` therefore shifts what is shown instead: ``/meshcat`` (every object sent
from Python), ``/Grid`` and ``/Axes`` move by −target, so that the target sits at the scene
origin, and the camera goes to position − target. Dragging in the browser then turns the view
around the robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from kinframe.exceptions import KinframeError
from kinframe.robot import Robot

__all__ = ["DEFAULT_FOV_DEG", "CameraPose", "View", "fit_camera", "is_flat", "robot_points"]

#: Vertical field of view kinframe gives meshcat's camera [deg] (meshcat's own is 75°).
DEFAULT_FOV_DEG = 45.0

_UP = np.array([0.0, 0.0, 1.0])
_CUBE = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=float)


@dataclass(frozen=True)
class CameraPose:
    """A perspective camera looking from ``position`` at ``target`` with world +z up.

    Attributes:
        target: the point the camera looks at and orbits around, world frame [m].
        position: the camera centre, world frame [m].
        fov_deg: vertical field of view [deg].
        aspect: width / height of the image the view was fitted for.
    """

    target: np.ndarray
    position: np.ndarray
    fov_deg: float = DEFAULT_FOV_DEG
    aspect: float = 4 / 3

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit vectors (right, up, forward) of the camera in the world frame."""
        forward = self.target - self.position
        forward = forward / np.linalg.norm(forward)
        right = np.cross(forward, _UP)
        if np.linalg.norm(right) < 1e-9:  # looking straight down: any horizontal right works
            right = np.array([1.0, 0.0, 0.0])
        right /= np.linalg.norm(right)
        return right, np.cross(right, forward), forward

    def project(self, points: np.ndarray, width: int, height: int) -> np.ndarray:
        """Pixel coordinates (column, row; row 0 at the top) of world points, shape (N, 2).

        Points behind the camera get NaN.
        """
        points = np.atleast_2d(np.asarray(points, dtype=float))
        right, up, forward = self.basis()
        rel = points - self.position
        depth = rel @ forward
        tan_v = math.tan(math.radians(self.fov_deg) / 2)
        with np.errstate(divide="ignore", invalid="ignore"):
            ndc_x = (rel @ right) / (depth * tan_v * width / height)
            ndc_y = (rel @ up) / (depth * tan_v)
        pixels = np.column_stack(((ndc_x + 1) * width / 2, (1 - ndc_y) * height / 2))
        pixels[depth <= 0] = np.nan
        return pixels

    def apply(self, meshcat_visualizer: Any) -> None:
        """Show the scene from this pose in meshcat (see the module notes on the shift)."""
        shift = np.eye(4)
        shift[:3, 3] = -self.target
        meshcat_visualizer["/meshcat"].set_transform(shift)
        for decoration in ("/Grid", "/Axes"):
            meshcat_visualizer[decoration].set_transform(shift)
        meshcat_visualizer["/Cameras/default"].set_transform(np.eye(4))
        dx, dy, dz = (self.position - self.target).tolist()
        # The camera's parent is rotated +90° about x: world (x, y, z) is (x, z, −y) there.
        camera = meshcat_visualizer["/Cameras/default/rotated/<object>"]
        camera.set_property("position", [dx, dz, -dy])
        camera.set_property("fov", float(self.fov_deg))


def robot_points(robot: Robot, q: np.ndarray, *, visuals: bool = True) -> np.ndarray:
    """Points that outline the robot at ``q`` in the world frame [m], shape (N, 3).

    Every frame origin, plus the eight corners of each visual geometry's bounding box (the
    shape's local box from coal, scaled by the mesh scale and placed at its pose at ``q``).
    """
    q = robot.check_q(q)
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    points = [np.array([f.translation for f in data.oMf])]
    if visuals:
        vmodel = robot.visual_model
        if vmodel.ngeoms:
            vdata = vmodel.createData()
            pin.updateGeometryPlacements(model, data, vmodel, vdata)
            for gid, geom in enumerate(vmodel.geometryObjects):
                corners = _local_box(geom)
                if corners is None:
                    continue
                M = vdata.oMg[gid]
                points.append(corners @ M.rotation.T + M.translation)
    return np.vstack(points)


def _local_box(geom: pin.GeometryObject) -> np.ndarray | None:
    shape = geom.geometry
    if shape is None or not hasattr(shape, "computeLocalAABB"):
        return None
    shape.computeLocalAABB()
    box = shape.aabb_local
    lo = np.asarray(box.min_) * geom.meshScale
    hi = np.asarray(box.max_) * geom.meshScale
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return None  # unbounded shapes (planes, half-spaces) say nothing about the robot
    return lo + _CUBE * (hi - lo)


@dataclass(frozen=True)
class View:
    """How :func:`fit_camera` looks at the points it frames (validated on construction).

    Attributes:
        aspect: width / height of the image (browser window or screenshot) to fit.
        fov_deg: vertical field of view [deg], in (0, 180).
        elevation_deg: view elevation above the horizontal [deg]; ``None``: 55° for a flat
            (planar) point set, 25° otherwise.
        azimuth_deg: view azimuth about world z, from +x [deg] (−90° looks from −y towards +y,
            so world x points right); ``None``: −90° for a flat point set, else across the
            points' largest horizontal spread.
        margin: distance factor (>1 leaves a border around the points).

    Raises:
        KinframeError: a value out of its range, or not a finite number.
    """

    aspect: float = 4 / 3
    fov_deg: float = DEFAULT_FOV_DEG
    elevation_deg: float | None = None
    azimuth_deg: float | None = None
    margin: float = 1.08

    def __post_init__(self) -> None:
        for name in ("aspect", "margin"):
            if _number(self, name) <= 0:
                raise KinframeError(f"camera {name} must be positive, got {getattr(self, name)}")
        if not 0 < _number(self, "fov_deg") < 180:
            raise KinframeError(f"camera fov_deg must be in (0, 180) degrees, got {self.fov_deg}")
        for name in ("elevation_deg", "azimuth_deg"):
            if getattr(self, name) is not None:
                _number(self, name)


def _number(view: View, name: str) -> float:
    """``view.<name>`` as a float, stored back; raises unless it is a finite number."""
    try:
        value = float(getattr(view, name))
    except (TypeError, ValueError):
        value = math.nan
    if not math.isfinite(value):
        raise KinframeError(f"camera {name} must be a finite number, got {getattr(view, name)!r}")
    object.__setattr__(view, name, value)
    return value


def fit_camera(
    points: np.ndarray, view: View | None = None, *, flat: bool | None = None
) -> CameraPose:
    """The camera pose that shows every point, as large as possible, from a 3/4 view.

    The view direction is ``view.azimuth_deg`` and ``view.elevation_deg`` (see :class:`View`).
    By default flat point sets (planar robots) are seen from −y at 55° above, as in the
    chapter's figures (x right, y up the page). Others are seen from 25° above, from the side of
    their largest horizontal spread (perpendicular to the principal axis of the points' x–y
    coordinates, from the −y side), so an arm shows its links rather than being seen end-on. The
    target is then moved so that the points are centred in the image, and the camera backed off
    until they all fit.

    Args:
        points: (N, 3) world points [m] that must be visible.
        view: direction, lens, image aspect and margin (default: :class:`View` defaults).
        flat: use the planar view; default: the points' z extent is at most 20 % of their
            x–y extent.

    Raises:
        KinframeError: ``points`` is not a finite N×3 array.
    """
    view = View() if view is None else view
    points = np.atleast_2d(np.asarray(points, dtype=float))
    if points.ndim != 2 or points.shape[1] != 3 or not np.all(np.isfinite(points)):
        raise KinframeError(f"fit_camera needs finite N×3 points [m], got shape {points.shape}")
    if flat is None:
        flat = is_flat(points)
    elevation = view.elevation_deg
    if elevation is None:
        elevation = 55.0 if flat else 25.0
    azimuth = view.azimuth_deg
    if azimuth is None:
        azimuth = -90.0 if flat else _side_azimuth(points)
    az, el = math.radians(azimuth), math.radians(elevation)
    back = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    return _fit_direction(points, back, view)


def _side_azimuth(points: np.ndarray) -> float:
    """Azimuth [deg] looking at the points across their principal horizontal axis, from −y."""
    xy = points[:, :2] - points[:, :2].mean(axis=0)
    _, vectors = np.linalg.eigh(xy.T @ xy)
    major = vectors[:, 1]  # the largest spread
    side = np.array([major[1], -major[0]])  # perpendicular to it
    # Of the two sides, take the one towards −y (then towards +x): world x stays to the right.
    if side[1] > 1e-9 or (abs(side[1]) <= 1e-9 and side[0] < 0):
        side = -side
    return math.degrees(math.atan2(side[1], side[0]))


def is_flat(points: np.ndarray) -> bool:
    """True when the points' z extent is at most 20 % of their x–y extent (a planar robot)."""
    extent = np.ptp(np.atleast_2d(np.asarray(points, dtype=float)), axis=0)
    return bool(extent[2] <= 0.2 * max(extent[0], extent[1]))


def _fit_direction(points: np.ndarray, back: np.ndarray, view: View) -> CameraPose:
    """The pose looking along −``back`` (a unit vector) that fits ``points`` as ``view`` says."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    target = (lo + hi) / 2
    right, up, _ = CameraPose(target, target + back).basis()
    tan_v = math.tan(math.radians(view.fov_deg) / 2)
    tan_h = tan_v * view.aspect
    # Centre the target on the points' extents across the view (exact in an orthographic view),
    # then alternate: back off until every point is inside, re-centre on the perspective
    # image. A few rounds converge to a centred, tight fit.
    rel = points - target
    x, y = rel @ right, rel @ up
    target = target + right * (x.max() + x.min()) / 2 + up * (y.max() + y.min()) / 2
    for _ in range(6):
        rel = points - target
        x, y, z = rel @ right, rel @ up, rel @ back
        # A point at depth (d − z) is inside the frustum when |x| ≤ (d − z)·tan_h and |y| alike.
        distance = float(np.max(np.maximum(z + np.abs(x) / tan_h, z + np.abs(y) / tan_v)))
        distance = max(distance, 1e-3)
        depth = distance - z
        u, v = x / (depth * tan_h), y / (depth * tan_v)  # normalised image coordinates
        target = target + right * (u.max() + u.min()) / 2 * distance * tan_h
        target = target + up * (v.max() + v.min()) / 2 * distance * tan_v
    rel = points - target
    x, y, z = rel @ right, rel @ up, rel @ back
    distance = float(np.max(np.maximum(z + np.abs(x) / tan_h, z + np.abs(y) / tan_v)))
    # Back off by the margin along the view axis: every point stays inside, with a border.
    distance = max(distance, 1e-3) * view.margin
    return CameraPose(target, target + distance * back, view.fov_deg, view.aspect)
