"""Robots by name: a bundled chapter robot, a URDF file, or an example-robot-data robot.

:func:`load_robot` is the one entry point; whichever way a URDF is named it gives the same
model (fixed base unless ``floating_base``, mimic joints following their leader). The registry
(:mod:`kinframe.registry`) holds the data that goes with a name; this module turns it into a
:class:`~kinframe.Robot`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from kinframe.exceptions import ConfigurationError, RobotNotFoundError
from kinframe.registry import (
    BUNDLED,
    EXAMPLE_ROBOT_DATA_FRAMES,
    EXAMPLE_ROBOT_DATA_KEEP,
    RobotSpec,
    bundled_names,
    example_robot_data_names,
    example_robot_data_srdf,
    example_robot_data_unloadable,
    example_robot_data_urdf,
    urdf_dir,
)
from kinframe.structure import end_effector_frame
from kinframe.urdf import build_model

if TYPE_CHECKING:
    from kinframe.robot import Robot

__all__ = [
    "available_robot_names",
    "load_robot",
    "locked_robot",
    "robot_from_example_robot_data",
    "robot_from_urdf",
]

# Each function imports Robot when called: kinframe.robot re-exports load_robot, so importing
# it here at module level would make the two modules import each other.


def available_robot_names() -> list[str]:
    """Bundled names followed by example-robot-data names."""
    return bundled_names() + list(example_robot_data_names())


def load_robot(
    name: str | Path,
    *,
    locked_joints: Sequence[str] | None = None,
    floating_base: bool = False,
    package_dirs: Sequence[str | Path] = (),
) -> Robot:
    """Load a robot by bundled name, URDF path, or example-robot-data name.

    The same URDF gives the same model whichever way it is named: the base is fixed unless
    ``floating_base`` is set, and mimic joints follow their leader.

    Args:
        name: ``"planar_2r"`` (a bundled chapter robot), ``"path/to/robot.urdf"``, or an
            example-robot-data name such as ``"ur5"`` or ``"panda"``.
        locked_joints: joints to hold at their neutral value (``None``: the spec's, e.g. none
            for the chapter robots; ``()``: none).
        floating_base: a free-flyer joint under the root link (6 joint values
            ``root_joint.x`` … ``root_joint.yaw``).
        package_dirs: extra folders searched for ``package://`` meshes.

    Raises:
        RobotNotFoundError: the name is none of the above (the message lists the names).
        URDFError: the URDF file is missing or malformed.
    """
    text = str(name)
    if text in BUNDLED:
        path = urdf_dir() / f"{text}.urdf"
        robot = _urdf_robot(path, BUNDLED[text], floating_base, package_dirs)
    elif text.endswith((".urdf", ".xml")) or Path(text).is_file() or "/" in text:
        robot = robot_from_urdf(text, floating_base=floating_base, package_dirs=package_dirs)
    elif text in example_robot_data_names() or text in example_robot_data_unloadable():
        robot = robot_from_example_robot_data(
            text, floating_base=floating_base, package_dirs=package_dirs
        )
    else:
        raise RobotNotFoundError(text, available_robot_names())
    locks = robot.spec.locked_joints if locked_joints is None else tuple(locked_joints)
    return robot.locked(locks) if locks else robot


def robot_from_urdf(
    path: str | Path,
    *,
    default_frame: str | None = None,
    planar: bool = False,
    package_dirs: Sequence[str | Path] = (),
    floating_base: bool = False,
) -> Robot:
    """The robot of a URDF file (:meth:`Robot.from_urdf <kinframe.Robot.from_urdf>`).

    Args:
        path: the URDF file.
        default_frame: the end-effector frame (default: chosen from the model's structure,
            see :func:`kinframe.structure.end_effector_frame`).
        planar: the robot moves in the world x–y plane.
        package_dirs: folders searched for ``package://`` meshes (besides the usual ones).
        floating_base: put a free-flyer joint under the root link (legged and mobile
            robots); the base is fixed otherwise.

    Raises:
        URDFError: the file is missing or malformed (the message names it and the problem).
    """
    return _urdf_robot(
        Path(path), RobotSpec("", default_frame or "", planar), floating_base, package_dirs
    )


def robot_from_example_robot_data(
    name: str, *, floating_base: bool = False, package_dirs: Sequence[str | Path] = ()
) -> Robot:
    """A robot of example-robot-data (``"ur5"``, ``"panda"``, …) from its URDF.

    The model is built from the same URDF file as :func:`robot_from_urdf` would (fixed base
    unless ``floating_base``; mimic joints followed); visual geometry is loaded only when
    something asks for it.
    """
    path = example_robot_data_urdf(name)
    # Its meshes are package://example-robot-data/robots/…: the package folder's parent.
    top = next((p for p in path.parents if p.name == "example-robot-data"), None)
    dirs = [*package_dirs, *([str(top.parent)] if top is not None else [])]
    spec = RobotSpec(
        name, EXAMPLE_ROBOT_DATA_FRAMES.get(name, ""), source=f"example-robot-data: {name}"
    )
    robot = _urdf_robot(path, spec, floating_base, dirs)
    robot.srdf_path = example_robot_data_srdf(name)  # its loader's, whatever the URDF's stem
    keep = EXAMPLE_ROBOT_DATA_KEEP.get(name)
    if keep:
        held = [j.name for j in robot.joints if j.kind != "floating"]
        robot = robot.locked([n for n in held if not n.startswith(keep)])
        robot.retarget(end_effector_frame(robot.model))
    return robot


def locked_robot(
    robot: Robot,
    joints: Sequence[str],
    q_reference: np.ndarray | None = None,
    visual: pin.GeometryModel | None = None,
) -> Robot:
    """A reduced ``robot`` with ``joints`` held at their value in ``q_reference`` (neutral)
    (:meth:`Robot.locked <kinframe.Robot.locked>`).

    Mimic joints of a held joint are held with it. The default frame stays the same. The
    robot's ``visual`` geometry, if already loaded, is reduced with the model; otherwise the
    reduced robot loads its own from the URDF when asked.

    Raises:
        JointNotFoundError: a joint of ``joints`` is not one of the robot's.
        ConfigurationError: Pinocchio cannot reduce the model.
    """
    from kinframe.robot import Robot

    names = list(dict.fromkeys(joints))
    for name in names:
        robot.joint_space.joint(name)  # JointNotFoundError with close matches
    held = set(names)
    names += [j.name for j in robot.joints if j.leader in held and j.name not in held]
    ids = [robot.model.getJointId(j) for j in names]
    q_ref = robot.neutral() if q_reference is None else robot.check_q(q_reference)
    model = None
    if visual is not None:
        try:
            model, (visual,) = pin.buildReducedModel(robot.model, [visual], ids, q_ref)
        except ValueError:
            # Pinocchio cannot reduce geometry whose link shares its name with a joint
            # (so100's "gripper"): the reduced robot loads its visuals from the URDF.
            visual = None
    if model is None:
        try:
            model = pin.buildReducedModel(robot.model, ids, q_ref)
        except ValueError as exc:
            raise ConfigurationError(
                f"{robot.name}: cannot hold {', '.join(names)}: Pinocchio cannot reduce this "
                f"model ({str(exc).strip()}); leave the joints free"
            ) from None
    reduced = Robot(
        model, spec=robot.spec, urdf_path=robot.urdf_path, package_dirs=robot.package_dirs
    )
    reduced.visual_model = visual
    reduced.held_joints = (*robot.held_joints, *names)
    reduced.srdf_path = robot.srdf_path
    reduced.notes = robot.notes
    return reduced


def _urdf_robot(
    path: Path, spec: RobotSpec, floating_base: bool, package_dirs: Sequence[str | Path]
) -> Robot:
    """The robot of the URDF at ``path`` described by ``spec``, whose empty fields are read from
    the model: the name (the URDF's robot name, else the file's stem) and the default frame
    (:func:`~kinframe.structure.end_effector_frame`)."""
    from kinframe.robot import Robot

    notes: list[str] = []
    model = build_model(path, floating_base=floating_base, notes=notes)
    spec = dataclasses.replace(
        spec,
        name=spec.name or model.name or path.stem,
        default_frame=spec.default_frame or end_effector_frame(model),
    )
    robot = Robot(model, spec=spec, urdf_path=path, package_dirs=package_dirs)
    robot.notes = tuple(notes)
    return robot
