"""``kinframe robots | info | fk | jacobian``: load a model and ask for poses and Jacobians.

Every joint vector in and out is in joint values (see :mod:`kinframe.cli.robot_options`).
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from kinframe.cli.format import fmt_matrix, fmt_values, fmt_vector, print_json
from kinframe.cli.robot_options import (
    add_json_flag,
    add_robot_arguments,
    frame_of,
    held_json,
    held_line,
    robot_and_q,
    robot_from_args,
    value_table,
)
from kinframe.registry import BUNDLED, example_robot_data_names, example_robot_data_unloadable
from kinframe.robot import REFERENCES, TASKS, Robot

__all__ = ["ROWS", "register"]

#: Row names of a 6×n Jacobian (linear rows, then angular).
ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``robots``, ``info``, ``fk`` and ``jacobian`` commands."""
    p = sub.add_parser(
        "robots", help="list the robots kinframe can load by name (and those it cannot)"
    )
    add_json_flag(p)
    p.set_defaults(handler=cmd_robots)

    p = sub.add_parser(
        "info", help="joint values (kinds, units, limits), held joints, base and frames"
    )
    add_robot_arguments(p, with_q=False, with_frame=False)
    p.set_defaults(handler=cmd_info)

    p = sub.add_parser("fk", help="forward kinematics: pose of a frame in the world frame")
    add_robot_arguments(p)
    p.set_defaults(handler=cmd_fk)

    p = sub.add_parser("jacobian", help="frame Jacobian (6×n world-aligned, or a task's rows)")
    add_robot_arguments(p)
    p.add_argument(
        "--reference",
        choices=sorted(REFERENCES),
        default="world_aligned",
        help="frame the 6×n Jacobian is expressed in (default world_aligned)",
    )
    p.add_argument(
        "--task",
        choices=sorted(TASKS),
        help="also print the task Jacobian (planar robots default to 'planar', the 2×n of the "
        "chapter)",
    )
    p.set_defaults(handler=cmd_jacobian)


def _base(robot: Robot) -> str:
    return "floating" if robot.base_joint is not None else "fixed"


# -- commands ----------------------------------------------------------------------------------
def cmd_robots(args: argparse.Namespace) -> int:
    """``kinframe robots``: the bundled robots, then example-robot-data's."""
    rows: list[dict[str, Any]] = [
        {
            "name": spec.name,
            "source": "bundled",
            "default_frame": spec.default_frame,
            "planar": spec.planar,
            "description": spec.description,
            "chapter": spec.source,
        }
        for spec in BUNDLED.values()
    ]
    rows += [{"name": n, "source": "example-robot-data"} for n in example_robot_data_names()]
    unloadable = example_robot_data_unloadable()
    if args.json:
        print_json(rows)
        return 0
    print("Bundled chapter robots:")
    width = max(len(r["name"]) for r in rows)
    for r in rows:
        if r["source"] == "bundled":
            print(
                f"  {r['name']:<{width}}  {r['description']}  "
                f"[{r['chapter']}; frame {r['default_frame']}]"
            )
    erd = [r["name"] for r in rows if r["source"] != "bundled"]
    if erd:
        print("\nexample-robot-data robots:")
        line = " "
        for name in erd:
            if len(line) + len(name) > 96:
                print(line)
                line = " "
            line += " " + name
        print(line)
    for name, why in unloadable.items():
        print(f"  not loadable: {name} ({why})")
    print("\nAny URDF file path works too: kinframe fk path/to/robot.urdf")
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    """``kinframe info``: joint values, held joints, base, tool frames and frames."""
    from kinframe.structure import tool_frame_candidates

    robot = robot_from_args(args)
    values = value_table(robot)
    mimic = [
        {"name": j.name, "leader": j.leader, "ratio": j.scaling, "offset": j.offset}
        for j in robot.joints
        if j.kind == "mimic"
    ]
    held = held_json(robot, args)
    tools = tool_frame_candidates(robot.model)
    info = {
        "name": robot.name,
        "base": _base(robot),
        "base_joint": robot.base_joint,
        "n_values": robot.n_values,
        "joint_names": robot.value_names,
        "velocity_names": robot.velocity_names,
        "nq": robot.nq,
        "nv": robot.nv,
        "default_frame": robot.default_frame,
        "tool_frames": tools,
        "planar": robot.planar,
        # One row per joint value (kept under the old key "joints", with "type" = "kind").
        "joints": [{**row, "type": row["kind"]} for row in values],
        "mimic": mimic,
        "held": held,
        "held_by_default": bool(held) and args.held_by_default,
        "frames": robot.frame_names,
        "urdf": str(robot.urdf_path) if robot.urdf_path else None,
    }
    if args.json:
        print_json(info)
        return 0
    base = (
        f"floating base {robot.base_joint!r}"
        if robot.base_joint
        else "fixed base (--floating-base for a free-flyer)"
    )
    print(
        f"{robot.name}: {robot.n_values} joint value{'' if robot.n_values == 1 else 's'}, "
        f"{base}; default frame "
        f"{robot.default_frame!r}" + (" (planar)" if robot.planar else "")
    )
    if robot.urdf_path:
        print(f"  URDF: {robot.urdf_path}")
    if values:
        width = max(len(str(v["name"])) for v in values)
        print("  joint values (name, kind, unit, limits):")
        for v in values:
            limits = (
                f"[{v['lower']:.4f}, {v['upper']:.4f}]" if v["lower"] is not None else "unbounded"
            )
            print(f"    {v['name']:<{width}}  {v['kind']:<10} {v['unit']:<4} {limits}")
    else:
        print("  joint values: none (the robot has no moving joints)")
    for m in mimic:
        offset = f" {m['offset']:+g}" if m["offset"] else ""
        print(f"  mimic: {m['name']} = {m['ratio']:g} × {m['leader']}{offset} (follows its leader)")
    line = held_line(robot, args)
    if line:
        print(f"  {line}")
    print(f"  tool frames: {', '.join(tools)}")
    print(f"  Pinocchio: nq = {robot.nq}, nv = {robot.nv}")
    print("  frames: " + ", ".join(robot.frame_names))
    return 0


