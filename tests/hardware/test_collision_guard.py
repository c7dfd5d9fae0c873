"""The collision guard of a Rhino session: every move is checked against the workcell along the
path the motors really take, and a refused move sends not one byte."""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest

from kinframe.cli import main
from kinframe.collision import CollisionChecker, default_scene
from kinframe.exceptions import CollisionError
from kinframe.ik.analytic.rhino import gripper_pitch_roll
from kinframe_hardware.calibration import default_calibration
from kinframe_hardware.collision_guard import CollisionGuard, motor_path
from kinframe_hardware.emulator.model import ControllerModel, EmulatorSettings
from kinframe_hardware.exceptions import RhinoError
from kinframe_hardware.journal import read_journal
from kinframe_hardware.motion import MotionSettings
from kinframe_hardware.shell import RhinoShell
from tests.hardware._emulate import emulate_options

CAL = default_calibration()
RESOLUTION = np.array([j.resolution for j in CAL.joints])  # one count [rad, m]
HOME = CAL.offsets  # where homing leaves the arm (the gripper 4 mm open)

# Two moves whose ends are free and whose straight joint segments are free, but whose motor
# paths (every motor at the same step rate, each stopping when its steps run out) pass through
# an obstacle: the hand 22 mm into the keep-out box, the tool 19 mm into the table. Found by a
# seeded search; each test re-checks these facts so a change of geometry cannot hide behind them.
THROUGH_THE_BOX = ([1.73, -0.66, 1.14, -1.29, 0.0, 0.004], [2.22, -1.5, -0.93, -0.28, 0.0, 0.004])
THROUGH_THE_TABLE = (
    [-1.94, -0.88, 0.91, -1.51, 0.0, 0.004],
    [-1.41, 0.44, -0.86, 1.16, 0.0, 0.004],
)
INTO_THE_TABLE = [0.0, 0.7, 0.0, 0.0, 0.0]  # the shoulder down 40°: the tool 17 cm below the top


@pytest.fixture(scope="module")
def guard(rhino):
    return CollisionGuard(rhino, CAL, MotionSettings())


@pytest.fixture
def homed(emulator, open_arm):
    emu = emulator("--seed", "5")
    arm = open_arm(emu)
    arm.home()
    return emu, arm


def _counts(q):
    return CAL.counts_by_motor(q)


def _records(path, kind):
    return [r for r in read_journal(path) if r.kind == kind]


def _motor_samples(path, n):
    """``n`` configurations evenly spaced in time along a motor path (a fixed-count check)."""
    times = np.linspace(0.0, path.duration, n)
    columns = range(path.counts.shape[1])
    return [
        CAL.counts_to_q([np.interp(t, path.times, path.counts[:, j]) for j in columns])
        for t in times
    ]


def _assert_only_the_motor_path_collides(guard, move):
    """The facts the path tests rest on: both ends free, the straight segment free (checked
    with the core's guaranteed step), ten samples of the motor path free, the path not."""
    start, target = (_counts(q) for q in move)
    q_a, q_b = CAL.counts_to_q(start), CAL.counts_to_q(target)
    checker = guard.checker
    assert not checker.in_collision(q_a) and not checker.in_collision(q_b)
    assert checker.check_path(q_a, q_b).free
    path = motor_path(CAL, start, target, guard.rates)
    assert not checker.check_many(np.array(_motor_samples(path, 10))).any()
    assert not checker.check_waypoints(path.q).free
    # Not a graze within the padding: without any padding the path still goes through.
    bare = CollisionChecker(checker.robot, checker.scene, padding=0.0)
    assert not bare.check_waypoints(path.q).free


