"""Rhino sessions end to end over a pty: moves, readback against the emulator's truth, safety."""

from __future__ import annotations

import time

import numpy as np
import pytest

from kinframe.exceptions import ConfigurationError, UnreachableTargetError
from kinframe.ik import solve_ik
from kinframe.ik.analytic.rhino import gripper_pitch_roll, rhino_target
from kinframe_hardware.arm import EstimateMarginError, RhinoArm
from kinframe_hardware.calibration import default_calibration
from kinframe_hardware.exceptions import RhinoError, SoftLimitError
from kinframe_hardware.journal import read_journal, replay_counts, sent_commands

CAL = default_calibration()
RESOLUTION = np.array([j.resolution for j in CAL.joints])  # one count [rad, m]


@pytest.fixture
def homed(emulator, open_arm):
    emu = emulator("--seed", "3")
    arm = open_arm(emu)
    arm.home()
    return emu, arm


def _random_targets(robot, rng, n):
    lower = np.maximum(robot.lower, CAL.lower) * 0.9
    upper = np.minimum(robot.upper, CAL.upper) * 0.9
    return [rng.uniform(lower, upper) for _ in range(n)]


def _free_target(arm, rng):
    """A random target (90 % of the limits) whose whole motor path from the arm's present
    counts the collision guard accepts (most of the range hits the table or the arm)."""
    while True:
        (q,) = _random_targets(arm.robot, rng, 1)
        q[-1] = arm.state().q[-1]  # the gripper stays
        path_free = arm.guard.path_refusal(arm.state().counts, arm.limits.counts(q)) is None
        if path_free and not arm.guard.contacts(q):
            return q


def test_joint_moves_read_back_within_a_count(homed, true_q, true_counts, rhino):
    emu, arm = homed
    rng = np.random.default_rng(4)
    for _ in range(4):
        q_target = _free_target(arm, rng)
        state = arm.move_joints(q_target)
        q_true = true_q(emu)
        # Commanded counts are the target rounded to the nearest count (Eq. of calibration.py).
        assert np.all(np.abs(q_true - q_target) <= 0.5 * RESOLUTION + 1e-12)
        assert state.counts == true_counts(emu)
        np.testing.assert_allclose(state.q, q_true, atol=1e-12)
        np.testing.assert_allclose(state.T_world_tool, rhino.fk(q_true, "tool"), atol=1e-12)
        # The tool point is within the resolution's lever arm of the commanded pose (< 3 mm).
        error = np.linalg.norm(state.position - rhino.fk(q_target, "tool")[:3, 3])
        assert error < 3e-3


def test_five_values_keep_the_gripper(homed, true_counts):
    emu, arm = homed
    before = arm.state().q[-1]
    state = arm.move_joints([0.2, -0.3, 0.4, 0.1, -0.2])
    assert state.q[-1] == before
    assert true_counts(emu)["A"] == 0


def test_world_moves_reach_the_target_pose(homed, true_q, rhino):
    emu, arm = homed
    for q_goal in ([0.5, -0.6, 1.1, 0.4, -1.0, 0.004], [-1.2, -1.0, 1.4, 0.9, 0.6, 0.004]):
        T_goal = rhino.fk(np.array(q_goal), "tool").copy()
        pitch, roll = gripper_pitch_roll(rhino, np.array(q_goal))
        state = arm.move_to(T_goal[:3, 3], pitch=pitch, roll=roll)
        T_true = rhino.fk(true_q(emu), "tool")
        assert np.linalg.norm(T_true[:3, 3] - T_goal[:3, 3]) < 3e-3
        assert np.abs(T_true[:3, :3] - T_goal[:3, :3]).max() < 1e-2
        np.testing.assert_allclose(state.T_world_tool, T_true, atol=1e-12)


def test_unreachable_world_targets_send_nothing(homed):
    emu, arm = homed
    before = emu.commands()
    with pytest.raises(UnreachableTargetError, match="not reachable.*nothing sent"):
        arm.move_to([1.5, 0.0, 0.2], pitch=0.0)
    assert emu.commands() == before


