"""The Nao-like humanoid of the thesis's 3D experiments (§1.3.2, Table 1.1), built in code.

Every number is one of the 2008 simulated Nao's published figures (the SimSpark model of
rcssserver3d 0.6, RoboCup 2008: body sizes, masses, offsets, joint axes and ranges, motor limits);
no file of the original model is used or copied. The frame is the original's: x right, y forward,
z up, so the robot faces +y.

Sign convention (the published figures leave it to the builder): every hinge turns by the right-hand
rule about the listed axis in that frame. Then a positive hip pitch swings the leg forward, a
negative knee bends the shank backward and a positive ankle pitch lifts the toes, so the thesis's
stance (hip 60°, knee −50°, ankle 18°, Table 1.2) stands on flat feet with the torso leaning 28°
forward (60 − 50 + 18 = 28); an upright torso would need hip ≈ 32°. Hip pitch is a calibration
parameter.

Ranges: the server's model's (see :data:`JOINT_TABLE` on the roll ranges).

Motors: a MuJoCo ``position`` actuator with ``kp = K·γ`` and ``kv = K`` produces the torque
``τ = K(γ(α_d − α) − α̇)``, the velocity servo of eq. 1.2 (γ = 0.1 per degree = 5.73 s⁻¹), capped
at ±10 N·m by ``forcerange``. The server's 6.14 rad/s clamp on the commanded velocity binds only
for errors above ~61°: the gait never reaches it and runs open loop; the stand-up motions apply it
once per agent cycle (:func:`hrl.envs.field3d.sim.run_clamped`).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
from dm_control import mjcf

from hrl.core import checks, exact

#: γ of eq. 1.2: 0.1 (deg/s per deg) applied as rad/s on degrees, i.e. 0.1·180/π s⁻¹ in SI.
SERVO_GAMMA = 0.1 * 180.0 / np.pi
#: Torque cap of every joint motor (N·m).
TORQUE_LIMIT = 10.0
#: The server's clamp on the commanded joint velocity (rad/s); see the module doc.
VELOCITY_LIMIT = 6.14
#: Total mass of the 2008 simulated Nao (kg), the sum of its published body masses.
TOTAL_MASS = 4.607
#: Height of the torso centre above the floor with straight legs (m): the published leg lengths,
#: hip to knee 0.12, knee to ankle 0.10 and ankle to sole 0.05, below the torso's hip offset.
STANDING_HEIGHT = 0.385

#: Bit masks making the robot collide with the world but never with itself.
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 1, 0
WORLD_CONTYPE, WORLD_CONAFFINITY = 0, 1

#: Table 1.1's joints in its order: (name, description, range in degrees). The ranges are the
#: server's model's (the 2008 simulated Nao's published figures). The thesis's Table 1.1 has been
#: said to print the legs' roll ranges the other way round; its numbers in fact coincide with the
#: server's (see :data:`THESIS_TABLE_RANGES_DEG` and the test that compares them), and they are the
#: anatomically sensible ones for an unmirrored roll axis (0, 1, 0): 45° abduction, 25°
#: adduction at the hip for both legs.
JOINT_TABLE: tuple[tuple[str, str, tuple[float, float]], ...] = (
    ("HEAD1", "Neck, z-axis (neck yaw)", (-120, 120)),
    ("HEAD2", "Neck, x-axis (head pitch)", (-45, 45)),
    ("LLEG1", "Left hip, xz-axis (hip yaw-pitch)", (-90, 1)),
    ("LLEG2", "Left hip, x-axis (hip pitch)", (-25, 100)),
    ("LLEG3", "Left hip, y-axis (hip roll)", (-25, 45)),
    ("LLEG4", "Left knee, x-axis", (-130, 1)),
    ("LLEG5", "Left ankle, x-axis (ankle pitch)", (-45, 75)),
    ("LLEG6", "Left ankle, y-axis (ankle roll)", (-45, 25)),
    ("RLEG1", "Right hip, xz-axis (hip yaw-pitch)", (-90, 1)),
    ("RLEG2", "Right hip, x-axis (hip pitch)", (-25, 100)),
    ("RLEG3", "Right hip, y-axis (hip roll)", (-45, 25)),
    ("RLEG4", "Right knee, x-axis", (-130, 1)),
    ("RLEG5", "Right ankle, x-axis (ankle pitch)", (-45, 75)),
    ("RLEG6", "Right ankle, y-axis (ankle roll)", (-25, 45)),
    ("LARM1", "Left shoulder, x-axis (shoulder pitch)", (-120, 120)),
    ("LARM2", "Left shoulder, z-axis (shoulder roll)", (-1, 95)),
    ("LARM3", "Left upper arm, y-axis (upper-arm yaw)", (-120, 120)),
    ("LARM4", "Left elbow, z-axis", (-90, 1)),
    ("RARM1", "Right shoulder, x-axis (shoulder pitch)", (-120, 120)),
    ("RARM2", "Right shoulder, z-axis (shoulder roll)", (-95, 1)),
    ("RARM3", "Right upper arm, y-axis (upper-arm yaw)", (-120, 120)),
    ("RARM4", "Right elbow, z-axis", (-1, 90)),
)
#: The joint names in Table 1.1's order; also the actuator order.
JOINT_NAMES: tuple[str, ...] = tuple(row[0] for row in JOINT_TABLE)
#: Joint ranges in degrees as used by the model (the server's model's).
JOINT_RANGES_DEG: dict[str, tuple[float, float]] = {row[0]: row[2] for row in JOINT_TABLE}
#: The ranges exactly as the thesis's Table 1.1 prints them, for comparison.
THESIS_TABLE_RANGES_DEG: dict[str, tuple[float, float]] = {
    "HEAD1": (-120, 120), "HEAD2": (-45, 45),
    "LLEG1": (-90, 1), "LLEG2": (-25, 100), "LLEG3": (-25, 45), "LLEG4": (-130, 1),
    "LLEG5": (-45, 75), "LLEG6": (-45, 25),
    "RLEG1": (-90, 1), "RLEG2": (-25, 100), "RLEG3": (-45, 25), "RLEG4": (-130, 1),
    "RLEG5": (-45, 75), "RLEG6": (-25, 45),
    "LARM1": (-120, 120), "LARM2": (-1, 95), "LARM3": (-120, 120), "LARM4": (-90, 1),
    "RARM1": (-120, 120), "RARM2": (-95, 1), "RARM3": (-120, 120), "RARM4": (-1, 90),
}


@dataclasses.dataclass(frozen=True)
class WalkerConfig:
    """The body's free parameters: the 2008 Nao's published values are the defaults ('literal')."""

    servo_gain: float = 5.0
    """K of the velocity servo (N·m·s/rad): kv = K, kp = K·γ; 3–10 holds the stance, 2 not."""
    foot_scale: float = 1.0
    """Scale of the foot's sole (width and length) relative to the published 0.08 × 0.16 m."""
    armature: float = 0.01
    """Reflected rotor inertia of every joint (kg·m²); without it the feet chatter at 5 ms."""
    friction: float = 1.5
    """Sliding friction of the robot's geoms (the server's is effectively infinite)."""
    timestep: float = 0.005
    """Physics step (s)."""

    def __post_init__(self):
        for field in ("servo_gain", "foot_scale", "friction", "timestep"):
            checks.number("WalkerConfig", field, getattr(self, field), low=0, low_open=True)
        checks.number("WalkerConfig", "armature", self.armature, low=0)


