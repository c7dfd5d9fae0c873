"""Every catchable end of a real ``kinframe rhino session --emulate`` stops the motors first.

A session process is signalled in the middle of a long move (SIGINT, SIGTERM, SIGHUP, SIGQUIT),
or reaches the end of its input: each time the emulator must receive ``Q`` promptly with no
move after it, the motors must be stopped short of the move's target, the journal must be
complete strict JSON accounting for every command the controller received, and the exit
status must follow the shell's 128 + signal number convention. SIGKILL cannot be caught: see
hardware/README.md.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from kinframe._launch import python_module_command
from kinframe_hardware.arm import RhinoArm
from kinframe_hardware.journal import read_journal, sent_commands
from kinframe_hardware.signals import SignalReceived
from tests.hardware._emulate import emulate_options

#: Motors at 5,000 steps/s: homing stays quick, and the full-range moves below take about a
#: second each, so a signal sent once the emulator reports motion lands in the middle of one.
SESSION = ["rhino", "session", *emulate_options(rate=5000, poll_interval=0.001, stall_time=0.1)]
# Long moves (about 1000 counts per motor) whose whole paths are free of the workcell and of
# the arm itself: the collision guard would refuse the wrist folded onto the forearm.
MOVES = "move 2.9 -2.3 1.0 -1.0 3.1\nmove -2.9 0.7 -1.0 1.0 -3.1\n"
#: How soon after the signal the controller must have received Q [s] (generous: the machine
#: may be busy; the driver itself needs a few milliseconds).
Q_BOUND = 1.5


def _start_session(tmp_path: Path, job: bool = False) -> subprocess.Popen:
    """A ``rhino session --emulate``; ``job``: in a process group of its own, as a shell
    starts a foreground job (a terminal's Ctrl-C and hangup go to the whole group)."""
    command = python_module_command("kinframe.cli", *SESSION)
    command += ["--journal", str(tmp_path / "session.jsonl")]
    command += ["--emulator-dir", str(tmp_path / "emulator")]
    return subprocess.Popen(
        command,
        cwd=tmp_path,
        stdin=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=job,
    )


def _log(tmp_path: Path) -> list[dict]:
    path = tmp_path / "emulator" / "emulator.log"
    if not path.exists():
        return []
    # The emulator may be writing its last line: only complete lines count.
    lines = path.read_text(encoding="utf-8").split("\n")[:-1]
    return [json.loads(line) for line in lines if line.strip()]


def _commands(tmp_path: Path) -> list[str]:
    return [e["raw"] for e in _log(tmp_path) if e.get("event") == "command"]


def _wait(predicate, timeout: float, what: str) -> float:
    """Poll ``predicate`` until true; the time it took [s]."""
    start = time.monotonic()
    while not predicate():
        if time.monotonic() - start > timeout:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.002)
    return time.monotonic() - start


def _moving(tmp_path: Path) -> bool:
    journal = tmp_path / "session.jsonl"
    if not journal.exists() or '"what": "move"' not in journal.read_text(encoding="utf-8"):
        return False  # still homing
    try:
        state = json.loads((tmp_path / "emulator" / "emulator_state.json").read_text())
    except (OSError, ValueError):  # being rewritten
        return False
    return bool(state.get("moving"))


def _strict_lines(path: Path) -> list[dict]:
    def refuse(token: str):
        raise AssertionError(f"{path}: non-standard JSON constant {token}")

    text = path.read_text(encoding="utf-8")
    assert text.endswith("\n")  # the last record is complete
    return [json.loads(line, parse_constant=refuse) for line in text.splitlines()]


def _assert_journal_complete(tmp_path: Path) -> list:
    path = tmp_path / "session.jsonl"
    lines = _strict_lines(path)
    assert [r["seq"] for r in lines] == list(range(1, len(lines) + 1))  # no record lost
    records = read_journal(path)
    assert records[-1].kind == "close"
    # Every command the controller received is journaled (a write cut by the signal may or
    # may not have left: the journal says so, and either reading matches).
    received = _commands(tmp_path)
    assert received in (sent_commands(records), sent_commands(records, uncertain=False))
    return records


def _assert_stopped_short(tmp_path: Path, records: list, q_before: int) -> None:
    commands = _commands(tmp_path)
    assert commands.count("Q") > q_before
    # Nothing moved after the last Q ...
    last_q = len(commands) - 1 - commands[::-1].index("Q")
    assert not any(c[1:2] in "+-" for c in commands[last_q + 1 :])
    final = json.loads((tmp_path / "emulator" / "emulator_state.json").read_text())
    assert not final["moving"]
    assert all(m["remaining"] == 0 for m in final["motors"].values())
    # ... and the move that was running did not run to its end.
    targets = [r["targets"] for r in records if r.kind == "event" and r.get("what") == "move"]
    true = {m: final["motors"][m]["relative"] for m in "BCDEF"}
    assert any(abs(true[m] - targets[-1][m]) > 20 for m in true)


