"""``kinframe rhino status | home | move | goto | grip | session | emulate | replay``.

Every command but ``emulate`` and ``replay`` talks to a controller on ``--port PORT`` (any
pyserial URL), or, with ``--emulate``, starts the emulator on a fresh pseudo-terminal and talks
to it, so every command runs without the arm. Moves need a homed arm: ``move``, ``goto`` and
``grip`` home it first unless ``--resume`` continues from the journal of a cleanly closed
session. The commands that home or move the arm append their session to a journal,
``--journal PATH`` or :data:`~kinframe_hardware.journal.DEFAULT_JOURNAL` (``rhino.jsonl`` in
the current folder) by default, unless ``--no-journal``; ``replay`` turns its last session into
a trajectory for ``kinframe view``. Every move is checked against the workcell before a byte is
sent (``--scene FILE``, default the bundled table and keep-out box; ``--padding M``): a move
into an obstacle is refused in one line, and nothing moves. Errors are
:class:`~kinframe.KinframeError` subclasses: kinframe's ``main`` prints them as one line and
exits non-zero.

A command that drives the arm ends on SIGINT, SIGTERM, SIGHUP or SIGQUIT only after every motor
is stopped (``Q``) and the journal is closed, with exit status 128 + the signal number (130 for
Ctrl-C) and one line on stderr.
"""

from __future__ import annotations

import argparse
import math
import shlex
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from kinframe.cli.format import fmt_matrix, fmt_vector, parse_numbers, print_json

from .exceptions import RhinoError
from .journal import DEFAULT_JOURNAL

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``rhino`` command group to kinframe's sub-parsers."""
    rhino = sub.add_parser(
        "rhino",
        help="drive a Rhino XR arm on a Mark III controller (or its emulator)",
        description="Rhino XR arm on a Mark III controller over RS-232 (homework 9). Use "
        "--port PORT for a real controller or --emulate for the emulator.",
    )
    commands = rhino.add_subparsers(dest="rhino_command", metavar="COMMAND")
    commands.required = True
    common = _common_parser()

    p = commands.add_parser(
        "status", parents=[common], help="switches, host-kept counts, joints and tool pose"
    )
    # status moves nothing: it journals only when asked (or reads the default with --resume).
    p.set_defaults(handler=cmd_status, journal_by_default=False)

    p = commands.add_parser("home", parents=[common], help="home every axis")
    p.set_defaults(handler=cmd_home)

    p = commands.add_parser(
        "move", parents=[common], help="joint move (waist shoulder elbow wrist_pitch wrist_roll)"
    )
    p.add_argument(
        "q",
        nargs="+",
        metavar="Q",
        help="5 joint angles [rad, or deg with --deg], optionally the gripper opening [m]; "
        "pi/2 style allowed",
    )
    p.add_argument("--deg", action="store_true", help="joint angles in degrees")
    p.add_argument("--timeout", type=float, help="seconds for the move (default from its size)")
    p.set_defaults(handler=cmd_move)

    p = commands.add_parser(
        "goto", parents=[common], help="move the tool point to X Y Z [m] in the world frame"
    )
    p.add_argument("xyz", nargs=3, metavar="X", help="tool point in the world frame [m]")
    p.add_argument("--pitch", required=True, help="gripper pitch [rad, or deg with --deg]")
    p.add_argument("--roll", default="0", help="gripper roll [rad, or deg with --deg] (0)")
    p.add_argument("--deg", action="store_true", help="pitch and roll in degrees")
    p.add_argument("--timeout", type=float, help="seconds for the move (default from its size)")
    p.set_defaults(handler=cmd_goto)

    p = commands.add_parser("grip", parents=[common], help="open the gripper or close it")
    p.add_argument("action", choices=["open", "close"])
    p.set_defaults(handler=cmd_grip)

    p = commands.add_parser(
        "session",
        parents=[common],
        help="interactive prompt (jog, move, goto, grip, state, home; reads piped stdin too)",
    )
    p.add_argument("--deg", action="store_true", help="start with angles in degrees")
    p.add_argument("--no-home", action="store_true", help="do not home at the start")
    p.set_defaults(handler=cmd_session)

    p = commands.add_parser(
        "emulate",
        help="run the controller emulator on a pty (prints its path; Ctrl-C to stop)",
    )
    from .emulator.options import add_emulator_arguments

    add_emulator_arguments(p)
    p.set_defaults(handler=cmd_emulate)

    p = commands.add_parser(
        "replay",
        help="turn a session journal into a trajectory file for `kinframe view --trajectory`",
    )
    p.add_argument(
        "journal", type=Path, help=f"the session journal (JSON lines), e.g. {DEFAULT_JOURNAL}"
    )
    p.add_argument("--out", type=Path, required=True, help="trajectory file to write (.npz)")
    p.add_argument(
        "--session",
        default="last",
        metavar="ID",
        help="which session of the journal: 'last' (the last one that recorded a state; "
        "default), 'all', or a session id",
    )
    p.set_defaults(handler=cmd_replay)


