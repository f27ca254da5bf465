"""Figures of a sweep: convergence against disturbance amplitude, time-to-1 mm distribution."""

from __future__ import annotations

from pathlib import Path

from wmm_pin.viz.figures import pyplot

#: The files :func:`write_sweep_figures` writes.
SWEEP_FIGURES = ("convergence.png", "time_to_1mm.png")


def write_sweep_figures(summary: dict, records: list[dict], folder: str | Path) -> list[Path]:
    """Write ``convergence.png`` and ``time_to_1mm.png`` into ``folder``.

    Args:
        summary: :func:`wmm_pin.sweep.summarize` of the records.
        records: The sweep's records (one per run).
        folder: Where the PNG files go (created).

    Returns:
        The files written.
    """
    plt = pyplot()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []

    rows = [r for r in summary["by_disturbance"] if r["runs"]]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    centres = [0.5 * (r["low"] + r["high"]) for r in rows]
    for label, marker in (("1mm", "o"), ("1cm", "s")):
        values = [r[f"converged_{label}_fraction"] for r in rows]
        ax.plot(
            centres, values, marker=marker, label=f"error stays below {label[:-2]} {label[-2:]}"
        )
    ax.set_xlabel("disturbance amplitude a_v (or a_w) [m/s]")
    ax.set_ylabel("fraction of runs converged")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(f"Convergence over {summary['runs']} runs")
    ax.grid(True, alpha=0.3)
    ax.legend()
    path = folder / SWEEP_FIGURES[0]
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)

    times = [
        r["metrics"]["time_to_1mm_s"]
        for r in records
        if r.get("status") == "ok" and (r.get("metrics") or {}).get("time_to_1mm_s") is not None
    ]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.hist(times, bins=30 if times else 1, color="tab:blue", alpha=0.8)
    ax.set_xlabel("time to 1 mm [s]")
    ax.set_ylabel("runs")
    ax.set_title(f"Time to 1 mm ({len(times)} of {summary['runs']} runs converged)")
    ax.grid(True, alpha=0.3)
    path = folder / SWEEP_FIGURES[1]
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)
    return written
