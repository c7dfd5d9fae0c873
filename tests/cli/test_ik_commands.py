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
        (["metrics", "planar_2r", "--q", "1"], "expects 2 joint values"),
    ],
)
def test_bad_ik_input_is_one_line_and_exit_2(capsys, argv, message):
    code, _, err = run(capsys, *argv)
    assert code == EXIT_ERROR
    assert message in err and err.count("\n") == 1


def test_distinct_numeric_solutions_and_a_self_motion_family(capsys):
    robot = load_robot("panda")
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
