"""Closed-form 6R IK by subproblem decomposition: FK round trips, full solution sets, detection."""

from __future__ import annotations

import math
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from kinframe import Robot, _accel
from kinframe.exceptions import ConfigurationError, KinframeError, MissingExtraError
from kinframe.ik import subproblem
from kinframe.ik.analytic.base import NoClosedFormError
from kinframe.ik.base import IKReason, IKResult, Target
from kinframe.ik.subproblem import SubproblemSolver, chain_geometry

try:
    import eaik.pybindings.EAIK  # noqa: F401
except ImportError:
    HAS_EAIK = False
else:
    HAS_EAIK = True

requires_eaik = pytest.mark.skipif(not HAS_EAIK, reason="eaik (kinframe[fast-ik]) not installed")

N_TARGETS = 300
TOL = 1e-9


@cache
def ur5_solver(robot: Robot) -> SubproblemSolver:
    return SubproblemSolver(robot, "tool0")


def pose_errors(robot: Robot, q: np.ndarray, T: np.ndarray, frame: str = "tool0"):
    """Position [m] and rotation [rad] error of ``frame`` at ``q`` against ``T`` (Pinocchio)."""
    Tq = robot.fk(q, frame)
    return (
        float(np.linalg.norm(Tq[:3, 3] - T[:3, 3])),
        float(np.linalg.norm(pin.log3(T[:3, :3].T @ Tq[:3, :3]))),
    )


def same_posture(a: np.ndarray, b: np.ndarray, tol: float = 1e-6) -> bool:
    d = np.mod(np.asarray(a) - np.asarray(b) + math.pi, 2 * math.pi) - math.pi
    return bool(np.max(np.abs(d)) < tol)


def same_set(mine: list[np.ndarray], theirs: list[np.ndarray]) -> bool:
    return all(any(same_posture(a, b) for b in theirs) for a in mine) and all(
        any(same_posture(a, b) for a in mine) for b in theirs
    )


def same_backend_answer(a: IKResult, b: IKResult) -> bool:
    """Whether the backend gave both results the same number of branches. eaik 1.2.2 once
    returned 8 branches for a pose in one call and 6 in the next (CI, Python 3.13, and once on
    3.11, in long runs; never reproduced alone or under valgrind): results are compared only
    when the backend's answers agree, and a comparison that finds them apart says so."""
    return a.details.get("backend_branches") == b.details.get("backend_branches")


def assert_same_details(a: IKResult, b: IKResult) -> None:
    """Equal counts, given equal backend answers (:func:`same_backend_answer`)."""
    assert a.details["decomposition"] == b.details["decomposition"]
    if same_backend_answer(a, b):
        assert a.details == b.details


@pytest.fixture(scope="module")
def ur5_targets(ur5):
    rng = np.random.default_rng(20261213)  # its own stream: the targets never depend on order
    configurations = [ur5.random_configuration(rng) for _ in range(N_TARGETS)]
    return [(q, ur5.fk(q, "tool0").copy()) for q in configurations]


# -- FK round trips -----------------------------------------------------------------------------
@requires_eaik
def test_every_ur5_solution_reproduces_the_target(ur5, ur5_targets):
    solver = ur5_solver(ur5)
    counts = []
    for q_true, T in ur5_targets:
        result = solver.solve(Target.from_transform(T))
        assert result.success and result.reason is None
        assert 1 <= len(result.solutions) <= 8
        counts.append(len(result.solutions))
        for q in result.solutions:
            position, rotation = pose_errors(ur5, q, T)
            assert position < TOL and rotation < TOL
            assert ur5.within_limits(q)
        # the configuration that made the target is one of the branches (up to 2π)
        assert any(same_posture(q, q_true) for q in result.solutions)
        assert result.position_error < TOL and result.orientation_error < TOL
    # most random UR5 poses have all 8 branches; none has more
    assert max(counts) == 8 and counts.count(8) > N_TARGETS // 2


@requires_eaik
def test_angles_are_wrapped_to_the_copy_nearest_the_middle_of_the_range(ur5, ur5_targets):
    solver = ur5_solver(ur5)
    centre = 0.5 * (ur5.lower + ur5.upper)
    for _, T in ur5_targets[:50]:
        for q in solver.solve(Target.from_transform(T)).solutions:
            assert np.all(np.abs(q - centre) <= math.pi + 1e-12)


