"""Recertification: showing by an exact rerun that cached seeds still hold for changed code.

A seed's result stays valid while the code that can change it behaves the same. When a job's
code identity (:mod:`hrl.engine.identity`) has changed since its seeds were made,
:func:`recertify` reruns them under the current code and compares rows (all but the time
columns) and arrays exactly with the cache: every such seed whole where that costs at most
:data:`WHOLE_SECONDS` by the seeds' recorded wall times (every 2D experiment) or where asked
(``whole``); otherwise a sample, the first ``runs`` runs of every seed and the whole of the
cheapest one, which the certification records as such. With ``whole``, seeds certified before
by a sample are rerun whole too. If everything agrees, it appends to the manifest a
certification: from which identity to which, how many runs of which seeds, which seeds in full,
when, on which machine (its processor and instruction-set level) and with which package
versions; the loaders, ``hrl verify`` and ``hrl run`` then accept those seeds. On any difference
it refuses, naming the first differing seed, run and column, and changes nothing. A
measurement's units are not made of runs: each is rerun whole.

Where the cache cannot be reproduced on this machine at all, by the very code that made it (a
computation whose last bits depend on the CPU, amplified by the humanoid's physics), the rerun
can be compared with the earlier code's own rerun on this machine instead (``baseline``: a git
commit of that code, whose identity must be the seeds'): that shows the change of code kept the
behaviour, and the certification says so and that the cache came from another machine.

The manifest is written once, at the end, atomically: an interrupted recertification leaves it
as it was.
"""

from __future__ import annotations

import concurrent.futures
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from hrl.engine import (
    admission,
    disk,
    executors,
    identity,
    machines,
    manifests,
    quarantines,
    runner,
    seedfiles,
)
from hrl.jobs import Job

#: Runs of every stale seed rerun by default: 15. The first sub-goal of three in four discovery
#: experiments with the filter falls within them (upper quartile of the first sub-goal's run:
#: run 13.75 in 2D and in 3D), so the rerun covers discovery handing an option to the agent.
RUNS = 15
#: Stale seeds whose recorded wall times sum to at most this (in seconds) are all rerun whole:
#: every 2D experiment's 30 seeds (at most about 4 minutes), not the humanoid's (an hour and up).
WHOLE_SECONDS = 600.0


#: The git checkout whose commits ``baseline`` names.
REPOSITORY = Path(__file__).resolve().parents[2]


class NotCertified(disk.CacheError):
    """A rerun under the current code differs from the cache: nothing was certified."""


def _prefix_arrays(arrays: dict, runs: int | None) -> dict:
    """The arrays a unit's first ``runs`` runs determine: derived tables cut to those runs."""
    if runs is None:
        return arrays
    out = dict(arrays)
    for key in seedfiles.DERIVED.values():
        if key in out:
            out[key] = out[key][out[key][:, 0] < runs]
    return out


def array_difference(cached: dict, rerun: dict, runs: int | None) -> str | None:
    """The first array of a unit that differs between cache and rerun, or None.

    Whole units compare every array and its name; a rerun of the first ``runs`` runs compares
    the arrays both hold (the maps after its last run exist only in it), the derived tables
    cut to those runs.
    """
    cached, rerun = _prefix_arrays(cached, runs), _prefix_arrays(rerun, runs)
    if runs is None and set(cached) != set(rerun):
        return f"the arrays differ: cached {sorted(cached)}, rerun {sorted(rerun)}"
    for key in sorted(set(cached) & set(rerun)):
        a, b = np.asarray(cached[key]), np.asarray(rerun[key])
        if a.shape != b.shape or a.dtype != b.dtype or not np.array_equal(
                a, b, equal_nan=a.dtype.kind in "fc"):
            return f"array {key}: cached {a.dtype}{a.shape}, rerun {b.dtype}{b.shape}, unequal"
    return None


