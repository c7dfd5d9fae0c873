"""Inverse kinematics of kinframe against the Python IK packages people use, on one protocol.

Run by hand in the bench environment (see benchmarks/README.md):

    .venv-bench/bin/python benchmarks/ik_peers.py [--targets 1000] [--json results.json]

Protocol:
    * robots: UR5 (example-robot-data "ur5", base_link → tool0), Panda ("panda",
      panda_link0 → panda_hand, fingers locked) and the bundled Rhino XR (kinframe only);
    * targets: ``--targets`` poses, each the Pinocchio FK of a random configuration within the
      joint limits (so every target is reachable), seeded by ``--seed``;
    * every numeric solver starts from the same random initial guess per target (another
      random configuration within the limits);
    * success: position error < 1e-5 m, rotation error < 1e-4 rad AND every joint within its
      limits, all measured by Pinocchio FK of the returned configuration, never by the peer's
      own FK; a solver's output is judged as it comes (no wrapping by 2π afterwards);
    * closed-form solvers return several configurations: a target succeeds when at least one
      is valid; "sol/target" is the mean number of valid distinct postures (modulo 2π) per
      target and "all-sol %" the share of targets where the solver found as many as the best
      closed-form solver did for that target;
    * time: wall-clock per call, failures included, in a pass that only calls the solver;
      a second, untimed pass over the same targets and guesses collects the answers that
      are checked (see run_solver); frame conversions that only the benchmark needs (a
      peer's base frame, quaternion order, ...) are done before the timed pass;
    * the baseline is the classic Pinocchio damped-least-squares loop (pinocchio's
      examples/inverse-kinematics.py, on the frame, with its DT = 0.1 and damping 1e-12,
      eps tightened to 1e-6 so that its answers can meet the success tolerances, and the
      converged angles moved by 2π into the joint limits, which the loop itself ignores);
    * each solver first solves the first few targets untimed (warm-up);
    * kinframe's closed form is also timed as one ``solve_batch`` call over all targets
      (``BATCH_WORKERS`` threads, best of three), reported as that time / N for every target.

Every peer is optional: one that is not installed prints a line and is skipped.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import json
import math
import platform
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

import kinframe
from kinframe.ik.base import Target

TOL_POSITION = 1e-5  # [m]
TOL_ROTATION = 1e-4  # [rad]
TOL_LIMIT = 1e-9  # [rad] a joint this far past a limit still counts as within it
WARM_UP = 10  # untimed solves per solver before the clock runs
PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")


@dataclass(frozen=True)
class RobotCase:
    """One robot of the benchmark: how to load it and which peers apply."""

    name: str
    base: str
    frame: str
    locked: tuple[str, ...] = ()
    peers: bool = True
    ik_geo: str | None = None  # ik-geo's decomposition for this geometry (its README's table)
    ur_analytic: str | None = None  # ur-analytic-ik's module for this arm


CASES = (
    RobotCase(
        "ur5", "base_link", "tool0", ik_geo="three_parallel_two_intersecting", ur_analytic="ur5"
    ),
    RobotCase("panda", "panda_link0", "panda_hand", locked=PANDA_FINGERS),
    RobotCase("rhino_xr", "base_link", "tool", peers=False),
)


@dataclass
class Solver:
    """A solver under test.

    ``prepare(T)`` turns a world pose (4×4) into the solver's input, outside the clock;
    ``solve(payload, q0)`` is the timed call; ``configurations(raw)`` turns its output into
    Pinocchio configurations (an empty list on failure), outside the clock.
    """

    name: str
    kind: str  # "numeric" or "closed-form"
    prepare: Callable[[np.ndarray], object]
    solve: Callable[[object, np.ndarray], object]
    configurations: Callable[[object], list[np.ndarray]]
    version: str = ""
    note: str = ""


@dataclass
class Row:
    solver: str
    robot: str
    kind: str
    version: str
    targets: int
    successes: int = 0
    times_s: list[float] = field(default_factory=list)
    counts: list[int] = field(default_factory=list)  # valid distinct solutions per target
    all_solutions: int = 0
    note: str = ""

    def as_json(self) -> dict:
        t = np.array(self.times_s) * 1e3
        out = {
            "solver": self.solver,
            "robot": self.robot,
            "success_rate": self.successes / self.targets,
            "median_ms": float(np.median(t)),
            "p95_ms": float(np.percentile(t, 95)),
            "mean_ms": float(np.mean(t)),
            "targets": self.targets,
            "kind": self.kind,
            "version": self.version,
        }
        if self.kind == "closed-form":
            out["solutions_per_target"] = float(np.mean(self.counts))
            out["max_solutions"] = int(max(self.counts, default=0))
            out["all_solutions_rate"] = self.all_solutions / self.targets
        if self.note:
            out["note"] = self.note
        return out


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "?"


def _optional(module: str, dist: str, solver: str):
    """The imported module, or None after saying that the peer is skipped."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        print(f"  skip {solver}: {dist} is not installed ({exc})")
        return None


