"""``kinframe ik`` and ``kinframe metrics``: solve for joints; measure a posture's conditioning."""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from kinframe.cli.check_commands import (
    add_scene_options,
    checker_from_args,
    ik_collision_json,
    ik_collision_lines,
    scene_line,
)
from kinframe.cli.format import (
    fmt_matrix,
    fmt_values,
    fmt_vector,
    parse_number,
    parse_numbers,
    print_json,
)
from kinframe.cli.robot_options import (
    add_json_flag,
    add_model_options,
    add_robot_argument,
    add_robot_arguments,
    base_moved,
    frame_of,
    held_json,
    held_line,
    parse_joint_values,
    robot_and_q,
    robot_from_args,
)
from kinframe.collision import CollisionChecker
from kinframe.exceptions import KinframeError, UnreachableTargetError
from kinframe.ik import METHODS, IKReason, IKResult, Target, closed_form_solver, solve_ik
from kinframe.ik.analytic.planar import planar_target
from kinframe.ik.analytic.rhino import RhinoTarget, RhinoXRSolver, rhino_target
from kinframe.ik.inputs import IKInput, IKInputError
from kinframe.robot import TASKS, Robot


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "ik",
        help="inverse kinematics: joint values that put a frame at a world-frame target",
        description="Solve IK for a world-frame target. Closed forms give every solution within "
        "joint limits; numeric solvers the converged one. With --scene, no solution collides: "
        "closed forms drop the colliding branches, numeric solvers restart. Exit code 3 when "
        "unreachable (or every solution collides).",
    )
    add_robot_argument(p)
    p.add_argument(
        "--target",
        nargs="+",
        required=True,
        metavar="X",
        help="target position X Y [Z] in metres, world frame (planar robots: X Y)",
    )
    p.add_argument(
        "--rpy",
        nargs="+",
        metavar="A",
        help="target orientation roll pitch yaw [rad]; for a planar robot give only the yaw "
        "(the end orientation φ), or R P Y with R = P = 0",
    )
    p.add_argument("--pitch", type=_angle, help="Rhino XR: gripper pitch [rad] (see rhino_xr IK)")
    p.add_argument("--roll", type=_angle, help="Rhino XR: gripper roll [rad]")
    p.add_argument("--frame", help="frame to place (default: the robot's end effector)")
    p.add_argument("--method", choices=METHODS, default="auto", help="solver (default auto)")
    p.add_argument(
        "--q0",
        nargs="+",
        metavar="Q",
        help="initial guess / reference posture in joint values, like --q: one per joint value "
        "name, or NAME=VALUE pairs (default: neutral)",
    )
    p.add_argument("--all", action="store_true", help="print every solution, not just the best")
    p.add_argument(
        "--solutions",
        type=int,
        metavar="K",
        help="numeric solvers: look for K distinct solutions (from different restarts)",
    )
    p.add_argument(
        "--family",
        type=int,
        metavar="N",
        help="redundant arms: N solutions spread over the self-motion, sweeping a free joint",
    )
    p.add_argument("--free-joint", help="with --family: the joint to sweep (default: automatic)")
    p.add_argument("--seed", type=int, default=0, help="seed of numeric restarts (default 0)")
    add_scene_options(p)
    add_model_options(p)
    add_json_flag(p)
    p.set_defaults(handler=cmd_ik)

    p = sub.add_parser(
        "metrics", help="conditioning of a posture: σ, κ, manipulability, ellipsoids"
    )
    add_robot_arguments(p, with_json=False)
    p.add_argument(
        "--task",
        choices=sorted(TASKS),
        help="task rows of the Jacobian (default: planar for planar robots, full otherwise)",
    )
    add_json_flag(p)
    p.set_defaults(handler=cmd_metrics)


#: How ``kinframe ik`` names the inputs of an IK call in its messages: by its own options.
OPTION_NAMES: Mapping[IKInput, str] = MappingProxyType(
    {
        IKInput.POSITION: "--target",
        IKInput.ROTATION: "--rpy",
        IKInput.PHI: "--rpy YAW",
        IKInput.PITCH: "--pitch",
        IKInput.NUMERIC_METHOD: "--method dls (or sr, pinv)",
    }
)