def _cached_rows(folder: Path) -> dict[int, pd.DataFrame]:
    """Each seed's rows in runs.csv, every field as the text it holds."""
    frame = pd.read_csv(folder / disk.RUNS, dtype=str, na_filter=False)
    return {int(s): rows for s, rows in frame.groupby(frame["seed"].astype(int))}


def plan(manifest: dict, stale: dict[int, str], runs: int | None
         ) -> tuple[list[tuple[int, int | None]], list[int]]:
    """The units to rerun, as (seed, runs), and the seeds among them rerun whole.

    Every stale seed's first ``runs`` runs, and the cheapest seed of each earlier identity
    whole (every seed whole where ``runs`` is None).
    """
    if runs is None:
        return [(s, None) for s in sorted(stale)], sorted(stale)
    whole = []
    for made in sorted(set(stale.values())):
        group = [s for s, h in stale.items() if h == made]
        whole.append(min(group, key=lambda s: (manifest["seeds"][str(s)].get("wall_seconds",
                                                                               np.inf), s)))
    return [(s, None if s in whole else runs) for s in sorted(stale)], whole


#: Run inside a checkout of earlier code (``baseline``): one unit's rows and arrays, and that
#: code's identity and the job's config. It reads either layout of the library: the one by role,
#: and the one before it (``hrl.experiments``, up to commit a9a3d16), whose identity was a hash
#: of the library's bytes.
BASELINE_UNIT = r"""
import json, sys
import numpy as np
name, seed, runs, rows_path, arrays_path = sys.argv[1:6]
try:
    from hrl.engine.identity import identity
    from hrl.registry import get
    layout = "roles"
except ImportError:
    from hrl.experiments import get, run_seed, store
    layout = "experiments"
job = get(name)
made_by = identity(job) if layout == "roles" else store.code_hash(job)
if seed != "identity":
    seed, runs = int(seed), None if runs == "whole" else int(runs)
    if layout == "roles":
        rows, arrays = job.run(seed, runs)
    else:
        rows, arrays = run_seed(job, seed) if runs is None else run_seed(job, seed, runs)
    rows.to_csv(rows_path, index=False)
    np.savez(arrays_path, **arrays)
print(json.dumps({"identity": made_by, "config": job.config()}))
"""


def rerun_whole(manifest: dict, stale: dict[int, str]) -> bool:
    """Whether rerunning every stale seed whole costs at most :data:`WHOLE_SECONDS`."""
    return sum(float(manifest["seeds"][str(s)].get("wall_seconds", np.inf))
               for s in stale) <= WHOLE_SECONDS


