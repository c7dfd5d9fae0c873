"""The bundled robots' collision geometry and SRDF files, read with Pinocchio alone.

Collision shapes enclose the visuals (urdf/README.md, "Collision geometry"); every SRDF names
real links and disables every adjacent pair; no checked pair touches at q = 0; the Rhino's base
plate sits on the table top and its hand can be driven below it.
"""

import xml.etree.ElementTree as ET

import coal
import numpy as np
import pinocchio as pin
import pytest

from kinframe.registry import BUNDLED, urdf_dir

NAMES = sorted(BUNDLED)
REASONS = {"Adjacent", "Never", "Default", "User"}  # MoveIt's names
#: Visuals drawn for the reader, not matter: Roger's gaze rays (0.4 m cylinders along +x).
DRAWN_ONLY = {("roger", "left_eye_2"), ("roger", "right_eye_2")}
INFLATION = 0.005  # [m] the most a collision box may stick out beyond the visuals, per face


def load(name, kind):
    path = str(urdf_dir() / f"{name}.urdf")
    model = pin.buildModelFromUrdf(path)
    return model, pin.buildGeomFromUrdf(model, path, kind)


def checked_pairs(name):
    """Model and collision geometry with the pairs left after the bundled SRDF."""
    model, geom = load(name, pin.GeometryType.COLLISION)
    geom.addAllCollisionPairs()
    pin.removeCollisionPairs(model, geom, str(urdf_dir() / f"{name}.srdf"))
    return model, geom


def link_of(model, obj):
    return model.frames[obj.parentFrame].name


def box_in_link(model, obj):
    """(low, high) corners of ``obj``'s axis-aligned bounding box in its link's frame."""
    pose = model.frames[obj.parentFrame].placement.inverse() * obj.placement
    shape, R = obj.geometry, np.abs(pose.rotation)
    if isinstance(shape, coal.Box):
        half = R @ shape.halfSide
    elif isinstance(shape, coal.Cylinder):  # axis = local z
        axis = R[:, 2]
        half = axis * shape.halfLength + shape.radius * np.sqrt(np.clip(1 - axis**2, 0, 1))
    elif isinstance(shape, coal.Sphere):
        half = np.full(3, shape.radius)
    else:
        raise AssertionError(f"{obj.name}: bundled robots use boxes, cylinders and spheres")
    return pose.translation - half, pose.translation + half


def boxes_by_link(name, kind):
    model, geom = load(name, kind)
    boxes = {}
    for obj in geom.geometryObjects:
        if kind == pin.GeometryType.VISUAL and (name, obj.name) in DRAWN_ONLY:
            assert isinstance(obj.geometry, coal.Cylinder) and obj.geometry.halfLength == 0.2
            continue
        boxes.setdefault(link_of(model, obj), []).append((obj.name, *box_in_link(model, obj)))
    return boxes


def srdf_pairs(name):
    root = ET.parse(urdf_dir() / f"{name}.srdf").getroot()
    assert root.tag == "robot" and root.get("name") == name
    return [(e.get("link1"), e.get("link2"), e.get("reason")) for e in root]


@pytest.mark.parametrize("name", NAMES)
def test_every_link_with_a_visual_has_collision_geometry(name):
    visual = boxes_by_link(name, pin.GeometryType.VISUAL)
    collision = boxes_by_link(name, pin.GeometryType.COLLISION)
    assert visual and set(visual) == set(collision)


@pytest.mark.parametrize("name", NAMES)
def test_collision_shapes_enclose_the_visuals_with_a_few_mm_to_spare(name):
    visual = boxes_by_link(name, pin.GeometryType.VISUAL)
    for link, shapes in boxes_by_link(name, pin.GeometryType.COLLISION).items():
        low = np.min([lo for _, lo, _ in shapes], axis=0)
        high = np.max([hi for _, _, hi in shapes], axis=0)
        for obj, lo, hi in visual[link]:
            assert np.all(lo >= low - 1e-12) and np.all(hi <= high + 1e-12), f"{link}: {obj}"
        v_low = np.min([lo for _, lo, _ in visual[link]], axis=0)
        v_high = np.max([hi for _, _, hi in visual[link]], axis=0)
        assert np.all(low >= v_low - INFLATION - 1e-12), link
        assert np.all(high <= v_high + INFLATION + 1e-12), link


@pytest.mark.parametrize("name", NAMES)
def test_the_srdf_names_real_links_and_disables_every_adjacent_pair(name):
    model, geom = load(name, pin.GeometryType.COLLISION)
    links = {link_of(model, obj) for obj in geom.geometryObjects}
    entries = srdf_pairs(name)
    assert all(a in links and b in links and a != b for a, b, _ in entries)
    assert {reason for *_, reason in entries} <= REASONS
    disabled = {frozenset((a, b)) for a, b, _ in entries}
    assert len(disabled) == len(entries), "a pair is listed twice"
    urdf = ET.parse(urdf_dir() / f"{name}.urdf").getroot()
    for joint in urdf.iter("joint"):  # fixed ones included
        pair = {joint.find("parent").get("link"), joint.find("child").get("link")}
        if pair <= links:
            assert frozenset(pair) in disabled, f"{joint.get('name')}: {sorted(pair)}"


