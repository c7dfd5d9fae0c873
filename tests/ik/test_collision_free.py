"""Collision-aware IK (kinframe.ik.collision_free through solve_ik(..., scene=)): no solution
collides, checked by an independent ``pin.computeCollisions`` on a geometry model built here
(the robot's collision model plus obstacles made with coal directly); closed forms drop exactly
the colliding branches; numeric solvers restart to a free solution or say that none was found."""

from __future__ import annotations

import math
import os
import sys

import coal
import numpy as np
import pinocchio as pin
import pytest

from kinframe.collision import CollisionChecker, Scene, default_scene
from kinframe.exceptions import ConfigurationError, SceneError, UnreachableTargetError
from kinframe.ik import IKReason, Target, solve_ik, solve_numeric, solve_numeric_batch
from kinframe.ik.analytic.rhino import gripper_pitch_roll, rhino_target
from kinframe.ik.collision_free import collision_checker
from kinframe.ik.numeric import NumericIKError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

N_TARGETS = 1000

# The UR5 on a table whose top is 5 mm below its base plate, a box beside it.
UR5_TABLE_OFFSET = -0.005
UR5_BOX = {"size": (0.2, 0.2, 0.2), "xyz": (0.35, -0.35, 0.25)}
UR5_SCENE = f"""
name = "ur5 bench"

[[obstacles]]
name = "table"
shape = "halfspace"
normal = [0, 0, 1]
offset = {UR5_TABLE_OFFSET}

[[obstacles]]
name = "crate"
shape = "box"
size = {list(UR5_BOX["size"])}
xyz = {list(UR5_BOX["xyz"])}
"""

# The Panda on a table 5 mm below its base link (which rests on it), a post in front of it.
PANDA_POST = {"size": (0.1, 0.1, 0.6), "xyz": (0.45, 0.0, 0.3)}


class Independent:
    """``robot``'s collisions by bare Pinocchio: its collision model, the obstacles added as
    coal shapes on the world, every moving geometry paired with every obstacle it does not
    ignore, ``padding`` as every request's security margin."""

    def __init__(self, robot, obstacles, padding=0.0):
        self.model = robot.model
        self.data = robot.model.createData()
        self.geom = robot.collision_model.copy()
        moving = [k for k, o in enumerate(self.geom.geometryObjects) if o.parentJoint != 0]
        for name, shape, placement, ignore in obstacles:
            k = self.geom.addGeometryObject(pin.GeometryObject(name, 0, 0, placement, shape))
            for g in moving:
                link = self.model.frames[self.geom.geometryObjects[g].parentFrame].name
                if link not in ignore:
                    self.geom.addCollisionPair(pin.CollisionPair(g, k))
        self.gdata = self.geom.createData()
        for request in self.gdata.collisionRequests:
            request.security_margin = padding

    def collides(self, q) -> bool:
        return bool(pin.computeCollisions(self.model, self.data, self.geom, self.gdata, q, True))


def _box(name, size, xyz):
    return (name, coal.Box(*size), pin.SE3(np.eye(3), np.array(xyz, dtype=float)), ())


def _table(offset, ignore=()):
    return ("table", coal.Halfspace(np.array([0.0, 0.0, 1.0]), offset), pin.SE3.Identity(), ignore)


@pytest.fixture(scope="module")
def rhino_independent(rhino):
    """The Rhino's workcell read from its TOML here, not by kinframe.collision.scene."""
    path = rhino.urdf_path.with_name("rhino_xr_workcell.toml")
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    obstacles = []
    for entry in data["obstacles"]:
        if entry["shape"] == "halfspace":
            n = np.array(entry["normal"], dtype=float)
            shape = coal.Halfspace(n / np.linalg.norm(n), entry["offset"] / np.linalg.norm(n))
            placement = pin.SE3.Identity()
        else:
            assert entry["shape"] == "box", "extend this test to the workcell's new shapes"
            shape = coal.Box(*entry["size"])
            R = pin.rpy.rpyToMatrix(*entry.get("rpy", [0, 0, 0]))
            placement = pin.SE3(R, np.array(entry.get("xyz", [0, 0, 0]), dtype=float))
        obstacles.append((entry["name"], shape, placement, tuple(entry.get("ignore", ()))))
    return Independent(rhino, obstacles, data.get("padding", 0.0))


