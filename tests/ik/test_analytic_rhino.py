"""Closed-form IK of the Rhino XR 5-DOF arm (homework 9)."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pinocchio as pin
import pytest

from kinframe import KinframeError, Robot
from kinframe.ik import IKReason, Target
from kinframe.ik.analytic import (
    NoClosedFormError,
    RhinoXRSolver,
    analytic_solver,
    gripper_pitch_roll,
)
from kinframe.ik.analytic.planar import FAMILY_SIZE
from kinframe.ik.analytic.rhino import (
    ORIENTATION_RESIDUAL_TOL,
    RhinoTarget,
    nearest_reachable_rotation,
    pitch_roll_rotation,
    rhino_target,
)
from kinframe.ik.inputs import IKInput
from kinframe.registry import urdf_dir

ARM = slice(0, 5)  # waist .. wrist_roll; q[5] is the gripper


@pytest.fixture(scope="module")
def solver(rhino):
    return RhinoXRSolver(rhino)


def _wrapped(d):
    return (d + np.pi) % (2 * np.pi) - np.pi


def _contains(solutions, q, atol=1e-6):
    return any(np.max(np.abs(_wrapped(s[ARM] - q[ARM]))) < atol for s in solutions)


def _rotation_angle(A, B):
    return float(np.linalg.norm(pin.log3(A.T @ B)))


def _round_trips(robot, solver, rng, n):
    counts = {}
    for _ in range(n):
        q = robot.random_configuration(rng)
        T = robot.fk(q)
        pitch, roll = gripper_pitch_roll(robot, q)
        q_ref = robot.neutral()
        q_ref[5] = q[5]
        result = solver.solve(rhino_target(T[:3, 3], pitch, roll), q_ref=q_ref)
        assert result.success, result.message
        assert _contains(result.solutions, q)
        for s in result.solutions:
            assert robot.within_limits(s, tol=0.0)
            assert s[5] == q[5]  # the gripper keeps q_ref
            assert np.linalg.norm(robot.fk(s) - T) < 1e-9
        counts[len(result.solutions)] = counts.get(len(result.solutions), 0) + 1
    return counts


def test_every_solution_reproduces_random_reachable_poses(rhino, solver, rng):
    counts = _round_trips(rhino, solver, rng, 2000)
    assert set(counts) <= {1, 2, 3, 4} and 4 in counts


def test_the_dh_lengths_are_read_from_the_model(solver):
    dh = solver.dh
    assert (dh.d1, dh.a1, dh.a2, dh.a3, dh.a4, dh.d5) == pytest.approx(
        (0.2604, 0.0, 0.2286, 0.2286, 0.0095, 0.1683)
    )


def test_an_edited_urdf_keeps_working(tmp_path, rng):
    text = (urdf_dir() / "rhino_xr.urdf").read_text()
    # A displaced, turned base; a taller, offset shoulder; a longer upper arm; a shorter,
    # rolled tool.
    edits = [
        (r'(<joint name="waist".*?)<origin xyz="0 0 0" rpy="0 0 0"/>',
         r'\1<origin xyz="0.1 -0.2 0.05" rpy="0 0 0.5"/>'),
        (r'(<joint name="shoulder".*?)<origin xyz="0 0 0.2604"',
         r'\1<origin xyz="0.02 0 0.3"'),
        (r'(<joint name="elbow".*?)<origin xyz="0.2286 0 0"', r'\1<origin xyz="0.25 0 0"'),
        (r'(<joint name="tool_joint".*?)<origin xyz="0 0 0.1683" rpy="0 0 0"/>',
         r'\1<origin xyz="0 0 0.15" rpy="0 0 0.3"/>'),
    ]  # fmt: skip
    for pattern, replacement in edits:
        text, count = re.subn(pattern, replacement, text, count=1, flags=re.S)
        assert count == 1, pattern
    path = tmp_path / "rhino_xr.urdf"
    path.write_text(text)
    robot = Robot.from_urdf(path, default_frame="tool")
    edited = analytic_solver(robot)
    assert isinstance(edited, RhinoXRSolver)
    dh = edited.dh
    assert (dh.d1, dh.a1, dh.a2, dh.d5, dh.roll_offset) == pytest.approx(
        (0.3, 0.02, 0.25, 0.15, 0.3)
    )
    _round_trips(robot, edited, rng, 300)


def test_a_rhino_structure_under_other_names_is_detected(tmp_path, rng):
    # The solver is picked by the chain's structure, not by the robot's or the joints' names.
    text = (
        (urdf_dir() / "rhino_xr.urdf")
        .read_text()
        .replace('<robot name="rhino_xr">', '<robot name="my_five_joint_arm">')
    )
    for k, joint in enumerate(("waist", "shoulder", "elbow", "wrist_pitch", "wrist_roll")):
        text = text.replace(f'<joint name="{joint}"', f'<joint name="axis_{k + 1}"')
    path = tmp_path / "my_five_joint_arm.urdf"
    path.write_text(text)
    robot = Robot.from_urdf(path, default_frame="tool")
    assert robot.name == "my_five_joint_arm"
    solver = analytic_solver(robot)
    assert isinstance(solver, RhinoXRSolver)
    _round_trips(robot, solver, rng, 100)


# -- pitch and roll ---------------------------------------------------------------------------
def test_pitch_and_roll_at_home(rhino):
    pitch, roll = gripper_pitch_roll(rhino, rhino.neutral())
    assert pitch == pytest.approx(math.pi / 2)  # the tool points straight down
    assert roll == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    "wrist_pitch, expected",
    [(-math.pi / 2, 0.0), (-math.pi, -math.pi / 2), (-math.pi / 4, math.pi / 4)],
)
def test_pitch_is_the_approach_angle_below_the_horizontal(rhino, wrist_pitch, expected):
    q = np.array([0.7, 0.0, 0.0, 0.0, 0.0, 0.0])
    q[3] = wrist_pitch  # θ234 = wrist_pitch with the arm horizontal
    approach = rhino.fk(q)[:3, 2]
    outward = np.array([math.cos(0.7), math.sin(0.7), 0.0])
    below = math.atan2(-approach[2], float(approach @ outward))
    assert below == pytest.approx(expected)
    assert gripper_pitch_roll(rhino, q)[0] == pytest.approx(expected)


def test_a_positive_shoulder_lowers_the_arm(rhino):
    q = rhino.neutral()
    z0 = rhino.position(q, "forearm")[2]
    q[1] = 0.3
    assert rhino.position(q, "forearm")[2] < z0


def test_roll_turns_the_tool_about_the_approach_axis(rhino):
    q = rhino.neutral()
    q[4] = 0.8
    assert gripper_pitch_roll(rhino, q)[1] == pytest.approx(0.8)
    # At home the approach axis points down, so a positive roll turns the tool x axis
    # clockwise seen from above.
    T = rhino.fk(q)
    assert T[:3, 0] == pytest.approx([math.cos(0.8), -math.sin(0.8), 0.0], abs=1e-12)


def test_pitch_roll_rotation_matches_fk(rhino, rng):
    for _ in range(200):
        q = rhino.random_configuration(rng)
        T = rhino.fk(q)
        pitch, roll = gripper_pitch_roll(rhino, q)
        u = T[:2, 3] / np.linalg.norm(T[:2, 3])
        assert _rotation_angle(pitch_roll_rotation(u, pitch, roll), T[:3, :3]) < 1e-9


# -- branch counts ----------------------------------------------------------------------------
def test_four_branches_for_a_target_above_the_base(rhino, solver):
    p = np.array([0.06, 0.08, 0.5])
    result = solver.solve(rhino_target(p, math.pi / 2, 0.3))
    assert sorted(result.details["branches"]) == [
        "back/elbow-down",
        "back/elbow-up",
        "front/elbow-down",
        "front/elbow-up",
    ]
    front = math.atan2(0.08, 0.06)
    for q, branch in zip(result.solutions, result.details["branches"], strict=True):
        expected_waist = front if branch.startswith("front") else front - math.pi
        assert q[0] == pytest.approx(expected_waist)
        assert rhino.position(q) == pytest.approx(p, abs=1e-12)
        assert gripper_pitch_roll(rhino, q) == pytest.approx((math.pi / 2, 0.3))
        assert _elbow_above_the_line(rhino, q) == branch.endswith("elbow-up")


def _elbow_above_the_line(robot, q) -> bool:
    frames = robot.frame_placements(q)
    shoulder, elbow, wrist = (frames[f][:3, 3] for f in ("upper_arm", "forearm", "wrist_link"))
    line = wrist - shoulder
    horizontal = np.array([line[0], line[1], 0.0])
    # The normal to the line in the vertical plane of the arm that points up.
    up = np.array([0.0, 0.0, 1.0]) * (horizontal @ horizontal) - horizontal * line[2]
    return float((elbow - shoulder) @ up) > 0


def test_the_limits_decide_how_many_branches_remain(rhino, solver):
    # Straight ahead along +x, the back branches need the waist at ±π, outside ±2.97 rad.
    p = np.array([0.1, 0.0, 0.5])
    result = solver.solve(rhino_target(p, math.pi / 2, 0.0))
    assert sorted(result.details["branches"]) == ["front/elbow-down", "front/elbow-up"]
    assert sorted(result.details["rejected_branches"]) == ["back/elbow-down", "back/elbow-up"]
    for q, why in zip(result.details["rejected"], result.details["violations"], strict=True):
        assert any(v.startswith("waist=") for v in why)
        assert np.linalg.norm(rhino.position(q) - p) < 1e-12  # true solutions, outside limits


def test_every_branch_outside_the_limits(rhino, solver):
    p = np.array([0.25, 0.1, 0.3])
    result = solver.solve(rhino_target(p, 0.3, 0.0))
    assert result.solutions == []
    assert result.reason is IKReason.OUTSIDE_LIMITS
    assert len(result.details["rejected"]) == 4
    for q in result.details["rejected"]:
        assert not rhino.within_limits(q)
        assert np.linalg.norm(rhino.position(q) - p) < 1e-12


def test_far_targets_are_out_of_reach(solver):
    result = solver.solve(rhino_target([2.0, 0.0, 0.3], 0.0, 0.0))
    assert result.reason is IKReason.OUT_OF_REACH and result.solutions == []
    family = solver.solve(Target([2.0, 0.0, 0.3]))
    assert family.reason is IKReason.OUT_OF_REACH


def test_solutions_are_sorted_by_distance_to_q_ref(solver):
    target = rhino_target([0.06, 0.08, 0.5], math.pi / 2, 0.3)
    for branch in solver.solve(target).solutions:
        best = solver.solve(target, q_ref=branch + 0.01).solutions[0]
        assert np.allclose(best[ARM], branch[ARM])


# -- orientation goals ------------------------------------------------------------------------
def test_a_reachable_rotation_is_solved_exactly(rhino, solver, rng):
    for _ in range(200):
        q = rhino.random_configuration(rng)
        T = rhino.fk(q)
        result = solver.solve(Target.from_transform(T), q_ref=q)
        assert result.success
        assert result.details["orientation_residual"] < 1e-12
        assert _contains(result.solutions, q)
        assert result.orientation_error < 1e-9


def _tilted(T: np.ndarray, angle: float) -> np.ndarray:
    """The rotation of T with its approach axis turned out of the arm's plane by ``angle``."""
    p, R = T[:3, 3], T[:3, :3]
    normal = np.cross([0.0, 0.0, 1.0], [p[0], p[1], 0.0])
    normal /= np.linalg.norm(normal)
    axis = np.cross(R[:, 2], normal)
    return pin.exp3(axis / np.linalg.norm(axis) * angle) @ R


