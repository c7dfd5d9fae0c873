"""The search: attempts from successive starts until enough solutions are found or the
restarts (or the time budget) run out.

With ``n_solutions=k`` the search goes on after the first solution, each attempt adding its
solution when it differs from every one kept by more than ``distinct_tol`` in some joint,
until k are found (see also :func:`kinframe.ik.family.solution_family`, which spreads
solutions over the self-motion).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from kinframe.ik.base import StopCause
from kinframe.ik.numeric.descent import (
    Outcome,
    Problem,
    SelfMotion,
    ascend,
    descend_dls,
    descend_fixed,
    self_motion,
)
from kinframe.ik.numeric.options import NumericOptions
from kinframe.ik.numeric.starts import Starts, patience
from kinframe.ik.numeric.steps import fixed_rule
from kinframe.ik.numeric.task import FrameKinematics, Goal

__all__ = ["Resume", "Search", "SearchEnd"]


class Resume(NamedTuple):
    """A search picked up in the middle of an attempt (the last goals of a batch): the
    attempt, where it stands (``q``, damping scale ``mu``, iterations left, stall window),
    the iterations used so far and the best outcome so far."""

    attempt: int
    q: np.ndarray
    mu: float
    iterations_left: int
    window: int
    iterations: int
    best: Outcome


class SearchEnd(NamedTuple):
    """How a search ended: the solutions (each with its FK position [m] and orientation [rad]
    errors), the best configuration met (the first solution, if any), the iterations of every
    attempt, the restarts made, why it stopped, and the distinct converged configurations that
    the options' ``accept`` refused."""

    solutions: list[np.ndarray]
    errors: list[tuple[float, float]]
    best: np.ndarray
    iterations: int
    restarts: int
    stop: StopCause
    refused: tuple[np.ndarray, ...] = ()


class Search:
    """The attempts of one solve of ``goal``, from ``starts``, with ``options``."""

    __slots__ = ("_goal", "_kinematics", "_options", "_problem", "_rule", "_self_motion", "_starts")

    def __init__(
        self,
        problem: Problem,
        kinematics: FrameKinematics,
        goal: Goal,
        starts: Starts,
        options: NumericOptions,
    ) -> None:
        self._problem = problem
        self._kinematics = kinematics
        self._goal = goal
        self._starts = starts
        self._options = options
        self._rule = (
            None
            if options.method == "dls"
            else fixed_rule(
                options.method, options.step_damping, options.max_step, problem.cholesky
            )
        )
        self._self_motion: SelfMotion | None = self_motion(problem, options, kinematics.model.nv)

    def run(self, resume: Resume | None = None) -> SearchEnd:
        """Attempt after attempt (from the one ``resume`` stands in, if given)."""
        options = self._options
        iterations, best = (0, None) if resume is None else (resume.iterations, resume.best)
        solutions: list[np.ndarray] = []
        errors: list[tuple[float, float]] = []
        refused: list[np.ndarray] = []
        stop = StopCause.RESTARTS
        attempt = first = 0 if resume is None else resume.attempt
        for attempt in range(first, options.restarts + 1):
            outcome, used = self._attempt(attempt, resume)
            iterations += used
            if best is None or outcome.rank < best.rank:
                best = outcome
            if outcome.converged:
                self._keep(outcome.q, solutions, errors, refused)
                if len(solutions) >= options.n_solutions:
                    stop = StopCause.CONVERGED
                    break
            if outcome.timed_out:
                stop = StopCause.TIME_BUDGET
                break
        assert best is not None  # at least one attempt ran
        q_best = solutions[0] if solutions else best.q
        return SearchEnd(solutions, errors, q_best, iterations, attempt, stop, tuple(refused))

    def _attempt(self, attempt: int, resume: Resume | None) -> tuple[Outcome, int]:
        """One descent (and the ascent after it, if asked), and the iterations it used."""
        options, problem = self._options, self._problem
        if resume is not None and attempt == resume.attempt:
            outcome = descend_dls(
                problem, resume.q, resume.mu, max(1, resume.iterations_left), resume.window
            )
        elif options.method == "dls":
            window = patience(attempt, self._starts.warm)
            outcome = descend_dls(
                problem, self._starts(attempt), options.step_damping, options.max_iterations, window
            )
        else:
            assert self._rule is not None  # built for the rules other than "dls"
            outcome = descend_fixed(
                problem, self._starts(attempt), self._rule, options.max_iterations
            )
        if not outcome.converged or self._self_motion is None:
            return outcome, outcome.iterations
        climbed, extra = ascend(outcome, self._self_motion)
        return climbed, outcome.iterations + extra

    def _keep(
        self,
        q: np.ndarray,
        solutions: list[np.ndarray],
        errors: list[tuple[float, float]],
        refused: list[np.ndarray],
    ) -> None:
        """Add ``q`` to the solutions when FK confirms it, it differs from every one kept and
        the options' ``accept`` (if any) takes it; else to ``refused`` when only ``accept``
        stood in its way (once per distinct configuration)."""
        errs = self._kinematics.errors(q, self._goal)
        tol = self._options.distinct_tol
        distinct = not solutions or all(float(np.max(np.abs(q - s))) > tol for s in solutions)
        if not (distinct and self._goal.met(errs)):
            return
        accept = self._options.accept
        if accept is None or accept(q):
            solutions.append(q)
            errors.append(errs)
        elif all(float(np.max(np.abs(q - s))) > tol for s in refused):
            refused.append(q)
