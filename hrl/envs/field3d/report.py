"""The 3D field's measurements: gait calibration, the gait report and the renders.

Run ``python -m hrl.envs.field3d.report --help``. Every command writes under ``data/field3d/``
(atomically: a temporary file, then ``os.replace``) with a manifest JSON beside its results, and
resumes where an interrupted run stopped (rows already in a CSV are not recomputed).

Commands:
    calibrate       the seeded search of the gait's scales (four stages, see
                    :func:`sagittal_grid`, :func:`lateral_grid`, :func:`long_chain_grid`), one CSV
                    row per setting.
    standup-search  the seeded search of the roll-over from the back and the front motion's grid.
    timestep-check  the chosen gait and the stand-ups at several physics steps.
    gait-report     literal vs calibrated: per-option displacement, turn and falls over chained
                    random sequences, walking into a wall, stand-ups, simulation speed.
    speed           repeated speed tests on one core (appends to speed.csv).
    render          Fig. 1.1 (the football field), Fig. 1.3 (the robot's joints), Fig. 2.2 (the
                    task field) and a grid of stand-up frames as PNGs, and one gait cycle's
                    commanded and achieved joint angles as a CSV.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import datetime
import itertools
import json
import os
import platform
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from hrl.envs.field3d import gait as gait_lib
from hrl.envs.field3d import measure, sim, standup, walker
from hrl.envs.field3d.body import Body

#: Where results go, relative to the repository root.
DATA_DIR = Path(__file__).resolve().parents[3] / "data" / "field3d"
#: Seed of every random sequence of the calibration (one sequence shared by all settings).
CALIBRATION_SEED = 20080701
#: Options per setting in each calibration stage.
CALIBRATION_OPTIONS = 16
#: Limit on the mean absolute heading change per option (deg): the issue's target.
MAX_MEAN_TURN_DEG = 20.0
#: Limit on the fraction of options that fall in chained random sequences: the issue's target.
MAX_FALL_RATE = 0.05
#: The issue's targets for the distance along each gait's direction per option (m).
TARGET_ALONG = {"forward": 0.2, "backward": 0.2, "left": 0.1, "right": 0.1}
#: Options per random four-gait chain in stage 3, and the chains' seeds (offsets of the seed).
COMBINED_OPTIONS = 40
COMBINED_CHAINS = 3
#: How many of stage 1's best bodies stage 3 re-examines with stage 2's best sideways setting.
STAGE3_CANDIDATES = 10


# ----------------------------------------------------------------------------------- I/O
def atomic_write_text(path: Path, text: str) -> None:
    """Writes ``text`` to ``path`` through a temporary file in the same folder."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def atomic_write_csv(path: Path, rows: list[dict]) -> None:
    """Writes ``rows`` (dicts with the same keys) as a CSV, atomically."""
    if not rows:
        return
    fields = list(rows[0])
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    os.replace(tmp, path)


def read_csv(path: Path) -> list[dict]:
    """The rows of a CSV as dicts of floats where they parse, else strings; [] if absent."""
    if not path.exists():
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return [{k: _parse(v) for k, v in row.items()} for row in rows]


def _parse(value: str):
    try:
        return float(value)
    except ValueError:
        return value


def manifest(command: str, config: dict) -> dict:
    """Provenance of a result: command, config, git commit, package versions, date, machine."""
    from importlib.metadata import version

    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=DATA_DIR.parents[1],
                                capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    return {
        "command": command,
        "config": config,
        "git_commit": commit,
        "versions": {"python": platform.python_version(), "numpy": version("numpy"),
                     "mujoco": version("mujoco"), "dm_control": version("dm_control"),
                     "dm_env": version("dm_env")},
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "machine": {"node": platform.node(), "platform": platform.platform(),
                    "cpus": os.cpu_count()},
    }


def write_manifest(name: str, command: str, config: dict) -> None:
    """Writes ``<name>.manifest.json`` under the data folder."""
    atomic_write_text(DATA_DIR / f"{name}.manifest.json",
                      json.dumps(manifest(command, config), indent=2, default=str) + "\n")


# ----------------------------------------------------------------------------------- calibration
def sagittal_grid() -> list[dict]:
    """Stage 1 of the calibration: the body and the forward/backward gaits."""
    return [dict(step_scale=s, sagittal_scale=a, hip_pitch_offset=h, foot_scale=f,
                 servo_gain=k)
            for s, a, h, f, k in itertools.product((1.0, 2.0, 3.0, 4.0),
                                                   (1.0, 2.0, 3.0, 4.0, 5.0, 6.0),
                                                   (32.0, 46.0, 60.0), (1.0, 1.3), (5.0, 10.0))]


def lateral_grid(base: dict) -> list[dict]:
    """Stage 2 of the calibration, on stage 1's best body.

    The sideways gaits' scale, their hip-pitch offset and a hip yaw-pitch overlay (amplitude and
    phase; phase is moot at amplitude 0).
    """
    grid = []
    for a, h, o, p in itertools.product((2.0, 3.0, 4.0, 5.0, 6.0),
                                        (32.0, 36.0, 40.0, 44.0, 48.0, 60.0),
                                        (0.0, -4.0, 4.0, -8.0, 8.0), (0.0, np.pi / 2)):
        if o == 0.0 and p != 0.0:
            continue
        grid.append(dict(base, lateral_scale=a, lateral_hip_pitch_offset=h, turn_overlay=o,
                         turn_phase=p))
    return grid


def combined_score(summary: dict) -> float:
    """Stage 3's objective, over random chains of all four gaits.

    The smallest of the four gaits' mean distance along its direction divided by its target
    (0.2 m forward/backward, 0.1 m sideways), if under 5% of the options fell and every gait's
    mean absolute turn is under the limit; else minus the violation.
    """
    ratios = [summary[f"{g}_along_mean"] / TARGET_ALONG[g] for g in gait_lib.GAIT_NAMES]
    turn = max(summary[f"{g}_abs_turn_mean"] for g in gait_lib.GAIT_NAMES)
    falls = summary["fall_rate"]
    if not np.all(np.isfinite(ratios)):
        return -10.0
    if falls < MAX_FALL_RATE and turn < MAX_MEAN_TURN_DEG:
        return float(min(ratios))
    return -float(falls + max(0.0, turn - MAX_MEAN_TURN_DEG) / MAX_MEAN_TURN_DEG) - 1.0


