"""The interface every resolved-rate controller shares.

A resolved-rate controller maps a desired endpoint velocity ẋ (the rows of
:meth:`kinframe.Robot.task_jacobian`: world-aligned axes, velocity of the frame origin) and the
current configuration q to joint velocities θ̇ (section 3.6). Controllers compute only: they
never integrate, clip or send anything to hardware; :func:`kinframe.controllers.loop.track`
closes the loop in simulation.

Task coordinates x (what ``x_des`` and the recorded endpoint path contain) and the task error
x_des ⊖ x, which has the same rows as ẋ so that K·(x_des ⊖ x) is a valid velocity command, are
those of :mod:`kinframe.tasks` (re-exported here).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

from kinframe.exceptions import KinframeError
from kinframe.robot import Robot
from kinframe.tasks import resolve_task, task_coordinates, task_dimension, task_error

__all__ = [
    "Controller",
    "ControllerError",
    "SingularityError",
    "task_coordinates",
    "task_dimension",
    "task_error",
]


class ControllerError(KinframeError):
    """A controller was built or called with invalid gains, shapes or task."""


class SingularityError(KinframeError):
    """The Jacobian is (numerically) singular, so θ̇ = J⁻¹ẋ would be unbounded.

    Attributes:
        sigma_min: the smallest singular value of J (units of J).
        determinant: det J.
        threshold: the |det J| threshold that was crossed.
    """

    def __init__(self, sigma_min: float, determinant: float, threshold: float):
        self.sigma_min = float(sigma_min)
        self.determinant = float(determinant)
        self.threshold = float(threshold)
        super().__init__(
            f"the Jacobian is singular (|det J| = {abs(determinant):.3g} < {threshold:.3g}, "
            f"σmin = {sigma_min:.3g}): θ̇ = J⁻¹ẋ is unbounded here (for the 2R arm, θ2 = 0 or "
            "π); use PseudoinverseController, SRInverseController or BackProjectionController"
        )


class Controller(ABC):
    """A velocity-level resolved-rate controller: (q, ẋ) ↦ θ̇.

    Calling the controller, ``controller(robot, q, xdot, frame, task, x_des=...)``, builds the
    task Jacobian J at q, forms the command ẋ_c = ẋ + K_p (x_des ⊖ x(q)) (position feedback,
    when ``feedback_gain`` K_p > 0 and ``x_des`` is given: without it, integration errors
    accumulate along a path), and returns the joint velocity of :meth:`resolve`.

    Args:
        feedback_gain: K_p ≥ 0 [1/s]. A discrete loop with step dt needs K_p·dt < 1.
    """

    def __init__(self, feedback_gain: float = 0.0):
        self.feedback_gain = require_non_negative("feedback_gain", feedback_gain)

    def compute(  # noqa: PLR0913  Robot.task_jacobian's (robot, q, frame, task) plus ẋ and x_des
        self,
        robot: Robot,
        q: np.ndarray,
        xdot: np.ndarray,
        frame: str | None = None,
        task: str | None = None,
        *,
        x_des: np.ndarray | None = None,
    ) -> np.ndarray:
        """Joint velocities θ̇ (``nv``) [rad/s, m/s] for the task velocity ``xdot``.

        Args:
            robot: the model.
            q: current configuration (``nq``) [rad, m].
            xdot: desired task velocity (d,) in the rows of ``robot.task_jacobian`` [m/s,
                rad/s], world-aligned axes.
            frame: the controlled frame (the robot's default if ``None``).
            task: ``"full"``, ``"position"``, ``"planar"`` or ``"planar_pose"`` (the robot's
                default task if ``None``).
            x_des: the desired task point at this instant, for position feedback: task
                coordinates (d,) or a 4×4 world pose (see :func:`kinframe.tasks.task_error`).
        """
        task = resolve_task(robot, task)
        q = robot.check_q(q)
        d = task_dimension(task)
        xdot = np.asarray(xdot, dtype=float).reshape(-1)
        if xdot.shape != (d,) or not np.all(np.isfinite(xdot)):
            raise ControllerError(
                f"the {task!r} task velocity has {d} finite components, got {xdot.shape[0]}"
            )
        command = xdot
        if x_des is not None and self.feedback_gain > 0.0:
            command = xdot + self.feedback_gain * task_error(robot, q, x_des, frame, task)
        J = robot.task_jacobian(q, frame, task)
        return self.resolve(J, command, ControlState(robot, q, frame, task))

    __call__ = compute

    @abstractmethod
    def resolve(self, J: np.ndarray, xdot: np.ndarray, state: ControlState) -> np.ndarray:
        """θ̇ for the task Jacobian ``J`` (d×nv) and the velocity command ``xdot`` (d,)."""


class ControlState(NamedTuple):
    """Where a controller is asked for θ̇: what :meth:`Controller.resolve` may need besides J.

    Attributes:
        robot: the model.
        q: the configuration (``nq``) [rad, m].
        frame: the controlled frame (``None``: the robot's default).
        task: the task space of J (``"full"``, ``"position"``, ``"planar"``, ``"planar_pose"``).
    """

    robot: Robot
    q: np.ndarray
    frame: str | None
    task: str


def require_non_negative(name: str, value: float) -> float:
    value = float(value)
    if not (value >= 0.0 and math.isfinite(value)):
        raise ControllerError(f"{name} must be a finite number ≥ 0, got {value}")
    return value


def require_positive(name: str, value: float) -> float:
    value = float(value)
    if not (value > 0.0 and math.isfinite(value)):
        raise ControllerError(f"{name} must be a finite number > 0, got {value}")
    return value
