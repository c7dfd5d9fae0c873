"""The :class:`~kinframe.ik.base.IKResult` of a numeric solve, for every way it can end."""

from __future__ import annotations

import math

import numpy as np

from kinframe.chain import Chain
from kinframe.ik.base import IKReason, IKResult, StopCause
from kinframe.ik.numeric.search import SearchEnd
from kinframe.ik.numeric.task import FrameKinematics, Goal

__all__ = ["no_joints", "out_of_reach", "search_result"]


def search_result(
    end: SearchEnd, kinematics: FrameKinematics, goal: Goal, method: str, requested: int
) -> IKResult:
    """The solutions a search found, or why it found none (its best configuration's errors).

    ``requested`` > 1 (``n_solutions``) adds ``requested`` and ``solution_errors`` to the
    details; configurations the options' ``accept`` refused are ``details["refused"]``.
    """
    details: dict = {}
    if requested > 1:
        details["requested"] = requested
        details["solution_errors"] = end.errors
    if end.refused:
        details["refused"] = list(end.refused)
    reason: IKReason | None = None
    detail = ""
    if end.solutions:
        position_error, orientation_error = end.errors[0]
    else:
        position_error, orientation_error = kinematics.errors(end.best, goal)
        what = f"position error {position_error:.3g} m"
        if goal.pose:
            what += f", orientation error {orientation_error:.3g} rad"
        budget = "time budget" if end.stop is StopCause.TIME_BUDGET else f"{end.restarts} restarts"
        reason = IKReason.NOT_CONVERGED
        detail = f"best {what} after {end.iterations} iterations and {budget}"
    return IKResult(
        end.solutions,
        reason=reason,
        detail=detail,
        position_error=position_error,
        orientation_error=orientation_error,
        iterations=end.iterations,
        method=method,
        stop=end.stop,
        restarts=end.restarts,
        best=end.best,
        details=details,
    )


def out_of_reach(chain: Chain, position: np.ndarray, tol: float, method: str) -> IKResult | None:
    """The failure of a goal ``position`` [m] farther from the chain's first joint than the
    chain extends (by more than ``tol``), else ``None``."""
    radius = chain.reach
    if radius is None or not chain.joints:
        return None
    d = position - chain.origin
    distance = math.sqrt(d.dot(d))
    if distance <= radius + tol:
        return None
    return IKResult(
        [],
        reason=IKReason.OUT_OF_REACH,
        detail=(
            f"the target is {distance:.6g} m from the first joint, "
            f"the chain reaches at most {radius:.6g} m"
        ),
        method=method,
        stop=StopCause.OUT_OF_REACH,
    )


def no_joints(kinematics: FrameKinematics, goal: Goal, method: str) -> IKResult:
    """A robot without joints: its frame is where it is; the goal is met or out of reach."""
    q = np.zeros(kinematics.model.nq)
    errors = kinematics.errors(q, goal)
    met = goal.met(errors)
    return IKResult(
        [q] if met else [],
        reason=None if met else IKReason.OUT_OF_REACH,
        detail="" if met else "the robot has no joints to move its frame",
        position_error=errors[0],
        orientation_error=errors[1],
        method=method,
        stop=StopCause.CONVERGED if met else StopCause.OUT_OF_REACH,
        best=q,
    )
