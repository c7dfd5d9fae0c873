"""One attempt: a descent from one start to the goal, and the null-space ascent after it.

* :func:`descend_dls`: Levenberg–Marquardt (:func:`~kinframe.ik.numeric.steps.lm_step`); a step
  is kept only if it lowers ‖e‖.
* :func:`descend_fixed`: ``"pinv"`` or ``"sr"``, which take every step.
* :func:`ascend`: once the goal is met, move along the self-motion manifold with
  Δθ = (I − J#J) K ∂p/∂θ and re-converge (Eqs. 3.23–3.24), so redundant robots end at a
  solution that (locally) maximises p.

An attempt that stalls (its error not halved over a window of iterations) or runs out of
iterations ends without the goal; the search then restarts elsewhere.
"""

from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np

from kinframe.ik.numeric.limits import Limits, StepRule
from kinframe.ik.numeric.options import Gradient, NumericIKError
from kinframe.ik.numeric.steps import MU_MAX, PINV_RCOND, Cholesky, adapt_damping, lm_step
from kinframe.ik.numeric.task import Evaluate

__all__ = [
    "STALL_WINDOW",
    "Outcome",
    "Problem",
    "SelfMotion",
    "ascend",
    "descend_dls",
    "descend_fixed",
    "stalled",
]

# An attempt has stalled (a local minimum, or pinned against a joint limit) when its best
# error has not dropped below STALL_RATIO times its value STALL_WINDOW iterations ago.
# Converging descents halve ‖e‖² every iteration or two; waiting longer only burns the
# iterations a fresh start would use better.
STALL_WINDOW, STALL_RATIO = 6, 0.5


def stalled(cost: float | np.ndarray, before: float | np.ndarray) -> bool | np.ndarray:
    """Whether ‖e‖² = ``cost`` has failed to halve since it was ``before`` (one or rows)."""
    return cost > STALL_RATIO * before


class Outcome(NamedTuple):
    """How one descent ended: its best configuration and whether that meets the goal."""

    q: np.ndarray
    converged: bool
    iterations: int
    timed_out: bool
    cost: float

    @property
    def rank(self) -> tuple[bool, float]:
        """Sort key of outcomes: converged first, then the lower error."""
        return (not self.converged, self.cost)


class Problem(NamedTuple):
    """What a descent works with: the goal's error (``evaluate`` zeroes the Jacobian columns
    ``held_v`` of the joints held), the limits, a factorisation workspace and the deadline of
    the search (``None``: none)."""

    evaluate: Evaluate
    limits: Limits
    cholesky: Cholesky
    held_v: np.ndarray
    deadline: float | None = None

    def out_of_time(self) -> bool:
        """Whether the deadline has passed."""
        return self.deadline is not None and time.perf_counter() > self.deadline


class SelfMotion(NamedTuple):
    """A secondary objective p(q) to maximise along the self-motion: its gradient ∂p/∂θ
    (``nv``; the entries of held joints are ignored), the gain K of Eq. 3.24 and the stop
    tolerance on ‖(I − J#J) ∂p/∂θ‖."""

    gradient: Gradient
    gain: float
    tol: float