def test_an_unreachable_rotation_uses_the_nearest_reachable_one(rhino, solver):
    q = np.array([0.4, -0.6, 0.9, 0.5, 0.7, 0.0])
    T = rhino.fk(q)
    goal = _tilted(T, 0.2)
    result = solver.solve(Target(T[:3, 3], rotation=goal), q_ref=q)
    assert result.solutions == [] and not result.success
    assert result.reason is IKReason.ORIENTATION_UNREACHABLE
    assert result.details["orientation_residual"] == pytest.approx(0.2, abs=1e-12)
    assert _contains(result.details["nearest"], q)
    # The nearest solution to q_ref is offered as best, never as a solution.
    assert result.best is result.details["nearest"][0] and _contains([result.best], q)
    for s in result.details["nearest"]:
        assert _rotation_angle(rhino.fk(s)[:3, :3], T[:3, :3]) < 1e-9
        assert _rotation_angle(rhino.fk(s)[:3, :3], goal) == pytest.approx(0.2, abs=1e-9)


def test_the_nearest_rotation_is_nearer_than_any_other_reachable_one(rhino, rng):
    q = np.array([-0.9, -0.8, 0.6, 0.9, -0.4, 0.0])
    T = rhino.fk(q)
    goal = _tilted(T, 0.5)
    u = T[:2, 3] / np.linalg.norm(T[:2, 3])
    nearest, residual = nearest_reachable_rotation(goal, u)
    assert _rotation_angle(nearest, goal) == pytest.approx(residual)
    for pitch, roll in rng.uniform(-math.pi, math.pi, size=(2000, 2)):
        assert _rotation_angle(pitch_roll_rotation(u, pitch, roll), goal) >= residual - 1e-12


