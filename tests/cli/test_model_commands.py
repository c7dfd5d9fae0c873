"""`kinframe robots | info | fk | jacobian`: output contracts and error paths."""

import json
import subprocess
import sys

import numpy as np
import pytest

from kinframe import load_robot
from kinframe.cli import EXIT_ERROR, join_numeric_options, main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_robots_json_lists_bundled_and_example_robot_data(capsys):
    code, out, _ = run(capsys, "robots", "--json")
    assert code == 0
    rows = json.loads(out)
    names = [r["name"] for r in rows]
    for name in ("planar_2r", "rhino_xr", "compound_frames", "ur5", "panda"):
        assert name in names
    assert all("name" in r for r in rows)


def test_fk_json_contract_on_compound_frames(capsys):
    code, out, _ = run(capsys, "fk", "compound_frames", "--json")
    assert code == 0
    data = json.loads(out)
    h = np.sqrt(0.5)
    np.testing.assert_allclose(
        data["pose"], [[h, 0, -h, 1], [0, 1, 0, 1], [h, 0, h, 1], [0, 0, 0, 1]], atol=1e-12
    )
    np.testing.assert_allclose(data["position"], [1, 1, 1], atol=1e-12)


def test_fk_accepts_negative_and_pi_values(capsys):
    code, out, _ = run(capsys, "fk", "planar_2r", "--q", "-pi/2", "pi/2", "--json")
    assert code == 0
    np.testing.assert_allclose(json.loads(out)["position"], [1, -1, 0], atol=1e-12)


def test_fk_of_another_frame(capsys):
    code, out, _ = run(capsys, "fk", "roger", "--frame", "right_eye", "--json")
    assert code == 0
    np.testing.assert_allclose(json.loads(out)["position"], [0, -0.1, 0], atol=1e-12)


def test_jacobian_json_is_6_by_n_world_aligned(capsys):
    code, out, _ = run(capsys, "jacobian", "planar_2r", "--q", "0.3,1.1", "--json")
    assert code == 0
    data = json.loads(out)
    J = np.array(data["jacobian"])
    assert J.shape == (6, 2)
    s1, c1, s12, c12 = np.sin(0.3), np.cos(0.3), np.sin(1.4), np.cos(1.4)
    np.testing.assert_allclose(J[:2], [[-s1 - s12, -s12], [c1 + c12, c12]], atol=1e-12)
    np.testing.assert_allclose(J[5], [1, 1])
    assert np.array(data["task_jacobian"]).shape == (2, 2)