#: Physics step of the calibrated body (s): 1/150 s, three steps per 0.02-s agent cycle. The
#: calibration ran at 5 ms; the ``field3d-timestep-check`` measurement shows the gait and the
#: stand-ups match at 1/150 s within their spread (and not at 8 or 10 ms), and it simulates a
#: third faster.
CALIBRATED_TIMESTEP = 1 / 150

#: MuJoCo features every model with the walker switches off (``<option><flag .../>``): here they
#: only cost time (``benchmarks/bench_field3d.py`` measures the gain and finds every state bit for
#: bit the same). ``island``: the constraint islands; the walker is one tree against a static
#: world, so there is never more than one island to find. ``midphase``: the bounding-volume tree
#: over a body's geoms; the world body's tree holds the floor plane, whose infinite box keeps it
#: from pruning, so walking it costs more than the bounding-sphere test that replaces it.
DISABLED_FEATURES: tuple[str, ...] = ("island", "midphase")


def set_physics_options(root: mjcf.RootElement, config: WalkerConfig) -> None:
    """Sets the physics options of a model with the walker in it.

    The step of ``config``, the implicit-fast integrator, :data:`DISABLED_FEATURES` switched off.
    """
    root.option.timestep = config.timestep
    root.option.integrator = "implicitfast"
    for feature in DISABLED_FEATURES:
        setattr(root.option.flag, feature, "disable")


