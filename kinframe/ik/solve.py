"""``solve_ik``: one entry point for every IK solver, closed form first where one applies."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol, cast

import numpy as np

from kinframe.exceptions import KinframeError, MissingExtraError
from kinframe.ik.base import IKReason, IKResult, Target
from kinframe.ik.inputs import IKInput, IKInputError
from kinframe.robot import Robot

if TYPE_CHECKING:
    from kinframe.ik.collision_free import SceneLike

__all__ = ["METHODS", "ClosedFormSolver", "as_target", "closed_form_solver", "solve_ik"]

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


class ClosedFormSolver(Protocol):
    """What :func:`closed_form_solver` hands out: every solution of one frame's goals."""

    def solve(self, target: Any, q_ref: np.ndarray | None = None) -> IKResult: ...


def closed_form_solver(robot: Robot, frame: str | None = None) -> ClosedFormSolver | None:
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
        return cast("ClosedFormSolver | None", cache[key])
    robot.frame_id(frame)
    from kinframe.ik.analytic import NoClosedFormError, analytic_solver

    solver: ClosedFormSolver | None = analytic_solver(robot, frame)
    if solver is None:
        from kinframe.ik.subproblem import SubproblemSolver

        try:
            solver = SubproblemSolver(robot, frame)
        except (NoClosedFormError, MissingExtraError):
            solver = None  # not a decomposable 6R chain, or the optional backend is missing
    cache[key] = solver
    return solver


def solve_ik(  # noqa: PLR0913  keyword-only options with defaults
    robot: Robot,
    target: Target | np.ndarray | Sequence[float],
    frame: str | None = None,
    *,
    method: str = "auto",
    q0: np.ndarray | None = None,
    scene: SceneLike | None = None,
    padding: float | None = None,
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
        scene: obstacles the solutions must not touch: a :class:`~kinframe.collision.Scene`,
            a TOML scene file, or a :class:`~kinframe.collision.CollisionChecker` of this
            robot. With a scene (or a ``padding`` alone: self-collisions only) no solution
            collides: closed forms drop the colliding branches, numeric solvers restart from
            the next start when a converged configuration collides
            (:mod:`kinframe.ik.collision_free`). ``None`` (and no padding): no collision check
            at all.
        padding: clearance [m] every pair keeps (``None``: the scene's own).
        **options: passed to :func:`kinframe.ik.numeric.solve_numeric` (tolerances, restarts,
            time budget, seed, null-space objective).

    Returns:
        An :class:`IKResult`: every solution within joint limits for closed forms, the converged
        solution for numeric solvers; ``reason`` says why there is none
        (:attr:`IKReason.IN_COLLISION` when every solution found collides). With a scene,
        :attr:`IKResult.colliding` holds the solutions left out and their pairs.

    Raises:
        IKInputError: ``method="analytic"`` for a robot, frame or goal without a closed form.
        SceneError: the scene file cannot be read or does not fit the robot.
    """
    if method not in METHODS:
        raise KinframeError(f"unknown IK method {method!r}; use one of {', '.join(METHODS)}")
    frame = frame or robot.default_frame
    if scene is not None or padding is not None:
        return _collision_free(robot, target, frame, method, q0, scene, padding, options)
    if method in ("auto", "analytic"):
        result = _closed_form_answer(robot, target, frame, method, q0)
        if result is not None:
            return result
    from kinframe.ik.numeric import solve_numeric

    robot.frame_id(frame)
    q_ref = None if q0 is None else robot.check_q(q0)
    numeric = "dls" if method in ("auto", "analytic") else method
    return solve_numeric(robot, as_target(target), frame, method=numeric, q0=q_ref, **options)


def _collision_free(  # noqa: PLR0913  solve_ik's own arguments, handed over as they came
    robot: Robot,
    target: Target | np.ndarray | Sequence[float],
    frame: str,
    method: str,
    q0: np.ndarray | None,
    scene: SceneLike | None,
    padding: float | None,
    options: dict[str, Any],
) -> IKResult:
    """:func:`solve_ik` with no colliding solution (:mod:`kinframe.ik.collision_free`)."""
    from kinframe.ik import collision_free

    checker = collision_free.collision_checker(robot, scene, padding)
    if method in ("auto", "analytic"):
        result = _closed_form_answer(robot, target, frame, method, q0)
        if result is not None:
            solver = closed_form_solver(robot, frame)
            return collision_free.drop_colliding(result, checker, solver, target)
    from kinframe.ik.numeric import solve_numeric

    robot.frame_id(frame)
    q_ref = None if q0 is None else robot.check_q(q0)
    numeric = "dls" if method in ("auto", "analytic") else method
    accepting = collision_free.with_acceptance(checker, options)
    result = solve_numeric(robot, as_target(target), frame, method=numeric, q0=q_ref, **accepting)
    return collision_free.numeric_verdict(result, checker)


_CLOSED_FORM = "closed_form"


def _closed_form_answer(
    robot: Robot,
    target: Target | np.ndarray | Sequence[float],
    frame: str,
    method: str,
    q0: np.ndarray | None,
) -> IKResult | None:
    """The closed form's answer, or ``None`` when ``"auto"`` should solve numerically: no
    closed form applies, or it found a redundant goal (infinitely many solutions, answered by
    one numeric solution near ``q0``), or it may have missed a singular pose."""
    solver = closed_form_solver(robot, frame)
    if solver is None:
        if method == "analytic":
            raise IKInputError(
                f"no closed-form IK for {robot.name} frame {frame!r}; use ",
                IKInput.NUMERIC_METHOD,
            )
        return None
    if (
        type(target) is np.ndarray
        and target.shape == (4, 4)
        and getattr(solver, "accepts_pose_matrix", False)
    ):
        # A solver that takes 4×4 poses validates them and q0 itself: hand them over as they are.
        goal: Target | np.ndarray = target
        q_ref = q0
    else:
        goal = as_target(target)
        q_ref = None if q0 is None else robot.check_q(q0)
    from kinframe.ik.analytic import NoClosedFormError

    try:
        result = solver.solve(goal, q_ref=q_ref)
    except NoClosedFormError:
        if method == "analytic":
            raise
        return None  # this kind of goal has no closed form: solve numerically
    if method == "analytic" or (result.reason is not IKReason.SINGULAR and result.conclusive):
        return result
    return None
