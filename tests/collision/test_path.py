"""Joint paths: a sweep-bounded step catches what a fixed sample count misses."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from kinframe.collision import CollisionChecker, Scene
from kinframe.collision.path import DEFAULT_RESOLUTION, sweep_bound
from kinframe.collision.scene import Obstacle
from kinframe.exceptions import ConfigurationError


def obstacle(name, shape, xyz, **params):
    placement = np.eye(4)
    placement[:3, 3] = xyz
    return Obstacle(name, shape, params, placement)


def fixed_count_free(checker, q_a, q_b, n):
    return not any(
        checker.in_collision(pin.interpolate(checker.model, q_a, q_b, s))
        for s in np.linspace(0.0, 1.0, n)
    )


def test_a_thin_wall_between_free_ends_is_found(slider):
    wall = obstacle("wall", "box", (0.0, 0.0, 0.5), size=(0.01, 1.0, 1.0))
    checker = CollisionChecker(slider, Scene((wall,)))
    q_a, q_b = np.array([-1.5, math.pi / 2]), np.array([1.5, math.pi / 2])
    assert not checker.in_collision(q_a) and not checker.in_collision(q_b)
    assert fixed_count_free(checker, q_a, q_b, 10)  # ten samples step right over it
    verdict = checker.check_path(q_a, q_b)
    assert not verdict.free
    assert verdict.contact.b == "wall" and verdict.contact.a in ("ball", "paddle")
    # the ball (radius 0.05) meets the wall's face at x = -0.055: 48.2 % of the way
    assert verdict.s == pytest.approx((1.5 - 0.055) / 3.0, abs=DEFAULT_RESOLUTION / 3.0)
    assert checker.in_collision(verdict.q)
    assert "collides at 48 % of the path" in verdict.describe()


def test_a_swinging_paddle_through_a_small_sphere_is_found(slider):
    pin_obstacle = obstacle("peg", "sphere", (0.45, 0.0, 0.5), radius=0.01)
    checker = CollisionChecker(slider, Scene((pin_obstacle,)))
    q_a, q_b = np.array([0.0, -1.0]), np.array([0.0, 1.0])
    assert fixed_count_free(checker, q_a, q_b, 4)
    verdict = checker.check_path(q_a, q_b)
    assert not verdict.free and verdict.contact.a == "paddle"
    assert 0.4 < verdict.s < 0.5


def test_a_free_path_keeps_the_stated_clearance(slider):
    ball_at = obstacle("ball_obstacle", "sphere", (0.0, 0.0, 0.5), radius=0.1)
    checker = CollisionChecker(slider, Scene((ball_at,)), padding=0.01)
    # The paddle swings towards the obstacle: find the last swing the check passes (its path
    # ends close to the padding), then sample it densely.
    q_a = np.array([-0.5, math.pi / 2])
    free, hit = math.pi / 2, 0.0
    for _ in range(30):
        mid = 0.5 * (free + hit)
        free, hit = (
            (mid, hit) if checker.check_path(q_a, np.array([-0.5, mid])).free else (free, mid)
        )
    q_b = np.array([-0.5, free])
    verdict = checker.check_path(q_a, q_b)
    assert verdict.free and verdict.s is None and verdict.q is None
    assert verdict.resolution == 0.01 and verdict.clearance == pytest.approx(0.0)
    dense = [pin.interpolate(checker.model, q_a, q_b, s) for s in np.linspace(0, 1, 4001)]
    closest = min(checker.min_distance_many(dense))
    assert verdict.clearance <= closest < checker.padding + 0.005  # tight, and kept
    # a coarser resolution takes fewer samples
    assert checker.check_path(q_a, q_b, resolution=0.05).samples < verdict.samples


def test_the_sweep_bound_covers_every_point_of_the_geometry(slider):
    checker = CollisionChecker(slider)
    C = sweep_bound(checker)
    names = [checker.model.frames[o.parentFrame].name for o in checker.geometry.geometryObjects]
    ball, paddle = names.index("ball"), names.index("paddle")
    # the slider moves every point one metre per metre; the paddle's far corner is
    # |(0.5, 0.01, 0.05)| from the turning axis's origin
    assert C[ball].tolist() == [1.0, 0.0]  # the ball does not turn with "turn"
    assert C[paddle, 0] == 1.0
    assert C[paddle, 1] >= math.hypot(0.5, 0.01, 0.05)


def test_waypoints_report_the_segment_of_the_first_collision(slider):
    wall = obstacle("wall", "box", (0.0, 0.0, 0.5), size=(0.01, 1.0, 1.0))
    checker = CollisionChecker(slider, Scene((wall,)))
    Q = np.array([[-1.5, math.pi], [-1.0, math.pi], [1.0, math.pi]])
    verdict = checker.check_waypoints(Q)
    assert not verdict.free and 1.0 < verdict.s < 2.0
    assert verdict.segments == 2 and "on segment 2 of 2, 47 % along it" in verdict.describe()
    assert checker.check_waypoints(Q[:2]).free
    with pytest.raises(ConfigurationError, match="resolution"):
        checker.check_path(Q[0], Q[1], resolution=0.0)
