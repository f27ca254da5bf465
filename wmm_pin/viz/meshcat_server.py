"""A Meshcat server in a child process, with a settable port and a clean shutdown.

meshcat 0.3.2 starts its server with ``meshcat.Visualizer(zmq_url=None)``: the web port is the
first free one from 7000 up, listening on every interface although the URL says 127.0.0.1, the
ZeroMQ port the first free one from 6000 up (so a web port of 6000 clashes), neither can be
chosen, and the child process is only killed by an ``atexit`` hook, so a ``SIGTERM`` or a
crash of the parent leaves it running. :class:`MeshcatServer` runs meshcat's own
``ZMQWebSocketBridge`` in a child process it owns instead (``python -m
wmm_pin.viz.meshcat_server``): both ports listen on the loopback interface only (unless a
host is given), the ZeroMQ port is one the system picks free, the web port can be given, the
child stops when
:meth:`MeshcatServer.close` is called (a context manager calls it, Ctrl-C included) and, as a
last resort, the child stops by itself within half a second once its parent has gone.

On a loopback interface the server answers only requests addressed to a loopback name (the
``Host`` header: ``127.0.0.1``, ``localhost``, ``::1``): a web page elsewhere whose name its
DNS turns to 127.0.0.1 (DNS rebinding) reaches the port, but its requests carry its own name,
and tornado's origin check, which compares that name with the page's, lets them through.
"""

from __future__ import annotations

import argparse
import ipaddress
import logging
import os
import selectors
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence

import umsgpack
import zmq

from wmm_pin.errors import InvalidParameter, ViewerError

logger = logging.getLogger(__name__)

#: The loopback name that is no address (any address of 127.0.0.0/8 or ::1 is loopback too).
LOOPBACK = ("localhost",)


def is_loopback(name: str) -> bool:
    """Whether a host name or address is this machine's loopback (``[::1]`` and case allowed)."""
    name = name.strip("[]").lower()
    if name in LOOPBACK:
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


#: How long the server may take to start and print its URLs [s].
START_TIMEOUT = 20.0
#: How long a command may wait for the server's reply before the server is taken as lost [ms].
REPLY_TIMEOUT_MS = 10_000


def check_port(port: object) -> int | None:
    """Validate a web port: ``None`` (first free from 7000) or an integer in [1, 65535].

    Raises:
        InvalidParameter: Anything else, naming ``port``.
    """
    if port is None:
        return None
    if isinstance(port, bool) or not isinstance(port, int):
        raise InvalidParameter("port", f"expected an integer in [1, 65535], got {port!r}")
    if not 1 <= port <= 65535:
        raise InvalidParameter("port", f"expected an integer in [1, 65535], got {port}")
    return port


def check_host(host: object) -> str:
    """Validate an interface address: a non-empty string of no spaces, not starting with ``-``.

    Raises:
        InvalidParameter: Anything else, naming ``host``.
    """
    if not isinstance(host, str) or not host or host.startswith("-"):
        raise InvalidParameter("host", "expected an interface address such as 127.0.0.1")
    if not host.isprintable() or any(c.isspace() for c in host):
        raise InvalidParameter("host", "expected an interface address such as 127.0.0.1")
    return host


