"""The serial link: pyserial URLs, timeouts, bounded retries, errors naming port, command, bytes."""

from __future__ import annotations

import fcntl
import os
import signal
import socket
import struct
import subprocess
import sys
import threading
import time

import pytest

from kinframe_hardware.exceptions import PortInUseError, RhinoError, RhinoLinkError
from kinframe_hardware.journal import Journal, read_journal
from kinframe_hardware.link import TIOCGEXCL, LinkSettings, RhinoLink
from kinframe_hardware.protocol import decode_outstanding, decode_switches


def test_queries_and_resets_over_a_pty(emulator, fast_link, tmp_path):
    emu = emulator("--start", "F=0")
    journal = Journal(tmp_path / "j.jsonl")
    with RhinoLink(emu.port, fast_link, journal) as link:
        assert link.reset() == b"*\r"  # the reset's reply is flushed
        assert link.query(b"F?\r", decode_outstanding) == 0
        assert link.query(b"I\r", lambda b: decode_switches("I", b))["F"] is True
        link.send(b"F+5\r")
    journal.close()
    kinds = [(r.kind, r.get("cmd")) for r in read_journal(tmp_path / "j.jsonl")]
    assert kinds == [
        ("send", "Q"),
        ("flush", None),
        ("send", "F?"),
        ("reply", "F?"),
        ("send", "I"),
        ("reply", "I"),
        ("send", "F+5"),
    ]


def test_missing_replies_are_retried_then_reported(emulator, tmp_path):
    emu = emulator("--drop", "1")
    settings = LinkSettings(timeout=0.1, retries=2)
    journal = Journal(tmp_path / "j.jsonl")
    with RhinoLink(emu.port, settings, journal) as link:
        with pytest.raises(RhinoLinkError) as info:
            link.query(b"E?\r", decode_outstanding)
    message = str(info.value)
    assert emu.port in message
    assert "'E?'" in message
    assert "no valid reply after 3 attempts" in message
    assert "received nothing" in message
    journal.close()
    bad = [r for r in read_journal(tmp_path / "j.jsonl") if r.kind == "bad"]
    assert [r["attempt"] for r in bad] == [0, 1, 2]
    # Each retry is preceded by a lone CR (resync), which the controller ignores.
    assert [e["event"] for e in emu.log()[1:]].count("empty") == 2


def test_garbled_replies_are_reported_in_hex(emulator):
    emu = emulator("--garble", "1", "--fault-seed", "3")
    with RhinoLink(emu.port, LinkSettings(timeout=0.1, retries=1)) as link:
        with pytest.raises(
            RhinoLinkError, match=r"invalid reply: .*received 0x[0-9a-f]{2}"
        ) as info:
            link.query(b"J\r", lambda b: decode_switches("J", b))
    garbled = [e["fault"] for e in emu.log() if "fault" in e]
    assert len(garbled) == 2
    assert info.value.got == garbled[-1].removeprefix("garbled to ")


def test_a_lossy_link_recovers_within_its_retries(emulator):
    emu = emulator("--drop", "0.3", "--fault-seed", "5")
    with RhinoLink(emu.port, LinkSettings(timeout=0.05, retries=8)) as link:
        values = [link.query(b"C?\r", decode_outstanding) for _ in range(30)]
    assert values == [0] * 30
    dropped = [e for e in emu.log() if e.get("fault") == "dropped"]
    assert len(dropped) > 0


def test_echo_setting_reads_the_echo_back(emulator):
    emu = emulator("--echo")
    with RhinoLink(emu.port, LinkSettings(timeout=0.3, echo=True)) as link:
        link.send(b"B+3\r")
        assert link.query(b"B?\r", decode_outstanding) in (0, 1, 2, 3)
    emu_plain = emulator()
    with RhinoLink(emu_plain.port, LinkSettings(timeout=0.1, echo=True)) as link:
        with pytest.raises(RhinoLinkError, match="echo of the command does not match"):
            link.send(b"B+3\r")


