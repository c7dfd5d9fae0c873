"""The numeric solver of one frame of one robot, its cache, and :func:`solve_numeric`."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from kinframe.ik.base import IKResult, Target
from kinframe.ik.numeric.descent import Problem
from kinframe.ik.numeric.limits import Limits
from kinframe.ik.numeric.options import (
    DEFAULT_OPTIONS,
    NumericIKError,
    NumericOptions,
    numeric_options,
)
from kinframe.ik.numeric.results import no_joints, out_of_reach, search_result
from kinframe.ik.numeric.search import Search
from kinframe.ik.numeric.starts import Held, Seeding, Starts
from kinframe.ik.numeric.steps import Cholesky
from kinframe.ik.numeric.task import FrameKinematics, goal_of
from kinframe.robot import Robot

__all__ = ["NumericSolver", "numeric_solver", "solve_numeric"]

# The key of a robot's numeric solvers in its solver_cache: ("numeric", frame).
_CACHE_KIND = "numeric"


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
        self.chain = robot.chain(frame)
        self.frame = self.chain.frame
        self.kinematics = FrameKinematics(robot.model, self.chain.frame_id)
        self.limits = Limits(robot)
        self.seeding = Seeding(robot, self.limits, self.kinematics)
        self.cholesky = Cholesky()
        self._nv = robot.model.nv
        joints = robot.joint_space.joints
        self._one_dof = {j.name: (j.idx_q, j.idx_v) for j in joints if j.nq == 1 and j.nv == 1}
        # Joints that cannot move the frame (a gripper, another arm, a mobile base's wheels)
        # are held at q0, so that a solution changes nothing the goal does not ask for (and a
        # restart does not turn them to random values). A mimic joint on the chain moves the
        # frame through its leader, wherever the leader sits in the tree.
        moving = {*self.chain.joint_ids, *(j.index for j in self.chain.independent)}
        off = [j for j in joints if j.index not in moving]
        self._off_chain = Held(
            np.array([i for j in off for i in range(j.idx_q, j.idx_q + j.nq)], dtype=int),
            np.array([j.idx_v for j in off if j.name in self._one_dof], dtype=int),
            False,
        )

    # -- public ---------------------------------------------------------------------------------
    def solve(
        self,
        target: Target,
        q0: np.ndarray | None = None,
        options: NumericOptions | None = None,
        **overrides: Any,
    ) -> IKResult:
        """Solve the IK of the solver's frame for ``target``; see :func:`solve_numeric`."""
        options = numeric_options(options, overrides)
        goal = goal_of(target, options)
        if self._nv == 0:
            return no_joints(self.kinematics, goal, options.method)
        held = self.held(options.locked_joints)
        refused = out_of_reach(self.chain, target.position, options.tol_position, options.method)
        if refused is not None:
            return refused
        starts = Starts(self.seeding, q0, goal, options.seed, held)
        budget = options.time_budget
        problem = Problem(
            self.kinematics.evaluator(goal, held.v),
            self.limits,
            self.cholesky,
            held.v,
            None if budget is None else time.perf_counter() + budget,
        )
        end = Search(problem, self.kinematics, goal, starts, options).run()
        return search_result(end, self.kinematics, goal, options.method, options.n_solutions)

    def solve_batch(
        self,
        targets: Sequence[Target],
        q0s: Sequence[np.ndarray] | np.ndarray | None = None,
        options: NumericOptions | None = None,
        **overrides: Any,
    ) -> list[IKResult]:
        """Solve many goals at once with the ``"dls"`` rule; see :func:`solve_numeric_batch`."""
        from kinframe.ik.numeric.batch import solve_batch  # batch builds on this module

        return solve_batch(self, targets, q0s, numeric_options(options, overrides))

    def task_jacobian(self, q: np.ndarray, target: Target) -> np.ndarray:
        """The Jacobian of the goal's error at ``q``: rows the goal constrains, ``nv`` columns.

        6 rows (frame axes, linear then angular) for a pose goal, 3 (world axes) for a
        position-only goal; at a solution its null space is the tangent of the self-motion.
        """
        pose = goal_of(target, DEFAULT_OPTIONS).pose
        return self.kinematics.jacobian(self.robot.check_q(q), pose)

    def joint_index(self, joint: str) -> tuple[int, int]:
        """Indices in ``q`` and in the velocity of the 1-DOF ``joint``.

        Raises:
            NumericIKError: ``joint`` is not a 1-DOF joint of the model (the message lists them).
        """
        try:
            return self._one_dof[joint]
        except KeyError:
            names = ", ".join(self._one_dof) or "none"
            raise NumericIKError(
                f"{joint!r} is not a 1-DOF joint of {self.robot.name}; joints: {names}"
            ) from None

    def held(self, locked_joints: Sequence[str] = ()) -> Held:
        """The joints a solve holds: ``locked_joints`` (1-DOF joint names) and the joints off
        the frame's chain.

        Raises:
            NumericIKError: a name that is not a 1-DOF joint of the model.
        """
        if not locked_joints:
            return self._off_chain
        pairs = [self.joint_index(name) for name in locked_joints]
        q = np.array([p[0] for p in pairs], dtype=int)
        v = np.array([p[1] for p in pairs], dtype=int)
        off = self._off_chain
        return Held(np.concatenate((q, off.q)), np.concatenate((v, off.v)), True)


