"""`kinframe offline build | query`, run as a user runs them (real subprocesses): counts in
scientific notation, models within the joint limits by default, out-of-limit answers flagged,
refinement to the constrained optimum with its exit codes, and an unreachable Dask scheduler
reported in one line."""

from __future__ import annotations

import json
import socket
import subprocess
import sys

import numpy as np
import pytest

from kinframe import load_robot
from kinframe.cli import EXIT_ERROR, EXIT_UNREACHABLE
from kinframe.offline import load_model

#: A guard against a hung command, not a timing requirement.
GUARD = 120


def kinframe(*argv: str, timeout: float = GUARD) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "kinframe", *argv],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def one_line_error(proc: subprocess.CompletedProcess) -> str:
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    return lines[0]


@pytest.fixture(scope="module")
def finger():
    return load_robot("utah_mit_finger")


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    """A default model and the chapter's (--ignore-limits)."""
    folder = tmp_path_factory.mktemp("offline")
    paths = {}
    for name, extra in (("limited", ()), ("chapter", ("--ignore-limits",))):
        out = folder / f"{name}.npz"
        # The defaults, with the sample count as the help writes it.
        proc = kinframe(
            "offline", "build", "utah_mit_finger", "--out", str(out), "--samples", "1e6",
            "--no-progress", "--json", *extra,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        assert json.loads(proc.stdout)["respect_limits"] is (name == "limited")
        paths[name] = out
    return paths


def test_counts_take_scientific_notation(models):
    model = load_model(models["limited"])
    assert model.n_samples == 1_000_000
    assert model.respect_limits
    assert not load_model(models["chapter"]).respect_limits


@pytest.mark.parametrize(
    ("value", "message"),
    [("2.5", "not a whole number"), ("0", "at least 1"), ("-5", "at least 1"), ("lots", "count")],
)
def test_counts_that_are_not_whole_and_positive_are_refused_in_one_line(tmp_path, value, message):
    out = tmp_path / "m.npz"
    proc = kinframe("offline", "build", "utah_mit_finger", "--out", str(out), "--samples", value)
    assert proc.returncode == EXIT_ERROR
    line = one_line_error(proc)
    assert "--samples" in line and message in line
    assert not out.exists()


def test_workspace_samples_take_scientific_notation():
    proc = kinframe("workspace", "planar_2r", "--samples", "2e3", "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["samples"] == 2000


def test_default_model_answers_within_the_limits(models, finger):
    proc = kinframe("offline", "query", str(models["limited"]), "--target", "-0.013", "0.072")
    assert proc.returncode == 0, proc.stderr
    assert "outside the joint limits" not in proc.stdout
    proc = kinframe(
        "offline", "query", str(models["limited"]), "--target", "-0.013", "0.072", "--json"
    )
    data = json.loads(proc.stdout)
    assert data["within_limits"] is True and data["limit_violations"] == []
    assert data["joint_names"] == list(finger.joint_names)
    assert finger.within_limits(np.array(data["q"]))


def test_the_chapters_model_flags_answers_outside_the_limits(models, finger):
    argv = ("offline", "query", str(models["chapter"]), "--target", "-0.013", "0.072")
    data = json.loads(kinframe(*argv, "--json").stdout)
    q = np.array(data["q"])
    outside = [
        name
        for name, v, lo, hi in zip(finger.joint_names, q, finger.lower, finger.upper, strict=True)
        if not lo <= v <= hi
    ]
    # The example: q = (2.613, −1.200, −0.685), all three outside the URDF's limits.
    np.testing.assert_allclose(q, [2.613, -1.200, -0.685], atol=1e-3)
    assert outside == list(finger.joint_names) and data["within_limits"] is False
    assert [v.split("=")[0] for v in data["limit_violations"]] == outside
    proc = kinframe(*argv)
    assert proc.returncode == 0
    warning = next(line for line in proc.stdout.splitlines() if "warning" in line)
    assert "outside the joint limits" in warning and outside[0] in warning
    assert "--ignore-limits" in warning and "--refine" in warning


def test_refine_reports_the_constrained_and_the_limit_free_optimum(models, finger):
    argv = ("offline", "query", str(models["chapter"]), "--target", "0.06", "0.03", "--refine")
    proc = kinframe(*argv, "--json")
    assert proc.returncode == 0, proc.stderr
    refined = json.loads(proc.stdout)["refined"]
    q = np.array(refined["q"])
    assert refined["success"] and refined["optimal"]
    assert finger.within_limits(q, tol=0.0) and q[0] == finger.lower[0]
    np.testing.assert_allclose(finger.fk(q)[:2, 3], [0.06, 0.03], atol=1e-9)
    assert refined["at_limits"] == ["finger_joint1 (lower)"]
    free = refined["limit_free"]
    assert free["within_limits"] is False
    assert free["manipulability"] > 1.02 * refined["manipulability"]
    np.testing.assert_allclose(finger.fk(np.array(free["q"]))[:2, 3], [0.06, 0.03], atol=1e-9)
    text = kinframe(*argv).stdout
    assert "refined within the joint limits" in text
    assert "held at a joint limit: finger_joint1 (lower)" in text
    assert "limit-free optimum (the chapter's model)" in text and "the limits cost" in text


def test_refine_that_fails_exits_non_zero_with_one_line(models):
    # In the chapter's model, but out of the fingertip's reach within the joint limits.
    argv = ("offline", "query", str(models["chapter"]), "--target", "0", "-0.07", "--refine")
    proc = kinframe(*argv)
    assert proc.returncode == EXIT_UNREACHABLE
    line = one_line_error(proc)
    assert "refinement failed" in line and "within the joint limits" in line
    assert "fingertip at (0, -0.07) m" in proc.stdout  # the table's answer is still printed
    proc = kinframe(*argv, "--json")
    assert proc.returncode == EXIT_UNREACHABLE
    refined = json.loads(proc.stdout)["refined"]
    assert refined["success"] is False and refined["q"] is None
    assert "within the joint limits" in refined["reason"]


def test_an_unreachable_scheduler_is_one_line_naming_it(tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "m.npz"
    address = "tcp://127.0.0.1:1"
    proc = kinframe(
        "offline", "build", "utah_mit_finger", "--out", str(out), "--scheduler", address
    )
    assert proc.returncode == EXIT_ERROR
    line = one_line_error(proc)
    assert address in line and "`dask scheduler` runs there" in line
    assert not out.exists()


def test_a_port_that_never_answers_is_not_waited_on_for_ever(tmp_path):
    # Another service's port accepts the connection but never speaks the Dask protocol; the
    # Dask client alone would wait without end (the guard turns that into a failure).
    pytest.importorskip("distributed")
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()
        address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
        proc = kinframe(
            "offline", "build", "utah_mit_finger", "--out", str(tmp_path / "m.npz"),
            "--scheduler", address, timeout=60,
        )  # fmt: skip
    assert proc.returncode == EXIT_ERROR
    line = one_line_error(proc)
    assert address in line and "no answer" in line


def test_a_robot_that_is_not_planar_is_refused_in_offline_terms(tmp_path):
    # An off-line model is not an IK solver: the refusal must not send the user to one.
    proc = kinframe("offline", "build", "ur5", "--out", str(tmp_path / "ur5.npz"))
    message = one_line_error(proc)
    assert proc.returncode == EXIT_ERROR
    assert "not one" in message and "numeric IK solver" not in message
    assert "kinframe ik ur5" in message and not (tmp_path / "ur5.npz").exists()
