"""Fault injection: every fault ends in a clear error, the motors stopped and a complete journal."""

from __future__ import annotations

import _thread
import threading
import time

import pytest

from kinframe_hardware.arm import RhinoArm
from kinframe_hardware.controller import MotionSettings
from kinframe_hardware.exceptions import (
    MotionTimeoutError,
    RhinoLinkError,
    StallError,
    StopFailedError,
)
from kinframe_hardware.journal import read_journal, sent_commands
from kinframe_hardware.link import LinkSettings
from kinframe_hardware.protocol import parse_command


def _wait_for_last_command(emu, command: str, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not emu.commands() or emu.commands()[-1] != command:
        if time.monotonic() > deadline:
            raise AssertionError(f"the emulator never received {command!r}")
        time.sleep(0.01)


def _assert_stopped_and_journaled(emu, journal_path, error_type: str) -> list:
    """Q reached the controller after the error, and the journal holds every command."""
    _wait_for_last_command(emu, "Q")
    records = read_journal(journal_path)
    kinds = [r.kind for r in records]
    error = max(i for i, k in enumerate(kinds) if k == "error")
    assert records[error]["type"] == error_type
    assert (records[error + 1].kind, records[error + 1]["cmd"]) == ("send", "Q")
    stop = [r for r in records[error:] if r.kind == "stop"]
    assert stop and stop[0]["ok"] is True
    # A write cut by an interrupt may or may not have reached the controller: either way the
    # journal accounts for every command the controller received.
    assert emu.commands() in (sent_commands(records), sent_commands(records, uncertain=False))
    assert not emu.state()["moving"]
    return records


def test_all_replies_lost(emulator, open_arm, journal_path):
    emu = emulator("--drop", "1")
    arm = open_arm(emu, link=LinkSettings(timeout=0.1, retries=1, reset_settle=0.02))
    with pytest.raises(RhinoLinkError, match="'I': no valid reply after 2 attempts") as info:
        arm.home()
    assert emu.port in str(info.value)
    assert "received nothing" in str(info.value)
    _assert_stopped_and_journaled(emu, journal_path, "RhinoLinkError")


def test_garbled_replies(emulator, open_arm, journal_path):
    emu = emulator("--garble", "1", "--fault-seed", "3")
    arm = open_arm(emu, link=LinkSettings(timeout=0.1, retries=1, reset_settle=0.02))
    with pytest.raises(RhinoLinkError, match=r"invalid reply.*received 0x[0-9a-f]{2}"):
        arm.home()
    records = _assert_stopped_and_journaled(emu, journal_path, "RhinoLinkError")
    bad = [r for r in records if r.kind == "bad"]
    garbles = [e["fault"] for e in emu.log() if "fault" in e]
    assert [r["got"] for r in bad] == [g.removeprefix("garbled to ") for g in garbles]


def test_a_lossy_link_still_homes_and_moves_in_sync(emulator, open_arm, true_counts):
    emu = emulator("--drop", "0.02", "--fault-seed", "9")
    arm = open_arm(emu, link=LinkSettings(timeout=0.04, retries=6, reset_settle=0.02))
    arm.home()
    arm.move_joints([0.4, -0.7, 0.9, 0.3, -0.5])
    assert arm.controller.positions("ABCDEF") == true_counts(emu)
    assert any(e.get("fault") == "dropped" for e in emu.log())


def test_a_motor_stalling_mid_move(emulator, open_arm, journal_path, true_counts):
    # An end stop well inside the waist's soft range: the move runs into it.
    emu = emulator("--stops", "F=-700:120")
    arm = open_arm(emu)
    arm.home()
    with pytest.raises(StallError, match="motor F stalled"):
        arm.move_joints([1.5, 0.0, 0.0, 0.0, 0.0])
    _assert_stopped_and_journaled(emu, journal_path, "StallError")
    assert true_counts(emu)["F"] == 120
    state = arm.state()
    assert not state.exact  # the reset cut the move short: an estimate until re-homed
    assert abs(state.counts["F"] - 120) <= 95


def test_a_move_that_times_out(emulator, open_arm, journal_path):
    emu = emulator()
    arm = open_arm(emu)
    arm.home()
    # 1.5 rad of waist is 378 counts: at 20,000 steps/s it needs 19 ms, not 5.
    with pytest.raises(MotionTimeoutError, match="not finished after 0.01 s"):
        arm.move_joints([1.5, 0.0, 0.0, 0.0, 0.0], timeout=0.005)
    _assert_stopped_and_journaled(emu, journal_path, "MotionTimeoutError")


def test_the_link_going_away_mid_move(emulator, open_arm, journal_path):
    emu = emulator("--close-after", "60")
    arm = open_arm(emu)
    with pytest.raises(
        StopFailedError, match="could NOT be stopped.*switch the controller off"
    ) as info:
        arm.home()
    assert isinstance(info.value.original, RhinoLinkError)
    assert "link lost" in str(info.value.original)
    assert emu.wait(5.0) == 0
    records = read_journal(journal_path)
    stop = [r for r in records if r.kind == "stop"]
    assert stop[-1]["ok"] is False
    received = emu.commands()
    assert len(received) == 60
    sent = sent_commands(records)
    # Every command the controller got is journaled. Beyond them, only what was written into
    # the dying link before the next reply was due: a move, and the query that found it dead.
    assert sent[: len(received)] == received
    lost = [parse_command(c.encode()).kind for c in sent[len(received) :]]
    assert lost in ([], ["query"], ["switches"], ["move", "query"])
    # ... and the writes that failed once the link was gone, the stop among them.
    unsent = [r["cmd"] for r in records if r.kind == "unsent"]
    assert unsent[-1] == "Q" and all(r["certain"] for r in records if r.kind == "unsent")
    arm.close()
    assert read_journal(journal_path)[-1]["clean"] is False


def test_keyboard_interrupt_mid_move_stops_the_arm(
    emulator, make_arm, journal_path, resume_journal
):
    # A slow emulator so the move is long; resume skips homing at that speed.
    resume_journal(journal_path)
    emu = emulator("--rate", "200", "--reset-time", "0.01", fast=False)
    arm = make_arm(emu, resume=True, motion=MotionSettings(poll_interval=0.005, stall_time=0.5))

    def interrupt_once_moving():
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            if any(c.startswith("F+") for c in emu.commands()):
                _thread.interrupt_main()
                return
            time.sleep(0.005)

    with arm:
        watcher = threading.Thread(target=interrupt_once_moving, daemon=True)
        watcher.start()
        with pytest.raises(KeyboardInterrupt):
            arm.move_joints([1.0, 0.0, 0.0, 0.0, 0.0])  # 252 counts: 1.3 s at 200 steps/s
        watcher.join(5)
    _assert_stopped_and_journaled(emu, journal_path, "KeyboardInterrupt")
    assert emu.state()["motors"]["F"]["remaining"] == 0


def test_an_error_in_user_code_inside_the_session_stops_the_arm(
    emulator, open_arm, rhino, fast_link, fast_motion, journal_path
):
    emu = emulator()
    with pytest.raises(ZeroDivisionError):
        with RhinoArm(
            emu.port, journal=journal_path, robot=rhino, link=fast_link, motion=fast_motion
        ) as arm:
            arm.switches()
            1 / 0  # noqa: B018
    _wait_for_last_command(emu, "Q")
    records = read_journal(journal_path)
    assert [r.kind for r in records[-5:]] == ["error", "send", "flush", "stop", "close"]
    assert records[-5]["operation"] == "session"
