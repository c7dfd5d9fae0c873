"""`kinframe view` on URDFs with package:// meshes: found, given with --package-dir, or skipped."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from kinframe import Robot, load_robot
from kinframe.cli import EXIT_ERROR
from kinframe.exceptions import MeshNotFoundError
from kinframe.viz import Viewer

PREFIX = "/meshcat/kinframe"
RUNNER = "import sys; from kinframe.cli import main; sys.exit(main())"

#: Two links whose meshes live in package 'gripper_meshes', which is nowhere near the URDF.
BROKEN = """<?xml version="1.0"?>
<robot name="broken_arm">
  <link name="base_link">
    <visual><geometry><mesh filename="package://gripper_meshes/base.stl"/></geometry></visual>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/><child link="arm"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <link name="arm">
    <visual><geometry><mesh filename="package://gripper_meshes/arm.stl"/></geometry></visual>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="arm"/><child link="tool"/><origin xyz="0.5 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
"""


@pytest.fixture
def broken(write_cube_stl, tmp_path, monkeypatch):
    """(URDF path, a folder holding package 'gripper_meshes'), ROS_PACKAGE_PATH unset."""
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    urdf = tmp_path / "robot" / "broken.urdf"
    urdf.parent.mkdir()
    urdf.write_text(BROKEN)
    packages = tmp_path / "elsewhere"
    write_cube_stl(packages / "gripper_meshes" / "base.stl", 0.1)
    write_cube_stl(packages / "gripper_meshes" / "arm.stl", 0.05)
    return urdf, packages


def view(kinframe_main, capsys, *argv):
    code = kinframe_main(["view", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


def test_missing_meshes_fail_in_one_line_before_any_server_starts(broken, tmp_path):
    urdf, _ = broken
    # No --zmq-url: without the early check the command would start a server first.
    result = subprocess.run(
        [sys.executable, "-c", RUNNER, "view", str(urdf)],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )
    assert result.returncode == EXIT_ERROR
    assert "Traceback" not in result.stderr and result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(
        f"kinframe: error: mesh 'package://gripper_meshes/base.stl' of {urdf}: "
        "no package folder 'gripper_meshes' holding base.stl in "
    )
    assert "(and 1 other mesh(es) missing)" in lines[0]
    assert "--package-dir DIR" in lines[0] and "--no-visuals" in lines[0]


def test_no_visuals_draws_the_skeleton_and_link_triads(
    local, served_scene, kinframe_main, capsys, broken, meshcat_server
):
    urdf, _ = broken
    code, out, err = view(
        kinframe_main,
        capsys,
        urdf,
        "--no-visuals",
        "--q",
        "pi/2",
        "--zmq-url",
        meshcat_server.zmq_url,
    )
    assert (code, err) == (0, "") and "scene sent" in out
    scene = served_scene(meshcat_server.zmq_url)
    assert scene.paths_under(f"{PREFIX}/robot/visuals") == []
    bars = scene.paths_under(f"{PREFIX}/robot/skeleton")
    # A bar from the base to the shoulder, one along the arm to the tool.
    assert bars == [
        f"{PREFIX}/robot/skeleton/00_shoulder",
        f"{PREFIX}/robot/skeleton/01_tool_joint",
    ]
    # The arm (0.5 m along x) turned by +90° about y points down: the tool is at (0, 0, -0.2).
    robot = Robot.from_urdf(urdf)
    T_tool = robot.fk(np.array([np.pi / 2]), "tool")
    np.testing.assert_allclose(T_tool[:3, 3], [0, 0, -0.2], atol=1e-12)
    segments = [([0, 0, 0], [0, 0, 0.3]), ([0, 0, 0.3], [0, 0, -0.2])]
    for bar, (start, end) in zip(bars, segments, strict=True):
        T = local(scene, bar)  # a bar runs from its origin along its scaled x column
        np.testing.assert_allclose(T[:3, 3], start, atol=1e-6)
        np.testing.assert_allclose(T[:3, 3] + T[:3, 0], end, atol=1e-6)
    # A triad at every link frame shows the orientations the bars cannot.
    links = [f.name for f in robot.model.frames if f.type == pin.FrameType.BODY]
    for link in links:
        assert f"{PREFIX}/frames/{link}/x" in scene.objects
    np.testing.assert_allclose(local(scene, f"{PREFIX}/frames/tool"), T_tool, atol=1e-6)


def test_package_dir_finds_the_meshes(
    local, served_scene, kinframe_main, capsys, broken, meshcat_server
):
    urdf, packages = broken
    code, _, err = view(
        kinframe_main, capsys, urdf, "--package-dir", packages, "--zmq-url", meshcat_server.zmq_url
    )
    assert (code, err) == (0, "")
    scene = served_scene(meshcat_server.zmq_url)
    visuals = scene.paths_under(f"{PREFIX}/robot/visuals")
    assert visuals == [f"{PREFIX}/robot/visuals/arm_0", f"{PREFIX}/robot/visuals/base_link_0"]
    assert scene.paths_under(f"{PREFIX}/robot/skeleton") == []
    # The arm's mesh hangs at the shoulder joint, 0.3 m up, at the neutral configuration.
    np.testing.assert_allclose(local(scene, visuals[0])[:3, 3], [0, 0, 0.3], atol=1e-6)


def test_package_dir_that_does_not_exist_is_refused(kinframe_main, capsys, broken, tmp_path):
    urdf, _ = broken
    code, _, err = view(kinframe_main, capsys, urdf, "--package-dir", tmp_path / "nope")
    assert code == EXIT_ERROR
    assert err.strip() == f"kinframe: error: --package-dir {tmp_path / 'nope'}: no such folder"


def test_the_viewer_api_raises_the_same_error_and_draws_without_visuals(broken, meshcat_server):
    urdf, _ = broken
    robot = Robot.from_urdf(urdf)
    with pytest.raises(MeshNotFoundError, match="--no-visuals"):
        Viewer(robot, zmq_url=meshcat_server.zmq_url)
    with Viewer(robot, zmq_url=meshcat_server.zmq_url, visuals=False) as viewer:
        viewer.show()
        assert not viewer.drawing.has_geometry and viewer.drawing.links


def test_upkie_description_from_pypi_shows_its_meshes(
    local, served_scene, kinframe_main, capsys, meshcat_server
):
    upkie = pytest.importorskip("upkie_description")
    code, _, err = view(kinframe_main, capsys, upkie.URDF_PATH, "--zmq-url", meshcat_server.zmq_url)
    assert (code, err) == (0, "")
    scene = served_scene(meshcat_server.zmq_url)
    visuals = scene.paths_under(f"{PREFIX}/robot/visuals")
    assert len(visuals) == Path(upkie.URDF_PATH).read_text().count("<visual")
    # Each mesh, box and cylinder sits where Pinocchio places it at the neutral configuration.
    robot = load_robot(upkie.URDF_PATH)
    model, data = robot.model, robot.model.createData()
    geometry = robot.visual_model
    gdata = geometry.createData()
    pin.forwardKinematics(model, data, robot.neutral())
    pin.updateGeometryPlacements(model, data, geometry, gdata)
    assert sum(g.meshPath.endswith(".stl") for g in geometry.geometryObjects) > 20
    for gid, geom in enumerate(geometry.geometryObjects):
        T = local(scene, f"{PREFIX}/robot/visuals/{geom.name}")
        np.testing.assert_allclose(T[:3, 3], gdata.oMg[gid].translation, atol=1e-6)


def test_a_mesh_outside_the_package_is_refused_before_any_server_starts(
    write_cube_stl, broken, tmp_path
):
    urdf, packages = broken
    secret = tmp_path / "secret.stl"
    write_cube_stl(secret, 0.2)
    # Climbing out of the package, and out of the URDF's folder: both found, both refused.
    for uri in ("package://gripper_meshes/../../secret.stl", "../secret.stl"):
        escaping = urdf.with_name("escaping.urdf")
        escaping.write_text(BROKEN.replace("package://gripper_meshes/base.stl", uri))
        result = subprocess.run(
            [sys.executable, "-c", RUNNER, "view", escaping, "--package-dir", packages],
            capture_output=True,
            text=True,
            timeout=60,
            cwd=tmp_path,
        )
        assert result.returncode == EXIT_ERROR and result.stdout == ""
        assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
        assert result.stderr.startswith(
            f"kinframe: error: mesh {uri!r} of {escaping} refused: it resolves to {secret}, "
            f"outside the folders meshes may be read from ({packages}, {urdf.parent}"
        ), result.stderr
