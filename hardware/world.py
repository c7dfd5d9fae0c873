"""World-frame targets of a Rhino XR session: a tool point with the gripper pitch and roll →
joint values.

kinframe's resolution layer (``solve_ik`` with a ``rhino_target``) picks the Rhino's closed form
from the model and returns every branch within the URDF's limits; of those within the soft
limits (and the margin estimated counts keep), the session takes the one nearest the current
posture, which moves the arm least, and checks its forward kinematics on the target. With a
workcell, the session takes the nearest branch whose whole move is collision free
(:mod:`kinframe_hardware.collision_guard`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kinframe.exceptions import UnreachableTargetError
from kinframe.ik import IKReason, solve_ik
from kinframe.ik.analytic.rhino import RhinoTarget
from kinframe.robot import Robot

from .exceptions import RhinoError
from .journal import Journal
from .limits import SoftLimits
from .state import ArmState

__all__ = ["solve_tool", "tool_solutions"]


def solve_tool(
    robot: Robot, limits: SoftLimits, goal: RhinoTarget, now: ArmState, journal: Journal
) -> np.ndarray:
    """Joint values (6, the gripper kept at ``now``'s opening) that reach ``goal``: of every
    closed-form branch within the soft limits, the one nearest ``now`` (the first of
    :func:`tool_solutions`). Sends nothing; refusals are journaled."""
    return tool_solutions(robot, limits, goal, now, journal)[0]


def tool_solutions(
    robot: Robot, limits: SoftLimits, goal: RhinoTarget, now: ArmState, journal: Journal
) -> list[np.ndarray]:
    """Every closed-form branch that reaches ``goal`` within the soft limits (6 values, the
    gripper kept at ``now``'s opening), nearest ``now`` first (the collision guard takes the
    first whose move is free). Sends nothing; refusals are journaled.

    Raises:
        UnreachableTargetError: no IK solution, or none within the soft limits.
        RhinoError: a solution misses the target (a solver fault).
    """
    where = (
        f"tool at ({', '.join(f'{v:g}' for v in goal.position)}) m, pitch {goal.pitch:g}, "
        f"roll {goal.roll:g} rad"
    )
    # Every branch within the URDF's limits, nearest to the current posture first.
    result = solve_ik(robot, goal, "tool", method="analytic", q0=now.q)
    if not result.solutions:
        journal.record("event", what="refused", reason=result.message, target=goal.position)
        raise UnreachableTargetError(
            f"{where} is not reachable ({result.message or 'no solution'}); nothing sent",
            reason=(result.reason or IKReason.OUT_OF_REACH).value,
        )
    admissible, narrowed = _admissible(limits, result.solutions, now)
    if not admissible:
        journal.record("event", what="refused", reason="soft limits", target=goal.position)
        why = (
            " (narrowed by the margin estimated counts keep until the arm is homed again)"
            if narrowed
            else ""
        )
        raise UnreachableTargetError(
            f"{where}: every IK solution is outside the soft limits{why}; nothing sent",
            reason=IKReason.OUTSIDE_LIMITS.value,
        )
    # The branch nearest the current posture moves the arm least.
    ranked = sorted(admissible, key=lambda q: float(np.linalg.norm(q[:-1] - now.q[:-1])))
    for q in ranked:
        miss = float(np.linalg.norm(robot.fk(q, "tool")[:3, 3] - goal.position))
        if miss > 1e-6:
            raise RhinoError(
                f"the IK solution misses {where} by {miss:.3g} m (a solver fault); nothing sent"
            )
    return ranked


def _admissible(
    limits: SoftLimits, solutions: Sequence[np.ndarray], now: ArmState
) -> tuple[list[np.ndarray], bool]:
    """The solutions within the soft limits and the estimate margin, the gripper kept at its
    opening; and whether the margin refused some that the soft limits allow."""
    admissible = []
    narrowed = False
    for solution in solutions:
        q = np.asarray(solution, dtype=float).reshape(-1).copy()
        q[-1] = now.q[-1]  # the gripper keeps its opening
        if limits.violations(q):
            continue
        if limits.violations(q, limits.margin(q, now)):
            narrowed = True
            continue
        admissible.append(q)
    return admissible, narrowed
