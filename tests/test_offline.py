"""The maximum-manipulability off-line IK model (section 3.6.3, Figure 3.1): building by
streamed chunks, the per-cell best, joint limits, files, run-time queries, refinement to the
constrained optimum, and Dask (including an unreachable scheduler)."""

from __future__ import annotations

import socket

import numpy as np
import pytest

from kinframe import load_robot
from kinframe.exceptions import UnreachableTargetError
from kinframe.executors import SchedulerConnectionError, chunk_rng, chunk_sizes
from kinframe.metrics import manipulability, manipulability_gradient
from kinframe.offline import (
    FORMAT_VERSION,
    ManipulabilityModel,
    OfflineModelError,
    build_manipulability_model,
    load_model,
)
from kinframe.redundancy import null_space
from kinframe.workspace import planar_kinematics

N_SAMPLES, CHUNK, CELL, SEED = 120_000, 16_384, 0.004, 11


@pytest.fixture(scope="module")
def finger():
    return load_robot("utah_mit_finger")


@pytest.fixture(scope="module")
def model(finger):
    """The chapter's Figure 3.1 model: joint limits ignored."""
    return build_manipulability_model(
        finger,
        cell_size=CELL,
        n_samples=N_SAMPLES,
        seed=SEED,
        chunk_size=CHUNK,
        respect_limits=False,
    )


def test_each_cell_holds_the_best_of_all_its_samples(finger, model):
    # Brute force over the very same samples, all at once.
    kin = planar_kinematics(finger)
    theta = np.concatenate(
        [
            chunk_rng(SEED, i).uniform(-np.pi, np.pi, size=(n, 3))
            for i, n in chunk_sizes(N_SAMPLES, CHUNK)
        ]
    )
    p, m = kin.manipulability(theta)
    idx = np.floor((p - model.origin) / model.cell_size).astype(int)
    best = np.full(model.shape, -np.inf)
    np.maximum.at(best, (idx[:, 0], idx[:, 1]), m)
    np.testing.assert_array_equal(model.covered, np.isfinite(best))
    np.testing.assert_array_equal(model.manipulability[model.covered], best[model.covered])


