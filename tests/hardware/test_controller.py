"""Motor-level driver against the emulator: chunking, host-kept positions, stops, stalls."""

from __future__ import annotations

import time

import pytest

from kinframe_hardware.controller import MarkIIIController, MotionSettings
from kinframe_hardware.exceptions import MotionTimeoutError, RhinoError, RhinoLinkError, StallError
from kinframe_hardware.link import LinkSettings, RhinoLink
from kinframe_hardware.protocol import ProtocolSettings, parse_command


def _controller(emu, settings: LinkSettings, motion: MotionSettings, **kw) -> MarkIIIController:
    link = RhinoLink(emu.port, settings).open()
    controller = MarkIIIController(link, motion=motion, **kw)
    controller.reset()
    return controller


def test_a_long_move_is_chunked_within_the_outstanding_budget(emulator, fast_link, fast_motion):
    emu = emulator()
    before = emu.state()["motors"]
    controller = _controller(emu, fast_link, fast_motion)
    result = controller.run({"F": 700, "E": -450, "B": 95})
    after = emu.state()["motors"]
    for motor, travel in (("F", 700), ("E", -450), ("B", 95)):
        assert after[motor]["position"] - before[motor]["position"] == travel
        assert controller.position(motor) == travel
        assert controller.is_idle(motor)
    moves = [parse_command(c.encode()) for c in emu.commands()]
    moves = [m for m in moves if m.kind == "move"]
    assert all(abs(m.steps) <= 95 for m in moves)
    assert sum(m.steps for m in moves if m.motor == "F") == 700
    assert len([m for m in moves if m.motor == "F"]) >= 8  # 700 steps need ≥ 8 chunks
    # The register never reports more than the budget: at most 95 outstanding per motor.
    remaining = [abs(e["remaining"]) for e in emu.log() if e.get("kind") == "query"]
    assert max(remaining) <= 95
    assert result.commands == controller.commands - 1  # all but the reset
    controller.link.close()


def test_stopping_a_moving_motor_keeps_the_host_count_true(emulator, fast_link):
    emu = emulator("--rate", "400")  # 90 steps take 0.22 s: the stop lands mid-move
    controller = _controller(emu, fast_link, MotionSettings(poll_interval=0.001))
    start = emu.state()["motors"]["F"]["position"]
    controller.send_move("F", 90)
    time.sleep(0.08)
    stopped_at = controller.stop("F")
    true = emu.state()["motors"]["F"]["position"] - start
    assert 0 < true < 90
    assert stopped_at == true == controller.position("F")
    sent = [c for c in emu.commands() if c[:2] in ("F+", "F-")]
    assert sent[0] == "F+90" and sent[1].startswith("F-")  # the opposite move of PROTOCOL.md
    controller.link.close()


def test_an_opposite_move_while_outstanding_is_refused(emulator, fast_link, fast_motion):
    emu = emulator("--rate", "100")
    controller = _controller(emu, fast_link, fast_motion)
    controller.send_move("D", 50)
    with pytest.raises(RhinoError, match="stop the motor first"):
        controller.send_move("D", -10)
    controller.reset()
    assert not controller.is_exact("D")  # the reset cut the move short
    controller.link.close()


def test_signed_register_setting_against_a_signed_emulator(emulator, fast_link, fast_motion):
    emu = emulator("--signed-outstanding")
    before = emu.state()["motors"]["C"]["position"]
    controller = _controller(
        emu, fast_link, fast_motion, protocol=ProtocolSettings(outstanding="signed")
    )
    controller.run({"C": -300})
    assert emu.state()["motors"]["C"]["position"] - before == -300 == controller.position("C")
    # A negative register can only say −32: chunks of negative moves stay within it.
    moves = [parse_command(c.encode()) for c in emu.commands() if c[:2] == "C-"]
    assert max(abs(m.steps) for m in moves) <= 32
    controller.link.close()


def test_a_stall_raises_or_stops(emulator, fast_link, fast_motion):
    emu = emulator("--start", "C=0", "--stops", "C=-500:40")
    controller = _controller(emu, fast_link, fast_motion)
    with pytest.raises(StallError, match="motor C stalled: 60 steps still outstanding"):
        controller.run({"C": 100})
    controller.reset()
    controller.set_zero("C")
    result = controller.run({"C": -30})
    assert result.stalled == ()
    result = controller.run({"C": 200}, on_stall="stop")
    assert result.stalled == ("C",)
    # Zeroed at the stop (40 counts from the landmark), the stall is at host count 0 again.
    assert controller.position("C") == 0
    assert emu.state()["motors"]["C"]["relative"] == 40
    controller.link.close()


def test_a_slow_move_times_out(emulator, fast_link, fast_motion):
    emu = emulator("--rate", "200")
    controller = _controller(emu, fast_link, fast_motion)
    with pytest.raises(MotionTimeoutError, match="not finished after 0.10 s") as info:
        controller.run({"F": 300}, timeout=0.1)
    assert 200 < info.value.pending["F"] <= 300
    controller.link.close()


def test_the_link_going_away_mid_move_is_a_link_error(emulator, fast_link, fast_motion):
    emu = emulator("--rate", "300", "--close-after-seconds", "0.6")
    controller = _controller(emu, fast_link, fast_motion)
    with pytest.raises(RhinoLinkError, match="link lost") as info:
        controller.run({"E": 600})
    assert emu.port in str(info.value)
    assert emu.wait(5.0) == 0
    assert "fault: link closed after 0.6 s" in emu.state()["reason"]
    controller.link.close()


def test_motion_settings_are_validated():
    with pytest.raises(RhinoError, match="max_outstanding must be 1..95"):
        MotionSettings(max_outstanding=120)
    with pytest.raises(RhinoError, match="top_up"):
        MotionSettings(top_up=0)
    assert MotionSettings().default_timeout(300) == pytest.approx(3 * 300 / 150 + 2)
