"""The step rules and limit moves: one function for one task and for a stack of tasks."""

from __future__ import annotations

import numpy as np
import pytest

from kinframe.ik.numeric import numeric_solver
from kinframe.ik.numeric.steps import (
    DLS_MAX_STEP,
    Cholesky,
    adapt_damping,
    capped,
    damped_step,
    lm_step,
    pinv_step,
)


def test_the_stacked_lm_step_is_the_single_one_row_by_row():
    rng = np.random.default_rng(3)
    J, e = rng.normal(size=(9, 6, 7)), rng.normal(size=(9, 6))
    mu, cost = rng.uniform(1e-6, 1.0, 9), rng.uniform(0.0, 30.0, 9)
    stacked = lm_step(J, e, mu, cost)
    cholesky = Cholesky()
    for k in range(9):
        np.testing.assert_allclose(
            stacked[k], lm_step(J[k], e[k], mu[k], cost[k], cholesky), rtol=0, atol=1e-12
        )
    assert np.abs(stacked).max() <= DLS_MAX_STEP


def test_the_damped_step_solves_the_normal_equations_and_survives_a_singular_jacobian():
    rng = np.random.default_rng(4)
    J, e = rng.normal(size=(6, 7)), rng.normal(size=6)
    dq = damped_step(J, e, 0.1)
    np.testing.assert_allclose(dq, J.T @ np.linalg.solve(J @ J.T + 0.1 * np.eye(6), e))
    singular = np.zeros((6, 7))
    singular[:, 0] = 1.0  # rank 1, λ at the Levenberg–Marquardt floor
    dq = damped_step(singular, e, 1e-12)
    assert np.all(np.isfinite(dq)) and np.all(dq[1:] == 0.0)
    np.testing.assert_allclose(pinv_step(J, e), np.linalg.pinv(J) @ e, atol=1e-12)


def test_caps_and_damping_updates_are_the_same_rule_for_one_and_many():
    rows = np.array([[3.0, -0.5], [0.2, 0.1], [-4.0, 2.0]])
    stacked = capped(rows.copy(), 1.0)
    for row, out in zip(rows, stacked, strict=True):
        np.testing.assert_array_equal(capped(row.copy(), 1.0), out)
    mu, kept = np.array([1.0, 1e-9, 2.0]), np.array([True, True, False])
    np.testing.assert_array_equal(
        adapt_damping(mu, kept),
        [adapt_damping(float(m), bool(k)) for m, k in zip(mu, kept, strict=True)],
    )


@pytest.mark.parametrize(("fixture", "frame"), [("panda", "panda_hand"), ("rhino", None)])
def test_joints_on_a_limit_leave_the_step_the_same_way_for_one_and_many(request, fixture, frame):
    robot = request.getfixturevalue(fixture)
    limits = numeric_solver(robot, frame).limits
    rng = np.random.default_rng(8)
    q = np.array([robot.random_configuration(rng) for _ in range(12)])
    lower, upper = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    edge = rng.random(q.shape) < 0.3
    q[edge] = np.where(rng.random(q.shape) < 0.5, lower, upper)[edge]
    e, J = rng.normal(size=(12, 6)), rng.normal(size=(12, 6, robot.nv))
    stacked = limits.free_columns(q, e, J)
    assert stacked is not J  # some joint is blocked
    for k in range(12):
        np.testing.assert_array_equal(limits.free_columns(q[k], e[k], J[k]), stacked[k])