def test_ports_that_cannot_open_name_themselves(tmp_path):
    missing = str(tmp_path / "ttyUSB9")
    with pytest.raises(RhinoLinkError, match=f"{missing}: cannot open the port"):
        RhinoLink(missing).open()
    with socket.socket() as s:  # a free TCP port nobody listens on
        s.bind(("127.0.0.1", 0))
        free = s.getsockname()[1]
    url = f"socket://127.0.0.1:{free}"
    with pytest.raises(RhinoLinkError, match="cannot open the port"):
        RhinoLink(url).open()
    with pytest.raises(RhinoLinkError, match="not open"):
        RhinoLink(url).send(b"Q\r")


def test_a_socket_url_talks_to_a_tcp_controller():
    # A serial-to-network adapter seen from the host: socket:// carries the same bytes.
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(1)
    url = f"socket://127.0.0.1:{server.getsockname()[1]}"
    received = []

    def controller():
        peer, _ = server.accept()
        with peer:
            data = b""
            while b"F?\r" not in data:
                chunk = peer.recv(64)
                if not chunk:
                    return
                data += chunk
            received.append(data)
            peer.sendall(b"#")  # 3 steps outstanding: 3 + 32

    thread = threading.Thread(target=controller, daemon=True)
    thread.start()
    with RhinoLink(url, LinkSettings(timeout=2.0)) as link:
        link.send(b"F+1\r")
        assert link.query(b"F?\r", decode_outstanding) == 3
    thread.join(5.0)
    server.close()
    assert received == [b"F+1\rF?\r"]


def test_link_settings_are_validated():
    with pytest.raises(RhinoError, match="data bits"):
        LinkSettings(bytesize=9)
    with pytest.raises(RhinoError, match="parity"):
        LinkSettings(parity="X")
    with pytest.raises(RhinoError, match="timeouts must be positive"):
        LinkSettings(timeout=0)
    assert LinkSettings() == LinkSettings(9600, 7, "E", 2)


def _exclusive_mark(port: str) -> int:
    """The pty's TIOCEXCL mark, read through a fresh descriptor (an unprivileged open of a
    marked terminal fails with EBUSY, which is a mark too)."""
    try:
        fd = os.open(port, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError:
        return 1
    try:
        return struct.unpack("i", fcntl.ioctl(fd, TIOCGEXCL, b"\0" * 4))[0]
    finally:
        os.close(fd)


def _hold_port(port: str) -> subprocess.Popen:
    """Another process holding the port (prints a line once it has)."""
    code = (
        "import sys, time; from kinframe_hardware.link import RhinoLink; "
        f"link = RhinoLink({port!r}).open(); print('held', flush=True); time.sleep(60)"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_the_port_is_marked_exclusive_while_open_and_unmarked_after(emulator, fast_link):
    emu = emulator()
    with RhinoLink(emu.port, fast_link) as link:
        mark = struct.unpack("i", fcntl.ioctl(link._serial.fileno(), TIOCGEXCL, b"\0" * 4))[0]
        assert mark == 1
    assert _exclusive_mark(emu.port) == 0  # the next session may open it


def test_another_process_holding_the_port_is_named(emulator, fast_link):
    emu = emulator()
    holder = _hold_port(emu.port)
    try:
        with pytest.raises(PortInUseError) as info:
            RhinoLink(emu.port, fast_link).open()
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()
    assert info.value.pid == holder.pid
    # Its record: the program (python -c), and when it took the port.
    assert str(info.value).startswith(
        f"port {emu.port} is in use by pid {holder.pid} (python, since "
    )
    assert str(info.value).endswith("); stop it first")
    assert emu.commands() == []  # the refused link sent nothing


def test_a_holder_killed_outright_leaves_no_lasting_lock(emulator, fast_link):
    # SIGKILL: no TIOCNXCL, no record removed. The flock dies with the process; the emulator
    # (which keeps the pty open, so the kernel never clears the mark) clears the stale mark;
    # the dead holder's record is ignored.
    emu = emulator()
    holder = _hold_port(emu.port)
    holder.send_signal(signal.SIGKILL)
    holder.wait()
    holder.stdout.close()
    deadline = time.monotonic() + 10
    while _exclusive_mark(emu.port):
        assert time.monotonic() < deadline, "the stale exclusive mark was never cleared"
        time.sleep(0.05)
    assert any(e.get("event") == "stale_exclusive_cleared" for e in emu.log())
    with RhinoLink(emu.port, fast_link) as link:
        assert link.query(b"F?\r", decode_outstanding) == 0
