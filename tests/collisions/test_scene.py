"""Scene files and obstacles: every bad value is a named error, never the file's text."""

from __future__ import annotations

import math

import pytest

from wmm_pin.errors import InvalidParameter
from wmm_pin.scene import Obstacle, Scene

GOOD = """
[[obstacles]]
shape = "box"
size = [0.4, 0.4, 1.0]
position = [2.0, 0.0, 0.5]
yaw = 0.3

[[obstacles]]
shape = "cylinder"
size = [0.2, 1.0]
position = [0.0, 1.0, 0.5]
name = "pillar"
"""


def write(tmp_path, text: str):
    path = tmp_path / "scene.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_scene_file_reads_every_obstacle(tmp_path):
    scene = Scene.from_file(write(tmp_path, GOOD))
    box, pillar = scene.obstacles
    assert (box.shape, box.size, box.position, box.yaw) == (
        "box",
        (0.4, 0.4, 1.0),
        (2, 0, 0.5),
        0.3,
    )
    assert (pillar.shape, pillar.size, pillar.label) == ("cylinder", (0.2, 1.0), "pillar")
    # the placement turns about z by the yaw
    pose = box.placement
    assert pose[0, 0] == pytest.approx(math.cos(0.3)) and pose[1, 0] == pytest.approx(math.sin(0.3))


@pytest.mark.parametrize(
    ("table", "field"),
    [
        (
            'shape = "box"\nsize = [1, 1, 1]\nposition = [0, 0, 0]\ncolour = 1',
            "obstacles[0].colour",
        ),
        ('shape = "sphere"\nsize = [1]\nposition = [0, 0, 0]', "obstacles[0].shape"),
        ('shape = "box"\nsize = [1, 1]\nposition = [0, 0, 0]', "obstacles[0].size"),
        ('shape = "box"\nsize = [1, 0, 1]\nposition = [0, 0, 0]', "obstacles[0].size"),
        ('shape = "box"\nsize = [1, -1, 1]\nposition = [0, 0, 0]', "obstacles[0].size"),
        ('shape = "cylinder"\nsize = [nan, 1]\nposition = [0, 0, 0]', "obstacles[0].size"),
        ('shape = "box"\nsize = [1, 1, 1]\nposition = [0, inf, 0]', "obstacles[0].position"),
        ('shape = "box"\nsize = [1, 1, 1]\nposition = [0, 0, 0]\nyaw = "a"', "obstacles[0].yaw"),
        ('shape = "box"\nsize = [1, 1, 1]', "obstacles[0].position"),
        ('shape = "box"\nsize = ["1", 1, 1]\nposition = [0, 0, 0]', "obstacles[0].size"),
    ],
)
def test_scene_file_errors_name_the_field(tmp_path, table, field):
    with pytest.raises(InvalidParameter) as info:
        Scene.from_file(write(tmp_path, "[[obstacles]]\n" + table))
    assert info.value.field == field


def test_scene_file_errors_never_quote_the_file(tmp_path):
    # values and table names are never repeated; an unknown key is named only when it is a
    # short plain word (as the experiment schema names its fields)
    secret = "s3cr3t_value_that_must_not_leak"
    for text in (
        f'[[obstacles]]\nshape = "{secret}"\nsize = [1, 1, 1]\nposition = [0, 0, 0]',
        f'[[obstacles]]\n"{secret} !" = 1\nshape = "box"\nsize = [1, 1, 1]\nposition = [0, 0, 0]',
        f"[{secret}]\na = 1",
        f"not toml {secret}",
    ):
        with pytest.raises(InvalidParameter) as info:
            Scene.from_file(write(tmp_path, text))
        assert secret not in str(info.value)


def test_missing_scene_file_is_a_named_error(tmp_path):
    with pytest.raises(InvalidParameter) as info:
        Scene.from_file(tmp_path / "nowhere.toml")
    assert info.value.field == "scene"


def test_obstacle_checks_its_values():
    with pytest.raises(InvalidParameter):
        Obstacle("box", (1.0, 1.0, math.inf), (0.0, 0.0, 0.0))
    with pytest.raises(InvalidParameter):
        Scene((object(),))  # type: ignore[arg-type]
