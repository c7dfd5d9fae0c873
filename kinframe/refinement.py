"""Refinement of an off-line model's answer: the most manipulable configuration exactly at a
point, within the joint limits (a bound-aware ascent along the self-motion, Eqs. 3.23–3.24).

:meth:`kinframe.offline.ManipulabilityModel.refine` poses the problem; this module holds it
(:class:`SelfMotionProblem`: the functions, the starts, and the ascent, run by kinframe's one
null-space ascent :func:`kinframe.ascent.null_space_ascent` with the joint limits as a
:class:`~kinframe.ascent.Box`) and its answer (:class:`Refinement`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from kinframe.ascent import (
    AscentProblem,
    AscentSteps,
    Box,
    Correction,
    face_gradient,
    null_space_ascent,
)
from kinframe.exceptions import UnreachableTargetError
from kinframe.ik.base import Target
from kinframe.robot import Robot
from kinframe.workspace import planar_kinematics

__all__ = ["Refinement", "SelfMotionProblem"]


#: Largest joint step of one ascent iteration [rad or m].
_MAX_STEP = 0.1
#: The ascent ends when its halved trial step is shorter than this [rad or m].
_MIN_STEP = 1e-14
#: KKT tolerance: a projected gradient (or a wrong-signed multiplier) below this fraction of
#: ‖∇p‖ counts as zero.
_KKT_TOL = 1e-7
#: Joint-space step [rad] of the trace of a one-dimensional self-motion (the starts).
_TRACE_STEP = 0.05
#: Step cap of that trace per direction (the finger's curves close in a few hundred steps).
_TRACE_STEPS = 2000


@dataclass(frozen=True)
class Refinement:
    """The most manipulable configuration exactly at a point (:meth:`ManipulabilityModel.refine`).

    Attributes:
        solutions: ``[q]`` (``nq``) [rad, m]: the optimum within the joint limits; empty when
            no configuration within the limits puts the frame at the point.
        reason: ``None`` on success, else why not (one line).
        position_error: distance [m] of the frame from the point at ``q`` (inf when none).
        manipulability: p = √det(J Jᵀ) at ``q`` [m²] (NaN when none).
        at_limits: the joints the optimum holds at a limit, as ``"name (lower)"`` or
            ``"name (upper)"``.
        optimal: True when ``q`` meets the first-order (KKT) conditions of the bounded
            problem: the projected gradient of p along the self-motion is zero, or it points
            out of the limits of the joints held there.
        stationarity: the projected gradient's norm at ``q`` over ‖∂p/∂θ‖ (0 at an optimum).
        limit_free_q: the most manipulable configuration at the point with the limits ignored
            (the chapter's model, Figure 3.1); ``None`` when not computed.
        limit_free_manipulability: its p [m²] (NaN when not computed).
        iterations: ascent iterations of the answer.
    """

    solutions: list[np.ndarray]
    reason: str | None
    position_error: float = float("inf")
    manipulability: float = float("nan")
    at_limits: tuple[str, ...] = ()
    optimal: bool = False
    stationarity: float = float("nan")
    limit_free_q: np.ndarray | None = None
    limit_free_manipulability: float = float("nan")
    iterations: int = 0

    @classmethod
    def unreachable(cls, reason: str) -> Refinement:
        """No configuration within the limits reaches the point."""
        return cls(solutions=[], reason=reason)

    @property
    def success(self) -> bool:
        """True when ``q`` is at the point, within the limits (and optimal, if asked)."""
        return bool(self.solutions) and self.reason is None

    @property
    def reachable(self) -> bool:
        """True when some configuration within the limits reaches the point."""
        return bool(self.solutions)

    @property
    def q(self) -> np.ndarray:
        """The answer; raises :class:`~kinframe.UnreachableTargetError` when there is none."""
        if not self.solutions:
            raise UnreachableTargetError(
                f"no refined configuration: {self.reason}", reason="outside joint limits"
            )
        return self.solutions[0]

    @property
    def shortfall(self) -> float:
        """1 − p / p_limit-free: the fraction of manipulability the joint limits cost (≥ 0)."""
        return 1.0 - self.manipulability / self.limit_free_manipulability


@dataclass(frozen=True)
class _Ascent:
    """Where an ascent ended: configuration, p, the joints held at a bound, KKT measures."""

    q: np.ndarray
    manipulability: float
    held: np.ndarray
    stationarity: float
    optimal: bool
    iterations: int


@dataclass(frozen=True)
class SelfMotionProblem:
    """max p(θ) s.t. the frame at ``goal`` (planar rows), lower ≤ θ ≤ upper (chain joints)."""

    robot: Robot
    frame: str
    goal: np.ndarray
    q_index: np.ndarray
    v_index: np.ndarray
    revolute: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    tol: float

    @classmethod
    def of(cls, robot: Robot, frame: str, goal: np.ndarray, tol: float) -> SelfMotionProblem:
        kin = planar_kinematics(robot, frame)
        q_index = np.asarray(kin.q_indices, dtype=int)
        v_of_q = {j.idx_q: j.idx_v for j in robot.joint_space.joints}
        return cls(
            robot=robot,
            frame=kin.frame,
            goal=goal,
            q_index=q_index,
            v_index=np.array([v_of_q[int(i)] for i in q_index], dtype=int),
            revolute=robot.joint_space.angle_q[q_index],
            lower=robot.lower[q_index],
            upper=robot.upper[q_index],
            tol=float(tol),
        )

    # -- the functions of the problem ---------------------------------------------------------
    def p(self, q: np.ndarray) -> float:
        from kinframe.metrics import manipulability

        return manipulability(self.robot.task_jacobian(q, self.frame, "planar"))

    def gradient(self, q: np.ndarray) -> np.ndarray:
        from kinframe.metrics import manipulability_gradient

        return manipulability_gradient(self.robot, q, self.frame, "planar")[self.v_index]

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        return self.robot.task_jacobian(q, self.frame, "planar")[:, self.v_index]

    def error(self, q: np.ndarray) -> float:
        return float(np.linalg.norm(self.robot.fk(q, self.frame)[:2, 3] - self.goal[:2, 3]))

    def project(self, q: np.ndarray, free: np.ndarray) -> tuple[np.ndarray, float]:
        """Gauss–Newton onto the point, moving only the ``free`` chain joints (indices)."""
        from kinframe.redundancy import project_onto_task

        if not free.size:
            return q, self.error(q)
        q, _ = project_onto_task(
            self.robot,
            q,
            self.goal,
            self.frame,
            "planar",
            joints=self.v_index[free],
            tol=0.1 * self.tol,
        )
        return q, self.error(q)

    def wrapped(self, q: np.ndarray) -> np.ndarray | None:
        """``q`` with its revolute angles turned by whole turns into the limits (same pose), or
        ``None`` if no such turn puts every chain joint within them."""
        x = q[self.q_index]
        lo, hi = self.lower, self.upper
        span = np.isfinite(lo) & (hi - lo < math.tau) & self.revolute
        x = np.where(span, lo + np.mod(x - lo, math.tau), x)
        if np.any(x < lo - 1e-12) or np.any(x > hi + 1e-12):
            return None
        out = q.copy()
        out[self.q_index] = np.clip(x, lo, hi)
        return out

    # -- starting points ----------------------------------------------------------------------
    def starts(self, q_cell: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Starts of the limit-free and of the bounded ascents, best first."""
        from kinframe.redundancy import RedundancyError, null_space, trace_self_motion

        everything = np.arange(self.q_index.size)
        q_on, err = self.project(np.array(q_cell, dtype=float), everything)
        if err > self.tol:
            return [], []
        points = [q_on]
        robot = self.robot
        one_curve = (
            robot.nv == self.q_index.size
            and null_space(robot.task_jacobian(q_on, self.frame, "planar")).shape[1] == 1
        )
        closed = False
        if one_curve:
            try:
                trace = trace_self_motion(
                    robot,
                    q_on,
                    self.frame,
                    "planar",
                    step=_TRACE_STEP,
                    max_steps=_TRACE_STEPS,
                    respect_limits=False,
                )
                points, closed = list(trace.q), trace.closed
            except RedundancyError:
                pass  # a singular start: the ascents start from the cell alone
        p = np.array([self.p(q) for q in points])
        free = [points[int(np.argmax(p))]]
        inside = [self.wrapped(q) for q in points]
        # The best sample of each arc within the limits (a closed curve's arcs wrap around).
        ok = np.array([q is not None for q in inside])
        arcs = _runs(ok, closed)
        best_of_arcs = [inside[max(arc, key=lambda i: p[i])] for arc in arcs]
        bounded = sorted((q for q in best_of_arcs if q is not None), key=lambda q: -self.p(q))
        return free, bounded

    def numeric_start(self, q_cell: np.ndarray) -> np.ndarray | None:
        """A configuration within the limits at the point, from the numeric solver (seeded
        restarts), or ``None``."""
        from kinframe.ik.numeric import solve_numeric

        wrapped = self.wrapped(q_cell)
        q0 = wrapped if wrapped is not None else self.robot.clip(q_cell)
        result = solve_numeric(
            self.robot,
            Target(self.goal[:3, 3].copy()),
            self.frame,
            q0=q0,
            tol_position=0.1 * self.tol,
            restarts=10,
            seed=0,
        )
        if not result.success:
            return None
        q = result.q
        return q if self.error(q) <= self.tol and self.wrapped(q) is not None else None

    # -- the ascent ---------------------------------------------------------------------------
    @cached_property
    def box(self) -> Box:
        """The joint limits of the chain, per column of :meth:`jacobian`."""
        return Box(self.q_index, self.lower, self.upper)

    def ascend(self, q: np.ndarray, max_iterations: int, bounded: bool = True) -> _Ascent:
        """Active-set projected-gradient ascent of p along the self-motion (see ``refine``):
        :func:`kinframe.ascent.null_space_ascent` with a Barzilai–Borwein step, the limits
        as a :class:`~kinframe.ascent.Box` (``bounded``) and Gauss–Newton onto the point."""
        steps = AscentSteps(
            max_step=_MAX_STEP,
            tol=0.0,
            min_step=_MIN_STEP,
            gradient_rtol=_KKT_TOL,
            max_iterations=max_iterations,
        )
        q, iterations = null_space_ascent(q, self._ascent_problem(bounded), steps)
        if bounded:
            return self.ascent_state(q, iterations)
        none = np.zeros(self.q_index.size, dtype=bool)
        stationarity, _ = self._stationarity(q, none)
        return _Ascent(q, self.p(q), none, stationarity, stationarity <= _KKT_TOL, iterations)

    def _ascent_problem(self, bounded: bool) -> AscentProblem:
        qi = self.q_index

        def correct(q: np.ndarray, _budget: int, free: np.ndarray) -> Correction:
            q, err = self.project(q, free)
            return Correction(q, err <= self.tol)

        def integrate(q: np.ndarray, dq: np.ndarray) -> np.ndarray:
            out = q.copy()
            out[qi] = q[qi] + dq
            return out

        return AscentProblem(
            jacobian=self.jacobian,
            gradient=self.gradient,
            correct=correct,
            integrate=integrate,
            difference=lambda q0, q1: q1[qi] - q0[qi],
            bounds=self.box if bounded else None,
            objective=self.p,
        )

    def _stationarity(self, q: np.ndarray, held: np.ndarray) -> tuple[float, np.ndarray]:
        """‖κ‖ / ‖∂p/∂θ‖ on the face of the ``held`` chain joints, and their multipliers,
        signed so that ≥ 0 means ∂p pushes them out of their limits (KKT)."""
        g = self.gradient(q)
        kappa, multipliers = face_gradient(self.jacobian(q), g, held)
        gnorm = max(float(np.linalg.norm(g)), 1e-300)
        return float(np.linalg.norm(kappa)) / gnorm, multipliers * self.box.outward(q) / gnorm

    def ascent_state(self, q: np.ndarray, iterations: int = 0) -> _Ascent:
        """The KKT measures at ``q``: the joints at a limit, less those whose multiplier says
        p grows inwards."""
        x = q[self.q_index]
        held = (x <= self.lower) | (x >= self.upper)
        stationarity, mult = self._stationarity(q, held)
        while held.any() and mult[held].min() < -_KKT_TOL:
            held[np.flatnonzero(held)[np.argmin(mult[held])]] = False
            stationarity, mult = self._stationarity(q, held)
        return _Ascent(q, self.p(q), held, stationarity, stationarity <= _KKT_TOL, iterations)

    def result(
        self, q: np.ndarray, state: _Ascent, free: _Ascent | None, iterations: int
    ) -> Refinement:
        names = [self.robot.q_names[int(i)] for i in self.q_index]
        x = q[self.q_index]
        at = tuple(
            f"{names[i]} ({'upper' if x[i] >= self.upper[i] else 'lower'})"
            for i in np.flatnonzero(state.held)
        )
        free_q = None
        if free is not None:
            inside = self.wrapped(free.q)
            free_q = inside if inside is not None else _wrap_angles(free.q, self)
        reason = None
        if free is not None and not state.optimal:
            reason = (
                f"the ascent stopped short of the optimum within the limits after {iterations} "
                f"iterations (projected gradient {state.stationarity:.2g} of ‖∂p/∂θ‖)"
            )
        return Refinement(
            solutions=[q.copy()],
            reason=reason,
            position_error=self.error(q),
            manipulability=state.manipulability,
            at_limits=at,
            optimal=state.optimal,
            stationarity=state.stationarity,
            limit_free_q=free_q,
            limit_free_manipulability=float("nan") if free is None else free.manipulability,
            iterations=iterations,
        )


def _wrap_angles(q: np.ndarray, problem: SelfMotionProblem) -> np.ndarray:
    """Revolute chain angles into [−π, π) (the same pose)."""
    out = np.array(q, dtype=float)
    qi = problem.q_index[problem.revolute]
    out[qi] = (out[qi] + math.pi) % math.tau - math.pi
    return out


def _runs(mask: np.ndarray, cyclic: bool) -> list[list[int]]:
    """Index runs of consecutive True entries (joined across the ends when ``cyclic``)."""
    runs: list[list[int]] = []
    current: list[int] = []
    for i, flag in enumerate(mask):
        if flag:
            current.append(i)
        elif current:
            runs.append(current)
            current = []
    if current:
        if cyclic and runs and runs[0][0] == 0:
            runs[0] = current + runs[0]
        else:
            runs.append(current)
    return runs
