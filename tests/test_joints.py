"""Joint values and Pinocchio's q (kinframe.joints), and what a URDF's joints become."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import kinframe
from kinframe.exceptions import ConfigurationError, JointNotFoundError, KinframeError, URDFError
from kinframe.registry import example_robot_data_urdf

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def pendulum():
    return kinframe.load_robot("double_pendulum_continuous")


@pytest.fixture(scope="module")
def solo_floating():
    return kinframe.load_robot("solo12", floating_base=True)


@pytest.fixture(scope="module")
def gripper():
    return kinframe.load_robot(str(DATA / "robotiq_2f85_like.urdf"))


def _urdf(tmp_path: Path, body: str, name: str = "arm.urdf") -> Path:
    path = tmp_path / name
    path.write_text(f'<?xml version="1.0"?>\n<robot name="arm">\n{textwrap.dedent(body)}</robot>\n')
    return path


def test_continuous_joints_have_one_angle_each(pendulum):
    assert pendulum.nq == 4 and pendulum.n_values == 2
    assert pendulum.value_names == ["joint1", "joint2"]
    assert [j.kind for j in pendulum.joints] == ["continuous", "continuous"]
    q = pendulum.q_from_values([0.3, -2.0])
    np.testing.assert_allclose(q, [np.cos(0.3), np.sin(0.3), np.cos(-2.0), np.sin(-2.0)])
    np.testing.assert_allclose(pendulum.values_from_q(q), [0.3, -2.0])


@pytest.mark.parametrize("pair", [(0.5, 0.0), (0.0, 0.0), (2.0, 2.0)])
def test_a_continuous_pair_off_the_unit_circle_is_refused(pendulum, pair):
    with pytest.raises(ConfigurationError, match=r"joint1.*not 1: it is not a rotation.*joint"):
        pendulum.fk([*pair, 1.0, 0.0])


def test_a_continuous_pair_with_round_off_is_renormalised(pendulum):
    q = pendulum.check_q([1.0 + 1e-9, 0.0, 0.0, 1.0])
    assert np.hypot(q[0], q[1]) == pytest.approx(1.0, abs=1e-15)
    R = pendulum.fk([1.0 + 1e-9, 0.0, 0.0, 1.0])[:3, :3]
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)


@pytest.mark.parametrize("quat", [(0, 0, 1, 1), (0, 0, 0, 0), (0.1, 0, 0, 0.5)])
def test_a_quaternion_that_is_not_a_rotation_is_refused(solo_floating, quat):
    q = solo_floating.neutral()
    q[3:7] = quat
    with pytest.raises(ConfigurationError, match="quaternion of floating joint 'root_joint'"):
        solo_floating.fk(q)


def test_a_floating_base_has_six_values_x_y_z_roll_pitch_yaw(solo_floating):
    assert solo_floating.base_joint == "root_joint"
    assert solo_floating.value_names[:6] == [
        f"root_joint.{s}" for s in ("x", "y", "z", "roll", "pitch", "yaw")
    ]
    values = np.zeros(18)
    values[:6] = [0.1, -0.2, 0.3, 0.2, -0.4, 1.0]
    T = solo_floating.fk(solo_floating.q_from_values(values), "base_link")
    np.testing.assert_allclose(T[:3, 3], [0.1, -0.2, 0.3])
    np.testing.assert_allclose(T[:3, :3], pin.rpy.rpyToMatrix(0.2, -0.4, 1.0), atol=1e-12)
    assert solo_floating.velocity_names[:6] == [
        f"root_joint.{s}" for s in ("vx", "vy", "vz", "wx", "wy", "wz")
    ]


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_joint_values_round_trip_through_q(solo_floating, seed):
    q = solo_floating.random_configuration(seed)
    values = solo_floating.values_from_q(q)
    back = solo_floating.q_from_values(values)
    # The same point of the manifold: a quaternion and its negative are one rotation.
    np.testing.assert_allclose(pin.difference(solo_floating.model, q, back), 0, atol=1e-9)


def test_the_base_is_fixed_by_name_and_by_path_alike():
    path = example_robot_data_urdf("solo12")
    by_name, by_path = kinframe.load_robot("solo12"), kinframe.load_robot(str(path))
    assert (by_name.nq, by_path.nq) == (12, 12)
    assert by_name.base_joint is None and by_path.base_joint is None
    free_name = kinframe.load_robot("solo12", floating_base=True)
    free_path = kinframe.load_robot(str(path), floating_base=True)
    assert (free_name.nq, free_path.nq) == (19, 19)
    assert free_name.default_frame == free_path.default_frame


def test_mimic_joints_follow_their_leader(gripper):
    assert gripper.n_values == 1 and gripper.value_names == ["finger_joint"]
    mimics = {j.name: (j.leader, j.scaling) for j in gripper.joints if j.kind == "mimic"}
    assert len(mimics) == 5 and {leader for leader, _ in mimics.values()} == {"finger_joint"}
    assert mimics["left_inner_finger_joint"][1] == -1.0
    # Closing the gripper moves both fingertips towards each other, symmetrically.
    open_, closed = (gripper.frame_placements([v]) for v in (0.0, 0.7))
    gap = [abs(p["left_fingertip"][1, 3] - p["right_fingertip"][1, 3]) for p in (open_, closed)]
    assert gap[1] < gap[0]
    for p in (open_, closed):
        assert p["left_fingertip"][1, 3] == pytest.approx(-p["right_fingertip"][1, 3], abs=1e-9)
    # A value for a mimic joint is refused in favour of its leader.
    with pytest.raises(ConfigurationError, match="mimic of 'finger_joint'"):
        gripper.values_from_mapping({"right_outer_knuckle_joint": 0.3})


def test_panda_fingers_are_one_joint():
    panda = kinframe.load_robot("panda")
    assert "panda_finger_joint2" not in panda.joint_names and panda.n_values == 8


def test_named_values_set_only_those_joints():
    rhino = kinframe.load_robot("rhino_xr")
    values = rhino.values_from_mapping({"waist": 0.3, "elbow": 0.5})
    expected = rhino.values_from_q(rhino.neutral())
    expected[[0, 2]] = [0.3, 0.5]
    np.testing.assert_allclose(values, expected)
    with pytest.raises(JointNotFoundError, match="did you mean"):
        rhino.values_from_mapping({"elbw": 0.5})


def test_neutral_lies_within_the_limits():
    b1 = kinframe.load_robot("b1")  # knees limited to [-2.6, -0.6]
    assert b1.within_limits(b1.neutral())
    assert b1.values_from_q(b1.neutral())[b1.value_names.index("FL_calf_joint")] == -0.6


def test_a_zero_axis_is_refused(tmp_path):
    path = _urdf(
        tmp_path,
        """
        <link name="base"/><link name="arm"/>
        <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
          <axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        """,
    )
    with pytest.raises(URDFError, match=r"'j1' has axis xyz='0 0 0', not a direction"):
        kinframe.load_robot(str(path))


def test_attributes_of_other_tools_namespaces_load_as_pinocchio_loads_them(tmp_path):
    path = _urdf(
        tmp_path,
        """
        <link name="base"><drake:visual_hint value="x"/></link><link name="arm"/>
        <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
          <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
          <drake:rotor_inertia value="0.1"/><drake:gear_ratio value="100"/></joint>
        """,
    )
    model = pin.buildModelFromUrdf(str(path))  # Pinocchio loads it: so does kinframe
    robot = kinframe.load_robot(str(path))
    assert robot.nq == model.nq == 1
    np.testing.assert_allclose(
        robot.fk([0.4], "arm"), pin.exp6(np.r_[0, 0, 0, 0, 0, 0.4]).homogeneous
    )


def test_an_sdf_only_robot_is_refused_in_one_line():
    with pytest.raises(KinframeError, match="cassie.*SDF.*URDF models only") as info:
        kinframe.load_robot("cassie")
    assert "\n" not in str(info.value)
    assert "cassie" not in kinframe.example_robot_data_names()


def test_a_robot_by_name_is_its_urdf_by_path():
    for name in ("ur5", "panda", "talos", "kinova"):
        by_name = kinframe.load_robot(name)
        by_path = kinframe.load_robot(str(example_robot_data_urdf(name)))
        assert by_name.frame_names == by_path.frame_names
        q = by_name.random_configuration(0)
        np.testing.assert_allclose(by_name.fk(q), by_path.fk(q, by_name.default_frame))


def test_value_bounds_are_the_urdf_limits_of_plain_values_only(solo_floating, pendulum):
    lower, upper = solo_floating.joint_space.value_bounds()
    assert np.all(np.isinf(lower[:6])) and np.all(np.isinf(upper[:6]))  # the free base
    rhino = kinframe.load_robot("rhino_xr")
    lo, hi = rhino.joint_space.value_bounds()
    np.testing.assert_array_equal(lo, rhino.lower)
    np.testing.assert_array_equal(hi, rhino.upper)
    lo, hi = pendulum.joint_space.value_bounds()  # continuous: no limits
    assert np.all(np.isinf(lo)) and np.all(np.isinf(hi))
    units = [u for j in solo_floating.joint_space.independent for u in j.value_units]
    assert units[:6] == ["m", "m", "m", "rad", "rad", "rad"] and set(units[6:]) == {"rad"}
