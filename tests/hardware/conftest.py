"""Fixtures of the hardware tests: emulator processes on real pseudo-terminals, fast settings.

Every emulator is a separate process (``python -m kinframe_hardware.emulator``) stopped at teardown.
Tests run the motors at 20,000 steps/s with millisecond polling so the group stays fast; the
protocol and the driver are the same as at the real arm's few hundred steps/s.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from kinframe_hardware.arm import RhinoArm
from kinframe_hardware.calibration import default_calibration
from kinframe_hardware.controller import MotionSettings
from kinframe_hardware.emulator.process import EmulatorProcess
from kinframe_hardware.link import LinkSettings

FAST_RATE = 20000
FAST_EMULATOR = ("--rate", str(FAST_RATE), "--reset-time", "0.01")
FAST_LINK = LinkSettings(timeout=0.3, retries=3, reset_settle=0.02)
FAST_MOTION = MotionSettings(poll_interval=0.0, stall_time=0.05)
#: The emulator's gripper zero: homing opens it this many counts from the closed stop
#: (the default calibration's 4 mm home opening at 2.5 counts/mm).
GRIPPER_HOME_OPEN = 10


@pytest.fixture
def emulator(tmp_path: Path) -> Callable[..., EmulatorProcess]:
    """Start emulators: ``emulator("--stall", "E")``; each is stopped at teardown."""
    started: list[EmulatorProcess] = []

    def start(*args: str, fast: bool = True) -> EmulatorProcess:
        workdir = tmp_path / f"emulator{len(started)}"
        options = [*(FAST_EMULATOR if fast else ()), *args]
        emu = EmulatorProcess(options, workdir=workdir).start()
        started.append(emu)
        return emu

    yield start
    for emu in started:
        emu.stop()


@pytest.fixture
def journal_path(tmp_path: Path) -> Path:
    return tmp_path / "session.jsonl"


def _write_resume_journal(path: Path, **counts: int) -> Path:
    record = {
        "t": 0,
        "seq": 1,
        "session": "earlier",
        "kind": "close",
        "clean": True,
        "homed": True,
        "counts": {**dict.fromkeys("FEDCBA", 0), **counts},
    }
    path.write_text(json.dumps(record) + "\n")
    return path


@pytest.fixture(scope="session")
def resume_journal() -> Callable[..., Path]:
    """``resume_journal(path, A=…)``: a journal whose last session closed cleanly and homed, at
    zero counts unless given (so a ``resume=True`` session needs no homing)."""
    return _write_resume_journal


@pytest.fixture
def make_arm(rhino, journal_path: Path) -> Callable[..., RhinoArm]:
    """``make_arm(emu, **kwargs)``: a :class:`RhinoArm` on an emulator, not opened, with the fast
    link and motion settings, the rhino robot and the test's journal unless given."""

    def make(emu: EmulatorProcess, **kwargs) -> RhinoArm:
        kwargs.setdefault("link", FAST_LINK)
        kwargs.setdefault("motion", FAST_MOTION)
        kwargs.setdefault("robot", rhino)
        kwargs.setdefault("journal", journal_path)
        return RhinoArm(emu.port, **kwargs)

    return make


@pytest.fixture
def open_arm(make_arm) -> Callable[..., RhinoArm]:
    """Open a fast :class:`RhinoArm` session on an emulator (closed at teardown)."""
    opened: list[RhinoArm] = []

    def open_(emu: EmulatorProcess, **kwargs) -> RhinoArm:
        arm = make_arm(emu, **kwargs).open()
        opened.append(arm)
        return arm

    yield open_
    for arm in opened:
        arm.close()


def _true_counts(emu: EmulatorProcess) -> dict[str, int]:
    motors = emu.state()["motors"]
    counts = {m: motors[m]["relative"] for m in "BCDEF"}
    counts["A"] = motors["A"]["relative"] - GRIPPER_HOME_OPEN
    return counts


@pytest.fixture(scope="session")
def true_counts() -> Callable[[EmulatorProcess], dict[str, int]]:
    """The emulator's true motor positions in the host's count frame (zero = home).

    Arm axes: counts from the landmark (the middle of the switch band); the gripper: counts
    from its closed stop, less the home opening.
    """
    return _true_counts


@pytest.fixture(scope="session")
def true_q() -> Callable[[EmulatorProcess], np.ndarray]:
    """Joint values of the emulated arm [rad, m] (its truth is the default calibration)."""
    calibration = default_calibration()
    return lambda emu: calibration.counts_to_q(_true_counts(emu))


@pytest.fixture(scope="session")
def fast_link() -> LinkSettings:
    return FAST_LINK


@pytest.fixture(scope="session")
def fast_motion() -> MotionSettings:
    return FAST_MOTION