def test_human_readable_output(capsys):
    code, out, _ = run(capsys, "jacobian", "planar_2r", "--q", "0.3", "1.1")
    assert code == 0 and "det = " in out and f"{np.sin(1.1):.6f}" in out
    code, out, _ = run(capsys, "info", "rhino_xr")
    assert code == 0 and "wrist_roll" in out and "gripper" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["fk", "planar_2x"], "unknown robot 'planar_2x': did you mean planar_2r"),
        (["fk", "planar_2r", "--frame", "tol"], "did you mean tool"),
        (["fk", "planar_2r", "--q", "1", "2", "3"], "takes 2 joint values (joint1, joint2)"),
        (["fk", "planar_2r", "--q", "nan", "0"], "finite"),
        (["jacobian", "ur5", "--q", "0", "0"], "takes 6 joint values (shoulder_pan_joint"),
        (["fk", "planar_2r", "--q", "1", "two"], "'two' is not a number"),
        (["fk", "/nonexistent/robot.urdf"], "no such file"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    code, _, err = run(capsys, *argv)
    assert code == EXIT_ERROR
    assert message in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_negative_expressions_are_values_not_options(capsys):
    code, out, _ = run(
        capsys,
        "ik",
        "rhino_xr",
        "--target",
        "0.3",
        "0.1",
        "0.2",
        "--pitch",
        "pi/3",
        "--roll",
        "-pi/4",
        "--json",
    )
    assert code == 0
    assert json.loads(out)["target"]["roll"] == pytest.approx(-np.pi / 4)


def test_argparse_errors_are_one_line(capsys):
    with pytest.raises(SystemExit) as info:
        main(["ik", "planar_2r", "--target", "1", "1", "--method", "foo"])
    assert info.value.code == EXIT_ERROR
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "invalid choice: 'foo'" in err and "--help" in err


def test_numeric_options_are_joined_before_argparse():
    assert join_numeric_options(["fk", "r", "--q", "-1", "-pi/4", "--json"]) == [
        "fk",
        "r",
        "--q=-1,-pi/4",
        "--json",
    ]


def test_console_script_runs_without_traceback(tmp_path):
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='b'><link name='a'>")
    proc = subprocess.run(
        [sys.executable, "-m", "kinframe.cli", "fk", str(broken)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == EXIT_ERROR
    assert "broken.urdf" in proc.stderr and "Traceback" not in proc.stderr


# -- joint values: one per name, in the joint's units, in every input and output ----------------
def fk_json(capsys, *argv):
    code, out, err = run(capsys, "fk", *argv, "--json")
    assert code == 0, err
    return json.loads(out), err


def test_q_takes_name_value_pairs_and_the_rhino_needs_no_gripper_value(capsys):
    data, _ = fk_json(capsys, "rhino_xr", "--q", "waist=0.3", "elbow=0.5")
    assert data["joint_names"] == ["waist", "shoulder", "elbow", "wrist_pitch", "wrist_roll"]
    assert data["q"] == [0.3, 0.0, 0.5, 0.0, 0.0]
    assert data["held"] == {"gripper": 0.0}  # the gripper finger, held at neutral by default
    full = load_robot("rhino_xr")  # the six-joint model, gripper at 0
    np.testing.assert_allclose(data["pose"], full.fk(np.array([0.3, 0, 0.5, 0, 0, 0])), atol=1e-12)
    positional, _ = fk_json(capsys, "rhino_xr", "--q", "0.3", "0", "0.5", "0", "0")
    assert positional["pose"] == data["pose"]
    code, out, _ = run(capsys, "fk", "rhino_xr", "--q", "waist=0.3", "elbow=0.5")
    assert code == 0
    assert "q = [0.300000, 0.000000, 0.500000, 0.000000, 0.000000]  (waist, shoulder" in out
    assert "held: gripper = 0 (" in out and "--lock none" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["fk", "rhino_xr", "--q", "1", "2", "3", "4", "5", "6"],
            "rhino_xr takes 5 joint values (waist, shoulder, elbow, wrist_pitch, wrist_roll), "
            "got 6",
        ),
        (["fk", "rhino_xr", "--q", "0.3", "elbow=0.5"], "either 5 numbers or NAME=VALUE pairs"),
        (["fk", "rhino_xr", "--q", "elbw=0.5"], "--q: joint 'elbw' not found"),
        (["fk", "rhino_xr", "--q", "elbow=x"], "'x' is not a number"),
        # Pinocchio's q of a continuous joint (cos, sin) is not a joint value
        (
            ["fk", "double_pendulum_continuous", "--q", "0.5", "0", "1", "0"],
            "takes 2 joint values (joint1, joint2), got 4; 4 is the size of Pinocchio's q",
        ),
        (["fk", "panda", "--lock", "none", "--q", "panda_finger_joint2=0.01"], "is a mimic"),
        (["fk", "panda", "--lock", "panda_finger_joint2"], "lock panda_finger_joint1 instead"),
        (["fk", "panda", "--lock", "panda_fingr_joint1"], "did you mean panda_finger_joint1"),
        (["fk", "panda", "--lock", "none,panda_joint1"], "--lock none holds nothing"),
        (["info", "cassie"], "cannot load 'cassie': example-robot-data describes cassie in SDF"),
    ],
)
def test_joint_value_errors_are_one_line_and_exit_2(capsys, argv, message):
    code, _, err = run(capsys, *argv)
    assert code == EXIT_ERROR
    assert message in err, err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_a_value_outside_its_limits_is_warned_and_still_answered(capsys):
    code, out, err = run(capsys, "fk", "planar_2r", "--q", "100", "0", "--json")
    assert code == 0
    assert err == (
        "kinframe: warning: --q joint1 = 100 rad is outside its limits [-3.14159, 3.14159] rad\n"
    )
    np.testing.assert_allclose(json.loads(out)["position"], [2 * np.cos(100), 2 * np.sin(100), 0])
    code, _, err = run(capsys, "fk", "rhino_xr", "--q", "waist=0.1")
    assert code == 0 and err == ""


