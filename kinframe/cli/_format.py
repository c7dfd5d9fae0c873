"""The ``--json`` flag, private to kinframe's commands. Number parsing and output formatting are
public in :mod:`kinframe.cli.format`."""

from __future__ import annotations

import argparse

__all__ = ["add_json_flag"]


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
