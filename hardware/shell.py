"""The interactive Rhino prompt of ``kinframe rhino session`` (also reads piped commands).

One command per line; ``help`` lists them. A command that is refused (outside the soft limits,
unreachable, into an obstacle of the workcell, not homed, mistyped) prints one ``error:`` line
and the session goes on (nothing was sent); a hardware
fault (lost link, stall, failed homing) ends the session, after the arm has stopped all motors.
"""

from __future__ import annotations

import math
import shlex
import sys
from collections.abc import Callable, Iterable
from typing import IO

import numpy as np

from kinframe.cli.format import fmt_matrix, fmt_vector, parse_numbers
from kinframe.exceptions import ConfigurationError

from .arm import GRIP_ACTIONS, REFUSALS, ArmState, RhinoArm
from .calibration import JOINTS
from .collision_guard import posture_note
from .exceptions import RhinoError

__all__ = ["HELP", "RhinoShell", "ShellError"]

HELP = """\
commands (angles in the current units, rad by default; positions in metres):
  state                    host-kept counts, joint values and tool position
  fk                       tool pose T_world_tool (4x4)
  switches                 home switches (closed / open)
  home                     home every axis
  move Q1 Q2 Q3 Q4 Q5 [G]  joint move: waist shoulder elbow wrist_pitch wrist_roll [gripper m]
  jog JOINT DELTA          move one joint (name or motor letter) by DELTA
  goto X Y Z PITCH [ROLL]  tool point in the world frame [m], gripper pitch and roll
  grip open|close          open the gripper, or close it to a stall
  stop [MOTOR]             stop one motor, or every motor (Q)
  units deg|rad            units of angles typed and printed
  help                     this list
  quit                     end the session"""


class ShellError(RhinoError):
    """A mistyped session command."""


#: Errors after which the session goes on: nothing was sent.
REFUSED: tuple[type[Exception], ...] = (ShellError, *REFUSALS)


