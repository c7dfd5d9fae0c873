"""Collision and distance queries of a robot in a scene, on Pinocchio's geometry and coal.

One :class:`CollisionChecker` holds the robot's collision geometry, the scene's obstacles (on
the world, joint 0) and the pairs worth checking: robot–robot pairs as
:func:`~kinframe.collision.geometry.load_collision_model` filters them, and every moving robot
body against every obstacle, except the links an obstacle ``ignore``\\ s. Geometry fixed to the
world is never checked against an obstacle: neither moves, so motion cannot change the answer.

A pair *collides* when its distance is below the ``padding`` (coal's security margin), so a
positive padding keeps that clearance everywhere: configurations, paths, IK and hardware moves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from kinframe._accel import finite_vector as _finite_vector
from kinframe.collision.scene import Scene, load_scene
from kinframe.exceptions import ConfigurationError, SceneError

if TYPE_CHECKING:
    from pathlib import Path

    from kinframe.collision.path import PathCheck
    from kinframe.robot import Robot

__all__ = ["CollisionChecker", "Contact", "Distance", "as_scene"]

_compute_collisions = pin.computeCollisions  # one lookup on the hot path


@dataclass(frozen=True)
class Contact:
    """A colliding pair: ``a`` is a link of the robot, ``b`` a link (``kind == "self"``) or an
    obstacle (``kind == "scene"``); ``distance`` [m] is coal's (≤ 0 when they overlap,
    below the padding when they are merely too close)."""

    a: str
    b: str
    kind: str
    distance: float

    def __str__(self) -> str:
        return f"{self.a} – {self.b} ({self.kind}, distance {self.distance * 1000:.1f} mm)"


@dataclass(frozen=True)
class Distance:
    """The distance [m] between two geometries and its witness points (world frame).

    Attributes:
        distance: the separation (≤ 0 when in contact).
        a, b: link names (``b`` may be an obstacle).
        point_a, point_b: the nearest points on ``a`` and ``b`` [m], world frame.
        normal: unit vector from ``a`` towards ``b`` (world frame).
        joint_a, joint_b: the Pinocchio joints the geometries move with (0: the world).
        kind: ``"self"`` or ``"scene"``.
    """

    distance: float
    a: str
    b: str
    point_a: np.ndarray
    point_b: np.ndarray
    normal: np.ndarray
    joint_a: int
    joint_b: int
    kind: str


def as_scene(scene: Scene | str | Path | None) -> Scene | None:
    """A :class:`Scene` from a scene, a TOML path or ``None``."""
    if scene is None or isinstance(scene, Scene):
        return scene
    return load_scene(scene)


class CollisionChecker:
    """Collisions and distances of ``robot`` (its collision geometry) among ``scene``'s obstacles.

    Args:
        robot: a robot loaded from a URDF with ``<collision>`` geometry.
        scene: obstacles (a :class:`Scene` or a TOML path); ``None``: self-collisions only.
        padding: clearance [m]; a pair closer than this collides (default: the scene's).

    Raises:
        SceneError: an obstacle shares a name with a link, or ignores a link the robot lacks.
    """

    def __init__(
        self, robot: Robot, scene: Scene | str | Path | None = None, *, padding: float | None = None
    ) -> None:
        self.robot = robot
        self.scene = as_scene(scene) or Scene()
        self.padding = float(self.scene.padding if padding is None else padding)
        if not (math.isfinite(self.padding) and self.padding >= 0.0):
            raise ConfigurationError(f"padding is a clearance >= 0 [m], got {padding!r}")
        self.model = robot.model
        self.data = robot.model.createData()
        self._plain_q = robot.joint_space.identity  # q is the joint values: finiteness suffices
        self.geometry = robot.collision_model.copy()
        self._robot_geoms = self.geometry.ngeoms
        self._add_obstacles()
        self._names = [self._owner(obj) for obj in self.geometry.geometryObjects]
        self.geometry_data = self.geometry.createData()
        for request in self.geometry_data.collisionRequests:
            request.security_margin = self.padding
        self._bound: np.ndarray | None = None  # kinframe.collision.path.sweep_bound, on first use

    # -- construction ---------------------------------------------------------------------------
    def _owner(self, obj: pin.GeometryObject) -> str:
        """The link a robot geometry belongs to, or the obstacle's name."""
        if obj.parentJoint == 0 and obj.name in self.scene.names():
            return obj.name
        return self.model.frames[obj.parentFrame].name

    def _add_obstacles(self) -> None:
        where = self.scene.path or f"<{self.scene.name}>"
        links = {self.model.frames[o.parentFrame].name for o in self.geometry.geometryObjects}
        frames = {f.name for f in self.model.frames}
        moving = [k for k, o in enumerate(self.geometry.geometryObjects) if o.parentJoint != 0]
        for obstacle in self.scene.obstacles:
            if obstacle.name in frames:
                raise SceneError(where, obstacle.name, "a link has this name: rename the obstacle")
            unknown = sorted(set(obstacle.ignore) - links)
            if unknown:
                raise SceneError(
                    where,
                    obstacle.name,
                    f"ignores {unknown}, not links of {self.robot.name} "
                    f"with geometry ({', '.join(sorted(links)) or 'none'})",
                )
            k = self.geometry.addGeometryObject(obstacle.geometry_object())
            for g in moving:
                link = self.model.frames[self.geometry.geometryObjects[g].parentFrame].name
                if link not in obstacle.ignore:
                    self.geometry.addCollisionPair(pin.CollisionPair(g, k))

    # -- queries --------------------------------------------------------------------------------
    @property
    def n_pairs(self) -> int:
        """How many pairs are checked."""
        return len(self.geometry.collisionPairs)

    def in_collision(self, q: np.ndarray) -> bool:
        """True when some pair is closer than the padding at ``q`` (stops at the first)."""
        if not (self._plain_q and _finite_vector(q)):  # the hot path of paths and IK
            q = self.robot.check_q(q)
        try:
            return _compute_collisions(
                self.model, self.data, self.geometry, self.geometry_data, q, True
            )
        except (TypeError, ValueError):  # a wrong size: the robot's error names it
            return self.in_collision(self.robot.check_q(q))

    def collisions(self, q: np.ndarray) -> list[Contact]:
        """Every colliding pair at ``q``, by link and obstacle name, each once (the deepest of
        a link's shapes), closest first."""
        q = self.robot.check_q(q)
        if not pin.computeCollisions(
            self.model, self.data, self.geometry, self.geometry_data, q, False
        ):
            return []
        closest: dict[tuple[str, str], Contact] = {}
        for k, result in enumerate(self.geometry_data.collisionResults):
            if result.isCollision():
                contact = self._contact(k)
                known = closest.get((contact.a, contact.b))
                if known is None or contact.distance < known.distance:
                    closest[contact.a, contact.b] = contact  # a link's several shapes: once
        return sorted(closest.values(), key=lambda c: c.distance)

    def _contact(self, k: int) -> Contact:
        """The contact of pair ``k`` (placements already updated)."""
        pair = self.geometry.collisionPairs[k]
        distance = pin.computeDistance(self.geometry, self.geometry_data, k).min_distance
        a, b = self._names[pair.first], self._names[pair.second]
        return Contact(a, b, "scene" if pair.second >= self._robot_geoms else "self", distance)

    def distances(self, q: np.ndarray) -> list[Distance]:
        """The distance of every checked pair at ``q``, closest first."""
        q = self.robot.check_q(q)
        if not self.n_pairs:
            return []
        pin.computeDistances(self.model, self.data, self.geometry, self.geometry_data, q)
        found = [self._distance(k) for k in range(self.n_pairs)]
        return sorted(found, key=lambda d: d.distance)

    def min_distance(self, q: np.ndarray) -> Distance | None:
        """The closest pair at ``q`` with its witness points (``None`` without pairs)."""
        q = self.robot.check_q(q)
        if not self.n_pairs:
            return None
        k = pin.computeDistances(self.model, self.data, self.geometry, self.geometry_data, q)
        return self._distance(int(k))

    def _distance(self, k: int) -> Distance:
        pair = self.geometry.collisionPairs[k]
        result = self.geometry_data.distanceResults[k]
        objects = self.geometry.geometryObjects
        p_a = np.array(result.getNearestPoint1(), dtype=float)
        p_b = np.array(result.getNearestPoint2(), dtype=float)
        gap = p_b - p_a
        length = float(np.linalg.norm(gap))
        normal = gap / length if length > 1e-12 else np.array(result.normal, dtype=float)
        if result.min_distance < 0.0 and length > 1e-12:
            normal = -normal  # overlapping: the witness points cross
        return Distance(
            float(result.min_distance),
            self._names[pair.first],
            self._names[pair.second],
            p_a,
            p_b,
            normal,
            int(objects[pair.first].parentJoint),
            int(objects[pair.second].parentJoint),
            "scene" if pair.second >= self._robot_geoms else "self",
        )

    def check_many(self, Q: np.ndarray) -> np.ndarray:
        """One flag per configuration (rows of ``Q``): True where it collides."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        return np.array([self.in_collision(q) for q in Q], dtype=bool)

    def min_distance_many(self, Q: np.ndarray) -> np.ndarray:
        """The smallest pair distance [m] per configuration (rows of ``Q``); +inf without pairs."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        values = [self.min_distance(q) for q in Q]
        return np.array([math.inf if d is None else d.distance for d in values])

    # -- paths ----------------------------------------------------------------------------------
    def check_path(
        self, q_a: np.ndarray, q_b: np.ndarray, *, resolution: float | None = None
    ) -> PathCheck:
        """The straight joint-space segment ``q_a → q_b`` checked with a guaranteed step
        (:func:`kinframe.collision.path.check_segment`)."""
        from kinframe.collision.path import check_segment

        return check_segment(self, q_a, q_b, resolution=resolution)

    def check_waypoints(self, Q: np.ndarray, *, resolution: float | None = None) -> PathCheck:
        """The piecewise-linear joint path through the rows of ``Q``
        (:func:`kinframe.collision.path.check_waypoints`)."""
        from kinframe.collision.path import check_waypoints

        return check_waypoints(self, Q, resolution=resolution)
