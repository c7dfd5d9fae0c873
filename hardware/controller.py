"""Motor-level driver of the Mark III: moves, error registers, switches, stops, and the
host-kept motor positions.

The controller knows no positions: PROTOCOL.md has the host keep each motor's position as "the
sum of commanded steps minus the steps still outstanding, reset to zero by homing".
:class:`MarkIIIController` keeps that sum per motor and reads the error registers, which report
a magnitude only; the direction is the host's own. To keep that unambiguous, a motor only ever
has steps of one direction outstanding, except for the instant of :meth:`~MarkIIIController.stop`
(the opposite move), after which the driver waits for the register to read zero.

Moves larger than one command's range, or than the controller's outstanding-step budget, are
fed in chunks by :meth:`~MarkIIIController.run`, topping up as the registers drain
(:mod:`kinframe_hardware.feed`); :mod:`kinframe_hardware.motion` holds the settings of moves and
the bookkeeping of each motor.

**What the host vouches for.** A register only drains, so a reading above what can be
outstanding is a garbled reply and is asked again. That bound is the largest of the last
``bound_reads`` readings (each raised by the steps sent since): one plausible but too-low
garble cannot lower it and shut every later true reading out. The positions are *exact* only
while nothing the host did not cause can have touched the controller: unexpected bytes on the
line (a reset's reply, another host) make every position an estimate
(:meth:`~MarkIIIController.is_exact` False, the reason in
:attr:`~MarkIIIController.disturbances`) until the arm is homed again; a register that keeps
reading above the bound ends the operation with a link error (and a stop)."""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping

from .exceptions import MotionTimeoutError, ReplyError, RhinoError, RhinoLinkError
from .feed import ChunkedMoves
from .journal import Journal
from .link import RhinoLink
from .motion import MotionSettings, MotorState, RunResult
from .protocol import (
    MOTORS,
    QUERY_SWITCHES_AB,
    QUERY_SWITCHES_CH,
    ProtocolSettings,
    check_motor,
    decode_outstanding,
    decode_switches,
    encode_move,
    encode_query,
    switch_bank,
)

__all__ = ["MarkIIIController", "MotionSettings", "RunResult"]

#: Identical readings in a row that confirm a stalled register's steps before they are
#: cancelled.
CONSISTENT_READS = 3


