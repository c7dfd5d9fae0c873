"""Numeric IK on the robots at the edges: one degree of freedom, mimic joints, continuous
joints, a floating base, and every bundled robot through ``kinframe ik``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinframe import load_robot
from kinframe.ik.base import IKReason, Target
from kinframe.ik.numeric import numeric_solver, solve_numeric, solve_numeric_batch
from tests.ik.numeric._fk import POS_TOL, ROT_TOL, fk_errors

GRIPPER = "tests/data/robotiq_2f85_like.urdf"  # 1 DOF: finger_joint and 5 mimic joints


@pytest.mark.parametrize("method", ["dls", "sr", "pinv"])
@pytest.mark.parametrize(
    ("name", "frame"),
    # right_fingertip's chain holds only mimic joints: their leader, finger_joint, moves it.
    [("one_dof", "tool"), (GRIPPER, "left_fingertip"), (GRIPPER, "right_fingertip")],
)
def test_one_dof_robots_solve_with_every_method(name, frame, method):
    # Pinocchio hands back a 6×1 Jacobian as a flat vector: the solver keeps it a column.
    robot = load_robot(name)
    assert robot.nv == 1
    rng = np.random.default_rng(11)
    for i in range(5):
        q_goal = robot.random_configuration(rng)
        T = robot.fk(q_goal, frame)
        for target in (Target(T[:3, 3]), Target.from_transform(T)):
            result = solve_numeric(robot, target, frame, method=method, seed=i)
            assert result.success, result.message
            position, rotation = fk_errors(robot, result.q, frame, target)
            assert position < POS_TOL and rotation < ROT_TOL
            assert result.q.shape == (1,) and robot.within_limits(result.q, tol=0.0)
    solver = numeric_solver(robot, frame)
    assert solver.task_jacobian(q_goal, Target.from_transform(T)).shape == (6, 1)
    assert solver.task_jacobian(q_goal, Target(T[:3, 3])).shape == (3, 1)


def test_a_chain_of_mimic_joints_has_the_reach_of_its_leader():
    # right_fingertip moves through mimic joints only: the chain's reach ball (the leader's
    # stroke) refuses a goal far outside it at once.
    robot = load_robot(GRIPPER)
    result = solve_numeric(robot, Target([0.5, 0.5, 0.0]), "right_fingertip")
    assert result.reason is IKReason.OUT_OF_REACH and result.iterations == 0


def test_one_dof_robots_through_solve_ik():
    import kinframe

    robot = load_robot("one_dof")  # l = 1 m about z
    for method in ("dls", "sr", "pinv"):
        result = kinframe.solve_ik(robot, [math.cos(0.3), math.sin(0.3)], method=method)
        assert result.success and result.q[0] == pytest.approx(0.3, abs=1e-9)
        # 0.707 m from the joint, inside the 1 m ball but off the circle: no solution, no crash
        result = kinframe.solve_ik(robot, [0.5, 0.5], method=method)
        assert not result.success and result.reason is IKReason.NOT_CONVERGED
        # the nearest point of the circle, θ = π/4 (sr and pinv stop once progress stalls)
        assert result.best == pytest.approx([math.pi / 4], abs=1e-4)


def _bundled_ik_cases():
    from kinframe.registry import BUNDLED

    return [
        (name, method) for name in BUNDLED for method in ("auto", "analytic", "dls", "sr", "pinv")
    ]


@pytest.mark.parametrize(("name", "method"), _bundled_ik_cases())
def test_every_bundled_robot_runs_kinframe_ik_with_every_method(capsys, name, method):
    # A target the robot reaches (FK of a random configuration): every numeric method solves
    # it, a closed form solves it or is refused in one line; never a traceback.
    import json

    from kinframe.cli import EXIT_ERROR, main
    from kinframe.registry import BUNDLED

    robot = load_robot(name)
    p = robot.position(robot.random_configuration(3))
    target = p[:2] if BUNDLED[name].planar else p
    argv = ["ik", name, "--target", *(repr(float(x)) for x in target), "--method", method]
    code = main([*argv, "--json"])
    out, err = capsys.readouterr()
    if method == "analytic" and code == EXIT_ERROR:
        assert err.startswith("kinframe: error: no closed-form IK") and err.count("\n") == 1
        return
    assert code == 0, err
    data = json.loads(out)
    assert data["solutions"], data["reason"]
    held = load_robot(name, locked_joints=tuple(data["held"]))
    assert list(held.joint_names) == data["joint_names"]
    for values in data["solutions"]:
        np.testing.assert_allclose(held.position(np.array(values)), p, atol=1e-6)


def test_kinframe_ik_on_a_one_dof_robot_in_a_real_process():
    import json
    import subprocess
    import sys

    proc = subprocess.run(
        [
            *(sys.executable, "-m", "kinframe.cli", "ik", "one_dof"),
            *("--target", "0", "1", "--method", "pinv", "--json"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["method"] == "pinv" and data["solutions"] == [
        [pytest.approx(math.pi / 2, abs=1e-9)]
    ]


CONTINUOUS_ARM = """<?xml version="1.0"?>
<robot name="turntable_arm">
  <link name="base"/>
  <link name="turntable"/>
  <link name="arm"/>
  <link name="tip"/>
  <joint name="spin" type="continuous">
    <parent link="base"/><child link="turntable"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="lift" type="revolute">
    <parent link="turntable"/><child link="arm"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <joint name="reach" type="revolute">
    <parent link="arm"/><child link="tip"/><origin xyz="0.5 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_joint" type="fixed">
    <parent link="tip"/><child link="tool"/><origin xyz="0.4 0 0"/>
  </joint>
