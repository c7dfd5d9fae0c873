"""kinframe._native, the compiled hot paths, against NumPy implementations of the same rules."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from kinframe._native import BranchSelector, finite_vector, pose_error

TWO_PI = 2 * math.pi


def reference_select(Q, base, ref, idx_q, window_low, limited, lower, upper, tol_limit, tol_dedup):
    """The selector's rules written plainly in NumPy (the oracle)."""
    Q = np.array(Q, dtype=float, copy=True)
    if window_low is not None:
        Q = np.mod(Q - window_low, TWO_PI) + window_low
    kept, rejected, dropped = [], 0, 0
    for q in Q:
        if not np.all(np.isfinite(q)):
            dropped += 1
            continue
        cols = q[limited]
        if not np.all((cols >= lower - tol_limit) & (cols <= upper + tol_limit)):
            rejected += 1
            continue
        q[limited] = np.clip(cols, lower, upper)
        if any(np.max(np.abs(p - q)) <= tol_dedup for p in kept):
            continue
        kept.append(q)
    r = np.zeros(Q.shape[1]) if ref is None else ref
    order = sorted(range(len(kept)), key=lambda i: float(np.sum((kept[i] - r) ** 2)))
    solutions = []
    for i in order:
        full = base.copy()
        full[idx_q] = kept[i]
        solutions.append(full)
    return solutions, rejected, dropped


