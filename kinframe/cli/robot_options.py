"""What every command that takes a ROBOT shares: the model options and the joint values.

:func:`add_robot_arguments` adds ROBOT, ``--q`` and the model options ``--floating-base``,
``--lock`` and ``--package-dir``; :func:`robot_from_args` builds the robot they describe, and
:func:`joint_values_from_args` reads ``--q`` style values. This is the **joint values** contract
of the command line: every ``--q``/``--q0`` input and every joint vector printed is in joint
values, one number per name of ``robot.value_names`` in the joint's own units (rad, m; a
floating base as ``NAME.x`` … ``NAME.yaw``), never Pinocchio's ``q`` (cos/sin pairs,
quaternions). Each ``--json`` output that carries joint vectors names them in ``joint_names``.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Collection, Sequence
from pathlib import Path
from typing import TypedDict

import numpy as np

from kinframe.cli.format import fmt_vector, parse_number
from kinframe.exceptions import ConfigurationError, KinframeError
from kinframe.robot import Robot, load_robot

__all__ = [
    "ValueRow",
    "add_json_flag",
    "add_model_options",
    "add_robot_argument",
    "add_robot_arguments",
    "base_moved",
    "frame_of",
    "held_json",
    "held_line",
    "joint_values_from_args",
    "parse_joint_values",
    "robot_and_q",
    "robot_from_args",
    "value_table",
]

#: The value of ``--lock`` that holds nothing.
LOCK_NONE = "none"


# -- the model options ----------------------------------------------------
def add_robot_arguments(
    p: argparse.ArgumentParser,
    with_q: bool = True,
    with_frame: bool = True,
    with_json: bool = True,
) -> None:
    """ROBOT, the model options (:func:`add_model_options`), --frame, --q and --json."""
    add_robot_argument(p)
    if with_frame:
        p.add_argument("--frame", help="frame name (default: the robot's end-effector frame)")
    if with_q:
        p.add_argument(
            "--q",
            nargs="+",
            metavar="Q",
            help="joint values: one per joint value name (see `kinframe info ROBOT`) [rad or m], "
            "space- or comma-separated, pi/2 style allowed; or NAME=VALUE pairs, the rest at "
            "neutral (default: the neutral configuration)",
        )
    add_model_options(p)
    if with_json:
        add_json_flag(p)


def add_robot_argument(p: argparse.ArgumentParser) -> None:
    """The positional ROBOT: what :func:`robot_from_args` loads."""
    p.add_argument(
        "robot", metavar="ROBOT", help="bundled name, URDF path, or example-robot-data name"
    )


def add_model_options(p: argparse.ArgumentParser) -> None:
    """``--floating-base``, ``--lock`` and ``--package-dir``: how ROBOT's model is built."""
    p.add_argument(
        "--floating-base",
        action="store_true",
        help="put a free-flyer joint under the root link (6 joint values NAME.x … NAME.yaw); "
        "the base is fixed otherwise, whether ROBOT is a name or a path",
    )
    p.add_argument(
        "--lock",
        action="append",
        metavar="J[=V],…",
        help="hold these joints at a value [rad or m] (default: neutral), e.g. --lock J1,J2=0.01; "
        "replaces the default, which holds the gripper fingers at neutral; --lock none holds "
        "nothing",
    )
    p.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="a folder searched for package://NAME/… meshes (repeatable)",
    )