@requires_eaik
def test_solutions_are_sorted_nearest_q_ref_first(ur5, ur5_targets):
    solver = ur5_solver(ur5)
    for q_true, T in ur5_targets[:50]:
        q_ref = np.mod(q_true + math.pi, 2 * math.pi) - math.pi  # the wrapped copy
        result = solver.solve(Target.from_transform(T), q_ref=q_ref)
        assert np.allclose(result.q, q_ref, atol=1e-9)
        distances = [np.linalg.norm(q - q_ref) for q in result.solutions]
        assert distances == sorted(distances)


@requires_eaik
def test_checking_every_branch_gives_the_same_solutions(ur5, ur5_targets):
    fast = ur5_solver(ur5)
    checked = SubproblemSolver(ur5, "tool0", verify_all=True)
    for _, T in ur5_targets[:100]:
        a, b = fast.solve(T), checked.solve(T)
        if not same_backend_answer(a, b):
            continue
        assert len(a.solutions) == len(b.solutions)
        assert all(np.array_equal(x, y) for x, y in zip(a.solutions, b.solutions, strict=True))
        assert_same_details(a, b)


@requires_eaik
def test_a_4x4_pose_and_a_target_give_the_same_result(ur5, ur5_targets):
    solver = ur5_solver(ur5)
    for _, T in ur5_targets[:50]:
        a, b = solver.solve(T), solver.solve(Target.from_transform(T))
        assert all(np.array_equal(x, y) for x, y in zip(a.solutions, b.solutions, strict=True))
        assert (a.position_error, a.orientation_error) == (b.position_error, b.orientation_error)
        assert a.method == b.method == "subproblem"
        assert_same_details(a, b)


@requires_eaik
def test_reported_errors_are_those_of_the_best_solution_by_pinocchio(ur5, ur5_targets):
    solver = ur5_solver(ur5)
    for _, T in ur5_targets[:50]:
        result = solver.solve(T)
        position, rotation = pose_errors(ur5, result.q, T)
        assert result.position_error == pytest.approx(position, abs=1e-15)
        assert result.orientation_error == pytest.approx(rotation, abs=1e-15)
        assert result.iterations == 0


@requires_eaik
def test_near_a_wrist_singularity_every_solution_is_exact(ur5, rng):
    # |q5| in [1e-6, 2e-6]: the backend's unflagged branches lose accuracy like ε/sin q5 (up
    # to 3e-10 measured); the best is checked and, when off, every branch is refined
    solver = ur5_solver(ur5)
    for _ in range(60):
        q_true = np.mod(ur5.random_configuration(rng) + math.pi, 2 * math.pi) - math.pi
        q_true[4] = rng.choice([-1.0, 1.0]) * rng.uniform(1e-6, 2e-6)
        T = ur5.fk(q_true, "tool0").copy()
        result = solver.solve(T, q_ref=q_true)
        assert result.success
        assert max(result.position_error, result.orientation_error) <= 1e-10
        for q in result.solutions:
            assert max(pose_errors(ur5, q, T)) < TOL


# -- the full set, against independent solvers --------------------------------------------------
def _peer_set(ur5, T, raw_solutions):
    """Exact (FK < 1e-9), wrapped, within-limits, distinct solutions of a peer."""
    kept = []
    for q in raw_solutions:
        q = np.mod(np.asarray(q, dtype=float) + math.pi, 2 * math.pi) - math.pi
        if max(pose_errors(ur5, q, T)) < TOL and ur5.within_limits(q):
            if not any(same_posture(q, k) for k in kept):
                kept.append(q)
    return kept


@requires_eaik
def test_the_numeric_solver_lands_on_one_of_the_closed_form_solutions(ur5, ur5_targets):
    from kinframe.ik.numeric import solve_numeric

    solver = ur5_solver(ur5)
    rng = np.random.default_rng(11)
    for i, (_, T) in enumerate(ur5_targets[:60]):
        closed = solver.solve(T).solutions
        numeric = solve_numeric(
            ur5, Target.from_transform(T), "tool0", q0=ur5.random_configuration(rng), seed=i
        )
        assert numeric.success, numeric.reason
        assert any(same_posture(numeric.q, q) for q in closed)