@pytest.mark.parametrize("name", NAMES)
def test_no_checked_pair_is_on_one_body_or_on_two_bodies_joined_by_a_joint(name):
    model, geom = checked_pairs(name)
    for pair in geom.collisionPairs:
        a = geom.geometryObjects[pair.first].parentJoint
        b = geom.geometryObjects[pair.second].parentJoint
        assert a != b and model.parents[a] != b and model.parents[b] != a


@pytest.mark.parametrize("name", NAMES)
def test_no_checked_pair_collides_at_neutral_or_at_zero(name):
    model, geom = checked_pairs(name)
    data, geom_data = model.createData(), pin.GeometryData(geom)
    for q in (pin.neutral(model), np.zeros(model.nq)):
        assert not pin.computeCollisions(model, data, geom, geom_data, q, False)


def test_the_robots_that_collide_with_themselves_keep_pairs_to_check():
    counts = {name: len(checked_pairs(name)[1].collisionPairs) for name in NAMES}
    # Arms and fingers in one plane with a body, or a 3-D arm: something is left to check.
    assert all(counts[name] > 0 for name in ("rhino_xr", "roger", "utah_mit_finger"))
    assert counts["finger_on_arm"] > 0


@pytest.mark.parametrize(
    ("name", "q"),
    [
        ("planar_2r", [0.3, np.pi]),  # the tool on the base axis (chapter: the origin)
        ("planar_2r", [-1.0, -np.pi]),
        ("planar_3r", [0.0, np.arctan2(0.6, -0.8), np.pi / 2]),  # 1, 0.8, 0.6: back to 0
    ],
)
def test_a_layered_planar_arm_folds_onto_its_base_without_collision(name, q):
    model, geom = checked_pairs(name)
    data, geom_data = model.createData(), pin.GeometryData(geom)
    pin.framesForwardKinematics(model, data, np.array(q))
    assert np.linalg.norm(data.oMf[model.getFrameId("tool")].translation) < 1e-9
    assert not pin.computeCollisions(model, data, geom, geom_data, np.array(q), False)
    # Without the SRDF's layered (User) pairs the same shapes touch: the file is what allows it.
    bare = load(name, pin.GeometryType.COLLISION)[1]
    bare.addAllCollisionPairs()
    for pair in list(bare.collisionPairs):
        a = bare.geometryObjects[pair.first].parentJoint
        b = bare.geometryObjects[pair.second].parentJoint
        if model.parents[a] == b or model.parents[b] == a:
            bare.removeCollisionPair(pair)
    assert pin.computeCollisions(model, data, bare, pin.GeometryData(bare), np.array(q), False)


def table_contacts(q):
    """Rhino links whose collision shapes reach into the table (the half-space z <= 0)."""
    model, geom = load("rhino_xr", pin.GeometryType.COLLISION)
    table = pin.GeometryObject("table", 0, 0, pin.SE3.Identity(), coal.Halfspace(0, 0, 1, 0))
    table_id = geom.addGeometryObject(table)
    for k in range(table_id):
        geom.addCollisionPair(pin.CollisionPair(k, table_id))
    data, geom_data = model.createData(), pin.GeometryData(geom)
    pin.computeCollisions(model, data, geom, geom_data, np.asarray(q, dtype=float), False)
    return {
        link_of(model, geom.geometryObjects[pair.first])
        for k, pair in enumerate(geom.collisionPairs)
        if geom_data.collisionResults[k].isCollision()
    }


def test_the_rhino_base_plate_sits_on_the_table_top():
    model, geom = load("rhino_xr", pin.GeometryType.COLLISION)
    (base,) = [obj for obj in geom.geometryObjects if link_of(model, obj) == "base_link"]
    low, _ = box_in_link(model, base)
    assert low[2] == 0.0  # bottom face on z = 0, not below it
    assert table_contacts(np.zeros(model.nq)) <= {"base_link"}  # nothing else touches at q = 0


@pytest.mark.parametrize(
    ("q", "links"),
    [
        # Shoulder lowered to its stop (+0.79, 45 deg below horizontal), elbow +1.5 further.
        ([0.0, 0.79, 1.5, 0.0, 0.0, 0.0], {"forearm", "wrist_link", "hand_link"}),
        # The same shoulder, the forearm straight down: the tool goes in first.
        ([0.0, 0.79, 0.78, 0.0, 0.0, 0.0], {"wrist_link", "hand_link", "gripper_jaw", "tool"}),
    ],
)
def test_the_rhino_with_its_arm_forced_down_reaches_below_the_table(q, links):
    assert links <= table_contacts(q)
