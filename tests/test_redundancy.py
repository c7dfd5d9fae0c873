"""Redundancy (section 3.7): null spaces, Gauss–Newton projection, self-motion traces, and
internal motions that climb an objective."""

from __future__ import annotations

import numpy as np
import pytest

from kinframe.metrics import manipulability, manipulability_gradient
from kinframe.redundancy import (
    RedundancyError,
    ascend_self_motion,
    null_space,
    planar_3r_null_vector,
    project_onto_task,
    task_error,
    trace_self_motion,
)
from kinframe.tasks import TaskError
from tests._recorded import PANDA_Q0

LENGTHS_3R = (1.0, 0.8, 0.6)  # planar_3r.urdf


def test_chapter_null_vector_spans_the_svd_null_space(planar_3r, rng):
    for _ in range(20):
        q = planar_3r.random_configuration(rng)
        J = planar_3r.task_jacobian(q, None, "planar")
        v = planar_3r_null_vector(q, LENGTHS_3R)
        np.testing.assert_allclose(J @ v, 0.0, atol=1e-14)
        N = null_space(J)
        assert N.shape == (3, 1)
        cosine = abs(float(N[:, 0] @ v)) / np.linalg.norm(v)
        assert cosine == pytest.approx(1.0, abs=1e-12)


def test_chapter_null_vector_by_hand():
    # θ = (0, π/2, 0): s2 = 1, s3 = 0, s23 = 1 → [0, −l1 l3, l1 l2 + l1 l3].
    v = planar_3r_null_vector([0.0, np.pi / 2, 0.0], LENGTHS_3R)
    np.testing.assert_allclose(v, [0.0, -0.6, 0.8 + 0.6], atol=1e-15)
    with pytest.raises(RedundancyError, match="3 joint angles"):
        planar_3r_null_vector([0.0, 1.0], LENGTHS_3R)


def test_null_space_grows_at_a_singularity(planar_3r):
    J = planar_3r.task_jacobian(np.zeros(3), None, "planar")  # stretched: rank 1
    assert null_space(J).shape == (3, 2)


def test_gauss_newton_projection_converges_to_round_off(planar_3r, panda, rng):
    q0 = np.array([0.3, 0.7, -0.4])
    goal = planar_3r.fk(q0)
    q, err = project_onto_task(planar_3r, q0 + 0.05, goal, task="planar")
    assert err < 1e-12
    np.testing.assert_allclose(planar_3r.fk(q)[:2, 3], goal[:2, 3], atol=1e-12)
    qp = np.array([0.1, -0.4, 0.2, -2.1, 0.1, 1.9, 0.7])
    goal = panda.fk(qp)
    q, err = project_onto_task(panda, qp + 0.02, goal, task="full")
    assert err < 1e-12
    np.testing.assert_allclose(task_error(panda, q, goal, task="full"), 0.0, atol=1e-12)


def test_task_error_rows(planar_3r):
    q = np.array([0.2, 0.3, 0.4])
    goal = planar_3r.fk(q).copy()
    goal[:2, 3] += [0.1, -0.2]
    np.testing.assert_allclose(task_error(planar_3r, q, goal, task="planar"), [0.1, -0.2])
    e = task_error(planar_3r, q, planar_3r.fk(np.array([0.2, 0.3, 0.5])), task="planar_pose")
    assert e[2] == pytest.approx(0.1)
    with pytest.raises(TaskError, match="unknown task"):
        task_error(planar_3r, q, goal, task="xyz")


def test_3r_self_motion_is_a_closed_loop_with_no_drift(planar_3r):
    q0 = np.array([0.0, 1.2, 1.0])
    trace = trace_self_motion(planar_3r, q0, step=0.02)
    assert trace.closed and trace.stops == ("closed loop",)
    assert trace.position_drift < 1e-6
    # Independent check by Pinocchio FK over the whole trace.
    tips = np.array([planar_3r.fk(q)[:2, 3] for q in trace.q])
    assert np.abs(tips - planar_3r.fk(q0)[:2, 3]).max() < 1e-9
    # The loop: it moves far from q0 and the last point is within a step of it.
    assert np.linalg.norm(trace.q - q0, axis=1).max() > 2.0
    assert np.linalg.norm(trace.q[-1] - q0) < 0.02
    # The steps are a joint-space distance of about h.
    steps = np.linalg.norm(np.diff(trace.q, axis=0), axis=1)
    assert steps.max() < 0.021 and np.median(steps) > 0.019
    assert trace.length == pytest.approx(steps.sum())


def test_closed_form_and_svd_tangents_trace_the_same_manifold(planar_3r):
    q0 = np.array([0.2, 0.9, -0.6])
    svd = trace_self_motion(planar_3r, q0, step=0.02)
    chapter = trace_self_motion(
        planar_3r, q0, step=0.02, tangent=lambda q: planar_3r_null_vector(q, LENGTHS_3R)
    )
    assert svd.closed and chapter.closed
    assert len(svd) == len(chapter)
    assert svd.length == pytest.approx(chapter.length, rel=1e-9)
    np.testing.assert_allclose(svd.q, chapter.q, atol=1e-9)