def evaluate_combined(setting: dict, seeds: Iterable[int],
                      n_options: int = COMBINED_OPTIONS) -> dict:
    """Random chains of all four gaits from each seed; the pooled summary and stage 3's score."""
    body, params = split_setting(setting)
    records = []
    for seed in seeds:
        sequence = measure.random_sequence(np.random.default_rng(seed), n_options)
        records += measure.chained_options(Body.alone(body, params), sequence)
    summary = measure.summarise(records)
    return dict(setting, **summary, score=combined_score(summary))


def split_setting(setting: dict) -> tuple[walker.WalkerConfig, gait_lib.GaitParameters]:
    """The body and gait parameters of a flat setting dict (missing keys keep the defaults)."""
    body_keys = {f.name for f in dataclasses.fields(walker.WalkerConfig)}
    gait_keys = {f.name for f in dataclasses.fields(gait_lib.GaitParameters)}
    unknown = set(setting) - body_keys - gait_keys
    if unknown:
        raise ValueError(f"unknown setting keys {sorted(unknown)}")
    return (walker.WalkerConfig(**{k: v for k, v in setting.items() if k in body_keys}),
            gait_lib.GaitParameters(**{k: v for k, v in setting.items() if k in gait_keys}))


def stage_score(summary: dict, gaits: tuple[str, str]) -> float:
    """The calibration objective for a pair of opposite gaits.

    The smaller of the two mean distances along their own directions, if no option fell and
    both gaits' mean absolute heading change is under :data:`MAX_MEAN_TURN_DEG`; otherwise
    minus the constraint violation (fall rate + excess turn in units of the limit), so that
    infeasible settings rank below every feasible one and among themselves by how far off they
    are.
    """
    turn = max(summary[f"{g}_abs_turn_mean"] for g in gaits)
    along = min(summary[f"{g}_along_mean"] for g in gaits)
    falls = summary["fall_rate"]
    if not np.isfinite(along):
        return -10.0
    if falls == 0 and turn < MAX_MEAN_TURN_DEG:
        return float(along)
    return -float(falls + max(0.0, turn - MAX_MEAN_TURN_DEG) / MAX_MEAN_TURN_DEG) - 1.0


def evaluate_setting(setting: dict, gaits: tuple[str, str], seed: int,
                     n_options: int = CALIBRATION_OPTIONS) -> dict:
    """Runs a seeded random chain of the two gaits for one setting; the summary and score."""
    body, params = split_setting(setting)
    rng = np.random.default_rng(seed)
    sequence = [gaits[i] for i in rng.integers(0, 2, size=n_options)]
    records = measure.chained_options(Body.alone(body, params), sequence)
    summary = measure.summarise(records)
    keep = {k: v for k, v in summary.items() if k.split("_")[0] in gaits or k == "fall_rate"}
    return dict(setting, **keep, score=stage_score(summary, gaits))


def run_grid(path: Path, settings: list[dict], evaluate: Callable[[dict], dict],
             log: Callable[[str], None] = print) -> list[dict]:
    """Evaluates each setting not yet in the CSV at ``path``, rewriting the CSV after each."""
    rows = read_csv(path)
    done = {_key(r, settings[0]) for r in rows}
    for i, setting in enumerate(settings):
        if _key(setting, settings[0]) in done:
            continue
        row = evaluate(setting)
        rows.append(row)
        atomic_write_csv(path, rows)
        log(f"{path.name} {i + 1}/{len(settings)} score={row['score']:.3f} {setting}")
    return rows


def _key(row: dict, template: dict) -> tuple:
    return tuple(round(float(row[k]), 6) for k in template)


def best_row(rows: Iterable[dict], keys: Iterable[str]) -> dict:
    """The setting (restricted to ``keys``) of the highest-scoring row."""
    best = max(rows, key=lambda r: r["score"])
    return {k: float(best[k]) for k in keys}


def calibrate(args: argparse.Namespace) -> None:
    """The four calibration stages; writes the CSVs, the chosen setting and a manifest."""
    grid1 = sagittal_grid()
    path1 = DATA_DIR / "calibration_sagittal.csv"
    write_manifest("calibration", "calibrate", {
        "seed": args.seed, "options_per_setting": CALIBRATION_OPTIONS,
        "objective": stage_score.__doc__.split("\n\n")[1].strip(),
        "max_mean_turn_deg": MAX_MEAN_TURN_DEG,
        "stage4": {"chains": LONG_CHAINS, "options_per_chain": LONG_OPTIONS,
                   "objective": " ".join(long_score.__doc__.split("\n\n")[1].split())}})
    rows1 = run_grid(path1, grid1, lambda s: evaluate_setting(s, ("forward", "backward"),
                                                              args.seed))
    base = best_row(rows1, grid1[0])
    grid2 = lateral_grid(base)
    path2 = DATA_DIR / "calibration_lateral.csv"
    rows2 = run_grid(path2, grid2, lambda s: evaluate_setting(s, ("left", "right"), args.seed))
    lateral = best_row(rows2, grid2[0])
    lateral_only = {k: v for k, v in lateral.items() if k not in grid1[0]}
    ranked = sorted(rows1, key=lambda r: -r["score"])[:STAGE3_CANDIDATES]
    grid3 = [dict({k: float(r[k]) for k in grid1[0]}, **lateral_only) for r in ranked]
    seeds = [args.seed + 1 + i for i in range(COMBINED_CHAINS)]
    rows3 = run_grid(DATA_DIR / "calibration_combined.csv", grid3,
                     lambda s: evaluate_combined(s, seeds))
    stage3 = best_row(rows3, grid3[0])
    grid4 = long_chain_grid(stage3)
    seeds4 = [args.seed + 100 + i for i in range(LONG_CHAINS)]
    rows4 = run_grid(DATA_DIR / "calibration_longchain.csv", grid4,
                     lambda s: evaluate_long(s, seeds4))
    chosen = best_row(rows4, grid4[0])
    atomic_write_text(DATA_DIR / "calibration_chosen.json", json.dumps(chosen, indent=2) + "\n")
    print("chosen", chosen)


#: Stage 4: chains from random headings, and options per chain (300 options per setting).
LONG_CHAINS = 6
LONG_OPTIONS = 50