</robot>
"""


def test_a_continuous_joint_is_integrated_on_its_circle(tmp_path):
    # q holds (cos, sin) for the continuous joint (nq = 4, nv = 3): steps go through
    # pin.integrate, in one call and in a batch (which then solves goal by goal).
    from kinframe import Robot

    path = tmp_path / "turntable_arm.urdf"
    path.write_text(CONTINUOUS_ARM)
    robot = Robot.from_urdf(path, default_frame="tool")
    assert (robot.nq, robot.nv) == (4, 3)
    rng = np.random.default_rng(2)
    targets = [Target(robot.position(robot.random_configuration(rng))) for _ in range(8)]
    batch = solve_numeric_batch(robot, targets)
    for target, result in zip(targets, batch, strict=True):
        single = solve_numeric(robot, target, seed=1)
        for r in (single, result):
            assert r.success, r.message
            assert fk_errors(robot, r.q, None, target)[0] < 1e-9
            assert np.hypot(r.q[0], r.q[1]) == pytest.approx(1.0, abs=1e-12)
            assert robot.within_limits(r.q, tol=0.0)


def _unit_pairs(robot, q):
    """Lengths of the (cos θ, sin θ) pairs of the continuous joints in q."""
    return [math.hypot(q[j.idx_q], q[j.idx_q + 1]) for j in robot.joints if j.kind == "continuous"]


@pytest.mark.parametrize("method", ["dls", "sr", "pinv"])
@pytest.mark.parametrize("name", ["tiago", "double_pendulum_continuous", "kinova"])
def test_continuous_joints_stay_on_their_circle(name, method):
    # q holds (cos θ, sin θ) per continuous joint: seeds, the middle start, random restarts
    # and clipping must all keep the pairs of unit length (the solver used to draw them
    # entry by entry within their ±1.01 "limits", and tiago's wheels came back at 0.99).
    from tests.conftest import cached_robot

    robot = cached_robot(name)
    assert _unit_pairs(robot, robot.neutral())  # the robot has continuous joints
    for seed in range(6):
        T = robot.fk(robot.random_configuration(seed))
        for target in (Target.from_transform(T), Target(T[:3, 3])):
            result = solve_numeric(robot, target, method=method, seed=seed, n_solutions=3)
            assert result.success, result.message
            for q in result.solutions:
                np.testing.assert_allclose(_unit_pairs(robot, q), 1.0, atol=1e-12)
                np.testing.assert_allclose(robot.check_q(q), q, rtol=0, atol=1e-15)
                position, rotation = fk_errors(robot, q, None, target)
                assert position < POS_TOL and rotation < ROT_TOL


@pytest.mark.parametrize("name", ["tiago", "double_pendulum_continuous", "kinova"])
def test_continuous_joints_stay_on_their_circle_in_batches(name):
    from tests.conftest import cached_robot

    robot = cached_robot(name)
    targets = [Target.from_transform(robot.fk(robot.random_configuration(s))) for s in range(8)]
    for target, result in zip(targets, solve_numeric_batch(robot, targets, seed=2), strict=True):
        assert result.success, result.message
        np.testing.assert_allclose(_unit_pairs(robot, result.q), 1.0, atol=1e-12)
        robot.check_q(result.q)
        position, rotation = fk_errors(robot, result.q, None, target)
        assert position < POS_TOL and rotation < ROT_TOL


def test_wheels_off_the_chain_keep_their_angle_and_guesses_off_the_circle_are_refused():
    from kinframe.exceptions import ConfigurationError
    from tests.conftest import cached_robot

    tiago = cached_robot("tiago")  # the arm's hand frame; the wheels do not move it
    q0 = tiago.random_configuration(7)
    wheels = [i for j in tiago.joints if j.kind == "continuous" for i in (j.idx_q, j.idx_q + 1)]
    target = Target.from_transform(tiago.fk(tiago.random_configuration(3)))
    result = solve_numeric(tiago, target, q0=q0, n_solutions=3)
    assert len(result.solutions) == 3  # restarts too
    for q in result.solutions:
        np.testing.assert_array_equal(q[wheels], q0[wheels])
    bad = q0.copy()
    bad[wheels[:2]] = [0.5, 0.0]  # scales the wheel's rotation by 0.5: not a rotation
    with pytest.raises(ConfigurationError, match="not 1"):
        solve_numeric(tiago, target, q0=bad)


def test_a_floating_base_solves_without_overflow_warnings():
    # The free flyer's "unbounded" limits are ±1.8e308: upper − lower overflowed.
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = load_robot("solo12", floating_base=True)
        for seed in range(3):
            T = robot.fk(robot.random_configuration(seed))
            for method in ("dls", "sr", "pinv"):
                target = Target.from_transform(T)
                result = solve_numeric(robot, target, method=method, seed=seed)
                assert result.success, result.message
                robot.check_q(result.q)  # the base quaternion of unit length
                position, rotation = fk_errors(robot, result.q, None, target)
                assert position < POS_TOL and rotation < ROT_TOL
        goals = [Target(robot.position(robot.random_configuration(s))) for s in range(3)]
        for goal, result in zip(goals, solve_numeric_batch(robot, goals), strict=True):
            assert result.success and fk_errors(robot, result.q, None, goal)[0] < POS_TOL
