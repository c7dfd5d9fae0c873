"""The command line's number parser (kinframe.cli.format.parse_number): finite values or one
line of ConfigurationError, whatever the input; on the command line and in `rhino session`."""

from __future__ import annotations

import ast
import math
import operator
import subprocess
import sys

import pytest
from hypothesis import given
from hypothesis import strategies as st

from kinframe.cli import EXIT_ERROR
from kinframe.cli.format import (
    MAX_EXPRESSION_DEPTH,
    MAX_EXPRESSION_LENGTH,
    parse_number,
    parse_numbers,
)
from kinframe.exceptions import ConfigurationError
from tests.hardware._emulate import emulate_options

OVERFLOW = "1" + "0" * 399 + "*1"  # 400 digits: an int beyond the float range (was OverflowError)
RECURSION = "1+" * 5000 + "1"  # was RecursionError
TOO_DEEP = "1+" * MAX_EXPRESSION_DEPTH + "1+1"
BAD = {
    "overflow": OVERFLOW,
    "recursion": RECURSION,
    "too deep": TOO_DEEP,
    "1e999": "1e999",
    "-1e999": "-1e999",
    "inf": "inf",
    "nan": "nan",
    "inf product": "1e200*1e200",
    "inf on the way": "1/(1e200*1e200)",
    "inf sum": "1.7e308+1.7e308",
    "zero division": "pi/0",
    "null byte": "1\x00",
    "lone surrogate": "\ud800",
    "power": "2**3",
    "call": "abs(1)",
    "name": "e",
    "complex": "1j",
    "bool": "True",
    "empty": "",
    "too long": "0." + "0" * MAX_EXPRESSION_LENGTH + "1",
}


def _refused(text: str) -> str:
    with pytest.raises(ConfigurationError) as err:
        parse_number(text, "--q")
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith("--q: ")
    assert len(message) < 300  # the input is quoted shortened, never whole
    return message


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("0.5", 0.5),
        ("-1e-3", -1e-3),
        (" -pi/4", -math.pi / 4),  # the CLI's leading space for a negative value
        ("2*pi/3", 2 * math.pi / 3),
        ("-3*PI/4", -3 * math.pi / 4),
        ("(1+2)*(3-4)/-2", 1.5),
        ("1e308", 1e308),
        ("-1.7e308", -1.7e308),
        ("1" + "0" * 199, 1e199),  # 200 digits: as long as allowed, still finite
        ("1+" * (MAX_EXPRESSION_DEPTH // 2) + "1", MAX_EXPRESSION_DEPTH // 2 + 1),
    ],
)
def test_numbers_and_pi_expressions(text, value):
    assert parse_number(text, "--q") == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize("text", BAD.values(), ids=BAD.keys())
def test_every_bad_input_is_one_line(text):
    _refused(text)


def test_the_messages_say_what_is_wrong():
    assert "402 characters long; a number has at most 200" in _refused(OVERFLOW)
    assert "10001 characters long" in _refused(RECURSION)
    assert f"chains more than {MAX_EXPRESSION_DEPTH} operations" in _refused(TOO_DEEP)
    assert "'1e999' is not a finite number" in _refused("1e999")
    assert "is not a finite number" in _refused("1/(1e200*1e200)")
    assert "'pi/0' divides by zero" in _refused("pi/0")
    assert "'2**3' is not a number (use e.g. 0.5" in _refused("2**3")


def test_the_length_bound_is_exact():
    at_limit = "0." + "0" * (MAX_EXPRESSION_LENGTH - 3) + "1"
    assert len(at_limit) == MAX_EXPRESSION_LENGTH
    assert parse_number(at_limit, "x") == pytest.approx(10.0 ** -(MAX_EXPRESSION_LENGTH - 2))
    assert "201 characters long" in _refused(at_limit + "0")


def test_parse_numbers_splits_commas_and_spaces():
    assert parse_numbers(["0.1,pi/2", "-1  2"], "--q") == pytest.approx([0.1, math.pi / 2, -1, 2])
    assert parse_numbers(None, "--q") is None
    with pytest.raises(ConfigurationError, match="--q: '1e999' is not a finite number"):
        parse_numbers(["0", "1e999"], "--q")


def _never_raises_else(text: str) -> None:
    try:
        value = parse_number(text, "x")
    except ConfigurationError as exc:
        assert "\n" not in str(exc)
        return
    assert math.isfinite(value)


