"""Homogeneous transforms: the chapter's numbers (Figure 3.4, homework 1, 3, 7) and properties."""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kinframe import TransformError
from kinframe.transforms import (
    as_transform,
    complete_transform,
    compose,
    from_se3,
    inverse,
    is_transform,
    rot,
    rotation_matrix,
    rotx,
    roty,
    rotz,
    to_se3,
    trans,
    transform,
    transform_point,
)

angles = st.floats(-2 * np.pi, 2 * np.pi, allow_nan=False)
coords = st.floats(-10, 10, allow_nan=False)


def random_transform(rng):
    R = pin.exp3(rng.normal(size=3))
    return transform(R, rng.uniform(-2, 2, 3))


def test_elementary_rotations_match_equations_3_2_to_3_4():
    t = 0.3
    c, s = np.cos(t), np.sin(t)
    np.testing.assert_allclose(rotx(t)[:3, :3], [[1, 0, 0], [0, c, -s], [0, s, c]], atol=1e-15)
    np.testing.assert_allclose(roty(t)[:3, :3], [[c, 0, s], [0, 1, 0], [-s, 0, c]], atol=1e-15)
    np.testing.assert_allclose(rotz(t)[:3, :3], [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-15)


def test_rotation_about_a_vector_axis_matches_named_axis():
    np.testing.assert_allclose(rot([0, 0, 2.0], 0.7), rotz(0.7), atol=1e-15)
    np.testing.assert_allclose(rot("-y", 0.7), roty(-0.7), atol=1e-15)


def test_figure_3_4_compound_transform():
    T04 = compose(trans("x", 1.0), trans("y", 1.0), trans("z", 1.0), rot("y", -np.pi / 4))
    h = np.sqrt(0.5)
    expected = np.array([[h, 0, -h, 1], [0, 1, 0, 1], [h, 0, h, 1], [0, 0, 0, 1]])
    np.testing.assert_allclose(T04, expected, atol=1e-12)
    # The chapter prints 0.707: agree to its three decimals.
    np.testing.assert_allclose(
        T04, [[0.707, 0, -0.707, 1], [0, 1, 0, 1], [0.707, 0, 0.707, 1], [0, 0, 0, 1]], atol=5e-4
    )
    # CASE 1: the origin of frame 4; CASE 2: the tip of its x axis.
    np.testing.assert_allclose(T04 @ [0, 0, 0, 1], [1, 1, 1, 1], atol=1e-12)
    np.testing.assert_allclose(T04 @ [1, 0, 0, 1], [1 + h, 1, 1 + h, 1], atol=1e-12)


def test_homework_1_closed_form_inverse_gives_identity(rng):
    for _ in range(200):
        T = random_transform(rng)
        np.testing.assert_allclose(inverse(T) @ T, np.eye(4), atol=1e-12)
        np.testing.assert_allclose(T @ inverse(T), np.eye(4), atol=1e-12)
        np.testing.assert_allclose(inverse(T), np.linalg.inv(T), atol=1e-12)


def test_closed_form_inverse_rows_are_minus_t_dot_axes():
    T = compose(trans([0.5, -1.0, 2.0]), rotz(0.4), rotx(-1.1))
    Ti = inverse(T)
    t = T[:3, 3]
    for i in range(3):
        assert Ti[i, 3] == pytest.approx(-t @ T[:3, i])


def test_homework_3_transform_from_a_to_b_and_point_p():
    T_WA = np.array([[1, 0, 0, -3], [0, 1, 0, 4], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    T_WB = np.array([[1, 0, 0, 3], [0, 1, 0, 4], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    T_AB = inverse(T_WA) @ T_WB
    np.testing.assert_allclose(T_AB, [[1, 0, 0, 6], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    r_A = T_AB @ np.array([-1, 1.5, 0, 1])
    np.testing.assert_allclose(r_A, [5, 1.5, 0, 1])
    np.testing.assert_allclose(transform_point(T_AB, [-1, 1.5, 0]), [5, 1.5, 0])


def test_homework_7_completion_from_orthonormality():
    nan = np.nan
    T = np.array([[nan, 0, -1, 0], [nan, 0, 0, 1], [nan, -1, 0, 2], [nan, 0, 0, 1]])
    full = complete_transform(T)
    # x = y × z = (0, 0, -1) × (-1, 0, 0) = (0, 1, 0); the bottom row is 0 0 0 1.
    np.testing.assert_allclose(full[:, 0], [0, 1, 0, 0])
    assert is_transform(full)


def test_completion_of_a_missing_row_and_single_entries(rng):
    for _ in range(50):
        T = random_transform(rng)
        row_missing = T.copy()
        row_missing[1, :3] = np.nan
        np.testing.assert_allclose(complete_transform(row_missing), T, atol=1e-9)
        one_missing = T.copy()
        one_missing[0, 0] = np.nan
        one_missing[2, 1] = np.nan
        np.testing.assert_allclose(complete_transform(one_missing), T, atol=1e-9)


def test_completion_refuses_what_orthonormality_cannot_recover():
    T = compose(trans([1, 2, 3]), rotz(0.3))
    no_translation = T.copy()
    no_translation[0, 3] = np.nan
    with pytest.raises(TransformError, match="translation"):
        complete_transform(no_translation)
    ambiguous = T.copy()
    ambiguous[:3, :2] = np.nan
    with pytest.raises(TransformError, match="not determined"):
        complete_transform(ambiguous)
    inconsistent = np.eye(4)
    inconsistent[0, 0] = np.nan
    inconsistent[0, 1] = 0.9  # row 0 of a rotation cannot hold 0.9 next to column 1's 1.0
    with pytest.raises(TransformError):
        complete_transform(inconsistent)


def test_se3_round_trip(rng):
    T = random_transform(rng)
    M = to_se3(T)
    assert isinstance(M, pin.SE3)
    np.testing.assert_allclose(from_se3(M), T, atol=1e-15)
    np.testing.assert_allclose(from_se3(M.inverse()), inverse(T), atol=1e-12)
    np.testing.assert_allclose(as_transform(M), T, atol=1e-15)


@given(angles, angles, angles, coords, coords, coords)
def test_composition_matches_pinocchio_se3(a, b, c, x, y, z):
    T = compose(trans([x, y, z]), rotz(a), roty(b), rotx(c))
    M = pin.SE3(np.eye(3), np.array([x, y, z])) * pin.SE3(
        rotation_matrix("z", a) @ rotation_matrix("y", b) @ rotation_matrix("x", c), np.zeros(3)
    )
    np.testing.assert_allclose(T, M.homogeneous, atol=1e-9)
    np.testing.assert_allclose(inverse(T) @ T, np.eye(4), atol=1e-9)


@st.composite
def rigid_transforms(draw) -> np.ndarray:
    """A transform built from kinframe's constructors: a translation, a rotation about a drawn
    axis, then the three elementary rotations."""
    axis = draw(st.tuples(coords, coords, coords).filter(lambda v: np.linalg.norm(v) > 1e-3))
    offset = [draw(coords), draw(coords), draw(coords)]
    a, b, c, d = (draw(angles) for _ in range(4))
    return compose(trans(offset), rot(axis, a), rotx(b), roty(c), rotz(d))


def _close(A: np.ndarray, B: np.ndarray) -> bool:
    return np.allclose(A, B, rtol=0, atol=1e-9)


IDENTITY = np.eye(4)
# The group axioms of SE(3) for compose (the product) and inverse, on transforms A, B, C.
GROUP_AXIOMS = {
    "closure": lambda A, B, C: is_transform(compose(A, B)) and is_transform(inverse(A)),
    "associativity": lambda A, B, C: _close(compose(compose(A, B), C), compose(A, compose(B, C))),
    "identity": lambda A, B, C: (
        _close(compose(A, IDENTITY), A)
        and _close(compose(IDENTITY, A), A)
        and _close(trans([0, 0, 0]), IDENTITY)
        and _close(rot(np.asarray(C[:3, 0]), 0.0), IDENTITY)
    ),
    "inverse": lambda A, B, C: (
        _close(compose(A, inverse(A)), IDENTITY)
        and _close(compose(inverse(A), A), IDENTITY)
        and _close(inverse(compose(A, B)), compose(inverse(B), inverse(A)))
    ),
}


@pytest.mark.parametrize("axiom", list(GROUP_AXIOMS))
@given(A=rigid_transforms(), B=rigid_transforms(), C=rigid_transforms())
def test_transforms_satisfy_the_group_axioms(axiom, A, B, C):
    assert GROUP_AXIOMS[axiom](A, B, C)


def test_bad_inputs_are_named():
    with pytest.raises(TransformError, match="4×4"):
        as_transform(np.eye(3))
    with pytest.raises(TransformError, match="orthonormal"):
        as_transform(np.diag([2.0, 1, 1, 1]))
    with pytest.raises(TransformError, match="unknown axis"):
        rot("w", 1.0)
    with pytest.raises(TransformError, match="zero"):
        rot([0, 0, 0], 1.0)
    with pytest.raises(TransformError, match="3 coordinates"):
        transform_point(np.eye(4), [1, 2])
    with pytest.raises(TransformError):
        trans([1, np.nan, 0])
