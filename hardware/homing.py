"""Homing: find each axis's home switch band and put the zero at its middle (PROTOCOL.md).

Homework 9: "home the robot — move it to a landmark in joint space defined where all the
microswitches are closed". Each home switch is closed over a band of travel, so the robust
procedure, per axis in the manufacturer's order (shoulder E, elbow D, wrist roll B, wrist flex C,
waist F), is:

1. step about 20 counts at a time until the switch closes, within a search window around the
   starting position; a stall (the error register stops draining) is an end stop: reverse;
2. find both edges of the closed band with fine steps;
3. move to the middle of the band and make it the zero.

One reply byte decides nothing: a garbled switch reply is as likely to read closed as open,
and a zero set on it is silently wrong. So every switch state is believed only after
``confirm_reads`` identical readings in a row; every edge is re-verified by stepping back
across it until the switch closes again and approaching it once more (it must repeat); and the
band's width must lie in the plausible range [``min_band``, ``max_band``]. PROTOCOL.md gives no
width, but its search steps "about 20 counts" until the switch closes, which finds every band
only if no band is narrower than that step: ``min_band`` defaults to 20 counts, and
``coarse_step`` may not exceed it. ``max_band`` (200 counts, a stuck switch beyond) is the
upper end. Anything else fails loudly: a disturbed controller, a band cut by an end stop,
readings that never agree.

The gripper (A) has only one useful edge: close it to a stall, open it a fixed number of
counts (the calibration's gripper offset), and zero there. A switch never found, or a motor
stalling both ways, raises :class:`~kinframe_hardware.exceptions.HomingError`; the caller (a
:class:`~kinframe_hardware.arm.RhinoArm` session) then stops every motor.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from types import MappingProxyType

from .calibration import Calibration, JointCalibration
from .controller import MarkIIIController
from .exceptions import HomingError, RhinoError
from .journal import Journal

__all__ = ["DEFAULT_SEARCH_WINDOWS", "AxisHoming", "HomingReport", "HomingSettings", "home_arm"]

#: Search windows [Mark III counts] either side of the start: PROTOCOL.md's values for a modern
#: controller replacement (4× counts: F ±450, E ±280, D ±320, C ±300, B ±380), divided by 4.
DEFAULT_SEARCH_WINDOWS: Mapping[str, int] = MappingProxyType(
    {"F": 112, "E": 70, "D": 80, "C": 75, "B": 95}
)


@dataclass(frozen=True)
class HomingSettings:
    """Homing parameters.

    Attributes:
        order: the arm motors in homing order (PROTOCOL.md: E, D, B, C, F); the gripper follows.
        coarse_step: counts per step while looking for the switch (about 20); smaller than the
            narrowest switch band, or the band could be stepped over.
        edge_step: counts per step while locating the band's edges (the zero's resolution).
        search_window: counts either side of the start to search, per motor.
        first_direction: +1 or −1, the direction searched first.
        min_band: the narrowest plausible switch band [counts] (20: PROTOCOL.md's search
            step, which could step over anything narrower); a narrower band found is a
            misreading and homing fails.
        max_band: a switch closed over more counts than this is stuck closed.
        confirm_reads: identical switch readings in a row that make a switch state believed.
        max_reads: switch readings after which homing gives up if they never agree.
        edge_hysteresis: counts the switch may stay open when stepping back across an edge
            before it closes again (a real microswitch's hysteresis).
        edge_attempts: approaches of an edge; two in a row must find it at the same count.
        gripper: home the gripper after the arm.
        gripper_close_travel: counts the gripper may close before it must have stalled.
    """

    order: tuple[str, ...] = ("E", "D", "B", "C", "F")
    coarse_step: int = 20
    edge_step: int = 1
    search_window: Mapping[str, int] = field(default_factory=lambda: DEFAULT_SEARCH_WINDOWS)
    first_direction: int = 1
    min_band: int = 20
    max_band: int = 200
    confirm_reads: int = 3
    max_reads: int = 12
    edge_hysteresis: int = 3
    edge_attempts: int = 3
    gripper: bool = True
    gripper_close_travel: int = 150

    def __post_init__(self) -> None:
        if self.coarse_step < 1 or self.edge_step < 1 or self.edge_step > self.coarse_step:
            raise RhinoError("homing steps must satisfy 1 ≤ edge_step ≤ coarse_step [counts]")
        if self.first_direction not in (1, -1):
            raise RhinoError(f"first_direction must be 1 or -1, got {self.first_direction}")
        missing = [m for m in self.order if m not in self.search_window]
        if missing:
            raise RhinoError(f"no search window for motor(s) {', '.join(missing)}")
        if any(w < self.coarse_step for w in self.search_window.values()):
            raise RhinoError("every search window must be at least one coarse step")
        if self.max_band < 1 or self.gripper_close_travel < 1:
            raise RhinoError("max_band and gripper_close_travel must be positive [counts]")
        if not self.coarse_step <= self.min_band <= self.max_band:
            raise RhinoError(
                f"homing needs coarse_step ≤ min_band ≤ max_band [counts] (a search step wider "
                f"than the narrowest band could step over it), got {self.coarse_step}, "
                f"{self.min_band}, {self.max_band}"
            )
        if not 1 <= self.confirm_reads <= self.max_reads:
            raise RhinoError("homing needs 1 ≤ confirm_reads ≤ max_reads")
        if self.edge_hysteresis < 0 or self.edge_attempts < 2:
            raise RhinoError("edge_hysteresis must be ≥ 0 and edge_attempts ≥ 2")
        object.__setattr__(self, "search_window", MappingProxyType(dict(self.search_window)))


@dataclass(frozen=True)
class AxisHoming:
    """How one axis was homed (counts relative to where it started).

    Attributes:
        motor: motor letter; joint: URDF joint name.
        low, high: the edges of the closed band (the gripper: its closed stall, twice).
        zero: the count that became the zero (the middle of the band).
        reversed: an end stop was met during the search.
    """

    motor: str
    joint: str
    low: int
    high: int
    zero: int
    reversed: bool = False

    @property
    def width(self) -> int:
        """Counts over which the switch is closed (+1: both edges are closed positions)."""
        return self.high - self.low + 1


@dataclass(frozen=True)
class HomingReport:
    """Every axis's homing result, in the order homed."""

    axes: tuple[AxisHoming, ...]

    def axis(self, motor: str) -> AxisHoming:
        for a in self.axes:
            if a.motor == motor:
                return a
        raise KeyError(motor)


def home_arm(
    controller: MarkIIIController,
    calibration: Calibration,
    settings: HomingSettings | None = None,
    journal: Journal | None = None,
) -> HomingReport:
    """Home every arm axis (and the gripper), leaving each at its zero.

    Raises:
        HomingError: a switch was not found, a motor stalls both ways, the gripper never
            stalls, the readings do not confirm an edge or give an implausible band, or the
            controller was disturbed while homing. The motors are left as they are: the
            caller stops them.
    """
    settings = settings or HomingSettings()
    journal = journal or controller.journal
    results = []
    before = len(controller.disturbances)
    for motor in settings.order:
        axis = _Axis(controller, motor, calibration.joint(motor).joint, settings, before)
        results.append(_record(journal, _home_axis(axis)))
    if settings.gripper:
        gripper = calibration.joint("gripper")
        axis = _Axis(controller, gripper.motor, "gripper", settings, before)
        results.append(_record(journal, _home_gripper(axis, gripper)))
    return HomingReport(tuple(results))


def _record(journal: Journal, result: AxisHoming) -> AxisHoming:
    journal.record("home", **asdict(result))
    return result


@dataclass(frozen=True)
class _Axis:
    """One motor being homed: its moves and switch readings, and the errors that name it.

    Attributes:
        controller: the driver.
        motor: the motor letter.
        joint: its joint's name (for messages).
        settings: the homing parameters.
        before: how many disturbances the controller had seen when homing began.
    """

    controller: MarkIIIController
    motor: str
    joint: str
    settings: HomingSettings
    before: int

    @property
    def position(self) -> int:
        return self.controller.position(self.motor)

    def step(self, target: int) -> bool:
        """Move to a host count; True if it got there, False if it stalled (and was stopped)."""
        result = self.controller.run({self.motor: target}, on_stall="stop")
        return self.motor not in result.stalled

    def closed(self) -> bool:
        """The switch state, believed once ``confirm_reads`` readings in a row agree."""
        confirm, most = self.settings.confirm_reads, self.settings.max_reads
        readings: list[bool] = []
        while len(readings) < most:
            readings.append(self.controller.switch_closed(self.motor))
            last = readings[-confirm:]
            if len(last) == confirm and len(set(last)) == 1:
                return last[0]
        shown = "".join("c" if r else "o" for r in readings)
        raise self.fail(
            f"the home switch never read the same {confirm} times in a row in {most} readings "
            f"at count {self.position} ({shown}: c closed, o open); check the cable (a noisy "
            f"link) and the switch"
        )

    def fail(self, problem: str) -> HomingError:
        return HomingError(self.motor, self.joint, problem)

    def set_zero(self) -> None:
        """Zero the motor here, unless the controller may have done what the host did not ask."""
        seen = self.controller.disturbances
        if len(seen) > self.before:
            raise self.fail(
                f"the controller was disturbed while homing ({seen[self.before]}); the zero "
                f"would not be trustworthy: home again"
            )
        self.controller.set_zero(self.motor)


def _home_axis(axis: _Axis) -> AxisHoming:
    settings = axis.settings
    start = axis.position
    reversed_ = _search(axis, start)
    low, high = _band(axis, start)
    band = f"{low - start}..{high - start} counts from the start"
    width = high - low + 1
    if not settings.min_band <= width <= settings.max_band:
        raise axis.fail(
            f"the switch band ({band}) is {width} counts wide, outside the plausible "
            f"{settings.min_band}..{settings.max_band}: a misreading, or a switch out of "
            f"adjustment; check the cable and the switch"
        )
    zero = (low + high) // 2
    if not axis.step(zero):
        raise axis.fail("the motor stalls moving to the middle of the band")
    if not axis.closed():
        raise axis.fail(f"the home switch reads open at the middle of its band ({band})")
    axis.set_zero()
    return AxisHoming(axis.motor, axis.joint, low - start, high - start, zero - start, reversed_)


def _search(axis: _Axis, start: int) -> bool:
    """Step out from ``start`` until the switch closes, the first direction first; True when an
    end stop turned the search round."""
    settings = axis.settings
    window = settings.search_window[axis.motor]
    found = axis.closed()
    stalls = 0
    for direction in (settings.first_direction, -settings.first_direction):
        if found:
            break
        # The span between here and the start has been seen open already: go straight back.
        if axis.position != start and not axis.step(start):
            raise axis.fail("the motor stalls on its way back to the start")
        found, stalled = _sweep(axis, start + direction * window, direction)
        stalls += stalled
    if found:
        return stalls > 0
    if stalls == 2:
        raise axis.fail(
            "the motor stalls in both directions before the home switch closes (a stuck "
            "motor, or end stops inside the search window); check the joint moves freely"
        )
    raise axis.fail(
        f"the home switch never closed within ±{window} counts of the start (searched in "
        f"{settings.coarse_step}-count steps both ways); check the switch and its wiring, or "
        f"move the joint near home and widen the search window"
    )


def _sweep(axis: _Axis, limit: int, direction: int) -> tuple[bool, bool]:
    """Coarse steps toward ``limit`` until the switch closes: (closed, an end stop was met)."""
    while axis.position != limit:
        target = axis.position + direction * axis.settings.coarse_step
        target = min(target, limit) if direction > 0 else max(target, limit)
        if not axis.step(target):
            return axis.closed(), True  # an end stop: the caller searches the other way
        if axis.closed():
            return True, False
    return False, False


def _band(axis: _Axis, start: int) -> tuple[int, int]:
    """Both edges of the closed band around the current position (inside it)."""
    inside = axis.position
    high, high_stalled = _edge(axis, inside, +1)
    if not axis.step(inside):
        raise axis.fail("the motor stalls inside the switch band")
    low, low_stalled = _edge(axis, inside, -1)
    band = f"{low - start}..{high - start} counts from the start"
    if high_stalled and low_stalled:
        raise axis.fail(
            f"the motor stalls in both directions inside the switch band ({band}); check the "
            f"joint moves freely"
        )
    if high_stalled or low_stalled:
        raise axis.fail(
            f"the switch band ({band}) ends at an end stop, so its middle is unknown; check the "
            f"switch and the end stop"
        )
    return low, high


def _edge(axis: _Axis, inside: int, direction: int) -> tuple[int, bool]:
    """The last closed position from ``inside`` going ``direction``, and whether an end stop
    (a stall) ended the band there rather than the switch opening.

    An edge counts once two approaches in a row find it at the same count: after each, the
    motor steps back across the edge until the switch closes again (within
    ``edge_hysteresis`` counts) and approaches it once more.
    """
    settings = axis.settings
    step = direction * settings.edge_step
    found: int | None = None
    closed_at = inside
    for _ in range(settings.edge_attempts):
        last_closed = closed_at
        while True:
            if abs(last_closed - inside) > settings.max_band:
                raise axis.fail(
                    f"the home switch stays closed over more than {settings.max_band} counts "
                    f"(stuck closed?); check the switch"
                )
            if not axis.step(last_closed + step):
                return axis.position, True  # the band ends at an end stop
            if not axis.closed():
                break
            last_closed += step
        if found == last_closed:
            return last_closed, False
        found = last_closed
        closed_at = _step_back(axis, last_closed, step)
    raise axis.fail(
        f"the edge of the switch band is not found at the same count twice in a row in "
        f"{settings.edge_attempts} approaches (a bouncing switch or a noisy link); check the "
        f"switch and the cable"
    )


def _step_back(axis: _Axis, edge: int, step: int) -> int:
    """Step back across the edge at ``edge`` until the switch closes again; where it did."""
    hysteresis = axis.settings.edge_hysteresis
    closed_at = edge + step
    for _ in range(hysteresis + 1):
        closed_at -= step
        if not axis.step(closed_at):
            raise axis.fail(f"the motor stalls stepping back across the edge at {edge}")
        if axis.closed():
            return closed_at
    raise axis.fail(
        f"the home switch does not close again within {hysteresis + 1} counts of its edge when "
        f"stepping back across it; check the switch"
    )


def _home_gripper(axis: _Axis, gripper: JointCalibration) -> AxisHoming:
    settings = axis.settings
    start = axis.position
    close = -gripper.sign  # counts towards a smaller opening
    if axis.step(start + close * settings.gripper_close_travel):
        raise axis.fail(
            f"the gripper closed {settings.gripper_close_travel} counts without stalling "
            f"(is motor {axis.motor} connected, or the jaws blocked open?)"
        )
    closed = axis.position
    # The home opening: the calibration's offset (the opening at count 0) in counts.
    open_counts = round(abs(gripper.offset) * gripper.counts_per_unit)
    zero = closed - close * open_counts
    if not axis.step(zero):
        raise axis.fail("the gripper stalls while opening to its home")
    axis.set_zero()
    return AxisHoming(axis.motor, "gripper", closed - start, closed - start, zero - start, False)