def test_stored_configurations_land_in_their_cell_with_their_manipulability(finger, model):
    cells = np.argwhere(model.covered)
    for i, j in cells[:: max(1, len(cells) // 60)]:
        q = model.q[i, j]
        tip = finger.fk(q)[:2, 3]
        assert model.cell(*tip) == (i, j)
        p = manipulability(finger.task_jacobian(q, None, "planar"))
        assert p == pytest.approx(model.manipulability[i, j], rel=1e-9)
    assert np.isnan(model.q[~model.covered]).all()


def test_the_field_is_radial_and_peaks_at_the_best_finger_posture(finger, model, finger_optimum):
    # With the limits ignored, p does not depend on θ1: M depends on |x| only. The global
    # maximum of p, found independently through Pinocchio, bounds the model from above.
    best_p, r_star = finger_optimum
    centre, top, _ = model.best()
    assert top <= best_p * (1 + 1e-9)
    assert top > 0.995 * best_p
    assert np.hypot(*centre) == pytest.approx(r_star, abs=2 * CELL)
    assert finger.name == model.robot and model.frame == "fingertip"


def test_query_returns_the_cell_configuration_quickly_and_vectorised(model, rng):
    i, j = np.argwhere(model.covered)[len(np.argwhere(model.covered)) // 3]
    x, y = model.origin + (np.array([i, j]) + 0.3) * model.cell_size
    np.testing.assert_array_equal(model.query(x, y), model.q[i, j])
    xy = rng.uniform(-0.12, 0.12, size=(500, 2))
    Q = model.query_many(xy)
    inside = model.contains(xy)
    assert inside.any() and (~inside).any()
    assert np.isnan(Q[~inside]).all()
    for k in np.flatnonzero(inside)[:40]:
        np.testing.assert_array_equal(Q[k], model.query(*xy[k]))
    np.testing.assert_array_equal(np.isnan(model.values(xy)), ~inside)


def test_query_outside_the_workspace_raises(model):
    with pytest.raises(UnreachableTargetError, match="outside"):
        model.query(0.5, 0.0)
    with pytest.raises(OfflineModelError, match="finite"):
        model.query(float("nan"), 0.0)
    with pytest.raises(OfflineModelError, match=r"\(N, 2\)"):
        model.query_many(np.zeros(3))


def test_save_and_load_round_trip(finger, model, tmp_path):
    path = model.save(tmp_path / "finger")
    assert path.suffix == ".npz"
    loaded = load_model(path)
    for name in ("robot", "frame", "joint_names", "cell_size", "height", "n_samples", "seed"):
        assert getattr(loaded, name) == getattr(model, name)
    assert loaded.respect_limits is False
    np.testing.assert_array_equal(loaded.lower, finger.lower)
    np.testing.assert_array_equal(loaded.upper, finger.upper)
    np.testing.assert_array_equal(loaded.origin, model.origin)
    np.testing.assert_array_equal(loaded.q, model.q)
    np.testing.assert_array_equal(loaded.manipulability, model.manipulability)
    with np.load(path) as npz:
        assert int(npz["format_version"]) == FORMAT_VERSION
        assert npz["q"].shape == (*model.shape, 3)


def test_load_errors_name_the_problem(model, tmp_path):
    with pytest.raises(OfflineModelError, match="no model file"):
        ManipulabilityModel.load(tmp_path / "missing.npz")
    np.savez(tmp_path / "other.npz", a=np.zeros(2))
    with pytest.raises(OfflineModelError, match="missing"):
        load_model(tmp_path / "other.npz")
    path = model.save(tmp_path / "m.npz")
    with np.load(path) as npz:
        data = dict(npz)
    data["format_version"] = np.int64(99)
    np.savez(tmp_path / "future.npz", **data)
    with pytest.raises(OfflineModelError, match="version 99"):
        load_model(tmp_path / "future.npz")
    (tmp_path / "junk.npz").write_text("not a zip")
    with pytest.raises(OfflineModelError, match="not a kinframe off-line model"):
        load_model(tmp_path / "junk.npz")


def test_refinement_puts_the_fingertip_exactly_at_the_query(finger):
    limited = build_manipulability_model(
        finger, cell_size=CELL, n_samples=60_000, seed=2, respect_limits=True
    )
    assert limited.respect_limits
    for x, y in ((0.06, 0.05), (0.03, 0.07), (0.08, 0.02)):
        q_cell = limited.query(x, y)
        result = limited.refine(finger, x, y)
        assert result.success, result.reason
        q = result.q
        np.testing.assert_allclose(finger.fk(q)[:2, 3], [x, y], atol=1e-10)
        assert finger.within_limits(q)
        # Climbing the self-motion keeps it (at least) about as manipulable as the cell's sample.
        p = manipulability(finger.task_jacobian(q, None, "planar"))
        p_cell = manipulability(finger.task_jacobian(q_cell, None, "planar"))
        assert p > 0.97 * p_cell


def test_refinement_of_a_model_built_without_limits_lands_within_them(finger):
    # The chapter's Figure 3.1 ignores joint limits; the refined answer must still respect them.
    free = build_manipulability_model(
        finger, cell_size=CELL, n_samples=60_000, seed=3, respect_limits=False
    )
    assert not free.respect_limits
    for x, y in ((0.05, 0.05), (0.07, 0.02), (0.02, 0.08)):
        result = free.refine(finger, x, y)
        assert result.success, result.reason
        np.testing.assert_allclose(finger.fk(result.q)[:2, 3], [x, y], atol=1e-10)
        assert finger.within_limits(result.q)


def test_refine_refuses_another_robot(model, planar_3r):
    with pytest.raises(OfflineModelError, match="utah_mit_finger"):
        model.refine(planar_3r, 0.05, 0.05)


def test_building_needs_a_planar_robot(ur5):
    with pytest.raises(OfflineModelError, match=r"planar chain, and ur5's frame 'tool0' is not"):
        build_manipulability_model(ur5, cell_size=0.05, n_samples=100)


def test_process_pool_and_dask_give_the_same_model(finger, model):
    distributed = pytest.importorskip("distributed")
    chapter = {"respect_limits": False}
    pool = build_manipulability_model(
        finger,
        cell_size=CELL,
        n_samples=N_SAMPLES,
        seed=SEED,
        chunk_size=CHUNK,
        workers=2,
        **chapter,
    )
    np.testing.assert_array_equal(pool.q, model.q)
    with (
        distributed.LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        dask = build_manipulability_model(
            finger,
            cell_size=CELL,
            n_samples=N_SAMPLES,
            seed=SEED,
            chunk_size=CHUNK,
            scheduler=client,
            **chapter,
        )
        by_address = build_manipulability_model(
            finger,
            cell_size=CELL,
            n_samples=40_000,
            seed=SEED,
            chunk_size=CHUNK,
            scheduler=cluster.scheduler_address,
        )
    np.testing.assert_array_equal(dask.q, model.q)
    np.testing.assert_array_equal(dask.manipulability, model.manipulability)
    local_small = build_manipulability_model(
        finger, cell_size=CELL, n_samples=40_000, seed=SEED, chunk_size=CHUNK
    )
    np.testing.assert_array_equal(by_address.q, local_small.q)


# -- joint limits -------------------------------------------------------------------------------
#: Targets where the finger's best configuration within its limits holds θ1 at its lower limit.
AT_THE_LIMIT = ((0.06, 0.03), (0.08, 0.0))


@pytest.fixture(scope="module")
def limited(finger):
    """A model built with the defaults: within the joint limits."""
    return build_manipulability_model(finger, cell_size=0.002, n_samples=200_000, seed=5)


def finger_self_motion(finger, x, y, theta1):
    """Configurations putting the fingertip at (x, y), one or two (elbow branches) per θ1:
    the closed-form 2R solution of joints 2 and 3 with joint 1 given, checked by Pinocchio FK."""
    l1, l2, l3 = 0.043, 0.033, 0.026  # urdf/utah_mit_finger.urdf
    out = []
    for a in np.atleast_1d(theta1):
        r = np.array([x, y]) - l1 * np.array([np.cos(a), np.sin(a)])
        c3 = (r @ r - l2**2 - l3**2) / (2 * l2 * l3)
        if abs(c3) > 1:
            continue
        for s3 in (np.sqrt(1 - c3**2), -np.sqrt(1 - c3**2)):
            t3 = np.arctan2(s3, c3)
            t2 = np.arctan2(r[1], r[0]) - a - np.arctan2(l3 * s3, l2 + l3 * c3)
            out.append(np.array([a, (t2 + np.pi) % (2 * np.pi) - np.pi, t3]))
    Q = np.array(out)
    for q in Q[:: max(1, len(Q) // 20)]:
        np.testing.assert_allclose(finger.fk(q)[:2, 3], [x, y], atol=1e-12)
    return Q


def p_of(finger, q):
    return manipulability(finger.task_jacobian(q, None, "planar"))


def self_motion_slope(finger, q):
    """(n, dp/ds): the unit self-motion direction at q and the derivative of p along it."""
    n = null_space(finger.task_jacobian(q, None, "planar"))[:, 0]
    g = manipulability_gradient(finger, q, None, "planar")
    return n, float(n @ g), float(np.linalg.norm(g))


def test_models_respect_the_joint_limits_by_default(finger, limited, model):
    assert limited.respect_limits
    stored = limited.q[limited.covered]
    assert np.all(stored >= finger.lower) and np.all(stored <= finger.upper)
    # The chapter's model (limits ignored) answers outside them, and says which joint and why.
    chapter = model.q[model.covered]
    outside = np.any((chapter < finger.lower) | (chapter > finger.upper), axis=1)
    assert outside.mean() > 0.5
    q = chapter[np.flatnonzero(outside)[0]]
    violations = model.limit_violations(q)
    assert not model.within_limits(q)
    outside_names = [
        name
        for name, v, lo, hi in zip(model.joint_names, q, finger.lower, finger.upper, strict=True)
        if not lo <= v <= hi
    ]
    assert [v.split("=")[0] for v in violations] == outside_names
    assert "not in [" in violations[0]
    assert limited.limit_violations(stored[0]) == []


@pytest.mark.parametrize("target", AT_THE_LIMIT)
def test_refinement_reaches_the_optimum_within_the_limits(finger, limited, target, rng):
    x, y = target
    result = limited.refine(finger, x, y)
    assert result.success, result.reason
    q = result.q
    assert finger.within_limits(q, tol=0.0)
    np.testing.assert_allclose(finger.fk(q)[:2, 3], [x, y], atol=1e-9)
    assert result.position_error < 1e-9
    # KKT of max p on the self-motion within the box: p still grows along the self-motion, but
    # only by moving θ1 below its lower limit, where the answer holds it exactly.
    n, slope, gnorm = self_motion_slope(finger, q)
    ascent = np.sign(slope) * n
    assert abs(slope) > 1e-3 * gnorm
    assert ascent[0] < 0 and q[0] == finger.lower[0]
    assert result.optimal and result.at_limits == ("finger_joint1 (lower)",)
    assert result.manipulability == pytest.approx(p_of(finger, q), rel=1e-12)

    # No configuration of the self-motion within the limits is more manipulable.
    def inside(theta1):
        on_curve = finger_self_motion(finger, x, y, theta1)
        return on_curve[[finger.within_limits(c) for c in on_curve]]

    # θ1 over its range, then densely over the arc of the self-motion that the limits allow.
    first = inside(rng.uniform(finger.lower[0], finger.upper[0], 20_000))
    lo, hi = first[:, 0].min() - 0.01, first[:, 0].max() + 0.01
    inside = np.concatenate([first, inside(rng.uniform(lo, hi, 5000))])
    assert len(inside) > 1000
    assert result.manipulability >= max(p_of(finger, c) for c in inside)
    # The chapter's limit-free value at the point: the best of the whole self-motion, more than
    # the limits allow here, and itself a stationary point of p.
    free = finger_self_motion(finger, x, y, rng.uniform(-np.pi, np.pi, 3000))
    p_free = result.limit_free_manipulability
    assert p_free >= max(p_of(finger, c) for c in free) * (1 - 1e-12)
    assert p_free > 1.02 * result.manipulability
    assert result.shortfall == pytest.approx(1 - result.manipulability / p_free)
    np.testing.assert_allclose(finger.fk(result.limit_free_q)[:2, 3], [x, y], atol=1e-9)
    assert not finger.within_limits(result.limit_free_q)
    _, free_slope, free_gnorm = self_motion_slope(finger, result.limit_free_q)
    assert abs(free_slope) < 1e-6 * free_gnorm


def test_refinement_inside_the_limits_is_a_stationary_point(finger, limited):
    result = limited.refine(finger, 0.05, 0.06)
    assert result.success, result.reason
    q = result.q
    assert np.all(q > finger.lower + 1e-3) and np.all(q < finger.upper - 1e-3)
    _, slope, gnorm = self_motion_slope(finger, q)
    assert abs(slope) < 1e-6 * gnorm
    assert result.optimal and result.at_limits == ()
    # Here a limit-free optimum is within the limits too (the other is its mirror image): the
    # limits cost nothing, and the one named is the one within them.
    assert result.manipulability == pytest.approx(result.limit_free_manipulability, rel=1e-9)
    assert finger.within_limits(result.limit_free_q)


def test_refinement_outside_the_limits_workspace_is_unreachable(finger, model):
    # (0, −0.07) is in the chapter's model, but θ1 ≥ −0.35 keeps the fingertip from it.
    assert model.contains(np.array([[0.0, -0.07]]))[0]
    result = model.refine(finger, 0.0, -0.07)
    assert not result.success and not result.reachable
    assert "within the joint limits" in result.reason
    with pytest.raises(UnreachableTargetError, match="joint limits"):
        _ = result.q


def test_version_1_files_ask_for_a_rebuild(model, tmp_path):
    path = model.save(tmp_path / "m.npz")
    with np.load(path) as npz:
        data = {k: npz[k] for k in npz.files if k not in ("lower", "upper")}
    data["format_version"] = np.int64(1)
    np.savez(tmp_path / "v1.npz", **data)
    with pytest.raises(OfflineModelError, match="version 1.*rebuild"):
        load_model(tmp_path / "v1.npz")


def test_a_scheduler_address_alone_is_enough(finger):
    # No distributed.Client in this process: the executor opens (and closes) its own.
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, processes=False, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        remote = build_manipulability_model(
            finger, cell_size=CELL, n_samples=40_000, seed=SEED, scheduler=cluster.scheduler_address
        )
    local = build_manipulability_model(finger, cell_size=CELL, n_samples=40_000, seed=SEED)
    np.testing.assert_array_equal(remote.q, local.q)


# -- an unreachable Dask scheduler --------------------------------------------------------------
def test_a_refused_scheduler_address_fails_at_once_naming_it(finger):
    pytest.importorskip("distributed")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed again: nothing listens there
    address = f"tcp://127.0.0.1:{port}"
    with pytest.raises(SchedulerConnectionError, match="dask scheduler") as info:
        build_manipulability_model(finger, cell_size=CELL, n_samples=1000, scheduler=address)
    assert info.value.address == address
    assert address in str(info.value) and "refused" in str(info.value)