# -- the path model -----------------------------------------------------------------------------
def test_the_motor_path_is_the_path_the_controller_runs(guard):
    """PROTOCOL.md's controller (the emulator's model) runs the motors of a move together, each
    until its steps run out: its counts follow motor_path, not the straight segment."""
    rate = 300.0
    model = ControllerModel(EmulatorSettings(rate=rate, seed=1))
    start = {m: model.motors[m].position for m in CAL.motors}
    steps = {"F": 90, "E": -40, "D": 70, "C": 0, "B": -20, "A": 0}
    for motor, n in steps.items():
        if n:
            model.handle(f"{motor}{n:+d}".encode(), 0.0)
    target = {m: start[m] + steps[m] for m in CAL.motors}
    path = motor_path(CAL, start, target, dict.fromkeys(CAL.motors, rate))
    np.testing.assert_allclose(path.times, [0.0, 20 / rate, 40 / rate, 70 / rate, 90 / rate])
    for t in np.linspace(0.0, 0.35, 36):
        model.advance(t)
        modeled = [np.interp(t, path.times, path.counts[:, j]) for j in range(len(CAL.motors))]
        true = [model.motors[m].position for m in CAL.motors]
        assert np.all(np.abs(np.array(true) - modeled) <= 1.0)  # whole steps only
    # Halfway through in time the straight segment is far from where the motors are.
    a = np.array([start[m] for m in CAL.motors], float)
    b = np.array([target[m] for m in CAL.motors], float)
    t = 40 / rate
    modeled = np.array([np.interp(t, path.times, path.counts[:, j]) for j in range(6)])
    assert np.abs(modeled - (a + (b - a) * t / path.duration)).max() > 20


def test_motor_rates_shape_the_path_and_are_validated(rhino):
    start, target = _counts(HOME), _counts([0.5, -0.5, 0.0, 0.0, 0.0, 0.004])  # F 126, E -249
    equal = CollisionGuard(rhino, CAL, MotionSettings())
    fast_waist = CollisionGuard(rhino, CAL, MotionSettings(motor_rates={"f": 600}))
    assert fast_waist.rates["F"] == 600 and fast_waist.rates["E"] == 150
    assert motor_path(CAL, start, target, equal.rates).times[1] == pytest.approx(126 / 150)
    assert motor_path(CAL, start, target, fast_waist.rates).times[1] == pytest.approx(126 / 600)
    with pytest.raises(RhinoError, match="motor_rates are positive"):
        MotionSettings(motor_rates={"F": 0.0})


@pytest.mark.parametrize("move", [THROUGH_THE_BOX, THROUGH_THE_TABLE], ids=["box", "table"])
def test_a_motor_path_through_an_obstacle_is_refused_where_straight_checks_pass(guard, move):
    _assert_only_the_motor_path_collides(guard, move)
    refusal = guard.path_refusal(*(_counts(q) for q in move))
    assert refusal is not None and refusal.where == "path"
    assert refusal.contact.b == ("keep_out" if move is THROUGH_THE_BOX else "table")
    assert 0.0 < refusal.fraction < 1.0
    assert guard.checker.in_collision(refusal.q)


# -- moves on the emulator ----------------------------------------------------------------------
def test_a_joint_move_into_the_table_sends_nothing_and_is_journaled(homed, journal_path):
    emu, arm = homed
    before, sends = emu.commands(), arm.journal.sends
    with pytest.raises(CollisionError) as refused:
        arm.move_joints(INTO_THE_TABLE)
    message = str(refused.value)
    assert "\n" not in message
    assert message.startswith("move refused by the collision check, nothing sent: the target puts")
    assert "– table (obstacle" in message and "shoulder=0.7000" in message
    assert refused.value.contact.b == "table"
    with pytest.raises(CollisionError, match="jog refused.*table"):
        arm.jog("shoulder", 0.7)
    assert emu.commands() == before  # not one byte reached the controller
    assert arm.journal.sends == sends
    records = _records(journal_path, "collision")
    assert [(r["where"], r["operation"], r["b"]) for r in records] == [
        ("target", "move", "table"),
        ("target", "jog", "table"),
    ]
    assert records[0]["message"] == message
    assert records[0]["q"][1] == pytest.approx(0.7, abs=RESOLUTION[1])
    # A refusal is not a fault: the session goes on and closes clean.
    arm.move_joints([0.2, -0.3, 0.4, 0.1, 0.0])
    assert len(emu.commands()) > len(before)
    arm.close()
    assert read_journal(journal_path)[-1]["clean"] is True


