"""Obstacles are drawn in the Meshcat view (and so in its HTML export)."""

from __future__ import annotations

import pytest

from wmm_pin.experiments import experiment_from_dict
from wmm_pin.experiments.track import run_track
from wmm_pin.scene import Obstacle, Scene

pytest.importorskip("meshcat")


def test_every_obstacle_is_a_node_of_the_view():
    from wmm_pin.viz.meshcat_view import MeshcatView
    from wmm_pin.viz.obstacles import draw_obstacles

    tables = {"robot": {"arm": "compact_arm"}, "path": {"kind": "line"}, "sim": {"duration": 0.1}}
    result = run_track(experiment_from_dict(tables, "track"))
    view = MeshcatView([result.robot], [result.log])
    before = len(view.commands())
    scene = Scene(
        (
            Obstacle("box", (0.4, 0.4, 1.0), (2.0, 0.0, 0.5)),
            Obstacle("cylinder", (0.1, 1.2), (1.0, 1.0, 0.6)),
        )
    )
    draw_obstacles(view, scene)
    added = view.commands()[before:]
    for i in range(2):  # its shape and its placement
        assert sum(f"wmm/objects/obstacles/{i}".encode() in c for c in added) == 2
