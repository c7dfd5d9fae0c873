"""The viewer against a real meshcat server: what it sends is what the server holds."""

import sys

import numpy as np
import pinocchio as pin
import pytest

from kinframe import FrameNotFoundError, KinframeError, MissingExtraError, load_robot
from kinframe.viz import Viewer, ViewerError

PREFIX = "/meshcat/kinframe"

NO_VISUAL_URDF = """<?xml version="1.0"?>
<robot name="bare_2r">
  <link name="base_link"/>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <link name="l1"/>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.7 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <link name="l2"/>
  <joint name="tip_joint" type="fixed">
    <parent link="l2"/><child link="tip"/><origin xyz="0.4 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
"""


def test_planar_2r_geometry_reaches_the_server_at_q(local, viewer_for, planar_2r):
    q = np.array([0.5, 0.8])
    viewer = viewer_for(planar_2r)
    viewer.show(q)
    scene = viewer.scene()
    geometry = [f"{PREFIX}/robot/visuals/{g.name}" for g in planar_2r.visual_model.geometryObjects]
    assert len(geometry) == 6 and sorted(geometry) == sorted(viewer.paths["geometry"])
    assert scene.paths_under(f"{PREFIX}/robot") == sorted(geometry)
    assert all(scene.objects[p] == "Mesh" for p in geometry)
    # Every geometry node sits where Pinocchio places it.
    data = planar_2r.model.createData()
    gdata = planar_2r.visual_model.createData()
    pin.forwardKinematics(planar_2r.model, data, q)
    pin.updateGeometryPlacements(planar_2r.model, data, planar_2r.visual_model, gdata)
    for gid, path in enumerate(geometry):
        np.testing.assert_allclose(local(scene, path), gdata.oMg[gid].homogeneous, atol=1e-6)
    # The camera was framed: the shift puts the target at the page's origin.
    np.testing.assert_allclose(
        scene.transforms["/meshcat"][:3, 3], -viewer.camera.target, atol=1e-9
    )
    offset = viewer.camera.position - viewer.camera.target
    np.testing.assert_allclose(
        scene.properties["/Cameras/default/rotated/<object>"]["position"],
        [offset[0], offset[2], -offset[1]],
        atol=1e-9,
    )


def test_frame_triads_follow_the_robot(local, viewer_for, planar_2r):
    viewer = viewer_for(planar_2r)
    viewer.show([0.3, -1.1])
    assert viewer.add_frames(["world", "base_link", "tool"]) == ["world", "base_link", "tool"]
    q = np.array([1.0, 0.5])
    viewer.show(q)
    scene = viewer.scene()
    np.testing.assert_allclose(local(scene, f"{PREFIX}/frames/world"), np.eye(4), atol=1e-9)
    np.testing.assert_allclose(
        local(scene, f"{PREFIX}/frames/tool"), planar_2r.fk(q, "tool"), atol=1e-6
    )
    # The x axis bar of the tool triad ends 15 % of the robot's size along the tool's x.
    x_end = local(scene, f"{PREFIX}/frames/tool/x") @ [1.0, 0.0, 0.0, 1.0]
    tool = planar_2r.fk(q, "tool")
    np.testing.assert_allclose(x_end[:3], tool[:3, 3] + 0.15 * viewer.size * tool[:3, 0], atol=1e-6)
    axes = scene.paths_under(f"{PREFIX}/frames/tool")
    assert [p.rsplit("/", 1)[1] for p in axes] == ["x", "y", "z"]


def test_all_frames_and_unknown_frame(viewer_for, rhino):
    viewer = viewer_for(rhino)
    assert viewer.add_frames("all") == rhino.frame_names
    scene = viewer.scene()
    assert len(scene.paths_under(f"{PREFIX}/frames")) == 3 * len(rhino.frame_names)
    with pytest.raises(FrameNotFoundError, match="did you mean tool"):
        viewer.add_frames(["tol"])


def test_velocity_ellipsoid_axes_and_lengths(local, viewer_for, rhino):
    viewer = viewer_for(rhino)
    q = np.array([0.3, -0.8, 1.0, 0.4, 0.0, 0.0])
    viewer.show(q)
    c, s = np.cos(0.4), np.sin(0.4)
    axes = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    lengths = np.array([0.3, 0.1, 0.05])
    viewer.add_ellipsoid(axes, lengths, frame="tool", scale=0.5)
    T = local(viewer.scene(), f"{PREFIX}/ellipsoids/ellipsoid")
    np.testing.assert_allclose(T[:3, 3], rhino.position(q, "tool"), atol=1e-9)
    # The unit sphere is stretched to semi-axes 0.5·lengths along the given directions.
    np.testing.assert_allclose(T[:3, :3], axes * (0.5 * lengths), atol=1e-9)


