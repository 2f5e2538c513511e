"""Physically simulated stand-up motions from the back and from the front.

The starting point is the published keyframes of the 2008 simulated Nao's stand-ups (a RoboCup
team's own motions, from its later public library; the motion set is named ``'spec'``): joint angles
in degrees at times in seconds, linearly interpolated, the same on both sides, every other joint at
its rest angle (0, shoulder pitch −90°). In our model they fail (the gait report measures them,
``spec_standup_*``): from the front the legs tuck with the ankles at 0°, so the robot kneels on its
toes and tips back onto its face when the arms let go; from the back the arm swing sits the torso up
for a moment but nothing brings the centre of mass over the feet.

What the field task runs instead (``'adapted'``, the default; ``'spec'`` stays selectable):

- **from the front**: the published front keyframes with one change, found by watching renders and
  checked by a small grid (the ``field3d-standup-front-grid`` measurement): the ankles pitch to +45°
  while the legs tuck, so the soles land flat in the wide squat and the robot rises over its
  feet;
- **from the back**: first roll over onto the front (:data:`ROLL_PARAMETERS`, found by a seeded
  random search and hill climbs over three asymmetric keyframe poses of the arms and legs,
  the ``field3d-standup-search`` measurement), then the front motion;
  lying tilted to its left, the robot runs the roll's mirror image;
- **from a side**: the roll's second half, which tips the robot face down.

Every motion runs through the same servos as the gait, with the server's 6.14 rad/s velocity
clamp applied once per agent cycle (:func:`hrl.envs.field3d.sim.run_clamped`); then the robot
blends into the gait's stance and holds it. A stand-up succeeds when, after the hold, the torso
tilts less than :data:`UPRIGHT_TILT_DEG` and its centre is higher than :data:`MIN_HEIGHT`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import mujoco
import numpy as np

from hrl.envs.field3d import sim, walker
from hrl.envs.field3d.walker import JOINT_NAMES

#: Keyframes of one joint: (time s, angle deg), linearly interpolated, held outside their span.
Keyframes = tuple[tuple[float, float], ...]
#: A motion: keyframes per joint. A key without a side letter ("LEG2") drives both sides with
#: the same angle; a key with one ("LLEG2") drives that joint only. Other joints rest.
Motion = dict[str, Keyframes]

#: The rest pose of joints a motion does not list (deg): arms hanging, everything else at 0.
REST_DEG: dict[str, float] = {"LARM1": -90.0, "RARM1": -90.0}

#: The published keyframes from the back (lying face up; 4 s).
SPEC_FROM_BACK: Motion = {
    "ARM1": ((0.0, -90.0), (0.4, -90.0), (0.8, 90.0), (0.95, 90.0), (1.0, -90.0)),
    "LEG1": ((0.0, 0.0), (0.4, 0.0), (0.8, -89.0), (2.5, -89.0), (3.5, 0.0)),
    "LEG2": ((0.0, 0.0), (0.4, 0.0), (0.8, 89.0), (2.5, 89.0), (3.5, 35.0)),
    "LEG4": ((0.0, 0.0), (0.9, 0.0), (1.0, -129.0), (2.5, -129.0), (3.5, -50.0)),
    "LEG5": ((0.0, 0.0), (2.5, 0.0), (3.5, 25.0)),
}
#: The published keyframes from the front (lying face down; 3.5 s).
SPEC_FROM_FRONT: Motion = {
    "ARM1": ((0.0, -90.0), (0.4, -90.0), (0.6, 0.0), (1.5, 0.0), (2.0, -90.0)),
    "LEG1": ((0.0, 0.0), (0.6, 0.0), (0.7, -89.0), (2.5, -89.0), (3.5, 0.0)),
    "LEG2": ((0.0, 0.0), (0.6, 0.0), (0.7, 89.0), (2.5, 89.0), (3.5, 35.0)),
    "LEG4": ((0.0, 0.0), (0.6, 0.0), (0.7, -129.0), (2.5, -129.0), (3.5, -50.0)),
    "LEG5": ((0.0, 0.0), (2.5, 0.0), (3.5, 25.0)),
}
#: The ankle pitch (deg) during the front motion's tuck (the published: 0).
FRONT_TUCK_ANKLE = 45.0
#: Ours from the front: the published one, the ankles at +45° during the tuck, ending in the
#: stance.
FROM_FRONT: Motion = {
    **SPEC_FROM_FRONT,
    "LEG2": SPEC_FROM_FRONT["LEG2"] + ((4.0, 60.0),),
    "LEG4": SPEC_FROM_FRONT["LEG4"] + ((4.0, -50.0),),
    "LEG5": ((0.0, 0.0), (0.6, 0.0), (0.7, FRONT_TUCK_ANKLE), (2.5, FRONT_TUCK_ANKLE),
             (3.5, 25.0), (4.0, 18.0)),
}
#: Ours from the back: a roll onto the front (:func:`roll_motion` of :data:`ROLL_PARAMETERS`).
#: The joints it moves, each side on its own:
ROLL_JOINTS: tuple[str, ...] = ("LARM1", "LARM2", "RARM1", "RARM2", "LLEG1", "LLEG2", "LLEG3",
                                "LLEG4", "RLEG1", "RLEG2", "RLEG3", "RLEG4")
#: The roll's keyframe poses (deg) a, b, c and its timing (s): reach a at t1, b after t2 more,
#: c after t3 more, back to rest after t4 more; hold 0.5 s. Found by the
#: ``field3d-standup-search`` measurement (a test checks that its last stage's best agrees).
ROLL_PARAMETERS: dict[str, float] = {
    "a_LARM1": 101.8242430919384,
    "a_LARM2": 77.18186035139006,
    "a_RARM1": -117.9124980342743,
    "a_RARM2": -38.999324337060365,
    "a_LLEG1": -36.25743002368298,
    "a_LLEG2": 29.41120726736016,
    "a_LLEG3": 42.36658159988515,
    "a_LLEG4": -130.0,
    "a_RLEG1": -90.0,
    "a_RLEG2": 53.2592366673424,
    "a_RLEG3": -15.081483107534675,
    "a_RLEG4": -27.202095851328924,
    "b_LARM1": -1.2726130974307353,
    "b_LARM2": 87.1727413313791,
    "b_RARM1": 63.13496714151674,
    "b_RARM2": -5.9319243276694005,
    "b_LLEG1": -81.84469186335488,
    "b_LLEG2": -18.73146336111847,
    "b_LLEG3": 37.957278993265334,
    "b_LLEG4": -130.0,
    "b_RLEG1": -20.667692073182238,
    "b_RLEG2": -13.041116817214263,
    "b_RLEG3": 22.663917973371056,
    "b_RLEG4": -28.210641561617756,
    "t1": 0.7220906299138322,
    "t2": 0.6871227543355254,
    "t3": 0.8055762289626771,
    "c_LARM1": -15.992008189462105,
    "c_RARM1": 37.251794132348586,
    "c_LARM2": 1.6513171352628735,
    "c_RARM2": 1.0,
    "c_LLEG1": -4.629032874255847,
    "c_RLEG1": 1.0,
    "c_LLEG2": 85.95023948042686,
    "c_RLEG2": -18.498095504815055,
    "c_LLEG3": 33.73963560674073,
    "c_RLEG3": 10.299301967865421,
    "c_LLEG4": -110.7326242903858,
    "c_RLEG4": -70.3705334911883,
    "t4": 0.32420455333544923,
}

#: Seconds the robot lies relaxed (rest pose) before a motion, so that a fall comes to rest.
LYING_SETTLE = 1.0
#: Length of the front motion (s): its last keyframe at 4.0 s (the published one's at 3.5 s).
MOTION_DURATION = 4.0
#: Time (s) to blend from the motion's last pose into the gait's stance.
BLEND_DURATION = 0.5
#: Time (s) the stance is held before success is judged.
HOLD_DURATION = 0.5
#: Torso tilt (deg) under which a stand-up counts as a success (the stance leans ~28°).
UPRIGHT_TILT_DEG = 40.0
#: Torso centre height (m) over which a stand-up counts as a success (standing: ~0.34 m).
MIN_HEIGHT = 0.28
#: Stand-up attempts before giving up (the field task then puts the robot on its feet).
MAX_ATTEMPTS = 3


def roll_motion(params: dict[str, float]) -> tuple[Motion, float]:
    """The roll-over motion of keyframe poses a, b, c (deg) and timing t1..t4 (s); its length."""
    t1 = params["t1"]
    t2 = t1 + params["t2"]
    t3 = t2 + params["t3"]
    t4 = t3 + params["t4"]
    motion: Motion = {}
    for joint in ROLL_JOINTS:
        rest = REST_DEG.get(joint, 0.0)
        motion[joint] = ((0.0, rest), (t1, params[f"a_{joint}"]), (t2, params[f"b_{joint}"]),
                         (t3, params[f"c_{joint}"]), (t4, rest))
    return motion, t4 + 0.5


def roll_tail(params: dict[str, float]) -> tuple[Motion, float]:
    """The roll's second half (from pose b on), which turns a robot lying on its side face down."""
    motion, length = roll_motion(params)
    start = params["t1"] + params["t2"]
    tail = {j: tuple((t - start, a) for t, a in keys if t >= start) for j, keys in motion.items()}
    return tail, length - start


