"""Closed-form IK speed: per-call time of the solver objects, and the batched 2R closed form.

Run by hand:  python benchmarks/analytic_ik.py [--targets 5000] [--batch 1000000] [--seed 0]
              python benchmarks/analytic_ik.py --ur5-only [--kernels both|native|pure]

* scalar: ``solver.solve(target)`` through the :class:`~kinframe.ik.analytic.AnalyticSolver`
  object (wrapping into the limits, deduplication, sorting, Pinocchio FK of the best solution
  included) on ``--targets`` reachable goals, the FK of seeded random configurations within the
  limits. The targets are built before the clock starts.
* batched: :func:`~kinframe.ik.analytic.planar_2r_ik_batch` on ``--batch`` random goals in the
  square [-2.2, 2.2]² m (about 65 % reachable); the first call (which pays for allocating the
  output) and the best of five calls are reported.
* UR5 closed form: ``kinframe.solve_ik(ur5, T)`` (the hot path: a 4×4 pose, the cached
  subproblem solver, every solution) on ``--targets`` reachable poses, each call timed on its
  own; the median and p95 [µs] of the best of three passes are reported. ``--kernels both``
  (the default) measures it in two fresh interpreters, with the compiled kernels of
  ``kinframe._native`` and with ``KINFRAME_PURE_PYTHON=1`` (their NumPy twins), and prints the
  ratio; ``native`` or ``pure`` measures one in this process. Needs ``kinframe[fast-ik]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np
from _timing import best_seconds

import kinframe
from kinframe.ik import Target
from kinframe.ik.analytic import (
    analytic_solver,
    gripper_pitch_roll,
    look_and_touch,
    planar_2r_ik_batch,
    planar_target,
    point_to_eyes,
    rhino_target,
)


def _targets(robot, n, rng, orientation):
    targets = []
    for _ in range(n):
        q = robot.random_configuration(rng)
        T = robot.fk(q)
        if orientation == "phi":
            targets.append(planar_target(T[:3, 3], math.atan2(T[1, 0], T[0, 0])))
        elif orientation == "pitch_roll":
            pitch, roll = gripper_pitch_roll(robot, q)
            targets.append(rhino_target(T[:3, 3], pitch, roll))
        else:
            targets.append(Target(T[:3, 3]))
    return targets


def scalar_rows(n, seed):
    rows = []
    cases = [
        ("planar_2r", "position", None),
        ("planar_3r", "position + phi", "phi"),
        ("utah_mit_finger", "position + phi", "phi"),
        ("rhino_xr", "position + pitch/roll", "pitch_roll"),
        ("rhino_xr", "pose (rotation)", "rotation"),
    ]
    for name, goal, orientation in cases:
        robot = kinframe.load_robot(name)
        solver = analytic_solver(robot)
        rng = np.random.default_rng(seed)
        if orientation == "rotation":
            targets = [
                Target.from_transform(robot.fk(robot.random_configuration(rng))) for _ in range(n)
            ]
        else:
            targets = _targets(robot, n, rng, orientation)
        solved = 0
        start = time.perf_counter()
        for target in targets:
            solved += solver.solve(target).success
        elapsed = time.perf_counter() - start
        rows.append((name, goal, n, elapsed / n * 1e6, solved))
    roger = kinframe.load_robot("roger")
    rng = np.random.default_rng(seed)
    eyes = [point_to_eyes(roger, (rng.uniform(0.2, 0.9), rng.uniform(-0.5, 0.5))) for _ in range(n)]
    start = time.perf_counter()
    solved = sum(look_and_touch(roger, e).success for e in eyes)
    rows.append(("roger", "look_and_touch", n, (time.perf_counter() - start) / n * 1e6, solved))
    return rows


def batch_row(n, seed):
    xy = np.random.default_rng(seed).uniform(-2.2, 2.2, size=(n, 2))
    start = time.perf_counter()
    _, valid = planar_2r_ik_batch(xy, 1.0, 1.0)
    first = time.perf_counter() - start
    best = best_seconds(lambda: planar_2r_ik_batch(xy, 1.0, 1.0), 5)
    return first, best, int(valid[:, 0].sum())


def ur5_closed_form(n, seed):
    """Median and p95 [µs] of ``solve_ik(ur5, T)`` over ``n`` reachable poses (the best of
    three passes), the solutions found, and whether the compiled kernels were in use."""
    from kinframe import _accel

    ur5 = kinframe.load_robot("ur5")
    rng = np.random.default_rng(seed)
    poses = [ur5.fk(ur5.random_configuration(rng)).copy() for _ in range(n)]
    solve, clock = kinframe.solve_ik, time.perf_counter_ns
    result = solve(ur5, poses[0])  # builds and caches the solver
    if result.method != "subproblem":
        raise SystemExit("the UR5 closed form needs eaik: pip install 'kinframe[fast-ik]'")
    best = None
    for _ in range(3):
        times, solutions = [], 0
        for T in poses:
            start = clock()
            result = solve(ur5, T)
            times.append(clock() - start)
            solutions += len(result.solutions)
        times.sort()
        row = (statistics.median(times) / 1e3, times[int(0.95 * len(times))] / 1e3, solutions)
        best = row if best is None or row[0] < best[0] else best
    return {"median": best[0], "p95": best[1], "solutions": best[2], "native": _accel.NATIVE}


def ur5_rows(n, seed, kernels):
    """``ur5_closed_form`` for the kernels asked for, each ``both`` run in a fresh process."""
    if kernels != "both":
        return [ur5_closed_form(n, seed)]
    rows = []
    here = os.path.dirname(os.path.abspath(__file__))
    for pure in ("0", "1"):
        code = (
            f"import json, sys; sys.path.insert(0, {here!r}); import analytic_ik; "
            f"print(json.dumps(analytic_ik.ur5_closed_form({n}, {seed})))"
        )
        done = subprocess.run(
            [sys.executable, "-c", code],
            env={**os.environ, "KINFRAME_PURE_PYTHON": pure},
            capture_output=True,
            text=True,
            check=True,
        )
        rows.append(json.loads(done.stdout.splitlines()[-1]))
    return rows


def print_ur5(rows, n):
    print(f"UR5 closed form, solve_ik(ur5, T) on {n} reachable poses:")
    print(f"  {'kernels':<26} {'median µs':>10} {'p95 µs':>8} {'solutions':>10}")
    for row in rows:
        name = "compiled (kinframe._native)" if row["native"] else "NumPy twins"
        print(f"  {name:<26} {row['median']:>10.2f} {row['p95']:>8.2f} {row['solutions']:>10}")
    if len(rows) == 2 and rows[0]["native"] and not rows[1]["native"]:
        ratio = rows[1]["median"] / rows[0]["median"]
        print(f"  pure / compiled: {ratio:.2f}× (median)")
    elif len(rows) == 2:
        print("  (kinframe._native is not built: both runs used the NumPy twins)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=5000, help="goals per scalar solver")
    parser.add_argument("--batch", type=int, default=1_000_000, help="goals for the 2R batch")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--kernels",
        choices=("both", "native", "pure"),
        default="both",
        help="UR5 closed form: both kernel sets (fresh processes), or this process's kernels "
        "(native: as installed; pure: KINFRAME_PURE_PYTHON=1 must be set)",
    )
    parser.add_argument("--ur5-only", action="store_true", help="only the UR5 closed form")
    args = parser.parse_args()
    pure_env = os.environ.get("KINFRAME_PURE_PYTHON", "").strip() not in ("", "0")
    if args.kernels != "both" and pure_env != (args.kernels == "pure"):
        raise SystemExit(
            f"--kernels {args.kernels} needs KINFRAME_PURE_PYTHON={int(not pure_env)} in the "
            f"environment (it is read when kinframe is imported), or --kernels both"
        )

    print(f"kinframe {kinframe.__version__}, numpy {np.__version__}, Python "
          f"{platform.python_version()} on {platform.machine()}")  # fmt: skip
    print()
    print_ur5(ur5_rows(args.targets, args.seed, args.kernels), args.targets)
    if args.ur5_only:
        return
    print()
    print(f"{'robot':<16} {'goal':<22} {'targets':>8} {'µs/solve':>9} {'solved':>7}")
    for name, goal, n, us, solved in scalar_rows(args.targets, args.seed):
        print(f"{name:<16} {goal:<22} {n:>8} {us:>9.1f} {solved:>7}")
    print()
    first, best, valid = batch_row(args.batch, args.seed)
    print(f"planar_2r_ik_batch, {args.batch} goals ({valid} reachable):")
    print(f"  first call {first:.3f} s ({first / args.batch * 1e9:.0f} ns/goal)")
    print(f"  best of 5  {best:.3f} s ({best / args.batch * 1e9:.0f} ns/goal)")


if __name__ == "__main__":
    main()
