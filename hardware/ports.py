"""Who holds a local serial port, and holding one exclusively.

A local port is opened exclusively: an ``flock`` (pyserial's ``exclusive=True``) that every
kinframe session takes, and ``TIOCEXCL``, which makes the kernel refuse any other open of the
device to unprivileged programs (:class:`PortHold`). A second session on the same controller
would reset it (``Q``) under the first; it is refused instead, naming the holder
(:func:`find_holder`), found from a small record (pid, command, start time) that each session
leaves in the runtime folder, or on Linux from ``/proc/locks``.
"""

from __future__ import annotations

import errno
import json
import os
import stat
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

__all__ = ["IN_USE", "TIOCGEXCL", "PortHold", "find_holder", "is_pseudo_terminal"]

#: Linux ``TIOCGEXCL``: reads a terminal's exclusive flag (Python's termios module lacks it).
TIOCGEXCL = 0x80045440
#: errno values meaning "someone else holds the port": the flock is taken (EWOULDBLOCK), or
#: the device was opened with TIOCEXCL (EBUSY).
IN_USE = {errno.EWOULDBLOCK, errno.EAGAIN, errno.EBUSY}


def _device_number(port: str) -> int | None:
    """The device number of a local character device (symlinks followed), else None."""
    try:
        st = os.stat(port)
    except (OSError, ValueError):
        return None
    return st.st_rdev if stat.S_ISCHR(st.st_mode) else None


def _record_path(device: int) -> Path:
    """Where the holder of a device leaves its record: the user's runtime folder."""
    base = os.environ.get("XDG_RUNTIME_DIR")
    if base and os.path.isdir(base) and os.access(base, os.W_OK):
        folder = Path(base) / "kinframe"
    else:
        uid = os.getuid() if hasattr(os, "getuid") else "user"
        folder = Path(tempfile.gettempdir()) / f"kinframe-{uid}"
    return folder / f"port-{os.major(device)}-{os.minor(device)}.json"


def _describe_command(argv: list[str]) -> str:
    """``kinframe rhino session`` from ``[".../kinframe", "rhino", "session", "--port", ...]``:
    the program and its sub-commands, up to the first option."""
    if not argv:
        return "python"
    program = Path(argv[0])
    if program.name in ("-c", "-", ""):
        return "python"
    words = [program.parent.name if program.name == "__main__.py" else program.name]
    for word in argv[1:]:
        if word.startswith("-") or len(words) == 3:
            break
        words.append(Path(word).name if os.sep in word else word)
    return " ".join(w for w in words if w) or "python"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # another user's process
    except OSError:
        return False
    return True


def _process_start(pid: int) -> str | None:
    """When a process started (Linux /proc), as local time, or None."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        boot = next(
            float(line.split()[1])
            for line in Path("/proc/stat").read_text().splitlines()
            if line.startswith("btime ")
        )
        start = boot + int(fields[19]) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, StopIteration):
        return None
    return time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(start))


def _flock_holder(port: str) -> int | None:
    """The pid holding an flock on the device (Linux ``/proc/locks``), or None."""
    try:
        st = os.stat(port)
        lines = Path("/proc/locks").read_text().splitlines()
    except (OSError, ValueError):
        return None
    where = f"{os.major(st.st_dev):02x}:{os.minor(st.st_dev):02x}:{st.st_ino}"
    for line in lines:
        fields = line.split()
        # "1: FLOCK ADVISORY WRITE 1234 00:19:5 0 EOF"; waiters carry a "->" and hold nothing.
        if len(fields) >= 6 and fields[1] == "FLOCK" and fields[5] == where:
            try:
                pid = int(fields[4])
            except ValueError:
                continue
            if pid > 0:
                return pid
    return None


def find_holder(port: str) -> tuple[int | None, str]:
    """Who holds a local port: ``(pid, "command, since time")``, ``(None, "")`` if unknown.

    The record a kinframe session leaves (pid, command, when it took the port) is believed
    while its process lives; otherwise the flock's holder from ``/proc/locks`` (Linux), with its
    command line and start time.
    """
    device = _device_number(port)
    if device is None:
        return None, ""
    try:
        record = json.loads(_record_path(device).read_text(encoding="utf-8"))
        recorded = int(record["pid"])
        if _alive(recorded):
            return recorded, f"{record['command']}, since {record['since']}"
    except (OSError, ValueError, KeyError, TypeError):
        pass
    pid = _flock_holder(port)
    if pid is None:
        return None, ""
    try:
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace").split("\0")
    except OSError:
        argv = []
    # "python /path/kinframe rhino …": describe the script, not the interpreter.
    if len(argv) > 1 and Path(argv[0]).name.startswith("python") and not argv[1].startswith("-"):
        argv = argv[1:]
    started = _process_start(pid)
    what = _describe_command([a for a in argv if a])
    return pid, what + (f", since {started}" if started else "")


def is_pseudo_terminal(port: str) -> bool:
    """True for a Unix98 pty slave (Linux majors 136–143), e.g. the emulator's /dev/pts/N."""
    try:
        st = os.stat(port)
    except (OSError, ValueError):
        return False
    return stat.S_ISCHR(st.st_mode) and 136 <= os.major(st.st_rdev) <= 143


class PortHold:
    """The exclusive hold a session keeps on a local device while its link is open.

    Args:
        port: the pyserial URL; a port that is not a local character device is not held.
    """

    def __init__(self, port: str) -> None:
        self.port = port
        self._exclusive = False
        self._record: Path | None = None

    def take(self, serial: Any) -> None:
        """Make the device of the open ``serial`` exclusive (TIOCEXCL) and leave the holder's
        record."""
        device = _device_number(self.port)
        if device is None:
            return
        try:
            import fcntl
            import termios

            fcntl.ioctl(serial.fileno(), termios.TIOCEXCL)
            self._exclusive = True
        except (ImportError, AttributeError, OSError, ValueError):
            pass  # not a terminal, or no TIOCEXCL here: the flock still keeps sessions apart
        path = _record_path(device)
        record = {
            "pid": os.getpid(),
            "command": _describe_command(sys.argv),
            "since": time.strftime("%Y-%m-%d %H:%M:%S"),
            "port": self.port,
        }
        try:
            path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
            tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
            tmp.write_text(json.dumps(record), encoding="utf-8")
            os.replace(tmp, path)
            self._record = path
        except OSError:
            self._record = None  # the record only names the holder; the lock is what counts

    def release(self, serial: Any) -> None:
        """Undo :meth:`take`. The exclusive flag is cleared by hand: on a pty the emulator
        keeps the device open, so no last close clears it for the next session."""
        if self._exclusive:
            try:
                import fcntl
                import termios

                fcntl.ioctl(serial.fileno(), termios.TIOCNXCL)
            except (OSError, ValueError, AttributeError):
                pass
            self._exclusive = False
        if self._record is not None:
            try:
                if json.loads(self._record.read_text(encoding="utf-8")).get("pid") == os.getpid():
                    self._record.unlink()
            except (OSError, ValueError):
                pass
            self._record = None
