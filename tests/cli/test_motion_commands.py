"""`kinframe trajectory` (a timed joint motion through waypoints, saved for `kinframe view`),
run as users run it: the in-process main and one real ``python -m kinframe`` subprocess."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from kinframe.cli import EXIT_ERROR, main
from kinframe.cli.viz_commands import _load_trajectory
from kinframe.trajectory import Trajectory

A = ["0", "0", "0", "0", "0", "0"]
B = ["1", "-pi/4", "0.5", "0.3", "0", "-1"]
C = ["0.2", "-1", "1", "0", "1", "0"]


def run(capsys, *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse's own errors
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def test_plans_prints_and_saves_a_file_kinframe_view_plays(capsys, tmp_path, ur5):
    out_file = tmp_path / "move.npz"
    code, out, err = run(
        capsys, "trajectory", "ur5", "--waypoint", *A, "--waypoint", *B, "--waypoint", *C,
        "--max-acceleration", "4", "--rate", "50", "--out", str(out_file), "--json",
    )  # fmt: skip
    assert code == 0, err
    answer = json.loads(out)
    assert answer["method"] == "toppra" and answer["samples"] > 2
    saved = Trajectory.load(out_file)
    assert len(saved) == answer["samples"]
    assert saved.t[-1] == answer["duration"]
    np.testing.assert_allclose(np.diff(saved.t[:-1]), 1 / 50)
    peaks = np.array(list(answer["peak_velocity"].values()))
    assert np.all(peaks <= np.array(answer["limits"]["velocity"]) * (1 + 1e-3))
    np.testing.assert_allclose(saved.q[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(saved.q[-1], [0.2, -1, 1, 0, 1, 0], atol=1e-9)
    t, Q = _load_trajectory(out_file, ur5)
    assert Q.shape == (len(t), 6)


def test_text_output_names_duration_and_peaks(capsys, tmp_path):
    code, out, err = run(
        capsys, "trajectory", "rhino_xr", "--waypoint", "0", "0", "0", "0", "0",
        "--waypoint", "0.5", "-0.3", "0.2", "0", "0", "--max-acceleration", "1",
        "--max-jerk", "3", "--out", str(tmp_path / "r"),
    )  # fmt: skip
    assert code == 0, err
    assert "ruckig, duration" in out and "waist" in out and "0.5000 / 0.5" in out
    assert (tmp_path / "r.npz").exists()


def test_errors_are_one_line(capsys, tmp_path):
    base = ["trajectory", "ur5", "--waypoint", *A, "--waypoint", *B, "--out", str(tmp_path / "x")]
    code, _, err = run(capsys, *base)
    assert code == EXIT_ERROR and "--max-acceleration" in err and len(err.splitlines()) == 1
    code, _, err = run(capsys, *base, "--max-acceleration", "1", "2")
    assert code == EXIT_ERROR and "acceleration" in err and len(err.splitlines()) == 1
    code, _, err = run(
        capsys, "trajectory", "ur5", "--waypoint", *A, "--waypoint", "0", "0", "9", "0", "0", "0",
        "--max-acceleration", "1", "--out", str(tmp_path / "y"),
    )  # fmt: skip
    assert code == EXIT_ERROR and "waypoint 1" in err and "elbow_joint" in err
    assert not (tmp_path / "y.npz").exists()


def test_the_console_command_runs():
    proc = subprocess.run(
        [sys.executable, "-m", "kinframe", "trajectory", "ur5", "--waypoint", *A,
         "--waypoint", *B, "--max-acceleration", "3", "--out", "/dev/null/none.npz"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert "Traceback" not in proc.stderr
    assert proc.returncode == EXIT_ERROR and "cannot" in proc.stderr.lower()
