"""Robot: loading, FK and Jacobians against the chapter's closed forms (finite differences:
tests/test_jacobians.py)."""

import numpy as np
import pinocchio as pin
import pytest

from kinframe import (
    ConfigurationError,
    FrameNotFoundError,
    JointNotFoundError,
    KinframeError,
    Robot,
    RobotNotFoundError,
    URDFError,
    load_robot,
)
from kinframe.transforms import compose, rot, trans

L1 = L2 = 1.0  # planar_2r link lengths (urdf/planar_2r.urdf)
L3R = (1.0, 0.8, 0.6)  # planar_3r link lengths (urdf/planar_3r.urdf)


def fk_2r(q):
    t1, t2 = q
    return np.array(
        [L1 * np.cos(t1) + L2 * np.cos(t1 + t2), L1 * np.sin(t1) + L2 * np.sin(t1 + t2)]
    )


def jacobian_2r(q):
    """Eq. 3.21."""
    t1, t2 = q
    s1, c1, s12, c12 = np.sin(t1), np.cos(t1), np.sin(t1 + t2), np.cos(t1 + t2)
    return np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])


def test_2r_fk_and_jacobian_match_the_closed_forms_on_1000_configurations(planar_2r, rng):
    for _ in range(1000):
        q = planar_2r.random_configuration(rng)
        T = planar_2r.fk(q)
        np.testing.assert_allclose(T[:2, 3], fk_2r(q), atol=1e-12)
        # the end frame is rotated by θ1 + θ2 about ẑ (section 3.3)
        np.testing.assert_allclose(T[:3, :3], rot("z", q.sum())[:3, :3], atol=1e-12)
        J = planar_2r.planar_jacobian(q)
        np.testing.assert_allclose(J, jacobian_2r(q), atol=1e-12)
        # the chapter's determinant: det J = l1 l2 s2
        assert np.linalg.det(J) == pytest.approx(L1 * L2 * np.sin(q[1]), abs=1e-12)


def test_2r_fk_equals_the_chapter_transform_product(planar_2r, rng):
    for _ in range(50):
        t1, t2 = planar_2r.random_configuration(rng)
        T = compose(rot("z", t1), trans("x", L1), rot("z", t2), trans("x", L2))
        np.testing.assert_allclose(planar_2r.fk([t1, t2]), T, atol=1e-12)


def test_3r_jacobian_of_section_3_7(planar_3r, rng):
    l1, l2, l3 = L3R
    for _ in range(200):
        q = planar_3r.random_configuration(rng)
        t1, t12, t123 = np.cumsum(q)
        s1, s12, s123 = np.sin([t1, t12, t123])
        c1, c12, c123 = np.cos([t1, t12, t123])
        J = np.array(
            [
                [-l1 * s1 - l2 * s12 - l3 * s123, -l2 * s12 - l3 * s123, -l3 * s123],
                [l1 * c1 + l2 * c12 + l3 * c123, l2 * c12 + l3 * c123, l3 * c123],
            ]
        )
        np.testing.assert_allclose(planar_3r.planar_jacobian(q), J, atol=1e-12)
        x = l1 * c1 + l2 * c12 + l3 * c123
        y = l1 * s1 + l2 * s12 + l3 * s123
        np.testing.assert_allclose(planar_3r.position(q)[:2], [x, y], atol=1e-12)


def test_prismatic_joint_fk_and_3x2_jacobian_of_homework_6():
    robot = load_robot("two_dof")
    assert robot.joint_types() == ["revolute", "prismatic"]
    for theta, d in [(0.0, 0.0), (0.7, 0.5), (-2.0, 0.75)]:
        r = 0.25 + d
        np.testing.assert_allclose(
            robot.position([theta, d]), [r * np.cos(theta), r * np.sin(theta), 0], atol=1e-12
        )
        J = robot.planar_jacobian([theta, d], orientation=True)
        expected = np.array(
            [[-r * np.sin(theta), np.cos(theta)], [r * np.cos(theta), np.sin(theta)], [1, 0]]
        )
        np.testing.assert_allclose(J, expected, atol=1e-12)


