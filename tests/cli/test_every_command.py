"""Every bundled robot runs every command that takes ROBOT, as a user runs it (a real
``kinframe`` subprocess for each command's JSON output; the text output and the finite
differences in process): exit 0 with real numbers, or the one-line answer where the robot cannot
do what is asked, never a traceback. (``view`` is in tests/viz/test_every_robot_view.py, next to
the meshcat server fixture.)"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from functools import cache

import numpy as np
import pytest

from kinframe.cli import EXIT_ERROR, EXIT_UNREACHABLE, main
from kinframe.registry import BUNDLED

ROBOTS = list(BUNDLED)
NO_JOINTS = {"compound_frames"}  # a tree of fixed frames: nothing moves


def kinframe(*argv: str) -> subprocess.CompletedProcess:
    proc = subprocess.run(
        [sys.executable, "-m", "kinframe.cli", *argv], capture_output=True, text=True, timeout=300
    )
    assert "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    return proc


def ok_json(*argv: str) -> dict:
    proc = kinframe(*argv, "--json")
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def text_ok(capsys, *argv: str) -> str:
    """The text output of ``kinframe ARGV`` run in process (exit 0, nothing on stderr)."""
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert code == 0, err
    assert err == ""
    return out


def one_line(proc: subprocess.CompletedProcess) -> str:
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    return lines[0]


@cache
def info(robot: str) -> dict:
    return ok_json("info", robot)


@cache
def posture(robot: str) -> tuple[float, ...]:
    """Joint values inside the limits, away from the neutral posture (where many robots are
    singular): 37 % of each range, or 0.4 rad for a joint without limits."""
    values = []
    for row in info(robot)["joints"]:
        lo, hi = row["lower"], row["upper"]
        bounded = lo is not None and hi is not None and math.isfinite(lo) and math.isfinite(hi)
        values.append(lo + 0.37 * (hi - lo) if bounded else 0.4)
    return tuple(values)


def q_args(robot: str) -> list[str]:
    values = posture(robot)
    return ["--q", *(repr(v) for v in values)] if values else []


@pytest.mark.parametrize("robot", ROBOTS)
def test_info(robot, capsys):
    data = info(robot)
    assert data["name"] == robot
    assert data["n_values"] == len(data["joint_names"]) == len(data["joints"])
    assert (data["n_values"] == 0) == (robot in NO_JOINTS)
    assert text_ok(capsys, "info", robot).startswith(f"{robot}:")


@pytest.mark.parametrize("robot", ROBOTS)
def test_fk(robot, capsys):
    data = ok_json("fk", robot, *q_args(robot))
    T = np.array(data["pose"])
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(T[3], [0, 0, 0, 1])
    np.testing.assert_allclose(T[:3, 3], data["position"])
    np.testing.assert_allclose(data["q"], posture(robot))
    assert f"{robot}:" in text_ok(capsys, "fk", robot, *q_args(robot))


def _fk_position(capsys, robot: str, q: np.ndarray) -> np.ndarray:
    capsys.readouterr()  # drop what earlier calls printed
    assert main(["fk", robot, "--q", *(repr(float(v)) for v in q), "--json"]) == 0
    return np.array(json.loads(capsys.readouterr().out)["position"])


@pytest.mark.parametrize("robot", ROBOTS)
def test_jacobian_matches_finite_differences_of_fk(robot, capsys):
    data = ok_json("jacobian", robot, *q_args(robot))
    J = np.array(data["jacobian"], dtype=float).reshape(6, -1)
    assert J.shape == (6, info(robot)["nv"])
    assert f"6×{J.shape[1]} " in text_ok(capsys, "jacobian", robot, *q_args(robot))
    if info(robot)["nq"] != info(robot)["nv"]:
        return  # the joint values are not the velocity coordinates: no plain difference
    q, h = np.array(posture(robot)), 1e-6
    for k in range(len(q)):
        up, down = q.copy(), q.copy()
        up[k] += h
        down[k] -= h
        difference = _fk_position(capsys, robot, up) - _fk_position(capsys, robot, down)
        np.testing.assert_allclose(difference / (2 * h), J[:3, k], atol=1e-6, err_msg=f"{k}")


@pytest.mark.parametrize("method", ["auto", "dls", "sr", "pinv"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_ik_reaches_a_target_made_by_fk(robot, method, capsys):
    target = ok_json("fk", robot, *q_args(robot))["position"]
    argv = ["ik", robot, "--target", *(repr(float(x)) for x in target), "--method", method]
    if robot in NO_JOINTS:
        # Its frame sits at one point: that point is reached, any other is out of reach.
        assert ok_json(*argv)["reachable"]
        elsewhere = kinframe("ik", robot, "--target", "0", "0", "0", "--method", method)
        assert elsewhere.returncode == EXIT_UNREACHABLE
        assert "has no joints to move its frame" in one_line(elsewhere)
        return
    data = ok_json(*argv)
    assert data["reachable"] and data["solution_count"] >= 1
    for reached in data["fk_positions"]:
        np.testing.assert_allclose(reached, target, atol=1e-6)
    assert data["position_error"] < 1e-6
    assert "solution" in text_ok(capsys, *argv)


@pytest.mark.parametrize("robot", ROBOTS)
def test_metrics(robot, capsys):
    if robot in NO_JOINTS:
        proc = kinframe("metrics", robot)
        assert proc.returncode == EXIT_ERROR
        assert one_line(proc) == (
            f"kinframe: error: {robot} has no joints: there is no Jacobian to condition"
        )
        return
    data = ok_json("metrics", robot, *q_args(robot))
    sigma = np.array(data["singular_values"])
    assert sigma.size >= 1 and np.all(np.isfinite(sigma)) and np.all(sigma >= 0)
    assert data["min_singular_value"] == pytest.approx(sigma.min())
    assert data["manipulability"] == pytest.approx(np.prod(sigma), rel=1e-9, abs=1e-15)
    assert "conditioning" in text_ok(capsys, "metrics", robot, *q_args(robot))


@pytest.mark.parametrize("robot", ROBOTS)
def test_workspace(robot, capsys):
    data = ok_json("workspace", robot, "--samples", "300")
    assert data["robot"] == robot and data["samples"] == 300
    if data["planar"]:
        assert 0 <= data["inner_radius"] <= data["outer_radius"]
    else:
        assert data["occupied_voxels"] >= 1
        lo, hi = np.array(data["bounds"])
        assert np.all(lo <= hi)
    assert "reachable workspace" in text_ok(capsys, "workspace", robot, "--samples", "300")


def test_workspace_takes_the_model_options():
    # --lock holds a joint: planar_2r (two unit links) with joint2 at 0.5 rad reaches one circle
    # of radius |1 + e^{0.5i}| = sqrt(2 + 2 cos 0.5).
    data = ok_json("workspace", "planar_2r", "--samples", "300", "--lock", "joint2=0.5")
    radius = math.sqrt(2 + 2 * math.cos(0.5))
    assert data["inner_radius"] == pytest.approx(radius, abs=1e-12)
    assert data["outer_radius"] == pytest.approx(radius, abs=1e-12)
    assert data["held"] == {"joint2": 0.5}
    # The gripper is held by default, as in every other command; --lock none frees it.
    assert ok_json("workspace", "rhino_xr", "--samples", "300")["held"] == {"gripper": 0.0}
    assert ok_json("workspace", "rhino_xr", "--samples", "300", "--lock", "none")["held"] == {}
    text = kinframe("workspace", "rhino_xr", "--samples", "300")
    assert "held: gripper = 0" in text.stdout
    floating = kinframe("workspace", "rhino_xr", "--floating-base")
    assert floating.returncode == EXIT_ERROR
    assert "with --floating-base the base goes anywhere" in one_line(floating)
    missing = kinframe("workspace", "planar_2r", "--package-dir", "/nonexistent/folder")
    assert missing.returncode == EXIT_ERROR
    assert one_line(missing) == "kinframe: error: --package-dir /nonexistent/folder: no such folder"
