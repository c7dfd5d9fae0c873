"""Numeric inverse kinematics for any URDF: Jacobian iterations with restarts (sections 3.6–3.7).

:func:`solve_numeric` drives one frame of a :class:`~kinframe.Robot` to a :class:`Target` by
repeated linearisation, dx = J dθ. The work is done by a :class:`NumericSolver`, which holds
everything that depends only on the robot and the frame (its own Pinocchio data, limits,
masks, the reach bound, workspaces) and is cached per (robot, frame) by
:func:`numeric_solver`.

* error: for a pose goal, the SE(3) logarithm e = log6(T_frame⁻¹ T_target) (6 numbers in the
  frame's axes: translation, then rotation vector), whose Jacobian is −Jlog6(T_target⁻¹
  T_frame) J_local; the iterations step with J_local, the limit of that Jacobian at the goal
  (Jlog6 → I), which keeps the quadratic convergence of Newton's method. For a
  position-only goal, e = p_target − p with the 3 linear rows of the world-aligned Jacobian.
* step, Δθ = J⁺ e with J⁺ chosen by ``method``:

  - ``"pinv"``: the pseudoinverse J# (section 3.7.1),
  - ``"sr"``: the SR-inverse J* = Jᵀ(J Jᵀ + kI)⁻¹ with a fixed weight k (Eq. 3.26),
  - ``"dls"``: damped least squares with adaptive damping λ = μ‖e‖² (Levenberg–Marquardt):
    a step is kept only if it lowers ‖e‖, and μ shrinks after a kept step and grows after a
    rejected one, so the iteration is a cautious gradient descent far from the goal and a
    Gauss–Newton iteration (quadratic convergence) near it. The m×m system (J Jᵀ + λI) y = e
    (m = 6 or 3 task rows, fewer than the joints of a redundant arm) is solved by a Cholesky
    factorisation, and no joint moves more than 1 rad per step.

* joint limits: a revolute angle that leaves its range is wrapped by 2π when that brings it
  back in, then everything is clipped into the limits, so a solution never violates a limit,
  not even by round-off. The (cos θ, sin θ) pair of a continuous joint and the quaternion of
  a floating base or a spherical joint are never clipped nor drawn entry by entry (their
  Pinocchio "limits" bound the entries, not an angle): every start, step and solution keeps
  them of unit length. A joint resting on a limit that the step would push further out
  (``"dls"``: its steepest-descent direction Jᵀe points out) is taken out of the step (its
  Jacobian column zeroed), so the other joints make up for it.
* starts and restarts: an attempt that stalls (its error not halved over a few iterations)
  or runs out of iterations is abandoned, and the solver starts again. After the caller's
  guess (if any) come the three configurations of a seed library (256 configurations drawn
  once per solver, with their frame poses) whose poses are nearest to the goal, then the
  middle of the joint ranges, then random configurations drawn alternately from the whole
  ranges and from their central half, until ``restarts`` or ``time_budget`` run out. The
  first attempt from a caller's guess gets only two iterations to halve its error (a good
  warm start does, a guess in another basin is dropped at once); later attempts get longer
  and longer windows, so slow but sure descents are not cut off for ever.
* secondary objective (Eqs. 3.23–3.24): once the goal is met, the solver moves along the
  self-motion manifold with Δθ = (I − J#J) K ∂p/∂θ and re-converges, until the projected
  gradient vanishes, so redundant robots end at a solution that (locally) maximises p.
* several solutions: with ``n_solutions=k`` the search goes on after the first solution, each
  restart adding its solution when it differs from every one kept by more than
  ``distinct_tol`` in some joint, until k are found (see also
  :func:`kinframe.ik.family.solution_family`, which spreads solutions over the self-motion).
* held joints: ``locked_joints`` keeps some joints at their value in ``q0`` (their Jacobian
  columns are zeroed), the other joints solve the goal. Joints that cannot move the frame
  (off its chain, and not the leader of a mimic joint on it) are always held.
"""

from __future__ import annotations

import math
import time
import weakref
from collections.abc import Callable, Sequence
from typing import NamedTuple

import eigenpy
import numpy as np
import pinocchio as pin

from kinframe._accel import finite_vector as _finite_vector
from kinframe.exceptions import KinframeError
from kinframe.ik.base import IKResult, Target
from kinframe.robot import Robot

__all__ = [
    "METHODS",
    "NumericIKError",
    "NumericSolver",
    "numeric_solver",
    "solve_numeric",
    "solve_numeric_batch",
]

#: Step rules of :func:`solve_numeric`.
METHODS = ("dls", "pinv", "sr")

_DEFAULT_DAMPING = {"dls": 0.03, "sr": 1e-3, "pinv": 0.0}
_TWO_PI = 2.0 * math.pi
# Relative singular-value cut-off of the pseudoinverse step: directions below it are treated
# as lost (Moore–Penrose), so a singular Jacobian gives a finite step.
_PINV_RCOND = 1e-10
# Levenberg–Marquardt bookkeeping: μ is divided or multiplied by these after a kept or a
# rejected step, and kept within [_MU_MIN, _MU_MAX]; the floor on λ keeps the normal equations
# solvable for a singular Jacobian at a zero error.
_MU_DOWN, _MU_UP = 3.0, 8.0
_MU_MIN, _MU_MAX = 1e-8, 1e8
_LAMBDA_FLOOR = 1e-12
# An attempt has stalled (a local minimum, or pinned against a joint limit) when its best
# error has not dropped below _STALL_RATIO times its value _STALL_WINDOW iterations ago.
# Converging descents halve ‖e‖² every iteration or two; waiting longer only burns the
# iterations a fresh start would use better.
_STALL_WINDOW, _STALL_RATIO = 6, 0.5
# The window doubles every _PATIENCE_EVERY attempts; the first attempt from a caller's guess
# has a window of _FIRST_WINDOW (see _patience).
_PATIENCE_EVERY = 4
_FIRST_WINDOW = 2
# Largest joint move of a "dls" step [rad or m, ∞-norm]: a trust region on top of the
# damping; far from the goal the linearisation is poor and long steps mostly throw joints
# against their limits (measured: fewer iterations and fewer failures on UR5 and Panda).
_DLS_MAX_STEP = 1.0
# Restarts drawn from the middle of the ranges: this fraction of every range, centred.
_CENTRAL_FRACTION = 0.5
# Active-set passes per step (each removes the joints a step still pushes into a limit).
_ACTIVE_SET_PASSES = 3
# The seed library: _SEEDS configurations drawn once from a fixed seed; the _SEED_RESTARTS
# nearest to a goal start the attempts after the guess. Rotation weight in m² (3 − tr(RᵀR)
# is 1 − cos θ of the angle θ between the orientations, times 2).
_SEEDS = 256
_SEED_RESTARTS = 3
_SEED_ROTATION_WEIGHT = 0.1
_SEED_LIBRARY_SEED = 0
# Limits at least this far apart [rad or m] are no range (URDF writes "unbounded" as ±1.8e308).
_UNBOUNDED_SPAN = 1e10
# A batch hands its last goals over to the scalar loop when this few remain.
_BATCH_TAIL = 8
_LLT = eigenpy.LLT
_LLT_OK = eigenpy.ComputationInfo.Success
_NONE = np.zeros(0, dtype=int)
_count = np.count_nonzero  # the fastest "any" for a small boolean array


class NumericIKError(KinframeError):
    """Invalid arguments to :func:`solve_numeric` (the message says which and what is valid)."""


class _Outcome(NamedTuple):
    """How one descent ended: its best configuration and whether that meets the goal."""

    q: np.ndarray
    converged: bool
    iterations: int
    timed_out: bool
    cost: float

    @property
    def rank(self) -> tuple[bool, float]:
        return (not self.converged, self.cost)


class _LazyRandom:
    """``np.random.default_rng(seed)``, built on first use (most solves never restart)."""

    __slots__ = ("_generator", "_seed")

    def __init__(self, seed: int | np.random.Generator | None) -> None:
        self._seed = seed
        self._generator: np.random.Generator | None = None

    def get(self) -> np.random.Generator:
        if self._generator is None:
            self._generator = np.random.default_rng(self._seed)
        return self._generator