def _scene_file(text: str) -> str:
    """``--scene FILE``; ``none`` is refused: a workcell without the table must be a file."""
    if text.strip().lower() in ("none", "off", "no", ""):
        raise argparse.ArgumentTypeError(
            "there is no --scene none: every move is checked against a workcell. To move "
            "without the table or the keep-out box, write a scene file without them (one with "
            "no [[obstacles]] is valid; self-collisions are always checked) and pass it, so "
            "the journal names it"
        )
    return text


def _common_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    where = common.add_argument_group("controller")
    target = where.add_mutually_exclusive_group()
    target.add_argument(
        "--port",
        help="pyserial URL of the controller: /dev/ttyUSB0, COM3, a pty path, socket://host:port",
    )
    target.add_argument(
        "--emulate", action="store_true", help="start the emulator on a fresh pty and use it"
    )
    where.add_argument(
        "--journal",
        metavar="PATH",
        help=f"session journal (JSON lines, appended); default {DEFAULT_JOURNAL} in the current "
        "folder for home, move, goto, grip and session (status: none)",
    )
    where.add_argument(
        "--no-journal", action="store_true", help="keep no journal (not with --resume)"
    )
    where.add_argument("--calibration", metavar="PATH", help="calibration file (JSON or TOML)")
    where.add_argument(
        "--resume",
        action="store_true",
        help=f"continue from the last state in --journal (default {DEFAULT_JOURNAL}; the arm "
        "must not have moved since)",
    )
    where.add_argument("--json", action="store_true", help="print the final state as JSON")
    cell = common.add_argument_group("workcell (every move is checked against it)")
    cell.add_argument(
        "--scene",
        type=_scene_file,
        metavar="FILE",
        help="scene file (TOML) of the obstacles; default: the bundled "
        "urdf/rhino_xr_workcell.toml (the table and a keep-out box). There is no 'none': to "
        "drop the table, write a scene file without it",
    )
    cell.add_argument(
        "--padding",
        type=float,
        metavar="M",
        help="clearance kept from obstacles and between links [m] (default: the scene's)",
    )
    link = common.add_argument_group("link and motion settings")
    link.add_argument("--baud", type=int, default=9600, help="baud rate (9600)")
    link.add_argument("--read-timeout", type=float, default=0.5, help="reply timeout [s] (0.5)")
    link.add_argument("--retries", type=int, default=3, help="retries of a bad reply (3)")
    link.add_argument("--echo", action="store_true", help="the controller echoes commands")
    link.add_argument(
        "--poll-interval", type=float, default=0.02, help="pause between register polls [s]"
    )
    link.add_argument(
        "--stall-time", type=float, default=0.5, help="no progress for this long = stall [s]"
    )
    emu = common.add_argument_group("emulator (with --emulate)")
    emu.add_argument("--emulator-rate", type=float, default=300.0, help="motor speed [steps/s]")
    emu.add_argument("--emulator-seed", type=int, default=0, help="seed of the emulated arm")
    emu.add_argument(
        "--emulator-args",
        default="",
        metavar="ARGS",
        help='more emulator options, e.g. "--stall E" '
        "(see python -m kinframe_hardware.emulator -h)",
    )
    emu.add_argument(
        "--emulator-dir", metavar="PATH", help="keep the emulator's log and state here"
    )
    return common