def test_one_dof_jacobian_of_homework_5():
    robot = load_robot("one_dof")
    for theta in np.linspace(-3, 3, 7):
        np.testing.assert_allclose(
            robot.planar_jacobian([theta]), [[-np.sin(theta)], [np.cos(theta)]], atol=1e-12
        )


def test_compound_frames_has_no_joints_and_gives_figure_3_4(rng):
    robot = load_robot("compound_frames")
    assert robot.nq == 0
    T = robot.fk(robot.neutral())
    np.testing.assert_allclose(T[:3, 3], [1, 1, 1], atol=1e-12)
    np.testing.assert_allclose((T @ [1, 0, 0, 1])[:3], [1 + np.sqrt(0.5), 1, 1 + np.sqrt(0.5)])
    np.testing.assert_allclose(robot.fk([], "frame_2")[:3, 3], [1, 1, 0], atol=1e-12)


def test_jacobian_references_are_consistent(ur5, rng):
    q = ur5.random_configuration(rng)
    R = ur5.fk(q)[:3, :3]
    J_wa = ur5.jacobian(q, reference="world_aligned")
    J_local = ur5.jacobian(q, reference="local")
    np.testing.assert_allclose(J_wa[:3], R @ J_local[:3], atol=1e-12)
    np.testing.assert_allclose(J_wa[3:], R @ J_local[3:], atol=1e-12)
    J_world = ur5.jacobian(q, reference="world")
    p = ur5.position(q)
    # world (spatial) linear velocity is that of the point at the world origin: v0 = v_p - ω × p
    np.testing.assert_allclose(J_world[:3], J_wa[:3] - np.cross(J_wa[3:].T, p).T, atol=1e-12)
    with pytest.raises(KinframeError, match="world_aligned"):
        ur5.jacobian(q, reference="body")


def test_task_jacobians_pick_rows(planar_3r, rng):
    q = planar_3r.random_configuration(rng)
    J = planar_3r.jacobian(q)
    assert planar_3r.task_jacobian(q, task="position").shape == (3, 3)
    np.testing.assert_allclose(planar_3r.planar_jacobian(q, orientation=True), J[[0, 1, 5]])
    with pytest.raises(KinframeError, match="planar_pose"):
        planar_3r.task_jacobian(q, task="wrist")


def test_example_robot_data_robots_load_with_their_end_effector(ur5, panda):
    assert ur5.nq == 6 and ur5.default_frame == "tool0"
    assert panda.nq == 7 and panda.default_frame == "panda_hand"
    assert ur5.visual_model.ngeoms > 0
    q = ur5.random_configuration(0)
    assert ur5.within_limits(q)
    np.testing.assert_allclose(
        ur5.jacobian(q),
        pin.computeFrameJacobian(
            ur5.model, ur5.model.createData(), q, ur5.frame_id(), pin.LOCAL_WORLD_ALIGNED
        ),
    )


def test_random_configurations_are_seeded_and_within_limits(bundled_robot):
    robot = bundled_robot
    a, b = robot.random_configuration(7), robot.random_configuration(7)
    np.testing.assert_array_equal(a, b)
    assert robot.within_limits(a)
    assert robot.within_limits(robot.clip(robot.upper + 1.0))


def test_continuous_joints_accept_plain_joint_values(tmp_path):
    urdf = tmp_path / "wheel.urdf"
    urdf.write_text(
        """<robot name="wheel">
  <link name="base_link"/>
  <link name="wheel"/>
  <link name="marker"/>
  <joint name="spin" type="continuous">
    <parent link="base_link"/><child link="wheel"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="marker_joint" type="fixed">
    <parent link="wheel"/><child link="marker"/><origin xyz="0.5 0 0"/>
  </joint>
</robot>"""
    )
    robot = Robot.from_urdf(urdf)
    assert (robot.nq, robot.nv) == (2, 1)
    assert robot.joint_types() == ["continuous"]
    assert robot.default_frame == "marker"
    np.testing.assert_allclose(robot.position([np.pi / 2]), [0, 0.5, 0], atol=1e-12)
    np.testing.assert_allclose(robot.check_q([np.pi / 2]), [0, 1], atol=1e-12)
    assert robot.within_limits(robot.random_configuration(1))


