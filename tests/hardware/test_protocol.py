"""Mark III commands and replies, byte for byte as PROTOCOL.md documents them."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from kinframe_hardware.exceptions import ReplyError, RhinoProtocolError
from kinframe_hardware.protocol import (
    MAX_REPLY_VALUE,
    ProtocolSettings,
    decode_outstanding,
    decode_switches,
    encode_move,
    encode_outstanding,
    encode_query,
    encode_switches,
    parse_command,
    switch_bank,
)


def test_move_commands_are_letter_sign_count_and_a_carriage_return():
    assert encode_move("F", 100) == b"F+100\r"
    assert encode_move("D", -35) == b"D-35\r"
    assert encode_move("a", 1) == b"A+1\r"
    assert encode_move("B", 127) == b"B+127\r"
    assert encode_move("B", -128) == b"B-128\r"


def test_a_move_outside_the_byte_range_is_refused():
    with pytest.raises(RhinoProtocolError, match="outside one command's range -128..127"):
        encode_move("E", 128)
    with pytest.raises(RhinoProtocolError, match="outside"):
        encode_move("E", -129)
    with pytest.raises(RhinoProtocolError, match="whole number"):
        encode_move("E", 2.5)


def test_unknown_motor_letters_are_refused():
    for bad in ("I", "Z", "AB", ""):
        with pytest.raises(RhinoProtocolError, match="A–H"):
            encode_query(bad)


def test_query_and_switch_banks():
    assert encode_query("c") == b"C?\r"
    assert [switch_bank(m) for m in "ABCDEFGH"] == list("JJIIIIII")


def test_outstanding_reply_is_the_magnitude_plus_32():
    assert decode_outstanding(32) == 0
    assert decode_outstanding(ord("A")) == 33
    assert decode_outstanding(127) == MAX_REPLY_VALUE == 95
    assert encode_outstanding(-40) == 72  # the sign is the host's to track
    assert encode_outstanding(500) == 127  # saturates at what one byte can carry


def test_impossible_outstanding_bytes_are_reply_errors():
    with pytest.raises(ReplyError, match="bit 7"):
        decode_outstanding(0xC1)
    with pytest.raises(ReplyError, match="below the reply offset"):
        decode_outstanding(0x1F)


def test_signed_outstanding_setting_reads_bytes_below_32_as_negative():
    signed = ProtocolSettings(outstanding="signed")
    assert decode_outstanding(32 - 7, signed) == -7
    assert encode_outstanding(-7, signed) == 25
    assert encode_outstanding(-100, signed) == 0  # the most negative it can say is −32


def test_switch_bits_one_means_open_zero_means_closed():
    # I: C..H on bits 0x01..0x20; all open = 0x3F + 32.
    assert decode_switches("I", 0x3F + 32) == dict.fromkeys("CDEFGH", False)
    # E (0x04) and F (0x08) closed.
    closed = decode_switches("I", (0x3F & ~0x0C) + 32)
    assert [m for m, c in closed.items() if c] == ["E", "F"]
    # J: A 0x10, B 0x20.
    assert decode_switches("J", 0x20 + 32) == {"A": True, "B": False}
    assert decode_switches("J", 0x30 + 32) == {"A": False, "B": False}


def test_switch_bytes_with_undefined_bits_are_reply_errors():
    with pytest.raises(ReplyError, match="does not define"):
        decode_switches("J", 0x01 + 32)
    with pytest.raises(ReplyError, match="not a switch reply"):
        decode_switches("I", 0x10)


@given(st.dictionaries(st.sampled_from("CDEFGH"), st.booleans()))
def test_switch_replies_round_trip(closed):
    full = {m: closed.get(m, False) for m in "CDEFGH"}
    assert decode_switches("I", encode_switches("I", full)) == full


@pytest.mark.parametrize(
    ("line", "kind", "motor", "steps"),
    [
        (b"F+100", "move", "F", 100),
        (b"D-35", "move", "D", -35),
        (b"E?", "query", "E", None),
        (b"I", "switches", "I", None),
        (b"J", "switches", "J", None),
        (b"Q", "reset", None, None),
        (b"", "empty", None, None),
        (b"L1", "unsupported", None, None),
        (b"P", "unsupported", None, None),
        (b"K", "unsupported", None, None),
        (b"?", "unsupported", None, None),
        (b"F100", "invalid", None, None),
        (b"Z+1", "invalid", None, None),
    ],
)
def test_parse_command(line, kind, motor, steps):
    command = parse_command(line)
    assert (command.kind, command.motor, command.steps) == (kind, motor, steps)


def test_parse_flags_out_of_range_moves():
    command = parse_command(b"C+200")
    assert command.kind == "invalid"
    assert "outside" in command.problem


@given(st.sampled_from("ABCDEFGH"), st.integers(-128, 127))
def test_every_encodable_move_parses_back(motor, steps):
    command = parse_command(encode_move(motor, steps).rstrip(b"\r"))
    assert (command.kind, command.motor, command.steps) == ("move", motor, steps)


def test_protocol_settings_are_validated():
    with pytest.raises(RhinoProtocolError, match="byte range"):
        ProtocolSettings(step_min=-200)
    with pytest.raises(RhinoProtocolError, match="magnitude"):
        ProtocolSettings(outstanding="twos")