# -- sessions ----------------------------------------------------------------------------------
@contextmanager
def _open_arm(args: argparse.Namespace) -> Iterator:
    from .arm import RhinoArm
    from .controller import MotionSettings
    from .emulator.process import EmulatorProcess
    from .link import LinkSettings
    from .signals import SignalReceived

    if not args.emulate and not args.port:
        raise RhinoError("give the controller's port (--port /dev/ttyUSB0) or --emulate")
    if args.emulate and args.resume:
        raise RhinoError("--resume cannot be used with --emulate: a fresh emulator is not homed")
    if args.no_journal and args.resume:
        raise RhinoError("--resume continues from a journal: drop --no-journal")
    if args.no_journal and args.journal is not None:
        raise RhinoError("--journal PATH and --no-journal contradict each other: drop one")
    journal = _journal_path(args)
    link = LinkSettings(
        baudrate=args.baud, timeout=args.read_timeout, retries=args.retries, echo=args.echo
    )
    motion = MotionSettings(poll_interval=args.poll_interval, stall_time=args.stall_time)
    emulator = None
    try:
        if args.emulate:
            extra = shlex.split(args.emulator_args)
            emulator = EmulatorProcess(
                ["--rate", str(args.emulator_rate), "--seed", str(args.emulator_seed), *extra],
                workdir=args.emulator_dir,
            ).start()
            _note(args, f"emulator on {emulator.port} (log {emulator.log_path})")
            port = emulator.port
        else:
            port = args.port
        if journal is not None:
            _note(args, f"journal: {journal} (appended)")
        try:
            with RhinoArm(
                port,
                calibration=args.calibration,
                journal=journal,
                link=link,
                motion=motion,
                resume=args.resume,
                scene=args.scene,
                padding=args.padding,
            ) as arm:
                _note(args, f"workcell: {arm.guard.workcell}")
                yield arm
        except SignalReceived as exc:
            kept = f"; journal {journal}" if journal is not None else ""
            _last_words(f"kinframe: {exc}: every motor stopped (Q){kept}")
            raise  # a SystemExit: the status is 128 + the signal number
    finally:
        if emulator is not None:
            emulator.stop()


