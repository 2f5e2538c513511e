"""The runner: seeds, parallel jobs, progress and resume, writing tidy results to ``data/``.

``run_seed`` is the whole of one experiment (one seed): it depends on nothing but the experiment
and the seed, so serial and parallel runs give the same numbers and a finished seed need never
be run again. ``run`` runs many seeds, writes each one as it finishes and skips those already
cached.
"""

from __future__ import annotations

import os
import re
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
from joblib import Parallel, delayed
from tqdm.auto import tqdm

from hrl.agent import Agent, run_episode
from hrl.envs.two_room import TwoRoom, TwoRoomConfig
from hrl.experiments import store
from hrl.experiments.registry import Experiment
from hrl.hedger import QFunction, warm_up

#: Resolution of the stored policy maps (Figs. 2.6 and 2.8), in metres.
MAP_RESOLUTION = 1.0
#: Runs after which the policy map is stored: run 0 (Fig. 2.8) and the last run (Fig. 2.6).
MAP_AFTER_RUNS = (0, -1)
#: Runs whose trajectories are stored (Fig. 2.8 overlays run 1 on the policy after run 0).
TRAJECTORY_RUNS = (0, 1)
#: The library files whose code determines a seed's numbers; their hash goes in the manifest.
SOURCES = ("hedger.py", "kernels.py", "agent.py", "envs/two_room.py", "experiments/registry.py",
           "experiments/runner.py")


