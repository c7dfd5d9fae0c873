"""Shared helpers for command output: number parsing and human-readable matrices."""

from __future__ import annotations

import argparse
import ast
import json
import math
import operator
import re
import sys
from collections.abc import Sequence

import numpy as np

from kinframe.exceptions import ConfigurationError


def parse_numbers(values: Sequence[str] | None, what: str) -> list[float] | None:
    """Numbers from ``--q 0.1 0.2`` or ``--q 0.1,0.2`` (also ``pi/2`` style fractions of pi)."""
    if values is None:
        return None
    out: list[float] = []
    for token in values:
        for part in str(token).replace(",", " ").split():
            out.append(parse_number(part, what))
    return out


def parse_number(text: str, what: str) -> float:
    """A float, or simple arithmetic with ``pi`` such as ``-pi/4`` or ``2*pi/3``."""
    try:
        return float(text)
    except ValueError:
        pass
    try:
        value = _evaluate(ast.parse(text.strip().lower(), mode="eval").body)
    except (SyntaxError, ValueError, ZeroDivisionError):
        raise ConfigurationError(
            f"{what}: {text!r} is not a number (use e.g. 0.5, -1e-3, pi/2, -3*pi/4)"
        ) from None
    return float(value)


_OPS = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
}


def _evaluate(node: ast.AST) -> float:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
        return float(node.value)
    if isinstance(node, ast.Name) and node.id == "pi":
        return math.pi
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        value = _evaluate(node.operand)
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
        return _OPS[type(node.op)](_evaluate(node.left), _evaluate(node.right))
    raise ValueError("not a number")


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")


_NUMBER = r"(?:-?[\d.eE+-]+|null|true|false)"
_NUMBER_LIST = re.compile(rf"\[\s*({_NUMBER}(?:,\s*{_NUMBER})*)\s*\]")


def print_json(obj: object) -> None:
    """Indented JSON with lists of numbers kept on one line (matrices read row by row).

    NumPy arrays become lists; NaN and ±inf (not valid JSON) become ``null``.
    """
    text = json.dumps(_plain(obj), indent=2)
    text = _NUMBER_LIST.sub(lambda m: "[" + re.sub(r",\s*", ", ", m.group(1)) + "]", text)
    sys.stdout.write(text + "\n")


def _plain(obj: object) -> object:
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return _plain(obj.item())
    if isinstance(obj, float):
        return obj + 0.0 if math.isfinite(obj) else None  # + 0.0: no -0.0 in the output
    return obj


def fmt_matrix(M: np.ndarray, indent: str = "  ", digits: int = 6) -> str:
    """A matrix as aligned rows (−0 printed as 0)."""
    M = np.atleast_2d(np.asarray(M, dtype=float)) + 0.0
    if M.size == 0:
        return f"{indent}(empty: {M.shape[0]}×{M.shape[1]}, the robot has no joints)"
    cells = [[f"{v: .{digits}f}" for v in row] for row in M]
    width = max((len(c) for row in cells for c in row), default=0)
    return "\n".join(indent + "  ".join(c.rjust(width) for c in row) for row in cells)


def fmt_vector(v: np.ndarray, digits: int = 6) -> str:
    v = np.asarray(v, dtype=float).reshape(-1) + 0.0
    return "[" + ", ".join(f"{x:.{digits}f}" for x in v) + "]"


def fmt_values(names: Sequence[str], values: np.ndarray, digits: int = 6) -> str:
    """Joint values against their names: ``q = [0.3, 1.1]  (joint1, joint2)``."""
    names = list(names)
    if not names:
        return "q = []  (no joint values: the robot has no moving joints)"
    return f"q = {fmt_vector(values, digits)}  ({', '.join(names)})"


#: API terms of IK solver messages and the ``kinframe ik`` options that say the same, longest
#: first.
_IK_TERMS = (
    ("target.pitch/roll", "--pitch/--roll"),
    ("pitch/roll goals", "--pitch/--roll goals"),
    ("target.rotation", "--rpy"),
    ("target.phi [rad]", "--rpy YAW [rad]"),
    ("target.phi", "--rpy YAW"),
    ("target.pitch", "--pitch"),
    ("target.roll", "--roll"),
    ("a numeric method (dls, sr or pinv)", "--method dls, sr or pinv"),
    ("a numeric IK solver", "--method dls (or sr, pinv)"),
    ("give a rotation", "give --rpy"),
    ("n_solutions", "--solutions"),
    ("free_joint", "--free-joint"),
    ("a target position", "--target"),
)


def cli_terms(message: str, command: str | None = "ik") -> str:
    """``message`` with the API's names of IK inputs replaced by the options of ``command``.

    Solvers phrase their errors for Python callers (``target.rotation``); on the command line of
    ``kinframe ik`` the same input is ``--rpy``, so the message names that instead. Other
    commands' messages are left as they are.
    """
    if command != "ik":
        return message
    for api, cli in _IK_TERMS:
        message = message.replace(api, cli)
    # "(a sample … is in details['family'])": the command prints that sample as its solutions.
    return re.sub(r" \([^()]*details\['family'\]\)", "", message)