def test_continuous_joints_take_and_give_angles(capsys):
    import pinocchio as pin

    data, _ = fk_json(capsys, "double_pendulum_continuous", "--q", "0.5", "-pi/3")
    assert data["joint_names"] == ["joint1", "joint2"]
    np.testing.assert_allclose(data["q"], [0.5, -np.pi / 3])
    robot = load_robot("double_pendulum_continuous")
    model = robot.model
    q = np.array([np.cos(0.5), np.sin(0.5), np.cos(-np.pi / 3), np.sin(-np.pi / 3)])
    pdata = model.createData()
    pin.framesForwardKinematics(model, pdata, q)
    np.testing.assert_allclose(
        data["pose"], pdata.oMf[model.getFrameId(data["frame"])].homogeneous, atol=1e-12
    )


def test_the_base_is_fixed_unless_floating_base_by_name_and_by_path(capsys):
    from kinframe.registry import example_robot_data_urdf

    path = str(example_robot_data_urdf("solo12"))
    for robot in ("solo12", path):
        code, out, _ = run(capsys, "info", robot, "--json")
        fixed = json.loads(out)
        assert code == 0 and fixed["base"] == "fixed" and fixed["n_values"] == 12
        assert fixed["joint_names"][:3] == ["FL_HAA", "FL_HFE", "FL_KFE"]
        code, out, _ = run(capsys, "info", robot, "--floating-base", "--json")
        floating = json.loads(out)
        assert floating["base"] == "floating" and floating["base_joint"] == "root_joint"
        assert floating["joint_names"][:6] == [
            f"root_joint.{s}" for s in ("x", "y", "z", "roll", "pitch", "yaw")
        ]
        assert floating["joint_names"][6:] == fixed["joint_names"]
    code, out, _ = run(capsys, "info", "solo12", "--floating-base")
    assert "18 joint values, floating base 'root_joint'" in out
    assert "root_joint.x" in out and "root_joint.yaw" in out


def test_a_floating_base_fk_takes_18_values_and_its_jacobian_names_its_columns(capsys):
    import pinocchio as pin

    values = [0.1, -0.2, 0.3, 0.2, -0.1, 0.4, *np.linspace(-0.5, 0.5, 12)]
    argv = ("solo12", "--floating-base", "--q", *map(str, values), "--frame", "HR_FOOT")
    data, _ = fk_json(capsys, *argv)
    assert len(data["joint_names"]) == len(data["q"]) == 18
    code, out, _ = run(capsys, "jacobian", *argv, "--json")
    jac = json.loads(out)
    assert code == 0 and jac["frame"] == "HR_FOOT"
    assert jac["joint_names"] == data["joint_names"] and len(jac["q"]) == 18
    assert jac["rows"] == ["vx", "vy", "vz", "wx", "wy", "wz"]
    assert jac["columns"][:6] == [f"root_joint.{s}" for s in ("vx", "vy", "vz", "wx", "wy", "wz")]
    assert jac["columns"][6:] == data["joint_names"][6:]
    # Independently: Pinocchio's q of those values (position, quaternion of Rz·Ry·Rx, joints)
    model = pin.buildModelFromUrdf(str(load_robot("solo12").urdf_path), pin.JointModelFreeFlyer())
    quat = pin.Quaternion(pin.rpy.rpyToMatrix(*values[3:6])).coeffs()
    q = np.concatenate([values[:3], quat, values[6:]])
    pdata = model.createData()
    fid = model.getFrameId("HR_FOOT")
    pin.framesForwardKinematics(model, pdata, q)
    np.testing.assert_allclose(data["pose"], pdata.oMf[fid].homogeneous, atol=1e-12)
    J = pin.computeFrameJacobian(model, pdata, q, fid, pin.LOCAL_WORLD_ALIGNED)
    np.testing.assert_allclose(jac["jacobian"], J, atol=1e-12)
    code, out, _ = run(capsys, "jacobian", *argv)
    assert "columns: root_joint.vx," in out and "twist in the base frame" in out


