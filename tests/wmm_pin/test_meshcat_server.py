"""The Meshcat server's lifecycle: settable port, clean stop, Ctrl-C of ``wmm view --view``."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from wmm_pin import InvalidParameter
from wmm_pin.errors import ViewerError
from wmm_pin.viz.meshcat_server import MeshcatServer

pytestmark = pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs Linux /proc")


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def listening(port: int) -> bool:
    with socket.socket() as sock:
        return sock.connect_ex(("127.0.0.1", port)) == 0


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split()[2]
    except FileNotFoundError:
        return False
    return state != "Z"


def server_pids(parent: int) -> list[int]:
    """Meshcat servers started by ``parent`` (their command line names it)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"wmm_pin.viz.meshcat_server" in cmdline and str(parent).encode() in cmdline:
            found.append(int(entry.name))
    return found


def test_server_listens_on_the_given_port_and_stops():
    port = free_port()
    with MeshcatServer(port=port) as server:
        assert server.web_url == f"http://127.0.0.1:{port}/static/"
        page = urllib.request.urlopen(server.web_url, timeout=10).read()
        assert b"MeshCat" in page
        assert server.browsers() == 0
        pid = server.pid
    assert not alive(pid) and not listening(port)


def test_a_taken_port_and_a_bad_port_are_clear_errors():
    port = free_port()
    with MeshcatServer(port=port):
        with pytest.raises(ViewerError, match=f"web port {port} on 127.0.0.1: Address already in"):
            MeshcatServer(port=port)
    for bad in (0, 70000, "7000", True):
        with pytest.raises(InvalidParameter, match="^port"):
            MeshcatServer(port=bad)


def listeners(port: int) -> list[str]:
    """Local addresses (hex, as in /proc/net/tcp*) of the sockets listening on ``port``."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not Path(table).is_file():
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, _, hex_port = local.partition(":")
            if state == "0A" and int(hex_port, 16) == port:
                found.append(address)
    return found


def test_both_ports_listen_on_the_loopback_interface_only():
    """meshcat's bridge listened on 0.0.0.0 and [::] although it printed 127.0.0.1."""
    with MeshcatServer() as server:
        web = int(server.web_url.split(":")[2].split("/")[0])
        zmq_port = int(server.zmq_url.rsplit(":", 1)[1])
        assert listeners(web) == ["0100007F"] and listeners(zmq_port) == ["0100007F"]


def test_web_port_6000_is_free_for_the_web_server():
    """The ZeroMQ port was the first free one from 6000: --port 6000 said 'Address in use'."""
    if listening(6000):
        pytest.skip("port 6000 is taken on this machine")
    with MeshcatServer(port=6000) as server:
        assert server.web_url == "http://127.0.0.1:6000/static/"
        assert not server.zmq_url.endswith(":6000") and server.browsers() == 0


def test_a_bad_host_is_a_named_error():
    for bad in ("", "a b", None, 7):
        with pytest.raises(InvalidParameter, match="^host"):
            MeshcatServer(host=bad)  # type: ignore[arg-type]


def test_live_view_sends_the_scene_and_replays(paper_robot, scenario2_log):
    from wmm_pin.viz.meshcat_view import MeshcatView

    with MeshcatServer() as server:
        view = MeshcatView(paper_robot, scenario2_log, server=server)
        view.upload_animation(play=False)
        assert view.replay(speed=float("inf"), fps=10) > 100
        assert server.running


def start_view(command: list[str], port: int) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "wmm_pin.cli", *command, "--view", "--port", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if line.startswith("Meshcat: "):
            return proc, line.split()[1]
        if not line and proc.poll() is not None:
            break
    proc.kill()
    pytest.fail(f"no URL printed: {proc.stderr.read()}")


@pytest.fixture(scope="module")
def log_file(tmp_path_factory, scenario2_log):
    return scenario2_log.save_npz(tmp_path_factory.mktemp("log") / "s2.npz")


@pytest.mark.parametrize("command", ["view", "scenario"])
def test_ctrl_c_of_a_view_leaves_no_process(log_file, command):
    port = free_port()
    proc, url = start_view(
        ["view", str(log_file)] if command == "view" else ["scenario", "2"], port
    )
    try:
        assert url == f"http://127.0.0.1:{port}/static/"
        assert b"MeshCat" in urllib.request.urlopen(url, timeout=10).read()
        (server,) = server_pids(proc.pid)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "Meshcat server stopped" in out and "Traceback" not in err
    assert not alive(server) and not server_pids(proc.pid) and not listening(port)


def test_a_killed_owner_does_not_leave_its_server_behind(log_file):
    port = free_port()
    proc, _ = start_view(["view", str(log_file)], port)
    (server,) = server_pids(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)  # no cleanup at all: the server's watchdog stops it
    proc.wait(timeout=10)
    deadline = time.monotonic() + 10
    while alive(server) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not alive(server) and not listening(port)


def test_a_request_addressed_to_another_name_is_refused():
    """DNS rebinding: a page of evil.example whose name its DNS turns to 127.0.0.1 reaches the
    loopback port, and tornado's origin check passes it (its Origin and Host both name
    evil.example). The server now answers loopback names only (found by red team 3)."""
    import http.client

    with MeshcatServer() as server:
        port = int(server.web_url.rsplit(":", 1)[1].split("/")[0])

        def status(host: str, upgrade: bool = False) -> int:
            connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
            headers = {"Host": host}
            if upgrade:
                headers["Upgrade"], headers["Connection"] = "websocket", "Upgrade"
                headers["Sec-WebSocket-Key"] = "dGhlIHNhbXBsZSBub25jZQ=="
                headers["Sec-WebSocket-Version"], headers["Origin"] = "13", f"http://{host}"
            connection.request("GET", "/" if upgrade else "/static/", headers=headers)
            code = connection.getresponse().status
            connection.close()
            return code

        assert status(f"127.0.0.1:{port}") == 200 and status(f"localhost:{port}") == 200
        assert status(f"127.0.0.1:{port}", upgrade=True) == 101
        assert status(f"evil.example:{port}") == 403
        assert status(f"evil.example:{port}", upgrade=True) == 403
        assert status(f"[::1]:{port}") == 200 and status(f"127.0.0.2:{port}") == 200


@pytest.mark.parametrize(
    ("name", "loopback"),
    [("127.0.0.1", True), ("127.0.0.2", True), ("LOCALHOST", True), ("::1", True),
     ("[::1]", True), ("0.0.0.0", False), ("10.0.0.5", False), ("evil.example", False),
     ("localhost.", False)],
)  # fmt: skip
def test_loopback_names(name, loopback):
    """127.0.0.2 is loopback too (it was served unguarded, with the warning of an exposed
    server), and names are compared whatever their case (found by the review)."""
    from wmm_pin.viz.meshcat_server import is_loopback

    assert is_loopback(name) is loopback


def test_an_ipv6_server_gives_an_address_a_browser_opens():
    """meshcat's own URL for --host ::1 was http://::1:7000/static/ (found by the review)."""
    import socket

    try:
        with socket.socket(socket.AF_INET6) as probe:
            probe.bind(("::1", 0))
    except OSError:
        pytest.skip("no IPv6 loopback here")
    with MeshcatServer(host="::1") as server:
        assert server.web_url.startswith("http://[::1]:") and server.web_url.endswith("/static/")