#: How the adapted set turns the robot face down: from the back, from a side.
TURNS: dict[str, tuple[Motion, float]] = {
    "back": roll_motion(ROLL_PARAMETERS), "side": roll_tail(ROLL_PARAMETERS),
}
#: Turn-overs per attempt before it counts as failed.
MAX_TURNS = 5
#: |vertical component of the torso's forward axis| under which it lies on a side.
SIDE_FORWARD_Z = 0.5

#: Named motions.
MOTION_SETS: dict[str, dict[str, Motion]] = {
    "adapted": {"front": FROM_FRONT},
    "spec": {"back": SPEC_FROM_BACK, "front": SPEC_FROM_FRONT},
}

#: Joints whose angle changes sign between the sides in a mirror image (their axes or ranges are
#: mirrored): shoulder roll, elbow, hip roll, ankle roll, and the head's yaw.
MIRROR_NEGATED: frozenset[str] = frozenset({"ARM2", "ARM4", "LEG3", "LEG6", "HEAD1"})


def mirror_motion(motion: Motion) -> Motion:
    """The left-right mirror image of ``motion``: sided keys swap sides, mirrored joints negate."""
    out: Motion = {}
    for joint, keys in motion.items():
        if joint[0] in "LR" and joint[1:] in {n[1:] for n in JOINT_NAMES}:
            base, target = joint[1:], ("R" if joint[0] == "L" else "L") + joint[1:]
        else:
            base = target = joint
        sign = -1.0 if base in MIRROR_NEGATED else 1.0
        out[target] = tuple((t, sign * a if sign < 0 else a) for t, a in keys)
    return out