def test_a_path_through_the_keep_out_box_sends_nothing(homed, guard, journal_path):
    emu, arm = homed
    _assert_only_the_motor_path_collides(guard, THROUGH_THE_BOX)
    start, target = THROUGH_THE_BOX
    arm.move_joints(start)  # free, from home
    before = emu.commands()
    with pytest.raises(CollisionError, match=r"motors' path brings hand_link – keep_out .* % of"):
        arm.move_joints(target)
    assert emu.commands() == before
    (record,) = _records(journal_path, "collision")
    assert record["where"] == "path" and record["b"] == "keep_out"
    assert 0 < record["percent"] < 100


def test_a_world_move_into_the_table_sends_nothing(homed, journal_path):
    emu, arm = homed
    before = emu.commands()
    with pytest.raises(CollisionError, match=r"goto \(all 2 IK branches\) refused.*– table"):
        arm.move_to([0.40, 0.0, -0.02], pitch=math.pi / 2)
    assert emu.commands() == before
    (record,) = _records(journal_path, "collision")
    assert record["operation"].startswith("goto") and record["b"] == "table"
    assert record["target"] == pytest.approx([0.40, 0.0, -0.02])


def test_free_moves_run_as_before(homed, true_q, rhino, journal_path):
    emu, arm = homed
    (workcell,) = [r for r in read_journal(journal_path) if r.get("what") == "workcell"]
    assert workcell["obstacles"] == ["table", "keep_out"] and workcell["padding"] == 0.005
    q_target = np.array([0.3, -0.5, 0.8, 0.4, 0.0, 0.004])
    state = arm.move_joints(q_target)
    assert np.all(np.abs(true_q(emu) - q_target) <= 0.5 * RESOLUTION + 1e-12)
    q_goal = np.array([-0.5, -0.6, 1.1, 0.4, -1.0, 0.004])
    point = rhino.fk(q_goal, "tool")[:3, 3]
    pitch, roll = gripper_pitch_roll(rhino, q_goal)
    state = arm.move_to(point, pitch=pitch, roll=roll)
    assert np.linalg.norm(state.position - point) < 3e-3
    arm.grip("close")
    arm.grip("open")
    assert _records(journal_path, "collision") == []


def _fixture_scene(tmp_path, rhino):
    """The default workcell plus a small fixture hanging between the open jaws at home."""
    q_open = HOME.copy()
    q_open[-1] = 0.03
    T = rhino.fk(q_open, "hand_link")
    centre = T[:3, :3] @ [0.0, 0.015, 0.147] + T[:3, 3]  # 7 mm clear of each finger
    path = tmp_path / "fixture.toml"
    table = default_scene(rhino).path.read_text()
    path.write_text(
        table
        + '\n[[obstacles]]\nname = "fixture"\nshape = "box"\nsize = [0.02, 0.008, 0.014]\n'
        + f"xyz = {centre.tolist()}\nrpy = [{math.pi}, 0, 0]\n"
    )
    return path, q_open


def test_closing_the_gripper_onto_an_obstacle_sends_nothing(
    emulator, open_arm, resume_journal, journal_path, tmp_path, rhino
):
    scene, q_open = _fixture_scene(tmp_path, rhino)
    emu = emulator()
    resume_journal(journal_path, **_counts(q_open))
    arm = open_arm(emu, resume=True, scene=scene)
    assert arm.collisions() == []  # the jaws are open around it
    before = emu.commands()
    with pytest.raises(CollisionError, match="grip close refused.*gripper_jaw – fixture"):
        arm.grip("close")
    assert emu.commands() == before
    (record,) = _records(journal_path, "collision")
    assert record["operation"] == "grip close" and record["b"] == "fixture"
    assert arm.state().q[-1] == pytest.approx(0.03)  # a refusal: the session goes on
    arm.close()
    assert read_journal(journal_path)[-1]["clean"] is True