#: Named body variants: the published body and the one the calibration chose (see gait.py).
WALKER_PRESETS: dict[str, WalkerConfig] = {
    "literal": WalkerConfig(),
    "calibrated": WalkerConfig(foot_scale=1.3, servo_gain=10.0, timestep=CALIBRATED_TIMESTEP),
}


def walker_config(name: str) -> WalkerConfig:
    """The named body variant ('literal' or 'calibrated')."""
    if name not in WALKER_PRESETS:
        raise ValueError(f"unknown walker variant {name!r}; expected one of {list(WALKER_PRESETS)}")
    return WALKER_PRESETS[name]


def _sign(side: str) -> float:
    """+1 for the right side, −1 for the left (the ± of the published offsets and axes)."""
    return 1.0 if side == "R" else -1.0


def _mass_geom(body, name: str, mass: float, rgba=(0.6, 0.6, 0.6, 1.0)):
    """A small sphere that carries a body's mass but never collides."""
    body.add("geom", name=name, type="sphere", size=[0.01], mass=mass, contype=0,
             conaffinity=0, rgba=rgba)


def _hinge(body, name: str, axis, pos=(0.0, 0.0, 0.0)):
    """A hinge with Table 1.1's name and the model's range (in radians)."""
    lo, hi = np.deg2rad(JOINT_RANGES_DEG[name])
    body.add("joint", name=name, type="hinge", axis=list(axis), pos=list(pos),
             range=[lo, hi], limited=True)


def _add_arm(torso, side: str):
    s = _sign(side)
    shoulder = torso.add("body", name=f"{side}shoulder", pos=[s * 0.098, 0, 0.075])
    _hinge(shoulder, f"{side}ARM1", (1, 0, 0))
    _mass_geom(shoulder, f"{side}shoulder_geom", 0.07)
    upper = shoulder.add("body", name=f"{side}upperarm", pos=[s * 0.01, 0.02, 0])
    _hinge(upper, f"{side}ARM2", (0, 0, 1), pos=(-s * 0.01, -0.02, 0))
    upper.add("geom", name=f"{side}upperarm_geom", type="box", size=[0.035, 0.04, 0.03],
              mass=0.15)
    elbow = upper.add("body", name=f"{side}elbow", pos=[-s * 0.01, 0.07, 0.009])
    _hinge(elbow, f"{side}ARM3", (0, 1, 0))
    _mass_geom(elbow, f"{side}elbow_geom", 0.035)
    lower = elbow.add("body", name=f"{side}lowerarm", pos=[0, 0.05, 0])
    _hinge(lower, f"{side}ARM4", (0, 0, 1), pos=(0, -0.05, 0))
    lower.add("geom", name=f"{side}lowerarm_geom", type="box", size=[0.025, 0.055, 0.025],
              mass=0.20)


def _add_leg(torso, side: str, config: WalkerConfig):
    s = _sign(side)
    hip1 = torso.add("body", name=f"{side}hip1", pos=[s * 0.055, -0.01, -0.115])
    _hinge(hip1, f"{side}LEG1", (-0.7071, 0, s * 0.7071))
    _mass_geom(hip1, f"{side}hip1_geom", 0.09)
    hip2 = hip1.add("body", name=f"{side}hip2", pos=[0, 0, 0])
    _hinge(hip2, f"{side}LEG3", (0, 1, 0))
    _mass_geom(hip2, f"{side}hip2_geom", 0.125)
    thigh = hip2.add("body", name=f"{side}thigh", pos=[0, 0.01, -0.04])
    _hinge(thigh, f"{side}LEG2", (1, 0, 0), pos=(0, -0.01, 0.04))
    thigh.add("geom", name=f"{side}thigh_geom", type="box", size=[0.035, 0.035, 0.07],
              mass=0.275)
    shank = thigh.add("body", name=f"{side}shank", pos=[0, 0.005, -0.125])
    _hinge(shank, f"{side}LEG4", (1, 0, 0), pos=(0, -0.01, 0.045))
    shank.add("geom", name=f"{side}shank_geom", type="box", size=[0.04, 0.035, 0.055],
              mass=0.225)
    ankle = shank.add("body", name=f"{side}ankle", pos=[0, -0.01, -0.055])
    _hinge(ankle, f"{side}LEG5", (1, 0, 0))
    _mass_geom(ankle, f"{side}ankle_geom", 0.125)
    foot = ankle.add("body", name=f"{side}foot", pos=[0, 0.03, -0.035])
    _hinge(foot, f"{side}LEG6", (0, 1, 0), pos=(0, -0.03, 0.035))
    foot.add("geom", name=f"{side}foot_geom", type="box",
             size=[0.04 * config.foot_scale, 0.08 * config.foot_scale, 0.015], mass=0.20,
             rgba=[0.3, 0.3, 0.8, 1])
    foot.add("site", name=f"{side}sole", pos=[0, 0, -0.015], size=[0.005])