def test_an_approach_along_the_plane_normal_is_a_quarter_turn_away(rhino):
    u = np.array([1.0, 0.0])
    goal = pin.utils.rotate("x", math.pi / 2)  # approach axis along −y, normal to the x–z plane
    nearest, residual = nearest_reachable_rotation(goal, u)
    assert residual == pytest.approx(math.pi / 2)
    assert abs(nearest[1, 2]) < 1e-12  # the approach axis is back in the plane


def test_a_tiny_residual_is_accepted_and_reported(rhino, solver):
    q = np.array([0.4, -0.6, 0.9, 0.5, 0.7, 0.0])
    T = rhino.fk(q)
    result = solver.solve(Target(T[:3, 3], rotation=_tilted(T, 1e-8)), q_ref=q)
    assert result.success
    assert result.details["orientation_residual"] == pytest.approx(1e-8, rel=1e-6)
    assert result.details["orientation_residual"] < ORIENTATION_RESIDUAL_TOL
    assert result.orientation_error == pytest.approx(1e-8, rel=1e-3)


# -- redundancy and the waist singularity -----------------------------------------------------
def test_a_position_goal_is_singular_with_a_family_over_pitch(rhino, solver):
    q_ref = rhino.neutral()
    q_ref[4] = 0.25
    p = np.array([0.3, 0.1, 0.2])
    result = solver.solve(Target(p), q_ref=q_ref)
    assert result.reason is IKReason.SINGULAR
    family = result.family
    assert len(family) >= FAMILY_SIZE // 4
    pitches = set()
    for q in family:
        assert rhino.within_limits(q)
        assert np.linalg.norm(rhino.position(q) - p) < 1e-12
        assert q[4] == 0.25  # without a roll the wrist roll keeps q_ref
        pitches.add(round(gripper_pitch_roll(rhino, q)[0], 6))
    assert len(pitches) > 3


