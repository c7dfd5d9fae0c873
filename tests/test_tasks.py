"""The one task error: task coordinates and 4×4 world poses as goals, for every task."""

from __future__ import annotations

import numpy as np
import pytest

import kinframe.controllers
import kinframe.redundancy
from kinframe.robot import TASKS
from kinframe.tasks import (
    HeldTask,
    TaskError,
    resolve_task,
    task_coordinates,
    task_dimension,
    task_error,
)


def test_controllers_and_redundancy_share_the_one_task_error():
    assert kinframe.controllers.task_error is task_error
    assert kinframe.redundancy.task_error is task_error


@pytest.mark.parametrize("task", list(TASKS))
def test_both_goal_forms_give_the_same_error(panda, rng, task):
    q, q_goal = panda.random_configuration(rng), panda.random_configuration(rng)
    pose = panda.fk(q_goal, "panda_hand")
    x_goal = task_coordinates(panda, q_goal, "panda_hand", task)
    from_pose = task_error(panda, q, pose, "panda_hand", task)
    from_coordinates = task_error(panda, q, x_goal, "panda_hand", task)
    assert from_pose.shape == (task_dimension(task),)
    np.testing.assert_allclose(from_pose, from_coordinates, atol=1e-12)
    # Zero at the goal, in either form.
    np.testing.assert_allclose(task_error(panda, q_goal, pose, "panda_hand", task), 0.0, atol=1e-12)
    np.testing.assert_allclose(
        task_error(panda, q_goal, x_goal, "panda_hand", task), 0.0, atol=1e-12
    )


@pytest.mark.parametrize(
    ("name", "frame", "task"),
    [
        ("panda", "panda_hand", "full"),
        ("panda", "panda_hand", "position"),
        ("panda", "panda_hand", "planar"),
        ("planar_3r", None, "planar_pose"),  # φ̇ = ωz: rotations about z only
    ],
)
def test_error_rows_match_the_task_jacobian(request, rng, name, frame, task):
    # A small joint step δq moves the task by J δq to first order: the error to the moved
    # pose is J δq in the rows of Robot.task_jacobian (Gauss–Newton's Δq = J⁺e).
    robot = request.getfixturevalue(name)
    q = robot.random_configuration(rng)
    dq = 1e-6 * rng.standard_normal(robot.nv)
    goal = robot.fk(q + dq, frame)
    J = robot.task_jacobian(q, frame, task)
    np.testing.assert_allclose(task_error(robot, q, goal, frame, task), J @ dq, atol=1e-11)


def test_the_planar_angle_is_wrapped_in_both_forms(planar_3r):
    # φ = 3.5 rad at q, −2.4 rad at the goal: the short way from 3.5 to −2.4 is +(2π − 5.9).
    q = np.array([0.2, 0.3, 3.0])
    goal_q = np.array([0.2, 0.3, -2.9])
    pose = planar_3r.fk(goal_q)
    x = task_coordinates(planar_3r, goal_q, task="planar_pose")
    for goal in (pose, x):
        e = task_error(planar_3r, q, goal, task="planar_pose")
        assert e[2] == pytest.approx(2.0 * np.pi - 5.9)


def test_invalid_goals_and_tasks_are_refused(planar_3r):
    q = np.zeros(3)
    with pytest.raises(TaskError, match="unknown task 'xyz'"):
        task_error(planar_3r, q, np.eye(4), task="xyz")
    with pytest.raises(TaskError, match=r"2 finite coordinates or a 4×4 world pose"):
        task_error(planar_3r, q, np.zeros(3), task="planar")
    with pytest.raises(TaskError, match="finite 4×4"):
        task_error(planar_3r, q, np.full((4, 4), np.nan), task="planar")
    with pytest.raises(TaskError, match="unknown task"):
        resolve_task(planar_3r, "xyz")
    # A strided view of finite coordinates is a valid goal (the compiled check declines it).
    pose = planar_3r.fk(np.array([0.1, 0.2, 0.3]))
    np.testing.assert_allclose(
        task_error(planar_3r, q, pose[:2, 3], task="planar"),
        task_error(planar_3r, q, pose, task="planar"),
    )
    assert resolve_task(planar_3r, None) == "planar"


def test_held_task_validates_once_and_projects(planar_3r):
    held = HeldTask(planar_3r, planar_3r.fk(np.array([0.3, 0.7, -0.4])), task="planar")
    q, err = held.project(np.array([0.35, 0.75, -0.35]))
    assert err < 1e-12
    np.testing.assert_allclose(held.error(q), 0.0, atol=1e-12)
    with pytest.raises(TaskError, match="joint columns"):
        HeldTask(planar_3r, np.eye(4), task="planar", joints=[3])
    with pytest.raises(TaskError, match="2 finite coordinates"):
        HeldTask(planar_3r, [1.0, 2.0, 3.0], task="planar")