class MarkIIIController:
    """Mark III commands over a :class:`~kinframe_hardware.link.RhinoLink`, with host-kept
    positions.

    Args:
        link: an open link.
        protocol: the uncertain parts of the protocol.
        motion: chunking, polling and stall detection.
        journal: where zeroing and rebasing are recorded (traffic is recorded by the link).
    """

    def __init__(
        self,
        link: RhinoLink,
        protocol: ProtocolSettings | None = None,
        motion: MotionSettings | None = None,
        journal: Journal | None = None,
    ) -> None:
        self.link = link
        self.protocol = protocol or ProtocolSettings()
        self.motion = motion or MotionSettings()
        self.journal = journal or link.journal
        self._motors = {m: MotorState(self.motion.bound_reads) for m in MOTORS}
        self.commands = 0
        self._disturbances: list[str] = []
        self._link_seen = 0
        self._moves = ChunkedMoves(self, self._motors)

    # -- host-kept positions --------------------------------------------------------------------
    def position(self, motor: str) -> int:
        """Host-kept position [counts]: commanded steps minus the steps last read outstanding."""
        return self._motors[check_motor(motor)].position

    def positions(self, motors: Iterable[str] = MOTORS) -> dict[str, int]:
        """:meth:`position` of several motors."""
        return {m: self.position(m) for m in motors}

    def is_idle(self, motor: str) -> bool:
        """True when the motor's register was confirmed at zero and nothing was sent since."""
        return self._motors[check_motor(motor)].idle

    def is_exact(self, motor: str) -> bool:
        """False when the position is an estimate: a reset stopped the motor mid-move, or
        something the host did not cause may have touched the controller since the motor was
        zeroed (see :attr:`disturbances`)."""
        return self._motors[check_motor(motor)].exact

    @property
    def disturbances(self) -> tuple[str, ...]:
        """Why the controller may have done something the host did not ask for, oldest first
        (unexpected bytes on the line, a register above what can be outstanding)."""
        self._check_link()
        return tuple(self._disturbances)

    def _disturbed(self, reason: str) -> None:
        # Which motor a foreign reset or command touched is unknown: none is vouched for.
        self._disturbances.append(reason)
        for state in self._motors.values():
            state.exact = False
        self.journal.record("event", what="disturbed", reason=reason)

    def _check_link(self) -> None:
        seen = getattr(self.link, "disturbances", ())
        for reason in seen[self._link_seen :]:
            self._disturbed(reason)
        self._link_seen = len(seen)

    def set_zero(self, motor: str) -> None:
        """Make the motor's current position zero (homing). The motor must be idle."""
        state = self._idle_motor(motor, "zero")
        at = state.commanded
        state.commanded = 0
        state.exact = True
        self.journal.record("zero", motor=motor, at=at)

    def set_positions(self, counts: Mapping[str, int]) -> None:
        """Declare the motors' positions (resuming a journal). The motors must be idle."""
        for motor, count in counts.items():
            state = self._idle_motor(motor, "set")
            state.commanded = int(count)
            state.exact = True
        self.journal.record("event", what="rebase", counts=self.positions())

    def _idle_motor(self, motor: str, what: str) -> MotorState:
        motor = check_motor(motor)
        return self._motors[motor].require_idle(motor, what)

    # -- commands -------------------------------------------------------------------------------
    def send_move(self, motor: str, steps: int) -> None:
        """Send one relative move (within one command's step range); no reply is expected.

        A move opposite to steps still outstanding is refused: the register reports a magnitude
        and the host could no longer tell the direction (use :meth:`stop` first).
        """
        motor = check_motor(motor)
        command = encode_move(motor, steps, self.protocol)
        if steps == 0:
            return
        state = self._motors[motor]
        direction = 1 if steps > 0 else -1
        if not state.idle and state.direction and direction != state.direction:
            raise RhinoError(
                f"motor {motor}: a move against the {abs(state.outstanding)} steps still "
                f"outstanding would make its position ambiguous; stop the motor first"
            )
        self.link.send(command)
        self.commands += 1
        state.commanded += steps
        state.outstanding += steps
        state.sent(steps)
        state.direction = direction
        state.idle = False

    def read_outstanding(self, motor: str) -> int:
        """Query ``<M>?``: the signed steps of the motor's move not yet done.

        A reading larger than can be outstanding (the register only drains; the bound is the
        largest of the last ``bound_reads`` readings plus the steps sent since) is an invalid
        reply and is asked again like a garbled byte, so one bad reading neither moves the
        bound nor is believed. Readings that stay above it (something else moved the motor)
        end in :class:`~kinframe_hardware.exceptions.RhinoLinkError` once the retries are spent.
        """
        motor = check_motor(motor)
        state = self._motors[motor]
        bound = state.bound + state.slack
        settings = self.protocol

        def decode(byte: int) -> int:
            value = decode_outstanding(byte, settings)
            if settings.outstanding == "signed":
                magnitude, sign = abs(value), (1 if value > 0 else -1 if value < 0 else 0)
                if sign and state.direction and sign != state.direction and not state.slack:
                    raise ReplyError(f"{value} outstanding has the wrong sign")
            else:
                magnitude, sign = value, state.direction
            if magnitude > bound:
                raise ReplyError(
                    f"{magnitude} steps outstanding but at most {bound} can be (garbled, or "
                    f"another host moved the motor)"
                )
            return sign * magnitude

        value = self.link.query(encode_query(motor), decode)
        self.commands += 1
        self._check_link()
        state.read(abs(value))
        state.outstanding = value
        return value

    def read_switches(self, bank: str) -> dict[str, bool]:
        """Query ``I`` (motors C–H) or ``J`` (A, B): ``{motor: closed}``."""
        command = QUERY_SWITCHES_CH if bank == "I" else QUERY_SWITCHES_AB
        closed = self.link.query(command, lambda byte: decode_switches(bank, byte))
        self.commands += 1
        self._check_link()
        return closed

    def switch_closed(self, motor: str) -> bool:
        """True when the motor's home switch is closed (at its landmark)."""
        motor = check_motor(motor)
        return self.read_switches(switch_bank(motor))[motor]

    def switches(self) -> dict[str, bool]:
        """Every switch, ``{motor: closed}`` for A–H (two inquiries)."""
        closed = self.read_switches("J")
        closed.update(self.read_switches("I"))
        return {m: closed[m] for m in MOTORS}

    def reset(self) -> None:
        """``Q``: every motor stops at once. Positions of motors cut short become estimates."""
        moving = {m: s for m, s in self._motors.items() if not s.idle}
        self.link.reset()
        self.commands += 1
        for state in moving.values():
            # The steps done since the last reading are unknown: keep the last estimate.
            state.commanded = state.position
            state.outstanding = 0
            state.direction = 0
            state.idle = True
            state.slack = 0
            state.exact = False
            state.settle()
        if moving:
            self.journal.record(
                "event", what="rebase", counts=self.positions(), inexact=sorted(moving)
            )

    def stop(self, motor: str, timeout: float | None = None, stalled: bool = False) -> int:
        """Stop one motor: read its outstanding steps and send the opposite move (PROTOCOL.md).

        Waits until the register reads zero. Returns the host-kept position where it stopped.

        Args:
            motor: the motor letter.
            timeout: seconds to wait for the register to read zero.
            stalled: the motor is stalled, so its register holds still: the steps to cancel
                are believed only after :data:`CONSISTENT_READS` identical readings. (Cancelling a
                garbled count would leave a stalled motor pushing, or back it off its stop.)
        """
        motor = check_motor(motor)
        state = self._motors[motor]
        if state.idle:
            return state.position
        remaining = self._steady(motor) if stalled else self.read_outstanding(motor)
        if remaining:
            command = encode_move(motor, -remaining, self.protocol)
            # Steps run between the reading and the opposite move make the motor back up a
            # little: readings may briefly exceed the (now zero) estimate by that much.
            self.link.send(command)
            self.commands += 1
            state.commanded -= remaining
            state.outstanding = 0
            state.slack = self.motion.max_outstanding
            state.settle()
        self._wait_zero(motor, timeout if timeout is not None else self.motion.default_timeout(0))
        state.slack = 0
        self.journal.record("event", what="stop", motor=motor, at=state.position)
        return state.position

    def _steady(self, motor: str) -> int:
        """A stalled register, read until :data:`CONSISTENT_READS` readings in a row agree."""
        confirm = CONSISTENT_READS
        readings: list[int] = []
        for _ in range(4 * confirm):
            readings.append(self.read_outstanding(motor))
            if len(readings) >= confirm and len(set(readings[-confirm:])) == 1:
                return readings[-1]
        raise RhinoLinkError(
            self.link.port,
            f"motor {motor} is stalled but its register never read the same value {confirm} "
            f"times in a row ({readings}); check the cable (a noisy link)",
            command=f"{motor}?",
        )

    def _wait_zero(self, motor: str, timeout: float) -> None:
        state = self._motors[motor]
        deadline = time.monotonic() + timeout
        zeros = 0
        while zeros < self.motion.idle_reads:
            value = self.read_outstanding(motor)
            zeros = zeros + 1 if value == 0 else 0
            if zeros >= self.motion.idle_reads:
                break
            if time.monotonic() > deadline:
                raise MotionTimeoutError(timeout, {motor: value})
            time.sleep(self.motion.poll_interval)
        state.at_rest()

    # -- chunked moves --------------------------------------------------------------------------
    def run(
        self,
        targets: Mapping[str, int],
        timeout: float | None = None,
        on_stall: str = "raise",
    ) -> RunResult:
        """Move motors to host counts ``targets``, all together, and wait until they finish.

        Each motor's travel is sent in chunks of at most one command's range, keeping at most
        ``max_outstanding`` steps outstanding and topping up as the register drains.

        Args:
            targets: ``{motor: host count}``; the motors must be idle.
            timeout: seconds for the whole move (default from :class:`MotionSettings`).
            on_stall: ``"raise"`` (a :class:`StallError`) or ``"stop"`` (stop the motor, leave
                the rest of its travel unsent and report it in the result).

        Raises:
            StallError: a motor stopped draining (``on_stall="raise"``).
            MotionTimeoutError: the move took longer than ``timeout``.
        """
        if on_stall not in ("raise", "stop"):
            raise RhinoError(f"on_stall must be 'raise' or 'stop', got {on_stall!r}")
        return self._moves.run(targets, timeout, on_stall)

    def move_by(
        self, motor: str, steps: int, timeout: float | None = None, on_stall: str = "raise"
    ) -> RunResult:
        """:meth:`run` one motor by ``steps`` relative to its current position."""
        motor = check_motor(motor)
        return self.run({motor: self.position(motor) + int(steps)}, timeout, on_stall)
