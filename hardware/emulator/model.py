"""The emulated Mark III controller and XR arm: motors, switches, end stops, faults.

The model behaves as PROTOCOL.md documents the real controller:

* ``<M><sign><n>`` starts motor M moving n steps; a new move ADDS to the steps still
  outstanding (a move against them reverses the motor). No echo, no acknowledgement.
* ``<M>?`` answers one byte, the outstanding magnitude + 32, which drains at the motor's step
  rate; at a mechanical end stop the motor stalls and the register stops draining.
* ``I`` / ``J`` answer the switch bit maps (1 = open, 0 = closed); each switch is closed over a
  band of counts around its joint's landmark.
* ``Q`` resets: every motor stops, a few bytes come back, and commands are ignored while the
  reset lasts.
* The other documented commands (L, M, N, O, P, K, a bare ``?``) are logged as unsupported.

The "true" motor positions are the emulator's own, in an internal count frame the driver never
sees: each landmark is a seeded random count, and each axis starts a seeded random offset away
from it, so homing is really needed. This module does no I/O (see
:mod:`kinframe_hardware.emulator.server`); it needs no kinematics (no model, no calibration): the
emulated arm knows only counts.
"""

from __future__ import annotations

import random
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from ..protocol import (
    MOTORS,
    SWITCH_BITS,
    Command,
    ProtocolSettings,
    encode_outstanding,
    encode_switches,
    parse_command,
)

__all__ = [
    "DEFAULT_AXES",
    "REPLY_KINDS",
    "AxisSpec",
    "ControllerModel",
    "EmulatorSettings",
    "FaultSettings",
]

#: Commands answered by one byte, which faults act on: register queries and switch inquiries.
REPLY_KINDS = ("query", "switches")


@dataclass(frozen=True)
class AxisSpec:
    """The physical truth of one emulated axis, in counts relative to its landmark.

    Attributes:
        band: the home switch is closed while ``|position − landmark| ≤ band`` (−1: no switch).
        stop_low, stop_high: mechanical end stops; the motor stalls there.
        start_low, start_high: the starting offset is drawn uniformly in this range (seeded).
    """

    band: int
    stop_low: int
    stop_high: int
    start_low: int
    start_high: int


# End stops a little beyond the URDF ranges at PROTOCOL.md's counts per degree (e.g. the waist's
# ±2.97 rad × 4.4 counts/deg = ±749 counts, stops at ±780); start offsets within 60 % of the
# driver's default search windows. The gripper's landmark is its closed stop, with about 75
# counts of travel (PROTOCOL.md: 70–80) and a switch closed only near the closed stop.
DEFAULT_AXES: Mapping[str, AxisSpec] = MappingProxyType(
    {
        "A": AxisSpec(band=2, stop_low=0, stop_high=75, start_low=20, start_high=60),
        "B": AxisSpec(band=16, stop_low=-610, stop_high=610, start_low=-57, start_high=57),
        "C": AxisSpec(band=13, stop_low=-1210, stop_high=1210, start_low=-45, start_high=45),
        "D": AxisSpec(band=14, stop_low=-1210, stop_high=1210, start_low=-48, start_high=48),
        "E": AxisSpec(band=12, stop_low=-1210, stop_high=430, start_low=-42, start_high=42),
        "F": AxisSpec(band=15, stop_low=-780, stop_high=780, start_low=-67, start_high=67),
        "G": AxisSpec(band=-1, stop_low=-(10**6), stop_high=10**6, start_low=0, start_high=0),
        "H": AxisSpec(band=-1, stop_low=-(10**6), stop_high=10**6, start_low=0, start_high=0),
    }
)


