"""The Mark III controller's command language, as documented in ``hardware/PROTOCOL.md``.

Commands are ASCII lines ended by a carriage return::

    F+100   start motor F moving 100 steps (relative; adds to the steps still outstanding)
    D?      steps of motor D's move not yet done (the "error register")
    I       limit switches of motors C, D, E, F, G, H
    J       limit switches of motors A and B
    Q       reset the controller (stops every motor)

Each query is answered by one byte, ``value + 32``. In a switch reply a bit of 1 means the
switch is open and 0 that it is closed (the arm is at its landmark). Moves are neither echoed
nor acknowledged.

What PROTOCOL.md leaves uncertain is a field of :class:`ProtocolSettings`, with the documented
behaviour as the default. Both the driver and the emulator encode and decode through this module.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Literal

from .exceptions import ReplyError, RhinoProtocolError

__all__ = [
    "ARM_MOTORS",
    "CR",
    "MAX_REPLY_VALUE",
    "MOTORS",
    "QUERY_SWITCHES_AB",
    "QUERY_SWITCHES_CH",
    "REPLY_OFFSET",
    "RESET",
    "SWITCH_BITS",
    "Command",
    "ProtocolSettings",
    "check_motor",
    "decode_outstanding",
    "decode_switches",
    "encode_move",
    "encode_outstanding",
    "encode_query",
    "encode_switches",
    "parse_command",
    "printable",
    "switch_bank",
]

#: Motor letters of the Mark III: A gripper, B wrist roll, C wrist pitch, D elbow, E shoulder,
#: F waist, G and H auxiliary.
MOTORS = "ABCDEFGH"
#: The motors of the XR arm (gripper and five joints); G and H drive optional accessories.
ARM_MOTORS = "ABCDEF"
CR = b"\r"
#: Every reply byte is ``value + 32`` (a printable character).
REPLY_OFFSET = 32
#: Largest value one 7-bit reply byte can carry (127 − 32). This is why a driver keeps at most
#: about 95 steps outstanding per motor.
MAX_REPLY_VALUE = 127 - REPLY_OFFSET
RESET = b"Q" + CR
QUERY_SWITCHES_CH = b"I" + CR
QUERY_SWITCHES_AB = b"J" + CR

#: Switch bits per bank (PROTOCOL.md): ``I`` → C..H on bits 0x01..0x20, ``J`` → A 0x10, B 0x20.
SWITCH_BITS: dict[str, dict[str, int]] = {
    "I": {"C": 0x01, "D": 0x02, "E": 0x04, "F": 0x08, "G": 0x10, "H": 0x20},
    "J": {"A": 0x10, "B": 0x20},
}

_MOVE = re.compile(rb"^([A-H])([+-])(\d{1,4})$")
_QUERY = re.compile(rb"^([A-H])\?$")
#: Documented Mark III commands whose behaviour is not known (aux ports, output line, inquiry).
_UNSUPPORTED_FIRST = b"LMNOPK?"


@dataclass(frozen=True)
class ProtocolSettings:
    """The parts of the Mark III protocol that PROTOCOL.md leaves uncertain.

    Attributes:
        step_min, step_max: range of the step count of one move command (PROTOCOL.md: "should
            stay within −128..127"; what happens beyond is unknown, so the driver never goes
            there and the session chunks larger moves).
        outstanding: how the error-register reply encodes the sign. ``"magnitude"`` (the
            documented default): ``value + 32`` with value ≥ 0 and the host tracking the
            direction. ``"signed"``: the same byte read as a signed value in −32..95 (how a
            negative remaining count is reported is unknown, PROTOCOL.md).
    """

    step_min: int = -128
    step_max: int = 127
    outstanding: Literal["magnitude", "signed"] = "magnitude"

    def __post_init__(self) -> None:
        if not (-128 <= self.step_min < 0 < self.step_max <= 127):
            raise RhinoProtocolError(
                f"step range [{self.step_min}, {self.step_max}] must contain 0 and lie within "
                f"the byte range −128..127 of PROTOCOL.md"
            )
        if self.outstanding not in ("magnitude", "signed"):
            raise RhinoProtocolError(
                f"outstanding encoding {self.outstanding!r} is not 'magnitude' or 'signed'"
            )

    @property
    def min_outstanding(self) -> int:
        """Most negative error-register value one reply can report (0 in magnitude mode)."""
        return 0 if self.outstanding == "magnitude" else -REPLY_OFFSET


def check_motor(motor: str) -> str:
    """``motor`` as an upper-case Mark III letter; raises :class:`RhinoProtocolError` otherwise."""
    letter = str(motor).strip().upper()
    if len(letter) != 1 or letter not in MOTORS:
        raise RhinoProtocolError(f"unknown motor {motor!r}: Mark III motors are A–H")
    return letter


def encode_move(motor: str, steps: int, settings: ProtocolSettings | None = None) -> bytes:
    """The relative move command ``<M><sign><n>`` CR, e.g. ``encode_move("F", 100) == b"F+100\\r"``.

    Raises:
        RhinoProtocolError: unknown motor, a non-integer, or a count outside the step range.
    """
    settings = settings or ProtocolSettings()
    letter = check_motor(motor)
    if isinstance(steps, bool) or int(steps) != steps:
        raise RhinoProtocolError(f"a step count is a whole number, got {steps!r}")
    n = int(steps)
    if not settings.step_min <= n <= settings.step_max:
        raise RhinoProtocolError(
            f"motor {letter}: {n} steps is outside one command's range "
            f"{settings.step_min}..{settings.step_max}; split the move into chunks"
        )
    sign = "-" if n < 0 else "+"
    return f"{letter}{sign}{abs(n)}".encode("ascii") + CR


def encode_query(motor: str) -> bytes:
    """The error-register query ``<M>?`` CR."""
    return check_motor(motor).encode("ascii") + b"?" + CR


def switch_bank(motor: str) -> Literal["I", "J"]:
    """Which switch inquiry (``I`` or ``J``) reports ``motor``'s switch."""
    letter = check_motor(motor)
    return "J" if letter in SWITCH_BITS["J"] else "I"


