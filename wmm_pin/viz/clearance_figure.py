"""The distance-over-time figure of a run with collision geometry (``--plots`` with a scene)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wmm_pin.viz.figures import pyplot, save_figures

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def clearance_figure(series: Mapping[str, Any], safety_distance: float, title: str) -> Figure:
    """Smallest robot-obstacle, robot-robot and object-obstacle distances over time, d_s, zero.

    Args:
        series: ``distance_t``, ``obstacle_distance``, ``robot_distance`` and
            ``object_distance`` (lists or ``None``; the last may be missing), as a log's
            ``meta["clearance"]`` holds them.
        safety_distance: d_s [m], drawn as a dashed line.
        title: The figure's title.
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    t = np.asarray(series["distance_t"], dtype=float)
    for key, label in (
        ("obstacle_distance", "robot - obstacle"),
        ("robot_distance", "robot - robot"),
        ("object_distance", "object - obstacle"),
    ):
        if series.get(key) is not None:
            ax.plot(t, np.asarray(series[key], dtype=float), label=label)
    ax.axhline(safety_distance, color="0.4", lw=0.8, ls="--", label="safety distance d_s")
    ax.axhline(0.0, color="tab:red", lw=0.8, label="contact")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("smallest distance [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def write_clearance_figure(
    series: Mapping[str, Any], safety_distance: float, folder: str | Path, label: str
) -> list[Path]:
    """Write ``clearance.png`` into ``folder``; return its path in a list."""
    return save_figures(
        folder,
        [("clearance", lambda: clearance_figure(series, safety_distance, f"{label} - clearance"))],
    )
