"""`kinframe view ROBOT --zmq-url` for every bundled robot, as a user runs it (a real
subprocess): exit 0, no traceback, and the server then holds that robot's visuals, one per
geometry of its URDF (the other commands: tests/cli/test_every_command.py)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from kinframe import load_robot
from kinframe.registry import BUNDLED
from kinframe.viz.connection import connect
from kinframe.viz.scene import parse_scene

VISUALS = "/meshcat/kinframe/robot/visuals"


@pytest.mark.parametrize("robot", list(BUNDLED))
def test_view_sends_every_bundled_robot(robot, meshcat_server):
    proc = subprocess.run(
        [sys.executable, "-m", "kinframe.cli", "view", robot, "--zmq-url", meshcat_server.zmq_url],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    assert f"{robot}: viewer at {meshcat_server.web_url}" in proc.stdout
    assert "scene sent" in proc.stdout
    window = connect(meshcat_server.zmq_url)
    try:
        scene = parse_scene(window.get_scene())
    finally:
        window.close()
    geometries = load_robot(robot).visual_model.geometryObjects
    assert geometries, f"{robot} has no visual geometry"
    shown = {path.rsplit("/", 1)[-1] for path in scene.paths_under(VISUALS)}
    assert shown == {g.name for g in geometries}
