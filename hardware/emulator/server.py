"""The emulator process: a pseudo-terminal that speaks the Mark III protocol.

:func:`serve` opens a pty (raw mode: no echo, no CR/LF translation), writes the slave's path
(the "serial port" a driver opens) as the first line of its output, optionally symlinks it, and
answers commands with :class:`~kinframe_hardware.emulator.model.ControllerModel` until it is
told to stop (SIGTERM / SIGINT) or a fault closes the link.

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
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from ..exceptions import EmulatorError
from .model import ControllerModel, EmulatorSettings, FaultSettings

__all__ = ["ServeOptions", "serve"]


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


@dataclass(frozen=True)
class ServeOptions:
    """Where the emulator announces its pty and records what it does, and when it ends itself.

    Attributes:
        link: also make this path a symlink to the pty.
        log: JSON-lines log of every received command.
        state: JSON file with the true motor state.
        announce: where the pty path is printed (standard output when ``None``).
        parent: exit when this process is no longer the parent (no orphaned emulators).
    """

    link: str | None = None
    log: str | None = None
    state: str | None = None
    announce: IO[str] | None = None
    parent: int | None = None


def serve(
    settings: EmulatorSettings | None = None,
    faults: FaultSettings | None = None,
    options: ServeOptions | None = None,
) -> int:
    """Run the emulator until SIGTERM/SIGINT or an injected link failure. Returns 0.

    Args:
        settings: controller behaviour and the arm's truth.
        faults: faults to inject.
        options: the pty's symlink, the log and state files, the parent process.

    Raises:
        EmulatorError: ``options.link`` exists and is not a symlink.
    """
    settings = settings or EmulatorSettings()
    faults = faults or FaultSettings()
    options = options or ServeOptions()
    start = time.monotonic()
    master, slave = os.openpty()
    # Raw: the line discipline must neither echo nor turn CR into LF (the controller sees CR).
    tty.setraw(slave)
    tty.setraw(master)
    path = os.ttyname(slave)
    if options.link:
        link_path = Path(options.link)
        if link_path.is_symlink():
            link_path.unlink()
        elif link_path.exists():
            os.close(master)
            os.close(slave)
            raise EmulatorError(f"--link {options.link}: the path exists and is not a symlink")
        os.symlink(path, link_path)
    server = _Server(ControllerModel(settings, faults, now=start), options, master, slave, start)
    signal.signal(signal.SIGTERM, server.stop)
    signal.signal(signal.SIGINT, server.stop)
    server.log.write(start, _start_entry(path, settings, faults))
    server.write_state("open")
    announce = options.announce or sys.stdout
    announce.write(path + "\n")
    announce.flush()
    try:
        server.run()
    finally:
        server.close()
        if options.link and Path(options.link).is_symlink():
            Path(options.link).unlink()
    return 0


def _start_entry(path: str, settings: EmulatorSettings, faults: FaultSettings) -> dict[str, Any]:
    """The log's first entry: the pty and every setting and fault of this run."""
    return {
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
    }


class _Server:
    """The pty loop: reads command lines, answers them with the model, logs and records state.

    Args:
        model: the emulated controller.
        options: the log and state files and the parent process.
        master, slave: the pty's descriptors (closed by :meth:`close`).
        start: when the emulator started [s, monotonic].
    """

    def __init__(
        self, model: ControllerModel, options: ServeOptions, master: int, slave: int, start: float
    ) -> None:
        self.model = model
        self.faults = model.faults
        self.options = options
        self.master = master
        self.slave = slave
        self.start = start
        self.path = os.ttyname(slave)
        self.log = _Log(options.log, start)
        self.stopping = False
        self.reason = "stopped"
        self._buffer = b""
        self._signature = model.signature()
        self._quiet_since = start

    def stop(self, signum: int, frame: object) -> None:
        """The SIGTERM/SIGINT handler: end the loop."""
        self.stopping = True

    def _end(self, reason: str) -> None:
        self.reason = reason
        self.stopping = True

    def write_state(self, link: str, **extra: Any) -> None:
        _write_state(self.options.state, self.model, {"pty": self.path, "link": link, **extra})

    def run(self) -> None:
        model = self.model
        while not self.stopping:
            timeout = 0.005 if model.moving else 0.05
            try:
                ready, _, _ = select.select([self.master], [], [], timeout)
            except InterruptedError:
                continue
            now = time.monotonic()
            model.advance(now)
            handled = self._receive(now) if ready else False
            self._check_ends(now)
            self._housekeep(bool(ready), now)
            signature = model.signature()
            if handled or signature != self._signature:
                self.write_state("open")
                self._signature = signature

    def _receive(self, now: float) -> bool:
        """Answer every complete line that arrived; True when there was one."""
        try:
            data = os.read(self.master, 4096)
        except OSError:
            data = b""
        self._buffer += data
        handled = False
        while b"\r" in self._buffer:
            line, self._buffer = self._buffer.split(b"\r", 1)
            self._answer(line.replace(b"\n", b""), now)
            handled = True
            limit = self.faults.close_after_commands
            if limit is not None and self.model.commands >= limit:
                self._end(f"fault: link closed after {limit} commands")
                break
        return handled

    def _answer(self, line: bytes, now: float) -> None:
        reply, entry = self.model.handle(line, time.monotonic())
        # Log first: once the host has the reply, the log already shows the command.
        self.log.write(now, entry)
        if reply:
            os.write(self.master, reply)
        if self.model.commands == self.faults.foreign_reset_after:
            reply, entry = self.model.foreign_reset(time.monotonic())
            self.log.write(now, entry)
            os.write(self.master, reply)

    def _check_ends(self, now: float) -> None:
        """End the loop when the parent is gone or the link's time is up (a fault)."""
        parent = self.options.parent
        if parent is not None and os.getppid() != parent:
            self._end("the parent process exited")
        limit = self.faults.close_after_seconds
        if limit is not None and now - self.start >= limit:
            self._end(f"fault: link closed after {limit:g} s")

    def _housekeep(self, ready: bool, now: float) -> None:
        """While the link is quiet, clear an exclusive mark no live session holds."""
        if ready:
            self._quiet_since = now
        elif now - self._quiet_since > 0.5:
            self._quiet_since = now
            if _clear_stale_exclusive(self.slave):
                self.log.write(now, {"event": "stale_exclusive_cleared"})

    def close(self) -> None:
        """Let the host read the last replies, close the pty, and record why the link closed."""
        _let_host_read(self.slave)
        now = time.monotonic()
        self.model.advance(now)
        os.close(self.master)
        os.close(self.slave)
        self.log.write(now, {"event": "link_closed", "reason": self.reason})
        self.write_state("closed", reason=self.reason)
        self.log.close()