def numeric_solver(robot: Robot, frame: str | None = None) -> NumericSolver:
    """The cached :class:`NumericSolver` of ``robot``'s ``frame`` (built on first use).

    The solver lives in ``robot.solver_cache``, as long as the robot.

    Raises:
        FrameNotFoundError: ``frame`` is not a frame of the model.
    """
    key = (_CACHE_KIND, frame or robot.default_frame)
    solver = robot.solver_cache.get(key)
    if not isinstance(solver, NumericSolver):
        solver = robot.solver_cache[key] = NumericSolver(robot, frame)
    return solver


def solve_numeric(
    robot: Robot,
    target: Target,
    frame: str | None = None,
    *,
    q0: np.ndarray | None = None,
    options: NumericOptions | None = None,
    **overrides: Any,
) -> IKResult:
    """Solve the IK of ``frame`` for ``target`` numerically, within the joint limits.

    Args:
        robot: the model (any URDF).
        target: world-frame goal: ``target.position`` [m], and ``target.rotation`` for a pose
            goal (a planar robot's φ goal is the rotation Rz(φ),
            :func:`~kinframe.ik.analytic.planar.planar_target`); otherwise only the position
            is matched.
        frame: the frame to place (the robot's default frame if ``None``).
        q0: initial guess (``nq``), the first start; without it the search starts from the
            seed configurations nearest to the goal.
        options: how to search (:class:`~kinframe.ik.numeric.NumericOptions`; the defaults
            if ``None``), checked once when built: build one and reuse it across calls.
        **overrides: any field of :class:`~kinframe.ik.numeric.NumericOptions` by name
            (``method="sr"``, ``seed=3``, ``n_solutions=4``, ``locked_joints=[...]``, …),
            applied over ``options``. The defaults are deterministic (``seed=0``, no time
            budget): the same call gives the same answer on every machine.

    Returns:
        An :class:`~kinframe.ik.base.IKResult`. On success, ``solutions`` holds up to
        ``n_solutions`` pairwise distinct configurations in the order found (the first is the
        one a single-solution call returns), each converged within both tolerances and
        within the joint limits, the errors checked by a fresh forward kinematics;
        ``position_error``/``orientation_error`` are those of the first. Otherwise no
        solution and ``reason``: :attr:`~kinframe.ik.base.IKReason.OUT_OF_REACH` when the
        target is farther from the first joint than the chain can extend, else
        :attr:`~kinframe.ik.base.IKReason.NOT_CONVERGED` with the best errors met in
        ``detail``. ``iterations`` counts every iteration of every attempt, ``restarts`` the
        restarts used, ``stop`` why the search ended (a
        :class:`~kinframe.ik.base.StopCause`), ``best`` the best configuration met (the
        first solution on success); with ``n_solutions > 1``, ``details`` holds
        ``requested`` and ``solution_errors`` (position [m], orientation [rad] of each
        solution).

    Raises:
        NumericIKError: an invalid option (method, tolerance, damping, count, gain, seed) or
            joint name, or a target with goal fields other than a position and a rotation.
        ConfigurationError: ``q0`` is not a configuration of the robot.

    Note:
        The solver of each (robot, frame) is built once and cached (:func:`numeric_solver`);
        it owns a Pinocchio data, so, like the :class:`~kinframe.Robot` itself, one robot
        should not be solved from two threads at once (give each thread ``robot.copy()``).
    """
    return numeric_solver(robot, frame).solve(target, q0, numeric_options(options, overrides))