def cmd_fk(args: argparse.Namespace) -> int:
    """``kinframe fk``: the pose of a frame in the world frame."""
    robot, q = robot_and_q(args)
    frame, how = frame_of(robot, args)
    T = robot.fk(q, frame).copy()
    rpy = _rpy(T[:3, :3])
    if args.json:
        print_json(
            {
                "robot": robot.name,
                "frame": frame,
                "joint_names": robot.value_names,
                "q": args.values,
                "held": held_json(robot, args),
                "base": _base(robot),
                "pose": T,
                "position": T[:3, 3],
                "rotation": T[:3, :3],
                "rpy": rpy,
            }
        )
        return 0
    print(f"{robot.name}: frame {frame!r}{how} at {fmt_values(robot.value_names, args.values)}")
    _print_held(robot, args)
    print("T_world_frame =")
    print(fmt_matrix(T))
    print(f"position [m] = {fmt_vector(T[:3, 3])}")
    print(f"roll-pitch-yaw [rad] = {fmt_vector(rpy)}")
    return 0


def cmd_jacobian(args: argparse.Namespace) -> int:
    """``kinframe jacobian``: the 6×n frame Jacobian, and a task's rows."""
    robot, q = robot_and_q(args)
    frame, how = frame_of(robot, args)
    J = robot.jacobian(q, frame, args.reference).copy()
    task = args.task or robot.default_task()
    Jt = robot.task_jacobian(q, frame, task) if task != "full" else None
    columns = robot.velocity_names
    if args.json:
        out = {
            "robot": robot.name,
            "frame": frame,
            "joint_names": robot.value_names,
            "q": args.values,
            "held": held_json(robot, args),
            "reference": args.reference,
            "rows": list(ROWS),
            "columns": columns,
            "jacobian": J,
        }
        if Jt is not None:
            out["task"] = task
            out["task_rows"] = [ROWS[i] for i in TASKS[task]]
            out["task_jacobian"] = Jt
        print_json(out)
        return 0
    print(
        f"{robot.name}: Jacobian of frame {frame!r}{how} at "
        f"{fmt_values(robot.value_names, args.values)}"
    )
    _print_held(robot, args)
    print(f"6×{robot.nv} ({args.reference}; rows {' '.join(ROWS)}):")
    print(f"  columns: {', '.join(columns) or 'none'}{_columns_note(robot)}")
    print(fmt_matrix(J))
    if Jt is not None:
        rows = " ".join(ROWS[i] for i in TASKS[task])
        print(f"{task} task Jacobian ({Jt.shape[0]}×{Jt.shape[1]}; rows {rows}):")
        print(fmt_matrix(Jt))
        if Jt.shape[0] == Jt.shape[1]:
            print(f"det = {np.linalg.det(Jt):.6f}")
    return 0


def _columns_note(robot: Robot) -> str:
    """Why the Jacobian's columns are not the joint values' names, where they are not."""
    if robot.velocity_names == robot.value_names:
        return ""
    return (
        " (one per degree of freedom: a floating base's columns are its twist in the base "
        "frame, not the rates of its x … yaw values)"
    )


def _print_held(robot: Robot, args: argparse.Namespace) -> None:
    line = held_line(robot, args)
    if line:
        print(f"  {line}")


def _rpy(R: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    return pin.rpy.matrixToRpy(R)
