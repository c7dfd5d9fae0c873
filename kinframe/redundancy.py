"""Redundant manipulators: null spaces, self-motion manifolds and internal motions (section 3.7).

A robot is redundant for a task when its Jacobian J (n×m, n task rows, m joints) has a null
space: joint velocities θ̇ with J θ̇ = 0 move the robot without moving the task, along the
*self-motion manifold* of the current endpoint. This module

* gives the null space (:func:`null_space`, from the SVD of Pinocchio's task Jacobian) and the
  chapter's closed-form null vector of the planar 3R arm (:func:`planar_3r_null_vector`);
* projects a configuration back onto a task goal by Gauss–Newton iterations
  (:func:`project_onto_task`, :meth:`kinframe.tasks.HeldTask.project`);
* traces a self-motion manifold (:func:`trace_self_motion`, Figures 3.13 and 3.14): a
  predictor step along the null space, then the Gauss–Newton correction, so the task drift
  stays at round-off level; it detects a closed loop and stops at joint limits;
* climbs a scalar objective along the self-motion: the internal motion κ = (I − J⁺J) ∂p/∂θ of
  Eqs. 3.23–3.24 with a zero task velocity (:func:`ascend_self_motion`, which runs
  kinframe's one null-space ascent, :func:`kinframe.ascent.null_space_ascent`, on a
  :class:`~kinframe.tasks.HeldTask`).

Task goals are 4×4 world poses ``T_world_frame`` or task coordinates, and the task rows those
of :mod:`kinframe.tasks` (``"planar"``: x, y; ``"planar_pose"``: x, y, φ; ``"position"``;
``"full"``: position and orientation, world-aligned).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from kinframe.ascent import (
    RCOND,
    AscentProblem,
    AscentSteps,
    Correction,
    RedundancyError,
    null_space,
    null_space_ascent,
    require_count,
    require_number,
)
from kinframe.robot import Robot
from kinframe.tasks import TASKS, HeldTask, resolve_task, task_dimension, task_error

__all__ = [
    "AscentProblem",
    "AscentSteps",
    "Correction",
    "HeldTask",
    "Projection",
    "RedundancyError",
    "SelfMotion",
    "SelfMotionAscent",
    "TraceSettings",
    "ascend_self_motion",
    "null_space",
    "null_space_ascent",
    "planar_3r_null_vector",
    "project_onto_task",
    "task_error",
    "trace_self_motion",
]


def planar_3r_null_vector(q: np.ndarray | Sequence[float], lengths: Sequence[float]) -> np.ndarray:
    """The chapter's closed-form null vector of the planar 3R arm (section 3.7).

    θ̇_null = [l2 l3 s3, −l2 l3 s3 − l1 l3 s23, l1 l2 s2 + l1 l3 s23]: the cross product of the
    two rows of the 2×3 Jacobian, so J θ̇_null = 0; it vanishes where J loses rank.

    Args:
        q: joint angles (θ1, θ2, θ3) [rad].
        lengths: link lengths (l1, l2, l3) [m].

    Returns:
        The (unnormalised) null vector [m² per rad of θ̇ scale].
    """
    theta = np.asarray(q, dtype=float).reshape(-1)
    ell = np.asarray(lengths, dtype=float).reshape(-1)
    if theta.shape != (3,) or ell.shape != (3,):
        raise RedundancyError(
            f"the 3R null vector takes 3 joint angles and 3 link lengths, got {theta.size} "
            f"and {ell.size}"
        )
    l1, l2, l3 = ell
    s2, s3, s23 = math.sin(theta[1]), math.sin(theta[2]), math.sin(theta[1] + theta[2])
    return np.array([l2 * l3 * s3, -l2 * l3 * s3 - l1 * l3 * s23, l1 * l2 * s2 + l1 * l3 * s23])


@dataclass(frozen=True)
class Projection:
    """The settings of :func:`project_onto_task`.

    Attributes:
        joints: velocity indices of the joints allowed to move (all if ``None``).
        tol: convergence tolerance on ‖e‖∞ [m, rad] (≥ 0).
        max_iterations: iteration cap (≥ 0).
    """

    joints: Sequence[int] | np.ndarray | None = None
    tol: float = 1e-12
    max_iterations: int = 30

    def __post_init__(self) -> None:
        require_number("tol", self.tol, positive=False)
        require_count("max_iterations", self.max_iterations, 0)


def project_onto_task(
    robot: Robot,
    q: np.ndarray,
    goal: np.ndarray,
    frame: str | None = None,
    task: str = "full",
    **settings: Any,
) -> tuple[np.ndarray, float]:
    """Gauss–Newton projection of ``q`` onto the configurations that meet ``goal``
    (:meth:`kinframe.tasks.HeldTask.project`).

    Args:
        robot: the model.
        q: start configuration (``nq``).
        goal: the frame's goal pose ``T_world_frame`` (4×4) or task coordinates.
        frame: the frame (the robot's default if ``None``).
        task: which rows of the pose to meet (see :mod:`kinframe.tasks`).
        settings: ``joints``, ``tol``, ``max_iterations`` (see :class:`Projection`).

    Returns:
        ``(q, error)``: the corrected configuration and its final ‖e‖∞ (> ``tol`` when the
        iteration did not converge, e.g. for an unreachable goal).
    """
    options = Projection(**settings)
    held = HeldTask(robot, goal, frame, task, options.joints)
    return held.project(q, options.tol, options.max_iterations)


@dataclass(frozen=True)
class SelfMotionAscent:
    """The settings of :func:`ascend_self_motion`.

    Attributes:
        frame, task: the frame and the task rows held fixed (default ``"planar"``).
        joints: velocity indices of the joints allowed to move (all if ``None``).
        max_step: largest joint step per iteration [rad].
        max_iterations: iteration cap.
        tol: stop when the accepted step is shorter than this [rad].
        task_tol: Gauss–Newton tolerance [m, rad].
    """

    frame: str | None = None
    task: str = "planar"
    joints: Sequence[int] | np.ndarray | None = None
    max_step: float = 0.1
    max_iterations: int = 100
    tol: float = 1e-10
    task_tol: float = 1e-12
    steps: AscentSteps = field(init=False, repr=False)

    def __post_init__(self) -> None:
        steps = AscentSteps(
            max_step=self.max_step, tol=self.tol, max_iterations=self.max_iterations
        )
        object.__setattr__(self, "steps", steps)


def ascend_self_motion(
    robot: Robot,
    q: np.ndarray,
    goal: np.ndarray,
    objective: Callable[[np.ndarray], float],
    gradient: Callable[[np.ndarray], np.ndarray],
    **settings: Any,
) -> tuple[np.ndarray, int]:
    """Maximise ``objective`` along the self-motion of ``goal`` (Eqs. 3.23–3.24 with ẋ = 0).

    Each iteration moves along the null-space projection of the gradient, κ = (I − J⁺J) ∂p/∂θ
    (Eq. 3.24), with a Barzilai–Borwein step length (a secant estimate of the curvature of p
    along the manifold, capped at ``max_step``), re-projects onto the goal by Gauss–Newton and
    halves the step if p decreased (:func:`null_space_ascent`). It stops when a step moves less
    than ``tol`` [rad].

    Args:
        robot: the model.
        q: a configuration meeting ``goal`` (``nq``).
        goal: the pose held fixed ``T_world_frame`` (4×4), or task coordinates.
        objective: p(q), to maximise.
        gradient: ∂p/∂q (``nv``).
        settings: ``frame``, ``task``, ``joints``, ``max_step``, ``max_iterations``, ``tol``,
            ``task_tol`` (see :class:`SelfMotionAscent`).

    Returns:
        ``(q, iterations)``: the (locally) optimal configuration on the self-motion.
    """
    options = SelfMotionAscent(**settings)
    held = HeldTask(robot, goal, options.frame, options.task, options.joints)
    q, _ = held.project(q, options.task_tol)
    problem = _self_motion_problem(held, objective, gradient, options.task_tol)
    return null_space_ascent(q, problem, options.steps)


def _self_motion_problem(
    held: HeldTask,
    objective: Callable[[np.ndarray], float],
    gradient: Callable[[np.ndarray], np.ndarray],
    tol: float,
) -> AscentProblem:
    """The ascent along ``held``'s self-motion: Gauss–Newton to ``tol`` after each step."""
    model = held.robot.model

    def correct(q: np.ndarray, _budget: int, _free: np.ndarray) -> Correction:
        q, err = held.project(q, tol)
        return Correction(q, err <= tol)

    return AscentProblem(
        jacobian=held.jacobian,
        gradient=gradient,
        correct=correct,
        integrate=lambda q, dq: pin.integrate(model, q, dq),
        difference=lambda q0, q1: pin.difference(model, q0, q1),
        columns=held.columns,
        objective=objective,
    )


# -- self-motion traces -------------------------------------------------------------------------
@dataclass(frozen=True)
class SelfMotion:
    """A traced self-motion manifold (Figures 3.13, 3.14).

    Attributes:
        q: the configurations (K, nq), in order along the trace [rad, m].
        arc_length: cumulative joint-space arc length at each configuration (K,) [rad].
        goal: the fixed pose of the frame ``T_world_frame`` (4×4), that of the start.
        frame: the traced frame.
        task: the fixed task rows (``"planar"``, ``"full"`` …).
        closed: True when the trace came back to its start (a closed loop).
        stops: why each traced direction ended: ``"closed loop"``, ``"joint limit: …"``,
            ``"max steps"`` or ``"singular: …"``.
        position_drift: largest distance [m] of the frame from the goal over the trace,
            measured by Pinocchio forward kinematics (on the task's rows).
        orientation_drift: largest rotation [rad] from the goal orientation over the trace
            (0 when the task has no orientation rows).
    """

    q: np.ndarray
    arc_length: np.ndarray
    goal: np.ndarray
    frame: str
    task: str
    closed: bool
    stops: tuple[str, ...]
    position_drift: float
    orientation_drift: float

    @property
    def length(self) -> float:
        """Total joint-space arc length of the trace [rad]."""
        return float(self.arc_length[-1])

    @property
    def hit_limit(self) -> bool:
        """True when the trace stopped at a joint limit."""
        return any(s.startswith("joint limit") for s in self.stops)

    def __len__(self) -> int:
        return int(self.q.shape[0])


@dataclass(frozen=True)
class TraceSettings:
    """The settings of :func:`trace_self_motion`.

    Attributes:
        step: joint-space step length h [rad] (> 0).
        max_steps: step cap per direction (> 0).
        direction: initial joint-space direction (projected onto the null space); default the
            first SVD null vector, signed so that its largest entry is positive.
        tangent: optional null-vector function ``q -> (nv,)`` or ``(nv, k)`` replacing the SVD,
            e.g. ``lambda q: planar_3r_null_vector(q, lengths)`` (the chapter's vector).
        respect_limits: stop at the joint limits; otherwise revolute angles run freely and a
            loop closes modulo 2π.
        bidirectional: trace both ways from ``q0`` when the first direction does not close.
        tol: Gauss–Newton tolerance on the task error [m, rad].
    """

    step: float = 0.02
    max_steps: int = 5000
    direction: np.ndarray | Sequence[float] | None = None
    tangent: Callable[[np.ndarray], np.ndarray] | None = None
    respect_limits: bool = True
    bidirectional: bool = True
    tol: float = 1e-12

    def __post_init__(self) -> None:
        if not (self.step > 0 and math.isfinite(self.step)):
            raise RedundancyError(
                f"step must be a positive joint-space length [rad], got {self.step!r}"
            )
        require_count("max_steps", self.max_steps, 1)


def trace_self_motion(
    robot: Robot,
    q0: np.ndarray,
    frame: str | None = None,
    task: str | None = None,
    **settings: Any,
) -> SelfMotion:
    """Trace the self-motion manifold through ``q0`` by integrating the null space.

    Each step is a predictor q + h t along the unit null vector t that continues the previous
    direction (the null-space projection of the last secant), then the Gauss–Newton projection
    (:meth:`~kinframe.tasks.HeldTask.project`) back onto the start pose of the frame, so the
    drift stays at round-off level instead of growing with the integration error. A step whose
    correction fails or jumps is halved. The trace stops when it returns to ``q0`` (a closed
    loop), at a joint limit, at a singularity (the null space changes dimension), or after
    ``max_steps``; with ``bidirectional`` an open trace is continued from ``q0`` the other way.

    Args:
        robot: a redundant robot for the task (more joints than task rows).
        q0: start configuration (``nq``).
        frame: the frame held fixed (the robot's default if ``None``).
        task: the task rows held fixed (default: ``"planar"`` for planar robots, else
            ``"full"``).
        settings: ``step``, ``max_steps``, ``direction``, ``tangent``, ``respect_limits``,
            ``bidirectional``, ``tol`` (see :class:`TraceSettings`).

    Raises:
        RedundancyError: the task has no null space at ``q0``, or an invalid step.
    """
    options = TraceSettings(**settings)
    task = resolve_task(robot, task)
    q0 = robot.check_q(q0)
    frame = robot.default_frame if frame is None else frame
    if options.respect_limits and not robot.within_limits(q0):
        why = "; ".join(robot.limit_violations(q0))
        raise RedundancyError(f"{robot.name}: q0 is outside the joint limits ({why})")
    tracer = _Tracer(HeldTask(robot, robot.fk(q0, frame).copy(), frame, task), options)
    t0 = tracer.first_direction(q0)
    forward, stop_f, closed = tracer.run(q0, t0)
    stops = [stop_f]
    path = forward
    if not closed and options.bidirectional:
        backward, stop_b, _ = tracer.run(q0, -t0)
        path = backward[::-1] + forward[1:]
        stops = [stop_b, stop_f]
    Q = np.array(path)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Q, axis=0), axis=1))])
    pos_drift, rot_drift = tracer.drift(Q)
    held = tracer.held
    return SelfMotion(
        Q, arc, held.goal, frame, held.task, closed, tuple(stops), pos_drift, rot_drift
    )


