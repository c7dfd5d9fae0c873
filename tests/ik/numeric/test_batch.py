"""solve_numeric_batch: many goals in lockstep, answered as one call after another would."""

from __future__ import annotations

import numpy as np
import pytest

from kinframe import load_robot
from kinframe.ik.base import IKReason, StopCause, Target
from kinframe.ik.numeric import NumericIKError, NumericOptions, solve_numeric, solve_numeric_batch
from tests.ik.numeric._fk import fk_errors


@pytest.mark.parametrize(("fixture", "frame"), [("ur5", "tool0"), ("panda", "panda_hand")])
def test_a_batch_solves_like_one_call_after_another(request, fixture, frame):
    robot = request.getfixturevalue(fixture)
    rng = np.random.default_rng(99)
    targets = [
        Target.from_transform(robot.fk(robot.random_configuration(rng), frame)) for _ in range(60)
    ]
    guesses = [robot.random_configuration(rng) for _ in targets]
    results = solve_numeric_batch(robot, targets, frame, q0s=guesses, seed=3)
    assert len(results) == len(targets)
    solved = 0
    for target, result in zip(targets, results, strict=True):
        if not result.success:
            assert result.reason is IKReason.NOT_CONVERGED
            continue
        solved += 1
        position, rotation = fk_errors(robot, result.q, frame, target)
        assert position < 1e-9 and rotation < 1e-9
        assert result.position_error == pytest.approx(position, abs=1e-12)
        assert robot.within_limits(result.q, tol=0.0)
        assert result.stop is StopCause.CONVERGED
    assert solved >= 59
    again = solve_numeric_batch(robot, targets, frame, q0s=guesses, seed=3)
    for a, b in zip(results, again, strict=True):  # reproducible
        assert a.success == b.success and a.iterations == b.iterations
        if a.success:
            np.testing.assert_array_equal(a.q, b.q)


@pytest.mark.parametrize(("fixture", "frame"), [("ur5", "tool0"), ("panda", "panda_hand")])
@pytest.mark.parametrize("warm", [True, False])
def test_batch_and_single_solves_give_the_same_solutions(request, fixture, frame, warm):
    # The same step function on stacked arrays: from the same start (the guess, or the seed
    # nearest to the goal), a goal whose first attempt converges in both ends at the same
    # solution; only the random restarts draw from other streams.
    robot = request.getfixturevalue(fixture)
    rng = np.random.default_rng(57)
    configurations = [robot.random_configuration(rng) for _ in range(40)]
    targets = [Target.from_transform(robot.fk(q, frame)) for q in configurations]
    guesses = [robot.clip(q + rng.uniform(-0.3, 0.3, q.shape)) for q in configurations]
    q0s = guesses if warm else None
    batch = solve_numeric_batch(robot, targets, frame, q0s=q0s)
    compared = 0
    for k, (target, result) in enumerate(zip(targets, batch, strict=True)):
        single = solve_numeric(robot, target, frame, q0=guesses[k] if warm else None)
        assert single.success and result.success
        if single.restarts == 0 and result.restarts == 0:
            np.testing.assert_allclose(result.q, single.q, rtol=0, atol=1e-9)
            assert result.iterations == single.iterations
            compared += 1
    assert compared >= 30


def test_a_batch_warm_started_next_to_the_goals_keeps_each_guess(panda):
    rng = np.random.default_rng(12)
    goals = [panda.random_configuration(rng) for _ in range(30)]
    targets = [Target.from_transform(panda.fk(q, "panda_hand")) for q in goals]
    near = [panda.clip(q + 0.01) for q in goals]
    results = solve_numeric_batch(panda, targets, "panda_hand", q0s=near)
    for q_goal, result in zip(goals, results, strict=True):
        assert result.success and result.restarts == 0
        assert np.max(np.abs(result.q - q_goal)) < 0.05


def test_a_batch_reports_unreachable_goals_and_position_goals(ur5):
    rng = np.random.default_rng(24)
    targets = [Target(ur5.position(ur5.random_configuration(rng))) for _ in range(5)]
    targets.append(Target(np.array([3.0, 0.0, 0.5])))
    results = solve_numeric_batch(ur5, targets)
    assert all(r.success for r in results[:5])
    assert results[5].reason is IKReason.OUT_OF_REACH
    for target, result in zip(targets[:5], results[:5], strict=True):
        assert fk_errors(ur5, result.q, None, target)[0] < 1e-9
        assert result.orientation_error == 0.0
    assert solve_numeric_batch(ur5, []) == []


def test_a_batch_is_deterministic_by_default(panda):
    rng = np.random.default_rng(61)
    targets = [Target.from_transform(panda.fk(panda.random_configuration(rng))) for _ in range(20)]
    a, b = solve_numeric_batch(panda, targets), solve_numeric_batch(panda, targets)
    for x, y in zip(a, b, strict=True):
        assert (x.iterations, x.restarts) == (y.iterations, y.restarts)
        np.testing.assert_array_equal(x.best, y.best)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda r, t: solve_numeric_batch(r, [t, t], q0s=[r.neutral()]), "2 targets but 1"),
        (lambda r, t: solve_numeric_batch(r, [t, Target(t.position)]), "either pose goals"),
        (lambda r, t: solve_numeric_batch(r, [t], restarts=-1), "restarts"),
        (lambda r, t: solve_numeric_batch(r, [t], method="sr"), "not with method: call"),
        (
            lambda r, t: solve_numeric_batch(r, [t], options=NumericOptions(time_budget=1.0)),
            "not with time_budget",
        ),
        (lambda r, t: solve_numeric_batch(r, [t], n_solutions=2), "not with n_solutions"),
    ],
)
def test_invalid_batches_are_rejected(ur5, call, message):
    target = Target.from_transform(ur5.fk(ur5.neutral() + 0.2))
    with pytest.raises(NumericIKError, match=message):
        call(ur5, target)


def test_batch_solves_hold_joints_off_the_frames_chain(rhino):
    goals = [Target(rhino.position(rhino.random_configuration(s))) for s in range(5)]
    q0s = np.array([rhino.neutral() for _ in goals])
    q0s[:, 5] = 0.012  # gripper [m]: it does not move the tool
    for result in solve_numeric_batch(rhino, goals, q0s=q0s):
        assert result.success and result.q[5] == 0.012


def test_one_dof_batches():
    import math

    robot = load_robot("one_dof")  # l = 1 m about z
    goals = [Target([math.cos(a), math.sin(a), 0.0]) for a in (-1.0, 0.3, 2.0)]
    for goal, result in zip(goals, solve_numeric_batch(robot, goals), strict=True):
        assert result.success and fk_errors(robot, result.q, None, goal)[0] < 1e-9
