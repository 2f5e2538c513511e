"""Recertification: showing by an exact rerun that cached seeds still hold for changed code.

A seed's result stays valid while the code that can change it behaves the same. When a job's
code identity (:mod:`hrl.engine.identity`) has changed since its seeds were made,
:func:`recertify` reruns, under the current code, the first ``runs`` runs of every such seed and
the whole of the cheapest one (by its recorded wall time), and compares rows (all but the time
columns) and arrays exactly with the cache. If everything agrees, it appends to the manifest a
certification: from which identity to which, how many runs of which seeds, which seeds in full,
when, and with which package versions; the loaders, ``hrl verify`` and ``hrl run`` then accept
those seeds. On any difference it refuses, naming the first differing seed, run and column, and
changes nothing. A measurement's units are not made of runs: each is rerun whole.

The manifest is written once, at the end, atomically: an interrupted recertification leaves it
as it was.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from hrl.engine import identity, runner, store
from hrl.jobs import Job

#: Runs of every stale seed rerun by default: 15. The first sub-goal of three in four discovery
#: experiments with the filter falls within them (upper quartile of the first sub-goal's run:
#: run 13.75 in 2D and in 3D), so the rerun covers discovery handing an option to the agent.
RUNS = 15


class NotCertified(store.CacheError):
    """A rerun under the current code differs from the cache: nothing was certified."""


def _prefix_arrays(arrays: dict, runs: int | None) -> dict:
    """The arrays a unit's first ``runs`` runs determine: derived tables cut to those runs."""
    if runs is None:
        return arrays
    out = dict(arrays)
    for key in store.DERIVED.values():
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


def _cached_rows(folder: Path, runs: int | None) -> dict[int, pd.DataFrame]:
    frame = pd.read_csv(folder / store.RUNS, dtype=str, na_filter=False)
    if runs is not None:
        frame = frame[frame["run"].astype(int) < runs]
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


def recertify(job: Job, runs: int = RUNS, jobs: int = 1, out: Path | None = None,
              progress: bool = True) -> list[dict]:
    """Certifies ``job``'s cached seeds for the current code, or raises :class:`NotCertified`.

    Returns the certifications appended to the manifest (one per earlier identity), none when
    every seed is already the current code's own or certified for it.
    """
    if runs < 1:
        raise ValueError(f"runs must be >= 1, got {runs}")
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    runner.check_extra(job)
    folder = store.experiment_dir(job.name, runner.check_out(out, create=False))
    if not (folder / store.MANIFEST).exists():
        raise store.CacheError(f"{folder}: no cached results to recertify; make them with "
                               f"`{store._command(job.name, out)}`")
    with store.exclusive(folder):
        manifest = store.read_json(folder / store.MANIFEST)
        current = identity.identity(job)
        stale = store.stale_seeds(manifest, current)
        if not stale:
            return []
        other = [p for p in store.verify(job, out) if "not certified for it" not in p]
        if other:
            raise store.CacheError("the cache must be sound before it can be recertified:\n  "
                                   + "\n  ".join(other))
        unit_runs = None if job.runs is None or runs >= job.runs else runs
        todo, whole = plan(manifest, stale, unit_runs)
        wall, cpu = _rerun(job, todo, jobs, folder, out, current, progress)
        common = {"to": current, "runs": unit_runs, "date": store.now(),
                  "packages": store.package_versions(), "code": store.git_version(),
                  "wall_seconds": round(wall, 3), "cpu_seconds": round(cpu, 3)}
        records = [{"from": made, **common,
                    "seeds": sorted(s for s, h in stale.items() if h == made),
                    "seeds_in_full": sorted(s for s in whole if stale[s] == made)}
                   for made in sorted(set(stale.values()))]
        manifest.setdefault("certifications", []).extend(records)
        manifest.setdefault("identities", {})[current] = identity.modules(job)
        store.write_json(folder / store.MANIFEST, manifest)
        return records


def _rerun(job: Job, todo, jobs: int, folder: Path, out, current: str, progress: bool
           ) -> tuple[float, float]:
    """Reruns ``todo`` and compares each unit with the cache; its wall and CPU seconds."""
    runs_of = dict(todo)
    prefix = {k for k in runs_of.values() if k is not None}
    cached = _cached_rows(folder, next(iter(prefix))) if prefix else {}
    full = _cached_rows(folder, None)
    bar = tqdm(total=len(todo), desc=f"recertify {job.name}", unit="seed", disable=not progress)
    wall = cpu = 0.0
    with runner._signals():
        try:
            job.prepare()  # once here; forked workers inherit it
            for seed, rows, arrays, seconds, _, cpu_seconds in runner.results(job, todo, jobs):
                k = runs_of[seed]
                difference = store.first_difference((full if k is None else cached)[seed], rows)
                if difference is None:
                    difference = array_difference(store_arrays(folder, seed), arrays, k)
                if difference is not None:
                    raise NotCertified(
                        f"{job.name}: seed {seed} rerun under the current code "
                        f"({current[:12]}) differs from the cache: {difference}; nothing "
                        f"certified, the manifest unchanged. Remake it with "
                        f"`{store._command(job.name, out, '--fresh')}` if the change is meant")
                wall += seconds
                cpu += cpu_seconds
                bar.update(1)
        except runner._Signal as sig:
            raise runner.Interrupted(sig.signum, folder, job.name, [], [s for s, _ in todo],
                                     command="hrl recertify") from None
        finally:
            bar.close()
    return wall, cpu


def store_arrays(folder: Path, seed: int) -> dict[str, np.ndarray]:
    """The cached arrays of ``seed`` in ``folder`` (checked against the manifest already)."""
    with np.load(store.seed_path(folder, seed)) as f:
        return dict(f)
