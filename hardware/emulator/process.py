"""Start and stop the emulator as a separate process (for ``--emulate`` and the tests)."""

from __future__ import annotations

import json
import os
import select
import subprocess
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from kinframe._launch import python_module_command

from ..exceptions import EmulatorError

__all__ = ["EmulatorProcess"]


class EmulatorProcess:
    """``python -m kinframe_hardware.emulator`` in a child process, on a fresh pseudo-terminal.

    Use as a context manager; :attr:`port` is the pty path to open. The log and state files go
    to ``workdir`` (a temporary folder by default, removed on :meth:`stop`).

    Args:
        args: extra emulator options (``["--rate", "20000", "--stall", "E"]``).
        workdir: folder for ``emulator.log`` and ``emulator_state.json``.
        startup_timeout: how long to wait for the pty path [s].
    """

    def __init__(
        self,
        args: Sequence[str] = (),
        workdir: str | os.PathLike | None = None,
        startup_timeout: float = 20.0,
    ) -> None:
        self.args = [str(a) for a in args]
        self._tmp = None
        if workdir is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="rhino-emulator-")
            workdir = self._tmp.name
        self.workdir = Path(workdir)
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.log_path = self.workdir / "emulator.log"
        self.state_path = self.workdir / "emulator_state.json"
        self.startup_timeout = startup_timeout
        self.port = ""
        self._proc: subprocess.Popen | None = None

    def start(self) -> EmulatorProcess:
        """Launch the emulator and wait for its pty path."""
        # Not `python -m`: the current folder (a source checkout, say) must not shadow the
        # installed kinframe_hardware and kinframe packages.
        command = python_module_command(
            "kinframe_hardware.emulator",
            "--log",
            str(self.log_path),
            "--state",
            str(self.state_path),
            "--parent",
            str(os.getpid()),
            *self.args,
        )
        self._proc = proc = subprocess.Popen(
            command,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            stdin=subprocess.DEVNULL,
            # A session of its own, like a real controller: a terminal's Ctrl-C or hangup goes
            # to the kinframe session, which stops the motors (Q), not to the emulator. It still
            # exits with its parent (--parent).
            start_new_session=True,
        )
        stdout, stderr = proc.stdout, proc.stderr
        assert stdout is not None and stderr is not None  # both are PIPE
        deadline = time.monotonic() + self.startup_timeout
        line = b""
        while not line.endswith(b"\n"):
            left = deadline - time.monotonic()
            ready, _, _ = select.select([stdout], [], [], max(0.0, left))
            if not ready:
                self.stop()
                raise EmulatorError(
                    f"the emulator printed no pty path within {self.startup_timeout:g} s"
                )
            chunk = os.read(stdout.fileno(), 1)
            if not chunk:
                err = stderr.read().decode(errors="replace").strip().splitlines()
                self.stop()
                raise EmulatorError(
                    "the emulator exited at start: " + (err[-1] if err else "no message")
                )
            line += chunk
        self.port = line.decode().strip()
        return self

    @property
    def pid(self) -> int | None:
        return self._proc.pid if self._proc else None

    @property
    def running(self) -> bool:
        return self._proc is not None and self._proc.poll() is None

    def wait(self, timeout: float) -> int | None:
        """Wait for the emulator to exit by itself (a closed-link fault); its exit code."""
        if self._proc is None:
            return None
        try:
            return self._proc.wait(timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self, timeout: float = 5.0) -> None:
        """Terminate the emulator (SIGTERM, then SIGKILL) and remove the temporary folder."""
        proc, self._proc = self._proc, None
        if proc is not None:
            if proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait(timeout)
            for stream in (proc.stdout, proc.stderr):
                if stream is not None:
                    stream.close()
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def __enter__(self) -> EmulatorProcess:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- what the emulator recorded ---------------------------------------------------------------
    def state(self) -> dict[str, Any]:
        """The emulator's true state (the last snapshot it wrote)."""
        try:
            return json.loads(self.state_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise EmulatorError(
                f"cannot read the emulator state {self.state_path}: {exc}"
            ) from None

    def log(self) -> list[dict[str, Any]]:
        """Every log entry so far."""
        try:
            text = self.log_path.read_text(encoding="utf-8")
        except OSError as exc:
            raise EmulatorError(f"cannot read the emulator log {self.log_path}: {exc}") from None
        return [json.loads(line) for line in text.splitlines() if line.strip()]

    def commands(self) -> list[str]:
        """Every command line received (not empty lines), in order."""
        return [e["raw"] for e in self.log() if e.get("event") == "command"]