def test_gripper_fingers_are_held_by_default_and_lock_sets_them(capsys):
    default, _ = fk_json(capsys, "panda")
    assert default["joint_names"] == [f"panda_joint{k}" for k in range(1, 8)]
    assert default["held"] == {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    assert default["frame"] == "panda_hand"
    # --lock none: the finger is a joint value again and its mimic follows it
    free, _ = fk_json(
        capsys,
        "panda",
        "--lock",
        "none",
        "--q",
        "panda_finger_joint1=0.02",
        "--frame",
        "panda_rightfinger",
    )
    assert free["held"] == {} and free["joint_names"][-1] == "panda_finger_joint1"
    closed, _ = fk_json(capsys, "panda", "--lock", "none", "--frame", "panda_rightfinger")
    moved = np.subtract(free["position"], closed["position"])
    assert np.linalg.norm(moved) == pytest.approx(0.02)  # panda_finger_joint2 = 1 × joint1
    # --lock J=V holds the finger (and its mimic) at V
    held, _ = fk_json(
        capsys, "panda", "--lock", "panda_finger_joint1=0.02", "--frame", "panda_rightfinger"
    )
    assert held["held"] == {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}
    np.testing.assert_allclose(held["position"], free["position"], atol=1e-12)
    # --lock of arm joints replaces the default: those joints are held, the fingers move
    arm, _ = fk_json(capsys, "panda", "--lock", "panda_joint1,panda_joint7=0.5")
    assert arm["held"] == {"panda_joint1": 0.0, "panda_joint7": 0.5}
    assert "panda_finger_joint1" in arm["joint_names"] and len(arm["joint_names"]) == 6


def test_package_dir_reaches_the_model(tmp_path):
    from kinframe.cli import build_parser
    from kinframe.cli.robot_options import robot_from_args

    args = build_parser().parse_args(
        ["fk", "planar_2r", "--package-dir", str(tmp_path), "--package-dir", "/opt"]
    )
    robot = robot_from_args(args)
    assert robot.package_dirs[:2] == [str(tmp_path), "/opt"]


def test_a_missing_package_dir_is_one_line(capsys, tmp_path):
    code, _, err = run(capsys, "fk", "planar_2r", "--package-dir", str(tmp_path / "nope"))
    assert (
        code == EXIT_ERROR
        and err == f"kinframe: error: --package-dir {tmp_path / 'nope'}: no such folder\n"
    )


def test_info_lists_values_mimic_joints_held_joints_base_and_tool_frames(capsys):
    from kinframe.structure import tool_frame_candidates

    code, out, _ = run(capsys, "info", "panda", "--lock", "none", "--json")
    assert code == 0
    info = json.loads(out)
    assert info["base"] == "fixed" and info["default_frame"] == "panda_hand"
    assert info["tool_frames"] == tool_frame_candidates(load_robot("panda").model)
    assert "panda_hand_tcp" in info["tool_frames"]
    assert info["mimic"] == [
        {
            "name": "panda_finger_joint2",
            "leader": "panda_finger_joint1",
            "ratio": 1.0,
            "offset": 0.0,
        }
    ]
    finger = info["joints"][info["joint_names"].index("panda_finger_joint1")]
    assert finger == {
        "name": "panda_finger_joint1",
        "joint": "panda_finger_joint1",
        "kind": "prismatic",
        "type": "prismatic",
        "unit": "m",
        "lower": 0.0,
        "upper": pytest.approx(0.04),
    }
    code, out, _ = run(capsys, "info", "panda", "--lock", "none")
    assert "mimic: panda_finger_joint2 = 1 × panda_finger_joint1" in out
    assert "panda_finger_joint1  prismatic  m    [0.0000, 0.0400]" in out
    assert "tool frames: panda_hand_tcp, panda_hand" in out and "fixed base" in out
    code, out, _ = run(capsys, "info", "panda")
    assert "held: panda_finger_joint1 = 0, panda_finger_joint2 = 0" in out
    code, out, _ = run(capsys, "info", "double_pendulum_continuous", "--json")
    kinds = {
        row["name"]: (row["kind"], row["unit"], row["lower"]) for row in json.loads(out)["joints"]
    }
    assert kinds == {"joint1": ("continuous", "rad", None), "joint2": ("continuous", "rad", None)}


def test_robots_lists_only_what_loads_and_says_why_the_rest_cannot(capsys):
    from kinframe.registry import example_robot_data_unloadable

    unloadable = example_robot_data_unloadable()
    assert "cassie" in unloadable
    code, out, _ = run(capsys, "robots")
    assert code == 0
    assert f"not loadable: cassie ({unloadable['cassie']})" in out
    listed = out.split("not loadable")[0]
    assert "cassie" not in listed
    code, out, _ = run(capsys, "robots", "--json")
    assert "cassie" not in [r["name"] for r in json.loads(out)]


def test_every_answer_names_its_frame(capsys):
    code, out, _ = run(capsys, "fk", "kinova")
    assert code == 0
    assert out.startswith("kinova: frame 'j2s6s200_end_effector' (the default; --frame to choose")
    assert "(j2s6s200_joint_1, j2s6s200_joint_2," in out
    code, out, _ = run(capsys, "jacobian", "kinova", "--frame", "j2s6s200_link_6")
    assert out.startswith("kinova: Jacobian of frame 'j2s6s200_link_6' at q = [")


def test_fk_by_name_value_pairs_end_to_end():
    proc = subprocess.run(
        [sys.executable, "-m", "kinframe.cli", "fk", "rhino_xr", "--q", "waist=0.3", "elbow=0.5"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "(waist, shoulder, elbow, wrist_pitch, wrist_roll)" in proc.stdout
    assert "held: gripper = 0" in proc.stdout


def test_a_gripper_with_mimic_joints_is_one_joint_value(capsys):
    from pathlib import Path

    urdf = str(Path(__file__).parents[1] / "data" / "robotiq_2f85_like.urdf")
    code, out, _ = run(capsys, "info", urdf)
    assert code == 0 and "1 joint value, fixed base" in out
    assert out.count("  mimic: ") == 5 and "× finger_joint" in out
    data, _ = fk_json(capsys, urdf, "--q", "0.5", "--frame", "right_fingertip")
    assert data["joint_names"] == ["finger_joint"] and data["q"] == [0.5] and data["held"] == {}
    robot = load_robot(urdf)
    np.testing.assert_allclose(
        data["pose"], robot.fk(robot.q_from_values([0.5]), "right_fingertip"), atol=1e-12
    )


def test_a_front_end_that_does_not_import_is_named_and_the_rest_still_works(monkeypatch, capsys):
    import kinframe.cli

    class Broken:
        name = "broken"
        value = "broken_front_end.cli:register"

        def load(self):
            raise ImportError("No module named 'broken_front_end'")

    monkeypatch.setattr(kinframe.cli, "entry_points", lambda group: [Broken()])
    parser = kinframe.cli.build_parser()
    err = capsys.readouterr().err
    assert "front end 'broken' (broken_front_end.cli:register) did not load" in err
    assert "No module named 'broken_front_end'" in err and "reinstalled" in err
    assert parser.parse_args(["fk", "planar_2r"]).command == "fk"
