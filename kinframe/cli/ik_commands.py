"""``kinframe ik`` and ``kinframe metrics``: solve for joints; measure a posture's conditioning."""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

from kinframe.cli._format import (
    add_json_flag,
    cli_terms,
    fmt_matrix,
    fmt_values,
    fmt_vector,
    parse_number,
    parse_numbers,
    print_json,
)
from kinframe.cli.robot_options import (
    add_model_options,
    add_robot_arguments,
    base_moved,
    frame_of,
    held_json,
    held_line,
    parse_joint_values,
    robot_and_q,
    robot_from_args,
)
from kinframe.exceptions import KinframeError, UnreachableTargetError
from kinframe.ik import METHODS, Target, solve_ik
from kinframe.robot import TASKS, Robot


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "ik",
        help="inverse kinematics: joint values that put a frame at a world-frame target",
        description="Solve IK for a world-frame target. Closed forms give every solution within "
        "joint limits; numeric solvers the converged one. Exit code 3 when unreachable.",
    )
    p.add_argument("robot", metavar="ROBOT", help="bundled name, URDF path, or example-robot-data")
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


def _angle(text: str) -> float:
    try:
        return parse_number(text, "angle")
    except KinframeError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def build_target(robot: Robot, args: argparse.Namespace) -> Target:
    position = parse_numbers(args.target, "--target")
    if len(position) not in (2, 3):
        raise KinframeError(f"--target takes X Y [Z] in metres, got {len(position)} numbers")
    rpy = parse_numbers(args.rpy, "--rpy")
    if rpy is not None and (args.pitch is not None or args.roll is not None):
        raise KinframeError(
            "give the orientation either as --rpy or as the Rhino XR's --pitch/--roll, not both"
        )
    if rpy is None:
        rotation, phi = None, None
    elif robot.planar:
        if len(rpy) == 1:
            rpy = [0.0, 0.0, rpy[0]]
        if len(rpy) != 3 or abs(rpy[0]) > 1e-12 or abs(rpy[1]) > 1e-12:
            raise KinframeError(
                f"{robot.name} is planar: give --rpy YAW (the end orientation φ) or 0 0 YAW"
            )
        rotation, phi = None, rpy[2]
    else:
        if len(rpy) != 3:
            raise KinframeError(f"--rpy takes roll pitch yaw [rad], got {len(rpy)} numbers")
        rotation, phi = Target.from_rpy([0, 0, 0], rpy).rotation, None
    return Target(
        np.asarray(position), rotation=rotation, phi=phi, pitch=args.pitch, roll=args.roll
    )


