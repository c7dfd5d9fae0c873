"""Joint trajectories (kinframe.motion.joint): limits, synchronisation, waypoints, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinframe.exceptions import ConfigurationError, KinframeError
from kinframe.motion import JointTrajectoryError, joint_trajectory
from kinframe.trajectory import Trajectory

ROBOTS = ["rhino", "ur5", "panda"]
RATE = 2000.0  # [Hz]: denser than, and offset from, the planner's own check grid
REL = 1e-3  # relative tolerance of the limit checks
CASES = [("toppra", None), ("ruckig", None), ("ruckig", 8.0), ("auto", None)]


def _accel(robot) -> np.ndarray:
    return np.full(robot.nq, 2.0)  # [rad/s², m/s²]


def _waypoints(robot, rng, n=4) -> np.ndarray:
    """n waypoints in the middle half of each joint's range, every joint moving between each
    consecutive pair (so that each joint's first and last motion is observable)."""
    mid, half = (robot.lower + robot.upper) / 2, (robot.upper - robot.lower) / 2
    W = mid + half * rng.uniform(-0.5, 0.5, size=(n, robot.nq))
    for i in range(1, n):  # at least a tenth of the range apart, joint by joint
        step = W[i] - W[i - 1]
        small = np.abs(step) < 0.1 * half
        W[i, small] = W[i - 1, small] + np.where(step[small] >= 0, 0.1, -0.1) * half[small]
    return W


def _t_rest(d: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Minimum rest-to-rest time over distance d with |q̇| ≤ v, |q̈| ≤ a (trapezoid/triangle)."""
    return np.where(d > v**2 / a, d / v + v / a, 2 * np.sqrt(d / a))


@pytest.fixture(params=ROBOTS)
def robot(request):
    return request.getfixturevalue(request.param)


@pytest.mark.parametrize(("method", "jerk"), CASES)
def test_limits_never_exceeded_on_dense_samples(robot, rng, method, jerk):
    W = _waypoints(robot, rng)
    v, a = robot.velocity_limit, _accel(robot)
    traj = joint_trajectory(robot, W, max_acceleration=a, max_jerk=jerk, method=method)
    t, q, qd, qdd = traj.sample(RATE)
    dt = np.diff(t)[:, None]
    assert np.all(np.abs(qd) <= v * (1 + REL))
    assert np.all(np.abs(qdd) <= a * (1 + REL))
    # Finite differences bound the derivatives whatever the evaluator reports (mean value
    # theorem), so a planner whose q̇ and q disagree, or a jump in q or q̇, fails here.
    assert np.all(np.abs(np.diff(q, axis=0)) / dt <= v * (1 + REL))
    assert np.all(np.abs(np.diff(qd, axis=0)) / dt <= a * (1 + REL))
    if jerk is not None:
        assert np.all(np.abs(np.diff(qdd, axis=0)) / dt <= jerk * (1 + REL))
    np.testing.assert_allclose(traj.peak_velocity, np.abs(qd).max(axis=0), rtol=2e-2, atol=1e-9)
    assert np.all(q >= robot.lower - 1e-9) and np.all(q <= robot.upper + 1e-9)


@pytest.mark.parametrize(("method", "jerk"), CASES)
def test_rest_to_rest_through_every_waypoint(robot, rng, method, jerk):
    W = _waypoints(robot, rng)
    traj = joint_trajectory(robot, W, max_acceleration=_accel(robot), max_jerk=jerk, method=method)
    q0, qd0, _ = traj.at(0.0)
    q1, qd1, _ = traj.at(traj.duration)
    np.testing.assert_allclose(q0, W[0], atol=1e-9)
    np.testing.assert_allclose(q1, W[-1], atol=1e-9)
    np.testing.assert_allclose(qd0, 0.0, atol=1e-9)
    np.testing.assert_allclose(qd1, 0.0, atol=1e-9)
    assert traj.waypoint_times[0] == 0.0 and traj.waypoint_times[-1] == pytest.approx(traj.duration)
    assert np.all(np.diff(traj.waypoint_times) > 0)
    np.testing.assert_allclose(traj.at(traj.waypoint_times)[0], W, atol=1e-6)
    # Independently of the reported times: some dense sample comes within one sample's travel.
    _, q, _, _ = traj.sample(RATE)
    reach = np.linalg.norm(robot.velocity_limit) / RATE
    for w in W:
        assert np.min(np.linalg.norm(q - w, axis=1)) <= reach


@pytest.mark.parametrize(("method", "jerk"), CASES)
def test_every_joint_starts_and_finishes_together(robot, rng, method, jerk):
    W = _waypoints(robot, rng)
    traj = joint_trajectory(robot, W, max_acceleration=_accel(robot), max_jerk=jerk, method=method)
    early = 0.02 * traj.duration
    # A joint that had finished (or not yet started) would sit exactly on its waypoint.
    q_start, _, _ = traj.at(early)
    q_end, _, _ = traj.at(traj.duration - early)
    assert np.all(np.abs(q_start - W[0]) > 1e-9)
    assert np.all(np.abs(q_end - W[-1]) > 1e-9)
    _, qd_end, _ = traj.at(traj.duration - early)
    assert np.all(np.abs(qd_end) > 0)


@pytest.mark.parametrize(("method", "jerk"), CASES)
def test_duration_not_below_the_rest_to_rest_minimum(robot, rng, method, jerk):
    W = _waypoints(robot, rng)
    v, a = robot.velocity_limit, _accel(robot)
    traj = joint_trajectory(robot, W, max_acceleration=a, max_jerk=jerk, method=method)
    steps = np.abs(np.diff(W, axis=0))
    # Whatever the path, joint j covers at least its total variation from rest to rest.
    bound = float(np.max(_t_rest(steps.sum(axis=0), v, a)))
    assert traj.duration >= bound * (1 - 1e-9)
    if traj.method == "ruckig":  # it stops at every waypoint: each segment is rest to rest
        segment_bounds = np.max(_t_rest(steps, v, a), axis=1)
        assert traj.duration >= segment_bounds.sum() * (1 - 1e-9)
        if jerk is None:  # and, without a jerk limit, time-optimal: the bound is reached
            assert traj.duration == pytest.approx(segment_bounds.sum(), rel=1e-6)


def test_two_waypoints_is_the_time_optimal_point_to_point_move(ur5):
    W = np.array([np.zeros(6), [1.0, -0.5, 0.2, 0.3, 0.0, -1.0]])
    traj = joint_trajectory(ur5, W, max_velocity=1.0, max_acceleration=2.0)
    assert traj.method == "ruckig"
    assert traj.duration == pytest.approx(1.0 / 1.0 + 1.0 / 2.0)  # joint 1: d/v + v/a
    # Phase synchronisation: every joint on the straight joint-space line.
    _, q, _, _ = traj.sample(200)
    s = q[:, 0] / W[1, 0]
    np.testing.assert_allclose(q, np.outer(s, W[1]), atol=1e-9)


def test_jerk_limit_makes_it_slower_and_is_kept(panda, rng):
    W = _waypoints(panda, rng, 3)
    free = joint_trajectory(panda, W, max_acceleration=3.0, method="ruckig")
    smooth = joint_trajectory(panda, W, max_acceleration=3.0, max_jerk=5.0)
    assert smooth.method == "ruckig"
    assert smooth.duration > free.duration


def test_given_velocity_limit_replaces_the_urdf(ur5, rng):
    W = _waypoints(ur5, rng)
    traj = joint_trajectory(ur5, W, max_velocity=0.3, max_acceleration=5.0, method="toppra")
    assert np.all(traj.peak_velocity <= 0.3 * (1 + REL))
    assert np.max(traj.peak_velocity) > 0.25  # the limit is the one that binds


def test_repeated_and_single_waypoints(rhino, rng):
    W = _waypoints(rhino, rng, 3)
    W = np.vstack([W[:2], W[1:]])  # waypoint 1 twice
    traj = joint_trajectory(rhino, W, max_acceleration=1.0, method="toppra")
    assert traj.waypoint_times[1] == traj.waypoint_times[2]
    still = joint_trajectory(rhino, [W[0]], max_acceleration=1.0)
    assert still.duration == 0.0
    t, q, qd, _ = still.sample(100)
    assert len(t) == 1 and np.allclose(q[0], W[0]) and np.allclose(qd, 0)


def test_sampling_rate_and_conversion_to_a_saved_trajectory(ur5, rng, tmp_path):
    traj = joint_trajectory(ur5, _waypoints(ur5, rng), max_acceleration=4.0)
    t, q, _, _ = traj.sample(50.0)
    assert t[0] == 0.0 and t[-1] == traj.duration
    assert np.all(np.diff(t) <= 1 / 50 + 1e-12) and len(t) == math.ceil(traj.duration * 50) + 1
    saved = Trajectory.load(traj.to_trajectory(ur5, 50.0).save(tmp_path / "move"))
    np.testing.assert_allclose(saved.t, t)
    np.testing.assert_allclose(saved.q, q)
    np.testing.assert_allclose(saved.x[-1], ur5.position(q[-1]))
    with pytest.raises(JointTrajectoryError, match="rate"):
        traj.sample(0.0)


def test_bad_input_is_refused_in_one_line(ur5):
    ok = [np.zeros(6), np.full(6, 0.5)]
    with pytest.raises(ConfigurationError, match="waypoint 1"):
        joint_trajectory(ur5, [np.zeros(6), np.zeros(5)], max_acceleration=1.0)
    with pytest.raises(ConfigurationError, match="waypoint 0"):
        joint_trajectory(ur5, [[math.nan, 0, 0, 0, 0, 0], np.zeros(6)], max_acceleration=1.0)
    with pytest.raises(JointTrajectoryError, match=r"waypoint 1 .*elbow_joint"):
        joint_trajectory(ur5, [np.zeros(6), [0, 0, 4.0, 0, 0, 0]], max_acceleration=1.0)
    with pytest.raises(JointTrajectoryError, match="max_acceleration="):
        joint_trajectory(ur5, ok)
    for bad in (0.0, -1.0, math.inf, [1.0] * 5):
        with pytest.raises(JointTrajectoryError, match="acceleration"):
            joint_trajectory(ur5, ok, max_acceleration=bad)
    with pytest.raises(JointTrajectoryError, match="velocity"):
        joint_trajectory(ur5, ok, max_velocity=[1, 1, 1, 0, 1, 1], max_acceleration=1.0)
    with pytest.raises(JointTrajectoryError, match="jerk"):
        joint_trajectory(ur5, ok, max_acceleration=1.0, max_jerk=-2.0)
    with pytest.raises(JointTrajectoryError, match="ruckig"):
        joint_trajectory(ur5, ok, max_acceleration=1.0, max_jerk=2.0, method="toppra")
    with pytest.raises(JointTrajectoryError, match="unknown method"):
        joint_trajectory(ur5, ok, max_acceleration=1.0, method="spline")
    with pytest.raises(JointTrajectoryError, match="no waypoints"):
        joint_trajectory(ur5, [], max_acceleration=1.0)


def test_a_zero_urdf_velocity_limit_asks_for_max_velocity(ur5):
    robot = ur5.copy()
    robot.model.velocityLimit[2] = 0.0
    with pytest.raises(JointTrajectoryError, match=r"elbow_joint=0.*max_velocity="):
        joint_trajectory(robot, [np.zeros(6), np.ones(6)], max_acceleration=1.0)
    traj = joint_trajectory(
        robot, [np.zeros(6), np.ones(6)], max_velocity=1.0, max_acceleration=1.0
    )
    assert traj.duration > 0


def test_errors_are_kinframe_errors():
    assert issubclass(JointTrajectoryError, KinframeError)


def test_a_missing_library_names_the_motion_extra(rhino, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "toppra" else real(name, *a)
    )
    from kinframe.exceptions import MissingExtraError

    waypoints = [np.zeros(6), [0.2] * 5 + [0.01], [0.4] * 5 + [0.02]]  # the gripper in metres
    with pytest.raises(MissingExtraError, match=r"pip install 'kinframe\[motion\]'"):
        joint_trajectory(rhino, waypoints, max_acceleration=1.0, method="toppra")
