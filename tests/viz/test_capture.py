"""Headless Chromium loads the live viewer page: the robot is drawn, where the camera says."""

import numpy as np
import pytest

from kinframe.viz import BrowserNotFoundError, Capture, Viewer, ViewerError, screenshot
from kinframe.viz.camera import robot_points

W, H = 800, 600


def read_png(path) -> np.ndarray:
    """An H×W×3 float RGB image in [0, 1]."""
    import matplotlib.image

    return matplotlib.image.imread(str(path))[..., :3]


def region_mask(viewer: Viewer, q: np.ndarray, pad: int = 8) -> np.ndarray:
    """H×W mask of the box around the projected robot outline (+ pad pixels)."""
    px = viewer.camera.project(robot_points(viewer.robot, q), W, H)
    (c0, r0), (c1, r1) = np.floor(px.min(axis=0)) - pad, np.ceil(px.max(axis=0)) + pad
    mask = np.zeros((H, W), dtype=bool)
    mask[max(int(r0), 0) : int(r1), max(int(c0), 0) : int(c1)] = True
    return mask


@pytest.mark.parametrize(
    "robot_fixture, q",
    [("planar_2r", [0.5, 0.8]), ("rhino", [0.4, -0.9, 1.2, 0.5, 0.0, 0.0])],
)
def test_robot_is_visible_in_the_browser(
    request, meshcat_server, chromium, tmp_path, robot_fixture, q
):
    robot = request.getfixturevalue(robot_fixture)
    q = np.array(q)
    with Viewer(robot, zmq_url=meshcat_server.zmq_url) as viewer:
        viewer.show(q)
        with_robot = read_png(viewer.screenshot(tmp_path / "robot.png", width=W, height=H))
        viewer.set_visible("robot", False)  # the same page and camera, without the robot
        empty = read_png(viewer.screenshot(tmp_path / "empty.png", width=W, height=H))
        region = region_mask(viewer, q)
    assert with_robot.shape == (H, W, 3)
    robot_pixels = np.abs(with_robot - empty).max(axis=2) > 0.08
    # Enough of the image is robot, and it is where the camera model puts the robot.
    assert robot_pixels.sum() > 0.02 * W * H
    assert robot_pixels[~region].sum() <= 0.01 * robot_pixels.sum()
    # The camera framed it: the robot spans most of the image in one direction.
    rows, cols = np.nonzero(robot_pixels)
    span = max((cols.max() - cols.min()) / W, (rows.max() - rows.min()) / H)
    assert span > 0.7
    # The empty scene is the light background (all but meshcat's "Open Controls" bar).
    assert np.mean(empty.min(axis=2) > 0.5) > 0.95


def test_screenshot_without_chromium_says_how_to_install_it(monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("KINFRAME_CHROMIUM", raising=False)
    with pytest.raises(BrowserNotFoundError, match="apt-get install chromium"):
        screenshot("http://127.0.0.1:1/", tmp_path / "x.png")


@pytest.mark.parametrize(
    "options, message",
    [
        ({"width": 0}, r"width must be a whole number ≥ 1 \[px\]"),
        ({"height": 600.5}, r"height must be a whole number ≥ 1 \[px\]"),
        ({"settle": -0.1}, r"settle must be ≥ 0 \[s\]"),
        ({"timeout": 0}, r"timeout must be > 0 \[s\]"),
    ],
)
def test_capture_options_are_checked_before_any_browser_starts(options, message):
    with pytest.raises(ViewerError, match=message):
        Capture(**options)
