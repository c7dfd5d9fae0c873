"""Closed-form IK of the planar chains: 1R, RP, 2R (Figure 3.9), 3R and the Utah/MIT finger."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kinframe import KinframeError, load_robot
from kinframe.exceptions import ConfigurationError
from kinframe.ik import IKReason, Target
from kinframe.ik.analytic import (
    NoClosedFormError,
    PlanarSolver,
    planar_2r_ik_batch,
    two_link_ik,
)
from kinframe.ik.analytic.planar import FAMILY_SIZE, REL_TOL_BOUNDARY, planar_target
from kinframe.ik.analytic.rhino import rhino_target
from kinframe.ik.inputs import API_NAMES, IKInput, IKInputError
from kinframe.transforms import rotation_matrix

N_ROUND_TRIPS = 2000


@pytest.fixture(scope="module")
def robots():
    names = ("one_dof", "two_dof", "planar_2r", "planar_3r", "utah_mit_finger", "finger_on_arm")
    return {name: load_robot(name) for name in names}


def _wrapped(d: np.ndarray) -> np.ndarray:
    return (d + np.pi) % (2 * np.pi) - np.pi


def _contains(solutions, q, revolute, atol=1e-6) -> bool:
    return any(np.max(np.abs(np.where(revolute, _wrapped(s - q), s - q))) < atol for s in solutions)


def _revolute(robot) -> np.ndarray:
    return np.array([k == "revolute" for k in robot.joint_types()])


def _phi(T: np.ndarray) -> float:
    return math.atan2(T[1, 0], T[0, 0])


# -- FK round trips ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "name, with_phi",
    [
        ("one_dof", False),
        ("two_dof", False),
        ("planar_2r", False),
        ("planar_3r", True),
        ("utah_mit_finger", True),
    ],
)
def test_every_solution_reproduces_random_reachable_targets(robots, rng, name, with_phi):
    robot = robots[name]
    solver = PlanarSolver(robot)
    revolute = _revolute(robot)
    local = np.random.default_rng(rng.integers(1 << 32) + len(name))
    worst_position, worst_angle, counts = 0.0, 0.0, set()
    for _ in range(N_ROUND_TRIPS):
        q = robot.random_configuration(local)
        T = robot.fk(q)
        target = planar_target(T[:3, 3], _phi(T)) if with_phi else Target(T[:3, 3])
        result = solver.solve(target)
        assert result.success, result.message
        assert result.method == "analytic" and result.iterations == 0
        assert _contains(result.solutions, q, revolute)
        for s in result.solutions:
            assert robot.within_limits(s, tol=0.0)
            Ts = robot.fk(s)
            worst_position = max(worst_position, float(np.linalg.norm(Ts[:3, 3] - T[:3, 3])))
            worst_angle = max(worst_angle, abs(_wrapped(_phi(Ts) - _phi(T))))
        counts.add(len(result.solutions))
    assert worst_position < 1e-9
    if with_phi:
        assert worst_angle < 1e-9
    # A 1R and the RP (within its travel) have one solution, a 2R or 3R at most two.
    assert counts <= ({1} if name in ("one_dof", "two_dof") else {1, 2})


@given(
    theta1=st.floats(-math.pi, math.pi, allow_nan=False),
    theta2=st.floats(-math.pi, math.pi, allow_nan=False),
)
def test_2r_property_the_generating_configuration_is_a_solution(robots, theta1, theta2):
    robot = robots["planar_2r"]
    q = np.array([theta1, theta2])
    p = robot.position(q)
    result = PlanarSolver(robot).solve(Target(p))
    r = math.hypot(p[0], p[1])
    if r <= 1e-9:  # the base point of the l1 = l2 arm
        assert result.reason is IKReason.SINGULAR
        return
    assert result.success
    for s in result.solutions:
        assert np.linalg.norm(robot.position(s) - p) < 1e-9
    # Within rounding noise of the outer boundary the branches are one, with θ2 = 0; that
    # solution is still within 1e-6 rad of q.
    if r >= 2.0 - 2.0 * REL_TOL_BOUNDARY:
        assert len(result.solutions) == 1 and result.solutions[0][1] == 0.0
    assert _contains(result.solutions, q, _revolute(robot))


# -- Figure 3.9 -------------------------------------------------------------------------------
def test_figure_3_9_quantities_for_the_homework_2c_posture():
    # θ = (π/4, π/2) with l1 = l2 = 1 puts the endpoint at (0, √2).
    sol = two_link_ik(0.0, math.sqrt(2.0), 1.0, 1.0)
    assert sol.reason is None
    assert sol.r2 == pytest.approx(2.0)
    assert sol.c2 == pytest.approx(0.0, abs=1e-15)
    assert sol.s2 == pytest.approx((1.0, -1.0))
    assert sol.theta2 == pytest.approx((math.pi / 2, -math.pi / 2))
    assert sol.k1 == pytest.approx(1.0)
    assert sol.k2 == pytest.approx((1.0, -1.0))
    assert sol.alpha == pytest.approx((math.pi / 4, -math.pi / 4))
    assert sol.theta1 == pytest.approx((math.pi / 4, 3 * math.pi / 4))
    assert sol.labels == ("elbow-down", "elbow-up")


def test_figure_3_9_quantities_with_unequal_links():
    x, y, l1, l2 = 1.2, 0.5, 1.0, 0.8
    sol = two_link_ik(x, y, l1, l2)
    c2 = (1.69 - 1.0 - 0.64) / 1.6  # (r² − l1² − l2²) / (2 l1 l2)
    s2 = math.sqrt(1 - c2 * c2)
    k1 = l1 + l2 * c2
    assert sol.r2 == pytest.approx(1.69)
    assert sol.c2 == pytest.approx(c2)
    assert sol.k1 == pytest.approx(k1)
    assert sol.k2 == pytest.approx((l2 * s2, -l2 * s2))
    alpha = math.atan2(l2 * s2, k1)
    assert sol.theta1 == pytest.approx((math.atan2(y, x) - alpha, math.atan2(y, x) + alpha))
    for t1, t2, _ in sol.branches:  # Eqs. 3.15-3.18: both branches land on (x, y)
        assert l1 * math.cos(t1) + l2 * math.cos(t1 + t2) == pytest.approx(x)
        assert l1 * math.sin(t1) + l2 * math.sin(t1 + t2) == pytest.approx(y)


def test_figure_3_9_out_of_reach_reports_c2_beyond_one():
    sol = two_link_ik(2.5, 0.0, 1.0, 1.0)
    assert sol.reason is IKReason.OUT_OF_REACH
    assert sol.c2 == pytest.approx((6.25 - 2) / 2)
    assert sol.branches == []


def test_two_link_ik_rejects_non_positive_lengths():
    with pytest.raises(KinframeError, match="positive"):
        two_link_ik(1.0, 0.0, 0.0, 1.0)


# -- solution counts of section 3.4 -----------------------------------------------------------
def test_2r_has_two_solutions_strictly_inside_the_annulus(planar_2r):
    result = PlanarSolver(planar_2r).solve(Target([1.2, 0.5, 0.0]))
    assert len(result.solutions) == 2
    assert sorted(result.details["branches"]) == ["elbow-down", "elbow-up"]
    theta2 = sorted(s[1] for s in result.solutions)
    assert theta2[0] == pytest.approx(-theta2[1])


@pytest.mark.parametrize("angle", [0.0, 0.7, -2.4, math.pi])
def test_2r_has_one_solution_on_the_outer_boundary_with_theta2_zero(planar_2r, angle):
    p = 2.0 * np.array([math.cos(angle), math.sin(angle), 0.0])
    result = PlanarSolver(planar_2r).solve(Target(p))
    assert len(result.solutions) == 1
    (q,) = result.solutions
    assert q[1] == 0.0
    assert abs(_wrapped(q[0] - angle)) < 1e-12
    assert result.details["branches"] == ["outer boundary"]


def test_2r_is_out_of_reach_beyond_the_outer_boundary(planar_2r):
    solver = PlanarSolver(planar_2r)
    result = solver.solve(Target([2.0 + 1e-6, 0.0, 0.0]))
    assert not result.success and result.solutions == []
    assert result.reason is IKReason.OUT_OF_REACH
    assert result.position_error == math.inf
    # Within the 1e-9 m band the boundary solution is returned.
    assert len(solver.solve(Target([2.0 + 5e-10, 0.0, 0.0])).solutions) == 1


def test_2r_with_equal_links_is_singular_at_the_base(planar_2r):
    result = PlanarSolver(planar_2r).solve(Target([0.0, 0.0, 0.0]))
    assert result.solutions == []
    assert result.reason is IKReason.SINGULAR
    family = result.family
    assert len(family) == FAMILY_SIZE
    assert len({round(q[0], 9) for q in family}) == FAMILY_SIZE  # θ1 sweeps the circle
    for q in family:
        assert np.linalg.norm(planar_2r.position(q)) < 1e-12


def test_solutions_are_sorted_by_distance_to_q_ref(planar_2r):
    solver = PlanarSolver(planar_2r)
    target = Target([1.2, 0.5, 0.0])
    for branch in solver.solve(target).solutions:
        result = solver.solve(target, q_ref=branch + 0.01)
        assert np.allclose(result.solutions[0], branch)


# -- one_dof (homework 5) and two_dof (homework 6) --------------------------------------------
def test_one_dof_inverts_a_point_on_the_circle(robots):
    robot = robots["one_dof"]
    result = PlanarSolver(robot).solve(Target([math.cos(2.0), math.sin(2.0), 0.0]))
    assert [q[0] for q in result.solutions] == pytest.approx([2.0])


@pytest.mark.parametrize("radius", [1.0 + 2e-9, 1.0 - 2e-9, 0.5, 0.0])
def test_one_dof_is_out_of_reach_off_the_circle(robots, radius):
    result = PlanarSolver(robots["one_dof"]).solve(Target([0.0, radius, 0.0]))
    assert result.reason is IKReason.OUT_OF_REACH


def test_one_dof_accepts_points_within_the_tolerance(robots):
    result = PlanarSolver(robots["one_dof"]).solve(Target([0.0, 1.0 + 5e-10, 0.0]))
    assert result.success and result.position_error <= 5e-10 + 1e-15


def test_two_dof_slide_is_the_radius_minus_the_boom(robots):
    robot = robots["two_dof"]
    result = PlanarSolver(robot).solve(Target([0.3, 0.4, 0.0]))  # r = 0.5 m
    (q,) = result.solutions
    assert q == pytest.approx([math.atan2(0.4, 0.3), 0.5 - 0.25])


@pytest.mark.parametrize("radius", [0.2, 1.01])
def test_two_dof_is_out_of_reach_outside_the_annulus(robots, radius):
    result = PlanarSolver(robots["two_dof"]).solve(Target([radius, 0.0, 0.0]))
    assert result.reason is IKReason.OUT_OF_REACH
    assert "[0.25, 1]" in result.message


def test_two_dof_end_orientation_is_theta1(robots):
    solver = PlanarSolver(robots["two_dof"])
    angle = math.atan2(0.4, 0.3)
    assert solver.solve(planar_target([0.3, 0.4, 0.0], angle)).success
    result = solver.solve(planar_target([0.3, 0.4, 0.0], angle + 0.1))
    assert result.reason is IKReason.ORIENTATION_UNREACHABLE


# -- planar_3r and the Utah/MIT finger ---------------------------------------------------------
def test_3r_without_phi_is_singular_with_a_sampled_self_motion_family(planar_3r):
    p = np.array([1.1, 0.9, 0.0])
    result = PlanarSolver(planar_3r).solve(Target(p))
    assert result.solutions == []
    assert result.reason is IKReason.SINGULAR
    family = result.family
    assert len(family) > FAMILY_SIZE // 2
    for q in family:
        assert planar_3r.within_limits(q)
        assert np.linalg.norm(planar_3r.position(q) - p) < 1e-9
    phis = {round(_wrapped(float(np.sum(q))), 6) for q in family}
    assert len(phis) > FAMILY_SIZE // 2  # the family spans many end orientations


def test_3r_without_phi_is_out_of_reach_beyond_the_sum_of_the_links(planar_3r):
    result = PlanarSolver(planar_3r).solve(Target([2.5, 0.0, 0.0]))
    assert result.reason is IKReason.OUT_OF_REACH


def test_3r_phi_from_a_rotation_about_z(planar_3r):
    q = np.array([0.3, -0.8, 1.1])
    T = planar_3r.fk(q)
    result = PlanarSolver(planar_3r).solve(Target(T[:3, 3], rotation=T[:3, :3]))
    assert _contains(result.solutions, q, _revolute(planar_3r))
    assert result.orientation_error < 1e-12


def test_3r_rejects_a_tilted_rotation(planar_3r):
    tilt = rotation_matrix("x", 0.3)
    result = PlanarSolver(planar_3r).solve(Target([1.0, 0.5, 0.0], rotation=tilt))
    assert result.reason is IKReason.ORIENTATION_UNREACHABLE


def test_finger_reports_the_branch_outside_its_tight_limits(robots):
    robot = robots["utah_mit_finger"]
    q = np.array([0.5, 0.9, 0.6])
    T = robot.fk(q)
    result = PlanarSolver(robot).solve(planar_target(T[:3, 3], _phi(T)))
    assert len(result.solutions) == 1 and np.allclose(result.solutions[0], q)
    (rejected,) = result.details["rejected"]
    assert not robot.within_limits(rejected)
    assert result.details["violations"][0]  # names the joints and their limits
    # The rejected branch is a true solution of the kinematics, just outside the limits.
    assert np.linalg.norm(robot.fk(rejected) - T) < 1e-9


def test_finger_target_reachable_only_outside_the_limits(robots):
    robot = robots["utah_mit_finger"]
    q = np.array([0.2, -0.6, -0.4])  # hyper-extended: no human-like finger does this
    T = robot.fk(q)
    result = PlanarSolver(robot).solve(planar_target(T[:3, 3], _phi(T)))
    assert result.solutions == []
    assert result.reason is IKReason.OUTSIDE_LIMITS
    assert "finger_joint" in result.message
    assert result.details["rejected"]
    for s in result.details["rejected"]:
        assert np.linalg.norm(robot.fk(s) - T) < 1e-9


def test_finger_family_respects_the_limits(robots):
    robot = robots["utah_mit_finger"]
    p = robot.position(np.array([0.4, 0.8, 0.5]))
    result = PlanarSolver(robot).solve(Target(p))
    assert result.reason is IKReason.SINGULAR
    assert result.family
    for q in result.family:
        assert robot.within_limits(q)
        assert np.linalg.norm(robot.position(q) - p) < 1e-9


# -- batched 2R -------------------------------------------------------------------------------
def test_batch_agrees_with_the_scalar_solver(planar_2r, rng):
    solver = PlanarSolver(planar_2r)
    xy = rng.uniform(-2.3, 2.3, size=(10_000, 2))
    xy[:4] = [[2.0, 0.0], [0.0, -2.0], [0.0, 0.0], [3.0, 0.0]]  # boundaries, base, outside
    angles, valid = planar_2r_ik_batch(xy, 1.0, 1.0)
    assert angles.shape == (10_000, 2, 2) and valid.shape == (10_000, 2)
    assert (~valid).sum() > 1000 and valid.sum() > 1000  # both kinds are exercised
    for i in range(xy.shape[0]):
        result = solver.solve(Target(xy[i]))
        if not result.solutions:
            assert not valid[i].any() and np.isnan(angles[i]).all()
            continue
        assert valid[i].all()
        assert angles[i, 0, 1] <= 0.0 <= angles[i, 1, 1]  # [elbow-up, elbow-down]
        for branch in angles[i]:
            assert _contains(result.solutions, branch, np.array([True, True]), atol=1e-12)
        for s in result.solutions:
            assert _contains(angles[i], s, np.array([True, True]), atol=1e-12)


def test_batch_with_unequal_links_reaches_every_valid_target(rng):
    l1, l2 = 1.0, 0.6
    xy = rng.uniform(-1.7, 1.7, size=(5000, 2))
    angles, valid = planar_2r_ik_batch(xy, l1, l2)
    r = np.hypot(xy[:, 0], xy[:, 1])
    assert np.array_equal(valid[:, 0], (r >= 0.4) & (r <= 1.6))
    t1, t2 = angles[valid[:, 0]][..., 0], angles[valid[:, 0]][..., 1]
    x = l1 * np.cos(t1) + l2 * np.cos(t1 + t2)
    y = l1 * np.sin(t1) + l2 * np.sin(t1 + t2)
    target = xy[valid[:, 0]]
    assert np.max(np.abs(x - target[:, [0]])) < 1e-9 and np.max(np.abs(y - target[:, [1]])) < 1e-9


@pytest.mark.parametrize("shape", [(10,), (10, 3), (2, 2, 2)])
def test_batch_rejects_goals_that_are_not_n_by_2(shape):
    with pytest.raises(KinframeError, match=r"\(N, 2\)"):
        planar_2r_ik_batch(np.zeros(shape), 1.0, 1.0)


def test_batch_rejects_non_positive_lengths():
    with pytest.raises(KinframeError, match="positive"):
        planar_2r_ik_batch(np.zeros((3, 2)), 1.0, -1.0)


# -- error paths ------------------------------------------------------------------------------
def test_a_planar_solver_needs_a_supported_chain(robots):
    with pytest.raises(NoClosedFormError, match="RRRRRR"):
        PlanarSolver(robots["finger_on_arm"])


def test_a_planar_solver_rejects_pitch_and_roll(planar_2r):
    with pytest.raises(IKInputError, match="pitch and roll") as caught:
        PlanarSolver(planar_2r).solve(rhino_target([1.0, 0.5, 0.0], 0.3))
    assert "takes planar_target(position, phi) [rad] or a rotation about z" in str(caught.value)
    assert IKInput.PHI in caught.value.words
    assert "--rpy YAW [rad]" in caught.value.render({**API_NAMES, IKInput.PHI: "--rpy YAW"})


@pytest.mark.parametrize("phi", [0.0, 0.7, -2.5, math.pi, 1e6])
def test_planar_target_is_a_rotation_about_z_that_the_solver_reads_back(planar_3r, phi):
    target = planar_target([1.0, 0.5], phi)
    assert type(target) is Target and target.has_orientation
    np.testing.assert_allclose(target.position, [1.0, 0.5, 0.0])
    np.testing.assert_allclose(target.rotation, rotation_matrix("z", phi), atol=1e-15)
    solver = PlanarSolver(planar_3r)
    result = solver.solve(target)
    assert result.success and result.solutions
    for q in result.solutions:
        assert abs(_wrapped(solver.end_angle(q) - phi)) < 1e-9


@pytest.mark.parametrize("phi", [math.nan, math.inf, "north", None])
def test_planar_target_refuses_an_angle_that_is_not_a_finite_number(phi):
    with pytest.raises(KinframeError, match="planar_target: phi"):
        planar_target([1.0, 0.5], phi)


def test_planar_target_checks_its_position():
    with pytest.raises(IKInputError, match="a target position has 3 coordinates"):
        planar_target([1.0, 0.5, 0.0, 1.0], 0.0)


def test_a_3r_position_goal_needs_phi(planar_3r):
    result = PlanarSolver(planar_3r).solve(Target([1.5, 0.5, 0.0]))
    assert result.reason is IKReason.SINGULAR and result.needs is IKInput.PHI
    assert result.message == (
        "singular: infinitely many: a 3R chain is redundant for a position goal; "
        "give planar_target(position, phi)"
    )
    assert result.describe({**API_NAMES, IKInput.PHI: "--rpy YAW"}).endswith("give --rpy YAW")


def test_a_target_off_the_plane_is_out_of_reach(planar_2r):
    result = PlanarSolver(planar_2r).solve(Target([1.0, 0.5, 0.1]))
    assert result.reason is IKReason.OUT_OF_REACH and "plane z = 0" in result.message


def test_solve_needs_a_target(planar_2r):
    with pytest.raises(KinframeError, match="Target"):
        PlanarSolver(planar_2r).solve(np.array([1.0, 0.5, 0.0]))


def test_solve_checks_q_ref(planar_2r):
    with pytest.raises(ConfigurationError):
        PlanarSolver(planar_2r).solve(Target([1.0, 0.5, 0.0]), q_ref=np.zeros(3))


def test_3r_with_phi_can_put_the_wrist_out_of_reach(planar_3r):
    # Reaching out along +x while the last link points along +y leaves the wrist 2.38 m out.
    result = PlanarSolver(planar_3r).solve(planar_target([2.3, 0.0, 0.0], math.pi / 2))
    assert result.reason is IKReason.OUT_OF_REACH and "(wrist point)" in result.message


def test_finger_family_outside_the_limits(robots):
    robot = robots["utah_mit_finger"]
    p = robot.position(np.array([0.2, -0.6, -0.4]))  # hyper-extended
    result = PlanarSolver(robot).solve(Target(p))
    assert result.solutions == []
    assert result.reason is IKReason.OUTSIDE_LIMITS
    assert result.family == []
