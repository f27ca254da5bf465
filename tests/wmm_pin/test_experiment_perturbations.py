"""Perturbations reach the run from experiment files and ``wmm scenario`` flags."""

from __future__ import annotations

import pytest

from wmm_pin import InvalidParameter
from wmm_pin.cli import main
from wmm_pin.experiments import experiment_from_dict, run_experiment


def test_sim_table_reaches_the_simulator():
    exp = experiment_from_dict(
        {
            "scenario": {"name": "2"},
            "sim": {
                "dt": 0.002, "duration": 2.0, "control_period": 0.01, "slip": 0.05,
                "disturbance": [0.02, 0.05], "disturbance_kind": "sine", "sensing_delay": 0.004,
                "odometry_ticks": 2048, "encoder_noise": 0.001, "seed": 3,
            },
        }
    )  # fmt: skip
    result = run_experiment(exp)
    options = result.log.meta["options"]
    assert options["slip"] == 0.05 and options["disturbance_kind"] == "sine"
    assert options["control_period"] == 0.01 and result.log.meta["seed"] == 3
    assert options["encoder"] == 2048 and options["encoder_noise"] == 0.001
    assert result.metrics["steps"] == 1000


@pytest.mark.parametrize(
    ("sim", "field"),
    [
        ({"slip": 1.2}, "sim.slip"),
        ({"slip": "a lot"}, "sim.slip"),
        ({"disturbance_kind": "pink"}, "sim.disturbance_kind"),
        ({"control_period": 0.0035, "dt": 0.001}, "sim.control_period"),
        ({"encoder_noise": 0.01}, "sim.encoder_noise"),
        ({"odometry_ticks": -5}, "sim.odometry_ticks"),
        ({"dt": 0.0}, "sim.dt"),
        ({"saturate_wheels": 1}, "sim.saturate_wheels"),
        ({"sensing_dealy": 0.1}, "sim.sensing_dealy"),
    ],
)
def test_bad_sim_keys_are_named(sim, field):
    with pytest.raises(InvalidParameter, match=f"^{field}"):
        experiment_from_dict({"sim": sim})


def test_scenario_flags(capsys):
    code = main(["scenario", "2", "--dt", "0.002", "--duration", "1", "--slip", "0.1",
                 "--control-period", "0.004", "--json", "-"])  # fmt: skip
    assert code == 0
    capsys.readouterr()
    assert main(["scenario", "2", "--slip-spread", "1.5"]) == 2
    assert "--slip-spread: must be >= 0 and < 1, got 1.5" in capsys.readouterr().err
    assert main(["scenario", "2", "--slip", "0.6", "--slip-spread", "0.5"]) == 2
    assert "--slip: slip + slip_spread must stay below 1" in capsys.readouterr().err