def build_walker(config: WalkerConfig | None = None) -> mjcf.RootElement:
    """The robot as an MJCF model (no free joint; attach it to an arena, or use :func:`standalone`).

    Args:
        config: the body's free parameters; the 2008 Nao's published values by default.

    Returns:
        The model named ``nao`` with 22 hinges and 22 position actuators in Table 1.1's order.
    """
    config = config or WalkerConfig()
    root = mjcf.RootElement(model="nao")
    root.compiler.angle = "radian"
    set_physics_options(root, config)
    root.default.joint.armature = config.armature
    root.default.joint.damping = 0.0
    root.default.geom.contype = ROBOT_CONTYPE
    root.default.geom.conaffinity = ROBOT_CONAFFINITY
    root.default.geom.friction = [config.friction, 0.005, 0.0001]
    root.default.geom.rgba = [0.85, 0.85, 0.85, 1]
    torso = root.worldbody.add("body", name="torso")
    torso.add("geom", name="torso_geom", type="box", size=[0.05, 0.05, 0.09], mass=1.2171)
    torso.add("site", name="torso_site", size=[0.01])
    neck = torso.add("body", name="neck", pos=[0, 0, 0.09])
    _hinge(neck, "HEAD1", (0, 0, 1))
    neck.add("geom", name="neck_geom", type="capsule", size=[0.015, 0.04], mass=0.05)
    head = neck.add("body", name="head", pos=[0, 0, 0.065])
    _hinge(head, "HEAD2", (1, 0, 0), pos=(0, 0, -0.005))
    head.add("geom", name="head_geom", type="sphere", size=[0.065], mass=0.35)
    head.add("geom", name="eye_geom", type="sphere", size=[0.012], pos=[0, 0.06, 0.01],
             mass=1e-6, contype=0, conaffinity=0, rgba=[0.1, 0.1, 0.1, 1])
    for side in ("L", "R"):
        _add_arm(torso, side)
        _add_leg(torso, side, config)
    gain = config.servo_gain
    for name in JOINT_NAMES:
        lo, hi = np.deg2rad(JOINT_RANGES_DEG[name])
        root.actuator.add("position", name=name, joint=name, kp=gain * SERVO_GAMMA, kv=gain,
                          ctrlrange=[lo, hi], ctrllimited=True,
                          forcerange=[-TORQUE_LIMIT, TORQUE_LIMIT], forcelimited=True)
    return root


def standalone(config: WalkerConfig | None = None) -> mjcf.RootElement:
    """The robot on a floor with a free joint: the model the unit tests and reports use."""
    arena = mjcf.RootElement(model="standalone")
    arena.compiler.angle = "radian"
    cfg = config or WalkerConfig()
    set_physics_options(arena, cfg)
    arena.worldbody.add("geom", name="floor", type="plane", size=[10, 10, 0.1],
                        contype=WORLD_CONTYPE, conaffinity=WORLD_CONAFFINITY,
                        friction=[cfg.friction, 0.005, 0.0001])
    arena.worldbody.add("light", pos=[0, 0, 4], dir=[0, 0, -1])
    frame = arena.attach(build_walker(cfg))
    frame.add("freejoint")
    return arena


def joint_qpos_indices(model: mujoco.MjModel, prefix: str = "nao/") -> np.ndarray:
    """Qpos addresses of the 22 hinges in Table 1.1's order."""
    return np.array([model.joint(prefix + n).qposadr[0] for n in JOINT_NAMES])


