"""`kinframe ik` and `kinframe metrics`: JSON contracts, exit codes, the chapter's numbers."""

import json

import numpy as np
import pytest

from kinframe import load_robot
from kinframe.cli import EXIT_ERROR, EXIT_UNREACHABLE, main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_ik_all_gives_both_elbow_branches_of_the_2r(capsys):
    code, out, _ = run(capsys, "ik", "planar_2r", "--target", "1.2", "0.8", "--all", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["reachable"] is True and data["method"] == "analytic"
    assert len(data["solutions"]) == 2
    robot = load_robot("planar_2r")
    for q in data["solutions"]:
        np.testing.assert_allclose(robot.position(np.array(q))[:2], [1.2, 0.8], atol=1e-12)
    # the two branches mirror θ2 (Figure 3.9: s2 = ±√(1 − c2²))
    assert data["solutions"][0][1] == pytest.approx(-data["solutions"][1][1])


def test_ik_on_the_outer_boundary_has_one_solution(capsys):
    code, out, _ = run(capsys, "ik", "planar_2r", "--target", "0", "2", "--all", "--json")
    assert code == 0
    assert json.loads(out)["solutions"] == [[pytest.approx(np.pi / 2), pytest.approx(0.0)]]


def test_unreachable_target_is_exit_3_with_a_message(capsys):
    code, out, err = run(capsys, "ik", "planar_2r", "--target", "3", "0", "--json")
    assert code == EXIT_UNREACHABLE
    assert json.loads(out)["reachable"] is False
    assert "out of reach" in err and "Traceback" not in err


def test_planar_yaw_is_the_end_orientation(capsys):
    code, out, _ = run(
        capsys, "ik", "planar_3r", "--target", "1.5", "0.5", "--rpy", "0.3", "--all", "--json"
    )
    assert code == 0
    robot = load_robot("planar_3r")
    for q in json.loads(out)["solutions"]:
        assert sum(q) == pytest.approx(0.3)
        np.testing.assert_allclose(robot.position(np.array(q))[:2], [1.5, 0.5], atol=1e-12)


def test_redundant_goal_numeric_in_auto_and_a_family_in_analytic(capsys):
    code, out, _ = run(capsys, "ik", "planar_3r", "--target", "1.5", "0.5", "--json")
    assert code == 0 and json.loads(out)["method"] == "dls"
    code, out, _ = run(
        capsys, "ik", "planar_3r", "--target", "1.5", "0.5", "--method", "analytic", "--json"
    )
    data = json.loads(out)
    assert code == 0 and data["infinitely_many"] is True and data["reachable"] is True


def test_numeric_ik_on_ur5_pose(capsys):
    robot = load_robot("ur5")
    q = robot.random_configuration(4)
    T = robot.fk(q)
    import pinocchio as pin

    rpy = pin.rpy.matrixToRpy(T[:3, :3])
    code, out, _ = run(
        capsys,
        "ik",
        "ur5",
        "--target",
        *map(str, T[:3, 3]),
        "--rpy",
        *map(str, rpy),
        "--method",
        "dls",
        "--json",
    )
    assert code == 0
    data = json.loads(out)
    np.testing.assert_allclose(robot.fk(np.array(data["solutions"][0])), T, atol=1e-8)


def test_metrics_json_at_homework_2c_posture(capsys):
    code, out, _ = run(capsys, "metrics", "planar_2r", "--q", "pi/4", "pi/2", "--json")
    assert code == 0
    data = json.loads(out)
    # JJᵀ at θ1 = π/4, θ2 = π/2, l1 = l2 = 1 has eigenvalues (3 ± √5)/2
    np.testing.assert_allclose(data["jjt_eigenvalues"], [(3 + 5**0.5) / 2, (3 - 5**0.5) / 2])
    np.testing.assert_allclose(data["singular_values"], np.sqrt(data["jjt_eigenvalues"]))
    assert data["manipulability"] == pytest.approx(1.0)  # l1 l2 |s2|
    assert data["condition_number"] == pytest.approx((3 + 5**0.5) / 2)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["ik", "planar_2r", "--target", "1"], "X Y [Z]"),
        (["ik", "planar_2r", "--target", "1", "1", "--rpy", "0.1", "0", "0"], "planar"),
        (["ik", "ur5", "--target", "0.3", "0.2", "0.4", "--rpy", "1", "2"], "roll pitch yaw"),
        (["ik", "finger_on_arm", "--target", "0.5", "0", "--method", "analytic"], "closed-form"),
        (["metrics", "planar_2r", "--q", "1"], "takes 2 joint values (joint1, joint2)"),
    ],
)
def test_bad_ik_input_is_one_line_and_exit_2(capsys, argv, message):
    code, _, err = run(capsys, *argv)
    assert code == EXIT_ERROR
    assert message in err and err.count("\n") == 1


