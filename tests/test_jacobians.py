"""Every Jacobian kinframe hands out is the derivative of what it claims to linearise.

Task Jacobians against finite differences of their own task error, on every bundled robot and
task; frame Jacobians in each reference against finite differences of forward kinematics, on
bundled robots and on example-robot-data robots (a mimic joint, continuous joints, floating
bases). The checks are tests/_jacobian.py's.
"""

from __future__ import annotations

import pytest

from kinframe import BUNDLED
from kinframe.robot import REFERENCES, TASKS

# φ̇ = ωz only when every rotation is about z: the planar pose task is that of planar robots.
PLANAR_ONLY = {"planar_pose"}
TASK_CASES = [
    (name, task)
    for name, spec in BUNDLED.items()
    for task in TASKS
    if task not in PLANAR_ONLY or spec.planar
]


@pytest.mark.parametrize(("name", "task"), TASK_CASES)
def test_task_jacobian_is_the_derivative_of_its_task_error(
    name, task, rng, robot_named, jacobian_check
):
    robot = robot_named(name)
    for _ in range(5):
        q = robot.random_configuration(rng)
        for frame in (robot.default_frame, *robot.spec.frames):
            jacobian_check.check_task_jacobian(robot, q, frame, task)


# (name, floating base): a 6R arm, an arm with a mimic finger, a mobile manipulator with
# continuous wheels (nq ≠ nv), and two floating-base legged robots.
EXAMPLE_ROBOTS = [
    ("ur5", False),
    ("panda", False),
    ("tiago", False),
    ("solo12", True),
    ("talos_legs", True),
]


@pytest.mark.parametrize("reference", list(REFERENCES))
@pytest.mark.parametrize(
    ("name", "floating"), EXAMPLE_ROBOTS, ids=[f"{n}{'-floating' * f}" for n, f in EXAMPLE_ROBOTS]
)
def test_frame_jacobians_match_finite_differences_of_fk(
    name, floating, reference, rng, robot_named, jacobian_check
):
    robot = robot_named(name, floating_base=floating)
    # the tool, and a frame halfway along its chain
    chain = robot.chain()
    frames = [robot.default_frame, chain.names[len(chain) // 2]]
    for _ in range(3):
        q = robot.random_configuration(rng)
        for frame in frames:
            jacobian_check.check_frame_jacobian(robot, q, frame, reference)


@pytest.mark.parametrize("reference", list(REFERENCES))
def test_frame_jacobians_of_every_bundled_robot_match_finite_differences(
    bundled_robot, reference, rng, jacobian_check
):
    robot = bundled_robot
    for _ in range(10):
        q = robot.random_configuration(rng)
        for frame in (robot.default_frame, *robot.spec.frames):
            jacobian_check.check_frame_jacobian(robot, q, frame, reference)
