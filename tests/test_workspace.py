"""Workspaces (section 3.4): closed-form batch kinematics, boundary radii, voxels, dextrous maps,
2R solution counts, and the execution modes of the chunked sampler."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinframe import load_robot
from kinframe.executors import InProcess, ProcessPool, chunk_rng
from kinframe.ik.analytic.base import NoClosedFormError
from kinframe.model_edits import ModelEditError, with_link_lengths, with_planar_wrist
from kinframe.workspace import (
    INFINITE_SOLUTIONS,
    Sampling,
    WorkspaceError,
    cube_rotations,
    dextrous_workspace,
    planar_kinematics,
    planar_workspace,
    reach_bound,
    reachable_points,
    solution_count_map,
    voxel_workspace,
)

PLANAR = ["planar_2r", "planar_3r", "two_dof", "utah_mit_finger", "finger_on_arm", "roger"]


@pytest.mark.parametrize("name", PLANAR)
def test_closed_form_batch_kinematics_matches_pinocchio(name, rng):
    robot = load_robot(name)
    kin = planar_kinematics(robot)
    Q = np.array([robot.random_configuration(rng) for _ in range(25)])
    p, phi = kin.poses(Q)
    J = kin.jacobians(Q)
    _, m = kin.manipulability(Q)
    from kinframe.metrics import manipulability

    for k, q in enumerate(Q):
        T = robot.fk(q)
        np.testing.assert_allclose(p[k], T[:2, 3], atol=1e-14)
        dphi = phi[k] - math.atan2(T[1, 0], T[0, 0])
        assert abs((dphi + math.pi) % (2 * math.pi) - math.pi) < 1e-13
        np.testing.assert_allclose(J[k], robot.task_jacobian(q, None, "planar"), atol=1e-14)
        assert m[k] == pytest.approx(manipulability(J[k]), rel=1e-9, abs=1e-15)


def test_closed_form_reads_a_robot_with_an_offset_base_and_a_second_arm(rng):
    roger = load_robot("roger")
    kin = planar_kinematics(roger, "right_hand")
    np.testing.assert_allclose(kin.base, [0.0, -0.3])
    q = roger.random_configuration(rng)
    np.testing.assert_allclose(kin.positions(q[None])[0], roger.fk(q, "right_hand")[:2, 3])


def test_closed_form_refuses_a_spatial_robot(ur5):
    with pytest.raises(NoClosedFormError, match="planar"):
        planar_kinematics(ur5)


def test_2r_boundary_radii_are_l1_plus_l2_and_l1_minus_l2(planar_2r):
    # Figure 3.7: the annulus |l1 - l2| <= r <= l1 + l2 (theta2 = pi inner, theta2 = 0 outer).
    n, bins = 200_000, 90
    for l2 in (1.0, 0.5):
        robot = with_link_lengths(planar_2r, (1.0, l2))
        ws = planar_workspace(robot, n_samples=n, bins=bins, seed=3)
        # Sampling resolution: the n/bins samples of a bin leave gaps of about
        # dθ = 2π·bins/n in θ2, and r(θ2) = sqrt(l1² + l2² + 2 l1 l2 cos θ2) is flat at θ2 = 0
        # (error ~ l1 l2 dθ²) and steep enough at θ2 = π to give sqrt((l1-l2)² + l1 l2 dθ²).
        dtheta = 2 * math.pi * bins / n * 10
        outer_tol = l2 * dtheta**2
        inner_tol = math.sqrt((1 - l2) ** 2 + l2 * dtheta**2) - (1 - l2)
        assert np.all(ws.outer <= 1 + l2 + 1e-12)
        assert np.all(ws.outer >= 1 + l2 - outer_tol)
        assert np.all(ws.inner >= abs(1 - l2) - 1e-12)
        assert np.all(ws.inner <= abs(1 - l2) + inner_tol)
        assert ws.points.shape[1] == 2 and len(ws.angles) == bins


def test_planar_workspace_respects_joint_limits():
    finger = load_robot("utah_mit_finger")
    limited = planar_workspace(finger, n_samples=50_000, bins=72, seed=1)
    free = planar_workspace(finger, n_samples=50_000, bins=72, seed=1, respect_limits=False)
    # With the flexion limits the finger reaches only part of the turn around its base.
    assert np.isnan(limited.outer).sum() > 20
    assert not np.isnan(free.outer).any()
    assert free.outer_radius == pytest.approx(0.102, abs=1e-4)


def test_reach_bound_contains_every_sample(ur5):
    centre, radius = reach_bound(ur5)
    points = reachable_points(ur5, 20_000, seed=2, chunk_size=4096)
    assert np.linalg.norm(points - centre, axis=1).max() <= radius
    # Pinocchio FK of a few sampled configurations lands on the same points.
    # UR5 limits are finite, so the samples of chunk 0 are uniform in [lower, upper].
    Q = chunk_rng(2, 0).uniform(ur5.lower, ur5.upper, size=(4096, ur5.nq))
    for k in (0, 17, 4095):
        np.testing.assert_allclose(points[k], ur5.fk(Q[k])[:3, 3], atol=1e-15)


def test_process_pool_gives_the_same_samples_as_one_process(ur5):
    one = reachable_points(ur5, 12_000, seed=5, chunk_size=3000)
    pool = reachable_points(ur5, 12_000, seed=5, chunk_size=3000, workers=2)
    np.testing.assert_array_equal(one, pool)
    by_object = reachable_points(ur5, 12_000, seed=5, chunk_size=3000, executor=ProcessPool(2))
    np.testing.assert_array_equal(one, by_object)


def test_voxel_grid_counts_every_sample_and_holds_the_points(ur5):
    grid = voxel_workspace(ur5, 0.1, n_samples=30_000, seed=4, chunk_size=8192)
    assert grid.counts.sum() == 30_000
    assert grid.occupied.dtype == bool and grid.counts.ndim == 3
    points = reachable_points(ur5, 30_000, seed=4, chunk_size=8192)
    assert grid.contains(points).all()
    assert not grid.contains(np.array([[5.0, 5.0, 5.0]]))[0]
    assert grid.volume == pytest.approx(grid.n_occupied * 1e-3)
    # UR5 reach ≈ 0.95 m from the shoulder: every occupied voxel lies within it.
    centre, _ = reach_bound(ur5)
    assert np.linalg.norm(grid.centers() - centre, axis=1).max() < 0.95 + 0.1


def test_dextrous_2r_is_the_base_cell_only_when_l1_equals_l2(planar_2r):
    equal = dextrous_workspace(planar_2r, 0.1, n_orientations=24, n_samples=300_000, seed=6)
    centres = equal.dextrous_centers()
    np.testing.assert_allclose(centres, [[0.0, 0.0]], atol=1e-12)
    # Elsewhere one orientation per branch: the fraction of φ bins is small.
    far = np.linalg.norm(equal.grid.centers(), axis=1) > 0.5
    assert np.nanmax(equal.fraction[equal.grid.occupied][far]) < 0.35
    unequal = with_link_lengths(planar_2r, (1.0, 0.5))
    other = dextrous_workspace(unequal, 0.1, n_orientations=24, n_samples=300_000, seed=6)
    assert other.dextrous().sum() == 0


def test_a_planar_wrist_makes_the_reachable_workspace_dextrous(planar_2r):
    wrist = with_planar_wrist(planar_2r)
    dm = dextrous_workspace(wrist, 0.1, n_orientations=24, n_samples=400_000, seed=7)
    r = np.linalg.norm(dm.grid.centers(), axis=1)
    fraction = dm.fraction[dm.grid.occupied]
    inner = r < 1.85  # cells wholly inside the reach of 2 m
    assert fraction[inner].min() >= 23 / 24  # sampling may miss at most one bin of a cell
    assert fraction[inner].mean() > 0.995


def test_a_tool_offset_shrinks_the_dextrous_workspace_by_the_offset(planar_2r):
    d = 0.3
    wrist = with_planar_wrist(planar_2r, offset=d)
    dm = dextrous_workspace(wrist, 0.1, n_orientations=24, n_samples=400_000, seed=8)
    r = np.linalg.norm(dm.grid.centers(), axis=1)
    fraction = dm.fraction[dm.grid.occupied]
    # Every orientation at p needs the circle of wrist centres |w - p| = d inside the reach:
    # dextrous for |p| <= l1 + l2 - d = 1.7 m, reachable up to l1 + l2 + d = 2.3 m.
    assert fraction[r < 1.7 - 0.15].min() >= 23 / 24
    band = (r > 1.7 + 0.15) & (r < 2.3 - 0.15)
    assert band.sum() > 50 and fraction[band].max() < 0.8
    assert r.max() == pytest.approx(2.3, abs=0.1)


def test_dextrous_3d_assigns_orientations_to_the_cube_rotations(ur5):
    refs = cube_rotations()
    assert refs.shape == (24, 3, 3)
    for R in refs:
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)
        assert np.linalg.det(R) == pytest.approx(1.0)
    dm = dextrous_workspace(ur5, 0.25, n_samples=20_000, seed=9, chunk_size=5000)
    f = dm.fraction[dm.grid.occupied]
    assert dm.n_orientations == 24
    assert np.all((f > 0) & (f <= 1)) and f.max() == 1.0


def test_2r_solution_counts_per_region(planar_2r):
    grid = np.linspace(-2.2, 2.2, 45)  # spacing 0.1 m, includes 0
    m = solution_count_map(planar_2r, grid, grid)
    X, Y = np.meshgrid(grid, grid, indexing="ij")
    r = np.hypot(X, Y)
    tol = m.tol
    assert tol == pytest.approx(0.05)
    assert m.counts[22, 22] == INFINITE_SOLUTIONS  # the base, l1 = l2
    inside = (r < 2 - tol) & (r > tol)
    np.testing.assert_array_equal(m.counts[inside], 2)
    np.testing.assert_array_equal(m.counts[r > 2 + tol], 0)
    np.testing.assert_array_equal(m.counts[np.abs(r - 2) <= tol], 1)
    np.testing.assert_array_equal(
        solution_count_map(planar_2r, [2.0, 1.0], [0.0], tol=1e-9).counts, [[1], [2]]
    )


def test_2r_solution_counts_with_an_inner_hole(planar_2r):
    robot = with_link_lengths(planar_2r, (1.0, 0.5))
    m = solution_count_map(robot, [0.0, 0.25, 0.5, 1.0, 1.5, 1.6], [0.0], tol=1e-9)
    np.testing.assert_array_equal(m.counts[:, 0], [0, 0, 1, 2, 1, 0])


def test_solution_counts_need_a_2r_chain(planar_3r):
    with pytest.raises(WorkspaceError, match="2R chain"):
        solution_count_map(planar_3r, [0.0], [0.0])


def test_with_planar_wrist_adds_a_joint_at_the_endpoint(planar_2r, rng):
    wrist = with_planar_wrist(planar_2r, offset=0.3)
    assert wrist.nq == 3 and wrist.default_frame == "wrist_tool"
    for _ in range(5):
        q = wrist.random_configuration(rng)
        expected = planar_2r.fk(q[:2])[:2, 3] + 0.3 * np.array([np.cos(q.sum()), np.sin(q.sum())])
        np.testing.assert_allclose(wrist.fk(q)[:2, 3], expected, atol=1e-14)


def test_with_link_lengths_scales_links(planar_2r):
    robot = with_link_lengths(planar_2r, (1.0, 0.25))
    np.testing.assert_allclose(robot.fk(np.array([0.0, np.pi / 2]))[:2, 3], [1.0, 0.25])
    with pytest.raises(ModelEditError, match="2 positive link lengths"):
        with_link_lengths(planar_2r, (1.0, -0.5))


def test_sampling_argument_errors(planar_2r):
    with pytest.raises(WorkspaceError, match="n_samples"):
        voxel_workspace(planar_2r, 0.1, n_samples=0)
    with pytest.raises(WorkspaceError, match="chunk_size"):
        reachable_points(planar_2r, 10, chunk_size=-1)
    with pytest.raises(WorkspaceError, match="cell size"):
        voxel_workspace(planar_2r, -0.1, n_samples=10)
    with pytest.raises(WorkspaceError, match="not both"):
        reachable_points(planar_2r, 10, executor=ProcessPool(2), workers=2)
    with pytest.raises(TypeError, match="n_sample\\b"):
        voxel_workspace(planar_2r, 0.1, n_sample=10)


def test_the_sampling_keywords_name_the_executor():
    # What the command line passes on: None / False for options it was not given.
    cli_defaults = {"workers": None, "scheduler": None, "progress": False}
    assert Sampling.of(cli_defaults, 10).executor == InProcess()
    assert Sampling.of({"workers": 0}, 10).executor == ProcessPool(0)  # 0: every core
    assert Sampling.of({"executor": ProcessPool(2), **cli_defaults}, 10).executor == ProcessPool(2)
    assert Sampling.of({"seed": 3}, 10) == Sampling(10, seed=3)


def test_an_unbounded_chain_has_no_reach_bound():
    # A floating base goes anywhere: no ball bounds the workspace.
    robot = load_robot("planar_2r", floating_base=True)
    with pytest.raises(WorkspaceError, match="unbounded"):
        reach_bound(robot)


def test_dask_cluster_gives_the_same_samples_as_one_process(ur5):
    distributed = pytest.importorskip("distributed")
    local = reachable_points(ur5, 9_000, seed=12, chunk_size=2000)
    with (
        distributed.LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = reachable_points(ur5, 9_000, seed=12, chunk_size=2000, scheduler=client)
        grid = voxel_workspace(
            ur5, 0.1, n_samples=9_000, seed=12, chunk_size=2000, scheduler=client
        )
    np.testing.assert_array_equal(local, remote)
    np.testing.assert_array_equal(
        grid.counts, voxel_workspace(ur5, 0.1, n_samples=9_000, seed=12, chunk_size=2000).counts
    )