angles = st.floats(-12.0, 12.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(
    Q=st.integers(0, 9).flatmap(lambda n: arrays(float, (n, 3), elements=angles)),
    wrap=st.booleans(),
    use_ref=st.booleans(),
    data=st.data(),
)
def test_select_follows_the_rules(Q, wrap, use_ref, data):
    # A 5-joint robot whose chain is joints 4, 0, 2; joint 0 limited to [-1, 2], joint 2 to [0, 3].
    idx_q = np.array([4, 0, 2])
    window_low = np.array([-math.pi, -1.0, 0.0]) if wrap else None
    limited = np.array([1, 2])
    lower, upper = np.array([-1.0, 0.0]), np.array([2.0, 3.0])
    base = np.array([0.5, -0.25, 0.125, 7.0, 9.0])
    ref = data.draw(arrays(float, 3, elements=angles)) if use_ref else None
    if len(Q) > 1 and data.draw(st.booleans()):
        Q[-1] = Q[0] + 1e-8  # a repeated branch
    tol = dict(tol_limit=1e-9, tol_dedup=1e-6)
    selector = BranchSelector(5, idx_q, window_low, limited, lower, upper, **tol)
    got, rejected, dropped = selector.select(Q, base, ref)
    want, want_rejected, want_dropped = reference_select(
        Q, base, ref, idx_q, window_low, limited, lower, upper, **tol
    )
    assert (rejected, dropped) == (want_rejected, want_dropped)
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        np.testing.assert_allclose(g, w, rtol=0, atol=1e-12)


def test_select_reads_any_memory_layout_and_copies_out():
    Q = np.asfortranarray(np.array([[0.3, 0.2, 0.1], [0.1, 0.2, 0.35], [0.0, 0.0, 0.05]]))
    Q.flags.writeable = False  # a backend's read-only buffer
    selector = BranchSelector(3, [0, 1, 2])
    solutions, rejected, dropped = selector.select(Q, np.zeros(3))
    assert (rejected, dropped) == (0, 0)
    np.testing.assert_array_equal(solutions, [Q[2], Q[0], Q[1]])  # nearest the origin first
    solutions[0][0] = 99.0  # every solution is its own writable array
    assert Q[2, 0] == 0.0 and solutions[1][0] == 0.3
    by_ref, _, _ = selector.select(Q[::-1], np.zeros(3), np.array([0.3, 0.2, 0.1]))
    np.testing.assert_array_equal(by_ref[0], Q[0])


def test_equal_distances_keep_the_row_order():
    Q = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    solutions, _, _ = BranchSelector(2, [0, 1]).select(Q, np.zeros(2))
    np.testing.assert_array_equal(solutions, Q)


def test_rows_past_a_limit_by_round_off_are_clipped_onto_it():
    selector = BranchSelector(2, [0, 1], None, [0], [-1.0], [1.0], tol_limit=1e-9)
    Q = np.array([[1.0 + 1e-10, 0.0], [1.1, 0.0]])
    solutions, rejected, _ = selector.select(Q, np.zeros(2))
    assert rejected == 1
    assert solutions[0][0] == 1.0


def test_nan_rows_are_dropped_not_returned():
    Q = np.array([[np.nan, 0.0], [0.5, np.inf], [0.1, 0.2]])
    solutions, rejected, dropped = BranchSelector(2, [0, 1]).select(Q, np.zeros(2))
    assert (len(solutions), rejected, dropped) == (1, 0, 2)


def test_an_empty_answer_gives_no_solution():
    selector = BranchSelector(6, range(6))
    assert selector.select(np.zeros((0, 0)), np.zeros(6)) == ([], 0, 0)


@pytest.mark.parametrize(
    ("args", "kwargs", "problem"),
    [
        ((3, [0, 5]), {}, "idx_q"),
        ((3, [0, 1], [0.0]), {}, "window_low must have 2 entries"),
        ((3, [0, 1], None, [2], [0.0], [1.0]), {}, "limited"),
        ((3, [0, 1], None, [1]), {}, "lower and upper"),
        ((3, [0, 1]), {"tol_dedup": -1.0}, ">= 0"),
    ],
)
def test_a_wrong_selector_is_refused(args, kwargs, problem):
    with pytest.raises(ValueError, match=problem):
        BranchSelector(*args, **kwargs)


@pytest.mark.parametrize(
    ("Q", "base", "ref", "problem"),
    [
        (np.zeros((2, 3)), np.zeros(3), None, "2 columns"),
        (np.zeros(2), np.zeros(3), None, "2-D"),
        (np.zeros((2, 2)), np.zeros(4), None, "base must have 3 entries"),
        (np.zeros((2, 2)), np.zeros(3), np.zeros(3), "ref must have 2 entries"),
        (np.zeros((2, 2)), "abc", None, "base"),
    ],
)
def test_wrong_branches_are_refused(Q, base, ref, problem):
    with pytest.raises(ValueError, match=problem):
        BranchSelector(3, [0, 1]).select(Q, base, ref)


@settings(max_examples=200, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.sampled_from([1e-12, 1e-7, 1e-3, 0.5, 2.0, math.pi - 1e-6, math.pi]),
)
def test_pose_error_is_the_distance_and_the_rotation_angle(seed, angle):
    rng = np.random.default_rng(seed)  # all randomness from the drawn seed (replayable)
    A = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    offset = rng.normal(size=3)
    B = pin.SE3(A.rotation @ pin.exp3(angle * axis), A.translation + offset)
    position_error, orientation_error = pose_error(A.homogeneous, B.homogeneous)
    assert position_error == pytest.approx(np.linalg.norm(offset), rel=1e-12)
    assert orientation_error == pytest.approx(angle, rel=1e-7, abs=1e-15)


def test_pose_error_reads_any_layout_and_propagates_nan():
    A = pin.SE3(pin.exp3(np.array([0.3, -1.2, 0.7])), np.array([0.1, 0.2, -0.3])).homogeneous
    assert pose_error(np.asfortranarray(A), A[::1]) == (0.0, 0.0)
    B = A.copy()
    B[1, 1] = np.nan
    assert all(math.isnan(e) for e in (pose_error(A, B)[1],))
    with pytest.raises(ValueError, match="4×4"):
        pose_error(A[:3], A)


@pytest.mark.parametrize(
    ("x", "finite"),
    [
        (np.zeros(6), True),
        (np.array([]), True),
        (np.array([1.0, -1e308, 1e308]), True),
        (np.array([0.0, np.nan]), False),
        (np.array([np.inf, 0.0]), False),
        (np.array([-np.inf]), False),
        (np.zeros(6, dtype=np.float32), False),  # not float64: the caller validates it
        (np.zeros(12)[::2], False),  # not contiguous: likewise
        (np.zeros((2, 3)), False),  # not 1-D: likewise
        ([0.0, 1.0], False),  # not an array: likewise
    ],
)
def test_finite_vector(x, finite):
    assert finite_vector(x) is finite
