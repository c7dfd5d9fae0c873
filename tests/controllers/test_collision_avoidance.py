"""The distance damper of kinframe.controllers.collision, alone and in the tracking loop."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from kinframe.collision import CollisionChecker, Obstacle, Scene, default_scene
from kinframe.controllers import (
    BackProjectionController,
    CollisionAvoidance,
    ControllerError,
    NullspaceController,
    PseudoinverseController,
    SRInverseController,
    project_onto,
    track,
)
from kinframe.controllers.collision import SAFETY_MARGIN

DT = 0.01  # [s]
WALL_FACE = 1.4  # y [m] of the wall's lower face, in the planar 3R's plane
TOOL_RADIUS_3R = 0.023  # the planar 3R's tool sphere (urdf/planar_3r.urdf)
Q0_3R = np.array([0.1, 0.6, 0.9])  # tool at (1.59, 1.21), 0.16 m below the wall
TARGET_3R = np.array([1.2, 1.6])  # inside the wall: its projection on the free side is x = 1.2


def straight_line(x0, x1, duration):
    def path(t):
        s = min(t / duration, 1.0)
        return x0 + s * (x1 - x0), (x1 - x0) / duration if t < duration else 0.0 * x0

    return path


@pytest.fixture(scope="module")
def wall_checker(planar_3r) -> CollisionChecker:
    """The planar 3R below a 0.2 m thick wall (y from 1.4 to 1.6 m), padding 1 cm."""
    placement = np.eye(4)
    placement[:3, 3] = [1.5, WALL_FACE + 0.1, 0.0]
    wall = Obstacle("wall", "box", {"size": (2.0, 0.2, 0.5)}, placement)
    return CollisionChecker(planar_3r, Scene((wall,), padding=0.01))


@pytest.fixture(scope="module")
def rhino_checker(rhino) -> CollisionChecker:
    return CollisionChecker(rhino, default_scene(rhino))


def wall_run(robot, checker, controller, avoid):
    path = straight_line(robot.position(Q0_3R)[:2], TARGET_3R, 2.0)
    settings = {} if avoid is None else {"avoid": avoid}
    return track(robot, controller, path, q0=Q0_3R, dt=DT, duration=3.0, **settings)


CONTROLLERS = [
    PseudoinverseController(feedback_gain=5.0),
    SRInverseController(feedback_gain=5.0),
    NullspaceController(feedback_gain=5.0),
    BackProjectionController(),
]


@pytest.mark.parametrize("controller", CONTROLLERS, ids=lambda c: type(c).__name__)
def test_tracking_into_a_wall_slides_along_it(planar_3r, wall_checker, controller):
    free = wall_run(planar_3r, wall_checker, controller, None)
    assert wall_checker.check_many(free.q).any()  # without the damper the tool enters the wall

    avoid = CollisionAvoidance(wall_checker)
    run = wall_run(planar_3r, wall_checker, controller, avoid)
    # Every recorded configuration, checked independently by the checker.
    distances = wall_checker.min_distance_many(run.q)
    assert distances.min() >= avoid.safety - 1e-8
    assert not wall_checker.check_many(run.q).any()
    np.testing.assert_allclose(run.metrics["min_distance"], distances)
    # Normal motion stopped at the safety distance, tangential motion tracked to the target's
    # projection on the free side of the wall.
    x_end = run.x[-1]
    assert x_end[1] == pytest.approx(WALL_FACE - TOOL_RADIUS_3R - avoid.safety, abs=1e-3)
    tangential = np.abs(run.x[:, 0] - TARGET_3R[0])
    assert tangential[0] > 0.35 and tangential[-1] < 5e-3


def test_joint_metric_also_respects_the_wall(planar_3r, wall_checker):
    # The plain least-change-of-θ̇ projection of the brief keeps the distance too, and moves
    # tangentially, but stalls short of the target's projection (why "task" is the default).
    controller = PseudoinverseController(feedback_gain=5.0)
    joint = wall_run(
        planar_3r, wall_checker, controller, CollisionAvoidance(wall_checker, metric="joint")
    )
    assert not wall_checker.check_many(joint.q).any()
    tangential = np.abs(joint.x[:, 0] - TARGET_3R[0])
    assert tangential[-1] < tangential[0] - 0.1
    task = wall_run(planar_3r, wall_checker, controller, CollisionAvoidance(wall_checker))
    assert abs(task.x[-1, 0] - TARGET_3R[0]) < tangential[-1]


def test_approach_speed_slows_the_arm_before_the_wall(planar_3r, wall_checker):
    # Faverjon & Tournassoud's ξ_v: within the influence distance ḋ ≥ −ξ_v (d − d_s)/(d_i − d_s).
    avoid = CollisionAvoidance(wall_checker, influence=0.1, speed=0.05)
    run = wall_run(planar_3r, wall_checker, PseudoinverseController(feedback_gain=5.0), avoid)
    d = run.metrics["min_distance"]
    closing = -np.diff(d) / DT  # [m/s]
    inside = d[:-1] < avoid.influence
    allowed = 0.05 * (d[:-1] - avoid.safety) / (avoid.influence - avoid.safety)
    assert inside.any()
    assert np.all(closing[inside] <= allowed[inside] + 1e-6)
    assert d.min() >= avoid.safety - 1e-8


def test_rhino_slides_on_its_table_instead_of_entering_it(rhino, rhino_checker):
    q0 = np.zeros(rhino.nq)
    target = np.array([0.30, 0.15, -0.05])  # 5 cm under the table top
    path = straight_line(rhino.position(q0), target, 2.0)
    controller = PseudoinverseController(feedback_gain=5.0)
    settings = {"dt": DT, "duration": 3.0, "task": "position"}
    free = track(rhino, controller, path, q0=q0, **settings)
    hits = [rhino_checker.collisions(q) for q in free.q]
    assert any(c.b == "table" for contacts in hits for c in contacts)

    avoid = CollisionAvoidance(rhino_checker)
    run = track(rhino, controller, path, q0=q0, avoid=avoid, **settings)
    assert rhino_checker.min_distance_many(run.q).min() >= avoid.safety - 1e-8
    assert not rhino_checker.check_many(run.q).any()
    horizontal = np.linalg.norm(run.x[:, :2] - target[:2], axis=1)
    assert horizontal[0] > 0.2 and horizontal[-1] < 5e-3
    assert run.x[-1, 2] > 0.0


def test_distance_jacobian_matches_finite_differences(rhino, rhino_checker):
    # ∂d/∂θ by central differences of the checker's own distances, for the closest pairs
    # with a moving body on each side (self) and against an obstacle (scene).
    q = np.array([0.7, -0.3, 1.2, 0.9, 0.4, 0.01])
    avoid = CollisionAvoidance(rhino_checker)
    pairs = [d for d in rhino_checker.distances(q) if d.distance > 1e-3][:8]
    assert {p.kind for p in pairs} == {"self", "scene"}
    h = 1e-6
    checked = 0
    for pair in pairs:
        row = avoid.distance_jacobian(q, pair)
        numeric = np.empty(rhino.nv)
        for k in range(rhino.nv):
            step = np.zeros(rhino.nv)
            step[k] = h
            plus = _same_pair(rhino_checker, pin.integrate(rhino.model, q, step), pair)
            minus = _same_pair(rhino_checker, pin.integrate(rhino.model, q, -step), pair)
            numeric[k] = (plus - minus) / (2 * h)
        if np.linalg.norm(numeric) > 1e-6:
            checked += 1
        np.testing.assert_allclose(row, numeric, atol=2e-5)
    assert checked >= 4


def _same_pair(checker, q, pair) -> float:
    """The distance at ``q`` of the geometry pair ``pair`` (same names, nearest witness)."""
    same = [d for d in checker.distances(q) if (d.a, d.b) == (pair.a, pair.b)]
    return min(same, key=lambda d: np.linalg.norm(d.point_a - pair.point_a)).distance


def test_a_pair_moving_away_is_not_constrained(planar_3r, wall_checker):
    q = _near_wall(planar_3r, wall_checker)
    avoid = CollisionAvoidance(wall_checker)
    limits = avoid.constraints(q, DT)
    assert [(p.a, p.b) for p in limits.pairs] == [("tool", "wall"), ("link3", "wall")]
    J = planar_3r.task_jacobian(q, None, "planar")
    away = np.linalg.pinv(J) @ np.array([0.3, -0.5])  # down, away from the wall, fast
    assert np.all(limits.A @ away > 0) and not limits.violated(away)
    np.testing.assert_array_equal(avoid.apply(q, away, DT, J), away)
    toward = np.linalg.pinv(J) @ np.array([0.3, 0.5])
    assert limits.violated(toward)
    held = avoid.apply(q, toward, DT, J)
    assert limits.A[0] @ held == pytest.approx(limits.b[0], abs=1e-9)  # the tool: held
    assert limits.A[1] @ held > limits.b[1]  # link3: not binding
    # The tangential velocity is kept: only the normal part changed.
    assert (J @ held)[0] == pytest.approx(0.3, abs=1e-3)


def _near_wall(robot, checker) -> np.ndarray:
    """A configuration of the wall run whose tool is 2 cm from the wall."""
    run = wall_run(robot, checker, PseudoinverseController(feedback_gain=5.0), None)
    d = checker.min_distance_many(run.q)
    return run.q[int(np.argmax(d < 0.02))]


def test_guard_stops_what_the_linear_damper_lets_through(planar_3r):
    # A 3R arm swinging link1 past a ball at up to ~15 rad/s: the damper is exact to first
    # order in θ̇·dt only, and the damped loop alone ends 4 mm inside the safety distance; the
    # guard of CollisionAvoidance.step (used by track) shortens those steps.
    placement = np.eye(4)
    placement[:3, 3] = [0.41, -0.48, 0.0]
    ball = Obstacle("ball", "sphere", {"radius": 0.2}, placement)
    checker = CollisionChecker(planar_3r, Scene((ball,), padding=0.01))
    q0 = np.array([-1.3, 1.45, 0.17])
    path = straight_line(planar_3r.position(q0)[:2], np.array([-0.8, -0.31]), 1.5)
    controller = PseudoinverseController(feedback_gain=5.0)
    avoid = CollisionAvoidance(checker)
    q, linear = q0, []
    for k in range(250):
        x_des, xdot = path(k * DT)
        qdot = controller(planar_3r, q, xdot, x_des=x_des)
        J = planar_3r.task_jacobian(q, None, "planar")
        q = pin.integrate(planar_3r.model, q, avoid.constraints(q, DT).project(qdot, J) * DT)
        linear.append(checker.min_distance(q).distance)
    assert min(linear) < avoid.safety - 1e-3

    run = track(planar_3r, controller, path, q0=q0, dt=DT, duration=2.5, avoid=avoid)
    assert checker.min_distance_many(run.q).min() >= avoid.safety - 1e-8
    free = track(planar_3r, controller, path, q0=q0, dt=DT, duration=2.5)
    assert checker.check_many(free.q).any()


def test_projection_is_the_nearest_feasible_velocity(rng):
    # KKT certificate of min (x − v)ᵀM(x − v) s.t. Ax ≥ b: feasible, and M(x − v) = A_actᵀλ
    # with λ ≥ 0 on the rows held with equality.
    for _ in range(50):
        n, m = 6, rng.integers(1, 9)
        A = rng.normal(size=(m, n))
        b = rng.normal(size=m)
        v = rng.normal(size=n)
        J = rng.normal(size=(3, n))
        M = J.T @ J + 1e-2 * np.eye(n)
        for metric in (None, M):
            x = project_onto(v, A, b, metric=metric)
            W = np.eye(n) if metric is None else metric
            assert np.all(A @ x >= b - 1e-8)
            held = np.abs(A @ x - b) < 1e-8
            lam, *_ = np.linalg.lstsq(A[held].T, W @ (x - v), rcond=None)
            np.testing.assert_allclose(A[held].T @ lam, W @ (x - v), atol=1e-7)
            assert np.all(lam >= -1e-8)


def test_no_pair_within_the_influence_changes_nothing(planar_3r, wall_checker):
    avoid = CollisionAvoidance(wall_checker)
    limits = avoid.constraints(Q0_3R, DT)
    assert limits.pairs == () and limits.min_distance == pytest.approx(0.162, abs=1e-3)
    qdot = np.array([1.0, -2.0, 3.0])
    np.testing.assert_array_equal(avoid.apply(Q0_3R, qdot, DT, np.zeros((2, 3))), qdot)


def test_options_are_validated(planar_3r, wall_checker, rhino_checker):
    assert CollisionAvoidance(wall_checker).safety == pytest.approx(0.01 + SAFETY_MARGIN)
    assert CollisionAvoidance(wall_checker, safety=0.02).safety == 0.02
    for bad in (
        {"influence": 0.005},  # below the safety distance
        {"gain": 0.0},
        {"gain": 1.5},
        {"speed": -1.0},
        {"metric": "cartesian"},
        {"damping": 0.0},
        {"safety": float("nan")},
    ):
        with pytest.raises(ControllerError):
            CollisionAvoidance(wall_checker, **bad)
    with pytest.raises(ControllerError):
        CollisionAvoidance("not a checker")
    path = np.repeat(planar_3r.position(Q0_3R)[None, :2], 3, axis=0)
    with pytest.raises(ControllerError, match="CollisionAvoidance"):
        track(planar_3r, PseudoinverseController(), path, q0=Q0_3R, dt=DT, avoid=object())
    with pytest.raises(ControllerError, match="rhino_xr"):
        track(
            planar_3r,
            PseudoinverseController(),
            path,
            q0=Q0_3R,
            dt=DT,
            avoid=CollisionAvoidance(rhino_checker),
        )
    limits = CollisionAvoidance(wall_checker).constraints(_near_wall(planar_3r, wall_checker), DT)
    with pytest.raises(ControllerError, match="task Jacobian"):
        limits.project(np.zeros(3))


def test_without_avoid_the_loop_is_unchanged(planar_3r):
    # No avoid: no extra metric, the same numbers as before (no checker involved).
    path = straight_line(planar_3r.position(Q0_3R)[:2], TARGET_3R, 1.0)
    run = track(
        planar_3r, PseudoinverseController(feedback_gain=5.0), path, q0=Q0_3R, dt=DT, duration=1.0
    )
    assert "min_distance" not in run.metrics
    np.testing.assert_allclose(run.x[-1], TARGET_3R, atol=1e-3)
