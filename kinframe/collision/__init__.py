"""Collision geometry, scenes and queries (Pinocchio's ``GeometryModel`` on coal).

- :attr:`Robot.collision_model <kinframe.Robot.collision_model>`: the URDF's ``<collision>``
  shapes with the pairs worth checking (adjacency and SRDF filtered; :mod:`.geometry`);
- :class:`Scene`, :func:`load_scene`, :func:`default_scene`: obstacles in the world (:mod:`.scene`);
- :class:`CollisionChecker`: which pairs collide, distances and witness points, batches
  (:mod:`.checker`) and joint paths with a guaranteed step (:mod:`.path`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from kinframe.collision.checker import CollisionChecker, Contact, Distance, as_scene
from kinframe.collision.geometry import find_srdf, load_collision_model
from kinframe.collision.path import PathCheck
from kinframe.collision.scene import SHAPES, Obstacle, Scene, load_scene

if TYPE_CHECKING:
    from kinframe.robot import Robot

__all__ = [
    "SHAPES",
    "CollisionChecker",
    "Contact",
    "Distance",
    "Obstacle",
    "PathCheck",
    "Scene",
    "as_scene",
    "default_scene",
    "find_srdf",
    "load_collision_model",
    "load_scene",
]


def default_scene(robot: Robot) -> Scene | None:
    """The workcell bundled for ``robot`` (``urdf/<name>_workcell.toml``, e.g. the Rhino's
    table and keep-out box), or ``None``."""
    if robot.urdf_path is None:
        return None
    path = robot.urdf_path.with_name(f"{robot.urdf_path.stem}_workcell.toml")
    return load_scene(path) if path.is_file() else None