def test_without_roll_the_wrist_roll_keeps_q_ref(rhino, solver):
    q_ref = rhino.neutral()
    q_ref[4] = -1.1
    result = solver.solve(rhino_target([0.06, 0.08, 0.5], math.pi / 2), q_ref=q_ref)
    assert len(result.solutions) == 4
    assert all(q[4] == -1.1 for q in result.solutions)
    assert result.orientation_error < 1e-9  # the approach axis is met


def test_on_the_waist_axis_the_waist_comes_from_q_ref(rhino, solver):
    q_ref = rhino.neutral()
    q_ref[0] = 0.4
    p = np.array([0.0, 0.0, 0.7])
    result = solver.solve(rhino_target(p, -math.pi / 2, 0.2), q_ref=q_ref)
    assert result.success and result.details["waist_singular"]
    for q in result.solutions:
        assert q[0] == pytest.approx(0.4)
        assert np.linalg.norm(rhino.position(q) - p) < 1e-12
        assert gripper_pitch_roll(rhino, q) == pytest.approx((-math.pi / 2, 0.2))


def test_on_the_waist_axis_a_rotation_turns_the_waist_into_its_plane(rhino, solver):
    q = np.array([1.1, -1.6, 0.8, -0.3, 0.4, 0.0])
    T = rhino.fk(q)
    # Put the same orientation on the waist axis: only the position changes.
    result = solver.solve(Target([0.0, 0.0, 0.6], rotation=T[:3, :3]))
    assert result.details["waist_singular"]
    assert result.details["orientation_residual"] < 1e-12
    for s in result.solutions:
        assert _rotation_angle(rhino.fk(s)[:3, :3], T[:3, :3]) < 1e-9