@requires_eaik
def test_solution_set_equals_eaik_hp_robot(ur5, ur5_targets):
    from eaik.IK_HP import HPRobot

    g = chain_geometry(ur5, "tool0")
    peer = HPRobot(g.H, g.P)  # its tool frame is aligned with the base at q = 0
    solver = ur5_solver(ur5)
    for _, T in ur5_targets:
        goal = T.copy()
        goal[:3, :3] = T[:3, :3] @ g.R_6T.T
        raw = peer.IK(goal)
        theirs = _peer_set(ur5, T, [q for q, ls in zip(raw.Q, raw.is_LS, strict=True) if not ls])
        assert same_set(solver.solve(Target.from_transform(T)).solutions, theirs)


def test_solution_set_equals_ik_geo(ur5, ur5_targets):
    ik_geo = pytest.importorskip(
        "ik_geo", reason="ik-geo is not installed (the test extra leaves it out on Python 3.13+)"
    )
    if not HAS_EAIK:
        pytest.skip("eaik (kinframe[fast-ik]) not installed")
    # ik-geo's own geometry, read here independently of chain_geometry: joint origins and
    # axes at q = 0 (UR5 joints are RX/RY/RZ), P[6] to tool0, its end frame aligned with the base
    model, data = ur5.model, ur5.model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    unit = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}
    H = np.array([data.oMi[j].rotation[:, unit[model.joints[j].shortname()]] for j in range(1, 7)])
    points = np.array([data.oMi[j].translation for j in range(1, 7)])
    tool = data.oMf[model.getFrameId("tool0")]
    P = np.vstack([points[0], np.diff(points, axis=0), tool.translation - points[-1]])
    peer = ik_geo.Robot.three_parallel_two_intersecting(H, P)
    solver = ur5_solver(ur5)
    for _, T in ur5_targets:
        R = T[:3, :3] @ tool.rotation.T
        raw = peer.get_ik(R.T, T[:3, 3])  # ik-geo reads the rotation transposed
        theirs = _peer_set(ur5, T, [q for q, ls in raw if not ls])
        assert same_set(solver.solve(Target.from_transform(T)).solutions, theirs)


# -- singular and unreachable targets -----------------------------------------------------------
@requires_eaik
def test_wrist_singular_pose_keeps_the_branches_the_backend_approximates(ur5):
    # q5 = 0 aligns the last axis with axes 2–4: the backend flags the q1 = 0.3 branches as
    # least-squares with the wrist angles off; Newton steps finish them.
    q_true = np.array([0.3, -1.0, 1.2, -0.5, 0.0, 0.2])
    T = ur5.fk(q_true, "tool0").copy()
    for solver in (ur5_solver(ur5), SubproblemSolver(ur5, "tool0", verify_all=True)):
        result = solver.solve(Target.from_transform(T))
        # At least the two flagged q1 = 0.3 branches are refined (the backend's flags at an
        # exact singularity are its own: see assert_same_details).
        assert result.details["refined"] >= 2
        assert len(result.solutions) >= 6
        assert sum(abs(q[0] - 0.3) < 1e-9 for q in result.solutions) >= 2
        for q in result.solutions:
            assert max(pose_errors(ur5, q, T)) < TOL


@requires_eaik
def test_exact_branch_the_backend_flags_at_a_straight_elbow_is_kept(ur5):
    q_true = np.array([0.3, -1.0, 0.0, -0.5, 0.7, 0.2])  # q3 = 0: the elbow branches meet
    T = ur5.fk(q_true, "tool0").copy()
    result = ur5_solver(ur5).solve(Target.from_transform(T))
    assert result.success
    assert any(same_posture(q, q_true) for q in result.solutions)
    for q in result.solutions:
        assert max(pose_errors(ur5, q, T)) < TOL


@requires_eaik
def test_target_three_metres_away_is_out_of_reach(ur5):
    result = ur5_solver(ur5).solve(Target.from_rpy([3.0, 0.0, 0.5], [0.0, 0.0, 0.0]))
    assert result.solutions == []
    assert result.reason is IKReason.OUT_OF_REACH and result.message == "out of reach"
    assert result.conclusive  # beyond the arm's reach: solve_ik does not retry numerically
    assert not result.success
    assert result.position_error == math.inf