class _Starts:
    """The configurations the successive attempts of one search start from.

    First the caller's guess (if any); then, unless joints are held, the _SEED_RESTARTS
    seeds of the solver's library nearest to the goal (pose distance ‖Δp‖² +
    _SEED_ROTATION_WEIGHT·(3 − tr(RᵀR_goal)), position only for a position goal); then the
    middle of the ranges; then random configurations, alternately over the whole ranges and
    from the central half of every range (central starts converge more often, but a goal
    whose solutions all lie near a limit needs the whole ranges). Held joints keep their
    value in the guess.
    """

    __slots__ = (
        "_fixed",
        "_guess",
        "_guess_first",
        "_held",
        "_pose",
        "_random",
        "_scores",
        "_solver",
        "_target",
    )

    def __init__(
        self,
        solver: NumericSolver,
        q0: np.ndarray | None,
        M_target: pin.SE3,
        pose: bool,
        seed: int | np.random.Generator | np.random.SeedSequence | None,
        held_q: np.ndarray,
        use_seeds: bool = True,
    ) -> None:
        self._solver = solver
        self._guess = solver._initial_guess(q0)
        self._held = held_q
        self._target = M_target
        self._pose = pose
        self._random = _LazyRandom(seed)
        self._scores: np.ndarray | None = None  # distance to the goal, per seed, up to a constant
        # The library's poses assume every joint free: unusable when the caller holds some (a
        # joint off the frame's chain changes no pose, so holding those keeps it valid).
        seeds = _SEED_RESTARTS if use_seeds else 0
        # Attempts before the random ones: guess, seeds, middle.
        self._fixed = (q0 is not None) + seeds + 1
        self._guess_first = q0 is not None

    @property
    def warm(self) -> bool:
        return self._guess_first

    def __call__(self, attempt: int) -> np.ndarray:
        solver = self._solver
        k = attempt - self._guess_first
        if k < 0:
            return self._guess
        seeds = self._fixed - 1 - self._guess_first
        if k < seeds:
            q = self._nearest(k)
        elif k == seeds:
            q = solver._centre.copy()
        else:
            restart = attempt - self._fixed
            q = solver._random_start(self._random.get(), central=restart % 2 == 1)
        if self._held.size:
            q[self._held] = self._guess[self._held]
        return q

    def _nearest(self, k: int) -> np.ndarray:
        """The k-th nearest seed to the goal (k = 0 the nearest)."""
        configurations, offsets, features = self._solver._seed_library(self._pose)
        if self._scores is None:
            # ‖p_i − p‖² + w(3 − tr(R_iᵀR)) = c_i − G_i·[p, vec R] + (the same for every i),
            # with c_i = ‖p_i‖² and G_i = [2p_i, w·vec R_i]: one matrix-vector product.
            M = self._target
            if self._pose:
                goal = np.concatenate((M.translation, M.rotation.ravel()))
            else:
                goal = M.translation
            self._scores = offsets - features.dot(goal)
        scores = self._scores
        if k == 0:
            return configurations[int(scores.argmin())].copy()
        return configurations[int(np.argsort(scores)[k])].copy()