def check_side(side: str) -> str:
    """Returns ``side`` if it is 'back' or 'front', else raises ValueError."""
    if side not in ("back", "front"):
        raise ValueError(f"unknown stand-up side {side!r}; expected 'back' or 'front'")
    return side


def check_motion_set(name: str) -> str:
    """Returns ``name`` if it names a motion set ('adapted' or 'spec'), else raises ValueError."""
    if name not in MOTION_SETS:
        raise ValueError(f"unknown stand-up motion set {name!r}; expected one of "
                         f"{list(MOTION_SETS)}")
    return name


def keyframe_angles_deg(t: np.ndarray, motion: Motion | str) -> np.ndarray:
    """The motion's 22 joint angles (deg) at times ``t``; shape ``t.shape + (22,)``.

    Args:
        t: times (s) from the motion's start.
        motion: a :data:`Motion`, or 'back' / 'front' for the published keyframes.
    """
    if isinstance(motion, str):
        motion = MOTION_SETS["spec"][check_side(motion)]
    t = np.asarray(t, float)
    out = np.zeros(t.shape + (len(JOINT_NAMES),))
    index = {name: k for k, name in enumerate(JOINT_NAMES)}
    for name, angle in REST_DEG.items():
        out[..., index[name]] = angle
    for joint, keys in motion.items():
        times, angles = zip(*keys, strict=True)
        values = np.interp(t, times, angles)
        for name in ((joint,) if joint in index else (f"L{joint}", f"R{joint}")):
            out[..., index[name]] = values
    return out


