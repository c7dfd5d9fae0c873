"""The robots kinframe knows by name: the chapter's bundled URDFs and example-robot-data.

A robot is data: a URDF plus the small :class:`RobotSpec` below (its default frame and whether it
moves in the x–y plane). Nothing here is code per robot.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from kinframe.exceptions import KinframeError, RobotNotFoundError

__all__ = [
    "BUNDLED",
    "RobotSpec",
    "bundled_names",
    "example_robot_data_names",
    "example_robot_data_srdf",
    "example_robot_data_unloadable",
    "example_robot_data_urdf",
    "urdf_dir",
]


@dataclass(frozen=True)
class RobotSpec:
    """What kinframe needs to know about a robot beyond its URDF.

    Attributes:
        name: registry name (also the URDF file stem for bundled robots).
        default_frame: the end-effector frame used when no frame is given.
        planar: True when the robot moves in the world x–y plane; planar robots default to the
            chapter's planar task Jacobians (2×n position, 3×n with the end orientation φ).
        description: one line for ``kinframe robots``.
        source: where in the chapter the robot comes from.
        frames: other frames worth knowing (e.g. Roger's eyes and second hand).
        locked_joints: joints held at their neutral value when the model is built (e.g. grippers).
        task: the default task space of metrics and controllers (``None``: ``"planar"`` for
            planar robots, ``"full"`` otherwise).
    """

    name: str
    default_frame: str
    planar: bool = False
    description: str = ""
    source: str = ""
    frames: tuple[str, ...] = ()
    locked_joints: tuple[str, ...] = ()
    task: str | None = None


BUNDLED: dict[str, RobotSpec] = {
    spec.name: spec
    for spec in (
        RobotSpec("planar_2r", "tool", True, "2R planar arm, l1 = l2 = 1 m", "Figures 3.6, 3.15"),
        RobotSpec(
            "planar_3r",
            "tool",
            True,
            "3R planar arm (redundant for x-y), l = 1.0, 0.8, 0.6 m",
            "Figures 3.13, 3.14",
        ),
        RobotSpec("one_dof", "tool", True, "1-DOF revolute arm, l = 1 m", "homework 5"),
        RobotSpec(
            "two_dof",
            "tool",
            True,
            "revolute-prismatic arm, reach 0.25-1.0 m",
            "homework 6",
        ),
        RobotSpec(
            "utah_mit_finger",
            "fingertip",
            True,
            "three distal joints of the Utah/MIT hand finger",
            "section 3.6.3, Figures 3.1, 3.12",
        ),
        RobotSpec(
            "finger_on_arm",
            "fingertip",
            True,
            "planar 3R arm carrying the Utah/MIT finger (postural Jacobian)",
            "section 3.6.3",
            frames=("palm",),
        ),
        RobotSpec(
            "roger",
            "left_hand",
            True,
            "Roger-the-Crab: two verging eyes, two planar 2R arms",
            "homework 8, Figure 3.16",
            frames=("right_hand", "left_eye", "right_eye"),
        ),
        RobotSpec(
            "rhino_xr",
            "tool",
            False,
            "Rhino XR-3 5-DOF educational arm with gripper",
            "homework 9",
            # 5 arm joints cannot span the 6-D twist space and the gripper does not move the
            # tool: the full task is rank-deficient everywhere, so conditioning defaults to the
            # 3-D position task.
            task="position",
        ),
        RobotSpec(
            "compound_frames",
            "frame_4",
            False,
            "Figure 3.4 compound transform, frames 0..4 (no joints)",
            "Figure 3.4",
            frames=("frame_1", "frame_2", "frame_3"),
        ),
    )
}

# Default end-effector frames of well-known example-robot-data arms; others fall back to the
# model's last frame.
EXAMPLE_ROBOT_DATA_FRAMES: dict[str, str] = {
    "ur3": "tool0",
    "ur3_limited": "tool0",
    "ur3_gripper": "tool0",
    "ur5": "tool0",
    "ur5_limited": "tool0",
    "ur5_gripper": "tool0",
    "ur10": "tool0",
    "ur10_limited": "tool0",
    "panda": "panda_hand",
    "panda_collision": "panda_hand",
}


def urdf_dir() -> Path:
    """Folder holding the bundled URDF files (inside the wheel, or the repository's ``urdf/``)."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "_urdf", here.parent / "urdf"):
        if (candidate / "planar_2r.urdf").is_file():
            return candidate
    raise FileNotFoundError(
        f"kinframe's bundled URDF folder is missing (looked in {here / '_urdf'} and "
        f"{here.parent / 'urdf'}); reinstall kinframe"
    )


def bundled_names() -> list[str]:
    """Names of the chapter robots shipped with kinframe."""
    return list(BUNDLED)


#: example-robot-data robots whose loader edits the URDF's model: the joints it keeps (by name
#: prefix); kinframe holds the others (talos_legs is talos_reduced.urdf cut to its legs).
EXAMPLE_ROBOT_DATA_KEEP: dict[str, tuple[str, ...]] = {"talos_legs": ("leg_",)}


@lru_cache(maxsize=1)
def _example_robot_data_loaders() -> dict[str, Any]:
    """example-robot-data's loader classes by robot name (their URDF paths as attributes).

    example-robot-data-loaders is a dependency: without it the installation is broken, and the
    ImportError says so instead of the robots silently going missing."""
    import example_robot_data

    return dict(example_robot_data.ROBOTS)


@lru_cache(maxsize=1)
def example_robot_data_unloadable() -> dict[str, str]:
    """example-robot-data robots kinframe cannot load, each with the reason."""
    return {
        name: f"example-robot-data describes {name} in SDF ({loader.sdf_filename}), with closed "
        "kinematic loops; kinframe loads URDF models only"
        for name, loader in _example_robot_data_loaders().items()
        if not getattr(loader, "urdf_filename", "")
    }


@lru_cache(maxsize=1)
def example_robot_data_names() -> tuple[str, ...]:
    """Names of the example-robot-data robots kinframe loads (empty if it is not installed).

    Robots it cannot load are left out; :func:`example_robot_data_unloadable` says why.
    """
    skip = example_robot_data_unloadable()
    return tuple(sorted(n for n in _example_robot_data_loaders() if n not in skip))


def example_robot_data_srdf(name: str) -> Path | None:
    """The SRDF example-robot-data pairs with robot ``name`` (its loader's ``srdf_filename``),
    or ``None`` when it ships none. The URDF's stem need not match (``ur5_robot.urdf`` goes
    with ``ur5.srdf``)."""
    loader = _example_robot_data_loaders().get(name)
    if loader is None or not getattr(loader, "srdf_filename", ""):
        return None
    from example_robot_data.utils import getModelPath

    relative = Path(loader.path) / loader.srdf_subpath / loader.srdf_filename
    try:
        path = Path(getModelPath(str(relative))) / relative
    except OSError:
        return None
    return path if path.is_file() else None


def example_robot_data_urdf(name: str) -> Path:
    """The URDF file of the example-robot-data robot ``name`` (without building its model).

    Raises:
        RobotNotFoundError: ``name`` is not an example-robot-data robot kinframe loads.
    """
    if name in example_robot_data_unloadable():
        raise KinframeError(f"cannot load {name!r}: {example_robot_data_unloadable()[name]}")
    loader = _example_robot_data_loaders().get(name)
    if loader is None:
        raise RobotNotFoundError(name, [*bundled_names(), *example_robot_data_names()])
    from example_robot_data.utils import getModelPath

    relative = Path(loader.path) / loader.urdf_subpath / loader.urdf_filename
    try:
        return Path(getModelPath(str(relative))) / relative
    except OSError:
        raise KinframeError(
            f"example-robot-data lists {name!r} but its URDF {relative} is not installed; "
            "reinstall example-robot-data"
        ) from None
