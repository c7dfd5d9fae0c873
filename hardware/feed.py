"""Chunked moves of the Mark III (:meth:`MarkIIIController.run
<kinframe_hardware.controller.MarkIIIController.run>`).

Each motor's travel is sent in chunks of at most one command's range, keeping at most
``max_outstanding`` steps outstanding and topping up as the register drains; a motor whose
register stops draining for ``stall_time`` is stalled. Progress is judged on the median of the
last readings and room on the register bound, so that one garbled reading neither hides a stall
nor lets the register be filled past what one reply byte can report.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .exceptions import MotionTimeoutError, StallError
from .motion import MotorState, RunResult
from .protocol import check_motor

if TYPE_CHECKING:
    from .controller import MarkIIIController

__all__ = ["ChunkedMoves"]


@dataclass
class _Feed:
    """One motor's part of a chunked move (mutable).

    Attributes:
        rest: steps of its travel not sent yet.
        progress: when its register last drained [s, monotonic].
        zeros: zero readings in a row since the whole travel was sent.
        stalled: it stalled and was stopped.
    """

    rest: int
    progress: float
    zeros: int = 0
    stalled: bool = False


class ChunkedMoves:
    """The chunked moves of one controller.

    Args:
        controller: sends the moves, reads the registers and stops stalled motors.
        motors: the controller's bookkeeping of each motor (shared, not copied).
    """

    def __init__(self, controller: MarkIIIController, motors: Mapping[str, MotorState]) -> None:
        self.controller = controller
        self._motors = motors

    def run(self, targets: Mapping[str, int], timeout: float | None, on_stall: str) -> RunResult:
        """Move motors to host counts ``targets`` together and wait until they finish (see
        :meth:`MarkIIIController.run <kinframe_hardware.controller.MarkIIIController.run>`)."""
        controller, motion = self.controller, self.controller.motion
        start = time.monotonic()
        commands0 = controller.commands
        travel = self._travel(targets)
        if timeout is None:
            timeout = motion.default_timeout(max((abs(d) for d in travel.values()), default=0))
        deadline = start + timeout
        active = {motor: _Feed(rest, start) for motor, rest in travel.items()}
        stalled: list[str] = []
        while active:
            for motor, feed in active.items():
                self._top_up(motor, feed)
            if motion.poll_interval:
                time.sleep(motion.poll_interval)
            now = time.monotonic()
            for motor, feed in list(active.items()):
                if self._poll(motor, feed, now, on_stall):
                    del active[motor]
                    if feed.stalled:
                        stalled.append(motor)
            if active and time.monotonic() > deadline:
                pending = {
                    m: abs(self._motors[m].outstanding) + abs(f.rest) for m, f in active.items()
                }
                raise MotionTimeoutError(timeout, pending)
        return RunResult(tuple(stalled), time.monotonic() - start, controller.commands - commands0)

    def _travel(self, targets: Mapping[str, int]) -> dict[str, int]:
        """The steps each motor must travel to its target (motors already there left out)."""
        travel: dict[str, int] = {}
        for motor, target in targets.items():
            letter = check_motor(motor)
            state = self._motors[letter].require_idle(letter, "move")
            delta = int(target) - state.commanded
            if delta:
                travel[letter] = delta
        return travel

    def _budget(self, positive: bool) -> int:
        """The most steps of one direction that may be outstanding."""
        budget = self.controller.motion.max_outstanding
        protocol = self.controller.protocol
        if positive or protocol.outstanding != "signed":
            return budget
        return min(budget, -protocol.min_outstanding)  # a negative register reads ≥ −32

    def _top_up(self, motor: str, feed: _Feed) -> None:
        """Send the next chunk of ``motor``'s travel once enough of it fits in the budget."""
        if not feed.rest:
            return
        forward = feed.rest > 0
        # The bound, not the last reading: a garbled low reading must not let the register be
        # filled past what one reply byte can report.
        room = self._budget(forward) - self._motors[motor].bound
        if room >= min(self.controller.motion.top_up, abs(feed.rest)):
            protocol = self.controller.protocol
            one_command = protocol.step_max if forward else -protocol.step_min
            chunk = min(abs(feed.rest), room, one_command)
            chunk = chunk if forward else -chunk
            self.controller.send_move(motor, chunk)
            feed.rest -= chunk
            feed.zeros = 0

    def _poll(self, motor: str, feed: _Feed, now: float, on_stall: str) -> bool:
        """Read ``motor``'s register once; True when the motor leaves the run (its move is
        confirmed done, or it stalled and was stopped)."""
        controller, motion = self.controller, self.controller.motion
        state = self._motors[motor]
        # Progress is the median of the last readings going down, not one reading below the
        # last: a garbled low reading must not hide a stall.
        before = state.level
        value = controller.read_outstanding(motor)
        if state.level < before or value == 0:
            feed.progress = now
        if value == 0 and feed.rest == 0:
            feed.zeros += 1
            if feed.zeros < motion.idle_reads:
                return False
            state.at_rest()
            return True
        feed.zeros = 0
        stuck = now - feed.progress
        if not value or stuck <= motion.stall_time:
            return False
        controller.journal.record(
            "event", what="stall", motor=motor, outstanding=value, stuck=stuck
        )
        if on_stall == "raise":
            raise StallError(motor, abs(value), stuck)
        controller.stop(motor, stalled=True)
        feed.rest = 0
        feed.stalled = True
        return True
