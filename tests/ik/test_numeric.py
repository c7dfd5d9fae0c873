"""Numeric IK: FK round trips on random reachable targets, limits, failures, null space."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from kinframe import load_robot
from kinframe.ik.base import Target
from kinframe.ik.numeric import (
    NumericIKError,
    numeric_solver,
    solve_numeric,
    solve_numeric_batch,
)
from kinframe.metrics import manipulability, manipulability_gradient
from kinframe.transforms import rotx

POS_TOL, ROT_TOL = 1e-6, 1e-5  # what every reported solution must satisfy, checked by FK


def fk_errors(robot, q, frame, target):
    T = robot.fk(q, frame)
    position = np.linalg.norm(T[:3, 3] - target.position)
    if target.rotation is None:
        return position, 0.0
    return position, np.linalg.norm(pin.log3(T[:3, :3].T @ target.rotation))


@pytest.mark.parametrize(("fixture", "frame"), [("ur5", "tool0"), ("panda", "panda_hand")])
def test_random_reachable_pose_targets_are_solved(request, fixture, frame):
    robot = request.getfixturevalue(fixture)
    rng = np.random.default_rng(2024)
    solved = 0
    for i in range(200):
        target = Target.from_transform(robot.fk(robot.random_configuration(rng), frame))
        q0 = robot.random_configuration(rng)
        result = solve_numeric(robot, target, frame, q0=q0, seed=i, time_budget=None)
        if not result.success:
            continue
        position, rotation = fk_errors(robot, result.q, frame, target)
        assert position < POS_TOL and rotation < ROT_TOL
        assert robot.within_limits(result.q, tol=0.0), robot.limit_violations(result.q, tol=0.0)
        assert result.position_error == pytest.approx(position, abs=1e-12)
        assert result.details["stop"] == "converged"
        solved += 1
    assert solved >= 198  # ≥ 99 %


@pytest.mark.parametrize("fixture", ["ur5", "panda", "rhino"])
def test_position_only_targets(request, fixture):
    robot = request.getfixturevalue(fixture)
    rng = np.random.default_rng(7)
    for i in range(20):
        target = Target(robot.position(robot.random_configuration(rng)))
        result = solve_numeric(robot, target, seed=i, time_budget=None)
        assert result.success, result.reason
        position, _ = fk_errors(robot, result.q, None, target)
        assert position < POS_TOL
        assert result.orientation_error == 0.0
        assert robot.within_limits(result.q, tol=0.0)


def test_target_3_m_away_is_out_of_reach(ur5):
    result = solve_numeric(ur5, Target(np.array([3.0, 0.0, 0.5])), seed=0)
    assert not result.success
    assert result.solutions == []
    assert result.reason.startswith("out of reach")
    assert result.iterations == 0


def test_unreachable_orientation_is_never_reported_as_success(rhino):
    # The 5-DOF Rhino (its sixth joint, the gripper, does not move the tool) cannot roll its
    # approach axis out of the arm's vertical plane: a reached pose tilted about the tool x
    # axis has no solution.
    rng = np.random.default_rng(3)
    for i in range(5):
        T = rhino.fk(rhino.random_configuration(rng)) @ rotx(0.5)
        result = solve_numeric(
            rhino, Target.from_transform(T), seed=i, restarts=3, time_budget=None
        )
        assert not result.success
        assert result.solutions == []
        assert result.reason.startswith("did not converge")
        assert result.details["restarts"] == 3
        assert len(result.details["best_configuration"]) == rhino.nq
        # The best attempt trades position against orientation, but cannot zero both.
        assert result.position_error > 1e-4 or result.orientation_error > 1e-4


def test_planar_robots_take_phi_as_rz(planar_3r, rng):
    for i in range(10):
        q = planar_3r.random_configuration(rng)
        T = planar_3r.fk(q)
        phi = math.atan2(T[1, 0], T[0, 0])
        target = Target(T[:2, 3], phi=phi)
        result = solve_numeric(planar_3r, target, seed=i, time_budget=None)
        assert result.success, result.reason
        T_sol = planar_3r.fk(result.q)
        np.testing.assert_allclose(T_sol[:3, 3], T[:3, 3], atol=POS_TOL)
        assert math.remainder(math.atan2(T_sol[1, 0], T_sol[0, 0]) - phi, 2 * math.pi) == (
            pytest.approx(0.0, abs=ROT_TOL)
        )


def _max_manipulability_on_self_motion(x, y, lengths=(1.0, 0.8, 0.6)):
    """Oracle: the best √det(J Jᵀ) over the self-motion manifold of the planar 3R.

    The manifold is swept by the end orientation φ: the wrist point (x − l3 cφ, y − l3 sφ)
    is placed by the closed-form 2R IK (Figure 3.9), both elbows. For the 3R planar task,
    det(J Jᵀ) is a function of θ2, θ3 only, computed here from Eq. 3.21's 3-column analogue.
    """
    l1, l2, l3 = lengths
    best = 0.0
    for phi in np.linspace(-np.pi, np.pi, 20001):
        wx, wy = x - l3 * np.cos(phi), y - l3 * np.sin(phi)
        c2 = (wx * wx + wy * wy - l1 * l1 - l2 * l2) / (2 * l1 * l2)
        if abs(c2) > 1.0:
            continue
        for sign in (1.0, -1.0):
            t2 = math.atan2(sign * math.sqrt(1 - c2 * c2), c2)
            t1 = math.atan2(wy, wx) - math.atan2(l2 * math.sin(t2), l1 + l2 * math.cos(t2))
            t3 = phi - t1 - t2
            s1, s12, s123 = math.sin(t1), math.sin(t1 + t2), math.sin(t1 + t2 + t3)
            c1, c12, c123 = math.cos(t1), math.cos(t1 + t2), math.cos(t1 + t2 + t3)
            J = np.array(
                [
                    [-l1 * s1 - l2 * s12 - l3 * s123, -l2 * s12 - l3 * s123, -l3 * s123],
                    [l1 * c1 + l2 * c12 + l3 * c123, l2 * c12 + l3 * c123, l3 * c123],
                ]
            )
            best = max(best, math.sqrt(np.linalg.det(J @ J.T)))
    return best


def test_planar_3r_nullspace_objective_maximises_manipulability(planar_3r):
    target = Target(np.array([1.2, 0.7]))

    def grad(q):
        return manipulability_gradient(planar_3r, q, task="planar")

    plain = solve_numeric(planar_3r, target, seed=0, time_budget=None)
    better = solve_numeric(
        planar_3r, target, seed=0, time_budget=None, max_iterations=2000, nullspace_gradient=grad
    )
    assert plain.success and better.success
    assert fk_errors(planar_3r, better.q, None, target)[0] < POS_TOL

    def p(result):
        return manipulability(planar_3r.task_jacobian(result.q, None, "planar"))

    best = _max_manipulability_on_self_motion(1.2, 0.7)
    assert p(plain) < best - 1e-3  # the plain solve lands elsewhere on the manifold …
    assert p(better) == pytest.approx(best, abs=1e-6)  # … the null-space ascent at the top


@pytest.mark.parametrize("method", ["pinv", "sr", "dls"])
def test_every_step_rule_converges_on_an_easy_target(ur5, method):
    q_goal = np.array([0.3, -1.2, 1.5, -0.9, 1.2, 0.4])
    target = Target.from_transform(ur5.fk(q_goal))
    q0 = q_goal + 0.1
    result = solve_numeric(ur5, target, q0=q0, method=method, restarts=0, time_budget=None)
    assert result.success, result.reason
    assert result.method == method
    assert result.details["restarts"] == 0
    position, rotation = fk_errors(ur5, result.q, None, target)
    assert position < POS_TOL and rotation < ROT_TOL


def test_initial_guess_outside_the_limits_is_brought_inside(planar_2r):
    # 4 rad is outside [−π, π]: wrapped by −2π before the first iteration.
    target = Target(planar_2r.position(np.array([-2.0, 1.0])))
    result = solve_numeric(planar_2r, target, q0=np.array([4.0, 1.0]), restarts=0)
    assert result.success
    assert planar_2r.within_limits(result.q, tol=0.0)


def test_same_seed_same_answer(panda, rng):
    target = Target.from_transform(panda.fk(panda.random_configuration(rng)))
    a = solve_numeric(panda, target, seed=42, time_budget=None)
    b = solve_numeric(panda, target, seed=42, time_budget=None)
    np.testing.assert_array_equal(a.q, b.q)
    assert a.iterations == b.iterations


def test_time_budget_stops_the_search(rhino):
    T = rhino.fk(np.array([0.2, -0.5, 0.8, 0.3, 0.1, 0.0])) @ rotx(0.5)
    result = solve_numeric(rhino, Target.from_transform(T), time_budget=1e-9, restarts=1000)
    assert not result.success
    assert result.details["stop"] == "time budget"
    assert "time budget" in result.reason


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"method": "newton"}, "unknown IK method"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"restarts": -1}, "restarts"),
        ({"tol_position": 0.0}, "tolerances"),
        ({"method": "dls", "damping": 0.0}, "damping"),
        ({"method": "sr", "damping": -1.0}, "damping"),
        ({"time_budget": 0.0}, "time_budget"),
        ({"nullspace_gain": -1.0}, "nullspace_gain"),
    ],
)
def test_invalid_arguments_are_rejected(ur5, kwargs, message):
    with pytest.raises(NumericIKError, match=message):
        solve_numeric(ur5, Target(np.array([0.3, 0.2, 0.4])), **kwargs)


def test_pitch_roll_targets_are_for_the_analytic_solver(rhino):
    with pytest.raises(NumericIKError, match="pitch/roll"):
        solve_numeric(rhino, Target(np.array([0.3, 0.0, 0.2]), pitch=0.5))


def test_a_bad_nullspace_gradient_is_reported(planar_3r):
    with pytest.raises(NumericIKError, match="3 finite numbers"):
        solve_numeric(
            planar_3r, Target(np.array([1.2, 0.7])), nullspace_gradient=lambda q: np.zeros(2)
        )


def test_the_solver_is_built_once_per_robot_and_frame(panda):
    assert numeric_solver(panda, "panda_hand") is numeric_solver(panda, "panda_hand")
    assert numeric_solver(panda, "panda_hand") is not numeric_solver(panda, "panda_link7")


def test_a_warm_start_near_a_solution_converges_in_a_few_newton_steps(panda):
    rng = np.random.default_rng(21)
    q_goal = panda.random_configuration(rng)
    target = Target.from_transform(panda.fk(q_goal, "panda_hand"))
    q0 = panda.clip(q_goal + 0.01)
    result = solve_numeric(panda, target, "panda_hand", q0=q0, restarts=0, time_budget=None)
    assert result.success, result.reason
    assert result.details["restarts"] == 0
    assert result.iterations <= 5
    assert np.max(np.abs(result.q - q_goal)) < 0.05  # the solution next to the guess


@pytest.mark.parametrize(("fixture", "frame"), [("panda", "panda_hand"), ("ur5", "tool0")])
def test_n_solutions_returns_distinct_exact_solutions(request, fixture, frame):
    robot = request.getfixturevalue(fixture)
    rng = np.random.default_rng(11)
    for i in range(3):
        target = Target.from_transform(robot.fk(robot.random_configuration(rng), frame))
        single = solve_numeric(robot, target, frame, seed=i, time_budget=None)
        result = solve_numeric(robot, target, frame, seed=i, time_budget=None, n_solutions=4)
        assert result.success and len(result.solutions) == 4
        assert result.details["requested"] == 4
        np.testing.assert_array_equal(result.solutions[0], single.q)  # same first answer
        for q, (p_err, _) in zip(result.solutions, result.details["solution_errors"], strict=True):
            position, rotation = fk_errors(robot, q, frame, target)
            assert position < 1e-9 and rotation < 1e-9
            assert p_err == pytest.approx(position, abs=1e-12)
            assert robot.within_limits(q, tol=0.0)
        for a in range(4):
            for b in range(a):
                assert np.max(np.abs(result.solutions[a] - result.solutions[b])) > 1e-3


def test_n_solutions_says_when_the_restarts_ran_out(panda):
    rng = np.random.default_rng(22)
    target = Target.from_transform(panda.fk(panda.random_configuration(rng), "panda_hand"))
    result = solve_numeric(
        panda, target, "panda_hand", seed=0, time_budget=None, n_solutions=50, restarts=3
    )
    assert result.success
    assert 1 <= len(result.solutions) <= 4  # at most one per attempt
    assert result.details["stop"] == "restart limit"
    assert result.details["requested"] == 50


def test_locked_joints_keep_their_value_and_the_others_solve(panda):
    rng = np.random.default_rng(5)
    q_goal = panda.random_configuration(rng)
    target = Target.from_transform(panda.fk(q_goal, "panda_hand"))
    q0 = panda.random_configuration(rng)
    q0[4] = q_goal[4]  # panda_joint5 at a value the goal can be reached with
    result = solve_numeric(
        panda, target, "panda_hand", q0=q0, locked_joints=["panda_joint5"], time_budget=None
    )
    assert result.success, result.reason
    assert result.q[4] == q0[4]
    position, rotation = fk_errors(panda, result.q, "panda_hand", target)
    assert position < POS_TOL and rotation < ROT_TOL


def test_a_position_goal_with_a_locked_joint(ur5):
    rng = np.random.default_rng(8)
    target = Target(ur5.position(ur5.random_configuration(rng)))
    q0 = np.array([0.4, -1.0, 1.0, 0.0, 0.5, 0.0])
    result = solve_numeric(ur5, target, q0=q0, locked_joints=["shoulder_pan_joint"], seed=0)
    if result.success:  # a fixed pan may miss the point; then the failure must say so
        assert result.q[0] == 0.4
        assert fk_errors(ur5, result.q, None, target)[0] < POS_TOL
    else:
        assert result.reason.startswith("did not converge")


def test_seeds_of_a_generator_are_accepted(ur5):
    rng = np.random.default_rng(23)
    target = Target.from_transform(ur5.fk(ur5.random_configuration(rng)))
    result = solve_numeric(ur5, target, seed=np.random.default_rng(0), time_budget=None)
    assert result.success


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_solutions": 0}, "n_solutions"),
        ({"distinct_tol": 0.0}, "distinct_tol"),
        ({"locked_joints": ["elbow"]}, "not a 1-DOF joint of ur5; joints: shoulder_pan_joint"),
    ],
)
def test_invalid_solution_options_are_rejected(ur5, kwargs, message):
    with pytest.raises(NumericIKError, match=message):
        solve_numeric(ur5, Target(np.array([0.3, 0.2, 0.4])), **kwargs)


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
            assert result.reason.startswith("did not converge")
            continue
        solved += 1
        position, rotation = fk_errors(robot, result.q, frame, target)
        assert position < 1e-9 and rotation < 1e-9
        assert result.position_error == pytest.approx(position, abs=1e-12)
        assert robot.within_limits(result.q, tol=0.0)
        assert result.details["stop"] == "converged"
    assert solved >= 59
    again = solve_numeric_batch(robot, targets, frame, q0s=guesses, seed=3)
    for a, b in zip(results, again, strict=True):  # reproducible
        assert a.success == b.success and a.iterations == b.iterations
        if a.success:
            np.testing.assert_array_equal(a.q, b.q)


def test_a_batch_warm_started_next_to_the_goals_keeps_each_guess(panda):
    rng = np.random.default_rng(12)
    goals = [panda.random_configuration(rng) for _ in range(30)]
    targets = [Target.from_transform(panda.fk(q, "panda_hand")) for q in goals]
    near = [panda.clip(q + 0.01) for q in goals]
    results = solve_numeric_batch(panda, targets, "panda_hand", q0s=near)
    for q_goal, result in zip(goals, results, strict=True):
        assert result.success and result.details["restarts"] == 0
        assert np.max(np.abs(result.q - q_goal)) < 0.05


def test_a_batch_reports_unreachable_goals_and_position_goals(ur5):
    rng = np.random.default_rng(24)
    targets = [Target(ur5.position(ur5.random_configuration(rng))) for _ in range(5)]
    targets.append(Target(np.array([3.0, 0.0, 0.5])))
    results = solve_numeric_batch(ur5, targets, seed=0)
    assert all(r.success for r in results[:5])
    assert results[5].reason.startswith("out of reach")
    for target, result in zip(targets[:5], results[:5], strict=True):
        assert fk_errors(ur5, result.q, None, target)[0] < 1e-9
        assert result.orientation_error == 0.0
    assert solve_numeric_batch(ur5, []) == []


CONTINUOUS_ARM = """<?xml version="1.0"?>
<robot name="turntable_arm">
  <link name="base"/>
  <link name="turntable"/>
  <link name="arm"/>
  <link name="tip"/>
  <joint name="spin" type="continuous">
    <parent link="base"/><child link="turntable"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="lift" type="revolute">
    <parent link="turntable"/><child link="arm"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <joint name="reach" type="revolute">
    <parent link="arm"/><child link="tip"/><origin xyz="0.5 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_joint" type="fixed">
    <parent link="tip"/><child link="tool"/><origin xyz="0.4 0 0"/>
  </joint>
