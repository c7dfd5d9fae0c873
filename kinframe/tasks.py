"""Task spaces: their names, rows, coordinates, and the error from a configuration to a goal.

A *task* picks the rows of a frame's velocity that a controller, a Gauss–Newton projection or
a null-space ascent works in. The rows are those of :meth:`kinframe.Robot.task_jacobian`, i.e.
:data:`kinframe.robot.TASKS` applied to the world-aligned (``LOCAL_WORLD_ALIGNED``) 6×nv
Jacobian: rows 0–2 the linear velocity of the frame origin, rows 3–5 the angular velocity,
both along the world axes. Per task:

================  ======================  ============================================  =========
task              rows of J               task coordinates x                            dimension
================  ======================  ============================================  =========
``"full"``        (ẋ, ẏ, ż, ωx, ωy, ωz)   (p, r): origin p [m], r = log3(R) [rad]       6
``"position"``    (ẋ, ẏ, ż)               the origin p = (x, y, z) [m]                  3
``"planar"``      (ẋ, ẏ)                  (x, y) [m] — the chapter's 2×n J (Eq. 3.21)   2
``"planar_pose"`` (ẋ, ẏ, φ̇ = ωz)          (x, y, φ), φ = atan2(R₁₀, R₀₀) [rad]          3
================  ======================  ============================================  =========

(homework 6 is the 3×n ``"planar_pose"`` Jacobian; φ̇ = ωz holds for a planar robot, whose
rotations are all about z). Everything is in the world frame.

:func:`task_error` is the one task error of kinframe: the goal ⊖ x(q) in the rows of J, so that
a Gauss–Newton step is Δq = J⁺e and a resolved-rate command is ẋ + K_p e (section 3.6): position
differences for the position rows, the wrapped angle difference for φ, and log3(R_goal Rᵀ) —
the world-frame rotation vector that turns R into R_goal — for the full task. A goal is either
task coordinates (d,) or a 4×4 world pose ``T_world_frame``, for any task.

:class:`HeldTask` is a frame held on such a goal (pink/mink style: the goal, the task rows and
the joints allowed to move) with its error, its Jacobian and the Gauss–Newton projection onto
the goal that :mod:`kinframe.redundancy` traces and climbs self-motions with.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from kinframe._accel import finite_vector
from kinframe.ascent import RCOND
from kinframe.exceptions import KinframeError
from kinframe.robot import TASKS, Robot

__all__ = [
    "TASKS",
    "HeldTask",
    "TaskError",
    "pose_coordinates",
    "resolve_task",
    "task_coordinates",
    "task_dimension",
    "task_error",
]


class TaskError(KinframeError):
    """A task name or a task goal is invalid."""


def resolve_task(robot: Robot, task: str | None) -> str:
    """``task`` validated, or the robot's default (``"planar"`` for planar robots, else full)."""
    if task is None:
        return robot.default_task()
    if task not in TASKS:
        raise TaskError(f"unknown task {task!r}; use one of {', '.join(TASKS)}")
    return task


def task_dimension(task: str) -> int:
    """Number of task rows (2, 3 or 6) of a task name."""
    try:
        return len(TASKS[task])
    except KeyError:
        raise TaskError(f"unknown task {task!r}; use one of {', '.join(TASKS)}") from None


def pose_coordinates(T: np.ndarray, task: str) -> np.ndarray:
    """The task coordinates (see the module table) of a 4×4 world pose ``T``."""
    p = T[:3, 3]
    if task == "position":
        return p.copy()
    if task == "planar":
        return p[:2].copy()
    if task == "planar_pose":
        return np.array([p[0], p[1], math.atan2(T[1, 0], T[0, 0])])
    return np.concatenate([p, pin.log3(T[:3, :3])])


def task_coordinates(
    robot: Robot, q: np.ndarray, frame: str | None = None, task: str | None = None
) -> np.ndarray:
    """The task coordinates x(q) of ``frame`` (the robot's default frame and task if ``None``)."""
    return pose_coordinates(robot.fk(q, frame), resolve_task(robot, task))


def task_error(
    robot: Robot,
    q: np.ndarray,
    goal: np.ndarray,
    frame: str | None = None,
    task: str | None = None,
) -> np.ndarray:
    """goal ⊖ x(q): the task error of ``frame`` at ``q``, in the rows of the task Jacobian.

    Rows (see the module docstring): p_goal − p [m] on the task's position rows; for
    ``"planar_pose"`` the difference of the angles φ wrapped into [−π, π] [rad]; for
    ``"full"`` the world rotation vector log3(R_goal Rᵀ) [rad]. So Δq = J⁺e is a Gauss–Newton
    step and K_p·e a velocity command (section 3.6).

    Args:
        robot: the model.
        q: the configuration (``nq``) [rad, m].
        goal: the goal as task coordinates (d,) of ``task`` — for ``"full"`` (p, log3(R)) —
            or as a 4×4 world pose ``T_world_frame`` (any task: its rows are read from it).
        frame: the frame (the robot's default if ``None``).
        task: ``"full"``, ``"position"``, ``"planar"`` or ``"planar_pose"`` (the robot's
            default task if ``None``).

    Raises:
        TaskError: an unknown task, or a goal that is neither d finite coordinates nor a
            finite 4×4 pose.
    """
    task = resolve_task(robot, task)
    return _error(robot.fk(q, frame), _checked_goal(goal, task), task)