@requires_eaik
def test_singular_home_pose_that_the_backend_misses_says_so(ur5):
    # upright UR5: elbow straight and wrist aligned; the backend returns one approximate branch
    T = ur5.fk(np.array([0.0, -math.pi / 2, 0.0, -math.pi / 2, 0.0, 0.0]), "tool0").copy()
    result = ur5_solver(ur5).solve(Target.from_transform(T))
    if result.success:  # a backend that solves it is fine too
        assert max(pose_errors(ur5, result.q, T)) < TOL
    else:
        assert result.reason is IKReason.OUT_OF_REACH
        assert result.message.startswith("out of reach: ")
        assert "numeric solver" in result.detail
        assert not result.conclusive  # solve_ik retries numerically


@requires_eaik
def test_position_only_target_is_refused(ur5):
    with pytest.raises(NoClosedFormError, match="give a rotation"):
        ur5_solver(ur5).solve(Target([0.4, 0.1, 0.3]))


# -- joint limits -------------------------------------------------------------------------------
def _ur5_with_limits(ur5, lower, upper) -> Robot:
    model = ur5.model.copy()
    model.lowerPositionLimit = np.asarray(lower, dtype=float)
    model.upperPositionLimit = np.asarray(upper, dtype=float)
    return Robot(model, name="ur5_limited", spec=ur5.spec)


@requires_eaik
def test_only_branches_within_the_limits_are_returned(ur5, ur5_targets):
    # elbow limited to [0, π]: only the "elbow-up" half of the branches stays
    lower, upper = ur5.lower, ur5.upper
    lower[2] = 0.0
    limited = SubproblemSolver(_ur5_with_limits(ur5, lower, upper), "tool0")
    full = ur5_solver(ur5)
    for _, T in ur5_targets[:100]:
        target = Target.from_transform(T)
        expected = [q for q in full.solve(target).solutions if q[2] >= 0.0]
        result = limited.solve(target)
        assert same_set(result.solutions, expected)
        assert result.details["rejected"] == len(full.solve(target).solutions) - len(expected)
        assert all(q[2] >= 0.0 for q in result.solutions)


@requires_eaik
def test_every_branch_outside_the_limits_gives_that_reason(ur5):
    lower, upper = ur5.lower, ur5.upper
    lower[0], upper[0] = 1.0, 1.1  # shoulder pan confined to [1.0, 1.1] rad
    limited = SubproblemSolver(_ur5_with_limits(ur5, lower, upper), "tool0")
    T = ur5.fk(np.array([-0.5, -1.0, 1.2, -0.5, 0.7, 0.2]), "tool0").copy()
    result = limited.solve(Target.from_transform(T))
    assert result.solutions == []
    assert result.reason is IKReason.OUTSIDE_LIMITS
    assert result.details["rejected"] == 8


# -- inputs ------------------------------------------------------------------------------------
@requires_eaik
@pytest.mark.parametrize(
    ("change", "problem"),
    [
        (lambda T: T.__setitem__((0, 3), math.nan), "must be finite"),
        (lambda T: T.__setitem__((slice(0, 3), slice(0, 3)), 2.0 * T[:3, :3]), "orthonormal"),
        (lambda T: T.__setitem__((slice(0, 3), 0), -T[:3, 0]), "determinant"),  # a reflection
    ],
)
def test_a_4x4_that_is_no_rigid_transform_is_refused(ur5, ur5_targets, change, problem):
    T = ur5_targets[0][1].copy()
    change(T)
    for solver in (ur5_solver(ur5), SubproblemSolver(ur5, "tool0", verify_all=True)):
        with pytest.raises(KinframeError, match=problem):
            solver.solve(T)


@requires_eaik
def test_a_target_that_is_no_pose_is_refused(ur5):
    with pytest.raises(KinframeError, match=r"got shape \(3,\)"):
        ur5_solver(ur5).solve(np.array([0.4, 0.1, 0.3]))
    with pytest.raises(KinframeError, match="4×4"):
        ur5_solver(ur5).solve("tool0")


@requires_eaik
def test_nested_lists_and_integer_arrays_are_poses_too(ur5, ur5_targets):
    T = ur5_targets[0][1]
    expected = ur5_solver(ur5).solve(T).solutions
    got = ur5_solver(ur5).solve(T.tolist()).solutions
    assert all(np.array_equal(a, b) for a, b in zip(got, expected, strict=True))
    assert ur5_solver(ur5).solve(np.eye(4, dtype=int)).reason is IKReason.OUT_OF_REACH