def test_planar_ellipse_is_a_thin_disc_in_the_plane(viewer_for, planar_2r):
    viewer = viewer_for(planar_2r)
    U = np.array([[0.0, -1.0], [1.0, 0.0]])
    T = viewer.add_ellipsoid(U, [0.4, 0.0], center=[1.0, 0.5], name="singular")
    np.testing.assert_allclose(T[:3, 3], [1.0, 0.5, 0.0])
    radii = np.linalg.norm(T[:3, :3], axis=0)
    assert radii[0] == pytest.approx(0.4) and 0 < radii[1] < 1e-5 and radii[2] < 0.01
    np.testing.assert_allclose(T[:3, 0] / radii[0], [0.0, 1.0, 0.0], atol=1e-12)
    assert f"{PREFIX}/ellipsoids/singular" in viewer.scene().objects


@pytest.mark.parametrize(
    "axes, lengths, message",
    [
        (np.eye(3), [1.0, 2.0], "3×3"),
        (np.eye(3) * 2, [1.0, 2.0, 3.0], "orthonormal"),
        (np.eye(2), [1.0, -1.0], "≥ 0"),
        (np.eye(2), [1.0, np.nan], "finite"),
    ],
)
def test_bad_ellipsoids_are_rejected(viewer_for, planar_2r, axes, lengths, message):
    viewer = viewer_for(planar_2r)
    with pytest.raises(KinframeError, match=message):
        viewer.add_ellipsoid(axes, lengths)


def test_point_cloud_with_colours(viewer_for, planar_2r, rng):
    viewer = viewer_for(planar_2r)
    points = rng.uniform(-2, 2, (500, 2))
    colors = rng.uniform(0, 1, (500, 3))
    assert viewer.add_point_cloud(points, colors) == 500
    assert viewer.scene().objects[f"{PREFIX}/points/workspace"] == "Points"
    with pytest.raises(KinframeError, match="N×3"):
        viewer.add_point_cloud(rng.uniform(size=(5, 4)))
    with pytest.raises(KinframeError, match="colors"):
        viewer.add_point_cloud(points, colors[:10])


class FakeTarget:
    """Duck-typed IK target (kinframe.ik.Target has the same two attributes)."""

    position = np.array([1.2, 0.6, 0.0])
    rotation = None


class FakeResult:
    """Duck-typed IK result: both elbow branches of the 2R arm for FakeTarget."""

    def __init__(self, solutions):
        self.solutions = solutions


def test_ik_query_shows_target_and_ghost_branches(local, viewer_for, planar_2r):
    viewer = viewer_for(planar_2r)
    p = FakeTarget.position
    # Closed-form elbow-up/elbow-down branches (test oracle; l1 = l2 = 1).
    c2 = (p @ p - 2.0) / 2.0
    branches = []
    for s2 in (np.sqrt(1 - c2**2), -np.sqrt(1 - c2**2)):
        q2 = np.arctan2(s2, c2)
        q1 = np.arctan2(p[1], p[0]) - np.arctan2(s2, 1 + c2)
        branches.append(np.array([q1, q2]))
    for q in branches:
        np.testing.assert_allclose(planar_2r.position(q, "tool"), p, atol=1e-12)
    assert viewer.show_ik(FakeTarget(), FakeResult(branches)) == 2
    scene = viewer.scene()
    np.testing.assert_allclose(local(scene, f"{PREFIX}/targets/ik")[:3, 3], p)
    for k in range(len(branches)):
        ghost = f"{PREFIX}/ghosts/ik/{k}/visuals"
        paths = scene.paths_under(ghost)
        # The moving links only (the base is fixed to the world and would hide the robot's).
        moving = [g.name for g in planar_2r.visual_model.geometryObjects if g.parentJoint != 0]
        assert sorted(paths) == sorted(f"{ghost}/{name}" for name in moving)
        assert all(scene.properties[path]["color"][3] == pytest.approx(0.35) for path in paths)
        tool_ball = local(scene, f"{ghost}/tool_0")
        np.testing.assert_allclose(tool_ball[:3, 3], p, atol=1e-6)


def test_animation_drives_every_moving_node(local, viewer_for, planar_3r):
    viewer = viewer_for(planar_3r)
    viewer.add_frames(["tool"])
    t = np.linspace(0.0, 2.0, 21)
    Q = np.column_stack([np.sin(t), 0.5 * t, -t])

    class Trajectory:  # duck-typed: anything with .t and .q
        pass

    trajectory = Trajectory()
    trajectory.t, trajectory.q = t, Q
    assert viewer.animate(trajectory) == 21
    scene = viewer.scene()
    expected = set(viewer.paths["geometry"]) | {f"{PREFIX}/frames/tool"}
    assert expected <= set(scene.animated)
    # The keyframes are the transforms a static show() sends (checked here at one pose).
    viewer.show(Q[7])
    scene = viewer.scene()
    for path, T in viewer.drawing.transforms(Q[7]).items():
        np.testing.assert_allclose(local(scene, f"/meshcat/{path}"), T, atol=1e-6)
    with pytest.raises(KinframeError, match="strictly increasing"):
        viewer.animate(t[::-1], Q)
    with pytest.raises(KinframeError, match="21 times but 20"):
        viewer.animate(t, Q[:20])