def recertify(job: Job, runs: int = RUNS, jobs: int = 1, out: Path | None = None,
              progress: bool = True, baseline: str | None = None,
              whole: bool = False) -> list[dict]:
    """Certifies ``job``'s cached seeds for the current code, or raises :class:`NotCertified`.

    Every stale seed is rerun whole where that is cheap (:func:`rerun_whole`) or ``whole`` asks
    it; otherwise its first ``runs`` runs, and the cheapest seed whole. ``baseline``: a git
    commit of the code that made the seeds; the current code's reruns are then compared with
    that code's reruns on this machine rather than with the cache.

    Returns the certifications appended to the manifest (one per earlier identity), none when
    every seed is already the current code's own or certified for it.
    """
    if runs < 1:
        raise ValueError(f"runs must be >= 1, got {runs}")
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    if baseline is not None:
        resolve_commit(baseline)  # refused at once, whether or not any seed needs it
    runner.check_extra(job)
    folder = disk.experiment_dir(job.name, runner.check_out(out, create=False))
    if quarantines.archived(folder):
        raise ValueError(f"{folder} is an archive of earlier code's results: it is not "
                         "recertified (its README says how it was made)")
    if not (folder / disk.MANIFEST).exists():
        raise disk.CacheError(f"{folder}: no cached results to recertify; make them with "
                               f"`{admission.command(job.name, out)}`")
    with disk.exclusive(folder):
        manifest = manifests.read_manifest(folder / disk.MANIFEST)
        modules = identity.loaded_modules(job)  # the code this process reruns them with
        current = identity.of(modules)
        stale = manifests.stale_seeds(manifest, current)
        added = manifests.config_additions(manifest.get("config"), job.config())
        if whole or added:  # every seed not the current code's own, however it was certified;
            # every seed if the configuration gained fields since they were made
            stale = {s: manifests.seed_identity(r)
                     for s, r in manifests.sound_records(manifest).items()
                     if added or manifests.seed_identity(r) != current}
        if not stale:
            return []
        other = admission.verify(job, out, code=False, complete=False)
        if other:
            raise disk.CacheError("the cache must be sound before it can be recertified:\n  "
                                   + "\n  ".join(other))
        unit_runs = (None if job.runs is None or runs >= job.runs or whole
                     or rerun_whole(manifest, stale) else runs)
        todo, whole = plan(manifest, stale, unit_runs)
        if baseline is not None and len(set(stale.values())) > 1:
            raise NotCertified(f"{job.name}: its seeds were made by several earlier codes; "
                               "one --baseline cannot have made them all")
        with runner.signals():
            try:
                method = {"against": "cache"}
                if baseline is None:
                    expected = _from_cache(folder, todo)
                else:
                    made = set(stale.values())
                    expected, commit, seconds = _from_baseline(
                        job, todo, jobs, baseline, made, progress,
                        lambda code: made <= manifests.certified(manifest, code))
                    method = {"against": "earlier code", "baseline_commit": commit,
                              "baseline_wall_seconds": round(seconds, 3)}
                wall, cpu = _rerun(job, todo, jobs, expected, out, current, progress,
                                   "the cache" if baseline is None else f"the code at {baseline}")
            except runner.Signal as sig:
                raise runner.Interrupted(sig.signum, folder, job.name, [],
                                         [s for s, _ in todo], command="hrl recertify") from None
        common = {"to": current, "runs": unit_runs, **method, "date": disk.now(),
                  "machine": machines.machine(), "packages": machines.package_versions(),
                  "code": machines.git_version(),
                  "wall_seconds": round(wall, 3), "cpu_seconds": round(cpu, 3)}
        records = [{"from": made, **common,
                    "seeds": sorted(s for s, h in stale.items() if h == made),
                    "seeds_in_full": sorted(s for s in whole if stale[s] == made)}
                   for made in sorted(set(stale.values()))]
        if added:
            for record in records:
                record["config_added"] = added
            manifest["config"] = job.config()
        manifest.setdefault("certifications", []).extend(records)
        manifest.setdefault("identities", {})[current] = modules
        disk.write_json(folder / disk.MANIFEST, manifest)
        return records


def _from_cache(folder: Path, todo) -> dict:
    """What each unit of ``todo`` must give: its cached rows (as text) and arrays."""
    full = _cached_rows(folder)
    return {seed: (full[seed] if k is None else full[seed][full[seed]["run"].astype(int) < k],
                   disk.read_arrays(disk.seed_path(folder, seed)))
            for seed, k in todo}


def resolve_commit(commit: str) -> str:
    """The full hash of git ``commit`` in this checkout, else a ValueError naming it."""
    sha = subprocess.run(["git", "rev-parse", "--verify", f"{commit}^{{commit}}"],
                         cwd=REPOSITORY, capture_output=True, text=True)
    if sha.returncode:
        raise ValueError(f"--baseline {commit}: not a commit of {REPOSITORY} "
                         f"({sha.stderr.strip()})")
    return sha.stdout.strip()


