"""Roger-the-Crab (homework 8): vergence triangulation, arm IK, look and touch."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinframe import FrameNotFoundError, KinframeError, Robot, load_robot
from kinframe.exceptions import ConfigurationError
from kinframe.ik import IKReason, Target
from kinframe.ik.analytic import (
    NoClosedFormError,
    RogerArmSolver,
    VergenceError,
    eyes_to_point,
    look_and_touch,
    point_to_eyes,
)


@pytest.fixture(scope="module")
def roger():
    return load_robot("roger")


def _eye_centres(roger):
    q = roger.neutral()
    return roger.position(q, "left_eye")[:2], roger.position(q, "right_eye")[:2]


def test_triangulation_finds_a_known_point(roger):
    point = np.array([0.6, 0.2])
    left, right = _eye_centres(roger)
    angles = [math.atan2(*(point - c)[::-1]) for c in (left, right)]
    assert eyes_to_point(roger, angles) == pytest.approx(point, abs=1e-12)


def test_triangulation_with_the_baseline_of_the_model(roger):
    # Symmetric vergence: both eyes turn inward by β; the feature is at x = (b / 2) / tan β.
    left, right = _eye_centres(roger)
    baseline = float(np.linalg.norm(left - right))
    beta = 0.1
    point = eyes_to_point(roger, [-beta, beta])
    assert point == pytest.approx([baseline / 2 / math.tan(beta), 0.0], abs=1e-12)


def test_point_to_eyes_inverts_eyes_to_point(roger, rng):
    points = np.column_stack((rng.uniform(0.1, 2.0, 500), rng.uniform(-1.5, 1.5, 500)))
    for point in points:
        angles = point_to_eyes(roger, point)
        assert np.all(np.abs(angles) <= math.pi / 2)
        assert eyes_to_point(roger, angles) == pytest.approx(point, abs=1e-9)


def test_parallel_gaze_raises(roger):
    with pytest.raises(VergenceError, match="parallel") as info:
        eyes_to_point(roger, [0.2, 0.2])
    assert info.value.eye_angles.tolist() == [0.2, 0.2]


def test_diverging_gaze_raises(roger):
    with pytest.raises(VergenceError, match="diverge"):
        eyes_to_point(roger, [0.3, -0.3])


def test_eye_angles_must_be_two_finite_numbers(roger):
    with pytest.raises(ConfigurationError, match="two pan angles"):
        eyes_to_point(roger, [0.1, 0.2, 0.3])
    with pytest.raises(ConfigurationError):
        eyes_to_point(roger, [0.1, math.nan])


def test_an_eye_cannot_fixate_a_point_behind_it(roger):
    with pytest.raises(VergenceError, match="outside"):
        point_to_eyes(roger, [-0.5, 0.0])


def test_an_eye_cannot_fixate_its_own_centre(roger):
    left, _ = _eye_centres(roger)
    with pytest.raises(VergenceError, match="at the eye"):
        point_to_eyes(roger, left)


def test_point_to_eyes_checks_the_point(roger):
    with pytest.raises(KinframeError, match=r"\(x, y\)"):
        point_to_eyes(roger, [1.0])


@pytest.mark.parametrize("arm", ["left", "right"])
def test_arm_solver_round_trips(roger, rng, arm):
    solver = RogerArmSolver(roger, arm)
    hand = f"{arm}_hand"
    arm_idx = solver.q_indices
    assert [roger.joint_names[i] for i in arm_idx] == [f"{arm}_shoulder", f"{arm}_elbow"]
    for _ in range(1000):
        q = roger.random_configuration(rng)
        p = roger.position(q, hand)
        result = solver.solve(Target(p), q_ref=q)
        assert result.success
        assert np.allclose(result.solutions[0], q, atol=1e-6)  # q_ref is the best solution
        for s in result.solutions:
            assert np.linalg.norm(roger.position(s, hand) - p) < 1e-9
            others = np.setdiff1d(np.arange(roger.nq), arm_idx)
            assert np.array_equal(s[others], q[others])  # eyes and other arm keep q_ref


def test_arm_solver_reads_the_shoulder_from_the_model(roger):
    solver = RogerArmSolver(roger, "left")
    shoulder = roger.position(roger.neutral(), "left_upper_arm")
    assert solver.chain.placements[0].xy == pytest.approx(shoulder[:2])
    # The shoulder of an l1 = l2 arm is its singular point.
    result = solver.solve(Target(shoulder))
    assert result.reason is IKReason.SINGULAR
    far = solver.solve(Target(shoulder + np.array([1.01, 0.0, 0.0])))
    assert far.reason is IKReason.OUT_OF_REACH


def test_arm_solver_rejects_an_unknown_arm(roger):
    with pytest.raises(KinframeError, match="left, right"):
        RogerArmSolver(roger, "middle")


@pytest.mark.parametrize("arm", ["left", "right"])
def test_look_and_touch_puts_the_hand_on_the_fixated_point(roger, rng, arm):
    q_ref = roger.random_configuration(rng)
    touched = 0
    for _ in range(200):
        point = np.array([rng.uniform(0.1, 1.0), rng.uniform(-0.6, 0.6)])
        eyes = point_to_eyes(roger, point)
        result = look_and_touch(roger, eyes, arm=arm, q_ref=q_ref)
        assert result.details["point"] == pytest.approx(eyes_to_point(roger, eyes))
        if not result.success:
            assert result.reason is IKReason.OUT_OF_REACH
            continue
        touched += 1
        for q in result.solutions:
            assert np.linalg.norm(roger.position(q, f"{arm}_hand")[:2] - point) < 1e-9
            assert q[:2] == pytest.approx(eyes, abs=0)  # the eyes stay on the feature
        other = "right" if arm == "left" else "left"
        other_idx = RogerArmSolver(roger, other).q_indices
        assert np.array_equal(result.solutions[0][other_idx], q_ref[other_idx])
    assert touched > 100


def test_look_and_touch_rejects_parallel_eyes(roger):
    with pytest.raises(VergenceError):
        look_and_touch(roger, [0.0, 0.0])


def test_look_and_touch_rejects_eyes_outside_their_limits(roger):
    # Both eyes look slightly backward: the rays still cross, just behind the eye baseline.
    with pytest.raises(ConfigurationError, match="outside its limits"):
        look_and_touch(roger, [-1.6, 1.6])


def test_look_and_touch_reports_an_unreachable_feature(roger):
    eyes = point_to_eyes(roger, [1.9, 0.3])
    result = look_and_touch(roger, eyes, arm="left")
    assert result.solutions == [] and result.reason is IKReason.OUT_OF_REACH


def _fake_roger(tmp_path):
    """Eyes and arms named like Roger's, but the left eye has two joints and the left arm
    three."""

    def joint(name, parent, child, xyz):
        return (
            f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="0 0 1"/>'
            f'<limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>'
        )

    links = ["base_link", "eye_base", "left_eye", "right_eye", "a1", "a2", "a3", "left_hand"]
    text = "\n".join(
        [
            '<robot name="fake_roger">',
            *(f'<link name="{link}"/>' for link in links),
            joint("eye_tilt", "base_link", "eye_base", "0 0.1 0"),
            joint("left_eye_pan", "eye_base", "left_eye", "0 0 0"),
            joint("right_eye_pan", "base_link", "right_eye", "0 -0.1 0"),
            joint("s", "base_link", "a1", "0 0.3 0"),
            joint("e", "a1", "a2", "0.5 0 0"),
            joint("w", "a2", "a3", "0.5 0 0"),
            '<joint name="hand" type="fixed"><parent link="a3"/><child link="left_hand"/>'
            '<origin xyz="0.2 0 0" rpy="0 0 0"/></joint>',
            "</robot>",
        ]
    )
    path = tmp_path / "fake_roger.urdf"
    path.write_text(text)
    return Robot.from_urdf(path, default_frame="left_hand")


def test_an_eye_with_two_joints_is_refused(tmp_path):
    with pytest.raises(NoClosedFormError, match="one pan joint"):
        eyes_to_point(_fake_roger(tmp_path), [-0.1, 0.1])


def test_an_arm_that_is_not_a_2r_is_refused(tmp_path):
    with pytest.raises(NoClosedFormError, match="planar 2R"):
        RogerArmSolver(_fake_roger(tmp_path), "left")


def test_a_robot_without_eyes_has_no_vergence(planar_2r):
    with pytest.raises(FrameNotFoundError, match="left_eye"):
        eyes_to_point(planar_2r, [-0.1, 0.1])
