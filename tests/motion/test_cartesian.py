"""Cartesian lines and arcs tracked by the chapter's controllers, FK-checked, or refused."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from kinframe.collision import default_scene
from kinframe.controllers import JointLimitDistance
from kinframe.ik import solve_ik
from kinframe.motion import (
    CONTROLLERS,
    CartesianPlanError,
    PathRefused,
    arc,
    arc_through,
    line,
    plan_cartesian,
)

#: A comfortable start posture per robot (the Panda fixture has its fingers locked).
START = {
    "rhino": np.array([0.0, -0.6, 1.2, -0.6, 0.0, 0.01]),
    "ur5": np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0]),
    "panda": np.array([0.0, -0.4, 0.0, -2.2, 0.0, 1.8, 0.8]),
}
ARMS = ["rhino", "ur5", "panda"]


def _dense_fk(robot, plan, per_step=10):
    """Tool poses by FK along the joint path, interpolated between the controller's steps."""
    poses = []
    for a, b in zip(plan.q[:-1], plan.q[1:], strict=True):
        for f in np.arange(per_step) / per_step:
            poses.append(robot.fk(pin.interpolate(robot.model, a, b, f)))
    poses.append(robot.fk(plan.q[-1]))
    return poses


def _distance_to_segment(p, a, b):
    u = b - a
    s = np.clip((p - a) @ u / (u @ u), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + s * u)))


@pytest.mark.parametrize("name", ARMS)
def test_a_20_cm_line_stays_within_the_tolerance_by_dense_fk(name, request):
    robot = request.getfixturevalue(name)
    q0 = START[name]
    T0 = robot.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += [0.0, 0.2, 0.0]
    plan = plan_cartesian(robot, line(T0, T1), q0, tolerance=1e-3)
    poses = _dense_fk(robot, plan)
    off = [_distance_to_segment(T[:3, 3], T0[:3, 3], T1[:3, 3]) for T in poses]
    assert max(off) <= 1e-3
    assert plan.deviation <= 1e-3
    assert plan.checked > len(plan.t)  # denser than the controller's steps
    assert np.linalg.norm(robot.fk(plan.q[-1])[:3, 3] - T1[:3, 3]) <= 1e-3
    assert plan.path.length == pytest.approx(0.2)
    # The quintic timing keeps the peak tool speed at the requested 5 cm/s.
    speed = np.linalg.norm(np.diff(plan.trajectory.x[:, :3], axis=0), axis=1) / np.diff(plan.t)
    assert speed.max() == pytest.approx(0.05, rel=0.05)


def test_a_coarse_step_violates_a_tight_tolerance(rhino):
    q0 = START["rhino"]
    T0 = rhino.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += [0.0, 0.2, 0.0]
    path = line(T0, T1)
    assert plan_cartesian(rhino, path, q0, tolerance=1e-4, rate=100).deviation <= 1e-4
    with pytest.raises(PathRefused) as refused:
        plan_cartesian(rhino, path, q0, tolerance=1e-4, rate=5)
    assert refused.value.reason == "deviation"
    assert 0.0 <= refused.value.s < 1.0
    assert "\n" not in str(refused.value)


@pytest.mark.parametrize("name", ARMS)
def test_an_arc_stays_on_its_circle(name, request):
    robot = request.getfixturevalue(name)
    q0 = START[name]
    T0 = robot.fk(q0)
    centre = T0[:3, 3] - [0.1, 0.0, 0.0]
    path = arc(T0, centre, [0.0, 0.0, 1.0], np.pi / 2)
    plan = plan_cartesian(robot, path, q0, tolerance=1e-3)
    assert path.length == pytest.approx(0.1 * np.pi / 2)
    for T in _dense_fk(robot, plan):
        r = T[:3, 3] - centre
        assert abs(np.hypot(r[0], r[1]) - 0.1) <= 1e-3
        assert abs(r[2]) <= 1e-3
    end = centre + np.array([0.0, 0.1, 0.0])
    assert np.linalg.norm(robot.fk(plan.q[-1])[:3, 3] - end) <= 1e-3


