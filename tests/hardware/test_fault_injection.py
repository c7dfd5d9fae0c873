"""Fault injection on the emulator over a real pty: no run ends in a silently wrong state.

Whatever is injected (a second session on the port, another host resetting the controller,
replies garbled at 1–20 %), a state the driver reports as homed and exact is the emulator's
true position, the motors are stopped when the session ends, and the journal holds every
command the controller received. The garbled sweeps also ask that every run completes: with
six retries per query a spurious link error is a defect too (a bound lowered by one bad
reading used to shut every later true reading out).

Each sweep names its seeds: ``(emulator seed, fault seed, motor rate)``. At 10⁶ steps/s every
move is over before the first poll, so the reply sequence of a homing, and where its garbles
fall, is the same on every run; at 2·10⁴ steps/s garbles also hit registers that are draining.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from kinframe_hardware.arm import RhinoArm
from kinframe_hardware.controller import MotionSettings
from kinframe_hardware.emulator.process import EmulatorProcess
from kinframe_hardware.exceptions import HomingError, PortInUseError, RhinoError
from kinframe_hardware.journal import read_journal, sent_commands
from kinframe_hardware.link import LinkSettings, RhinoLink

#: The resumed sessions start from zero counts, so the emulator starts every axis at its home
#: (the gripper at its home opening, 10 counts from the closed stop).
AT_HOME = ("--start", "F=0,E=0,D=0,C=0,B=0,A=10")
#: Six retries: at 20 % garbling a query still fails only about once in a million.
PATIENT_LINK = LinkSettings(timeout=0.3, retries=6, reset_settle=0.02)
#: Stalls (the gripper closing) are 0.2 s without progress: a loaded machine must not fake one.
SWEEP_MOTION = MotionSettings(poll_interval=0.001, stall_time=0.2)
MOVES = ([0.4, -0.7, 0.9, 0.3, -0.5], [-0.6, -1.2, 1.4, -0.4, 0.8, 0.02])


def _wait(predicate, what: str, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.005)


def _stopped(emu) -> bool:
    state = emu.state()
    return not state["moving"] and all(m["remaining"] == 0 for m in state["motors"].values())


def _assert_journal_complete(emu, journal: Path) -> list:
    """The session closed its journal, and the journal holds every command the controller got;
    an error was followed by a stop that reached the controller."""
    records = read_journal(journal)
    assert records[-1].kind == "close"
    assert emu.commands() == sent_commands(records)
    for i, record in enumerate(records):
        if record.kind == "error" and record["operation"] != "open":
            assert any(r.kind == "stop" and r["ok"] for r in records[i:])
    return records


@pytest.fixture
def resumed(emulator, resume_journal, tmp_path, make_arm):
    """``resumed(*faults)``: an emulator at 2,000 steps/s with every axis at home and the fault
    options ``faults``, its journal, and a patient session that resumes there (not opened)."""

    def make(*faults: str) -> tuple[EmulatorProcess, Path, RhinoArm]:
        emu = emulator("--rate", "2000", *AT_HOME, *faults)
        journal = resume_journal(tmp_path / "session.jsonl")
        arm = make_arm(emu, journal=journal, resume=True, link=PATIENT_LINK, motion=SWEEP_MOTION)
        return emu, journal, arm

    return make


# -- two sessions on one port -------------------------------------------------------------------
def _kinframe(*argv: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "kinframe", "rhino", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


def test_a_second_session_is_refused_naming_the_first_which_stays_exact(
    resume_journal, emulator, tmp_path, rhino, true_counts
):
    emu = emulator("--rate", "2000", *AT_HOME)
    journal = resume_journal(tmp_path / "first.jsonl")
    fast = ["--poll-interval", "0", "--stall-time", "0.1", "--read-timeout", "0.3"]
    first = _kinframe(
        "session", "--port", emu.port, "--journal", str(journal), "--resume", *fast,
        stdin=subprocess.PIPE,
    )  # fmt: skip
    try:
        _wait(lambda: "Q" in emu.commands(), "the first session to open the port")
        # `kinframe rhino status` on the same port: one line naming the holder, exit code 2.
        second = _kinframe("status", "--port", emu.port, *fast)
        out, err = second.communicate(timeout=60)
        assert second.returncode == 2, out + err
        lines = err.splitlines()
        assert len(lines) == 1
        assert lines[0].startswith(
            f"kinframe: error: port {emu.port} is in use by pid {first.pid} "
            f"(kinframe rhino session, since "
        )
        assert lines[0].endswith("); stop it first")
        # The same, from Python, while the first session is moving.
        first.stdin.write("move 1.5 -0.5 0.5 0.3 0\n")
        first.stdin.flush()
        _wait(lambda: any(c.startswith("F+") for c in emu.commands()), "the move to start")
        with pytest.raises(PortInUseError) as info:
            RhinoArm(emu.port, robot=rhino, link=PATIENT_LINK).open()
        assert info.value.pid == first.pid
        assert not _stopped(emu)  # the refused session sent nothing: still moving
        first.stdin.write("state\n")
        first.stdin.close()
        assert first.wait(60) == 0, first.stderr.read()
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
        first.stdout.close()
        first.stderr.close()
    # The only resets are the first session's own: opening, and (maybe) closing.
    commands = emu.commands()
    assert [i for i, c in enumerate(commands) if c == "Q"] in ([0], [0, len(commands) - 1])
    records = _assert_journal_complete(emu, journal)
    last = [r for r in records if r.kind == "state"][-1]
    assert last["exact"] is True and last["homed"] is True
    assert last["counts"] == true_counts(emu)
    assert true_counts(emu)["F"] == 378  # 1.5 rad at 4.4 counts/deg: the move really ran
    assert _stopped(emu)


def test_the_port_is_exclusive_while_held_and_free_after(emulator, fast_link):
    emu = emulator()
    with RhinoLink(emu.port, fast_link):
        with pytest.raises(PortInUseError, match=f"port {emu.port} is in use by pid {os.getpid()}"):
            RhinoLink(emu.port, fast_link).open()
    with RhinoLink(emu.port, fast_link) as again:  # closed: free for the next session
        assert again.is_open


def test_a_reset_by_another_host_makes_the_state_an_estimate(resumed, true_counts):
    # Another host on the line sends Q mid-move (40 commands in): every motor stops there, and
    # the controller ignores the session's top-ups while it resets. The session sees the
    # reset's reply, unasked for: the counts are no longer vouched for.
    emu, journal, arm = resumed("--foreign-reset-after", "40")
    with arm:
        arm.move_joints([1.0, -0.5, 0.5, 0.3, 0.0])
        state = arm.state()
    reset = [e for e in emu.log() if e.get("event") == "foreign_reset"]
    assert reset and reset[0]["stopped"]  # it did cut the move short
    assert state.counts != true_counts(emu)
    assert not state.exact
    records = _assert_journal_complete(emu, journal)
    assert any(r.get("what") == "disturbed" for r in records)
    assert records[-1]["clean"] is False  # and --resume will not trust it
    assert _stopped(emu)


# -- single garbled replies, placed by hand --------------------------------------------------
def test_one_garbled_switch_reply_sets_no_wrong_zero(emulator, open_arm, true_counts):
    # The shoulder starts 40 counts from its landmark, outside its band; the first switch
    # reply reads every switch closed. Believed, it made a one-count "band" there: zero 40
    # counts off, reported homed and exact.
    emu = emulator("--start", "E=40", "--garble-at", "switches:1=0x20")
    arm = open_arm(emu)
    report = arm.home()
    assert any(e.get("fault") == "garbled to 0x20" for e in emu.log())
    assert report.axis("E").width == 25  # the true band: ±12 counts
    assert arm.controller.positions("ABCDEF") == true_counts(emu)
    assert all(v == 0 for v in true_counts(emu).values())


def test_one_low_register_reading_locks_no_true_reading_out(resumed, true_counts):
    # One chunk of 76 waist steps; the first register reply reads 1 step outstanding. It used
    # to become the bound, and every true reading after it (tens of steps) was rejected as
    # impossible until the retries ran out: a spurious link error.
    emu, journal, arm = resumed("--garble-at", "query:1=0x21")
    with arm:
        state = arm.move_joints([0.3, 0.0, 0.0, 0.0, 0.0])
    assert any(e.get("fault") == "garbled to 0x21" for e in emu.log())
    assert state.exact and state.counts == true_counts(emu)
    assert state.counts["F"] == 76
    _assert_journal_complete(emu, journal)


def test_one_low_register_reading_never_overfills_a_register(resumed, true_counts):
    # A long move fed in chunks; the third register reply reads 1 step outstanding. Taken as
    # the truth, it made room for a top-up that left far more than the 95 steps one reply byte
    # can report outstanding (what the controller does then is not documented).
    emu, journal, arm = resumed("--garble-at", "query:3=0x21")
    with arm:
        state = arm.move_joints([1.0, -0.5, 0.5, 0.3, 0.0])
    log = emu.log()
    assert any(e.get("fault") == "garbled to 0x21" for e in log)
    assert max(abs(e["remaining"]) for e in log if e.get("kind") == "query") <= 95
    assert state.exact and state.counts == true_counts(emu)
    _assert_journal_complete(emu, journal)


def test_a_band_narrower_than_plausible_fails_loudly(emulator, open_arm, journal_path):
    # 11 counts closed: PROTOCOL.md's 20-count search steps could step right over it, so such a
    # band is not a band the procedure can trust (and a garble makes exactly such "bands").
    emu = emulator("--band", "D=5", "--start", "D=0")
    arm = open_arm(emu)
    with pytest.raises(HomingError, match=r"motor D \(elbow\).*11 counts wide, outside the "):
        arm.home()
    assert not arm.homed
    _wait(lambda: _stopped(emu), "the motors to stop")
    arm.close()
    records = _assert_journal_complete(emu, journal_path)
    assert [r["type"] for r in records if r.kind == "error"] == ["HomingError"]


def test_a_register_bound_is_never_taken_from_one_reading():
    with pytest.raises(RhinoError, match="bound_reads must be at least 2"):
        MotionSettings(bound_reads=1)


# -- garbled replies at 1–20 % --------------------------------------------------------------
@dataclass
class _Run:
    faults: int
    wrong: list
    error: BaseException | None


def _garbled_run(emulator, tmp_path, rhino, true_counts, rate, seed, fault_seed, steps):
    emu = emulator(
        "--seed", str(seed), "--garble", str(rate), "--fault-seed", str(fault_seed),
        "--rate", str(steps),
    )  # fmt: skip
    journal = tmp_path / f"garble-{rate}-{seed}.jsonl"
    wrong: list = []
    error = None

    def check(state, after: str) -> None:
        if state.homed and state.exact and state.counts != true_counts(emu):
            wrong.append((after, state.counts, true_counts(emu)))

    arm = RhinoArm(emu.port, journal=journal, robot=rhino, link=PATIENT_LINK, motion=SWEEP_MOTION)
    try:
        with arm:
            arm.home()
            check(arm.state(), "home")
            for q in MOVES:
                check(arm.move_joints(q), f"move {q}")
            check(arm.grip("close"), "grip close")
    except RhinoError as exc:
        error = exc
    _wait(lambda: _stopped(emu), "the motors to stop")
    _assert_journal_complete(emu, journal)
    faults = sum(1 for e in emu.log() if "fault" in e)
    return _Run(faults, wrong, error)


#: (emulator seed, fault seed, steps/s) per garble rate.
SWEEPS = {
    0.01: [(2, 102, 10**6), (3, 103, 10**6), (13, 113, 20000), (14, 114, 20000)],
    0.05: [(0, 200, 10**6), (1, 201, 10**6), (2, 202, 20000), (3, 203, 20000)],
    0.10: [(2, 102, 10**6), (5, 105, 10**6), (0, 100, 20000), (4, 104, 20000)],
    0.20: [(0, 300, 10**6), (1, 301, 20000), (2, 302, 20000)],
}


@pytest.mark.parametrize("rate", sorted(SWEEPS), ids=lambda r: f"{r:.0%}")
def test_garbled_replies_never_leave_a_wrong_state(
    rate, emulator, tmp_path, rhino, true_counts, capsys
):
    runs = [
        _garbled_run(emulator, tmp_path, rhino, true_counts, rate, *seeds) for seeds in SWEEPS[rate]
    ]
    wrong = [w for run in runs for w in run.wrong]
    errors = [f"{type(r.error).__name__}: {r.error}" for r in runs if r.error is not None]
    with capsys.disabled():
        faults = sum(r.faults for r in runs)
        print(f"\n  garble {rate:.0%}: {len(runs)} runs, {faults} faults injected, "
              f"{len(wrong)} wrong states, {len(errors)} failed loudly")  # fmt: skip
    assert wrong == []
    assert errors == []
    assert all(run.faults for run in runs)