def _urdf_path(robot: kinframe.Robot) -> Path:
    return Path(robot.urdf_path).resolve()


def _chain_elements(urdf: Path, base: str, tip: str) -> list[str]:
    """[base link, joint, link, …, tip link] of the URDF path from ``base`` to ``tip``."""
    root = ET.parse(urdf).getroot()
    parent_joint = {j.find("child").get("link"): j for j in root.findall("joint")}
    chain = [tip]
    while chain[0] != base:
        joint = parent_joint[chain[0]]
        chain[:0] = [joint.find("parent").get("link"), joint.get("name")]
    return chain


# -- solvers ------------------------------------------------------------------------------------
def pinocchio_dls(robot: kinframe.Robot, frame: str) -> Solver:
    """The classic Pinocchio IK loop (examples/inverse-kinematics.py) on a frame."""
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(frame)
    eps, it_max, dt, damp = 1e-6, 1000, 1e-1, 1e-12
    eye6 = np.eye(6)
    lower = model.lowerPositionLimit
    two_pi = 2.0 * math.pi

    def solve(oMdes: pin.SE3, q0: np.ndarray):
        q = q0.copy()
        for _ in range(it_max):
            pin.forwardKinematics(model, data, q)
            iMd = pin.updateFramePlacement(model, data, fid).actInv(oMdes)
            err = pin.log(iMd).vector
            if np.linalg.norm(err) < eps:
                # the loop knows no limits: bring each angle into them by 2π where it fits
                return lower + np.mod(q - lower, two_pi)
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
            J = -pin.Jlog6(iMd.inverse()) @ J
            v = -J.T @ np.linalg.solve(J @ J.T + damp * eye6, err)
            q = pin.integrate(model, q, v * dt)
        return None

    return Solver(
        "pinocchio DLS loop",
        "numeric",
        prepare=lambda T: pin.SE3(T[:3, :3].copy(), T[:3, 3].copy()),
        solve=solve,
        configurations=lambda q: [] if q is None else [q],
        version=_version("pin"),
    )


def kinframe_numeric(robot: kinframe.Robot, frame: str) -> Solver | None:
    try:
        from kinframe.ik.numeric import solve_numeric
    except ImportError as exc:
        print(f"  skip kinframe numeric: kinframe.ik.numeric is not importable ({exc})")
        return None

    def solve(target: Target, q0: np.ndarray):
        return solve_numeric(robot, target, frame, method="dls", q0=q0, seed=0)

    return Solver(
        "kinframe numeric (dls)",
        "numeric",
        prepare=Target.from_transform,
        solve=solve,
        configurations=lambda result: list(result.solutions),
        version=_version("kinframe"),
    )