def long_chain_grid(base: dict) -> list[dict]:
    """Stage 4, around stage 3's choice.

    The stepping, sagittal and sideways scales and the sideways gaits' hip pitch, which set how
    hard the robot pushes (and how often it falls).
    """
    return [dict(base, step_scale=st, sagittal_scale=sa, lateral_scale=la,
                 lateral_hip_pitch_offset=h)
            for st, sa, la, h in itertools.product((2.5, 3.0), (2.5, 3.0), (3.0, 4.0, 5.0, 6.0),
                                                   (36.0, 40.0))]


def long_score(summary: dict) -> float:
    """Stage 4's objective over long random chains.

    For settings whose every gait meets its distance target and the turn limit:
    1 − (fall rate + the worst gait's fall rate) / 2 + 0.001 × the smallest margin (the least of
    each gait's distance over its target, minus 1, and of each gait's (limit − mean |turn|) /
    limit), so that fewer falls come first and among equally few the setting with the most room
    to spare wins. Otherwise minus the violation (as :func:`combined_score`), so that infeasible
    settings rank below every feasible one.
    """
    ratios = [summary[f"{g}_along_mean"] / TARGET_ALONG[g] for g in gait_lib.GAIT_NAMES]
    turns = [summary[f"{g}_abs_turn_mean"] for g in gait_lib.GAIT_NAMES]
    if not np.all(np.isfinite(ratios)):
        return -10.0
    if min(ratios) >= 1.0 and max(turns) < MAX_MEAN_TURN_DEG:
        worst = max(summary[f"{g}_fall_rate"] for g in gait_lib.GAIT_NAMES)
        margin = min(min(ratios) - 1.0, (MAX_MEAN_TURN_DEG - max(turns)) / MAX_MEAN_TURN_DEG)
        return float(1.0 - (summary["fall_rate"] + worst) / 2 + 0.001 * margin)
    return -float(max(0.0, 1.0 - min(ratios))
                  + max(0.0, max(turns) - MAX_MEAN_TURN_DEG) / MAX_MEAN_TURN_DEG)


def evaluate_long(setting: dict, seeds: Iterable[int], n_options: int = LONG_OPTIONS) -> dict:
    """Random chains of all four gaits from random headings; the summary and stage 4's score.

    After a fall the robot is placed on its feet where it lies.
    """
    body, params = split_setting(setting)
    w = Body.alone(body, params)
    records = []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        heading = float(rng.uniform(-np.pi, np.pi))
        records += measure.chained_options(w, measure.random_sequence(rng, n_options), heading)
    summary = measure.summarise(records)
    return dict(setting, **summary, score=long_score(summary))


# ------------------------------------------------------------------------------- stand-up search
#: Physics step of the stand-up search (s), as in the calibration; ``timestep-check`` verifies
#: the stand-ups at the field task's step.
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
ROLL_TUCK: dict[str, float] = {
    "LARM1": 0, "RARM1": 0, "LARM2": 0, "RARM2": 0, "LLEG1": 0, "RLEG1": 0, "LLEG2": 90,
    "RLEG2": 90, "LLEG3": 0, "RLEG3": 0, "LLEG4": -130, "RLEG4": -130}


def _roll_frames(p: dict, form: str) -> tuple[list, float]:
    """The roll's pose frames [(time, {joint: deg})] for a parameter set, and its length."""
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


def roll_score(p: dict, form: str, threshold: float, n_poses: int, w) -> tuple[float, float]:
    """(fraction of lying poses the roll leaves face down, mean −forward_z) over seeded poses.

    Face down means the torso's forward axis has a vertical component under ``threshold``.
    """
    frames, length = _roll_frames(p, form)
    motion = frames_to_motion(frames)
    dt = w.model.opt.timestep
    targets = np.deg2rad(standup.keyframe_angles_deg(np.arange(int(length / dt)) * dt, motion))
    stance = w.stance_deg
    rng = np.random.default_rng(STANDUP_POSE_SEED)
    qadr = walker.joint_qpos_indices(w.model)
    fz = []
    for _ in range(n_poses):
        standup.drop_lying(w.model, w.data, rng, "back", stance)
        sim.run_clamped(w.model, w.data, targets, w.actuators, qadr)
        fz.append(standup.torso_forward_z(w.model, w.data))
    fz = np.array(fz)
    return float(np.mean(fz < threshold)), float(-fz.mean())


def _roll_ranges() -> dict[str, tuple[float, float]]:
    return {n: walker.JOINT_RANGES_DEG[n] for n in standup.ROLL_JOINTS}


def _roll_sample(rng: np.random.Generator) -> dict:
    ranges = _roll_ranges()
    p = {}
    for phase in "ab":
        for n in standup.ROLL_JOINTS:
            p[f"{phase}_{n}"] = float(rng.uniform(*ranges[n]))
    p["t1"], p["t2"], p["t3"] = (float(rng.uniform(0.2, 0.6)), float(rng.uniform(0.2, 0.6)),
                                 float(rng.uniform(0.2, 0.6)))
    return p


def _roll_mutate(p: dict, rng: np.random.Generator, first_stage: bool) -> dict:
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