def _angle(text: str) -> float:
    try:
        return parse_number(text, "angle")
    except KinframeError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def build_target(robot: Robot, frame: str, args: argparse.Namespace) -> Target:
    """The goal of ``--target`` with ``--rpy`` (a planar robot's yaw is its end orientation φ)
    or the Rhino XR's ``--pitch``/``--roll``."""
    position = parse_numbers(args.target, "--target")
    if len(position) not in (2, 3):
        raise KinframeError(f"--target takes X Y [Z] in metres, got {len(position)} numbers")
    rpy = parse_numbers(args.rpy, "--rpy")
    gripper = args.pitch is not None or args.roll is not None
    if rpy is not None and gripper:
        raise KinframeError(
            "give the orientation either as --rpy or as the Rhino XR's --pitch/--roll, not both"
        )
    if gripper:
        _check_gripper_goal(robot, frame, args.method)
        return rhino_target(position, args.pitch, args.roll)
    if rpy is None:
        return Target(np.asarray(position))
    if robot.planar:
        if len(rpy) == 1:
            rpy = [0.0, 0.0, rpy[0]]
        if len(rpy) != 3 or abs(rpy[0]) > 1e-12 or abs(rpy[1]) > 1e-12:
            raise KinframeError(
                f"{robot.name} is planar: give --rpy YAW (the end orientation φ) or 0 0 YAW"
            )
        return planar_target(position, rpy[2])
    if len(rpy) != 3:
        raise KinframeError(f"--rpy takes roll pitch yaw [rad], got {len(rpy)} numbers")
    return Target.from_rpy(position, rpy)


def _check_gripper_goal(robot: Robot, frame: str, method: str) -> None:
    """``--pitch``/``--roll`` are the Rhino XR's: refuse them for another robot or solver."""
    if robot.planar:
        raise KinframeError(
            f"{robot.name}: --pitch/--roll describe the Rhino XR gripper; give a planar "
            "robot's end orientation as --rpy YAW [rad]"
        )
    if not isinstance(closed_form_solver(robot, frame), RhinoXRSolver):
        raise KinframeError(
            f"{robot.name}: --pitch/--roll describe the Rhino XR gripper; give the orientation "
            "as --rpy ROLL PITCH YAW [rad]"
        )
    if method not in ("auto", "analytic"):
        raise KinframeError(
            f"--pitch/--roll goals are solved by the Rhino XR's closed form (--method auto or "
            f"analytic); with --method {method} give the orientation as --rpy"
        )


@dataclass(frozen=True)
class _Answer:
    """What ``kinframe ik`` answers: the solver's result and what the command shows of it.

    Attributes:
        solutions: the result's solutions, or for a redundant goal the samples of its family.
        family: the goal is redundant (infinitely many solutions, sampled by ``solutions``).
        shown: the solutions printed (every one with ``--all``, else the best).
        checks: the FK pose of ``frame`` at each shown solution.
        moved: how far a floating base moved for each shown solution (``None`` without one).
        checker: the collision checker of ``--scene``/``--padding`` (``None``: not checked).
    """

    robot: Robot
    frame: str
    target: Target
    result: IKResult
    solutions: list[np.ndarray]
    family: bool
    shown: list[np.ndarray]
    checks: list[np.ndarray]
    moved: list[dict[str, float] | None] | None
    checker: CollisionChecker | None


def cmd_ik(args: argparse.Namespace) -> int:
    try:
        return _ik(args)
    except IKInputError as exc:  # said in this command's terms: its options, not the API's
        raise KinframeError(exc.render(OPTION_NAMES)) from None


def _ik(args: argparse.Namespace) -> int:
    robot = robot_from_args(args)
    frame, how = frame_of(robot, args)
    robot.frame_id(frame)
    target = build_target(robot, frame, args)
    values0 = parse_joint_values(robot, args.q0, "--q0")
    q0 = None if values0 is None else robot.q_from_values(values0)
    # The posture a floating base's motion is measured from: --q0, else where solvers start.
    q_start = robot.neutral() if q0 is None else q0
    checker = checker_from_args(robot, args)
    result = _solve(robot, target, frame, q0, args, checker)
    # A redundant goal (infinitely many solutions): the solver's samples of the family stand in.
    family = not result.solutions and result.reason is IKReason.SINGULAR and bool(result.family)
    solutions = list(result.family) if family else list(result.solutions)
    shown = solutions if args.all else solutions[:1]
    answer = _Answer(
        robot,
        frame,
        target,
        result,
        solutions,
        family,
        shown,
        checks=[robot.fk(q, frame).copy() for q in shown],
        moved=[base_moved(robot, q_start, q) for q in shown] if robot.base_joint else None,
        checker=checker,
    )
    if args.json:
        print_json(_answer_json(answer, q_start, args))
    else:
        _print_ik(answer, how, args)
        if args.method == "auto" and result.method not in ("analytic", "subproblem"):
            _closed_form_hint(robot, frame)
    if not answer.solutions:
        raise UnreachableTargetError(
            f"{robot.name}: target {fmt_vector(target.position, 4)} m has no IK solution: "
            f"{result.describe(OPTION_NAMES)}",
            reason=result.reason.value if result.reason else "",
        )
    return 0


