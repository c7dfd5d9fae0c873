"""``kinframe rhino ...`` with --emulate: every command runs without the arm."""

from __future__ import annotations

import io
import json
import os
import select
import signal
import subprocess
import sys

import numpy as np
import pytest
import serial

from kinframe.cli import main
from kinframe_hardware.journal import DEFAULT_JOURNAL, read_journal
from tests.hardware._emulate import emulate_options

FAST = emulate_options()


@pytest.fixture(autouse=True)
def _in_a_fresh_folder(tmp_path, monkeypatch):
    """Commands that home or move journal to rhino.jsonl in the current folder: not the repo's."""
    monkeypatch.chdir(tmp_path)


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(["rhino", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_status_reports_switches_and_an_unhomed_state(capsys):
    code, out, err = _run(capsys, "status", *FAST, "--json")
    assert code == 0, err
    status = json.loads(out)
    assert status["homed"] is False
    assert status["counts"] == dict.fromkeys("FEDCBA", 0)
    assert status["position"] == pytest.approx([0.4667, 0.0, 0.0921], abs=1e-4)
    assert set(status["switches"].split()) >= {"A=open", "B=open"}


def test_home_then_report(capsys, tmp_path):
    journal = tmp_path / "home.jsonl"
    code, out, err = _run(capsys, "home", *FAST, "--journal", str(journal))
    assert code == 0, err
    assert out.count("homed ") == 6
    assert "counts: F=0 E=0 D=0 C=0 B=0 A=0" in out
    assert [r["motor"] for r in read_journal(journal) if r.kind == "home"] == list("EDBCFA")


def test_move_in_degrees_homes_first(capsys):
    code, out, err = _run(capsys, "move", "30", "-20", "45", "10", "-60", "--deg", *FAST, "--json")
    assert code == 0, err
    state = json.loads(out)
    assert state["homed"] is True
    expected = np.radians([30, -20, 45, 10, -60])
    resolution = 0.5 / (np.array([4.4, 8.7, 8.7, 8.7, 3.2]) * 180 / np.pi)
    assert np.all(np.abs(np.array(state["q"][:5]) - expected) <= resolution + 1e-12)
    assert state["counts"]["F"] == 132  # 30° × 4.4 counts/deg


def test_move_outside_the_soft_limits_fails_before_homing(capsys, tmp_path):
    journal = tmp_path / "refused.jsonl"
    code, _out, err = _run(
        capsys, "move", "0", "0", "3", "0", "0", *FAST, "--journal", str(journal)
    )
    assert code == 2
    assert err.strip().splitlines() == [
        "kinframe: error: target outside the soft limits, nothing sent: elbow=3 not in "
        "[-2.36, 2.36] rad (limits: the URDF and the calibration ranges)"
    ]
    sends = [r["cmd"] for r in read_journal(journal) if r.kind == "send"]
    assert sends == ["Q"]  # connected, refused, nothing moved


def test_goto_a_world_point(capsys):
    code, out, err = _run(
        capsys, "goto", "0.35", "0.10", "0.15", "--pitch", "1.2", "--roll", "0.3", *FAST, "--json"
    )
    assert code == 0, err
    state = json.loads(out)
    assert np.linalg.norm(np.array(state["position"]) - [0.35, 0.10, 0.15]) < 3e-3


def test_goto_out_of_reach_is_exit_code_3_and_moves_nothing(capsys, tmp_path):
    journal = tmp_path / "goto.jsonl"
    argv = ["goto", "2", "0", "0", "--pitch", "0", *FAST, "--journal", str(journal)]
    code, _out, err = _run(capsys, *argv)
    assert code == 3
    assert "not reachable" in err and "nothing sent" in err
    assert [r["cmd"] for r in read_journal(journal) if r.kind == "send"] == ["Q"]  # no homing


def test_grip_close(capsys):
    code, out, err = _run(capsys, "grip", "close", *FAST, "--json")
    assert code == 0, err
    state = json.loads(out)
    assert state["counts"]["A"] == -10  # the closed stall, 10 counts below the home opening
    assert state["joints"]["gripper"] == pytest.approx(0.0, abs=1e-12)


def test_session_with_piped_commands(capsys, monkeypatch, tmp_path):
    script = "\n".join(
        [
            "help",
            "state",
            "units deg",
            "jog waist 10",
            "move 10 -20 30 40 50 0.01",
            "jog elbow 500        # refused: outside the soft limits",
            "grip close",
            "switches",
            "fk",
            "bogus",
            "stop",
            "quit",
            "state                # never reached",
        ]
    )
    monkeypatch.setattr(sys, "stdin", io.StringIO(script + "\n"))
    journal = tmp_path / "session.jsonl"
    code, out, err = _run(capsys, "session", *FAST, "--journal", str(journal))
    assert code == 2  # two commands refused
    assert "2 command(s) refused" in err
    assert out.count("homed ") == 6  # the session homes first
    assert "waist=10.0000" in out and "[deg]" in out
    assert "error: target outside the soft limits" in out
    assert "error: unknown command 'bogus'" in out
    assert "T_world_tool =" in out
    assert "A=closed" in out
    records = read_journal(journal)
    moves = [r for r in records if r.get("what") == "move"]
    assert len(moves) == 2
    assert records[-1].kind == "close"


def test_missing_port_is_one_clear_line(capsys):
    code, _out, err = _run(capsys, "status")
    assert code == 2
    assert err == "kinframe: error: give the controller's port (--port /dev/ttyUSB0) or --emulate\n"
    code, _out, err = _run(capsys, "status", "--port", "/nonexistent/ttyS9")
    assert code == 2
    assert err.startswith("kinframe: error: /nonexistent/ttyS9: cannot open the port")
    assert "Traceback" not in err


def test_fault_flags_reach_the_emulator(capsys, tmp_path):
    code, _out, err = _run(
        capsys,
        "home",
        *FAST,
        "--emulator-args=--reset-time 0.01 --dead-switch B",
        "--emulator-dir",
        str(tmp_path),
    )
    assert code == 2
    assert "homing motor B (wrist_roll) failed: the home switch never closed" in err
    log = [json.loads(line) for line in (tmp_path / "emulator.log").read_text().splitlines()]
    assert [e["raw"] for e in log if e.get("event") == "command"][-1] == "Q"


def test_the_console_script_runs_a_real_process():
    result = subprocess.run(
        [sys.executable, "-m", "kinframe.cli", "rhino", "status", *FAST],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    assert "counts: F=0 E=0 D=0 C=0 B=0 A=0  (NOT homed: from power-up)" in result.stdout


def test_rhino_emulate_serves_a_pty_until_interrupted(tmp_path):
    log = tmp_path / "emu.log"
    link = tmp_path / "ttyRHINO"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "kinframe.cli",
            "rhino",
            "emulate",
            "--log",
            str(log),
            "--link",
            str(link),
            "--start",
            "F=0",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 30)
        assert ready
        path = proc.stdout.readline().decode().strip()
        assert os.path.realpath(link) == path
        with serial.serial_for_url(str(link), timeout=1.0) as port:
            port.write(b"I\r")
            assert not (port.read(1)[0] - 32) & 0x08  # F starts on its switch
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(10)
        proc.stdout.close()
        proc.stderr.close()
    assert proc.returncode == 0
    assert not link.exists()  # the symlink is removed on exit
    assert [json.loads(x)["event"] for x in log.read_text().splitlines()][-1] == "link_closed"


def test_home_journals_to_rhino_jsonl_by_default_and_replay_plays_it(capsys, tmp_path):
    # The README's pair, run as written: `rhino home --emulate`, then `rhino replay rhino.jsonl`.
    assert DEFAULT_JOURNAL == "rhino.jsonl"
    code, out, err = _run(capsys, "home", *FAST)
    assert code == 0, err
    assert "journal: rhino.jsonl (appended)" in out
    records = read_journal(tmp_path / "rhino.jsonl")
    assert [r["motor"] for r in records if r.kind == "home"] == list("EDBCFA")
    assert records[-1].kind == "close" and records[-1]["clean"] is True

    # A second command appends its own session; replay plays back the last one.
    code, out, err = _run(capsys, "move", "0.3", "-0.5", "0.8", "0.4", "0", *FAST)
    assert code == 0, err
    assert len({r.session for r in read_journal(tmp_path / "rhino.jsonl")}) == 2
    code, out, err = _run(capsys, "replay", "rhino.jsonl", "--out", "motion.npz")
    assert code == 0, err
    assert "(the last session of rhino.jsonl) written to motion.npz" in out
    with np.load(tmp_path / "motion.npz") as motion:
        t, q, names = motion["t"], motion["q"], motion["joint_names"].tolist()
    assert names == ["waist", "shoulder", "elbow", "wrist_pitch", "wrist_roll", "gripper"]
    assert t[0] == 0.0 and np.all(np.diff(t) >= 0)
    assert q.shape[1] == 6
    np.testing.assert_array_equal(q[0], [0.0, 0.0, 0.0, 0.0, 0.0, 0.004])  # from power-up
    resolution = 0.5 / (np.array([4.4, 8.7, 8.7, 8.7, 3.2]) * 180 / np.pi)
    assert np.all(np.abs(q[-1, :5] - [0.3, -0.5, 0.8, 0.4, 0.0]) <= resolution + 1e-12)


def test_status_keeps_no_journal_unless_asked_and_no_journal_keeps_none(capsys, tmp_path):
    code, out, err = _run(capsys, "status", *FAST)
    assert code == 0, err
    code, out, err = _run(capsys, "home", *FAST, "--no-journal")
    assert code == 0, err
    assert "journal:" not in out
    assert list(tmp_path.iterdir()) == []
    code, _out, err = _run(capsys, "home", "--port", "/dev/null", "--no-journal", "--resume")
    assert (code, err) == (
        2,
        "kinframe: error: --resume continues from a journal: drop --no-journal\n",
    )
    code, _out, err = _run(capsys, "home", *FAST, "--no-journal", "--journal", "j.jsonl")
    assert code == 2
    assert err == (
        "kinframe: error: --journal PATH and --no-journal contradict each other: drop one\n"
    )
    assert list(tmp_path.iterdir()) == []


def test_resume_refuses_the_journal_of_another_port(capsys, tmp_path, emulator):
    # `home --emulate` leaves a clean, homed session of the emulator's pty in rhino.jsonl;
    # resuming on another controller from it would trust counts of a different arm.
    other = emulator()  # started first: it holds its pty, so the two paths differ
    code, _out, err = _run(capsys, "home", *FAST)
    assert code == 0, err
    emulated = next(r["port"] for r in read_journal(tmp_path / "rhino.jsonl") if r.kind == "open")
    assert emulated != other.port
    code, _out, err = _run(capsys, "status", "--port", other.port, "--resume")
    assert code == 2
    assert err == (
        f"kinframe: error: cannot resume from rhino.jsonl: its last session drove {emulated}, "
        f"not {other.port}; home the arm instead\n"
    )
    assert other.commands() == []  # refused before the port was opened
