"""kinframe's one null-space ascent (:mod:`kinframe.ascent`, Eqs. 3.23–3.24) and its three
callers: numeric IK's ``nullspace_gradient``, redundancy's ``ascend_self_motion`` (recorded in
tests/test_redundancy.py) and the off-line model's bounded refinement.

The recorded answers were taken from each caller's own loop before kinframe.ascent was their
one home. Iteration counts are the same, except that the refinement no longer counts the final
round that only found the gradient stationary (one fewer)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from kinframe import load_robot
from kinframe.ascent import (
    AscentProblem,
    AscentSteps,
    Box,
    Correction,
    RedundancyError,
    face_gradient,
    null_space_ascent,
)
from kinframe.ik.base import Target
from kinframe.ik.numeric import solve_numeric
from kinframe.metrics import manipulability_gradient
from kinframe.redundancy import project_onto_task
from kinframe.refinement import SelfMotionProblem
from kinframe.tasks import HeldTask
from tests._recorded import PANDA_Q0


# -- numeric IK ---------------------------------------------------------------------------------
def test_fixed_gain_ascent_gives_numeric_iks_recorded_answer(panda):
    # Numeric IK's shape of the ascent: Δθ = K κ with K = 2, stop at ‖κ‖ ≤ 1e-4, columns 4 and
    # 6 held, a correction after every step, 12 iterations of budget.
    held = HeldTask(panda, panda.fk(PANDA_Q0, "panda_hand"), "panda_hand", "position")
    free = np.array([0, 1, 2, 3, 5])

    def correct(q, budget, movable):
        assert budget >= 1
        np.testing.assert_array_equal(movable, free)
        q, err = project_onto_task(panda, q, held.goal, "panda_hand", "position", joints=free)
        return Correction(q, err <= 1e-12)

    problem = AscentProblem(
        jacobian=held.jacobian,
        gradient=lambda q: manipulability_gradient(panda, q, "panda_hand", "position"),
        correct=correct,
        integrate=lambda q, dq: pin.integrate(panda.model, q, dq),
        columns=free,
    )
    steps = AscentSteps(gain=2.0, tol=0.0, gradient_tol=1e-4, max_iterations=12)
    q, iterations = null_space_ascent(PANDA_Q0, problem, steps)
    assert iterations == 12
    expected = [
        -2.0392351480447037,
        0.06502814534271023,
        0.43578031240578785,
        -2.971609318799363,
        -2.0401275103074736,
        3.5385528119928678,
        -2.489240929416891,
    ]
    np.testing.assert_allclose(q, expected, atol=1e-9)


def test_numeric_ik_nullspace_objective_gives_the_recorded_3r_answer(planar_3r):
    def gradient(q):
        return manipulability_gradient(planar_3r, q, task="planar")

    result = solve_numeric(
        planar_3r, Target(np.array([1.2, 0.7])), max_iterations=2000, nullspace_gradient=gradient
    )
    assert result.success and result.iterations == 149
    np.testing.assert_allclose(
        result.q, [1.60647334269832, -1.4740217338543933, -0.8734510549865931], atol=1e-9
    )


def test_numeric_ik_nullspace_objective_gives_the_recorded_panda_answers(panda):
    # Two solutions, joint 5 locked (a held Jacobian column), a position goal.
    target = Target(np.array([0.3, -0.2, 0.55]))

    def gradient(q):
        return manipulability_gradient(panda, q, "panda_hand", "position")

    result = solve_numeric(
        panda,
        target,
        "panda_hand",
        q0=PANDA_Q0,
        max_iterations=150,
        nullspace_gradient=gradient,
        nullspace_gain=1.0,
        n_solutions=2,
        locked_joints=("panda_joint5",),
    )
    assert result.success and result.iterations == 312 and result.restarts == 1
    expected = [
        [
            -0.7798503171134675,
            -0.600337459967702,
            -0.07207738125969793,
            -2.4420007407500175,
            -2.0401275103074736,
            3.3750141696060187,
            -2.489240929416891,
        ],
        [
            -0.547281083565886,
            -0.6347224989529591,
            0.21240779029851062,
            -2.685906944502724,
            -2.0401275103074736,
            1.473116451082859,
            0.0,
        ],
    ]
    assert len(result.solutions) == 2
    for q, recorded in zip(result.solutions, expected, strict=True):
        np.testing.assert_allclose(q, recorded, atol=1e-9)
        assert q[4] == PANDA_Q0[4]  # the locked joint stays


def test_numeric_ik_reports_a_bad_gradient_as_its_own_error(planar_3r):
    from kinframe.ik.numeric import NumericIKError

    with pytest.raises(NumericIKError, match="nullspace_gradient must return 3 finite"):
        solve_numeric(
            planar_3r,
            Target(np.array([1.2, 0.7])),
            nullspace_gradient=lambda q: np.ones(3) * np.nan,
        )


# -- the refinement: a Barzilai–Borwein length within joint bounds ---------------------------
@pytest.fixture(scope="module")
def finger():
    return load_robot("utah_mit_finger")


@pytest.mark.parametrize(
    ("q0", "bounded", "iterations", "expected", "held"),
    [
        # From inside the limits onto θ1's lower limit, held there (a truncated step).
        (
            [-0.34369643642509856, 0.9752611275723874, 1.2166063042314814],
            True,
            1,
            [-0.35, 0.9887161470680935, 1.2001830406123113],
            [True, False, False],
        ),
        # From θ1's lower limit: held at once (a round that only holds the joint).
        (
            [-0.35, 0.04379316851986162, 1.558490809003213],
            True,
            1,
            [-0.35, 0.04379316851986162, 1.558490809003213],
            [True, False, False],
        ),
        # The same start with the limits ignored: the limit-free optimum.
        (
            [-0.35, 0.04379316851986162, 1.558490809003213],
            False,
            16,
            [-0.7213433132371144, 0.9535469128285488, 0.6952773890445467],
            [False, False, False],
        ),
    ],
)
def test_refinement_ascent_gives_the_recorded_finger_answers(
    finger, q0, bounded, iterations, expected, held
):
    q0 = np.array(q0)
    problem = SelfMotionProblem.of(finger, None, finger.fk(q0), 1e-10)
    ascent = problem.ascend(q0, 200, bounded)
    assert ascent.iterations == iterations
    np.testing.assert_allclose(ascent.q, expected, atol=1e-9)
    assert ascent.held.tolist() == held and ascent.optimal
    np.testing.assert_allclose(finger.fk(ascent.q)[:2, 3], finger.fk(q0)[:2, 3], atol=1e-10)


def test_refinement_keeps_held_joints_exactly_on_their_limits():
    # finger_on_arm's 4-dimensional self-motion: joints 5 and 6 end on their lower limits. The
    # loop this replaced let held joints drift 1e-15 off their limits, misread which limit a
    # joint sat on and stopped at p = 0.1367 with the KKT conditions unmet (0.35 of ‖∂p/∂θ‖).
    robot = load_robot("finger_on_arm")
    q0 = np.array([-2.9381823695752076, -0.6829659071378322, 0.5225626352631543, 0.646144204670688])
    q0 = np.concatenate([q0, [1.75, 1.57]])
    problem = SelfMotionProblem.of(robot, None, robot.fk(q0), 1e-10)
    ascent = problem.ascend(q0, 150)
    assert ascent.optimal and ascent.stationarity < 1e-7
    assert ascent.manipulability == pytest.approx(0.1581961434646923, rel=1e-9)
    assert ascent.manipulability > 0.1367 * 1.15
    assert ascent.held.tolist() == [False, False, False, False, True, True]
    np.testing.assert_array_equal(ascent.q[4:], robot.lower[4:])  # exactly on the limits
    np.testing.assert_allclose(robot.fk(ascent.q)[:2, 3], robot.fk(q0)[:2, 3], atol=1e-10)


# -- the box: holds, releases and corrections past a bound -------------------------------------
def _quadratic_on_a_plane(w, a, box, c, calls):
    """max p = −½ Σ wᵢ (qᵢ − aᵢ)² subject to Σ q = c within ``box``: the correction spreads the
    residual over the free columns, and records which those were."""

    def correct(q, budget, free):
        calls.append(tuple(free))
        q = q.copy()
        q[free] += (c - q.sum()) / max(len(free), 1)
        return Correction(q, abs(q.sum() - c) < 1e-12)

    return AscentProblem(
        jacobian=lambda q: np.ones((1, q.size)),
        gradient=lambda q: -w * (q - a),
        correct=correct,
        integrate=lambda q, dq: q + dq,
        bounds=box,
        objective=lambda q: -0.5 * float(w @ (q - a) ** 2),
    )


def _water_filling(w, a, lower, upper, c):
    """The KKT point of that problem: qᵢ = clip(aᵢ − ν / wᵢ) with Σ q = c (bisection on ν)."""
    lo, hi = -1e6, 1e6
    for _ in range(200):
        nu = 0.5 * (lo + hi)
        if np.clip(a - nu / w, lower, upper).sum() > c:
            lo = nu
        else:
            hi = nu
    return np.clip(a - 0.5 * (lo + hi) / w, lower, upper)


BOX_STEPS = AscentSteps(max_step=0.5, tol=0.0, min_step=1e-14, gradient_rtol=1e-9)


def test_a_box_ascent_holds_releases_and_ends_at_the_kkt_point():
    w, a = np.array([4.7, 4.8, 3.3, 1.5]), np.array([0.8, -1.1, -0.7, 0.2])
    lower, upper = np.array([-1.0, -1.0, -0.2, -1.3]), np.array([1.0, 0.3, 0.3, 0.5])
    q0 = np.array([1.0, -0.1, 0.2, -1.2])  # q0 on column 0's upper bound
    calls: list[tuple[int, ...]] = []
    box = Box(np.arange(4), lower, upper)
    problem = _quadratic_on_a_plane(w, a, box, q0.sum(), calls)
    q, iterations = null_space_ascent(q0, problem, BOX_STEPS)
    np.testing.assert_allclose(q, _water_filling(w, a, lower, upper, q0.sum()), atol=1e-12)
    assert iterations < 20
    # Columns 1 and 2 end on their lower bounds exactly; column 0, held on its upper bound at
    # first (κ led out of the box), was released when its multiplier said p grows inwards.
    assert q[1] == lower[1] and q[2] == lower[2]
    assert 0 not in calls[0] and 0 in calls[-1]
    _, multipliers = face_gradient(np.ones((1, 4)), -w * (q - a), np.array([0, 1, 1, 0], bool))
    assert np.all(multipliers[1:3] * box.outward(q)[1:3] > 0)  # both push outwards


def test_a_correction_past_a_bound_is_redone_with_the_column_held_on_it():
    # Each step drifts off the plane Σ q = 0 by +0.05 on column 2; the correction takes it off
    # the first free column, which it pushes below its bound 0 from 0.02: the ascent clips it
    # there, holds it and corrects again with the others.
    calls: list[tuple[int, ...]] = []

    def correct(q, budget, free):
        calls.append(tuple(free))
        q = q.copy()
        q[free[0]] -= q.sum()
        return Correction(q, True)

    problem = AscentProblem(
        jacobian=lambda q: np.ones((1, 3)),
        gradient=lambda q: np.array([0.0, 1.0, -1.0]),
        correct=correct,
        integrate=lambda q, dq: q + dq + np.array([0.0, 0.0, 0.05]),
        bounds=Box(np.arange(3), np.array([0.0, -1.0, -1.0]), np.ones(3)),
    )
    q0 = np.array([0.02, 0.0, -0.02])
    q, iterations = null_space_ascent(q0, problem, AscentSteps(gain=0.01, max_iterations=1))
    assert iterations == 1
    assert calls == [(0, 1, 2), (1, 2)]
    assert q[0] == 0.0 and q.sum() == pytest.approx(0.0, abs=1e-15)


def test_a_timed_out_correction_ends_the_ascent_on_its_point():
    calls: list[np.ndarray] = []

    def correct(q, budget, free):
        calls.append(q)
        return Correction(q, True, 2, timed_out=len(calls) == 2)

    problem = AscentProblem(
        jacobian=lambda q: np.array([[1.0, 0.0]]),
        gradient=lambda q: np.array([0.0, 1.0]),
        correct=correct,
        integrate=lambda q, dq: q + dq,
    )
    q, iterations = null_space_ascent(np.zeros(2), problem, AscentSteps(gain=0.5, tol=0.0))
    assert iterations == 6  # two rounds of 1 + 2
    np.testing.assert_array_equal(q, [0.0, 1.0])


# -- options --------------------------------------------------------------------------------
def _flat_problem(gradient_size: int, **fields) -> AscentProblem:
    """Two joints, one task row, every constraint met, and a zero gradient of that size."""
    return AscentProblem(
        jacobian=lambda q: np.ones((1, 2)),
        gradient=lambda q: np.zeros(gradient_size),
        correct=lambda q, budget, free: Correction(q, True),
        integrate=lambda q, dq: q + dq,
        **fields,
    )


def test_ascent_options_are_validated_once():
    with pytest.raises(RedundancyError, match="gain"):
        AscentSteps(gain=0.0)
    with pytest.raises(RedundancyError, match="tol must be a finite number > 0"):
        AscentSteps(tol=0.0)  # the Barzilai–Borwein length needs a shortest step …
    assert AscentSteps(tol=0.0, min_step=1e-14).shortest == 1e-14  # … which min_step can be
    with pytest.raises(RedundancyError, match="min_step"):
        AscentSteps(min_step=0.0)
    with pytest.raises(RedundancyError, match="gradient_rtol"):
        AscentSteps(gradient_rtol=-1.0)
    with pytest.raises(RedundancyError, match="max_iterations"):
        AscentSteps(max_iterations=-1)
    with pytest.raises(RedundancyError, match="needs the objective"):
        null_space_ascent(np.zeros(2), _flat_problem(gradient_size=2), AscentSteps())
    with pytest.raises(RedundancyError, match="2 finite numbers"):
        null_space_ascent(np.zeros(2), _flat_problem(gradient_size=3), AscentSteps(gain=1.0))


def test_box_bounds_are_validated_once():
    with pytest.raises(RedundancyError, match="one bound per entry"):
        Box(np.arange(2), np.zeros(3), np.ones(2))
    with pytest.raises(RedundancyError, match="lower ≤ upper"):
        Box(np.arange(2), np.ones(2), np.zeros(2))
    with pytest.raises(RedundancyError, match="configuration indices"):
        Box(np.array([0.5, 1.0]), np.zeros(2), np.ones(2))
    box = Box(np.arange(3), -np.ones(3), np.ones(3))
    with pytest.raises(RedundancyError, match="the Box bounds 3 columns, the Jacobian has 2"):
        null_space_ascent(np.zeros(2), _flat_problem(2, bounds=box), AscentSteps(gain=1.0))
    assert dataclasses.is_dataclass(box) and box.entries.dtype.kind == "i"