def _last_words(text: str) -> None:
    """One line on stderr, if there still is one (SIGHUP: the terminal may be gone)."""
    try:
        print(text, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def _journal_path(args: argparse.Namespace) -> str | None:
    """``--journal``, else the default journal for commands that home or move, else None."""
    if args.journal is not None:
        return args.journal
    if args.no_journal:
        return None
    if args.resume or getattr(args, "journal_by_default", True):
        return DEFAULT_JOURNAL
    return None


def _note(args: argparse.Namespace, text: str) -> None:
    if not args.json:
        print(text)


def _ensure_homed(arm, args: argparse.Namespace) -> None:
    if not arm.homed:
        _note(args, "homing first (the host must know where the arm is before it moves)")
        _print_homing(arm.home(), args)


def _print_homing(report, args: argparse.Namespace) -> None:
    for axis in report.axes:
        if axis.low == axis.high:  # the gripper: homed by closing to a stall, not by a switch
            how = f"closed to a stall at {axis.low}"
        else:
            how = f"switch band {axis.low}..{axis.high}"
        _note(
            args,
            f"homed {axis.motor} ({axis.joint}): {how}, zero at {axis.zero} counts from the "
            f"start" + (" (met an end stop)" if axis.reversed else ""),
        )


def _print_state(arm, state, args: argparse.Namespace, extra: dict | None = None) -> None:
    from .collision_guard import posture_note

    contacts = arm.collisions() if state.homed else []
    if args.json:
        pairs = {"collisions": [str(c) for c in contacts]} if contacts else {}
        print_json({**state.to_dict(), **(extra or {}), **pairs})
        return
    for key, value in (extra or {}).items():
        print(f"{key}: {value}")
    if contacts:
        print(f"WARNING {posture_note(contacts)}")
    counts = " ".join(f"{m}={n}" for m, n in state.counts.items())
    print(f"counts: {counts}" + ("" if state.homed else "  (NOT homed: from power-up)"))
    if not state.exact:
        off = " ".join(f"{m}=±{n}" for m, n in state.count_bounds.items() if n)
        print(
            f"  some counts are estimates (a reset cut a move short, or the line was disturbed; "
            f"off by up to {off}): "
            f"moves keep that margin from every limit until the arm is homed"
        )
    joints = ", ".join(f"{name} {value:.4f}" for name, value in state.joints.items())
    print(f"joints [rad, gripper m]: {joints}")
    print(f"tool position [m]: {fmt_vector(state.position, 4)}")
    print("T_world_tool =")
    print(fmt_matrix(state.T_world_tool, digits=4))


def _angles(values: list[str], what: str, degrees: bool, count: int) -> list[float]:
    numbers = parse_numbers(values, what)
    if degrees:
        numbers = [math.radians(v) if i < count else v for i, v in enumerate(numbers)]
    return numbers


# -- commands ----------------------------------------------------------------------------------
def cmd_status(args: argparse.Namespace) -> int:
    with _open_arm(args) as arm:
        closed = arm.switches()
        state = arm.state()
        switches = " ".join(f"{m}={'closed' if c else 'open'}" for m, c in closed.items())
        _print_state(arm, state, args, {"port": arm.port, "switches": switches})
    return 0


def cmd_home(args: argparse.Namespace) -> int:
    with _open_arm(args) as arm:
        _print_homing(arm.home(), args)
        _print_state(arm, arm.state(), args)
    return 0


def cmd_move(args: argparse.Namespace) -> int:
    q = _angles(args.q, "move", args.deg, 5)
    if len(q) not in (5, 6):
        raise RhinoError(
            f"move takes 5 joint angles (waist shoulder elbow wrist_pitch wrist_roll) and "
            f"optionally the gripper opening [m]; got {len(q)} values"
        )
    with _open_arm(args) as arm:
        arm.check_target(q)  # refuse before homing moves anything
        _ensure_homed(arm, args)
        _print_state(arm, arm.move_joints(q, args.timeout), args)
    return 0


def cmd_goto(args: argparse.Namespace) -> int:
    position = parse_numbers(args.xyz, "goto")
    pitch, roll = _angles([args.pitch, args.roll], "--pitch/--roll", args.deg, 2)
    with _open_arm(args) as arm:
        arm.solve(position, pitch, roll)  # refuse an unreachable target before homing
        _ensure_homed(arm, args)
        _print_state(arm, arm.move_to(position, pitch, roll, args.timeout), args)
    return 0


def cmd_grip(args: argparse.Namespace) -> int:
    with _open_arm(args) as arm:
        _ensure_homed(arm, args)
        _print_state(arm, arm.grip(args.action), args)
    return 0


def cmd_session(args: argparse.Namespace) -> int:
    from kinframe.cli import EXIT_ERROR

    from .shell import HELP, RhinoShell

    interactive = sys.stdin.isatty()
    with _open_arm(args) as arm:
        shell = RhinoShell(arm, degrees=args.deg)
        if interactive:
            print(HELP)
        if not args.no_home and not arm.homed:
            shell.execute("home")
        failed = shell.run(_prompt_lines() if interactive else sys.stdin)
    if failed:
        print(f"{failed} command(s) refused", file=sys.stderr)
        return EXIT_ERROR
    return 0


def _prompt_lines() -> Iterator[str]:
    while True:
        try:
            yield input("rhino> ")
        except EOFError:
            print()
            return


def cmd_replay(args: argparse.Namespace) -> int:
    from .calibration import JOINTS
    from .journal import read_journal, state_trajectory

    session = None if args.session == "all" else args.session
    t, Q = state_trajectory(read_journal(args.journal), session=session)
    out = args.out if args.out.suffix == ".npz" else args.out.with_suffix(".npz")
    # The columns are named: `kinframe view` matches them to the joints it does not hold.
    np.savez(out, t=t, q=Q, joint_names=np.array(JOINTS))
    which = {None: "every session", "last": "the last session"}.get(session, f"session {session}")
    print(f"{len(t)} states over {t[-1]:.2f} s ({which} of {args.journal}) written to {out}")
    print(f"play them back with: kinframe view rhino_xr --trajectory {out}")
    return 0


def cmd_emulate(args: argparse.Namespace) -> int:
    from .emulator.options import settings_from_args
    from .emulator.server import ServeOptions, serve

    try:
        settings, faults = settings_from_args(args)
    except ValueError as exc:
        raise RhinoError(f"emulator: {exc}") from None
    print(
        "Rhino XR emulator: open the pty path below as the serial port (Ctrl-C stops it)",
        file=sys.stderr,
    )
    files = ServeOptions(link=args.link, log=args.log, state=args.state, parent=args.parent)
    return serve(settings, faults, files)