def _solve(  # noqa: PLR0913  the pieces _ik has parsed, handed over
    robot: Robot,
    target: Target,
    frame: str,
    q0: np.ndarray | None,
    args: argparse.Namespace,
    checker: CollisionChecker | None,
) -> IKResult:
    if args.family is not None:
        from kinframe.ik import solution_family

        if checker is not None:
            raise KinframeError(
                "--family samples the self-motion without collision checks: drop --scene and "
                "--padding, or ask for one collision-free solution without --family"
            )
        if args.family < 2:
            raise KinframeError("--family takes the number of samples, at least 2")
        return solution_family(
            robot, target, frame, free_joint=args.free_joint, samples=args.family, q0=q0
        )
    options: dict[str, int] = {} if args.method in ("auto", "analytic") else {"seed": args.seed}
    if args.solutions is not None:
        if args.solutions < 1:
            raise KinframeError("--solutions takes a positive number of solutions")
        options = {"seed": args.seed, "n_solutions": args.solutions}
    return solve_ik(robot, target, frame, method=args.method, q0=q0, scene=checker, **options)


def _target_json(robot: Robot, target: Target) -> dict:
    """The goal as the JSON contract has it: a planar robot's orientation as φ, the Rhino
    XR's as pitch and roll."""
    rotation, phi = target.rotation, None
    if robot.planar and rotation is not None:
        phi = math.atan2(rotation[1, 0], rotation[0, 0])
        rotation = None
    pitch, roll = (target.pitch, target.roll) if isinstance(target, RhinoTarget) else (None, None)
    return {
        "position": target.position,
        "rotation": rotation,
        "phi": phi,
        "pitch": pitch,
        "roll": roll,
    }


def _answer_json(answer: _Answer, q_start: np.ndarray, args: argparse.Namespace) -> dict:
    robot, result = answer.robot, answer.result
    details = {k: result.details[k] for k in _DETAILS if k in result.details}
    if result.stop is not None:
        details.update(restarts=result.restarts, stop=result.stop.value)
    sweep = result.details.get("sweep")
    return {
        "robot": robot.name,
        "frame": answer.frame,
        "joint_names": robot.value_names,
        "held": held_json(robot, args),
        "q0": robot.values_from_q(q_start),
        "method": result.method,
        "reachable": bool(answer.solutions),
        "infinitely_many": answer.family,
        "reason": result.describe(OPTION_NAMES) or None,
        "reason_code": result.reason.name.lower() if result.reason else None,
        "target": _target_json(robot, answer.target),
        # Solvers answer in Pinocchio's q; the command line answers in joint values.
        "solutions": [robot.values_from_q(q) for q in answer.shown],
        "solution_count": None if answer.family else len(answer.solutions),
        "base_moved": answer.moved,
        "fk_positions": [T[:3, 3] for T in answer.checks],
        "position_error": result.position_error if result.solutions else None,
        "orientation_error": result.orientation_error if result.solutions else None,
        "details": details,
        **({} if sweep is None else {"family": sweep.as_dict()}),
        "iterations": result.iterations,
        "collision": (
            None
            if answer.checker is None
            else ik_collision_json(robot, answer.checker, result.colliding)
        ),
    }


def _closed_form_hint(robot, frame: str) -> None:
    """Say so when a numeric answer stands in for every closed-form solution of a 6R arm
    only because the optional backend is missing."""
    from kinframe.ik.analytic import NoClosedFormError
    from kinframe.ik.subproblem import EXTRA, backend_available, chain_geometry

    if backend_available():
        return
    try:
        chain_geometry(robot, frame)
    except NoClosedFormError:
        return
    print(
        f"  note: {robot.name} is a 6R arm; for every closed-form solution (up to 8) install "
        f"the backend: pip install 'kinframe[{EXTRA}]'"
    )


#: Solver details worth printing in JSON (the rest are solver internals).
_DETAILS = ("orientation_residual", "waist_singular")


