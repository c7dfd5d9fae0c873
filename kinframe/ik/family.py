"""Solution families of redundant robots: IK solutions spread along the self-motion (section 3.7).

A redundant robot reaches a goal with infinitely many configurations: the self-motion manifold
of section 3.7 (Figures 3.13–3.14). :func:`solution_family` samples it by sweeping one free
joint over its range: at each value the free joint is held and the other joints solve the goal
numerically (:func:`kinframe.ik.numeric.solve_numeric` with ``locked_joints``), warm-started
from the neighbouring sample's solution, so consecutive solutions follow one branch of the
manifold; where that branch ends the solver's restarts look for another one.

The free joint must move the frame: a joint whose column of the goal's Jacobian is zero (a
gripper finger, a joint off the frame's chain) leaves the goal unchanged whatever its value,
so sweeping it would give a "family" in which nothing but that joint moves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinframe.ik.base import IKResult, Target
from kinframe.ik.numeric import NumericIKError, NumericSolver, numeric_solver
from kinframe.robot import Robot

__all__ = ["SKIP_REASONS", "FamilySweep", "SkippedSample", "solution_family"]

# Singular values below this fraction of the largest are rank-deficient directions.
_RANK_RCOND = 1e-8
# A Jacobian column shorter than this fraction of the longest one moves nothing: Pinocchio's
# columns of joints that cannot move the frame are exact zeros, rounding leaves ~1e-16.
_ZERO_COLUMN = 1e-9

#: Why a sample of the sweep is not in the family.
SKIP_REASONS = ("joint limits", "did not converge", "duplicate")
# How the text summary says each reason.
_SKIP_PHRASES = {
    "joint limits": "other joints on their limits",
    "did not converge": "no convergence",
    "duplicate": "a duplicate of another member",
}


@dataclass(frozen=True, slots=True)
class SkippedSample:
    """A value of the free joint that gave no member of the family.

    Attributes:
        value: the free joint's value [rad or m].
        reason: one of :data:`SKIP_REASONS`: ``"joint limits"`` (no solution; the best attempt
            ended with other joints on their limits, so the self-motion leaves their range
            there), ``"did not converge"`` (no solution, no joint on a limit: the self-motion
            does not reach this value, or the solver missed it), ``"duplicate"`` (solved, but
            the same configuration as another member).
        detail: the joints on their limits, or the solver's reason.
    """

    value: float
    reason: str
    detail: str


@dataclass(frozen=True, slots=True)
class FamilySweep:
    """What the sweep of a solution family did (``IKResult.details["sweep"]``).

    Attributes:
        free_joint: the swept 1-DOF joint.
        requested: values of the free joint sampled.
        found: samples that gave a member of the family.
        skipped: the samples that did not, with why (``requested = found + len(skipped)``).
        redundancy: degrees of freedom of the self-motion at the first solution (the joints
            that move the frame, less the goal's independent directions).
        first_added: whether the first solution is a member besides the samples' (it is unless
            it duplicates one of them), so the family has ``found + first_added`` members.
    """

    free_joint: str
    requested: int
    found: int
    skipped: tuple[SkippedSample, ...]
    redundancy: int
    first_added: bool

    def skipped_by_reason(self) -> dict[str, int]:
        """The number of skipped samples per reason (only the reasons that occur)."""
        counts = {reason: 0 for reason in SKIP_REASONS}
        for sample in self.skipped:
            counts[sample.reason] += 1
        return {reason: n for reason, n in counts.items() if n}

    def as_dict(self) -> dict:
        """A JSON-ready summary (values in the free joint's units, rad or m)."""
        return {
            "free_joint": self.free_joint,
            "requested": self.requested,
            "found": self.found,
            "skipped": len(self.skipped),
            "skipped_by_reason": self.skipped_by_reason(),
            "skipped_samples": [
                {"value": s.value, "reason": s.reason, "detail": s.detail} for s in self.skipped
            ],
            "first_solution_added": self.first_added,
            "redundancy": self.redundancy,
        }

    def summary(self) -> str:
        """One line: the sweep, how many samples solved, and what was skipped and why."""
        text = (
            f"swept {self.free_joint} over {self.requested} samples: {self.found} solved, "
            f"{len(self.skipped)} skipped"
        )
        if self.skipped:
            parts = []
            for reason, n in self.skipped_by_reason().items():
                values = ", ".join(f"{s.value:.4g}" for s in self.skipped if s.reason == reason)
                parts.append(f"{n} with {_SKIP_PHRASES[reason]}: {self.free_joint} = {values}")
            text += f" ({'; '.join(parts)})"
        if self.first_added:
            text += "; plus the first solution"
        return text


def solution_family(  # noqa: PLR0913  the solver's options, keyword-only with defaults
    robot: Robot,
    target: Target,
    frame: str | None = None,
    *,
    free_joint: str | None = None,
    samples: int = 16,
    q0: np.ndarray | None = None,
    tol_position: float = 1e-9,
    tol_orientation: float = 1e-9,
    restarts: int = 5,
    seed: int | np.random.Generator | None = 0,
    distinct_tol: float = 1e-3,
) -> IKResult:
    """Solutions of a redundant robot spread over the self-motion of ``target``.

    First one solution is found from ``q0``; then ``free_joint`` is swept over ``samples``
    evenly spaced values of its range (over [−π, π) for an unbounded joint), outwards from
    that solution, and at each value the remaining joints solve the goal warm-started from
    the previous sample's solution (with up to ``restarts`` random restarts, the free joint
    held, when the warm start fails). Joints off the frame's chain keep their value in the
    first solution (that of ``q0``, or the middle of their range without one). The family
    holds every sample's solution and the first one; each is checked by forward kinematics,
    lies within the joint limits and differs from the others. Samples the goal cannot be
    reached with (the self-motion does not extend there, or the free joint barely moves
    along it) are listed with why, not hidden.

    Args:
        robot: the model.
        target: world-frame goal (pose or position, as for
            :func:`~kinframe.ik.numeric.solve_numeric`).
        frame: the frame to place (the robot's default frame if ``None``).
        free_joint: the 1-DOF joint to sweep; it must move the frame (a nonzero column of
            the goal's Jacobian at the first solution). ``None`` picks, among the joints that
            move the frame and whose removal keeps the goal's rank, the one whose removal
            leaves the best-conditioned Jacobian (so the other joints can solve for the
            widest range of its values).
        samples: number of values of the free joint (≥ 2).
        q0: initial guess of the first solution.
        tol_position: tolerance on the position error [m] of every solution.
        tol_orientation: tolerance on the orientation error [rad] of every solution.
        restarts: restarts per sample when the warm start does not converge.
        seed: seed or generator of the restarts.
        distinct_tol: solutions closer than this in every joint [rad or m] count as one.

    Returns:
        An :class:`~kinframe.ik.base.IKResult` whose ``solutions`` (at least the first one)
        are ordered by the value of the free joint; ``position_error`` and
        ``orientation_error`` are the largest over the family, ``iterations`` the total of
        all its solves; ``details`` holds ``sweep`` (a :class:`FamilySweep`: the free joint,
        samples requested, found and skipped with why), ``free_joint``, ``values`` (its value
        in each solution: the samples', and the first solution's own), ``failed_values``
        (samples without a solution), ``samples`` and ``redundancy`` (degrees of freedom of
        the self-motion at the first solution). When not even the first solution is found,
        the result of that solve (with its reason).

    Raises:
        NumericIKError: ``samples`` < 2, an unknown ``free_joint`` or one that does not move
            the frame (the message names the joints that would do), or a goal without
            self-motion (as many constrained directions as joints that move the frame).
    """
    if not isinstance(samples, int) or samples < 2:
        raise NumericIKError(f"samples must be an integer ≥ 2, got {samples!r}")
    solver = numeric_solver(robot, frame)
    if free_joint is not None:
        solver.joint_index(free_joint)  # an unknown name fails before any solving
    options: dict[str, Any] = {
        "tol_position": tol_position,
        "tol_orientation": tol_orientation,
        "time_budget": None,
        "distinct_tol": distinct_tol,
    }
    rng = np.random.default_rng(seed)
    first = solver.solve(target, q0, restarts=20, seed=rng, **options)
    if not first.success:
        return first
    q_first = first.q
    J = solver.task_jacobian(q_first, target)
    moving = _moving_columns(J)
    rank = _rank(J)
    redundancy = int(moving.sum()) - rank
    if redundancy < 1:
        raise NumericIKError(
            f"{robot.name} has no self-motion for this goal: its {int(moving.sum())} joints "
            f"that move {solver.frame!r} are all constrained by the {rank} independent task "
            "directions; a family needs a redundant robot (or a position-only goal)"
        )
    free_joint = _free_joint(solver, J, moving, rank, free_joint)
    iq, _ = solver.joint_index(free_joint)
    values = _grid(robot.lower[iq], robot.upper[iq], samples)
    limited = _limited_joints(robot, solver, moving, free_joint)

    found: dict[int, tuple[np.ndarray, float, float]] = {}
    failed: dict[int, SkippedSample] = {}
    iterations = first.iterations
    k0 = int(np.argmin(np.abs(values - q_first[iq])))
    for order in (range(k0, samples), range(k0 - 1, -1, -1)):
        warm = q_first
        for k in order:
            q_start = warm.copy()
            q_start[iq] = values[k]
            result = solver.solve(
                target,
                q_start,
                restarts=restarts,
                seed=rng,
                locked_joints=(free_joint,),
                **options,
            )
            iterations += result.iterations
            if result.success:
                found[k] = (result.q, result.position_error, result.orientation_error)
                warm = result.q
            else:
                failed[k] = _skipped(robot, float(values[k]), result, limited)

    # The samples' solutions, then the first one (it lies on the self-motion too, between two
    # samples or where none converged), each kept unless it duplicates one kept before.
    members: list[tuple[int | None, float, np.ndarray, float, float]] = [
        (k, float(values[k]), *found[k]) for k in sorted(found)
    ]
    first_errors = (first.position_error, first.orientation_error)
    members.append((None, float(q_first[iq]), q_first, *first_errors))
    kept, duplicates = _distinct(members, distinct_tol, free_joint)
    failed.update(duplicates)
    first_added = any(member[0] is None for member in kept)
    kept.sort(key=lambda member: member[1])
    solutions = [member[2] for member in kept]
    kept_values = [member[1] for member in kept]
    worst_position = max(member[3] for member in kept)
    worst_orientation = max(member[4] for member in kept)
    skipped = tuple(failed[k] for k in sorted(failed))
    sweep = FamilySweep(
        free_joint=free_joint,
        requested=samples,
        found=samples - len(skipped),
        skipped=skipped,
        redundancy=redundancy,
        first_added=first_added,
    )
    details = {
        "sweep": sweep,
        "free_joint": free_joint,
        "values": kept_values,
        "failed_values": [s.value for s in skipped if s.reason != "duplicate"],
        "samples": samples,
        "redundancy": redundancy,
    }
    return IKResult(
        solutions,
        position_error=worst_position,
        orientation_error=worst_orientation,
        iterations=iterations,
        method="dls",
        details=details,
    )


def _free_joint(
    solver: NumericSolver, J: np.ndarray, moving: np.ndarray, rank: int, free_joint: str | None
) -> str:
    """``free_joint`` checked to move the goal, or the best joint to sweep when ``None``."""
    robot = solver.robot
    candidates = _candidates(robot, solver, J, moving, rank)
    if free_joint is None:
        if not candidates:
            raise NumericIKError(
                f"no joint of {robot.name} can be swept: removing any one of the joints that "
                f"move {solver.frame!r} loses a task direction"
            )
        return max(candidates, key=lambda name: candidates[name])
    if not moving[solver.joint_index(free_joint)[1]]:
        what = "position" if J.shape[0] == 3 else "pose"  # 3 rows: a position-only goal
        others = ", ".join(candidates) or "none"
        raise NumericIKError(
            f"{free_joint} cannot be the free joint: it does not move the {what} of "
            f"{solver.frame!r} (its Jacobian column is zero), so sweeping it moves no other "
            f"joint; joints that would: {others}"
        )
    return free_joint


_Member = tuple[int | None, float, np.ndarray, float, float]


def _distinct(
    members: list[_Member], distinct_tol: float, free_joint: str
) -> tuple[list[_Member], dict[int, SkippedSample]]:
    """The members (sample index or ``None`` for the first solution, free joint value, q,
    position and orientation errors) that differ from every one kept before them, and the
    samples skipped as duplicates."""
    kept: list[_Member] = []
    duplicates: dict[int, SkippedSample] = {}
    for member in members:
        k, value, q = member[:3]
        twin = next((m for m in kept if float(np.max(np.abs(q - m[2]))) <= distinct_tol), None)
        if twin is None:
            kept.append(member)
        elif k is not None:
            duplicates[k] = SkippedSample(
                value, "duplicate", f"the same configuration as at {free_joint} = {twin[1]:.6g}"
            )
    return kept, duplicates


def _rank(J: np.ndarray) -> int:
    s = np.linalg.svd(J, compute_uv=False)
    if s.size == 0 or s[0] == 0.0:
        return 0
    return int(np.sum(s > _RANK_RCOND * s[0]))


def _moving_columns(J: np.ndarray) -> np.ndarray:
    """Per velocity index, whether that joint moves the goal (a nonzero Jacobian column)."""
    norms = np.linalg.norm(J, axis=0)
    longest = float(norms.max()) if norms.size else 0.0
    return norms > _ZERO_COLUMN * longest if longest > 0.0 else np.zeros(norms.shape, bool)


def _candidates(
    robot: Robot, solver: NumericSolver, J: np.ndarray, moving: np.ndarray, rank: int
) -> dict[str, float]:
    """The joints that can be swept, each with the product of the singular values left by
    removing its column (the larger, the wider the sweep the other joints can follow).

    A candidate is a 1-DOF joint that moves the goal (a zero column, like a finger's, would
    always score best, since removing it loses nothing) and whose removal keeps the goal's
    rank (else the other joints cannot solve for its other values).
    """
    scores: dict[str, float] = {}
    for name in robot.joint_names:
        try:
            _, iv = solver.joint_index(name)
        except NumericIKError:
            continue  # not a 1-DOF joint
        if not moving[iv]:
            continue
        rest = np.delete(J, iv, axis=1)
        if _rank(rest) < rank:
            continue
        scores[name] = float(np.prod(np.linalg.svd(rest, compute_uv=False)[:rank]))
    return scores


def _limited_joints(
    robot: Robot, solver: NumericSolver, moving: np.ndarray, free_joint: str
) -> list[tuple[str, int]]:
    """(name, q index) of the bounded 1-DOF joints that solve each sample: those that move
    the goal, but the free joint (held joints sit where they are told, limit or not)."""
    out = []
    for name in robot.joint_names:
        if name == free_joint:
            continue
        try:
            iq, iv = solver.joint_index(name)
        except NumericIKError:
            continue
        if moving[iv] and math.isfinite(robot.lower[iq]) and math.isfinite(robot.upper[iq]):
            out.append((name, iq))
    return out


def _skipped(
    robot: Robot, value: float, result: IKResult, limited: list[tuple[str, int]]
) -> SkippedSample:
    """Why the solve of one sample failed: joints on their limits, or no convergence."""
    if result.best is not None:
        q = np.asarray(result.best, dtype=float)
        # The solver clips onto the limits exactly, so a joint stopped there equals its bound.
        at_limit = [
            name for name, iq in limited if q[iq] <= robot.lower[iq] or q[iq] >= robot.upper[iq]
        ]
        if at_limit:
            return SkippedSample(value, "joint limits", f"{', '.join(at_limit)} at a limit")
    return SkippedSample(value, "did not converge", result.message or "no solution")


def _grid(low: float, high: float, samples: int) -> np.ndarray:
    if math.isfinite(low) and math.isfinite(high) and high - low < 1e10:
        return np.linspace(low, high, samples)
    return np.linspace(-math.pi, math.pi, samples, endpoint=False)
