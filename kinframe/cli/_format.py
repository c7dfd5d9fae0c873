"""Helpers private to kinframe's commands: the ``--json`` flag. Number parsing and output
formatting are public in :mod:`kinframe.cli.format` (imported from there)."""

from __future__ import annotations

import argparse

from kinframe.cli.format import (
    MAX_EXPRESSION_DEPTH,
    MAX_EXPRESSION_LENGTH,
    fmt_matrix,
    fmt_values,
    fmt_vector,
    parse_number,
    parse_numbers,
    print_json,
)

__all__ = [
    "MAX_EXPRESSION_DEPTH",
    "MAX_EXPRESSION_LENGTH",
    "add_json_flag",
    "fmt_matrix",
    "fmt_values",
    "fmt_vector",
    "parse_number",
    "parse_numbers",
    "print_json",
]


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")