@pytest.fixture(scope="module")
def ur5_scene(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenes") / "ur5_bench.toml"
    path.write_text(UR5_SCENE, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def ur5_independent(ur5):
    return Independent(ur5, [_table(UR5_TABLE_OFFSET), _box("crate", **UR5_BOX)])


@pytest.fixture(scope="module")
def panda_scene(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenes") / "panda_bench.toml"
    path.write_text(
        f"""
[[obstacles]]
name = "table"
shape = "halfspace"
normal = [0, 0, 1]
offset = -0.005
ignore = ["panda_link0"]

[[obstacles]]
name = "post"
shape = "box"
size = {list(PANDA_POST["size"])}
xyz = {list(PANDA_POST["xyz"])}
""",
        encoding="utf-8",
    )
    return path


@pytest.fixture(scope="module")
def panda_independent(panda):
    return Independent(panda, [_table(-0.005, ("panda_link0",)), _box("post", **PANDA_POST)])


def _rhino_targets(rhino, rng, n):
    for _ in range(n):
        q = rhino.random_configuration(rng)
        q[5] = 0.0  # the gripper: solve_ik keeps the reference's (neutral) value
        pitch, roll = gripper_pitch_roll(rhino, q)
        yield rhino_target(rhino.fk(q)[:3, 3], pitch, roll)


def _ur5_targets(ur5, rng, n):
    for _ in range(n):
        yield ur5.fk(ur5.random_configuration(rng)).copy()


def _assert_drops_exactly_the_colliding(robot, targets, scene, independent):
    """Over ``targets``: the answer with ``scene`` is the plain answer less the solutions the
    independent check finds colliding, in the same order; the dropped ones are exactly those.
    Returns how many targets kept all, some and none of their solutions."""
    tally = {"all kept": 0, "some dropped": 0, "all dropped": 0}
    for target in targets:
        plain = solve_ik(robot, target)
        free = solve_ik(robot, target, scene=scene)
        assert free.method == plain.method
        collides = [independent.collides(q) for q in plain.solutions]
        expected = [q for q, c in zip(plain.solutions, collides, strict=True) if not c]
        dropped = [q for q, c in zip(plain.solutions, collides, strict=True) if c]
        assert len(free.solutions) == len(expected)
        for got, want in zip(free.solutions, expected, strict=True):
            np.testing.assert_array_equal(got, want)
        assert [c.q.tolist() for c in free.colliding] == [q.tolist() for q in dropped]
        for q in free.solutions:
            assert not independent.collides(q)
        for c in free.colliding:
            assert c.contacts, "a dropped branch names its pairs"
        if not plain.solutions:
            assert free.reason is plain.reason
        elif not expected:
            assert free.reason is IKReason.IN_COLLISION
            assert free.colliding[0].pair[0] in free.detail
            tally["all dropped"] += 1
        else:
            assert free.success
            assert free.position_error < 1e-9
            tally["some dropped" if dropped else "all kept"] += 1
    return tally


def test_the_rhino_in_its_workcell_never_gets_a_colliding_solution(rhino, rng, rhino_independent):
    scene = default_scene(rhino)
    assert scene is not None and scene.padding > 0.0  # the check keeps the workcell's clearance
    targets = _rhino_targets(rhino, rng, N_TARGETS)
    tally = _assert_drops_exactly_the_colliding(rhino, targets, scene, rhino_independent)
    assert all(tally.values()), tally  # every case met, so the comparison can fail


def test_the_ur5_on_its_table_never_gets_a_colliding_solution(ur5, rng, ur5_scene, ur5_independent):
    targets = _ur5_targets(ur5, rng, N_TARGETS)
    tally = _assert_drops_exactly_the_colliding(ur5, targets, ur5_scene, ur5_independent)
    assert all(tally.values()), tally


def test_when_the_nearest_solution_collides_the_next_one_is_best(rhino, rhino_independent):
    # Straight down above the table; the reference posture is near the elbow-down branch,
    # which folds the hand into the forearm.
    target = rhino_target([0.2, 0.05, 0.2], math.pi / 2)
    q0 = np.array([0.25, 0.5, -2.0, 1.5, 0.0, 0.0])
    plain = solve_ik(rhino, target, q0=q0)
    assert len(plain.solutions) == 2 and rhino_independent.collides(plain.solutions[0])
    assert plain.best is plain.solutions[0]
    free = solve_ik(rhino, target, q0=q0, scene=default_scene(rhino))
    assert len(free.solutions) == 1 and free.best is free.solutions[0]
    np.testing.assert_array_equal(free.q, plain.solutions[1])
    assert free.details["branches"] == plain.details["branches"][1:]
    assert free.colliding[0].branch == plain.details["branches"][0]
    assert free.colliding[0].contacts[0].kind == "self"
    reached = rhino.fk(free.q)[:3, 3]
    assert free.position_error == float(np.linalg.norm(reached - target.position))
    assert free.orientation_error < 1e-12


def test_a_target_whose_every_solution_collides_names_the_pair(rhino, rhino_independent):
    q = np.array([0.0, 0.75, 0.0, 0.0, 0.0, 0.0])  # the arm lowered: the tool under the top
    pitch, roll = gripper_pitch_roll(rhino, q)
    target = rhino_target(rhino.fk(q)[:3, 3], pitch, roll)
    plain = solve_ik(rhino, target)
    assert plain.success and all(rhino_independent.collides(s) for s in plain.solutions)
    result = solve_ik(rhino, target, scene=default_scene(rhino))
    assert result.reason is IKReason.IN_COLLISION and not result.solutions
    assert len(result.colliding) == len(plain.solutions)
    n = len(plain.solutions)
    what = "the only solution collides" if n == 1 else f"all {n} solutions collide"
    assert result.message.startswith(f"in collision: {what}: ")
    assert "table" in result.detail
    assert {c.pair[1] for c in result.colliding} == {"table"}
    np.testing.assert_array_equal(result.best, plain.solutions[0])
    with pytest.raises(UnreachableTargetError, match="in collision"):
        _ = result.q


def test_a_larger_padding_keeps_a_subset(rhino, rng):
    scene = default_scene(rhino)
    for target in _rhino_targets(rhino, rng, 100):
        near = solve_ik(rhino, target, scene=scene, padding=0.0)
        far = solve_ik(rhino, target, scene=scene, padding=0.03)
        kept = {tuple(q) for q in near.solutions}
        assert {tuple(q) for q in far.solutions} <= kept
        assert len(far.solutions) + len(far.colliding) == len(near.solutions) + len(near.colliding)


# -- numeric IK --------------------------------------------------------------------------------
def _free_configurations(robot, independent, rng, n):
    out = []
    while len(out) < n:
        q = robot.random_configuration(rng)
        if not independent.collides(q):
            out.append(q)
    return out


def test_numeric_ik_restarts_to_a_free_solution_or_says_none_was_found(
    panda, rng, panda_scene, panda_independent
):
    restarted = 0
    for q in _free_configurations(panda, panda_independent, rng, 40):
        T = panda.fk(q).copy()
        plain = solve_ik(panda, T)
        result = solve_ik(panda, T, scene=panda_scene)
        assert result.method == "dls"
        for c in result.colliding:  # every refused configuration reached the goal and collides
            assert panda_independent.collides(c.q)
            assert np.linalg.norm(panda.fk(c.q) - T) < 1e-6
        if result.success:
            assert not panda_independent.collides(result.q)
            assert np.linalg.norm(panda.fk(result.q) - T) < 1e-6
            if plain.success and panda_independent.collides(plain.q):
                assert result.colliding and result.restarts > plain.restarts
                restarted += 1
        else:
            assert result.reason in (IKReason.IN_COLLISION, IKReason.NOT_CONVERGED)
            assert (result.reason is IKReason.IN_COLLISION) == bool(result.colliding)
    assert restarted, "no target whose first converged solution collides"


def test_a_target_inside_an_obstacle_is_in_collision_after_every_restart(
    panda, panda_scene, panda_independent
):
    T = np.eye(4)
    T[:3, :3] = pin.rpy.rpyToMatrix(math.pi, 0.0, 0.0)  # the hand pointing down, into the post
    T[:3, 3] = [0.45, 0.0, 0.45]
    plain = solve_ik(panda, T)
    assert plain.success and panda_independent.collides(plain.q)
    result = solve_ik(panda, T, scene=panda_scene, restarts=8)
    assert result.reason is IKReason.IN_COLLISION
    assert result.restarts == 8  # the whole budget, no more
    assert result.colliding and "post" in result.detail
    assert all(panda_independent.collides(c.q) for c in result.colliding)
    assert result.best is not None and panda_independent.collides(result.best)


def test_the_acceptance_test_of_numeric_options_counts_as_a_failed_attempt(panda):
    T = panda.fk(np.array([0.1, -0.3, 0.2, -2.0, 0.1, 1.8, 0.5]))
    result = solve_numeric(panda, Target.from_transform(T), accept=lambda q: False, restarts=5)
    assert not result.success and result.restarts == 5
    assert result.details["refused"], "converged configurations are reported as refused"
    with pytest.raises(NumericIKError, match="accept"):
        solve_numeric(panda, Target.from_transform(T), accept=3)
    with pytest.raises(NumericIKError, match="acceptance test"):
        solve_numeric_batch(panda, [Target.from_transform(T)], accept=lambda q: True)


# -- the checker behind solve_ik ---------------------------------------------------------------
def test_one_checker_per_scene_and_padding_is_kept_by_the_robot(ur5, ur5_scene, tmp_path):
    first = collision_checker(ur5, ur5_scene)
    assert collision_checker(ur5, ur5_scene) is first
    assert collision_checker(ur5, ur5_scene, 0.01) is not first
    scene = Scene()
    assert collision_checker(ur5, scene) is collision_checker(ur5, scene)
    edited = tmp_path / "edited.toml"
    edited.write_text(UR5_SCENE, encoding="utf-8")
    before = collision_checker(ur5, edited)
    edited.write_text(UR5_SCENE.replace('"crate"', '"bin"'), encoding="utf-8")
    os.utime(edited, ns=(1, 1))  # a new modification time, whatever the clock's resolution
    assert collision_checker(ur5, edited).scene.names() == ["table", "bin"]
    assert before.scene.names() == ["table", "crate"]


def test_a_given_checker_is_used_as_it_is(ur5, panda, ur5_scene):
    checker = CollisionChecker(ur5, ur5_scene, padding=0.01)
    assert collision_checker(ur5, checker) is checker
    T = ur5.fk(np.array([0.3, -1.2, 1.1, -1.5, -1.6, 0.2])).copy()
    by_checker = solve_ik(ur5, T, scene=checker)
    by_file = solve_ik(ur5, T, scene=ur5_scene, padding=0.01)
    assert [q.tolist() for q in by_checker.solutions] == [q.tolist() for q in by_file.solutions]
    with pytest.raises(ConfigurationError, match="another robot"):
        solve_ik(panda, T, scene=checker)
    with pytest.raises(ConfigurationError, match="contradicts"):
        solve_ik(ur5, T, scene=checker, padding=0.02)


def test_a_bad_scene_file_is_one_line_naming_the_obstacle(ur5, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[obstacles]]\nname = "crate"\nshape = "box"\n', encoding="utf-8")
    with pytest.raises(SceneError, match="obstacle 'crate'") as caught:
        solve_ik(ur5, np.eye(4), scene=bad)
    assert "\n" not in str(caught.value)


def test_the_samples_of_an_infinite_family_that_collide_leave_it(rhino, rhino_independent):
    target = rhino_target([0.25, 0.0, 0.02])  # position only: a family over the pitch
    plain = solve_ik(rhino, target, method="analytic")
    assert plain.reason is IKReason.SINGULAR
    colliding = [q for q in plain.family if rhino_independent.collides(q)]
    assert colliding and len(colliding) < len(plain.family)
    free = solve_ik(rhino, target, method="analytic", scene=default_scene(rhino))
    assert free.reason is IKReason.SINGULAR
    assert [q.tolist() for q in free.family] == [
        q.tolist() for q in plain.family if not rhino_independent.collides(q)
    ]
