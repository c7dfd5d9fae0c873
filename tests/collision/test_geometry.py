"""Collision models: the URDF's shapes, adjacency filtering and the SRDF that goes with it."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pinocchio as pin
import pytest

import kinframe
from kinframe.collision import find_srdf, load_collision_model
from kinframe.registry import example_robot_data_srdf


def link_pairs(robot, geometry):
    names = [robot.model.frames[o.parentFrame].name for o in geometry.geometryObjects]
    return {frozenset((names[p.first], names[p.second])) for p in geometry.collisionPairs}


def disabled(srdf):
    root = ET.parse(srdf).getroot()
    return {frozenset((d.get("link1"), d.get("link2"))) for d in root.iter("disable_collisions")}


@pytest.mark.parametrize("name", ["ur5", "panda", "solo12"])
def test_example_robot_data_robots_use_the_srdf_their_loader_names(name, robot_named):
    robot = robot_named(name)
    srdf = example_robot_data_srdf(name)
    assert srdf is not None and robot.srdf_path == srdf
    if name == "ur5":
        assert find_srdf(robot.urdf_path) is None  # ur5_robot.urdf goes with ur5.srdf
    checked = link_pairs(robot, robot.collision_model)
    assert checked and not checked & disabled(srdf)
    # without it, the pairs it disables would be checked
    everything = pin.buildGeomFromUrdf(
        robot.model,
        str(robot.urdf_path),
        pin.GeometryType.COLLISION,
        package_dirs=robot.package_dirs,
    )
    everything.addAllCollisionPairs()
    assert link_pairs(robot, everything) & disabled(srdf)


def test_a_held_joint_keeps_the_srdf(robot_named):
    panda = robot_named("panda", ("panda_finger_joint1", "panda_finger_joint2"))
    assert panda.srdf_path == example_robot_data_srdf("panda")
    assert panda.copy().srdf_path == panda.srdf_path
    assert not link_pairs(panda, panda.collision_model) & disabled(panda.srdf_path)


def test_a_given_srdf_replaces_the_found_one(tmp_path, rhino):
    srdf = tmp_path / "none.srdf"
    srdf.write_text('<?xml version="1.0"?><robot name="rhino_xr"/>')
    loose = load_collision_model(rhino, srdf)
    assert len(loose.collisionPairs) > len(rhino.collision_model.collisionPairs)


def test_a_robot_built_in_python_has_no_geometry():
    model = pin.buildSampleModelManipulator()
    robot = kinframe.Robot(model, name="sample")
    assert robot.collision_model.ngeoms == 0
