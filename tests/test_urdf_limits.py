"""Models beyond the size limits are refused in one line before Pinocchio builds them, and each
limit can be raised through its environment variable (kinframe.urdf.URDF_LIMITS)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from kinframe import load_robot
from kinframe.cli import EXIT_ERROR
from kinframe.exceptions import ConfigurationError, URDFError
from kinframe.urdf import URDF_LIMITS, _check_urdf_xml

LIMIT_SETTINGS = ("KINFRAME_MAX_URDF_BYTES", "KINFRAME_MAX_JOINTS", "KINFRAME_MAX_LINKS")


@pytest.fixture(autouse=True)
def default_limits(monkeypatch):
    """Every test starts from the documented defaults, whatever the caller's environment."""
    for setting in URDF_LIMITS:
        monkeypatch.delenv(setting, raising=False)


def _joint(i: int, parent: str, kind: str) -> str:
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>' if kind != "fixed" else ""
    return (
        f'<joint name="j{i}" type="{kind}"><parent link="{parent}"/><child link="l{i}"/>'
        f'<origin xyz="0 0 0.01"/><axis xyz="0 0 1"/>{limit}</joint>'
    )


def write_urdf(path: Path, n: int, *, kind: str = "revolute", star: bool = False) -> Path:
    """A robot of ``n`` joints after link l0: a chain (each on the last) or a star (all on l0)."""
    parts = ['<?xml version="1.0"?>', '<robot name="generated">', '<link name="l0"/>']
    for i in range(1, n + 1):
        parts += [f'<link name="l{i}"/>', _joint(i, "l0" if star else f"l{i - 1}", kind)]
    path.write_text("\n".join([*parts, "</robot>"]))
    return path