def test_robot_without_visuals_is_drawn_as_a_skeleton(local, viewer_for, tmp_path):
    urdf = tmp_path / "bare_2r.urdf"
    urdf.write_text(NO_VISUAL_URDF)
    robot = load_robot(urdf)
    viewer = viewer_for(robot)
    q = np.array([0.4, -0.9])
    viewer.show(q)
    scene = viewer.scene()
    # A triad at every link, without asking.
    for link in ("base_link", "l1", "l2", "tip"):
        np.testing.assert_allclose(
            local(scene, f"{PREFIX}/frames/{link}"), robot.fk(q, link), atol=1e-6
        )
    bars = scene.paths_under(f"{PREFIX}/robot/skeleton")
    assert len(bars) == 2 and bars == sorted(viewer.paths["skeleton"])
    assert not scene.paths_under(f"{PREFIX}/robot/visuals")
    # Bar k runs from the elbow (0.7 m) to the tip (0.4 m further): x → the tip.
    elbow = robot.position(q, "l2")
    tip = robot.position(q, "tip")
    T = local(scene, bars[1])
    np.testing.assert_allclose(T[:3, 3], elbow, atol=1e-6)
    np.testing.assert_allclose((T @ [1.0, 0, 0, 1])[:3], tip, atol=1e-6)


def test_visuals_flag_draws_compound_frames_as_bars(local, viewer_for):
    robot = load_robot("compound_frames")
    viewer = viewer_for(robot, visuals=False)
    viewer.show()
    scene = viewer.scene()
    # Figure 3.4's frames 0..4, each with its triad.
    triads = {p.split("/")[4] for p in scene.paths_under(f"{PREFIX}/frames")}
    assert triads == {f"frame_{k}" for k in range(5)}
    assert len(scene.paths_under(f"{PREFIX}/robot/skeleton")) == 3
    assert not scene.paths_under(f"{PREFIX}/robot/visuals")
    np.testing.assert_allclose(
        local(scene, f"{PREFIX}/frames/frame_4"), robot.fk(robot.neutral(), "frame_4"), atol=1e-9
    )


def test_ur5_meshes_reach_the_server(viewer_for, ur5):
    viewer = viewer_for(ur5)
    viewer.show(ur5.neutral())
    scene = viewer.scene()
    meshes = scene.paths_under(f"{PREFIX}/robot/visuals")
    assert len(meshes) == ur5.visual_model.ngeoms == 7
    assert all(scene.objects[p] == "_meshfile_object" for p in meshes)


def test_missing_meshcat_names_the_extra(monkeypatch, planar_2r):
    monkeypatch.setitem(sys.modules, "meshcat", None)  # import meshcat → ImportError
    with pytest.raises(MissingExtraError, match=r"pip install 'kinframe\[viz\]'"):
        Viewer(planar_2r)


def test_overlays_reframe_the_camera_until_it_is_set(viewer_for, planar_2r):
    viewer = viewer_for(planar_2r)
    viewer.show([0.3, 0.4])
    first = viewer.camera
    far = np.array([[4.0, 3.0, 0.0], [4.5, 3.5, 0.0]])
    viewer.add_point_cloud(far, name="far")
    px = viewer.camera.project(far, 800, 600)
    assert np.all((px >= 0) & (px <= [800, 600]))  # the new overlay is in view
    assert not np.allclose(viewer.camera.target, first.target)
    viewer.remove("points/far")  # gone from the scene and from the framing
    assert f"{PREFIX}/points/far" not in viewer.scene().objects
    viewer.frame_camera()
    np.testing.assert_allclose(viewer.camera.target, first.target, atol=1e-12)
    viewer.set_camera(first)
    viewer.add_target([5.0, 5.0])  # a fixed camera stays put
    assert viewer.camera is first


def test_pose_target_gets_a_triad_and_html_export(local, viewer_for, rhino, tmp_path):
    viewer = viewer_for(rhino)
    T = rhino.fk(np.array([0.2, -0.5, 0.7, 0.3, 0.1, 0.0]), "tool")
    np.testing.assert_allclose(viewer.add_target(T), T)
    scene = viewer.scene()
    for axis in "xyz":
        assert f"{PREFIX}/targets/target/{axis}" in scene.objects
    np.testing.assert_allclose(local(scene, f"{PREFIX}/targets/target"), T, atol=1e-9)
    with pytest.raises(KinframeError, match="a target is a position"):
        viewer.add_target([1.0, 2.0, 3.0, 4.0])
    page = viewer.save_html(tmp_path / "scene.html").read_text()
    assert (
        "MeshCat.Viewer" in page and page.count("data:application/octet-binary") == scene.commands
    )


def test_viewer_owns_and_stops_its_server(free_port):
    robot = load_robot("one_dof")
    with Viewer(robot, port=free_port) as viewer:
        assert viewer.url == f"http://127.0.0.1:{free_port}/static/"
        assert viewer.server.running
    assert not viewer.server.running
    with pytest.raises(ViewerError, match="closed"):
        viewer.show()
