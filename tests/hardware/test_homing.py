"""Homing against the emulator: zero at the middle of each switch band, failures stop the arm."""

from __future__ import annotations

import pytest

from kinframe_hardware.exceptions import HomingError, NotHomedError, RhinoError
from kinframe_hardware.homing import HomingSettings
from kinframe_hardware.journal import read_journal


def _moves_after_last_reset(emu) -> list[str]:
    commands = emu.commands()
    last_q = len(commands) - 1 - commands[::-1].index("Q")
    return commands[last_q + 1 :]


def test_homing_zeroes_every_axis_at_its_landmark(emulator, open_arm, true_counts, journal_path):
    emu = emulator("--seed", "11")
    start = emu.state()["motors"]
    arm = open_arm(emu)
    assert not arm.homed
    report = arm.home()
    assert arm.homed
    assert [a.motor for a in report.axes] == ["E", "D", "B", "C", "F", "A"]  # manufacturer order
    assert arm.controller.positions("ABCDEF") == true_counts(emu)
    assert all(v == 0 for v in true_counts(emu).values())
    for axis in report.axes[:5]:
        band = start[axis.motor]["band"]
        origin = start[axis.motor]["position"]
        # Both edges found exactly, relative to where the axis started.
        assert (axis.low, axis.high) == (band[0] - origin, band[1] - origin)
        assert axis.zero == start[axis.motor]["landmark"] - origin
        assert axis.width == band[1] - band[0] + 1
    state = arm.state()
    assert state.homed and state.exact
    assert state.q[:5].tolist() == [0.0] * 5  # zero offsets: home is q = 0
    homes = [r for r in read_journal(journal_path) if r.kind == "home"]
    assert [r["motor"] for r in homes] == ["E", "D", "B", "C", "F", "A"]


def test_an_end_stop_in_the_search_reverses_it(emulator, open_arm, true_counts):
    # B starts 60 counts above its landmark, an end stop 10 counts further: the first
    # (positive) search direction stalls there.
    emu = emulator("--start", "B=60", "--stops", "B=-600:70")
    arm = open_arm(emu)
    report = arm.home()
    axis = report.axis("B")
    assert axis.reversed
    assert axis.zero == -60
    assert true_counts(emu)["B"] == 0 == arm.controller.position("B")


def test_search_direction_is_a_setting(emulator, open_arm):
    emu = emulator("--start", "F=-40")
    arm = open_arm(emu, homing=HomingSettings(first_direction=-1))
    arm.home()
    f_moves = [c for c in emu.commands() if c[:2] in ("F+", "F-")]
    assert f_moves[0] == "F-20"


def test_a_switch_that_never_closes_fails_cleanly(emulator, open_arm, journal_path):
    emu = emulator("--dead-switch", "C")
    arm = open_arm(emu)
    with pytest.raises(HomingError, match=r"motor C \(wrist_pitch\).*never closed within ±75"):
        arm.home()
    assert not arm.homed
    assert emu.commands()[-1] == "Q"  # motors stopped
    assert not emu.state()["moving"]
    records = read_journal(journal_path)
    kinds = [r.kind for r in records]
    error = kinds.index("error")
    assert records[error]["type"] == "HomingError"
    assert [(r.kind, r.get("cmd")) for r in records[error + 1 : error + 2]] == [("send", "Q")]
    assert records[-1].kind == "stop" and records[-1]["ok"] is True
    # The C search covered the window both ways in 20-count steps, then stopped.
    c_moves = [c for c in emu.commands() if c[:2] in ("C+", "C-")]
    assert {"C+20", "C-20"} <= set(c_moves)
    with pytest.raises(NotHomedError, match="not homed"):
        arm.move_joints([0.1, 0, 0, 0, 0])


@pytest.mark.parametrize("start", ["E=40", "E=0"])  # searching for the switch, or already on it
def test_a_stalled_motor_fails_homing(emulator, open_arm, start):
    emu = emulator("--stall", "E", "--start", start)
    arm = open_arm(emu)
    with pytest.raises(HomingError, match=r"motor E \(shoulder\).*stalls in both directions"):
        arm.home()
    assert emu.commands()[-1] == "Q"
    assert _moves_after_last_reset(emu) == []
    assert emu.state()["motors"]["E"]["relative"] == int(start[2:])


def test_a_switch_stuck_closed_fails_homing(emulator, open_arm):
    emu = emulator("--band", "D=400")
    arm = open_arm(emu, homing=HomingSettings(max_band=150))
    with pytest.raises(HomingError, match="stays closed over more than 150 counts"):
        arm.home()
    assert emu.commands()[-1] == "Q"


def test_a_controller_reset_by_another_host_while_homing_fails_homing(emulator, open_arm):
    # Q from elsewhere 60 commands in, while the shoulder is being homed: whatever it did to
    # the motors, no zero set on it can be vouched for.
    emu = emulator("--start", "E=40", "--foreign-reset-after", "60")
    arm = open_arm(emu)
    with pytest.raises(HomingError, match=r"disturbed while homing \(\d unexpected byte"):
        arm.home()
    assert not arm.homed and not arm.state().exact
    assert [e["event"] for e in emu.log() if e.get("event") == "foreign_reset"]
    assert emu.commands()[-1] == "Q"


def test_homing_settings_keep_the_search_step_within_the_narrowest_band():
    with pytest.raises(RhinoError, match="coarse_step ≤ min_band ≤ max_band"):
        HomingSettings(coarse_step=30)  # could step over a 20-count band
    with pytest.raises(RhinoError, match="coarse_step ≤ min_band ≤ max_band"):
        HomingSettings(min_band=300)
    with pytest.raises(RhinoError, match="confirm_reads"):
        HomingSettings(confirm_reads=0)
    with pytest.raises(RhinoError, match="edge_attempts"):
        HomingSettings(edge_attempts=1)  # two approaches must agree


def test_homing_settings_are_validated():
    with pytest.raises(RhinoError, match="edge_step"):
        HomingSettings(edge_step=0)
    with pytest.raises(RhinoError, match="no search window for motor"):
        HomingSettings(order=("E", "G"))
    with pytest.raises(RhinoError, match="first_direction"):
        HomingSettings(first_direction=0)