def kinframe_closed_forms(robot: kinframe.Robot, frame: str) -> list[Solver]:
    """kinframe's subproblem backend (two verification modes), or its chapter closed form."""
    solvers = []
    try:
        from kinframe.ik.subproblem import SubproblemSolver
    except ImportError as exc:
        print(f"  skip kinframe closed-form: kinframe.ik.subproblem not importable ({exc})")
        return solvers
    if SubproblemSolver.supports(robot, frame):
        for verify_all, label in ((False, ""), (True, ", verify all")):
            sp = SubproblemSolver(robot, frame, verify_all=verify_all)
            solvers.append(
                Solver(
                    f"kinframe closed-form{label}",
                    "closed-form",
                    prepare=lambda T: T.copy(),  # the 4×4 pose as it is (its fast path)
                    solve=lambda T, q0, sp=sp: sp.solve(T),
                    configurations=lambda result: list(result.solutions),
                    version=f"kinframe {_version('kinframe')}, eaik {_version('EAIK')}",
                )
            )
        from kinframe.ik.solve import solve_ik

        solvers.append(
            Solver(
                "kinframe solve_ik (auto)",
                "closed-form",
                prepare=lambda T: T.copy(),
                solve=lambda T, q0: solve_ik(robot, T, frame),
                configurations=lambda result: list(result.solutions),
                version=f"kinframe {_version('kinframe')}, eaik {_version('EAIK')}",
                note="the public entry point: solver cache lookup, then the closed form",
            )
        )
        return solvers
    try:
        from kinframe.ik.solve import closed_form_solver

        analytic = closed_form_solver(robot, frame)
    except (ImportError, kinframe.KinframeError) as exc:
        print(f"  skip kinframe analytic for {robot.name}: {exc}")
        return solvers
    if analytic is None:
        print(f"  skip kinframe closed-form for {robot.name}: no closed form applies")
        return solvers
    solvers.append(
        Solver(
            "kinframe analytic",
            "closed-form",
            prepare=Target.from_transform,
            solve=lambda target, q0: analytic.solve(target),
            configurations=lambda result: list(result.solutions),
            version=_version("kinframe"),
        )
    )
    return solvers


def eaik_solver(robot: kinframe.Robot, frame: str) -> Solver | None:
    if _optional("eaik.IK_HP", "EAIK", "eaik") is None:
        return None
    from eaik.IK_HP import HPRobot

    from kinframe.ik.subproblem import chain_geometry

    # HPRobot takes the joint axes H and offsets P at q = 0 (Pinocchio's, world frame); its
    # end frame is aligned with the base at q = 0, so the tool rotation R_6T is taken off.
    g = chain_geometry(robot, frame)
    peer = HPRobot(g.H, g.P)
    if not peer.hasKnownDecomposition():
        print(f"  skip eaik for {robot.name}: no known decomposition")
        return None

    def prepare(T):
        goal = T.copy()
        goal[:3, :3] = T[:3, :3] @ g.R_6T.T
        return goal

    def configurations(raw):
        return [q.copy() for q, ls in zip(raw.Q, raw.is_LS, strict=True) if not ls]

    return Solver(
        "eaik",
        "closed-form",
        prepare,
        lambda goal, q0: peer.IK(goal),
        configurations,
        _version("EAIK"),
    )


def ik_geo_solver(robot: kinframe.Robot, frame: str, decomposition: str) -> Solver | None:
    ik_geo = _optional("ik_geo", "ik-geo", "ik-geo")
    if ik_geo is None:
        return None
    from kinframe.ik.subproblem import chain_geometry

    g = chain_geometry(robot, frame)
    peer = getattr(ik_geo.Robot, decomposition)(g.H, g.P)

    def prepare(T):
        # end frame aligned with the base at q = 0; ik-geo reads the rotation transposed
        return (T[:3, :3] @ g.R_6T.T).T.copy(), T[:3, 3].copy()

    def configurations(raw):
        return [np.array(q) for q, ls in raw if not ls]

    return Solver(
        "ik-geo",
        "closed-form",
        prepare,
        lambda payload, q0: peer.get_ik(*payload),
        configurations,
        _version("ik-geo"),
    )


def ur_analytic_solver(module: str) -> Solver | None:
    ur_analytic_ik = _optional("ur_analytic_ik", "ur-analytic-ik", "ur-analytic-ik")
    if ur_analytic_ik is None:
        return None
    ur = getattr(ur_analytic_ik, module)  # a submodule of its compiled extension
    # Its DH base frame is Pinocchio's base_link turned by Rz(π); tool0 is its flange frame.
    Rz_pi = np.diag([-1.0, -1.0, 1.0, 1.0])
    return Solver(
        "ur-analytic-ik",
        "closed-form",
        prepare=lambda T: np.ascontiguousarray(Rz_pi @ T),
        solve=lambda T, q0: ur.inverse_kinematics(T),
        configurations=lambda raw: [np.asarray(q, dtype=float) for q in raw],
        version=_version("ur-analytic-ik"),
    )