def standup_search(args: argparse.Namespace) -> None:
    """The roll-over search (four stages) and the front motion's small grid; CSVs and a JSON.

    Objective of every roll stage: the fraction of seeded lying-on-the-back poses that the roll
    leaves face down, plus 0.1 × the mean of minus the torso forward axis's vertical component
    (a tie-breaker that rewards getting closer to face down). The front grid's objective: the
    fraction of seeded lying-on-the-front poses from which the front motion stands up.
    """
    write_manifest("standup_search", "standup-search", {
        "stages": ROLL_STAGES, "pose_seed": STANDUP_POSE_SEED, "tuck": ROLL_TUCK,
        "timestep": SEARCH_TIMESTEP,
        "objective": standup_search.__doc__.split("\n\n")[1].strip()})
    body = dataclasses.replace(walker.walker_config("calibrated"), timestep=SEARCH_TIMESTEP)
    w = Body.alone(body, gait_lib.gait_parameters("calibrated"))
    path = DATA_DIR / "standup_search.csv"
    rows = read_csv(path)
    best = None
    for name, n_eval, n_poses, seed, threshold, form in ROLL_STAGES:
        done = [r for r in rows if r["stage"] == name]
        rng = np.random.default_rng(seed)
        if best is not None:
            p0 = dict(best)
            if name == "add-tuck":
                p0.update({"c_" + n: float(v) for n, v in ROLL_TUCK.items()})
                p0["t3"] = min(p0["t3"], 0.8)
            elif name == "add-relax":
                p0["t4"] = 0.4
        best_score = None
        for k in range(n_eval):
            if best is None or (name == "random" and k < n_eval // 3):
                p = _roll_sample(rng)
            elif k == 0 and name != "random":
                p = p0
            else:
                p = _roll_mutate(best, rng, name == "random")
            if k < len(done):  # resume: the row is known; the generator was advanced above
                frac, cont = done[k]["frac"], done[k]["cont"]
            else:
                frac, cont = roll_score(p, form, threshold, n_poses, w)
                rows.append({"stage": name, "k": k, "frac": frac, "cont": cont,
                             "score": frac + 0.1 * cont, **p})
                atomic_write_csv(path, _pad(rows))
            score = frac + 0.1 * cont
            if best_score is None or score > best_score:
                best, best_score = p, score
                print(f"{name} {k}: face down {frac:.2f}, -fz {cont:.3f}", flush=True)
    atomic_write_text(DATA_DIR / "standup_search_chosen.json", json.dumps(best, indent=2) + "\n")
    # The front motion: the published keyframes with the tuck's ankle pitch and hip yaw-pitch
    # varied.
    path = DATA_DIR / "standup_front_grid.csv"
    grid_rows = []
    stance = w.stance_deg
    qadr = walker.joint_qpos_indices(w.model)
    for ankle, yaw_pitch in itertools.product((0.0, 35.0, 45.0, 55.0), (0.0, -89.0)):
        motion = dict(standup.FROM_FRONT)
        motion["LEG5"] = tuple((t, ankle if a == standup.FRONT_TUCK_ANKLE else a)
                               for t, a in standup.FROM_FRONT["LEG5"])
        motion["LEG1"] = tuple((t, yaw_pitch if a == -89.0 else a)
                               for t, a in standup.FROM_FRONT["LEG1"])
        rng = np.random.default_rng(STANDUP_POSE_SEED)
        ok = 0
        for _ in range(FRONT_GRID_POSES):
            standup.drop_lying(w.model, w.data, rng, "front", stance)
            sim.run_clamped(w.model, w.data,
                            standup.standup_controls(motion, stance, w.model.opt.timestep),
                            w.actuators, qadr)
            ok += standup.is_upright(w.model, w.data)
        grid_rows.append({"tuck_ankle_pitch": ankle, "tuck_hip_yaw_pitch": yaw_pitch,
                          "poses": FRONT_GRID_POSES, "success": ok / FRONT_GRID_POSES})
        print(grid_rows[-1], flush=True)
    atomic_write_csv(path, grid_rows)


#: Lying poses per setting of the front motion's grid.
FRONT_GRID_POSES = 12


def _pad(rows: list[dict]) -> list[dict]:
    """Rows with the union of their keys (in first-seen order), missing values empty."""
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    return [{k: r.get(k, "") for k in keys} for r in rows]


# ----------------------------------------------------------------------------------- gait report
#: Chains of random options on open ground per variant, and options per chain.
REPORT_CHAINS = 5
REPORT_OPTIONS = 100
#: Trials walking forward into the top wall, and options per trial.
WALL_TRIALS = 12
WALL_OPTIONS = 4
#: Stand-up trials per lying side (dropped on the back, on the front).
STANDUP_TRIALS = 25
#: Stand-up trials per lying side with the published keyframes (motion set 'spec'), for comparison.
SPEC_STANDUP_TRIALS = 10
#: Forward options timed by the speed test.
SPEED_OPTIONS = 200
#: Seed of the gait report.
REPORT_SEED = 20080702


def open_ground(variant: str, rng: np.random.Generator,
                chains: int | None = None, options: int | None = None
                ) -> tuple[list, list[dict]]:
    """Chained random options from varied starts; the records and the stand-ups after falls.

    After a fall the robot gets up physically where it lies (:func:`standup.get_up`, up to
    ``standup.MAX_ATTEMPTS`` attempts); only if every attempt fails is it placed on its feet.
    """
    w = Body.variant(variant)
    records, standups = [], []
    for chain in range(chains or REPORT_CHAINS):
        heading = float(rng.uniform(-np.pi, np.pi))
        gaits = measure.random_sequence(rng, options or REPORT_OPTIONS)
        recoveries = []
        chain_records = measure.chained_options(
            w, gaits, heading, lambda body, _r=recoveries: _r.append(body.recover()))
        fallen = [r for r in chain_records if r.fell]
        for fell, recovery in zip(fallen, recoveries, strict=True):
            for attempt, result in enumerate(recovery.attempts):
                standups.append({"variant": variant, "motions": "adapted", "start": "gait fall",
                                 "chain": chain, "gait": fell.gait, "attempt": attempt,
                                 "side": result.side, "turns": result.turns,
                                 "success": result.success, "seconds": result.seconds})
        records += chain_records
    return records, standups


def into_wall(variant: str, rng: np.random.Generator) -> dict:
    """Walking forward into the top wall in the field env: falls and stand-ups."""
    from hrl.envs.field3d.env import HumanoidField, HumanoidFieldConfig

    env = HumanoidField(seed=int(rng.integers(2**31)),
                        config=HumanoidFieldConfig(variant=variant, time_limit=1e9))
    options = falls = attempts = standups = assisted = 0
    recovery_time = 0.0
    for _ in range(WALL_TRIALS):
        env.reset()
        x = float(rng.uniform(0.5, 2.0))
        env.body.stand((x, 4.4), 0.0)
        for _ in range(WALL_OPTIONS):
            before_falls, before_time = env.falls, env.sim_time
            env.step(0)
            options += 1
            if env.falls > before_falls:
                recovery_time += env.sim_time - before_time
        falls += env.falls
        attempts += env.standup_attempts
        standups += env.standups
        assisted += env.assisted_standups
    return {"wall_options": options, "wall_falls": falls, "wall_fall_rate": falls / options,
            "wall_standup_attempts": attempts, "wall_standups": standups,
            "wall_assisted": assisted,
            "wall_mean_option_time_with_fall": recovery_time / falls if falls else np.nan}


def standup_trials(variant: str, rng: np.random.Generator, motion_set: str = "adapted",
                   trials: int = STANDUP_TRIALS) -> list[dict]:
    """Single stand-up attempts after dropping the robot on its back, front (or side) at random."""
    w = Body.variant(variant, standup_motions=motion_set)
    rows = []
    for side in ("back", "front", "side") if motion_set == "adapted" else ("back", "front"):
        for trial in range(trials):
            standup.drop_lying(w.model, w.data, rng, side, w.stance_deg)
            result = w.get_up()
            rows.append({"variant": variant, "motions": motion_set,
                         "start": f"dropped on {side}", "chain": trial, "gait": "",
                         "attempt": 0, "side": result.side, "turns": result.turns,
                         "success": result.success, "seconds": result.seconds})
    return rows


#: Falls collected by :func:`push_trials`, and the most pushes tried.
PUSH_FALLS = 40
PUSH_TRIES = 400


def push_trials(variant: str, rng: np.random.Generator, falls: int = PUSH_FALLS) -> list[dict]:
    """Stand-ups after real falls in every direction: pushes while walking.

    The robot stands at a random heading and walks a random gait for 0.25–1.25 s; then its torso
    gets a horizontal velocity of 0.8–1.6 m/s in a random direction and it walks a whole option
    of the same gait. If it falls, one stand-up attempt is recorded; until ``falls`` falls (or
    :data:`PUSH_TRIES` pushes).
    """
    import mujoco

    w = Body.variant(variant)
    free = int(np.flatnonzero(w.model.jnt_type == mujoco.mjtJoint.mjJNT_FREE)[0])
    dof = int(w.model.jnt_dofadr[free])
    rows = []
    for trial in range(PUSH_TRIES):
        if len(rows) == falls:
            break
        w.stand((0.0, 0.0), float(rng.uniform(-np.pi, np.pi)))
        g = gait_lib.GAIT_NAMES[int(rng.integers(len(gait_lib.GAIT_NAMES)))]
        w.run(w.controls(g)[:int(rng.uniform(0.25, 1.25) / w.timestep)])
        angle, speed = rng.uniform(-np.pi, np.pi), rng.uniform(0.8, 1.6)
        w.data.qvel[dof:dof + 2] += speed * np.array([np.cos(angle), np.sin(angle)])
        if not w.option(g).fell:
            continue
        result = w.get_up()
        rows.append({"variant": variant, "motions": "adapted", "start": "pushed while walking",
                     "chain": trial, "gait": g, "attempt": 0, "side": result.side,
                     "turns": result.turns, "success": result.success,
                     "seconds": result.seconds})
    return rows


def standup_summary(rows: list[dict]) -> dict:
    """Success rates and mean durations of stand-up attempts by how they started."""
    out = {}
    spec = [r for r in rows if r["motions"] == "spec"]
    for side in ("back", "front"):
        sel = [r for r in spec if r["start"] == f"dropped on {side}"]
        out[f"spec_standup_{side}_n"] = len(sel)
        out[f"spec_standup_{side}_success"] = (sum(r["success"] for r in sel) / len(sel)
                                               if sel else np.nan)
    rows = [r for r in rows if r["motions"] == "adapted"]
    for key, start in (("back", "dropped on back"), ("front", "dropped on front"),
                       ("side", "dropped on side"), ("push", "pushed while walking"),
                       ("fall", "gait fall")):
        sel = [r for r in rows if r["start"] == start]
        ok = [r for r in sel if r["success"]]
        out[f"standup_{key}_n"] = len(sel)
        out[f"standup_{key}_success"] = len(ok) / len(sel) if sel else np.nan
        out[f"standup_{key}_seconds"] = (float(np.mean([r["seconds"] for r in ok]))
                                         if ok else np.nan)
    falls = [r for r in rows if r["start"] == "gait fall" and r["attempt"] == 0]
    for side in ("back", "side", "front"):
        sel = [r for r in rows if r["start"] == "gait fall" and r["side"] == side]
        out[f"standup_fall_{side}_n"] = len(sel)
        out[f"standup_fall_{side}_success"] = (sum(r["success"] for r in sel) / len(sel)
                                               if sel else np.nan)
    out["open_falls"] = len(falls)
    out["open_assisted"] = sum(
        1 for r in rows if r["start"] == "gait fall"
        and r["attempt"] == standup.MAX_ATTEMPTS - 1 and not r["success"])  # all failed
    return out


def speed(args: argparse.Namespace) -> None:
    """Repeated speed tests of the calibrated gait at its step and at 5 ms; appends to speed.csv.

    Each repeat runs :func:`speed_test` in this one process (one core); the load average shows
    how busy the machine was.
    """
    path = DATA_DIR / "speed.csv"
    rows = read_csv(path)
    stamp = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    for repeat in range(args.repeats):
        for timestep in (walker.walker_config("calibrated").timestep, 0.005):
            row = speed_test("calibrated", timestep=timestep)
            rows.append({"date": stamp, "repeat": repeat, "timestep": timestep, **row})
            atomic_write_csv(path, rows)
            print(rows[-1], flush=True)


def speed_test(variant: str, options: int = SPEED_OPTIONS, timestep: float | None = None
               ) -> dict:
    """Simulated seconds per wall-clock second of the gait on one core (one process).

    Runs ``options`` forward options (inside ``mujoco.rollout``, single-threaded) after a warm-up,
    timing wall-clock and process CPU time, and records the load average before and after.
    """
    import time

    w = Body.variant(variant, timestep)
    w.stand()
    w.option("forward")
    load_before = os.getloadavg()
    wall, cpu = time.perf_counter(), time.process_time()
    for _ in range(options):
        if w.option("forward").fell:
            w.stand()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    simulated = options * gait_lib.OPTION_DURATION
    return {"sim_speed": simulated / wall, "sim_speed_cpu": simulated / cpu,
            "speed_options": options, "load_before": load_before[0],
            "load_after": os.getloadavg()[0]}


def gait_report(args: argparse.Namespace) -> None:
    """Measures both variants: gait_report.csv (a row per variant), options and stand-ups CSVs."""
    path = DATA_DIR / "gait_report.csv"
    write_manifest("gait_report", "gait-report", {
        "seed": args.seed, "chains": REPORT_CHAINS, "options_per_chain": REPORT_OPTIONS,
        "wall_trials": WALL_TRIALS, "wall_options": WALL_OPTIONS,
        "standup_trials_per_side": STANDUP_TRIALS,
        "spec_standup_trials_per_side": SPEC_STANDUP_TRIALS, "push_falls": PUSH_FALLS,
        "speed_options": SPEED_OPTIONS,
        "variants": {v: {"gait": dataclasses.asdict(gait_lib.gait_parameters(v)),
                         "body": dataclasses.asdict(walker.walker_config(v))}
                     for v in ("literal", "calibrated")}})
    rows = [r for r in read_csv(path)]
    done = {r["variant"] for r in rows}
    standup_path = DATA_DIR / "standups.csv"
    standup_rows = [r for r in read_csv(standup_path) if r["variant"] in done]
    for i, variant in enumerate(("literal", "calibrated")):
        if variant in done:
            continue
        rng = np.random.default_rng([args.seed, i])
        records, fall_standups = open_ground(variant, rng)
        atomic_write_csv(DATA_DIR / f"options_{variant}.csv",
                         [dataclasses.asdict(r) for r in records])
        trials = (standup_trials(variant, rng)
                  + standup_trials(variant, rng, "spec", SPEC_STANDUP_TRIALS)
                  + push_trials(variant, rng))
        standup_rows += fall_standups + trials
        atomic_write_csv(standup_path, standup_rows)
        row = {"variant": variant, **measure.summarise(records),
               **into_wall(variant, rng), **standup_summary(fall_standups + trials),
               **speed_test(variant)}
        rows.append(row)
        atomic_write_csv(path, rows)
        print(variant, row, flush=True)


# ----------------------------------------------------------------------------------- time step
#: Physics steps compared by ``timestep-check`` (s): the literal body's 5 ms, the field task's
#: 1/150 s, 8 ms and 10 ms.
CHECK_TIMESTEPS = (0.005, 1 / 150, 0.008, 0.01)
#: Seeds of the random chains of the time-step check (the stage-4 form, 6 × 50 options).
CHECK_SEED = 500


def timestep_check(args: argparse.Namespace) -> None:
    """The chosen gait and the stand-ups at several physics steps: does a longer step change them?

    For each step: stage 4's random chains (6 × 50 options, the same seeds for every step), 10
    stand-ups dropped on each side, and the speed in simulated seconds per CPU second.
    """
    import time

    chosen = json.loads((DATA_DIR / "calibration_chosen.json").read_text())
    write_manifest("timestep_check", "timestep-check", {
        "timesteps": CHECK_TIMESTEPS, "seed": CHECK_SEED, "chains": LONG_CHAINS,
        "options_per_chain": LONG_OPTIONS, "standups_per_side": 10, "setting": chosen})
    path = DATA_DIR / "timestep_check.csv"
    rows = read_csv(path)
    done = {round(float(r["timestep"]), 9) for r in rows}
    for dt in CHECK_TIMESTEPS:
        if round(dt, 9) in done:
            continue
        setting = dict(chosen, timestep=dt)
        cpu = time.process_time()
        row = evaluate_long(setting, [CHECK_SEED + i for i in range(LONG_CHAINS)])
        cpu = time.process_time() - cpu
        n = sum(row[f"{g}_n"] for g in gait_lib.GAIT_NAMES)
        w = Body.alone(*split_setting(setting))
        rng = np.random.default_rng(CHECK_SEED)
        for side in ("back", "front"):
            ok = 0
            for _ in range(10):
                standup.drop_lying(w.model, w.data, rng, side, w.stance_deg)
                ok += w.get_up().success
            row[f"standup_{side}_success"] = ok / 10
        row.update(sim_speed_cpu=n * gait_lib.OPTION_DURATION / cpu, load=os.getloadavg()[0])
        rows.append(row)
        atomic_write_csv(path, rows)
        print(f"timestep {dt:.5f}: falls {row['fall_rate']:.3f}, speed {row['sim_speed_cpu']:.0f}x",
              flush=True)


# ----------------------------------------------------------------------------------- renders
def render(args: argparse.Namespace) -> None:
    """Figs. 1.1, 1.3 and 2.2, the stand-up grid, and one gait cycle's joint angles."""
    import matplotlib

    matplotlib.use("Agg")
    import mujoco

    from hrl.envs.field3d.env import HumanoidField, HumanoidFieldConfig

    write_manifest("renders", "render", {"width": args.width, "height": args.height,
                                         "seed": args.seed})
    football_figure(DATA_DIR / "fig1_1_field.png")
    env = HumanoidField(seed=args.seed, config=HumanoidFieldConfig())
    env.reset()
    env.body.stand((1.2, 2.2), -0.4)  # a fixed, pleasing pose for the figure
    m, d = env.physics.model.ptr, env.physics.data.ptr
    with mujoco.Renderer(m, args.height, args.width) as r:
        cam = mujoco.MjvCamera()
        cam.lookat[:] = [2.5, 2.3, 0.0]
        cam.distance, cam.azimuth, cam.elevation = 6.8, 90.0, -45.0
        r.update_scene(d, cam)
        _save_png(DATA_DIR / "fig2_2_field.png", r.render())
        cam.distance, cam.elevation, cam.azimuth = 7.2, -90.0, 90.0
        cam.lookat[:] = [2.5, 2.5, 0.0]
        r.update_scene(d, cam)
        _save_png(DATA_DIR / "fig2_2_field_top.png", r.render())
    robot_figure(DATA_DIR / "fig1_3_robot.png")
    # One gait cycle: commanded vs achieved hip, knee and ankle pitch, both variants.
    rows = []
    for variant in ("literal", "calibrated"):
        w = Body.variant(variant)
        w.stand()
        controls = w.controls("forward")
        states = w.run(controls)
        qadr = walker.joint_qpos_indices(w.model)
        q = states[:, sim.qpos_slice(w.model)][:, qadr]
        dt = w.model.opt.timestep
        for k in range(int(1.0 / dt), int(1.5 / dt)):
            for joint in ("LLEG2", "LLEG4", "LLEG5"):
                j = walker.JOINT_NAMES.index(joint)
                rows.append({"variant": variant, "t": round((k + 1) * dt - 1.0, 6),
                             "joint": joint, "commanded_deg": np.rad2deg(controls[k, j]),
                             "achieved_deg": np.rad2deg(q[k, j])})
    atomic_write_csv(DATA_DIR / "gait_cycle.csv", rows)
    standup_grid(DATA_DIR / "fig_standup.png")
    print("renders written to", DATA_DIR)


#: Where Fig. 1.1's robots stand, (x, y, heading), and the camera (azimuth, elevation,
#: distance, look-at point) over the football field.
FOOTBALL_ROBOTS = {"red/": (-0.6, 0.25, -np.pi / 2), "blue/": (2.0, -1.0, np.pi / 2 + 0.4)}
FOOTBALL_CAMERA = (90.0, -33.0, 11.6, (0.0, 0.4, 0.0))


def football_figure(path: Path, width: int = 1280, height: int = 720) -> None:
    """Fig. 1.1: the 12 × 8 m field, two goals, the ball and two robots, with a score bar."""
    import matplotlib.pyplot as plt
    import mujoco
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
    for _ in range(int(round(0.5 / m.opt.timestep))):  # let the feet settle on the grass
        mujoco.mj_step(m, d)
    azimuth, elevation, distance, lookat = FOOTBALL_CAMERA
    with mujoco.Renderer(m, height, width) as r:
        cam = mujoco.MjvCamera()
        cam.lookat[:] = lookat
        cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
        r.update_scene(d, cam)
        image = r.render()
    fig = plt.figure(figsize=(width / 160, height / 160), dpi=160)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(image)
    ax.axis("off")
    ax.text(0.5, 0.975, "Red 0 : 0 Blue      BeforeKickOff      t = 0.00", transform=ax.transAxes,
            ha="center", va="top", fontsize=11, family="monospace", color="white",
            bbox=dict(fc="black", alpha=0.55, lw=0, pad=4))
    _save_figure(fig, path, dpi=160)


#: Fig. 1.3's labels: the joints that share an anchor, and what they turn.
ROBOT_LABELS: tuple[tuple[tuple[str, ...], str], ...] = (
    (("HEAD1",), "neck yaw"), (("HEAD2",), "head pitch"),
    (("ARM1", "ARM2"), "shoulder pitch, roll"), (("ARM3", "ARM4"), "upper-arm yaw, elbow"),
    (("LEG1", "LEG2", "LEG3"), "hip yaw-pitch, pitch, roll"), (("LEG4",), "knee"),
    (("LEG5", "LEG6"), "ankle pitch, roll"),
)


def robot_label_groups(sides: str) -> list[tuple[list[str], str]]:
    """Fig. 1.3's labels for the robot's ``sides`` ('L', 'R' or 'LR'): (joints, what they turn).

    Every one of the 22 joints is in exactly one label when ``sides`` is 'LR'.
    """
    groups = []
    for joints, what in ROBOT_LABELS:
        if joints[0].startswith("HEAD"):
            groups.append((list(joints), what))
            continue
        for side in sides:
            groups.append(([side + j for j in joints], what))
    return groups


def _spread(wanted: list[float], gap: float, low: float, high: float) -> list[float]:
    """Positions near ``wanted`` (sorted ascending) at least ``gap`` apart inside [low, high]."""
    out = list(wanted)
    for i in range(1, len(out)):
        out[i] = max(out[i], out[i - 1] + gap)
    if out and out[-1] > high:
        out[-1] = high
        for i in range(len(out) - 2, -1, -1):
            out[i] = min(out[i], out[i + 1] - gap)
    if out and out[0] < low:
        out[0] = low
        for i in range(1, len(out)):
            out[i] = max(out[i], out[i - 1] + gap)
    return out


def _short_names(joints: list[str]) -> str:
    """``["RLEG1", "RLEG2", "RLEG3"]`` as ``"RLEG1, 2, 3"``."""
    return ", ".join([joints[0]] + [j[-1] for j in joints[1:]])


def robot_figure(path: Path) -> None:
    """Fig. 1.3: the robot from the front (a) and the right (b), every joint labelled.

    Each label names the joints at one anchor (RLEG1, 2, 3 for RLEG1, RLEG2 and RLEG3); labels
    stand in columns beside the render with a leader line to the anchor. From the front the
    robot's right side is on the left of the picture and every joint is labelled; from the right
    side the left side's joints hide behind the right's. (What each joint turns is Table 1.1's.)
    """
    import matplotlib.pyplot as plt

    w = Body.variant("calibrated")
    w.stand()
    height = 660
    widths = {"a": 330, "b": 320}  # image pixels of each view
    ppi = 160.0  # image pixels per inch of the figure
    columns_in = {"a": (0.95, 0.95), "b": (0.1, 0.95)}  # label columns' widths (in)
    gap_in, top_in = 0.15, 0.3
    fig_w = sum(a + widths[k] / ppi + b for k, (a, b) in columns_in.items()) + gap_in
    fig_h = height / ppi + top_in
    fig = plt.figure(figsize=(fig_w, fig_h))
    # (letter, title, azimuth, robot sides labelled on the picture's left and right)
    views = (("a", "front", -90.0, "R", "L"), ("b", "right side", 180.0, "", "R"))
    x0 = 0.0
    for letter, title, azimuth, left, right in views:
        a, b = columns_in[letter]
        width = widths[letter]
        image_in = (width / ppi, height / ppi)
        ax = fig.add_axes(((x0 + a) / fig_w, 0, image_in[0] / fig_w, image_in[1] / fig_h))
        x0 += a + image_in[0] + b + gap_in
        image, pixels = _robot_view(w.model, w.data, azimuth, height, width)
        ax.imshow(image, extent=(0, width, height, 0))
        columns = {"left": robot_label_groups(left) if left else [],
                   "right": robot_label_groups(right)}
        if letter == "a":  # the head's two labels go one to each side
            columns["left"] = [g for g in columns["left"] if g[0][0] != "HEAD1"]
            columns["right"] = [g for g in columns["right"] if g[0][0] != "HEAD2"]
        gap = 0.23 * ppi
        for where, groups in columns.items():
            anchors = [pixels[joints[0]] for joints, _ in groups]
            order = np.argsort([v for _, v in anchors])
            ys = _spread([anchors[i][1] for i in order], gap=gap, low=gap / 2,
                         high=height - gap / 2)
            x_text = -0.08 * ppi if where == "left" else width + 0.08 * ppi
            for i, y in zip(order, ys, strict=True):
                u, v = anchors[i]
                ax.annotate(_short_names(groups[i][0]), (u, v), xytext=(x_text, y),
                            textcoords="data", ha="right" if where == "left" else "left",
                            va="center", fontsize=10,
                            arrowprops=dict(arrowstyle="-", color="crimson", lw=0.8,
                                            shrinkA=1, shrinkB=2),
                            annotation_clip=False)
                ax.plot(u, v, "o", ms=4.5, color="crimson", mec="white", mew=0.6)
        ax.set_xlim(0, width)
        ax.set_ylim(height, 0)
        ax.text(0.5, 1.0 + 0.05 / image_in[1], f"({letter}) {title}", transform=ax.transAxes,
                ha="center", va="bottom", fontsize=10)
        ax.axis("off")
    _save_figure(fig, path, dpi=int(ppi))


#: Seconds between the stand-up grid's frames, and frames per row of the grid.
FILMSTRIP_EVERY = 0.75
GRID_COLUMNS = 4


def standup_grid(path: Path) -> None:
    """A stand-up attempt from the back (upper block) and from the front (lower block).

    Frames every :data:`FILMSTRIP_EVERY` seconds from the start of the attempt, read left to
    right and row by row, each block headed by where the robot starts; the frame at 0 s is left
    out (the robot lies still for the first second, as at 0.75 s).
    """
    import matplotlib.pyplot as plt
    import mujoco

    w = Body.variant("calibrated")
    stance = w.stance_deg
    m, d = w.model, w.data
    frames: dict[str, list] = {}
    seconds: dict[str, float] = {}
    with mujoco.Renderer(m, 300, 400) as r:
        for side in ("back", "front"):
            for seed in range(20):  # the first seeded drop that ends lying on that side
                standup.drop_lying(m, d, np.random.default_rng(seed), side, stance)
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
                _images.append(r.render())

            seconds[side] = standup.get_up(m, d, stance, on_step=snap,
                                           every=FILMSTRIP_EVERY).seconds
            frames[side] = images[1:]  # the first second the robot lies still: one frame of it
    rows = {side: -(-len(images) // GRID_COLUMNS) for side, images in frames.items()}
    n_rows = sum(rows.values())
    fig = plt.figure(figsize=(10, 2.0 * n_rows + 0.5 * len(rows)))
    grid = fig.add_gridspec(n_rows + len(rows), GRID_COLUMNS,
                            height_ratios=sum(([0.22] + [1.0] * rows[s] for s in frames), []),
                            hspace=0.25, wspace=0.04)
    row = 0
    for side, images in frames.items():
        head = fig.add_subplot(grid[row, :])
        head.axis("off")
        head.text(0.0, 0.0, f"From the {side}: the attempt takes {seconds[side]:.2f} s",
                  fontsize=11,
                  fontweight="bold", va="bottom")
        row += 1
        for k, image in enumerate(images):
            ax = fig.add_subplot(grid[row + k // GRID_COLUMNS, k % GRID_COLUMNS])
            ax.imshow(image)
            ax.set_xticks([])
            ax.set_yticks([])
            ax.text(0.03, 0.95, f"{(k + 1) * FILMSTRIP_EVERY:.2f} s", transform=ax.transAxes,
                    fontsize=9, va="top", color="white",
                    bbox=dict(fc="black", alpha=0.5, lw=0, pad=1.5))
        row += rows[side]
    _save_figure(fig, path, dpi=110)


def _save_figure(fig, path: Path, dpi: int) -> None:
    import matplotlib.pyplot as plt

    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=dpi, bbox_inches="tight", pad_inches=0.05)
    os.replace(tmp, path)
    plt.close(fig)


def _save_png(path: Path, image: np.ndarray) -> None:
    import matplotlib.pyplot as plt

    tmp = path.with_suffix(".tmp.png")
    plt.imsave(tmp, image)
    os.replace(tmp, path)


def _robot_view(model, data, azimuth: float, height: int, width: int):
    """A render of the robot and the pixel positions of its 22 joint anchors."""
    import mujoco

    cam = mujoco.MjvCamera()
    torso = data.xpos[model.body("nao/torso").id]
    cam.lookat[:] = [torso[0], torso[1], 0.27]
    cam.distance, cam.azimuth, cam.elevation = 0.8, azimuth, 0.0
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    with mujoco.Renderer(model, height, width) as r:
        r.update_scene(data, cam)
        image = r.render()
        glcam = r.scene.camera[0]
        pos, fwd, up = (np.array(glcam.pos), np.array(glcam.forward), np.array(glcam.up))
        top, near = glcam.frustum_top, glcam.frustum_near
    right = np.cross(fwd, up)
    pixels = {}
    for name in walker.JOINT_NAMES:
        p = data.xanchor[model.joint("nao/" + name).id] - pos
        z = p @ fwd
        x, y = (p @ right) * near / z, (p @ up) * near / z
        pixels[name] = (width / 2 + x / top * height / 2, height / 2 - y / top * height / 2)
    return image, pixels


# ----------------------------------------------------------------------------------- CLI
def main(argv: list[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(prog="python -m hrl.envs.field3d.report",
                                     description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("calibrate", help="grid search of the gait's scales")
    p.add_argument("--seed", type=int, default=CALIBRATION_SEED)
    p.set_defaults(func=calibrate)
    p = sub.add_parser("standup-search", help="search the roll-over; grid of the front motion")
    p.set_defaults(func=standup_search)
    p = sub.add_parser("timestep-check", help="the chosen gait at several physics steps")
    p.set_defaults(func=timestep_check)
    p = sub.add_parser("speed", help="time the calibrated gait on one core (appends)")
    p.add_argument("--repeats", type=int, default=3)
    p.set_defaults(func=speed)
    p = sub.add_parser("gait-report", help="measure the literal and calibrated gaits")
    p.add_argument("--seed", type=int, default=REPORT_SEED)
    p.set_defaults(func=gait_report)
    p = sub.add_parser("render", help="Figs. 1.1, 1.3, 2.2, the stand-up grid and the gait cycle")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--width", type=int, default=960)
    p.add_argument("--height", type=int, default=720)
    p.set_defaults(func=render)
    args = parser.parse_args(argv)
    args.func(args)


if __name__ == "__main__":
    sys.exit(main())
