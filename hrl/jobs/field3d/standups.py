"""The search for the stand-up motions (chapter 1): the roll from the back, the front grid.

The roll's search is sequential: a later stage starts from an earlier one's best roll, frozen
here (:data:`ROLL_STARTS`; the presets of ``standup.py`` hold the final choice), so that every
stage is a unit of its own.
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pandas as pd

from hrl.core import checks
from hrl.envs.field3d import gait as gait_lib
from hrl.envs.field3d import sim, standup, walker
from hrl.envs.field3d.body import Body
from hrl.jobs.measurement import Setting, check_setting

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
            check_setting(own, f"starts[{i}]", start)
        check_setting(own, "tuck", self.tuck)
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
        return pd.DataFrame(rows), {}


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
        return pd.DataFrame([{"tuck_ankle_pitch": ankle, "tuck_hip_yaw_pitch": yaw_pitch,
                        "poses": self.poses, "success": ok / self.poses}]), {}
