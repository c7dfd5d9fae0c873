"""The RS-232 link to a Mark III controller, over pyserial.

Any pyserial URL works: a device (``/dev/ttyUSB0``, ``COM3``), a pseudo-terminal path (the
emulator), ``socket://host:port`` or ``rfc2217://host:port`` (a serial-to-network adapter).
Every read has a timeout; a missing or invalid reply is retried a bounded number of times and
then raises :class:`~kinframe_hardware.exceptions.RhinoLinkError` naming the port, the command
and what came back. pyserial's own exceptions never escape.

A local port is opened exclusively (:mod:`kinframe_hardware.ports`): a second session on the
same controller would reset it (``Q``) under the first; it is refused instead with
:class:`~kinframe_hardware.exceptions.PortInUseError` naming the holder.

Bytes nobody asked for (waiting before a query when no earlier reply was late) mean that
something else spoke to the controller or the controller reset: the link lists them in
:attr:`RhinoLink.disturbances`, and the controller then stops vouching for its positions.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

from .exceptions import PortInUseError, ReplyError, RhinoLinkError
from .journal import Journal
from .ports import IN_USE, TIOCGEXCL, PortHold, find_holder, is_pseudo_terminal
from .protocol import CR, RESET, printable

__all__ = ["TIOCGEXCL", "LinkSettings", "RhinoLink", "find_holder"]

T = TypeVar("T")

_PARITIES = ("N", "E", "O", "M", "S")


@dataclass(frozen=True)
class LinkSettings:
    """Serial settings of the link (PROTOCOL.md defaults: 9600 baud, 7 data bits, even parity,
    2 stop bits).

    Attributes:
        baudrate: bits per second (one unsourced page says 4800, hence a setting).
        bytesize: data bits (5–8).
        parity: ``"N"``, ``"E"``, ``"O"``, ``"M"`` or ``"S"``.
        stopbits: 1, 1.5 or 2.
        timeout: how long to wait for one reply byte [s].
        write_timeout: how long one write may block [s].
        retries: how many times a query is re-sent after a missing or invalid reply.
        echo: the controller echoes every command before replying (PROTOCOL.md, medium
            confidence: it does not); when True the echo is read back and checked.
        resync: before a retry, send a lone CR so that a half-received command is ended (the
            controller ignores an empty line).
        reset_settle: how long to wait after ``Q`` before discarding what came back [s].
    """

    baudrate: int = 9600
    bytesize: int = 7
    parity: str = "E"
    stopbits: float = 2
    timeout: float = 0.5
    write_timeout: float = 1.0
    retries: int = 3
    echo: bool = False
    resync: bool = True
    reset_settle: float = 0.1

    def __post_init__(self) -> None:
        from .exceptions import RhinoError

        if self.baudrate <= 0:
            raise RhinoError(f"baud rate must be positive, got {self.baudrate}")
        if self.bytesize not in (5, 6, 7, 8):
            raise RhinoError(f"data bits must be 5, 6, 7 or 8, got {self.bytesize}")
        if self.parity not in _PARITIES:
            raise RhinoError(f"parity must be one of {', '.join(_PARITIES)}, got {self.parity!r}")
        if self.stopbits not in (1, 1.5, 2):
            raise RhinoError(f"stop bits must be 1, 1.5 or 2, got {self.stopbits}")
        if not self.timeout > 0 or not self.write_timeout > 0:
            raise RhinoError("read and write timeouts must be positive [s]: a read never blocks")
        if self.retries < 0:
            raise RhinoError(f"retries must be 0 or more, got {self.retries}")
        if self.reset_settle < 0:
            raise RhinoError(f"reset settle time must be ≥ 0 s, got {self.reset_settle}")


def _port_errors(serial) -> tuple[type[BaseException], ...]:
    """What a port operation can raise: pyserial's errors, OS errors, and (POSIX) termios
    errors, which escape pyserial's flushes and configuration on a dead or odd device."""
    errors: tuple[type[BaseException], ...] = (serial.SerialException, OSError)
    try:
        import termios
    except ImportError:  # pragma: no cover - Windows
        return errors
    return (*errors, termios.error)


def _open_errors(serial) -> tuple[type[BaseException], ...]:
    """What opening a port can raise (a bad setting is a ValueError)."""
    return (*_port_errors(serial), ValueError)