def motion_targets(motion: Motion, duration: float, timestep: float) -> np.ndarray:
    """Targets (rad) for every physics step of ``duration`` seconds of ``motion``."""
    n = int(round(duration / timestep))
    return np.deg2rad(keyframe_angles_deg(np.arange(n) * timestep, motion))


def standup_controls(motion: Motion, stance_deg: np.ndarray, timestep: float,
                     duration: float = MOTION_DURATION) -> np.ndarray:
    """Targets (rad): the motion, the blend into ``stance_deg`` and the hold."""
    motion_part = np.rad2deg(motion_targets(motion, duration, timestep))
    n_blend = int(round(BLEND_DURATION / timestep))
    w = (np.arange(1, n_blend + 1) / n_blend)[:, None]
    stance = np.asarray(stance_deg, float)[None]
    blend = (1 - w) * motion_part[-1] + w * stance
    hold = np.repeat(stance, int(round(HOLD_DURATION / timestep)), axis=0)
    return np.deg2rad(np.concatenate([motion_part, blend, hold]))


def rest_targets(duration: float, timestep: float) -> np.ndarray:
    """Targets (rad) holding the rest pose for ``duration`` seconds."""
    return motion_targets({}, duration, timestep)


def lying_side(forward_z: float) -> str:
    """'back' when the torso's forward axis points up (face up), else 'front'."""
    return "back" if forward_z > 0 else "front"


def lying_pose(model: mujoco.MjModel, data: mujoco.MjData, prefix: str = "nao/") -> str:
    """'back', 'front' or 'side': by the vertical component of the torso's forward axis."""
    forward_z = torso_forward_z(model, data, prefix)
    if abs(forward_z) < SIDE_FORWARD_Z:
        return "side"
    return lying_side(forward_z)


def torso_forward_z(model: mujoco.MjModel, data: mujoco.MjData, prefix: str = "nao/") -> float:
    """Vertical component of the torso's forward axis (> 0: lying on its back)."""
    return float(data.xmat[model.body(prefix + "torso").id].reshape(3, 3)[2, 1])


def torso_right_z(model: mujoco.MjModel, data: mujoco.MjData, prefix: str = "nao/") -> float:
    """Vertical component of the torso's right axis (> 0: tilted onto its left side)."""
    return float(data.xmat[model.body(prefix + "torso").id].reshape(3, 3)[2, 0])


def is_upright(model: mujoco.MjModel, data: mujoco.MjData) -> bool:
    """Whether the torso stands: tilt under :data:`UPRIGHT_TILT_DEG`, centre over MIN_HEIGHT."""
    root = walker.root_qpos_index(model)
    _, _, _, tilt = sim.torso_pose(data.qpos, root)
    return bool(tilt < np.deg2rad(UPRIGHT_TILT_DEG) and data.qpos[root + 2] > MIN_HEIGHT)


@dataclasses.dataclass(frozen=True)
class StandupResult:
    """What one stand-up attempt did."""

    side: str
    """'back', 'side' or 'front': how the robot lay when the attempt began."""
    success: bool
    """Whether it stood at the end."""
    seconds: float
    """Simulated seconds the attempt took (lying still, motions, blend and hold)."""
    turns: int
    """Roll-overs run before the front motion (adapted set only)."""