def test_panda_self_motion_keeps_the_pose_and_stops_at_a_joint_limit(panda):
    q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
    trace = trace_self_motion(panda, q0, "panda_hand", step=0.02)
    assert trace.task == "full" and not trace.closed
    assert trace.position_drift < 1e-6 and trace.orientation_drift < 1e-6
    assert trace.hit_limit and all(s.startswith("joint limit: panda_joint") for s in trace.stops)
    assert all(panda.within_limits(q) for q in trace.q)
    # Both directions were traced: q0 lies inside the path.
    assert np.linalg.norm(trace.q - q0, axis=1).min() == 0.0
    assert len(trace) > 100


def test_trace_without_limits_closes_modulo_two_pi(planar_3r):
    # A self-motion along which θ3 turns by a full 2π: it closes only modulo 2π, and with the
    # limits [−π, π] it is cut at θ3 = ±π.
    q0 = np.array([0.0, 0.5, 2.8])
    free = trace_self_motion(planar_3r, q0, step=0.05, respect_limits=False)
    assert free.closed and free.position_drift < 1e-9
    assert np.ptp(free.q[:, 2]) > 2 * np.pi - 0.05
    limited = trace_self_motion(planar_3r, q0, step=0.05)
    assert not limited.closed and limited.hit_limit
    assert all("joint3" in stop for stop in limited.stops)


def test_trace_errors(planar_2r, planar_3r):
    with pytest.raises(RedundancyError, match="not redundant"):
        trace_self_motion(planar_2r, np.array([0.3, 0.9]))
    with pytest.raises(RedundancyError, match="step"):
        trace_self_motion(planar_3r, np.zeros(3), step=0.0)
    with pytest.raises(RedundancyError, match="outside the joint limits"):
        trace_self_motion(planar_3r, np.array([4.0, 0.5, 0.5]))
    with pytest.raises(RedundancyError, match="direction"):
        trace_self_motion(planar_3r, np.array([0.1, 0.5, 0.5]), direction=np.ones(2))


def test_ascend_self_motion_reaches_a_stationary_maximum(planar_3r):
    q0 = np.array([0.3, 0.3, 2.4])
    goal = planar_3r.fk(q0)

    def objective(q):
        return manipulability(planar_3r.task_jacobian(q, None, "planar"))

    def gradient(q):
        return manipulability_gradient(planar_3r, q, None, "planar")

    q, iterations = ascend_self_motion(planar_3r, q0, goal, objective, gradient)
    assert iterations < 100
    assert objective(q) > objective(q0) + 0.5  # 0.83 → 1.46 m²
    np.testing.assert_allclose(planar_3r.fk(q)[:2, 3], goal[:2, 3], atol=1e-12)
    # Stationary on the manifold: the gradient has no null-space component.
    N = null_space(planar_3r.task_jacobian(q, None, "planar"))
    assert abs(float(N[:, 0] @ gradient(q))) < 1e-7
    # And it is a maximum along the trace through it.
    trace = trace_self_motion(planar_3r, q, step=0.02, max_steps=10)
    assert max(objective(qk) for qk in trace.q) <= objective(q) + 1e-12


# -- the shared null-space ascent: the same answers as the ascent it replaced ----------------
# Recorded with ascend_self_motion as it was before kinframe.ascent was its home (the ascent
# itself, and its other callers, are tested in tests/test_ascent.py).


def _manipulability_of(robot, frame, task):
    def objective(q):
        return manipulability(robot.task_jacobian(q, frame, task))

    def gradient(q):
        return manipulability_gradient(robot, q, frame, task)

    return objective, gradient


def test_shared_ascent_gives_the_recorded_3r_answer(planar_3r):
    q0 = np.array([0.7859979977652181, 2.4957679180609933, 1.7321842783482628])
    objective, gradient = _manipulability_of(planar_3r, None, "planar")
    q, iterations = ascend_self_motion(planar_3r, q0, planar_3r.fk(q0), objective, gradient)
    assert iterations == 14
    np.testing.assert_allclose(
        q, [1.7124570507881498, 2.590035384310073, 1.5811134479003504], atol=1e-9
    )


def test_shared_ascent_gives_the_recorded_panda_answer_on_some_joints(panda):
    objective, gradient = _manipulability_of(panda, "panda_hand", "position")
    goal = panda.fk(PANDA_Q0, "panda_hand")
    q, iterations = ascend_self_motion(
        panda,
        PANDA_Q0,
        goal,
        objective,
        gradient,
        frame="panda_hand",
        task="position",
        joints=[0, 1, 2, 3, 5],
    )
    assert iterations == 25
    expected = [
        -1.0203876488288053,
        0.3787706905938501,
        -0.5477352391705811,
        -2.8529038462995024,
        -2.0401275103074736,
        4.055416392576089,
        -2.489240929416891,
    ]
    np.testing.assert_allclose(q, expected, atol=1e-9)
    np.testing.assert_array_equal(q[[4, 6]], PANDA_Q0[[4, 6]])  # held joints stay