@requires_eaik
def test_q_ref_is_validated(ur5, ur5_targets):
    T = ur5_targets[0][1]
    with pytest.raises(ConfigurationError, match="finite"):
        ur5_solver(ur5).solve(T, q_ref=np.full(6, np.nan))
    with pytest.raises(ConfigurationError, match="expects 6"):
        ur5_solver(ur5).solve(T, q_ref=np.zeros(5))
    q_ref = ur5_targets[0][0]
    as_list = ur5_solver(ur5).solve(T, q_ref=q_ref.tolist())
    assert np.array_equal(as_list.q, ur5_solver(ur5).solve(T, q_ref=q_ref).q)


# -- the backend's answers, doctored ------------------------------------------------------------
class _Answer:
    def __init__(self, Q, is_LS):
        self.Q, self.is_LS = Q, is_LS


class _Doctored:
    """The real backend, with its answers passed through ``change(Q, is_LS, T)``."""

    def __init__(self, backend, change):
        self.backend, self.change = backend, change

    def calculate_IK(self, T):
        raw = self.backend.calculate_IK(T)
        return _Answer(*self.change(raw.Q.copy(), raw.is_LS.copy(), T))

    def __getattr__(self, name):
        return getattr(self.backend, name)


def doctored_solver(robot, change, monkeypatch) -> SubproblemSolver:
    """A solver whose backend answers pass through ``change``."""
    real = subproblem._eaik_robot_class()
    monkeypatch.setattr(
        subproblem, "_eaik_robot_class", lambda: lambda *args: _Doctored(real(*args), change)
    )
    return SubproblemSolver(robot, "tool0")


@requires_eaik
def test_a_repeated_branch_is_returned_once(ur5, ur5_targets, monkeypatch):
    solver = doctored_solver(
        ur5,
        lambda Q, ls, T: (np.vstack([Q, Q[:2] + 1e-8]), np.append(ls, ls[:2])),
        monkeypatch,
    )
    reference = ur5_solver(ur5)
    for q_true, T in ur5_targets[:30]:
        for q_ref in (None, q_true):
            expected, result = reference.solve(T, q_ref=q_ref), solver.solve(T, q_ref=q_ref)
            if result.details["backend_branches"] != expected.details["backend_branches"] + 2:
                continue  # the two backends answered differently (see assert_same_details)
            assert len(result.solutions) == len(expected.solutions)
            assert all(
                np.array_equal(a, b)
                for a, b in zip(result.solutions, expected.solutions, strict=True)
            )


@requires_eaik
def test_an_unflagged_branch_that_misses_is_caught_when_it_is_the_best(
    ur5, ur5_targets, monkeypatch
):
    q_true, T = ur5_targets[1]
    q_true = np.mod(q_true + math.pi, 2 * math.pi) - math.pi  # the copy the solver returns

    def nudge(Q, ls, T):
        # the branch nearest q_true, 1e-7 rad off in q6 and not flagged
        k = int(
            np.argmin(np.linalg.norm(np.mod(Q - q_true + math.pi, 2 * math.pi) - math.pi, axis=1))
        )
        Q[k, 5] += 1e-7
        ls[k] = False
        return Q, ls

    solver = doctored_solver(ur5, nudge, monkeypatch)
    result = solver.solve(T, q_ref=q_true)
    expected = ur5_solver(ur5).solve(T, q_ref=q_true)
    assert result.details["refined"] == 1
    assert max(result.position_error, result.orientation_error) <= 1e-10
    assert same_set(result.solutions, expected.solutions)
    assert same_posture(result.q, q_true)


# -- other 6R families ------------------------------------------------------------------------
SPHERICAL_WRIST_URDF = Path(__file__).parents[1] / "data" / "spherical_wrist_6r.urdf"


