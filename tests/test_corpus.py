"""Every robot a user can name, and URDFs from other packages, through the whole model layer.

The corpus (tests/_corpus.py): every robot ``kinframe robots`` lists (the chapter's and
example-robot-data's), the URDFs shipped by two other PyPI packages (rtb-data: industrial arms
with ``package://`` meshes and a broken ``test.urdf``; upkie-description: a wheeled biped, also
with a floating base) and the test URDFs of this repository (mimic joints, a spherical wrist).
Each loads or is refused in one line; FK and Jacobians equal bare Pinocchio on seeded random
joint values; IK to FK-generated targets passes an independent FK check; the CLI's ``--json``
joint vectors match ``joint_names``.
"""

from __future__ import annotations

import functools
import json

import numpy as np
import pinocchio as pin
import pytest

import kinframe
from kinframe.exceptions import KinframeError
from kinframe.registry import example_robot_data_names, example_robot_data_unloadable


@functools.cache
def _loaded(corpus_case) -> kinframe.Robot | KinframeError:
    try:
        return corpus_case.load()
    except KinframeError as exc:
        return exc


def _robot(corpus_case) -> kinframe.Robot:
    robot = _loaded(corpus_case)
    if isinstance(robot, KinframeError):
        pytest.skip(f"refused (checked in test_loads_or_is_refused_in_one_line): {robot}")
    return robot


def _bare_model(corpus_case, robot: kinframe.Robot) -> pin.Model:
    """The same URDF built by bare Pinocchio, with kinframe's held joints held too.

    Mimic joints as Pinocchio builds them; where it cannot (a mimic joint before its leader in
    the tree), as independent joints, as kinframe does and says in ``robot.notes``.
    """
    root = (pin.JointModelFreeFlyer(),) if corpus_case.floating_base else ()
    try:
        model = pin.buildModelFromUrdf(str(corpus_case.urdf), *root, mimic=True)
    except ValueError as exc:
        assert "mimic" in str(exc) and any("mimic" in n for n in robot.notes)
        model = pin.buildModelFromUrdf(str(corpus_case.urdf), *root)
    if robot.held_joints:
        ids = [model.getJointId(n) for n in robot.held_joints]
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    return model


def _bare_q(model: pin.Model, robot: kinframe.Robot, values: np.ndarray) -> np.ndarray:
    """Pinocchio's q for joint values, built independently of kinframe.joints."""
    q = pin.neutral(model)
    k = 0
    for jid in range(1, model.njoints):
        joint = model.joints[jid]
        short = joint.shortname()
        if joint.nq == 0:  # mimic
            continue
        if short == "JointModelFreeFlyer":
            pose = pin.SE3(pin.utils.rpyToMatrix(*values[k + 3 : k + 6]), values[k : k + 3])
            q[joint.idx_q : joint.idx_q + 7] = pin.SE3ToXYZQUAT(pose)
            k += 6
        else:  # revolute, prismatic, continuous: integrate from neutral (zero angle)
            dv = np.zeros(model.nv)
            dv[joint.idx_v] = values[k]
            q = pin.integrate(model, q, dv)
            k += 1
    assert k == len(values) == robot.n_values
    return q