def test_distinct_numeric_solutions_and_a_self_motion_family(capsys):
    robot = load_robot("panda").locked(["panda_finger_joint1"])  # the CLI holds the fingers
    T = robot.fk(robot.random_configuration(11))
    import pinocchio as pin

    goal = [*map(str, T[:3, 3]), "--rpy", *map(str, pin.rpy.matrixToRpy(T[:3, :3]))]
    for extra in (["--solutions", "3"], ["--family", "6"]):
        code, out, _ = run(capsys, "ik", "panda", "--target", *goal, *extra, "--all", "--json")
        assert code == 0, extra
        solutions = np.array(json.loads(out)["solutions"])
        assert len(solutions) >= 3
        for q in solutions:
            np.testing.assert_allclose(robot.fk(q), T, atol=1e-8)
            assert robot.within_limits(q)
        gaps = [np.linalg.norm(a - b) for i, a in enumerate(solutions) for b in solutions[i + 1 :]]
        assert min(gaps) > 1e-3  # pairwise distinct


UR5_POSE = ("--target", "0.4", "0.2", "0.3", "--rpy", "pi", "0", "0")


def test_without_the_backend_a_6r_answer_says_how_to_get_every_solution(capsys, monkeypatch):
    from kinframe.exceptions import MissingExtraError
    from kinframe.ik import subproblem

    def missing():
        raise MissingExtraError("eaik", subproblem.EXTRA)

    monkeypatch.setattr(subproblem, "_eaik_robot_class", missing)
    monkeypatch.setattr(subproblem, "backend_available", lambda: False)
    code, out, _ = run(
        capsys, "ik", "ur5", "--target", "0.4", "0.2", "0.3", "--rpy", "pi", "0", "0"
    )
    assert code == 0
    assert "(dls, 1 solution)" in out
    assert "pip install 'kinframe[fast-ik]'" in out
    # With the backend: every closed-form solution, and no note.
    monkeypatch.undo()
    code, out, _ = run(
        capsys, "ik", "ur5", "--target", "0.4", "0.2", "0.3", "--rpy", "pi", "0", "0"
    )
    assert "(subproblem, 8 solutions)" in out and "note:" not in out


README_FAMILY = (
    *("ik", "panda", "--target", "0.4", "0.1", "0.5", "--rpy", "3.14159", "0", "0"),
    *("--family", "8", "--all"),
)


def test_the_readme_self_motion_moves_the_arm_and_says_what_it_skipped(capsys):
    import pinocchio as pin

    code, out, _ = run(capsys, *README_FAMILY, "--json")
    assert code == 0
    data = json.loads(out)
    family = data["family"]
    assert family["requested"] == 8
    assert family["found"] + family["skipped"] == 8
    assert len(family["skipped_samples"]) == family["skipped"]
    assert sum(family["skipped_by_reason"].values()) == family["skipped"]
    assert family["redundancy"] == 1
    members = family["found"] + family["first_solution_added"]
    assert data["solution_count"] == len(data["solutions"]) == members >= 5
    # The command line holds the fingers by default; its joint vectors are the arm's values.
    robot = load_robot("panda").locked(list(data["held"]))
    names = data["joint_names"]
    assert names == robot.value_names
    assert family["free_joint"] in [f"panda_joint{k}" for k in range(1, 8)]  # never a finger
    arm = [names.index(f"panda_joint{k}") for k in range(1, 8)]
    fingers = [i for i, name in enumerate(names) if "finger" in name]
    Q = np.array(data["solutions"])
    assert np.ptp(Q[:, arm], axis=0).max() > 0.1  # the family moves the arm
    assert not fingers or np.ptp(Q[:, fingers], axis=0).max() == 0.0  # and holds the fingers
    model = robot.model
    pdata = model.createData()
    fid = model.getFrameId("panda_hand")
    R = pin.rpy.rpyToMatrix(np.array([3.14159, 0.0, 0.0]))
    for q in Q:
        pin.framesForwardKinematics(model, pdata, q)
        M = pdata.oMf[fid]
        assert np.linalg.norm(M.translation - [0.4, 0.1, 0.5]) < 1e-6
        assert np.linalg.norm(pin.log3(M.rotation.T @ R)) < 1e-5
    # The text output says the same: the sweep, and each reason a sample was skipped for.
    code, out, _ = run(capsys, *README_FAMILY)
    assert code == 0
    line = next(s for s in out.splitlines() if s.startswith("  family: "))
    assert (
        f"swept {family['free_joint']} over 8 samples: {family['found']} solved, "
        f"{family['skipped']} skipped" in line
    )
    for n in family["skipped_by_reason"].values():
        assert f"{n} with " in line