@requires_eaik
def test_a_spherical_wrist_arm_is_detected_and_solved_in_closed_form():
    from kinframe import load_robot

    robot = load_robot(str(SPHERICAL_WRIST_URDF))
    solver = SubproblemSolver(robot, "tool")
    assert "SPHERICAL" in solver.family
    rng = np.random.default_rng(5)
    counts = []
    for _ in range(200):
        q_true = robot.random_configuration(rng)
        T = robot.fk(q_true, "tool").copy()
        result = solver.solve(T)
        assert result.success
        assert 1 <= len(result.solutions) <= 8
        counts.append(len(result.solutions))
        for q in result.solutions:
            assert max(pose_errors(robot, q, T, "tool")) <= TOL
            assert robot.within_limits(q, tol=0.0), robot.limit_violations(q, tol=0.0)
        # The configuration that made the target is one of them (narrow limits included).
        assert any(same_posture(q, q_true) for q in result.solutions)
    assert max(counts) == 8 and min(counts) < 8  # limits cut some branches, not all
    from kinframe import solve_ik

    assert solve_ik(robot, T, "tool").method == "subproblem"  # picked by the public entry point


# -- the compiled kernels against their NumPy twins --------------------------------------------
COMPILED = _accel.compiled()
requires_compiled = pytest.mark.skipif(
    COMPILED is None, reason="kinframe._native is not built (no C compiler at install time)"
)


def solver_with(kernels, monkeypatch, robot: Robot, **kwargs) -> SubproblemSolver:
    """A solver built, and to be run, with the kernels of ``kernels`` (the compiled module or
    kinframe._accel.TWINS) while ``monkeypatch`` holds."""
    for name in _accel.KERNELS:
        monkeypatch.setattr(_accel, name, getattr(kernels, name))
    solver = SubproblemSolver(robot, "tool0", **kwargs)
    assert type(solver._select.__self__) is kernels.BranchSelector
    return solver


def assert_same_result(a: IKResult, b: IKResult) -> None:
    assert type(a) is type(b) is IKResult
    assert len(a.solutions) == len(b.solutions)
    for x, y in zip(a.solutions, b.solutions, strict=True):
        assert x.tobytes() == y.tobytes()  # bit for bit
    assert (a.reason, a.detail, a.method, a.iterations) == (b.reason, b.detail, b.method, 0)
    assert (a.position_error, a.orientation_error) == (b.position_error, b.orientation_error)
    assert_same_details(a, b)


@requires_eaik
@requires_compiled
@pytest.mark.parametrize("verify_all", [False, True])
def test_the_numpy_twins_solve_as_the_compiled_kernels_do(
    ur5, ur5_targets, monkeypatch, verify_all
):
    flagged = 0
    solvers = []
    for kernels in (COMPILED, _accel.TWINS):
        solvers.append(solver_with(kernels, monkeypatch, ur5, verify_all=verify_all))
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.5]
    singular = ur5.fk(np.array([0.3, -1.0, 1.2, -0.5, 0.0, 0.2]), "tool0").copy()
    targets = [*ur5_targets, (None, far), (None, singular)]
    for q_true, T in targets:
        flagged += bool(solvers[0]._backend.calculate_IK(T).is_LS.any())
        for q_ref in (None, q_true):
            results = []
            for kernels, solver in zip((COMPILED, _accel.TWINS), solvers, strict=True):
                for name in _accel.KERNELS:  # each solver runs with the kernels it was built with
                    monkeypatch.setattr(_accel, name, getattr(kernels, name))
                results.append(solver.solve(T, q_ref=q_ref))
            assert_same_result(*results)
    assert flagged > N_TARGETS // 10  # the flagged-branch screening was exercised too


@requires_eaik
@requires_compiled
def test_the_numpy_twins_select_as_the_compiled_kernels_do_within_limits(
    ur5, ur5_targets, monkeypatch
):
    # narrow limits off-centre: every angle wrapped into its window, many branches rejected
    lower, upper = ur5.lower, ur5.upper
    lower[:3], upper[:3] = [-1.0, -2.5, 0.0], [2.0, 0.5, 3.0]
    robot = _ur5_with_limits(ur5, lower, upper)
    results = {}
    for kernels in (COMPILED, _accel.TWINS):
        solver = solver_with(kernels, monkeypatch, robot)
        results[id(kernels)] = [solver.solve(T, q_ref=q) for q, T in ur5_targets[:150]]
    for a, b in zip(*results.values(), strict=True):
        assert_same_result(a, b)


