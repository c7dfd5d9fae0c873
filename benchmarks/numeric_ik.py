"""Numeric IK on random reachable pose targets: kinframe's solvers against a plain Pinocchio loop.

Run by hand:  python benchmarks/numeric_ik.py [--targets 1000] [--seed 0] [--methods dls,pinv,sr]
              [--robots ur5,panda] [--no-family]

For each robot, ``--targets`` goal poses are the forward kinematics of seeded random
configurations within the joint limits (so every goal is reachable), and every solver starts
from the same seeded random guess within the limits.

* kinframe: :func:`kinframe.ik.numeric.solve_numeric` with its defaults (tolerances 1e-9 m and
  1e-9 rad, joint limits enforced, up to 20 restarts, no time budget: the defaults are
  deterministic, so the run is reproducible), the seed of goal i being i. "kinframe dls, warm
  start" starts instead next to the goal's configuration (each joint moved by up to 0.05 rad,
  as when tracking a path).
* baseline: the classic loop of Pinocchio's ``examples/inverse-kinematics.py`` on the frame
  (at most 1000 iterations, step DT = 0.1, damping 1e-12; no joint limits, no restarts), with
  ε tightened to 1e-6 on ‖log6‖ and the converged angles moved by 2π into the limits, as in
  benchmarks/ik_peers.py; timed in the same run.
* success, the same test for every row: position error < 1e-5 m and rotation error < 1e-4
  rad, measured by Pinocchio forward kinematics of the returned configuration, AND every
  joint within its limits (1e-9 tolerance); "own verdict" is the solver's own claim (for
  kinframe, its FK-checked success; for the baseline loop, that it converged).
* time: wall-clock per call (``time.perf_counter``), failures included, after 10 untimed
  warm-up solves; "vs loop" is the median time relative to the baseline loop's.
* batch: :func:`kinframe.ik.numeric.solve_numeric_batch` on all the targets at once (same
  guesses), time per goal against the mean of the one-by-one "kinframe dls" calls.
* families (Panda): :func:`kinframe.ik.family.solution_family` with 16 samples and
  ``solve_numeric(..., n_solutions=4)`` on the first 100 targets: time per call and members.
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np
import pinocchio as pin

import kinframe
from kinframe.ik.base import Target
from kinframe.ik.family import solution_family
from kinframe.ik.numeric import solve_numeric, solve_numeric_batch

ROBOTS = {
    "ur5": ((), "tool0"),
    "panda": (("panda_finger_joint1", "panda_finger_joint2"), "panda_hand"),
}
TOL_POSITION, TOL_ROTATION, TOL_LIMIT = 1e-5, 1e-4, 1e-9
WARM_UP = 10


def baseline_solve(model, data, fid, oMdes, q):
    """Pinocchio's examples/inverse-kinematics.py, with the frame in place of the joint.

    ε is tightened from the example's 1e-4 to 1e-6 so that its answers can meet the success
    tolerances, and the converged angles are moved by 2π into the joint limits where that
    fits (the loop itself ignores limits), as in benchmarks/ik_peers.py.
    """
    eps, it_max, dt, damp = 1e-6, 1000, 1e-1, 1e-12
    lower = model.lowerPositionLimit
    for i in range(it_max + 1):
        pin.framesForwardKinematics(model, data, q)
        iMd = data.oMf[fid].actInv(oMdes)
        err = pin.log(iMd).vector
        if np.linalg.norm(err) < eps:
            return lower + np.mod(q - lower, 2 * np.pi), True, i
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
        J = -pin.Jlog6(iMd.inverse()) @ J
        v = -J.T @ np.linalg.solve(J @ J.T + damp * np.eye(6), err)
        q = pin.integrate(model, q, v * dt)
    return q, False, it_max


def fk_errors(robot, q, frame, T_goal):
    T = robot.fk(q, frame)
    position = float(np.linalg.norm(T[:3, 3] - T_goal[:3, 3]))
    rotation = float(np.linalg.norm(pin.log3(T[:3, :3].T @ T_goal[:3, :3])))
    return position, rotation


class Row:
    """One solver on one robot: per-call times, iterations, verdicts and worst errors."""

    def __init__(self, label: str):
        self.label = label
        self.times: list[float] = []
        self.iterations: list[int] = []
        self.restarts: list[int] = []
        self.claimed = 0
        self.valid = 0
        self.worst = (0.0, 0.0)

    def record(self, robot, frame, T_goal, q, claimed, seconds, iterations, restarts=0):
        self.times.append(seconds)
        self.iterations.append(iterations)
        self.restarts.append(restarts)
        self.claimed += bool(claimed)
        if q is None:
            return
        p, r = fk_errors(robot, q, frame, T_goal)
        if p < TOL_POSITION and r < TOL_ROTATION and robot.within_limits(q, tol=TOL_LIMIT):
            self.valid += 1
            self.worst = (max(self.worst[0], p), max(self.worst[1], r))


def kinframe_row(label, robot, frame, goals, guesses, **options):
    targets = [Target.from_transform(T) for T in goals]
    for i in range(WARM_UP):
        solve_numeric(robot, targets[i], frame, q0=guesses[i], seed=i, **options)
    row = Row(label)
    clock = time.perf_counter
    for i, (T_goal, target, q0) in enumerate(zip(goals, targets, guesses, strict=True)):
        start = clock()
        result = solve_numeric(robot, target, frame, q0=q0, seed=i, **options)
        seconds = clock() - start
        q = result.q if result.success else None
        row.record(
            robot,
            frame,
            T_goal,
            q,
            result.success,
            seconds,
            result.iterations,
            result.restarts,
        )
    return row


def baseline_row(robot, frame, goals, guesses):
    model, data = robot.model, robot.model.createData()
    fid = robot.frame_id(frame)
    poses = [pin.SE3(T[:3, :3].copy(), T[:3, 3].copy()) for T in goals]
    for i in range(WARM_UP):
        baseline_solve(model, data, fid, poses[i], guesses[i].copy())
    row = Row("pinocchio example loop")
    clock = time.perf_counter
    for T_goal, oMdes, q0 in zip(goals, poses, guesses, strict=True):
        start = clock()
        q, converged, its = baseline_solve(model, data, fid, oMdes, q0.copy())
        row.record(robot, frame, T_goal, q, converged, clock() - start, its)
    return row


def run(name, n_targets, seed, methods):
    locked, frame = ROBOTS[name]
    robot = kinframe.load_robot(name, locked_joints=locked)
    rng = np.random.default_rng(seed)
    configurations = [robot.random_configuration(rng) for _ in range(n_targets)]
    goals = [robot.fk(q, frame).copy() for q in configurations]
    guesses = [robot.random_configuration(rng) for _ in range(n_targets)]
    near = [robot.clip(q + rng.uniform(-0.05, 0.05, q.shape)) for q in configurations]
    rows = [baseline_row(robot, frame, goals, guesses)]
    for method in methods:
        rows.append(kinframe_row(f"kinframe {method}", robot, frame, goals, guesses, method=method))
    if "dls" in methods:
        rows.append(kinframe_row("kinframe dls, warm start", robot, frame, goals, near))
    return robot, frame, goals, guesses, rows


def batch_line(robot, frame, goals, guesses, single: Row):
    """solve_numeric_batch on every goal at once: time per goal against the single calls."""
    targets = [Target.from_transform(T) for T in goals]
    solve_numeric_batch(robot, targets[:WARM_UP], frame, q0s=guesses[:WARM_UP], seed=0)
    start = time.perf_counter()
    results = solve_numeric_batch(robot, targets, frame, q0s=guesses, seed=0)
    per_goal = (time.perf_counter() - start) / len(goals)
    row = Row("batch")
    for T_goal, result in zip(goals, results, strict=True):
        row.record(robot, frame, T_goal, result.q if result.success else None, True, 0.0, 0)
    print(
        f"  solve_numeric_batch of {len(goals)}: {per_goal * 1e6:.1f} µs per goal, success "
        f"{100 * row.valid / len(goals):.1f}% (one dls call after another: mean "
        f"{np.mean(single.times) * 1e6:.1f} µs per goal)"
    )


def print_rows(name, rows, n_targets):
    loop = np.median(rows[0].times)
    for row in rows:
        t_us = np.array(row.times) * 1e6
        print(
            f"{name:6s} {row.label:26s} {100 * row.valid / n_targets:7.1f}% "
            f"{100 * row.claimed / n_targets:7.1f}% {np.median(t_us):9.1f} "
            f"{np.percentile(t_us, 95):8.1f} {np.median(row.times) / loop:7.2f} "
            f"{int(np.median(row.iterations)):6d} {np.mean(row.restarts):8.2f} "
            f"{row.worst[0]:11.2e} {row.worst[1]:13.2e}"
        )


def families(robot, frame, goals, guesses, n):
    clock = time.perf_counter
    for label, call in (
        (
            "solution_family, 16 samples",
            lambda target, q0: solution_family(robot, target, frame, samples=16, q0=q0),
        ),
        (
            "solve_numeric n_solutions=4",
            lambda target, q0: solve_numeric(robot, target, frame, q0=q0, n_solutions=4),
        ),
    ):
        times, members, worst = [], [], 0.0
        for T_goal, q0 in zip(goals[:n], guesses[:n], strict=True):
            target = Target.from_transform(T_goal)
            start = clock()
            result = call(target, q0)
            times.append(clock() - start)
            members.append(len(result.solutions))
            for q in result.solutions:
                worst = max(worst, max(fk_errors(robot, q, frame, T_goal)))
        t_ms = np.array(times) * 1e3
        print(
            f"  {label:30s} median {np.median(t_ms):6.2f} ms, p95 {np.percentile(t_ms, 95):6.2f} "
            f"ms, members median {int(np.median(members))} (min {min(members)}), "
            f"worst error {worst:.1e}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--methods", default="dls,pinv,sr")
    parser.add_argument("--robots", default=",".join(ROBOTS))
    parser.add_argument("--no-family", action="store_true", help="skip the Panda families")
    args = parser.parse_args()
    methods = [m for m in args.methods.split(",") if m]
    print(
        f"numeric IK, {args.targets} random reachable pose targets per robot, seed {args.seed}; "
        f"Python {platform.python_version()}, numpy {np.__version__}, "
        f"pinocchio {pin.__version__}, {platform.machine()}"
    )
    print(
        f"success: FK position < {TOL_POSITION:g} m, rotation < {TOL_ROTATION:g} rad, "
        f"within limits; time per call in µs"
    )
    header = (
        f"{'robot':6s} {'solver':26s} {'success':>8s} {'own':>8s} {'median':>9s} "
        f"{'p95':>8s} {'vs loop':>7s} {'med it':>6s} {'restarts':>8s} {'worst pos m':>11s} "
        f"{'worst rot rad':>13s}"
    )
    print(header)
    print("-" * len(header))
    for name in [n for n in args.robots.split(",") if n]:
        robot, frame, goals, guesses, rows = run(name, args.targets, args.seed, methods)
        print_rows(name, rows, args.targets)
        dls = [row for row in rows if row.label == "kinframe dls"]
        if dls:
            batch_line(robot, frame, goals, guesses, dls[0])
        if name == "panda" and not args.no_family:
            families(robot, frame, goals, guesses, min(100, args.targets))


if __name__ == "__main__":
    main()
