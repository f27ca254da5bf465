"""Size and drawing time of the pages the README promises, in headless Chromium (issue 16).

Writes the three pages with the commands a newcomer runs,

- ``wmm scenario 2 --html``,
- ``wmm track --arm panda --path circle --html``,
- ``wmm team --robots 3 --payload plate --path s-curve --html``,

then screenshots each with :func:`wmm_pin.viz.screenshot.screenshot` (960 x 540, the page paused
mid-run) and prints its size [MB], the wall time of the screenshot [s] (Chromium's start, the
page's loading and drawing within its 5 s of virtual time) and, as the ratio this folder's
scripts report, the page's drawing time over that of an empty meshcat page shot the same way.

Usage: ``python benchmarks/page_draw.py [--out DIR]``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

from wmm_pin.viz.meshcat_scene import SceneRecorder, write_html
from wmm_pin.viz.screenshot import screenshot

PAGES = (
    ("scenario_2", ["scenario", "2"], 6.0),
    ("panda_circle", ["track", "--arm", "panda", "--path", "circle"], 6.0),
    ("team_plate", ["team", "--robots", "3", "--payload", "plate", "--path", "s-curve"], 8.0),
)


def shot_seconds(html: Path, png: Path, t: float) -> float:
    start = time.perf_counter()
    screenshot(html, png, t, size=(960, 540), timeout=300)
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/page_draw", help="folder for the pages")
    args = parser.parse_args()
    out = Path(args.out)
    empty = write_html(out / "empty.html", SceneRecorder().records(), "empty")
    baseline = shot_seconds(empty, out / "empty.png", 0.0)
    print(f"empty page: {empty.stat().st_size / 1e6:.2f} MB, drawn in {baseline:.1f} s")
    for name, command, t in PAGES:
        html = out / f"{name}.html"
        subprocess.run(
            [sys.executable, "-m", "wmm_pin.cli", *command, "--html", str(html)],
            check=True,
            capture_output=True,
        )
        seconds = shot_seconds(html, out / f"{name}.png", t)
        print(
            f"{name}: {html.stat().st_size / 1e6:.2f} MB, drawn in {seconds:.1f} s "
            f"({seconds / baseline:.2f} x the empty page) at t = {t:g} s"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