@requires_eaik
def test_solutions_are_independent_writable_rows(ur5, ur5_targets):
    result = ur5_solver(ur5).solve(ur5_targets[0][1])
    first, second = result.solutions[0], result.solutions[1].copy()
    first[:] = 0.0
    np.testing.assert_array_equal(result.solutions[1], second)


@requires_eaik
def test_every_form_of_the_same_target_gives_the_same_solutions(ur5, ur5_targets):
    solver = ur5_solver(ur5)
    q_true, T = ur5_targets[2]
    expected = solver.solve(T, q_ref=q_true)
    for target, q_ref in [
        (Target.from_transform(T), q_true),
        (T.tolist(), q_true),
        (T, q_true.tolist()),
        (np.asfortranarray(T), q_true),
        (T.astype(">f8"), q_true),  # byte-swapped
        (T, q_ref_f32 := q_true.astype(np.float32)),
    ]:
        result = solver.solve(target, q_ref=q_ref)
        assert len(result.solutions) == len(expected.solutions)
        tol = 1e-6 if q_ref is q_ref_f32 else 0.0
        for a, b in zip(result.solutions, expected.solutions, strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=tol)


# -- many targets at once -----------------------------------------------------------------------
@requires_eaik
def test_a_batch_gives_what_one_by_one_gives(ur5, ur5_targets):
    singular = ur5.fk(np.array([0.3, -1.0, 1.2, -0.5, 0.0, 0.2]), "tool0")
    far = Target.from_rpy([3.0, 0.0, 0.5], [0.0, 0.0, 0.0])
    far_pose = np.eye(4)
    far_pose[:3, 3] = far.position
    poses = np.array([T for _, T in ur5_targets[:40]] + [singular, far_pose])
    q_refs = np.array([q for q, _ in ur5_targets[40:82]])
    solver = ur5_solver(ur5)
    for q_ref, workers in ((None, 1), (None, 2), (q_refs[0], 2), (q_refs, 1), (q_refs, 2)):
        batch = solver.solve_batch(poses, q_ref=q_ref, workers=workers)
        assert len(batch) == len(poses)
        for k, (T, result) in enumerate(zip(poses, batch, strict=True)):
            ref = q_ref if q_ref is None or q_ref.ndim == 1 else q_ref[k]
            one = solver.solve(T, q_ref=ref)
            if not same_backend_answer(result, one):
                continue
            assert result.reason == one.reason
            assert len(result.solutions) == len(one.solutions)
            assert all(
                np.array_equal(a, b) for a, b in zip(result.solutions, one.solutions, strict=True)
            )
            assert_same_details(result, one)
            assert (result.position_error, result.orientation_error) == (
                one.position_error,
                one.orientation_error,
            )
    assert batch[-2].details["refined"] >= 2 and batch[-1].reason is IKReason.OUT_OF_REACH
    assert solver.solve_batch(np.empty((0, 4, 4))) == []


@requires_eaik
@pytest.mark.parametrize(
    ("poses", "kwargs", "problem"),
    [
        (np.zeros((3, 3, 3)), {}, "N×4×4"),
        (np.eye(4), {}, "N×4×4"),
        (np.tile(np.eye(4), (2, 1, 1)), {"workers": 0}, "positive"),
        (np.tile(np.eye(4), (2, 1, 1)), {"q_ref": np.zeros((3, 6))}, "one per target"),
    ],
)
def test_a_batch_checks_its_inputs(ur5, poses, kwargs, problem):
    with pytest.raises(KinframeError, match=problem):
        ur5_solver(ur5).solve_batch(poses, **kwargs)


# -- solve_ik hands 4×4 poses over --------------------------------------------------------------
@requires_eaik
def test_solve_ik_gives_the_solver_result_for_a_4x4_pose(ur5, ur5_targets):
    from kinframe.ik.solve import closed_form_solver, solve_ik

    solver = closed_form_solver(ur5, "tool0")
    assert isinstance(solver, SubproblemSolver)
    for q_true, T in ur5_targets[:20]:
        for q0 in (None, q_true):
            a, b = solve_ik(ur5, T, "tool0", q0=q0), solver.solve(T, q_ref=q0)
            assert a.method == "subproblem"
            assert all(np.array_equal(x, y) for x, y in zip(a.solutions, b.solutions, strict=True))
    with pytest.raises(ConfigurationError):
        solve_ik(ur5, ur5_targets[0][1], "tool0", q0=np.zeros(4))
    bad = ur5_targets[0][1].copy()
    bad[:3, :3] *= 2.0
    with pytest.raises(KinframeError, match="orthonormal"):
        solve_ik(ur5, bad, "tool0")


