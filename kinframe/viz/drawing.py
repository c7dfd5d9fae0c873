"""One robot drawn under one meshcat path: its visual geometry, or a skeleton of bars.

The visual geometry goes through :class:`pinocchio.visualize.MeshcatVisualizer` (boxes,
cylinders and spheres of the bundled URDFs, meshes of example-robot-data). A robot without
visual geometry, or drawn with ``visuals=False``, is shown as a skeleton: a bar from each frame's
parent frame origin to its own origin, which outlines links between consecutive joints and the
fixed tool frames. Ghost copies of the robot are drawings with a colour and opacity override.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from kinframe.exceptions import KinframeError
from kinframe.robot import Robot
from kinframe.viz import _deps, shapes

__all__ = ["DrawingStyle", "RobotDrawing", "skeleton_links"]

SKELETON_RGB = (0.25, 0.25, 0.28)


def skeleton_links(model: pin.Model, tol: float = 1e-9) -> list[tuple[int, int]]:
    """Pairs (parent frame id, frame id) whose origins are apart, in model frame order.

    A pair counts when the two origins differ at the neutral configuration or at a second,
    fixed configuration (so a prismatic joint at zero extension still gets its bar).
    """
    data = model.createData()
    q0 = pin.neutral(model)
    q1 = pin.integrate(model, q0, np.full(model.nv, 0.5))
    apart: set[tuple[int, int]] = set()
    for q in (q0, q1):
        pin.framesForwardKinematics(model, data, q)
        for fid in range(1, len(model.frames)):
            parent = model.frames[fid].parentFrame
            if parent == fid:
                continue
            gap = data.oMf[fid].translation - data.oMf[parent].translation
            if np.linalg.norm(gap) > tol:
                apart.add((parent, fid))
    return sorted(apart, key=lambda pair: pair[1])


def _geometry_subset(
    visual_model: pin.GeometryModel, moving_only: bool, inflate: float
) -> pin.GeometryModel:
    """A copy of ``visual_model`` without the world-fixed objects and/or scaled up."""
    subset = pin.GeometryModel()
    for geom in visual_model.geometryObjects:
        if moving_only and geom.parentJoint == 0:
            continue
        geom = geom.copy()
        geom.meshScale = np.asarray(geom.meshScale) * inflate
        subset.addGeometryObject(geom)
    return subset


@dataclass(frozen=True)
class DrawingStyle:
    """How a :class:`RobotDrawing` draws its robot (validated on construction).

    Attributes:
        visuals: draw the visual geometry when the robot has some.
        skeleton: draw the skeleton bars; ``None`` draws them only when no geometry is drawn.
        rgba: colour and opacity override of everything drawn (ghosts), in [0, 1] (three
            values: opaque); ``None`` keeps the URDF colours.
        bar_radius: radius of the skeleton bars [m].
        moving_only: leave out the geometry fixed to the world (a ghost's base would only
            cover the robot's own).
        inflate: scale factor on every geometry; a ghost slightly larger than the robot does
            not flicker where the two coincide (coplanar faces fight for the same pixels).

    Raises:
        KinframeError: a colour outside [0, 1], an opacity outside (0, 1], or a radius or
            scale factor that is not a positive number.
    """

    visuals: bool = True
    skeleton: bool | None = None
    rgba: tuple[float, ...] | None = None
    bar_radius: float = 0.01
    moving_only: bool = False
    inflate: float = 1.0

    def __post_init__(self) -> None:
        if self.rgba is not None:
            object.__setattr__(self, "rgba", _rgba(self.rgba))
        for name in ("bar_radius", "inflate"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0):
                raise KinframeError(f"{name} must be a positive number, got {value}")
            object.__setattr__(self, name, value)


def _rgba(values: Sequence[float]) -> tuple[float, float, float, float]:
    """Three colour components and an opacity (1 when left out), checked."""
    rgba = [float(c) for c in values]
    if len(rgba) == 3:
        rgba.append(1.0)
    if len(rgba) != 4 or not all(0.0 <= c <= 1.0 for c in rgba[:3]):
        raise KinframeError(f"a colour is 3 values in [0, 1] and an opacity, got {values!r}")
    if not 0.0 < rgba[3] <= 1.0:
        raise KinframeError(f"opacity must be in (0, 1], got {rgba[3]}")
    return rgba[0], rgba[1], rgba[2], rgba[3]


class RobotDrawing:
    """A robot in a meshcat scene under ``path``, posed by :meth:`display`.

    Args:
        robot: the robot to draw.
        visualizer: a ``meshcat.Visualizer`` (its root, usually ``/meshcat``).
        path: scene path below the visualizer, e.g. ``"kinframe/robot"``.
        style: what to draw and how (default: the URDF's geometry in its own colours, bars only
            where there is none; see :class:`DrawingStyle`).
    """

    def __init__(
        self, robot: Robot, visualizer: Any, path: str, style: DrawingStyle | None = None
    ) -> None:
        style = DrawingStyle() if style is None else style
        self.robot = robot
        self.path = path.strip("/")
        self.model = robot.model
        self.data = robot.model.createData()  # our own: never disturb robot.data
        self._vis = visualizer
        self._pin: Any = None
        self._visual_paths: list[str] = []
        if style.visuals:
            visual_model = robot.visual_model
            if style.moving_only or style.inflate != 1.0:
                visual_model = _geometry_subset(visual_model, style.moving_only, style.inflate)
            if visual_model.ngeoms > 0:
                self._pin = self._load_visuals(visual_model, style.rgba)
        self.has_geometry = self._pin is not None
        skeleton = not self.has_geometry if style.skeleton is None else style.skeleton
        self.links = skeleton_links(self.model) if skeleton else []
        rgba = style.rgba or (*SKELETON_RGB, 1.0)
        for link_path in self.skeleton_paths:
            self._vis[link_path].set_object(shapes.bar(style.bar_radius, rgba[:3], rgba[3]))

    # -- scene paths ---------------------------------------------------------------------------
    def _link_path(self, k: int) -> str:
        name = self.model.frames[self.links[k][1]].name.replace("/", "_")
        return f"{self.path}/skeleton/{k:02d}_{name}"

    @property
    def geometry_paths(self) -> list[str]:
        """Scene paths (below the visualizer) of the visual geometry objects."""
        return list(self._visual_paths)

    @property
    def skeleton_paths(self) -> list[str]:
        """Scene paths (below the visualizer) of the skeleton bars."""
        return [self._link_path(k) for k in range(len(self.links))]

    # -- loading -------------------------------------------------------------------------------
    def _load_visuals(self, visual_model: pin.GeometryModel, rgba: tuple[float, ...] | None) -> Any:
        visualize = _deps.require("pinocchio.visualize")
        viz = visualize.MeshcatVisualizer(self.model, None, visual_model, data=self.data)
        viz.initViewer(viewer=self._vis)
        color = None if rgba is None else list(rgba)
        viz.loadViewerModel(rootNodeName=self.path, visual_color=color)
        self._visual_paths = [
            viz.getViewerNodeName(g, pin.GeometryType.VISUAL) for g in visual_model.geometryObjects
        ]
        if rgba is not None:
            # Meshes keep their own material (pinocchio only recolours primitives and meshes
            # that override it); the viewer's "color" property recolours any object. It is set
            # on each geometry node, after its object, so a browser that connects later (and
            # gets the scene replayed parent first) still sees the override.
            for node in self._visual_paths:
                self._vis[node].set_property("color", color)
        return viz

    # -- posing --------------------------------------------------------------------------------
    def transforms(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Scene path → 4×4 world transform of every node this drawing moves, at ``q``.

        These are the transforms :meth:`display` sends; animations record them per keyframe.
        """
        q = self.robot.check_q(q)
        pin.forwardKinematics(self.model, self.data, q)
        out: dict[str, np.ndarray] = {}
        if self._pin is not None:
            vmodel, vdata = self._pin.visual_model, self._pin.visual_data
            pin.updateGeometryPlacements(self.model, self.data, vmodel, vdata)
            for gid, geom in enumerate(vmodel.geometryObjects):
                T = vdata.oMg[gid].homogeneous.copy()
                T[:3, :3] *= np.asarray(geom.meshScale)  # as pinocchio: scale the columns
                out[self._visual_paths[gid]] = T
        out.update(self._skeleton_transforms())
        return out

    def _skeleton_transforms(self) -> dict[str, np.ndarray]:
        """Bar transforms from the joint placements already in ``self.data``."""
        if not self.links:
            return {}
        pin.updateFramePlacements(self.model, self.data)
        return {
            self._link_path(k): shapes.segment_transform(
                self.data.oMf[parent].translation, self.data.oMf[fid].translation
            )
            for k, (parent, fid) in enumerate(self.links)
        }

    def display(self, q: np.ndarray) -> None:
        """Pose the drawing at configuration ``q`` (validated, ``nq`` values)."""
        q = self.robot.check_q(q)
        if self._pin is not None:
            self._pin.display(q)  # pinocchio: kinematics and every geometry placement
        else:
            pin.forwardKinematics(self.model, self.data, q)
        for path, T in self._skeleton_transforms().items():
            self._vis[path].set_transform(T)