def robot_from_args(args: argparse.Namespace) -> Robot:
    """The robot of ``args.robot`` built as the model options say.

    The joints held (by ``--lock``, or by default the gripper fingers of
    :func:`kinframe.structure.gripper_joints`) and their values are recorded on ``args`` as
    ``args.held`` (joint name → value [rad or m]) and ``args.held_by_default``, for
    :func:`held_line` and the JSON outputs.
    """
    floating = bool(getattr(args, "floating_base", False))
    dirs = [str(d) for d in getattr(args, "package_dir", None) or []]
    for folder in dirs:
        if not Path(folder).is_dir():
            raise KinframeError(f"--package-dir {folder}: no such folder")
    locks = _parse_locks(getattr(args, "lock", None))
    robot = load_robot(args.robot, floating_base=floating, package_dirs=dirs)
    args.held_by_default = locks is None
    args.held = {}
    if locks is None:
        locks = _gripper_locks(robot)
    if not locks:
        return robot
    _check_locks(robot, locks)
    given = {name: value for name, value in locks.items() if value is not None}
    values = robot.values_from_mapping(given)
    _warn_outside_limits(robot, values, "--lock", only=given)
    try:
        reduced = robot.locked(list(locks), robot.q_from_values(values))
    except ConfigurationError as exc:
        if not args.held_by_default:
            raise
        # The default hold is a convenience: where Pinocchio cannot reduce the model, the
        # fingers stay free joint values, and the user is told.
        print(f"kinframe: note: the gripper fingers stay free: {exc}", file=sys.stderr)
        return robot
    # Only the joints held here (and their mimics): the loader's own holds stay separate.
    args.held = _held_values(robot, values, reduced.held_joints[len(robot.held_joints) :])
    return reduced


def _gripper_locks(robot: Robot) -> dict[str, float | None]:
    """The default hold: the gripper fingers at neutral (a mimic finger through its leader)."""
    from kinframe.structure import gripper_joints

    by_name = {j.name: j for j in robot.joints}
    names = []
    for name in gripper_joints(robot.model):
        joint = by_name.get(name)
        if joint is not None:
            names.append(joint.leader if joint.kind == "mimic" and joint.leader else name)
    return dict.fromkeys(names)


def _check_locks(robot: Robot, locks: dict[str, float | None]) -> None:
    """Every joint of ``locks`` can be held, at the value given (one value, not a mimic)."""
    for name, value in locks.items():
        joint = robot.joint_space.joint(name)  # unknown names: close matches
        if joint.kind == "mimic":
            raise ConfigurationError(
                f"--lock {name}: {name!r} is a mimic joint that follows {joint.leader!r}; "
                f"lock {joint.leader} instead"
            )
        if value is not None and len(joint.value_names) != 1:
            raise ConfigurationError(
                f"--lock {name}={value:g}: joint {name!r} ({joint.kind}) has "
                f"{len(joint.value_names)} values; lock it without a value (held at neutral)"
            )


def _parse_locks(options: Sequence[str] | None) -> dict[str, float | None] | None:
    """``--lock`` options as joint name → value (``None``: neutral); ``None`` when not given."""
    if not options:
        return None
    parts = [p for option in options for p in option.replace(",", " ").split()]
    if len(parts) == 1 and parts[0].lower() == LOCK_NONE:
        return {}
    if any(p.lower() == LOCK_NONE for p in parts):
        raise ConfigurationError("--lock none holds nothing: do not give joints with it")
    locks: dict[str, float | None] = {}
    for part in parts:
        name, sep, value = part.partition("=")
        if not name:
            raise ConfigurationError(f"--lock takes J or J=VALUE, got {part!r}")
        locks[name] = parse_number(value, f"--lock {name}") if sep else None
    return locks


def _held_values(robot: Robot, values: np.ndarray, held: Sequence[str]) -> dict[str, object]:
    """Joint name → the value it is held at (a list for a multi-value joint)."""
    index = {n: i for i, n in enumerate(robot.value_names)}
    out: dict[str, object] = {}
    for name in held:
        joint = robot.joint_space.joint(name)
        if joint.kind == "mimic":
            leader = float(values[index[joint.leader]]) if joint.leader in index else 0.0
            out[name] = joint.scaling * leader + joint.offset
        elif len(joint.value_names) == 1:
            out[name] = float(values[index[joint.value_names[0]]])
        else:
            out[name] = [float(values[index[n]]) for n in joint.value_names]
    return out


