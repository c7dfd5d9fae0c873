"""``kinframe trajectory``: a timed joint motion through waypoints, saved for ``kinframe view``.

``kinframe trajectory ROBOT --waypoint Q… --waypoint Q… [--max-velocity V…]
--max-acceleration A… [--max-jerk J…] [--method auto|toppra|ruckig] [--rate HZ] --out FILE.npz
[--json]`` plans with :func:`kinframe.motion.joint_trajectory`, prints the duration, the time
at each waypoint and each joint's peak velocity, and saves the samples as a
:class:`kinframe.trajectory.Trajectory` (``kinframe view ROBOT --trajectory FILE.npz`` plays it).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from kinframe.cli.format import fmt_vector, parse_numbers, print_json
from kinframe.cli.robot_options import (
    add_robot_arguments,
    held_json,
    held_line,
    parse_joint_values,
    robot_from_args,
)
from kinframe.exceptions import KinframeError
from kinframe.motion.joint import METHODS, JointTrajectory, joint_trajectory
from kinframe.robot import Robot

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``trajectory`` command."""
    p = sub.add_parser(
        "trajectory",
        help="a timed joint motion through waypoints, within velocity/acceleration limits",
        description="Plan a motion from rest to rest through the --waypoint configurations "
        "(every joint starting and finishing together), print its duration and peak "
        "velocities, and save it for `kinframe view ROBOT --trajectory FILE.npz`.",
    )
    add_robot_arguments(p, with_q=False, with_frame=True)
    p.add_argument(
        "--waypoint",
        action="append",
        nargs="+",
        required=True,
        metavar="Q",
        help="a waypoint in joint values [rad or m] (like --q: numbers or NAME=VALUE pairs, the "
        "rest at neutral); repeat it, in order, at least twice for a motion",
    )
    for name, unit, extra in (
        ("velocity", "rad/s or m/s", "default: the URDF's velocity limits"),
        ("acceleration", "rad/s² or m/s²", "required: URDFs carry none"),
        ("jerk", "rad/s³ or m/s³", "default: unbounded; a jerk limit plans with ruckig"),
    ):
        p.add_argument(
            f"--max-{name}",
            nargs="+",
            metavar="X",
            help=f"{name} limit [{unit}]: one value for every joint or one per joint ({extra})",
        )
    p.add_argument(
        "--method",
        choices=METHODS,
        default="auto",
        help="toppra: a smooth spline through the waypoints, timed optimally; ruckig: "
        "straight jerk-limited segments stopping at each waypoint; auto (default): ruckig for "
        "two waypoints or a jerk limit, toppra otherwise",
    )
    p.add_argument(
        "--rate",
        type=float,
        default=100.0,
        metavar="HZ",
        help="sampling rate of the saved trajectory [Hz] (default 100)",
    )
    p.add_argument(
        "--out", type=Path, required=True, metavar="FILE.npz", help="where to save the samples"
    )
    p.set_defaults(handler=cmd_trajectory)


def _limit(tokens: list[str] | None, option: str) -> float | list[float] | None:
    values = parse_numbers(tokens, option)
    if values is None:
        return None
    return values[0] if len(values) == 1 else values


def cmd_trajectory(args: argparse.Namespace) -> int:
    robot = robot_from_args(args)
    if args.rate <= 0 or not np.isfinite(args.rate):
        raise KinframeError(f"--rate must be a positive number of Hz, got {args.rate:g}")
    waypoints = []
    for k, tokens in enumerate(args.waypoint):
        values = parse_joint_values(robot, tokens, f"--waypoint {k}")
        waypoints.append(values)
    traj = joint_trajectory(
        robot,
        np.array(waypoints),
        max_velocity=_limit(args.max_velocity, "--max-velocity"),
        max_acceleration=_limit(args.max_acceleration, "--max-acceleration"),
        max_jerk=_limit(args.max_jerk, "--max-jerk"),
        method=args.method,
    )
    saved = traj.to_trajectory(robot, args.rate, args.frame)
    try:
        path = saved.save(args.out)
    except OSError as exc:
        raise KinframeError(f"--out {args.out}: cannot write it ({exc})") from None
    if args.json:
        print_json(_trajectory_json(robot, args, traj, path, len(saved)))
    else:
        _print_trajectory(robot, args, traj, path, len(saved))
    return 0


def _trajectory_json(
    robot: Robot, args: argparse.Namespace, traj: JointTrajectory, path: Path, n: int
) -> dict[str, Any]:
    """``duration`` [s], ``waypoint_times`` [s], ``peak_velocity`` (joint → [rad/s or m/s]),
    ``limits`` (per joint, ``jerk`` null when unbounded), ``method``, ``samples``, ``rate``
    [Hz], ``out`` (the saved file) and ``held``."""
    limits = traj.limits
    return {
        "robot": robot.name,
        "joints": list(traj.joint_names),
        "method": traj.method,
        "duration": traj.duration,
        "waypoints": traj.waypoints,
        "waypoint_times": traj.waypoint_times,
        "peak_velocity": dict(zip(traj.joint_names, traj.peak_velocity.tolist(), strict=True)),
        "limits": {
            "velocity": limits.velocity,
            "acceleration": limits.acceleration,
            "jerk": None if limits.jerk is None else limits.jerk,
        },
        "rate": args.rate,
        "samples": n,
        "out": str(path),
        "held": held_json(robot, args),
    }


def _print_trajectory(
    robot: Robot, args: argparse.Namespace, traj: JointTrajectory, path: Path, n: int
) -> None:
    print(
        f"trajectory of {robot.name}: {len(traj.waypoints)} waypoints, {traj.method}, "
        f"duration {traj.duration:.4f} s"
    )
    print(f"waypoint times [s]: {fmt_vector(traj.waypoint_times, 4)}")
    print("peak velocity (of the limit):")
    width = max((len(name) for name in traj.joint_names), default=0)
    for name, peak, limit in zip(
        traj.joint_names, traj.peak_velocity, traj.limits.velocity, strict=True
    ):
        print(f"  {name:<{width}}  {peak:.4f} / {limit:.4g}  ({100 * peak / limit:.0f}%)")
    line = held_line(robot, args)
    if line:
        print(line)
    print(f"saved {n} samples at {args.rate:g} Hz to {path}")
    print(f"play it: kinframe view {args.robot} --trajectory {path}")
