"""Skeleton bars: which frame pairs get one, and where the bars go; the drawing style."""

import numpy as np
import pytest

from kinframe import KinframeError, load_robot
from kinframe.viz.drawing import DrawingStyle, skeleton_links


def names(robot, links):
    frames = robot.model.frames
    return [(frames[p].name, frames[f].name) for p, f in links]


def test_planar_2r_skeleton_runs_base_elbow_tool(planar_2r):
    # Joint 1 sits on the base origin, so the bars are joint1 → joint2 (l1) and link2 → tool.
    links = skeleton_links(planar_2r.model)
    assert names(planar_2r, links) == [("link1", "joint2"), ("link2", "tool_joint")]


def test_prismatic_joint_gets_a_bar_even_at_zero_extension():
    robot = load_robot("two_dof")
    pairs = names(robot, skeleton_links(robot.model))
    # The slider joint2 starts where the boom ends; its origin moves when q2 > 0.
    assert ("link1", "joint2") in pairs


def test_compound_frames_chain_follows_figure_3_4():
    robot = load_robot("compound_frames")
    links = skeleton_links(robot.model)
    placements = robot.frame_placements(robot.neutral())
    origin = {name: T[:3, 3] for name, T in placements.items()}
    ends = [(origin[a], origin[b]) for a, b in names(robot, links)]
    # Tx 1, then Ty 1, then Tz 1 (the rotation r34 adds no bar).
    np.testing.assert_allclose(
        np.array(ends),
        [[[0, 0, 0], [1, 0, 0]], [[1, 0, 0], [1, 1, 0]], [[1, 1, 0], [1, 1, 1]]],
        atol=1e-12,
    )


@pytest.mark.parametrize(
    "options, message",
    [
        ({"rgba": (0.2, 0.5, 1.0, 0.0)}, r"opacity must be in \(0, 1\]"),
        ({"rgba": (1.5, 0.0, 0.0)}, r"3 values in \[0, 1\]"),
        ({"rgba": (0.5, 0.5)}, r"3 values in \[0, 1\]"),
        ({"bar_radius": 0.0}, "bar_radius must be a positive number"),
        ({"inflate": float("inf")}, "inflate must be a positive number"),
    ],
)
def test_a_drawing_style_is_checked_once_when_made(options, message):
    with pytest.raises(KinframeError, match=message):
        DrawingStyle(**options)


def test_a_drawing_style_colour_without_opacity_is_opaque():
    assert DrawingStyle(rgba=(0.2, 0.4, 0.6)).rgba == (0.2, 0.4, 0.6, 1.0)
