"""The same runs on the kinematic plant and on the MuJoCo plant, side by side.

Scenario 1; Scenario 2 at the paper's limits and with every speed and acceleration limit doubled
and quadrupled; the Panda on the mobile base tracking a 0.5 m circle; three Pandas carrying a
2 kg plate along the 5 m S-curve. Each is one experiment run twice, ``sim.plant`` set to
``"kinematic"`` and to ``"mujoco"``, and the table gives, per plant: the time the base (or end
effector) error stays below 1 cm and 1 mm, the final and steady end-effector errors, the peak
lateral slip speed of the bases, the peak wheel torque, the object's largest error and the
largest internal grasp force (with the spring model's prediction from the same end effectors).

Usage: ``python examples/physics_vs_kinematic.py [--no-viz] [--duration S] [--out DIR]``
(needs the ``physics`` extra: ``pip install 'wmm-pin[physics]'``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from wmm_pin.experiments import experiment_from_dict, run_experiment

#: Scenario 2's limits (``[limits]``, the planner's defaults) scaled by 2 and 4.
LIMITS = {"v_max": 0.5, "a_max": 0.5, "j_max": 1.0, "a_lat_max": 0.5, "w_max": 1.0}
CASES = {
    "Scenario 1": ("scenario", {"scenario": {"name": "1"}}),
    "Scenario 2": ("scenario", {"scenario": {"name": "2"}}),
    "Scenario 2, limits x2": (
        "scenario", {"scenario": {"name": "2"}, "limits": {k: 2 * v for k, v in LIMITS.items()}},
    ),
    "Scenario 2, limits x4": (
        "scenario", {"scenario": {"name": "2"}, "limits": {k: 4 * v for k, v in LIMITS.items()}},
    ),
    "Panda, 0.5 m circle": ("track", {"robot": {"arm": "panda"}, "path": {"kind": "circle"}}),
    "3 Pandas, 2 kg plate, S-curve": (
        "team", {"team": {"robots": 3, "arm": "panda"}, "payload": {"kind": "plate", "mass": 2.0}},
    ),
}  # fmt: skip
PLANTS = ("kinematic", "mujoco")


def run_case(kind: str, tables: dict, plant: str, duration: float | None):
    """One experiment on one plant."""
    tables = json.loads(json.dumps(tables))  # a copy
    tables.setdefault("sim", {})["plant"] = plant
    if duration is not None:
        tables["sim"]["duration"] = duration
    return run_experiment(experiment_from_dict(tables, kind))


def milli(value: float | None) -> float | None:
    """Metres as millimetres (``None`` stays: a short run may not reach a figure)."""
    return None if value is None else 1e3 * value


def row(name: str, plant: str, result) -> dict:
    """The table's figures of one run (``None`` where they do not apply)."""
    m = result.metrics
    kind = result.experiment.kind
    figures = {"case": name, "plant": plant, "1 cm / 1 mm [s]": None, "final EE [mm]": None}
    if kind == "scenario":
        figures["1 cm / 1 mm [s]"] = (m["time_to_1cm_s"], m["time_to_1mm_s"])
        figures["final EE [mm]"] = milli(m["final_ee_error_m"])
    if kind == "track":
        figures["1 cm / 1 mm [s]"] = (None, m["time_to_1mm_s"])
        figures["steady EE [mm]"] = milli(m["steady_ee_error_m"])
    figures["lateral slip [mm/s]"] = milli(m["lateral_velocity_residual_max"])
    figures["wheel torque [N m]"] = m.get("peak_wheel_torque_nm")
    if kind == "team":
        figures["object error [mm]"] = milli(m["object_max_pos_error_m"])
        figures["internal force [N]"] = (m["max_internal_force_n"], m["max_spring_force_n"])
    return figures


def cell(value) -> str:
    """A figure as the table prints it."""
    if value is None:
        return "-"
    if isinstance(value, tuple):
        return " / ".join(cell(v) for v in value)
    return f"{value:.3g}"


def markdown(rows: list[dict]) -> str:
    """The side-by-side table, as Markdown."""
    columns = [
        "case", "plant", "1 cm / 1 mm [s]", "final EE [mm]", "steady EE [mm]",
        "lateral slip [mm/s]", "wheel torque [N m]", "object error [mm]", "internal force [N]",
    ]  # fmt: skip
    lines = ["| " + " | ".join(columns) + " |", "|" + " --- |" * len(columns)]
    for r in rows:
        values = [r["case"], r["plant"]] + [cell(r.get(c)) for c in columns[2:]]
        lines.append("| " + " | ".join(values) + " |")
    return "\n".join(lines)


def draw(results: dict, out: Path) -> list[Path]:
    """Scenario 2's base error on each plant, and the team's internal forces."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    written = []
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for name in ("Scenario 2", "Scenario 2, limits x4"):
        for plant, style in zip(PLANTS, ("-", "--"), strict=True):
            log = results[name, plant].log
            ax.semilogy(log.t, log.position_error, style, label=f"{name}, {plant}")
    ax.axhline(0.01, color="grey", lw=0.8)
    ax.axhline(0.001, color="grey", lw=0.8)
    ax.set(xlabel="t [s]", ylabel="base position error [m]", ylim=(1e-6, 2.0))
    ax.legend(fontsize=8)
    fig.tight_layout()
    written.append(out / "scenario_2_error.png")
    fig.savefig(written[-1], dpi=110)
    team = "3 Pandas, 2 kg plate, S-curve"
    fig, ax = plt.subplots(figsize=(7, 3.6))
    physical, kinematic = results[team, "mujoco"].log, results[team, "kinematic"].log
    ax.plot(physical.t, physical.object.internal_force, label="MuJoCo: constraint forces, internal")
    ax.plot(physical.t, physical.object.spring_force, label="MuJoCo run: the springs' prediction")
    ax.plot(kinematic.t, kinematic.object.internal_force, label="kinematic plant: springs")
    ax.set(xlabel="t [s]", ylabel="largest internal grasp force [N]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    written.append(out / "team_internal_force.png")
    fig.savefig(written[-1], dpi=110)
    plt.close("all")
    return written


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-viz", action="store_true", help="do not write figures")
    parser.add_argument("--duration", type=float, help="simulated time of each run [s]")
    parser.add_argument("--out", default="out/physics_vs_kinematic", help="output folder")
    args = parser.parse_args()

    # 1. Every case on both plants (the same experiment, only sim.plant differs).
    results, rows = {}, []
    for name, (kind, tables) in CASES.items():
        for plant in PLANTS:
            result = run_case(kind, tables, plant, args.duration)
            results[name, plant] = result
            rows.append(row(name, plant, result))

    # 2. The table (also written as out/.../table.md).
    table = markdown(rows)
    print(table)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "table.md").write_text(table + "\n", encoding="utf-8")

    # 3. The figures: Scenario 2's base error, the team's internal forces.
    if not args.no_viz:
        for path in draw(results, out):
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