def _random_values(robot: kinframe.Robot, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return robot.values_from_q(robot.random_configuration(rng))


def test_the_corpus_covers_the_edges(corpus):
    kinds = set()
    for c in corpus.CORPUS:
        robot = _loaded(c)
        if not isinstance(robot, KinframeError):
            kinds |= {j.kind for j in robot.joints}
    assert {"revolute", "continuous", "prismatic", "mimic", "floating"} <= kinds
    assert any(c.urdf and "package://" in c.urdf.read_text(errors="replace") for c in corpus.CORPUS)
    assert len({c.id.split(":")[0] for c in corpus.CORPUS if ":" in c.id} - {"data"}) >= 2


def test_loads_or_is_refused_in_one_line(corpus_case):
    robot = _loaded(corpus_case)
    if isinstance(robot, KinframeError):
        message = str(robot)
        assert "\n" not in message and str(corpus_case.urdf.name) in message
        return
    assert robot.default_frame in robot.frame_names
    assert len(robot.value_names) == robot.n_values == robot.nv
    assert (robot.base_joint is not None) == corpus_case.floating_base


def test_unloadable_example_robot_data_robots_say_why():
    for name, reason in example_robot_data_unloadable().items():
        assert name not in example_robot_data_names()
        with pytest.raises(KinframeError, match="SDF"):
            kinframe.load_robot(name)
        assert "SDF" in reason


def test_fk_and_jacobians_equal_bare_pinocchio(corpus_case):
    robot = _robot(corpus_case)
    model = _bare_model(corpus_case, robot)
    data = model.createData()
    assert (model.nq, model.nv) == (robot.nq, robot.nv)
    frames = sorted({robot.default_frame, robot.frame_names[-1], robot.frame_names[1]})
    for seed in range(3):
        values = _random_values(robot, seed)
        q = _bare_q(model, robot, values)
        np.testing.assert_allclose(robot.q_from_values(values), q, atol=1e-12)
        np.testing.assert_allclose(robot.values_from_q(q), values, atol=1e-9)
        pin.framesForwardKinematics(model, data, q)
        for frame in frames:
            fid = robot.frame_id(frame)  # a link's frame where a joint has the same name
            assert model.frames[fid].name == frame
            np.testing.assert_allclose(robot.fk(q, frame), data.oMf[fid].homogeneous, atol=1e-12)
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
            np.testing.assert_allclose(robot.jacobian(q, frame), J.reshape(6, -1), atol=1e-12)


def _chain_dof(robot: kinframe.Robot, frame: str) -> int:
    J = robot.jacobian(robot.random_configuration(7), frame)
    return int(np.linalg.matrix_rank(J, tol=1e-9))


def test_ik_to_fk_generated_targets_passes_an_independent_fk_check(corpus_case):
    robot = _robot(corpus_case)
    frame = robot.default_frame
    rank = _chain_dof(robot, frame)
    if rank == 0:
        pytest.skip(f"{corpus_case.id}: nothing moves {frame}")
    model = _bare_model(corpus_case, robot)
    data = model.createData()
    fid = robot.frame_id(frame)
    full_pose = rank >= 6
    for seed in range(2):
        q_goal = robot.random_configuration(100 + seed)
        T = robot.fk(q_goal, frame).copy()
        target = T if full_pose else T[:3, 3]
        result = kinframe.solve_ik(robot, target, frame)
        assert result.solutions, f"{corpus_case.id}: {result.message}"
        for q in result.solutions[:4]:
            assert robot.within_limits(q, tol=1e-7), robot.limit_violations(q)
            pin.framesForwardKinematics(model, data, robot.check_q(q))
            reached = data.oMf[fid]
            assert np.linalg.norm(reached.translation - T[:3, 3]) < 1e-5
            if full_pose:
                error = pin.log3(reached.rotation.T @ T[:3, :3])
                assert np.linalg.norm(error) < 1e-4


def _cli_json(capsys, *argv: str) -> tuple[int, dict]:
    from kinframe.cli import main

    code = main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, (json.loads(out) if out.strip().startswith("{") else {})


def test_cli_json_joint_vectors_match_joint_names(corpus_case, capsys):
    robot = _robot(corpus_case)
    extra = ["--floating-base"] if corpus_case.floating_base else []
    code, fk = _cli_json(capsys, "fk", corpus_case.name, "--json", *extra)
    assert code == 0
    names = fk["joint_names"]
    assert len(fk["q"]) == len(names) and fk["frame"] == robot.default_frame
    code, jac = _cli_json(capsys, "jacobian", corpus_case.name, "--json", *extra)
    assert code == 0 and jac["joint_names"] == names
    assert len(jac["columns"]) == len(jac["jacobian"][0]) == len(names)
    if _chain_dof(robot, robot.default_frame) == 0:
        return
    # A target from seeded random joint values within the limits the CLI reports (the neutral
    # pose is often a stretched, singular one).
    _, info = _cli_json(capsys, "info", corpus_case.name, "--json", *extra)
    rng = np.random.default_rng(11)
    values = [
        rng.uniform(-np.pi, np.pi)
        if row["lower"] is None
        else rng.uniform(row["lower"], row["upper"])
        for row in info["joints"]
    ]
    q_arg = ["--q", *(f"{v:.12f}" for v in values)] if values else []
    code, posed = _cli_json(capsys, "fk", corpus_case.name, "--json", *q_arg, *extra)
    assert code == 0 and len(posed["q"]) == len(names)
    target = [f"{v:.9f}" for v in posed["position"]]
    code, ik = _cli_json(
        capsys, "ik", corpus_case.name, "--target", *target, "--all", "--json", *extra
    )
    assert code == 0, ik.get("reason")
    assert ik["joint_names"] == names and ik["solutions"]
    assert all(len(q) == len(names) for q in ik["solutions"])


#: Unit directions: the axes and the cube's diagonals.
_DIRECTIONS = np.array([d for d in np.ndindex(3, 3, 3) if d != (1, 1, 1)], dtype=float) - 1.0
_DIRECTIONS /= np.linalg.norm(_DIRECTIONS, axis=1, keepdims=True)


def _sphere_points(shape) -> np.ndarray:
    """Points on a coal shape's bounding sphere (the sphere the sweep bound covers)."""
    shape.computeLocalAABB()
    return np.asarray(shape.aabb_center) + shape.aabb_radius * _DIRECTIONS


def test_collision_geometry_loads_and_its_sweep_bound_holds(corpus_case):
    """Collision geometry loads (or is refused in one line), and the sweep bound the path
    check steps by covers points of every shape's bounding sphere along a random segment
    (floating bases, continuous, prismatic and mimic joints alike)."""
    from kinframe.collision import CollisionChecker
    from kinframe.collision.path import sweep_bound

    robot = _robot(corpus_case)
    try:
        checker = CollisionChecker(robot)
    except KinframeError as exc:
        assert "\n" not in str(exc)
        return
    rng = np.random.default_rng(5)
    q_a, q_b = robot.random_configuration(rng), robot.random_configuration(rng)
    assert checker.in_collision(q_a) in (True, False)
    n_robot = checker.geometry.ngeoms  # no scene: every shape is the robot's
    bound = sweep_bound(checker) @ np.abs(pin.difference(robot.model, q_a, q_b))
    model, data, geom, gdata = checker.model, checker.data, checker.geometry, checker.geometry_data
    corners = [_sphere_points(o.geometry) for o in geom.geometryObjects[:n_robot]]

    def points(s: float) -> list[np.ndarray]:
        pin.updateGeometryPlacements(model, data, geom, gdata, pin.interpolate(model, q_a, q_b, s))
        placed = (gdata.oMg[g] for g in range(n_robot))
        return [c @ M.rotation.T + M.translation for M, c in zip(placed, corners, strict=True)]

    travelled = np.zeros(n_robot)
    before = points(0.0)
    for s in np.linspace(0.0, 1.0, 201)[1:]:
        now = points(s)
        travelled += [np.linalg.norm(a - b, axis=1).max() for a, b in zip(now, before, strict=True)]
        before = now
    assert np.all(travelled <= bound + 1e-9)
    assert checker.check_path(q_a, q_b, resolution=0.05).samples >= 1