def _from_baseline(job: Job, todo, jobs: int, commit: str, made: set[str], progress: bool,
                   stands_for=lambda code: False) -> tuple[dict, str, float]:
    """Each unit of ``todo`` rerun by the code at git ``commit`` on this machine.

    That code's identity for the job must be one of ``made`` (the seeds'), or one the seeds are
    certified for (``stands_for(identity)``: an exact rerun showed that it behaves as the code
    that made them), and its config the registry's; both are checked before any rerun. Returns
    the units' rows and arrays, the commit in full, and the wall seconds its processes took
    (summed over them).
    """
    sha = resolve_commit(commit)
    with tempfile.TemporaryDirectory(prefix="hrl-baseline-") as tmp:
        tree = Path(tmp) / "tree"
        subprocess.run(["git", "worktree", "add", "--detach", "--quiet", str(tree), sha],
                       cwd=REPOSITORY, check=True, capture_output=True)
        env = dict(os.environ, PYTHONPATH=str(tree), HRL_DATA_DIR=str(disk.DATA_DIR))

        def one(seed, runs):
            rows_path, arrays_path = Path(tmp) / f"{seed}.csv", Path(tmp) / f"{seed}.npz"
            start = time.perf_counter()
            done = subprocess.run(
                [sys.executable, "-c", BASELINE_UNIT, job.name, str(seed),
                 "whole" if runs is None else str(runs), str(rows_path), str(arrays_path)],
                cwd=tmp, env=env, capture_output=True, text=True)
            if done.returncode:
                last = (done.stderr.strip().splitlines() or ["no message"])[-1]
                raise NotCertified(f"{job.name}: seed {seed} under the code at {commit} "
                                   f"failed: {last}")
            said = json.loads(done.stdout.strip().splitlines()[-1])
            if manifests.config_additions(said["config"], job.config()) is None:
                raise NotCertified(f"{job.name}: the code at {commit} configures it otherwise "
                                   "than the registry; nothing to compare")
            if said["identity"] not in made and not stands_for(said["identity"]):
                raise NotCertified(f"{job.name}: the code at {commit} has identity "
                                   f"{said['identity'][:12]}, but the seeds were made by "
                                   f"{', '.join(sorted(h[:12] for h in made))} and are not "
                                   "certified for it; give the commit that made them, or one "
                                   "they are certified for")
            if seed == "identity":
                return None
            rows = pd.read_csv(rows_path, dtype=str, na_filter=False)
            return seed, rows, disk.read_arrays(arrays_path), time.perf_counter() - start

        try:
            one("identity", None)
            bar = tqdm(total=len(todo), desc=f"baseline {job.name}", unit="seed",
                       disable=not progress)
            expected, seconds = {}, 0.0
            with concurrent.futures.ThreadPoolExecutor(jobs) as pool:
                for seed, rows, arrays, wall in pool.map(lambda task: one(*task), todo):
                    expected[seed] = (rows, arrays)
                    seconds += wall
                    bar.update(1)
            bar.close()
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)],
                           cwd=REPOSITORY, capture_output=True)
    return expected, sha, seconds


def _rerun(job: Job, todo, jobs: int, expected: dict, out, current: str, progress: bool,
           against: str = "the cache") -> tuple[float, float]:
    """Reruns ``todo`` and compares each unit with ``expected``; its wall and CPU seconds."""
    runs_of = dict(todo)
    bar = tqdm(total=len(todo), desc=f"recertify {job.name}", unit="seed", disable=not progress)
    wall = cpu = 0.0
    try:
        executors.prepare(job)  # once here; forked workers inherit it
        for unit in executors.results(job, todo, jobs):
            seed, rows, arrays = unit.seed, unit.rows, unit.arrays
            k = runs_of[seed]
            want_rows, want_arrays = expected[seed]
            difference = (seedfiles.first_difference(want_rows, rows)
                          or array_difference(want_arrays, arrays, k))
            if difference is not None:
                raise NotCertified(
                    f"{job.name}: seed {seed} rerun under the current code ({current[:12]}) "
                    f"differs from {against}: {difference}; nothing certified, the manifest "
                    f"unchanged. Remake it with `{admission.command(job.name, out, '--fresh')}` "
                    "if the change is meant")
            wall += unit.wall_seconds
            cpu += unit.cpu_seconds
            bar.update(1)
    finally:
        bar.close()
    return wall, cpu

