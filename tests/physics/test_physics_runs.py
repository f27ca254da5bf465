"""Closed loops on the MuJoCo plant: the issue's figures, and a physics run's log like any other.

The figures are checked on the run's own log (``metrics``, ``tracking_figures``,
``team_metrics``), which is built from the true states the plant read off MuJoCo's free bodies.
"""

from __future__ import annotations

import numpy as np
import pytest

from wmm_pin.experiments import experiment_from_dict, run_experiment
from wmm_pin.log import Log
from wmm_pin.metrics import settling_time


def run(kind, **tables):
    tables.setdefault("sim", {})["plant"] = "mujoco"
    return run_experiment(experiment_from_dict(tables, kind))


@pytest.fixture(scope="module")
def scenario2():
    return run("scenario", scenario={"name": "2"})


def test_scenario_2_base_within_1cm_by_6s_and_end_effector_within_5mm(scenario2):
    log, figures = scenario2.log, scenario2.metrics
    assert log.meta["plant"] == "mujoco"
    assert figures["time_to_1cm_s"] is not None and figures["time_to_1cm_s"] <= 6.0
    after = log.t >= 6.0
    assert log.position_error[after].max() < 0.01  # below 1 cm from 6 s on, to the end
    assert figures["final_ee_error_m"] < 5e-3
    assert figures["saturation_steps"] == 0
    # physics shows: the base slips sideways a little, the wheels pull with a real torque
    assert 1e-6 < figures["lateral_velocity_residual_max"] < 0.05
    assert 0.0 < figures["peak_wheel_torque_nm"] <= 5.0  # the URDF's effort limit
    assert log.meta["peak_wheel_torque_nm"] == figures["peak_wheel_torque_nm"]


def test_panda_circle_steady_error_below_5mm():
    result = run("track", robot={"arm": "panda"}, path={"kind": "circle", "radius": 0.5})
    figures = result.metrics
    assert figures["steady_ee_error_m"] < 5e-3
    assert figures["max_wheel_speed_ratio"] <= 1.0
    assert np.ptp(result.log.x) + np.ptp(result.log.y) > 0.5  # the base carried the arm


def test_three_pandas_carry_a_2kg_plate_along_the_s_curve():
    # a 3 m S-curve with the 90 degree turn (the README's 5 m one: examples/physics_vs_kinematic.py)
    result = run(
        "team", team={"robots": 3, "arm": "panda"}, payload={"kind": "plate"},
        path={"kind": "s-curve", "length": 3.0},
    )  # fmt: skip
    log, figures = result.log, result.metrics
    assert result.team.payload.mass == 2.0
    assert figures["object_max_pos_error_m"] < 0.01  # the 1 cm, throughout
    assert figures["object_final_pos_error_m"] < 2e-3
    obj = log.object
    # the grasps carry the plate: their whole forces hold its weight, their internal parts
    # (what the spring model predicts from the same end effectors) are logged beside them
    lift = obj.grasp_forces[:, :, 2].sum(axis=1)
    assert np.median(lift) == pytest.approx(2.0 * 9.81, rel=0.05)
    assert figures["max_internal_force_n"] > 0.0 and figures["max_spring_force_n"] > 0.0
    assert obj.spring_forces.shape == obj.forces.shape == obj.grasp_forces.shape
    np.testing.assert_allclose(obj.forces.sum(axis=1), 0.0, atol=1e-6)  # internal: zero sum
    assert figures["saturation_steps"] == [0, 0, 0]


def test_a_physics_log_is_a_log_and_one_seed_repeats_it_bit_for_bit(tmp_path):
    tables = {
        "scenario": {"name": "2"},
        "sim": {"duration": 1.0, "odometry_ticks": 2048, "encoder_noise": 1e-3,
                "pose_noise": [1e-3, 1e-3, 1e-3], "seed": 7},
    }  # fmt: skip
    first, second = run("scenario", **tables), run("scenario", **tables)
    arrays, again = first.log.arrays(), second.log.arrays()
    assert arrays.keys() == again.keys()
    for name, values in arrays.items():
        if values.dtype.kind == "f":
            np.testing.assert_array_equal(values, again[name], err_msg=name)
    back = Log.load_npz(first.log.save_npz(tmp_path / "log.npz"))
    np.testing.assert_array_equal(back.x, first.log.x)
    assert back.meta["plant"] == "mujoco" and back.meta["seed"] == 7
    assert not np.allclose(first.log.est[:, 0], first.log.x)  # the sensors' odometry and noise
    assert settling_time(back.t, back.position_error, 10.0) == 0.0


def test_fetch_with_casters_given_tracks_its_line_in_physics(tmp_path):
    """Fetch's file has no caster; ``examples/fetch_in_physics.toml`` gives four."""
    import json
    from pathlib import Path

    from wmm_pin.cli import main

    example = Path(__file__).resolve().parents[2] / "examples" / "fetch_in_physics.toml"
    out = tmp_path / "fetch.json"
    assert main(["run", str(example), "--json", str(out)]) == 0
    metrics = json.loads(out.read_text())
    assert "peak_wheel_torque_nm" in metrics  # the MuJoCo plant's figure
    assert metrics["max_ee_error_m"] < 1e-3  # under a millimetre, as the other real robots
