"""``solve_ik``: one entry point for every IK solver, closed form first where one applies."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kinframe.exceptions import KinframeError, MissingExtraError
from kinframe.ik.base import IKResult, Target
from kinframe.robot import Robot

__all__ = ["METHODS", "as_target", "closed_form_solver", "solve_ik"]

#: ``"auto"``: a closed form when one applies to the robot and frame, else ``"dls"``.
METHODS = ("auto", "analytic", "dls", "sr", "pinv")


def as_target(target: Target | np.ndarray | Sequence[float]) -> Target:
    """A :class:`Target` from a Target, a 4×4 pose, or a 2- or 3-vector position [m]."""
    if isinstance(target, Target):
        return target
    arr = np.asarray(target, dtype=float)
    if arr.shape == (4, 4):
        return Target.from_transform(arr)
    return Target(arr)


def closed_form_solver(robot: Robot, frame: str | None = None):
    """The closed-form solver for ``robot``'s ``frame``, or ``None`` when none applies.

    Every choice is read from the model's structure (joint types, axes, placements): the
    chapter's kinds of chain get the solvers of :mod:`kinframe.ik.analytic` (planar chains,
    Roger's arms, Rhino-like 5R arms, see :func:`~kinframe.ik.analytic.analytic_solver`); 6R
    arms that subproblem decomposition solves (the UR family, spherical wrists) get
    :mod:`kinframe.ik.subproblem` when its compiled backend is installed.

    Raises:
        FrameNotFoundError: ``frame`` is not a frame of the model.
    """
    frame = frame or robot.default_frame
    # Closed-form solvers precompute their geometry: one per (robot, frame), kept by the robot.
    key = (_CLOSED_FORM, frame)
    cache = robot.solver_cache
    if key in cache:  # the hot path
        return cache[key]
    robot.frame_id(frame)
    from kinframe.ik.analytic import NoClosedFormError, analytic_solver

    solver = analytic_solver(robot, frame)
    if solver is None:
        from kinframe.ik.subproblem import SubproblemSolver

        try:
            solver = SubproblemSolver(robot, frame)
        except (NoClosedFormError, MissingExtraError):
            solver = None  # not a decomposable 6R chain, or the optional backend is missing
    cache[key] = solver
    return solver


def solve_ik(
    robot: Robot,
    target: Target | np.ndarray | Sequence[float],
    frame: str | None = None,
    *,
    method: str = "auto",
    q0: np.ndarray | None = None,
    **options,
) -> IKResult:
    """Solve inverse kinematics for ``frame`` (the robot's default frame if ``None``).

    Args:
        robot: the robot.
        target: a :class:`Target` (world-frame position [m], optional orientation), a 4×4
            world-frame pose, or a position.
        frame: the frame to place.
        method: ``"auto"`` (closed form when available, else ``"dls"``), ``"analytic"``
            (closed form or an error), or a numeric step rule: ``"dls"`` (damped least squares
            with adaptive damping), ``"sr"`` (SR-inverse, Eq. 3.26), ``"pinv"`` (J#).
        q0: initial guess for numeric solvers; the reference posture that orders closed-form
            solutions (nearest first).
        **options: passed to :func:`kinframe.ik.numeric.solve_numeric` (tolerances, restarts,
            time budget, seed, null-space objective).

    Returns:
        An :class:`IKResult`: every solution within joint limits for closed forms, the converged
        solution for numeric solvers; ``reason`` says why there is none.
    """
    if method not in METHODS:
        raise KinframeError(f"unknown IK method {method!r}; use one of {', '.join(METHODS)}")
    frame = frame or robot.default_frame
    if method == "auto" and type(target) is np.ndarray:
        # The hot path (a 4×4 pose for a UR arm: a few µs in all): a cached closed-form solver
        # that takes the pose as it is, and a result that needs no numeric retry.
        solver = robot.solver_cache.get((_CLOSED_FORM, frame))
        if getattr(solver, "accepts_pose_matrix", False) and target.shape == (4, 4):
            result = solver.solve(target, q0)
            if result.reason is None or not _retry_numeric(result):
                return result
            return _solve_numeric(robot, target, frame, method, q0, options)
    if method in ("auto", "analytic"):
        solver = closed_form_solver(robot, frame)
        if solver is None and method == "analytic":
            raise KinframeError(
                f"no closed-form IK for {robot.name} frame {frame!r}; "
                "use a numeric method (dls, sr or pinv)"
            )
        if solver is not None:
            # A solver that takes 4×4 poses validates them and q0 itself: hand them over as
            # they are (the hot path of a UR arm: a few µs saved per call).
            if (
                type(target) is np.ndarray
                and target.shape == (4, 4)
                and getattr(solver, "accepts_pose_matrix", False)
            ):
                goal, q_ref = target, q0
            else:
                goal = target = as_target(target)
                q_ref = None if q0 is None else robot.check_q(q0)
            try:
                result = solver.solve(goal, q_ref=q_ref)
            except KinframeError as exc:
                from kinframe.ik.analytic import NoClosedFormError

                if method == "analytic" or not isinstance(exc, NoClosedFormError):
                    raise
                result = None  # this kind of goal has no closed form: solve numerically
            # "auto" answers a redundant goal (infinitely many solutions) with one numeric
            # solution near q0, and retries numerically where the closed form says it may have
            # missed a singular pose; "analytic" reports what the closed form found.
            if result is not None and (method == "analytic" or not _retry_numeric(result)):
                return result
    return _solve_numeric(robot, target, frame, method, q0, options)


_CLOSED_FORM = "closed_form"


def _retry_numeric(result: IKResult) -> bool:
    """True when "auto" should answer numerically what the closed form did not solve: a
    redundant goal (infinitely many solutions), or a singular pose it may have missed."""
    return (result.reason or "").startswith("singular") or bool(result.details.get("retry_numeric"))


def _solve_numeric(robot, target, frame, method, q0, options) -> IKResult:
    from kinframe.ik.numeric import solve_numeric

    robot.frame_id(frame)
    q_ref = None if q0 is None else robot.check_q(q0)
    method = "dls" if method in ("auto", "analytic") else method
    return solve_numeric(robot, as_target(target), frame, method=method, q0=q_ref, **options)
