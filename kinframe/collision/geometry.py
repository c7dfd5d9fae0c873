"""A robot's collision geometry: the URDF's ``<collision>`` shapes and the pairs worth checking.

Pairs are every two geometry objects on different bodies, minus

- *adjacent* bodies (joined by one joint: they touch at the joint by construction), and
- the pairs an SRDF disables (MoveIt's ``<disable_collisions>``: adjacent, never in collision
  within the limits, or in collision by design).

The SRDF is ``robot.srdf_path`` when the loader knows it (example-robot-data names the one that
goes with each robot), else found by one rule for every URDF: ``<stem>.srdf`` beside the URDF,
else ``../srdf/<stem>.srdf``. Bundled robots ship theirs in ``urdf/``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import pinocchio as pin

if TYPE_CHECKING:
    from kinframe.robot import Robot

__all__ = ["find_srdf", "load_collision_model", "remove_adjacent_pairs"]


def find_srdf(urdf_path: str | Path | None) -> Path | None:
    """The SRDF that goes with ``urdf_path`` (``<stem>.srdf`` beside it, else in a sibling
    ``srdf/`` folder), or ``None``."""
    if urdf_path is None:
        return None
    urdf = Path(urdf_path)
    for candidate in (urdf.with_suffix(".srdf"), urdf.parent.parent / "srdf" / f"{urdf.stem}.srdf"):
        if candidate.is_file():
            return candidate
    return None


def load_collision_model(robot: Robot, srdf: str | Path | None = None) -> pin.GeometryModel:
    """The collision geometry of ``robot`` with its checked pairs (module docstring).

    Args:
        robot: a robot loaded from a URDF (a robot built in Python has no geometry: the model
            is empty).
        srdf: an SRDF whose ``<disable_collisions>`` apply (default: ``robot.srdf_path``, else
            :func:`find_srdf`).

    Raises:
        MeshNotFoundError: a collision mesh cannot be found.
        URDFError: the URDF cannot be read.
        SceneError: the SRDF cannot be read by Pinocchio.
    """
    if robot.urdf_path is None:
        return pin.GeometryModel()
    from kinframe.packages import load_geometry_model

    geom = load_geometry_model(
        robot.model, robot.urdf_path, robot.package_dirs, pin.GeometryType.COLLISION
    )
    geom.addAllCollisionPairs()  # every two objects on different joints
    remove_adjacent_pairs(robot.model, geom)
    path = Path(srdf) if srdf is not None else robot.srdf_path or find_srdf(robot.urdf_path)
    if path is not None:
        try:
            pin.removeCollisionPairs(robot.model, geom, str(path), False)
        except (RuntimeError, ValueError) as exc:
            from kinframe.exceptions import SceneError

            problem = " ".join(str(exc).split())
            raise SceneError(path, "", f"Pinocchio cannot read this SRDF ({problem})") from None
    return geom


def remove_adjacent_pairs(model: pin.Model, geom: pin.GeometryModel) -> None:
    """Drop the pairs whose bodies are joined by one joint (parent and child)."""
    parents = model.parents
    for pair in list(geom.collisionPairs):
        a = geom.geometryObjects[pair.first].parentJoint
        b = geom.geometryObjects[pair.second].parentJoint
        if parents[a] == b or parents[b] == a:
            geom.removeCollisionPair(pair)
