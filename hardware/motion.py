"""How Mark III moves are fed and watched (:class:`MotionSettings`), what a chunked move did
(:class:`RunResult`), and the host's bookkeeping of one motor (:class:`MotorState`): its
commanded steps, the steps last read outstanding, and the readings that bound the register.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from .exceptions import RhinoError
from .protocol import MAX_REPLY_VALUE, check_motor

__all__ = ["MotionSettings", "MotorState", "RunResult"]


@dataclass(frozen=True)
class MotionSettings:
    """How moves are fed and watched.

    Attributes:
        max_outstanding: steps kept outstanding per motor at most (PROTOCOL.md: about 95, the
            largest value a reply byte carries).
        top_up: send a top-up once at least this many steps fit in the budget (or the rest of
            the move, if smaller), so that a move is not fed one step at a time.
        poll_interval: pause between rounds of error-register queries [s].
        stall_time: a motor whose register has not drained for this long is stalled [s].
        idle_reads: consecutive zero readings that confirm a motor has finished (a garbled
            reply reading as zero must not end a move early).
        bound_reads: readings the register bound is taken over (at least 2): a reading is
            plausible up to the largest of the last ``bound_reads`` readings plus the steps
            sent since, so no single garbled reading lowers the bound (and with it the room
            for top-ups, or what counts as progress against a stall).
        nominal_rate: steps per second assumed to size default move timeouts [steps/s].
        timeout_factor: default timeout = factor × (largest move / nominal rate) + margin.
        timeout_margin: fixed part of the default timeout [s].
        motor_rates: each motor's step rate [steps/s], ``{motor: rate}``; a motor not listed
            steps at ``nominal_rate``. PROTOCOL.md documents none and the driver sets none:
            the collision guard models the path of a move with them
            (:mod:`kinframe_hardware.collision_guard`), where only their ratios matter, so
            measure them on your arm.
    """

    max_outstanding: int = 95
    top_up: int = 16
    poll_interval: float = 0.02
    stall_time: float = 0.5
    idle_reads: int = 2
    bound_reads: int = 5
    nominal_rate: float = 150.0
    timeout_factor: float = 3.0
    timeout_margin: float = 2.0
    motor_rates: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        rates = {check_motor(m): float(r) for m, r in dict(self.motor_rates).items()}
        if not all(math.isfinite(r) and r > 0 for r in rates.values()):
            raise RhinoError(f"motor_rates are positive steps/s per motor, got {rates}")
        object.__setattr__(self, "motor_rates", MappingProxyType(rates))
        if not 1 <= self.max_outstanding <= MAX_REPLY_VALUE:
            raise RhinoError(
                f"max_outstanding must be 1..{MAX_REPLY_VALUE} (one reply byte), "
                f"got {self.max_outstanding}"
            )
        if not 1 <= self.top_up <= self.max_outstanding:
            raise RhinoError(f"top_up must be 1..max_outstanding, got {self.top_up}")
        if self.poll_interval < 0 or not self.stall_time > 0:
            raise RhinoError("poll_interval must be ≥ 0 s and stall_time > 0 s")
        if self.idle_reads < 1:
            raise RhinoError(f"idle_reads must be at least 1, got {self.idle_reads}")
        if self.bound_reads < 2:
            raise RhinoError(
                f"bound_reads must be at least 2 (one reading must not move the bound), "
                f"got {self.bound_reads}"
            )
        if not self.nominal_rate > 0 or self.timeout_factor <= 0 or self.timeout_margin < 0:
            raise RhinoError("nominal_rate and timeout_factor must be > 0, timeout_margin ≥ 0")

    def default_timeout(self, largest_move: int) -> float:
        """Timeout [s] for a move whose largest motor travel is ``largest_move`` steps."""
        return self.timeout_factor * abs(largest_move) / self.nominal_rate + self.timeout_margin


@dataclass(frozen=True)
class RunResult:
    """What :meth:`~kinframe_hardware.controller.MarkIIIController.run` did.

    Attributes:
        stalled: motors that stalled and were stopped (only with ``on_stall="stop"``).
        duration: wall time of the move [s].
        commands: commands written (moves and queries).
    """

    stalled: tuple[str, ...]
    duration: float
    commands: int


class MotorState:
    """Host-side bookkeeping of one motor (mutable; the controller and its chunked moves
    share it)."""

    __slots__ = ("commanded", "direction", "exact", "idle", "outstanding", "recent", "slack")

    def __init__(self, bound_reads: int) -> None:
        self.commanded = 0  # sum of the steps sent since the zero [counts]
        self.outstanding = 0  # signed estimate of the steps not yet done
        self.direction = 0  # sign of the pending motion
        self.idle = True  # register confirmed at zero and nothing sent since
        self.exact = True  # False after a reset cut a move short, or a disturbance
        self.slack = 0  # extra steps a reading may show (the instant after a stop)
        # The last readings (magnitudes), each raised by the steps sent since it was taken.
        self.recent = [0] * bound_reads

    @property
    def position(self) -> int:
        return self.commanded - self.outstanding

    @property
    def bound(self) -> int:
        """Most steps that can be outstanding, as far as the readings vouch for."""
        return max(self.recent)

    @property
    def level(self) -> int:
        """The median of the last three readings: one garbled reading does not move it."""
        last = sorted(self.recent[-3:])
        return last[len(last) // 2]

    def sent(self, steps: int) -> None:
        self.recent = [r + abs(steps) for r in self.recent]

    def read(self, magnitude: int) -> None:
        self.recent = [*self.recent[1:], magnitude]

    def settle(self) -> None:
        """The register is known to be zero (confirmed, or after a reset)."""
        self.recent = [0] * len(self.recent)

    def at_rest(self) -> None:
        """The register was confirmed at zero: nothing is outstanding any more."""
        self.idle = True
        self.direction = 0
        self.settle()

    def require_idle(self, motor: str, what: str) -> MotorState:
        """This state, once the motor is known to be idle (else a :class:`RhinoError`)."""
        if not self.idle:
            raise RhinoError(f"cannot {what} motor {motor} while it moves; wait or stop it")
        return self