def joint_dof_indices(model: mujoco.MjModel, prefix: str = "nao/") -> np.ndarray:
    """Qvel addresses of the 22 hinges in Table 1.1's order."""
    return np.array([model.joint(prefix + n).dofadr[0] for n in JOINT_NAMES])


def root_qpos_index(model: mujoco.MjModel) -> int:
    """Qpos address of the walker's free joint (the model's only one)."""
    free = np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_FREE)
    if len(free) != 1:
        raise ValueError(f"expected exactly one free joint, found {len(free)}")
    return int(model.jnt_qposadr[free[0]])


def actuator_indices(model: mujoco.MjModel, prefix: str = "nao/") -> np.ndarray:
    """Actuator ids of the 22 motors in Table 1.1's order."""
    return np.array([model.actuator(prefix + n).id for n in JOINT_NAMES])


def servo_torque(gain: float, target: np.ndarray, angle: np.ndarray,
                 velocity: np.ndarray) -> np.ndarray:
    """The torque of eq. 1.2's velocity servo: K(γ(α_d − α) − α̇), capped at ±10 N·m."""
    return np.clip(gain * (SERVO_GAMMA * (target - angle) - velocity), -TORQUE_LIMIT,
                   TORQUE_LIMIT)


def yaw_quat(heading: float) -> np.ndarray:
    """The quaternion (w, x, y, z) of a rotation by ``heading`` about z (0 faces +y)."""
    return np.array([math.cos(heading / 2), 0.0, 0.0, math.sin(heading / 2)])


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of two (w, x, y, z) quaternions."""
    out = np.empty(4)
    mujoco.mju_mulQuat(out, np.asarray(a, float), np.asarray(b, float))
    return out


def place_standing(model: mujoco.MjModel, data: mujoco.MjData, angles: np.ndarray,
                   xy: tuple[float, float], heading: float, prefix: str = "nao/") -> None:
    """Sets the robot still at ``xy`` facing ``heading`` with its joints at ``angles``.

    The torso is pitched so that the feet are level (by the legs' summed pitch angles) and lifted
    so that the lowest sole corner is 1 mm above the floor.

    Args:
        model: a model containing the walker under ``prefix`` with a free joint ``root``.
        data: its data; qpos, qvel and ctrl are overwritten.
        angles: the 22 joint angles (rad) in Table 1.1's order; also written to ``ctrl``.
        xy: the torso's field position (m).
        heading: rad, counter-clockwise, 0 facing +y.
        prefix: the walker's name prefix in ``model``.
    """
    angles = np.asarray(angles, float)
    if angles.shape != (len(JOINT_NAMES),):
        raise ValueError(f"angles must have shape (22,), got {angles.shape}")
    mujoco.mj_resetData(model, data)
    qadr = joint_qpos_indices(model, prefix)
    data.qpos[qadr] = angles
    i = {n: k for k, n in enumerate(JOINT_NAMES)}
    pitch = np.mean([angles[i[f"{s}LEG2"]] + angles[i[f"{s}LEG4"]] + angles[i[f"{s}LEG5"]]
                     for s in "LR"])
    tilt = np.array([math.cos(-pitch / 2), math.sin(-pitch / 2), 0.0, 0.0])
    root = root_qpos_index(model)
    data.qpos[root:root + 3] = [xy[0], xy[1], 1.0]
    data.qpos[root + 3:root + 7] = quat_mul(yaw_quat(heading), tilt)
    mujoco.mj_kinematics(model, data)
    lowest = min(_lowest_corner(model, data, prefix + f"{s}foot_geom") for s in "LR")
    data.qpos[root + 2] += 0.001 - lowest
    data.ctrl[actuator_indices(model, prefix)] = angles
    mujoco.mj_forward(model, data)


def _lowest_corner(model: mujoco.MjModel, data: mujoco.MjData, geom: str) -> float:
    """The lowest z of a box geom's eight corners."""
    g = model.geom(geom).id
    half = model.geom_size[g]
    up = data.geom_xmat[g][6:9]  # the rotation's last row: each local axis's world z
    z = data.geom_xpos[g][2]
    return float(min(z + exact.dot3_fma((sx * half[0], sy * half[1], sz * half[2]), up)
                     for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)))