def held_line(robot: Robot, args: argparse.Namespace) -> str | None:
    """``"held: J1 = 0, J2 = 0.01 (…)"``, or ``None`` when no joint is held."""
    held = dict(getattr(args, "held", None) or {})
    groups = []
    if held:
        parts = []
        for name, value in held.items():
            if isinstance(value, list):
                parts.append(f"{name} = {fmt_vector(np.asarray(value), 4)}")
            else:
                parts.append(f"{name} = {value:.6g}")
        why = (
            "the gripper fingers, held at neutral by default; --lock none moves them"
            if getattr(args, "held_by_default", False)
            else "--lock"
        )
        groups.append(f"{', '.join(parts)} ({why})")
    # Joints the robot's own definition holds (e.g. example-robot-data's talos_legs)
    inherent = [name for name in robot.held_joints if name not in held]
    if inherent:
        groups.append(f"{', '.join(inherent)} (at neutral: {robot.name} is defined without them)")
    return f"held: {'; '.join(groups)}" if groups else None


def held_json(robot: Robot, args: argparse.Namespace) -> dict[str, object]:
    """Held joint → value [rad or m] (``None``: at neutral, held by the robot's loader)."""
    held = dict(getattr(args, "held", None) or {})
    for name in robot.held_joints:
        held.setdefault(name, None)
    return held


# -- joint values ------------------------------------------------------------------------------
class ValueRow(TypedDict):
    """One joint value of :func:`value_table` (a row of ``kinframe info``)."""

    name: str
    joint: str
    kind: str
    unit: str
    lower: float | None
    upper: float | None


def value_table(robot: Robot) -> list[ValueRow]:
    """One row per joint value: ``name``, ``joint``, ``kind``, ``unit``, ``lower``, ``upper``.

    Limits are ``None`` where the joint has none (continuous joints, a floating base; see
    :meth:`kinframe.joints.JointSpace.value_bounds`).
    """
    lower, upper = robot.joint_space.value_bounds()
    rows: list[ValueRow] = []
    for joint in robot.joint_space.independent:
        for name, unit in zip(joint.value_names, joint.value_units, strict=True):
            i = len(rows)
            bounded = math.isfinite(lower[i]) and math.isfinite(upper[i])
            rows.append(
                {
                    "name": name,
                    "joint": joint.name,
                    "kind": joint.kind,
                    "unit": unit,
                    "lower": float(lower[i]) if bounded else None,
                    "upper": float(upper[i]) if bounded else None,
                }
            )
    return rows


def parse_joint_values(
    robot: Robot, tokens: Sequence[str] | None, option: str = "--q"
) -> np.ndarray | None:
    """Joint values (``robot.n_values``) from ``--q`` style tokens, or ``None`` if not given.

    The tokens are either ``n_values`` numbers in the order of ``robot.value_names`` or
    ``NAME=VALUE`` pairs (the other values at neutral), never both. A value outside its joint's
    limits is answered with a one-line warning on stderr (the value is still used).

    Raises:
        ConfigurationError: a wrong count (the message lists the value names), an unknown name,
            a non-number, or numbers mixed with pairs.
    """
    if tokens is None:
        return None
    parts = [p for token in tokens for p in str(token).replace(",", " ").split()]
    pairs = [p for p in parts if "=" in p]
    if pairs and len(pairs) != len(parts):
        plain = next(p for p in parts if "=" not in p)
        raise ConfigurationError(
            f"{option}: give either {robot.n_values} numbers or NAME=VALUE pairs, not both "
            f"(got {plain!r} among pairs)"
        )
    if pairs:
        mapping: dict[str, float] = {}
        for pair in pairs:
            name, _, text = pair.partition("=")
            if name in mapping:
                raise ConfigurationError(f"{option}: {name} is given twice")
            mapping[name] = parse_number(text, f"{option} {name}")
        try:
            values = robot.values_from_mapping(mapping)
        except KinframeError as exc:  # an unknown or mimic name: say which option it came from
            exc.args = (f"{option}: {exc}",)
            raise
        _warn_outside_limits(robot, values, option, only=mapping)
        return values
    numbers = [parse_number(p, option) for p in parts]
    if len(numbers) != robot.n_values:
        names = ", ".join(robot.value_names) or "none: the robot has no joints"
        hint = (
            f"; {robot.nq} is the size of Pinocchio's q, the command line takes joint values"
            if len(numbers) == robot.nq != robot.n_values
            else ""
        )
        raise ConfigurationError(
            f"{option}: {robot.name} takes {robot.n_values} joint values ({names}), got "
            f"{len(numbers)}{hint}; or give NAME=VALUE pairs",
            expected=robot.n_values,
            got=len(numbers),
        )
    bad = [
        f"{n}={v}" for n, v in zip(robot.value_names, numbers, strict=True) if not math.isfinite(v)
    ]
    if bad:
        raise ConfigurationError(
            f"{option}: joint values must be finite numbers; got {', '.join(bad)}"
        )
    values = np.asarray(numbers, dtype=float)
    _warn_outside_limits(robot, values, option)
    return values


