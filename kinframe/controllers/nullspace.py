"""The prioritised controller of section 3.7.1: a task first, a posture objective second.

θ̇ = J#ẋ + (I − J#J) κ,  κ = K ∂p/∂θ   (Eqs. 3.23, 3.24)

The first term tracks the Cartesian command with the least joint speed; the second is an
internal motion — it lies in the null space of J, so it leaves the endpoint velocity unchanged
— that climbs the gradient of a scalar performance index p(θ). Objectives:

* :class:`Manipulability`: p = √det(J Jᵀ) (section 3.6.3), analytic gradient from Pinocchio's
  kinematic Hessians (:func:`kinframe.metrics.manipulability_gradient`);
* :class:`JointLimitDistance`: Liégeois' index of distance to the joint limits;
* :class:`CustomObjective`: any p(q), with its gradient or central finite differences.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from kinframe.controllers.base import (
    Controller,
    ControllerError,
    ControlState,
    require_non_negative,
    require_positive,
)
from kinframe.controllers.pseudoinverse import pseudoinverse
from kinframe.metrics import manipulability, manipulability_gradient
from kinframe.robot import Robot

__all__ = [
    "CustomObjective",
    "JointLimitDistance",
    "Manipulability",
    "NullspaceController",
    "Objective",
]


class Objective(ABC):
    """A scalar performance index p(q) to maximise in the null space, with its gradient."""

    @abstractmethod
    def value(self, robot: Robot, q: np.ndarray, frame: str | None, task: str) -> float:
        """p(q)."""

    @abstractmethod
    def gradient(self, robot: Robot, q: np.ndarray, frame: str | None, task: str) -> np.ndarray:
        """∂p/∂θ (``nv``), along the tangent directions of ``pin.integrate``."""


class Manipulability(Objective):
    """p = √det(J Jᵀ) of the controlled task (0 at singularities; larger is better)."""

    def value(self, robot, q, frame, task):
        return manipulability(robot.task_jacobian(q, frame, task))

    def gradient(self, robot, q, frame, task):
        return manipulability_gradient(robot, q, frame, task)


class JointLimitDistance(Objective):
    """Liégeois' joint-range index: p(q) = −(1/2n) Σ_i ((q_i − q̄_i) / (q_max,i − q_min,i))².

    q̄_i is the middle of joint i's range; the sum runs over the n joints with a finite range
    and one configuration entry per velocity entry (revolute, prismatic). p ≤ 0, with its
    maximum 0 when every such joint sits mid-range, and

        ∂p/∂q_i = −(q_i − q̄_i) / (n (q_max,i − q_min,i)²).

    Dimensionless (radians cancel against the range).
    """

    def _ranges(self, robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
        scalar = [j for j in robot.joint_space.independent if j.kind in ("revolute", "prismatic")]
        iq = np.array([j.idx_q for j in scalar], dtype=int)
        iv = np.array([j.idx_v for j in scalar], dtype=int)
        ranged = np.isfinite(lo[iq]) & np.isfinite(hi[iq]) & (hi[iq] > lo[iq])
        iq, iv = iq[ranged], iv[ranged]
        return iq, iv, 0.5 * (lo[iq] + hi[iq]), hi[iq] - lo[iq]

    def value(self, robot, q, frame, task):
        iq, _, middle, span = self._ranges(robot)
        if iq.size == 0:
            return 0.0
        z = (robot.check_q(q)[iq] - middle) / span
        return float(-0.5 * (z @ z) / iq.size)

    def gradient(self, robot, q, frame, task):
        iq, iv, middle, span = self._ranges(robot)
        g = np.zeros(robot.nv)
        if iq.size:
            g[iv] = -(robot.check_q(q)[iq] - middle) / (iq.size * span**2)
        return g


class CustomObjective(Objective):
    """A user index p(q), with a user gradient or central finite differences.

    Args:
        function: q ↦ p(q) (a float).
        gradient: q ↦ ∂p/∂θ (``nv``), or ``None`` for central differences along each tangent
            direction: (p(q ⊕ h e_k) − p(q ⊖ h e_k)) / 2h.
        step: the difference step h [rad or m].
    """

    def __init__(
        self,
        function: Callable[[np.ndarray], float],
        gradient: Callable[[np.ndarray], np.ndarray] | None = None,
        step: float = 1e-6,
    ):
        if not callable(function) or (gradient is not None and not callable(gradient)):
            raise ControllerError("CustomObjective needs a callable p(q) and, optionally, ∂p/∂q")
        self.function = function
        self.user_gradient = gradient
        self.step = require_positive("step", step)

    def value(self, robot, q, frame, task):
        return float(self.function(robot.check_q(q)))

    def gradient(self, robot, q, frame, task):
        q = robot.check_q(q)
        if self.user_gradient is not None:
            g = np.asarray(self.user_gradient(q), dtype=float).reshape(-1)
            if g.shape != (robot.nv,) or not np.all(np.isfinite(g)):
                raise ControllerError(
                    f"the objective gradient must be {robot.nv} finite numbers, got {g.shape[0]}"
                )
            return g
        h = self.step
        g = np.empty(robot.nv)
        for k in range(robot.nv):
            dq = np.zeros(robot.nv)
            dq[k] = h
            plus = self.function(pin.integrate(robot.model, q, dq))
            minus = self.function(pin.integrate(robot.model, q, -dq))
            g[k] = (plus - minus) / (2.0 * h)
        return g


_OBJECTIVES = {"manipulability": Manipulability, "joint_limits": JointLimitDistance}


class NullspaceController(Controller):
    """θ̇ = J#ẋ + (I − J#J) K ∂p/∂θ (Eqs. 3.23, 3.24): track ẋ, then climb p.

    The null-space term changes only the posture: J (I − J#J) = 0, so the endpoint velocity is
    that of J#ẋ. It has an effect only for redundant tasks (more joints than task rows, or at a
    singularity); for a square, regular J the projector is zero.

    Args:
        objective: ``"manipulability"``, ``"joint_limits"`` or an :class:`Objective`.
        gain: K ≥ 0 of Eq. 3.24 [rad/s per unit of ∂p/∂θ].
        rcond: relative singular-value cut-off of the pseudoinverse.
        feedback_gain: K_p ≥ 0 [1/s] of the position feedback.
    """

    def __init__(
        self,
        objective: str | Objective = "manipulability",
        gain: float = 1.0,
        rcond: float = 1e-10,
        feedback_gain: float = 0.0,
    ):
        super().__init__(feedback_gain)
        if isinstance(objective, str):
            if objective not in _OBJECTIVES:
                raise ControllerError(
                    f"unknown objective {objective!r}; use one of {', '.join(_OBJECTIVES)} or "
                    "an Objective instance (e.g. CustomObjective(p, gradient))"
                )
            objective = _OBJECTIVES[objective]()
        elif not isinstance(objective, Objective):
            raise ControllerError(
                f"objective must be a name or an Objective, got {type(objective).__name__}"
            )
        self.objective = objective
        self.gain = require_non_negative("gain", gain)
        self.rcond = require_positive("rcond", rcond)

    def resolve(self, J: np.ndarray, xdot: np.ndarray, state: ControlState) -> np.ndarray:
        J_pinv = pseudoinverse(J, self.rcond)
        primary = J_pinv @ xdot
        if self.gain == 0.0:
            return primary
        kappa = self.gain * self.objective.gradient(*state)  # Eq. 3.24
        # (I − J#J) κ without forming the projector.
        return primary + kappa - J_pinv @ (J @ kappa)