@pytest.mark.parametrize(
    "signum",
    [signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT],
    ids=lambda s: signal.Signals(s).name,
)
@pytest.mark.parametrize("target", ["process", "terminal"])
def test_a_signal_mid_move_stops_every_motor_and_keeps_the_journal(tmp_path, signum, target):
    # "terminal": the signal goes to the session's whole process group, as a terminal's Ctrl-C
    # or hangup does; the emulated controller, like a real one, must not be stopped by it.
    proc = _start_session(tmp_path, job=target == "terminal")
    try:
        proc.stdin.write(MOVES * 20)  # far more than will run; stdin stays open
        proc.stdin.flush()
        _wait(lambda: _moving(tmp_path), 60, "the first move")
        q_before = _commands(tmp_path).count("Q")
        if target == "terminal":
            os.killpg(proc.pid, signum)
        else:
            os.kill(proc.pid, signum)
        took = _wait(lambda: _commands(tmp_path).count("Q") > q_before, 10, "Q")
        code = proc.wait(30)
        err = proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdin.close()
        proc.stderr.close()
    assert took < Q_BOUND
    assert code == 128 + signum, err
    assert "Traceback" not in err
    name = signal.Signals(signum).name
    if signum == signal.SIGINT:
        assert err.strip().endswith("kinframe: interrupted")
    else:
        assert f"kinframe: {name} received: every motor stopped (Q); journal " in err
    records = _assert_journal_complete(tmp_path)
    errors = [r for r in records if r.kind == "error"]
    assert errors[-1]["type"] == (
        "KeyboardInterrupt" if signum == signal.SIGINT else "SignalReceived"
    )
    after = records[records.index(errors[-1]) + 1 :]
    assert [(r.kind, r.get("cmd")) for r in after[:1]] == [("send", "Q")]
    assert any(r.kind == "stop" and r["ok"] is True for r in after)
    assert records[-1]["clean"] is False and records[-1]["signals"] == [name]
    _assert_stopped_short(tmp_path, records, q_before)


def test_the_end_of_input_sends_q_before_the_session_closes(tmp_path):
    proc = _start_session(tmp_path)
    try:
        _, err = proc.communicate(MOVES, timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    records = _assert_journal_complete(tmp_path)
    commands = _commands(tmp_path)
    assert commands[-1] == "Q" and commands.count("Q") == 2  # connect, then the end
    assert records[-1]["clean"] is True
    # The Q comes after the last state of the session, just before the close.
    kinds = [(r.kind, r.get("cmd")) for r in records[-5:]]
    assert kinds == [
        ("state", None),
        ("send", "Q"),
        ("flush", None),
        ("event", None),
        ("close", None),
    ]


def test_sigkill_is_the_one_end_the_readme_explains():
    text = (Path(__file__).parents[2] / "hardware" / "README.md").read_text(encoding="utf-8")
    assert "SIGKILL" in text and "power" in text
    for name in ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT"):
        assert name in text


# -- the same, in-process, through the Python API ---------------------------------------------
@pytest.fixture
def session(emulator, make_arm):
    """A fresh emulator and a maker of fast :class:`RhinoArm` sessions (not opened) on it."""
    emu = emulator()

    def make(**kwargs) -> RhinoArm:
        return make_arm(emu, **kwargs)

    return emu, make


def test_a_second_signal_during_the_stop_waits_until_the_motors_are_stopped(session, journal_path):
    emu, make = session
    arm = make()
    with pytest.raises(SignalReceived) as info:
        with arm:
            reset = arm.controller.reset

            def reset_interrupted_by_sigterm():
                signal.raise_signal(signal.SIGTERM)  # `kill PID` while Ctrl-C is handled
                reset()

            arm.controller.reset = reset_interrupted_by_sigterm
            arm.controller.send_move("F", 90)
            signal.raise_signal(signal.SIGINT)  # Ctrl-C mid-move
    assert info.value.code == 128 + signal.SIGTERM
    assert isinstance(info.value.__context__, KeyboardInterrupt)
    records = read_journal(journal_path)
    # The stop ran to its end: Q sent, its reply flushed, the cut move rebased, the stop
    # journaled, then the close.
    error = max(i for i, r in enumerate(records) if r.kind == "error")
    assert records[error]["type"] == "KeyboardInterrupt"
    kinds = [(r.kind, r.get("cmd") or r.get("what")) for r in records[error + 1 :]]
    assert kinds == [
        ("send", "Q"),
        ("flush", None),
        ("event", "rebase"),
        ("stop", None),
        ("close", None),
    ]
    assert records[-2]["ok"] is True
    assert records[-1]["signals"] == ["SIGINT", "SIGTERM"]
    _wait(lambda: emu.commands()[-1] == "Q", 5, "Q")
    assert emu.state()["motors"]["F"]["remaining"] == 0
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # given back on close


def test_a_signal_during_a_journal_record_waits_for_the_record(session, journal_path):
    with pytest.raises(SignalReceived, match="SIGHUP received"):
        with session[1]() as arm:
            with arm.journal.guard:  # as inside Journal.record
                signal.raise_signal(signal.SIGHUP)
                arm.journal.record("event", what="written whole")
            raise AssertionError("the signal must be raised when the record is done")
    records = read_journal(journal_path)
    assert [r.get("what") for r in records if r.kind == "event"][-1] == "written whole"
    assert records[-1].kind == "close" and records[-1]["signals"] == ["SIGHUP"]


def test_handlers_a_program_set_itself_are_left_alone(session):
    _, make = session

    def mine(signum, frame):
        pass

    previous = signal.signal(signal.SIGTERM, mine)
    try:
        with make():
            assert signal.getsignal(signal.SIGTERM) is mine
            assert signal.getsignal(signal.SIGHUP) is not signal.SIG_DFL  # caught
        assert signal.getsignal(signal.SIGHUP) is signal.SIG_DFL
        with make(catch_signals=False):
            assert signal.getsignal(signal.SIGHUP) is signal.SIG_DFL
    finally:
        signal.signal(signal.SIGTERM, previous)
