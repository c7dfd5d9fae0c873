"""Solution families: solutions spread along the self-motion of redundant robots."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from kinframe.ik.base import IKReason, Target
from kinframe.ik.family import SKIP_REASONS, FamilySweep, solution_family
from kinframe.ik.numeric import NumericIKError
from tests.ik.numeric._fk import fk_errors


def check_family(robot, frame, target, result, free_index):
    """Every member solves the goal exactly, lies within the limits, and they all differ."""
    assert result.success
    values = result.details["values"]
    assert len(values) == len(result.solutions)
    assert values == sorted(values)
    worst = 0.0
    for q, value in zip(result.solutions, values, strict=True):
        position, rotation = fk_errors(robot, q, frame, target)
        assert position < 1e-9 and rotation < 1e-9
        worst = max(worst, position)
        assert robot.within_limits(q, tol=0.0), robot.limit_violations(q, tol=0.0)
        assert q[free_index] == value  # the free joint sits exactly at its sample
    assert result.position_error == pytest.approx(worst, abs=1e-12)
    for a in range(len(result.solutions)):
        for b in range(a):
            assert np.max(np.abs(result.solutions[a] - result.solutions[b])) > 1e-3


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_panda_family_spans_the_self_motion(panda, seed):
    rng = np.random.default_rng(seed)
    target = Target.from_transform(panda.fk(panda.random_configuration(rng), "panda_hand"))
    result = solution_family(panda, target, "panda_hand", samples=12, seed=seed)
    name = result.details["free_joint"]
    i = panda.joint_names.index(name)
    check_family(panda, "panda_hand", target, result, i)
    grid = set(np.linspace(panda.lower[i], panda.upper[i], 12))
    sampled = set(result.details["values"]) & grid
    assert sampled | set(result.details["failed_values"]) == grid
    assert len(sampled) >= 6  # the self-motion covers much of the free joint's range
    assert result.details["redundancy"] == 1
    spread = np.ptp(np.array(result.solutions), axis=0)
    assert spread[i] > 0.5 * (panda.upper[i] - panda.lower[i])


def test_a_named_free_joint_is_swept(panda):
    rng = np.random.default_rng(1)
    target = Target.from_transform(panda.fk(panda.random_configuration(rng), "panda_hand"))
    result = solution_family(panda, target, "panda_hand", free_joint="panda_joint5", samples=8)
    assert result.details["free_joint"] == "panda_joint5"
    check_family(panda, "panda_hand", target, result, 4)
    assert len(result.solutions) >= 5


def test_a_poor_free_joint_gives_a_sparse_family_and_says_so(panda):
    # At this goal the self-motion barely moves panda_joint5 (removing its column leaves a
    # nearly singular Jacobian): most samples of it cannot reach the goal.
    rng = np.random.default_rng(4)
    target = Target.from_transform(panda.fk(panda.random_configuration(rng), "panda_hand"))
    result = solution_family(panda, target, "panda_hand", free_joint="panda_joint5", samples=8)
    check_family(panda, "panda_hand", target, result, 4)
    assert len(result.details["failed_values"]) >= 6
    assert len(result.solutions) + len(result.details["failed_values"]) <= 9
    chosen = solution_family(panda, target, "panda_hand", samples=8)
    assert chosen.details["free_joint"] != "panda_joint5"
    assert len(chosen.solutions) > len(result.solutions)


def test_planar_3r_position_family_follows_the_self_motion(planar_3r):
    target = Target(np.array([1.2, 0.7]))
    result = solution_family(planar_3r, target, samples=24, seed=0)
    name = result.details["free_joint"]
    check_family(planar_3r, None, target, result, planar_3r.joint_names.index(name))
    assert len(result.solutions) >= 10
    # All on the self-motion: the end point is the same, the end orientation φ sweeps.
    phis = [np.arctan2(T[1, 0], T[0, 0]) for T in (planar_3r.fk(q) for q in result.solutions)]
    assert np.ptp(np.unwrap(phis)) > 1.0


def test_a_robot_without_self_motion_is_rejected(ur5):
    rng = np.random.default_rng(25)
    target = Target.from_transform(ur5.fk(ur5.random_configuration(rng)))
    with pytest.raises(NumericIKError, match="no self-motion"):
        solution_family(ur5, target)


def test_an_unreachable_goal_returns_the_first_solve_failure(panda):
    result = solution_family(panda, Target(np.array([3.0, 0.0, 0.5])), "panda_hand")
    assert not result.success
    assert result.reason is IKReason.OUT_OF_REACH


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"samples": 1}, "samples"), ({"free_joint": "elbow"}, "not a 1-DOF joint of panda")],
)
def test_invalid_family_arguments(panda, kwargs, message):
    target = Target.from_transform(panda.fk(panda.neutral() + 0.3, "panda_hand"))
    with pytest.raises(NumericIKError, match=message):
        solution_family(panda, target, "panda_hand", **kwargs)


# -- the Panda as loaded by name (fingers kept): the family must move the arm ---------------------

README_GOAL = Target.from_rpy([0.4, 0.1, 0.5], [3.14159, 0.0, 0.0])  # the README's self-motion


@pytest.fixture(scope="module")
def full_panda():
    from kinframe import load_robot

    robot = load_robot("panda")
    assert "panda_finger_joint1" in robot.joint_names, "these tests need the Panda's fingers"
    return robot


def off_chain_q_indices(robot, frame):
    """q indices of the joints that do not support ``frame`` (the fingers), from the model."""
    model = robot.model
    chain = set(model.supports[model.frames[model.getFrameId(frame)].parentJoint])
    return [
        joint.idx_q + k
        for jid, joint in enumerate(model.joints)
        if jid > 0 and jid not in chain
        for k in range(joint.nq)
    ]


def pinocchio_errors(robot, q, frame, target):
    """Position [m] and rotation [rad] error of ``frame`` at ``q`` by bare Pinocchio."""
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    M = data.oMf[model.getFrameId(frame)]
    position = np.linalg.norm(M.translation - target.position)
    return position, np.linalg.norm(pin.log3(M.rotation.T @ target.rotation))


def test_the_readme_family_moves_the_arm_and_holds_the_fingers(full_panda):
    robot = full_panda
    fingers = off_chain_q_indices(robot, "panda_hand")
    assert fingers  # the model keeps its finger(s): they must not be the free joint
    q0 = robot.neutral()
    q0[fingers] = 0.013  # mid-range finger opening [m], held by every member
    result = solution_family(robot, README_GOAL, "panda_hand", samples=8, q0=q0)
    assert result.success
    name = result.details["free_joint"]
    iq = robot.model.joints[robot.model.getJointId(name)].idx_q
    assert iq not in fingers
    solutions = np.array(result.solutions)
    assert len(solutions) >= 5
    arm = [i for i in range(robot.nq) if i not in fingers]
    assert np.ptp(solutions[:, arm], axis=0).max() > 0.1  # the self-motion moves the arm
    assert np.ptp(solutions[:, iq]) > 1.0  # the free joint sweeps much of its range
    for q in solutions:
        position, rotation = pinocchio_errors(robot, q, "panda_hand", README_GOAL)
        assert position < 1e-6 and rotation < 1e-5
        np.testing.assert_array_equal(q[fingers], 0.013)
    # One self-motion DOF: 7 arm joints against 6 pose directions (the fingers do not count).
    assert result.details["redundancy"] == 1


def test_a_free_joint_that_does_not_move_the_frame_is_refused(full_panda):
    with pytest.raises(NumericIKError) as error:
        solution_family(
            full_panda, README_GOAL, "panda_hand", free_joint="panda_finger_joint1", samples=4
        )
    message = str(error.value)
    assert "does not move" in message and "Jacobian column is zero" in message
    assert "\n" not in message
    # It names the joints that would work: the arm's seven, no finger.
    assert "panda_joint1, panda_joint2" in message and "panda_joint7" in message
    assert "panda_finger_joint1" not in message.split("would:")[1]


def test_a_joint_on_the_chain_that_does_not_move_the_goal_is_refused(panda):
    # The hand's origin lies on panda_joint7's axis: for a position goal its column is zero.
    target = Target(np.array([0.4, 0.1, 0.5]))
    with pytest.raises(NumericIKError, match="panda_joint7 cannot be the free joint.*position"):
        solution_family(panda, target, "panda_hand", free_joint="panda_joint7", samples=4)
    result = solution_family(panda, target, "panda_hand", samples=6)
    assert result.details["free_joint"] != "panda_joint7"
    # 6 joints that move the position against 3 directions.
    assert result.details["redundancy"] == 3


def test_the_sweep_says_what_it_skipped_and_why(panda):
    # The sparse family of the poor free joint above: most samples are skipped.
    rng = np.random.default_rng(4)
    target = Target.from_transform(panda.fk(panda.random_configuration(rng), "panda_hand"))
    result = solution_family(panda, target, "panda_hand", free_joint="panda_joint5", samples=8)
    sweep = result.details["sweep"]
    assert isinstance(sweep, FamilySweep)
    assert sweep.free_joint == "panda_joint5" and sweep.requested == 8
    assert sweep.found + len(sweep.skipped) == 8
    assert len(sweep.skipped) >= 6
    assert len(result.solutions) == sweep.found + sweep.first_added
    grid = np.linspace(panda.lower[4], panda.upper[4], 8)
    solved = [v for v in result.details["values"] if v in set(grid)]
    skipped = [s.value for s in sweep.skipped]
    assert sorted(solved + skipped) == sorted(grid.tolist())  # every sample accounted for
    assert all(s.reason in SKIP_REASONS and s.detail for s in sweep.skipped)
    assert sum(sweep.skipped_by_reason().values()) == len(sweep.skipped)
    assert set(result.details["failed_values"]) <= set(skipped)
    # A "joint limits" sample names the joints on their limits, which are arm joints.
    for s in sweep.skipped:
        if s.reason == "joint limits":
            assert s.detail.endswith("at a limit")
            assert all(n in panda.joint_names for n in s.detail[: -len(" at a limit")].split(", "))
    data = sweep.as_dict()
    assert data["requested"] == 8 and data["found"] == sweep.found
    assert data["skipped"] == len(sweep.skipped) == len(data["skipped_samples"])
    line = sweep.summary()
    assert "\n" not in line
    assert f"{sweep.found} solved, {len(sweep.skipped)} skipped" in line


def test_a_complete_sweep_skips_nothing(panda):
    rng = np.random.default_rng(2)
    target = Target.from_transform(panda.fk(panda.random_configuration(rng), "panda_hand"))
    result = solution_family(panda, target, "panda_hand", samples=8)
    sweep = result.details["sweep"]
    assert sweep.skipped == () and sweep.found == 8 and result.details["failed_values"] == []
    assert "8 solved, 0 skipped" in sweep.summary()


def test_a_sample_the_solver_misses_is_reported_as_such(panda):
    # At this goal one sample ends away from every limit with the goal missed by 3 cm.
    rng = np.random.default_rng(7)
    target = Target.from_transform(panda.fk(panda.random_configuration(rng), "panda_hand"))
    result = solution_family(panda, target, "panda_hand", samples=8)
    sweep = result.details["sweep"]
    missed = [s for s in sweep.skipped if s.reason == "did not converge"]
    assert missed
    assert all(s.detail.startswith("did not converge: best position error") for s in missed)
    assert result.details["failed_values"] == [s.value for s in sweep.skipped]
    assert "no convergence" in sweep.summary()
