"""The options of a run: what the plant perturbs, what its sensors report, how often control runs.

One :class:`SimOptions` describes one robot's plant (a team gives one per robot): the
kinematic plant applies the actuation perturbations (saturation, slip, disturbances, joint rate
limits), and every plant's sensors apply the sensing ones (encoders and odometry, noise, delay).
The simulation loop reads only :attr:`SimOptions.control_period`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from wmm_pin import perturbations
from wmm_pin.errors import InvalidParameter
from wmm_pin.geometry import require_non_negative, require_positive
from wmm_pin.odometry import WheelEncoder

#: Largest number of steps a run accepts by default (a guard against a dt or duration that
#: would exhaust the memory).
MAX_STEPS = 2_000_000


@dataclass(frozen=True)
class SimOptions:
    """Sensing, actuation and disturbance options of one robot's plant.

    Attributes:
        encoder: When given, the controller sees the odometric estimate from wheel encoders of
            this resolution instead of the true pose.
        disturbance: Amplitudes (a_v [m/s], a_w [rad/s]) of a bounded disturbance added to the
            base velocity at the plant (motion the wheels do not measure).
        disturbance_period: Hold time of a ``"uniform"`` draw, time scale of a
            ``"random_walk"``, and hold time of a random slip draw [s].
        pose_noise: Standard deviations of Gaussian noise on the measured (x, y, phi)
            [m, m, rad].
        seed: Seed of the random generator (``None``: a fresh one, recorded in the log).
        saturate_wheels: Scale (v, w) down at the plant when a wheel would exceed its limit.
        disturbance_kind: Shape of the disturbances, one of
            :data:`~wmm_pin.perturbations.DISTURBANCE_KINDS`.
        disturbance_frequency: Frequency of a ``"sine"`` disturbance [Hz].
        joint_disturbance: Amplitude of the disturbance added to each joint rate [rad/s].
        slip: Share of the commanded wheel speed each wheel loses on the ground, in [0, 1):
            the encoders see the wheel turn, the base moves less.
        slip_spread: Extra random slip per wheel, uniform in [0, slip_spread], drawn every
            ``disturbance_period``.
        encoder_noise: Standard deviation of Gaussian noise on each encoder's angle reading,
            before quantisation [rad] (needs ``encoder``).
        wheel_speed_limit: The plant's wheel speed limit, when it differs from the robot's
            (``None``: the robot's ``max_wheel_speed``) [rad/s].
        joint_rate_limit: Largest |joint rate| the plant's joint actuators deliver (``None``:
            no limit beyond the controller's own) [rad/s].
        control_period: The controller is called every ``control_period`` and its command held
            in between (``None``: every step); a whole multiple of the step [s].
        sensing_delay: Age of the measurement the controller is given; a whole multiple of the
            step [s].
    """

    encoder: WheelEncoder | None = None
    disturbance: tuple[float, float] = (0.0, 0.0)
    disturbance_period: float = 0.1
    pose_noise: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seed: int | None = None
    saturate_wheels: bool = True
    disturbance_kind: str = "uniform"
    disturbance_frequency: float = 0.5
    joint_disturbance: float = 0.0
    slip: float = 0.0
    slip_spread: float = 0.0
    encoder_noise: float = 0.0
    wheel_speed_limit: float | None = None
    joint_rate_limit: float | None = None
    control_period: float | None = None
    sensing_delay: float = 0.0

    def __post_init__(self) -> None:
        """Validate every field; the error names the field at fault."""
        if self.encoder is not None and not isinstance(self.encoder, WheelEncoder):
            raise InvalidParameter("encoder", f"expected a WheelEncoder, got {self.encoder!r}")
        for name, size in (("disturbance", 2), ("pose_noise", 3)):
            raw = getattr(self, name)
            if isinstance(raw, str) or not hasattr(raw, "__len__") or len(raw) != size:
                raise InvalidParameter(name, f"expected {size} numbers, got {raw!r}")
            values = tuple(require_non_negative(v, f"{name}[{i}]") for i, v in enumerate(raw))
            object.__setattr__(self, name, values)
        for name in ("disturbance_period", "disturbance_frequency"):
            object.__setattr__(self, name, require_positive(getattr(self, name), name))
        for name in ("joint_disturbance", "slip", "slip_spread", "encoder_noise", "sensing_delay"):
            object.__setattr__(self, name, require_non_negative(getattr(self, name), name))
        for name in ("wheel_speed_limit", "joint_rate_limit", "control_period"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, require_positive(getattr(self, name), name))
        if self.slip + self.slip_spread >= 1.0:
            raise InvalidParameter(
                "slip", f"slip + slip_spread must stay below 1, got {self.slip + self.slip_spread}"
            )
        if self.encoder_noise > 0 and self.encoder is None:
            raise InvalidParameter("encoder_noise", "needs an encoder (the odometry it feeds)")
        kind = self.disturbance_kind
        if not isinstance(kind, str) or kind not in perturbations.DISTURBANCE_KINDS:
            raise InvalidParameter(
                "disturbance_kind",
                f"{self.disturbance_kind!r} is not one of "
                f"{', '.join(perturbations.DISTURBANCE_KINDS)}",
            )
        if not isinstance(self.saturate_wheels, bool):
            raise InvalidParameter(
                "saturate_wheels", f"expected true or false, got {self.saturate_wheels!r}"
            )
        if self.seed is not None and (
            isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0
        ):
            raise InvalidParameter("seed", f"expected an integer >= 0, got {self.seed!r}")

    def describe(self) -> dict:
        """The options as JSON-serialisable data."""
        data = asdict(self)
        data["encoder"] = None if self.encoder is None else self.encoder.ticks_per_rev
        return data


def whole_steps(
    value: float, dt: float, name: str, max_steps: int = MAX_STEPS, step: str = "dt"
) -> int:
    """``value`` [s] as a whole number of steps of ``dt`` [s], else raise naming ``name``.

    ``step`` is what the messages call ``dt`` (``"physics.timestep"`` for the physics step).
    """
    ratio = value / dt
    if not math.isfinite(ratio) or ratio > max_steps:
        raise InvalidParameter(name, f"{value} s is more than {max_steps} steps of {step} = {dt} s")
    count = round(ratio)
    if abs(count * dt - value) > 1e-9 * max(1.0, value):
        raise InvalidParameter(name, f"{value} s is not a whole number of steps of {step} = {dt} s")
    return count
