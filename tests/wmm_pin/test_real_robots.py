"""The makers' own descriptions of seven robots: inspect, load, FK against yourdfpy, track.

The fixtures and their provenance are in ``tests/fixtures/robots/``; ``tests/real_robots.py``
holds what each test compares against, with its source. The acceptance of issue 12.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import yourdfpy

from tests.real_robots import MALFORMED_RE1, REAL_ROBOTS, RealRobot
from wmm_pin import WMM, State
from wmm_pin.cli import main
from wmm_pin.errors import WheelsOffAxle
from wmm_pin.kinematics import ee_pose

IDS = [r.key for r in REAL_ROBOTS]


@pytest.fixture(scope="module", params=REAL_ROBOTS, ids=IDS)
def real(request) -> tuple[RealRobot, WMM]:
    spec = request.param
    options = dict(zip(spec.flags[::2], spec.flags[1::2], strict=True))
    multiplier = float(options.get("--track-multiplier", 1.0))
    return spec, WMM.from_urdf(spec.file, spec.ee_frame, track_multiplier=multiplier)


@pytest.mark.parametrize("spec", REAL_ROBOTS, ids=IDS)
def test_inspect_answers_and_lists_the_candidates(spec, capsys):
    assert main(["inspect", str(spec.file)]) == 0
    out = capsys.readouterr().out
    assert "wheel joint candidates" in out and "end-effector candidates" in out
    for joint in (*spec.left, *spec.right):
        assert joint in out
    assert f"end effector    {spec.ee_frame}:" in out  # the rule picks the makers' frame
    assert "status      usable" in out


def test_inspect_refuses_only_the_malformed_file(capsys):
    assert main(["inspect", str(MALFORMED_RE1)]) == 2
    assert "malformed XML" in capsys.readouterr().err


def test_wheels_sides_and_radius_match_their_sources(real):
    spec, robot = real
    assert tuple(w.joint for w in robot.wheels if w.side == "left") == spec.left
    assert tuple(w.joint for w in robot.wheels if w.side == "right") == spec.right
    assert robot.base.wheel_radius == pytest.approx(spec.radius, abs=1e-12)
    assert np.isfinite(robot.base.max_wheel_speed)


def _yourdfpy(spec: RealRobot) -> yourdfpy.URDF:
    return yourdfpy.URDF.load(
        str(spec.file),
        build_scene_graph=True,
        load_meshes=False,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
    )


def test_forward_kinematics_match_yourdfpy_with_the_base_offset(real):
    """20 random states: world pose of the end effector = base pose * offset * yourdfpy's FK.

    The offset is computed here from yourdfpy: the base frame lies under the mean of the wheel
    joint origins, one wheel radius (from its stated source) below them.
    """
    spec, robot = real
    urdf = _yourdfpy(spec)
    held = {k: v for k, v in robot.locked.items() if k in urdf.actuated_joint_names}
    urdf.update_cfg(held)
    wheels = [urdf.joint_map[w].child for w in (*spec.left, *spec.right)]
    centre = np.mean([urdf.get_transform(w, urdf.base_link)[:3, 3] for w in wheels], axis=0)
    base_in_root = np.eye(4)
    base_in_root[:3, 3] = centre - np.array([0.0, 0.0, spec.radius])
    root_to_base = np.linalg.inv(base_in_root)
    np.testing.assert_allclose(robot.root_to_base, root_to_base, atol=1e-12)
    rng = np.random.default_rng(12)
    lo = np.where(np.isfinite(robot.q_lower), robot.q_lower, -np.pi)
    hi = np.where(np.isfinite(robot.q_upper), robot.q_upper, np.pi)
    worst = 0.0
    for _ in range(20):
        s = State(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-np.pi, np.pi),
                  rng.uniform(lo, hi))  # fmt: skip
        urdf.update_cfg({**held, **dict(zip(robot.arm_joints, s.q, strict=True))})
        c, si = np.cos(s.phi), np.sin(s.phi)
        base_to_world = np.array(
            [[c, -si, 0.0, s.x], [si, c, 0.0, s.y], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
        )
        expected = base_to_world @ root_to_base @ urdf.get_transform(robot.ee_frame, urdf.base_link)
        worst = max(worst, float(np.abs(ee_pose(robot, s) - expected).max()))
    assert worst < 1e-9


#: Shorter than the defaults (2 m line, 0.5 m circle; the README quotes those) to keep it cheap.
PATHS = {"line": ("--length", "1.0"), "circle": ("--radius", "0.3")}


@pytest.mark.parametrize("path", list(PATHS))
@pytest.mark.parametrize("spec", REAL_ROBOTS, ids=IDS)
def test_tracks_a_line_and_a_circle(spec, path, tmp_path, capsys):
    """``wmm track --robot FILE --ee-frame FRAME [flags] --path P --json``, at dt = 10 ms."""
    out = tmp_path / "figures.json"
    argv = ["track", "--robot", str(spec.file), "--ee-frame", spec.ee_frame, *spec.flags]
    assert main([*argv, "--path", path, *PATHS[path], "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    assert figures["steady_ee_error_m"] < 1e-3
    assert figures["max_wheel_speed_rad_s"] is not None  # a finite limit, reported
    for key in ("max_joint_limit_ratio", "max_joint_velocity_ratio", "max_wheel_speed_ratio"):
        assert figures[key] <= 1.0
    assert figures["lateral_velocity_residual_max"] < 1e-9
    assert f"of {figures['max_wheel_speed_rad_s']:.3g} rad/s" in capsys.readouterr().out


# ---------------------------------------------------------------- Husky + UR5: skid steer
HUSKY = next(r for r in REAL_ROBOTS if r.key == "husky_ur5")


def test_husky_drives_all_four_wheels_as_one_differential_drive():
    robot = WMM.from_urdf(HUSKY.file, track_multiplier=1.875)
    assert len(robot.wheels) == 4 and robot.detection.layout.skid_steer
    # geometric half track: the wheel joints' y, 0.2854 m (husky_macro.urdf.xacro)
    assert robot.detection.layout.half_track == pytest.approx(0.2854)
    assert robot.base.half_track == pytest.approx(1.875 * 0.2854)
    config = robot.full_configuration(robot.neutral_state(), wheel_angles=(0.4, -0.9))
    model = robot.full_model
    for wheel in robot.wheels:
        idx = model.idx_qs[model.getJointId(wheel.joint)]
        angle = np.arctan2(config[idx + 1], config[idx])
        assert angle == pytest.approx(wheel.sign * (0.4 if wheel.side == "left" else -0.9))


def test_husky_diagonal_pair_is_refused_by_name(capsys):
    diagonal = ("front_left_wheel_joint", "rear_right_wheel_joint")
    with pytest.raises(WheelsOffAxle, match="do not share an axle"):
        WMM.from_urdf(HUSKY.file, wheel_joints=diagonal)
    argv = ["track", "--robot", str(HUSKY.file), "--wheel-joints", *diagonal, "--duration", "0.1"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("wmm: error:") and "--wheel-joints" in err
    assert main(["inspect", str(HUSKY.file), "--wheel-joints", *diagonal]) == 0
    out = capsys.readouterr().out
    assert "wheel_joints:" in out and "not yet a usable WMM" in out


def test_skid_steer_sides_can_be_named():
    robot = WMM.from_urdf(HUSKY.file, left_wheels=HUSKY.left, right_wheels=HUSKY.right)
    assert [w.joint for w in robot.wheels] == [*HUSKY.left, *HUSKY.right]
    front_only = WMM.from_urdf(HUSKY.file, wheel_joints=("front_right_wheel_joint",
                                                        "front_left_wheel_joint"))  # fmt: skip
    assert [w.joint for w in front_only.wheels] == ["front_left_wheel_joint",
                                                    "front_right_wheel_joint"]  # fmt: skip
    # the axle centre of the front pair is 0.256 m ahead of the root link's origin
    assert front_only.root_to_base[0, 3] == pytest.approx(-0.256)
