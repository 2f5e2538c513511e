"""The sinusoidal gait of thesis §1.3.4: eq. 1.1 with Tables 1.2 and 1.3.

Each joint's desired angle is a sum of sinusoids (eq. 1.1),
``α_d(t) = Σ_j A_j sin(2π t / T_j + φ_j) + C_j``. An in-place stepping pattern (Table 1.2) is
overlaid with a directional pattern (Table 1.3); the right leg uses the same parameters with a
phase offset of π. The leg joints are numbered 1–6 within a leg as in Table 1.1 (LEG1–LEG6):
1 hip yaw-pitch, 2 hip pitch, 3 hip roll, 4 knee, 5 ankle pitch, 6 ankle roll. Joints the tables
do not mention hold a fixed pose (:data:`REST_POSE_DEG`; arms hanging down at −90°, as in the
thesis's Fig. 1.2 percept).

Two parameter sets are selectable by name: ``'literal'`` (the thesis's numbers) and
``'calibrated'`` (scales and offsets found by the ``field3d-calibration-*`` measurements).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hrl.core import checks, exact
from hrl.envs.field3d.walker import JOINT_NAMES

#: The four directional gaits, in the order of the field task's actions (0..3).
GAIT_NAMES: tuple[str, ...] = ("forward", "backward", "left", "right")
#: Length of one primitive option (s), §2.3.2.
OPTION_DURATION = 2.0

#: One term of eq. 1.1 for one joint: (joint number in the leg, A in deg, T in s, φ in rad, C
#: in deg).
Term = tuple[int, float, float, float, float]

#: Table 1.2: the in-place stepping pattern (left leg).
STEPPING_TABLE: tuple[Term, ...] = (
    (2, 4.0, 0.5, 0.0, 60.0),
    (4, -8.0, 0.5, 0.0, -50.0),
    (5, 4.0, 0.5, 0.0, 18.0),
)
#: Table 1.3 (a)–(d): the directional overlays (left leg).
DIRECTION_TABLES: dict[str, tuple[Term, ...]] = {
    "forward": ((2, -4.0, 0.5, np.pi / 2, 0.0), (5, -4.0, 0.5, np.pi / 2, 0.0)),
    "backward": ((2, 4.0, 0.5, np.pi / 2, 0.0), (5, 4.0, 0.5, np.pi / 2, 0.0)),
    "left": ((3, -4.0, 0.5, np.pi / 2, 0.0), (6, 4.0, 0.5, np.pi / 2, 0.0)),
    "right": ((3, 4.0, 0.5, np.pi / 2, 0.0), (6, -4.0, 0.5, np.pi / 2, 0.0)),
}
#: Phase offset of the right leg (rad).
RIGHT_LEG_PHASE = np.pi
#: The fixed angles (deg) of joints no table mentions.
REST_POSE_DEG: dict[str, float] = {"LARM1": -90.0, "RARM1": -90.0}


@dataclasses.dataclass(frozen=True)
class GaitParameters:
    """How the tables are scaled: all ones and the table's offsets reproduce the thesis."""

    step_scale: float = 1.0
    """Factor on the amplitudes of the stepping pattern (Table 1.2)."""
    sagittal_scale: float = 1.0
    """Factor on the amplitudes of the forward and backward overlays (Table 1.3 a, b)."""
    lateral_scale: float = 1.0
    """Factor on the amplitudes of the left and right overlays (Table 1.3 c, d)."""
    hip_pitch_offset: float = 60.0
    """C of joint 2, hip pitch, in degrees (Table 1.2: 60)."""
    lateral_hip_pitch_offset: float | None = None
    """C of hip pitch (deg) during the sideways gaits; None: the same as ``hip_pitch_offset``.
    With the thesis's 60° the torso leans 28° forward, which tilts the hip-roll axis so that the
    sideways sway also yaws the robot (it turns ~60° per option); a more upright torso does not."""
    turn_overlay: float = 0.0
    """Amplitude A (deg) of an extra hip yaw-pitch (joint 1) term ``A sin(ωt + φ) − |A|`` in the
    sideways gaits (offset so that it stays inside the joint's −90..1° range), which twists the
    feet against the sideways gaits' drift in heading; 0 in the thesis. The left gait uses A,
    the right gait −A."""
    turn_phase: float = np.pi / 2
    """Phase (rad) of the hip yaw-pitch overlay, like Table 1.3's φ."""

    def __post_init__(self):
        for field in ("step_scale", "sagittal_scale", "lateral_scale", "hip_pitch_offset",
                      "turn_overlay", "turn_phase"):
            checks.number("GaitParameters", field, getattr(self, field))
        if self.lateral_hip_pitch_offset is not None:
            checks.number("GaitParameters", "lateral_hip_pitch_offset",
                          self.lateral_hip_pitch_offset)


