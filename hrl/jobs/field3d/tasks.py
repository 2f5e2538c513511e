"""The humanoid's measurements, run, cached and checked by the engine like experiments.

Each is a :class:`hrl.registry.Measurement`: a frozen task whose units the runner
computes independently (in parallel, resuming, with manifests), under ``data/NAME/``. A task
holds every setting that determines its numbers; a unit's rows are the same on every run but
for the columns that measure time (``seconds``, ``cpu_seconds``). Every stand, option,
stand-up and recovery goes through :class:`hrl.envs.field3d.body.Body`; chapter 1 summarises
the raw rows (:mod:`hrl.analysis.ch1`).

The calibration's stages and the roll's search are sequential: a later stage starts from an
earlier one's choice. That choice is frozen in the later stage's task (the values the earlier
stage chose, which the presets of ``walker.py``, ``gait.py`` and ``standup.py`` hold), so that
every stage's units are independent; a test reads the cached stages and checks the chain.
"""

from __future__ import annotations

import dataclasses
import itertools
import time

import mujoco
import numpy as np
import pandas as pd

from hrl.core import checks
from hrl.envs.field3d import gait as gait_lib
from hrl.envs.field3d import sim, standup, walker
from hrl.envs.field3d.body import Body
from hrl.jobs.field3d import measure

#: A setting of the body's and the gait's parameters, as (name, value) pairs in a fixed order.
Setting = tuple[tuple[str, float], ...]
#: Grid axes: (parameter, the values it takes), the first varying slowest.
Axes = tuple[tuple[str, tuple[float, ...]], ...]


def split_setting(setting: dict) -> tuple[walker.WalkerConfig, gait_lib.GaitParameters]:
    """The body and gait parameters of a flat setting dict (missing keys keep the defaults)."""
    body_keys = {f.name for f in dataclasses.fields(walker.WalkerConfig)}
    gait_keys = {f.name for f in dataclasses.fields(gait_lib.GaitParameters)}
    unknown = set(setting) - body_keys - gait_keys
    if unknown:
        raise ValueError(f"unknown setting keys {sorted(unknown)}")
    return (walker.WalkerConfig(**{k: v for k, v in setting.items() if k in body_keys}),
            gait_lib.GaitParameters(**{k: v for k, v in setting.items() if k in gait_keys}))


def _check_setting(owner: str, field: str, setting: Setting) -> None:
    """A ValueError unless every value of the (name, value) pairs is a finite number."""
    for name, value in setting:
        checks.number(owner, f"{field} {name}", value)


def _check_axes(owner: str, axes: Axes) -> None:
    """A ValueError unless every value of every axis is a finite number."""
    for name, values in axes:
        checks.sequence(owner, f"axes {name}", values)


def grid(base: Setting, axes: Axes) -> list[dict]:
    """Every setting of ``axes`` over ``base``, the first axis varying slowest.

    A hip yaw-pitch overlay of amplitude 0 has no phase: such settings keep phase 0 only.
    """
    names = [name for name, _ in axes]
    out = []
    for values in itertools.product(*(v for _, v in axes)):
        setting = dict(base, **dict(zip(names, map(float, values), strict=True)))
        if setting.get("turn_overlay", 1.0) == 0.0 and setting.get("turn_phase", 0.0) != 0.0:
            continue
        out.append(setting)
    return out


def _frame(rows: list[dict]) -> pd.DataFrame:
    return pd.DataFrame(rows)


class _Grid:
    """A grid of settings, ``axes`` over ``base``: one unit and one row per setting.

    A grid's ``measure(setting)`` gives the row's values beside the setting's own.
    """

    def settings(self) -> list[dict]:
        """The grid's settings, in unit order."""
        return grid(self.base, self.axes)

    @property
    def units(self) -> int:
        """One unit per setting."""
        return len(self.settings())

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The setting's row."""
        setting = self.settings()[unit]
        return _frame([dict(setting, **self.measure(setting))]), {}


# ----------------------------------------------------------------------------- calibration
#: Seed of every random sequence of the calibration (stage 1 and 2: one sequence shared by all
#: settings; stage 3 and 4 offset it).
CALIBRATION_SEED = 20080701

#: Stage 1's choice (the best of its grid): the body and the forward/backward gaits.
SAGITTAL_CHOICE: Setting = (("step_scale", 2.0), ("sagittal_scale", 4.0),
                            ("hip_pitch_offset", 60.0), ("foot_scale", 1.3), ("servo_gain", 10.0))
#: Stage 2's choice of the sideways gaits (on stage 1's best body).
LATERAL_CHOICE: Setting = (("lateral_scale", 6.0), ("lateral_hip_pitch_offset", 36.0),
                           ("turn_overlay", 0.0), ("turn_phase", 0.0))
#: Stage 1's ten best settings, best first, which stage 3 re-examines.
SAGITTAL_BEST: tuple[Setting, ...] = tuple(
    (("step_scale", s), ("sagittal_scale", a), ("hip_pitch_offset", h), ("foot_scale", f),
     ("servo_gain", k))
    for s, a, h, f, k in ((2.0, 4.0, 60.0, 1.3, 10.0), (4.0, 4.0, 60.0, 1.3, 5.0),
                          (3.0, 3.0, 60.0, 1.3, 10.0), (3.0, 4.0, 60.0, 1.3, 5.0),
                          (2.0, 5.0, 60.0, 1.3, 5.0), (2.0, 3.0, 60.0, 1.3, 10.0),
                          (4.0, 2.0, 60.0, 1.0, 10.0), (4.0, 3.0, 60.0, 1.3, 5.0),
                          (4.0, 2.0, 46.0, 1.3, 10.0), (1.0, 6.0, 60.0, 1.3, 5.0)))
#: Stage 3's choice, around which stage 4 searches.
COMBINED_CHOICE: Setting = (("step_scale", 3.0), ("sagittal_scale", 3.0),
                            ("hip_pitch_offset", 60.0), ("foot_scale", 1.3), ("servo_gain", 10.0),
                            *LATERAL_CHOICE)