# -- error paths ------------------------------------------------------------------------------
def test_rotation_and_pitch_together_are_rejected():
    with pytest.raises(KinframeError, match="not both"):
        RhinoTarget([0.3, 0.0, 0.2], rotation=np.eye(3), pitch=0.1)


def test_rhino_target_round_trips_pitch_and_roll(rhino, solver, rng):
    for _ in range(20):
        q = rhino.random_configuration(rng)
        pitch, roll = gripper_pitch_roll(rhino, q)
        target = rhino_target(rhino.position(q), pitch, roll)
        assert isinstance(target, Target) and target.rotation is None and target.has_orientation
        assert (target.pitch, target.roll) == (pitch, roll)
        result = solver.solve(target, q_ref=q)
        assert result.success and result.best is result.solutions[0]
        for s in result.solutions:
            assert gripper_pitch_roll(rhino, s) == pytest.approx((pitch, roll), abs=1e-9)
    assert rhino_target([0.3, 0.0, 0.2]).has_orientation is False
    assert rhino_target([0.3, 0.0, 0.2], roll=0.4).pitch is None


@pytest.mark.parametrize(
    "pitch, roll, message",
    [
        (math.nan, 0.0, "pitch must be finite"),
        (0.1, math.inf, "roll must be finite"),
        ("up", None, "pitch is an angle"),
    ],
)
def test_rhino_target_refuses_angles_that_are_not_finite_numbers(pitch, roll, message):
    with pytest.raises(KinframeError, match=f"rhino_target: {message}"):
        rhino_target([0.3, 0.0, 0.2], pitch, roll)


def test_a_pitch_free_goal_needs_the_pitch(solver):
    result = solver.solve(rhino_target([0.3, 0.1, 0.2], roll=0.2))
    assert result.reason is IKReason.SINGULAR and result.needs is IKInput.PITCH
    assert result.message.endswith("give rhino_target(position, pitch)")


def test_a_frame_off_the_tool_chain_has_no_rhino_solver(rhino):
    with pytest.raises(NoClosedFormError, match="expected 5 revolute joints"):
        RhinoXRSolver(rhino, "forearm")
    assert analytic_solver(rhino, "forearm") is None


def test_the_rhino_solver_needs_a_rhino_chain(planar_2r):
    with pytest.raises(NoClosedFormError, match="not a Rhino XR chain"):
        RhinoXRSolver(planar_2r, "tool")


def _edited_rhino(tmp_path, pattern, replacement):
    text = (urdf_dir() / "rhino_xr.urdf").read_text()
    text, count = re.subn(pattern, replacement, text, count=1, flags=re.S)
    assert count == 1, pattern
    path = tmp_path / "rhino_xr.urdf"
    path.write_text(text)
    return Robot.from_urdf(path, default_frame="tool")


