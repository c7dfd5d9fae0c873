"""CollisionChecker: distances against closed forms, pairs by name, padding, batches, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinframe.collision import CollisionChecker, Scene
from kinframe.collision.scene import Obstacle
from kinframe.exceptions import ConfigurationError, SceneError


def obstacle(name, shape, ignore=(), xyz=(0.0, 0.0, 0.0), **params):
    placement = np.eye(4)
    placement[:3, 3] = xyz
    return Obstacle(name, shape, params, placement, tuple(ignore))


def pair_distance(checker, q, a, b):
    (found,) = [d for d in checker.distances(q) if {d.a, d.b} == {a, b}]
    return found


def test_sphere_sphere_distance_and_witness_points(slider):
    ball_at = obstacle("ball_obstacle", "sphere", xyz=(1.0, 0.0, 0.5), radius=0.1)
    checker = CollisionChecker(slider, Scene((ball_at,)))
    for x in np.linspace(-1.0, 0.8, 7):
        q = np.array([x, math.pi])  # paddle pointing away from the obstacle
        d = pair_distance(checker, q, "ball", "ball_obstacle")
        assert d.distance == pytest.approx(1.0 - x - 0.15, abs=1e-9)
        assert np.allclose(d.point_a, [x + 0.05, 0.0, 0.5], atol=1e-9)
        assert np.allclose(d.point_b, [0.9, 0.0, 0.5], atol=1e-9)
        assert np.allclose(d.normal, [1.0, 0.0, 0.0], atol=1e-9)
        assert (d.joint_a, d.joint_b, d.kind) == (1, 0, "scene")


def test_sphere_plane_distance(slider):
    # the solid x >= 1.5: normal -x, offset -1.5
    wall = obstacle("wall", "halfspace", normal=(-1.0, 0.0, 0.0), offset=-1.5)
    checker = CollisionChecker(slider, Scene((wall,)))
    for x in (-1.0, 0.2, 1.2, 1.44):
        d = pair_distance(checker, np.array([x, math.pi]), "ball", "wall")
        assert d.distance == pytest.approx(1.5 - x - 0.05, abs=1e-9)
        assert d.point_b[0] == pytest.approx(1.5, abs=1e-9)


def test_box_plane_distance_follows_the_rotation(slider):
    # the solid y >= 0.5; only the paddle (a rotated box) is checked against it
    wall = obstacle("wall", "halfspace", ignore=("ball",), normal=(0.0, -1.0, 0.0), offset=-0.5)
    checker = CollisionChecker(slider, Scene((wall,)))
    for theta in np.linspace(-1.2, 1.2, 9):
        reach = 0.3 * math.sin(theta) + 0.2 * abs(math.sin(theta)) + 0.01 * abs(math.cos(theta))
        d = checker.min_distance(np.array([0.3, theta]))
        assert (d.a, d.b) == ("paddle", "wall")
        assert d.distance == pytest.approx(0.5 - reach, abs=1e-9)


def test_padding_turns_near_pairs_into_collisions(slider):
    ball_at = obstacle("ball_obstacle", "sphere", xyz=(1.0, 0.0, 0.5), radius=0.1)
    q = np.array([0.83, math.pi])  # 2 cm apart
    assert not CollisionChecker(slider, Scene((ball_at,))).in_collision(q)
    padded = CollisionChecker(slider, Scene((ball_at,)), padding=0.03)
    assert padded.in_collision(q)
    (contact,) = padded.collisions(q)
    assert (contact.a, contact.b, contact.kind) == ("ball", "ball_obstacle", "scene")
    assert contact.distance == pytest.approx(0.02, abs=1e-9)
    assert "ball – ball_obstacle" in str(contact)
    # the scene's own padding is the default
    assert CollisionChecker(slider, Scene((ball_at,), padding=0.03)).in_collision(q)


def test_overlap_is_reported_with_both_names_and_a_non_positive_distance(slider):
    box = obstacle("crate", "box", xyz=(0.0, 0.3, 0.5), size=(0.1, 0.1, 0.1))
    checker = CollisionChecker(slider, Scene((box,)))
    q = np.array([0.0, math.pi / 2])  # the paddle swings into the crate
    contacts = checker.collisions(q)
    assert [(c.a, c.b) for c in contacts] == [("paddle", "crate")]
    assert contacts[0].distance <= 0.0
    assert checker.check_many([q, [0.0, -math.pi / 2]]).tolist() == [True, False]
    far = checker.min_distance_many([[0.0, -math.pi / 2]])
    assert far.shape == (1,) and far[0] > 0.0


def test_self_collisions_skip_adjacent_links(slider):
    checker = CollisionChecker(slider)
    # ball and paddle are joined by one joint: no pair is left to check
    assert checker.n_pairs == 0
    assert checker.collisions(np.zeros(2)) == []
    assert checker.min_distance(np.zeros(2)) is None


def test_bad_scenes_and_inputs_are_named(slider):
    clash = obstacle("paddle", "sphere", radius=0.1)
    with pytest.raises(SceneError, match="'paddle'.*a link has this name"):
        CollisionChecker(slider, Scene((clash,)))
    unknown = obstacle("wall", "sphere", ignore=("elbow",), radius=0.1)
    with pytest.raises(SceneError, match=r"ignores \['elbow'\].*ball, paddle"):
        CollisionChecker(slider, Scene((unknown,)))
    with pytest.raises(ConfigurationError, match="padding"):
        CollisionChecker(slider, padding=-0.01)
    checker = CollisionChecker(slider)
    with pytest.raises(ConfigurationError):
        checker.in_collision(np.zeros(3))
    with pytest.raises(ConfigurationError):
        checker.collisions(np.array([math.nan, 0.0]))
