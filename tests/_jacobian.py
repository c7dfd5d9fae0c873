"""Jacobians checked against finite differences of the error they linearise.

pink's ``check_jacobian_finite_diff`` is the model: a Jacobian J of an error e at q is compared
with central differences of e along each tangent direction of the configuration manifold,

    column k ≈ (e(q ⊕ ε u_k) − e(q ⊖ ε u_k)) / 2ε,

where ⊕ is Pinocchio's ``integrate``, so that floating bases, continuous and spherical joints
are differentiated on their manifold and J has one column per velocity (``nv``). Loaded by the
``jacobian_check`` fixture (tests/conftest.py).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from kinframe import Robot
from kinframe.controllers import task_error
from kinframe.transforms import inverse

#: Central-difference step [rad or m]: its truncation error (ε² times the third derivative)
#: and its round-off (1e-16 / ε) both stay near 1e-10 for metre-sized robots.
EPS = 1e-6


def finite_difference_jacobian(
    error: Callable[[np.ndarray], np.ndarray], model: pin.Model, q: np.ndarray, eps: float = EPS
) -> np.ndarray:
    """∂error/∂q at ``q`` (d×nv) by central differences along each tangent direction."""
    J = np.zeros((np.size(error(q)), model.nv))
    for k in range(model.nv):
        step = np.zeros(model.nv)
        step[k] = eps
        plus = error(pin.integrate(model, q, step))
        minus = error(pin.integrate(model, q, -step))
        J[:, k] = (plus - minus) / (2 * eps)
    return J


def check_jacobian_finite_diff(
    error: Callable[[np.ndarray], np.ndarray],
    jacobian: np.ndarray,
    model: pin.Model,
    q: np.ndarray,
    tol: float = 1e-7,
) -> None:
    """Assert that ``jacobian`` is ∂error/∂q at ``q`` within ``tol`` (absolute)."""
    expected = finite_difference_jacobian(error, model, q)
    np.testing.assert_allclose(
        jacobian, expected, atol=tol, err_msg="Jacobian ≠ finite differences of its error"
    )


def check_task_jacobian(
    robot: Robot, q: np.ndarray, frame: str | None, task: str, tol: float = 1e-7
) -> None:
    """``robot.task_jacobian(q, frame, task)`` against the task's own error.

    The error is ``kinframe.controllers.task_error`` (goal ⊖ x(q)), so its derivative is −J. It
    is differentiated at its goal, the frame's pose at ``q`` (e = 0): there the rotation rows'
    log map has unit derivative, and J is exactly what a resolved-rate step linearises.
    """
    goal = robot.fk(q, frame).copy()
    J = robot.task_jacobian(q, frame, task)
    check_jacobian_finite_diff(
        lambda x: -task_error(robot, x, goal, frame, task), J, robot.model, q, tol
    )


def pose_offset(T: np.ndarray, T0: np.ndarray, reference: str) -> np.ndarray:
    """A 6-vector (linear, angular) of pose ``T`` relative to ``T0`` whose derivative at
    T = T0 is the frame Jacobian in ``reference`` (a velocity v, ω in that reference):

    * ``"world_aligned"``: (p − p0, log3(R R0ᵀ)): the origin's velocity, ω on world axes;
    * ``"local"``: the log of T0⁻¹ T, the body twist on the frame's own axes;
    * ``"world"``: the log of T T0⁻¹, the spatial twist (velocity of the point at the world
      origin).
    """
    if reference == "world_aligned":
        return np.concatenate([T[:3, 3] - T0[:3, 3], pin.log3(T[:3, :3] @ T0[:3, :3].T)])
    D = inverse(T0) @ T if reference == "local" else T @ inverse(T0)
    return np.concatenate([D[:3, 3], pin.log3(D[:3, :3])])


def check_frame_jacobian(
    robot: Robot, q: np.ndarray, frame: str | None, reference: str, tol: float = 1e-7
) -> None:
    """``robot.jacobian(q, frame, reference)`` against finite differences of forward
    kinematics (:func:`pose_offset` from the pose at ``q``)."""
    T0 = robot.fk(q, frame).copy()
    J = robot.jacobian(q, frame, reference)
    check_jacobian_finite_diff(
        lambda x: pose_offset(robot.fk(x, frame), T0, reference), J, robot.model, q, tol
    )
