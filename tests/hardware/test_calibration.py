"""Encoder counts ↔ joint values, and validation of calibration files."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kinframe_hardware.calibration import (
    JOINTS,
    Calibration,
    default_calibration,
    load_calibration,
)
from kinframe_hardware.exceptions import CalibrationError

DEFAULT = default_calibration()
COUPLED = Calibration.from_dict(
    {
        # The wrist pitch chain passes the elbow: its motor also counts elbow motion.
        "coupling": [
            [1, 0, 0, 0, 0],
            [0, 1, 0, 0, 0],
            [0, 0, 1, 0, 0],
            [0, 0, 0.5, 1, 0],
            [0, 0, 0, 0.2, 1],
        ],
        "joints": {"elbow": {"sign": -1, "offset_rad": 0.1}, "waist": {"offset_rad": -0.2}},
    }
)


def test_defaults_are_protocol_counts_and_urdf_limits(rhino):
    assert DEFAULT.motors == ("F", "E", "D", "C", "B", "A")
    per_degree = [j.counts_per_degree for j in DEFAULT.joints[:5]]
    assert per_degree == pytest.approx([4.4, 8.7, 8.7, 8.7, 3.2])
    assert DEFAULT.joint("gripper").counts_per_mm == pytest.approx(2.5)
    assert list(JOINTS) == rhino.joint_names
    np.testing.assert_allclose(DEFAULT.lower, rhino.lower)
    np.testing.assert_allclose(DEFAULT.upper, rhino.upper)


def test_one_degree_of_shoulder_is_8_7_counts():
    q = np.zeros(6)
    q[1] = math.radians(10)
    q[5] = DEFAULT.offsets[5]
    counts = DEFAULT.counts_by_motor(q)
    assert counts == {"F": 0, "E": 87, "D": 0, "C": 0, "B": 0, "A": 0}
    gripper = DEFAULT.counts_by_motor(np.append(np.zeros(5), 0.03))
    assert gripper["A"] == 65  # (30 mm − 4 mm home opening) × 2.5 counts/mm


@given(
    st.lists(st.integers(-1500, 1500), min_size=6, max_size=6),
    st.sampled_from([DEFAULT, COUPLED]),
)
def test_counts_to_joints_to_counts_is_exact(counts, calibration):
    q = calibration.counts_to_q(counts)
    np.testing.assert_array_equal(calibration.q_to_counts(q), counts)


@given(st.data())
def test_joints_to_counts_to_joints_within_half_a_count(data):
    q = np.array([data.draw(st.floats(j.lower, j.upper)) for j in DEFAULT.joints], dtype=float)
    back = DEFAULT.counts_to_q(DEFAULT.q_to_counts(q))
    resolution = np.array([j.resolution for j in DEFAULT.joints])
    assert np.all(np.abs(back - q) <= 0.5 * resolution + 1e-12)


def test_coupling_makes_one_motor_follow_another_joint():
    q = COUPLED.offsets.copy()
    q[2] += math.radians(20)  # elbow only
    counts = COUPLED.counts_by_motor(q)
    assert counts["D"] == -174  # sign −1
    assert counts["C"] == 87  # half the elbow's 174 counts turn the wrist pitch motor
    assert counts["B"] == 0
    np.testing.assert_allclose(COUPLED.counts_to_q(counts)[2], q[2], atol=0.5 / (8.7 * 57.29))


def test_file_round_trip_json_and_toml(tmp_path):
    path = tmp_path / "cal.json"
    COUPLED.save(path)
    loaded = load_calibration(path)
    np.testing.assert_allclose(loaded.coupling, COUPLED.coupling)
    for a, b in zip(loaded.joints, COUPLED.joints, strict=True):
        assert (a.joint, a.motor, a.sign, a.prismatic) == (b.joint, b.motor, b.sign, b.prismatic)
        assert [a.counts_per_unit, a.offset, a.lower, a.upper] == pytest.approx(
            [b.counts_per_unit, b.offset, b.lower, b.upper], rel=1e-12
        )
    toml = tmp_path / "cal.toml"
    toml.write_text("[joints.waist]\ncounts_per_degree = 17.5\nsign = -1\n")
    mark4 = load_calibration(toml)
    assert mark4.joint("waist").counts_per_degree == pytest.approx(17.5)
    assert mark4.joint("waist").sign == -1
    assert mark4.joint("elbow") == DEFAULT.joint("elbow")


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (
            {"joints": {"elbow": {"counts_per_degree": 0}}},
            "elbow.counts_per_degree must be a positive",
        ),
        ({"joints": {"elbow": {"counts_per_degree": -8.7}}}, "use sign = -1"),
        (
            {"joints": {"gripper": {"counts_per_mm": -1}}},
            "gripper.counts_per_mm must be a positive",
        ),
        ({"joints": {"elbow": {"sign": 2}}}, "elbow.sign must be 1 or -1"),
        ({"joints": {"elbo": {"sign": 1}}}, "unknown joint 'elbo' \\(did you mean elbow\\?\\)"),
        ({"joints": {"elbow": {"gain": 1}}}, "unknown key\\(s\\) gain"),
        ({"joints": {"elbow": {"motor": "X"}}}, "elbow.motor must be one of A–H"),
        ({"joints": {"elbow": {"motor": "F"}}}, "two joints share a motor"),
        ({"joints": {"elbow": {"range_rad": [1, -1]}}}, "is empty"),
        ({"joints": {"elbow": {"range_rad": [-3, 3]}}}, "exceeds the URDF limits"),
        ({"joints": {"elbow": {"offset_rad": "x"}}}, "must be a number"),
        ({"coupling": [[1, 0], [0, 1]]}, "coupling must be 6×6 \\(or 5×5"),
        ({"coupling": np.ones((5, 5)).tolist()}, "singular"),
        ({"format": "other/2"}, "format"),
        ({"gains": {}}, "unknown key\\(s\\) gains"),
    ],
)
def test_invalid_files_are_refused_with_the_entry_named(tmp_path, content, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(content))
    with pytest.raises(CalibrationError, match=message) as info:
        load_calibration(path)
    assert str(path) in str(info.value)


def test_unreadable_files(tmp_path):
    with pytest.raises(CalibrationError, match="cannot read"):
        load_calibration(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(CalibrationError, match="not valid JSON"):
        load_calibration(bad)


def test_wrong_sizes_are_refused():
    with pytest.raises(CalibrationError, match="expected 6 joint values"):
        DEFAULT.q_to_counts([0.0] * 5)
    with pytest.raises(CalibrationError, match="counts missing for motors A"):
        DEFAULT.counts_to_q({"B": 0, "C": 0, "D": 0, "E": 0, "F": 0})


# -- plausible values only ----------------------------------------------------------------------
SHOULDER_SCALES = (
    r"\[7.83, 9.57\] \(Mark III: 8.7 ± 10%\) or \[31.41, 38.39\] \(Mark IV: 34.9 ± 10%\)"
)


@pytest.mark.parametrize(
    ("content", "line"),
    [
        # The files: each drove the shoulder to -2.427 rad, past its -2.36 limit.
        (
            {"joints": {"shoulder": {"offset_rad": 3.0}}},
            r"shoulder.offset_rad = 3 rad is outside the joint's range \[-2.36, 0.79\] rad",
        ),
        (
            {"joints": {"shoulder": {"counts_per_degree": 87}}},
            r"shoulder.counts_per_degree = 87 is outside the plausible range " + SHOULDER_SCALES,
        ),
        (
            {"joints": {"shoulder": {"counts_per_degree": 1e17}}},
            r"shoulder.counts_per_degree = 1e\+17 is outside the plausible range "
            + SHOULDER_SCALES,
        ),
        (
            {"joints": {"shoulder": {"counts_per_degree": 1e300}}},
            r"shoulder.counts_per_degree = 1e\+300 is outside the plausible range",
        ),
        # ... and the one that moved nothing.
        (
            {"joints": {"shoulder": {"counts_per_degree": 1e-300}}},
            r"shoulder.counts_per_degree = 1e-300 is outside the plausible range",
        ),
        (
            {"joints": {"elbow": {"offset_rad": 0.5, "range_rad": [-1.0, 0.4]}}},
            r"elbow.offset_rad = 0.5 rad is outside the joint's range \[-1, 0.4\] rad",
        ),
        (
            {"joints": {"wrist_roll": {"counts_per_degree": 32}}},
            r"wrist_roll.counts_per_degree = 32 is outside the plausible range \[2.88, 3.52\] "
            r"\(Mark III: 3.2 ± 10%\) or \[11.52, 14.08\] \(Mark IV: 12.8 ± 10%\)",
        ),
        (
            {"joints": {"gripper": {"counts_per_mm": 25}}},
            r"gripper.counts_per_mm = 25 is outside the plausible range \[1.875, 3.125\] "
            r"\(Mark III: 2.5 ± 25%\)",
        ),
        (
            {"joints": {"gripper": {"offset_m": 0.05}}},
            r"gripper.offset_m = 0.05 m is outside the joint's range \[0, 0.03\] m",
        ),
        (
            {
                "coupling": [
                    [1, 0, 0, 0, 0],
                    [0, 10, 0, 0, 0],
                    [0] * 2 + [1, 0, 0],
                    [0] * 3 + [1, 0],
                    [0] * 4 + [1],
                ]
            },
            r"coupling\[1\]\[1\] = 10 must be 1",
        ),
        (
            {
                "coupling": [
                    [1, 0, 0, 0, 0],
                    [0, 1, 0, 0, 0],
                    [0, 1e300, 1, 0, 0],
                    [0] * 3 + [1, 0],
                    [0] * 4 + [1],
                ]
            },
            r"coupling\[2\]\[1\] = 1e\+300 is outside the plausible range \[-1, 1\]",
        ),
    ],
)
def test_implausible_values_are_refused_in_one_line(tmp_path, rhino, content, line):
    path = tmp_path / "implausible.json"
    path.write_text(json.dumps(content))
    with pytest.raises(CalibrationError) as info:
        load_calibration(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"calibration {path}: ")
    assert re.search(line, message), message
    # A session refuses the file before it opens the port: nothing can be sent.
    from kinframe_hardware.arm import RhinoArm

    with pytest.raises(CalibrationError):
        RhinoArm("/dev/null-port", calibration=path, robot=rhino)


def test_the_tolerance_is_ten_percent_of_the_documented_scale(tmp_path):
    path = tmp_path / "near.json"
    near = {
        "shoulder": {"counts_per_degree": 8.7 * 1.09},
        "elbow": {"counts_per_degree": 34.9 * 0.91},  # a Mark IV
        "gripper": {"counts_per_mm": 2.5 * 1.2},
    }
    path.write_text(json.dumps({"joints": near}))
    calibration = load_calibration(path)
    assert calibration.joint("shoulder").counts_per_degree == pytest.approx(9.483)
    calibration.save(path)  # saved and loaded again, the values stay accepted
    load_calibration(path)
    for joint, value in (("shoulder", 8.7 * 1.11), ("elbow", 34.9 * 0.89), ("waist", 4.4 * 0.89)):
        path.write_text(json.dumps({"joints": {joint: {"counts_per_degree": value}}}))
        with pytest.raises(CalibrationError, match=f"{joint}.counts_per_degree = {value:.6g} is"):
            load_calibration(path)


def test_the_cli_refuses_an_implausible_file_in_one_line(tmp_path, capsys):
    from kinframe.cli import main

    path = tmp_path / "typo.json"
    path.write_text(json.dumps({"joints": {"shoulder": {"counts_per_degree": 87}}}))
    argv = ["rhino", "move", "0", "-2.3", "0", "0", "0", "--port", str(tmp_path / "no-port")]
    code = main([*argv, "--calibration", str(path), "--no-journal"])
    _out, err = capsys.readouterr()
    assert code == 2
    assert err.count("\n") == 1
    assert err.startswith(f"kinframe: error: calibration {path}: shoulder.counts_per_degree = 87 ")


def test_counts_beyond_the_register_range_are_refused_not_wrapped():
    q = DEFAULT.offsets.copy()
    q[1] = -2.0
    assert DEFAULT.q_to_counts(q)[1] == round(-2.0 * 8.7 * 180 / math.pi)
    for huge in (1e17, 1e300, -1e308):
        q[1] = huge
        with pytest.raises(CalibrationError, match=r"E=.* beyond the ±32767 counts"):
            DEFAULT.q_to_counts(q)
    q[1] = np.nan
    with pytest.raises(CalibrationError, match="joint values must be finite, got 0, nan"):
        DEFAULT.q_to_counts(q)


def test_a_coupling_spreads_a_motors_count_bound_over_the_joints_it_drives():
    bounds = {"F": 0, "E": 0, "D": 10, "C": 0, "B": 0, "A": 0}
    margin = COUPLED.q_margin(bounds)
    per_count = math.radians(1 / 8.7)
    # Motor D (elbow) counts the elbow alone; through the coupling, undoing the elbow's share
    # in motor C's count makes the wrist pitch uncertain by half of it, the roll by a fifth of that.
    np.testing.assert_allclose(margin[:5], np.array([0, 0, 10, 5, 1]) * per_count, atol=1e-15)
    assert margin[5] == 0.0
