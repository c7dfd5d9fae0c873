"""The emulator process behaves as PROTOCOL.md documents the controller (raw pyserial on a pty)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
import serial


def _port(emu):
    return serial.serial_for_url(
        emu.port, baudrate=9600, bytesize=7, parity="E", stopbits=2, timeout=0.2
    )


def _ask(port, command: bytes) -> int:
    port.reset_input_buffer()
    port.write(command + b"\r")
    reply = port.read(1)
    assert len(reply) == 1, f"no reply to {command!r}"
    return reply[0]


def _wait_until(predicate, timeout=5.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError("condition not reached")
        time.sleep(0.005)


def test_moves_are_not_echoed_or_acknowledged_and_add_up(emulator):
    emu = emulator(fast=False)  # 300 steps/s: the register visibly drains
    with _port(emu) as port:
        start = emu.state()["motors"]["F"]["position"]
        port.write(b"F+60\r")
        port.write(b"F+60\r")  # adds to the 60 still outstanding
        first = _ask(port, b"F?") - 32
        assert 60 < first <= 95  # 120 outstanding saturates the byte at 95
        time.sleep(0.05)
        assert port.in_waiting == 0  # the moves were neither echoed nor acknowledged
        _wait_until(lambda: emu.state()["motors"]["F"]["remaining"] == 0)
        assert emu.state()["motors"]["F"]["position"] == start + 120
        assert _ask(port, b"F?") == 32


def test_the_register_reports_a_magnitude_for_negative_moves(emulator):
    emu = emulator(fast=False)
    with _port(emu) as port:
        port.write(b"D-80\r")
        value = _ask(port, b"D?") - 32
        assert 0 < value <= 80
        later = _ask(port, b"D?") - 32
        assert later <= value


def test_switch_is_closed_over_a_band_around_the_landmark(emulator):
    emu = emulator("--start", "F=0,B=0,E=40", "--band", "F=15")
    with _port(emu) as port:
        bits_i = _ask(port, b"I") - 32
        assert not bits_i & 0x08  # F closed (0 = closed)
        assert bits_i & 0x04  # E open, 40 counts away
        assert not (_ask(port, b"J") - 32) & 0x20  # B closed
        port.write(b"F+15\r")
        _wait_until(lambda: emu.state()["motors"]["F"]["relative"] == 15)
        assert not (_ask(port, b"I") - 32) & 0x08  # the band's edge is still closed
        port.write(b"F+1\r")
        _wait_until(lambda: emu.state()["motors"]["F"]["relative"] == 16)
        assert (_ask(port, b"I") - 32) & 0x08  # one count beyond: open


def test_an_end_stop_stalls_the_motor_and_the_register_stops_draining(emulator):
    emu = emulator("--start", "C=0", "--stops", "C=-500:30")
    with _port(emu) as port:
        port.write(b"C+90\r")
        _wait_until(lambda: emu.state()["motors"]["C"]["blocked"])
        assert _ask(port, b"C?") - 32 == 60
        time.sleep(0.05)
        assert _ask(port, b"C?") - 32 == 60
        assert emu.state()["motors"]["C"]["relative"] == 30
        port.write(b"C-60\r")  # the opposite move stops it
        _wait_until(lambda: emu.state()["motors"]["C"]["remaining"] == 0)
        assert emu.state()["motors"]["C"]["relative"] == 30


def test_the_gripper_closes_to_a_stall(emulator):
    emu = emulator("--start", "A=40")
    with _port(emu) as port:
        port.write(b"A-60\r")
        _wait_until(lambda: emu.state()["motors"]["A"]["blocked"])
        assert _ask(port, b"A?") - 32 == 20
        assert emu.state()["motors"]["A"]["relative"] == 0


def test_reset_stops_everything_and_sends_bytes_to_flush(emulator):
    emu = emulator(fast=False)
    with _port(emu) as port:
        port.write(b"E+90\r")
        port.write(b"Q\r")
        time.sleep(0.1)
        assert port.read(port.in_waiting) == b"*\r"
        assert _ask(port, b"E?") == 32
        assert not emu.state()["moving"]


def test_unsupported_and_invalid_commands_are_logged_without_reply(emulator):
    emu = emulator()
    with _port(emu) as port:
        for command in (b"L1", b"M", b"N", b"O", b"P1", b"K", b"?", b"F+200", b"XYZ"):
            port.write(command + b"\r")
        assert port.read(1) == b""
        _wait_until(lambda: len(emu.commands()) == 9)
    kinds = [(e["raw"], e["kind"]) for e in emu.log() if e.get("event") == "command"]
    assert [k for _, k in kinds] == ["unsupported"] * 7 + ["invalid"] * 2
    notes = [e.get("note", "") for e in emu.log() if e.get("event") == "command"]
    assert all("unsupported" in n for n in notes[:7])
    assert "outside" in notes[7]


def test_echo_and_signed_register_settings(emulator):
    emu = emulator("--echo", "--signed-outstanding", fast=False)
    with _port(emu) as port:
        port.write(b"B-20\r")
        assert port.read(5) == b"B-20\r"
        port.write(b"B?\r")
        assert port.read(3) == b"B?\r"
        assert port.read(1)[0] - 32 < 0  # negative outstanding reported as signed


def test_fault_flags(emulator):
    emu = emulator("--drop", "1", "--stall", "E", "--dead-switch", "F", "--start", "F=0")
    with _port(emu) as port:
        port.write(b"E+10\r")
        port.write(b"I\r")
        assert port.read(1) == b""  # every reply dropped
    _wait_until(lambda: len(emu.commands()) == 2)
    state = emu.state()["motors"]
    assert state["E"]["remaining"] == 10 and state["E"]["stalled_fault"]
    assert not state["F"]["switch_closed"]  # at its landmark, but the switch is dead
    assert emu.log()[-1]["fault"] == "dropped"


def test_close_after_n_commands_ends_the_link_and_the_process(emulator):
    emu = emulator("--close-after", "3")
    with _port(emu) as port:
        for _ in range(2):
            _ask(port, b"A?")
        # A host slow to read (a busy machine) still gets the last reply before the link ends.
        port.write(b"A?\r")
        time.sleep(0.3)
        assert len(port.read(1)) == 1
        assert emu.wait(5.0) == 0
        with pytest.raises(serial.SerialException):
            port.write(b"A?\r")
            port.read(1)
    assert emu.log()[-1] == {**emu.log()[-1], "event": "link_closed"}
    assert "after 3 commands" in emu.state()["reason"]


def test_seeded_arms_start_away_from_home(emulator):
    first = emulator("--seed", "7").state()["motors"]
    again = emulator("--seed", "7").state()["motors"]
    other = emulator("--seed", "8").state()["motors"]
    assert first == again
    assert first != other
    assert any(first[m]["relative"] != 0 for m in "BCDEF")


def test_module_entry_point_rejects_bad_flags():
    result = subprocess.run(
        [sys.executable, "-m", "kinframe_hardware.emulator", "--stall", "Z"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert result.returncode == 2
    assert "unknown motor(s) Z" in result.stderr


def test_an_orphaned_emulator_exits_by_itself(tmp_path):
    # A parent that dies without stopping its emulator (kill -9, a crash) leaves no orphan:
    # here the parent is a shell that starts it and exits at once.
    state = tmp_path / "state.json"
    emulator = f'"{sys.executable}" -m kinframe_hardware.emulator --state "{state}" --parent $$'
    script = f"{emulator} >/dev/null 2>&1 & echo $!"
    pid = int(
        subprocess.run(["sh", "-c", script], capture_output=True, text=True, timeout=30).stdout
    )
    deadline = time.monotonic() + 20
    try:
        while time.monotonic() < deadline:
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.02)
        else:
            raise AssertionError("the orphaned emulator is still running")
    finally:
        try:
            os.kill(pid, signal.SIGTERM)  # only if the assertion failed: do not leak it
        except ProcessLookupError:
            pass
    assert "the parent process exited" in state.read_text()