class RhinoShell:
    """Runs session commands against an open :class:`~kinframe_hardware.arm.RhinoArm`.

    Args:
        arm: the open session.
        out: where results are printed.
        degrees: start with angles in degrees.
    """

    def __init__(self, arm: RhinoArm, out: IO[str] | None = None, degrees: bool = False) -> None:
        self.arm = arm
        self.out = out or sys.stdout
        self.degrees = degrees
        self.failed = 0
        self._commands: dict[str, Callable[[list[str]], bool | None]] = {
            "help": self._help,
            "state": self._state,
            "status": self._state,
            "fk": self._fk,
            "switches": self._switches,
            "home": self._home,
            "move": self._move,
            "jog": self._jog,
            "goto": self._goto,
            "grip": self._grip,
            "stop": self._stop,
            "units": self._units,
            "quit": self._quit,
            "exit": self._quit,
        }

    # -- driving ----------------------------------------------------------------------------------
    def run(self, lines: Iterable[str]) -> int:
        """Execute lines until ``quit`` or the end of input. Returns the number refused."""
        for line in lines:
            if not self.execute(line):
                break
        return self.failed

    def execute(self, line: str) -> bool:
        """Execute one line; False once the session should end."""
        text = line.split("#", 1)[0].strip()
        if not text:
            return True
        try:
            words = shlex.split(text)
        except ValueError as exc:
            return self._refused(ShellError(f"cannot parse {text!r}: {exc}"))
        name, args = words[0].lower(), words[1:]
        handler = self._commands.get(name)
        try:
            if handler is None:
                raise ShellError(f"unknown command {name!r}; type 'help' for the list")
            return handler(args) is not False
        except REFUSED as exc:
            return self._refused(exc)

    def _refused(self, exc: Exception) -> bool:
        self.failed += 1
        self._print(f"error: {exc}")
        return True

    def _print(self, text: str) -> None:
        self.out.write(text + "\n")
        self.out.flush()

    # -- units ----------------------------------------------------------------------------------
    def _angles_in(self, values: list[float], count: int) -> list[float]:
        """Typed angles → radians (the first ``count`` values are angles)."""
        if not self.degrees:
            return values
        return [math.radians(v) if i < count else v for i, v in enumerate(values)]

    def _show_q(self, q: np.ndarray) -> str:
        angles = np.degrees(q[:-1]) if self.degrees else q[:-1]
        unit = "deg" if self.degrees else "rad"
        parts = [f"{name}={v:.4f}" for name, v in zip(JOINTS[:-1], angles, strict=True)]
        return f"{' '.join(parts)} [{unit}] gripper={q[-1]:.4f} [m]"

    def _numbers(self, args: list[str], what: str, low: int, high: int) -> list[float]:
        try:
            values = parse_numbers(args, what)
        except ConfigurationError as exc:  # the parser's only error: a mistyped number
            raise ShellError(str(exc)) from None
        if not low <= len(values) <= high:
            expected = f"{low}" if low == high else f"{low} to {high}"
            raise ShellError(f"{what} takes {expected} numbers, got {len(values)}")
        return values

    def _joint(self, name: str):
        """A joint's calibration entry by name or motor letter (a typo is refused)."""
        try:
            return self.arm.calibration.joint(name if len(name) > 1 else name.upper())
        except RhinoError as exc:
            raise ShellError(str(exc)) from None

    def _report(self, state: ArmState) -> None:
        homed = "" if state.homed else " (NOT homed: counts from the power-up position)"
        exact = (
            ""
            if state.exact
            else " (estimate: a reset cut a move short, or the line was disturbed; moves keep "
            "a margin from the limits until homed)"
        )
        counts = " ".join(f"{m}={n}" for m, n in state.counts.items())
        self._print(f"counts {counts}{homed}{exact}")
        self._print(f"q      {self._show_q(state.q)}")
        self._print(f"tool   {fmt_vector(state.position, 4)} [m]")
        contacts = self.arm.collisions() if state.homed else []
        if contacts:
            self._print(f"WARNING {posture_note(contacts)}")

    # -- commands -------------------------------------------------------------------------------
    def _help(self, args: list[str]) -> None:
        self._print(HELP)

    def _state(self, args: list[str]) -> None:
        self._report(self.arm.state())

    def _fk(self, args: list[str]) -> None:
        state = self.arm.state()
        self._print("T_world_tool =")
        self._print(fmt_matrix(state.T_world_tool, digits=4))

    def _switches(self, args: list[str]) -> None:
        closed = self.arm.switches()
        self._print(" ".join(f"{m}={'closed' if c else 'open'}" for m, c in closed.items()))

    def _home(self, args: list[str]) -> None:
        report = self.arm.home()
        for axis in report.axes:
            self._print(
                f"homed {axis.motor} ({axis.joint}): band {axis.low}..{axis.high}, "
                f"zero at {axis.zero} counts from the start"
            )
        self._report(self.arm.state())

    def _move(self, args: list[str]) -> None:
        values = self._angles_in(self._numbers(args, "move", 5, 6), 5)
        self._report(self.arm.move_joints(values))

    def _jog(self, args: list[str]) -> None:
        if len(args) != 2:
            raise ShellError("jog takes a joint (name or motor letter) and a delta")
        entry = self._joint(args[0])
        (delta,) = self._numbers(args[1:], "jog", 1, 1)
        if self.degrees and not entry.prismatic:
            delta = math.radians(delta)
        self._report(self.arm.jog(entry.joint, delta))

    def _goto(self, args: list[str]) -> None:
        values = self._numbers(args, "goto", 4, 5)
        x, y, z, pitch, *rest = values
        roll = rest[0] if rest else 0.0
        if self.degrees:
            pitch, roll = math.radians(pitch), math.radians(roll)
        self._report(self.arm.move_to([x, y, z], pitch, roll))

    def _grip(self, args: list[str]) -> None:
        if len(args) != 1 or args[0] not in GRIP_ACTIONS:
            raise ShellError("grip takes 'open' or 'close'")
        self._report(self.arm.grip(args[0]))

    def _stop(self, args: list[str]) -> None:
        if len(args) > 1:
            raise ShellError("stop takes at most one motor")
        if args:
            self._report(self.arm.stop(self._joint(args[0]).motor))
        else:
            self._report(self.arm.stop_all())

    def _units(self, args: list[str]) -> None:
        if len(args) != 1 or args[0] not in ("deg", "rad"):
            raise ShellError("units takes 'deg' or 'rad'")
        self.degrees = args[0] == "deg"
        self._print(f"angles in {args[0]}")

    def _quit(self, args: list[str]) -> bool:
        return False