def map_grid(config: TwoRoomConfig) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres (x, y) of the policy maps over the field."""
    xs = np.arange(0.0, config.width, MAP_RESOLUTION) + MAP_RESOLUTION / 2
    ys = np.arange(0.0, config.height, MAP_RESOLUTION) + MAP_RESOLUTION / 2
    return xs, ys


def greedy_map(q: QFunction, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """The greedy action at each grid point, (len(ys), len(xs)); -1 where all values tie."""
    gx, gy = np.meshgrid(xs, ys)
    states = np.repeat(np.column_stack([gx.ravel(), gy.ravel()]), q.n_actions, axis=0)
    actions = np.tile(np.arange(q.n_actions), gx.size)
    values = q.predict(states, actions).q.reshape(gx.size, q.n_actions)
    best = values.argmax(axis=1)
    best[np.all(values == values[:, :1], axis=1)] = -1
    return best.reshape(gx.shape).astype(np.int8)


def seed_generators(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """The world's and the agent's generators for experiment ``seed``."""
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    env_seq, agent_seq = np.random.SeedSequence(seed).spawn(2)
    return np.random.default_rng(env_seq), np.random.default_rng(agent_seq)


def run_seed(experiment: Experiment, seed: int, runs: int | None = None
             ) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
    """Runs experiment ``seed`` of ``experiment``: its table rows and its arrays.

    Args:
        experiment: what to run.
        seed: the experiment's seed.
        runs: how many runs (the experiment's by default); a shorter run gives exactly the
            first rows of the full one.
    """
    runs = experiment.runs if runs is None else runs
    warm_up()  # so that no run's time includes loading the compiled kernels
    env_rng, agent_rng = seed_generators(seed)
    env = TwoRoom(env_rng, experiment.env)
    dim = env.observation_spec().shape[0]
    agent = Agent(env.action_spec().num_values, dim, experiment.hedger, experiment.agent,
                  agent_rng)
    xs, ys = map_grid(experiment.env)
    map_runs = {r % runs for r in MAP_AFTER_RUNS}
    rows, arrays = [], {"map_x": xs, "map_y": ys}
    for r in range(runs):
        result = run_episode(env, agent)
        rows.append((seed, r, result.steps, result.seconds, result.cpu_seconds,
                     result.reached_goal, len(agent.q)))
        if r in TRAJECTORY_RUNS:
            arrays[f"trajectory_{r}"] = result.trajectory.astype(np.float32)
        if r in map_runs:
            arrays[f"policy_after_{r}"] = greedy_map(agent.q, xs, ys)
    return pd.DataFrame(rows, columns=store.RUN_COLUMNS), arrays


def parse_seeds(text: str) -> list[int]:
    """Seeds from text like ``0-29``, ``3`` or ``0,2,5-7``; says what is allowed otherwise."""
    seeds: list[int] = []
    for part in text.split(","):
        match = re.fullmatch(r"\s*(\d+)(?:\s*-\s*(\d+))?\s*", part)
        lo, hi = (int(match[1]), int(match[2] or match[1])) if match else (0, -1)
        if hi < lo:
            raise ValueError(f"bad seed range {text!r}: use non-negative integers like '0-29', "
                             "'3' or '0,2,5-7' (low before high)")
        seeds.extend(range(lo, hi + 1))
    return sorted(set(seeds))


def _seed_task(experiment: Experiment, seed: int):
    start, load = time.perf_counter(), os.getloadavg()[0]
    rows, arrays = run_seed(experiment, seed)
    return seed, rows, arrays, time.perf_counter() - start, (load + os.getloadavg()[0]) / 2


def run(experiment: Experiment, seeds: list[int], jobs: int = 1, out: Path | None = None,
        progress: bool = True) -> Path:
    """Runs ``seeds`` of ``experiment`` into ``out/NAME`` (``data/NAME`` by default).

    Seeds already cached there are skipped; each finished seed is written at once, atomically,
    so an interrupted run resumes where it stopped. Returns the experiment's folder.
    """
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    folder = store.experiment_dir(experiment.name, out)
    folder.mkdir(parents=True, exist_ok=True)
    with store.exclusive(folder):
        return _run_locked(experiment, seeds, jobs, folder, out, progress)


def _run_locked(experiment, seeds, jobs, folder, out, progress) -> Path:
    manifest_path = folder / "manifest.json"
    runs_path = folder / "runs.csv"
    config = experiment.config()
    manifest = store.load_manifest(experiment.name, out) if manifest_path.exists() else None
    if manifest is not None and manifest["config"] != config:
        raise ValueError(f"{folder} holds results of a different configuration of "
                         f"{experiment.name}; remove it or choose another --out")
    if manifest is None:
        manifest = {"experiment": experiment.name, "description": experiment.description,
                    "config": config, "seeds": {}}
    table = pd.read_csv(runs_path) if runs_path.exists() else pd.DataFrame(
        columns=store.RUN_COLUMNS)
    done = {int(s) for s in manifest["seeds"]} & set(table["seed"].astype(int))
    todo = [s for s in seeds if s not in done]
    code = {"source_sha256": store.source_hash(SOURCES), **store.git_version()}
    other = sorted({s["code"]["source_sha256"][:12] for s in manifest["seeds"].values()}
                   - {code["source_sha256"][:12]})
    if other and todo:
        print(f"hrl: warning: {folder} holds seeds made by other code (source {', '.join(other)}"
              f", now {code['source_sha256'][:12]}); the manifest records which made each seed",
              file=sys.stderr)
    bar = tqdm(total=len(todo), desc=experiment.name, unit="seed", disable=not progress)
    results = Parallel(n_jobs=jobs, return_as="generator_unordered")(
        delayed(_seed_task)(experiment, s) for s in todo)
    for seed, rows, arrays, wall, load in results:
        store.write_npz(folder / "seeds" / f"{seed:03d}.npz", **arrays)
        table = pd.concat([table[table["seed"] != seed], rows]).sort_values(["seed", "run"])
        store.write_csv(runs_path, table)
        manifest["seeds"][str(seed)] = {"wall_seconds": round(wall, 3), "finished": store.now(),
                                        "load_average": round(load, 2), "jobs": jobs,
                                        "code": code}
        manifest.update(packages=store.package_versions(), machine=store.machine(),
                        jobs=jobs, updated=store.now(),
                        wall_seconds=round(sum(s["wall_seconds"]
                                               for s in manifest["seeds"].values()), 3))
        manifest["seeds"] = dict(sorted(manifest["seeds"].items(), key=lambda kv: int(kv[0])))
        store.write_json(manifest_path, manifest)
        bar.update(1)
    bar.close()
    return folder


def rows_equal(a: pd.DataFrame, b: pd.DataFrame) -> bool:
    """Whether two tables of runs agree in everything but the time measurements."""
    cols = [c for c in store.RUN_COLUMNS if c not in store.TIME_COLUMNS]
    a = a[cols].sort_values(["seed", "run"]).reset_index(drop=True)
    b = b[cols].sort_values(["seed", "run"]).reset_index(drop=True)
    return a.astype("int64").equals(b.astype("int64"))



