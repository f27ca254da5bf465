"""The options of the physics plant: floor, contacts, actuators, physics step (no MuJoCo needed).

One :class:`PhysicsOptions` describes how :class:`~wmm_pin.physics.MujocoPlant` (and the team's
MuJoCo plant) turn a robot into a physical one; the ``[physics]`` table of an experiment file
holds the same fields. Servo gains are given as bandwidths so that one value suits a 10 kg and
a 50 kg robot: the plant turns them into gains from each robot's own inertia
(:mod:`wmm_pin.physics.model`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from wmm_pin.errors import InvalidParameter
from wmm_pin.geometry import require_finite, require_non_negative, require_positive
from wmm_pin.sim_options import MAX_STEPS, SimOptions

#: What the arm joints' servos track: ``"position"`` (the commanded rates integrated, with the
#: rates as a velocity feedforward) or ``"velocity"`` (the commanded rates only).
ARM_SERVOS = ("position", "velocity")
#: Collision shapes of the wheels: a sphere of the wheel radius (one contact point under the
#: axle) or the URDF's cylinder (two contacts at the rim edges, which scrub when turning).
WHEEL_SHAPES = ("sphere", "cylinder")
#: Longest physics step the plant takes [s].
MAX_TIMESTEP = 1e-3
#: Most caster spheres a robot is given (each is a floor contact MuJoCo checks every step).
MAX_CASTERS = 64


@dataclass(frozen=True)
class PhysicsOptions:
    """How the physics plant models a robot (see the module docstring).

    Attributes:
        timestep: Physics step, at most 1 ms; the control step is a whole multiple of it [s].
        friction: Sliding friction coefficient between the wheels (and chassis) and the floor.
        wheel_bandwidth: Rate at which a wheel velocity servo removes a speed error, for the
            robot's mass and yaw inertia as the wheel feels them [rad/s].
        wheel_effort: Wheel torque limit (unset: each wheel joint's URDF effort, none when the
            URDF gives none) [N m].
        arm_servo: What the arm joint servos track: "position" or "velocity".
        arm_bandwidth: Bandwidth of each arm joint servo, for the joint's inertia in the
            robot's ready posture [rad/s].
        arm_damping_ratio: Damping ratio of the arm position servos.
        arm_effort_scale: Factor on the URDF's arm joint effort limits.
        arm_armature: Reflected inertia of each arm joint's drive (motor and gearbox), added
            to the joint's own (MuJoCo's armature) and to the inertia its servo's gains are
            made for, so that a light wrist still holds a load [kg m^2 or kg].
        gravity_compensation: The arm servos add the arm's own gravity torques (within their
            effort limits), as a real arm's controller does.
        wheel_shape: Collision shape of the wheels: "sphere" or "cylinder".
        contact_time_constant: Time constant of the floor contacts (MuJoCo's solref), at least
            twice the physics step [s].
        grasp_time_constant: Time constant of the grasp constraints of a team's object, at
            least twice the physics step [s].
        settle: Time the robot is left to settle on its wheels at a reset, before t = 0, at
            most 2,000,000 physics steps [s].
        casters: Frictionless caster spheres (x, y, radius) in the base frame (on the ground
            under the axle centre), each touching the floor, at most 64, instead of those the
            robot's file gives (unset: the file's; a robot whose file has none, such as
            Fetch's, needs them; in a team every robot gets them) [m].
    """

    timestep: float = 1e-3
    friction: float = 1.0
    wheel_bandwidth: float = 50.0
    wheel_effort: float | None = None
    arm_servo: str = "position"
    arm_bandwidth: float = 40.0
    arm_damping_ratio: float = 1.0
    arm_effort_scale: float = 1.0
    arm_armature: float = 0.1
    gravity_compensation: bool = True
    wheel_shape: str = "sphere"
    contact_time_constant: float = 0.005
    grasp_time_constant: float = 0.005
    settle: float = 0.2
    casters: tuple[tuple[float, float, float], ...] | None = None

    def __post_init__(self) -> None:
        """Validate every field; the error names the field at fault."""
        for name in (
            "timestep", "friction", "wheel_bandwidth", "arm_bandwidth", "arm_damping_ratio",
            "arm_effort_scale", "contact_time_constant", "grasp_time_constant", "settle",
        ):  # fmt: skip
            object.__setattr__(self, name, require_positive(getattr(self, name), name))
        object.__setattr__(
            self, "arm_armature", require_non_negative(self.arm_armature, "arm_armature")
        )
        if self.wheel_effort is not None:
            object.__setattr__(
                self, "wheel_effort", require_positive(self.wheel_effort, "wheel_effort")
            )
        if self.timestep > MAX_TIMESTEP:
            raise InvalidParameter(
                "timestep", f"must be at most {MAX_TIMESTEP} s, got {self.timestep}"
            )
        if self.settle > MAX_STEPS * self.timestep:
            raise InvalidParameter(
                "settle", f"must be at most {MAX_STEPS} physics steps of {self.timestep} s, "
                f"got {self.settle:.9g} s",
            )  # fmt: skip
        for name in ("contact_time_constant", "grasp_time_constant"):
            if getattr(self, name) < 2.0 * self.timestep:
                raise InvalidParameter(
                    name, f"must be at least twice the physics step {self.timestep} s"
                )
        for name, choices in (("arm_servo", ARM_SERVOS), ("wheel_shape", WHEEL_SHAPES)):
            value = getattr(self, name)
            if not isinstance(value, str) or value not in choices:
                raise InvalidParameter(name, f"{value!r} is not one of {', '.join(choices)}")
        if self.casters is not None:
            object.__setattr__(self, "casters", _casters(self.casters))
        if not isinstance(self.gravity_compensation, bool):
            raise InvalidParameter(
                "gravity_compensation", f"expected true or false, got {self.gravity_compensation!r}"
            )

    def describe(self) -> dict:
        """The options as JSON-serialisable data."""
        return asdict(self)


def _casters(given: object) -> tuple[tuple[float, float, float], ...]:
    """``given`` as (x, y, radius) float triples: x, y finite, the radius positive and finite.

    Raises:
        InvalidParameter: Naming ``casters`` or the entry at fault (``casters[i]``).
    """
    if isinstance(given, str | bytes) or not isinstance(given, list | tuple) or not given:
        raise InvalidParameter("casters", "expected a non-empty list of (x, y, radius) [m]")
    if len(given) > MAX_CASTERS:
        raise InvalidParameter("casters", f"{len(given)} given, at most {MAX_CASTERS}")
    casters = []
    for i, caster in enumerate(given):
        field = f"casters[{i}]"
        if isinstance(caster, str | bytes) or not isinstance(caster, list | tuple):
            raise InvalidParameter(field, "expected (x, y, radius) [m]")
        if len(caster) != 3:
            raise InvalidParameter(field, f"expected (x, y, radius) [m], got {len(caster)} numbers")
        x, y = (require_finite(v, field) for v in caster[:2])
        casters.append((x, y, require_positive(caster[2], field)))
    return tuple(casters)


#: :class:`~wmm_pin.sim_options.SimOptions` fields the physics plant refuses: the kinematic
#: plant's invented perturbations, which physics produces (or not) by itself.
KINEMATIC_ONLY = {
    "slip": "slip comes from the floor's friction (physics.friction)",
    "slip_spread": "slip comes from the floor's friction (physics.friction)",
    "disturbance": "the base moves as its wheels and the floor make it",
    "joint_disturbance": "the joints move as their servos make them",
}


def check_options(options: SimOptions) -> None:
    """Refuse the options of :data:`KINEMATIC_ONLY` (set, non-zero) for the physics plant.

    Raises:
        InvalidParameter: Naming the field (``slip``, ``disturbance``...).
    """
    for name, reason in KINEMATIC_ONLY.items():
        value = getattr(options, name)
        if any(v > 0 for v in value) if isinstance(value, tuple) else value > 0:
            raise InvalidParameter(name, f"not with the MuJoCo plant: {reason}")