@dataclass(frozen=True)
class EmulatorSettings:
    """How the emulated controller behaves.

    Attributes:
        rate: motor speed [steps/s] (a few hundred on the real arm; tests use more).
        seed: seeds the landmarks and the starting offsets.
        protocol: the uncertain protocol choices (reply sign encoding, step range).
        echo: echo each command line before any reply (PROTOCOL.md: the controller does not).
        reset_time: how long a ``Q`` reset lasts [s]; commands meanwhile are ignored.
        reset_reply: bytes the controller sends back after ``Q`` (the host flushes them).
        starts: starting offsets from the landmark per motor, overriding the seeded draw.
        stops: ``(low, high)`` end stops per motor, relative to the landmark.
        bands: switch band half-widths per motor.
    """

    rate: float = 300.0
    seed: int = 0
    protocol: ProtocolSettings = field(default_factory=ProtocolSettings)
    echo: bool = False
    reset_time: float = 0.05
    reset_reply: bytes = b"*\r"
    starts: Mapping[str, int] = field(default_factory=dict)
    stops: Mapping[str, tuple[int, int]] = field(default_factory=dict)
    bands: Mapping[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.rate > 0:
            raise ValueError(f"the step rate must be positive, got {self.rate}")
        if self.reset_time < 0:
            raise ValueError("the reset time must be ≥ 0 s")
        for table in (self.starts, self.stops, self.bands):
            for motor in table:
                if motor not in MOTORS:
                    raise ValueError(f"unknown motor {motor!r}: motors are A–H")

    def axis(self, motor: str) -> AxisSpec:
        """The axis spec with the overrides applied."""
        spec = DEFAULT_AXES[motor]
        low, high = self.stops.get(motor, (spec.stop_low, spec.stop_high))
        return AxisSpec(
            band=self.bands.get(motor, spec.band),
            stop_low=low,
            stop_high=high,
            start_low=spec.start_low,
            start_high=spec.start_high,
        )


@dataclass(frozen=True)
class FaultSettings:
    """Faults to inject.

    Attributes:
        drop: probability that a reply byte is lost.
        garble: probability that a reply byte is replaced by a random byte.
        garble_at: scripted garbles, ``{(kind, n): byte}``: the n-th reply (from 1) to a
            register query (kind ``"query"``) or a switch inquiry (``"switches"``) is replaced
            by ``byte``, e.g. ``{("switches", 1): 0x20}`` (every switch reads closed).
        stall: motors that never move (their registers never drain).
        dead_switch: motors whose home switch never closes.
        close_after_commands: close the link after this many commands.
        close_after_seconds: close the link this long after start [s].
        foreign_reset_after: after this many commands, another host on the line resets the
            controller (``Q``): every motor stops, and the reset's reply reaches this line.
        seed: seeds the fault draws.
    """

    drop: float = 0.0
    garble: float = 0.0
    garble_at: Mapping[tuple[str, int], int] = field(default_factory=dict)
    stall: str = ""
    dead_switch: str = ""
    close_after_commands: int | None = None
    close_after_seconds: float | None = None
    foreign_reset_after: int | None = None
    seed: int = 1

    def __post_init__(self) -> None:
        for name in ("drop", "garble"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"{name} is a probability in [0, 1], got {p}")
        for name in ("stall", "dead_switch"):
            bad = [m for m in getattr(self, name) if m not in MOTORS]
            if bad:
                raise ValueError(f"{name}: unknown motor(s) {''.join(bad)}; motors are A–H")
        for (kind, n), byte in self.garble_at.items():
            if kind not in REPLY_KINDS or n < 1 or not 0 <= byte <= 0xFF:
                raise ValueError(
                    f"garble_at {kind}:{n}=0x{byte:02x}: the kind is one of "
                    f"{', '.join(REPLY_KINDS)}, n ≥ 1 and the byte 0x00..0xff"
                )


@dataclass(eq=False)
class _Motor:
    """One emulated motor (mutable).

    Attributes:
        spec: its switch band and end stops.
        landmark: the true count of its home switch's middle.
        position: its true count.
        rate: its speed [steps/s].
        stalled: a fault: it never moves.
        dead_switch: a fault: its switch never closes.
        remaining: steps of the commanded moves not done yet (the error register).
        phase: the fraction of a step done since the last whole one.
        blocked: pushing against an end stop.
    """

    spec: AxisSpec
    landmark: int
    position: int
    rate: float
    stalled: bool = False
    dead_switch: bool = False
    remaining: int = 0
    phase: float = 0.0
    blocked: bool = False

    def advance(self, dt: float) -> None:
        if self.remaining == 0 or self.stalled:
            self.phase = 0.0
            return
        self.phase += self.rate * dt
        n = int(self.phase)
        if n == 0:
            return
        self.phase -= n
        direction = 1 if self.remaining > 0 else -1
        n = min(n, abs(self.remaining))
        if direction > 0:
            room = self.landmark + self.spec.stop_high - self.position
        else:
            room = self.position - (self.landmark + self.spec.stop_low)
        moved = max(0, min(n, room))
        self.position += direction * moved
        self.remaining -= direction * moved
        # Against an end stop the motor stalls: the register stops draining.
        self.blocked = moved < n
        if self.blocked or self.remaining == 0:
            self.phase = 0.0

    @property
    def switch_closed(self) -> bool:
        if self.dead_switch or self.spec.band < 0:
            return False
        return abs(self.position - self.landmark) <= self.spec.band

    def snapshot(self) -> dict[str, Any]:
        return {
            "position": self.position,
            "landmark": self.landmark,
            "relative": self.position - self.landmark,
            "remaining": self.remaining,
            "switch_closed": self.switch_closed,
            "band": [self.landmark - self.spec.band, self.landmark + self.spec.band],
            "stops": [self.landmark + self.spec.stop_low, self.landmark + self.spec.stop_high],
            "blocked": self.blocked,
            "stalled_fault": self.stalled,
            "dead_switch_fault": self.dead_switch,
        }


class ControllerModel:
    """The emulated controller: feed it received lines and the time, get reply bytes back.

    Args:
        settings: the controller's behaviour and the arm's truth.
        faults: faults to inject.
        now: the starting time [s] (any monotonic clock).
    """

    def __init__(
        self,
        settings: EmulatorSettings | None = None,
        faults: FaultSettings | None = None,
        now: float = 0.0,
    ) -> None:
        self.settings = settings or EmulatorSettings()
        self.faults = faults or FaultSettings()
        rng = random.Random(self.settings.seed)
        self._fault_rng = random.Random(self.faults.seed)
        self.motors: dict[str, _Motor] = {}
        for letter in MOTORS:
            spec = self.settings.axis(letter)
            landmark = rng.randint(-2000, 2000)
            start = rng.randint(spec.start_low, spec.start_high)
            start = self.settings.starts.get(letter, start)
            self.motors[letter] = _Motor(
                spec,
                landmark,
                position=landmark + start,
                rate=self.settings.rate,
                stalled=letter in self.faults.stall,
                dead_switch=letter in self.faults.dead_switch,
            )
        self.time = now
        self.reset_until = -1.0
        self.commands = 0
        self.counts: dict[str, int] = {}
        self.replies = dict.fromkeys(REPLY_KINDS, 0)

    @property
    def moving(self) -> bool:
        """True while some motor has steps outstanding."""
        return any(m.remaining for m in self.motors.values())

    def advance(self, now: float) -> None:
        """Run the motors up to time ``now`` [s]."""
        dt = max(0.0, now - self.time)
        self.time = now
        for motor in self.motors.values():
            motor.advance(dt)

    def handle(self, line: bytes, now: float) -> tuple[bytes, dict[str, Any]]:
        """Process one received line (without its CR) at time ``now``.

        Returns:
            The bytes to send back, and a log entry describing what happened.
        """
        self.advance(now)
        # 7 data bits: the eighth bit of a received byte does not exist on the wire.
        line = bytes(b & 0x7F for b in line)
        command = parse_command(line, self.settings.protocol)
        entry: dict[str, Any] = {"event": "command", "raw": command.raw, "kind": command.kind}
        if command.kind == "empty":
            entry["event"] = "empty"
            return b"", entry
        self.commands += 1
        self.counts[command.kind] = self.counts.get(command.kind, 0) + 1
        echo = line + b"\r" if self.settings.echo else b""
        if now < self.reset_until:
            entry["ignored"] = "resetting"
            return echo, entry
        reply = self._execute(command, entry)
        if isinstance(reply, int):
            reply = self._inject(reply, entry)
            reply = bytes([reply]) if reply is not None else b""
        return echo + (reply or b""), entry

    def _execute(self, command: Command, entry: dict[str, Any]) -> int | bytes | None:
        """Act on a command: a query's reply byte (faults apply), raw bytes, or nothing."""
        letter = command.motor  # parse_command sets it for a move, a query and an inquiry
        if command.kind == "move":
            assert letter is not None and command.steps is not None
            motor = self.motors[letter]
            motor.remaining += command.steps
            entry.update(motor=letter, steps=command.steps)
            return None
        if command.kind == "query":
            assert letter is not None
            motor = self.motors[letter]
            entry.update(motor=letter, remaining=motor.remaining)
            return encode_outstanding(motor.remaining, self.settings.protocol)
        if command.kind == "switches":
            assert letter is not None
            bank = letter
            closed = {m: self.motors[m].switch_closed for m in SWITCH_BITS[bank]}
            entry.update(bank=bank, closed="".join(m for m, c in closed.items() if c))
            return encode_switches(bank, closed)
        if command.kind == "reset":
            self._reset()
            entry["reply"] = self.settings.reset_reply.hex()
            return self.settings.reset_reply
        if command.kind == "unsupported":
            entry["note"] = "unsupported: behaviour not documented (PROTOCOL.md)"
            return None
        entry["note"] = command.problem
        return None

    def _reset(self) -> None:
        for motor in self.motors.values():
            motor.remaining = 0
            motor.phase = 0.0
        self.reset_until = self.time + self.settings.reset_time

    def foreign_reset(self, now: float) -> tuple[bytes, dict[str, Any]]:
        """Another host sends ``Q`` (a fault): every motor stops; returns the reset's reply,
        which this line receives too, and a log entry."""
        self.advance(now)
        stopped = {m: motor.remaining for m, motor in self.motors.items() if motor.remaining}
        self._reset()
        reply = self.settings.reset_reply
        return reply, {"event": "foreign_reset", "stopped": stopped, "reply": reply.hex()}

    def _inject(self, reply: int, entry: dict[str, Any]) -> int | None:
        entry["reply"] = f"0x{reply:02x}"
        kind = entry["kind"]
        self.replies[kind] += 1
        scripted = self.faults.garble_at.get((kind, self.replies[kind]))
        if scripted is not None:
            entry["fault"] = f"garbled to 0x{scripted:02x}"
            return scripted
        rng = self._fault_rng
        if self.faults.drop and rng.random() < self.faults.drop:
            entry["fault"] = "dropped"
            return None
        if self.faults.garble and rng.random() < self.faults.garble:
            garbled = rng.choice([b for b in range(256) if b != reply])
            entry["fault"] = f"garbled to 0x{garbled:02x}"
            return garbled
        return reply

    def signature(self) -> tuple:
        """What changes when a motor moves (to write the state file only then)."""
        return tuple((m.position, m.remaining, m.blocked) for m in self.motors.values())

    def snapshot(self) -> dict[str, Any]:
        """The true state of every motor (for tests and inspection)."""
        return {
            "time": self.time,
            "commands": self.commands,
            "counts": dict(self.counts),
            "moving": self.moving,
            "motors": {m: motor.snapshot() for m, motor in self.motors.items()},
        }
