"""Team experiments: robots, payload, object path, coordinator and run, from a TOML file or flags.

A file holds everything a run needs (every key optional; these are the defaults)::

    [team]
    robots = 3                    # how many
    arm = "panda"                 # one for all, or one per robot: ["panda", "ur5", "compact_arm"]
    max_wheel_speed = 12.0        # [rad/s], one for all or one per robot
    stiffness = 1e4               # grasp springs [N/m]

    [payload]
    kind = "plate"                # "bar" (2 grasps), "plate" (grasps on a circle), "table" (4)
    # radius = 0.6                # plate: radius of the grasp circle [m] (grows with the team)
    # length = 1.2                # bar, table [m]
    # width = 1.0                 # table [m]
    # height = 0.59               # [m]; the median height of the arms' ready postures by default

    [path]
    kind = "s-curve"              # "s-curve" or "line"
    length = 5.0                  # [m]
    bend = 0.6                    # s-curve: largest angle off the start direction [rad]
    turn = 1.5707963              # heading change of the object over the path [rad]
    speed = 0.25                  # cruise speed [m/s]
    accel = 0.25                  # peak acceleration [m/s^2]

    [coordinator]
    mode = "decentralised"        # or "centralised"
    slowing = true                # slow the timing law near a limit
    consistency = 0.9             # decentralised: beta_max (see multi.coordinator)

    [sim]
    dt = 0.01
    # duration = 30.0             # until the (slowed) path ends plus settle by default
    settle = 2.0
    initial_error = 0.0           # move each base this far [m] (a fan of directions)

The default ``max_wheel_speed`` of 12 rad/s (0.48 m/s on the shipped base) is below the base
URDF's 30 rad/s so that, at a walking-pace object, the wheel limits matter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from multi.centralised import CentralisedCoordinator
from multi.coordination import SlowingLaw
from multi.decentralised import DecentralisedCoordinator
from multi.errors import InvalidTeam
from multi.object_path import LinePath2, ObjectTrajectory, SCurvePath
from multi.payload import Payload
from multi.team import Team
from multi.team_log import TeamLog, team_metrics
from multi.team_sim import simulate_team
from wmm_pin.config import read_toml
from wmm_pin.geometry import require_number
from wmm_pin.kinematics import ee_position
from wmm_pin.robot import WMM

SECTIONS = {
    "team": ("robots", "arm", "max_wheel_speed", "stiffness"),
    "payload": ("kind", "radius", "length", "width", "height"),
    "path": ("kind", "length", "bend", "turn", "speed", "accel"),
    "coordinator": ("mode", "slowing", "consistency"),
    "sim": ("dt", "duration", "settle", "initial_error"),
}
#: (section, key) -> attribute of :class:`TeamExperiment` where the names differ.
_ATTRIBUTE = {
    ("payload", "kind"): "payload",
    ("payload", "length"): "payload_length",
    ("path", "kind"): "path",
    ("path", "length"): "path_length",
}
PAYLOADS = ("bar", "plate", "table")
PATHS = ("s-curve", "line")
MODES = ("decentralised", "centralised")
#: Largest team an experiment file may ask for (a guard against a typo building millions).
MAX_ROBOTS = 64


@dataclass
class TeamExperiment:
    """Everything one ``wmm team`` run needs (see the module docstring for the file form)."""

    robots: int = 3
    arm: str | list[str] = "panda"
    max_wheel_speed: float | list[float] = 12.0
    stiffness: float = 1e4
    payload: str = "plate"
    radius: float | None = None
    payload_length: float | None = None
    width: float = 1.0
    height: float | None = None
    path: str = "s-curve"
    path_length: float = 5.0
    bend: float = 0.6
    turn: float = 0.5 * math.pi
    speed: float = 0.25
    accel: float = 0.25
    mode: str = "decentralised"
    slowing: bool = True
    consistency: float = 0.9
    dt: float = 0.01
    duration: float | None = None
    settle: float = 2.0
    initial_error: float = 0.0

    @classmethod
    def from_toml(cls, path: str | Path) -> TeamExperiment:
        """Read an experiment file.

        Raises:
            InvalidTeam: Missing file, invalid TOML, an unknown section or key, a value of the
                wrong kind (the message names it).
        """
        path = Path(path)
        data = read_toml(path, "config", InvalidTeam)
        exp = cls()
        for section, table in data.items():
            if section not in SECTIONS:
                raise InvalidTeam(section, f"unknown section; valid: {', '.join(SECTIONS)}")
            if not isinstance(table, dict):
                raise InvalidTeam(section, "expected a table")
            for key, value in table.items():
                if key not in SECTIONS[section]:
                    raise InvalidTeam(
                        f"{section}.{key}",
                        f"unknown key; valid keys: {', '.join(SECTIONS[section])}",
                    )
                exp.set(_ATTRIBUTE.get((section, key), key), value, f"{section}.{key}")
        return exp

    def set(self, attribute: str, value: object, name: str | None = None) -> None:
        """Set a field after checking the kind of ``value`` (errors name ``name``)."""
        name = name or attribute
        if attribute in ("payload", "path", "mode"):
            valid = {"payload": PAYLOADS, "path": PATHS, "mode": MODES}[attribute]
            if value not in valid:
                raise InvalidTeam(name, f"{value!r}; valid: {', '.join(valid)}")
        elif attribute == "slowing":
            if not isinstance(value, bool):
                raise InvalidTeam(name, f"expected true or false, got {value!r}")
        elif attribute == "robots":
            count = isinstance(value, int) and not isinstance(value, bool)
            if not count or not 0 <= value <= MAX_ROBOTS:
                raise InvalidTeam(name, f"expected a count from 0 to {MAX_ROBOTS}, got {value!r}")
        elif attribute == "arm":
            arms = value if isinstance(value, list) else [value]
            if not arms or not all(isinstance(a, str) and a for a in arms):
                raise InvalidTeam(name, f"expected an arm name or a list of them, got {value!r}")
        elif attribute == "max_wheel_speed" and isinstance(value, list):
            value = [_number(v, f"{name}[{i}]") for i, v in enumerate(value)]
        elif value is not None:
            value = _number(value, name)
        setattr(self, attribute, value)

    # ------------------------------------------------------------------ building
    def arms(self) -> list[str]:
        """The arm of each robot.

        Raises:
            InvalidTeam: A list of arms whose length is not the number of robots.
        """
        if isinstance(self.arm, list):
            if len(self.arm) != self.robots:
                raise InvalidTeam(
                    "team.arm", f"{len(self.arm)} arms listed for {self.robots} robots"
                )
            return list(self.arm)
        return [self.arm] * self.robots

    def wheel_limits(self) -> list[float]:
        """The wheel speed limit of each robot [rad/s]."""
        if isinstance(self.max_wheel_speed, list):
            if len(self.max_wheel_speed) != self.robots:
                raise InvalidTeam(
                    "team.max_wheel_speed",
                    f"{len(self.max_wheel_speed)} limits listed for {self.robots} robots",
                )
            return list(self.max_wheel_speed)
        return [float(self.max_wheel_speed)] * self.robots

    def build_robots(self) -> list[WMM]:
        """One robot per entry (each its own ``WMM``: robots own their scratch data)."""
        robots = []
        for arm, limit in zip(self.arms(), self.wheel_limits(), strict=True):
            if arm == "paper":
                robots.append(WMM.paper(max_wheel_speed=limit))
            else:
                robots.append(WMM.mount(arm, max_wheel_speed=limit))
        return robots

    def build_payload(self) -> Payload:
        """The payload for the team size."""
        if self.payload == "bar":
            return Payload.bar(self.payload_length or 1.2)
        if self.payload == "table":
            return Payload.table(self.payload_length or 1.6, self.width)
        radius = self.radius
        if radius is None:  # about 0.8 m of rim per robot, at least 0.6 m
            radius = max(0.6, 0.8 * max(self.robots, 1) / (2.0 * math.pi))
        return Payload.plate(radius, max(self.robots, 1))

    def build_trajectory(self, robots: list[WMM]) -> ObjectTrajectory:
        """The object's motion, at ``height`` or the median ready end-effector height."""
        height = self.height
        if height is None:
            if not robots:
                height = 0.5
            else:
                height = float(np.median([ee_position(r, r.ready_state())[2] for r in robots]))
        if self.path == "line":
            path = LinePath2(self.path_length)
        else:
            path = SCurvePath(self.path_length, self.bend)
        return ObjectTrajectory(path, height, turn=self.turn, speed=self.speed, accel=self.accel)

    def build(self):
        """(team, coordinator, initial states) of this experiment."""
        robots = self.build_robots()
        team = Team(
            robots, self.build_payload(), self.build_trajectory(robots), stiffness=self.stiffness
        )
        slowing = SlowingLaw(enabled=self.slowing)
        if self.mode == "centralised":
            coordinator = CentralisedCoordinator(team, slowing=slowing, period=self.dt)
        else:
            coordinator = DecentralisedCoordinator(
                team, consistency=self.consistency, slowing=slowing, period=self.dt
            )
        states = None
        if self.initial_error:
            states = team.displaced(fan_offsets(team.size, self.initial_error))
        return team, coordinator, states

    def run(self, progress=None) -> tuple[Team, TeamLog, dict]:
        """Build and simulate; return (team, log, figures) (figures keyed as METRIC_KEYS)."""
        team, coordinator, states = self.build()
        log = simulate_team(
            team,
            coordinator,
            dt=self.dt,
            duration=self.duration,
            settle=self.settle,
            initial_states=states,
            progress=progress,
        )
        return team, log, team_metrics(log)


def fan_offsets(count: int, size: float, centre: float = 0.5, spread: float = 0.6) -> np.ndarray:
    """Base displacements of length ``size`` [m] in a fan of directions, shape (count, 2).

    Directions centre + spread (i - (count - 1) / 2) [rad]: mostly a common shift (the object
    starts off its path) with a spread (the grasps start inconsistent with one rigid body).
    """
    angles = centre + spread * (np.arange(count) - 0.5 * (count - 1))
    return size * np.column_stack([np.cos(angles), np.sin(angles)])


def _number(value: object, name: str) -> float:
    return require_number(value, name, InvalidTeam)