@pytest.mark.parametrize(
    "pattern, replacement, message",
    [
        (
            r'(<joint name="shoulder".*?)rpy="-1.5707963267948966 0 0"',
            r'\1rpy="-1.2 0 0"',
            "'shoulder' must be placed with Rx",
        ),
        (
            r'(<joint name="elbow".*?)<origin xyz="0.2286 0 0"',
            r'\1<origin xyz="0.2286 0.01 0"',
            "'elbow' is offset sideways",
        ),
        (
            r'(<joint name="tool_joint".*?)<origin xyz="0 0 0.1683"',
            r'\1<origin xyz="0.01 0 0.1683"',
            "must sit on the wrist-roll axis",
        ),
        (
            r'(<joint name="elbow".*?)<origin xyz="0.2286 0 0"',
            r'\1<origin xyz="0 0 0"',
            "positive lengths",
        ),
    ],
)
def test_a_model_off_the_dh_structure_is_refused(tmp_path, pattern, replacement, message):
    robot = _edited_rhino(tmp_path, pattern, replacement)
    with pytest.raises(NoClosedFormError, match=message):
        RhinoXRSolver(robot)
    assert analytic_solver(robot) is None


def test_a_folded_elbow_is_singular_only_where_the_limits_allow_it(tmp_path, solver):
    # Pointing down with the wrist pitch axis on the shoulder axis: a2 = a3, so the elbow can
    # fold back (θ3 = π) with any shoulder angle.
    dh = solver.dh
    p = np.array([dh.a4, 0.0, dh.d1 - dh.d5])
    target = rhino_target(p, math.pi / 2, 0.0)
    limited = solver.solve(target)
    assert limited.reason is IKReason.OUTSIDE_LIMITS  # the elbow stops at ±2.36 rad
    assert limited.family == []
    robot = _edited_rhino(
        tmp_path,
        r'(<joint name="elbow".*?)<limit lower="-2.36" upper="2.36"',
        r'\1<limit lower="-3.1416" upper="3.1416"',
    )
    folded = RhinoXRSolver(robot).solve(target)
    assert folded.reason is IKReason.SINGULAR
    assert len(folded.family) >= 3
    for q in folded.family:
        assert robot.within_limits(q)
        assert np.linalg.norm(robot.position(q) - p) < 1e-12
        assert gripper_pitch_roll(robot, q) == pytest.approx((math.pi / 2, 0.0), abs=1e-9)


# -- absurd angles and the FK check -----------------------------------------------------------
def _pose_with_pitch(rhino, pitch):
    """A configuration within the limits whose gripper pitch is ``pitch`` (wrapped) [rad]."""
    # Front branch, arm in its vertical plane: θ234 = pitch − π/2 (module docstring).
    theta234 = math.atan2(math.sin(pitch), math.cos(pitch)) - math.pi / 2
    for theta2 in np.linspace(-2.2, 0.7, 30):
        for theta3 in np.linspace(-2.2, 2.2, 45):
            q = np.array([0.4, theta2, theta3, theta234 - theta2 - theta3, 0.0, 0.0])
            # The pitch is measured from the direction toward the tool point: keep poses whose
            # tool point lies in front of the waist axis, where it is θ234 + π/2.
            if rhino.within_limits(q) and gripper_pitch_roll(rhino, q)[0] == pytest.approx(
                theta234 + math.pi / 2
            ):
                return q
    raise AssertionError(f"no test pose with pitch {pitch}")


