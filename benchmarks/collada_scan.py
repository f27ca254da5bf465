"""What the COLLADA reader gives on every ``.dae`` visual mesh of example-robot-data.

For each URDF of example-robot-data whose visual meshes load, each ``.dae`` once: whether
:func:`wmm_pin.viz.collada_colours.coloured_mesh` colours coal's triangles, draws the file's own
(coal misread it), or gives nothing (the copy stays in one colour). Prints the counts and the
files of the last two kinds. A measurement of coverage, not of time.

Usage: ``python benchmarks/collada_scan.py``.
"""

from __future__ import annotations

import collections
import logging
from pathlib import Path

import pinocchio as pin
from example_robot_data import getModelPath

from wmm_pin.viz.collada_colours import coloured_mesh
from wmm_pin.viz.display_mesh import mesh_arrays


def main() -> None:
    logging.disable(logging.WARNING)
    robots = Path(getModelPath("panda_description/urdf/panda.urdf")).resolve()  # .../robots
    share = robots.parent.parent  # package://example-robot-data/robots/... is found from here
    counts: collections.Counter = collections.Counter()
    seen: set[str] = set()
    for urdf in sorted(robots.rglob("*.urdf")):
        try:
            model = pin.buildModelFromUrdf(str(urdf))
            geometry = pin.buildGeomFromUrdf(model, str(urdf), pin.VISUAL, [str(share)])
        except (RuntimeError, ValueError):
            counts["URDFs that do not load here"] += 1
            continue
        for obj in geometry.geometryObjects:
            path = str(obj.meshPath)
            if not path.lower().endswith(".dae") or path in seen:
                continue
            seen.add(path)
            arrays = mesh_arrays(obj.geometry)
            if arrays is None:
                continue
            mesh = coloured_mesh(path, obj.meshScale, *arrays)
            kind = "none" if mesh is None else ("coal" if mesh.vertices is arrays[0] else "file")
            counts[kind] += 1
            if kind != "coal":
                print(f"{kind}: {Path(path).relative_to(share)}")
    print(f"{len(seen)} .dae files: {counts['coal']} coloured on coal's triangles, "
          f"{counts['file']} drawn from the file's, {counts['none']} left in one colour "
          f"({counts['URDFs that do not load here']} URDFs did not load)")  # fmt: skip


if __name__ == "__main__":
    main()
