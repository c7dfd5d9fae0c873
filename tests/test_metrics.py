"""Conditioning metrics (sections 3.6.1, 3.6.3): the chapter's numbers and finite differences."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from kinframe import KinframeError, load_robot
from kinframe.metrics import (
    Conditioning,
    JacobianError,
    condition_number,
    conditioning,
    force_ellipsoid,
    inverse_condition_number,
    jacobian_derivatives,
    jjt_eigen,
    joint_torques,
    manipulability,
    manipulability_gradient,
    min_singular_value,
    singular_values,
    velocity_ellipsoid,
)

L1 = L2 = 1.0  # planar_2r.urdf link lengths [m]


def jacobian_2r(t1: float, t2: float) -> np.ndarray:
    """Eq. 3.21, the closed form used as an oracle."""
    s1, c1, s12, c12 = math.sin(t1), math.cos(t1), math.sin(t1 + t2), math.cos(t1 + t2)
    return np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])


def test_planar_2r_task_jacobian_is_eq_3_21(planar_2r, rng):
    for _ in range(5):
        q = planar_2r.random_configuration(rng)
        np.testing.assert_allclose(
            planar_2r.task_jacobian(q, None, "planar"), jacobian_2r(*q), atol=1e-12
        )


def test_homework_2c_eigenvalues_and_eigenvectors_of_jjt(planar_2r):
    # θ1 = π/4, θ2 = π/2, l1 = l2 = 1: s1 = c1 = √2/2, θ1 + θ2 = 3π/4 so s12 = √2/2, c12 = −√2/2.
    #   J = [[−s1 − s12, −s12], [c1 + c12, c12]] = [[−√2, −√2/2], [0, −√2/2]]
    #   J Jᵀ = [[2 + 1/2, 1/2], [1/2, 1/2]] = [[5/2, 1/2], [1/2, 1/2]]
    # trace 3, det 5/4 − 1/4 = 1, so e = (3 ± √5)/2 ≈ 2.618, 0.382 (φ² and 1/φ², product 1).
    # (J Jᵀ − eI) v = 0 with first row (5/2 − e) v1 + v2/2 = 0 gives v ∝ (1, 2e − 5):
    #   e1 = (3 + √5)/2 → (1, √5 − 2);  e2 = (3 − √5)/2 → (1, −(2 + √5)), which the sign rule
    #   (largest entry positive) turns into (−1, 2 + √5).
    q = np.array([math.pi / 4, math.pi / 2])
    J = planar_2r.task_jacobian(q, None, "planar")
    r5 = math.sqrt(5.0)
    np.testing.assert_allclose(J @ J.T, [[2.5, 0.5], [0.5, 0.5]], atol=1e-12)
    e, E = jjt_eigen(J)
    np.testing.assert_allclose(e, [(3 + r5) / 2, (3 - r5) / 2], rtol=1e-12)
    v1 = np.array([1.0, r5 - 2.0]) / math.sqrt(1.0 + (r5 - 2.0) ** 2)
    v2 = np.array([-1.0, 2.0 + r5]) / math.sqrt(1.0 + (2.0 + r5) ** 2)
    np.testing.assert_allclose(E[:, 0], v1, atol=1e-12)
    np.testing.assert_allclose(E[:, 1], v2, atol=1e-12)
    # The velocity ellipsoid's semi-axes are √e_i = σ_i: (1 ± √5)/2 in absolute value, i.e.
    # φ ≈ 1.618 and 1/φ ≈ 0.618 (√((3 ± √5)/2) = (√5 ± 1)/2).
    vel = velocity_ellipsoid(J)
    np.testing.assert_allclose(vel.radii, [(r5 + 1) / 2, (r5 - 1) / 2], rtol=1e-12)
    np.testing.assert_allclose(vel.axes, E, atol=1e-12)
    np.testing.assert_allclose(force_ellipsoid(J).radii, [(r5 - 1) / 2, (r5 + 1) / 2], rtol=1e-12)


def test_singular_values_match_numpy_and_pad_tall_jacobians(rng):
    for shape in [(2, 2), (2, 3), (3, 7), (6, 6), (6, 7)]:
        J = rng.normal(size=shape)
        s = singular_values(J)
        np.testing.assert_allclose(s, np.linalg.svd(J, compute_uv=False), rtol=1e-12)
        assert np.all(np.diff(s) <= 0)
        np.testing.assert_allclose(s**2, np.linalg.eigvalsh(J @ J.T)[::-1], atol=1e-10)
    tall = rng.normal(size=(6, 2))
    s = singular_values(tall)
    assert s.shape == (6,)
    np.testing.assert_allclose(s[:2], np.linalg.svd(tall, compute_uv=False), rtol=1e-12)
    np.testing.assert_array_equal(s[2:], 0.0)
    assert min_singular_value(tall) == 0.0


def test_condition_numbers_follow_eq_3_22(planar_2r, rng):
    for _ in range(10):
        q = planar_2r.random_configuration(rng)
        J = jacobian_2r(*q)
        e = np.linalg.eigvalsh(J @ J.T)
        kappa = math.sqrt(e[1] / e[0])
        assert condition_number(J) == pytest.approx(kappa, rel=1e-9)
        assert inverse_condition_number(J) == pytest.approx(1.0 / kappa, rel=1e-9)
        assert 0.0 < inverse_condition_number(J) <= 1.0


@pytest.mark.parametrize("theta2", [0.0, math.pi, -math.pi])
def test_singular_2r_postures_give_inf_kappa_and_zero_manipulability(theta2):
    J = jacobian_2r(0.7, theta2)
    assert condition_number(J) == math.inf
    assert inverse_condition_number(J) == 0.0
    assert manipulability(J) == 0.0
    assert math.isinf(force_ellipsoid(J).radii[-1])
    assert velocity_ellipsoid(J).radii[-1] < 1e-12


def test_zero_jacobian_gives_no_nan():
    J = np.zeros((2, 3))
    assert condition_number(J) == math.inf
    assert inverse_condition_number(J) == 0.0
    assert manipulability(J) == 0.0
    assert np.all(np.isinf(force_ellipsoid(J).radii))
    np.testing.assert_array_equal(velocity_ellipsoid(J).radii, 0.0)


def test_manipulability_of_the_2r_is_l1_l2_abs_sin_theta2(planar_2r, rng):
    # det J = l1 l2 s2 (section 3.6 EXAMPLE); for a square J, √det(J Jᵀ) = |det J|.
    for _ in range(10):
        q = planar_2r.random_configuration(rng)
        J = planar_2r.task_jacobian(q, None, "planar")
        assert manipulability(J) == pytest.approx(L1 * L2 * abs(math.sin(q[1])), rel=1e-10)


def test_manipulability_is_sqrt_det_jjt_for_redundant_arms(panda, rng):
    J = panda.task_jacobian(panda.random_configuration(rng), None, "full")
    assert manipulability(J) == pytest.approx(math.sqrt(np.linalg.det(J @ J.T)), rel=1e-9)


def test_more_task_rows_than_joints_is_rank_deficient(planar_2r, rng):
    J = planar_2r.task_jacobian(planar_2r.random_configuration(rng), None, "full")  # 6×2
    assert manipulability(J) == 0.0
    assert condition_number(J) == math.inf


def test_velocity_ellipsoid_bounds_the_image_of_the_unit_joint_sphere(ur5, rng):
    J = ur5.task_jacobian(ur5.random_configuration(rng), None, "full")
    ell = velocity_ellipsoid(J)
    A = np.linalg.inv(J @ J.T)
    # Every unit joint velocity maps inside ẋᵀ(J Jᵀ)⁻¹ẋ ≤ 1 …
    thetadot = rng.normal(size=(200, 6))
    thetadot /= np.linalg.norm(thetadot, axis=1, keepdims=True)
    xdot = thetadot @ J.T
    assert np.all(np.einsum("ij,jk,ik->i", xdot, A, xdot) <= 1.0 + 1e-9)
    # … and the tips of the semi-axes r_i ê_i lie on its boundary.
    for i in range(6):
        tip = ell.radii[i] * ell.axes[:, i]
        assert tip @ A @ tip == pytest.approx(1.0, rel=1e-9)
    np.testing.assert_allclose(np.linalg.norm(ell.axes, axis=0), 1.0, rtol=1e-12)


def test_force_ellipsoid_tips_need_unit_torque(ur5, rng):
    J = ur5.task_jacobian(ur5.random_configuration(rng), None, "full")
    ell = force_ellipsoid(J)
    np.testing.assert_allclose(ell.radii, 1.0 / singular_values(J), rtol=1e-12)
    for i in range(6):
        tau = joint_torques(J, ell.radii[i] * ell.axes[:, i])
        assert np.linalg.norm(tau) == pytest.approx(1.0, rel=1e-9)


def test_homework_2b_ii_torques_for_1_newton_along_minus_y(planar_2r, rng):
    # τ = Jᵀ f with f = (0, −1) N picks minus the second row of Eq. 3.21:
    #   τ1 = −(l1 c1 + l2 c12),  τ2 = −l2 c12  [N·m].
    for _ in range(10):
        t1, t2 = planar_2r.random_configuration(rng)
        J = planar_2r.task_jacobian(np.array([t1, t2]), None, "planar")
        tau = joint_torques(J, [0.0, -1.0])
        expected = [-(L1 * math.cos(t1) + L2 * math.cos(t1 + t2)), -L2 * math.cos(t1 + t2)]
        np.testing.assert_allclose(tau, expected, atol=1e-12)


def test_conditioning_bundles_the_metrics(planar_3r, rng):
    q = planar_3r.random_configuration(rng)
    c = conditioning(planar_3r, q)  # planar robot: the 2×3 planar task by default
    J = planar_3r.task_jacobian(q, None, "planar")
    assert isinstance(c, Conditioning)
    np.testing.assert_allclose(c.singular_values, singular_values(J))
    assert c.min_singular_value == pytest.approx(min_singular_value(J))
    assert c.manipulability == pytest.approx(manipulability(J))
    assert c.condition_number == pytest.approx(condition_number(J))
    assert c.inverse_condition_number == pytest.approx(1.0 / c.condition_number)
    np.testing.assert_allclose(c.jjt_eigenvalues, np.linalg.eigvalsh(J @ J.T)[::-1], rtol=1e-9)
    np.testing.assert_allclose(c.velocity.radii * c.force.radii, 1.0, rtol=1e-12)
    assert c.velocity.volume_ratio == pytest.approx(c.manipulability)


def _fd_gradient(robot, q, frame, task, h=1e-6):
    g = np.empty(robot.nv)
    for k in range(robot.nv):
        dq = np.zeros(robot.nv)
        dq[k] = h
        up = manipulability(robot.task_jacobian(pin.integrate(robot.model, q, dq), frame, task))
        down = manipulability(robot.task_jacobian(pin.integrate(robot.model, q, -dq), frame, task))
        g[k] = (up - down) / (2 * h)
    return g


@pytest.mark.parametrize(
    ("fixture", "frame", "task"),
    [
        ("planar_2r", None, "planar"),
        ("planar_3r", None, "planar"),
        ("planar_3r", None, "planar_pose"),
        ("rhino", None, "position"),
        ("ur5", "tool0", "full"),
        ("panda", "panda_hand", "full"),
        ("panda", "panda_hand", "position"),
    ],
)
def test_manipulability_gradient_matches_finite_differences(request, fixture, frame, task):
    robot = request.getfixturevalue(fixture)
    rng = np.random.default_rng(11)
    for _ in range(3):
        q = robot.random_configuration(rng)
        g = manipulability_gradient(robot, q, frame, task)
        fd = _fd_gradient(robot, q, frame, task)
        np.testing.assert_allclose(g, fd, atol=1e-7 * max(1.0, np.abs(fd).max()))


@pytest.mark.parametrize(("fixture", "frame"), [("ur5", "tool0"), ("panda", "panda_hand")])
def test_jacobian_derivatives_match_finite_differences(request, fixture, frame):
    # tool0 and panda_hand sit at an offset from their parent joint: the change of point in
    # jacobian_derivatives must account for it.
    robot = request.getfixturevalue(fixture)
    q = robot.random_configuration(np.random.default_rng(5))
    J, dJ = jacobian_derivatives(robot, q, frame, "full")
    np.testing.assert_allclose(J, robot.task_jacobian(q, frame, "full"), atol=1e-14)
    h = 1e-6
    for k in range(robot.nv):
        dq = np.zeros(robot.nv)
        dq[k] = h
        fd = (
            robot.task_jacobian(pin.integrate(robot.model, q, dq), frame, "full")
            - robot.task_jacobian(pin.integrate(robot.model, q, -dq), frame, "full")
        ) / (2 * h)
        np.testing.assert_allclose(dJ[k], fd, atol=1e-8)


def test_manipulability_gradient_of_the_2r_closed_form(planar_2r, rng):
    # p = l1 l2 |s2|: ∂p/∂θ1 = 0 and ∂p/∂θ2 = l1 l2 sign(s2) c2.
    for _ in range(5):
        q = planar_2r.random_configuration(rng)
        g = manipulability_gradient(planar_2r, q)
        expected = [0.0, L1 * L2 * math.copysign(1.0, math.sin(q[1])) * math.cos(q[1])]
        np.testing.assert_allclose(g, expected, atol=1e-12)


def test_manipulability_gradient_at_a_singularity_points_out_of_it(planar_2r):
    q = np.array([0.4, 0.0])  # stretched: p = 0, a kink
    g = manipulability_gradient(planar_2r, q)
    assert np.all(np.isfinite(g))
    assert abs(g[1]) == pytest.approx(L1 * L2, rel=1e-9)
    # A small step along the returned gradient increases p.
    q_next = q + 1e-3 * g
    assert manipulability(planar_2r.task_jacobian(q_next, None, "planar")) > 0.0


def test_manipulability_gradient_is_zero_with_more_rows_than_joints(planar_2r, rng):
    q = planar_2r.random_configuration(rng)
    np.testing.assert_array_equal(manipulability_gradient(planar_2r, q, task="full"), 0.0)


def test_bad_inputs_raise_clear_errors(planar_2r):
    with pytest.raises(JacobianError, match="finite"):
        manipulability(np.array([[1.0, np.nan], [0.0, 1.0]]))
    with pytest.raises(JacobianError, match="2-D"):
        singular_values(np.zeros((2, 2, 2)))
    with pytest.raises(JacobianError, match="2 finite numbers"):
        joint_torques(np.eye(2), [1.0, 0.0, 0.0])
    with pytest.raises(KinframeError, match="unknown task"):
        conditioning(planar_2r, [0.1, 0.2], task="planer")


# -- robots at the edges: one degree of freedom, mimic joints ----------------------------------


def _fd_jacobian_derivatives(robot, q, frame, task, h=1e-6):
    """∂J/∂q_k by central differences along each tangent direction (pin.integrate)."""
    steps = h * np.eye(robot.nv)
    return np.array(
        [
            (
                robot.task_jacobian(pin.integrate(robot.model, q, dq), frame, task)
                - robot.task_jacobian(pin.integrate(robot.model, q, -dq), frame, task)
            )
            / (2 * h)
            for dq in steps
        ]
    )


def test_one_dof_jacobian_derivatives_are_the_closed_form():
    # l = 1 m about z: p = (cos θ, sin θ, 0), J_lin = (−sin θ, cos θ, 0), ∂J_lin/∂θ = −p, and
    # ω = (0, 0, 1) is constant.
    one_dof = load_robot("one_dof")
    for theta in (0.0, 0.7, -2.1):
        J, dJ = jacobian_derivatives(one_dof, [theta], None, "full")
        c, s = math.cos(theta), math.sin(theta)
        np.testing.assert_allclose(J, [[-s], [c], [0], [0], [0], [1]], atol=1e-15)
        np.testing.assert_allclose(dJ, [[[-c], [-s], [0], [0], [0], [0]]], atol=1e-15)
        assert manipulability_gradient(one_dof, [theta], None, "planar").tolist() == [0.0]


@pytest.mark.parametrize(
    ("name", "frame", "locked"),
    [
        ("tests/data/robotiq_2f85_like.urdf", "left_fingertip", None),
        ("panda", "panda_rightfinger", ()),  # panda_finger_joint2 mimics joint1
        ("panda", "panda_hand", ()),
    ],
)
def test_jacobian_derivatives_with_mimic_joints_match_finite_differences(name, frame, locked):
    # Pinocchio's kinematic Hessians refuse mimic joints.
    robot = load_robot(name, locked_joints=locked)
    assert any(j.kind == "mimic" for j in robot.joints)
    rng = np.random.default_rng(8)
    for _ in range(3):
        q = robot.random_configuration(rng)
        for task in ("full", "position"):
            J, dJ = jacobian_derivatives(robot, q, frame, task)
            np.testing.assert_allclose(J, robot.task_jacobian(q, frame, task), atol=1e-14)
            np.testing.assert_allclose(
                dJ, _fd_jacobian_derivatives(robot, q, frame, task), atol=1e-8
            )
        g = manipulability_gradient(robot, q, frame, "position")
        assert g.shape == (robot.nv,) and np.all(np.isfinite(g))


@pytest.mark.parametrize(
    ("name", "floating_base"),
    [("ur5", False), ("kinova", False), ("rhino_xr", False), ("solo12", True)],
)
def test_the_bracket_hessian_is_pinocchios_where_pinocchio_has_one(name, floating_base):
    # The mimic-joint path of jacobian_derivatives, on models Pinocchio's Hessians take:
    # revolute, continuous, prismatic joints and a free flyer.
    from kinframe.metrics import _world_hessian

    robot = load_robot(name, floating_base=floating_base)
    model, data = robot.model, robot.model.createData()
    jid = model.frames[robot.frame_id(None)].parentJoint
    q = robot.random_configuration(3)
    pin.computeJointJacobians(model, data, q)
    pin.computeJointKinematicHessians(model, data)
    H = pin.getJointKinematicHessian(model, data, jid, pin.WORLD)
    nv = model.nv
    expected = np.transpose(H.ravel(order="K").reshape(nv, nv, 6), (0, 2, 1))
    np.testing.assert_allclose(_world_hessian(robot.chain(None), data), expected, atol=1e-14)


def _bundled_names():
    from kinframe.registry import BUNDLED

    return list(BUNDLED)


@pytest.mark.parametrize("name", _bundled_names())
def test_every_bundled_robot_runs_kinframe_metrics(capsys, name):
    import json

    from kinframe.cli import EXIT_ERROR, main

    code = main(["metrics", name, "--json"])
    out, err = capsys.readouterr()
    robot = load_robot(name)
    if robot.nv == 0:  # compound_frames: refused in one line
        assert code == EXIT_ERROR and err.count("\n") == 1 and "no joints" in err
        return
    assert code == 0, err
    data = json.loads(out)
    held = load_robot(name, locked_joints=tuple(data["held"]))
    J = held.task_jacobian(np.array(data["q"]), data["frame"], data["task"])
    np.testing.assert_allclose(data["singular_values"], singular_values(J), atol=1e-12)
    np.testing.assert_allclose(
        data["manipulability_gradient"],
        manipulability_gradient(held, np.array(data["q"]), data["frame"], data["task"]),
        atol=1e-12,
    )


def test_kinframe_metrics_on_a_one_dof_robot_in_a_real_process():
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "kinframe.cli", "metrics", "one_dof", "--q", "0.5"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    # the planar task of a 1 m arm: J = (−sin θ, cos θ)ᵀ, σ = (1, 0)
    assert "singular values σ      = [1.000000, 0.000000]" in proc.stdout
