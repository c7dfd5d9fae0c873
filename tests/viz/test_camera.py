"""Camera framing: the robot's outline at q and a view that shows all of it, large."""

import numpy as np
import pytest

from kinframe import KinframeError
from kinframe.viz.camera import CameraPose, View, fit_camera, robot_points

W, H = 800, 600


def projected_span(pose: CameraPose, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    px = pose.project(points, W, H)
    return px.min(axis=0), px.max(axis=0)


def test_project_puts_the_target_at_the_image_centre():
    pose = CameraPose(np.array([0.3, -0.2, 0.5]), np.array([2.0, -3.0, 2.5]))
    np.testing.assert_allclose(pose.project(pose.target, W, H), [[W / 2, H / 2]], atol=1e-9)


def test_project_marks_points_behind_the_camera():
    pose = CameraPose(np.zeros(3), np.array([0.0, -2.0, 0.0]))
    assert np.isnan(pose.project(np.array([0.0, -3.0, 0.0]), W, H)).all()


@pytest.mark.parametrize("fov", [45.0, 75.0])
def test_project_follows_the_vertical_field_of_view(fov):
    # A point at depth 2 and height 2·tan(fov/2) lands on the top edge of the image, and one
    # at 2·tan(fov/2)·aspect to the right on the right edge.
    pose = CameraPose(np.zeros(3), np.array([0.0, -2.0, 0.0]), fov_deg=fov)
    t = 2.0 * np.tan(np.radians(fov / 2))
    np.testing.assert_allclose(pose.project([0.0, 0.0, t], W, H), [[W / 2, 0.0]], atol=1e-9)
    np.testing.assert_allclose(pose.project([t * W / H, 0.0, 0.0], W, H), [[W, H / 2]], atol=1e-9)


def test_robot_points_cover_frames_and_geometry(planar_2r):
    q = np.array([0.0, 0.0])
    P = robot_points(planar_2r, q)
    frames_only = robot_points(planar_2r, q, visuals=False)
    # Frame origins: base at 0, elbow at x = 1, tool at x = 2 (l1 = l2 = 1 m).
    assert frames_only[:, 0].max() == pytest.approx(2.0)
    # The geometry adds the base puck below the plane and the tool sphere beyond x = 2.
    assert P[:, 0].max() > 2.0
    assert P[:, 2].min() < -0.05
    assert len(P) > len(frames_only)


@pytest.mark.parametrize("q", [[0.5, 0.8], [-2.0, 1.0], [0.0, 0.0]])
def test_planar_2r_fills_the_view_from_below_y(planar_2r, q):
    P = robot_points(planar_2r, np.array(q))
    pose = fit_camera(P)
    lo, hi = projected_span(pose, P)
    assert lo.min() >= -1e-6 and hi[0] <= W + 1e-6 and hi[1] <= H + 1e-6  # all inside
    fill = (hi - lo) / [W, H]
    assert fill.max() > 0.85  # the robot spans the image in one direction
    # The planar view looks from −y and above: world x points right on the image.
    right = pose.project(pose.target + np.array([1.0, 0.0, 0.0]), W, H)[0]
    assert right[0] > W / 2 and abs(right[1] - H / 2) < 1e-6
    assert pose.position[1] < pose.target[1] and pose.position[2] > pose.target[2]


def test_ur5_fills_the_view(ur5):
    P = robot_points(ur5, ur5.neutral())
    assert len(P) > 8 * ur5.visual_model.ngeoms - 1  # mesh boxes are in
    pose = fit_camera(P)
    lo, hi = projected_span(pose, P)
    assert lo.min() >= -1e-6 and hi[0] <= W + 1e-6 and hi[1] <= H + 1e-6
    assert ((hi - lo) / [W, H]).max() > 0.85


def test_3d_robots_are_seen_across_their_longest_horizontal_spread():
    # An arm reaching along (cos 0.5, sin 0.5) with some height: the camera looks at it from the
    # side (perpendicular to the reach), from −y, 25° above the horizontal.
    s = np.linspace(0.0, 1.0, 11)
    reach = np.column_stack([np.cos(0.5) * s, np.sin(0.5) * s, 0.3 + 0.2 * s])
    P = np.vstack([reach, [[0.0, 0.0, 0.0]]])
    pose = fit_camera(P)
    back = (pose.position - pose.target) / np.linalg.norm(pose.position - pose.target)
    assert back[2] == pytest.approx(np.sin(np.radians(25.0)))
    horizontal = back[:2] / np.linalg.norm(back[:2])
    assert abs(horizontal @ [np.cos(0.5), np.sin(0.5)]) < 0.05  # across the reach
    assert horizontal[1] < 0  # from the −y side


def test_fit_camera_rejects_bad_points():
    with pytest.raises(KinframeError, match="N×3"):
        fit_camera(np.zeros((4, 2)))
    with pytest.raises(KinframeError, match="finite"):
        fit_camera(np.array([[0.0, np.nan, 0.0]]))


def test_fit_camera_honours_a_given_direction():
    P = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    pose = fit_camera(P, View(azimuth_deg=0.0, elevation_deg=0.0))
    back = pose.position - pose.target
    np.testing.assert_allclose(back / np.linalg.norm(back), [1.0, 0.0, 0.0], atol=1e-12)


def test_fit_camera_keeps_a_margin_for_wide_images():
    P = np.array([[x, 0.0, z] for x in (-1.0, 1.0) for z in (-0.1, 0.1)])
    for aspect in (1.0, 2.0):
        pose = fit_camera(P, View(aspect=aspect, azimuth_deg=-90.0, elevation_deg=0.0))
        px = CameraPose(pose.target, pose.position, aspect=aspect).project(P, 600 * aspect, 600)
        assert px[:, 0].min() > 0 and px[:, 0].max() < 600 * aspect
        # Width-limited: the points span 1 / margin of the width.
        assert (px[:, 0].max() - px[:, 0].min()) / (600 * aspect) == pytest.approx(
            1 / 1.08, rel=0.02
        )


@pytest.mark.parametrize(
    "options, message",
    [
        ({"aspect": 0.0}, "aspect must be positive"),
        ({"margin": -1.0}, "margin must be positive"),
        ({"fov_deg": 180.0}, r"fov_deg must be in \(0, 180\)"),
        ({"elevation_deg": float("nan")}, "elevation_deg must be a finite number"),
        ({"azimuth_deg": "left"}, "azimuth_deg must be a finite number"),
    ],
)
def test_a_view_is_checked_once_when_made(options, message):
    with pytest.raises(KinframeError, match=message):
        View(**options)
