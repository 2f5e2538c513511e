"""The chapters' loaders: cached results, checked before they are read.

:func:`load_runs`, :func:`load_seed` and :func:`load_manifest` refuse a cache that
:func:`hrl.engine.admission.verify` does not pass, with the reason and its fix;
:func:`loaded` lists what the chapter has read (its cache table).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from hrl.engine import admission, disk, identity, manifests, quarantines, seedfiles


def _experiment(name_or_experiment):
    if isinstance(name_or_experiment, str):
        from hrl.registry import get  # by name: the registry, one role below
        return get(name_or_experiment)
    return name_or_experiment


#: The caches this process has loaded through the checks below, in order (a page lists them).
_LOADED: dict[str, None] = {}


def loaded() -> list[str]:
    """The names of the caches this process has loaded, checked, in the order first loaded."""
    return list(_LOADED)


def checked(name_or_experiment, data_dir: Path | None = None) -> Path:
    """The folder of a sound cache of the experiment; a ``CacheError`` says what is wrong."""
    experiment = _experiment(name_or_experiment)
    folder = disk.experiment_dir(experiment.name, data_dir)
    problems = admission.verify(experiment, data_dir)
    if problems:
        raise disk.CacheError("the cached results cannot be used:\n  " + "\n  ".join(problems))
    if data_dir is None:
        _LOADED[experiment.name] = None
    return folder


def load_runs(name, data_dir: Path | None = None) -> pd.DataFrame:
    """The checked ``runs.csv`` of an experiment (its name, or the experiment itself).

    Every declared seed (or at least an experiment's ``required_seeds``: its finished ones),
    whole, made by the current code or certified for it, with the registry's configuration; or
    a ``CacheError`` that names the file, what is wrong and the command that fixes it.
    """
    folder = checked(name, data_dir)
    return pd.read_csv(folder / disk.RUNS).sort_values(["seed", "run"]).reset_index(drop=True)


def load_manifest(name: str, data_dir: Path | None = None) -> dict:
    """The manifest of experiment ``name``; a clear error names it if missing or unreadable."""
    path = disk.experiment_dir(name, data_dir) / disk.MANIFEST
    if not path.exists():
        raise FileNotFoundError(f"no manifest at {path}; make it with "
                                f"`{admission.command(name, data_dir)}`")
    return manifests.read_manifest(path)


def load_seed(name, seed: int, data_dir: Path | None = None) -> dict[str, np.ndarray]:
    """The per-seed arrays (policy maps, trajectories) of an experiment.

    Checked against the manifest's checksum; a ``CacheError`` names the file if it is missing
    or damaged.
    """
    experiment = _experiment(name)
    folder = disk.experiment_dir(experiment.name, data_dir)
    path = disk.seed_path(folder, seed)
    rerun = admission.command(experiment.name, data_dir)
    if not quarantines.archived(folder):
        record = load_manifest(experiment.name, data_dir).get("seeds", {}).get(str(seed))
        if record is None:
            raise disk.CacheError(f"{folder / disk.MANIFEST} does not vouch for seed {seed}; "
                             f"`{rerun}` runs it")
        problem = seedfiles.seed_file_problem(folder, seed, record)
        if problem:
            raise disk.CacheError(f"{folder}: seed {seed}: {problem}; the runner repairs it: "
                             f"`{rerun}`")
        manifest = load_manifest(experiment.name, data_dir)
        current = identity.identity(experiment)
        if manifests.seed_identity(record) not in manifests.certified(manifest, current):
            made = {seed: manifests.seed_identity(record)}
            raise disk.CacheError(admission.stale_problem(experiment, folder, made, current,
                                                          data_dir))
        if data_dir is None:
            _LOADED[experiment.name] = None
    try:
        return disk.read_arrays(path)
    except FileNotFoundError:
        raise disk.CacheError(f"no cached arrays at {path}") from None
    except disk.CacheError as err:
        raise disk.CacheError(f"{err}; the runner repairs it: `{rerun}`") from None
