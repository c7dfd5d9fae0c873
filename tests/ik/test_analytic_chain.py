"""Planar chains read from the Pinocchio model, including URDFs a user has edited."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinframe import Robot
from kinframe.ik import IKReason, Target
from kinframe.ik.analytic import NoClosedFormError, PlanarSolver, analytic_solver, planar_chain
from kinframe.ik.analytic.planar import planar_target


def _write_chain(tmp_path, joints, tool=("0 0 0", 0.0), base=("0 0 0", 0.0), name="edited"):
    """A URDF of a serial chain: ``joints`` are (type, axis, xyz, rpy, lower, upper)."""
    links = [f'<link name="link{k}"/>' for k in range(len(joints) + 1)]
    parts = [f'<robot name="{name}">', '<link name="world_link"/>', *links, '<link name="tool"/>']
    parts.append(
        f'<joint name="base_joint" type="fixed"><parent link="world_link"/>'
        f'<child link="link0"/><origin xyz="{base[0]}" rpy="0 0 {base[1]}"/></joint>'
    )
    for k, (kind, axis, xyz, rpy, lower, upper) in enumerate(joints, start=1):
        parts.append(
            f'<joint name="j{k}" type="{kind}"><parent link="link{k - 1}"/>'
            f'<child link="link{k}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
            f'<limit lower="{lower}" upper="{upper}" effort="1" velocity="1"/></joint>'
        )
    parts.append(
        f'<joint name="tool_joint" type="fixed"><parent link="link{len(joints)}"/>'
        f'<child link="tool"/><origin xyz="{tool[0]}" rpy="0 0 {tool[1]}"/></joint>'
    )
    parts.append("</robot>")
    path = tmp_path / f"{name}.urdf"
    path.write_text("\n".join(parts))
    return Robot.from_urdf(path, default_frame="tool", planar=True)


PI = "3.141592653589793"


def _round_trips(robot, rng, n=500, with_phi=False):
    solver = PlanarSolver(robot)
    for _ in range(n):
        q = robot.random_configuration(rng)
        T = robot.fk(q)
        phi = math.atan2(T[1, 0], T[0, 0])
        result = solver.solve(planar_target(T[:3, 3], phi) if with_phi else Target(T[:3, 3]))
        assert result.success, result.message
        found = False
        for s in result.solutions:
            assert np.linalg.norm(robot.fk(s)[:3, 3] - T[:3, 3]) < 1e-9
            if with_phi:
                assert np.linalg.norm(robot.fk(s) - T) < 1e-9
            diff = s - q
            revolute = np.array([k == "revolute" for k in robot.joint_types()])
            diff[revolute] = (diff[revolute] + np.pi) % (2 * np.pi) - np.pi
            found |= bool(np.max(np.abs(diff)) < 1e-6)
        assert found


def test_the_bundled_2r_chain_is_read_from_the_model(planar_2r):
    chain = planar_chain(planar_2r)
    assert chain.structure == "RR"
    assert [j.name for j in chain.joints] == ["joint1", "joint2"]
    assert chain.placements[1].length == pytest.approx(1.0)
    assert chain.tool.length == pytest.approx(1.0)
    assert chain.height == 0.0
    assert chain.q_indices.tolist() == [0, 1]


def test_an_edited_2r_with_offsets_and_a_reversed_axis(tmp_path, rng):
    robot = _write_chain(
        tmp_path,
        [
            ("revolute", "0 0 -1", "0 0 0", "0 0 0", f"-{PI}", PI),
            ("revolute", "0 0 1", "0.7 0.2 0", "0 0 -0.3", f"-{PI}", PI),
        ],
        tool=("0.5 -0.1 0", 0.2),
        base=("0.3 -0.2 0.1", 0.4),
    )
    chain = planar_chain(robot)
    assert chain.structure == "RR"
    assert chain.joints[0].sign == -1.0 and chain.joints[1].sign == 1.0
    assert chain.placements[1].length == pytest.approx(math.hypot(0.7, 0.2))
    assert chain.tool.length == pytest.approx(math.hypot(0.5, 0.1))
    assert chain.height == pytest.approx(0.1)
    _round_trips(robot, rng)


def test_an_edited_3r_with_offsets_round_trips_with_phi(tmp_path, rng):
    robot = _write_chain(
        tmp_path,
        [
            ("revolute", "0 0 1", "0.1 0 0", "0 0 0.5", "-2.5", "2.5"),
            ("revolute", "0 0 -1", "0.9 0.1 0", "0 0 0", "-2.5", "2.5"),
            ("revolute", "0 0 1", "0.6 0 0", "0 0 0.2", "-2.5", "2.5"),
        ],
        tool=("0.3 0.05 0", -0.4),
    )
    _round_trips(robot, rng, with_phi=True)


def test_an_edited_rp_with_a_slide_along_y(tmp_path, rng):
    robot = _write_chain(
        tmp_path,
        [
            ("revolute", "0 0 1", "0 0 0", "0 0 0", f"-{PI}", PI),
            ("prismatic", "0 1 0", "0.2 0.1 0", "0 0 0", "0.1", "0.6"),
        ],
        tool=("0.05 0 0", 0.0),
    )
    assert planar_chain(robot).structure == "RP"
    _round_trips(robot, rng)


def test_unequal_links_have_one_solution_on_the_inner_boundary(tmp_path):
    robot = _write_chain(
        tmp_path,
        [
            ("revolute", "0 0 1", "0 0 0", "0 0 0", f"-{PI}", PI),
            ("revolute", "0 0 1", "1 0 0", "0 0 0", f"-{PI}", PI),
        ],
        tool=("0.6 0 0", 0.0),
    )
    solver = PlanarSolver(robot)
    result = solver.solve(Target([0.0, 0.4, 0.0]))  # r = l1 − l2
    (q,) = result.solutions
    assert abs(q[1]) == pytest.approx(math.pi)
    assert q[0] == pytest.approx(math.pi / 2)
    assert result.details["branches"] == ["inner boundary"]
    assert len(solver.solve(Target([0.0, 0.7, 0.0])).solutions) == 2
    inside = solver.solve(Target([0.0, 0.3, 0.0]))
    assert inside.reason is IKReason.OUT_OF_REACH and "[0.4, 1.6]" in inside.message


#: Chains with no planar closed form: a joint about z at the base, then a second joint (axis,
#: xyz, rpy) with the tool 1 m along its x, or none with the tool at the first joint (a link of
#: zero length); what refuses the chain, and what the error says.
NOT_PLANAR = {
    "other axis": (("0 1 0", "1 0 0", "0 0 0"), planar_chain, "'j2'.*neither a rotation about z"),
    "tilted placement": (("0 0 1", "1 0 0", "0.2 0 0"), PlanarSolver, "tilts the z axis"),
    "zero-length link": (None, PlanarSolver, "zero length"),
}


@pytest.mark.parametrize(("second", "refuse", "match"), NOT_PLANAR.values(), ids=NOT_PLANAR)
def test_a_chain_that_is_not_planar_has_no_closed_form(tmp_path, second, refuse, match):
    joints = [("revolute", "0 0 1", "0 0 0", "0 0 0", "-1", "1")]
    tool = "0 0 0"
    if second is not None:
        joints.append(("revolute", *second, "-1", "1"))
        tool = "1 0 0"
    robot = _write_chain(tmp_path, joints, tool=(tool, 0.0))
    with pytest.raises(NoClosedFormError, match=match):
        refuse(robot)
    assert analytic_solver(robot) is None


def test_a_slide_along_an_oblique_axis(tmp_path, rng):
    robot = _write_chain(
        tmp_path,
        [
            ("revolute", "0 0 1", "0 0 0", "0 0 0", f"-{PI}", PI),
            ("prismatic", "0.6 0.8 0", "0.3 0 0", "0 0 0", "0", "0.5"),
        ],
    )
    chain = planar_chain(robot)
    assert chain.joints[1].axis == pytest.approx([0.6, 0.8])
    _round_trips(robot, rng)


def test_a_slide_through_the_revolute_axis_is_singular_there(tmp_path):
    robot = _write_chain(
        tmp_path,
        [
            ("revolute", "0 0 1", "0 0 0", "0 0 0", f"-{PI}", PI),
            ("prismatic", "1 0 0", "0 0 0", "0 0 0", "-0.5", "0.5"),
        ],
    )
    solver = PlanarSolver(robot)
    assert solver.solve(Target([0.0, 0.0, 0.0])).reason is IKReason.SINGULAR
    # Elsewhere the slide can point either way: d = ±r with θ turned by π.
    result = solver.solve(Target([0.0, 0.3, 0.0]))
    assert sorted(q[1] for q in result.solutions) == pytest.approx([-0.3, 0.3])