def test_arc_through_three_points_recovers_the_circle():
    centre = np.array([0.3, 0.1, 0.2])
    a, b, c = (centre + 0.1 * np.array([np.cos(t), np.sin(t), 0.0]) for t in (0.0, 0.5, 1.2))
    path = arc_through(a, b, c)
    np.testing.assert_allclose(path.centre, centre, atol=1e-12)
    assert path.angle == pytest.approx(1.2)
    np.testing.assert_allclose(path.position(1.0), c, atol=1e-12)


@pytest.mark.parametrize("name", ["ur5", "panda"])
@pytest.mark.parametrize("orientation", ["slerp", "hold"])
def test_orientation_is_slerped_or_held_within_the_tolerance(name, orientation, request):
    robot = request.getfixturevalue(name)
    q0 = START[name]
    T0 = robot.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += [0.0, 0.15, 0.05]
    T1[:3, :3] = T0[:3, :3] @ pin.exp3(np.array([0.0, 0.0, 0.4]))
    path = line(T0, T1, orientation=orientation)
    plan = plan_cartesian(robot, path, q0, angular_tolerance=5e-3)
    assert plan.angular_deviation <= 5e-3
    R_end = robot.fk(plan.q[-1])[:3, :3]
    goal = T1[:3, :3] if orientation == "slerp" else T0[:3, :3]
    assert np.linalg.norm(pin.log3(goal.T @ R_end)) <= 5e-3
    for s, q in zip(plan.s, plan.q, strict=True):
        R_ideal = T0[:3, :3] @ pin.exp3(s * pin.log3(T0[:3, :3].T @ goal))
        assert np.linalg.norm(pin.log3(R_ideal.T @ robot.fk(q)[:3, :3])) <= 5e-3


def _rhino_across_the_waist_axis(rhino):
    q0 = solve_ik(rhino, np.array([0.1, 0.0, 0.25]), q0=START["rhino"], method="dls").q
    T0 = rhino.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] = [-0.1, 0.0, 0.25]
    return line(T0, T1), q0


@pytest.mark.parametrize("controller", ["pinv", "nullspace"])
def test_a_line_through_the_base_singularity_is_refused(rhino, controller):
    path, q0 = _rhino_across_the_waist_axis(rhino)
    with pytest.raises(PathRefused) as refused:
        plan_cartesian(rhino, path, q0, controller=controller)
    error = refused.value
    assert error.reason == "singularity"
    # The waist axis is at s = 0.5; σmin falls below the threshold just before it.
    assert 0.4 < error.s < 0.5
    np.testing.assert_allclose(error.where, path.position(error.s))
    assert abs(error.where[0]) < 0.02


def test_a_singularity_robust_controller_meets_the_elbow_limit_there_instead(rhino):
    path, q0 = _rhino_across_the_waist_axis(rhino)
    with pytest.raises(PathRefused) as refused:
        plan_cartesian(rhino, path, q0, controller="sr")
    assert refused.value.reason == "joint_limit"
    assert "elbow" in refused.value.detail


@pytest.mark.parametrize("controller", ["pinv", "sr"])
def test_a_line_out_of_reach_is_refused_where_it_leaves_the_workspace(ur5, controller):
    q0 = START["ur5"]
    T0 = ur5.fk(q0)
    T1 = T0.copy()
    T1[0, 3] += 0.5
    with pytest.raises(PathRefused) as refused:
        plan_cartesian(ur5, line(T0, T1), q0, controller=controller)
    # The arm stretches out to the edge of its workspace, where it is singular too: pinv, which
    # watches σmin, may see either first (they meet within rounding; the 3.10 pure path sees the
    # singularity); sr, which does not, finds the edge.
    allowed = {"unreachable", "singularity"} if controller == "pinv" else {"unreachable"}
    assert refused.value.reason in allowed
    assert 0.3 < refused.value.s < 0.7
    assert refused.value.where[0] == pytest.approx(T0[0, 3] + 0.5 * refused.value.s)


