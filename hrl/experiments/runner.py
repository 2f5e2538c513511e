"""The runner: seeds, parallel jobs, progress and resume, writing tidy results to ``data/``.

``run_seed`` is the whole of one experiment (one seed): it depends on nothing but the experiment
and the seed, so serial and parallel runs give the same numbers and a finished seed need never
be run again. ``run`` runs many seeds, writes each one as it finishes and skips those already
cached.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import multiprocessing
import os
import re
import signal
import sys
import threading
import time
from pathlib import Path

import dm_env
import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from hrl.agent import Agent, run_episode
from hrl.discovery import Discovery
from hrl.experiments import store
from hrl.experiments.registry import Experiment, Measurement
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
        if spec.space == "state" and len(spec.centre) != dim:
            raise ValueError(f"option {spec.name!r} has a {len(spec.centre)}-dimensional centre "
                             f"in a {dim}-dimensional state space")
        option = Subgoal(spec, n_actions, experiment.hedger, experiment.agent, agent_rng, dim,
                         experiment.env.project(spec.space))
        if spec.pretrain_runs:
            arrays[f"{spec.name}_pretrain_steps"] = pretrain(
                option, experiment.env.make(pre_env_rng), spec.pretrain_runs, pre_agent_rng)
        options.append(option)
    return env, Agent(options, dim, experiment.hedger, experiment.agent, agent_rng), arrays


def option_map(option: Subgoal, states: np.ndarray, inside: np.ndarray | None = None
               ) -> np.ndarray:
    """A sub-goal option's greedy action on ``states``; ``UNDEFINED`` outside its I.

    ``inside``: whether each state lies in I, if already known.
    """
    if inside is None:
        inside = np.array([option.available(s) for s in states])
    return greedy_map(option.learner.q, states,
                      np.repeat(inside[:, None], option.learner.q.n_actions, axis=1))


def policy_maps(agent: Agent, states: np.ndarray, label: str) -> dict[str, np.ndarray]:
    """The top level's greedy option and each sub-goal option's greedy action on ``states``."""
    masks = [agent.available(s) for s in states]
    available = None if masks[0] is None else np.array(masks)
    maps = {f"policy_{label}": greedy_map(agent.q, states, available)}
    for i, option in enumerate(agent.options):
        if not option.primitive:
            maps[f"{option.name}_policy_{label}"] = option_map(option, states, available[:, i])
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
    if isinstance(experiment, Measurement):
        rows, arrays = experiment.task.run(seed)
        rows.insert(0, "seed", seed)
        rows.insert(1, "run", np.arange(len(rows)))
        return rows, arrays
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
    finder = None if experiment.discovery is None else Discovery(
        experiment.discovery, experiment.env.goal, env.action_spec().num_values,
        experiment.hedger, experiment.agent, experiment.env.project(experiment.discovery.space))
    rows, subgoals = [], []
    for r in range(runs):
        result = run_episode(env, agent)
        found = {}
        if finder is not None:  # the end-of-run hook: discovery hands new options over
            start = time.process_time()
            for g in finder.after_run(result.trajectory, result.actions, result.rewards,
                                      result.reached_goal, experiment.hedger.gamma):
                subgoals.append([r, *g])
            for option in finder.new_options:
                agent.add_option(option)
            found = {**finder.record(), "discovery_cpu_seconds": time.process_time() - start}
        rows.append({"seed": seed, "run": r, "steps": result.steps, "seconds": result.seconds,
                     "cpu_seconds": result.cpu_seconds, "reached_goal": result.reached_goal,
                     "samples": len(agent.q), "decisions": result.decisions,
                     "option_calls": result.option_calls, "option_steps": result.option_steps,
                     "option_offered": result.option_offered,
                     "unmoved_steps": result.unmoved_steps,
                     **(record() if record else {}), **found})
        if r in TRAJECTORY_RUNS:
            arrays[f"trajectory_{r}"] = result.trajectory.astype(np.float32)
        if r in map_runs and grid is not None:
            arrays.update({k: v.reshape(shape)
                           for k, v in policy_maps(agent, states, f"after_{r}").items()})
    if finder is not None:
        found = np.array(subgoals, dtype=float).reshape(-1, 1 + len(finder.goal))
        columns = experiment.env.describe(experiment.discovery.space, found[:, 1:])
        arrays["subgoals"] = np.column_stack([found[:, 0], *columns.values()])
        arrays["subgoals_columns"] = np.array(list(columns))
    return pd.DataFrame(rows), arrays


#: At most this many seeds in one ``hrl run``.
MAX_SEEDS = 10_000


def parse_seeds(text: str) -> list[int]:
    """Seeds from text like ``0-29``, ``3`` or ``0,2,5-7``; says what is allowed otherwise."""
    allowed = "use non-negative integers like '0-29', '3' or '0,2,5-7' (low before high)"
    if not text.strip():
        raise ValueError(f"no seeds given ({text!r}): {allowed}")
    ranges = []
    for part in text.split(","):
        match = re.fullmatch(r"\s*(\d+)(?:\s*-\s*(\d+))?\s*", part)
        lo, hi = (int(match[1]), int(match[2] or match[1])) if match else (0, -1)
        if hi < lo:
            raise ValueError(f"bad seed range {text!r}: {allowed}")
        ranges.append((lo, hi))
    if sum(hi - lo + 1 for lo, hi in ranges) > MAX_SEEDS:
        raise ValueError(f"too many seeds in {text!r}: at most {MAX_SEEDS} in one run")
    return sorted({s for lo, hi in ranges for s in range(lo, hi + 1)})


class Interrupted(Exception):
    """``hrl run`` was stopped by a signal; what it finished is kept."""

    def __init__(self, signum: int, folder: Path, name: str, kept: list[int], todo: list[int]):
        self.signum, self.folder, self.name, self.kept, self.todo = signum, folder, name, kept, todo
        super().__init__(self.message())

    @property
    def exit_code(self) -> int:
        """128 + the signal's number: 130 for Ctrl-C, 143 for SIGTERM."""
        return 128 + self.signum

    def message(self) -> str:
        """One line: what stopped the run, what was kept, how to resume."""
        what = signal.Signals(self.signum).name
        kept = f"seeds {store.seed_ranges(self.kept)}" if self.kept else "no new seed"
        return (f"interrupted by {what}: {self.name} kept {kept} in {self.folder}; "
                f"{len(self.todo)} left, resume with the same `hrl run` command")