def _error(T: np.ndarray, goal: np.ndarray, task: str) -> np.ndarray:
    """goal ⊖ x for the pose ``T`` and a goal already checked by :func:`_checked_goal`."""
    pose = goal.ndim == 2
    if task == "full":
        p_goal, R_goal = (goal[:3, 3], goal[:3, :3]) if pose else (goal[:3], pin.exp3(goal[3:]))
        return np.concatenate([p_goal - T[:3, 3], pin.log3(R_goal @ T[:3, :3].T)])
    n = 3 if task == "position" else 2  # the position rows: x, y (, z)
    error = (goal[:n, 3] if pose else goal[:n]) - T[:n, 3]
    if task != "planar_pose":
        return error
    phi_goal = math.atan2(goal[1, 0], goal[0, 0]) if pose else goal[2]
    phi = math.remainder(phi_goal - math.atan2(T[1, 0], T[0, 0]), math.tau)
    return np.array([error[0], error[1], phi])


def _checked_goal(goal: np.ndarray, task: str) -> np.ndarray:
    """``goal`` as a finite 4×4 pose or as the task's d finite coordinates (a flat array)."""
    arr = np.asarray(goal, dtype=float)
    if arr.shape == (4, 4):
        if not _finite(arr.reshape(-1)):
            raise TaskError(f"a {task!r} goal pose must be a finite 4×4 matrix")
        return arr
    d = task_dimension(task)
    arr = arr.reshape(-1)
    if arr.shape != (d,) or not _finite(arr):
        raise TaskError(
            f"a {task!r} goal is {d} finite coordinates or a 4×4 world pose T_world_frame, got "
            f"{arr.shape[0]} values"
        )
    return arr


def _finite(v: np.ndarray) -> bool:
    # finite_vector is the compiled hot-path check; it says False for any array it does not
    # take (a strided view), which the full NumPy check then decides.
    return finite_vector(v) or bool(np.isfinite(v).all())


@dataclass(frozen=True)
class HeldTask:
    """A frame held on a goal on the rows of a task, and the joints allowed to move for it.

    Attributes:
        robot: the model.
        goal: the goal (see :func:`task_error`): a 4×4 world pose ``T_world_frame`` or task
            coordinates (d,); validated and copied.
        frame: the frame (the robot's default if ``None``).
        task: the task rows held (validated).
        joints: velocity indices (Jacobian columns) of the joints allowed to move (all if
            ``None``); :attr:`columns` holds them validated.
    """

    robot: Robot
    goal: np.ndarray
    frame: str | None = None
    task: str = "full"
    joints: Sequence[int] | np.ndarray | None = None
    columns: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "task", resolve_task(self.robot, self.task))
        object.__setattr__(self, "goal", np.array(_checked_goal(self.goal, self.task)))
        object.__setattr__(self, "columns", _columns(self.robot, self.joints))

    def error(self, q: np.ndarray) -> np.ndarray:
        """The task error goal ⊖ x(q) (:func:`task_error`; the goal was checked once)."""
        return _error(self.robot.fk(q, self.frame), self.goal, self.task)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """The task Jacobian at ``q``, all columns (d×nv)."""
        return self.robot.task_jacobian(q, self.frame, self.task)

    def move(self, q: np.ndarray, dq_columns: np.ndarray) -> np.ndarray:
        """q ⊕ Δq for a step ``dq_columns`` of the :attr:`columns` (the others stay)."""
        dq = np.zeros(self.robot.nv)
        dq[self.columns] = dq_columns
        return pin.integrate(self.robot.model, q, dq)

    def project(
        self, q: np.ndarray, tol: float = 1e-12, max_iterations: int = 30
    ) -> tuple[np.ndarray, float]:
        """Gauss–Newton projection of ``q`` onto the configurations that meet the goal.

        Iterates Δq = J⁺ e (minimum-norm steps, so the correction is orthogonal to the null
        space) until ‖e‖∞ ≤ ``tol`` [m, rad]; converges quadratically near a regular solution.

        Returns:
            ``(q, error)``: the corrected configuration and its final ‖e‖∞ (> ``tol`` when the
            iteration did not converge, e.g. for an unreachable goal).
        """
        q = self.robot.check_q(q)
        e = self.error(q)
        err = float(np.max(np.abs(e)))
        for _ in range(max_iterations):
            if err <= tol:
                break
            J = self.jacobian(q)[:, self.columns]
            q = self.move(q, np.linalg.lstsq(J, e, rcond=RCOND)[0])
            e = self.error(q)
            err = float(np.max(np.abs(e)))
        return q, err


def _columns(robot: Robot, joints: Sequence[int] | np.ndarray | None) -> np.ndarray:
    if joints is None:
        return np.arange(robot.nv)
    cols = np.asarray(joints, dtype=int).reshape(-1)
    if cols.size == 0 or cols.min() < 0 or cols.max() >= robot.nv:
        raise TaskError(
            f"{robot.name}: joint columns must be indices in [0, {robot.nv}), got {cols.tolist()}"
        )
    return cols
