"""The cache under ``data/``: atomic writes, manifests, and loaders for the chapters.

Layout of ``data/NAME/``:

- ``runs.csv``: one row per seed and run (``seed, run, steps, seconds, cpu_seconds,
  reached_goal, samples``).
- ``seeds/NNN.npz``: per seed, what the figures need beyond the table (policy maps, the first
  runs' trajectories).
- ``manifest.json``: the config, the code version, package versions, machine, date and wall time.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import platform
import subprocess
import sys
import tempfile
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd

#: Where the cached results live: ``data/`` at the top of the repository, or ``$HRL_DATA_DIR``.
DATA_DIR = Path(os.environ.get("HRL_DATA_DIR", Path(__file__).resolve().parents[2] / "data"))
PACKAGE_DIR = Path(__file__).resolve().parents[1]
#: The 2D caches made by the numpy implementation before the compiled core (commit 7d0067d),
#: kept so that the chapters can show that the compiled core did not move the results.
PREVIOUS_CORE_DIR = DATA_DIR / "previous-core"
PACKAGES = ("numpy", "numba", "llvmlite", "scipy", "pandas", "dm-env", "joblib", "mujoco",
            "dm-control")
#: The columns every experiment records per run; an environment may add its own after them
#: (the humanoid field: simulated seconds, falls, stand-ups).
RUN_COLUMNS = ("seed", "run", "steps", "seconds", "cpu_seconds", "reached_goal", "samples",
               "decisions", "option_calls", "option_steps")
#: The columns that measure time: they differ between reruns; everything else must not.
TIME_COLUMNS = ("seconds", "cpu_seconds")


def atomic_write(path: Path, write) -> None:
    """Calls ``write(tmp_path)`` and moves the result onto ``path`` in one step."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(Path(tmp))
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: Path, obj) -> None:
    """Writes ``obj`` as indented JSON, atomically."""
    atomic_write(path, lambda p: p.write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n"))


def write_csv(path: Path, frame: pd.DataFrame) -> None:
    """Writes ``frame`` as CSV without its index, atomically."""
    atomic_write(path, lambda p: frame.to_csv(p, index=False))


def write_npz(path: Path, **arrays) -> None:
    """Writes compressed arrays, atomically."""
    def write(p: Path):
        with open(p, "wb") as f:
            np.savez_compressed(f, **arrays)
    atomic_write(path, write)


#: The library's presentation modules: they draw, format and compare cached results (and make
#: the humanoid's renders and calibration reports, which have manifests of their own), and the
#: runner never imports them (a test checks), so they cannot change an experiment's result.
#: Every other file of ``hrl/``, present or future, is in the source hash.
PRESENTATION = ("analysis.py", "bayes.py", "figures.py", "functions.py", "tables.py",
                "thesis.py", "envs/field3d/percept.py", "envs/field3d/report.py",
                "envs/field3d/summary.py")


def library_files() -> list[str]:
    """The library files that can change a result, as paths inside ``hrl/``.

    Every ``.py`` of ``hrl/`` but ``PRESENTATION``.
    """
    return sorted(name for name in (p.relative_to(PACKAGE_DIR).as_posix()
                                    for p in PACKAGE_DIR.rglob("*.py"))
                  if name not in PRESENTATION)


def source_hash(files=None) -> str:
    """SHA-256 over the named library files (paths inside ``hrl/``; all of them by default).

    A result thereby names the exact code that made it; no module can change unnoticed.
    """
    h = hashlib.sha256()
    for name in sorted(library_files() if files is None else files):
        h.update(name.encode())
        h.update((PACKAGE_DIR / name).read_bytes())
    return h.hexdigest()


@contextlib.contextmanager
def exclusive(folder: Path):
    """Holds ``folder``'s lock, so that two runs never write one experiment's cache at once."""
    with open(Path(folder) / ".lock", "w") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ValueError(f"another `hrl run` is writing {folder}; wait for it to finish or "
                             "choose another --out") from None
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def git_version() -> dict:
    """The checkout's commit and whether the library's files differ from it."""
    def git(*args):
        return subprocess.run(["git", *args], cwd=PACKAGE_DIR, capture_output=True, text=True,
                              check=False).stdout.strip()
    commit = git("rev-parse", "HEAD") or None
    dirty = bool(git("status", "--porcelain", "--", str(PACKAGE_DIR))) if commit else None
    return {"git_commit": commit, "git_dirty": dirty}


def package_versions() -> dict:
    """Versions of Python and of the packages that can change the numbers."""
    versions = {"python": sys.version.split()[0]}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return versions


def machine() -> dict:
    """What the results were computed on."""
    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"platform": platform.platform(), "cpu": cpu, "cores": os.cpu_count(),
            "load_average_1min": round(os.getloadavg()[0], 2)}


def now() -> str:
    """The current UTC time in ISO format."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def experiment_dir(name: str, data_dir: Path | None = None) -> Path:
    """The folder of experiment ``name``."""
    return Path(data_dir or DATA_DIR) / name


def load_runs(name: str, data_dir: Path | None = None) -> pd.DataFrame:
    """The cached ``runs.csv`` of experiment ``name``; says how to make it if it is missing."""
    path = experiment_dir(name, data_dir) / "runs.csv"
    if not path.exists():
        raise FileNotFoundError(f"no cached results at {path}; make them with `hrl run {name}`")
    runs = pd.read_csv(path)
    finished = {int(s) for s in load_manifest(name, data_dir)["seeds"]}
    return runs[runs["seed"].isin(finished)].reset_index(drop=True)


def load_manifest(name: str, data_dir: Path | None = None) -> dict:
    """The cached manifest of experiment ``name``."""
    path = experiment_dir(name, data_dir) / "manifest.json"
    if not path.exists():
        raise FileNotFoundError(f"no manifest at {path}; make it with `hrl run {name}`")
    return json.loads(path.read_text())


def load_seed(name: str, seed: int, data_dir: Path | None = None) -> dict[str, np.ndarray]:
    """The per-seed arrays (policy maps, trajectories) of experiment ``name``."""
    path = experiment_dir(name, data_dir) / "seeds" / f"{seed:03d}.npz"
    if not path.exists():
        raise FileNotFoundError(f"no cached arrays at {path}; make them with "
                                f"`hrl run {name} --seeds {seed}`")
    with np.load(path) as f:
        return dict(f)
