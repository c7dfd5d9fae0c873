"""``kinframe plot | workspace | offline``: the chapter's figures, workspaces, off-line IK models.

* ``kinframe plot NAME [--out PNG]`` draws a figure of the chapter (``kinframe plot --help``
  lists them); ``kinframe plot all --out-dir DIR`` draws every one.
* ``kinframe workspace ROBOT`` samples a reachable workspace: boundary radii for planar robots,
  a voxel grid for the others, on all cores (``--workers 0``) or a Dask cluster.
* ``kinframe offline build ROBOT --out MODEL.npz`` builds the maximum-manipulability off-line IK
  model of a planar robot (Figure 3.1) within the joint limits (``--ignore-limits``: the
  chapter's limit-free model), locally or on Dask (``--scheduler tcp://host:8786``);
  ``kinframe offline query MODEL.npz --target X Y [--refine]`` answers a query from it.

Count options (``--samples``, ``--chunk``) take integers written either way: ``1000000`` or
``1e6`` (:func:`parse_count`).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from kinframe.cli.format import fmt_vector, parse_numbers, print_json
from kinframe.cli.robot_options import (
    add_json_flag,
    add_model_options,
    add_robot_argument,
    held_json,
    held_line,
    robot_from_args,
)
from kinframe.exceptions import KinframeError
from kinframe.robot import load_robot

__all__ = ["parse_count", "register"]


def parse_count(text: str) -> int:
    """A positive count from the command line: ``200000``, ``2e5``, ``2.5e5`` or ``1_000``.

    Scientific notation is accepted when its value is a whole number, as the help texts write
    their defaults ("(default 1e6)").

    Raises:
        argparse.ArgumentTypeError: not a number, not whole, or not positive (argparse prints
            it as one line naming the option).
    """
    text = str(text).strip()
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a count (give a whole number such as 200000 or 2e5)"
        ) from None
    if not math.isfinite(value) or value != math.floor(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number (e.g. 200000 or 2e5)")
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: a count must be at least 1")
    return int(value)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``plot``, ``workspace`` and ``offline`` commands."""
    from kinframe.plots import FIGURES

    listing = "\n".join(f"  {name:<9} {desc}" for name, (_, _, desc) in FIGURES.items())
    p = sub.add_parser(
        "plot",
        help="draw a figure of the chapter as a PNG",
        description="Draw one of the chapter's figures (matplotlib, Agg) and write it as a PNG.",
        epilog=f"figures:\n{listing}\n  all       every figure, into --out-dir",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("figure", choices=[*FIGURES, "all"], metavar="FIGURE", help="figure name")
    p.add_argument("--out", type=Path, help="PNG to write (default: FIGURE.png in --out-dir)")
    p.add_argument("--out-dir", type=Path, default=Path("."), help="folder (default: .)")
    p.add_argument("--samples", type=parse_count, help="sample count of sampled figures")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--dpi", type=int, default=130, help="PNG resolution (default 130)")
    p.set_defaults(handler=cmd_plot)

    p = sub.add_parser(
        "workspace",
        help="sample a robot's reachable workspace (radii or voxels)",
        description="Sample configurations within the joint limits and summarise the reachable "
        "workspace of a frame: boundary radii for planar robots, a voxel grid otherwise.",
    )
    add_robot_argument(p)
    p.add_argument("--frame", help="frame (default: the robot's end effector)")
    p.add_argument(
        "--samples", type=parse_count, default=200_000, help="configurations (default 2e5)"
    )
    p.add_argument("--voxel", type=float, default=0.05, help="voxel edge [m] (default 0.05)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, help="processes (0: one per core; default: this one)")
    p.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")
    p.add_argument(
        "--ignore-limits", action="store_true", help="revolute joints span [−π, π) instead"
    )
    add_model_options(p)
    add_json_flag(p)
    p.set_defaults(handler=cmd_workspace)

    p = sub.add_parser("offline", help="maximum-manipulability off-line IK models (Figure 3.1)")
    offline = p.add_subparsers(dest="offline_command", metavar="ACTION")
    offline.required = True
    b = offline.add_parser(
        "build",
        help="build a model of a planar robot and save it as .npz",
        description="Sample configurations, keep the most manipulable one per grid cell, and "
        "save the model. Chunks run here, on --workers processes, or on a Dask cluster.",
    )
    b.add_argument("robot", metavar="ROBOT", help="a planar robot, e.g. utah_mit_finger")
    b.add_argument("--out", type=Path, required=True, help="model file (.npz)")
    b.add_argument("--frame", help="modelled frame (default: the robot's end effector)")
    b.add_argument("--cell", type=float, default=0.001, help="cell edge [m] (default 0.001)")
    b.add_argument(
        "--samples", type=parse_count, default=1_000_000, help="configurations (default 1e6)"
    )
    b.add_argument(
        "--chunk", type=parse_count, default=1 << 16, help="samples per chunk (default 65536)"
    )
    b.add_argument("--seed", type=int, default=0)
    limits = b.add_mutually_exclusive_group()
    limits.add_argument(
        "--ignore-limits",
        action="store_true",
        help="the chapter's Figure 3.1: revolute joints span [−π, π), so answers may lie "
        "outside the joint limits (recorded in the model; queries flag them)",
    )
    # The default since the models respect the limits; still accepted from older scripts.
    limits.add_argument("--respect-limits", action="store_true", help=argparse.SUPPRESS)
    b.add_argument("--workers", type=int, help="local processes (0: one per core)")
    b.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")
    b.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_json_flag(b)
    b.set_defaults(handler=cmd_offline_build)
    q = offline.add_parser("query", help="look up the stored configuration of a position")
    q.add_argument("model", type=Path, metavar="MODEL", help="model file (.npz)")
    q.add_argument("--target", nargs="+", required=True, metavar="XY", help="x y [m]")
    q.add_argument(
        "--refine",
        action="store_true",
        help="the most manipulable configuration exactly at the point within the joint limits "
        "(and the limit-free optimum); exit 3 when the limits allow none",
    )
    add_json_flag(q)
    q.set_defaults(handler=cmd_offline_query)


def cmd_plot(args: argparse.Namespace) -> int:
    from kinframe.plots import FIGURES, render

    names = list(FIGURES) if args.figure == "all" else [args.figure]
    if args.figure == "all" and args.out is not None:
        raise KinframeError("plot all writes one file per figure: give --out-dir, not --out")
    for name in names:
        out = args.out if args.out is not None else args.out_dir / f"{name}.png"
        start = time.perf_counter()
        render(name, out, samples=args.samples, seed=args.seed, dpi=args.dpi)
        print(f"{name}: wrote {out} ({time.perf_counter() - start:.1f} s)")
    return 0


def cmd_workspace(args: argparse.Namespace) -> int:
    from kinframe import workspace as ws

    robot = robot_from_args(args)  # --floating-base, --lock, --package-dir as everywhere
    if robot.base_joint is not None:
        raise KinframeError(
            f"{robot.name}: with --floating-base the base goes anywhere, so the workspace is "
            "unbounded; leave --floating-base out to sample it relative to the base"
        )
    frame = args.frame or robot.default_frame
    limits = not args.ignore_limits
    start = time.perf_counter()
    planar = ws.has_planar_closed_form(robot, frame)
    if planar:
        w = ws.planar_workspace(
            robot, frame, n_samples=args.samples, seed=args.seed, respect_limits=limits
        )
        out = {
            "robot": robot.name,
            "frame": frame,
            "samples": args.samples,
            "planar": True,
            "centre": w.centre,
            "outer_radius": w.outer_radius,
            "inner_radius": w.inner_radius,
        }
    else:
        grid = ws.voxel_workspace(
            robot,
            args.voxel,
            frame,
            n_samples=args.samples,
            seed=args.seed,
            respect_limits=limits,
            workers=args.workers,
            scheduler=args.scheduler,
        )
        centers = grid.centers()
        out = {
            "robot": robot.name,
            "frame": frame,
            "samples": args.samples,
            "planar": False,
            "voxel_size": grid.voxel_size,
            "occupied_voxels": grid.n_occupied,
            "volume": grid.volume,
            "bounds": [centers.min(axis=0), centers.max(axis=0)],
        }
    out["seconds"] = time.perf_counter() - start
    out["held"] = held_json(robot, args)
    if args.json:
        print_json(out)
        return 0
    print(f"{robot.name}: reachable workspace of {frame!r} from {args.samples:,} samples")
    if held_line(robot, args):
        print(f"  {held_line(robot, args)}")
    if planar:
        print(
            f"  radii around the first joint {fmt_vector(out['centre'], 4)}: "
            f"{out['inner_radius']:.6f} … {out['outer_radius']:.6f} m"
        )
    else:
        lo, hi = out["bounds"]
        print(
            f"  {out['occupied_voxels']} voxels of {grid.voxel_size:g} m occupied, "
            f"volume ≈ {out['volume']:.4f} m³"
        )
        print(f"  voxel centres span {fmt_vector(lo, 3)} … {fmt_vector(hi, 3)} m")
    print(f"  {out['seconds']:.2f} s")
    return 0


def cmd_offline_build(args: argparse.Namespace) -> int:
    from kinframe.offline import build_manipulability_model

    robot = load_robot(args.robot)
    start = time.perf_counter()
    model = build_manipulability_model(
        robot,
        args.frame,
        cell_size=args.cell,
        n_samples=args.samples,
        seed=args.seed,
        respect_limits=not args.ignore_limits,
        chunk_size=args.chunk,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
    )
    path = model.save(args.out)
    centre, best, _ = model.best()
    out = {
        "model": str(path),
        "robot": model.robot,
        "frame": model.frame,
        "respect_limits": model.respect_limits,
        "cells": list(model.shape),
        "covered_cells": int(model.covered.sum()),
        "best_position": centre,
        "best_manipulability": best,
        "seconds": time.perf_counter() - start,
    }
    if args.json:
        print_json(out)
        return 0
    limits = (
        "within the joint limits"
        if model.respect_limits
        else "joint limits ignored (the chapter's Figure 3.1)"
    )
    print(
        f"wrote {path}: {model.robot} {model.frame}, {model.shape[0]}×{model.shape[1]} cells "
        f"of {model.cell_size:g} m, {out['covered_cells']} reached {limits}, "
        f"{args.samples:,} samples in {out['seconds']:.1f} s"
    )
    print(f"  most manipulable cell at {fmt_vector(centre, 4)} m: p = {best:.6g}")
    return 0


def cmd_offline_query(args: argparse.Namespace) -> int:
    from kinframe.cli import EXIT_ERROR, EXIT_UNREACHABLE
    from kinframe.offline import load_model

    model = load_model(args.model)
    xy = parse_numbers(args.target, "--target")
    if xy is None or len(xy) != 2:
        raise KinframeError(f"--target takes x y [m], got {xy}")
    x, y = xy
    q = model.query(x, y)
    violations = model.limit_violations(q)
    out = {
        "robot": model.robot,
        "frame": model.frame,
        "joint_names": list(model.joint_names),
        "respect_limits": model.respect_limits,
        "target": xy,
        "q": q,
        "manipulability": float(model.values(np.array([xy]))[0]),
        "within_limits": not violations,
        "limit_violations": violations,
    }
    result = None
    if args.refine:
        result = model.refine(load_robot(model.robot), x, y)
        free_q = result.limit_free_q
        out["refined"] = {
            "success": result.success,
            "q": result.solutions[0] if result.solutions else None,
            "position_error": result.position_error,
            "manipulability": result.manipulability,
            "at_limits": list(result.at_limits),
            "optimal": result.optimal,
            "stationarity": result.stationarity,
            "limit_free": {
                "q": free_q,
                "manipulability": result.limit_free_manipulability,
                "within_limits": None if free_q is None else model.within_limits(free_q),
            },
            "reason": result.reason,
        }
    if args.json:
        print_json(out)
    else:
        _print_query(model, (x, y), q, out, result)
    if result is not None and not result.success:
        print(f"kinframe: refinement failed: {result.reason}", file=sys.stderr)
        return EXIT_UNREACHABLE if not result.reachable else EXIT_ERROR
    return 0


def _print_query(model, point: tuple[float, float], q: np.ndarray, out: dict, result) -> None:
    x, y = point
    names = ", ".join(model.joint_names)
    print(
        f"{model.robot} {model.frame} at ({x:g}, {y:g}) m: q = {fmt_vector(q)}  ({names}), "
        f"cell manipulability {out['manipulability']:.6g}"
    )
    if out["limit_violations"]:
        print(
            f"  warning: outside the joint limits: {'; '.join(out['limit_violations'])} (a model "
            "built with --ignore-limits, the chapter's Figure 3.1; --refine gives the best "
            "answer within the limits)"
        )
    if result is None or not result.solutions:
        return
    held = f"; held at a joint limit: {', '.join(result.at_limits)}" if result.at_limits else ""
    print(
        f"  refined within the joint limits: q = {fmt_vector(result.q)}, error "
        f"{result.position_error:.1e} m, p = {result.manipulability:.6g}{held}"
    )
    free_q = result.limit_free_q
    if free_q is not None:
        outside = model.limit_violations(free_q)
        where = f"outside the limits: {'; '.join(outside)}" if outside else "within the limits"
        cost = (
            f"the limits cost {100 * result.shortfall:.3g} % of p"
            if result.shortfall > 1e-9
            else "the limits cost nothing here"
        )
        print(
            f"  limit-free optimum (the chapter's model): p = "
            f"{result.limit_free_manipulability:.6g} at q = {fmt_vector(free_q)} ({where}); "
            f"{cost}"
        )