class _Tracer:
    """One self-motion trace: the held start pose, the settings, and the predictor–corrector
    steps."""

    def __init__(self, held: HeldTask, options: TraceSettings) -> None:
        self.held, self.options = held, options
        # Revolute angles of q: compared modulo 2π when the limits do not hold them.
        self.angles = held.robot.joint_space.angle_q

    def basis(self, q: np.ndarray) -> np.ndarray:
        """An orthonormal basis of the null space at ``q`` (columns; none at a singularity)."""
        nv = self.held.robot.nv
        if self.options.tangent is None:
            return null_space(self.held.jacobian(q))
        v = np.asarray(self.options.tangent(q), dtype=float)
        v = v.reshape(-1, 1) if v.ndim == 1 else v
        # Orthonormalise the given vectors; a zero vector (a singularity) gives no basis.
        if not np.all(np.isfinite(v)) or np.linalg.norm(v) < 1e-300:
            return np.zeros((nv, 0))
        Qb, r = np.linalg.qr(v)
        keep = np.abs(np.diag(r)) > RCOND * np.abs(r).max()
        return Qb[:, keep]

    def first_direction(self, q0: np.ndarray) -> np.ndarray:
        held, robot = self.held, self.held.robot
        basis = self.basis(q0)
        if basis.shape[1] == 0:
            raise RedundancyError(
                f"{robot.name}: frame {held.frame!r} has no null space for task {held.task!r} "
                f"at q0 ({robot.nv} joints for {task_dimension(held.task)} task rows); it is "
                "not redundant"
            )
        if self.options.direction is None:
            t0 = basis[:, 0]
            return t0 * (1.0 if t0[np.argmax(np.abs(t0))] > 0 else -1.0)
        d = np.asarray(self.options.direction, dtype=float).reshape(-1)
        if d.shape != (robot.nv,):
            raise RedundancyError(f"direction must have {robot.nv} entries, got {d.size}")
        return basis @ (basis.T @ d)

    def distance(self, a: np.ndarray, b: np.ndarray) -> float:
        d = a - b
        if not self.options.respect_limits:
            d = np.where(self.angles, np.remainder(d + math.pi, math.tau) - math.pi, d)
        return float(np.linalg.norm(d))

    def run(self, q0: np.ndarray, t0: np.ndarray) -> tuple[list[np.ndarray], str, bool]:
        """Trace from ``q0`` along ``t0``: the path, why it stopped, and whether it closed."""
        h0 = self.options.step
        path = [q0.copy()]
        q, t_prev = q0.copy(), t0 / np.linalg.norm(t0)
        farthest = 0.0
        for _ in range(self.options.max_steps):
            q_new, why = self.advance(q, t_prev)
            if why:
                return path, why, False
            secant = q_new - q
            t_prev = secant / np.linalg.norm(secant)
            q = q_new
            path.append(q.copy())
            d0 = self.distance(q, q0)
            farthest = max(farthest, d0)
            if farthest > 4.0 * h0 and d0 < 0.75 * h0:
                return path, "closed loop", True
        return path, "max steps", False

    def advance(self, q: np.ndarray, t_prev: np.ndarray) -> tuple[np.ndarray, str]:
        """The next point of the trace after ``q``, or ``q`` and why the trace ends there."""
        t, why = self.tangent(q, t_prev)
        if t is None:
            return q, why
        q_new, why = self.corrected(q, t)
        return q_new, why or self.limit_stop(q_new)

    def tangent(self, q: np.ndarray, t_prev: np.ndarray) -> tuple[np.ndarray | None, str]:
        """The unit null vector continuing ``t_prev``, or ``None`` and why there is none."""
        basis = self.basis(q)
        if basis.shape[1] == 0:
            return None, "singular: the null space vanished"
        t = basis @ (basis.T @ t_prev)
        norm = float(np.linalg.norm(t))
        if norm < 1e-6:
            return None, "singular: the null space turned away from the trace"
        return t / norm, ""

    def corrected(self, q: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, str]:
        """The predictor q ⊕ h t projected back onto the goal, the step h halved until the
        correction converges close to the predictor; or why no step converged."""
        model, tol = self.held.robot.model, self.options.tol
        h = self.options.step
        while True:
            q_pred = pin.integrate(model, q, h * t)
            q_new, err = self.held.project(q_pred, tol)
            # Accept a converged correction that stays close to the predictor: a large
            # correction means the step jumped to another sheet of the manifold.
            if err <= tol and np.linalg.norm(q_new - q_pred) <= 0.25 * h:
                return q_new, ""
            h *= 0.5
            if h < self.options.step / 1024:
                return q, f"singular: no converged step (task error {err:.3g})"

    def limit_stop(self, q: np.ndarray) -> str:
        """Why ``q`` ends the trace at a joint limit, or ``""``."""
        if not self.options.respect_limits:
            return ""
        robot = self.held.robot
        lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
        bad = (q < lo) | (q > hi)
        if not bad.any():
            return ""
        names = robot.q_names
        which = ", ".join(
            f"{names[i]}={q[i]:.6g} not in [{lo[i]:.6g}, {hi[i]:.6g}]" for i in np.flatnonzero(bad)
        )
        return f"joint limit: {which}"

    def drift(self, Q: np.ndarray) -> tuple[float, float]:
        """Largest position [m] and orientation [rad] errors from the goal over ``Q``."""
        # The task's position rows come first (see kinframe.tasks); the rest are angles.
        n_pos = sum(row < 3 for row in TASKS[self.held.task])
        errors = np.array([self.held.error(q) for q in Q])
        pos = float(np.max(np.linalg.norm(errors[:, :n_pos], axis=1)))
        rot = float(np.max(np.linalg.norm(errors[:, n_pos:], axis=1)))
        return pos, rot
