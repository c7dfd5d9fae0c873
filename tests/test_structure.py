"""The end effector, tool-frame candidates and gripper joints read from a model's structure."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from example_robot_data.robots_loader import ROBOTS  # a dependency of kinframe: never skipped
from example_robot_data.utils import getModelPath

from kinframe.exceptions import KinframeError
from kinframe.registry import urdf_dir
from kinframe.structure import end_effector_frame, gripper_joints, tool_frame_candidates

# Words no default tool frame may carry (the last frames that the old default picked among them).
SENSOR_WORDS = ("sonar", "radar", "imu", "laser", "lidar", "camera", "rgbd", "optical", "depth")


def _erd_urdfs() -> dict[str, tuple[Path, bool]]:
    """URDF path and free-flyer flag of every example-robot-data robot, without loading it."""
    out = {}
    for name, loader in sorted(ROBOTS.items()):
        if not loader.urdf_filename:  # cassie is an SDF model
            continue
        relative = str(Path(loader.path) / loader.urdf_subpath / loader.urdf_filename)
        folder = loader.model_path or getModelPath(relative)
        out[name] = (Path(folder) / relative, bool(loader.free_flyer))
    return out


ERD = _erd_urdfs()


@cache
def erd_model(name: str, floating: bool | None = None, mimic: bool = True) -> pin.Model:
    """Model of an example-robot-data robot (its loader's base unless ``floating`` is given).

    Pinocchio refuses mimic joints on a few models (a mimic joint outside the tree); those are
    built without mimic joints, as a loader would fall back to.
    """
    path, free_flyer = ERD[name]
    root = (pin.JointModelFreeFlyer(),) if (free_flyer if floating is None else floating) else ()
    if mimic:
        try:
            return pin.buildModelFromUrdf(str(path), *root, mimic=True)
        except ValueError:
            pass
    return pin.buildModelFromUrdf(str(path), *root)


@cache
def bundled_model(name: str) -> pin.Model:
    return pin.buildModelFromUrdf(str(urdf_dir() / f"{name}.urdf"), mimic=True)


def frame(model: pin.Model, name: str) -> pin.Frame:
    """The body (or operational) frame called ``name``."""
    matches = [
        f
        for f in model.frames
        if f.name == name and f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
    ]
    assert matches, f"{name} is not a body frame"
    return matches[0]


def chain_length(model: pin.Model, joint: int) -> int:
    """Joints from the root to ``joint``, a floating base not counted."""
    support = list(model.supports[joint])[1:]
    return sum(1 for j in support if model.joints[j].shortname() != "JointModelFreeFlyer")


def test_every_example_robot_data_urdf_is_listed():
    assert {"ur5", "panda", "baxter", "go2", "tiago", "talos", "kinova"} <= set(ERD)
    assert "cassie" not in ERD


# -- the robots named in issue 11 ---------------------------------------------------------------
def test_ur5_tool_is_tool0():
    model = erd_model("ur5")
    assert end_effector_frame(model) == "tool0"
    assert gripper_joints(model) == []
    assert tool_frame_candidates(model)[0] == "tool0"


def test_panda_tool_is_the_hand_tcp_and_its_fingers_are_gripper_joints():
    model = erd_model("panda")
    assert model.frames[len(model.frames) - 1].name == "panda_hand_tcp"
    assert end_effector_frame(model) == "panda_hand_tcp"
    assert gripper_joints(model) == ["panda_finger_joint1", "panda_finger_joint2"]
    assert model.joints[model.getJointId("panda_finger_joint2")].shortname() == "JointModelMimic"
    assert "panda_hand" in tool_frame_candidates(model)


def test_baxter_tool_is_a_gripper_not_the_sonar_ring():
    model = erd_model("baxter")
    assert model.frames[len(model.frames) - 1].name == "sonar_ring"  # the old default
    tool = end_effector_frame(model)
    assert tool == "left_gripper"
    assert model.names[frame(model, tool).parentJoint] == "left_w2"  # the arm's last joint
    # The other arm is as long: it is the next candidate.
    assert tool_frame_candidates(model)[:2] == ["left_gripper", "right_gripper"]
    assert gripper_joints(model) == [
        "l_gripper_l_finger_joint",
        "l_gripper_r_finger_joint",
        "r_gripper_l_finger_joint",
        "r_gripper_r_finger_joint",
    ]


@pytest.mark.parametrize("floating", [True, False])
def test_go2_tool_is_a_foot_not_the_radar(floating):
    model = erd_model("go2", floating=floating)
    assert model.frames[len(model.frames) - 1].name == "radar"
    assert end_effector_frame(model) == "FL_foot"
    assert tool_frame_candidates(model) == ["FL_foot", "FR_foot", "RL_foot", "RR_foot"]
    assert gripper_joints(model) == []


def test_tiago_tool_is_the_arm_grasping_frame_not_the_base_laser():
    model = erd_model("tiago")
    assert model.frames[len(model.frames) - 1].name == "rgbd_laser_link"
    tool = end_effector_frame(model)
    assert tool == "hand_grasping_frame"
    assert model.names[frame(model, tool).parentJoint] == "arm_7_joint"
    candidates = tool_frame_candidates(model)
    assert "arm_tool_link" in candidates and "head_2_link" in candidates
    # The hand's fingers (seven joints each, named like fingers) are gripper joints, the arm's
    # joints are not.
    grip = gripper_joints(model)
    assert "hand_thumb_joint" in grip and "hand_index_flex_3_joint" in grip
    assert not any(name.startswith(("arm_", "torso_", "head_")) for name in grip)


@pytest.mark.parametrize("floating", [True, False])
def test_talos_tool_is_on_a_wrist_not_the_imu(floating):
    model = erd_model("talos", floating=floating)
    assert model.frames[len(model.frames) - 1].name == "imu_link"
    tool = end_effector_frame(model)
    assert model.names[frame(model, tool).parentJoint] == "arm_left_7_joint"
    assert "tool" in tool
    assert gripper_joints(model) == ["gripper_left_joint", "gripper_right_joint"]
    candidates = tool_frame_candidates(model)
    assert {"left_sole_link", "right_sole_link"} <= set(candidates)


def test_kinova_tool_is_the_end_effector_not_a_finger_tip():
    model = erd_model("kinova")
    assert "finger_tip" in model.frames[len(model.frames) - 1].name
    assert end_effector_frame(model) == "j2s6s200_end_effector"


def test_a_wrist_that_carries_a_two_finger_gripper_is_not_a_finger():
    model = erd_model("alex_sake_hands")
    # LeftGripperYaw turns the gripper; its two GRIPPER_X joints are the fingers.
    assert end_effector_frame(model) == "LeftGripperYawLink"
    assert gripper_joints(model) == [
        "Left_GRIPPER_X1",
        "Left_GRIPPER_X2",
        "Right_GRIPPER_X1",
        "Right_GRIPPER_X2",
    ]


def test_a_neck_named_middle_is_not_a_finger():
    model = erd_model("human")
    assert end_effector_frame(model) == "left_hand"
    assert gripper_joints(model) == []  # not middle_cervical_X / _Y


def test_mimic_joints_or_not_the_same_tool_and_fingers():
    for name in ("panda", "baxter", "tiago"):
        with_mimic, without = erd_model(name), erd_model(name, mimic=False)
        assert end_effector_frame(with_mimic) == end_effector_frame(without)
        assert gripper_joints(with_mimic) == gripper_joints(without)


# -- the chapter's robots -----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "tool"),
    [
        ("planar_2r", "tool"),
        ("planar_3r", "tool"),
        ("one_dof", "tool"),
        ("two_dof", "tool"),  # its last joint is prismatic, and not a finger
        ("rhino_xr", "tool"),
        ("utah_mit_finger", "fingertip"),
        ("finger_on_arm", "fingertip"),
        ("roger", "left_hand"),
        ("compound_frames", "frame_4"),
    ],
)
def test_bundled_robot_tools(name, tool):
    assert end_effector_frame(bundled_model(name)) == tool


def test_rhino_gripper_is_its_one_gripper_joint():
    model = bundled_model("rhino_xr")
    assert gripper_joints(model) == ["gripper"]
    assert tool_frame_candidates(model) == ["tool", "hand_link"]


def test_roger_lists_both_hands_then_both_eyes():
    model = bundled_model("roger")
    assert tool_frame_candidates(model) == ["left_hand", "right_hand", "left_eye", "right_eye"]
    # Two 2R arms on one base are arms, not the fingers of a hand.
    assert gripper_joints(model) == []


def test_candidates_respect_the_limit():
    model = erd_model("tiago")
    assert len(tool_frame_candidates(model)) == 8
    assert tool_frame_candidates(model, limit=2) == tool_frame_candidates(model)[:2]
    with pytest.raises(KinframeError, match="limit must be at least 1"):
        tool_frame_candidates(model, limit=0)


# -- every example-robot-data robot -------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(ERD))
def test_default_tool_of_every_robot_ends_its_longest_chain(name):
    model = erd_model(name)
    tool = end_effector_frame(model)
    candidates = tool_frame_candidates(model)
    assert candidates[0] == tool
    assert len(candidates) == len(set(candidates)) <= 8
    assert not any(word in tool.lower() for word in SENSOR_WORDS), tool

    grip = gripper_joints(model)
    finger_ids = {model.getJointId(j) for j in grip}
    assert len(finger_ids) == len(grip) and all(0 < j < model.njoints for j in finger_ids)
    tool_joint = frame(model, tool).parentJoint
    assert tool_joint not in finger_ids
    # The tool ends a chain at least as long as any chain that is not a gripper's finger.
    arm_joints = [j for j in range(1, model.njoints) if j not in finger_ids]
    longest = max((chain_length(model, j) for j in arm_joints), default=0)
    assert chain_length(model, tool_joint) == longest


@pytest.mark.parametrize("name", sorted(ERD))
def test_gripper_joints_never_move_the_tool(name):
    model = erd_model(name)
    grip = gripper_joints(model)
    data = model.createData()
    v = np.random.default_rng(7).uniform(-1.0, 1.0, model.nv)
    q = pin.integrate(model, pin.neutral(model), v)
    tool = model.getFrameId(end_effector_frame(model), pin.FrameType.BODY)
    if tool == len(model.frames):  # an operational frame
        tool = model.getFrameId(end_effector_frame(model))
    J = pin.computeFrameJacobian(model, data, q, tool, pin.LOCAL_WORLD_ALIGNED)
    finger_columns = [
        model.joints[model.getJointId(j)].idx_v + k
        for j in grip
        for k in range(model.joints[model.getJointId(j)].nv)
    ]
    np.testing.assert_array_equal(J[:, finger_columns], 0.0)
    # The tool's chain moves it.
    assert np.linalg.norm(J) > 0.0


# -- synthetic models ---------------------------------------------------------------------------
LIMIT = '<limit lower="-3" upper="3" effort="1" velocity="1"/>'
ARM_WITH_CAMERA = f"""<robot name="arm_with_camera">
  <link name="base"/>
  <link name="l1"/><link name="l2"/><link name="l3"/>
  <link name="flange"/>
  <link name="left_finger"/><link name="right_finger"/>
  <link name="wristCamera"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>{LIMIT}</joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>{LIMIT}</joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>{LIMIT}</joint>
  <joint name="tool_mount" type="fixed"><parent link="l3"/><child link="flange"/>
    <origin xyz="0 0 0.1"/></joint>
  <joint name="slide_a" type="prismatic"><parent link="flange"/><child link="left_finger"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
  <joint name="slide_b" type="prismatic"><parent link="flange"/><child link="right_finger"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
  <joint name="camera_mount" type="fixed"><parent link="l3"/><child link="wristCamera"/>
    <origin xyz="0.05 0 0.05"/></joint>
</robot>
"""


def test_a_wrist_camera_and_two_sliding_fingers_leave_the_flange(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(ARM_WITH_CAMERA)
    model = pin.buildModelFromUrdf(str(path))
    assert model.frames[len(model.frames) - 1].name == "right_finger"  # the old default
    assert end_effector_frame(model) == "flange"
    assert "wristCamera" not in tool_frame_candidates(model)
    # Two short sibling branches at the flange are fingers, whatever their joints are called.
    assert gripper_joints(model) == ["slide_a", "slide_b"]
    assert tool_frame_candidates(model) == ["flange"]


def test_a_floating_base_is_not_counted_as_a_chain_joint(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(ARM_WITH_CAMERA)
    fixed = pin.buildModelFromUrdf(str(path))
    floating = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    assert end_effector_frame(floating) == end_effector_frame(fixed) == "flange"
    assert gripper_joints(floating) == gripper_joints(fixed)


TORSO_WITH_ARMS = f"""<robot name="torso">
  <link name="base"/><link name="chest"/>
  <link name="la1"/><link name="la2"/><link name="ra1"/><link name="ra2"/>
  <joint name="waist" type="revolute"><parent link="base"/><child link="chest"/>
    <axis xyz="0 0 1"/>{LIMIT}</joint>
  <joint name="left_shoulder" type="revolute"><parent link="chest"/><child link="la1"/>
    <origin xyz="0 0.2 0"/><axis xyz="0 0 1"/>{LIMIT}</joint>
  <joint name="left_elbow" type="revolute"><parent link="la1"/><child link="la2"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 1"/>{LIMIT}</joint>
  <joint name="right_shoulder" type="revolute"><parent link="chest"/><child link="ra1"/>
    <origin xyz="0 -0.2 0"/><axis xyz="0 0 1"/>{LIMIT}</joint>
  <joint name="right_elbow" type="revolute"><parent link="ra1"/><child link="ra2"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 1"/>{LIMIT}</joint>
</robot>
"""


def test_two_arms_on_a_short_torso_are_arms_not_fingers(tmp_path):
    path = tmp_path / "torso.urdf"
    path.write_text(TORSO_WITH_ARMS)
    model = pin.buildModelFromUrdf(str(path))
    assert gripper_joints(model) == []
    assert tool_frame_candidates(model) == ["la2", "ra2"]


def test_a_model_with_no_joints_or_frames():
    assert end_effector_frame(pin.Model()) == "universe"
    assert tool_frame_candidates(pin.Model()) == ["universe"]
    assert gripper_joints(pin.Model()) == []