def test_soft_limit_violations_send_nothing(homed, journal_path):
    emu, arm = homed
    before = emu.commands()
    with pytest.raises(SoftLimitError, match=r"elbow=2.5 not in \[-2.36, 2.36\]"):
        arm.move_joints([0.0, 0.0, 2.5, 0.0, 0.0])
    with pytest.raises(SoftLimitError, match="shoulder=1 not in"):
        arm.jog("shoulder", 1.0)
    with pytest.raises(SoftLimitError, match="gripper=0.05"):
        arm.move_joints([0, 0, 0, 0, 0, 0.05])
    with pytest.raises(ConfigurationError, match="expects 6 joint values"):
        arm.move_joints([0.0] * 4)
    with pytest.raises(ConfigurationError, match="finite"):
        arm.move_joints([0.0, np.nan, 0, 0, 0])
    assert emu.commands() == before  # not one byte
    refused = [r for r in read_journal(journal_path) if r.get("what") == "refused"]
    assert len(refused) == 3


def test_calibration_ranges_tighten_the_soft_limits(emulator, open_arm, tmp_path):
    path = tmp_path / "cal.json"
    path.write_text('{"joints": {"waist": {"range_rad": [-1.0, 1.0]}}}')
    emu = emulator()
    arm = open_arm(emu, calibration=path)
    arm.home()
    before = emu.commands()
    with pytest.raises(SoftLimitError, match=r"waist=1.5 not in \[-1, 1\]"):
        arm.move_joints([1.5, 0, 0, 0, 0])
    assert emu.commands() == before


def test_grip_open_and_close_to_a_stall(homed, true_counts):
    emu, arm = homed
    state = arm.grip("open")
    assert state.q[-1] == pytest.approx(0.026, abs=0.5 / 2500)
    assert true_counts(emu)["A"] == state.counts["A"] == 55
    state = arm.grip("close")
    # Closed to the stall: the jaws touch at the closed stop, 10 counts below home.
    assert true_counts(emu)["A"] == state.counts["A"] == -10
    assert state.q[-1] == pytest.approx(0.0, abs=1e-12)
    assert emu.state()["motors"]["A"]["remaining"] == 0  # stopped, not left straining
    with pytest.raises(RhinoError, match="'open' or 'close'"):
        arm.grip("squeeze")


def test_stop_and_stop_all(homed, true_counts):
    emu, arm = homed
    arm.controller.send_move("F", 40)
    state = arm.stop("waist")
    assert state.counts["F"] == true_counts(emu)["F"]
    state = arm.stop_all()
    assert emu.commands()[-1] == "Q"
    assert state.counts == true_counts(emu)


def test_hundreds_of_commands_keep_the_host_in_sync(homed, true_counts, rhino):
    emu, arm = homed
    rng = np.random.default_rng(12)
    commands_before = arm.controller.commands
    for i in range(24):
        if i % 6 == 5:
            arm.grip("close" if i % 12 == 5 else "open")
        elif i % 4 == 3:
            arm.jog("wrist_roll", float(rng.uniform(-0.3, 0.3)))
        else:
            arm.move_joints(_free_target(arm, rng))
        assert arm.controller.positions("ABCDEF") == true_counts(emu)
    assert arm.controller.commands - commands_before >= 300
    arm.close()
    records = read_journal(arm.journal_path)
    # The journal holds every command the emulator received, in order, and replays to the
    # final counts.
    assert sent_commands(records) == emu.commands()
    assert replay_counts(records) == true_counts(emu)
    assert records[-1].kind == "close" and records[-1]["clean"] is True


def test_resume_continues_a_cleanly_closed_session(
    emulator, open_arm, rhino, fast_link, fast_motion, journal_path, true_counts
):
    emu = emulator()
    arm = open_arm(emu)
    arm.home()
    arm.move_joints([0.3, -0.4, 0.5, 0.2, 0.1])
    counts = arm.state().counts
    arm.close()
    with RhinoArm(
        emu.port, journal=journal_path, resume=True, robot=rhino, link=fast_link, motion=fast_motion
    ) as again:
        assert again.homed
        assert again.state().counts == counts == true_counts(emu)
        again.move_joints([0.0, 0.0, 0.0, 0.0, 0.0])
        assert true_counts(emu) == {**true_counts(emu), "F": 0, "E": 0, "D": 0, "C": 0, "B": 0}
    sessions = {r.session for r in read_journal(journal_path)}
    assert len(sessions) == 2


def test_resume_refuses_a_session_that_did_not_close_cleanly(
    emulator, open_arm, rhino, journal_path
):
    emu = emulator("--dead-switch", "D")
    arm = open_arm(emu)
    with pytest.raises(RhinoError):
        arm.home()
    arm.close()
    with pytest.raises(RhinoError, match="did not close cleanly after homing"):
        RhinoArm(emu.port, journal=journal_path, resume=True, robot=rhino).open()
    with pytest.raises(RhinoError, match="resume needs the journal"):
        RhinoArm(emu.port, resume=True, robot=rhino)