#: Named parameter sets. 'calibrated' is the result of the calibration search
#: (the ``field3d-calibration-*`` measurements; a test checks the chain of their choices).
GAIT_PRESETS: dict[str, GaitParameters] = {
    "literal": GaitParameters(),
    "calibrated": GaitParameters(step_scale=2.5, sagittal_scale=3.0, lateral_scale=5.0,
                                 lateral_hip_pitch_offset=36.0),
}


def gait_parameters(name: str) -> GaitParameters:
    """The named parameter set ('literal' or 'calibrated')."""
    if name not in GAIT_PRESETS:
        raise ValueError(f"unknown gait parameter set {name!r}; expected one of "
                         f"{list(GAIT_PRESETS)}")
    return GAIT_PRESETS[name]


def check_gait(gait: str) -> str:
    """Returns ``gait`` if it names one of the four gaits, else raises ValueError."""
    if gait not in GAIT_NAMES:
        raise ValueError(f"unknown gait {gait!r}; expected one of {list(GAIT_NAMES)}")
    return gait


def sinusoid(t: np.ndarray, amplitude: float, period: float, phase: float,
             offset: float) -> np.ndarray:
    """One term of eq. 1.1: ``A sin(2π t / T + φ) + C``."""
    return amplitude * exact.sin(2.0 * np.pi * np.asarray(t, float) / period + phase) + offset


def leg_terms(gait: str, params: GaitParameters = GaitParameters()) -> tuple[Term, ...]:
    """The left leg's eq. 1.1 terms for ``gait``: stepping plus overlay, scaled by ``params``."""
    check_gait(gait)
    terms = []
    lateral = gait in ("left", "right")
    for joint, a, period, phase, c in STEPPING_TABLE:
        if joint == 2:
            c = params.hip_pitch_offset
            if lateral and params.lateral_hip_pitch_offset is not None:
                c = params.lateral_hip_pitch_offset
        terms.append((joint, a * params.step_scale, period, phase, c))
    scale = params.sagittal_scale if gait in ("forward", "backward") else params.lateral_scale
    for joint, a, period, phase, c in DIRECTION_TABLES[gait]:
        terms.append((joint, a * scale, period, phase, c))
    if params.turn_overlay and lateral:
        sign = 1.0 if gait == "left" else -1.0
        a = sign * params.turn_overlay
        terms.append((1, a, 0.5, params.turn_phase, -abs(a)))
    return tuple(terms)


def joint_targets_deg(t: np.ndarray, gait: str,
                      params: GaitParameters = GaitParameters()) -> np.ndarray:
    """Desired angles of all 22 joints (deg) at times ``t`` (s), by eq. 1.1.

    Args:
        t: times since the start of the option, any shape ``S``.
        gait: one of :data:`GAIT_NAMES`.
        params: the table scales; the thesis's values by default.

    Returns:
        Array of shape ``S + (22,)`` in Table 1.1's joint order.
    """
    t = np.asarray(t, float)
    out = np.zeros(t.shape + (len(JOINT_NAMES),))
    index = {name: k for k, name in enumerate(JOINT_NAMES)}
    for name, angle in REST_POSE_DEG.items():
        out[..., index[name]] = angle
    for joint, a, period, phase, c in leg_terms(gait, params):
        out[..., index[f"LLEG{joint}"]] += sinusoid(t, a, period, phase, c)
        out[..., index[f"RLEG{joint}"]] += sinusoid(t, a, period, phase + RIGHT_LEG_PHASE, c)
    return out


def stance_deg(params: GaitParameters = GaitParameters()) -> np.ndarray:
    """The pose the gait oscillates about (every C of eq. 1.1), in degrees."""
    out = np.zeros(len(JOINT_NAMES))
    index = {name: k for k, name in enumerate(JOINT_NAMES)}
    for name, angle in REST_POSE_DEG.items():
        out[index[name]] = angle
    for joint, _, _, _, c in leg_terms("forward", params):
        out[index[f"LLEG{joint}"]] += c
        out[index[f"RLEG{joint}"]] += c
    return out


def option_controls(gait: str, params: GaitParameters, timestep: float,
                    duration: float = OPTION_DURATION) -> np.ndarray:
    """Position targets (rad) for every physics step of one option, shape ``(n_steps, 22)``.

    Step ``k`` applies the target at time ``k·timestep`` from the option's start.
    """
    if not timestep > 0:
        raise ValueError(f"timestep must be > 0, got {timestep}")
    n = int(round(duration / timestep))
    return np.deg2rad(joint_targets_deg(np.arange(n) * timestep, gait, params))
