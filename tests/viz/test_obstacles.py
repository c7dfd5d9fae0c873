"""Obstacles, collision geometry and colliding links in meshcat, against a real server and in
headless Chromium: what is red is what ``CollisionChecker.collisions`` (and ``kinframe check``)
names, and nothing else."""

import subprocess
import sys
import textwrap

import numpy as np
import pinocchio as pin
import pytest

from kinframe.cli import EXIT_ERROR
from kinframe.collision import CollisionChecker, default_scene
from kinframe.viz.obstacles import (
    HALFSPACE_DEPTH,
    HALFSPACE_SIZE,
    HIT_RGB,
    obstacle_object,
    obstacle_transform,
)

PREFIX = "/meshcat/kinframe"
RUNNER = "import sys; from kinframe.cli import main; sys.exit(main())"
W, H = 800, 600
#: The Rhino reaching out with its hand 3 cm below the table top (gripper at 0).
Q_HIT = np.array([0.4, 0.3, 0.3, -1.46, 0.0, 0.0])


def read_png(path) -> np.ndarray:
    """An H×W×3 float RGB image in [0, 1]."""
    import matplotlib.image

    return matplotlib.image.imread(str(path))[..., :3]


def red_pixels(image: np.ndarray) -> np.ndarray:
    """H×W mask of the colliding red (1, 0, 0): lit or shaded, but neither the Rhino's own
    tool red (0.9, 0.15, 0.15) nor a red seen through a transparent obstacle."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return (r > 0.35) & (g < 0.08 * r) & (b < 0.08 * r)


def link_pixels(viewer, q, links, pad=6) -> np.ndarray:
    """H×W mask of the boxes around the projected visual geometry of ``links`` at ``q``."""
    robot = viewer.robot
    data = robot.model.createData()
    gdata = robot.visual_model.createData()
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, robot.visual_model, gdata)
    mask = np.zeros((H, W), dtype=bool)
    for gid, geom in enumerate(robot.visual_model.geometryObjects):
        if robot.model.frames[geom.parentFrame].name not in links:
            continue
        geom.geometry.computeLocalAABB()
        lo, hi = (
            np.asarray(geom.geometry.aabb_local.min_),
            np.asarray(geom.geometry.aabb_local.max_),
        )
        cube = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=float)
        M = gdata.oMg[gid]
        px = viewer.camera.project((lo + cube * (hi - lo)) @ M.rotation.T + M.translation, W, H)
        (c0, r0), (c1, r1) = np.floor(px.min(axis=0)) - pad, np.ceil(px.max(axis=0)) + pad
        mask[max(int(r0), 0) : max(int(r1), 0), max(int(c0), 0) : max(int(c1), 0)] = True
    return mask


@pytest.fixture
def every_shape(tmp_path, write_cube_stl):
    """A scene file with one obstacle of each shape (the mesh: a 10 cm cube STL)."""
    write_cube_stl(tmp_path / "meshes" / "cube.stl", 0.05)
    path = tmp_path / "cell.toml"
    path.write_text(
        textwrap.dedent(
            """\
            [[obstacles]]
            name = "floor"
            shape = "halfspace"
            normal = [0, 0, 2]
            offset = -0.2
            [[obstacles]]
            name = "crate"
            shape = "box"
            size = [0.2, 0.1, 0.3]
            xyz = [0.6, 0.0, 0.15]
            rpy = [0, 0, 0.5]
            color = [0.1, 0.2, 0.9, 1.0]
            [[obstacles]]
            name = "ball"
            shape = "sphere"
            radius = 0.05
            xyz = [-0.4, 0.3, 0.5]
            [[obstacles]]
            name = "post"
            shape = "cylinder"
            radius = 0.03
            length = 0.5
            xyz = [0.4, 0.4, 0.25]
            [[obstacles]]
            name = "rail"
            shape = "capsule"
            radius = 0.02
            length = 0.4
            xyz = [-0.3, -0.4, 0.3]
            rpy = [1.5707963, 0, 0]
            [[obstacles]]
            name = "block"
            shape = "mesh"
            path = "meshes/cube.stl"
            scale = [2, 1, 1]
            xyz = [0.0, -0.5, 0.1]
            """
        )
    )
    return path


# -- the scene tree -----------------------------------------------------------------------------
def test_every_shape_is_drawn_under_scene_where_the_scene_puts_it(
    viewer_for, local, ur5, every_shape
):
    viewer = viewer_for(ur5)
    viewer.show()
    scene = viewer.add_scene(every_shape)
    served = viewer.scene()
    paths = served.paths_under(f"{PREFIX}/scene")
    assert paths == sorted(f"{PREFIX}/scene/{name}" for name in scene.names())
    assert all(served.objects[p] == "Mesh" for p in paths)
    for obstacle in scene.obstacles:
        T = local(served, f"{PREFIX}/scene/{obstacle.name}")
        np.testing.assert_allclose(T, obstacle_transform(obstacle), atol=1e-6)
    np.testing.assert_allclose(local(served, f"{PREFIX}/scene/crate"), scene["crate"].placement)
    # The half-space z <= -0.1 (normal and offset halved by the norm): a 2 m slab whose top
    # face is the plane.
    floor = obstacle_object(scene["floor"]).lower()
    assert floor["geometries"][0]["type"] == "BoxGeometry"
    assert [floor["geometries"][0][k] for k in ("width", "height", "depth")] == [
        HALFSPACE_SIZE,
        HALFSPACE_SIZE,
        HALFSPACE_DEPTH,
    ]
    top = local(served, f"{PREFIX}/scene/floor") @ [0.0, 0.0, HALFSPACE_DEPTH / 2, 1.0]
    np.testing.assert_allclose(top[:3], [0.0, 0.0, -0.1], atol=1e-9)
    # Each in its colour (rgba of the file; default for the others).
    crate = obstacle_object(scene["crate"]).lower()["materials"][0]
    assert crate["color"] == 0x1A33E6 and crate["opacity"] == 1.0
    # The mesh is coal's triangles, scale applied: 20 × 10 × 10 cm.
    vertices = np.asarray(obstacle_object(scene["block"]).geometry.vertices)
    np.testing.assert_allclose(np.ptp(vertices, axis=0), [0.2, 0.1, 0.1], atol=1e-6)
    # The finite obstacles are framed, the half-space is not (it would dwarf the robot).
    assert "scene/crate" in viewer._extents and "scene/floor" not in viewer._extents
    viewer.set_visible("scene", False)  # one toggle hides them all
    assert viewer.scene().properties[f"{PREFIX}/scene"]["visible"] is False


def test_collision_geometry_is_drawn_posed_and_can_replace_the_visuals(viewer_for, local, rhino):
    viewer = viewer_for(rhino)
    q = np.array([0.3, -0.6, 0.9, 0.4, 0.2, 0.01])
    viewer.show(q)
    viewer.show_collision_geometry(visuals=False)
    served = viewer.scene()
    geometry = rhino.collision_model
    paths = served.paths_under(f"{PREFIX}/robot/collisions")
    assert paths == sorted(f"{PREFIX}/robot/collisions/{g.name}" for g in geometry.geometryObjects)
    # Where coal places them (the shapes every check uses).
    data, gdata = rhino.model.createData(), geometry.createData()
    pin.updateGeometryPlacements(rhino.model, data, geometry, gdata, q)
    for gid, g in enumerate(geometry.geometryObjects):
        T = local(served, f"{PREFIX}/robot/collisions/{g.name}")
        np.testing.assert_allclose(T, gdata.oMg[gid].homogeneous, atol=1e-6)
    assert served.properties[f"{PREFIX}/robot/collisions"]["visible"] is True
    assert served.properties[f"{PREFIX}/robot/visuals"]["visible"] is False
    q2 = np.array([-0.5, 0.2, -0.4, 0.0, 0.0, 0.0])
    viewer.show(q2)  # they move with the robot
    pin.updateGeometryPlacements(rhino.model, data, geometry, gdata, q2)
    T = local(viewer.scene(), f"{PREFIX}/robot/collisions/{geometry.geometryObjects[-1].name}")
    np.testing.assert_allclose(T, gdata.oMg[geometry.ngeoms - 1].homogeneous, atol=1e-6)
    viewer.animate([0.0, 1.0], np.array([q, q2]))  # an animation moves them as well
    assert set(paths) <= viewer.scene().animated
    viewer.show_collision_geometry(False)
    assert viewer.scene().properties[f"{PREFIX}/robot/collisions"]["visible"] is False


def test_red_follows_the_checker_in_the_scene_tree(viewer_for, ur5, every_shape):
    """The UR5's visuals are Collada meshes: a colliding one is sent again in red, a free one
    as its file again."""
    viewer = viewer_for(ur5)
    checker = CollisionChecker(ur5, every_shape)
    free, hit = np.array([1.57, -1.0, 1.5, 0, 0, 0]), np.array([1.57, -0.2, 2.0, 0, 0, 0])
    assert checker.collisions(free) == []
    links = {c.a for c in checker.collisions(hit)}
    obstacles = {c.b for c in checker.collisions(hit) if c.kind == "scene"}
    assert "forearm_link" in links and obstacles == {"floor"}
    viewer.show(free)
    assert viewer.check_collisions(checker) == []
    visuals = {g.name: f"{PREFIX}/robot/visuals/{g.name}" for g in ur5.visual_model.geometryObjects}
    link_of = {
        g.name: ur5.model.frames[g.parentFrame].name for g in ur5.visual_model.geometryObjects
    }
    viewer.show(hit)
    assert viewer.contacts == checker.collisions(hit)
    served = viewer.scene()
    for name, path in visuals.items():
        # Red: our mesh of the file's shape ("Mesh"); its own: the file's object again.
        kind = "Mesh" if link_of[name] in links else "_meshfile_object"
        assert served.objects[path] == kind, name
    # a hit half-space keeps its colour (a red 2 m slab would hide the links that hit it)
    assert "color" not in served.properties.get(f"{PREFIX}/scene/floor", {})
    assert "color" not in served.properties.get(f"{PREFIX}/scene/crate", {})
    viewer.show(free)  # re-evaluated: everything back to its own look
    served = viewer.scene()
    assert all(served.objects[path] == "_meshfile_object" for path in visuals.values())
    assert "color" not in served.properties.get(f"{PREFIX}/scene/floor", {})


def test_a_checker_of_another_robot_is_refused(viewer_for, ur5, rhino):
    from kinframe import KinframeError

    viewer = viewer_for(rhino)
    with pytest.raises(KinframeError, match="the checker is for ur5"):
        viewer.check_collisions(CollisionChecker(ur5))


# -- pixels ---------------------------------------------------------------------------------------
def test_the_rhino_below_its_table_is_red_where_the_link_is(viewer_for, chromium, tmp_path, rhino):
    workcell = default_scene(rhino)
    checker = CollisionChecker(rhino, workcell)
    q_free = rhino.neutral()
    assert checker.collisions(q_free) == []  # the issue: the Rhino at q = 0 is free
    contacts = checker.collisions(Q_HIT)
    links = {c.a for c in contacts}
    assert {("hand_link", "table"), ("tool", "table")} <= {(c.a, c.b) for c in contacts}
    assert {c.b for c in contacts} == {"table"} and "upper_arm" not in links
    viewer = viewer_for(rhino)
    viewer.show(Q_HIT)
    viewer.check_collisions(checker)
    hit = read_png(viewer.screenshot(tmp_path / "hit.png"))
    viewer.stop_checking()  # the same pose and camera, in the robot's own colours
    plain = read_png(viewer.screenshot(tmp_path / "plain.png"))
    viewer.check_collisions(checker)
    viewer.show(q_free)  # checked again at the new q: free
    free = read_png(viewer.screenshot(tmp_path / "free.png"))

    red = red_pixels(hit)
    where = link_pixels(viewer, Q_HIT, links)
    assert red.sum() > 400  # the hand is red ...
    assert red[~where].sum() == 0  # ... and only the links checker.collisions names
    assert red[where].mean() > 0.1
    assert red_pixels(plain).sum() == 0 and red_pixels(free).sum() == 0
    # The links that do not collide kept their colours: the blue upper arm is the same blue.
    same = np.abs(hit - plain).max(axis=2) < 0.05
    blue = plain[..., 2] > plain[..., 0] + 0.3
    upper_arm = link_pixels(viewer, Q_HIT, {"upper_arm"}) & ~where & blue
    assert upper_arm.sum() > 1000 and same[upper_arm].mean() > 0.99


# -- the command line -------------------------------------------------------------------------
def test_view_with_a_scene_prints_what_check_says_and_draws_it(
    chromium, tmp_path, kinframe_main, capsys
):
    """``kinframe view`` as users run it (a process of its own), next to ``kinframe check``."""
    values = [str(v) for v in Q_HIT[:5]]  # the gripper is held
    png = tmp_path / "rhino.png"
    view = subprocess.run(
        [sys.executable, "-c", RUNNER, "view", "rhino_xr", "--q", *values,
         "--scene", "default", "--collisions", "--screenshot", str(png)],
        capture_output=True, text=True, timeout=180,
    )  # fmt: skip
    assert view.returncode == 0, view.stderr
    check = kinframe_main(["check", "rhino_xr", "--q", *values, "--scene", "default"])
    out, _ = capsys.readouterr()
    assert check == 1  # colliding
    pairs = [line.strip() for line in out.splitlines() if "(scene, distance" in line]
    assert len(pairs) >= 2 and pairs[0].startswith("hand_link – table")
    printed = [line.strip() for line in view.stdout.splitlines() if "(scene, distance" in line]
    assert printed == pairs
    scene_lines = [line.strip() for line in out.splitlines() if line.strip().startswith("scene:")]
    assert f"rhino_xr: {scene_lines[0]}" in view.stdout
    assert "in collision, " in view.stdout and f"screenshot saved to {png}" in view.stdout
    assert red_pixels(read_png(png)).sum() > 400


def test_view_sends_the_workcell_and_the_red_to_a_running_server(
    served_scene, meshcat_server, kinframe_main, capsys, rhino
):
    code = kinframe_main(
        ["view", "rhino_xr", "--q", "0", "0", "0", "0", "0", "--scene", "default", "--padding",
         "0.02", "--zmq-url", meshcat_server.zmq_url]
    )  # fmt: skip
    out, _ = capsys.readouterr()
    assert code == 0 and "padding 20 mm" in out and "free: no pair" in out
    served = served_scene(meshcat_server.zmq_url)
    assert served.paths_under(f"{PREFIX}/scene") == [
        f"{PREFIX}/scene/keep_out",
        f"{PREFIX}/scene/table",
    ]
    assert not any("color" in served.properties.get(p, {}) for p in served.paths_under(PREFIX))
    assert not served.paths_under(f"{PREFIX}/robot/collisions")  # without --collisions
    kinframe_main(
        ["view", "rhino_xr", "--q", *map(str, Q_HIT[:5]), "--scene", "default",
         "--zmq-url", meshcat_server.zmq_url]
    )  # fmt: skip
    capsys.readouterr()
    served = served_scene(meshcat_server.zmq_url)
    hand = [f"{PREFIX}/robot/visuals/{g.name}" for g in rhino.visual_model.geometryObjects
            if rhino.model.frames[g.parentFrame].name == "hand_link"]  # fmt: skip
    assert hand and all(served.properties[p]["color"] == [*HIT_RGB, 1.0] for p in hand)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["ur5", "--scene", "default"], "ur5 has no bundled workcell"),
        (["rhino_xr", "--scene", "missing.toml"], "missing.toml"),
        (["rhino_xr", "--padding", "-1"], "--padding is a clearance >= 0"),
    ],
)
def test_bad_scene_options_fail_before_any_server_starts(kinframe_main, capsys, argv, message):
    try:
        code = kinframe_main(["view", *argv, "--port", "1"])  # port 1 fails if it gets there
    except SystemExit as exc:  # argparse's own refusal (a --padding below 0)
        code = exc.code
    _, err = capsys.readouterr()
    assert code == EXIT_ERROR and message in err