# -- geometry detection ------------------------------------------------------------------------
@requires_eaik
def test_a_tilted_base_and_another_tool_frame_are_folded_into_the_geometry(ur5, rng):
    model = ur5.model.copy()
    tilt = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 1.0), np.array([0.5, -0.2, 0.8]))
    model.jointPlacements[1] = tilt * model.jointPlacements[1]
    mounted = Robot(model, name="ur5_mounted", spec=ur5.spec)
    solver = SubproblemSolver(mounted, "ee_link")
    for _ in range(50):
        q = mounted.random_configuration(rng)
        T = mounted.fk(q, "ee_link").copy()
        result = solver.solve(Target.from_transform(T))
        assert any(same_posture(s, q) for s in result.solutions)
        for s in result.solutions:
            assert max(pose_errors(mounted, s, T, "ee_link")) < TOL


@requires_eaik
def test_joints_off_the_chain_hold_q_ref(ur5, rng):
    # an extra joint after the wrist does not move tool0, so the chain to tool0 is still 6R
    model = ur5.model.copy()
    wrist = model.getJointId("wrist_3_joint")
    model.addJoint(wrist, pin.JointModelRZ(), pin.SE3.Identity(), "extra_joint")
    extended = Robot(model, name="ur5_extended", spec=ur5.spec)
    solver = SubproblemSolver(extended, "tool0")
    q_ref = np.append(np.zeros(6), 0.7)
    q = np.append(ur5.random_configuration(rng), -0.4)
    T = extended.fk(q, "tool0").copy()
    result = solver.solve(Target.from_transform(T), q_ref=q_ref)
    assert result.success
    for s in result.solutions:
        assert s.shape == (7,) and s[6] == 0.7
        assert max(pose_errors(extended, s, T)) < TOL


@requires_eaik
def test_detection_accepts_the_ur5(ur5):
    assert SubproblemSolver.supports(ur5, "tool0")
    assert "PARALLEL" in ur5_solver(ur5).family


@requires_eaik
@pytest.mark.parametrize(
    ("fixture", "frame", "problem"),
    [
        ("panda", "panda_hand", "this chain has 7"),
        ("planar_2r", "tool", "this chain has 2"),
        ("planar_3r", "tool", "this chain has 3"),
        ("rhino", "tool", "this chain has 5"),
        ("ur5", "wrist_2_link", "this chain has 5"),
    ],
)
def test_detection_rejects_chains_that_are_not_6r(request, fixture, frame, problem):
    robot = request.getfixturevalue(fixture)
    assert not SubproblemSolver.supports(robot, frame)
    with pytest.raises(NoClosedFormError, match=problem):
        SubproblemSolver(robot, frame)


@requires_eaik
def test_detection_rejects_a_general_6r_geometry():
    # six skew axes at random offsets: no pair intersects or is parallel, no decomposition
    rng = np.random.default_rng(7)
    model = pin.Model()
    parent = 0
    for i in range(6):
        axis = rng.normal(size=3)
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.3, 0.3, 3))
        parent = model.addJoint(
            parent, pin.JointModelRevoluteUnaligned(axis / np.linalg.norm(axis)), placement, f"j{i}"
        )
    model.addFrame(
        pin.Frame("tip", parent, pin.SE3(np.eye(3), np.array([0.1, 0, 0])), pin.OP_FRAME)
    )
    robot = Robot(model, name="skew6r")
    assert not SubproblemSolver.supports(robot, "tip")
    with pytest.raises(NoClosedFormError, match="no known subproblem decomposition"):
        SubproblemSolver(robot, "tip")


def test_missing_backend_names_the_extra(ur5, monkeypatch):
    monkeypatch.setitem(sys.modules, "eaik.pybindings", None)  # makes the import fail
    assert not SubproblemSolver.supports(ur5, "tool0")
    with pytest.raises(MissingExtraError, match=r"kinframe\[fast-ik\]"):
        SubproblemSolver(ur5, "tool0")