# -- error paths ------------------------------------------------------------------------------
def test_unknown_robot_lists_names():
    with pytest.raises(RobotNotFoundError, match="did you mean planar_2r") as info:
        load_robot("planar_2x")
    assert "rhino_xr" in str(info.value) and "ur5" in info.value.available


def test_unknown_frame_lists_close_matches(planar_2r):
    with pytest.raises(FrameNotFoundError, match="did you mean tool"):
        planar_2r.fk([0, 0], "tol")
    with pytest.raises(JointNotFoundError, match="did you mean joint1"):
        planar_2r.joint_id("joint_1")


@pytest.mark.parametrize(
    ("q", "match"),
    [
        ([0.1, 0.2, 0.3], "expects 2 joint values \\(joint1, joint2\\), got 3"),
        ([0.1], "expects 2 joint values"),
        ([np.nan, 0.0], "joint1=nan"),
        ([0.0, np.inf], "joint2=inf"),
        (["a", "b"], "must be 2 numbers"),
    ],
)
def test_bad_configurations_name_the_expected_size(planar_2r, q, match):
    with pytest.raises(ConfigurationError, match=match):
        planar_2r.fk(q)
    with pytest.raises(ConfigurationError):
        planar_2r.jacobian(q)


def test_malformed_urdf_names_the_file_and_the_problem(tmp_path):
    broken = tmp_path / "broken.urdf"
    broken.write_text('<robot name="x"><link name="a"></robot>')
    with pytest.raises(URDFError, match="broken.urdf.*not well-formed XML"):
        load_robot(str(broken))
    not_robot = tmp_path / "thing.urdf"
    not_robot.write_text("<model/>")
    with pytest.raises(URDFError, match="expected <robot>"):
        load_robot(str(not_robot))
    dangling = tmp_path / "dangling.urdf"
    dangling.write_text(
        '<robot name="d"><link name="a"/><joint name="j" type="revolute">'
        '<parent link="a"/><child link="missing"/><limit lower="0" upper="1" effort="1" '
        'velocity="1"/></joint></robot>'
    )
    with pytest.raises(URDFError, match="dangling.urdf"):
        load_robot(str(dangling))
    with pytest.raises(URDFError, match="no such file"):
        load_robot(str(tmp_path / "absent.urdf"))
    with pytest.raises(URDFError, match="directory"):
        load_robot(str(tmp_path))


JOINT = (
    '<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute">'
    '<parent link="a"/><child link="b"/>{}</joint></robot>'
)


@pytest.mark.parametrize(
    ("body", "reason"),
    [
        ("", "does not specify limits"),
        ('<origin xyz="abc 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/>', "abc"),
        ('<limit lower="1" upper="-1" effort="1" velocity="1"/>', "lower > upper: j \\[1, -1\\]"),
    ],
)
def test_urdf_errors_give_urdfdoms_reason_in_one_message(tmp_path, capfd, body, reason):
    path = tmp_path / "r.urdf"
    path.write_text(JOINT.format(body))
    with pytest.raises(URDFError, match=reason):
        load_robot(str(path))
    assert capfd.readouterr().err == ""  # nothing leaks to stderr besides the error itself


def test_locking_joints_builds_a_reduced_robot(panda):
    full = load_robot("panda")  # panda_finger_joint2 mimics panda_finger_joint1
    assert full.nq == 8 and panda.nq == 7
    q = panda.random_configuration(3)
    np.testing.assert_allclose(panda.fk(q), full.fk(np.r_[q, 0.0]), atol=1e-12)
    # Holding a leader holds its mimic joints too.
    held = full.locked(["panda_finger_joint1"])
    assert held.nq == 7 and set(held.held_joints) == {"panda_finger_joint1", "panda_finger_joint2"}