def rtb_solver(robot: kinframe.Robot, case: RobotCase) -> Solver | None:
    rtb = _optional("roboticstoolbox", "roboticstoolbox-python", "roboticstoolbox ik_LM")
    if rtb is None:
        return None
    from roboticstoolbox.models.URDF.URDFRobot import URDF_read, _register_rd_packages

    urdf = _urdf_path(robot)
    # The URDF's meshes are package://example-robot-data/...: register that package (the
    # ancestor folder of that name) with the xacro package cache rtb resolves URIs through.
    _register_rd_packages(urdf)
    links, name, _ = URDF_read(urdf)
    ets = rtb.Robot(links, name=name).ets(start=case.base, end=case.frame)
    # ik_LM's tol bounds E = ½ eᵀe; 1e-12 puts ‖e‖ near 1.4e-6, inside the success tolerances
    return Solver(
        "roboticstoolbox ik_LM",
        "numeric",
        prepare=lambda T: T.copy(),
        solve=lambda T, q0: ets.ik_LM(T, q0=q0, ilimit=30, slimit=100, tol=1e-12),
        configurations=lambda sol: [np.asarray(sol.q, dtype=float)] if sol.success else [],
        version=_version("roboticstoolbox-python"),
    )


def pytracik_solver(robot: kinframe.Robot, case: RobotCase) -> Solver | None:
    tracik = _optional("pytracik", "pytracik", "pytracik")
    if tracik is None:
        return None
    urdf = _urdf_path(robot).read_text()
    timeout, epsilon = 0.005, 1e-6  # TRAC-IK's default 5 ms budget; ε below the tolerances
    peer = tracik.TRAC_IK(case.base, case.frame, urdf, timeout, epsilon, tracik.SolveType.Speed)
    # pytracik reads some URDF limits as zero (Panda's): set them from the model (= the URDF)
    tracik.set_joint_limits(peer, robot.lower.tolist(), robot.upper.tolist())

    def prepare(T):
        x, y, z, w = pin.Quaternion(T[:3, :3]).coeffs()
        return (*T[:3, 3], x, y, z, w)

    def solve(pose, q0):
        return tracik.ik(peer, q0, *pose)

    return Solver(
        "pytracik (TRAC-IK)",
        "numeric",
        prepare,
        solve,
        lambda r: [np.asarray(r[1:], dtype=float)] if r[0] > 0 else [],
        _version("pytracik"),
    )


def ikpy_solver(robot: kinframe.Robot, case: RobotCase) -> Solver | None:
    if _optional("ikpy.chain", "ikpy", "ikpy") is None:
        return None
    import warnings

    from ikpy.chain import Chain

    urdf = _urdf_path(robot)
    elements = _chain_elements(urdf, case.base, case.frame)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "link … is of type fixed but set as active"
        chain = Chain.from_urdf_file(str(urdf), base_elements=elements)
        # ikpy follows the URDF past the given path (Panda: on to panda_hand_tcp): cut there
        last = [link.name for link in chain.links].index(elements[-2]) + 1
        links = chain.links[:last]
        mask = [link.joint_type != "fixed" for link in links]
        chain = Chain(links, active_links_mask=mask, name=chain.name)
    active = np.flatnonzero(mask)

    def solve(T, q0):
        full = np.zeros(len(chain.links))
        full[active] = q0
        return chain.inverse_kinematics_frame(T, initial_position=full, orientation_mode="all")

    return Solver(
        "ikpy",
        "numeric",
        prepare=lambda T: T.copy(),
        solve=solve,
        configurations=lambda full: [np.asarray(full)[active]],
        version=_version("ikpy"),
    )


def solvers_for(robot: kinframe.Robot, case: RobotCase, wanted: set[str] | None) -> list[Solver]:
    out: list[Solver | None] = []
    out.extend(kinframe_closed_forms(robot, case.frame))
    out.append(kinframe_numeric(robot, case.frame))
    if case.peers:
        out.append(pinocchio_dls(robot, case.frame))
        if robot.nq == 6:
            out.append(eaik_solver(robot, case.frame))
        if case.ik_geo:
            out.append(ik_geo_solver(robot, case.frame, case.ik_geo))
        if case.ur_analytic:
            out.append(ur_analytic_solver(case.ur_analytic))
        out.append(rtb_solver(robot, case))
        out.append(pytracik_solver(robot, case))
        out.append(ikpy_solver(robot, case))
    solvers = [s for s in out if s is not None]
    if wanted:
        solvers = [s for s in solvers if any(w in s.name.lower() for w in wanted)]
    return solvers