@given(st.text(max_size=400))
def test_random_text_is_a_finite_number_or_a_configuration_error(text):
    _never_raises_else(text)


@given(st.text(alphabet="0123456789.eE+-*/() pix_", max_size=2 * MAX_EXPRESSION_LENGTH))
def test_random_arithmetic_is_a_finite_number_or_a_configuration_error(text):
    _never_raises_else(text)


_LITERALS = st.sampled_from(["0", "1", "2.5", "1e-3", "1e200", "7e307", "pi", "0.0"])
_EXPRESSIONS = st.recursive(
    _LITERALS,
    lambda inner: st.one_of(
        st.builds(lambda a: f"-({a})", inner),
        st.builds(lambda a, op, b: f"({a}){op}({b})", inner, st.sampled_from("+-*/"), inner),
    ),
    max_leaves=12,
)


def _python_value(text: str) -> float | None:
    """Python's value of ``text`` when every step stays finite, else None."""
    ops = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul}
    ops[ast.Div] = operator.truediv

    def walk(node: ast.AST) -> float:
        if isinstance(node, ast.Constant):
            value = float(node.value)
        elif isinstance(node, ast.Name):
            value = math.pi
        elif isinstance(node, ast.UnaryOp):
            value = -walk(node.operand)
        else:
            value = ops[type(node.op)](walk(node.left), walk(node.right))
        if not math.isfinite(value):
            raise OverflowError
        return value

    try:
        return walk(ast.parse(text, mode="eval").body)
    except (ZeroDivisionError, OverflowError):
        return None


@given(_EXPRESSIONS)
def test_arithmetic_agrees_with_python_or_is_refused(text):
    expected = _python_value(text) if len(text) <= MAX_EXPRESSION_LENGTH else None
    if expected is None:
        _refused(text)
    else:
        try:
            value = parse_number(text, "--q")
        except ConfigurationError as exc:  # only for chains beyond the depth bound
            assert "operations" in str(exc)
        else:
            assert value == expected


# -- as a user meets it ------------------------------------------------------------------------
def _kinframe(*argv: str, stdin: str | None = None, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "kinframe.cli", *argv],
        input=stdin,
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
    )


@pytest.mark.parametrize(
    "value", [OVERFLOW, RECURSION, "1e999", "nan", "1e200*1e200"], ids=lambda v: v[:12]
)
def test_cli_refuses_a_bad_number_in_one_line(value):
    proc = _kinframe("fk", "planar_2r", "--q", value, "0")
    assert proc.returncode == EXIT_ERROR
    assert proc.stdout == ""
    assert "Traceback" not in proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("kinframe: error: --q: ")


def test_cli_refuses_a_bad_negative_number_in_one_line():
    proc = _kinframe("ik", "rhino_xr", "--target", "0.3", "0.1", "0.2", "--pitch", "-1e999")
    assert proc.returncode == EXIT_ERROR
    assert "Traceback" not in proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert "--pitch: angle: '-1e999' is not a finite number" in line


def test_rhino_session_refuses_bad_numbers_and_goes_on(tmp_path):
    script = "\n".join(
        [
            f"jog waist {RECURSION}",
            f"move {OVERFLOW} 0 0 0 0",
            "jog waist 1e999",
            "goto 0.3 0.1 0.2 1e200*1e200",
            "jog waist 0.05",
            "state",
            "quit",
        ]
    )
    proc = _kinframe(
        "rhino",
        "session",
        *emulate_options(),
        "--journal",
        str(tmp_path / "session.jsonl"),
        stdin=script + "\n",
        cwd=tmp_path,
    )
    assert "Traceback" not in proc.stderr + proc.stdout
    errors = [line for line in proc.stdout.splitlines() if line.startswith("error: ")]
    assert len(errors) == 4
    assert "jog: '1+1+1" in errors[0] and "10001 characters long" in errors[0]
    assert "move: '1000" in errors[1] and "402 characters long" in errors[1]
    assert "jog: '1e999' is not a finite number" in errors[2]
    assert "goto: '1e200*1e200' is not a finite number" in errors[3]
    # The session went on: the good jog moved the waist (0.05 rad: 13 counts) after the errors.
    after = proc.stdout.split(errors[3], 1)[1]
    assert "waist=0.0516" in after
    assert "4 command(s) refused" in proc.stderr
    assert proc.returncode == EXIT_ERROR
