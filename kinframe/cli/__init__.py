"""The ``kinframe`` command line.

Each command group lives in its own module and registers its sub-commands on the parser; front ends
outside the package (such as ``kinframe_hardware``'s ``kinframe rhino``) register through the
``kinframe.cli`` entry-point group, so kinframe never imports them.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable, Iterator, Sequence
from importlib.metadata import entry_points
from typing import NoReturn

from kinframe import __version__, _accel
from kinframe.cli.format import parse_number
from kinframe.exceptions import KinframeError, UnreachableTargetError

__all__ = ["EXIT_ERROR", "EXIT_UNREACHABLE", "build_parser", "main"]

EXIT_ERROR = 2
EXIT_UNREACHABLE = 3


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser, with every registered command group."""
    from kinframe.cli import ik_commands, model_commands, plot_commands, viz_commands
    from kinframe.cli.check_commands import register as check_register
    from kinframe.cli.motion_commands import register as motion_register

    parser = ArgumentParser(
        prog="kinframe",
        description="Model-driven robot kinematics on Pinocchio.",
    )
    parser.add_argument(
        "--version", action="version", version=f"kinframe {__version__} ({_accel.status()})"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    builtin = (
        model_commands.register,
        ik_commands.register,
        viz_commands.register,
        plot_commands.register,
        check_register,
        motion_register,
    )
    for register in (*builtin, *_plugin_registrars()):
        register(sub)
    return parser


def _plugin_registrars() -> Iterator[Callable[[argparse._SubParsersAction], None]]:
    """The ``register`` functions of the front ends in the ``kinframe.cli`` entry-point group.

    A front end that does not import is a broken installation. It is named on stderr with the
    error and the fix (never silently missing), and the other commands keep working: a stale
    plug-in must not take ``kinframe fk`` down with it.
    """
    for ep in entry_points(group="kinframe.cli"):
        try:
            yield ep.load()
        except ImportError as exc:
            print(
                f"kinframe: warning: the front end {ep.name!r} ({ep.value}) did not load: {exc}; "
                f"its commands are missing until the package that provides it is reinstalled",
                file=sys.stderr,
            )


#: Options that take a list of numbers; their values may start with "-" (``--q -pi/4 0.5``).
NUMERIC_OPTIONS = (
    *("--q", "--q0", "--target", "--rpy", "--xdot", "--angles", "--ghost"),
    "--waypoint",
)
_OPTION = re.compile(r"^(--|-(?!pi)[a-zA-Z])")


def join_numeric_options(argv: Sequence[str]) -> list[str]:
    """Keep argparse from reading negative values such as ``-pi/4`` as options.

    ``--q -1 -pi/4`` becomes ``--q=-1,-pi/4``; any other argument that is a negative number
    expression (a positional value, ``--pitch -pi/2``) gets a leading space, which argparse
    treats as a value and the number parser ignores.
    """
    out: list[str] = []
    i = 0
    argv = list(argv)
    while i < len(argv):
        token = argv[i]
        if token in NUMERIC_OPTIONS:
            values = []
            i += 1
            while i < len(argv) and not _OPTION.match(argv[i]):
                values.append(argv[i])
                i += 1
            out.append(f"{token}={','.join(values)}" if values else token)
            continue
        out.append(f" {token}" if _is_negative_number(token) else token)
        i += 1
    return out


def _is_negative_number(token: str) -> bool:
    if not token.startswith("-") or token.startswith("--"):
        return False
    if re.match(r"-(?:\.?\d|pi\b)", token):
        return True  # a value even if a bad one (-1e999): the parser then says what is wrong
    try:
        parse_number(token, "")
    except KinframeError:
        return False
    return True


class ArgumentParser(argparse.ArgumentParser):
    """argparse with one-line errors (the usage stays in ``--help``)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_ERROR, f"{self.prog}: error: {message} (see: {self.prog} --help)\n")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``kinframe`` console script. Returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(join_numeric_options(sys.argv[1:] if argv is None else argv))
    try:
        return int(args.handler(args) or 0)
    except UnreachableTargetError as exc:
        print(f"kinframe: {exc}", file=sys.stderr)
        return EXIT_UNREACHABLE
    except KinframeError as exc:
        print(f"kinframe: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print("kinframe: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
