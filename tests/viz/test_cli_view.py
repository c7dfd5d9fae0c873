"""`kinframe view`: serve until Ctrl-C, send to a running server, fail fast and clearly."""

import signal
import socket
import subprocess
import sys
import urllib.request

import numpy as np
import pytest

from kinframe.cli import EXIT_ERROR

#: ``python -c`` program running the ``kinframe`` console script.
RUNNER = "import sys; from kinframe.cli import main; sys.exit(main())"


def run(kinframe_main, capsys, *argv):
    code = kinframe_main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def send(kinframe_main, capsys, meshcat_server):
    """``send(ROBOT, *argv)``: ``kinframe view ROBOT *argv`` on the running meshcat server,
    returning (code, out, err)."""

    def view(robot, *argv):
        return run(kinframe_main, capsys, "view", robot, "--zmq-url", meshcat_server.zmq_url, *argv)

    return view


def test_view_serves_until_ctrl_c_then_stops_its_server(free_port):
    proc = subprocess.Popen(
        [
            sys.executable,
            "-c",
            RUNNER,
            "view",
            "planar_2r",
            "--q",
            "-pi/4",
            "1.2",
            "--frame",
            "base_link",
            "tool",
            "--port",
            str(free_port),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        first = proc.stdout.readline()
        assert first.strip() == f"planar_2r: viewer at http://127.0.0.1:{free_port}/static/"
        assert "Ctrl-C" in proc.stdout.readline()
        page = urllib.request.urlopen(f"http://127.0.0.1:{free_port}/static/", timeout=5).read()
        assert b"MeshCat" in page
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0
    assert "Traceback" not in err and "stopped" in err
    with pytest.raises(OSError):  # the server went down with the command
        socket.create_connection(("127.0.0.1", free_port), timeout=1).close()


def test_view_sends_the_scene_to_a_running_server(served_scene, send, meshcat_server):
    code, out, _ = send(
        "rhino_xr", "--frames", "all", "--target", "0.3", "0.1", "0.2",
        "--ghost", "0.5", "-0.5", "0.5", "0", "0",
    )  # fmt: skip
    assert code == 0
    assert "held: gripper" in out  # five arm values: the gripper is held by default
    assert f"viewer at {meshcat_server.web_url}" in out and "scene sent" in out
    scene = served_scene(meshcat_server.zmq_url)
    assert len(scene.paths_under("/meshcat/kinframe/robot/visuals")) == 13
    assert scene.paths_under("/meshcat/kinframe/ghosts/ghosts/0")
    assert "/meshcat/kinframe/targets/target/marker" in scene.objects
    assert "/meshcat/kinframe/frames/tool/x" in scene.objects


def test_view_shows_ik_branches_and_the_velocity_ellipsoid(served_scene, send, meshcat_server):
    code, out, _ = send(
        "planar_2r", "--q", "pi/4", "pi/2", "--target", "1.2", "0.8",
        "--ik", "--ellipsoid", "velocity",
    )  # fmt: skip
    assert code == 0 and "2 IK solution(s)" in out
    scene = served_scene(meshcat_server.zmq_url)
    assert scene.paths_under("/meshcat/kinframe/ghosts/ik/0")
    assert scene.paths_under("/meshcat/kinframe/ghosts/ik/1")
    ellipsoids = [p for p in scene.objects if "velocity_ellipsoid" in p]
    assert ellipsoids, sorted(scene.objects)


def test_view_animates_a_trajectory_file(served_scene, send, meshcat_server, tmp_path):
    t = np.linspace(0, 1, 11)
    np.savez(tmp_path / "motion.npz", t=t, q=np.column_stack([t, -t]))
    np.savetxt(
        tmp_path / "cloud.csv", np.random.default_rng(3).uniform(-2, 2, (50, 2)), delimiter=","
    )
    code, _, _ = send(
        "planar_2r",
        "--trajectory", str(tmp_path / "motion.npz"),
        "--points", str(tmp_path / "cloud.csv"),
    )  # fmt: skip
    assert code == 0
    scene = served_scene(meshcat_server.zmq_url)
    assert "/meshcat/kinframe/robot/visuals/link2_0" in scene.animated
    assert scene.objects["/meshcat/kinframe/points/workspace"] == "Points"


def test_dead_zmq_url_fails_within_the_timeout(free_port):
    result = subprocess.run(
        [
            sys.executable,
            "-c",
            RUNNER,
            "view",
            "planar_2r",
            "--zmq-url",
            f"tcp://127.0.0.1:{free_port}",
            "--timeout",
            "0.5",
        ],
        capture_output=True,
        text=True,
        timeout=30,  # a hang fails the test instead of freezing the suite
    )
    assert result.returncode == EXIT_ERROR
    assert "no meshcat server answered" in result.stderr and "Traceback" not in result.stderr


@pytest.mark.parametrize(
    "argv, message",
    [
        (["view", "planar_2rr"], "unknown robot 'planar_2rr'"),
        (["view", "planar_2r", "--frame", "tol"], "did you mean tool"),
        (["view", "planar_2r", "--q", "1", "2", "3"], "takes 2 joint values"),
        (["view", "planar_2r", "--ghost", "1"], "--ghost: planar_2r takes 2 joint values"),
        (["view", "planar_2r", "--zmq-url", "tcp://127.0.0.1:1", "--port", "7000"], "drop one"),
        (["view", "planar_2r", "--trajectory", "missing.npz"], "--trajectory"),
    ],
)
def test_bad_input_fails_before_any_server_starts(kinframe_main, capsys, argv, message):
    code, _, err = run(kinframe_main, capsys, *argv)
    assert code == EXIT_ERROR
    assert message in err


def test_busy_port_is_reported(kinframe_main, capsys, free_port):
    with socket.socket() as blocker:
        blocker.bind(("127.0.0.1", free_port))
        blocker.listen()
        code, _, err = run(kinframe_main, capsys, "view", "one_dof", "--port", str(free_port))
    assert code == EXIT_ERROR
    assert f"web port {free_port} is already in use" in err


def test_open_launches_the_browser_on_the_viewer_url(send, meshcat_server, monkeypatch):
    opened = []
    monkeypatch.setattr("webbrowser.open", lambda url, new=0: opened.append(url))
    code, _, _ = send("one_dof", "--open")
    assert code == 0 and opened == [meshcat_server.web_url]
