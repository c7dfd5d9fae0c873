"""Number parsing and output formatting of kinframe's commands, public for front ends built on
them (``kinframe rhino``): ``pi/2``-style numbers with one-line errors, JSON with matrices row by
row, aligned matrices and vectors."""

from __future__ import annotations

import ast
import json
import math
import operator
import re
import sys
from collections.abc import Sequence
from typing import overload

import numpy as np

from kinframe.exceptions import ConfigurationError

__all__ = [
    "MAX_EXPRESSION_DEPTH",
    "MAX_EXPRESSION_LENGTH",
    "fmt_matrix",
    "fmt_values",
    "fmt_vector",
    "parse_number",
    "parse_numbers",
    "print_json",
]


@overload
def parse_numbers(values: None, what: str) -> None: ...
@overload
def parse_numbers(values: Sequence[str], what: str) -> list[float]: ...
def parse_numbers(values: Sequence[str] | None, what: str) -> list[float] | None:
    """Numbers from ``--q 0.1 0.2`` or ``--q 0.1,0.2`` (also ``pi/2`` style fractions of pi);
    ``None`` for an option not given."""
    if values is None:
        return None
    out: list[float] = []
    for token in values:
        for part in str(token).replace(",", " ").split():
            out.append(parse_number(part, what))
    return out


#: The longest number or expression accepted [characters] and the most operations applied one
#: to the result of another (``1+1+1`` is two): far beyond any hand-written value, and small
#: enough that no input can exhaust the recursion limit or the memory while being parsed.
MAX_EXPRESSION_LENGTH = 200
MAX_EXPRESSION_DEPTH = 64

_EXAMPLES = "use e.g. 0.5, -1e-3, pi/2, -3*pi/4"


def parse_number(text: str, what: str) -> float:
    """A finite float, or simple arithmetic with ``pi`` such as ``-pi/4`` or ``2*pi/3``.

    Only numbers, ``pi``, ``+ - * /`` and parentheses are understood. Every intermediate result
    must be finite (``1e999``, ``nan``, ``1e200*1e200`` and ``1/(1e200*1e200)`` are refused).

    Raises:
        ConfigurationError: ``text`` is not such a number, is longer than
            :data:`MAX_EXPRESSION_LENGTH` characters, chains more than
            :data:`MAX_EXPRESSION_DEPTH` operations, divides by zero or is not finite; the
            one-line message starts with ``what``. Nothing else is ever raised.
    """
    text = str(text)
    shown = _shown(text.strip())  # without the CLI's leading space before a negative value
    if len(text) > MAX_EXPRESSION_LENGTH:
        raise ConfigurationError(
            f"{what}: {shown} is {len(text)} characters long; a number has at most "
            f"{MAX_EXPRESSION_LENGTH} ({_EXAMPLES})"
        )
    try:
        value = float(text)
    except ValueError:
        value = None
    if value is None:
        try:
            tree = ast.parse(text.strip().lower(), mode="eval").body
            value = _evaluate(tree, 0)
        except _TooDeep:
            raise ConfigurationError(
                f"{what}: {shown} chains more than {MAX_EXPRESSION_DEPTH} operations; write it "
                f"more simply ({_EXAMPLES})"
            ) from None
        except ZeroDivisionError:
            raise ConfigurationError(f"{what}: {shown} divides by zero") from None
        except (OverflowError, _NotFinite):
            value = math.inf
        except (SyntaxError, ValueError, TypeError, RecursionError, MemoryError):
            # ValueError includes UnicodeError (lone surrogates) and null bytes.
            raise ConfigurationError(f"{what}: {shown} is not a number ({_EXAMPLES})") from None
    if not math.isfinite(value):
        raise ConfigurationError(
            f"{what}: {shown} is not a finite number (its magnitude must stay below "
            f"{sys.float_info.max:.4g} throughout); {_EXAMPLES}"
        )
    return value


def _shown(text: str, width: int = 40) -> str:
    """``text`` quoted for a one-line message, cut to about ``width`` characters."""
    return repr(text) if len(text) <= width else repr(text[:width]) + "…"


class _TooDeep(Exception):
    pass


class _NotFinite(Exception):
    pass


_OPS = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
}


def _evaluate(node: ast.AST, depth: int) -> float:
    """The value of an arithmetic ``node``; every step finite (``_NotFinite`` otherwise)."""
    if depth > MAX_EXPRESSION_DEPTH:
        raise _TooDeep
    if (
        isinstance(node, ast.Constant)
        and isinstance(node.value, (int, float))
        and not isinstance(node.value, bool)
    ):
        value = float(node.value)  # OverflowError for an int beyond the float range
    elif isinstance(node, ast.Name) and node.id == "pi":
        value = math.pi
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        value = _evaluate(node.operand, depth + 1)
        value = -value if isinstance(node.op, ast.USub) else value
    elif isinstance(node, ast.BinOp) and type(node.op) in _OPS:
        left = _evaluate(node.left, depth + 1)
        value = _OPS[type(node.op)](left, _evaluate(node.right, depth + 1))
    else:
        raise ValueError("not a number")
    if not math.isfinite(value):
        raise _NotFinite
    return value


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
