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

import dm_env
import numpy as np
import pandas as pd
from joblib import Parallel, delayed
from tqdm.auto import tqdm

from hrl.agent import Agent, run_episode
from hrl.experiments import store
from hrl.experiments.registry import Experiment
from hrl.hedger import QFunction, warm_up
from hrl.options import Subgoal, pretrain, primitives

#: Resolution of the stored policy maps (Figs. 2.6, 2.8 and 3.1-3.6), in metres.
MAP_RESOLUTION = 1.0
#: Runs after which the policy maps are stored: run 0 (Fig. 2.8) and the last run (Fig. 2.6).
MAP_AFTER_RUNS = (0, -1)
#: Runs whose trajectories are stored (Fig. 2.8 overlays run 1 on the policy after run 0).
TRAJECTORY_RUNS = (0, 1)
#: Map values where no choice is preferred (all values tie) and where none is available.
TIE, UNDEFINED = -1, -2


def greedy_map(q: QFunction, states: np.ndarray, available: np.ndarray | None = None
               ) -> np.ndarray:
    """The greedy choice at each of ``states``.

    ``TIE`` where the values of all the (two or more) available choices tie, ``UNDEFINED``
    where nothing is available (``available``: (n, n_actions) booleans, all by default).
    """
    n = len(states)
    values = q.predict(np.repeat(states, q.n_actions, axis=0),
                       np.tile(np.arange(q.n_actions), n)).q.reshape(n, q.n_actions)
    if available is not None:
        values = np.where(available, values, -np.inf)
    best = values.argmax(axis=1)
    top = values[np.arange(n), best][:, None]
    choices = np.full(n, q.n_actions) if available is None else available.sum(axis=1)
    best[(np.sum(values == top, axis=1) == choices) & (choices > 1)] = TIE
    if available is not None:
        best[~available.any(axis=1)] = UNDEFINED
    return best.astype(np.int8)


def seed_generators(seed: int) -> tuple[np.random.Generator, ...]:
    """The generators of experiment ``seed``.

    The world's and the agent's, then the world's and the learner's of the options'
    pre-training (a stream of their own).
    """
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    return tuple(np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(4))


def build(experiment: Experiment, seed: int) -> tuple[dm_env.Environment, Agent, dict]:
    """The environment and the agent of experiment ``seed``, options pre-trained.

    Returns them with the arrays the pre-training leaves (each pre-trained option's steps per
    pre-training run, for the record).
    """
    env_rng, agent_rng, pre_env_rng, pre_agent_rng = seed_generators(seed)
    env = experiment.env.make(env_rng)
    n_actions = env.action_spec().num_values
    dim = env.observation_spec().shape[0]
    options = primitives(env.action_names)
    arrays = {}
    for spec in experiment.options:
        option = Subgoal(spec, n_actions, experiment.hedger, experiment.agent, agent_rng)
        if len(spec.centre) != dim:
            raise ValueError(f"option {spec.name!r} has a {len(spec.centre)}-dimensional centre "
                             f"in a {dim}-dimensional state space")
        if spec.pretrain_runs:
            arrays[f"{spec.name}_pretrain_steps"] = pretrain(
                option, experiment.env.make(pre_env_rng), spec.pretrain_runs, pre_agent_rng,
                experiment.hedger.gamma)
        options.append(option)
    return env, Agent(options, dim, experiment.hedger, experiment.agent, agent_rng), arrays


def option_map(option: Subgoal, states: np.ndarray) -> np.ndarray:
    """A sub-goal option's greedy action on ``states``; ``UNDEFINED`` outside its I."""
    inside = np.array([option.available(s) for s in states])
    return greedy_map(option.learner.q, states,
                      np.repeat(inside[:, None], option.learner.q.n_actions, axis=1))


def policy_maps(agent: Agent, states: np.ndarray, label: str) -> dict[str, np.ndarray]:
    """The top level's greedy option and each sub-goal option's greedy action on ``states``."""
    available = None if all(o.everywhere for o in agent.options) else np.array(
        [[o.available(s) for o in agent.options] for s in states])
    maps = {f"policy_{label}": greedy_map(agent.q, states, available)}
    for option in agent.options:
        if not option.primitive:
            maps[f"{option.name}_policy_{label}"] = option_map(option, states)
    return maps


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
    env, agent, arrays = build(experiment, seed)
    grid = getattr(experiment.env, "map_states", None)
    if grid is not None:
        xs, ys, states = grid(MAP_RESOLUTION)
        arrays.update(map_x=xs, map_y=ys)
        shape = (len(ys), len(xs))
        for option in agent.options:
            if not option.primitive and option.spec.pretrain_runs:
                arrays[f"{option.name}_policy_pretrained"] = option_map(option,
                                                                        states).reshape(shape)
    map_runs = {r % runs for r in MAP_AFTER_RUNS}
    record = getattr(env, "run_record", None)
    rows = []
    for r in range(runs):
        result = run_episode(env, agent)
        rows.append({"seed": seed, "run": r, "steps": result.steps, "seconds": result.seconds,
                     "cpu_seconds": result.cpu_seconds, "reached_goal": result.reached_goal,
                     "samples": len(agent.q), "decisions": result.decisions,
                     "option_calls": result.option_calls, "option_steps": result.option_steps,
                     **(record() if record else {})})
        if r in TRAJECTORY_RUNS:
            arrays[f"trajectory_{r}"] = result.trajectory.astype(np.float32)
        if r in map_runs and grid is not None:
            arrays.update({k: v.reshape(shape)
                           for k, v in policy_maps(agent, states, f"after_{r}").items()})
    return pd.DataFrame(rows), arrays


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
    code = {"source_sha256": store.source_hash(), **store.git_version()}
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
    """Whether two tables of runs agree in every column they share but the time measurements."""
    cols = [c for c in a.columns if c in b.columns and c not in store.TIME_COLUMNS]
    a = a[cols].sort_values(["seed", "run"]).reset_index(drop=True)
    b = b[cols].sort_values(["seed", "run"]).reset_index(drop=True)
    return a.astype("int64").equals(b.astype("int64"))