class RhinoLink:
    """One serial connection to a Mark III controller.

    Args:
        port: a pyserial URL (device path, pty path, ``socket://``, ``rfc2217://``, ...).
        settings: serial settings, timeouts and retries.
        journal: where every command and reply is recorded (none by default).
    """

    def __init__(
        self,
        port: str,
        settings: LinkSettings | None = None,
        journal: Journal | None = None,
    ) -> None:
        self.port = str(port)
        self.settings = settings or LinkSettings()
        self.journal = journal or Journal(None)
        self._serial: Any = None  # a serial.Serial while open (pyserial: the optional extra)
        #: Why the controller may have been disturbed (unexpected bytes), oldest first.
        self.disturbances: list[str] = []
        # Late or reset bytes are expected after a timeout or our own Q, until a clean reply.
        self._expect_stray = True
        self._hold = PortHold(self.port)

    # -- lifetime -------------------------------------------------------------------------------
    def open(self) -> RhinoLink:
        """Open the port. Raises :class:`RhinoLinkError` when it cannot be opened."""
        try:
            import serial
        except ImportError:  # pragma: no cover - pyserial is the hardware extra
            from kinframe.exceptions import MissingExtraError

            raise MissingExtraError("pyserial", "hardware") from None
        s = self.settings
        framing = {"bytesize": s.bytesize, "parity": s.parity, "stopbits": s.stopbits}
        try:
            self._serial = self._open(serial, framing)
        except _open_errors(serial) as exc:
            if getattr(exc, "errno", None) in IN_USE:
                raise self._in_use() from None
            if not is_pseudo_terminal(self.port):
                raise self._cannot_open(exc) from None
            # A pseudo-terminal (the emulator) has no line framing; some kernels refuse 7E2
            # on it once the other settings are in place. 8N1 carries the same ASCII bytes.
            try:
                self._serial = self._open(serial, {"bytesize": 8, "parity": "N", "stopbits": 1})
            except _open_errors(serial) as again:
                if getattr(again, "errno", None) in IN_USE:
                    raise self._in_use() from None
                raise self._cannot_open(again) from None
            self.journal.record("event", what="pty framing", framing="8N1", problem=str(exc))
        self._hold.take(self._serial)
        return self

    def _open(self, serial, framing: dict):
        # exclusive=True: pyserial takes an flock on a local device (other URLs ignore it).
        return serial.serial_for_url(
            self.port,
            baudrate=self.settings.baudrate,
            timeout=self.settings.timeout,
            write_timeout=self.settings.write_timeout,
            exclusive=True,
            **framing,
        )

    def _in_use(self) -> PortInUseError:
        pid, holder = find_holder(self.port)
        return PortInUseError(self.port, pid, holder)

    def _cannot_open(self, exc: BaseException) -> RhinoLinkError:
        return RhinoLinkError(
            self.port,
            f"cannot open the port ({exc}); check the device path or URL, the cable, "
            f"and that no other program holds the port",
        )

    def close(self) -> None:
        """Close the port (idempotent; errors while closing are ignored: the port is gone)."""
        if self._serial is not None:
            self._hold.release(self._serial)
            try:
                self._serial.close()
            except Exception:
                pass
            self._serial = None

    @property
    def is_open(self) -> bool:
        return self._serial is not None

    def __enter__(self) -> RhinoLink:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- traffic --------------------------------------------------------------------------------
    def send(self, command: bytes) -> None:
        """Write one command that has no reply (a move). Raises :class:`RhinoLinkError`."""
        self._write(command)
        if self.settings.echo:
            self._check_echo(command)

    def query(self, command: bytes, decode: Callable[[int], T]) -> T:
        """Write a command, read its one-byte reply and decode it, retrying bad replies.

        Args:
            command: the command with its CR.
            decode: turns the reply byte into a value; raises
                :class:`~kinframe_hardware.exceptions.ReplyError` for a byte that cannot be a reply.

        Raises:
            RhinoLinkError: no valid reply after ``1 + retries`` attempts (the message names
                the port, the command and the last thing received, in hex).
        """
        text = printable(command)
        attempts = 1 + self.settings.retries
        got, problem = "nothing", "no reply"
        timed_out = False
        for attempt in range(attempts):
            if attempt and self.settings.resync:
                self._write(CR, record=False)
            # A late reply to an earlier, timed-out query must not be read as this one's.
            stray = self._drain()
            if stray:
                self._stray(stray, text, expected=self._expect_stray or timed_out)
            self._write(command)
            if self.settings.echo:
                try:
                    self._check_echo(command)
                except RhinoLinkError as exc:
                    got, problem = exc.got, exc.problem
                    self.journal.record("bad", cmd=text, got=got, problem=problem)
                    continue
            data = self._read(1, text)
            if not data:
                got = "nothing"
                problem = f"no reply within {self.settings.timeout:g} s"
                timed_out = True
                self.journal.record("bad", cmd=text, got=got, problem=problem, attempt=attempt)
                continue
            byte = data[0]
            try:
                value = decode(byte)
            except ReplyError as exc:
                got, problem = f"0x{byte:02x}", f"invalid reply: {exc.problem}"
                self.journal.record("bad", cmd=text, got=got, problem=problem, attempt=attempt)
                continue
            if timed_out and self._late_bytes():
                # After a timeout, a late reply may be what was just read and the true one
                # still on its way: the byte stream is ambiguous, so ask again. (Only a timeout
                # leaves a reply in flight: after a garbled byte there is nothing to wait for.)
                got, problem = f"0x{byte:02x}", "more bytes followed a retried reply"
                self.journal.record("bad", cmd=text, got=got, problem=problem, attempt=attempt)
                continue
            self.journal.record("reply", cmd=text, byte=byte, hex=f"0x{byte:02x}", value=value)
            # A reply that timed out may still arrive late: its bytes are expected next time.
            self._expect_stray = timed_out
            return value
        self._expect_stray = self._expect_stray or timed_out
        raise RhinoLinkError(
            self.port,
            f"no valid reply after {attempts} attempt{'s' if attempts > 1 else ''} "
            f"(last: {problem}); check the cable, the baud rate and that the controller is on",
            command=text,
            got=got,
        )

    def reset(self) -> bytes:
        """Send ``Q`` (reset: every motor stops), wait ``reset_settle`` and discard the reply."""
        self._write(RESET)
        if self.settings.reset_settle:
            time.sleep(self.settings.reset_settle)
        flushed = self._drain("link lost after reset", command="Q")
        self.journal.record("flush", hex=flushed.hex())
        # The reset's reply may straggle in after the settle time.
        self._expect_stray = True
        return flushed

    def _stray(self, data: bytes, text: str, expected: bool) -> None:
        """Bytes were waiting before a query. Late replies after a timeout, or the tail of our
        own reset's reply, are expected; anything else came from a controller that did
        something the host did not ask for (a reset, another host on the line)."""
        self.journal.record(
            "event", what="stray bytes", hex=data.hex(), before=text, expected=expected
        )
        if not expected:
            self.disturbances.append(
                f"{len(data)} unexpected byte(s) 0x{data.hex()} arrived before {text!r} "
                f"(a controller reset or another host on the line?)"
            )

    # -- pyserial, wrapped ----------------------------------------------------------------------
    def _port(self):
        if self._serial is None:
            raise RhinoLinkError(self.port, "the link is not open; open it first")
        return self._serial

    def _write(self, command: bytes, record: bool = True) -> None:
        import serial

        port = self._port()
        text = printable(command)
        try:
            if record:
                self.journal.record("send", cmd=text)
            port.write(command)
            port.flush()
        except serial.SerialTimeoutException:
            self._unsent(record, text, "write timeout", certain=False)
            raise RhinoLinkError(
                self.port,
                f"write timed out after {self.settings.write_timeout:g} s (flow control "
                f"blocked or the port is gone)",
                command=text,
            ) from None
        except _port_errors(serial) as exc:
            self._unsent(record, text, str(exc), certain=True)
            raise RhinoLinkError(
                self.port, f"link lost while sending ({exc})", command=text
            ) from None
        except BaseException as exc:
            # Interrupted (KeyboardInterrupt) around the write: the bytes may or may not
            # have left; the journal says so rather than guess.
            self._unsent(record, text, type(exc).__name__, certain=False)
            raise

    def _unsent(self, record: bool, text: str, error: str, certain: bool) -> None:
        if record:
            self.journal.record("unsent", cmd=text, error=error, certain=certain)

    def _read(self, size: int, text: str) -> bytes:
        import serial

        try:
            return self._port().read(size)
        except _port_errors(serial) as exc:
            raise RhinoLinkError(
                self.port, f"link lost while reading ({exc})", command=text
            ) from None

    def _late_bytes(self) -> bool:
        """Wait one reply timeout for stray bytes (after a timed-out attempt); True if any
        arrived. A shorter wait let a reply that came later still be read as the answer to
        the next query, about another motor."""
        import serial

        time.sleep(self.settings.timeout)
        try:
            return self._port().in_waiting > 0
        except _port_errors(serial) as exc:
            raise RhinoLinkError(self.port, f"link lost ({exc})") from None

    def _drain(self, lost: str = "link lost", command: str | None = None) -> bytes:
        """Everything waiting in the input buffer, without blocking (the buffer is emptied).

        A port error raises a :class:`RhinoLinkError` saying ``lost`` (about ``command``)."""
        import serial

        port = self._port()
        try:
            waiting = port.in_waiting
            data = port.read(waiting) if waiting else b""
            port.reset_input_buffer()
        except _port_errors(serial) as exc:
            raise RhinoLinkError(self.port, f"{lost} ({exc})", command=command) from None
        return data

    def _check_echo(self, command: bytes) -> None:
        text = printable(command)
        echo = self._read(len(command), text)
        if echo != command:
            raise RhinoLinkError(
                self.port,
                "the echo of the command does not match (turn echo off if the controller "
                "does not echo)",
                command=text,
                got=echo.hex(" ") or "nothing",
            )