# -- measuring ----------------------------------------------------------------------------------
class Checker:
    """Pinocchio FK and the joint limits decide whether a configuration solves a target."""

    def __init__(self, robot: kinframe.Robot, frame: str):
        self.model = robot.model
        self.data = robot.model.createData()
        self.fid = robot.model.getFrameId(frame)
        self.lower = robot.model.lowerPositionLimit - TOL_LIMIT
        self.upper = robot.model.upperPositionLimit + TOL_LIMIT

    def valid(self, q: np.ndarray, T: np.ndarray) -> bool:
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.shape != (self.model.nq,) or not np.all(np.isfinite(q)):
            return False
        if np.any(q < self.lower) or np.any(q > self.upper):
            return False
        pin.forwardKinematics(self.model, self.data, q)
        M = pin.updateFramePlacement(self.model, self.data, self.fid)
        if np.linalg.norm(M.translation - T[:3, 3]) >= TOL_POSITION:
            return False
        return float(np.linalg.norm(pin.log3(T[:3, :3].T @ M.rotation))) < TOL_ROTATION


def _distinct(configurations: list[np.ndarray]) -> int:
    """Number of distinct postures (angles compared modulo 2π)."""
    kept: list[np.ndarray] = []
    for q in configurations:
        if not any(
            np.max(np.abs(np.mod(q - k + math.pi, 2 * math.pi) - math.pi)) < 1e-6 for k in kept
        ):
            kept.append(q)
    return len(kept)


def run_solver(
    solver: Solver,
    robot: kinframe.Robot,
    frame: str,
    targets,
    guesses,
    row: Row,
    interleave: bool = False,
) -> None:
    """Time ``solver`` on every target, then judge its answers.

    ``interleave``: one pass instead, each answer checked right after its call (the protocol
    of earlier rounds, kept to compare with; it times the solvers with cold caches).

    Two passes over the same targets and guesses. The timed pass does nothing but call the
    solver: payloads are prepared before it and each answer is freed after its clock stops
    (freeing it inside the next call's window, or keeping a thousand answers alive, would
    charge allocator and cache effects to the solver in proportion to the Python objects it
    returns). The second pass, untimed, collects the answers that Pinocchio then checks (run
    in between, the checks would time every call with the solver's caches cleared). The
    solvers are deterministic for a given target and guess, so both passes see the same
    answers.
    """
    clock = time.perf_counter
    for T, q0 in zip(targets[:WARM_UP], guesses[:WARM_UP], strict=True):
        solver.solve(solver.prepare(T), q0)
    payloads = [solver.prepare(T) for T in targets]
    solve = solver.solve
    checker = Checker(robot, frame)
    if interleave:
        for T, payload, q0 in zip(targets, payloads, guesses, strict=True):
            start = clock()
            raw = solve(payload, q0)
            row.times_s.append(clock() - start)
            _judge(row, checker, T, solver.configurations(raw))
        return
    for payload, q0 in zip(payloads, guesses, strict=True):
        start = clock()
        raw = solve(payload, q0)
        stop = clock()
        del raw
        row.times_s.append(stop - start)
    for T, payload, q0 in zip(targets, payloads, guesses, strict=True):
        _judge(row, checker, T, solver.configurations(solve(payload, q0)))


def _judge(row: Row, checker: Checker, T: np.ndarray, configurations) -> None:
    """Count one target: solved when a configuration is valid, and its distinct postures."""
    valid = [q for q in configurations if checker.valid(q, T)]
    row.successes += bool(valid)
    row.counts.append(_distinct(valid))


BATCH = "kinframe closed-form, batch"
# One: on this project's 2-core machine the batched backend on 2 threads is slower per target
# (about 10 µs against 7) than the compiled path per target, which the batch then is.
BATCH_WORKERS = 1
BATCH_REPEATS = 3  # the batch is timed whole; the best of these runs counts


def run_batch(robot: kinframe.Robot, frame: str, targets, row: Row) -> bool:
    """``SubproblemSolver.solve_batch`` on all targets at once: time per target = best batch
    time / N (the same for every target), results checked like the per-call solvers'."""
    try:
        from kinframe.ik.subproblem import SubproblemSolver
    except ImportError:
        return False
    if not SubproblemSolver.supports(robot, frame):
        return False
    sp = SubproblemSolver(robot, frame)
    poses = np.array(targets)
    workers = BATCH_WORKERS
    sp.solve_batch(poses[:WARM_UP], workers=workers)
    clock = time.perf_counter
    best = math.inf
    for _ in range(BATCH_REPEATS):
        start = clock()
        results = sp.solve_batch(poses, workers=workers)
        best = min(best, clock() - start)
    row.times_s = [best / len(poses)] * len(poses)
    checker = Checker(robot, frame)
    for T, result in zip(targets, results, strict=True):
        _judge(row, checker, T, result.solutions)
    return True


