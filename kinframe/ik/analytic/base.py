"""The interface of closed-form (analytic) IK solvers, and the steps they all share.

A concrete solver implements :meth:`AnalyticSolver.closed_form`: the chapter's geometric
construction (section 3.5.1), which returns every *mathematical* solution as a :class:`Branch`,
or the reason there is none. :meth:`AnalyticSolver.solve` then does what every closed form needs:

1. wrap each revolute angle into its joint limits (θ ± 2π),
2. split the branches into those within the limits and the rejected ones,
3. merge branches that coincide (on a workspace boundary the two elbow branches are one),
4. sort the solutions by distance to ``q_ref`` (best first),
5. measure the position and orientation errors of the best solution by Pinocchio FK.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from kinframe.exceptions import KinframeError
from kinframe.ik.base import IKReason, IKResult, Target
from kinframe.ik.inputs import IKInput, IKInputError
from kinframe.robot import Robot

__all__ = [
    "FAMILY_SIZE",
    "TOL_DEDUP",
    "TOL_POSITION",
    "AnalyticSolver",
    "Branch",
    "ClosedForm",
    "FreeAngle",
    "NoClosedFormError",
    "wrap_angle",
]

#: Samples of a self-motion family reported in :attr:`IKResult.family`.
FAMILY_SIZE = 36
#: A target within this distance [m] of a reachable set (a circle, a workspace boundary) is on it.
TOL_POSITION = 1e-9
#: Two branches whose joint values differ by less than this [rad or m] are one solution.
TOL_DEDUP = 1e-9
#: Joint values this far [rad or m] outside a limit are clipped onto it, not rejected.
TOL_LIMIT = 1e-9


class NoClosedFormError(IKInputError):
    """The kinematic structure of a robot (for one frame), or the kind of goal, has no
    closed-form solver here.

    Attributes:
        robot: the robot's name.
        frame: the end-effector frame.
        problem: what in the model (or the goal) rules the closed form out.
        needs: the input of the goal that would make a closed form apply (e.g.
            :attr:`IKInput.ROTATION` for a position-only goal of a 6R arm), or ``None``.
    """

    def __init__(self, robot: str, frame: str, problem: str, needs: IKInput | None = None):
        self.robot = robot
        self.frame = frame
        self.problem = problem
        self.needs = needs
        give = ("; give ", needs) if needs is not None else ()
        super().__init__(
            f"no closed-form IK for frame {frame!r} of {robot}: {problem}",
            *give,
            "; use ",
            IKInput.NUMERIC_METHOD,
            " instead",
        )


def wrap_angle(theta: float) -> float:
    """``theta`` wrapped into [−π, π] [rad]."""
    return theta - math.tau * round(theta / math.tau)


@dataclass(frozen=True)
class Branch:
    """One mathematical solution of a closed form, before the joint-limit check.

    Attributes:
        q: a full configuration (``nq``); the joints the solver does not set hold ``q_ref``.
        label: the branch name (``"elbow-up"``, ``"back/elbow-down"``, …).
    """

    q: np.ndarray
    label: str


@dataclass(frozen=True)
class ClosedForm:
    """What a closed form found, before joint limits are applied.

    Attributes:
        branches: every mathematical solution.
        reason: why there is none, or ``None``.
        detail: a sentence for a person that says more about ``reason`` ("" when none).
        needs: the input that would settle the goal (:attr:`IKResult.needs`), or ``None``.
        family: for a redundant target (:attr:`IKReason.SINGULAR`), a sample of the
            self-motion family; the admissible ones are reported in :attr:`IKResult.family`.
            With no ``reason`` and no admissible branch, an admissible family member makes the
            reason :attr:`IKReason.SINGULAR`.
        nearest: for an unreachable orientation, the solutions reaching the nearest reachable
            one; the admissible ones are reported in ``details["nearest"]`` (the nearest to
            ``q_ref`` in :attr:`IKResult.best`), never as solutions.
        details: solver-specific extras copied into :attr:`IKResult.details`.
    """

    branches: tuple[Branch, ...] = ()
    reason: IKReason | None = None
    detail: str = ""
    needs: IKInput | None = None
    family: tuple[Branch, ...] = ()
    nearest: tuple[Branch, ...] = ()
    details: dict = field(default_factory=dict)


@dataclass(frozen=True)
class FreeAngle:
    """An angle a position goal leaves free (a redundant chain), for the family that samples it.

    Attributes:
        name: its short name in the family's branch labels (``"phi"``, ``"pitch"``).
        sampled: what was sampled, for the joint-limit reason (``"gripper pitches"``).
        redundancy: why the goal leaves the angle free (the detail of the singular reason).
        needs: the input that fixes it.
    """

    name: str
    sampled: str
    redundancy: str
    needs: IKInput


class AnalyticSolver(ABC):
    """Closed-form IK for one frame of a robot: every solution within the joint limits.

    Args:
        robot: the robot model; its geometry is read from the Pinocchio model.
        frame: the end-effector frame (the robot's default frame if ``None``).

    Raises:
        FrameNotFoundError: ``frame`` is not a frame of the model.
        NoClosedFormError: the kinematic structure is not one this solver handles.
    """

    def __init__(self, robot: Robot, frame: str | None = None) -> None:
        self.robot = robot
        self.frame = robot.default_frame if frame is None else frame
        self.frame_id = robot.frame_id(self.frame)
        model = robot.model
        self._lower = model.lowerPositionLimit.copy()
        self._upper = model.upperPositionLimit.copy()
        self._revolute = robot.joint_space.angle_q  # the q entries that wrap by 2π
        self._q_names = robot.q_names
        self._table: list[tuple[int, float, float, bool, float]] | None = None

    # -- what a concrete solver provides --------------------------------------------------------
    @property
    @abstractmethod
    def q_indices(self) -> np.ndarray:
        """Indices in ``q`` of the joints the solver sets; the others keep ``q_ref``."""

    @abstractmethod
    def closed_form(self, target: Target, q_ref: np.ndarray) -> ClosedForm:
        """Every mathematical solution for ``target`` (joint limits not yet applied).

        Args:
            target: the world-frame goal.
            q_ref: a valid configuration; its entries for the joints outside the chain are
                copied into every branch.
        """

    # -- the shared pipeline --------------------------------------------------------------------
    def solve(self, target: Target, q_ref: np.ndarray | None = None) -> IKResult:
        """Every solution for ``target`` within the joint limits, nearest to ``q_ref`` first.

        Args:
            target: the world-frame goal (position [m], and the orientation the solver takes).
            q_ref: reference configuration (``nq``): the ordering of the solutions, and the values
                of the joints outside the solved chain. Neutral if ``None``.

        Returns:
            An :class:`IKResult` with ``method="analytic"`` and ``best`` the first solution.
            ``details["branches"]`` names the branch of each solution; ``details["rejected"]``
            holds the mathematical solutions outside the joint limits
            (``details["rejected_branches"]``, ``["violations"]``). With no solution,
            ``reason`` is :attr:`IKReason.OUT_OF_REACH`, :attr:`~IKReason.OUTSIDE_LIMITS`,
            :attr:`~IKReason.SINGULAR` (with a sample of the family in ``family``) or
            :attr:`~IKReason.ORIENTATION_UNREACHABLE` (with the solution for the nearest
            reachable orientation in ``best``).
        """
        if not isinstance(target, Target):
            raise KinframeError(
                f"solve() takes a kinframe.ik.Target, got {type(target).__name__}; "
                f"build one with Target(position, ...)"
            )
        q_ref = self.robot.neutral() if q_ref is None else self.robot.check_q(q_ref)
        found = self.closed_form(target, q_ref)
        details = dict(found.details)
        family = [q for q, _ in self._admissible(found.family)[0]]
        ref = q_ref.tolist()
        nearest = self._sorted(self._admissible(found.nearest)[0], ref)
        if found.nearest:
            details["nearest"] = nearest
        valid, rejected = self._admissible(found.branches)
        valid.sort(key=lambda item: math.dist(item[0].tolist(), ref))
        rejected.sort(key=lambda item: math.dist(item[0].tolist(), ref))
        details["branches"] = [label for _, label in valid]
        details["rejected"] = [q for q, _ in rejected]
        details["rejected_branches"] = [label for _, label in rejected]
        details["violations"] = [self._violations(q) for q, _ in rejected]
        solutions = [q for q, _ in valid]
        if not solutions:
            reason, detail = found.reason, found.detail
            if reason is None and family:
                reason, detail = IKReason.SINGULAR, "no isolated solution"
            elif reason is None and rejected:
                label, why = rejected[0][1], "; ".join(details["violations"][0])
                reason, detail = IKReason.OUTSIDE_LIMITS, f"nearest branch {label}: {why}"
            elif reason is None:
                reason = IKReason.OUT_OF_REACH
            return IKResult(
                [],
                reason,
                detail,
                method="analytic",
                best=nearest[0] if nearest else None,
                family=family if reason is IKReason.SINGULAR else [],
                details=details,
                needs=found.needs,
            )
        best = solutions[0]
        reached = self.robot.fk(best, self.frame)[:3, 3]
        return IKResult(
            solutions,
            position_error=math.dist(reached.tolist(), target.position.tolist()),
            orientation_error=self.orientation_error(best, target),
            method="analytic",
            best=best,
            details=details,
        )

    @staticmethod
    def _sorted(items: list[tuple[np.ndarray, str]], ref: list[float]) -> list[np.ndarray]:
        """The configurations of ``items``, nearest to ``ref`` first."""
        return [q for q, _ in sorted(items, key=lambda item: math.dist(item[0].tolist(), ref))]

    def orientation_error(self, q: np.ndarray, target: Target) -> float:
        """Rotation angle [rad] between the frame at ``q`` (Pinocchio FK) and the target (0 for
        a position-only target)."""
        if target.rotation is None:
            return 0.0
        rotation = self.robot.fk(q, self.frame)[:3, :3]
        return float(np.linalg.norm(pin.log3(target.rotation.T @ rotation)))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.robot.name!r}, frame={self.frame!r})"

    # -- helpers --------------------------------------------------------------------------------
    def _free_angle_family(
        self, branches_at: Callable[[float], ClosedForm], free: FreeAngle
    ) -> ClosedForm:
        """The answer to a position goal that leaves one angle free: a sampled family.

        The closed form is solved at :data:`FAMILY_SIZE` values of the free angle evenly spaced
        over [−π, π); every branch found joins the self-motion family, labelled
        ``"{name}=value branch"``. The reason is :attr:`IKReason.OUTSIDE_LIMITS` when no family
        member is within the limits, :attr:`IKReason.SINGULAR` otherwise; either needs the
        angle (``free.needs``).

        Args:
            branches_at: the closed form with the free angle fixed to a value [rad].
            free: what the angle is, for the labels and the reasons.
        """
        family = tuple(
            Branch(branch.q, f"{free.name}={value:.4f} {branch.label}")
            for value in np.linspace(-math.pi, math.pi, FAMILY_SIZE, endpoint=False)
            for branch in branches_at(float(value)).branches
        )
        if not self._admissible(family)[0]:
            return ClosedForm(
                reason=IKReason.OUTSIDE_LIMITS,
                detail=f"no solution within the limits for any of {FAMILY_SIZE} sampled "
                f"{free.sampled}",
                needs=free.needs,
                family=family,
            )
        return ClosedForm(
            reason=IKReason.SINGULAR, detail=free.redundancy, needs=free.needs, family=family
        )

    def _joint_table(self) -> list[tuple[int, float, float, bool, float]]:
        """(index, lower, upper, revolute, centre of the range) per solved joint."""
        if self._table is None:
            table = []
            for i in (int(k) for k in self.q_indices):
                lo, hi = float(self._lower[i]), float(self._upper[i])
                centre = 0.5 * (lo + hi) if math.isfinite(lo) and math.isfinite(hi) else 0.0
                table.append((i, lo, hi, bool(self._revolute[i]), centre))
            self._table = table
        return self._table

    def _wrap(self, q: np.ndarray) -> tuple[list[float], bool]:
        """``q`` as a list with the solved angles wrapped into their limits, and whether every
        solved joint is then within its limits.

        Each revolute angle moves by the multiple of 2π that brings it nearest to the middle of
        its range, so an angle inside the limits (up to :data:`TOL_LIMIT`) is always found; it
        is then clipped exactly onto the range.
        """
        values = q.tolist()
        ok = True
        for i, lo, hi, revolute, centre in self._joint_table():
            v = values[i]
            if revolute:
                v -= math.tau * round((v - centre) / math.tau)
            if lo - TOL_LIMIT <= v <= hi + TOL_LIMIT:
                v = min(hi, max(lo, v))
            else:
                ok = False
            values[i] = v
        return values, ok

    def wrap_into_limits(self, q: np.ndarray) -> np.ndarray:
        """``q`` with each solved revolute angle moved by a multiple of 2π into its limits
        (when one exists; otherwise to the representative nearest the middle of the range)."""
        return np.array(self._wrap(np.asarray(q, dtype=float))[0])

    def _admissible(
        self, branches: tuple[Branch, ...]
    ) -> tuple[list[tuple[np.ndarray, str]], list[tuple[np.ndarray, str]]]:
        """Wrap, deduplicate and split branches into (within limits, outside limits)."""
        seen: list[list[float]] = []
        valid: list[tuple[np.ndarray, str]] = []
        rejected: list[tuple[np.ndarray, str]] = []
        for branch in branches:
            values, ok = self._wrap(branch.q)
            if any(self._same(values, other) for other in seen):
                continue
            seen.append(values)
            (valid if ok else rejected).append((np.array(values), branch.label))
        return valid, rejected

    def _same(self, a: list[float], b: list[float]) -> bool:
        for i, _, _, revolute, _ in self._joint_table():
            diff = a[i] - b[i]
            if revolute:  # angles are compared modulo 2π: −π and π are one configuration
                diff = (diff + math.pi) % math.tau - math.pi
            if abs(diff) > TOL_DEDUP:
                return False
        return True

    def _violations(self, q: np.ndarray) -> list[str]:
        return [
            f"{self._q_names[i]}={q[i]:.6g} not in [{lo:.6g}, {hi:.6g}]"
            for i, lo, hi, _, _ in self._joint_table()
            if q[i] < lo - TOL_LIMIT or q[i] > hi + TOL_LIMIT
        ]