def test_a_free_joint_that_does_not_move_the_frame_is_one_line_and_exit_2(capsys):
    code, _, err = run(
        capsys, *README_FAMILY, "--free-joint", "panda_finger_joint1", "--lock", "none"
    )
    assert code == EXIT_ERROR and err.count("\n") == 1
    assert "panda_finger_joint1 cannot be the free joint" in err
    assert "Jacobian column is zero" in err and "panda_joint1, panda_joint2" in err


# -- joint values in, joint values out --------------------------------------------------------
KINOVA = ("ik", "kinova", "--frame", "j2s6s200_end_effector", "--target", "0.3", "0.2", "0.6")


def test_kinova_ik_prints_six_joint_values_against_six_names(capsys):
    robot = load_robot("kinova")  # continuous joints: nq 9, 6 joint values
    assert robot.nq == 9 and robot.n_values == 6
    code, out, _ = run(capsys, *KINOVA, "--json")
    assert code == 0
    data = json.loads(out)
    assert data["frame"] == "j2s6s200_end_effector"
    assert data["joint_names"] == robot.value_names
    assert [len(q) for q in data["solutions"]] == [6]
    assert len(data["q0"]) == 6
    q = robot.q_from_values(data["solutions"][0])
    np.testing.assert_allclose(robot.position(q, data["frame"]), [0.3, 0.2, 0.6], atol=1e-9)
    code, out, _ = run(capsys, *KINOVA)
    line = next(s for s in out.splitlines() if s.startswith("  solution 1: q = ["))
    values, names = line.split("q = [")[1].split("]  (")
    assert len(values.split(", ")) == 6
    assert names.rstrip(")").split(", ") == robot.value_names
    np.testing.assert_allclose(
        [float(v) for v in values.split(", ")], data["solutions"][0], atol=1e-6
    )


def test_ik_q0_takes_joint_values_or_pairs(capsys):
    robot = load_robot("kinova")
    guess = robot.values_from_q(robot.random_configuration(3))
    argv = [*KINOVA, "--method", "dls", "--json", "--q0"]
    code, out, _ = run(capsys, *argv, *map(str, guess))
    assert code == 0
    np.testing.assert_allclose(json.loads(out)["q0"], guess)
    code, out, _ = run(capsys, *argv, "j2s6s200_joint_2=2.5")
    assert code == 0
    q0 = json.loads(out)["q0"]
    assert q0[1] == 2.5 and q0[0] == 0.0
    code, _, err = run(capsys, *argv, *map(str, robot.random_configuration(3)))  # Pinocchio's q
    assert code == 2 and "--q0: kinova takes 6 joint values" in err


def test_floating_base_ik_gives_18_values_and_says_how_far_the_base_moved(capsys):
    robot = load_robot("solo12", floating_base=True)
    argv = ("ik", "solo12", "--floating-base", "--target", "0.2", "0.15", "-0.25")
    code, out, _ = run(capsys, *argv, "--json")
    assert code == 0
    data = json.loads(out)
    assert data["joint_names"] == robot.value_names and len(data["joint_names"]) == 18
    (solution,) = data["solutions"]
    assert len(solution) == 18
    q = robot.q_from_values(solution)
    np.testing.assert_allclose(robot.position(q, data["frame"]), [0.2, 0.15, -0.25], atol=1e-9)
    # The base started at the neutral pose (origin, identity rotation)
    import pinocchio as pin

    (moved,) = data["base_moved"]
    assert moved["translation"] == pytest.approx(np.linalg.norm(solution[:3]))
    rotation = pin.rpy.rpyToMatrix(np.array(solution[3:6]))
    assert moved["rotation"] == pytest.approx(np.linalg.norm(pin.log3(rotation)))
    assert moved["translation"] > 0.01
    code, out, _ = run(capsys, *argv)
    assert f"base moved: {moved['translation']:.4g} m, {moved['rotation']:.4g} rad" in out
    # Fixed by default: 12 values and no base motion
    code, out, _ = run(capsys, "ik", "solo12", "--target", "0.2", "0.15", "-0.25", "--json")
    fixed = json.loads(out)
    assert code == 0 and fixed["base_moved"] is None and len(fixed["solutions"][0]) == 12


