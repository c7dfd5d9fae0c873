"""Many goals of one frame at once: :func:`solve_numeric`'s ``"dls"`` search, in lockstep.

Every goal runs the same Levenberg–Marquardt iteration, restarts and stall rules as
:func:`~kinframe.ik.numeric.solve_numeric` with ``method="dls"``: the same step function
(:func:`~kinframe.ik.numeric.steps.lm_step`) and limit handling, called on the stacked arrays
of all unfinished goals, so only the forward kinematics and Jacobians (Pinocchio) stay per
goal. It pays off for throughput (offline sweeps, datasets), not for the latency of one call
(benchmarks/numeric_ik.py measures both). The last few goals of a batch (the hard ones, still
restarting) finish in the single search, where the stacked calls would cost more than they
share. Chains with joints other than 1-DOF revolute or prismatic ones are solved one by one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from kinframe.ik.base import IKResult, StopCause, Target
from kinframe.ik.numeric.descent import Outcome, Problem, stalled
from kinframe.ik.numeric.options import NumericIKError, NumericOptions, numeric_options
from kinframe.ik.numeric.results import out_of_reach, search_result
from kinframe.ik.numeric.search import Resume, Search, SearchEnd
from kinframe.ik.numeric.solver import NumericSolver, numeric_solver
from kinframe.ik.numeric.starts import Starts, child_seeds, patience
from kinframe.ik.numeric.steps import MU_MAX, adapt_damping, lm_step
from kinframe.ik.numeric.task import Goal, goal_of
from kinframe.robot import Robot

__all__ = ["solve_batch", "solve_numeric_batch"]

# A batch hands its last goals over to the single search when this few remain.
_BATCH_TAIL = 8
# The batch's evaluations zero no Jacobian column: the columns of the joints off the chain
# (held at their guess by the starts) are zero already.
_NONE = np.zeros(0, dtype=int)


def solve_numeric_batch(
    robot: Robot,
    targets: Sequence[Target],
    frame: str | None = None,
    *,
    q0s: Sequence[np.ndarray] | np.ndarray | None = None,
    options: NumericOptions | None = None,
    **overrides: Any,
) -> list[IKResult]:
    """Solve many goals of one frame at once: :func:`~kinframe.ik.numeric.solve_numeric`'s
    ``"dls"`` search, vectorised over the goals.

    Args:
        robot: the model.
        targets: world-frame goals, all with an orientation or all position-only.
        frame: the frame to place (the robot's default frame if ``None``).
        q0s: one initial guess per goal, or ``None`` for the seeds nearest to each goal.
        options, **overrides: as for :func:`~kinframe.ik.numeric.solve_numeric`
            (:class:`~kinframe.ik.numeric.NumericOptions`), for the ``"dls"`` rule without a
            time budget, null-space objective, held joints or several solutions per goal.
            Goal k draws its restarts from the k-th child of ``SeedSequence(seed)``: the same
            batch with the same seed gives the same answers (the default seed is 0); a goal's
            answer may differ from a :func:`~kinframe.ik.numeric.solve_numeric` call's
            (another random stream, other rounding), not its quality.

    Returns:
        One :class:`~kinframe.ik.base.IKResult` per goal, as
        :func:`~kinframe.ik.numeric.solve_numeric` would report it.

    Raises:
        NumericIKError: invalid options or options a batch does not take, a number of guesses
            that does not match the goals, or pose and position-only goals mixed.
    """
    return solve_batch(
        numeric_solver(robot, frame), targets, q0s, numeric_options(options, overrides)
    )


def solve_batch(
    solver: NumericSolver,
    targets: Sequence[Target],
    q0s: Sequence[np.ndarray] | np.ndarray | None,
    options: NumericOptions,
) -> list[IKResult]:
    """:func:`solve_numeric_batch` with ``solver``."""
    _check_batch_options(options)
    targets = list(targets)
    n = len(targets)
    if q0s is not None and len(q0s) != n:
        raise NumericIKError(f"got {n} targets but {len(q0s)} initial guesses; give one each")
    if n == 0:
        return []
    goals = [goal_of(t, options) for t in targets]
    if any(g.pose != goals[0].pose for g in goals):
        raise NumericIKError(
            "a batch holds either pose goals or position-only goals, not both; split it in two"
        )
    seeds = child_seeds(options.seed, n)
    guesses = [None if q0s is None else q0s[k] for k in range(n)]
    if not solver.limits.vector_space:  # pin.integrate per row: no gain from the lockstep
        return [
            solver.solve(t, q0, replace(options, seed=np.random.default_rng(s)))
            for t, q0, s in zip(targets, guesses, seeds, strict=True)
        ]
    return _Lockstep(solver, goals, guesses, seeds, options).run()


def _check_batch_options(options: NumericOptions) -> None:
    unsupported = {
        "method": options.method != "dls",
        "time_budget": options.time_budget is not None,
        "nullspace_gradient": options.nullspace_gradient is not None,
        "n_solutions": options.n_solutions != 1,
        "locked_joints": bool(options.locked_joints),
        "accept": options.accept is not None,
    }
    named = [name for name, given in unsupported.items() if given]
    if named:
        raise NumericIKError(
            f"a batch solves with method 'dls', one solution per goal, no time budget, "
            f"null-space objective, held joints or acceptance test; not with "
            f"{', '.join(named)}: call solve_numeric for each goal instead"
        )


class _Lockstep:
    """The state of every goal of a batch, one row each, stepped together."""

    def __init__(
        self,
        solver: NumericSolver,
        goals: list[Goal],
        guesses: list[np.ndarray | None],
        seeds: list[np.random.SeedSequence],
        options: NumericOptions,
    ) -> None:
        self._solver, self._goals, self._options = solver, goals, options
        n, nv = len(goals), solver.robot.model.nv
        m = 6 if goals[0].pose else 3
        tol = options.tol_position
        self.results: list[IKResult | None] = [
            out_of_reach(solver.chain, g.placement.translation, tol, "dls") for g in goals
        ]
        kinematics, held = solver.kinematics, solver.held()
        self._evaluators = [kinematics.evaluator(g, _NONE) for g in goals]
        self._starts = [
            Starts(solver.seeding, q0, g, s, held)
            for g, q0, s in zip(goals, guesses, seeds, strict=True)
        ]
        self.Q = np.array([start(0) for start in self._starts])
        self.E, self.J = np.zeros((n, m)), np.zeros((n, m, nv))
        self.cost, self.met = np.zeros(n), np.zeros(n, dtype=bool)
        self.mu = np.full(n, options.step_damping)
        self.attempt, self.it, self.total = (np.zeros(n, int) for _ in range(3))
        self.window = np.array([patience(0, start.warm) for start in self._starts])
        self.history = np.zeros((n, options.max_iterations + 1))
        self.best_q, self.best_cost = self.Q.copy(), np.full(n, math.inf)
        self.active = np.array([r is None for r in self.results])
        for k in np.flatnonzero(self.active).tolist():
            self._begin(k)

    def run(self) -> list[IKResult]:
        """Step every unfinished goal until each is solved or out of restarts."""
        while self.active.any():
            self._finish_converged()
            rows = np.flatnonzero(self.active)
            if rows.size == 0:
                break
            if rows.size <= _BATCH_TAIL:
                # A few hard goals left: the stacked calls would cost more than they share, so
                # each finishes its attempt and its restarts with the single search.
                for k in rows.tolist():
                    self.results[k] = self._hand_over(k)
                break
            self._iterate(rows)
        return self.results  # type: ignore[return-value]  # every row has its result now

    def _begin(self, k: int) -> None:
        """Evaluate the start of row k's current attempt."""
        self.E[k], self.J[k], self.cost[k], self.met[k] = self._evaluators[k](self.Q[k])
        self.mu[k], self.it[k] = self._options.step_damping, 0
        self.history[k, 0] = self.cost[k]

    def _iterate(self, rows: np.ndarray) -> None:
        """One Levenberg–Marquardt iteration of ``rows``, as in
        :func:`~kinframe.ik.numeric.descent.descend_dls`."""
        limits = self._solver.limits
        q, e, J, cost, mu = self.Q[rows], self.E[rows], self.J[rows], self.cost[rows], self.mu[rows]
        Jb = limits.free_columns(q, e, J)
        q_new = limits.into_limits(limits.integrate(q, lm_step(Jb, e, mu, cost)))
        trials = [self._evaluators[k](x) for k, x in zip(rows, q_new, strict=True)]
        e_new, J_new, c_new, met_new = (np.array(column) for column in zip(*trials, strict=True))
        kept = c_new < cost
        to = rows[kept]
        self.Q[to], self.E[to], self.J[to] = q_new[kept], e_new[kept], J_new[kept]
        self.cost[to], self.met[to] = c_new[kept], met_new[kept]
        self.mu[rows] = adapt_damping(mu, kept)
        self.it[rows] += 1
        self.total[rows] += 1
        it, window = self.it[rows], self.window[rows]
        self.history[rows, it] = self.cost[rows]
        back = self.history[rows, np.maximum(it - window, 0)]
        ended = ~self.met[rows] & (
            ((it >= window) & stalled(self.cost[rows], back))
            | (self.mu[rows] >= MU_MAX)
            | (it >= self._options.max_iterations)
        )
        for k in rows[ended].tolist():
            self._end_attempt(k)

    def _end_attempt(self, k: int) -> None:
        """Row k's attempt ended without the goal: restart it, or report its failure."""
        if self.cost[k] < self.best_cost[k]:
            self.best_cost[k], self.best_q[k] = self.cost[k], self.Q[k]
        self.attempt[k] += 1
        attempt = int(self.attempt[k])
        if attempt > self._options.restarts:
            self.active[k] = False
            end = SearchEnd(
                [], [], self.best_q[k].copy(), int(self.total[k]), attempt - 1, StopCause.RESTARTS
            )
            self.results[k] = self._result(k, end)
            return
        self.Q[k] = self._starts[k](attempt)
        self.window[k] = patience(attempt, self._starts[k].warm)
        self._begin(k)

    def _finish_converged(self) -> None:
        """Rows that met their goal: confirmed by forward kinematics, they are done."""
        kinematics = self._solver.kinematics
        for k in np.flatnonzero(self.active & self.met).tolist():
            errors = kinematics.errors(self.Q[k], self._goals[k])
            if self._goals[k].met(errors):
                q = self.Q[k].copy()
                end = SearchEnd(
                    [q], [errors], q, int(self.total[k]), int(self.attempt[k]), StopCause.CONVERGED
                )
                self.results[k] = self._result(k, end)
                self.active[k] = False
            else:
                self.met[k] = False

    def _hand_over(self, k: int) -> IKResult:
        """Row k's search, finished by the single search from where it stands."""
        solver = self._solver
        problem = Problem(self._evaluators[k], solver.limits, solver.cholesky, _NONE)
        best = Outcome(self.best_q[k].copy(), False, 0, False, float(self.best_cost[k]))
        resume = Resume(
            attempt=int(self.attempt[k]),
            q=self.Q[k].copy(),
            mu=float(self.mu[k]),
            iterations_left=int(self._options.max_iterations - self.it[k]),
            window=int(self.window[k]),
            iterations=int(self.total[k]),
            best=best,
        )
        search = Search(problem, solver.kinematics, self._goals[k], self._starts[k], self._options)
        return self._result(k, search.run(resume))

    def _result(self, k: int, end: SearchEnd) -> IKResult:
        return search_result(end, self._solver.kinematics, self._goals[k], "dls", 1)