def descend_dls(
    problem: Problem, q: np.ndarray, mu: float, max_iterations: int, window: int
) -> Outcome:
    """Levenberg–Marquardt from ``q`` with the initial damping scale ``mu``.

    Joints resting on a limit whose steepest-descent direction Jᵀe points out of the range
    are taken out of the step (:meth:`~kinframe.ik.numeric.limits.Limits.free_columns`). Gives
    up when ‖e‖² has not halved over the last ``window`` iterations, or when no step lowers it
    (μ at its ceiling: a local minimum). This loop is the solver's hot path: the limit
    bookkeeping runs only when a joint may sit on a limit.
    """
    evaluate, limits, cholesky = problem.evaluate, problem.limits, problem.cholesky
    timed = problem.deadline is not None
    e, J, cost, met = evaluate(q)
    on_limit = limits.on_a_limit(q)
    # ‖e‖² after each iteration; it only ever decreases (a step is kept only if it lowers
    # it), so history[it - window] is the error `window` iterations ago.
    history = [cost]
    for it in range(1, max_iterations + 1):
        if met:
            return Outcome(q, True, it - 1, False, cost)
        if timed and problem.out_of_time():
            return Outcome(q, False, it - 1, True, cost)
        Jb = limits.free_columns(q, e, J) if on_limit else J
        q_new, clipped = limits.take_step(q, lm_step(Jb, e, mu, cost, cholesky), Jb is not J)
        e_new, J_new, cost_new, met_new = evaluate(q_new)
        kept = cost_new < cost
        if kept:
            q, e, J, cost, met, on_limit = q_new, e_new, J_new, cost_new, met_new, clipped
        mu = adapt_damping(mu, kept)
        if not kept and mu >= MU_MAX:  # no step lowers the error: a (local) minimum
            return Outcome(q, met, it, False, cost)
        history.append(cost)
        if it >= window and not met and stalled(cost, history[it - window]):
            return Outcome(q, False, it, False, cost)
    return Outcome(q, met, max_iterations, False, cost)


def descend_fixed(problem: Problem, q: np.ndarray, rule: StepRule, max_iterations: int) -> Outcome:
    """J# (section 3.7.1) or J* (Eq. 3.26) with a fixed weight: every step is taken."""
    evaluate, limits = problem.evaluate, problem.limits
    e, J, cost, met = evaluate(q)
    history = [cost]
    best = cost
    for it in range(1, max_iterations + 1):
        if met:
            return Outcome(q, True, it - 1, False, cost)
        if problem.out_of_time():
            return Outcome(q, False, it - 1, True, cost)
        q = limits.take_full_step(q, rule(J, e), J, e, rule)
        e, J, cost, met = evaluate(q)
        best = min(best, cost)
        history.append(best)
        if not met and it >= STALL_WINDOW and stalled(best, history[it - STALL_WINDOW]):
            return Outcome(q, False, it, False, cost)
    return Outcome(q, met, max_iterations, False, cost)


def ascend(
    problem: Problem, solution: Outcome, objective: SelfMotion, mu: float, max_iterations: int
) -> tuple[Outcome, int]:
    """Climb p along the self-motion manifold from a ``solution`` (Eqs. 3.23–3.24).

    Each round takes the internal motion Δθ = (I − J#J) K ∂p/∂θ (the Cartesian command of
    Eq. 3.23 is zero: the goal is met), then re-converges onto the goal with
    :func:`descend_dls` (initial damping scale ``mu``), which corrects the drift of the finite
    step. Stops when the projected gradient is below ``objective.tol``, when a step leaves the
    goal for good (a limit), after ``max_iterations`` iterations in all, or at the deadline.

    Returns:
        The solution reached (same iterations and time-out flag as ``solution``, cost 0), and
        the iterations the ascent used.
    """
    limits = problem.limits
    q, iterations = solution.q, 0
    while iterations < max_iterations:
        J = problem.evaluate(q)[1]
        g = _gradient(objective, q, J.shape[1], problem.held_v)
        projected = g - np.linalg.pinv(J, rcond=PINV_RCOND) @ (J @ g)
        if np.linalg.norm(projected) <= objective.tol:
            break
        moved = limits.into_limits(limits.integrate(q, objective.gain * projected))
        back = descend_dls(problem, moved, mu, max(1, max_iterations - iterations), max_iterations)
        iterations += back.iterations + 1
        if not back.converged:
            break  # the step left the goal for good (a limit): keep the last solution
        q = back.q
        if back.timed_out:
            break
    return Outcome(q, True, solution.iterations, solution.timed_out, 0.0), iterations


def _gradient(objective: SelfMotion, q: np.ndarray, nv: int, held_v: np.ndarray) -> np.ndarray:
    g = np.asarray(objective.gradient(q), dtype=float).reshape(-1)
    if g.shape != (nv,) or not np.all(np.isfinite(g)):
        raise NumericIKError(
            f"nullspace_gradient must return {nv} finite numbers (one per degree of freedom), "
            f"got {g.size}"
        )
    if held_v.size:
        g[held_v] = 0.0
    return g