def cmd_ik(args: argparse.Namespace) -> int:
    robot = robot_from_args(args)
    frame, how = frame_of(robot, args)
    robot.frame_id(frame)
    target = build_target(robot, args)
    values0 = parse_joint_values(robot, args.q0, "--q0")
    q0 = None if values0 is None else robot.q_from_values(values0)
    # The posture a floating base's motion is measured from: --q0, else where solvers start.
    q_start = robot.neutral() if q0 is None else q0
    if args.family is not None:
        from kinframe.ik import solution_family

        if args.family < 2:
            raise KinframeError("--family takes the number of samples, at least 2")
        result = solution_family(
            robot, target, frame, free_joint=args.free_joint, samples=args.family, q0=q0
        )
    else:
        options = {} if args.method in ("auto", "analytic") else {"seed": args.seed}
        if args.solutions is not None:
            if args.solutions < 1:
                raise KinframeError("--solutions takes a positive number of solutions")
            options = {"seed": args.seed, "n_solutions": args.solutions}
        result = solve_ik(robot, target, frame, method=args.method, q0=q0, **options)
    solutions = result.solutions
    family = not solutions and bool(result.details.get("family"))
    if family:  # a redundant goal: infinitely many solutions, of which the solver sampled some
        solutions = [np.asarray(q) for q in result.details["family"]]
    reachable = bool(solutions)
    shown = solutions if args.all else solutions[:1]
    checks = [robot.fk(q, frame).copy() for q in shown]
    # Solvers answer in Pinocchio's q; the command line answers in joint values.
    shown_values = [robot.values_from_q(q) for q in shown]
    moved = [base_moved(robot, q_start, q) for q in shown] if robot.base_joint else None
    if args.json:
        print_json(
            {
                "robot": robot.name,
                "frame": frame,
                "joint_names": robot.value_names,
                "held": held_json(robot, args),
                "q0": robot.values_from_q(q_start),
                "method": result.method,
                "reachable": reachable,
                "infinitely_many": family,
                "reason": cli_terms(result.reason) if result.reason else None,
                "target": {
                    "position": target.position,
                    "rotation": target.rotation,
                    "phi": target.phi,
                    "pitch": target.pitch,
                    "roll": target.roll,
                },
                "solutions": shown_values,
                "solution_count": None if family else len(solutions),
                "base_moved": moved,
                "fk_positions": [T[:3, 3] for T in checks],
                "position_error": result.position_error if result.solutions else None,
                "orientation_error": result.orientation_error if result.solutions else None,
                "details": {k: v for k, v in result.details.items() if k in _DETAILS},
                **_family_json(result),
                "iterations": result.iterations,
            }
        )
    else:
        _print_ik(robot, frame, target, result, solutions, shown, checks, family, how, moved, args)
        if args.method == "auto" and result.method not in ("analytic", "subproblem"):
            _closed_form_hint(robot, frame)
    if not reachable:
        raise UnreachableTargetError(
            f"{robot.name}: target {fmt_vector(target.position, 4)} m has no IK solution: "
            f"{result.reason}",
            reason=result.reason or "",
        )
    return 0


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
_DETAILS = ("orientation_residual", "waist_singular", "restarts", "stop")


def _family_json(result) -> dict:
    """``--family``: the sweep (free joint; samples requested, found, skipped and why)."""
    sweep = result.details.get("sweep")
    return {} if sweep is None else {"family": sweep.as_dict()}


def _print_ik(
    robot, frame, target, result, solutions, shown, checks, family, how, moved, args
) -> None:
    """The text answer: each solution in joint values against their names, its FK check, and
    how far a floating base moved."""
    count = (
        f"infinitely many solutions: {cli_terms(result.reason or '')}; a sample of {len(solutions)}"
        if family
        else f"{len(solutions)} solution{'s' if len(solutions) != 1 else ''}"
    )
    print(
        f"{robot.name}: IK of frame {frame!r}{how} to {fmt_vector(target.position, 4)} m "
        f"({result.method}, {count})"
    )
    line = held_line(robot, args)
    if line:
        print(f"  {line}")
    if result.details.get("sweep") is not None:  # --family: say what the sweep skipped
        print(f"  family: {result.details['sweep'].summary()}")
    names = robot.value_names
    goal_rotation = target.rotation
    if goal_rotation is None and target.phi is not None:
        goal_rotation = pin.exp3(np.array([0.0, 0.0, target.phi]))  # planar end orientation φ
    for k, (q, T) in enumerate(zip(shown, checks, strict=True)):
        error = float(np.linalg.norm(T[:3, 3] - target.position))
        print(f"  solution {k + 1}: {fmt_values(names, robot.values_from_q(q))}")
        check = f"    FK check: {frame} at {fmt_vector(T[:3, 3])} m, |error| = {error:.2e} m"
        if goal_rotation is not None:
            angle = float(np.linalg.norm(pin.log3(T[:3, :3].T @ goal_rotation)))
            check += f", rotation error {angle:.2e} rad"
        elif target.pitch is not None and k == 0 and result.solutions:
            check += f", pitch/roll error {result.orientation_error:.2e} rad"
        print(check)
        if moved:
            print(
                f"    base moved: {moved[k]['translation']:.4g} m, {moved[k]['rotation']:.4g} rad "
                f"from {'--q0' if args.q0 else 'the neutral pose'} ({robot.base_joint} is free "
                "with --floating-base; drop it, or --lock "
                f"{robot.base_joint}, to keep the base fixed)"
            )
    if len(shown) < len(solutions):
        print(f"  (+{len(solutions) - len(shown)} more: use --all)")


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
