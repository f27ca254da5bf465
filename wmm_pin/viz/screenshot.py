"""Screenshots of an exported HTML animation with headless Chromium, at a chosen playback time.

``python -m wmm_pin.viz.screenshot out/s2.html docs/img/meshcat.png --time 6`` is what
``make figures`` runs; the browser test uses :func:`screenshot` too. The page opens paused at
``--time`` through the ``#t=`` address fragment that :func:`~wmm_pin.viz.meshcat_view.export_html`
pages understand; Chromium's virtual time lets the page load and render before the capture.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

from wmm_pin.errors import InvalidParameter, ViewerError

#: Executable names tried, in order, when no browser is given.
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
#: Chromium flags for a quiet, software-rendered headless run (WebGL through SwiftShader).
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--no-default-browser-check",
    "--hide-scrollbars",
    "--mute-audio",
)


def find_browser() -> str | None:
    """Path of a Chromium-like browser (``$WMM_BROWSER`` first), or ``None``."""
    explicit = os.environ.get("WMM_BROWSER")
    if explicit:
        return shutil.which(explicit) or (explicit if Path(explicit).is_file() else None)
    for name in BROWSERS:
        found = shutil.which(name)
        if found:
            return found
    return None


def _target(page: str | Path, time: float, still: bool = False) -> str:
    """The address to open: an ``http(s)://`` URL as given, a file paused at ``time``."""
    text = str(page)
    if text.startswith(("http://", "https://")):
        return text
    path = Path(page).resolve()
    if not path.is_file():
        raise InvalidParameter("html", f"no such file: {path}")
    return f"{path.as_uri()}#t={time:.6f}" + ("&still" if still else "")


def _run(
    browser: str | None, extra: list[str], target: str, timeout: float
) -> subprocess.CompletedProcess:
    browser = browser or find_browser()
    if browser is None:
        raise ViewerError(f"no Chromium found (tried {', '.join(BROWSERS)}; set WMM_BROWSER)")
    with tempfile.TemporaryDirectory(prefix="wmm-chromium-") as profile:
        args = [browser, *FLAGS, f"--user-data-dir={profile}", *extra, target]
        try:
            result = subprocess.run(args, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            raise ViewerError(f"{browser} took more than {timeout:g} s") from None
    if result.returncode != 0:
        tail = (result.stderr or "").strip().splitlines()[-3:]
        raise ViewerError(f"{browser} failed ({result.returncode}): {' | '.join(tail)}")
    return result


def screenshot(
    html: str | Path,
    png: str | Path,
    time: float = 0.0,
    *,
    size: tuple[int, int] = (800, 600),
    browser: str | None = None,
    budget_ms: int = 20000,
    timeout: float = 60.0,
    controls: bool = True,
) -> Path:
    """Open ``html`` paused at ``time`` and save what the browser draws.

    Args:
        html: An HTML file written by :func:`~wmm_pin.viz.meshcat_view.export_html`, or the
            ``http://`` address of a Meshcat server (then ``time`` is not used).
        png: The image to write.
        time: Playback time [s].
        size: Window (width, height) [px].
        browser: Chromium executable (default: :func:`find_browser`).
        budget_ms: Virtual time the page gets to load and render [ms]. Chromium waits for
            the page rather than shooting it when the budget runs out first, which a loaded
            machine makes likely with a few seconds; a long budget costs little.
        timeout: Wall-clock limit for the browser [s].
        controls: Show meshcat's controls panel (hidden for the README's pictures).

    Returns:
        The path written.

    Raises:
        InvalidParameter: ``html`` does not exist or ``time`` is negative.
        ViewerError: No browser, or the browser failed.
    """
    if not time >= 0:
        raise InvalidParameter("time", f"must be >= 0, got {time}")
    target = _target(html, time, still=not controls)
    png = Path(png).resolve()
    png.parent.mkdir(parents=True, exist_ok=True)
    extra = [
        f"--window-size={size[0]},{size[1]}",
        f"--virtual-time-budget={budget_ms}",
        f"--screenshot={png}",
    ]
    _run(browser, extra, target, timeout)
    if not png.is_file():
        raise ViewerError(f"the browser wrote no screenshot of {target}")
    return png


def page_dom(
    html: str | Path,
    time: float = 0.0,
    *,
    browser: str | None = None,
    budget_ms: int = 20000,
    timeout: float = 60.0,
) -> str:
    """The page's DOM once it has loaded and run (``--dump-dom``), to check what it built.

    Arguments as for :func:`screenshot`.
    """
    target = _target(html, time)
    return _run(
        browser, [f"--virtual-time-budget={budget_ms}", "--dump-dom"], target, timeout
    ).stdout


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m wmm_pin.viz.screenshot HTML PNG [--time T]``."""
    parser = argparse.ArgumentParser(prog="python -m wmm_pin.viz.screenshot")
    parser.add_argument("html")
    parser.add_argument("png")
    parser.add_argument("--time", type=float, default=0.0, help="playback time [s]")
    parser.add_argument("--width", type=int, default=800)
    parser.add_argument("--height", type=int, default=600)
    parser.add_argument("--controls", action="store_true", help="keep meshcat's controls panel")
    args = parser.parse_args(argv)
    try:
        path = screenshot(
            args.html, args.png, args.time, size=(args.width, args.height), controls=args.controls
        )
    except (InvalidParameter, ViewerError) as exc:
        print(f"screenshot: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