def joint_values_from_args(
    robot: Robot, tokens: Sequence[str] | None, option: str = "--q"
) -> tuple[np.ndarray, np.ndarray]:
    """``(values, q)``: the joint values of ``tokens`` (neutral if not given) and their ``q``."""
    values = parse_joint_values(robot, tokens, option)
    if values is None:
        q = robot.neutral()
        return robot.values_from_q(q), q
    return values, robot.q_from_values(values)


def _warn_outside_limits(
    robot: Robot, values: np.ndarray, option: str, only: Collection[str] | None = None
) -> None:
    """A warning line on stderr for each value (of the names ``only``) outside its limits."""
    for row, value in zip(value_table(robot), values, strict=True):
        if only is not None and row["name"] not in only:
            continue
        lo, hi = row["lower"], row["upper"]
        if lo is None or hi is None or lo - 1e-9 <= value <= hi + 1e-9:
            continue
        print(
            f"kinframe: warning: {option} {row['name']} = {value:.6g} {row['unit']} is outside "
            f"its limits [{lo:.6g}, {hi:.6g}] {row['unit']}",
            file=sys.stderr,
        )


def robot_and_q(args: argparse.Namespace) -> tuple[Robot, np.ndarray]:
    """The robot of ``args`` and the ``q`` of ``args.q`` (see :func:`robot_from_args`);
    ``args.values`` holds the joint values of that ``q``."""
    robot = robot_from_args(args)
    if getattr(args, "frame", None) is not None:
        robot.frame_id(args.frame)  # fail early with close matches
    args.values, q = joint_values_from_args(robot, getattr(args, "q", None), "--q")
    return robot, q


def base_moved(robot: Robot, q_from: np.ndarray, q_to: np.ndarray) -> dict[str, float] | None:
    """How far the floating base moved from ``q_from`` to ``q_to``: ``translation`` [m] and
    ``rotation`` [rad] (``None`` for a fixed base)."""
    if robot.base_joint is None:
        return None
    import pinocchio as pin

    joint = robot.joint_space.joint(robot.base_joint)
    a = np.asarray(q_from, dtype=float)[joint.idx_q : joint.idx_q + 7]
    b = np.asarray(q_to, dtype=float)[joint.idx_q : joint.idx_q + 7]
    Ra = pin.Quaternion(a[3:].reshape(4, 1)).matrix()
    Rb = pin.Quaternion(b[3:].reshape(4, 1)).matrix()
    return {
        "translation": float(np.linalg.norm(b[:3] - a[:3])),
        "rotation": float(np.linalg.norm(pin.log3(Ra.T @ Rb))),
    }


def frame_of(robot: Robot, args: argparse.Namespace) -> tuple[str, str]:
    """The frame of ``args.frame`` (the default frame if not given) and how it was chosen."""
    frame = getattr(args, "frame", None)
    if frame is None:
        return robot.default_frame, " (the default; --frame to choose another)"
    return frame, ""


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    """``--json``: print the command's answer as JSON (the README's contract) instead of text."""
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
