"""Null spaces of task Jacobians, and kinframe's one null-space ascent (Eqs. 3.23–3.24).

A redundant robot's task Jacobian J (d×nv) has a null space: joint velocities with J θ̇ = 0
move the robot without moving the task. :func:`null_space` gives an orthonormal basis of it;
:func:`null_space_ascent` climbs a scalar objective p along the self-motion of a held task with
the internal motion κ = (I − J⁺J) ∂p/∂θ of Eq. 3.24 (the Cartesian command of Eq. 3.23 is zero:
the goal is met), re-converging onto the goal after each step. It is written once, for every
caller, each describing its problem with an :class:`AscentProblem` and its step control with
:class:`AscentSteps`:

* :func:`kinframe.redundancy.ascend_self_motion`: a Barzilai–Borwein step length and a
  Gauss–Newton correction;
* numeric IK's ``nullspace_gradient`` (:func:`kinframe.ik.numeric.descent.ascend`): a fixed
  gain, its own Levenberg–Marquardt correction, its joint limits and its deadline;
* the off-line model's refinement (:class:`kinframe.refinement.SelfMotionProblem`): the
  Barzilai–Borwein length within joint bounds (a :class:`Box`, held as an active set), to a
  first-order (KKT) point relative to ‖∂p/∂θ‖.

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
    "Box",
    "Correction",
    "RedundancyError",
    "face_gradient",
    "null_space",
    "null_space_ascent",
]

#: Relative singular-value cut-off of the rank (and of the Gauss–Newton pseudoinverse).
RCOND = 1e-10
#: How many times a correction that pushed free joints past their bounds is redone with them
#: held there before the trial step is refused.
_BOUND_RETRIES = 3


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


def face_gradient(J: np.ndarray, g: np.ndarray, held: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The gradient ``g`` projected on the face that holds the ``held`` columns, and their
    Lagrange multipliers.

    The face is {Δθ : J Δθ = 0, Δθ_held = 0}; the projection κ (zero on the held columns) is
    g's component in the null space of the free columns of J. The multipliers μ (zero off the
    held columns) split g = Jᵀλ + κ + μ: μ_i > 0 says p grows as column i increases.

    Args:
        J: the task Jacobian (d×n).
        g: ∂p/∂θ (n).
        held: bool (n), the columns held.
    """
    free = ~held
    Jf = J[:, free]
    N = null_space(Jf)
    kappa = np.zeros(g.shape)
    kappa[free] = N @ (N.T @ g[free])
    multipliers = np.zeros(g.shape)
    if held.any():
        lam = np.linalg.pinv(Jf.T, rcond=RCOND) @ g[free]
        multipliers[held] = (g - J.T @ lam)[held]
    return kappa, multipliers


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
        timed_out: the caller's deadline passed during the correction: the ascent keeps
            ``q`` if it converged, and ends.
    """

    q: np.ndarray
    converged: bool
    iterations: int = 0
    timed_out: bool = False


@dataclass(frozen=True)
class Box:
    """Joint bounds ``lower ≤ q[entries] ≤ upper`` of the Jacobian columns, kept by
    :func:`null_space_ascent` as an active set.

    A step that would cross a bound stops on it, and that column is held there (it leaves the
    step's face); a correction that pushes a free column past its bound is redone with the
    column held at it; a held column is released when its multiplier (:func:`face_gradient`)
    says p grows inwards. The ascent then ends at a first-order (KKT) point of the bounded
    problem.

    Attributes:
        entries: the configuration entry of each Jacobian column (int, one per column: joints
            with one coordinate and one velocity, whose step adds to it).
        lower, upper: the bounds of those entries (±inf: none).
    """

    entries: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self) -> None:
        entries = np.asarray(self.entries)
        lower = np.asarray(self.lower, dtype=float)
        upper = np.asarray(self.upper, dtype=float)
        if entries.ndim != 1 or not np.issubdtype(entries.dtype, np.integer):
            raise RedundancyError("Box entries must be a 1-D array of configuration indices")
        if lower.shape != entries.shape or upper.shape != entries.shape:
            raise RedundancyError(
                f"Box lower and upper need one bound per entry ({entries.size}), got "
                f"{lower.size} and {upper.size}"
            )
        if np.isnan(lower).any() or np.isnan(upper).any() or np.any(lower > upper):
            raise RedundancyError("Box bounds must satisfy lower ≤ upper (no NaN)")
        object.__setattr__(self, "entries", entries.astype(int))
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

    def outward(self, q: np.ndarray) -> np.ndarray:
        """+1 for the columns at (or above) their upper bound, −1 for the others: the sign
        that makes a multiplier ≥ 0 when p pushes a held column out of its bounds."""
        return np.where(q[self.entries] >= self.upper, 1.0, -1.0)


@dataclass(frozen=True)
class AscentProblem:
    """What :func:`null_space_ascent` climbs: the task, the objective and the configuration space.

    Attributes:
        jacobian: q ↦ the task Jacobian (d×nv) whose rows are held (any frame of reference:
            only its null space is used).
        gradient: q ↦ ∂p/∂θ (nv finite numbers).
        correct: (q_moved, budget, free) ↦ :class:`Correction`, q_moved brought back onto the
            goal moving only the Jacobian columns ``free`` (int array: ``columns`` less those
            a :class:`Box` holds); ``budget`` ≥ 1 is what is left of ``max_iterations``.
        integrate: (q, Δθ) ↦ q ⊕ Δθ, Δθ (nv,): the configuration a step reaches (a caller may
            bring it into its joint limits here).
        difference: (q0, q1) ↦ q1 ⊖ q0 (nv,); ``None``: q1 − q0 (a vector space).
        bounds: joint bounds kept as an active set (:class:`Box`); ``None``: none.
        columns: the Jacobian columns that may move (int array; ``None``: all); the others
            get no step.
        objective: q ↦ p(q), the function climbed: a step must not lower it (round-off aside).
            Needed by the Barzilai–Borwein length, which halves such steps; optional with a
            fixed gain, where such a step ends the ascent.
    """

    jacobian: Callable[[np.ndarray], np.ndarray]
    gradient: Callable[[np.ndarray], np.ndarray]
    correct: Callable[[np.ndarray, int, np.ndarray], Correction]
    integrate: Callable[[np.ndarray, np.ndarray], np.ndarray]
    difference: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    bounds: Box | None = None
    columns: np.ndarray | None = None
    objective: Callable[[np.ndarray], float] | None = None


@dataclass(frozen=True)
class AscentSteps:
    """How far each round of :func:`null_space_ascent` moves, and when it stops.

    Attributes:
        gain: K of Eq. 3.24: a fixed step Δθ = K κ, taken once per round (a round whose
            correction fails ends the ascent). ``None``: a Barzilai–Borwein step Δθ = α κ,
            α = |s|² / |s·y| from the last round's secant (s the move, y the change of κ: an
            estimate of the inverse curvature of p along the manifold; doubled where p is not
            concave, kept when a :class:`Box` changes the face), capped at ``max_step`` and
            halved until the corrected point does not lower p.
        max_step: cap of the Barzilai–Borwein step ‖Δθ‖ [rad] (unused with a gain).
        tol: stop when an accepted step moved less than this [rad] (0: never).
        min_step: the shortest Barzilai–Borwein trial step [rad]: the ascent ends when the
            halving goes below it (> 0; ``None``: ``tol``).
        gradient_tol, gradient_rtol: stop when ‖κ‖ ≤ gradient_tol + gradient_rtol · ‖∂p/∂θ‖
            (∂p/∂θ on ``columns``; units of ∂p/∂θ, and a fraction; both 0: only for κ = 0,
            e.g. no null space). With a :class:`Box`, the same threshold decides that a held
            column's multiplier is negative (the column is released).
        max_iterations: budget: each round costs 1 plus its correction's iterations.
    """

    gain: float | None = None
    max_step: float = 0.1
    tol: float = 1e-10
    min_step: float | None = None
    gradient_tol: float = 0.0
    gradient_rtol: float = 0.0
    max_iterations: int = 100

    def __post_init__(self) -> None:
        if self.gain is not None:
            require_number("gain", self.gain, positive=True)
        require_number("max_step", self.max_step, positive=True)
        require_number("tol", self.tol, positive=False)
        if self.min_step is not None:
            require_number("min_step", self.min_step, positive=True)
        elif self.gain is None:  # tol is the shortest Barzilai–Borwein step
            require_number("tol", self.tol, positive=True)
        require_number("gradient_tol", self.gradient_tol, positive=False)
        require_number("gradient_rtol", self.gradient_rtol, positive=False)
        require_count("max_iterations", self.max_iterations, 0)

    @property
    def shortest(self) -> float:
        """The shortest Barzilai–Borwein trial step [rad]."""
        return self.tol if self.min_step is None else self.min_step


def null_space_ascent(
    q: np.ndarray, problem: AscentProblem, steps: AscentSteps
) -> tuple[np.ndarray, int]:
    """Climb p along the self-motion of a held task: Eqs. 3.23–3.24 with ẋ = 0.

    Each round takes the internal motion κ = (I − J⁺J) ∂p/∂θ on the free columns (the SVD
    null space of J, so κ = 0 exactly when there is none), steps q ⊕ Δθ along it (``steps``:
    a fixed gain or a Barzilai–Borwein length; within ``problem.bounds``, if any), and lets
    ``problem.correct`` re-converge onto the goal, which removes the drift of the finite step.
    It stops when κ is below the gradient tolerance (and no held column is to be released),
    when a step cannot be accepted (the previous point is kept), when an accepted step moved
    less than ``tol``, when a correction timed out, or when the budget is spent. A round
    that only holds or releases a bounded column costs 1.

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
        kappa, norm = climb.direction()
        if norm <= climb.threshold:
            if not climb.release():
                break
            used += 1  # a round that only released a held column
            continue
        if climb.hold_blocking(kappa):
            used += 1  # a round that only held a column on its bound
            continue
        budget = steps.max_iterations - used
        if steps.gain is None:
            trial, cost = climb.line_search(kappa, norm, budget)
        else:
            trial, cost = climb.fixed_step(kappa, steps.gain, budget)
        used += 1 + cost
        if trial is None or climb.accept(trial, kappa) < steps.tol or climb.timed_out:
            break
    return climb.q, used


