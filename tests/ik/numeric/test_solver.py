"""Numeric IK, one goal per call: FK round trips on random reachable targets, limits, failures,
the null-space objective, several solutions, held joints, determinism."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from kinframe import load_robot
from kinframe.ik.analytic.planar import planar_target
from kinframe.ik.base import IKReason, StopCause, Target
from kinframe.ik.numeric import NumericIKError, NumericOptions, numeric_solver, solve_numeric
from kinframe.metrics import manipulability, manipulability_gradient
from kinframe.transforms import rotx
from tests.ik.numeric._fk import POS_TOL, ROT_TOL, fk_errors


@pytest.mark.parametrize(("fixture", "frame"), [("ur5", "tool0"), ("panda", "panda_hand")])
def test_random_reachable_pose_targets_are_solved(request, fixture, frame):
    robot = request.getfixturevalue(fixture)
    rng = np.random.default_rng(2024)
    solved = 0
    for i in range(200):
        target = Target.from_transform(robot.fk(robot.random_configuration(rng), frame))
        q0 = robot.random_configuration(rng)
        result = solve_numeric(robot, target, frame, q0=q0, seed=i)
        if not result.success:
            continue
        position, rotation = fk_errors(robot, result.q, frame, target)
        assert position < POS_TOL and rotation < ROT_TOL
        assert robot.within_limits(result.q, tol=0.0), robot.limit_violations(result.q, tol=0.0)
        assert result.position_error == pytest.approx(position, abs=1e-12)
        assert result.stop is StopCause.CONVERGED
        np.testing.assert_array_equal(result.best, result.q)
        solved += 1
    assert solved >= 198  # ≥ 99 %


@pytest.mark.parametrize("fixture", ["ur5", "panda", "rhino"])
def test_position_only_targets(request, fixture):
    robot = request.getfixturevalue(fixture)
    rng = np.random.default_rng(7)
    for i in range(20):
        target = Target(robot.position(robot.random_configuration(rng)))
        result = solve_numeric(robot, target, seed=i)
        assert result.success, result.message
        position, _ = fk_errors(robot, result.q, None, target)
        assert position < POS_TOL
        assert result.orientation_error == 0.0
        assert robot.within_limits(result.q, tol=0.0)


def test_target_3_m_away_is_out_of_reach(ur5):
    result = solve_numeric(ur5, Target(np.array([3.0, 0.0, 0.5])))
    assert not result.success
    assert result.solutions == []
    assert result.reason is IKReason.OUT_OF_REACH
    assert result.stop is StopCause.OUT_OF_REACH
    assert result.message.startswith("out of reach: the target is ")
    assert "the chain reaches at most" in result.message
    assert result.iterations == 0 and result.restarts == 0 and result.best is None


def test_unreachable_orientation_is_never_reported_as_success(rhino):
    # The 5-DOF Rhino (its sixth joint, the gripper, does not move the tool) cannot roll its
    # approach axis out of the arm's vertical plane: a reached pose tilted about the tool x
    # axis has no solution.
    rng = np.random.default_rng(3)
    for i in range(5):
        T = rhino.fk(rhino.random_configuration(rng)) @ rotx(0.5)
        result = solve_numeric(rhino, Target.from_transform(T), seed=i, restarts=3)
        assert not result.success
        assert result.solutions == []
        assert result.reason is IKReason.NOT_CONVERGED
        assert result.message.startswith("did not converge: best position error ")
        assert result.message.endswith(" iterations and 3 restarts")
        assert result.stop is StopCause.RESTARTS and result.restarts == 3
        assert result.best.shape == (rhino.nq,) and rhino.within_limits(result.best, tol=0.0)
        # The best attempt trades position against orientation, but cannot zero both.
        assert result.position_error > 1e-4 or result.orientation_error > 1e-4
        assert fk_errors(rhino, result.best, None, Target.from_transform(T)) == pytest.approx(
            (result.position_error, result.orientation_error), abs=1e-12
        )


def test_planar_robots_take_phi_as_a_rotation_about_z(planar_3r, rng):
    for i in range(10):
        q = planar_3r.random_configuration(rng)
        T = planar_3r.fk(q)
        phi = math.atan2(T[1, 0], T[0, 0])
        result = solve_numeric(planar_3r, planar_target(T[:2, 3], phi), seed=i)
        assert result.success, result.message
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

    plain = solve_numeric(planar_3r, target)
    better = solve_numeric(planar_3r, target, max_iterations=2000, nullspace_gradient=grad)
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
    result = solve_numeric(ur5, target, q0=q0, method=method, restarts=0)
    assert result.success, result.message
    assert result.method == method
    assert result.restarts == 0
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
    a = solve_numeric(panda, target, seed=42)
    b = solve_numeric(panda, target, seed=42)
    np.testing.assert_array_equal(a.q, b.q)
    assert a.iterations == b.iterations


def test_default_calls_give_the_same_answer_every_time(rhino):
    # Deterministic by default: a fixed seed, no time budget. Goals that need random restarts
    # (an unreachable orientation runs them all) give the same answer twice, and again on a
    # fresh copy of the robot (a new solver, a new seed library).
    rng = np.random.default_rng(31)
    goals = [Target.from_transform(rhino.fk(rhino.random_configuration(rng))) for _ in range(3)]
    goals.append(Target.from_transform(rhino.fk(rhino.random_configuration(rng)) @ rotx(0.5)))
    other = rhino.copy()
    for target in goals:
        a, b = solve_numeric(rhino, target), solve_numeric(rhino, target)
        c = solve_numeric(other, target)
        for r in (b, c):
            assert (r.success, r.iterations, r.restarts, r.stop) == (
                a.success,
                a.iterations,
                a.restarts,
                a.stop,
            )
            np.testing.assert_array_equal(r.best, a.best)
    assert not a.success and a.restarts == 20  # the last goal used every restart


def test_time_budget_stops_the_search(rhino):
    T = rhino.fk(np.array([0.2, -0.5, 0.8, 0.3, 0.1, 0.0])) @ rotx(0.5)
    result = solve_numeric(rhino, Target.from_transform(T), time_budget=1e-9, restarts=1000)
    assert not result.success
    assert result.stop is StopCause.TIME_BUDGET
    assert result.reason is IKReason.NOT_CONVERGED
    assert result.message.endswith("and time budget")


@dataclass(frozen=True)
class _PitchTarget(Target):
    """A target with a goal field the numeric solver does not read (as the Rhino's)."""

    pitch: float | None = None


def test_goals_other_than_a_position_and_a_rotation_are_refused(rhino):
    with pytest.raises(NumericIKError, match="not pitch: pitch/roll goals are for the Rhino"):
        solve_numeric(rhino, _PitchTarget(np.array([0.3, 0.0, 0.2]), pitch=0.5))
    plain = _PitchTarget(rhino.position(rhino.neutral()))  # no pitch set: a plain position
    assert solve_numeric(rhino, plain).success


def test_a_bad_nullspace_gradient_is_reported(planar_3r):
    with pytest.raises(NumericIKError, match="3 finite numbers"):
        solve_numeric(
            planar_3r, Target(np.array([1.2, 0.7])), nullspace_gradient=lambda q: np.zeros(2)
        )


def test_the_solver_is_built_once_per_robot_and_frame_and_kept_by_the_robot(panda):
    assert numeric_solver(panda, "panda_hand") is numeric_solver(panda, "panda_hand")
    assert numeric_solver(panda, "panda_hand") is not numeric_solver(panda, "panda_link7")
    assert panda.solver_cache[("numeric", "panda_hand")] is numeric_solver(panda, "panda_hand")
    assert numeric_solver(panda) is numeric_solver(panda, panda.default_frame)


def test_a_warm_start_near_a_solution_converges_in_a_few_newton_steps(panda):
    rng = np.random.default_rng(21)
    q_goal = panda.random_configuration(rng)
    target = Target.from_transform(panda.fk(q_goal, "panda_hand"))
    q0 = panda.clip(q_goal + 0.01)
    result = solve_numeric(panda, target, "panda_hand", q0=q0, restarts=0)
    assert result.success, result.message
    assert result.restarts == 0
    assert result.iterations <= 5
    assert np.max(np.abs(result.q - q_goal)) < 0.05  # the solution next to the guess


@pytest.mark.parametrize(("fixture", "frame"), [("panda", "panda_hand"), ("ur5", "tool0")])
def test_n_solutions_returns_distinct_exact_solutions(request, fixture, frame):
    robot = request.getfixturevalue(fixture)
    rng = np.random.default_rng(11)
    for i in range(3):
        target = Target.from_transform(robot.fk(robot.random_configuration(rng), frame))
        single = solve_numeric(robot, target, frame, seed=i)
        result = solve_numeric(robot, target, frame, seed=i, n_solutions=4)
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
    result = solve_numeric(panda, target, "panda_hand", n_solutions=50, restarts=3)
    assert result.success
    assert 1 <= len(result.solutions) <= 4  # at most one per attempt
    assert result.stop is StopCause.RESTARTS and result.restarts == 3
    assert result.details["requested"] == 50


def test_locked_joints_keep_their_value_and_the_others_solve(panda):
    rng = np.random.default_rng(5)
    q_goal = panda.random_configuration(rng)
    target = Target.from_transform(panda.fk(q_goal, "panda_hand"))
    q0 = panda.random_configuration(rng)
    q0[4] = q_goal[4]  # panda_joint5 at a value the goal can be reached with
    result = solve_numeric(panda, target, "panda_hand", q0=q0, locked_joints=["panda_joint5"])
    assert result.success, result.message
    assert result.q[4] == q0[4]
    position, rotation = fk_errors(panda, result.q, "panda_hand", target)
    assert position < POS_TOL and rotation < ROT_TOL


def test_a_position_goal_with_a_locked_joint(ur5):
    rng = np.random.default_rng(8)
    target = Target(ur5.position(ur5.random_configuration(rng)))
    q0 = np.array([0.4, -1.0, 1.0, 0.0, 0.5, 0.0])
    result = solve_numeric(ur5, target, q0=q0, locked_joints=["shoulder_pan_joint"])
    if result.success:  # a fixed pan may miss the point; then the failure must say so
        assert result.q[0] == 0.4
        assert fk_errors(ur5, result.q, None, target)[0] < POS_TOL
    else:
        assert result.reason is IKReason.NOT_CONVERGED


def test_seeds_of_a_generator_are_accepted(ur5):
    rng = np.random.default_rng(23)
    target = Target.from_transform(ur5.fk(ur5.random_configuration(rng)))
    result = solve_numeric(ur5, target, seed=np.random.default_rng(0))
    assert result.success


def test_an_unknown_locked_joint_is_refused_with_the_joints_there_are(ur5):
    with pytest.raises(NumericIKError, match="not a 1-DOF joint of ur5; joints: shoulder_pan_j"):
        solve_numeric(ur5, Target(np.array([0.3, 0.2, 0.4])), locked_joints=["elbow"])


def test_options_built_once_serve_many_calls(ur5):
    options = NumericOptions(method="sr", restarts=5, seed=3)
    rng = np.random.default_rng(41)
    for _ in range(5):
        target = Target.from_transform(ur5.fk(ur5.random_configuration(rng)))
        result = solve_numeric(ur5, target, options=options)
        same = solve_numeric(ur5, target, method="sr", restarts=5, seed=3)
        assert result.method == "sr" and result.iterations == same.iterations
        np.testing.assert_array_equal(result.best, same.best)


@pytest.mark.parametrize("pose", [True, False])
def test_a_cold_start_begins_at_the_seed_nearest_to_the_goal(panda, pose):
    # A goal placed exactly at one seed of the solver's library is met by that seed at once:
    # the matrix-vector form of the seed distance must rank it first.
    configurations = numeric_solver(panda, "panda_hand").seeding.library(pose)[0]
    for i in (0, 57, 200):
        T = panda.fk(configurations[i], "panda_hand")
        target = Target.from_transform(T) if pose else Target(T[:3, 3])
        result = solve_numeric(panda, target, "panda_hand")
        assert result.success and result.iterations == 0
        np.testing.assert_array_equal(result.q, configurations[i])


def test_joints_off_the_frames_chain_stay_at_q0(rhino):
    # The gripper does not move the tool, Roger's eyes and right arm do not move its left
    # hand: a solution changes nothing the goal does not ask for.
    q0 = rhino.neutral()
    q0[5] = 0.012  # gripper [m]
    goal = Target(rhino.position(rhino.random_configuration(5)))
    result = solve_numeric(rhino, goal, q0=q0)
    assert result.success and result.q[5] == 0.012
    roger = load_robot("roger")
    q0 = roger.random_configuration(2)
    result = solve_numeric(roger, Target([0.6, 0.5, 0.0]), "left_hand", q0=q0)
    assert result.success
    np.testing.assert_array_equal(result.q[[0, 1, 4, 5]], q0[[0, 1, 4, 5]])


def test_a_robot_without_joints_meets_a_goal_where_its_frame_is_or_none():
    robot = load_robot("compound_frames")
    here = solve_numeric(robot, Target([1.0, 1.0, 1.0]))
    assert here.success and here.q.shape == (0,) and here.stop is StopCause.CONVERGED
    elsewhere = solve_numeric(robot, Target([1.0, 1.0, 2.0]))
    assert not elsewhere.success and elsewhere.reason is IKReason.OUT_OF_REACH
    assert elsewhere.message == "out of reach: the robot has no joints to move its frame"


@pytest.mark.parametrize("method", ["dls", "sr", "pinv"])
@pytest.mark.parametrize(("fixture", "frame"), [("panda", "panda_hand"), ("rhino", None)])
def test_limits_are_never_violated(request, fixture, frame, method):
    # Goals at configurations on their limits, guesses far outside them, goals out of reach
    # of the orientation: every solution, and every best configuration of a failure, lies
    # within the limits exactly (no round-off past a bound).
    robot = request.getfixturevalue(fixture)
    lower, upper = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    rng = np.random.default_rng(17)
    for i in range(12):
        q = robot.random_configuration(rng)
        edge = rng.random(q.size) < 0.4
        q[edge] = np.where(rng.random(int(edge.sum())) < 0.5, lower[edge], upper[edge])
        T = robot.fk(q, frame)
        if i % 3 == 2:
            T = T @ rotx(0.7)
        q0 = q + rng.uniform(-4.0, 4.0, q.size)
        result = solve_numeric(
            robot, Target.from_transform(T), frame, q0=q0, method=method, restarts=4
        )
        for solution in [*result.solutions, result.best]:
            assert robot.within_limits(solution, tol=0.0), robot.limit_violations(solution, 0.0)
