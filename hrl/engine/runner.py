"""The runner: which seeds to run, progress and resume, and signals; results into ``data/``.

It runs any :class:`hrl.jobs.Job`: a unit (``job.run(seed)``) depends on nothing but the job and
the seed, so serial and parallel runs give the same numbers and a finished seed need never be
run again. :func:`run` runs many seeds, writes each one as it finishes
(:mod:`hrl.engine.writer`) and skips those already cached; :mod:`hrl.engine.executors` runs
the units, here, in local workers or on a cluster.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import importlib.util
import os
import re
import signal
import sys
import threading
from pathlib import Path

from tqdm.auto import tqdm

from hrl.engine import (
    admission,
    disk,
    executors,
    identity,
    machines,
    manifests,
    quarantines,
    seedfiles,
    writer,
)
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
        if hi < lo or hi > manifests.MAX_SEED:
            raise ValueError(f"bad seed range {text!r}: {allowed}, at most {manifests.MAX_SEED}")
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
        kept = manifests.seeds_named(self.kept) if self.kept else "no new seed"
        return (f"interrupted by {what}: {self.name} kept {kept} in {self.folder}; "
                f"{len(self.todo)} left, resume with the same `{self.command}` command")


def check_extra(job: Job) -> None:
    """A clear error if ``job`` needs an optional dependency group that is not installed."""
    missing = [m for m in EXTRAS.get(job.extra, ()) if importlib.util.find_spec(m) is None]
    if missing:
        raise ValueError(f"{job.name} needs the {job.extra} extra ({', '.join(missing)} not "
                         f"installed): pip install -c constraints.txt -e '.[{job.extra}]'")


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
    aside in ``NAME/quarantine/`` (:class:`hrl.engine.quarantines.Quarantine`), and a damaged
    manifest is rebuilt from the last commit's, keeping every seed that still checks out.

    Results of another configuration or other code are refused; ``fresh`` remakes ``seeds``
    (setting their cached results aside), and, where ``seeds`` covers every cached seed, the
    whole folder whatever made it. ``drop`` sets those seeds aside (seeds beyond the declared
    ones, say). Seeds beyond the declared ones need ``beyond_declared``. ``executor`` sends the
    seeds elsewhere (:func:`results`); this process stays the only writer. ``labels`` are
    fields for the manifest beyond the config (the ``sweep`` a derived experiment is a point
    of), written with the manifest's first seeds (a run that makes none changes no file).
    Archives (:data:`hrl.engine.quarantines.ARCHIVES`) are refused. A signal (Ctrl-C, SIGTERM) stops
    the workers and raises :class:`Interrupted`, keeping every finished seed. Returns the folder.
    """
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    if not seeds and not drop:
        raise ValueError("no seeds to run")
    check_extra(experiment)
    problem = disk.config_problem(experiment.config())
    if problem:
        raise ValueError(f"{experiment.name}: its configuration cannot be recorded in a "
                         f"manifest: {problem}")
    beyond = [s for s in seeds if not 0 <= s < experiment.seeds]
    if beyond and not beyond_declared:
        verb = "lies" if len(beyond) == 1 else "lie"
        raise ValueError(f"{manifests.seeds_named(beyond)} {verb} beyond {experiment.name}'s "
                         f"declared 0-{experiment.seeds - 1}; the chapters use only those "
                         "(--beyond-declared runs them all the same)")
    folder = disk.experiment_dir(experiment.name, check_out(out))
    if quarantines.archived(folder):
        raise ValueError(f"{folder} is an archive of earlier code's results, read-only to the "
                         "runner (its README says how it was made); write elsewhere with --out")
    unmovable = quarantines.unmovable_problem(folder)
    if unmovable:
        raise disk.CacheError(unmovable)
    folder.mkdir(parents=True, exist_ok=True)
    with disk.exclusive(folder):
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


def _run_locked(experiment, seeds, jobs, folder, progress, fresh, drop, executor,
                labels) -> Path:
    quarantine = quarantines.Quarantine(folder)
    for p, kind in quarantines.set_aside_strange(folder, quarantine).items():
        _say(f"{p} is {disk.said(kind)}: set aside in {quarantine.path}, unopened")
    for p in quarantines.remove_temporary(folder):
        _say(f"removed {p}, left by an interrupted write")
    manifest_path, runs_path = folder / disk.MANIFEST, folder / disk.RUNS
    config = experiment.config()
    modules = identity.loaded_modules(experiment)
    current = identity.of(modules)
    code = {"identity": current, **machines.git_version()}
    manifest = writer.read_manifest(folder, quarantine)
    listed = {manifests.seed_key(k) for k in (manifest or {}).get("seeds", {})} - {None}
    if fresh and manifest is not None and listed & set(range(experiment.seeds)) <= set(seeds):
        for p in [manifest_path, runs_path, *(folder / n for n in seedfiles.DERIVED),
                  *sorted((folder / disk.SEEDS).glob("*.npz"))]:
            if p.exists():
                quarantine.keep(p, "set aside by --fresh")
        _say(f"--fresh: the cached results of {experiment.name} are set aside in "
             f"{quarantine.path}")
        manifest, listed = None, set()
    if manifest is not None:  # the one admission policy (hrl.engine.admission), as verify's
        problem = (admission.foreign_problem(experiment, folder, manifest, folder.parent)
                   or admission.code_problem(experiment, folder, manifest, current,
                                             folder.parent, set(seeds) if fresh else ()))
        if problem:
            raise disk.CacheError(problem)
    if manifest is None:
        manifest = {"seeds": {}}
    if not manifest["seeds"]:  # labelled as first made: a sweep of cached points changes no file
        for field, value in labels.items():
            manifest.setdefault(field, value)
    manifest.update(experiment=experiment.name, description=experiment.description,
                    config=config)
    try:
        text = disk.read_text(runs_path) if runs_path.exists() else ""
    except disk.Unreadable:
        raise
    except (OSError, UnicodeDecodeError, disk.CacheError) as err:
        kept = quarantine.keep(runs_path, f"unreadable ({err})")
        _say(f"{runs_path} cannot be read ({err}): set aside as {kept}, its seeds run again")
        text = ""
    header, lines, junk = seedfiles.split_rows(text)
    if manifest["seeds"]:
        mismatch = seedfiles.columns_mismatch(folder, manifest, header)
        if mismatch:
            raise disk.CacheError(mismatch)
    for seed in sorted(set(drop) - {manifests.seed_key(k) for k in manifest["seeds"]}):
        _say(f"seed {seed} of {experiment.name} is not cached in {folder}: nothing to set aside")
    repaired = writer.repair(experiment, folder, manifest, lines, junk, quarantine,
                       set(drop) | (set(seeds) if fresh else set()))
    done = {int(s) for s in manifest["seeds"]}
    todo = sorted((set(seeds) | repaired) - done - set(drop))
    if "columns" in manifest:
        header = ",".join(manifest["columns"]) + "\n"
    state = writer.Writer(folder, manifest, lines, header, jobs, code, modules)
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
    with signals() as caught:
        try:
            if executor is None:  # once here, before the bar; forked workers inherit it
                if progress and not kernels_compiled():
                    _say("compiling the numerical kernels for this machine (the first run "
                         "only, about 30 s)")
                executors.prepare(experiment)
            bar = tqdm(total=len(todo), desc=experiment.name, unit="seed", disable=not progress)
            for unit in executors.results(experiment, [(s, None) for s in todo], jobs, executor):
                _same_code(experiment, current, unit.seed)
                with caught.deferred():
                    state.add(*unit)
                    kept.append(unit.seed)
                bar.update(1)
        except Signal as sig:
            if bar is not None:
                bar.close()
            quarantines.remove_temporary(folder)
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


class Signal(Exception):
    """SIGINT or SIGTERM, raised where the run was (:func:`signals`)."""

    def __init__(self, signum: int):
        self.signum = signum


class _Catcher:
    """Turns SIGINT and SIGTERM into :class:`Signal`.

    Inside ``deferred()`` the signal waits until the write in progress has finished.
    """

    def __init__(self):
        self._defer, self._pending = False, None

    def handle(self, signum, frame):
        if self._defer:
            self._pending = signum
        else:
            raise Signal(signum)

    @contextlib.contextmanager
    def deferred(self):
        self._defer = True
        try:
            yield
        finally:
            self._defer = False
        if self._pending is not None:
            raise Signal(self._pending)


@contextlib.contextmanager
def signals():
    """SIGINT and SIGTERM raise :class:`Signal` in the main thread while this lasts.

    Yields the catcher, whose ``deferred()`` holds a signal back until a write has finished.
    """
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