class MeshcatServer:
    """A Meshcat web server in a child process, stopped by :meth:`close` or on leaving a ``with``.

    Example::

        with MeshcatServer(port=7010) as server:
            print(server.web_url)
            view = MeshcatView(robot, log, server=server)
            view.replay()

    Attributes:
        web_url: The page to open in a browser.
        zmq_url: Where commands are sent.
        pid: The server process id.
    """

    def __init__(self, port: int | None = None, host: str = "127.0.0.1") -> None:
        """Start the server and wait until it listens.

        Args:
            port: Web port; ``None`` takes the first free one from 7000 up (meshcat's rule).
                The ZeroMQ port is always a free one the system picks.
            host: The one interface both ports listen on: the loopback one by default, so that
                only this machine sees the scene. Anything else (``"0.0.0.0"``) shows it to
                every machine that can reach this one.

        Raises:
            InvalidParameter: ``port`` is not an integer in [1, 65535], or ``host`` not an
                address (see :func:`check_host`).
            ViewerError: The server did not start (the port is taken, meshcat is broken...).
        """
        port = check_port(port)
        host = check_host(host)
        if not is_loopback(host):
            logger.warning("the meshcat server listens on %s: anyone who can reach it sees", host)
        self._stderr = tempfile.TemporaryFile()
        args = [sys.executable, "-u", "-m", "wmm_pin.viz.meshcat_server", f"--host={host}"]
        args += ["--parent", str(os.getpid())]
        if port is not None:
            args += ["--port", str(port)]
        # A session of its own: a Ctrl-C in the terminal reaches the parent only, which stops
        # the server itself (so it always goes through close()).
        self._proc = subprocess.Popen(
            args, stdout=subprocess.PIPE, stderr=self._stderr, start_new_session=True
        )
        self.pid = self._proc.pid
        self._socket: zmq.Socket | None = None
        try:
            lines = self._read_urls()
        except BaseException:
            self.close()
            raise
        self.zmq_url = lines["zmq_url"]
        self.web_url = lines["web_url"]
        logger.debug("meshcat server %d at %s (zmq %s)", self.pid, self.web_url, self.zmq_url)

    def _read_urls(self) -> dict[str, str]:
        found: dict[str, str] = {}
        fd = self._proc.stdout.fileno()  # type: ignore[union-attr]
        selector = selectors.DefaultSelector()
        selector.register(fd, selectors.EVENT_READ)
        deadline = time.monotonic() + START_TIMEOUT
        buffer = b""
        try:
            while len(found) < 2:
                while b"\n" not in buffer:
                    remaining = deadline - time.monotonic()
                    if remaining <= 0 or not selector.select(remaining):
                        raise ViewerError(
                            f"the meshcat server did not start in {START_TIMEOUT:g} s"
                        )
                    chunk = os.read(fd, 4096)
                    if not chunk:  # end of file: the child exited
                        self._proc.wait()
                        raise ViewerError(
                            f"the meshcat server exited at start: {self._error_text()}"
                        )
                    buffer += chunk
                line, buffer = buffer.split(b"\n", 1)
                key, _, value = line.decode("utf-8", "replace").strip().partition("=")
                if key == "error":
                    raise ViewerError(f"the meshcat server could not start: {value}")
                if key in ("zmq_url", "web_url"):
                    found[key] = value
        finally:
            selector.close()
        return found

    def _error_text(self) -> str:
        self._stderr.seek(0)
        text = self._stderr.read().decode("utf-8", "replace").strip().splitlines()
        return text[-1] if text else f"exit status {self._proc.returncode}"

    @property
    def running(self) -> bool:
        """Whether the server process is alive."""
        return self._proc.poll() is None

    def send(self, command: object) -> None:
        """Send one meshcat command (anything with ``lower()``) and wait for the reply.

        Raises:
            ViewerError: The server has stopped or does not answer.
        """
        data = command.lower()  # type: ignore[attr-defined]
        self.send_lowered(data["type"], data["path"], umsgpack.packb(data))

    def send_lowered(self, kind: str, path: str, packed: bytes) -> None:
        """Send a command already packed with msgpack."""
        socket = self._connect()
        try:
            socket.send_multipart([kind.encode(), path.encode(), packed])
            socket.recv()
        except zmq.Again:
            self._drop_socket()
            raise ViewerError(
                f"the meshcat server at {self.web_url} did not answer in "
                f"{REPLY_TIMEOUT_MS / 1000:g} s"
            ) from None

    def browsers(self) -> int:
        """Number of browser pages connected to the server."""
        socket = self._connect()
        socket.send(b"browsers")
        try:
            return int(socket.recv())
        except zmq.Again:
            self._drop_socket()
            raise ViewerError(f"the meshcat server at {self.web_url} does not answer") from None

    def wait_for_browser(self, poll: float = 0.2) -> None:
        """Block until a browser has the page open (interruptible by Ctrl-C).

        meshcat's own ``wait`` command answers out of turn, after which the server can miss the
        next command; this asks the server how many pages are open every ``poll`` seconds.
        """
        while self.browsers() == 0:
            time.sleep(poll)

    def _connect(self) -> zmq.Socket:
        if not self.running:
            raise ViewerError(f"the meshcat server has stopped: {self._error_text()}")
        if self._socket is None:
            socket: zmq.Socket = zmq.Context.instance().socket(zmq.REQ)
            socket.setsockopt(zmq.RCVTIMEO, REPLY_TIMEOUT_MS)
            socket.setsockopt(zmq.LINGER, 0)
            socket.connect(self.zmq_url)
            self._socket = socket
        return self._socket

    def _drop_socket(self) -> None:
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None

    def close(self, timeout: float = 5.0) -> None:
        """Stop the server: ``SIGTERM``, then ``SIGKILL`` after ``timeout`` [s]. Idempotent."""
        self._drop_socket()
        if self._proc.poll() is None:
            self._proc.terminate()
            try:
                self._proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
            logger.debug("meshcat server %d stopped", self.pid)
        if self._proc.stdout is not None:
            self._proc.stdout.close()
        self._stderr.close()

    def __enter__(self) -> MeshcatServer:
        """The server itself."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Stop the server."""
        self.close()

    def __del__(self) -> None:  # a forgotten server must not outlive its owner
        """Stop the server if still running."""
        proc = getattr(self, "_proc", None)
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the server (the child process of :class:`MeshcatServer`)."""
    parser = argparse.ArgumentParser(prog="python -m wmm_pin.viz.meshcat_server")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=None)
    parser.add_argument("--zmq-url", default=None)
    parser.add_argument("--parent", type=int, default=None, help="stop when this process ends")
    args = parser.parse_args(argv)

    import signal

    import tornado.ioloop
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class Bridge(ZMQWebSocketBridge):
        """meshcat's bridge, its ports on ``--host`` only, answering ``browsers`` at once.

        The ZeroMQ port is a free one the system picks.
        """

        def make_app(self) -> object:
            return _BoundApp(_guarded_app(self), self.host)

        def setup_zmq(self, url: str) -> tuple:
            socket, stream, _ = super().setup_zmq(url)
            return socket, stream, socket.getsockopt_string(zmq.LAST_ENDPOINT)

        def handle_zmq(self, frames: list) -> None:
            if frames[0] == b"browsers":
                self.zmq_socket.send(str(len(self.websocket_pool)).encode())
            else:
                super().handle_zmq(frames)

    host = f"[{args.host}]" if ":" in args.host else args.host
    if ":" in args.host:
        ZMQWebSocketBridge.context.setsockopt(zmq.IPV6, 1)
    try:
        bridge = Bridge(zmq_url=args.zmq_url or f"tcp://{host}:*", host=args.host, port=args.port)
    except zmq.ZMQError as exc:
        print(f"error=the ZeroMQ port on {args.host}: {exc}", flush=True)
        return 1
    except OSError as exc:
        print(f"error=web port {args.port} on {args.host}: {exc.strerror or exc}", flush=True)
        return 1
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    # (meshcat writes an IPv6 address bare, http://::1:7000/, which no browser opens)
    print(f"web_url=http://{host}:{bridge.fileserver_port}/static/", flush=True)
    loop = tornado.ioloop.IOLoop.current()

    def stop(*_: object) -> None:
        loop.add_callback_from_signal(loop.stop)

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    if args.parent is not None:

        def check_parent() -> None:
            if os.getppid() != args.parent:  # re-parented: the owner has gone
                loop.stop()

        tornado.ioloop.PeriodicCallback(check_parent, 500).start()
    loop.start()
    return 0


def _guarded_app(bridge: object) -> object:
    """The application of meshcat's bridge (viewer files, socket) for loopback names only.

    Only when the server listens on a loopback interface: a host given to be reached from
    elsewhere is reached by names this process cannot know.
    """
    import tornado.web
    from meshcat.servers import zmqserver

    host = str(getattr(bridge, "host", ""))
    if not is_loopback(host):
        return zmqserver.ZMQWebSocketBridge.make_app(bridge)

    def prepare(handler: tornado.web.RequestHandler) -> None:
        if not is_loopback(handler.request.host_name):
            handler.set_status(403)
            handler.set_header("Content-Type", "text/plain; charset=utf-8")
            handler.finish(  # (no part of the request echoed)
                "This Meshcat server answers loopback names only: open it as "
                "http://127.0.0.1:PORT/static/ or http://localhost:PORT/static/\n"
            )

    files = type("Files", (zmqserver.StaticFileHandlerNoCache,), {"prepare": prepare})
    socket = type("Socket", (zmqserver.WebSocketHandler,), {"prepare": prepare})
    return tornado.web.Application([
        (r"/static/(.*)", files, {"path": zmqserver.VIEWER_ROOT,
                                  "default_filename": zmqserver.VIEWER_HTML}),
        (r"/", socket, {"bridge": bridge}),
    ])  # fmt: skip


class _BoundApp:
    """A tornado application whose ``listen`` binds one address (tornado's binds them all)."""

    def __init__(self, app: object, host: str) -> None:
        self._app, self._host = app, host

    def listen(self, port: int, **kwargs: object) -> object:
        return self._app.listen(port, address=self._host, **kwargs)  # type: ignore[attr-defined]

    def __getattr__(self, name: str) -> object:
        return getattr(self._app, name)


if __name__ == "__main__":
    sys.exit(main())