@dataclasses.dataclass(frozen=True)
class PairGrid(_Grid):
    """Stages 1 and 2: a grid of settings, each on one seeded random chain of two gaits.

    One row per setting: the setting, its options' statistics for the two gaits
    (:func:`measure.summarise`) and :func:`measure.stage_score`.
    """

    axes: Axes
    """The parameters searched and their values."""
    gaits: tuple[str, str]
    """The two opposite gaits the chain draws from."""
    base: Setting = ()
    """The parameters held fixed (an earlier stage's choice)."""
    seed: int = CALIBRATION_SEED
    """Seed of the chain (the same for every setting)."""
    options: int = 16
    """Options per setting."""

    def __post_init__(self):
        own = "PairGrid"
        _check_axes(own, self.axes)
        _check_setting(own, "base", self.base)
        checks.number(own, "seed", self.seed, low=0, integer=True)
        checks.number(own, "options", self.options, low=1, integer=True)

    def measure(self, setting: dict) -> dict:
        """The setting's statistics and score."""
        rng = np.random.default_rng(self.seed)
        sequence = [self.gaits[i] for i in rng.integers(0, 2, size=self.options)]
        records = measure.chained_options(Body.alone(*split_setting(setting)), sequence)
        summary = measure.summarise(records)
        keep = {k: v for k, v in summary.items()
                if k.split("_")[0] in self.gaits or k == "fall_rate"}
        return dict(keep, score=measure.stage_score(summary, self.gaits))


def long_chains(setting: dict, seeds, options: int, random_heading: bool,
                body: Body | None = None) -> list:
    """Random chains of all four gaits, one per seed; the options' records.

    After a fall the robot is placed on its feet where it lies. ``body``: the robot of
    ``setting`` to walk (a new one by default).
    """
    w = body if body is not None else Body.alone(*split_setting(setting))
    records = []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        heading = float(rng.uniform(-np.pi, np.pi)) if random_heading else 0.0
        records += measure.chained_options(w, measure.random_sequence(rng, options), heading)
    return records


@dataclasses.dataclass(frozen=True)
class CombinedChains:
    """Stage 3: stage 1's best bodies with stage 2's sideways setting, in chains of all gaits.

    One row per body: the setting, its options' statistics and :func:`measure.combined_score`.
    """

    bodies: tuple[Setting, ...] = SAGITTAL_BEST
    """Stage 1's best settings, best first."""
    sideways: Setting = LATERAL_CHOICE
    """Stage 2's sideways setting, added to each."""
    seed: int = CALIBRATION_SEED
    """Chain i starts from seed + 1 + i (facing +y)."""
    chains: int = 3
    """Chains per setting."""
    options: int = 40
    """Options per chain."""

    def __post_init__(self):
        own = "CombinedChains"
        for i, body in enumerate(self.bodies):
            _check_setting(own, f"bodies[{i}]", body)
        _check_setting(own, "sideways", self.sideways)
        checks.number(own, "seed", self.seed, low=0, integer=True)
        checks.number(own, "chains", self.chains, low=1, integer=True)
        checks.number(own, "options", self.options, low=1, integer=True)

    @property
    def units(self) -> int:
        """One unit per body."""
        return len(self.bodies)

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The body's row."""
        setting = dict(self.bodies[unit], **dict(self.sideways))
        seeds = [self.seed + 1 + i for i in range(self.chains)]
        summary = measure.summarise(long_chains(setting, seeds, self.options, False))
        return _frame([dict(setting, **summary, score=measure.combined_score(summary))]), {}


@dataclasses.dataclass(frozen=True)
class LongChainGrid(_Grid):
    """Stage 4 (and its settings at other physics steps): long chains from random headings.

    One row per setting: the setting, its options' statistics and :func:`measure.long_score`.
    """

    axes: Axes
    """The parameters searched and their values."""
    base: Setting = COMBINED_CHOICE
    """The parameters held fixed (stage 3's choice)."""
    seed: int = CALIBRATION_SEED + 100
    """Chain i starts from seed + i, at a heading drawn from it."""
    chains: int = 6
    """Chains per setting."""
    options: int = 50
    """Options per chain."""

    def __post_init__(self):
        own = "LongChainGrid"
        _check_axes(own, self.axes)
        _check_setting(own, "base", self.base)
        checks.number(own, "seed", self.seed, low=0, integer=True)
        checks.number(own, "chains", self.chains, low=1, integer=True)
        checks.number(own, "options", self.options, low=1, integer=True)

    def measure(self, setting: dict) -> dict:
        """The setting's statistics and score."""
        seeds = [self.seed + i for i in range(self.chains)]
        summary = measure.summarise(long_chains(setting, seeds, self.options, True))
        return dict(summary, score=measure.long_score(summary))


#: The calibrated setting: the body's and the gait's presets (at the calibration's 5-ms step).
CALIBRATED: Setting = (("step_scale", 2.5), ("sagittal_scale", 3.0), ("hip_pitch_offset", 60.0),
                       ("foot_scale", 1.3), ("servo_gain", 10.0), ("lateral_scale", 5.0),
                       ("lateral_hip_pitch_offset", 36.0), ("turn_overlay", 0.0),
                       ("turn_phase", 0.0))


@dataclasses.dataclass(frozen=True)
class TimestepCheck:
    """The chosen gait and the stand-ups at several physics steps.

    One row per step: stage 4's chains (the same seeds at every step) and their statistics,
    the share of ``standups`` drops on each side that got up, the simulated seconds of the
    chains as the body's clock counts them (falls end an option early; each chain starts with
    a half-second stance) and the CPU seconds they took (``cpu_seconds``), the model built
    before the clock starts.
    """

    setting: Setting = CALIBRATED
    """The setting checked (the calibration's choice)."""
    timesteps: tuple[float, ...] = (0.005, 1 / 150, 0.008, 0.01)
    """The physics steps (s): the literal body's, the field task's, 8 and 10 ms."""
    seed: int = 500
    """Chain i starts from seed + i; the drops draw from the seed."""
    chains: int = 6
    """Chains per step."""
    options: int = 50
    """Options per chain."""
    standups: int = 10
    """Stand-up attempts per lying side."""

    def __post_init__(self):
        own = "TimestepCheck"
        _check_setting(own, "setting", self.setting)
        checks.sequence(own, "timesteps", self.timesteps, low=0, low_open=True)
        checks.number(own, "seed", self.seed, low=0, integer=True)
        for field in ("chains", "options", "standups"):
            checks.number(own, field, getattr(self, field), low=1, integer=True)

    @property
    def units(self) -> int:
        """One unit per physics step."""
        return len(self.timesteps)

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The step's row."""
        setting = dict(self.setting, timestep=self.timesteps[unit])
        w = Body.alone(*split_setting(setting))
        cpu = time.process_time()
        records = long_chains(setting, [self.seed + i for i in range(self.chains)],
                              self.options, True, w)
        cpu = time.process_time() - cpu
        simulated = w.sim_time
        row = dict(setting, **measure.summarise(records))
        rng = np.random.default_rng(self.seed)
        for side in ("back", "front"):
            ok = 0
            for _ in range(self.standups):
                standup.drop_lying(w.model, w.data, rng, side, w.stance_deg)
                ok += w.get_up().success
            row[f"standup_{side}_success"] = ok / self.standups
        row.update(simulated_seconds=simulated, cpu_seconds=cpu)
        return _frame([row]), {}


