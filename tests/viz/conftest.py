"""Fixtures of the viewer tests: one real meshcat server for the session, Chromium, ports."""

from __future__ import annotations

import os
import socket
from collections.abc import Iterator

import numpy as np
import pytest

pytest.importorskip("meshcat", reason="the viewer needs the viz extra: pip install 'kinframe[viz]'")

from kinframe.viz import MeshcatServer, Viewer, find_chromium


@pytest.fixture(scope="session")
def shared_meshcat_server() -> Iterator[MeshcatServer]:
    """One real meshcat server for the session, stopped (process group) at the end."""
    server = MeshcatServer()
    yield server
    server.stop()


@pytest.fixture
def meshcat_server(shared_meshcat_server: MeshcatServer) -> MeshcatServer:
    """The shared server with an empty scene, as a fresh server would have.

    A viewer clears only its own subtree: an animation, camera or grid property set by an
    earlier test (all stored outside ``/meshcat/kinframe``) would otherwise show up in a later
    test's page or scene, so each test's result would depend on the order.
    """
    clear_scene(shared_meshcat_server.zmq_url)
    return shared_meshcat_server


def clear_scene(zmq_url: str, timeout: float = 5.0) -> None:
    """Empty the whole scene tree of the meshcat server at ``zmq_url`` (``delete`` of ``/``)."""
    import zmq

    sock = zmq.Context.instance().socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
    try:
        sock.connect(zmq_url)
        # An empty path makes meshcat's server replace its tree by a new, empty one.
        sock.send_multipart([b"delete", b"", b""])
        assert sock.recv() == b"ok"
    finally:
        sock.close()


@pytest.fixture(scope="session")
def chromium() -> str:
    """The headless Chromium executable, or skip the browser tests."""
    exe = find_chromium()
    if exe is None:
        message = (
            "headless Chromium not found: install it with `apt-get install chromium` "
            "(or set KINFRAME_CHROMIUM=/path/to/chromium)"
        )
        if os.environ.get("KINFRAME_REQUIRE_BROWSER"):
            pytest.fail(message + " — KINFRAME_REQUIRE_BROWSER is set (CI must run this test)")
        pytest.skip(message)
    return exe


@pytest.fixture
def free_port() -> int:
    """A TCP port nothing listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def kinframe_main():
    """``kinframe.cli.main`` (the ``kinframe`` console script, in process)."""
    from kinframe import cli

    return cli.main


def _served_scene(zmq_url: str):
    """The scene the meshcat server at ``zmq_url`` holds now (parsed)."""
    from kinframe.viz.connection import connect
    from kinframe.viz.scene import parse_scene

    window = connect(zmq_url)
    try:
        return parse_scene(window.get_scene())
    finally:
        window.close()


def _local(scene, path: str) -> np.ndarray:
    """Transform of a node relative to /meshcat (undoing the viewer's camera shift)."""
    return np.linalg.inv(scene.world_transform("/meshcat")) @ scene.world_transform(path)


@pytest.fixture(scope="session")
def served_scene():
    """``served_scene(zmq_url)``: read back what a meshcat server shows."""
    return _served_scene


@pytest.fixture(scope="session")
def local():
    """``local(scene, path)``: a node's transform relative to /meshcat."""
    return _local


@pytest.fixture
def viewer_for(meshcat_server):
    """Make viewers on the shared server; close them (the server stays up)."""
    made = []

    def make(robot, **kwargs):
        viewer = Viewer(robot, zmq_url=meshcat_server.zmq_url, **kwargs)
        made.append(viewer)
        return viewer

    yield make
    for viewer in made:
        viewer.close()
