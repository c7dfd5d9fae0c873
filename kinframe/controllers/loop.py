"""Close the loop in simulation: integrate a controller along a Cartesian path.

configuration → controller → joint velocity → ``pin.integrate`` → configuration: the loop is
kept visible here, and is the only place where a controller's output is integrated.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from kinframe.controllers.base import Controller, ControllerError
from kinframe.controllers.collision import CollisionAvoidance
from kinframe.metrics import manipulability, singular_values
from kinframe.robot import Robot
from kinframe.tasks import resolve_task, task_coordinates, task_dimension, task_error
from kinframe.trajectory import Trajectory

__all__ = ["CartesianPath", "Tracking", "track"]

#: A Cartesian path: time t [s] ↦ (x_des(t), ẋ_des(t)) in task coordinates and velocity rows.
CartesianPath = Callable[[float], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Tracking:
    """How :func:`track` samples the path and steps the configuration (validated once).

    Attributes:
        dt: time step [s] (> 0).
        duration: length [s] of a callable path (required then; ignored for waypoints).
        frame: the controlled frame (the robot's default if ``None``).
        task: the task space (the robot's default task if ``None``).
        clip_to_limits: clip each new configuration into the joint limits.
        avoid: a :class:`~kinframe.controllers.collision.CollisionAvoidance` that each θ̇_k is
            projected through before the step (``None``: no distance constraint).
    """

    dt: float
    duration: float | None = None
    frame: str | None = None
    task: str | None = None
    clip_to_limits: bool = True
    avoid: CollisionAvoidance | None = None

    def __post_init__(self) -> None:
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise ControllerError(f"dt must be a positive time step [s], got {self.dt}")
        if self.avoid is not None and not isinstance(self.avoid, CollisionAvoidance):
            raise ControllerError(
                f"avoid must be a CollisionAvoidance, got {type(self.avoid).__name__}"
            )


def track(
    robot: Robot,
    controller: Controller,
    path: CartesianPath | np.ndarray,
    *,
    q0: np.ndarray,
    **settings: Any,
) -> Trajectory:
    """Integrate ``controller`` along ``path`` from ``q0`` with a fixed step ``dt``.

    At each sample k (t_k = k·dt) the loop records q_k, x(q_k), x_des(t_k) and the metrics, asks
    the controller for θ̇_k = controller(robot, q_k, ẋ_des(t_k), x_des=x_des(t_k)), and steps
    q_{k+1} = q_k ⊕ θ̇_k dt (``pin.integrate``), clipped into the joint limits if asked. With
    ``avoid``, θ̇_k is first replaced by the nearest joint velocity that respects its distance
    damper at q_k for this dt, and shortened if the step it allows still ends too close
    (:meth:`~kinframe.controllers.collision.CollisionAvoidance.step`): the arm slides along
    an obstacle instead of entering it.

    Args:
        robot: the model.
        controller: any :class:`~kinframe.controllers.base.Controller`.
        path: a callable t ↦ (x_des, ẋ_des) sampled until ``duration``, or an (N, d) array of
            waypoints, one per step: then ẋ_des = (x_{k+1} − x_k)/dt (0 at the last one), so
            the waypoint polygon is followed exactly by a perfect controller.
        q0: initial configuration (``nq``) [rad, m].
        settings: ``dt`` (required), ``duration``, ``frame``, ``task``, ``clip_to_limits``,
            ``avoid`` (see :class:`Tracking`).

    Returns:
        A :class:`~kinframe.trajectory.Trajectory` with metrics ``"tracking_error"``
        (‖x_des ⊖ x‖), ``"manipulability"``, ``"sigma_min"`` of the task Jacobian and
        ``"joint_speed"`` (‖θ̇_k‖ [rad/s], after the avoidance), and with ``avoid`` also
        ``"min_distance"`` (the smallest pair distance at q_k [m]).

    Raises:
        ControllerError: bad settings, or ``avoid`` checks another robot.
    """
    options = Tracking(**settings)
    checked = options.avoid.robot if options.avoid is not None else robot
    if (checked.name, checked.nv) != (robot.name, robot.nv):
        raise ControllerError(
            f"avoid checks {checked.name}, not {robot.name}: build its "
            "CollisionChecker on the robot being tracked"
        )
    task = resolve_task(robot, options.task)
    frame = options.frame or robot.default_frame
    dt = options.dt
    samples = _samples(path, dt, options.duration, task_dimension(task))
    q = robot.check_q(q0)
    n = len(samples)
    t = np.arange(n) * dt
    qs = np.empty((n, robot.nq))
    xs = np.empty((n, task_dimension(task)))
    x_des = np.empty_like(xs)
    metrics = {k: np.empty(n) for k in ("tracking_error", "manipulability", "sigma_min")}
    speed = np.empty(n)
    clearance = np.empty(n)
    for k, (x_d, xdot_d) in enumerate(samples):
        qs[k] = q
        xs[k] = task_coordinates(robot, q, frame, task)
        x_des[k] = x_d
        metrics["tracking_error"][k] = np.linalg.norm(task_error(robot, q, x_d, frame, task))
        J = robot.task_jacobian(q, frame, task)
        metrics["manipulability"][k] = manipulability(J)
        metrics["sigma_min"][k] = singular_values(J)[-1]
        qdot = controller(robot, q, xdot_d, frame, task, x_des=x_d)
        if options.avoid is not None:
            avoided = options.avoid.step(q, qdot, dt, J)
            qdot = avoided.qdot
            clearance[k] = avoided.constraints.min_distance
        speed[k] = np.linalg.norm(qdot)
        if k + 1 < n:
            q = pin.integrate(robot.model, q, qdot * dt)
            if options.clip_to_limits:
                q = robot.clip(q)
    metrics["joint_speed"] = speed
    if options.avoid is not None:
        metrics["min_distance"] = clearance
    return Trajectory(
        t, qs, xs, x_des, metrics=metrics, robot_name=robot.name, frame=frame, task=task
    )


def _samples(
    path: CartesianPath | np.ndarray, dt: float, duration: float | None, d: int
) -> list[tuple[np.ndarray, np.ndarray]]:
    if callable(path):
        if duration is None or not (duration >= 0 and math.isfinite(duration)):
            raise ControllerError("a callable path needs a finite duration ≥ 0 [s]")
        n = math.floor(duration / dt + 1e-9) + 1
        out = []
        for k in range(n):
            x_d, xdot_d = path(k * dt)
            out.append((_row(x_d, d, "x_des"), _row(xdot_d, d, "ẋ_des")))
        return out
    waypoints = np.asarray(path, dtype=float)
    if waypoints.ndim != 2 or waypoints.shape[1] != d or waypoints.shape[0] < 1:
        raise ControllerError(
            f"waypoints must be an (N, {d}) array for this task, got shape {waypoints.shape}"
        )
    if not np.all(np.isfinite(waypoints)):
        raise ControllerError("waypoints must be finite numbers")
    velocity = np.zeros_like(waypoints)
    velocity[:-1] = np.diff(waypoints, axis=0) / dt
    return list(zip(waypoints, velocity, strict=True))


def _row(value: np.ndarray, d: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (d,) or not np.all(np.isfinite(arr)):
        raise ControllerError(f"the path's {name} must have {d} finite entries, got {arr.shape[0]}")
    return arr