def kinframe_info(path: Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    full_env = {k: v for k, v in os.environ.items() if k not in URDF_LIMITS}
    return subprocess.run(
        [sys.executable, "-m", "kinframe.cli", "info", str(path)],
        capture_output=True,
        text=True,
        env={**full_env, **(env or {})},
        timeout=120,
    )


def test_documented_defaults():
    assert {k: v[0] for k, v in URDF_LIMITS.items()} == {
        "KINFRAME_MAX_URDF_BYTES": 10_000_000,
        "KINFRAME_MAX_JOINTS": 200,
        "KINFRAME_MAX_LINKS": 2000,
        "KINFRAME_MAX_DEPTH": 500,
    }


@pytest.mark.parametrize("name", ["tiago_dual", "talos_full", "g1_with_hands"])
def test_the_largest_example_robot_data_robots_load(name):
    robot = load_robot(name)
    assert robot.model.njoints > 30


def test_a_chain_at_the_joint_limit_passes_and_one_more_is_refused(tmp_path):
    # The check alone: building 200 joints would take half a gigabyte (64·n³ bytes).
    _check_urdf_xml(write_urdf(tmp_path / "chain200.urdf", 200))
    path = write_urdf(tmp_path / "chain201.urdf", 201)
    with pytest.raises(URDFError) as err:
        load_robot(str(path))
    message = str(err.value)
    assert "\n" not in message
    assert str(path) in message
    assert "201 moving joints, more than the limit of 200" in message
    assert "KINFRAME_MAX_JOINTS=201" in message


def test_fixed_joints_do_not_count_as_moving_joints(tmp_path):
    robot = load_robot(str(write_urdf(tmp_path / "fixed.urdf", 300, kind="fixed", star=True)))
    assert robot.nq == 0
    assert robot.model.nframes > 300


def test_the_joint_limit_can_be_raised(tmp_path, monkeypatch):
    path = write_urdf(tmp_path / "chain8.urdf", 8)
    monkeypatch.setenv("KINFRAME_MAX_JOINTS", "7")
    with pytest.raises(URDFError, match="8 moving joints, more than the limit of 7"):
        load_robot(str(path))
    monkeypatch.setenv("KINFRAME_MAX_JOINTS", "8")
    assert load_robot(str(path)).nq == 8


def test_a_chain_one_joint_deeper_than_the_depth_limit_is_refused_and_can_be_raised(
    tmp_path, monkeypatch
):
    # Fixed joints: no degrees of freedom, only depth (Pinocchio's parser crashes near 4000).
    path = write_urdf(tmp_path / "deep.urdf", 501, kind="fixed")
    with pytest.raises(URDFError) as err:
        load_robot(str(path))
    assert "501 joints in its longest chain, more than the limit of 500" in str(err.value)
    assert "KINFRAME_MAX_DEPTH=501" in str(err.value)
    _check_urdf_xml(write_urdf(tmp_path / "deep500.urdf", 500, kind="fixed"))
    monkeypatch.setenv("KINFRAME_MAX_DEPTH", "501")
    robot = load_robot(str(path))
    assert robot.model.nframes > 501


def test_one_link_more_than_the_link_limit_is_refused_and_can_be_raised(tmp_path, monkeypatch):
    path = write_urdf(tmp_path / "wide.urdf", 2000, kind="fixed", star=True)  # 2001 links
    with pytest.raises(URDFError, match="2001 links, more than the limit of 2000"):
        load_robot(str(path))
    _check_urdf_xml(write_urdf(tmp_path / "wide1999.urdf", 1999, kind="fixed", star=True))
    monkeypatch.setenv("KINFRAME_MAX_LINKS", "2001")
    assert load_robot(str(path)).model.nframes > 2001


def _padded(path: Path, size: int) -> Path:
    write_urdf(path, 2)
    body = path.read_text().replace("</robot>", "")
    pad = size - len(body.encode()) - len("<!---->\n</robot>")
    path.write_text(body + "<!--" + "x" * pad + "-->\n</robot>")
    assert path.stat().st_size == size
    return path


def test_a_file_over_the_size_limit_is_refused_and_can_be_raised(tmp_path, monkeypatch):
    path = _padded(tmp_path / "big.urdf", 10_000_001)
    with pytest.raises(URDFError) as err:
        load_robot(str(path))
    assert "10000001 bytes, more than the limit of 10000000" in str(err.value)
    assert "KINFRAME_MAX_URDF_BYTES=10000001" in str(err.value)
    monkeypatch.setenv("KINFRAME_MAX_URDF_BYTES", "10000001")
    assert load_robot(str(path)).nq == 2


@pytest.mark.parametrize("value", ["abc", "0", "-5", "1.5"])
def test_a_setting_that_is_not_a_positive_whole_number_is_one_line(tmp_path, monkeypatch, value):
    monkeypatch.setenv("KINFRAME_MAX_JOINTS", value)
    with pytest.raises(ConfigurationError) as err:
        load_robot(str(write_urdf(tmp_path / "r.urdf", 2)))
    assert f"KINFRAME_MAX_JOINTS={value!r} is not a positive whole number" in str(err.value)


@pytest.mark.parametrize(
    ("setting", "make", "count"),
    [
        ("KINFRAME_MAX_JOINTS", lambda p: write_urdf(p, 201), 201),
        ("KINFRAME_MAX_LINKS", lambda p: write_urdf(p, 2000, kind="fixed", star=True), 2001),
        ("KINFRAME_MAX_DEPTH", lambda p: write_urdf(p, 501, kind="fixed"), 501),
        ("KINFRAME_MAX_URDF_BYTES", lambda p: _padded(p, 10_000_001), 10_000_001),
    ],
)
def test_cli_refuses_each_limit_in_one_line_and_obeys_the_setting(tmp_path, setting, make, count):
    path = make(tmp_path / "robot.urdf")
    proc = kinframe_info(path)
    assert proc.returncode == EXIT_ERROR, proc.stderr
    assert proc.stdout == ""
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1
    assert str(path) in lines[0]
    assert f"{count} " in lines[0]
    assert f"{setting}={count}" in lines[0]
    if setting != "KINFRAME_MAX_JOINTS":  # raising it would build a 0.6 GB model
        raised = kinframe_info(path, {setting: str(count)})
        assert raised.returncode == 0, raised.stderr
        assert "generated" in raised.stdout
