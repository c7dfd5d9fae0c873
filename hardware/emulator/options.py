"""Command-line options of the emulator, shared by ``python -m kinframe_hardware.emulator`` and
``kinframe rhino emulate``."""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from ..protocol import MOTORS, ProtocolSettings
from .model import REPLY_KINDS, EmulatorSettings, FaultSettings

__all__ = ["add_emulator_arguments", "main", "settings_from_args"]


def _motor_values(text: str, what: str, pair: bool = False) -> dict:
    """``"B=60,E=-10"`` → ``{"B": 60, "E": -10}``; with ``pair``, ``"B=-20:70"`` → (−20, 70)."""
    out: dict = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        motor, sep, value = item.partition("=")
        motor = motor.strip().upper()
        if not sep or motor not in MOTORS:
            raise argparse.ArgumentTypeError(f"{what}: expected MOTOR=VALUE (A–H), got {item!r}")
        try:
            if pair:
                low, high = value.split(":")
                out[motor] = (int(low), int(high))
            else:
                out[motor] = int(value)
        except ValueError:
            form = "LOW:HIGH" if pair else "an integer"
            raise argparse.ArgumentTypeError(f"{what}: {item!r} needs {form} counts") from None
    return out


def _motors(text: str) -> str:
    letters = "".join(text.upper().replace(",", "").split())
    bad = [m for m in letters if m not in MOTORS]
    if bad:
        raise argparse.ArgumentTypeError(f"unknown motor(s) {''.join(bad)}: motors are A–H")
    return letters


def _garbles(text: str) -> dict[tuple[str, int], int]:
    """``"switches:1=0x20,query:3=0x21"`` → ``{("switches", 1): 0x20, ("query", 3): 0x21}``."""
    out: dict[tuple[str, int], int] = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        where, sep, byte = item.partition("=")
        kind, colon, n = where.partition(":")
        try:
            if not (sep and colon) or kind not in REPLY_KINDS:
                raise ValueError
            out[(kind, int(n))] = int(byte, 0)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"--garble-at: expected KIND:N=BYTE with KIND query or switches, e.g. "
                f"switches:1=0x20; got {item!r}"
            ) from None
    return out


def _probability(text: str) -> float:
    value = float(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"a probability is in [0, 1], got {text}")
    return value


def _add_motor_values(p: argparse.ArgumentParser, flag: str, help: str, pair: bool = False) -> None:
    """An option of per-motor counts (:func:`_motor_values`), empty by default."""
    p.add_argument(
        flag,
        type=lambda text: _motor_values(text, flag, pair=pair),
        default={},
        metavar="M=LO:HI,..." if pair else "M=N,...",
        help=help,
    )


def add_emulator_arguments(p: argparse.ArgumentParser) -> None:
    """The emulator's options: files, behaviour and fault flags."""
    p.add_argument("--link", metavar="PATH", help="also symlink the pty to PATH")
    p.add_argument("--log", metavar="PATH", help="JSON-lines log of every received command")
    p.add_argument("--state", metavar="PATH", help="JSON file with the true motor state")
    p.add_argument("--rate", type=float, default=300.0, help="motor speed [steps/s] (300)")
    p.add_argument("--seed", type=int, default=0, help="seed of landmarks and start offsets")
    p.add_argument("--echo", action="store_true", help="echo every command (the real one does not)")
    p.add_argument(
        "--signed-outstanding",
        action="store_true",
        help="report negative error registers as signed values (default: magnitudes)",
    )
    p.add_argument("--reset-time", type=float, default=0.05, help="duration of a Q reset [s]")
    _add_motor_values(p, "--start", "start offsets from the landmark [counts], e.g. B=60,E=-30")
    _add_motor_values(
        p, "--stops", "end stops relative to the landmark [counts], e.g. B=-600:70", pair=True
    )
    _add_motor_values(p, "--band", "switch band half-widths [counts]")
    faults = p.add_argument_group("fault injection")
    faults.add_argument(
        "--drop",
        type=_probability,
        default=0.0,
        metavar="P",
        help="probability that a reply byte is lost",
    )
    faults.add_argument(
        "--garble",
        type=_probability,
        default=0.0,
        metavar="P",
        help="probability that a reply byte is replaced by a random byte",
    )
    faults.add_argument(
        "--garble-at",
        type=_garbles,
        default={},
        metavar="KIND:N=BYTE,...",
        help="replace the N-th reply to a register query (query) or switch inquiry (switches) "
        "by BYTE, e.g. switches:1=0x20",
    )
    faults.add_argument(
        "--stall", type=_motors, default="", metavar="MOTORS", help="motors that never move, e.g. E"
    )
    faults.add_argument(
        "--dead-switch",
        type=_motors,
        default="",
        metavar="MOTORS",
        help="motors whose home switch never closes",
    )
    faults.add_argument(
        "--close-after", type=int, metavar="N", help="close the link after N commands"
    )
    faults.add_argument(
        "--close-after-seconds",
        type=float,
        metavar="T",
        help="close the link T seconds after start",
    )
    faults.add_argument(
        "--foreign-reset-after",
        type=int,
        metavar="N",
        help="after N commands, another host resets the controller (Q; its reply reaches the link)",
    )
    faults.add_argument("--fault-seed", type=int, default=1, help="seed of the fault draws")
    p.add_argument("--parent", type=int, help=argparse.SUPPRESS)  # exit with this process


def settings_from_args(args: argparse.Namespace) -> tuple[EmulatorSettings, FaultSettings]:
    """Build the emulator's settings from parsed options."""
    protocol = ProtocolSettings(outstanding="signed" if args.signed_outstanding else "magnitude")
    settings = EmulatorSettings(
        rate=args.rate,
        seed=args.seed,
        protocol=protocol,
        echo=args.echo,
        reset_time=args.reset_time,
        starts=args.start,
        stops=args.stops,
        bands=args.band,
    )
    faults = FaultSettings(
        drop=args.drop,
        garble=args.garble,
        garble_at=args.garble_at,
        stall=args.stall,
        dead_switch=args.dead_switch,
        close_after_commands=args.close_after,
        close_after_seconds=args.close_after_seconds,
        foreign_reset_after=args.foreign_reset_after,
        seed=args.fault_seed,
    )
    return settings, faults


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m kinframe_hardware.emulator``."""
    parser = argparse.ArgumentParser(
        prog="python -m kinframe_hardware.emulator",
        description="Emulated Rhino XR + Mark III controller on a pseudo-terminal. Prints the "
        "pty path (the serial port to open) on the first line.",
    )
    add_emulator_arguments(parser)
    args = parser.parse_args(argv)
    try:
        settings, faults = settings_from_args(args)
    except ValueError as exc:
        parser.error(str(exc))
    from ..exceptions import EmulatorError
    from .server import ServeOptions, serve

    files = ServeOptions(link=args.link, log=args.log, state=args.state, parent=args.parent)
    try:
        return serve(settings, faults, files)
    except EmulatorError as exc:
        parser.exit(2, f"{parser.prog}: error: {exc}\n")