def test_metrics_names_the_joint_values_and_the_gradient_columns(capsys):
    code, out, _ = run(capsys, "metrics", "kinova", "--q", "j2s6s200_joint_2=2", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["frame"] == "j2s6s200_end_effector" and len(data["joint_names"]) == 6
    assert len(data["q"]) == 6 and data["q"][1] == 2.0
    assert len(data["manipulability_gradient"]) == 6
    assert data["gradient_columns"] == data["joint_names"]
    code, out, _ = run(
        capsys, "metrics", "solo12", "--floating-base", "--task", "position", "--json"
    )
    data = json.loads(out)
    robot = load_robot("solo12", floating_base=True)
    assert data["joint_names"] == robot.value_names and len(data["q"]) == 18
    assert data["gradient_columns"] == robot.velocity_names
    assert len(data["manipulability_gradient"]) == 18
    code, out, _ = run(capsys, "metrics", "solo12", "--floating-base", "--task", "position")
    assert "per Jacobian column: root_joint.vx" in out


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["ur5", "--target", "0.3", "0.1", "0.2", "--pitch", "1"], "--rpy"),
        (
            ["rhino_xr", "--target", "0.3", "0.1", "0.2", "--pitch", "1", "--rpy", "0", "0", "0"],
            "either as --rpy or as the Rhino XR's --pitch/--roll",
        ),
        (["planar_2r", "--target", "1", "1", "--pitch", "1"], "--rpy YAW"),
        (["ur5", "--target", "0.3", "0.1", "0.2", "--method", "analytic"], "give --rpy"),
        (["finger_on_arm", "--target", "0.5", "0", "--method", "analytic"], "--method dls"),
    ],
)
def test_ik_errors_speak_command_line_terms(capsys, argv, says):
    code, _, err = run(capsys, "ik", *argv)
    assert code == EXIT_ERROR and err.count("\n") == 1
    assert says in err and "target." not in err and "numeric IK solver" not in err


def test_a_redundant_reason_names_the_option_not_the_api(capsys):
    code, out, _ = run(
        capsys, "ik", "planar_3r", "--target", "1.5", "0.5", "--method", "analytic", "--json"
    )
    reason = json.loads(out)["reason"]
    assert code == 0 and "--rpy YAW" in reason
    assert "target.phi" not in reason and "details[" not in reason


@pytest.mark.parametrize(
    ("argv", "code", "reason_code", "reason"),
    [
        (["planar_2r", "--target", "1.2", "0.8"], 0, None, None),
        (
            ["planar_2r", "--target", "3", "0"],
            EXIT_UNREACHABLE,
            "out_of_reach",
            "out of reach: r = 3",
        ),
        (
            ["planar_2r", "--target", "1", "1", "--rpy", "0.3"],
            EXIT_UNREACHABLE,
            "orientation_unreachable",
            "orientation not reachable: φ = 0.3 rad was asked",
        ),
        (
            ["planar_3r", "--target", "1.5", "0.5", "--method", "analytic"],
            0,
            "singular",
            "singular: infinitely many: a 3R chain is redundant for a position goal; "
            "give --rpy YAW",
        ),
        (
            ["rhino_xr", "--target", "0.25", "0.1", "0.3", "--pitch", "0.3", "--roll", "0"],
            EXIT_UNREACHABLE,
            "outside_limits",
            "outside joint limits: nearest branch front/elbow-down: elbow=",
        ),
        (
            ["rhino_xr", "--target", "0.3", "0.1", "0.2", "--method", "analytic"],
            0,
            "singular",
            "singular: infinitely many: a 5-DOF arm leaves the gripper pitch free for a position "
            "goal; give --pitch",
        ),
    ],
)
def test_the_json_reason_is_the_full_text_and_its_code(capsys, argv, code, reason_code, reason):
    got, out, err = run(capsys, "ik", *argv, "--json")
    data = json.loads(out)
    assert got == code and data["reason_code"] == reason_code
    if reason is None:
        assert data["reason"] is None
    else:
        assert data["reason"].startswith(reason) and "\n" not in data["reason"]
    if code == EXIT_UNREACHABLE:  # the error line says the same reason
        assert data["reason"] in err


def test_the_json_target_keeps_phi_pitch_and_roll(capsys):
    _, out, _ = run(capsys, "ik", "planar_3r", "--target", "1.5", "0.5", "--rpy", "0.3", "--json")
    target = json.loads(out)["target"]
    assert target["rotation"] is None and target["phi"] == pytest.approx(0.3)
    assert target["pitch"] is None and target["roll"] is None
    argv = ("rhino_xr", "--target", "0.3", "0.1", "0.2", "--pitch", "1", "--roll", "0.5")
    _, out, _ = run(capsys, "ik", *argv, "--json")
    target = json.loads(out)["target"]
    assert (target["pitch"], target["roll"], target["phi"]) == (1.0, 0.5, None)
    assert target["rotation"] is None


def test_pitch_and_roll_with_a_numeric_method_are_refused(capsys):
    argv = ("rhino_xr", "--target", "0.3", "0.1", "0.2", "--pitch", "1", "--method", "dls")
    code, _, err = run(capsys, "ik", *argv)
    assert code == EXIT_ERROR and "closed form" in err and "--rpy" in err


def test_kinova_ik_json_end_to_end():
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "kinframe.cli", *KINOVA, "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert len(data["joint_names"]) == 6 and all(len(q) == 6 for q in data["solutions"])
