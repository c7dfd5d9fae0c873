"""The emulator process: a pseudo-terminal that speaks the Mark III protocol.

:func:`serve` opens a pty (raw mode: no echo, no CR/LF translation), writes the slave's path
(the "serial port" a driver opens) as the first line of its output, optionally symlinks it, and
answers commands with :class:`~hardware.emulator.model.ControllerModel` until it is told to stop
(SIGTERM / SIGINT) or a fault closes the link.

Every received command goes to the log (JSON lines, ``--log``); the true motor state is written
to the state file (JSON, ``--state``) whenever a command arrived or a motor moved.

The emulator keeps the pty's slave open (so that the master never reads EIO between sessions).
A driver marks the port exclusive (``TIOCEXCL``) while it holds it and clears the mark when it
closes; one killed with SIGKILL cannot, and since the emulator's own descriptor means the
kernel never sees a last close, the mark would shut unprivileged sessions out for good. So
while the link is quiet the emulator checks: a mark with no process holding the port's
``flock`` is stale, and is cleared.
"""

from __future__ import annotations

import fcntl
import json
import os
import select
import signal
import struct
import sys
import termios
import time
import tty
from pathlib import Path
from typing import IO, Any

from hardware.emulator.model import ControllerModel, EmulatorSettings, FaultSettings
from hardware.exceptions import EmulatorError

__all__ = ["serve"]


class _Log:
    """JSON-lines log of the emulator, flushed per line (or nothing without a path)."""

    def __init__(self, path: str | None, start: float) -> None:
        self._file: IO[str] | None = open(path, "a", encoding="utf-8") if path else None
        self._start = start

    def write(self, now: float, entry: dict[str, Any]) -> None:
        if self._file is None:
            return
        self._file.write(json.dumps({"t": round(now - self._start, 6), **entry}) + "\n")
        self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()


def _write_state(path: str | None, model: ControllerModel, extra: dict[str, Any]) -> None:
    if not path:
        return
    tmp = f"{path}.tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump({**model.snapshot(), **extra}, f)
    os.replace(tmp, path)  # readers never see half a file


#: Linux TIOCGEXCL (read the exclusive flag); not in Python's termios module.
_TIOCGEXCL = 0x80045440