</robot>
"""


def test_a_continuous_joint_is_integrated_on_its_circle(tmp_path):
    # q holds (cos, sin) for the continuous joint (nq = 4, nv = 3): steps go through
    # pin.integrate, in one call and in a batch (which then solves goal by goal).
    from kinframe import Robot

    path = tmp_path / "turntable_arm.urdf"
    path.write_text(CONTINUOUS_ARM)
    robot = Robot.from_urdf(path, default_frame="tool")
    assert (robot.nq, robot.nv) == (4, 3)
    rng = np.random.default_rng(2)
    targets = [Target(robot.position(robot.random_configuration(rng))) for _ in range(8)]
    batch = solve_numeric_batch(robot, targets, seed=0)
    for target, result in zip(targets, batch, strict=True):
        single = solve_numeric(robot, target, seed=1, time_budget=None)
        for r in (single, result):
            assert r.success, r.reason
            assert fk_errors(robot, r.q, None, target)[0] < 1e-9
            assert np.hypot(r.q[0], r.q[1]) == pytest.approx(1.0, abs=1e-12)
            assert robot.within_limits(r.q, tol=0.0)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda r, t: solve_numeric_batch(r, [t, t], q0s=[r.neutral()]), "2 targets but 1"),
        (lambda r, t: solve_numeric_batch(r, [t, Target(t.position)]), "either pose goals"),
        (lambda r, t: solve_numeric_batch(r, [t], restarts=-1), "restarts"),
    ],
)
def test_invalid_batches_are_rejected(ur5, call, message):
    target = Target.from_transform(ur5.fk(ur5.neutral() + 0.2))
    with pytest.raises(NumericIKError, match=message):
        call(ur5, target)


@pytest.mark.parametrize("pose", [True, False])
def test_a_cold_start_begins_at_the_seed_nearest_to_the_goal(panda, pose):
    # A goal placed exactly at one seed of the solver's library is met by that seed at once:
    # the matrix-vector form of the seed distance must rank it first.
    configurations = numeric_solver(panda, "panda_hand")._seed_library(pose)[0]
    for i in (0, 57, 200):
        T = panda.fk(configurations[i], "panda_hand")
        target = Target.from_transform(T) if pose else Target(T[:3, 3])
        result = solve_numeric(panda, target, "panda_hand", time_budget=None)
        assert result.success and result.iterations == 0
        np.testing.assert_array_equal(result.q, configurations[i])


def test_joints_off_the_frames_chain_stay_at_q0(rhino):
    # The gripper does not move the tool, Roger's eyes and right arm do not move its left
    # hand: a solution changes nothing the goal does not ask for.
    q0 = rhino.neutral()
    q0[5] = 0.012  # gripper [m]
    goal = Target(rhino.position(rhino.random_configuration(5)))
    result = solve_numeric(rhino, goal, q0=q0, seed=0, time_budget=None)
    assert result.success and result.q[5] == 0.012
    roger = load_robot("roger")
    q0 = roger.random_configuration(2)
    result = solve_numeric(roger, Target([0.6, 0.5, 0.0]), "left_hand", q0=q0, time_budget=None)
    assert result.success
    np.testing.assert_array_equal(result.q[[0, 1, 4, 5]], q0[[0, 1, 4, 5]])


def test_a_robot_without_joints_meets_a_goal_where_its_frame_is_or_none():
    robot = load_robot("compound_frames")
    here = solve_numeric(robot, Target([1.0, 1.0, 1.0]), time_budget=None)
    assert here.success and here.q.shape == (0,)
    elsewhere = solve_numeric(robot, Target([1.0, 1.0, 2.0]), time_budget=None)
    assert not elsewhere.success and "no joints" in elsewhere.reason


def test_batch_solves_hold_joints_off_the_frames_chain(rhino):
    goals = [Target(rhino.position(rhino.random_configuration(s))) for s in range(5)]
    q0s = np.array([rhino.neutral() for _ in goals])
    q0s[:, 5] = 0.012  # gripper [m]: it does not move the tool
    for result in solve_numeric_batch(rhino, goals, q0s=q0s, seed=0):
        assert result.success and result.q[5] == 0.012


# -- robots at the edges: one degree of freedom, continuous joints, a floating base -----------

GRIPPER = "tests/data/robotiq_2f85_like.urdf"  # 1 DOF: finger_joint and 5 mimic joints


@pytest.mark.parametrize("method", ["dls", "sr", "pinv"])
@pytest.mark.parametrize(
    ("name", "frame"),
    # right_fingertip's chain holds only mimic joints: their leader, finger_joint, moves it.
    [("one_dof", "tool"), (GRIPPER, "left_fingertip"), (GRIPPER, "right_fingertip")],
)
def test_one_dof_robots_solve_with_every_method(name, frame, method):
    # Pinocchio hands back a 6×1 Jacobian as a flat vector: the solver keeps it a column.
    robot = load_robot(name)
    assert robot.nv == 1
    rng = np.random.default_rng(11)
    for i in range(5):
        q_goal = robot.random_configuration(rng)
        T = robot.fk(q_goal, frame)
        for target in (Target(T[:3, 3]), Target.from_transform(T)):
            result = solve_numeric(robot, target, frame, method=method, seed=i, time_budget=None)
            assert result.success, result.reason
            position, rotation = fk_errors(robot, result.q, frame, target)
            assert position < POS_TOL and rotation < ROT_TOL
            assert result.q.shape == (1,) and robot.within_limits(result.q, tol=0.0)
    solver = numeric_solver(robot, frame)
    assert solver.task_jacobian(q_goal, Target.from_transform(T)).shape == (6, 1)
    assert solver.task_jacobian(q_goal, Target(T[:3, 3])).shape == (3, 1)


def test_one_dof_batches_and_solve_ik():
    import kinframe

    robot = load_robot("one_dof")  # l = 1 m about z
    goals = [Target([math.cos(a), math.sin(a), 0.0]) for a in (-1.0, 0.3, 2.0)]
    for goal, result in zip(goals, solve_numeric_batch(robot, goals, seed=0), strict=True):
        assert result.success and fk_errors(robot, result.q, None, goal)[0] < 1e-9
    for method in ("dls", "sr", "pinv"):
        result = kinframe.solve_ik(robot, [math.cos(0.3), math.sin(0.3)], method=method)
        assert result.success and result.q[0] == pytest.approx(0.3, abs=1e-9)
        # 0.707 m from the joint, inside the 1 m ball but off the circle: no solution, no crash
        result = kinframe.solve_ik(robot, [0.5, 0.5], method=method)
        assert not result.success and result.reason.startswith("did not converge")
        # the nearest point of the circle, θ = π/4 (sr and pinv stop once progress stalls)
        assert result.details["best_configuration"] == [pytest.approx(math.pi / 4, abs=1e-4)]


def _bundled_ik_cases():
    from kinframe.registry import BUNDLED

    return [
        (name, method) for name in BUNDLED for method in ("auto", "analytic", "dls", "sr", "pinv")
    ]


@pytest.mark.parametrize(("name", "method"), _bundled_ik_cases())
def test_every_bundled_robot_runs_kinframe_ik_with_every_method(capsys, name, method):
    # A target the robot reaches (FK of a random configuration): every numeric method solves
    # it, a closed form solves it or is refused in one line; never a traceback.
    import json

    from kinframe.cli import EXIT_ERROR, main
    from kinframe.registry import BUNDLED

    robot = load_robot(name)
    p = robot.position(robot.random_configuration(3))
    target = p[:2] if BUNDLED[name].planar else p
    argv = ["ik", name, "--target", *(repr(float(x)) for x in target), "--method", method]
    code = main([*argv, "--json"])
    out, err = capsys.readouterr()
    if method == "analytic" and code == EXIT_ERROR:
        assert err.startswith("kinframe: error: no closed-form IK") and err.count("\n") == 1
        return
    assert code == 0, err
    data = json.loads(out)
    assert data["solutions"], data["reason"]
    held = load_robot(name, locked_joints=tuple(data["held"]))
    assert list(held.joint_names) == data["joint_names"]
    for values in data["solutions"]:
        np.testing.assert_allclose(held.position(np.array(values)), p, atol=1e-6)


def test_kinframe_ik_on_a_one_dof_robot_in_a_real_process():
    import json
    import subprocess
    import sys

    proc = subprocess.run(
        [
            *(sys.executable, "-m", "kinframe.cli", "ik", "one_dof"),
            *("--target", "0", "1", "--method", "pinv", "--json"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["method"] == "pinv" and data["solutions"] == [
        [pytest.approx(math.pi / 2, abs=1e-9)]
    ]


def _unit_pairs(robot, q):
    """Lengths of the (cos θ, sin θ) pairs of the continuous joints in q."""
    return [math.hypot(q[j.idx_q], q[j.idx_q + 1]) for j in robot.joints if j.kind == "continuous"]


@pytest.mark.parametrize("method", ["dls", "sr", "pinv"])
@pytest.mark.parametrize("name", ["tiago", "double_pendulum_continuous", "kinova"])
def test_continuous_joints_stay_on_their_circle(name, method):
    # q holds (cos θ, sin θ) per continuous joint: seeds, the middle start, random restarts
    # and clipping must all keep the pairs of unit length (the solver used to draw them
    # entry by entry within their ±1.01 "limits", and tiago's wheels came back at 0.99).
    from tests.conftest import cached_robot

    robot = cached_robot(name)
    assert _unit_pairs(robot, robot.neutral())  # the robot has continuous joints
    for seed in range(6):
        T = robot.fk(robot.random_configuration(seed))
        for target in (Target.from_transform(T), Target(T[:3, 3])):
            result = solve_numeric(
                robot, target, method=method, seed=seed, time_budget=None, n_solutions=3
            )
            assert result.success, result.reason
            for q in result.solutions:
                np.testing.assert_allclose(_unit_pairs(robot, q), 1.0, atol=1e-12)
                np.testing.assert_allclose(robot.check_q(q), q, rtol=0, atol=1e-15)
                position, rotation = fk_errors(robot, q, None, target)
                assert position < POS_TOL and rotation < ROT_TOL


@pytest.mark.parametrize("name", ["tiago", "double_pendulum_continuous", "kinova"])
def test_continuous_joints_stay_on_their_circle_in_batches(name):
    from tests.conftest import cached_robot

    robot = cached_robot(name)
    targets = [Target.from_transform(robot.fk(robot.random_configuration(s))) for s in range(8)]
    for target, result in zip(targets, solve_numeric_batch(robot, targets, seed=2), strict=True):
        assert result.success, result.reason
        np.testing.assert_allclose(_unit_pairs(robot, result.q), 1.0, atol=1e-12)
        robot.check_q(result.q)
        position, rotation = fk_errors(robot, result.q, None, target)
        assert position < POS_TOL and rotation < ROT_TOL


def test_wheels_off_the_chain_keep_their_angle_and_guesses_off_the_circle_are_refused():
    from kinframe.exceptions import ConfigurationError
    from tests.conftest import cached_robot

    tiago = cached_robot("tiago")  # the arm's hand frame; the wheels do not move it
    q0 = tiago.random_configuration(7)
    wheels = [i for j in tiago.joints if j.kind == "continuous" for i in (j.idx_q, j.idx_q + 1)]
    target = Target.from_transform(tiago.fk(tiago.random_configuration(3)))
    result = solve_numeric(tiago, target, q0=q0, seed=0, time_budget=None, n_solutions=3)
    assert len(result.solutions) == 3  # restarts too
    for q in result.solutions:
        np.testing.assert_array_equal(q[wheels], q0[wheels])
    bad = q0.copy()
    bad[wheels[:2]] = [0.5, 0.0]  # scales the wheel's rotation by 0.5: not a rotation
    with pytest.raises(ConfigurationError, match="not 1"):
        solve_numeric(tiago, target, q0=bad)


def test_a_floating_base_solves_without_overflow_warnings():
    # The free flyer's "unbounded" limits are ±1.8e308: upper − lower overflowed.
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = load_robot("solo12", floating_base=True)
        for seed in range(3):
            T = robot.fk(robot.random_configuration(seed))
            for method in ("dls", "sr", "pinv"):
                target = Target.from_transform(T)
                result = solve_numeric(robot, target, method=method, seed=seed, time_budget=None)
                assert result.success, result.reason
                robot.check_q(result.q)  # the base quaternion of unit length
                position, rotation = fk_errors(robot, result.q, None, target)
                assert position < POS_TOL and rotation < ROT_TOL
        goals = [Target(robot.position(robot.random_configuration(s))) for s in range(3)]
        for goal, result in zip(goals, solve_numeric_batch(robot, goals, seed=0), strict=True):
            assert result.success and fk_errors(robot, result.q, None, goal)[0] < POS_TOL