# ----------------------------------------------------------------------------- stand-ups
#: Physics step of the stand-up search (s), as in the calibration; the time-step check
#: verifies the stand-ups at the field task's step.
SEARCH_TIMESTEP = 0.005
#: Seed of the lying poses every stand-up search evaluation uses (the same poses throughout).
STANDUP_POSE_SEED = 3
#: The roll search's stages: (name, evaluations, lying poses per evaluation, search seed, the
#: face-down threshold on the torso's forward axis, the motion's form). Stage 'random' draws
#: the first third at random and then hill-climbs; the others hill-climb from the previous
#: stage's best.
ROLL_STAGES: tuple[tuple[str, int, int, int, float, str], ...] = (
    ("random", 400, 4, 0, -0.5, "ab-rest"),
    ("add-tuck", 250, 4, 0, -0.7, "abc"),
    ("add-relax", 200, 4, 0, -0.8, "abc-rest"),
    ("refine", 200, 6, 1, -0.8, "abc-rest"),
)
#: The tuck pose stage 'add-tuck' starts its third pose c from (deg).
ROLL_TUCK: Setting = (
    ("LARM1", 0.0), ("RARM1", 0.0), ("LARM2", 0.0), ("RARM2", 0.0), ("LLEG1", 0.0),
    ("RLEG1", 0.0), ("LLEG2", 90.0), ("RLEG2", 90.0), ("LLEG3", 0.0), ("RLEG3", 0.0),
    ("LLEG4", -130.0), ("RLEG4", -130.0))
#: Every parameter of a roll, as the search's rows hold them (missing in a stage: empty).
ROLL_COLUMNS: tuple[str, ...] = (
    *(f"{p}_{n}" for p in "abc" for n in standup.ROLL_JOINTS), "t1", "t2", "t3", "t4")

#: The best roll of stages 'random', 'add-tuck' and 'add-relax', each the next stage's start
#: (in the order the search made their keys, which its random steps follow).
ROLL_STARTS: tuple[Setting, ...] = (
    (("a_LARM1", 96.23145296916464), ("a_LARM2", 45.53387233663521), ("a_RARM1", -120.0),
     ("a_RARM2", 1.0), ("a_LLEG1", -16.94252331146102), ("a_LLEG2", -25.0),
     ("a_LLEG3", 25.01184768147044), ("a_LLEG4", -81.08164672427118),
     ("a_RLEG1", -82.60797218599153), ("a_RLEG2", 100.0), ("a_RLEG3", -19.262997700333646),
     ("a_RLEG4", 1.0), ("b_LARM1", -0.45552561446256057), ("b_LARM2", 94.75182431101248),
     ("b_RARM1", -32.65756857250426), ("b_RARM2", 1.0), ("b_LLEG1", -74.95783928621569),
     ("b_LLEG2", -19.059692484265653), ("b_LLEG3", 45.0), ("b_LLEG4", -130.0),
     ("b_RLEG1", -18.123513950712216), ("b_RLEG2", 0.8932391323708053),
     ("b_RLEG3", 22.877064128930655), ("b_RLEG4", -60.10864248135714), ("t1", 0.8),
     ("t2", 0.6307876157282084), ("t3", 0.735820509317259)),
    (("a_LARM1", 120.0), ("a_LARM2", 95.0), ("a_RARM1", -120.0),
     ("a_RARM2", -13.019046557814768), ("a_LLEG1", -20.806357844648446),
     ("a_LLEG2", 16.809197884721634), ("a_LLEG3", 38.14941959191988),
     ("a_LLEG4", -118.85936212982828), ("a_RLEG1", -90.0), ("a_RLEG2", 93.25239585308034),
     ("a_RLEG3", -9.040737765232363), ("a_RLEG4", -14.952451231354733),
     ("b_LARM1", -21.591240917151687), ("b_LARM2", 80.83892677080576),
     ("b_RARM1", 71.66435570874005), ("b_RARM2", 1.0), ("b_LLEG1", -56.707292373350995),
     ("b_LLEG2", -25.0), ("b_LLEG3", 45.0), ("b_LLEG4", -130.0), ("b_RLEG1", -33.69196986470359),
     ("b_RLEG2", -3.368126610922652), ("b_RLEG3", 25.0), ("b_RLEG4", -2.010700982760297),
     ("t1", 0.6482983371385089), ("t2", 0.7496282035753773), ("t3", 0.6722499880495931),
     ("c_LARM1", -8.94246534005892), ("c_RARM1", 58.55834776060333),
     ("c_LARM2", 21.15128898075483), ("c_RARM2", -1.071579991710129), ("c_LLEG1", 1.0),
     ("c_RLEG1", -8.131349156397626), ("c_LLEG2", 91.1880441550027),
     ("c_RLEG2", 21.89754303502102), ("c_LLEG3", 5.649575495020971), ("c_RLEG3", 25.0),
     ("c_LLEG4", -129.64201354149662), ("c_RLEG4", -101.42470285102222)),
    (("a_LARM1", 100.74296210716787), ("a_LARM2", 88.11908918668263), ("a_RARM1", -120.0),
     ("a_RARM2", -38.999324337060365), ("a_LLEG1", -32.07987886669687),
     ("a_LLEG2", 29.41120726736016), ("a_LLEG3", 42.36658159988515), ("a_LLEG4", -130.0),
     ("a_RLEG1", -90.0), ("a_RLEG2", 53.2592366673424), ("a_RLEG3", -16.258224191429445),
     ("a_RLEG4", -13.248961904005705), ("b_LARM1", -49.75437390904142),
     ("b_LARM2", 83.59371616146247), ("b_RARM1", 63.70064562617431),
     ("b_RARM2", -5.9319243276694005), ("b_LLEG1", -73.02515831250261), ("b_LLEG2", -25.0),
     ("b_LLEG3", 39.63246600139145), ("b_LLEG4", -130.0), ("b_RLEG1", -10.01575409376948),
     ("b_RLEG2", -13.041116817214263), ("b_RLEG3", 25.0), ("b_RLEG4", -24.37100248804471),
     ("t1", 0.7479463039766986), ("t2", 0.6871227543355254), ("t3", 0.8055762289626771),
     ("c_LARM1", -15.992008189462105), ("c_RARM1", 37.251794132348586),
     ("c_LARM2", 12.619490104726799), ("c_RARM2", 1.0), ("c_LLEG1", -0.9879886401097004),
     ("c_RLEG1", -0.3486734152852773), ("c_LLEG2", 85.95023948042686),
     ("c_RLEG2", -18.498095504815055), ("c_LLEG3", 33.73963560674073),
     ("c_RLEG3", 10.299301967865421), ("c_LLEG4", -111.98669660401757),
     ("c_RLEG4", -70.3705334911883), ("t4", 0.32420455333544923)),
)


def roll_frames(p: dict, form: str) -> tuple[list, float]:
    """The roll's pose frames [(time, {joint: deg})] for a parameter set, and its length.

    Forms: 'ab-rest' (poses a, b, back to rest), 'abc' (a, b and a tuck c) and 'abc-rest'
    (a, b, c and back to rest after t4 more).
    """
    rest = {n: standup.REST_DEG.get(n, 0.0) for n in standup.ROLL_JOINTS}
    a = {n: p["a_" + n] for n in standup.ROLL_JOINTS}
    b = {n: p["b_" + n] for n in standup.ROLL_JOINTS}
    t1 = p["t1"]
    t2 = t1 + p["t2"]
    t3 = t2 + p["t3"]
    if form == "ab-rest":
        return [(0.0, {}), (t1, a), (t2, b), (t3, rest), (2.5, {})], 2.5
    c = {n: p["c_" + n] for n in standup.ROLL_JOINTS}
    if form == "abc":
        return [(0.0, {}), (t1, a), (t2, b), (t3, c), (3.5, {})], 3.5
    t4 = t3 + p["t4"]
    return [(0.0, {}), (t1, a), (t2, b), (t3, c), (t4, rest), (t4 + 0.5, {})], t4 + 0.5


def frames_to_motion(frames: list) -> dict:
    """Pose frames [(time, {joint: deg})], each holding what it does not set, as a Motion."""
    joints = sorted({j for _, pose in frames for j in pose})
    current = {j: standup.REST_DEG.get(j, 0.0) for j in joints}
    keys: dict[str, list] = {j: [] for j in joints}
    for t, pose in frames:
        current.update(pose)
        for j in joints:
            keys[j].append((t, current[j]))
    return {j: tuple(k) for j, k in keys.items()}


def roll_score(p: dict, form: str, threshold: float, n_poses: int, w: Body,
               pose_seed: int = STANDUP_POSE_SEED) -> tuple[float, float]:
    """(fraction of lying poses the roll leaves face down, mean −forward_z) over seeded poses.

    Face down means the torso's forward axis has a vertical component under ``threshold``.
    """
    frames, length = roll_frames(p, form)
    motion = frames_to_motion(frames)
    dt = w.timestep
    targets = np.deg2rad(standup.keyframe_angles_deg(np.arange(int(length / dt)) * dt, motion))
    rng = np.random.default_rng(pose_seed)
    qadr = walker.joint_qpos_indices(w.model)
    fz = []
    for _ in range(n_poses):
        standup.drop_lying(w.model, w.data, rng, "back", w.stance_deg)
        sim.run_clamped(w.model, w.data, targets, w.actuators, qadr)
        fz.append(standup.torso_forward_z(w.model, w.data))
    fz = np.array(fz)
    return float(np.mean(fz < threshold)), float(-fz.mean())


def _roll_ranges() -> dict[str, tuple[float, float]]:
    return {n: walker.JOINT_RANGES_DEG[n] for n in standup.ROLL_JOINTS}


def roll_sample(rng: np.random.Generator) -> dict:
    """A random roll of the form 'ab-rest': poses uniform in the joints' ranges, 0.2–0.6 s each."""
    ranges = _roll_ranges()
    p = {}
    for phase in "ab":
        for n in standup.ROLL_JOINTS:
            p[f"{phase}_{n}"] = float(rng.uniform(*ranges[n]))
    p["t1"], p["t2"], p["t3"] = (float(rng.uniform(0.2, 0.6)), float(rng.uniform(0.2, 0.6)),
                                 float(rng.uniform(0.2, 0.6)))
    return p


def roll_mutate(p: dict, rng: np.random.Generator, first_stage: bool) -> dict:
    """A Gaussian step: every key (first stage, 15% of the range) or about half (10%)."""
    ranges = _roll_ranges()
    q = dict(p)
    for k in q:
        if not first_stage and rng.random() < 0.5:
            continue
        if k.startswith("t"):
            q[k] = float(np.clip(q[k] + rng.normal(0, 0.08), 0.1, 0.8 if first_stage else 1.0))
        else:
            lo, hi = ranges[k[2:]]
            q[k] = float(np.clip(q[k] + rng.normal(0, (0.15 if first_stage else 0.1) * (hi - lo)),
                                 lo, hi))
    return q


@dataclasses.dataclass(frozen=True)
class RollSearch:
    """The search for the roll from the back onto the front: one unit per stage.

    Objective of every stage: the fraction of seeded lying-on-the-back poses that the roll
    leaves face down, plus 0.1 × the mean of minus the torso forward axis's vertical component
    (a tie-breaker that rewards getting closer to face down). Stage 'random' draws its first
    third at random and hill-climbs from its best; every later stage hill-climbs from its
    start, the previous stage's best (``starts``), with a tuck pose added ('add-tuck') or a
    return to rest ('add-relax'). One row per motion tried: the stage, its number ``k`` in the
    stage, the share face down (``frac``), the mean −forward_z (``cont``), the score and the
    parameters (:data:`ROLL_COLUMNS`; empty where the stage's form has none).
    """

    stages: tuple[tuple[str, int, int, int, float, str], ...] = ROLL_STAGES
    """(name, evaluations, poses, search seed, face-down threshold, form) per stage."""
    starts: tuple[Setting, ...] = ROLL_STARTS
    """The start of every stage but the first: the previous stage's best."""
    tuck: Setting = ROLL_TUCK
    """The third pose c that 'add-tuck' adds to its start (deg)."""
    relax: float = 0.4
    """The return to rest's t4 that 'add-relax' adds to its start (s)."""
    pose_seed: int = STANDUP_POSE_SEED
    """Seed of the lying poses (the same for every motion)."""
    timestep: float = SEARCH_TIMESTEP
    """Physics step (s)."""

    def __post_init__(self):
        own = "RollSearch"
        for i, (_, evaluations, poses, seed, threshold, _) in enumerate(self.stages):
            checks.number(own, f"stages[{i}] evaluations", evaluations, low=1, integer=True)
            checks.number(own, f"stages[{i}] poses", poses, low=1, integer=True)
            checks.number(own, f"stages[{i}] seed", seed, low=0, integer=True)
            checks.number(own, f"stages[{i}] threshold", threshold)
        for i, start in enumerate(self.starts):
            _check_setting(own, f"starts[{i}]", start)
        _check_setting(own, "tuck", self.tuck)
        checks.number(own, "relax", self.relax, low=0, low_open=True)
        checks.number(own, "pose_seed", self.pose_seed, low=0, integer=True)
        checks.number(own, "timestep", self.timestep, low=0, low_open=True)
        if len(self.starts) != len(self.stages) - 1:
            raise ValueError(f"{len(self.stages)} stages need {len(self.stages) - 1} starts, "
                             f"got {len(self.starts)}")

    @property
    def units(self) -> int:
        """One unit per stage."""
        return len(self.stages)

    def start(self, unit: int) -> dict | None:
        """Stage ``unit``'s first motion: its start with the stage's addition (None: random)."""
        if unit == 0:
            return None
        name = self.stages[unit][0]
        p0 = dict(self.starts[unit - 1])
        if name == "add-tuck":
            p0.update({"c_" + n: float(v) for n, v in self.tuck})
            p0["t3"] = min(p0["t3"], 0.8)
        elif name == "add-relax":
            p0["t4"] = self.relax
        return p0

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The stage's rows, one per motion tried."""
        name, n_eval, n_poses, seed, threshold, form = self.stages[unit]
        body = dataclasses.replace(walker.walker_config("calibrated"), timestep=self.timestep)
        w = Body.alone(body, gait_lib.gait_parameters("calibrated"))
        rng = np.random.default_rng(seed)
        best, best_score, rows = self.start(unit), None, []
        for k in range(n_eval):
            if best is None or (unit == 0 and k < n_eval // 3):
                p = roll_sample(rng)
            elif k == 0 and unit > 0:
                p = best
            else:
                p = roll_mutate(best, rng, unit == 0)
            frac, cont = roll_score(p, form, threshold, n_poses, w, self.pose_seed)
            score = frac + 0.1 * cont
            rows.append({"stage": name, "k": k, "frac": frac, "cont": cont, "score": score,
                         **{c: p.get(c, np.nan) for c in ROLL_COLUMNS}})
            if best_score is None or score > best_score:
                best, best_score = p, score
        return _frame(rows), {}


def front_motion(ankle: float, hip_yaw_pitch: float) -> standup.Motion:
    """The published front keyframes with the tuck's ankle pitch and hip yaw-pitch set (deg)."""
    motion = dict(standup.FROM_FRONT)
    motion["LEG5"] = tuple((t, ankle if a == standup.FRONT_TUCK_ANKLE else a)
                           for t, a in standup.FROM_FRONT["LEG5"])
    motion["LEG1"] = tuple((t, hip_yaw_pitch if a == -89.0 else a)
                           for t, a in standup.FROM_FRONT["LEG1"])
    return motion


@dataclasses.dataclass(frozen=True)
class FrontGrid:
    """The front motion's grid: the tuck's ankle pitch and hip yaw-pitch, on seeded poses.

    One row per setting: the two angles, the lying poses tried and the share that got up.
    """

    ankles: tuple[float, ...] = (0.0, 35.0, 45.0, 55.0)
    """Ankle pitch during the tuck (deg; the published: 0)."""
    hip_yaw_pitches: tuple[float, ...] = (0.0, -89.0)
    """Hip yaw-pitch during the tuck (deg; ours: −89)."""
    poses: int = 12
    """Lying poses face down per setting (the same for every setting)."""
    pose_seed: int = STANDUP_POSE_SEED
    """Seed of the lying poses."""
    timestep: float = SEARCH_TIMESTEP
    """Physics step (s)."""

    def __post_init__(self):
        own = "FrontGrid"
        checks.sequence(own, "ankles", self.ankles)
        checks.sequence(own, "hip_yaw_pitches", self.hip_yaw_pitches)
        checks.number(own, "poses", self.poses, low=1, integer=True)
        checks.number(own, "pose_seed", self.pose_seed, low=0, integer=True)
        checks.number(own, "timestep", self.timestep, low=0, low_open=True)

    @property
    def units(self) -> int:
        """One unit per setting."""
        return len(self.ankles) * len(self.hip_yaw_pitches)

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The setting's row."""
        ankle, yaw_pitch = list(itertools.product(self.ankles, self.hip_yaw_pitches))[unit]
        body = dataclasses.replace(walker.walker_config("calibrated"), timestep=self.timestep)
        w = Body.alone(body, gait_lib.gait_parameters("calibrated"))
        controls = standup.standup_controls(front_motion(ankle, yaw_pitch), w.stance_deg,
                                            w.timestep)
        qadr = walker.joint_qpos_indices(w.model)
        rng = np.random.default_rng(self.pose_seed)
        ok = 0
        for _ in range(self.poses):
            standup.drop_lying(w.model, w.data, rng, "front", w.stance_deg)
            sim.run_clamped(w.model, w.data, controls, w.actuators, qadr)
            ok += standup.is_upright(w.model, w.data)
        return _frame([{"tuck_ankle_pitch": ankle, "tuck_hip_yaw_pitch": yaw_pitch,
                        "poses": self.poses, "success": ok / self.poses}]), {}


# ----------------------------------------------------------------------------- the gait report
#: Seed of the gait report (open ground, the wall, the stand-up trials).
REPORT_SEED = 20080702
#: The body and gait variants the report compares.
VARIANTS = ("literal", "calibrated")


def _attempts(recovery) -> dict:
    """Columns of a recovery's attempts (at most ``standup.MAX_ATTEMPTS``), empty if none."""
    out = {"attempts": 0, "standups": 0, "assisted": False, "recovery_sim_seconds": 0.0}
    attempts = () if recovery is None else recovery.attempts
    if recovery is not None:
        out.update(attempts=len(attempts), standups=recovery.standups,
                   assisted=recovery.assisted, recovery_sim_seconds=recovery.seconds)
    for i in range(standup.MAX_ATTEMPTS):
        a = attempts[i] if i < len(attempts) else None
        out[f"attempt{i}_side"] = None if a is None else a.side
        out[f"attempt{i}_turns"] = np.nan if a is None else a.turns
        out[f"attempt{i}_success"] = None if a is None else a.success
        out[f"attempt{i}_sim_seconds"] = np.nan if a is None else a.seconds
    return out


@dataclasses.dataclass(frozen=True)
class OpenGround:
    """Chained random options on open ground, from random headings, for each variant.

    After a fall the robot gets up physically where it lies (:meth:`Body.recover`: up to
    ``standup.MAX_ATTEMPTS`` attempts, else assisted). One unit per variant and chain, one row
    per option: its gait, along, across, turn (rad), whether it fell, and the recovery that
    followed (attempts, stand-ups, assisted, and each attempt's lying side, turn-overs, success
    and simulated seconds).
    """

    variants: tuple[str, ...] = VARIANTS
    """The body and gait variants."""
    chains: int = 5
    """Chains per variant."""
    options: int = 100
    """Options per chain."""
    seed: int = REPORT_SEED
    """Chain c of variant v draws from the seed sequence (seed, v, c)."""

    def __post_init__(self):
        own = "OpenGround"
        checks.number(own, "chains", self.chains, low=1, integer=True)
        checks.number(own, "options", self.options, low=1, integer=True)
        checks.number(own, "seed", self.seed, low=0, integer=True)

    @property
    def units(self) -> int:
        """One unit per variant and chain."""
        return len(self.variants) * self.chains

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The chain's rows."""
        v, chain = divmod(unit, self.chains)
        rng = np.random.default_rng([self.seed, v, chain])
        heading = float(rng.uniform(-np.pi, np.pi))
        recoveries = []
        records = measure.chained_options(Body.variant(self.variants[v]),
                                          measure.random_sequence(rng, self.options), heading,
                                          lambda body: recoveries.append(body.recover()))
        after = iter(recoveries)
        rows = [{"variant": self.variants[v], "chain": chain, "option": i,
                 **dataclasses.asdict(r), **_attempts(next(after) if r.fell else None)}
                for i, r in enumerate(records)]
        return _frame(rows), {}


@dataclasses.dataclass(frozen=True)
class IntoWall:
    """Walking forward into the field's top wall, in the field task itself.

    Each trial places the robot (``env.body.stand``) facing the wall 0.6 m from it at a random
    x and walks ``options`` forward options, recovering from falls as the task does. One unit
    per variant and trial, one row per option: whether it fell, the stand-up attempts, those
    that got up, the assisted stand-ups, and its simulated seconds with the recovery.
    """

    variants: tuple[str, ...] = VARIANTS
    """The body and gait variants."""
    trials: int = 12
    """Trials per variant."""
    options: int = 4
    """Forward options per trial."""
    start_y: float = 4.4
    """Where each trial starts (m; the wall is at 5 m)."""
    start_x: tuple[float, float] = (0.5, 2.0)
    """The range of its x (m), uniform."""
    seed: int = REPORT_SEED
    """Trial t of variant v draws from the seed sequence (seed, 1, v, t)."""

    def __post_init__(self):
        own = "IntoWall"
        checks.number(own, "trials", self.trials, low=1, integer=True)
        checks.number(own, "options", self.options, low=1, integer=True)
        checks.number(own, "start_y", self.start_y)
        checks.sequence(own, "start_x", self.start_x, length=2)
        checks.number(own, "start_x[1]", self.start_x[1], low=self.start_x[0])
        checks.number(own, "seed", self.seed, low=0, integer=True)

    @property
    def units(self) -> int:
        """One unit per variant and trial."""
        return len(self.variants) * self.trials

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The trial's rows."""
        from hrl.envs.field3d.config import HumanoidFieldConfig
        from hrl.envs.field3d.env import HumanoidField

        v, trial = divmod(unit, self.trials)
        rng = np.random.default_rng([self.seed, 1, v, trial])
        env = HumanoidField(rng, HumanoidFieldConfig(variant=self.variants[v], time_limit=1e9))
        env.reset()
        x = float(rng.uniform(*self.start_x))
        env.body.stand((x, self.start_y), 0.0)
        rows = []
        for option in range(self.options):
            before = (env.falls, env.standup_attempts, env.standups, env.assisted_standups,
                      env.sim_time)
            env.step(0)
            after = (env.falls, env.standup_attempts, env.standups, env.assisted_standups,
                     env.sim_time)
            fell, attempts, ups, assisted, seconds = (b - a for a, b in zip(before, after,
                                                                            strict=True))
            rows.append({"variant": self.variants[v], "trial": trial, "option": option,
                         "start_x": x, "fell": bool(fell), "attempts": attempts,
                         "standups": ups, "assisted": bool(assisted), "sim_seconds": seconds})
        return _frame(rows), {}


#: The stand-up trials per variant: (motion set, start, trials); a start is a lying side the
#: robot is dropped on, or 'push' (pushed while walking until that many falls).
STANDUP_GROUPS: tuple[tuple[str, str, int], ...] = (
    ("adapted", "back", 25), ("adapted", "front", 25), ("adapted", "side", 25),
    ("spec", "back", 10), ("spec", "front", 10), ("adapted", "push", 40))


@dataclasses.dataclass(frozen=True)
class Standups:
    """Single stand-up attempts after a drop on each side, or after a push while walking.

    A drop lies the robot on its back, front or a side in a random pose
    (:func:`standup.drop_lying`). A push: the robot stands at a random heading, walks a random
    gait for 0.25–1.25 s, gets a horizontal kick of 0.8–1.6 m/s in a random direction and walks
    a whole option of the same gait; if it falls, one attempt is recorded, until the group's
    count of falls (or ``push_tries`` pushes). One unit per variant and group, one row per
    attempt: how it started, the gait (pushes), how the robot lay, its turn-overs, success and
    simulated seconds.
    """

    variants: tuple[str, ...] = VARIANTS
    """The body and gait variants."""
    groups: tuple[tuple[str, str, int], ...] = STANDUP_GROUPS
    """(motion set, start, attempts) per group."""
    push_tries: int = 400
    """The most pushes a push group tries."""
    seed: int = REPORT_SEED
    """Group g of variant v draws from the seed sequence (seed, 2, v, g)."""

    def __post_init__(self):
        own = "Standups"
        for i, group in enumerate(self.groups):
            checks.number(own, f"groups[{i}] attempts", group[2], low=1, integer=True)
        checks.number(own, "push_tries", self.push_tries, low=1, integer=True)
        checks.number(own, "seed", self.seed, low=0, integer=True)

    @property
    def units(self) -> int:
        """One unit per variant and group."""
        return len(self.variants) * len(self.groups)

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The group's rows."""
        v, g = divmod(unit, len(self.groups))
        motions, start, count = self.groups[g]
        variant = self.variants[v]
        rng = np.random.default_rng([self.seed, 2, v, g])
        w = Body.variant(variant, standup_motions=motions)
        rows = []

        def attempt(trial: int, how: str, gait: str) -> None:
            result = w.get_up()
            rows.append({"variant": variant, "motions": motions, "start": how, "trial": trial,
                         "gait": gait, "side": result.side, "turns": result.turns,
                         "success": result.success, "sim_seconds": result.seconds})

        if start != "push":
            for trial in range(count):
                standup.drop_lying(w.model, w.data, rng, start, w.stance_deg)
                attempt(trial, f"dropped on {start}", "")
            return _frame(rows), {}
        free = int(np.flatnonzero(w.model.jnt_type == mujoco.mjtJoint.mjJNT_FREE)[0])
        dof = int(w.model.jnt_dofadr[free])
        for trial in range(self.push_tries):
            if len(rows) == count:
                break
            w.stand((0.0, 0.0), float(rng.uniform(-np.pi, np.pi)))
            gait = gait_lib.GAIT_NAMES[int(rng.integers(len(gait_lib.GAIT_NAMES)))]
            w.run(w.controls(gait)[:int(rng.uniform(0.25, 1.25) / w.timestep)])
            angle, speed = rng.uniform(-np.pi, np.pi), rng.uniform(0.8, 1.6)
            w.data.qvel[dof:dof + 2] += speed * np.array([np.cos(angle), np.sin(angle)])
            if w.option(gait).fell:
                attempt(trial, "pushed while walking", gait)
        return _frame(rows), {}


@dataclasses.dataclass(frozen=True)
class Speed:
    """Simulated seconds per wall-clock second of the gait, in one process on one core.

    Each unit stands the robot, warms up with one forward option, then times ``options``
    forward options (inside ``mujoco.rollout``, single-threaded; placed back on its feet after
    a fall). One row per unit: the variant, the physics step, the repeat, the simulated seconds
    and the wall-clock (``seconds``) and CPU seconds (``cpu_seconds``) they took; the manifest
    records the load average while each unit ran.
    """

    tests: tuple[tuple[str, float], ...] = (("literal", 0.005), ("calibrated", 1 / 150),
                                            ("calibrated", 0.005))
    """(variant, physics step in s) per test."""
    repeats: int = 3
    """Repeats of each test."""
    options: int = 200
    """Forward options timed."""

    def __post_init__(self):
        own = "Speed"
        for i, (_, timestep) in enumerate(self.tests):
            checks.number(own, f"tests[{i}] timestep", timestep, low=0, low_open=True)
        checks.number(own, "repeats", self.repeats, low=1, integer=True)
        checks.number(own, "options", self.options, low=1, integer=True)

    @property
    def units(self) -> int:
        """One unit per test and repeat."""
        return len(self.tests) * self.repeats

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The repeat's row."""
        test, repeat = divmod(unit, self.repeats)
        variant, timestep = self.tests[test]
        w = Body.variant(variant, timestep)
        w.stand()
        w.option("forward")
        start = w.sim_time
        wall, cpu = time.perf_counter(), time.process_time()
        for _ in range(self.options):
            if w.option("forward").fell:
                w.stand()
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        return _frame([{"variant": variant, "timestep": timestep, "repeat": repeat,
                        "options": self.options, "simulated_seconds": w.sim_time - start,
                        "seconds": wall, "cpu_seconds": cpu}]), {}


@dataclasses.dataclass(frozen=True)
class GaitCycle:
    """One gait cycle of a forward option: the commanded and the achieved joint angles.

    One unit per variant, one row per physics step of the cycle and joint: the time in the
    cycle (s), the joint, and its commanded and achieved angle (deg).
    """

    variants: tuple[str, ...] = VARIANTS
    """The body and gait variants."""
    joints: tuple[str, ...] = ("LLEG2", "LLEG4", "LLEG5")
    """The joints recorded: the left hip, knee and ankle pitch."""
    start: float = 1.0
    """Where the cycle starts in the option (s)."""
    length: float = 0.5
    """The cycle's length (s)."""

    def __post_init__(self):
        checks.number("GaitCycle", "start", self.start, low=0)
        checks.number("GaitCycle", "length", self.length, low=0, low_open=True)

    @property
    def units(self) -> int:
        """One unit per variant."""
        return len(self.variants)

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The variant's rows."""
        variant = self.variants[unit]
        w = Body.variant(variant)
        w.stand()
        controls = w.controls("forward")
        states = w.run(controls)
        q = states[:, sim.qpos_slice(w.model)][:, walker.joint_qpos_indices(w.model)]
        dt = w.timestep
        rows = []
        for k in range(int(self.start / dt), int((self.start + self.length) / dt)):
            for joint in self.joints:
                j = walker.JOINT_NAMES.index(joint)
                rows.append({"variant": variant, "t": round((k + 1) * dt - self.start, 6),
                             "joint": joint, "commanded_deg": np.rad2deg(controls[k, j]),
                             "achieved_deg": np.rad2deg(q[k, j])})
        return _frame(rows), {}


# ----------------------------------------------------------------------------- renders
def _render(model, data, size: tuple[int, int], lookat, distance: float, azimuth: float,
            elevation: float) -> np.ndarray:
    """An RGB render (height, width, 3) of the scene from a free camera."""
    height, width = size
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    with mujoco.Renderer(model, height, width) as r:
        cam = mujoco.MjvCamera()
        cam.lookat[:] = lookat
        cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
        r.update_scene(data, cam)
        return r.render().copy()


def robot_view(model, data, azimuth: float, height: int, width: int
               ) -> tuple[np.ndarray, np.ndarray]:
    """A render of the robot and the pixel (u, v) of each of its 22 joint anchors.

    The anchors in Table 1.1's order (:data:`walker.JOINT_NAMES`).
    """
    cam = mujoco.MjvCamera()
    torso = data.xpos[model.body("nao/torso").id]
    cam.lookat[:] = [torso[0], torso[1], 0.27]
    cam.distance, cam.azimuth, cam.elevation = 0.8, azimuth, 0.0
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    with mujoco.Renderer(model, height, width) as r:
        r.update_scene(data, cam)
        image = r.render().copy()
        glcam = r.scene.camera[0]
        pos, fwd, up = (np.array(glcam.pos), np.array(glcam.forward), np.array(glcam.up))
        top, near = glcam.frustum_top, glcam.frustum_near
    right = np.cross(fwd, up)
    pixels = []
    for name in walker.JOINT_NAMES:
        p = data.xanchor[model.joint("nao/" + name).id] - pos
        z = p @ fwd
        x, y = (p @ right) * near / z, (p @ up) * near / z
        pixels.append((width / 2 + x / top * height / 2, height / 2 - y / top * height / 2))
    return image, np.array(pixels)


#: Where Fig. 1.1's robots stand, (x, y, heading), and the camera (azimuth, elevation,
#: distance, look-at point) over the football field.
FOOTBALL_ROBOTS = {"red/": (-0.6, 0.25, -np.pi / 2), "blue/": (2.0, -1.0, np.pi / 2 + 0.4)}
FOOTBALL_CAMERA = (90.0, -33.0, 11.6, (0.0, 0.4, 0.0))


@dataclasses.dataclass(frozen=True)
class Renders:
    """The chapter's renders, one unit per figure, as uint8 RGB arrays in the unit's file.

    Units: Fig. 1.1 ('football': the football field, two robots and the ball, after 0.5 s for
    the feet to settle), Fig. 1.3 ('robot': the calibrated robot from the front and its right
    side, with each joint anchor's pixel), Fig. 2.2 ('field': the task field in perspective and
    from above, the robot placed by ``env.body.stand``) and Fig. 1.C ('standup': frames of one
    stand-up attempt from the back and one from the front, each the first seeded drop that
    lies on that side). One row per image: the figure, the array's name, its frames, height
    and width, and (stand-ups) the attempt's simulated seconds.
    """

    figures: tuple[str, ...] = ("football", "robot", "field", "standup")
    """The figures, in unit order."""
    football_size: tuple[int, int] = (720, 1280)
    """Fig. 1.1's (height, width) in pixels."""
    field_size: tuple[int, int] = (720, 960)
    """Fig. 2.2's (height, width) in pixels."""
    field_seed: int = 0
    """Seed of the field task (Fig. 2.2)."""
    field_pose: tuple[float, float, float] = (1.2, 2.2, -0.4)
    """Where the robot stands in Fig. 2.2: (x, y, heading)."""
    robot_height: int = 660
    """Fig. 1.3's views' height in pixels."""
    robot_widths: tuple[int, int] = (330, 320)
    """Fig. 1.3's views' widths: from the front, from the right side."""
    standup_size: tuple[int, int] = (300, 400)
    """Each stand-up frame's (height, width)."""
    standup_every: float = 0.75
    """Seconds between the stand-up frames."""

    def __post_init__(self):
        own = "Renders"
        for field in ("football_size", "field_size", "robot_widths", "standup_size"):
            checks.sequence(own, field, getattr(self, field), length=2, low=1, integer=True)
        checks.number(own, "robot_height", self.robot_height, low=1, integer=True)
        checks.number(own, "field_seed", self.field_seed, low=0, integer=True)
        checks.sequence(own, "field_pose", self.field_pose, length=3)
        checks.number(own, "standup_every", self.standup_every, low=0, low_open=True)

    @property
    def units(self) -> int:
        """One unit per figure."""
        return len(self.figures)

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The figure's images and their rows."""
        figure = self.figures[unit]
        arrays, seconds = getattr(self, f"_{figure}")(), {}
        if figure == "standup":
            arrays, seconds = arrays
        rows = [{"figure": figure, "image": key,
                 "frames": a.shape[0] if a.ndim == 4 else 1,
                 "height": a.shape[-3], "width": a.shape[-2],
                 "sim_seconds": seconds.get(key, np.nan)}
                for key, a in arrays.items() if a.dtype == np.uint8]
        return _frame(rows), arrays

    def _football(self) -> dict[str, np.ndarray]:
        from dm_control import mjcf

        from hrl.envs.field3d import arena

        config = arena.FootballConfig()
        body = walker.walker_config("calibrated")
        root, _ = arena.build_football_field(config, body)
        physics = mjcf.Physics.from_mjcf_model(root)
        m, d = physics.model.ptr, physics.data.ptr
        stance = np.deg2rad(gait_lib.stance_deg(gait_lib.gait_parameters("calibrated")))
        arena.place_football_scene(m, d, body, stance, FOOTBALL_ROBOTS, (0.0, 0.0),
                                   config.ball_radius)
        for _ in range(int(round(0.5 / m.opt.timestep))):  # the feet settle on the grass
            mujoco.mj_step(m, d)
        azimuth, elevation, distance, lookat = FOOTBALL_CAMERA
        return {"image": _render(m, d, self.football_size, lookat, distance, azimuth,
                                 elevation)}

    def _field(self) -> dict[str, np.ndarray]:
        from hrl.envs.field3d.config import HumanoidFieldConfig
        from hrl.envs.field3d.env import HumanoidField

        env = HumanoidField(seed=self.field_seed, config=HumanoidFieldConfig())
        env.reset()
        x, y, heading = self.field_pose
        env.body.stand((x, y), heading)
        m, d = env.physics.model.ptr, env.physics.data.ptr
        return {"perspective": _render(m, d, self.field_size, (2.5, 2.3, 0.0), 6.8, 90.0, -45.0),
                "top": _render(m, d, self.field_size, (2.5, 2.5, 0.0), 7.2, 90.0, -90.0)}

    def _robot(self) -> dict[str, np.ndarray]:
        w = Body.variant("calibrated")
        w.stand()
        out = {}
        for name, azimuth, width in (("front", -90.0, self.robot_widths[0]),
                                     ("side", 180.0, self.robot_widths[1])):
            out[name], out[f"{name}_anchors"] = robot_view(w.model, w.data, azimuth,
                                                           self.robot_height, width)
        return out

    def _standup(self) -> tuple[dict[str, np.ndarray], dict[str, float]]:
        w = Body.variant("calibrated")
        m, d = w.model, w.data
        frames, seconds = {}, {}
        height, width = self.standup_size
        with mujoco.Renderer(m, height, width) as r:
            for side in ("back", "front"):
                for seed in range(20):  # the first seeded drop that ends lying on that side
                    standup.drop_lying(m, d, np.random.default_rng(seed), side, w.stance_deg)
                    if standup.lying_pose(m, d) == side:
                        break
                cam = mujoco.MjvCamera()
                up = d.xmat[m.body("nao/torso").id].reshape(3, 3)[:, 2]
                cam.azimuth = float(np.degrees(np.arctan2(up[1], up[0]))) + 120.0
                cam.distance, cam.elevation = 0.85, -20.0
                images = []

                def snap(model, data, _cam=cam, _images=images):
                    torso = data.xpos[model.body("nao/torso").id]
                    _cam.lookat[:] = [torso[0], torso[1], 0.1 + 0.45 * torso[2]]
                    r.update_scene(data, _cam)
                    _images.append(r.render().copy())

                seconds[side] = w.get_up(on_step=snap, every=self.standup_every).seconds
                frames[side] = np.stack(images)
        return frames, seconds