@pytest.mark.parametrize(
    ("pitch", "roll"), [(1e308, 0.0), (-1e308, 1e300), (1e17, -1e17), (7.5, 1e16 + 0.3)]
)
def test_huge_angles_are_wrapped_and_every_solution_passes_fk(rhino, solver, pitch, roll):
    q = _pose_with_pitch(rhino, pitch)
    q[4] = math.atan2(math.sin(roll), math.cos(roll))  # the roll the huge value stands for
    p = rhino.position(q)
    result = solver.solve(rhino_target(p, pitch, roll))
    assert result.success, result.reason
    assert _contains(result.solutions, q)
    for s in result.solutions:
        assert np.linalg.norm(rhino.position(s) - p) < 1e-9
        got_pitch, got_roll = gripper_pitch_roll(rhino, s)
        # Equal as angles: sin and cos of the huge values are exact in libm.
        for got, want in ((got_pitch, pitch), (got_roll, roll)):
            assert math.cos(got) == pytest.approx(math.cos(want), abs=1e-9)
            assert math.sin(got) == pytest.approx(math.sin(want), abs=1e-9)
    assert result.position_error < 1e-9 and result.orientation_error < 1e-9


class _MiscomputedSolver(RhinoXRSolver):
    """A closed form with a bug in the elbow-positive branches (θ3 off by 0.05 rad)."""

    def _config(self, q_ref, angles, theta2, theta3):
        q = super()._config(q_ref, angles, theta2, theta3)
        if theta3 > 0:
            q[2] += 0.05
        return q


def test_a_branch_that_fails_its_fk_check_is_never_returned(rhino):
    p = np.array([0.25, 0.0, 0.4])
    target = rhino_target(p, math.pi / 2, 0.3)
    honest = RhinoXRSolver(rhino).solve(target)
    result = _MiscomputedSolver(rhino).solve(target)
    assert 0 < len(result.solutions) < len(honest.solutions)
    for s in result.solutions + result.details["rejected"]:
        assert np.linalg.norm(rhino.position(s) - p) < 1e-9
    unverified = result.details["unverified"]
    assert unverified and all(miss > 1e-3 for _, miss, _ in unverified)
    assert result.position_error < 1e-9


def test_every_branch_failing_its_fk_check_is_no_solution(rhino):
    class Broken(RhinoXRSolver):
        def _config(self, q_ref, angles, theta2, theta3):
            q = super()._config(q_ref, angles, theta2, theta3)
            q[1] += 0.1
            return q

    result = Broken(rhino).solve(rhino_target([0.25, 0.0, 0.4], math.pi / 2, 0.3))
    assert result.solutions == []
    assert result.reason is IKReason.NOT_CONVERGED
    assert re.match(r"did not converge: none of the closed form's 4 branch\(es\)", result.message)
    assert "passes its FK check" in result.message


def test_cli_huge_pitch_answers_as_its_wrapped_value(capsys):
    from kinframe.cli import EXIT_ERROR, EXIT_UNREACHABLE, main

    def run(*argv):
        try:
            code = main(["ik", "rhino_xr", "--target", "0.3", "0.1", "0.2", *argv, "--json"])
        except SystemExit as exc:  # refused by the argument parser
            code = exc.code
        out, err = capsys.readouterr()
        return code, out, err

    # The case: 1e308 rad is 2.6710 rad as an angle, where this point is out of reach.
    code, out, _ = run("--pitch", "1e308", "--roll", "0")
    wrapped = math.atan2(math.sin(1e308), math.cos(1e308))
    code_wrapped, out_wrapped, _ = run("--pitch", repr(wrapped), "--roll", "0")
    assert code == code_wrapped == EXIT_UNREACHABLE
    assert json.loads(out)["solutions"] == json.loads(out_wrapped)["solutions"] == []
    # A huge pitch whose angle reaches the point: every answer hits it.
    code, out, _ = run("--pitch", "1e17", "--roll", "1e300", "--all")
    data = json.loads(out)
    if code == 0:
        for position in data["fk_positions"]:
            assert np.linalg.norm(np.array(position) - [0.3, 0.1, 0.2]) < 1e-9
        assert data["position_error"] < 1e-9
    else:
        assert code == EXIT_UNREACHABLE and data["solutions"] == []
    for value in ("nan", "inf", "-inf"):
        code, _out, err = run(f"--pitch={value}", "--roll", "0")
        assert code == EXIT_ERROR  # refused in one line
        (line,) = err.strip().splitlines()
        assert "finite" in line and "Traceback" not in err
