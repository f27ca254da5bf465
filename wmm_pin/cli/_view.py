"""Viewing options shared by the run commands: ``--view``, ``--html``, ``--camera`` and more.

A run command adds them with :func:`add_view_arguments` and, after its run, calls
:func:`show` with its robots and logs::

    add_view_arguments(parser)          # in register()
    _view.show(args, [robot], [log])    # in run(), after simulate()
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from wmm_pin.errors import InvalidParameter

if TYPE_CHECKING:
    from wmm_pin.log import Log
    from wmm_pin.robot import WMM
    from wmm_pin.viz.camera import Camera


def add_view_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the viewing options to ``parser``.

    ``--view``, ``--port``, ``--host``, ``--package-dir``, ``--replay-speed``, ``--html``,
    ``--fps`` and ``--camera``.
    """
    group = parser.add_argument_group("viewing")
    group.add_argument(
        "--view",
        action="store_true",
        help="watch the run in Meshcat: starts a server, prints its URL, replays the run when "
        "a browser opens it; Ctrl-C stops the server",
    )
    group.add_argument(
        "--port", type=int, default=None, help="Meshcat web port (default: first free from 7000)"
    )
    group.add_argument(
        "--host",
        default="127.0.0.1",
        help="interface the Meshcat server listens on (default 127.0.0.1: this machine only). "
        "WARNING: another address, such as 0.0.0.0, shows the scene to anyone on the network",
    )
    group.add_argument(
        "--package-dir",
        metavar="DIR",
        action="append",
        default=[],
        help="a package root meshes and textures may be read from, besides the URDF's folder "
        "(repeatable; package://pkg/... is DIR/pkg/...)",
    )
    group.add_argument(
        "--replay-speed",
        type=float,
        default=1.0,
        help="replay speed of --view, times real time",
    )
    group.add_argument(
        "--html",
        metavar="FILE",
        default=None,
        help="write the run as one self-contained HTML animation (opens offline)",
    )
    group.add_argument(
        "--fps", type=float, default=30.0, help="frame rate of the animation and of --view"
    )
    group.add_argument(
        "--camera",
        nargs="+",
        metavar="MODE",
        default=None,
        help="framing of --html and --view: follow (default: keeps the robots centred as they "
        "move), overview (the whole run at once) or fixed X Y Z TX TY TZ (camera position and "
        "target [m])",
    )


def check_view_arguments(args: argparse.Namespace) -> None:
    """Refuse bad viewing options before anything runs (``--fps``, ``--port``, ``--camera``...)."""
    from wmm_pin.viz.animation import check_fps
    from wmm_pin.viz.camera import Camera
    from wmm_pin.viz.meshcat_server import check_host, check_port

    Camera.parse(args.camera)
    if not (math.isfinite(args.replay_speed) and args.replay_speed > 0):
        raise InvalidParameter("replay_speed", f"must be positive, got {args.replay_speed}")
    check_port(args.port)
    try:
        check_host(args.host)
    except InvalidParameter as exc:
        raise exc.renamed("--host") from None
    check_fps(args.fps)
    for folder in args.package_dir:
        if not folder.strip():  # Path("") is the working folder: never a root by accident
            raise InvalidParameter("--package-dir", "is an empty path")
        if not os.path.isdir(folder):  # False, not OSError, for a name too long
            raise InvalidParameter("--package-dir", f"{folder} is not a folder")


def show(
    args: argparse.Namespace,
    robots: Sequence[WMM],
    logs: Sequence[Log],
    *,
    setup: Callable[[object], None] | None = None,
    file: TextIO | None = None,
    save_log: Callable[[Path], Path] | None = None,
) -> None:
    """Export and/or view the run(s) as the options ask; nothing without ``--view``/``--html``.

    Args:
        args: Parsed arguments with the options of :func:`add_view_arguments`.
        robots: The robots (one per log).
        logs: Their logs.
        setup: Called with each :class:`~wmm_pin.viz.meshcat_view.MeshcatView` before it is
            exported or served, to add objects (a payload box, grasp frames).
        file: Where the messages go (standard output by default).
        save_log: Writes the full-rate log to the path given; with ``--html`` it is called with
            the page's path ending in ``.npz`` (the page holds only the animation's keyframes).
    """
    file = file or sys.stdout
    if not args.view and not args.html:
        return
    from wmm_pin.viz.camera import Camera
    from wmm_pin.viz.meshcat_view import MeshcatView

    check_view_arguments(args)
    camera = Camera.parse(args.camera)
    if args.html:
        start = time.perf_counter()
        view = MeshcatView(list(robots), list(logs), camera=camera, package_dirs=args.package_dir)
        if setup is not None:
            setup(view)
        path = view.export_html(args.html, args.fps)
        elapsed = time.perf_counter() - start
        size = path.stat().st_size
        print(f"wrote {path} ({size / 1e6:.2f} MB in {elapsed:.2f} s)", file=file, flush=True)
        if save_log is not None:
            beside = save_log(path.with_suffix(".npz"))
            print(f"wrote {beside} (the full-rate log beside the page)", file=file, flush=True)
    if args.view:
        _serve(args, robots, logs, camera, setup, file)


def _serve(
    args: argparse.Namespace,
    robots: Sequence[WMM],
    logs: Sequence[Log],
    camera: Camera,
    setup: Callable[[object], None] | None,
    file: TextIO,
) -> None:
    """Serve the run(s) on a local Meshcat server and replay on each browser until Ctrl-C."""
    from wmm_pin.viz.meshcat_server import MeshcatServer
    from wmm_pin.viz.meshcat_view import MeshcatView

    # Ctrl-C and SIGTERM both stop the server, even where SIGINT was ignored (a background job).
    previous = signal.signal(signal.SIGTERM, _interrupt), signal.getsignal(signal.SIGINT)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with MeshcatServer(port=args.port, host=args.host) as server:
            print(f"Meshcat: {server.web_url}", file=file, flush=True)
            print(
                "open it in a browser to replay the run; Ctrl-C stops the server",
                file=file,
                flush=True,
            )
            view = MeshcatView(
                list(robots),
                list(logs),
                server=server,
                camera=camera,
                package_dirs=args.package_dir,
            )
            if setup is not None:
                setup(view)
            view.upload_animation(args.fps, play=False)
            while True:
                server.wait_for_browser()
                view.replay(speed=args.replay_speed, fps=args.fps)
                print(
                    "replayed; meshcat's Animations panel plays it again; Ctrl-C stops",
                    file=file,
                    flush=True,
                )
                while server.running:
                    time.sleep(0.2)
    except KeyboardInterrupt:
        print("Meshcat server stopped", file=file, flush=True)
        raise
    finally:
        signal.signal(signal.SIGTERM, previous[0])
        signal.signal(signal.SIGINT, previous[1])


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt
