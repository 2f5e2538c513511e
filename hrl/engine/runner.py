"""The runner: seeds, parallel workers, progress and resume, writing tidy results to ``data/``.

It runs any :class:`hrl.jobs.Job`: a unit (``job.run(seed)``) depends on nothing but the job and
the seed, so serial and parallel runs give the same numbers and a finished seed need never be
run again. :func:`run` runs many seeds, writes each one as it finishes and skips those already
cached; :func:`results` is the one place that executes units, for the runner and for
recertification alike.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import ctypes
import functools
import importlib.util
import json
import multiprocessing
import multiprocessing.connection
import os
import re
import signal
import socket
import sys
import threading
import time
from pathlib import Path
from typing import NamedTuple

import pandas as pd
from tqdm.auto import tqdm

from hrl.engine import identity, store
from hrl.jobs import Job

#: The modules each optional dependency group (``pip install -e '.[EXTRA]'``) provides.
EXTRAS = {"3d": ("mujoco", "dm_control")}

#: At most this many seeds in one ``hrl run``.
MAX_SEEDS = 10_000


def parse_seeds(text: str) -> list[int]:
    """Seeds from text like ``0-29``, ``3`` or ``0,2,5-7``; says what is allowed otherwise."""
    allowed = "use non-negative integers like '0-29', '3' or '0,2,5-7' (low before high)"
    if not text.strip():
        raise ValueError(f"no seeds given ({text!r}): {allowed}")
    ranges = []
    for part in text.split(","):
        match = re.fullmatch(r"\s*([0-9]{1,10})(?:\s*-\s*([0-9]{1,10}))?\s*", part)
        lo, hi = (int(match[1]), int(match[2] or match[1])) if match else (0, -1)
        if hi < lo or hi > store.MAX_SEED:
            raise ValueError(f"bad seed range {text!r}: {allowed}, at most {store.MAX_SEED}")
        ranges.append((lo, hi))
    if sum(hi - lo + 1 for lo, hi in ranges) > MAX_SEEDS:
        raise ValueError(f"too many seeds in {text!r}: at most {MAX_SEEDS} in one run")
    return sorted({s for lo, hi in ranges for s in range(lo, hi + 1)})


class Interrupted(Exception):
    """``hrl run`` or ``hrl recertify`` was stopped by a signal; what it finished is kept."""

    def __init__(self, signum: int, folder: Path, name: str, kept: list[int], todo: list[int],
                 command: str = "hrl run"):
        self.signum, self.folder, self.name, self.kept, self.todo = signum, folder, name, kept, todo
        self.command = command
        super().__init__(self.message())

    @property
    def exit_code(self) -> int:
        """128 + the signal's number: 130 for Ctrl-C, 143 for SIGTERM."""
        return 128 + self.signum

    def message(self) -> str:
        """One line: what stopped the run, what was kept, how to resume."""
        what = signal.Signals(self.signum).name
        if self.command != "hrl run":
            return (f"interrupted by {what}: nothing done to {self.folder}; run the same "
                    f"`{self.command}` command again")
        kept = store.seeds_named(self.kept) if self.kept else "no new seed"
        return (f"interrupted by {what}: {self.name} kept {kept} in {self.folder}; "
                f"{len(self.todo)} left, resume with the same `{self.command}` command")


def check_extra(job: Job) -> None:
    """A clear error if ``job`` needs an optional dependency group that is not installed."""
    missing = [m for m in EXTRAS.get(job.extra, ()) if importlib.util.find_spec(m) is None]
    if missing:
        raise ValueError(f"{job.name} needs the {job.extra} extra ({', '.join(missing)} not "
                         f"installed): pip install -c constraints.txt -e '.[{job.extra}]'")


class Unit(NamedTuple):
    """A finished unit: a seed's rows and arrays, with what it cost and where it ran."""

    seed: int
    rows: pd.DataFrame
    arrays: dict
    wall_seconds: float
    load_average: float
    cpu_seconds: float
    cpu: str
    """The processor it ran on (the model name)."""
    isa: str | None = None
    """Its instruction-set level (:func:`hrl.engine.store.isa_level`): results replay bit for bit
    only within a class of levels (:func:`hrl.engine.store.replay_class`)."""
    packages: dict | None = None
    """The package versions it ran with (:func:`hrl.engine.store.package_versions`)."""


def _unit(job: Job, task: tuple[int, int | None]) -> Unit:
    """Runs a unit; where it ran (processor, level, packages) is this process's machine's."""
    seed, runs = task
    start, load, cpu_start = time.perf_counter(), os.getloadavg()[0], time.process_time()
    rows, arrays = job.run(seed, runs)
    wall, cpu_seconds = time.perf_counter() - start, time.process_time() - cpu_start
    here = store.machine()
    return Unit(seed, rows, arrays, wall, (load + os.getloadavg()[0]) / 2, cpu_seconds,
                here["cpu"], here.get("isa"), store.package_versions())


class ForeignWorker(RuntimeError):
    """A worker of a cluster runs other code or other package versions than this process."""


#: What this process, as a cluster's worker, runs each job with (by the job's name): its code
#: identity and package versions, read when it first ran the job, as the code it then loaded.
_PREPARED: dict[str, dict] = {}


def _remote_unit(job: Job, task: tuple[int, int | None]) -> tuple[Unit, dict]:
    """A unit on a cluster's worker, with the code identity and versions it ran under.

    The first unit of a job in a worker process prepares the job there (its kernels compiled or
    loaded), so that no unit's time includes it, as in the local pool. The identity reported is
    of the code the worker has loaded (:func:`hrl.engine.identity.loaded_identity`), checked
    before every unit: a worker whose modules' files changed after it started refuses with
    :class:`~hrl.engine.identity.CodeChanged`, naming itself.
    """
    worker = f"{socket.gethostname()}:{os.getpid()}"
    try:
        loaded = identity.loaded_identity(job)
    except identity.CodeChanged as err:
        raise identity.CodeChanged(f"worker {worker}: {err}; nothing of it written") from None
    if job.name not in _PREPARED:
        job.prepare()
        _PREPARED[job.name] = {"identity": loaded, "packages": store.package_versions(),
                               "host": socket.gethostname(), "pid": os.getpid()}
    if loaded != _PREPARED[job.name]["identity"]:
        raise identity.CodeChanged(f"worker {worker}: the code of {job.name} on disk is not "
                                   "the code it prepared the job with: restart it; nothing of "
                                   "it written")
    return _unit(job, task), _PREPARED[job.name]


def _check_worker(job: Job, said: dict, current: str, versions: dict, worker: str) -> None:
    """A :class:`ForeignWorker` error unless the worker ran this code with these versions."""
    if said["identity"] != current:
        raise ForeignWorker(
            f"worker {worker} ran {job.name} with other code (identity "
            f"{said['identity'][:12]}, here {current[:12]}): install this checkout there "
            "(the same commit, `pip install -c constraints.txt -e .`); nothing of it written")
    differ = {k: (v, said["packages"].get(k)) for k, v in versions.items()
              if said["packages"].get(k) != v}
    if differ:
        what = ", ".join(f"{k} {theirs} (here {ours})" for k, (ours, theirs) in differ.items())
        raise ForeignWorker(f"worker {worker} ran {job.name} with other package versions: "
                            f"{what}; install constraints.txt's pins there; nothing of it "
                            "written")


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
    if out.is_symlink() and not out.exists():
        raise ValueError(f"--out {out} is a symbolic link to {os.readlink(out)}, which does not "
                         "exist: make that folder, or give another")
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} is a file, not a folder")
    if not create:
        if not out.exists():
            raise ValueError(f"--out {out} does not exist: there are no results to read there")
        return out
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"--out {out} cannot be created ({err.strerror})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise ValueError(f"--out {out} is not writable")
    return out


def run(experiment: Job, seeds: list[int], jobs: int = 1, out: Path | None = None,
        progress: bool = True, fresh: bool = False, beyond_declared: bool = False,
        drop: list[int] = (), executor: concurrent.futures.Executor | None = None,
        labels: dict | None = None) -> Path:
    """Runs ``seeds`` of ``experiment`` into ``out/NAME`` (``data/NAME`` by default).

    Seeds already cached whole are skipped; a seed that is incomplete or damaged (rows missing,
    duplicated or altered, a seed file missing or altered, its record malformed) is run again,
    and said so. Each finished seed is written at once, atomically, so an interrupted run
    resumes where it stopped. Nothing is ever deleted: what a repair cannot vouch for is set
    aside in ``NAME/quarantine/`` (:class:`hrl.engine.store.Quarantine`), and a damaged manifest
    is rebuilt from the last commit's, keeping every seed that still checks out.

    Results of another configuration or other code are refused; ``fresh`` remakes ``seeds``
    (setting their cached results aside), and, where ``seeds`` covers every cached seed, the
    whole folder whatever made it. ``drop`` sets those seeds aside (seeds beyond the declared
    ones, say). Seeds beyond the declared ones need ``beyond_declared``. ``executor`` sends the
    seeds elsewhere (:func:`results`); this process stays the only writer. ``labels`` are
    fields for the manifest beyond the config (the ``sweep`` a derived experiment is a point
    of), written with the manifest's first seeds (a run that makes none changes no file).
    Archives (:data:`hrl.engine.store.ARCHIVES`) are refused. A signal (Ctrl-C, SIGTERM) stops
    the workers and raises :class:`Interrupted`, keeping every finished seed. Returns the folder.
    """
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    if not seeds and not drop:
        raise ValueError("no seeds to run")
    check_extra(experiment)
    problem = store.config_problem(experiment.config())
    if problem:
        raise ValueError(f"{experiment.name}: its configuration cannot be recorded in a "
                         f"manifest: {problem}")
    beyond = [s for s in seeds if not 0 <= s < experiment.seeds]
    if beyond and not beyond_declared:
        verb = "lies" if len(beyond) == 1 else "lie"
        raise ValueError(f"{store.seeds_named(beyond)} {verb} beyond {experiment.name}'s "
                         f"declared 0-{experiment.seeds - 1}; the chapters use only those "
                         "(--beyond-declared runs them all the same)")
    folder = store.experiment_dir(experiment.name, check_out(out))
    if store._archived(folder):
        raise ValueError(f"{folder} is an archive of earlier code's results, read-only to the "
                         "runner (its README says how it was made); write elsewhere with --out")
    unmovable = store.unmovable_problem(folder)
    if unmovable:
        raise store.CacheError(unmovable)
    folder.mkdir(parents=True, exist_ok=True)
    with store.exclusive(folder):
        return _run_locked(experiment, seeds, jobs, folder, progress, fresh, list(drop),
                           executor, labels or {})


def kernels_compiled(modules=None) -> bool:
    """Whether numba has compiled the library's kernels on this machine before.

    Read from numba's cache index of each compiled function of ``modules`` (the library's core
    by default): true when any has one. The first run on a machine compiles them together
    (tens of seconds); a kernel that no run has needed yet (LWR's, in WA runs) compiles in a
    moment when one does, and does not make every later run say that it compiles.
    """
    if modules is None:
        import hrl.core.discovery
        import hrl.core.kernels  # noqa: F401  (imported to be read)
        modules = (sys.modules["hrl.core.kernels"], sys.modules["hrl.core.discovery"])
    indexes = [getattr(getattr(getattr(value, "_cache", None), "_cache_file", None),
                       "_index_path", None)
               for module in modules for value in vars(module).values()]
    return any(index and os.path.exists(index) for index in indexes)


def _say(text: str) -> None:
    print(f"hrl: {text}", file=sys.stderr)


def _read_manifest(folder: Path, quarantine: store.Quarantine) -> dict | None:
    """The folder's manifest, rebuilt from the last commit's if damaged; None if there is none."""
    path = folder / store.MANIFEST
    if not path.exists():
        return None
    try:
        return store.read_manifest(path)
    except store.Unreadable:  # its permissions, not damage: nothing is set aside
        raise
    except store.CacheError as err:
        committed = store.committed_manifest(path)
        kept = quarantine.keep(path, f"damaged: {err}", move=committed is None)
        if committed is not None:
            _say(f"{err}: rebuilt from the last commit's manifest, keeping the seeds whose rows "
                 f"and files still check out; the damaged file is set aside as {kept}")
            return committed
        _say(f"{err}: no committed manifest to rebuild it from, so nothing in {folder} can be "
             f"vouched for; the damaged file is set aside as {kept}, and the seeds run again")
        return None


def _run_locked(experiment, seeds, jobs, folder, progress, fresh, drop, executor,
                labels) -> Path:
    quarantine = store.Quarantine(folder)
    for p, kind in store.set_aside_strange(folder, quarantine).items():
        _say(f"{p} is {store.said(kind)}: set aside in {quarantine.path}, unopened")
    for p in store.remove_temporary(folder):
        _say(f"removed {p}, left by an interrupted write")
    manifest_path, runs_path = folder / store.MANIFEST, folder / store.RUNS
    config = experiment.config()
    modules = identity.loaded_modules(experiment)
    current = identity.of(modules)
    code = {"identity": current, **store.git_version()}
    manifest = _read_manifest(folder, quarantine)
    listed = {store.seed_key(k) for k in (manifest or {}).get("seeds", {})} - {None}
    if fresh and manifest is not None and listed & set(range(experiment.seeds)) <= set(seeds):
        for p in [manifest_path, runs_path, *(folder / n for n in store.DERIVED),
                  *sorted((folder / store.SEEDS).glob("*.npz"))]:
            if p.exists():
                quarantine.keep(p, "set aside by --fresh")
        _say(f"--fresh: the cached results of {experiment.name} are set aside in "
             f"{quarantine.path}")
        manifest, listed = None, set()
    if manifest is not None:
        others = store.seeds_named(listed - set(seeds)) if listed - set(seeds) else ""
        if manifest.get("experiment", experiment.name) != experiment.name:
            raise store.CacheError(f"{manifest_path}: field 'experiment' is "
                                   f"{manifest['experiment']!r}, not {experiment.name!r}; "
                                   "choose another --out")
        added = store.config_additions(manifest["config"], config)
        if added:  # even with --fresh --seeds: the seeds it keeps were made without them
            raise store.CacheError(store.additions_problem(experiment, folder, added,
                                                           folder.parent))
        if added is None:
            raise store.CacheError(
                f"{folder} holds results of another configuration of {experiment.name}"
                + (f" ({others} among them, which --fresh --seeds keeps)" if fresh else "")
                + "; remake them all with --fresh (without --seeds), or choose another --out")
    if manifest is None:
        manifest = {"seeds": {}}
    if not manifest["seeds"]:  # labelled as first made: a sweep of cached points changes no file
        for field, value in labels.items():
            manifest.setdefault(field, value)
    manifest.update(experiment=experiment.name, description=experiment.description,
                    config=config)
    stale = store.stale_seeds(manifest, current)
    if fresh:
        stale = {s: h for s, h in stale.items() if s not in seeds}
    if stale:
        raise store.CacheError(store.stale_problem(experiment, folder, stale, current,
                                                   folder.parent)
                               + (" (without --seeds, to remake them all)" if fresh else ""))
    try:
        text = store.read_text(runs_path) if runs_path.exists() else ""
    except store.Unreadable:
        raise
    except (OSError, UnicodeDecodeError, store.CacheError) as err:
        kept = quarantine.keep(runs_path, f"unreadable ({err})")
        _say(f"{runs_path} cannot be read ({err}): set aside as {kept}, its seeds run again")
        text = ""
    header, lines, junk = store.split_rows(text)
    if manifest["seeds"]:
        mismatch = store.columns_mismatch(folder, manifest, header)
        if mismatch:
            raise store.CacheError(mismatch)
    for seed in sorted(set(drop) - {store.seed_key(k) for k in manifest["seeds"]}):
        _say(f"seed {seed} of {experiment.name} is not cached in {folder}: nothing to set aside")
    repaired = _repair(experiment, folder, manifest, lines, junk, quarantine,
                       set(drop) | (set(seeds) if fresh else set()))
    done = {int(s) for s in manifest["seeds"]}
    todo = sorted((set(seeds) | repaired) - done - set(drop))
    if "columns" in manifest:
        header = ",".join(manifest["columns"]) + "\n"
    state = _Writer(folder, manifest, lines, header, jobs, code, modules)
    if state.table_text() != text:  # drop what is not vouched for, before anything else
        if text.strip():
            quarantine.keep(runs_path, "as it was before the rows above were taken out of it",
                            move=False)
        state.write_table()
    state.write_manifest()
    state.write_derived()
    if quarantine.path is not None:
        _say(f"what could not be vouched for is set aside in {quarantine.path} (WHY.txt "
             "says why); nothing was deleted")
    if not todo:
        return folder
    bar = None
    kept: list[int] = []
    with _signals() as caught:
        try:
            if executor is None:  # once here, before the bar; forked workers inherit it
                if progress and not kernels_compiled():
                    _say("compiling the numerical kernels for this machine (the first run "
                         "only, about 30 s)")
                experiment.prepare()
            bar = tqdm(total=len(todo), desc=experiment.name, unit="seed", disable=not progress)
            for unit in results(experiment, [(s, None) for s in todo], jobs, executor):
                _same_code(experiment, current, unit.seed)
                with caught.deferred():
                    state.add(*unit)
                    kept.append(unit.seed)
                bar.update(1)
        except _Signal as sig:
            if bar is not None:
                bar.close()
            store.remove_temporary(folder)
            raise Interrupted(sig.signum, folder, experiment.name, kept,
                              sorted(set(todo) - set(kept))) from None
    bar.close()
    return folder


def _same_code(experiment, current: str, seed: int) -> None:
    """Refuses a finished seed when the code on disk is no longer the code the run started with.

    The run's processes execute what they loaded at its start, so such a seed is the old code's
    while the files say otherwise: it is not written, the seeds before it are kept.
    """
    now = identity.identity(experiment)
    if now != current:
        raise identity.CodeChanged(
            f"the code of {experiment.name} changed on disk while this run went on (identity "
            f"{current[:12]} at its start, {now[:12]} now): seed {seed}, finished after, is not "
            "written, the seeds finished before are kept; run it again to make the rest with "
            "the code as it is now")


def _repair(experiment, folder, manifest, lines, junk, quarantine, remake) -> set[int]:
    """Takes out of ``manifest`` and ``lines`` what cannot be vouched for; returns seeds to rerun.

    Those are the declared seeds among them (one beyond the declared is set aside alone).

    Malformed records, seeds whose rows or file do not check out, and the seeds in ``remake``
    lose their records, their rows and (set aside) their seed files; rows and seed files that no
    record vouches for are set aside too.
    """
    runs_path = folder / store.RUNS
    if junk:
        _say(f"{runs_path}: {junk} lines are not whole rows; they are set aside")
    damaged = set()
    for key in sorted(manifest["seeds"], key=lambda k: (store.seed_key(k) is None,
                                                         store.seed_key(k) or 0, k)):
        record = manifest["seeds"][key]
        seed = store.seed_key(key)
        if seed in remake:
            problem = None
        else:
            problem = store.seed_problem(folder, seed, record, lines.get(seed),
                                         experiment.runs) if seed is not None else \
                store.record_problem(key, record)
            if problem is None:
                continue
        if not quarantine.path or not (quarantine.path / store.MANIFEST).exists():
            quarantine.keep(folder / store.MANIFEST, "the manifest as it was before the "
                            "records below were taken out of it", move=False)
        del manifest["seeds"][key]
        if seed is None:
            _say(f"{folder / store.MANIFEST}: field 'seeds': {problem}; its record is set aside")
            continue
        lines.pop(seed, None)
        path = store.seed_path(folder, seed)
        why = "remade on request" if problem is None else f"damaged ({problem})"
        if path.exists():
            quarantine.keep(path, f"seed {seed}: {why}")
        if problem is not None and 0 <= seed < experiment.seeds:
            damaged.add(seed)
            _say(f"seed {seed} of {experiment.name} is damaged ({problem}): running it again")
        elif problem is not None:
            _say(f"seed {seed} of {experiment.name} is damaged ({problem}): set aside, and not "
                 f"run again, as it lies beyond the declared 0-{experiment.seeds - 1} (`--seeds "
                 f"{seed} --beyond-declared` runs it)")
    vouched = {int(k) for k in manifest["seeds"]}
    for seed in sorted(set(lines) - vouched):
        _say(f"{runs_path}: the rows of seed {seed}, which the manifest does not vouch for, are "
             "set aside")
        del lines[seed]
    for path in store.stray_seed_files(folder, {store.seed_path(folder, s) for s in vouched}):
        quarantine.keep(path, "no record of the manifest vouches for it")
    return damaged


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


class WorkerLost(RuntimeError):
    """A worker process died twice while running the same seed (killed, out of memory)."""


class SchedulerLost(RuntimeError):
    """The cluster's scheduler stopped answering during a run: the finished seeds are kept."""


def _worker_loop(conn, job: Job, parent: int) -> None:
    """A worker: runs the units its parent sends, and sends back each result or error."""
    _worker_start(parent)
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        try:
            conn.send(("done", _unit(job, task)))
        except Exception as err:  # the parent raises it
            conn.send(("failed", err))


def results(job: Job, todo: list[tuple[int, int | None]], jobs: int = 1,
            executor: concurrent.futures.Executor | None = None):
    """Units of ``job`` as they finish (:class:`Unit`): ``todo`` holds (seed, runs) pairs.

    ``runs`` None runs a seed whole. The units are computed in this process, in ``jobs`` forked
    workers that stop with it, or, given an ``executor`` (the ``concurrent.futures`` interface:
    a dask.distributed client's, :func:`cluster_executor`), wherever it sends them. A worker
    that dies while it runs a seed (killed by a signal, as the out-of-memory killer does) is
    replaced and its seed run again once; a second death raises :class:`WorkerLost` naming the
    seed. A unit from an executor's worker that ran other code or other package versions raises
    :class:`ForeignWorker` naming the worker.
    """
    if executor is not None:
        yield from _executor_results(job, todo, executor)
        return
    if jobs == 1 or len(todo) == 1:
        yield from map(functools.partial(_unit, job), todo)
        return
    ctx = multiprocessing.get_context("fork")

    def start():
        mine, theirs = ctx.Pipe()
        process = ctx.Process(target=_worker_loop, args=(theirs, job, os.getpid()), daemon=True)
        process.start()
        theirs.close()
        return process, mine

    pending, busy, died = list(todo), {}, {}
    workers = []
    try:
        workers = [start() for _ in range(min(jobs, len(todo)))]
        while pending or busy:
            for i, (_, conn) in enumerate(workers):
                if i not in busy and pending:
                    busy[i] = pending.pop(0)
                    conn.send(busy[i])
            ready = multiprocessing.connection.wait(
                [conn for _, conn in workers] + [process.sentinel for process, _ in workers])
            for i, (process, conn) in enumerate(workers):
                if conn in ready or process.sentinel in ready:
                    try:
                        status, result = conn.recv() if conn.poll() else (None, None)
                    except (EOFError, OSError):
                        status, result = None, None
                    if status == "failed":
                        raise result
                    if status == "done":
                        del busy[i]
                        yield result
                        continue
                    if process.is_alive():
                        continue
                    task = busy.pop(i, None)  # the worker died: rerun its seed, in another
                    if task is not None:
                        died[task[0]] = died.get(task[0], 0) + 1
                        if died[task[0]] > 1:
                            raise WorkerLost(
                                f"the worker running seed {task[0]} of {job.name} died twice "
                                f"(exit status {process.exitcode}: killed by a signal, out of "
                                "memory?); the seeds finished before are kept")
                        print(f"hrl: the worker running seed {task[0]} of {job.name} died (exit "
                              f"status {process.exitcode}); running it again", file=sys.stderr)
                        pending.insert(0, task)
                    conn.close()
                    workers[i] = start()
    finally:
        for process, _ in workers:
            if process.is_alive():
                process.terminate()
        for process, conn in workers:
            process.join(timeout=5)
            if process.is_alive():  # not yet able to take a signal as Python: kill it
                process.kill()
                process.join()
            conn.close()


def _died(err: BaseException) -> bool:
    """Whether a future's error says that the worker running it died (not that the unit failed)."""
    return type(err).__name__ in ("KilledWorker", "BrokenProcessPool", "BrokenExecutor")


def _executor_results(job: Job, todo: list[tuple[int, int | None]],
                      executor: concurrent.futures.Executor):
    current, versions = identity.identity(job), store.package_versions()
    pending = {executor.submit(_remote_unit, job, task): task for task in todo}
    died: dict[int, int] = {}
    try:
        while pending:
            done, _ = concurrent.futures.wait(pending, timeout=1.0,
                                              return_when=concurrent.futures.FIRST_COMPLETED)
            for future in done:
                task = pending.pop(future)
                try:
                    unit, said = future.result()
                except concurrent.futures.CancelledError:
                    raise SchedulerLost(
                        f"the cluster stopped answering (its scheduler ended?) while seed "
                        f"{task[0]} of {job.name} was out; the seeds finished before are kept: "
                        "start the scheduler again and run the same command") from None
                except Exception as err:
                    if not _died(err):
                        raise
                    died[task[0]] = died.get(task[0], 0) + 1
                    if died[task[0]] > 1:
                        raise WorkerLost(
                            f"the worker running seed {task[0]} of {job.name} died twice "
                            f"({type(err).__name__}: killed, out of memory?); the seeds "
                            "finished before are kept") from None
                    print(f"hrl: the worker running seed {task[0]} of {job.name} died "
                          f"({type(err).__name__}); running it again", file=sys.stderr)
                    pending[executor.submit(_remote_unit, job, task)] = task
                    continue
                _check_worker(job, said, current, versions, f"{said['host']}:{said['pid']}")
                yield unit
    finally:
        for future in pending:
            future.cancel()


def cluster_executor(address: str):
    """A ``concurrent.futures`` executor that sends units to the dask scheduler at ``address``.

    Needs the ``cluster`` extra. The caller closes the returned client (``executor.client``).
    """
    try:
        from distributed import Client
    except ImportError:
        raise ValueError("--scheduler needs the cluster extra (distributed not installed): "
                         "pip install -c constraints.txt -e '.[cluster]'") from None
    import dask

    if address.startswith("tls://") and not all(
            dask.config.get(f"distributed.comm.tls.{key}", None)
            for key in ("ca-file", "client.cert", "client.key")):
        raise ValueError(f"--scheduler {address} needs this client's certificate: set "
                         "DASK_DISTRIBUTED__COMM__TLS__CA_FILE, "
                         "DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT and "
                         "DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY (README, \"On a cluster\")")
    try:
        client = Client(address, timeout="30s")
    except (OSError, TimeoutError) as err:
        raise ValueError(f"no dask scheduler answers at --scheduler {address} ({err}); start "
                         "one (`dask scheduler`) or check the address") from None
    executor = client.get_executor(pure=False)
    executor.client = client
    return executor


class _Writer:
    """Writes finished seeds into an experiment's folder: seed file, runs.csv, manifest."""

    def __init__(self, folder, manifest, lines, header, jobs, code, modules):
        self.folder, self.manifest, self.lines, self.header = folder, manifest, lines, header
        self.jobs, self.code, self.modules = jobs, code, modules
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
        return store.table_text(self.header, self.lines)

    def write_table(self) -> None:
        self._check_folder()
        text = self.table_text()
        store.atomic_write(self.folder / store.RUNS, lambda p: p.write_text(text))

    def write_derived(self) -> None:
        """Writes the tables derived from the finished seeds' files (subgoals.csv)."""
        self._check_folder()
        seeds = [int(s) for s in self.manifest["seeds"]]
        for name, text in store.derived_to_write(self.folder, seeds).items():
            store.atomic_write(self.folder / name, lambda p, text=text: p.write_text(text))

    def write_manifest(self) -> None:
        """Writes the manifest, unless it would say what the file says (``updated`` aside)."""
        self._check_folder()
        m = self.manifest
        m["seeds"] = dict(sorted(m["seeds"].items(), key=lambda kv: int(kv[0])))
        m["wall_seconds"] = round(sum(s.get("wall_seconds", 0.0) for s in m["seeds"].values()), 3)
        path = self.folder / store.MANIFEST
        try:
            old = json.loads(store.read_text(path))
        except (OSError, ValueError):
            old = None
        if isinstance(old, dict) and ({k: v for k, v in old.items() if k != "updated"}
                                      == {k: v for k, v in m.items() if k != "updated"}):
            m["updated"] = old.get("updated")
            return
        m["updated"] = store.now()
        store.write_json(path, m)

    def add(self, seed, rows, arrays, wall, load, cpu_seconds, cpu, isa=None,
            packages=None) -> None:
        """Writes a finished unit: its seed file, its rows, and its record in the manifest.

        The record names where it ran: ``cpu``, ``isa`` (its level) and ``packages`` (the
        versions), each as the process that ran it said (a cluster's worker, its own).
        """
        self._check_folder()
        columns = self.manifest.get("columns")
        if columns is not None and self.manifest["seeds"] and list(rows.columns) != columns:
            raise store.CacheError(f"seed {seed} gives the columns {list(rows.columns)}, not the "
                                   f"{columns} of the seeds cached in {self.folder}; nothing of "
                                   "it written")
        path = store.seed_path(self.folder, seed)
        store.write_npz(path, **arrays)
        header, lines = store.csv_lines(rows)
        self.header, self.lines[seed] = header, lines
        self.write_table()
        self.manifest["columns"] = list(rows.columns)
        here = store.machine()  # this process's: the manifest's machine (workers have theirs)
        versions = store.package_versions()
        made_on = self.manifest.get("machine", {}).get("cpu")
        made_with = self.manifest.get("packages")
        for record in self.manifest["seeds"].values():  # before the manifest's machine changes
            record.setdefault("cpu", made_on)
            if store.versions_like(made_with):
                record.setdefault("packages", dict(made_with))
            # no "isa": a record made before they held it says nothing of its level
        record = {"runs": len(lines), "rows_sha256": store.rows_digest(lines),
                  "npz_sha256": store.sha256_file(path),
                  "npz_bytes": path.stat().st_size, "wall_seconds": round(wall, 3),
                  "finished": store.now(), "load_average": round(load, 2), "jobs": self.jobs,
                  "code": self.code, "cpu": cpu, "packages": packages or versions}
        if isa:
            record["isa"] = isa
        self.manifest["seeds"][str(seed)] = record
        self.manifest.setdefault("identities", {})[self.code["identity"]] = self.modules
        self.manifest.update(packages=versions, machine=here, jobs=self.jobs)
        self.write_manifest()
        self.write_derived()