def bench_robot(
    case: RobotCase, n: int, seed: int, wanted: set[str] | None, interleave: bool = False
) -> list[Row]:
    robot = kinframe.load_robot(case.name, locked_joints=case.locked)
    rng = np.random.default_rng(seed)
    configurations = [robot.random_configuration(rng) for _ in range(n)]
    targets = [robot.fk(q, case.frame).copy() for q in configurations]
    guesses = [robot.random_configuration(rng) for _ in range(n)]
    print(f"{case.name}: {case.base} → {case.frame}, {n} targets")
    rows = []
    for solver in solvers_for(robot, case, wanted):
        row = Row(solver.name, case.name, solver.kind, solver.version, n, note=solver.note)
        t0 = time.perf_counter()
        run_solver(solver, robot, case.frame, targets, guesses, row, interleave)
        print(f"  {solver.name}: {time.perf_counter() - t0:.1f} s")
        rows.append(row)
    if not wanted or any(w in BATCH.lower() for w in wanted):
        version = f"kinframe {_version('kinframe')}, eaik {_version('EAIK')}"
        row = Row(
            BATCH,
            case.name,
            "closed-form",
            version,
            n,
            note=f"time per target, {BATCH_WORKERS} thread(s)",
        )
        t0 = time.perf_counter()
        if run_batch(robot, case.frame, targets, row):
            print(f"  {BATCH}: {time.perf_counter() - t0:.1f} s")
            rows.append(row)
    closed = [r for r in rows if r.kind == "closed-form"]
    if closed:
        best = np.max([r.counts for r in closed], axis=0)
        for r in closed:
            r.all_solutions = int(np.sum(np.array(r.counts) >= best))
    return rows


def print_table(results: list[dict]) -> None:
    head = (
        f"{'solver':<34} {'robot':<9} {'success %':>9} {'sol/target':>10} {'max':>4} "
        f"{'all-sol %':>9} {'median µs':>10} {'p95 µs':>10}"
    )
    print(head)
    print("-" * len(head))
    for r in results:
        closed = "solutions_per_target" in r
        per = f"{r['solutions_per_target']:.2f}" if closed else "-"
        most = str(r["max_solutions"]) if closed else "-"
        alls = f"{100 * r['all_solutions_rate']:.1f}" if closed else "-"
        print(
            f"{r['solver']:<34} {r['robot']:<9} {100 * r['success_rate']:>9.1f} {per:>10} "
            f"{most:>4} {alls:>9} {1e3 * r['median_ms']:>10.1f} {1e3 * r['p95_ms']:>10.1f}"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=1000, help="random pose targets per robot")
    parser.add_argument("--seed", type=int, default=0, help="seed of targets and initial guesses")
    parser.add_argument("--json", type=Path, help="also write the results to this JSON file")
    parser.add_argument(
        "--robots", default=",".join(c.name for c in CASES), help="comma-separated robot names"
    )
    parser.add_argument(
        "--solvers", default="", help="comma-separated substrings of solver names to run"
    )
    parser.add_argument(
        "--interleave",
        action="store_true",
        help="check each answer right after its call (earlier rounds' protocol; cold caches)",
    )
    args = parser.parse_args(argv)
    if args.targets < 1:
        parser.error("--targets must be at least 1")
    names = [n.strip() for n in args.robots.split(",") if n.strip()]
    unknown = set(names) - {c.name for c in CASES}
    if unknown:
        parser.error(f"unknown robot(s) {', '.join(sorted(unknown))}; use {args.robots}")
    wanted = {w.strip().lower() for w in args.solvers.split(",") if w.strip()} or None
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, pin {_version('pin')}, "
        f"kinframe {_version('kinframe')}; {platform.machine()}"
    )
    rows: list[Row] = []
    for case in CASES:
        if case.name in names:
            rows.extend(bench_robot(case, args.targets, args.seed, wanted, args.interleave))
    results = [r.as_json() for r in rows]
    print()
    print_table(results)
    if args.json:
        args.json.write_text(json.dumps(results, indent=2) + "\n")
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