def _print_ik(answer: _Answer, how: str, args: argparse.Namespace) -> None:
    """The text answer: each solution in joint values against their names, its FK check, and
    how far a floating base moved."""
    robot, frame, target, result = answer.robot, answer.frame, answer.target, answer.result
    n = len(answer.solutions)
    count = (
        f"infinitely many solutions: {result.describe(OPTION_NAMES)}; a sample of {n}"
        if answer.family
        else f"{n} solution{'s' if n != 1 else ''}"
    )
    print(
        f"{robot.name}: IK of frame {frame!r}{how} to {fmt_vector(target.position, 4)} m "
        f"({result.method}, {count})"
    )
    line = held_line(robot, args)
    if line:
        print(f"  {line}")
    if answer.checker is not None:
        print(f"  {scene_line(robot, answer.checker)}")
        for text in ik_collision_lines(robot, result, args.all):
            print(f"  {text}")
    if result.details.get("sweep") is not None:  # --family: say what the sweep skipped
        print(f"  family: {result.details['sweep'].summary()}")
    for k, (q, T) in enumerate(zip(answer.shown, answer.checks, strict=True)):
        print(f"  solution {k + 1}: {fmt_values(robot.value_names, robot.values_from_q(q))}")
        print(f"    {_fk_check(answer, k, T)}")
        if answer.moved:
            moved = answer.moved[k] or {}
            print(
                f"    base moved: {moved['translation']:.4g} m, {moved['rotation']:.4g} rad "
                f"from {'--q0' if args.q0 else 'the neutral pose'} ({robot.base_joint} is free "
                "with --floating-base; drop it, or --lock "
                f"{robot.base_joint}, to keep the base fixed)"
            )
    if len(answer.shown) < n:
        print(f"  (+{n - len(answer.shown)} more: use --all)")


def _fk_check(answer: _Answer, k: int, T: np.ndarray) -> str:
    """The FK check line of the ``k``-th shown solution, whose pose of the frame is ``T``."""
    target, result = answer.target, answer.result
    error = float(np.linalg.norm(T[:3, 3] - target.position))
    check = f"FK check: {answer.frame} at {fmt_vector(T[:3, 3])} m, |error| = {error:.2e} m"
    if target.rotation is not None:
        angle = float(np.linalg.norm(pin.log3(T[:3, :3].T @ target.rotation)))
        check += f", rotation error {angle:.2e} rad"
    elif target.has_orientation and k == 0 and result.solutions:  # the Rhino's pitch/roll
        check += f", pitch/roll error {result.orientation_error:.2e} rad"
    return check


def cmd_metrics(args: argparse.Namespace) -> int:
    from kinframe import metrics

    robot, q = robot_and_q(args)
    if robot.nv == 0:
        raise KinframeError(f"{robot.name} has no joints: there is no Jacobian to condition")
    frame, how = frame_of(robot, args)
    task = metrics.resolve_task(robot, args.task)
    c = metrics.conditioning(robot, q, frame, task)
    grad = metrics.manipulability_gradient(robot, q, frame, task)
    values, vectors = metrics.jjt_eigen(robot.task_jacobian(q, frame, task))
    if args.json:
        print_json(
            {
                "robot": robot.name,
                "frame": frame,
                "task": task,
                "joint_names": robot.value_names,
                "q": args.values,
                "held": held_json(robot, args),
                "singular_values": c.singular_values,
                "min_singular_value": c.min_singular_value,
                "condition_number": _finite_or_none(c.condition_number),
                "inverse_condition_number": c.inverse_condition_number,
                "manipulability": c.manipulability,
                # One entry per Jacobian column (velocity_names): the joint values' names,
                # but a floating base's columns are its twist, not the rates of x … yaw.
                "manipulability_gradient": grad,
                "gradient_columns": robot.velocity_names,
                "jjt_eigenvalues": values,
                "jjt_eigenvectors": vectors,
                "velocity_ellipsoid": {"axes": c.velocity.axes, "radii": c.velocity.radii},
                "force_ellipsoid": {
                    "axes": c.force.axes,
                    "radii": [_finite_or_none(r) for r in c.force.radii],
                },
            }
        )
        return 0
    print(
        f"{robot.name}: conditioning of frame {frame!r}{how}, {task} task, at "
        f"{fmt_values(robot.value_names, args.values)}"
    )
    line = held_line(robot, args)
    if line:
        print(f"  {line}")
    print(f"  singular values σ      = {fmt_vector(c.singular_values)}")
    print(
        f"  condition number κ     = {c.condition_number:.6g}  (1/κ = "
        f"{c.inverse_condition_number:.6f}, Eq. 3.22)"
    )
    print(f"  manipulability √det(JJᵀ) = {c.manipulability:.6f}")
    columns = ", ".join(robot.velocity_names)
    if robot.velocity_names == robot.value_names:
        print(f"  ∂manipulability/∂q     = {fmt_vector(grad)}")
    else:  # a floating base: its columns are the base's twist, not rates of x … yaw
        print(
            f"  ∂manipulability/∂v     = {fmt_vector(grad)}  (per Jacobian column: {columns}; "
            "the base's are its twist in the base frame)"
        )
    print(f"  eigenvalues of JJᵀ     = {fmt_vector(values)}")
    print("  eigenvectors of JJᵀ (columns):")
    print(fmt_matrix(vectors, indent="    "))
    return 0


def _finite_or_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None