def test_a_line_into_the_table_is_refused_as_colliding(rhino):
    q0 = START["rhino"]
    T0 = rhino.fk(q0)
    T1 = T0.copy()
    T1[2, 3] -= 0.2
    path = line(T0, T1)
    plan_cartesian(rhino, path, q0)  # reachable, and nothing to hit without a scene
    with pytest.raises(PathRefused) as refused:
        plan_cartesian(rhino, path, q0, scene=default_scene(rhino))
    error = refused.value
    assert error.reason == "collision"
    assert "table" in error.detail
    assert 0.0 < error.s < 1.0
    # The first contact is before the tool reaches the table top, within the padding and
    # the tool's own size.
    assert 0.0 < error.where[2] < 0.05


def test_the_nullspace_raises_manipulability_on_the_3r_without_moving_the_tip(planar_3r):
    q0 = np.array([0.3, 1.6, -1.2])
    T0 = planar_3r.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += [0.0, 0.3, 0.0]
    path = line(T0, T1)
    plain = plan_cartesian(planar_3r, path, q0, controller="pinv")
    climbed = plan_cartesian(
        planar_3r, path, q0, controller="nullspace", secondary="manipulability"
    )
    m_plain = plain.trajectory.metrics["manipulability"]
    m_climbed = climbed.trajectory.metrics["manipulability"]
    assert m_climbed.mean() > 1.2 * m_plain.mean()
    assert m_climbed[-1] > 1.2 * m_plain[-1]
    assert climbed.deviation <= 1e-3


def test_the_nullspace_centres_the_panda_joints_while_tracking(panda):
    q0 = np.array([0.5, -0.4, 0.9, -2.2, 0.6, 1.8, 0.8])
    T0 = panda.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += [0.0, 0.2, 0.0]
    path = line(T0, T1)
    centring = JointLimitDistance()

    def mean_centring(plan):
        return np.mean([centring.value(panda, q, None, "full") for q in plan.q])

    plain = plan_cartesian(panda, path, q0, controller="pinv")
    centred = plan_cartesian(panda, path, q0, controller="nullspace", secondary="centring")
    assert mean_centring(centred) > mean_centring(plain) + 0.0005
    assert centred.deviation <= 1e-3
    assert centred.angular_deviation <= 1e-2


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_every_controller_name_tracks_a_line(ur5, controller):
    q0 = START["ur5"]
    T0 = ur5.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += [0.0, 0.0, 0.2]
    plan = plan_cartesian(ur5, line(T0, T1), q0, controller=controller)
    assert plan.controller == controller
    assert plan.deviation <= 1e-3
    assert plan.sigma_min.shape == plan.t.shape


def test_invalid_requests_are_kinframe_errors(ur5):
    q0 = START["ur5"]
    T0 = ur5.fk(q0)
    T1 = T0.copy()
    T1[0, 3] += 0.1
    path = line(T0, T1)
    with pytest.raises(CartesianPlanError, match="unknown controller"):
        plan_cartesian(ur5, path, q0, controller="jacobian")
    with pytest.raises(CartesianPlanError, match="controller='nullspace'"):
        plan_cartesian(ur5, path, q0, controller="pinv", secondary="centring")
    with pytest.raises(CartesianPlanError, match="from the path's start"):
        plan_cartesian(ur5, path, np.zeros(6))
    with pytest.raises(CartesianPlanError, match="speed"):
        plan_cartesian(ur5, path, q0, speed=0.0)
    with pytest.raises(CartesianPlanError, match="zero"):
        arc(T0, T0[:3, 3] + [0.0, 0.0, 0.1], [0.0, 0.0, 1.0], 1.0)