class _Trial(NamedTuple):
    q: np.ndarray
    p: float
    held: np.ndarray


class _Climb:
    """The state of one :func:`null_space_ascent`: the point, p there, the columns a box holds,
    the nearest bound along κ and the secant memory of the Barzilai–Borwein step."""

    def __init__(self, problem: AscentProblem, steps: AscentSteps, q: np.ndarray) -> None:
        if steps.gain is None and problem.objective is None:
            raise RedundancyError("a Barzilai–Borwein ascent needs the objective p(q)")
        self.problem, self.steps, self.q = problem, steps, q
        self.p = self._p(q)
        self.nv = 0  # the Jacobian's columns, known from the first direction()
        self.columns = np.empty(0, dtype=int)
        self.held = np.zeros(0, dtype=bool)  # over the nv columns
        self.movable = np.zeros(0, dtype=bool)  # the columns, as a mask
        self.face = (np.zeros(0), np.zeros(0))  # (J, g) of the last direction()
        self.threshold = 0.0  # the gradient tolerance of the last direction()
        self.room, self.blocking = math.inf, -1  # κ multiple to the nearest bound, its column
        self.alpha = math.inf  # the Barzilai–Borwein step, a multiple of κ
        self.previous: tuple[np.ndarray, np.ndarray] | None = None  # (q, κ) of the last round
        self.timed_out = False

    def _p(self, q: np.ndarray) -> float:
        return 0.0 if self.problem.objective is None else float(self.problem.objective(q))

    def _start(self, nv: int) -> None:
        bounds, columns = self.problem.bounds, self.problem.columns
        if bounds is not None and bounds.entries.size != nv:
            raise RedundancyError(
                f"the Box bounds {bounds.entries.size} columns, the Jacobian has {nv}"
            )
        self.nv = nv
        self.columns = np.arange(nv) if columns is None else np.asarray(columns, dtype=int)
        self.held = np.zeros(nv, dtype=bool)
        self.movable = np.zeros(nv, dtype=bool)
        self.movable[self.columns] = True

    def direction(self) -> tuple[np.ndarray, float]:
        """κ on ``columns`` (zero on the held ones): the gradient's component in the null space
        of J's free columns, and its norm."""
        J = np.asarray(self.problem.jacobian(self.q))
        if not self.nv:
            self._start(J.shape[1])
        g = np.asarray(self.problem.gradient(self.q), dtype=float).reshape(-1)
        if g.shape != (self.nv,) or not np.all(np.isfinite(g)):
            raise RedundancyError(
                f"the objective gradient must be {self.nv} finite numbers (one per Jacobian "
                f"column), got {g.size}"
            )
        J, g = J[:, self.columns], g[self.columns]
        self.face = (J, g)
        steps = self.steps
        self.threshold = steps.gradient_tol + steps.gradient_rtol * float(np.linalg.norm(g))
        kappa, _ = face_gradient(J, g, self.held[self.columns])
        return kappa, float(np.linalg.norm(kappa))

    def hold_blocking(self, kappa: np.ndarray) -> bool:
        """Find the nearest bound along κ; when it stops κ at once, hold that column (the
        secant memory is forgotten with the face) and return True."""
        bounds = self.problem.bounds
        if bounds is None:
            return False
        cols = self.columns
        x = self.q[bounds.entries[cols]]
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(
                kappa > 0,
                (bounds.upper[cols] - x) / kappa,
                np.where(kappa < 0, (bounds.lower[cols] - x) / kappa, np.inf),
            )
        room[self.held[cols]] = np.inf
        j = int(np.argmin(room))
        self.room, self.blocking = float(room[j]), int(cols[j])
        if self.room > 0.0:
            return False
        self.held[self.blocking] = True
        self.previous = None
        return True

    def release(self) -> bool:
        """At a stationary point of the face, release the held column whose multiplier is the
        most negative (p grows inwards), forgetting the secant memory; False when there is
        none: a first-order (KKT) point."""
        bounds, cols = self.problem.bounds, self.columns
        held = self.held[cols]
        if bounds is None or not held.any():
            return False
        _, multipliers = face_gradient(*self.face, held)
        multipliers *= bounds.outward(self.q)[cols]
        i = int(np.flatnonzero(held)[np.argmin(multipliers[held])])
        if multipliers[i] >= -self.threshold:
            return False
        self.held[cols[i]] = False
        self.previous = None
        return True

    def fixed_step(self, kappa: np.ndarray, gain: float, budget: int) -> tuple[_Trial | None, int]:
        """The corrected point after K κ (``None`` if not acceptable), and the correction
        iterations spent."""
        corrected, held = self._corrected(kappa, gain, budget)
        return self._acceptable(corrected, held), corrected.iterations

    def line_search(self, kappa: np.ndarray, norm: float, budget: int) -> tuple[_Trial | None, int]:
        """The Barzilai–Borwein step α κ, halved until the corrected point does not lower p
        (``None`` below the shortest step), and the correction iterations spent."""
        if self.previous is not None:
            s = self._moved(self.previous[0], self.q)
            y = kappa - self.previous[1]
            sy = float(s @ y)
            # α estimates the inverse curvature of p along the path: |s|² / |s·y| where p is
            # concave (y·s < 0 for an ascent), else twice the last α.
            self.alpha = float(s @ s) / -sy if sy < 0 else 2.0 * self.alpha
        self.alpha = min(self.alpha, self.steps.max_step / norm)
        cost = 0
        while True:
            corrected, held = self._corrected(kappa, self.alpha, budget)
            cost += corrected.iterations
            trial = self._acceptable(corrected, held)
            if trial is not None or self.timed_out:
                return trial, cost
            self.alpha = 0.5 * min(self.alpha, self.room)
            if self.alpha * norm < self.steps.shortest:
                return None, cost

    def _corrected(
        self, kappa: np.ndarray, scale: float, budget: int
    ) -> tuple[Correction, np.ndarray]:
        """q ⊕ scale κ (stopping on the nearest bound, which is then held) brought back onto
        the goal, and the columns held there."""
        held = self.held.copy()
        truncated = scale >= self.room
        dq = np.zeros(self.nv)
        dq[self.columns] = kappa * (self.room if truncated else scale)
        moved = self.problem.integrate(self.q, dq)
        bounds = self.problem.bounds
        if truncated and bounds is not None:
            j = self.blocking
            moved = np.array(moved)  # the caller's array is not ours to edit
            moved[bounds.entries[j]] = bounds.upper[j] if dq[j] > 0 else bounds.lower[j]
            held[j] = True
        if bounds is None:
            corrected = self._correct(moved, budget, held)
            return corrected, held
        return self._correct_within(bounds, moved, budget, held)

    def _correct(self, moved: np.ndarray, budget: int, held: np.ndarray) -> Correction:
        free = np.flatnonzero(self.movable & ~held)
        corrected = self.problem.correct(moved, budget, free)
        self.timed_out = corrected.timed_out
        return corrected

    def _correct_within(
        self, bounds: Box, moved: np.ndarray, budget: int, held: np.ndarray
    ) -> tuple[Correction, np.ndarray]:
        """The correction, redone with the free columns it pushed past their bounds held on
        them (``_BOUND_RETRIES`` times at most)."""
        cost = 0
        for _ in range(_BOUND_RETRIES):
            corrected = self._correct(moved, max(1, budget - cost), held)
            cost += corrected.iterations
            if not corrected.converged:
                break
            x = corrected.q[bounds.entries]
            over = self.movable & ~held & ((x < bounds.lower) | (x > bounds.upper))
            if not over.any():
                return corrected._replace(iterations=cost), held
            # The correction (second order in the step) pushed a column past its bound.
            moved = corrected.q.copy()
            moved[bounds.entries[over]] = np.clip(x[over], bounds.lower[over], bounds.upper[over])
            held = held | over
        return Correction(self.q, False, cost, self.timed_out), held

    def _acceptable(self, corrected: Correction, held: np.ndarray) -> _Trial | None:
        """The corrected point if it meets the goal and does not lower p (round-off aside)."""
        if not corrected.converged:
            return None
        p = self._p(corrected.q)
        return _Trial(corrected.q, p, held) if p >= self.p - 1e-15 * abs(self.p) else None

    def accept(self, trial: _Trial, kappa: np.ndarray) -> float:
        """Move to ``trial``; returns how far it moved [rad] (inf when ``tol`` is 0: unused)."""
        moved = math.inf
        if self.steps.tol > 0:
            moved = float(np.linalg.norm(self._moved(self.q, trial.q)))
        self.previous = (self.q, kappa)
        self.q, self.p, self.held = trial.q, trial.p, trial.held
        return moved

    def _moved(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """b ⊖ a on ``columns``."""
        d = b - a if self.problem.difference is None else self.problem.difference(a, b)
        return np.asarray(d)[self.columns]
