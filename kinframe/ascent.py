"""Null spaces of task Jacobians, and kinframe's one null-space ascent (Eqs. 3.23–3.24).

A redundant robot's task Jacobian J (d×nv) has a null space: joint velocities with J θ̇ = 0
move the robot without moving the task. :func:`null_space` gives an orthonormal basis of it;
:func:`null_space_ascent` climbs a scalar objective p along the self-motion of a held task with
the internal motion κ = (I − J⁺J) ∂p/∂θ of Eq. 3.24 (the Cartesian command of Eq. 3.23 is zero:
the goal is met), re-converging onto the goal after each step. It is written once, for every
caller: :func:`kinframe.redundancy.ascend_self_motion` (a Barzilai–Borwein step length and a
Gauss–Newton correction) and numeric IK's ``nullspace_gradient`` (a fixed gain and its own
Levenberg–Marquardt correction) describe their problem with an :class:`AscentProblem` and their
step control with :class:`AscentSteps`.

This module needs no robot: the caller hands in the Jacobian, the gradient, the correction and
the configuration space as functions.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from kinframe.exceptions import KinframeError

__all__ = [
    "AscentProblem",
    "AscentSteps",
    "Correction",
    "RedundancyError",
    "null_space",
    "null_space_ascent",
]

#: Relative singular-value cut-off of the rank (and of the Gauss–Newton pseudoinverse).
RCOND = 1e-10


class RedundancyError(KinframeError):
    """A redundancy computation cannot proceed (no null space, bad step, no convergence)."""


def null_space(J: np.ndarray, rcond: float = RCOND) -> np.ndarray:
    """Orthonormal basis (m, m − rank) of the null space of an n×m Jacobian, from its SVD.

    Singular values below ``rcond · σ_max`` count as zero, so at a singular configuration the
    basis grows by the lost directions.
    """
    J = np.atleast_2d(np.asarray(J, dtype=float))
    _, s, Vt = np.linalg.svd(J, full_matrices=True)
    rank = int(np.sum(s > rcond * (s[0] if s.size else 0.0))) if s.size else 0
    return Vt[rank:].T.copy()


def require_number(name: str, value: float, *, positive: bool) -> None:
    """Refuse a value that is not finite and > 0 (``positive``) or ≥ 0."""
    if not (math.isfinite(value) and (value > 0 if positive else value >= 0)):
        bound = "> 0" if positive else "≥ 0"
        raise RedundancyError(f"{name} must be a finite number {bound}, got {value!r}")


def require_count(name: str, value: int, least: int) -> None:
    """Refuse a value that is not an integer ≥ ``least`` (0 or 1)."""
    if not (isinstance(value, int) and value >= least):
        word = "positive" if least == 1 else "non-negative"
        raise RedundancyError(f"{name} must be a {word} integer, got {value!r}")


class Correction(NamedTuple):
    """A configuration brought back onto the task goal after an ascent step.

    Attributes:
        q: the corrected configuration.
        converged: True when it meets the goal (else the ascent keeps its previous point).
        iterations: the correction's own iterations, counted into the ascent's budget.
    """

    q: np.ndarray
    converged: bool
    iterations: int = 0


@dataclass(frozen=True)
class AscentProblem:
    """What :func:`null_space_ascent` climbs: the task, the objective and the configuration space.

    Attributes:
        jacobian: q ↦ the task Jacobian (d×nv) whose rows are held (any frame of reference:
            only its null space is used).
        gradient: q ↦ ∂p/∂θ (nv finite numbers).
        correct: (q_moved, budget) ↦ :class:`Correction`, q_moved brought back onto the goal;
            ``budget`` ≥ 1 is what is left of ``max_iterations``.
        integrate: (q, Δθ) ↦ q ⊕ Δθ, Δθ (nv,).
        difference: (q0, q1) ↦ q1 ⊖ q0 (nv,); ``None``: q1 − q0 (a vector space).
        bounds: q ↦ q brought into the joint limits after each step; ``None``: no limits.
        columns: the Jacobian columns that may move (int array; ``None``: all); the others
            get no step.
        objective: q ↦ p(q), the function climbed: a step must not lower it (round-off aside).
            Needed by the Barzilai–Borwein length, which halves such steps; optional with a
            fixed gain, where such a step ends the ascent.
    """

    jacobian: Callable[[np.ndarray], np.ndarray]
    gradient: Callable[[np.ndarray], np.ndarray]
    correct: Callable[[np.ndarray, int], Correction]
    integrate: Callable[[np.ndarray, np.ndarray], np.ndarray]
    difference: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    bounds: Callable[[np.ndarray], np.ndarray] | None = None
    columns: np.ndarray | None = None
    objective: Callable[[np.ndarray], float] | None = None


@dataclass(frozen=True)
class AscentSteps:
    """How far each round of :func:`null_space_ascent` moves, and when it stops.

    Attributes:
        gain: K of Eq. 3.24: a fixed step Δθ = K κ, taken once per round (a round whose
            correction fails ends the ascent). ``None``: a Barzilai–Borwein length (a secant
            estimate of the curvature of p along the manifold), capped at ``max_step`` and
            halved until the corrected point does not lower p.
        max_step: cap of the Barzilai–Borwein step length ‖Δθ‖ [rad] (unused with a gain).
        tol: stop when an accepted step moved less than this [rad] (0: never); with the
            Barzilai–Borwein length also the shortest trial step (> 0 then).
        gradient_tol: stop when ‖κ‖ ≤ this (units of ∂p/∂θ; 0: only for κ = 0, e.g. no null
            space).
        max_iterations: budget: each round costs 1 plus its correction's iterations.
    """

    gain: float | None = None
    max_step: float = 0.1
    tol: float = 1e-10
    gradient_tol: float = 0.0
    max_iterations: int = 100

    def __post_init__(self) -> None:
        if self.gain is not None:
            require_number("gain", self.gain, positive=True)
        require_number("max_step", self.max_step, positive=True)
        require_number("tol", self.tol, positive=self.gain is None)
        require_number("gradient_tol", self.gradient_tol, positive=False)
        require_count("max_iterations", self.max_iterations, 0)


def null_space_ascent(
    q: np.ndarray, problem: AscentProblem, steps: AscentSteps
) -> tuple[np.ndarray, int]:
    """Climb p along the self-motion of a held task: Eqs. 3.23–3.24 with ẋ = 0.

    Each round takes the internal motion κ = (I − J⁺J) ∂p/∂θ on the free columns (the SVD
    null space of J, so κ = 0 exactly when there is none), steps q ⊕ Δθ along it (``steps``:
    a fixed gain or a Barzilai–Borwein length), brings the result into the bounds, and lets
    ``problem.correct`` re-converge onto the goal, which removes the drift of the finite step.
    It stops when ‖κ‖ ≤ ``gradient_tol``, when a step cannot be accepted (the previous point
    is kept), when an accepted step moved less than ``tol``, or when the budget is spent.

    Args:
        q: a configuration meeting the goal.
        problem: the task, objective and configuration space (:class:`AscentProblem`).
        steps: the step control (:class:`AscentSteps`).

    Returns:
        ``(q, iterations)``: the last accepted configuration and the budget used.
    """
    climb = _Climb(problem, steps, np.asarray(q, dtype=float))
    used = 0
    while used < steps.max_iterations:
        kappa = climb.direction()
        norm = float(np.linalg.norm(kappa))
        if norm <= steps.gradient_tol:
            break
        budget = steps.max_iterations - used
        if steps.gain is None:
            trial, cost = climb.line_search(kappa, norm, budget)
        else:
            trial, cost = climb.fixed_step(kappa * steps.gain, budget)
        used += 1 + cost
        if trial is None or climb.accept(trial, kappa) < steps.tol:
            break
    return climb.q, used


class _Trial(NamedTuple):
    q: np.ndarray
    p: float


class _Climb:
    """The state of one :func:`null_space_ascent`: the point, p there, and the secant memory of
    the Barzilai–Borwein length."""

    def __init__(self, problem: AscentProblem, steps: AscentSteps, q: np.ndarray) -> None:
        if steps.gain is None and problem.objective is None:
            raise RedundancyError("a Barzilai–Borwein ascent needs the objective p(q)")
        self.problem, self.steps, self.q = problem, steps, q
        self.p = self._p(q)
        self.nv = 0  # the Jacobian's columns, known from the first direction()
        self.columns = np.empty(0, dtype=int)
        self.length = steps.max_step
        self.previous: tuple[np.ndarray, np.ndarray] | None = None  # (q, κ) of the last round

    def _p(self, q: np.ndarray) -> float:
        return 0.0 if self.problem.objective is None else float(self.problem.objective(q))

    def direction(self) -> np.ndarray:
        """κ on the free columns: the gradient's component in the null space of J."""
        J = np.asarray(self.problem.jacobian(self.q))
        if not self.nv:
            self.nv = J.shape[1]
            columns = self.problem.columns
            self.columns = np.arange(self.nv) if columns is None else columns
        g = np.asarray(self.problem.gradient(self.q), dtype=float).reshape(-1)
        if g.shape != (self.nv,) or not np.all(np.isfinite(g)):
            raise RedundancyError(
                f"the objective gradient must be {self.nv} finite numbers (one per Jacobian "
                f"column), got {g.size}"
            )
        N = null_space(J[:, self.columns])
        return N @ (N.T @ g[self.columns])

    def fixed_step(self, step: np.ndarray, budget: int) -> tuple[_Trial | None, int]:
        """The corrected point after ``step`` (``None`` if not acceptable), and the correction
        iterations spent."""
        corrected = self._corrected(step, budget)
        return self._acceptable(corrected), corrected.iterations

    def line_search(self, kappa: np.ndarray, norm: float, budget: int) -> tuple[_Trial | None, int]:
        """The Barzilai–Borwein step along κ, halved until the corrected point does not lower
        p (``None`` below the shortest step ``tol``), and the correction iterations spent."""
        if self.previous is not None:
            s = self._moved(self.previous[0], self.q)
            y = kappa - self.previous[1]
            sy = float(s @ y)
            # For an ascent, y·s < 0 where p is concave: BB length |s|² / |s·y| along κ.
            self.length = float(s @ s) / -sy * norm if sy < 0 else 2.0 * self.length
        self.length = min(self.length, self.steps.max_step)
        cost = 0
        while True:
            corrected = self._corrected(kappa * (self.length / norm), budget)
            cost += corrected.iterations
            trial = self._acceptable(corrected)
            if trial is not None:
                return trial, cost
            self.length *= 0.5
            if self.length < self.steps.tol:
                return None, cost

    def _corrected(self, step: np.ndarray, budget: int) -> Correction:
        dq = np.zeros(self.nv)
        dq[self.columns] = step
        moved = self.problem.integrate(self.q, dq)
        if self.problem.bounds is not None:
            moved = self.problem.bounds(moved)
        return self.problem.correct(moved, budget)

    def _acceptable(self, corrected: Correction) -> _Trial | None:
        """The corrected point if it meets the goal and does not lower p (round-off aside)."""
        if not corrected.converged:
            return None
        p = self._p(corrected.q)
        return _Trial(corrected.q, p) if p >= self.p - 1e-15 * abs(self.p) else None

    def accept(self, trial: _Trial, kappa: np.ndarray) -> float:
        """Move to ``trial``; returns how far it moved [rad] (inf when ``tol`` is 0: unused)."""
        moved = math.inf
        if self.steps.tol > 0:
            moved = float(np.linalg.norm(self._moved(self.q, trial.q)))
        self.previous = (self.q, kappa)
        self.q, self.p = trial.q, trial.p
        return moved

    def _moved(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """b ⊖ a on the free columns."""
        d = b - a if self.problem.difference is None else self.problem.difference(a, b)
        return np.asarray(d)[self.columns]