def get_up(model: mujoco.MjModel, data: mujoco.MjData, stance_deg: np.ndarray,
           motion_set: str = "adapted", prefix: str = "nao/",
           on_step: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None,
           every: float = 0.5) -> StandupResult:
    """One physically simulated stand-up attempt from wherever the robot lies.

    Lies relaxed for :data:`LYING_SETTLE` s, then reads how it lies (:func:`lying_pose`). With
    the adapted set it turns over until it lies face down, at most :data:`MAX_TURNS` times: from
    the back by the roll, from a side by the roll's second half (either mirrored so that it
    turns over the side it leans to); then the front motion, the blend into the stance and the
    hold. With the ``'spec'`` set it runs the published motion for the side it lies on (face up
    or not).

    Args:
        model: a model containing the walker under ``prefix`` with a free joint.
        data: its state; advanced in place.
        stance_deg: the gait's stance (22 angles, deg) to end in.
        motion_set: 'adapted' (ours) or 'spec' (the published keyframes).
        prefix: the walker's name prefix.
        on_step: if given, called with (model, data) at the start and every ``every`` seconds
            (e.g. to render a filmstrip); it must not change the state.
        every: seconds between calls of ``on_step``.
    """
    check_motion_set(motion_set)
    steps = [0]
    interval = max(1, int(round(every / model.opt.timestep)))

    def tick() -> None:
        steps[0] += 1
        if steps[0] % interval == 0:
            on_step(model, data)

    hook = tick if on_step is not None else None
    if on_step is not None:
        on_step(model, data)
    motions = MOTION_SETS[motion_set]
    dt = float(model.opt.timestep)
    actuators = walker.actuator_indices(model, prefix)
    qadr = walker.joint_qpos_indices(model, prefix)
    settle = rest_targets(LYING_SETTLE, dt)
    sim.run_clamped(model, data, settle, actuators, qadr, on_step=hook)
    seconds = len(settle) * dt
    first = lying_pose(model, data, prefix)
    turns = 0
    if motion_set == "spec":
        motion = motions[lying_side(torso_forward_z(model, data, prefix))]
    else:
        pose = first
        stuck = False
        while pose != "front":
            if turns == MAX_TURNS:
                return StandupResult(first, False, seconds, turns)
            turn, length = TURNS[pose]
            if (torso_right_z(model, data, prefix) > 0) != stuck:
                turn = mirror_motion(turn)
            targets = motion_targets(turn, length, dt)
            sim.run_clamped(model, data, targets, actuators, qadr, on_step=hook)
            seconds += len(targets) * dt
            turns += 1
            before, pose = pose, lying_pose(model, data, prefix)
            # A turn that left the robot lying as it was: the next goes the other way round.
            stuck = pose == before and not stuck
        motion = motions["front"]
    controls = standup_controls(motion, stance_deg, dt)
    sim.run_clamped(model, data, controls, actuators, qadr, on_step=hook)
    seconds += len(controls) * dt
    return StandupResult(first, is_upright(model, data), seconds, turns)


def drop_lying(model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator, side: str,
               stance_deg: np.ndarray, xy: tuple[float, float] = (0.0, 0.0),
               prefix: str = "nao/") -> None:
    """Drops the robot on its back, front or a side in a random pose (a stand-up trial's start).

    The torso is pitched 60–100° towards ``side`` and rolled up to ±0.3 rad sideways ('back',
    'front'; for 'side' rolled 60–100° to a random side and pitched up to ±0.3 rad), turned to
    a random heading, 0.2 m above the floor at ``xy``, with every joint at the stance ±15°
    (uniform); it falls for 1 s holding that pose, then relaxes into the rest pose for 0.5 s.
    """
    if side != "side":
        check_side(side)
    mujoco.mj_resetData(model, data)
    root = walker.root_qpos_index(model)
    actuators = walker.actuator_indices(model, prefix)
    qadr = walker.joint_qpos_indices(model, prefix)
    if side == "side":
        roll = rng.uniform(np.deg2rad(60), np.deg2rad(100)) * rng.choice([-1.0, 1.0])
        pitch = rng.uniform(-0.3, 0.3)
    else:
        pitch = rng.uniform(np.deg2rad(60), np.deg2rad(100)) * (1 if side == "back" else -1)
        roll = rng.uniform(-0.3, 0.3)
    tip = np.array([math.cos(pitch / 2), math.sin(pitch / 2), 0, 0])
    lean = np.array([math.cos(roll / 2), 0, math.sin(roll / 2), 0])
    quat = walker.quat_mul(walker.yaw_quat(rng.uniform(-np.pi, np.pi)),
                           walker.quat_mul(tip, lean))
    data.qpos[root:root + 3] = [xy[0], xy[1], 0.2]
    data.qpos[root + 3:root + 7] = quat
    pose = np.deg2rad(np.asarray(stance_deg, float) + rng.uniform(-15, 15, len(JOINT_NAMES)))
    data.qpos[qadr] = pose
    data.ctrl[actuators] = pose
    mujoco.mj_forward(model, data)
    dt = model.opt.timestep
    mujoco.mj_step(model, data, int(1.0 / dt))
    data.ctrl[actuators] = rest_targets(dt, dt)[0]
    mujoco.mj_step(model, data, int(0.5 / dt))
