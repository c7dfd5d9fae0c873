"""The viewer serves only this machine unless told otherwise, and says what --host exposes.

The listening sockets are read from the operating system (psutil, or /proc/net/tcp and tcp6),
for the real processes that ``kinframe view`` starts.
"""

from __future__ import annotations

import ipaddress
import os
import socket
import subprocess
import sys
import urllib.request

import pytest

from kinframe.cli import EXIT_ERROR
from kinframe.viz import MeshcatServer, ServerStartError

RUNNER = "import sys; from kinframe.cli import main; sys.exit(main())"


# -- listening sockets of a process tree --------------------------------------------------------
def process_tree(pid: int) -> list[int]:
    """``pid`` and all its descendants (from /proc/PID/task/*/children)."""
    found, todo = [], [pid]
    while todo:
        current = todo.pop()
        found.append(current)
        for task in os.listdir(f"/proc/{current}/task"):
            try:
                with open(f"/proc/{current}/task/{task}/children") as f:
                    todo += [int(c) for c in f.read().split()]
            except OSError:
                continue
    return found


def _proc_address(hex_address: str) -> tuple[str, int]:
    """``0100007F:1B58`` (IPv4) or a 32-digit IPv6 address, in /proc/net/tcp's byte order."""
    host, port = hex_address.split(":")
    raw = bytes.fromhex(host)
    # The kernel prints each 32-bit word in host (little-endian) order.
    raw = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
    return str(ipaddress.ip_address(raw)), int(port, 16)


def listening_from_proc(pids: list[int]) -> set[tuple[str, int]]:
    """TCP sockets in LISTEN state owned by ``pids``: from /proc/net/tcp{,6} and the fd links."""
    inodes = set()
    for pid in pids:
        try:
            fds = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue
        for fd in fds:
            try:
                link = os.readlink(f"/proc/{pid}/fd/{fd}")
            except OSError:
                continue
            if link.startswith("socket:["):
                inodes.add(link[len("socket:[") : -1])
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            with open(table) as f:
                rows = f.read().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            fields = row.split()
            if fields[3] == "0A" and fields[9] in inodes:  # 0A: TCP_LISTEN
                found.add(_proc_address(fields[1]))
    return found


def listening(pid: int) -> set[tuple[str, int]]:
    """(address, port) of every TCP socket listening in the process tree of ``pid``."""
    pids = process_tree(pid)
    try:
        import psutil
    except ImportError:
        return listening_from_proc(pids)
    found = set()
    for p in pids:
        try:
            connections = psutil.Process(p).net_connections(kind="tcp")
        except psutil.Error:
            continue
        found |= {(c.laddr.ip, c.laddr.port) for c in connections if c.status == "LISTEN"}
    return found


def is_local(address: str) -> bool:
    return ipaddress.ip_address(address).is_loopback


def other_address() -> str | None:
    """An address of this machine that is not a loopback one (the one a route out uses)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.connect(("192.0.2.1", 9))  # TEST-NET-1: nothing is sent for a UDP connect
            address = s.getsockname()[0]
        except OSError:
            return None
    return None if is_local(address) or address == "0.0.0.0" else address


def start_view(*argv: str) -> tuple[subprocess.Popen, str]:
    """``kinframe view ARGV`` serving, with its first stdout line (the URL)."""
    proc = subprocess.Popen(
        [sys.executable, "-c", RUNNER, "view", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    first = proc.stdout.readline()
    assert "viewer at" in first, first + proc.stderr.read()
    assert "Ctrl-C" in proc.stdout.readline()  # serving: every socket is bound
    return proc, first


def stop(proc: subprocess.Popen) -> str:
    proc.terminate()
    try:
        _, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return err


# -- tests ----------------------------------------------------------------------------------------
def test_proc_tables_and_psutil_agree_on_a_server():
    pytest.importorskip("psutil")
    with MeshcatServer() as server:
        sockets = listening(server.pid)
        assert listening_from_proc(process_tree(server.pid)) == sockets
        assert (("127.0.0.1", server.port)) in sockets


def test_view_listens_on_this_machine_only_by_default(free_port):
    proc, first = start_view("planar_2r", "--port", str(free_port))
    try:
        assert first.strip() == f"planar_2r: viewer at http://127.0.0.1:{free_port}/static/"
        sockets = listening(proc.pid)
        # The web page and the ZMQ command socket, nothing else, and only on loopback.
        assert ("127.0.0.1", free_port) in sockets and len(sockets) == 2, sockets
        assert all(is_local(address) for address, _ in sockets), sockets
        page = urllib.request.urlopen(f"http://127.0.0.1:{free_port}/static/", timeout=5).read()
        assert b"MeshCat" in page
        outside = other_address()
        if outside is not None:  # from another host's point of view: nobody answers
            with pytest.raises(OSError):
                socket.create_connection((outside, free_port), timeout=2).close()
    finally:
        err = stop(proc)
    assert "warning" not in err


def test_host_0000_serves_every_interface_and_warns_what_it_exposes(free_port):
    proc, first = start_view("planar_2r", "--port", str(free_port), "--host", "0.0.0.0")
    try:
        warning = proc.stderr.readline().strip()
        assert first.strip() == f"planar_2r: viewer at http://127.0.0.1:{free_port}/static/"
        sockets = listening(proc.pid)
        assert ("0.0.0.0", free_port) in sockets, sockets
        # The ZMQ socket, which can change the scene, stays local.
        assert [s for s in sockets if s[1] != free_port and not is_local(s[0])] == []
        outside = other_address()
        if outside is not None:
            page = urllib.request.urlopen(f"http://{outside}:{free_port}/static/", timeout=5)
            assert b"MeshCat" in page.read()
    finally:
        stop(proc)
    assert warning == (
        "warning: --host 0.0.0.0: the viewer's whole scene, mesh files included, is served "
        f"without authentication to anyone who can reach any address of this machine (0.0.0.0) "
        f"on port {free_port}"
    )


def test_server_host_choices(free_port):
    with MeshcatServer(port=free_port, host="::1") as server:
        assert server.web_url == f"http://[::1]:{free_port}/static/"
        assert listening(server.pid) == {("::1", free_port), ("127.0.0.1", _zmq_port(server))}
        assert b"MeshCat" in urllib.request.urlopen(server.web_url, timeout=5).read()
    with MeshcatServer(host="::") as server:
        assert server.web_url == f"http://[::1]:{server.port}/static/"
        assert ("::", server.port) in listening(server.pid)
    with pytest.raises(ServerStartError, match="cannot serve the viewer on --host 203.0.113.77 "):
        MeshcatServer(host="203.0.113.77")  # an address this machine does not have


def _zmq_port(server: MeshcatServer) -> int:
    return int(server.zmq_url.rsplit(":", 1)[1])


def test_host_errors_are_one_line(kinframe_main, capsys):
    code = kinframe_main(["view", "one_dof", "--zmq-url", "tcp://127.0.0.1:1", "--host", "::"])
    err = capsys.readouterr().err
    assert code == EXIT_ERROR and "--host is for the server kinframe starts" in err
    code = kinframe_main(["view", "one_dof", "--host", "no-such-host.invalid"])
    err = capsys.readouterr().err
    assert code == EXIT_ERROR and err.count("\n") == 1 and "Traceback" not in err
    assert "cannot serve the viewer on --host no-such-host.invalid" in err
