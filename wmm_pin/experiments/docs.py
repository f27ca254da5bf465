"""The reference of the experiment files, written from the schema (``docs/experiments.md``).

``python docs/make_experiments.py`` regenerates the page; a test checks that it is current.
"""

from __future__ import annotations

from wmm_pin.experiments.keys import REQUIRED, Key, Section
from wmm_pin.experiments.schema import SCHEMAS, SWEEP

INTRO = """\
# Experiment files

An experiment file (TOML) describes a whole run: the robot, what it does, the controller's
gains and the simulation with its perturbations. `wmm run FILE` runs any kind;
`wmm track --config FILE` and `wmm team --config FILE` take a track or a team file and let
flags override it. From Python:

```python
from wmm_pin.experiments import load_experiment, run_experiment

exp = load_experiment("examples/team_halved_wheels.toml")
exp = exp.updated({"sim.duration": 3.0, "sim.slip": [0.0, 0.05, 0.1]})
result = run_experiment(exp)  # result.robots, result.log, result.metrics (result.team)
```

Every key below is optional unless marked *required*. A bad file is refused before anything is
loaded, with an error that names the dotted key (`sim.dt: must be positive, got -1`); an
unknown section or key is named with the valid ones. Relative file names (`robot.urdf`,
`robot.arm`, `robot.base`, a waypoint file in `path.kind`) are found in the file's folder when
they are there.

## The kind of a file

A top-level `kind = "scenario" | "track" | "team"` says what the file runs. Without it the
kind comes from the sections: a file with `[team]`, `[payload]` or `[coordinator]` is a team;
one with `[path]` (and none of those, nor `[scenario]`, `[start]`, `[goal]`, `[limits]`) is a
track; anything else is a scenario.

## Per-robot values in a team file

In a team file, the keys marked *per robot* take one value for every robot or a list of one
value per robot (`slip = [0.0, 0.05, 0.1]`; for a list-valued key, a list of lists:
`disturbance = [[0.02, 0.05], [0.0, 0.0], [0.02, 0.05]]`). A list of another length than
`team.robots` is an error naming the key. `control_period` and `seed` are the team's: the
robots share one control period, and the seed seeds every robot's random signals (each draws
from its own child of it).
"""

SWEEP_TEXT = """\
## Sweep files

`wmm sweep SWEEP.toml --out DIR` runs many experiments: `[experiment]` holds the tables of one
experiment file (its `kind` too), `[grid]` lists values by dotted key (every combination is
run), `[random]` gives `[low, high]` ranges (or a list of pairs for a list-valued key) drawn
uniformly, each run with its own `sim.seed` (drawn from `sweep.seed`: a `sim.seed` in the
file is refused). A key inside another varied one (`sim` and `sim.dt`) is refused. Every run's
experiment is checked as a file would be when the sweep is read.

```toml
[sweep]
samples = 100
seed = 1
[experiment.scenario]
name = "2"
[experiment.sim]
dt = 0.002
[grid]
"gains.gamma_y" = [4.0, 6.0]
[random]
"scenario.initial_error" = [[-0.4, 0.0], [-0.8, -0.4], [-0.2, 0.2]]
"sim.disturbance" = [[0.0, 0.05], [0.0, 0.1]]
```
"""


def _default(key: Key) -> str:
    if key.default is REQUIRED:
        return "*required*"
    if key.default is None:
        return "unset"
    if isinstance(key.default, bool):
        return "true" if key.default else "false"
    if isinstance(key.default, str):
        return f'"{key.default}"'
    if isinstance(key.default, tuple):
        return "[" + ", ".join(f"{v:g}" for v in key.default) + "]"
    if isinstance(key.default, float):
        return f"{key.default:.10g}"
    return str(key.default)


def section_table(section: Section, team: bool = False) -> str:
    """One section as a Markdown table: key, accepted values, unit, default, meaning."""
    lines = [
        f"### `[{section.name}]`",
        "",
        section.doc,
        "",
        "| key | value | unit | default | meaning |",
        "| --- | --- | --- | --- | --- |",
    ]
    for key in section.keys:
        kind = key.type.describe()
        if team and key.per_robot:
            kind += ", per robot"
        doc = key.doc.replace("|", "\\|")
        lines.append(f"| `{key.name}` | {kind} | {key.unit} | {_default(key)} | {doc} |")
    return "\n".join(lines) + "\n"


def schema_markdown() -> str:
    """The whole reference page."""
    parts = [INTRO]
    for schema in SCHEMAS.values():
        parts.append(f'## `kind = "{schema.kind}"`\n\n{schema.doc}\n')
        for section in schema.sections:
            parts.append(section_table(section, team=schema.kind == "team"))
    parts.append(SWEEP_TEXT)
    parts.append(section_table(SWEEP))
    return "\n".join(parts)
