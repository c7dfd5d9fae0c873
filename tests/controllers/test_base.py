"""Task coordinates, task errors and the checks every controller shares."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from kinframe.controllers import (
    ControllerError,
    PseudoinverseController,
    task_coordinates,
    task_error,
)
from kinframe.tasks import TaskError
from kinframe.transforms import rotz


def test_task_coordinates_of_each_task(planar_3r, ur5, rng):
    q = planar_3r.random_configuration(rng)
    T = planar_3r.fk(q)
    np.testing.assert_allclose(task_coordinates(planar_3r, q), T[:2, 3])  # default: planar
    np.testing.assert_allclose(task_coordinates(planar_3r, q, task="position"), T[:3, 3])
    phi = math.remainder(q.sum(), 2 * math.pi)  # φ = θ1 + θ2 + θ3 for the planar 3R
    np.testing.assert_allclose(
        task_coordinates(planar_3r, q, task="planar_pose"), [*T[:2, 3], phi], atol=1e-12
    )
    q = ur5.random_configuration(rng)
    x = task_coordinates(ur5, q)
    T = ur5.fk(q)
    np.testing.assert_allclose(x[:3], T[:3, 3])
    np.testing.assert_allclose(pin.exp3(x[3:]), T[:3, :3], atol=1e-12)


def test_task_error_wraps_the_planar_angle(planar_2r):
    q = np.array([3.0, 0.1])  # φ = 3.1 rad
    x = task_coordinates(planar_2r, q, task="planar_pose")
    desired = x + np.array(
        [0.0, 0.0, -2 * math.pi + 0.2]
    )  # the same angle + 0.2, written a turn lower
    np.testing.assert_allclose(
        task_error(planar_2r, q, desired, task="planar_pose"), [0.0, 0.0, 0.2], atol=1e-12
    )


def test_full_task_error_is_the_world_rotation_vector(ur5, rng):
    q = ur5.random_configuration(rng)
    T = ur5.fk(q)
    goal = rotz(0.3) @ T  # rotated about world z, position moved accordingly
    goal[:3, 3] = T[:3, 3] + [0.01, -0.02, 0.03]
    e = task_error(ur5, q, goal)
    np.testing.assert_allclose(e[:3], [0.01, -0.02, 0.03], atol=1e-12)
    np.testing.assert_allclose(e[3:], [0.0, 0.0, 0.3], atol=1e-12)
    # The 6-vector form of the same goal gives the same error.
    x_goal = np.concatenate([goal[:3, 3], pin.log3(goal[:3, :3])])
    np.testing.assert_allclose(task_error(ur5, q, x_goal), e, atol=1e-12)


def test_feedback_adds_kp_times_the_error(planar_3r, rng):
    q = planar_3r.random_configuration(rng)
    x_des = task_coordinates(planar_3r, q) + np.array([0.01, -0.02])
    with_feedback = PseudoinverseController(feedback_gain=4.0)(
        planar_3r, q, [0.1, 0.0], x_des=x_des
    )
    plain = PseudoinverseController()(
        planar_3r, q, np.array([0.1, 0.0]) + 4.0 * np.array([0.01, -0.02])
    )
    np.testing.assert_allclose(with_feedback, plain, atol=1e-12)


def test_wrong_sizes_and_gains_are_refused(planar_3r):
    controller = PseudoinverseController()
    with pytest.raises(ControllerError, match="2 finite components"):
        controller(planar_3r, [0.1, 0.2, 0.3], [1.0, 0.0, 0.0])
    with pytest.raises(TaskError, match="2 finite coordinates"):
        task_error(planar_3r, [0.1, 0.2, 0.3], [1.0, 0.0, 0.0])
    with pytest.raises(ControllerError, match="feedback_gain"):
        PseudoinverseController(feedback_gain=-1.0)