class NumericSolver:
    """Numeric IK of one frame of one robot, with everything but the goal precomputed.

    Build one per (robot, frame) and call :meth:`solve` for each goal, or let
    :func:`solve_numeric` do that through the cache of :func:`numeric_solver`. The solver owns
    a :class:`pinocchio.Data`, so, like :class:`~kinframe.Robot`, one instance should not be
    used by two threads at once.

    Args:
        robot: the model (any URDF).
        frame: the frame to place (the robot's default frame if ``None``).

    Raises:
        FrameNotFoundError: ``frame`` is not a frame of the model.
    """

    def __init__(self, robot: Robot, frame: str | None = None) -> None:
        self.robot = robot
        self.frame = frame or robot.default_frame
        model = robot.model
        self._model = model
        self._data = model.createData()
        self._fid = robot.frame_id(self.frame)
        self._nq, self._nv = model.nq, model.nv
        self._shape = (model.nq,)
        self._ones = np.ones(model.nv)
        # Per task size m (6 for poses, 3 for positions): I_m and a Cholesky workspace.
        self._eye: dict[int, np.ndarray] = {}
        self._llt: dict[int, eigenpy.LLT] = {}
        # The "limits" Pinocchio gives the entries of a continuous joint's (cos θ, sin θ) pair
        # and of a quaternion (±1.01, ±1) are not angle limits: clipping those entries one by
        # one would take q off its manifold. They are ±inf here, so they are never clipped
        # and never drawn from a range (pin.integrate keeps them of unit length).
        manifold = _manifold_mask(model)
        self._lower = np.where(manifold, -np.inf, model.lowerPositionLimit)
        self._upper = np.where(manifold, np.inf, model.upperPositionLimit)
        revolute = _revolute_mask(model)
        # Revolute angles that may come back into their range by a 2π turn.
        self._wrappable = revolute & np.isfinite(self._lower) & np.isfinite(self._upper)
        self._any_wrappable = bool(self._wrappable.any())
        self._iq, self._iv = _hard_bounds(model, revolute)
        self._lower_hard, self._upper_hard = self._lower[self._iq], self._upper[self._iq]
        self._hard_mask = np.zeros(model.nq, dtype=bool)
        self._hard_mask[self._iq] = True
        # q and v indices coincide and every joint has hard limits.
        self._all_hard = bool(
            model.nq == model.nv
            and self._iq.size == model.nq
            and np.array_equal(self._iq, np.arange(model.nq))
            and np.array_equal(self._iv, np.arange(model.nv))
        )
        # For chains of 1-DOF revolute and prismatic joints q and v coincide, so a step is
        # q + Δq; other joints (continuous, free flyer, …) need pin.integrate.
        self._vector_space = _is_vector_space(model)
        self._reach = _reach_bound(model, self._fid)
        self._seeds: tuple[np.ndarray, ...] | None = None
        self._centre = self._middle()
        bounded = _bounded_mask(self._lower, self._upper)
        self._bounded = bounded
        half = np.zeros(model.nq)
        half[bounded] = 0.5 * (self._upper[bounded] - self._lower[bounded])
        self._central_low = np.where(bounded, self._centre - _CENTRAL_FRACTION * half, 0.0)
        self._central_span = 2.0 * _CENTRAL_FRACTION * half
        # Joints that cannot move the frame (a gripper, another arm) are held at q0 by default,
        # so that a solution changes nothing the goal does not ask for.
        chain = set(model.supports[model.frames[self._fid].parentJoint])
        # A mimic joint on the chain moves the frame through its leader (a gripper's other
        # finger), wherever the leader sits in the tree.
        chain |= {model.getJointId(j.leader) for j in robot.joints if j.leader and j.index in chain}
        self._off_chain = tuple(
            name
            for jid, (name, joint) in enumerate(
                zip(list(model.names)[1:], list(model.joints)[1:], strict=True), start=1
            )
            if jid not in chain and joint.nq == 1 and joint.nv == 1
        )
        self._joint_q_index = {
            name: (joint.idx_q, joint.idx_v)
            for name, joint in zip(list(model.names)[1:], list(model.joints)[1:], strict=True)
            if joint.nq == 1 and joint.nv == 1
        }
        # The q entries of the other joints off the chain (a mobile base's continuous wheels):
        # held too, so that a restart does not turn them to random angles. Their Jacobian
        # columns are zero, so only their starting value needs holding.
        self._off_chain_other_q = np.array(
            [
                i
                for jid, joint in enumerate(list(model.joints)[1:], start=1)
                if jid not in chain and not (joint.nq == 1 and joint.nv == 1)
                for i in range(joint.idx_q, joint.idx_q + joint.nq)
            ],
            dtype=int,
        )
        # The q indices of the joints off the frame's chain (held at the start's guess).
        self._off_chain_q, _ = self._held(self._off_chain) if self._off_chain else (_NONE, _NONE)
        if self._off_chain_other_q.size:
            self._off_chain_q = np.concatenate((self._off_chain_q, self._off_chain_other_q))

    # -- public ---------------------------------------------------------------------------------
    def solve(
        self,
        target: Target,
        q0: np.ndarray | None = None,
        *,
        method: str = "dls",
        max_iterations: int = 100,
        tol_position: float = 1e-9,
        tol_orientation: float = 1e-9,
        damping: float | None = None,
        max_step: float = 0.5,
        restarts: int = 20,
        time_budget: float | None = 1.0,
        seed: int | np.random.Generator | None = None,
        nullspace_gradient: Callable[[np.ndarray], np.ndarray] | None = None,
        nullspace_gain: float = 0.5,
        nullspace_tol: float = 1e-6,
        n_solutions: int = 1,
        distinct_tol: float = 1e-3,
        locked_joints: Sequence[str] = (),
    ) -> IKResult:
        """Solve the IK of the solver's frame for ``target``; see :func:`solve_numeric`."""
        _validate(
            method, max_iterations, tol_position, tol_orientation, damping, max_step, restarts
        )
        if time_budget is not None and not time_budget > 0:
            raise NumericIKError(
                f"time_budget must be a positive number of seconds or None, got {time_budget}"
            )
        if not nullspace_gain >= 0 or not nullspace_tol > 0:
            raise NumericIKError(
                f"nullspace_gain must be ≥ 0 and nullspace_tol > 0, got {nullspace_gain} and "
                f"{nullspace_tol}"
            )
        if not isinstance(n_solutions, int) or n_solutions < 1:
            raise NumericIKError(f"n_solutions must be a positive integer, got {n_solutions!r}")
        if not distinct_tol > 0:
            raise NumericIKError(
                f"distinct_tol must be a positive joint distance [rad or m], got {distinct_tol}"
            )
        if damping is None:
            damping = _DEFAULT_DAMPING[method]
        rotation = _target_rotation(target)
        pose = rotation is not None
        M_target = pin.SE3(rotation if pose else np.eye(3), target.position)
        if not pose:
            tol_orientation = math.inf
        if self._nv == 0:
            return self._fixed_result(M_target, pose, tol_position, tol_orientation, method)
        use_seeds = not locked_joints
        locked_joints = tuple(locked_joints) + self._off_chain
        held_q, held_v = self._held(locked_joints) if locked_joints else (_NONE, _NONE)
        if self._off_chain_other_q.size:
            held_q = np.concatenate((held_q, self._off_chain_other_q))

        out_of_reach = self._out_of_reach(target.position, tol_position)
        if out_of_reach is not None:
            return IKResult(
                [],
                reason=out_of_reach,
                method=method,
                details={"restarts": 0, "stop": "out of reach"},
            )

        starts = _Starts(self, q0, M_target, pose, seed, held_q, use_seeds)
        warm = starts.warm
        evaluate = self._evaluator(M_target, pose, tol_position, tol_orientation, held_v)
        deadline = None if time_budget is None else time.perf_counter() + time_budget
        iterations, best, stop = 0, None, "restart limit"
        solutions: list[np.ndarray] = []
        errors: list[tuple[float, float]] = []
        attempt = 0
        for attempt in range(restarts + 1):
            q_start = starts(attempt)
            if method == "dls":
                outcome = self._descend_dls(
                    evaluate, q_start, damping, max_iterations, deadline, _patience(attempt, warm)
                )
            else:
                outcome = self._descend_fixed(
                    evaluate, q_start, method, damping, max_step, max_iterations, deadline
                )
            iterations += outcome.iterations
            if outcome.converged and nullspace_gradient is not None and nullspace_gain > 0:
                outcome, extra = self._ascend(
                    evaluate,
                    outcome,
                    nullspace_gradient,
                    nullspace_gain,
                    nullspace_tol,
                    damping if method == "dls" else 1.0,
                    max_iterations,
                    deadline,
                    held_v,
                )
                iterations += extra
            if best is None or outcome.rank < best.rank:
                best = outcome
            if outcome.converged:
                errs = self._fk_errors(outcome.q, M_target, pose)
                if (
                    errs[0] <= tol_position
                    and errs[1] <= tol_orientation
                    and _distinct(outcome.q, solutions, distinct_tol)
                ):
                    solutions.append(outcome.q)
                    errors.append(errs)
                if len(solutions) >= n_solutions:
                    stop = "converged"
                    break
            if outcome.timed_out:
                stop = "time budget"
                break
        details = {"restarts": attempt, "stop": stop}
        if n_solutions > 1:
            details["requested"] = n_solutions
            details["solution_errors"] = errors
        if solutions:
            return IKResult(
                solutions,
                position_error=errors[0][0],
                orientation_error=errors[0][1],
                iterations=iterations,
                method=method,
                details=details,
            )
        return self._failure(best.q, M_target, pose, iterations, attempt, stop, method, details)

    def solve_batch(
        self,
        targets: Sequence[Target],
        q0s: Sequence[np.ndarray] | np.ndarray | None = None,
        *,
        max_iterations: int = 100,
        tol_position: float = 1e-9,
        tol_orientation: float = 1e-9,
        damping: float | None = None,
        restarts: int = 20,
        seed: int | np.random.SeedSequence | None = None,
    ) -> list[IKResult]:
        """Solve many goals at once with the ``"dls"`` rule; see :func:`solve_numeric_batch`."""
        _validate("dls", max_iterations, tol_position, tol_orientation, damping, 1.0, restarts)
        targets = list(targets)
        n = len(targets)
        if q0s is not None and len(q0s) != n:
            raise NumericIKError(f"got {n} targets but {len(q0s)} initial guesses; give one each")
        if n == 0:
            return []
        rotations = [_target_rotation(t) for t in targets]
        pose = rotations[0] is not None
        if any((R is not None) != pose for R in rotations):
            raise NumericIKError(
                "a batch holds either pose goals or position-only goals, not both; split it in two"
            )
        mu0 = _DEFAULT_DAMPING["dls"] if damping is None else damping
        root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        seeds = root.spawn(n)
        if not self._vector_space:  # pin.integrate per row: no gain from the lockstep
            return [
                self.solve(
                    t,
                    None if q0s is None else q0s[k],
                    max_iterations=max_iterations,
                    tol_position=tol_position,
                    tol_orientation=tol_orientation,
                    damping=damping,
                    restarts=restarts,
                    time_budget=None,
                    seed=np.random.default_rng(seeds[k]),
                )
                for k, t in enumerate(targets)
            ]
        tol_r = tol_orientation if pose else math.inf
        poses = [
            pin.SE3(R if pose else np.eye(3), t.position)
            for R, t in zip(rotations, targets, strict=True)
        ]
        results: list[IKResult | None] = [None] * n
        for k, t in enumerate(targets):
            reason = self._out_of_reach(t.position, tol_position)
            if reason is not None:
                results[k] = IKResult(
                    [], reason=reason, method="dls", details={"restarts": 0, "stop": "out of reach"}
                )
        evaluators = [self._evaluator(M, pose, tol_position, tol_r, _NONE) for M in poses]
        warm = q0s is not None
        starts = [
            _Starts(
                self, None if q0s is None else q0s[k], poses[k], pose, seeds[k], self._off_chain_q
            )
            for k in range(n)
        ]
        m, nv = (6 if pose else 3), self._nv
        Q = np.array([start(0) for start in starts])
        E, JJ = np.zeros((n, m)), np.zeros((n, m, nv))
        cost, met = np.zeros(n), np.zeros(n, dtype=bool)
        mu = np.full(n, mu0)
        attempt, it, total = np.zeros(n, int), np.zeros(n, int), np.zeros(n, int)
        window = np.full(n, _patience(0, warm))
        history = np.zeros((n, max_iterations + 1))
        best_q, best_cost = Q.copy(), np.full(n, math.inf)
        active = np.array([r is None for r in results])

        def begin(k: int) -> None:  # evaluate the start of k's current attempt
            E[k], JJ[k], cost[k], met[k] = evaluators[k](Q[k])
            mu[k], it[k] = mu0, 0
            history[k, 0] = cost[k]

        for k in np.flatnonzero(active):
            begin(k)
        lo, hi, hard = self._lower, self._upper, self._hard_mask
        eye = np.eye(m)
        while active.any():
            # Converged rows: check by forward kinematics and finish (or restart, like solve).
            for k in np.flatnonzero(active & met):
                errs = self._fk_errors(Q[k], poses[k], pose)
                if errs[0] <= tol_position and errs[1] <= tol_r:
                    results[k] = IKResult(
                        [Q[k].copy()],
                        position_error=errs[0],
                        orientation_error=errs[1],
                        iterations=int(total[k]),
                        method="dls",
                        details={"restarts": int(attempt[k]), "stop": "converged"},
                    )
                    active[k] = False
                else:
                    met[k] = False
            rows = np.flatnonzero(active)
            if rows.size == 0:
                break
            if rows.size <= _BATCH_TAIL:
                # A few hard goals left: the stacked calls would cost more than they share, so
                # each finishes its attempt and its restarts with the scalar loop.
                for k in rows:
                    results[k] = self._finish(
                        evaluators[k],
                        poses[k],
                        pose,
                        Q[k].copy(),
                        float(mu[k]),
                        int(attempt[k]),
                        int(max_iterations - it[k]),
                        int(window[k]),
                        int(total[k]),
                        starts[k],
                        (max_iterations, restarts, tol_position, tol_r, mu0),
                        (best_q[k].copy(), float(best_cost[k])),
                    )
                break
            # One Levenberg–Marquardt step for every row at once (as in _descend_dls).
            q, e, J = Q[rows], E[rows], JJ[rows]
            g = np.einsum("ki,kij->kj", e, J)
            blocked = hard & (((q <= lo) & (g < 0.0)) | ((q >= hi) & (g > 0.0)))
            any_blocked = blocked.any(axis=1)
            Jb = J * ~blocked[:, None, :] if any_blocked.any() else J
            A = Jb @ Jb.transpose(0, 2, 1)
            A += (mu[rows] * cost[rows] + _LAMBDA_FLOOR)[:, None, None] * eye
            try:
                y = np.linalg.solve(A, e[:, :, None])[:, :, 0]
                dq = np.einsum("ki,kij->kj", y, Jb)
            except np.linalg.LinAlgError:  # an exactly singular row (λ at its floor): by SVD
                lam = mu[rows] * cost[rows] + _LAMBDA_FLOOR
                dq = np.array(
                    [_damped_svd(Jk, ek, lk) for Jk, ek, lk in zip(Jb, e, lam, strict=True)]
                )
            big = np.abs(dq).max(axis=1)
            dq *= np.minimum(1.0, _DLS_MAX_STEP / np.maximum(big, 1e-300))[:, None]
            q_new = self._into_limits(q + dq)
            trials = [evaluators[k](x) for k, x in zip(rows, q_new, strict=True)]
            e_new, J_new, c_new, met_new = zip(*trials, strict=True)
            c_new = np.array(c_new)
            kept = c_new < cost[rows]
            to = rows[kept]
            Q[to] = q_new[kept]
            E[to] = np.array(e_new)[kept]
            JJ[to] = np.array(J_new)[kept]
            cost[to] = c_new[kept]
            met[to] = np.array(met_new)[kept]
            mu[rows] = np.where(kept, np.maximum(mu[rows] / _MU_DOWN, _MU_MIN), mu[rows] * _MU_UP)
            it[rows] += 1
            total[rows] += 1
            history[rows, it[rows]] = cost[rows]
            back = history[rows, np.maximum(it[rows] - window[rows], 0)]
            stalled = (it[rows] >= window[rows]) & (cost[rows] > _STALL_RATIO * back)
            ended = ~met[rows] & (stalled | (mu[rows] >= _MU_MAX) | (it[rows] >= max_iterations))
            for k in rows[ended]:
                if cost[k] < best_cost[k]:
                    best_cost[k], best_q[k] = cost[k], Q[k]
                attempt[k] += 1
                if attempt[k] > restarts:
                    active[k] = False
                    results[k] = self._failure(
                        best_q[k].copy(), poses[k], pose, int(total[k]), int(restarts)
                    )
                    continue
                Q[k] = starts[k](int(attempt[k]))
                window[k] = _patience(int(attempt[k]), warm)
                begin(k)
        return results  # type: ignore[return-value]

    def _finish(
        self,
        evaluate: Callable,
        M_target: pin.SE3,
        pose: bool,
        q: np.ndarray,
        mu: float,
        attempt: int,
        iterations_left: int,
        window: int,
        total: int,
        starts: _Starts,
        options: tuple[int, int, float, float, float],
        best: tuple[np.ndarray, float],
    ) -> IKResult:
        """Finish one goal of a batch with the scalar loop: its attempt, then its restarts."""
        warm = starts.warm
        max_iterations, restarts, tol_position, tol_r, mu0 = options
        best_q, best_cost = best
        outcome = self._descend_dls(evaluate, q, mu, max(1, iterations_left), None, window)
        while True:
            total += outcome.iterations
            if outcome.converged:
                errs = self._fk_errors(outcome.q, M_target, pose)
                if errs[0] <= tol_position and errs[1] <= tol_r:
                    return IKResult(
                        [outcome.q.copy()],
                        position_error=errs[0],
                        orientation_error=errs[1],
                        iterations=total,
                        method="dls",
                        details={"restarts": attempt, "stop": "converged"},
                    )
            elif outcome.cost < best_cost:
                best_q, best_cost = outcome.q, outcome.cost
            attempt += 1
            if attempt > restarts:
                return self._failure(best_q.copy(), M_target, pose, total, restarts)
            q_start = starts(attempt)
            outcome = self._descend_dls(
                evaluate, q_start, mu0, max_iterations, None, _patience(attempt, warm)
            )

    def _failure(
        self,
        q: np.ndarray,
        M_target: pin.SE3,
        pose: bool,
        iterations: int,
        restarts: int,
        stop: str = "restart limit",
        method: str = "dls",
        details: dict | None = None,
    ) -> IKResult:
        """The result of a search that found no solution: its best configuration and errors."""
        position_error, orientation_error = self._fk_errors(q, M_target, pose)
        what = f"position error {position_error:.3g} m"
        if pose:
            what += f", orientation error {orientation_error:.3g} rad"
        budget = "time budget" if stop == "time budget" else f"{restarts} restarts"
        details = {"restarts": restarts, "stop": stop, **(details or {})}
        details["best_configuration"] = q.tolist()
        return IKResult(
            [],
            reason=f"did not converge: best {what} after {iterations} iterations and {budget}",
            position_error=position_error,
            orientation_error=orientation_error,
            iterations=iterations,
            method=method,
            details=details,
        )

    def task_jacobian(self, q: np.ndarray, target: Target) -> np.ndarray:
        """The Jacobian of the goal's error at ``q``: rows the goal constrains, ``nv`` columns.

        6 rows (frame axes, linear then angular) for a pose goal, 3 (world axes) for a
        position-only goal; at a solution its null space is the tangent of the self-motion.
        """
        q = self.robot.check_q(q)
        pose = _target_rotation(target) is not None
        reference = pin.LOCAL if pose else pin.LOCAL_WORLD_ALIGNED
        J = pin.computeFrameJacobian(self._model, self._data, q, self._fid, reference)
        J = J.reshape(6, self._nv)  # 6×1 comes back from eigenpy as a flat vector
        return J if pose else J[:3].copy()

    def joint_index(self, joint: str) -> tuple[int, int]:
        """Indices in ``q`` and in the velocity of the 1-DOF ``joint``.

        Raises:
            NumericIKError: ``joint`` is not a 1-DOF joint of the model (the message lists them).
        """
        try:
            return self._joint_q_index[joint]
        except KeyError:
            names = ", ".join(self._joint_q_index) or "none"
            raise NumericIKError(
                f"{joint!r} is not a 1-DOF joint of {self.robot.name}; joints: {names}"
            ) from None

    def _fixed_result(
        self, M_target: pin.SE3, pose: bool, tol_position: float, tol_orientation: float, method
    ) -> IKResult:
        """A robot without joints: its frame is where it is; the goal is met or out of reach."""
        q = np.zeros(self._nq)
        M = pin.SE3(self.robot.fk(q, self.frame))
        position_error = float(np.linalg.norm(M.translation - M_target.translation))
        rotation_error = (
            float(np.linalg.norm(pin.log3(M.rotation.T @ M_target.rotation))) if pose else 0.0
        )
        met = position_error <= tol_position and rotation_error <= tol_orientation
        return IKResult(
            [q] if met else [],
            reason=None if met else "out of reach: the robot has no joints to move its frame",
            position_error=position_error,
            orientation_error=rotation_error,
            method=method,
            details={"restarts": 0, "stop": "no joints"},
        )

    # -- set-up ---------------------------------------------------------------------------------
    def _held(self, locked_joints: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        if isinstance(locked_joints, str):
            locked_joints = (locked_joints,)
        pairs = [self.joint_index(name) for name in locked_joints]
        return (
            np.array([p[0] for p in pairs], dtype=int),
            np.array([p[1] for p in pairs], dtype=int),
        )

    def _out_of_reach(self, position: np.ndarray, tol_position: float) -> str | None:
        if self._reach is None:
            return None
        origin, radius = self._reach
        d = position - origin
        distance = math.sqrt(d.dot(d))
        if distance <= radius + tol_position:
            return None
        return (
            f"out of reach: the target is {distance:.6g} m from the first joint, "
            f"the chain reaches at most {radius:.6g} m"
        )

    def _middle(self) -> np.ndarray:
        lo, hi = self._lower, self._upper
        finite = _bounded_mask(lo, hi)
        q = self.robot.neutral()
        q[finite] = 0.5 * (lo[finite] + hi[finite])
        return self._into_limits(pin.normalize(self._model, q))

    def _initial_guess(self, q0: np.ndarray | None) -> np.ndarray:
        if q0 is None:
            return self._centre.copy()
        if not (
            _finite_vector(q0)  # a float64 vector, no NaN, no ±inf
            and q0.shape == self._shape
            and self._vector_space  # else unit pairs and quaternions need checking too
        ):
            q0 = self.robot.check_q(q0)
        return self._into_limits(q0.copy())

    def _random_start(self, rng: np.random.Generator, central: bool) -> np.ndarray:
        """A random configuration within the limits; ``central``: bounded joints from the
        central half of their range (far from the limits, where most descents converge)."""
        q = self.robot.random_configuration(rng)
        if central:
            b = self._bounded
            q[b] = self._central_low[b] + self._central_span[b] * rng.random(int(b.sum()))
        return q

    def _seed_library(self, pose: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Seed configurations, and the terms of their distance to a goal (see _Starts).

        _SEEDS configurations, alternately central and over the whole ranges, from a fixed
        seed: the nearest to a goal is a far better start than an arbitrary one (same side of
        the workspace, similar orientation), at the price of one FK per seed, once.
        """
        if self._seeds is None:
            rng = np.random.default_rng(_SEED_LIBRARY_SEED)
            configurations = np.array(
                [self._random_start(rng, central=i % 2 == 0) for i in range(_SEEDS)]
            )
            positions = np.empty((_SEEDS, 3))
            rotations = np.empty((_SEEDS, 3, 3))
            model, data, fid = self._model, self._data, self._fid
            for i, q in enumerate(configurations):
                pin.forwardKinematics(model, data, q)
                M = pin.updateFramePlacement(model, data, fid)
                positions[i], rotations[i] = M.translation, M.rotation
            offsets = np.einsum("ki,ki->k", positions, positions)
            w = _SEED_ROTATION_WEIGHT
            self._seeds = (
                configurations,
                offsets,
                2.0 * positions,
                np.hstack((2.0 * positions, w * rotations.reshape(_SEEDS, 9))),
            )
        configurations, offsets, position_features, pose_features = self._seeds
        return configurations, offsets, pose_features if pose else position_features

    def _evaluator(
        self,
        M_target: pin.SE3,
        pose: bool,
        tol_position: float,
        tol_orientation: float,
        held_v: np.ndarray,
    ) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, float, bool]]:
        """``evaluate(q) -> (e, J, ‖e‖², goal met)`` with the step Δθ = J⁺e lowering ‖e‖.

        One Pinocchio pass (computeJointJacobians) gives both the frame placement and its
        Jacobian; everything else is bound to locals so that the call does no lookups.
        """
        model, data, fid = self._model, self._data, self._fid
        joint_jacobians = pin.computeJointJacobians
        frame_placement = pin.updateFramePlacement
        frame_jacobian = pin.getFrameJacobian
        tp2 = tol_position * tol_position
        held = held_v if held_v.size else None
        # eigenpy hands back a 6×1 Jacobian (one degree of freedom) as a flat 6-vector: make
        # it a column again, or J Jᵀ, Jᵀe and the SVD would all see a vector.
        single = self._nv == 1
        if pose:
            log6, LOCAL = pin.log6, pin.LOCAL
            tr2 = tol_orientation * tol_orientation
            # ‖e‖² ≤ gate whenever both errors are within tolerance: the log6 translation
            # part is V⁻¹(θ) t with ‖V⁻¹‖² < 4 for θ ≤ π, so the exact test (translation of
            # T⁻¹T_target and ‖log3‖) is only needed near the goal.
            gate = 4.0 * (tp2 + tr2)

            def evaluate(q):
                joint_jacobians(model, data, q)
                iMd = frame_placement(model, data, fid).actInv(M_target)
                e = log6(iMd).vector
                # de/dq = −Jlog6(T_target⁻¹ T) J_local. Jlog6 → I as the error vanishes, so
                # stepping with J_local alone keeps Newton's quadratic convergence (the
                # neglected term is O(‖e‖²)) and every kept step still lowers the true ‖e‖;
                # it saves the Jlog6 product in every iteration at no cost in iterations.
                J = frame_jacobian(model, data, fid, LOCAL)
                if single:
                    J = J.reshape(6, 1)
                if held is not None:
                    J[:, held] = 0.0
                cost = float(e.dot(e))
                met = False
                if cost <= gate:
                    t = iMd.translation
                    w = e[3:]
                    met = bool(t.dot(t) <= tp2 and w.dot(w) <= tr2)
                return e, J, cost, met

            return evaluate

        p_target = M_target.translation.copy()
        WORLD_ALIGNED = pin.LOCAL_WORLD_ALIGNED

        def evaluate_position(q):
            joint_jacobians(model, data, q)
            e = p_target - frame_placement(model, data, fid).translation
            J = frame_jacobian(model, data, fid, WORLD_ALIGNED)
            J = J.reshape(6, 1)[:3] if single else J[:3]
            if held is not None:
                J[:, held] = 0.0
            cost = float(e.dot(e))
            return e, J, cost, cost <= tp2

        return evaluate_position

    # -- descents -------------------------------------------------------------------------------
    def _descend_dls(
        self,
        evaluate: Callable,
        q: np.ndarray,
        mu: float,
        max_iterations: int,
        deadline: float | None,
        window: int,
    ) -> _Outcome:
        """Levenberg–Marquardt from ``q``: λ = μ‖e‖² (Eq. 3.26 with an adaptive k).

        Joints resting on a limit whose steepest-descent direction g = Jᵀe points out of the
        range are taken out of the step (their columns of J zeroed), so the free joints do
        the whole step instead of losing the blocked joints' share to clipping (projected
        Gauss–Newton). Gives up when the best ‖e‖² has not halved over the last ``window``
        iterations.

        This loop is the solver's hot path: everything it uses is bound to a local, the
        Cholesky factorisation object is reused, and the limit bookkeeping runs only when a
        joint actually sits on a limit.
        """
        lo, hi = self._lower, self._upper
        iq, iv, lo_b, hi_b = self._iq, self._iv, self._lower_hard, self._upper_hard
        # Every joint walled in (the Panda): no index lists needed; none (the UR5's ±2π
        # joints wrap instead): no limit bookkeeping at all.
        all_hard = self._all_hard
        has_hard = iq.size > 0
        integrate = None if self._vector_space else pin.integrate
        model = self._model
        into_limits = self._into_limits
        count = _count
        perf_counter = time.perf_counter
        floor, down, up, mu_min, mu_max = _LAMBDA_FLOOR, _MU_DOWN, _MU_UP, _MU_MIN, _MU_MAX
        ratio = _STALL_RATIO
        cap = _DLS_MAX_STEP
        cap2 = cap * cap
        e, J, cost, met = evaluate(q)
        m = J.shape[0]
        eye = self._eye.get(m)
        if eye is None:
            eye = self._eye[m] = np.eye(m)
            self._llt[m] = _LLT(m)
        llt = self._llt[m]
        ones = self._ones
        # Whether a joint may sit on a limit: true after clipping or blocking (or for a start
        # on one), so the limit bookkeeping is skipped in the free interior.
        on_limit = has_hard and bool(count(q <= lo) or count(q >= hi))
        # ‖e‖² after each iteration; it only ever decreases (a step is kept only if it lowers
        # it), so history[it - window] is the error `window` iterations ago.
        history = [cost]
        for it in range(1, max_iterations + 1):
            if met:
                return _Outcome(q, True, it - 1, False, cost)
            if deadline is not None and perf_counter() > deadline:
                return _Outcome(q, False, it - 1, True, cost)
            Jb = J
            if on_limit:
                qb = q if all_hard else q[iq]
                at_low, at_high = qb <= lo_b, qb >= hi_b
                if count(at_low) or count(at_high):
                    g = e.dot(J) if all_hard else e.dot(J)[iv]
                    blocked = (at_low & (g < 0.0)) | (at_high & (g > 0.0))
                    if count(blocked):
                        if all_hard:
                            Jb = J * ~blocked
                        else:
                            keep = ones.copy()
                            keep[iv[blocked]] = 0.0
                            Jb = J * keep
            A = Jb.dot(Jb.T)
            A += eye * (mu * cost + floor)
            # Δθ = Jᵀ (J Jᵀ + λI)⁻¹ e. The factorisation cannot fail for λ > 0 but by rounding
            # (a singular J and λ at its floor); its step is then rejected below like any
            # other step that does not lower ‖e‖ (a NaN cost compares false), and μ grows.
            llt.compute(A)
            dq = llt.solve(e).dot(Jb)
            if dq.dot(dq) > cap2:  # ‖Δθ‖∞ ≤ ‖Δθ‖₂: most steps need no closer look
                big = dq.max()
                small = -dq.min()
                if small > big:
                    big = small
                if big > cap:
                    dq *= cap / big
            q_new = q + dq if integrate is None else integrate(model, q, dq)
            # Blocked joints stay on their limit; others may have just been clipped onto one.
            clipped = has_hard and Jb is not J
            if count(q_new < lo) or count(q_new > hi):
                q_new = into_limits(q_new)
                clipped = has_hard
            e_new, J_new, cost_new, met_new = evaluate(q_new)
            if cost_new < cost:
                q, e, J, cost, met, on_limit = q_new, e_new, J_new, cost_new, met_new, clipped
                mu /= down
                if mu < mu_min:
                    mu = mu_min
            else:
                mu *= up
                if mu >= mu_max:  # no step lowers the error: a (local) minimum
                    return _Outcome(q, met, it, False, cost)
            history.append(cost)
            if it >= window and cost > ratio * history[it - window] and not met:
                return _Outcome(q, False, it, False, cost)
        return _Outcome(q, met, max_iterations, False, cost)

    def _descend_fixed(
        self,
        evaluate: Callable,
        q: np.ndarray,
        method: str,
        k: float,
        max_step: float,
        max_iterations: int,
        deadline: float | None,
    ) -> _Outcome:
        """J# (section 3.7.1) or J* (Eq. 3.26) with a fixed k: every step is taken."""
        rule = _pinv_step if method == "pinv" or k == 0.0 else _damped

        window, ratio = _STALL_WINDOW, _STALL_RATIO
        e, J, cost, met = evaluate(q)
        history = [cost]
        best = cost
        for it in range(1, max_iterations + 1):
            if met:
                return _Outcome(q, True, it - 1, False, cost)
            if deadline is not None and time.perf_counter() > deadline:
                return _Outcome(q, False, it - 1, True, cost)
            dq = rule(J, e, k)
            largest = float(np.max(np.abs(dq)))
            if largest > max_step:
                dq *= max_step / largest
            q_new = self._integrate(q, dq)
            if _count(q_new < self._lower) or _count(q_new > self._upper):
                q_new = self._bounded_step(q, q_new, dq, J, e, rule, k, max_step)
            q = q_new
            e, J, cost, met = evaluate(q)
            best = min(best, cost)
            history.append(best)
            if not met and it >= window and best > ratio * history[it - window]:
                return _Outcome(q, False, it, False, cost)
        return _Outcome(q, met, max_iterations, False, cost)

    def _ascend(
        self,
        evaluate: Callable,
        outcome: _Outcome,
        gradient: Callable[[np.ndarray], np.ndarray],
        gain: float,
        tol: float,
        mu: float,
        max_iterations: int,
        deadline: float | None,
        held_v: np.ndarray,
    ) -> tuple[_Outcome, int]:
        """Climb p along the self-motion manifold from a solution (Eqs. 3.23–3.24).

        Each round takes the internal motion Δθ = (I − J#J) K ∂p/∂θ (the Cartesian command of
        Eq. 3.23 is zero: the goal is met) and re-converges onto the goal with the
        Levenberg–Marquardt iteration, which corrects the drift of the finite step.
        """
        q, iterations = outcome.q, 0
        while iterations < max_iterations:
            J = evaluate(q)[1]
            g = np.asarray(gradient(q), dtype=float).reshape(-1)
            if g.shape != (self._nv,) or not np.all(np.isfinite(g)):
                raise NumericIKError(
                    f"nullspace_gradient must return {self._nv} finite numbers (one per "
                    f"degree of freedom), got {g.size}"
                )
            if held_v.size:
                g[held_v] = 0.0
            projected = g - np.linalg.pinv(J, rcond=_PINV_RCOND) @ (J @ g)
            if np.linalg.norm(projected) <= tol:
                break
            moved = self._into_limits(self._integrate(q, gain * projected))
            back = self._descend_dls(
                evaluate, moved, mu, max(1, max_iterations - iterations), deadline, max_iterations
            )
            iterations += back.iterations + 1
            if not back.converged:
                break  # the step left the goal for good (a limit): keep the last solution
            q = back.q
            if back.timed_out:
                break
        return _Outcome(q, True, outcome.iterations, outcome.timed_out, 0.0), iterations

    # -- limits ---------------------------------------------------------------------------------
    def _integrate(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        return q + dq if self._vector_space else pin.integrate(self._model, q, dq)

    def _into_limits(self, q: np.ndarray) -> np.ndarray:
        """Wrap revolute angles by 2π where that brings them in, then clip into the limits."""
        lo, hi = self._lower, self._upper
        outside = (q < lo) | (q > hi)
        if not _count(outside):
            return q
        if self._any_wrappable:
            wrap = outside & self._wrappable
            if _count(wrap):
                # Only at the wrappable entries: elsewhere a limit may be ±inf (q − lo = inf).
                # q is one configuration or a batch of them (rows).
                low = np.broadcast_to(lo, q.shape)[wrap]
                wrapped = low + np.mod(q[wrap] - low, _TWO_PI)
                q = q.copy()
                q[wrap] = np.where(wrapped <= np.broadcast_to(hi, q.shape)[wrap], wrapped, q[wrap])
        return np.minimum(np.maximum(q, lo), hi)

    def _bounded_step(
        self,
        q: np.ndarray,
        q_new: np.ndarray,
        dq: np.ndarray,
        J: np.ndarray,
        e: np.ndarray,
        rule: Callable[[np.ndarray, np.ndarray, float], np.ndarray],
        weight: float,
        max_step: float | None = None,
    ) -> np.ndarray:
        """``q_new`` brought into the limits, with an active set for joints held on a limit.

        Clipping alone would waste the step: the blocked joints' share of the motion is lost
        and the other joints do not make up for it. Removing their columns from J and solving
        again lets the free joints do the whole step (projected Gauss–Newton).
        """
        iv = self._iv
        qb = q[self._iq]
        at_low, at_high = qb <= self._lower_hard, qb >= self._upper_hard
        if _count(at_low) or _count(at_high):
            blocked = np.zeros(self._nv, dtype=bool)
            for _ in range(_ACTIVE_SET_PASSES):
                dv = dq[iv]
                out = (at_low & (dv < 0.0)) | (at_high & (dv > 0.0))
                if not _count(out):
                    break
                blocked[iv[out]] = True
                dq = rule(J * ~blocked, e, weight)  # zero columns: a zero step for those
                if max_step is not None:
                    largest = float(np.max(np.abs(dq)))
                    if largest > max_step:
                        dq *= max_step / largest
                q_new = self._integrate(q, dq)
        return self._into_limits(q_new)

    def _fk_errors(self, q: np.ndarray, M_target: pin.SE3, pose: bool) -> tuple[float, float]:
        """Position [m] and orientation [rad] errors of ``q``, by a fresh forward kinematics."""
        model, data = self._model, self._data
        pin.forwardKinematics(model, data, q)
        iMd = pin.updateFramePlacement(model, data, self._fid).actInv(M_target)
        d = iMd.translation  # T⁻¹T_target: ‖translation‖ = ‖p_target − p‖
        position_error = math.sqrt(d.dot(d))
        if not pose:
            return position_error, 0.0
        w = pin.log3(iMd.rotation)  # ‖log3(Rᵀ R_target)‖: the rotation angle
        angle = math.sqrt(w.dot(w))
        return position_error, angle


# Solvers precompute per (robot, frame): keep one per pair while the robot lives.
_SOLVERS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def numeric_solver(robot: Robot, frame: str | None = None) -> NumericSolver:
    """The cached :class:`NumericSolver` of ``robot``'s ``frame`` (built on first use).

    The cache lives as long as ``robot``; keep the robot while using the solver.
    """
    frame = frame or robot.default_frame
    per_robot = _SOLVERS.get(robot)
    if per_robot is None:
        per_robot = _SOLVERS.setdefault(robot, {})
    solver = per_robot.get(frame)
    if solver is None:
        # The solver refers to its robot through a weak proxy: a strong reference from a
        # value of the weak-keyed cache to its key would keep every robot alive for ever.
        solver = per_robot[frame] = NumericSolver(weakref.proxy(robot), frame)
    return solver


def solve_numeric(
    robot: Robot,
    target: Target,
    frame: str | None = None,
    *,
    method: str = "dls",
    q0: np.ndarray | None = None,
    max_iterations: int = 100,
    tol_position: float = 1e-9,
    tol_orientation: float = 1e-9,
    damping: float | None = None,
    max_step: float = 0.5,
    restarts: int = 20,
    time_budget: float | None = 1.0,
    seed: int | np.random.Generator | None = None,
    nullspace_gradient: Callable[[np.ndarray], np.ndarray] | None = None,
    nullspace_gain: float = 0.5,
    nullspace_tol: float = 1e-6,
    n_solutions: int = 1,
    distinct_tol: float = 1e-3,
    locked_joints: Sequence[str] = (),
) -> IKResult:
    """Solve the IK of ``frame`` for ``target`` numerically, within the joint limits.

    Args:
        robot: the model (any URDF).
        target: world-frame goal. ``target.rotation`` (or, for planar robots, ``target.phi``,
            meaning Rz(φ)) makes it a pose goal; otherwise only the position [m] is matched.
        frame: the frame to place (the robot's default frame if ``None``).
        method: step rule, ``"dls"`` (adaptive damped least squares), ``"pinv"`` (J#) or
            ``"sr"`` (SR-inverse, Eq. 3.26).
        q0: initial guess (``nq``), the first start; without it the search starts from the
            seed configurations nearest to the goal.
        max_iterations: iterations per attempt (each restart gets as many).
        tol_position: success tolerance on the position error [m].
        tol_orientation: success tolerance on the orientation error [rad] (pose goals).
        damping: ``"sr"``: the fixed weight k ≥ 0 of Eq. 3.26 (default 1e-3); ``"dls"``: the
            initial scale μ > 0 of λ = μ‖e‖² (default 0.03); unused by ``"pinv"``.
        max_step: largest joint step [rad or m, ∞-norm] of the ``"pinv"`` and ``"sr"`` rules,
            which accept every step (``"dls"`` rejects the steps that do not help, and caps
            its own at 1 rad).
        restarts: how many times to start again (from the seeds nearest to the goal, the
            middle of the joint ranges, then random configurations within the limits).
        time_budget: wall-clock limit [s] over all attempts, or ``None`` for none (then the
            result depends only on the arguments and ``seed``).
        seed: seed or generator of the random restart configurations.
        nullspace_gradient: ∂p/∂θ (``nv``) of a secondary objective p(q) to MAXIMISE over the
            solutions, e.g. ``lambda q: manipulability_gradient(robot, q)``.
        nullspace_gain: the gain K of Eq. 3.24 [rad per unit of ∂p/∂θ].
        nullspace_tol: stop the secondary ascent when ‖(I − J#J) ∂p/∂θ‖ is below this.
        n_solutions: how many distinct solutions to look for; restarts go on after the first
            until this many are found (or ``restarts``/``time_budget`` run out).
        distinct_tol: two solutions are distinct when some joint differs by more than this
            [rad or m].
        locked_joints: names of 1-DOF joints held at their value in ``q0`` (at the middle of
            their range without ``q0``); the other joints solve the goal (the seed library
            is not used then: its poses assume the held joints free).

    Returns:
        An :class:`~kinframe.ik.base.IKResult`. On success, ``solutions`` holds up to
        ``n_solutions`` pairwise distinct configurations in the order found (the first is the
        one a single-solution call returns), each converged within both tolerances and
        within the joint limits, the errors checked by a fresh forward kinematics;
        ``position_error``/``orientation_error`` are those of the first. Otherwise no
        solution and a reason: ``"out of reach"`` when the target is farther from the first
        joint than the chain can extend, else ``"did not converge: …"`` with the best errors
        met. ``iterations`` counts every iteration of every attempt; ``details`` holds
        ``restarts`` (restarts used), ``stop`` (why the search ended: ``"converged"``,
        ``"restart limit"``, ``"time budget"`` or ``"out of reach"``), with
        ``n_solutions > 1`` also ``requested`` and ``solution_errors`` (position [m],
        orientation [rad] of each solution), and on failure ``best_configuration``.

    Raises:
        NumericIKError: an invalid method, tolerance, damping, count, gain or joint name.

    Note:
        The solver of each (robot, frame) is built once and cached (:func:`numeric_solver`);
        it owns a Pinocchio data, so, like the :class:`~kinframe.Robot` itself, one robot
        should not be solved from two threads at once (give each thread ``robot.copy()``).
    """
    return numeric_solver(robot, frame).solve(
        target,
        q0,
        method=method,
        max_iterations=max_iterations,
        tol_position=tol_position,
        tol_orientation=tol_orientation,
        damping=damping,
        max_step=max_step,
        restarts=restarts,
        time_budget=time_budget,
        seed=seed,
        nullspace_gradient=nullspace_gradient,
        nullspace_gain=nullspace_gain,
        nullspace_tol=nullspace_tol,
        n_solutions=n_solutions,
        distinct_tol=distinct_tol,
        locked_joints=locked_joints,
    )


def solve_numeric_batch(
    robot: Robot,
    targets: Sequence[Target],
    frame: str | None = None,
    *,
    q0s: Sequence[np.ndarray] | np.ndarray | None = None,
    max_iterations: int = 100,
    tol_position: float = 1e-9,
    tol_orientation: float = 1e-9,
    damping: float | None = None,
    restarts: int = 20,
    seed: int | np.random.SeedSequence | None = None,
) -> list[IKResult]:
    """Solve many goals of one frame at once: :func:`solve_numeric`'s ``"dls"``, vectorised.

    Every goal runs the same Levenberg–Marquardt iteration, restarts and stall rules as
    :func:`solve_numeric` with ``method="dls"``, in lockstep: the linear algebra of one
    iteration (the m×m systems (J Jᵀ + λI) y = e, the steps, the limits) is done for all
    unfinished goals by stacked NumPy calls, so only the forward kinematics and Jacobians
    (Pinocchio) stay per goal. It pays off for throughput (offline sweeps, datasets: about
    1.5–2× the goals per second of one :func:`solve_numeric` call after another on UR5 and
    Panda), not for the latency of one call. The last few goals of a batch (the hard ones,
    still restarting) finish in the scalar loop, where the stacked calls would cost more than
    they share. Chains with joints other than 1-DOF revolute or prismatic ones are solved one
    by one.

    Args:
        robot: the model.
        targets: world-frame goals, all with an orientation or all position-only.
        frame: the frame to place (the robot's default frame if ``None``).
        q0s: one initial guess per goal, or ``None`` for the middle of the joint ranges.
        max_iterations, tol_position, tol_orientation, damping, restarts: as for
            :func:`solve_numeric`.
        seed: seed (or :class:`numpy.random.SeedSequence`) of the restarts; goal k draws
            its restarts from the k-th child of ``SeedSequence(seed)``. The same batch with
            the same seed gives the same answers; a goal's answer may differ from a
            :func:`solve_numeric` call's (another random stream, other rounding), not its
            quality.

    Returns:
        One :class:`~kinframe.ik.base.IKResult` per goal, as :func:`solve_numeric` would
        report it (no time budget: the search depends only on the arguments).

    Raises:
        NumericIKError: invalid options, a number of guesses that does not match the
            goals, or pose and position-only goals mixed.
    """
    return numeric_solver(robot, frame).solve_batch(
        targets,
        q0s,
        max_iterations=max_iterations,
        tol_position=tol_position,
        tol_orientation=tol_orientation,
        damping=damping,
        restarts=restarts,
        seed=seed,
    )


def _patience(attempt: int, warm: bool) -> int:
    """Stall window of an attempt: short at first, doubled every few attempts.

    The first attempt, from the caller's guess, must halve ‖e‖² within _FIRST_WINDOW
    iterations: a warm start near a solution converges quadratically and passes easily, while
    a guess in another basin is dropped at once for the seed nearest to the goal, from where
    about four descents in five converge on a Panda (in 6 iterations, median) against one in
    two from a random guess. Most descents that converge do so
    fast, so later attempts are cut short too; a target whose descents are slow (near a
    singularity, sliding along a limit) still gets attempts long enough for it.
    """
    if attempt == 0 and warm:
        return _FIRST_WINDOW
    return _STALL_WINDOW << min(attempt // _PATIENCE_EVERY, 8)


def _distinct(q: np.ndarray, solutions: list[np.ndarray], tol: float) -> bool:
    """True when ``q`` differs from every kept solution by more than ``tol`` in some joint."""
    return all(float(np.max(np.abs(q - s))) > tol for s in solutions)


def _damped(J: np.ndarray, e: np.ndarray, lam: float) -> np.ndarray:
    """Δθ = (JᵀJ + λI)⁻¹Jᵀe = Jᵀ(JJᵀ + λI)⁻¹e, solving the smaller of the two systems."""
    rows, cols = J.shape
    if rows <= cols:
        A = J.dot(J.T)
        A.flat[:: rows + 1] += lam
        llt = _LLT(A)
        if llt.info() == _LLT_OK:
            return llt.solve(e).dot(J)
        return _damped_svd(J, e, lam)
    return np.linalg.solve(J.T @ J + lam * np.eye(cols), J.T @ e)


def _pinv_step(J: np.ndarray, e: np.ndarray, _k: float = 0.0) -> np.ndarray:
    """Δθ = J# e, the pseudoinverse step (section 3.7.1)."""
    return np.linalg.pinv(J, rcond=_PINV_RCOND) @ e


def _damped_svd(J: np.ndarray, e: np.ndarray, lam: float) -> np.ndarray:
    """The damped step from the SVD, σ/(σ² + λ) per direction: safe for any J and λ ≥ 0."""
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    return Vt.T @ ((s / (s * s + lam)) * (U.T @ e))


def _target_rotation(target: Target) -> np.ndarray | None:
    if target.pitch is not None or target.roll is not None:
        raise NumericIKError(
            "the numeric solver takes orientation as target.rotation (or target.phi for planar "
            "robots); pitch/roll goals are for the Rhino XR's analytic solver"
        )
    if target.rotation is not None:
        if target.phi is not None and not np.allclose(
            target.rotation, pin.utils.rotate("z", target.phi), atol=1e-9
        ):
            raise NumericIKError("target.rotation and target.phi disagree; give only one")
        return target.rotation
    if target.phi is not None:
        return pin.utils.rotate("z", target.phi)
    return None


def _validate(method, max_iterations, tol_position, tol_orientation, damping, max_step, restarts):
    if method not in METHODS:
        raise NumericIKError(f"unknown IK method {method!r}; use one of {', '.join(METHODS)}")
    if not isinstance(max_iterations, int) or max_iterations < 1:
        raise NumericIKError(f"max_iterations must be a positive integer, got {max_iterations!r}")
    if not isinstance(restarts, int) or restarts < 0:
        raise NumericIKError(f"restarts must be an integer ≥ 0, got {restarts!r}")
    if not tol_position > 0 or not tol_orientation > 0:
        raise NumericIKError(
            f"tolerances must be positive, got tol_position={tol_position} m, "
            f"tol_orientation={tol_orientation} rad"
        )
    if damping is not None:
        low_ok = damping > 0 if method == "dls" else damping >= 0
        if not (low_ok and math.isfinite(damping)):
            need = "> 0" if method == "dls" else "≥ 0"
            raise NumericIKError(
                f"damping for method {method!r} must be finite and {need}, got {damping}"
            )
    if not max_step > 0:
        raise NumericIKError(f"max_step must be a positive step [rad or m], got {max_step}")


def _revolute_mask(model: pin.Model) -> np.ndarray:
    """True at the ``q`` entries of bounded 1-DOF revolute joints (angles that wrap by 2π)."""
    mask = np.zeros(model.nq, dtype=bool)
    for joint in list(model.joints)[1:]:
        name = joint.shortname()
        if joint.nq == 1 and (
            name.startswith("JointModelR") and not name.startswith("JointModelRU")
        ):
            mask[joint.idx_q] = True
    return mask


def _manifold_mask(model: pin.Model) -> np.ndarray:
    """True at the ``q`` entries that are not coordinates: unit pairs and quaternions.

    A continuous joint's (cos θ, sin θ), a planar joint's last two entries, the quaternion of a
    floating base or of a spherical joint. Their position limits bound the entries, not an
    angle, so they must be neither clipped nor sampled one by one.
    """
    mask = np.zeros(model.nq, dtype=bool)
    for joint in list(model.joints)[1:]:
        name, i, nq = joint.shortname(), joint.idx_q, joint.nq
        if nq == joint.nv:
            continue
        if name.startswith(("JointModelRU", "JointModelRevoluteUnbounded")):
            mask[i : i + nq] = True
        elif name == "JointModelFreeFlyer":
            mask[i + 3 : i + nq] = True
        elif name == "JointModelPlanar":
            mask[i + 2 : i + nq] = True
        else:  # spherical, and any other joint whose q is not its coordinates
            mask[i : i + nq] = True
    return mask


def _bounded_mask(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """True where both limits are finite and less than _UNBOUNDED_SPAN apart (a real range).

    Tested as upper < lower + span, never upper − lower: URDF's "unbounded" limits are
    ±1.8e308, whose difference overflows.
    """
    return np.isfinite(lower) & np.isfinite(upper) & (upper < lower + _UNBOUNDED_SPAN)


def _is_vector_space(model: pin.Model) -> bool:
    """True when every joint is a 1-DOF revolute or prismatic one (q + Δq integrates)."""
    for joint in list(model.joints)[1:]:
        if joint.nq == 0 and joint.nv == 0:
            continue  # a mimic joint: it has no entries of its own, its leader's q moves it
        name = joint.shortname()
        one_dof = joint.nq == 1 and joint.nv == 1
        if not one_dof or not name.startswith(("JointModelR", "JointModelP")):
            return False
        if name.startswith(("JointModelRU", "JointModelPlanar")):
            return False
    return True


def _hard_bounds(model: pin.Model, revolute: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``q`` and ``v`` indices of the 1-DOF joints whose limits are hard walls.

    A revolute joint whose range spans a full turn is not walled in: wrapping by 2π takes it
    past its limit (see :meth:`NumericSolver._into_limits`).
    """
    iq, iv = [], []
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    for joint in list(model.joints)[1:]:
        if joint.nq != 1 or joint.nv != 1:
            continue
        i = joint.idx_q
        if not (math.isfinite(lo[i]) and math.isfinite(hi[i])):
            continue
        if revolute[i] and hi[i] - lo[i] >= _TWO_PI:
            continue
        iq.append(i)
        iv.append(joint.idx_v)
    return np.array(iq, dtype=int), np.array(iv, dtype=int)


_PRISMATIC = ("JointModelP",)


def _reach_bound(model: pin.Model, fid: int) -> tuple[np.ndarray, float] | None:
    """Centre (first joint origin, world) and radius [m] of a ball that contains ``fid``.

    By the triangle inequality along the chain: a revolute joint keeps the distance from its
    origin to the next joint origin constant, a prismatic one adds at most its stroke. ``None``
    when the chain has another kind of joint (free flyer, spherical, …) or no joint at all.
    """
    frame = model.frames[fid]
    chain = [j for j in model.supports[frame.parentJoint] if j != 0]
    if not chain or model.parents[chain[0]] != 0:
        return None
    radius = float(np.linalg.norm(frame.placement.translation))
    for k, jid in enumerate(chain):
        joint = model.joints[jid]
        name = joint.shortname()
        if k > 0:
            radius += float(np.linalg.norm(model.jointPlacements[jid].translation))
        if name.startswith(_PRISMATIC) and joint.nq == 1:
            lo = model.lowerPositionLimit[joint.idx_q]
            hi = model.upperPositionLimit[joint.idx_q]
            stroke = max(abs(lo), abs(hi))
            if not math.isfinite(stroke):
                return None
            radius += stroke
        elif not name.startswith("JointModelR"):
            return None
    return model.jointPlacements[chain[0]].translation.copy(), radius