def _let_host_read(slave: int, timeout: float = 1.0) -> None:
    """Wait (up to ``timeout`` [s]) until the host has read every reply already written.

    Closing a pty's master discards what its slave side has not read yet: a link closed right
    after a reply (``--close-after N``) would otherwise lose that reply on a busy machine.
    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            pending = struct.unpack("i", fcntl.ioctl(slave, termios.FIONREAD, b"\0" * 4))[0]
        except OSError:
            return
        if pending == 0:
            return
        time.sleep(0.002)


def _clear_stale_exclusive(slave: int) -> bool:
    """Clear the slave's TIOCEXCL mark if no process holds its flock. True if cleared."""
    try:
        marked = struct.unpack("i", fcntl.ioctl(slave, _TIOCGEXCL, b"\0" * 4))[0]
    except OSError:
        return False  # no TIOCGEXCL (not Linux): nothing to check
    if not marked:
        return False
    try:
        fcntl.flock(slave, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False  # a live session holds the port: its mark stands
    try:
        fcntl.ioctl(slave, termios.TIOCNXCL)
    finally:
        fcntl.flock(slave, fcntl.LOCK_UN)
    return True


def serve(
    settings: EmulatorSettings | None = None,
    faults: FaultSettings | None = None,
    *,
    link: str | None = None,
    log: str | None = None,
    state: str | None = None,
    announce: IO[str] | None = None,
    parent: int | None = None,
) -> int:
    """Run the emulator until SIGTERM/SIGINT or an injected link failure. Returns 0.

    Args:
        settings: controller behaviour and the arm's truth.
        faults: faults to inject.
        link: also make this path a symlink to the pty.
        log: JSON-lines log of every received command.
        state: JSON file with the true motor state.
        announce: where the pty path is printed (stdout by default).
        parent: exit when this process is no longer the parent (no orphaned emulators).

    Raises:
        EmulatorError: ``link`` exists and is not a symlink.
    """
    settings = settings or EmulatorSettings()
    faults = faults or FaultSettings()
    announce = announce or sys.stdout
    start = time.monotonic()
    model = ControllerModel(settings, faults, now=start)
    master, slave = os.openpty()
    # Raw: the line discipline must neither echo nor turn CR into LF (the controller sees CR).
    tty.setraw(slave)
    tty.setraw(master)
    path = os.ttyname(slave)
    if link:
        link_path = Path(link)
        if link_path.is_symlink():
            link_path.unlink()
        elif link_path.exists():
            os.close(master)
            os.close(slave)
            raise EmulatorError(f"--link {link}: the path exists and is not a symlink")
        os.symlink(path, link_path)
    stopping = {"flag": False}

    def _stop(signum: int, frame: object) -> None:
        stopping["flag"] = True

    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)
    logger = _Log(log, start)
    logger.write(
        start,
        {
            "event": "start",
            "pty": path,
            "rate": settings.rate,
            "seed": settings.seed,
            "echo": settings.echo,
            "outstanding": settings.protocol.outstanding,
            "faults": {
                "drop": faults.drop,
                "garble": faults.garble,
                "garble_at": {f"{k}:{n}": f"0x{b:02x}" for (k, n), b in faults.garble_at.items()},
                "stall": faults.stall,
                "dead_switch": faults.dead_switch,
                "close_after_commands": faults.close_after_commands,
                "close_after_seconds": faults.close_after_seconds,
                "foreign_reset_after": faults.foreign_reset_after,
            },
        },
    )
    _write_state(state, model, {"pty": path, "link": "open"})
    announce.write(path + "\n")
    announce.flush()
    buffer = b""
    reason = "stopped"
    last_signature = model.signature()
    quiet_since = start
    try:
        while not stopping["flag"]:
            timeout = 0.005 if model.moving else 0.05
            try:
                ready, _, _ = select.select([master], [], [], timeout)
            except InterruptedError:
                continue
            now = time.monotonic()
            model.advance(now)
            handled = False
            if ready:
                try:
                    data = os.read(master, 4096)
                except OSError:
                    data = b""
                buffer += data
                while b"\r" in buffer:
                    line, buffer = buffer.split(b"\r", 1)
                    reply, entry = model.handle(line.replace(b"\n", b""), time.monotonic())
                    # Log first: once the host has the reply, the log already shows the command.
                    logger.write(now, entry)
                    if reply:
                        os.write(master, reply)
                    handled = True
                    if model.commands == faults.foreign_reset_after:
                        reply, entry = model.foreign_reset(time.monotonic())
                        logger.write(now, entry)
                        os.write(master, reply)
                    limit = faults.close_after_commands
                    if limit is not None and model.commands >= limit:
                        reason = f"fault: link closed after {limit} commands"
                        stopping["flag"] = True
                        break
            if parent is not None and os.getppid() != parent:
                reason = "the parent process exited"
                stopping["flag"] = True
            limit_s = faults.close_after_seconds
            if limit_s is not None and now - start >= limit_s:
                reason = f"fault: link closed after {limit_s:g} s"
                stopping["flag"] = True
            if ready:
                quiet_since = now
            elif now - quiet_since > 0.5:
                quiet_since = now
                if _clear_stale_exclusive(slave):
                    logger.write(now, {"event": "stale_exclusive_cleared"})
            signature = model.signature()
            if handled or signature != last_signature:
                _write_state(state, model, {"pty": path, "link": "open"})
                last_signature = signature
    finally:
        _let_host_read(slave)
        now = time.monotonic()
        model.advance(now)
        os.close(master)
        os.close(slave)
        logger.write(now, {"event": "link_closed", "reason": reason})
        _write_state(state, model, {"pty": path, "link": "closed", "reason": reason})
        logger.close()
        if link and Path(link).is_symlink():
            Path(link).unlink()
    return 0
