"""One attempt: a descent from one start to the goal, and the null-space ascent after it.

* :func:`descend_dls`: Levenberg–Marquardt (:func:`~kinframe.ik.numeric.steps.lm_step`); a step
  is kept only if it lowers ‖e‖.
* :func:`descend_fixed`: ``"pinv"`` or ``"sr"``, which take every step.
* :func:`ascend`: once the goal is met, move along the self-motion manifold with
  Δθ = (I − J#J) K ∂p/∂θ and re-converge (Eqs. 3.23–3.24), so redundant robots end at a
  solution that (locally) maximises p: kinframe's one null-space ascent,
  :func:`kinframe.ascent.null_space_ascent`, posed by :func:`self_motion`.

An attempt that stalls (its error not halved over a window of iterations) or runs out of
iterations ends without the goal; the search then restarts elsewhere.
"""

from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np

from kinframe.ascent import AscentProblem, AscentSteps, Correction, null_space_ascent
from kinframe.ik.numeric.limits import Limits, StepRule
from kinframe.ik.numeric.options import NumericIKError, NumericOptions
from kinframe.ik.numeric.steps import MU_MAX, Cholesky, adapt_damping, lm_step
from kinframe.ik.numeric.task import Evaluate

__all__ = [
    "STALL_WINDOW",
    "Outcome",
    "Problem",
    "SelfMotion",
    "ascend",
    "descend_dls",
    "descend_fixed",
    "self_motion",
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
    """The null-space ascent after a converged descent (:func:`self_motion`): what
    :func:`kinframe.ascent.null_space_ascent` climbs, and its steps."""

    problem: AscentProblem
    steps: AscentSteps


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


def self_motion(problem: Problem, options: NumericOptions, nv: int) -> SelfMotion | None:
    """The ascent of ``options.nullspace_gradient`` along the self-motion of ``problem``'s goal
    (Eqs. 3.23–3.24), or ``None`` when none is asked (no gradient, or a zero gain).

    Steps Δθ = K (I − J#J) ∂p/∂θ with K = ``nullspace_gain`` on the joints not held, brought
    into the limits, each re-converged onto the goal by :func:`descend_dls` (damping scale
    ``damping`` for ``"dls"``, 1 otherwise; stall window ``max_iterations``); it stops when
    ‖(I − J#J) ∂p/∂θ‖ ≤ ``nullspace_tol``, when a step leaves the goal for good (a limit),
    after ``max_iterations`` iterations in all, or at the deadline.
    """
    gradient = options.nullspace_gradient
    if gradient is None or options.nullspace_gain <= 0:
        return None
    limits, window = problem.limits, options.max_iterations
    mu = options.step_damping if options.method == "dls" else 1.0

    def correct(q: np.ndarray, budget: int, _free: np.ndarray) -> Correction:
        # The held joints stay: evaluate zeroes their Jacobian columns.
        back = descend_dls(problem, q, mu, budget, window)
        return Correction(back.q, back.converged, back.iterations, back.timed_out)

    def checked(q: np.ndarray) -> np.ndarray:
        g = np.asarray(gradient(q), dtype=float).reshape(-1)
        if g.shape != (nv,) or not np.all(np.isfinite(g)):
            raise NumericIKError(
                f"nullspace_gradient must return {nv} finite numbers (one per degree of "
                f"freedom), got {g.size}"
            )
        return g

    ascent = AscentProblem(
        jacobian=lambda q: problem.evaluate(q)[1],
        gradient=checked,
        correct=correct,
        integrate=lambda q, dq: limits.into_limits(limits.integrate(q, dq)),
        columns=np.setdiff1d(np.arange(nv), problem.held_v) if problem.held_v.size else None,
    )
    steps = AscentSteps(
        gain=options.nullspace_gain,
        tol=0.0,
        gradient_tol=options.nullspace_tol,
        max_iterations=options.max_iterations,
    )
    return SelfMotion(ascent, steps)


def ascend(solution: Outcome, motion: SelfMotion) -> tuple[Outcome, int]:
    """Climb p along the self-motion manifold from a converged ``solution`` (:func:`self_motion`).

    Returns:
        The solution reached (same iterations and time-out flag as ``solution``, cost 0), and
        the iterations the ascent used.
    """
    q, iterations = null_space_ascent(solution.q, motion.problem, motion.steps)
    return Outcome(q, True, solution.iterations, solution.timed_out, 0.0), iterations