def test_a_closed_session_refuses_commands(rhino):
    arm = RhinoArm("/dev/null-port", robot=rhino)
    with pytest.raises(RhinoError, match="session is not open"):
        arm.state()


# -- moves on estimated counts ----------------------------------------------------------------
def _cut_a_waist_move_short(arm):
    """A waist move toward its lower limit, cut short by Q: the count becomes an estimate."""
    arm.controller.send_move("F", -90)
    time.sleep(0.002)  # part of the 90 steps runs (40 at 20,000 steps/s) before the reset
    return arm.stop_all()


def test_moves_on_estimates_keep_the_estimates_bound_from_every_limit(homed, true_q, journal_path):
    emu, arm = homed
    arm.move_joints([-2.5, 0.0, 0.0, 0.0, 0.0])
    state = _cut_a_waist_move_short(arm)
    assert not state.exact
    # The host kept the count it last knew; the motor ran an unknown part of the 90 steps.
    assert state.count_bounds == {"F": 95, "E": 0, "D": 0, "C": 0, "B": 0, "A": 0}
    assert true_q(emu)[0] < state.q[0]
    margin = 95 / (4.4 * 180 / np.pi)  # the bound in waist radians: 0.377
    before = emu.commands()
    # The move of the issue: to the waist's limit on an estimate ended 0.10 rad past it.
    with pytest.raises(EstimateMarginError) as info:
        arm.move_joints([-2.97, 0.0, 0.0, 0.0, 0.0])
    message = str(info.value)
    assert f"waist=-2.97 not in [{-2.97 + margin:.6g}, {2.97 - margin:.6g}] rad" in message
    assert "nothing sent" in message and "home the arm to move over the full range" in message
    assert isinstance(info.value, SoftLimitError)  # a refusal: the session goes on
    assert emu.commands() == before
    refused = [r for r in read_journal(journal_path) if r.get("reason") == "estimate margin"]
    assert refused[-1]["count_bounds"]["F"] == 95
    # Within the margin the move runs, and wherever the estimate's error put the waist, the
    # arm stays inside its limit.
    arm.move_joints([-2.97 + margin, 0.0, 0.0, 0.0, 0.0])
    assert -2.97 <= true_q(emu)[0] < -2.97 + margin
    # Joints that keep their value are not narrowed: the wrist roll moves to its limit.
    arm.move_joints([-2.97 + margin, 0.0, 0.0, 0.0, np.pi])
    # Homing again (near home: the switches are searched close to the start) makes every
    # count exact: the full range is back.
    arm.move_joints([0.0, 0.0, 0.0, 0.0, 0.0])
    arm.home()
    state = arm.move_joints([-2.97, 0.0, 0.0, 0.0, 0.0])
    assert state.exact and not any(state.count_bounds.values())
    assert abs(true_q(emu)[0] + 2.97) <= 0.5 * RESOLUTION[0] + 1e-12


def test_world_moves_on_estimates_keep_the_margin_too(homed):
    emu, arm = homed
    arm.move_joints([-2.5, 0.0, 0.0, 0.0, 0.0])
    _cut_a_waist_move_short(arm)
    # A tool point out along the waist at -2.95 rad that only front branches reach: each
    # turns the waist to -2.95, within the margin of its limit.
    x, y = 0.4 * np.cos(-2.95), 0.4 * np.sin(-2.95)
    goal = rhino_target([x, y, 0.26], pitch=1.2, roll=0.0)
    solutions = solve_ik(arm.robot, goal, "tool", method="analytic").solutions
    assert solutions and all(abs(q[0] + 2.95) < 1e-9 for q in solutions)
    before = emu.commands()
    with pytest.raises(UnreachableTargetError, match="narrowed by the margin estimated counts"):
        arm.move_to([x, y, 0.26], pitch=1.2)
    assert emu.commands() == before


def test_resume_refuses_counts_beyond_the_register_range(
    emulator, rhino, journal_path, resume_journal
):
    resume_journal(journal_path, A=-9223372036854775808)
    emu = emulator()
    with pytest.raises(RhinoError, match=r"not whole counts within ±32767; home the arm"):
        RhinoArm(emu.port, journal=journal_path, resume=True, robot=rhino).open()
    assert emu.commands() == []