def _seed_task(experiment: Experiment, seed: int):
    start, load = time.perf_counter(), os.getloadavg()[0]
    rows, arrays = run_seed(experiment, seed)
    return seed, rows, arrays, time.perf_counter() - start, (load + os.getloadavg()[0]) / 2


def _worker_start(parent: int) -> None:
    """A worker leaves signals to its parent and dies with it (Linux: PR_SET_PDEATHSIG)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def check_out(out, create: bool = True) -> Path | None:
    """``--out`` as a folder to write results under, or to read them from; else a clear error.

    With ``create`` the folder is made if missing and checked writable.
    """
    if out is None:
        return None
    if str(out).strip() == "":
        raise ValueError("--out is empty: give the folder to write results under (the default "
                         "is the repository's data/)")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} is a file, not a folder")
    if not create:
        return out
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"--out {out} cannot be created ({err.strerror})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise ValueError(f"--out {out} is not writable")
    return out


def run(experiment: Experiment, seeds: list[int], jobs: int = 1, out: Path | None = None,
        progress: bool = True, fresh: bool = False, beyond_declared: bool = False) -> Path:
    """Runs ``seeds`` of ``experiment`` into ``out/NAME`` (``data/NAME`` by default).

    Seeds already cached whole are skipped; a seed that is incomplete or damaged (rows missing,
    duplicated or altered, a seed file missing or altered) is run again, and said so. Each
    finished seed is written at once, atomically, so an interrupted run resumes where it
    stopped. Results of another configuration or other code are refused (``fresh`` discards
    them first). Seeds beyond the experiment's declared ones need ``beyond_declared``. A signal
    (Ctrl-C, SIGTERM) stops the workers and raises :class:`Interrupted`, keeping every
    finished seed. Returns the experiment's folder.
    """
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    if not seeds:
        raise ValueError("no seeds to run")
    beyond = [s for s in seeds if not 0 <= s < experiment.seeds]
    if beyond and not beyond_declared:
        raise ValueError(f"seeds {store.seed_ranges(beyond)} lie beyond {experiment.name}'s "
                         f"declared 0-{experiment.seeds - 1}; the chapters use only those")
    folder = store.experiment_dir(experiment.name, check_out(out))
    folder.mkdir(parents=True, exist_ok=True)
    with store.exclusive(folder):
        return _run_locked(experiment, seeds, jobs, folder, progress, fresh)


def _say(text: str) -> None:
    print(f"hrl: {text}", file=sys.stderr)


def _run_locked(experiment, seeds, jobs, folder, progress, fresh) -> Path:
    for p in store.remove_temporary(folder):
        _say(f"removed {p}, left by an interrupted write")
    manifest_path, runs_path = folder / store.MANIFEST, folder / store.RUNS
    if fresh:
        for p in [manifest_path, runs_path, *(folder / n for n in store.DERIVED),
                  *sorted((folder / store.SEEDS).glob("*.npz"))]:
            p.unlink(missing_ok=True)
    config = experiment.config()
    code = {"source_sha256": store.code_hash(experiment), **store.git_version()}
    manifest = None
    if manifest_path.exists():
        try:
            manifest = store.read_json(manifest_path)
        except store.CacheError as err:
            _say(f"{err}: nothing in {folder} can be vouched for; running its seeds again")
    if manifest is not None and manifest.get("config") != config:
        raise store.CacheError(f"{folder} holds results of another configuration of "
                               f"{experiment.name}; discard them with --fresh, or choose "
                               "another --out")
    if manifest is None:
        manifest = {"seeds": {}}
    manifest.update(experiment=experiment.name, description=experiment.description,
                    config=config)
    other = store.other_sources(manifest, code["source_sha256"])
    if other:
        raise store.CacheError(f"{folder} holds seeds made by other code (source "
                               f"{', '.join(other)}, now {code['source_sha256'][:12]}); one "
                               "folder never mixes them: remake them all with --fresh")
    try:
        text = runs_path.read_text() if runs_path.exists() else ""
    except (OSError, UnicodeDecodeError) as err:
        _say(f"{runs_path} cannot be read ({err}); running its seeds again")
        text = ""
    header, lines, junk = store.split_rows(text)
    if junk:
        _say(f"{runs_path}: dropping {junk} lines that are not whole rows")
    for seed in sorted(set(lines) - {int(s) for s in manifest["seeds"]}):
        _say(f"{runs_path}: dropping the rows of seed {seed}, which the manifest does not "
             "vouch for")
        del lines[seed]
    damaged = set()
    for key in sorted(manifest["seeds"], key=int):
        problem = store.seed_problem(folder, int(key), manifest["seeds"][key],
                                     lines.get(int(key)), experiment.runs)
        if problem:
            _say(f"seed {key} of {experiment.name} is damaged ({problem}): running it again")
            del manifest["seeds"][key]
            lines.pop(int(key), None)
            damaged.add(int(key))
    done = {int(s) for s in manifest["seeds"]}
    todo = sorted((set(seeds) | damaged) - done)
    if "columns" in manifest:
        header = ",".join(manifest["columns"]) + "\n"
    state = _Writer(folder, manifest, lines, header, jobs, code)
    if state.table_text() != text:  # drop what is not vouched for, before anything else
        state.write_table()
    state.write_manifest()
    state.write_derived()
    if not todo:
        return folder
    bar = tqdm(total=len(todo), desc=experiment.name, unit="seed", disable=not progress)
    kept: list[int] = []
    with _signals() as caught:
        try:
            if not isinstance(experiment, Measurement):
                warm_up()  # compiled once here; forked workers inherit it
            for result in _results(experiment, todo, jobs):
                with caught.deferred():
                    state.add(*result)
                kept.append(result[0])
                bar.update(1)
        except _Signal as sig:
            bar.close()
            store.remove_temporary(folder)
            raise Interrupted(sig.signum, folder, experiment.name, kept,
                              sorted(set(todo) - set(kept))) from None
    bar.close()
    return folder


class _Signal(Exception):
    def __init__(self, signum: int):
        self.signum = signum


class _Catcher:
    """Turns SIGINT and SIGTERM into ``_Signal``.

    Inside ``deferred()`` the signal waits until the write in progress has finished.
    """

    def __init__(self):
        self._defer, self._pending = False, None

    def handle(self, signum, frame):
        if self._defer:
            self._pending = signum
        else:
            raise _Signal(signum)

    @contextlib.contextmanager
    def deferred(self):
        self._defer = True
        try:
            yield
        finally:
            self._defer = False
        if self._pending is not None:
            raise _Signal(self._pending)


@contextlib.contextmanager
def _signals():
    catcher = _Catcher()
    if threading.current_thread() is not threading.main_thread():
        yield catcher
        return
    old = {s: signal.signal(s, catcher.handle) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield catcher
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


def _results(experiment, todo, jobs):
    """The finished seeds as they come.

    In this process, or from ``jobs`` forked workers that stop with it.
    """
    task = functools.partial(_seed_task, experiment)
    if jobs == 1 or len(todo) == 1:
        yield from map(task, todo)
        return
    ctx = multiprocessing.get_context("fork")
    pool = ctx.Pool(min(jobs, len(todo)), initializer=_worker_start, initargs=(os.getpid(),))
    try:
        yield from pool.imap_unordered(task, todo)
        pool.close()
    finally:
        pool.terminate()
        pool.join()


class _Writer:
    """Writes finished seeds into an experiment's folder: seed file, runs.csv, manifest."""

    def __init__(self, folder, manifest, lines, header, jobs, code):
        self.folder, self.manifest, self.lines, self.header = folder, manifest, lines, header
        self.jobs, self.code = jobs, code
        self.inode = folder.stat().st_ino

    def _check_folder(self) -> None:
        try:
            same = self.folder.stat().st_ino == self.inode
        except FileNotFoundError:
            same = False
        if not same:
            raise store.CacheError(f"{self.folder} was removed while this run wrote to it; "
                                   "stopped, and nothing more written: run the same `hrl run` "
                                   "again")

    def table_text(self) -> str:
        """runs.csv as it should read: the header and every kept seed's rows, by seed."""
        if not self.lines:
            return ""
        return self.header + "".join(line for s in sorted(self.lines) for line in self.lines[s])

    def write_table(self) -> None:
        self._check_folder()
        text = self.table_text()
        store.atomic_write(self.folder / store.RUNS, lambda p: p.write_text(text))

    def write_derived(self) -> None:
        """Writes the tables derived from the finished seeds' files (subgoals.csv)."""
        self._check_folder()
        seeds = [int(s) for s in self.manifest["seeds"]]
        for name, text in store.derived_tables(self.folder, seeds).items():
            path = self.folder / name
            if not path.exists() or path.read_text() != text:
                store.atomic_write(path, lambda p, text=text: p.write_text(text))

    def write_manifest(self) -> None:
        self._check_folder()
        m = self.manifest
        m["seeds"] = dict(sorted(m["seeds"].items(), key=lambda kv: int(kv[0])))
        m.update(updated=store.now(), wall_seconds=round(sum(
            s.get("wall_seconds", 0.0) for s in m["seeds"].values()), 3))
        store.write_json(self.folder / store.MANIFEST, m)

    def add(self, seed, rows, arrays, wall, load) -> None:
        self._check_folder()
        path = store.seed_path(self.folder, seed)
        store.write_npz(path, **arrays)
        header, lines = store.csv_lines(rows)
        self.header, self.lines[seed] = header, lines
        self.write_table()
        self.manifest["columns"] = list(rows.columns)
        self.manifest["seeds"][str(seed)] = {
            "runs": len(lines), "rows_sha256": store.rows_digest(lines),
            "npz_sha256": store.sha256_file(path), "wall_seconds": round(wall, 3),
            "finished": store.now(), "load_average": round(load, 2), "jobs": self.jobs,
            "code": self.code}
        self.manifest.update(packages=store.package_versions(), machine=store.machine(),
                             jobs=self.jobs)
        self.write_manifest()
        self.write_derived()


def rows_equal(a: pd.DataFrame, b: pd.DataFrame) -> bool:
    """Whether two tables of runs agree exactly in every column they share.

    Time measurements are left out; not-a-number equals itself.
    """
    cols = [c for c in a.columns if c in b.columns and c not in store.TIME_COLUMNS]
    a = a[cols].sort_values(["seed", "run"]).reset_index(drop=True)
    b = b[cols].sort_values(["seed", "run"]).reset_index(drop=True)
    if len(a) != len(b):
        return False
    for c in cols:
        x, y = a[c].to_numpy(), b[c].to_numpy()
        if x.dtype.kind in "fc" or y.dtype.kind in "fc":
            if not np.array_equal(x.astype(float), y.astype(float), equal_nan=True):
                return False
        elif not np.array_equal(x.astype("int64"), y.astype("int64")):
            return False
    return True