def decode_outstanding(byte: int, settings: ProtocolSettings | None = None) -> int:
    """The error-register value carried by one reply byte.

    Returns:
        The magnitude (``"magnitude"`` encoding, 0..95) or the signed value (``"signed"``,
        −32..95).

    Raises:
        ReplyError: the byte cannot be a reply (bit 7 set on a 7-bit link, or below 32 in
            magnitude mode).
    """
    settings = settings or ProtocolSettings()
    if not 0 <= byte <= 0x7F:
        raise ReplyError(f"0x{byte:02x} has bit 7 set, impossible on a 7-bit link")
    value = byte - REPLY_OFFSET
    if value < settings.min_outstanding:
        raise ReplyError(f"0x{byte:02x} is below the reply offset 32 (0x20)")
    return value


def encode_outstanding(value: int, settings: ProtocolSettings | None = None) -> int:
    """The reply byte for an error-register value (the emulator's side).

    Values beyond what one byte can carry saturate (what the real controller does there is not
    documented; the driver never lets it happen).
    """
    settings = settings or ProtocolSettings()
    if settings.outstanding == "magnitude":
        value = abs(value)
    value = max(settings.min_outstanding, min(MAX_REPLY_VALUE, value))
    return value + REPLY_OFFSET


def decode_switches(bank: str, byte: int) -> dict[str, bool]:
    """Switch states from the reply to ``I`` or ``J``: ``{motor: closed}`` (bit 0 = closed).

    Raises:
        ReplyError: the byte is not ``value + 32`` or sets bits the bank does not define.
    """
    bits = SWITCH_BITS[bank]
    if not REPLY_OFFSET <= byte <= 0x7F:
        raise ReplyError(f"0x{byte:02x} is not a switch reply (value + 32 on 7 bits)")
    value = byte - REPLY_OFFSET
    mask = sum(bits.values())
    if value & ~mask:
        raise ReplyError(
            f"0x{byte:02x} sets bits 0x{value & ~mask:02x} that inquiry {bank} does not define"
        )
    return {motor: not (value & bit) for motor, bit in bits.items()}


def encode_switches(bank: str, closed: dict[str, bool]) -> int:
    """The reply byte for a switch inquiry (the emulator's side): open switches set their bit."""
    value = sum(bit for motor, bit in SWITCH_BITS[bank].items() if not closed.get(motor, False))
    return value + REPLY_OFFSET


def printable(command: bytes) -> str:
    """A command as text for messages and journals (the trailing CR dropped)."""
    return command.rstrip(b"\r\n").decode("ascii", errors="backslashreplace")


@dataclass(frozen=True)
class Command:
    """One parsed command line (what the controller received).

    Attributes:
        kind: ``"move"``, ``"query"``, ``"switches"`` (``I``/``J``), ``"reset"``, ``"empty"``,
            ``"unsupported"`` (documented, behaviour unknown) or ``"invalid"``.
        raw: the line as received, without the CR.
        motor: the motor letter (moves and queries), or the bank ``"I"``/``"J"``.
        steps: the signed step count of a move.
        problem: why an ``"invalid"`` line was rejected.
    """

    kind: str
    raw: str
    motor: str | None = None
    steps: int | None = None
    problem: str | None = None


def parse_command(
    line: bytes,
    settings: ProtocolSettings | None = None,
) -> Command:
    """Parse one received line (without its CR) the way the controller reads it."""
    settings = settings or ProtocolSettings()
    raw = line.decode("ascii", errors="backslashreplace")
    text = line.strip(b" \n")
    if not text:
        return Command("empty", raw)
    if text == b"Q":
        return Command("reset", raw)
    if text in (b"I", b"J"):
        return Command("switches", raw, motor=text.decode())
    match = _QUERY.match(text)
    if match:
        return Command("query", raw, motor=match.group(1).decode())
    match = _MOVE.match(text)
    if match:
        steps = int(match.group(3)) * (-1 if match.group(2) == b"-" else 1)
        if not settings.step_min <= steps <= settings.step_max:
            return Command(
                "invalid",
                raw,
                motor=match.group(1).decode(),
                steps=steps,
                problem=f"step count outside {settings.step_min}..{settings.step_max}",
            )
        return Command("move", raw, motor=match.group(1).decode(), steps=steps)
    if text[:1] in [bytes([c]) for c in _UNSUPPORTED_FIRST]:
        return Command("unsupported", raw)
    return Command("invalid", raw, problem="not a Mark III command")