def test_a_posture_in_collision_allows_only_moves_that_back_out(
    emulator, open_arm, resume_journal, journal_path, true_counts
):
    q_in = HOME.copy()
    q_in[1] = 0.2  # the shoulder 100 counts down: the tool 8.5 mm into the table
    emu = emulator()
    resume_journal(journal_path, **_counts(q_in))
    arm = open_arm(emu, resume=True)
    contacts = arm.collisions()
    assert contacts and contacts[0].b == "table"
    (posture,) = _records(journal_path, "collision")
    assert posture["where"] == "posture" and posture["b"] == "table"
    before = emu.commands()
    deeper = q_in.copy()
    deeper[1] = 0.3
    with pytest.raises(CollisionError, match="starts in collision.*only moves that back out"):
        arm.move_joints(deeper)
    sideways_into_the_box = [2.28, 0.2, 0.0, 0.0, 0.0]  # the waist swings into the keep-out box
    with pytest.raises(CollisionError, match="keep_out"):
        arm.move_joints(sideways_into_the_box)
    assert emu.commands() == before
    start = true_counts(emu)
    arm.move_joints(HOME)  # the shoulder back up: out of the table
    assert true_counts(emu)["E"] == start["E"] - 100
    assert arm.collisions() == []


def test_the_shell_prints_a_refusal_and_goes_on(emulator, open_arm, resume_journal, journal_path):
    q_in = HOME.copy()
    q_in[1] = 0.2
    emu = emulator()
    resume_journal(journal_path, **_counts(q_in))
    out = io.StringIO()
    shell = RhinoShell(open_arm(emu, resume=True), out=out)
    shell.run(["state", "move 0 0.3 0 0 0", "move 0 0 0 0 0", "state"])
    lines = out.getvalue().splitlines()
    assert shell.failed == 1
    assert any(line.startswith("WARNING the arm is in collision") for line in lines)
    (error,) = [line for line in lines if line.startswith("error:")]
    assert "move refused by the collision check, nothing sent" in error
    assert "WARNING" not in lines[-1] and lines[-1].startswith("tool")


def test_the_cli_refuses_before_homing_and_takes_a_scene_file(capsys, tmp_path, monkeypatch, rhino):
    monkeypatch.chdir(tmp_path)
    journal = tmp_path / "cli.jsonl"
    fast = emulate_options()
    code = main(["rhino", "move", "0", "0.7", "0", "0", "0", *fast, "--journal", str(journal)])
    _out, err = capsys.readouterr()
    assert code == 2
    (line,) = err.strip().splitlines()
    assert line.startswith("kinframe: error: move refused by the collision check, nothing sent")
    assert [r["cmd"] for r in _records(journal, "send")] == ["Q"]  # no homing, no move
    # --scene none is not a thing: a workcell without the table must be a file.
    with pytest.raises(SystemExit) as stopped:
        main(["rhino", "status", "--scene", "none", *fast])
    assert stopped.value.code == 2
    assert "write a scene file without them" in capsys.readouterr().err
    # A scene file and a padding are used, and journaled.
    bare = tmp_path / "bare.toml"
    bare.write_text('name = "bare bench"\n')
    workcell = ["--scene", str(bare), "--padding", "0.002"]
    argv = ["rhino", "move", "0", "0.3", "0", "0", "0", *fast, *workcell, "--json"]
    code = main([*argv, "--journal", str(journal)])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert json.loads(out)["homed"] is True
    cell = [r for r in read_journal(journal) if r.get("what") == "workcell"][-1]
    assert cell["path"] == str(bare) and cell["obstacles"] == [] and cell["padding"] == 0.002
