"""The cache under ``data/``: atomic writes, manifests, and loaders for the chapters.

Layout of ``data/NAME/``:

- ``runs.csv``: one row per seed and run (``seed``, ``run``, then the job's own columns: steps,
  times, what the agent did; a measurement's unit, as many rows as it gives).
- ``seeds/NNN.npz``: per seed, what the figures need beyond the table (policy maps, the first
  runs' trajectories, the sub-goals found).
- ``manifest.json``: the config, package versions, machine, dates and wall times; per seed the
  code identity that made it (:mod:`hrl.engine.identity`), the processor, its instruction-set
  level and the package versions it ran with (:func:`replay_note`), and the checksums of its
  rows and of its seed file; the modules behind each identity (``identities``); the
  certifications that a change of code kept the results (``certifications``,
  :mod:`hrl.engine.recertify`).

The loaders the chapters call check all of it (:func:`verify`) and refuse what does not hold.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import io
import json
import os
import platform
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd

from hrl.engine import identity

#: Where the cached results live: ``data/`` at the top of the repository, or ``$HRL_DATA_DIR``.
DATA_DIR = Path(os.environ.get("HRL_DATA_DIR", Path(__file__).resolve().parents[2] / "data"))
PACKAGE_DIR = Path(__file__).resolve().parents[1]
#: The 2D caches made by the numpy implementation before the compiled core (commit 7d0067d),
#: kept so that the chapters can show that the compiled core did not move the results.
PREVIOUS_CORE_DIR = DATA_DIR / "previous-core"
PACKAGES = ("numpy", "numba", "llvmlite", "scipy", "pandas", "dm-env", "mujoco",
            "dm-control")
#: The columns that measure time: they differ between reruns; everything else must not.
TIME_COLUMNS = ("seconds", "cpu_seconds", "discovery_cpu_seconds")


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
    except OSError as err:
        Path(tmp).unlink(missing_ok=True)
        raise OSError(err.errno, f"{err.strerror or err}; it is kept as it was, and nothing of "
                                 "this write reached it", str(path)) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: Path, obj) -> None:
    """Writes ``obj`` as indented JSON, atomically."""
    atomic_write(path, lambda p: p.write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n"))


def write_npz(path: Path, **arrays) -> None:
    """Writes compressed arrays, atomically."""
    def write(p: Path):
        with open(p, "wb") as f:
            np.savez_compressed(f, **arrays)
    atomic_write(path, write)


def seed_identity(record: dict) -> str:
    """The code identity that made a seed (``source_sha256``: a byte hash of earlier code)."""
    code = record.get("code") or {}
    return str(code.get("identity") or code.get("source_sha256") or "?")


def certified(manifest: dict, current: str) -> set[str]:
    """The identities the manifest's certifications lead to ``current`` (``current`` too)."""
    reach, changed = {current}, True
    edges = [(c.get("from"), c.get("to")) for c in manifest.get("certifications", [])]
    while changed:
        changed = False
        for a, b in edges:
            if b in reach and a not in reach:
                reach.add(a)
                changed = True
    return reach


def stale_seeds(manifest: dict, current: str) -> dict[int, str]:
    """The seeds the manifest lists whose identity does not reach ``current``, each with it."""
    ok = certified(manifest, current)
    return {s: seed_identity(r) for s, r in sound_records(manifest).items()
            if seed_identity(r) not in ok}


def certifications_used(manifest: dict, current: str) -> list[dict] | None:
    """The certifications that lead a sound cache's seeds to ``current``.

    None where every seed is the current code's own.
    """
    made = {seed_identity(r) for r in manifest.get("seeds", {}).values()}
    if made <= {current}:
        return None
    reach = certified(manifest, current)
    return [c for c in manifest.get("certifications", []) if c.get("to") in reach]


def provenance(manifest: dict, current: str) -> str:
    """How a sound cache's seeds stand to the current code, in a few words for a reader."""
    used = certifications_used(manifest, current)
    if used is None:
        return "made by the current code"
    parts = []
    for c in used:
        full = c.get("seeds_in_full") or []
        if c.get("runs"):
            what = f"the first {c['runs']} runs of every seed"
            whole = f", and {seeds_named(full)} in full,"
        else:
            what, whole = "every unit", " whole,"
        how = ("as cached" if c.get("against", "cache") == "cache" else
               f"as the earlier code (commit {c.get('baseline_commit', '?')[:7]}) reruns them "
               f"on one machine ({c.get('machine', {}).get('cpu', '?')}; the cache was made on "
               f"{manifest.get('machine', {}).get('cpu', 'another')})")
        parts.append(f"{what}{whole} rerun exactly {how} ({c.get('date', '?')[:10]})")
    return "certified for the current code: " + "; ".join(parts)


#: Versions a seed records that do not change its numbers: the code identity is the same under
#: every supported Python (:mod:`hrl.engine.identity`), and the cached numbers with it.
SAME_ANYWHERE = ("python",)
#: The README's section on which machines replay a cache, and how to compare a rerun.
REPLAY_SECTION = "Which machines replay the cache"


def replay_note(manifest: dict, name: str, isa: str | None = None,
                versions: dict | None = None) -> str | None:
    """One line where this machine may not replay a cache's seeds bit for bit; None if it does.

    Names the seeds made on another class of machine (:func:`replay_class`) or with other
    versions of the packages both this machine and the seed's record have, and what this
    machine has. ``isa`` and ``versions`` are this machine's (:func:`machine`,
    :func:`package_versions` by default). A record without ``isa`` (from before records held
    it) says nothing of its level; one without ``packages`` is taken to have the manifest's.
    Where either level is not known nothing is said of it. Not a problem of the cache: a note
    beside ``hrl verify``'s verdict.
    """
    isa = machine().get("isa") if isa is None else isa
    versions = package_versions() if versions is None else versions
    fallback = manifest.get("packages") if versions_like(manifest.get("packages")) else {}
    groups: dict[tuple, list[int]] = {}
    for seed, record in sound_records(manifest).items():
        made_isa = record.get("isa")
        level = (made_isa if made_isa and isa and replay_class(made_isa) != replay_class(isa)
                 else None)
        made = record.get("packages", fallback)
        differ = tuple(sorted((k, v) for k, v in made.items()
                              if k in versions and versions[k] != v and k not in SAME_ANYWHERE))
        if level or differ:
            groups.setdefault((level, record.get("cpu") if level else None, differ),
                              []).append(seed)
    if not groups:
        return None
    parts, names, levels = [], set(), False
    for (level, cpu, differ), seeds in sorted(groups.items(), key=lambda g: min(g[1])):
        where = f" on {level}" + (f" ({cpu})" if cpu else "") if level else ""
        made_with = " with " + ", ".join(f"{k} {v}" for k, v in differ) if differ else ""
        parts.append(f"{seeds_named(seeds)} {'was' if len(seeds) == 1 else 'were'} made"
                     f"{where}{made_with}")
        names |= {k for k, _ in differ}
        levels = levels or level is not None
    here_with = ", ".join(f"{k} {versions[k]}" for k in sorted(names))
    here = (f"this machine is {isa}" + (f" with {here_with}" if here_with else "") if levels
            else f"this machine has {here_with}")
    first = min(min(seeds) for seeds in groups.values())
    return (f"note: {'; '.join(parts)}; {here}: a rerun here may differ in the last digits; "
            f"rerunning a seed (`hrl run {shlex.quote(name)} --seeds {first} --out /tmp/check`) "
            f"and comparing its rows with the cache's is the test (README, "
            f"\"{REPLAY_SECTION}\")")


@contextlib.contextmanager
def exclusive(folder: Path):
    """Holds ``folder``'s lock, so that two runs never write one experiment's cache at once."""
    with open(Path(folder) / ".lock", "a") as f:  # "a": the file is never changed
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ValueError(f"another `hrl run` or `hrl recertify` is using {folder}; wait for "
                             "it to finish or choose another --out") from None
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
    """Versions of Python, of the C library, and of the packages that can change the numbers."""
    versions = {"python": sys.version.split()[0]}
    libc, libc_version = platform.libc_ver()
    if libc == "glibc" and libc_version:
        versions["glibc"] = libc_version
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return versions


#: The x86-64 psABI's micro-architecture levels, each with the flags of /proc/cpuinfo it adds
#: to the level before (SSE3 shows as ``pni``, LZCNT as ``abm``, OSXSAVE as ``xsave``).
ISA_LEVELS = (
    ("x86-64-v2", frozenset({"cx16", "lahf_lm", "popcnt", "pni", "sse4_1", "sse4_2", "ssse3"})),
    ("x86-64-v3", frozenset({"avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "abm", "movbe",
                             "xsave"})),
    ("x86-64-v4", frozenset({"avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl"})),
)
#: The names ``platform.machine()`` gives x86-64.
X86_64 = ("x86_64", "amd64")
#: The levels whose machines replay one another's results bit for bit (with the pinned packages,
#: on Linux with glibc): glibc's libm takes its FMA variants from v3 on, and a v4 machine runs
#: the code paths of a v3 one (no numpy ufunc, dispatched by processor, is on them).
REPLAY_V3 = ("x86-64-v3", "x86-64-v4")


def isa_level(flags: set[str], arch: str) -> str:
    """The instruction-set level of a processor with ``flags`` (/proc/cpuinfo's) and ``arch``.

    For x86-64 the psABI's level the flags reach: ``x86-64-v4``, ``-v3``, ``-v2`` or
    ``x86-64``; for another architecture its name (``aarch64``, ``arm64``).
    """
    if arch.lower() not in X86_64:
        return arch
    level = "x86-64"
    for name, needs in ISA_LEVELS:
        if not needs <= set(flags):
            break
        level = name
    return level


def replay_class(level: str | None) -> str | None:
    """The class of machines that replay one another's results bit for bit: a level's.

    ``x86-64-v3`` for v3 and v4; any other level is a class of its own (None stays None).
    """
    return REPLAY_V3[0] if level in REPLAY_V3 else level


def machine() -> dict:
    """What the results were computed on: the processor (``cpu``) and its level (``isa``).

    ``isa`` is :func:`isa_level` of /proc/cpuinfo's flags; None where they cannot be read on
    x86-64 (not Linux): a level not known, of which nothing is said.
    """
    cpu, flags = None, None
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and cpu is None:
                cpu = value.strip()
            elif key.strip() == "flags" and flags is None:
                flags = set(value.split())
            if cpu is not None and flags is not None:
                break
    except OSError:
        pass
    cpu, arch = cpu or platform.processor(), platform.machine()
    isa = isa_level(flags, arch) if flags is not None or arch.lower() not in X86_64 else None
    return {"platform": platform.platform(), "cpu": cpu, "isa": isa, "cores": os.cpu_count(),
            "load_average_1min": round(os.getloadavg()[0], 2)}


def environment() -> dict:
    """Where and with what something was computed: date, code, packages, machine.

    The provenance every record of ours carries (a benchmark's, beside a manifest's own).
    """
    return {"date": now(), "code": git_version(), "packages": package_versions(),
            "machine": machine()}


def now() -> str:
    """The current UTC time in ISO format."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def experiment_dir(name: str, data_dir: Path | None = None) -> Path:
    """The folder of experiment ``name``."""
    return Path(data_dir or DATA_DIR) / name


# -- integrity -------------------------------------------------------------------------------
#
# A seed is finished only when the manifest vouches for it: its code, the number of its runs,
# the SHA-256 of its rows in runs.csv (as written) and of its seed file. The runner repairs what
# does not match; the loaders refuse it.

RUNS, MANIFEST, SEEDS = "runs.csv", "manifest.json", "seeds"
#: Folders of results kept as evidence of earlier code (their README says how they were made):
#: read-only to the runner, and checked against their own manifests, not against the current
#: registry and code (:func:`verify_archive`).
ARCHIVES = (PREVIOUS_CORE_DIR,)


class CacheError(ValueError):
    """A cached result that cannot be used, with the file, what is wrong and the fix."""


def seed_path(folder: Path, seed: int) -> Path:
    """The seed file of ``seed`` in an experiment's folder."""
    return Path(folder) / SEEDS / f"{seed:03d}.npz"


def sha256_file(path: Path) -> str:
    """SHA-256 of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def rows_digest(lines: list[str]) -> str:
    """SHA-256 of a seed's rows, as the lines of runs.csv that hold them."""
    return hashlib.sha256("".join(lines).encode()).hexdigest()


def csv_lines(frame: pd.DataFrame) -> tuple[str, list[str]]:
    """The header line and the row lines of ``frame`` exactly as runs.csv holds them."""
    lines = frame.to_csv(index=False, lineterminator="\n").splitlines(keepends=True)
    return lines[0], lines[1:]


def split_rows(text: str) -> tuple[str, dict[int, list[str]], int]:
    """runs.csv's text as its header line, the row lines of each seed, and a count of the rest.

    Read with pandas, every field as the text it holds; each row is written back exactly as
    :func:`csv_lines` writes it (so its digest is that of the lines the runner wrote). The rest
    are lines that are not whole rows: cut, with the wrong number of fields, or without a seed.
    """
    if not text.strip():
        return "", {}, 0
    header = text.splitlines(keepends=True)[0]
    bad: list = []
    cut = not text.endswith("\n")
    try:
        frame = pd.read_csv(io.StringIO(text), dtype=str, na_filter=False, engine="python",
                            on_bad_lines=lambda fields: bad.append(fields))
    except (pd.errors.ParserError, pd.errors.EmptyDataError, ValueError):
        return header, {}, max(0, len(text.splitlines()) - 1)
    if cut and len(frame):
        frame = frame.iloc[:-1]
    whole = frame.notna().all(axis=1) & frame.iloc[:, 0].str.fullmatch(r"\d+")
    junk = len(bad) + int(cut) + int((~whole).sum())
    frame = frame[whole]
    rows: dict[int, list[str]] = {}
    if len(frame):
        _, lines = csv_lines(frame)
        for seed, line in zip(frame.iloc[:, 0].astype(int), lines, strict=True):
            rows.setdefault(int(seed), []).append(line)
    return header, rows, junk


def first_difference(cached: pd.DataFrame, rerun: pd.DataFrame) -> str | None:
    """Where two tables of runs first differ, or None if they agree exactly.

    Every column but the time measurements, compared as runs.csv holds them (rerun rows go
    through the same CSV text as cached ones; text columns as text, not-a-number equal to
    itself), row by row in (seed, run) order.
    """
    def as_read(frame):
        text = frame.to_csv(index=False, lineterminator="\n")
        frame = pd.read_csv(io.StringIO(text), dtype=str, na_filter=False)
        order = frame[["seed", "run"]].astype(int).sort_values(["seed", "run"]).index
        return frame.loc[order].reset_index(drop=True)

    a, b = as_read(cached), as_read(rerun)
    cols_a = [c for c in a.columns if c not in TIME_COLUMNS]
    cols_b = [c for c in b.columns if c not in TIME_COLUMNS]
    if cols_a != cols_b:
        return f"the columns differ: cached {cols_a}, rerun {cols_b}"
    for i in range(min(len(a), len(b))):
        for c in cols_a:
            if a.at[i, c] != b.at[i, c]:
                return (f"seed {a.at[i, 'seed']}, run {a.at[i, 'run']}, column {c}: cached "
                        f"{a.at[i, c]!r}, rerun {b.at[i, c]!r}")
    if len(a) != len(b):
        return f"the cached rows are {len(a)}, the rerun's {len(b)}"
    return None


def rows_equal(a: pd.DataFrame, b: pd.DataFrame) -> bool:
    """Whether two tables of runs agree exactly in every column but the time measurements."""
    return first_difference(a, b) is None


def read_json(path: Path) -> dict:
    """A JSON file; a clear error names it if it cannot be read or is not valid JSON."""
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise CacheError(f"{path} cannot be read as JSON ({err})") from None


HEX64 = re.compile(r"[0-9a-f]{64}")
#: The fields of a manifest, each with the JSON type it must have (the first two are required).
MANIFEST_FIELDS = {"seeds": dict, "config": dict, "columns": list, "certifications": list,
                   "identities": dict, "experiment": str, "description": str, "packages": dict,
                   "machine": dict, "updated": str, "jobs": int, "wall_seconds": (int, float),
                   "sweep": str}
REQUIRED_FIELDS = ("seeds", "config")


def _json_type(value) -> str:
    return {dict: "an object", list: "an array", str: "a string", bool: "a boolean",
            type(None): "null"}.get(type(value), "a number")


def manifest_problem(manifest, path: Path) -> str | None:
    """What makes a manifest unusable as a whole, naming the file and the field; None if sound.

    The one schema every manifest is read against: an object; ``seeds`` and ``config``
    objects; ``columns`` distinct names beginning with seed and run; ``certifications``
    objects each leading from one identity to another; ``identities`` module digests; the
    other fields of their types. A seed's own record is checked by :func:`record_problem`, so
    that one malformed record costs that seed alone.
    """
    if not isinstance(manifest, dict):
        return f"{path} holds {_json_type(manifest)}, not an object of fields"
    for field in REQUIRED_FIELDS:
        if field not in manifest:
            return f"{path} has no field {field!r}"
    for field, kind in MANIFEST_FIELDS.items():
        value = manifest.get(field)
        if field in manifest and (not isinstance(value, kind) or isinstance(value, bool)):
            return f"{path}: field {field!r} is {_json_type(value)}, not of its type"
    columns = manifest.get("columns")
    if columns is not None and (not all(isinstance(c, str) for c in columns)
                                or len(set(columns)) != len(columns)
                                or columns[:2] != ["seed", "run"]):
        return (f"{path}: field 'columns' is {columns!r}, not distinct names beginning with "
                "'seed', 'run'")
    for i, c in enumerate(manifest.get("certifications", [])):
        if not (isinstance(c, dict) and isinstance(c.get("from"), str)
                and isinstance(c.get("to"), str)):
            return (f"{path}: field 'certifications', item {i}, does not lead from one code "
                    "identity to another ('from' and 'to')")
    for key, mods in manifest.get("identities", {}).items():
        if not (isinstance(mods, dict) and all(isinstance(m, str) and isinstance(d, str)
                                               for m, d in mods.items())):
            return (f"{path}: field 'identities', key {key!r}, is not an object of module "
                    "names and their digests")
    return None


def record_problem(key, record) -> str | None:
    """What is malformed in the record of seed ``key`` in a manifest's ``seeds``; None if sound."""
    if not (isinstance(key, str) and key.isdigit() and str(int(key)) == key):
        return f"its key {key!r} is not a seed number"
    if not isinstance(record, dict):
        return f"its record is {_json_type(record)}, not an object"
    runs = record.get("runs")
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        return f"its field 'runs' is {runs!r}, not a whole number >= 1"
    for field in ("rows_sha256", "npz_sha256"):
        value = record.get(field)
        if not (isinstance(value, str) and HEX64.fullmatch(value)):
            return f"its field {field!r} is {value!r}, not a SHA-256 in hexadecimal"
    code = record.get("code")
    if not (isinstance(code, dict) and isinstance(code.get("identity")
                                                  or code.get("source_sha256"), str)):
        return "its field 'code' does not name the code identity that made it"
    isa = record.get("isa")
    if isa is not None and not (isinstance(isa, str) and isa):
        return f"its field 'isa' is {isa!r}, not the name of an instruction-set level"
    if "packages" in record and not versions_like(record["packages"]):
        return "its field 'packages' is not an object of package names and their versions"
    return None


def versions_like(value) -> bool:
    """Whether ``value`` is as :func:`package_versions` gives: package names to versions."""
    return isinstance(value, dict) and all(isinstance(k, str) and isinstance(v, str)
                                           for k, v in value.items())


def seed_machine(manifest: dict, record: dict) -> dict:
    """The machine a seed's record names: its processor (``cpu``) and level (``isa``).

    ``cpu``: the record's, older records the manifest's machine's, "unknown" where neither names
    it; ``isa``: None where the record does not name it (made before records held it).
    """
    return {"cpu": record.get("cpu") or manifest.get("machine", {}).get("cpu") or "unknown",
            "isa": record.get("isa")}


def sound_records(manifest: dict) -> dict[int, dict]:
    """The seeds of a manifest whose records are well formed, by seed number."""
    return {int(k): r for k, r in manifest.get("seeds", {}).items() if not record_problem(k, r)}


def read_manifest(path: Path) -> dict:
    """A manifest read and checked against the schema (:func:`manifest_problem`).

    A ``CacheError`` names the file and the field if it cannot be read or is malformed.
    """
    manifest = read_json(path)
    problem = manifest_problem(manifest, path)
    if problem:
        raise CacheError(problem)
    return manifest


def committed_manifest(path: Path) -> dict | None:
    """The manifest at ``path`` as the checkout's last commit holds it, if that one is sound."""
    path = Path(path)
    try:
        got = subprocess.run(["git", "show", f"HEAD:./{path.name}"], cwd=path.parent,
                             capture_output=True, text=True, check=False, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return None
    if got.returncode != 0:
        return None
    try:
        manifest = json.loads(got.stdout)
    except json.JSONDecodeError:
        return None
    return None if manifest_problem(manifest, path) else manifest


QUARANTINE = "quarantine"


class Quarantine:
    """Where a repair sets aside what it cannot vouch for, instead of deleting it.

    ``NAME/quarantine/STAMP/``, made on first use: the files as they were (at their places
    relative to ``NAME/``) and ``WHY.txt``, a line for each saying why.
    """

    def __init__(self, folder: Path):
        self.folder, self.path = Path(folder), None

    def keep(self, path: Path, why: str, move: bool = True) -> Path:
        """Moves (or copies) ``path`` into the quarantine; returns where it went."""
        if self.path is None:
            stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%S")
            base = self.folder / QUARANTINE / stamp
            self.path, n = base, 1
            while self.path.exists():
                self.path, n = base.with_name(f"{stamp}-{n}"), n + 1
            self.path.mkdir(parents=True)
        relative = Path(path).relative_to(self.folder)
        dest = self.path / relative
        dest.parent.mkdir(parents=True, exist_ok=True)
        if move:
            os.replace(path, dest)
        else:
            shutil.copy2(path, dest)
        with open(self.path / "WHY.txt", "a") as f:
            f.write(f"{relative}: {why}\n")
        return dest


def remove_temporary(folder: Path) -> list[Path]:
    """Removes the temporary files that an interrupted atomic write left; returns them."""
    found = [p for d in (Path(folder), Path(folder) / SEEDS) if d.is_dir()
             for p in d.glob(".*.tmp")]
    for p in found:
        p.unlink(missing_ok=True)
    return found


def seed_problem(folder: Path, seed: int, record: dict, lines: list[str] | None,
                 runs: int | None) -> str | None:
    """What is wrong with a seed that the manifest lists, or None if it is whole.

    ``runs``: the rows a seed must have (None: as many as the manifest says it has).
    """
    malformed = record_problem(str(seed), record)
    if malformed:
        return f"{malformed} in {MANIFEST}"
    lines = lines or []
    if runs is None:
        runs = int(record.get("runs", -1))
    runs_of = sorted(int(line.split(",", 2)[1]) if line.split(",", 2)[1].isdigit() else -1
                     for line in lines)
    if len(lines) < runs:
        return f"{RUNS} holds {len(lines)} of its {runs} runs"
    if runs_of != list(range(runs)):
        return f"{RUNS} holds {len(lines)} rows for its {runs} runs (duplicated or foreign rows)"
    if rows_digest(lines) != record.get("rows_sha256"):
        return f"its rows in {RUNS} differ from those the manifest vouches for"
    path = seed_path(folder, seed)
    if not path.exists():
        return f"{SEEDS}/{path.name} is missing"
    if sha256_file(path) != record.get("npz_sha256"):
        return f"{SEEDS}/{path.name} is damaged (its checksum differs from the manifest's)"
    return None


#: Tables derived from the seed files, for reading: file name → the array key; the array's
#: columns after ``run`` are named in the array ``KEY_columns``. ``subgoals.csv``: every
#: sub-goal discovery made (chapters 4), by seed and run, and where it is.
DERIVED = {"subgoals.csv": "subgoals"}


def derived_tables(folder: Path, seeds) -> dict[str, str]:
    """The text of each derived table of the seed files of ``seeds``.

    One row per array row, prefixed by the seed; tables that no seed has are left out.
    """
    out = {}
    for name, key in DERIVED.items():
        rows, found, columns = [], False, ()
        for seed in sorted(seeds):
            path = seed_path(folder, seed)
            if not path.exists():
                continue
            with np.load(path) as f:
                if key not in f:
                    continue
                found = True
                columns = ("run", *(str(c) for c in f[f"{key}_columns"]))
                for row in f[key]:
                    rows.append(",".join([str(seed), str(int(row[0])),
                                          *(repr(float(v)) for v in row[1:])]) + "\n")
        if found:
            out[name] = ",".join(("seed", *columns)) + "\n" + "".join(rows)
    return out


def _command(name: str, data_dir: Path | None, *flags: str, verb: str = "run") -> str:
    """The ``hrl`` command line that acts on ``name`` under ``data_dir``, quoted for the shell."""
    words = ["hrl", verb, name]
    if data_dir is not None and Path(data_dir).resolve() != DATA_DIR.resolve():
        words += ["--out", str(data_dir)]
    return " ".join(shlex.quote(w) for w in [*words, *flags])


def verify(experiment, data_dir: Path | None = None, code: bool = True,
           complete: bool = True) -> list[str]:
    """Everything that keeps the cache of ``experiment`` from being used, each with its fix.

    Checked as the chapters need it: the manifest is readable, of the schema
    (:func:`manifest_problem`) and made with the registry's configuration, each seed by the
    current code or certified for it (:func:`certified`); it vouches for the declared seeds (or,
    for an experiment with ``required_seeds``, for at least that many of them), each whole
    (every run once, its rows and its seed file as the manifest's checksums say); runs.csv's
    header is the manifest's columns and it holds nothing else. An archive
    (:data:`ARCHIVES`) is checked against its own manifest (:func:`verify_archive`). An empty
    list means the cache is sound. ``code=False`` leaves out whether the code that made the seeds
    is the current code's; ``complete=False`` whether there are as many as the chapters need
    (what recertification asks of a cache: its seeds, however many, whole and of the registry's
    configuration).
    """
    name = experiment.name
    folder = experiment_dir(name, data_dir)
    if _archived(folder):
        return verify_archive(folder)
    rerun, fresh = _command(name, data_dir), _command(name, data_dir, "--fresh")
    if not (folder / MANIFEST).exists():
        return [f"{folder}: no cached results; make them with `{rerun}`"]
    try:
        manifest = read_manifest(folder / MANIFEST)
    except CacheError as err:
        return [f"{err}; the runner rebuilds it from what checks out and sets the rest aside: "
                f"`{rerun}`"]
    if manifest.get("experiment", name) != name:
        return [f"{folder / MANIFEST}: field 'experiment' is {manifest['experiment']!r}, not "
                f"{name!r}: the folder holds another experiment's results"]
    if manifest.get("config") != experiment.config():
        return [f"{folder / MANIFEST}: made with another configuration of {name} than the "
                f"registry's; remake it with `{fresh}`"]
    problems = []
    current = identity.identity(experiment)
    stale = stale_seeds(manifest, current)
    if stale and code:
        problems.append(stale_problem(experiment, folder, stale, current, data_dir))
    declared = set(range(experiment.seeds))
    malformed = {k: record_problem(k, r) for k, r in manifest["seeds"].items()}
    for key, problem in malformed.items():
        if problem and not key.isdigit():
            problems.append(f"{folder / MANIFEST}: field 'seeds': {problem}; the runner sets it "
                            f"aside: `{rerun}`")
    listed = {int(k) for k in manifest["seeds"] if k.isdigit()}
    if listed - declared:
        beyond = seed_ranges(listed - declared).replace(" ", "")
        problems.append(f"{folder}: seeds beyond the declared 0-{experiment.seeds - 1} "
                        f"({seed_ranges(listed - declared)}); set them aside with "
                        f"`{_command(name, data_dir, '--drop-seeds', beyond)}`")
    required = experiment.required_seeds or experiment.seeds
    if complete and declared - listed and len(listed & declared) < required:
        one = len(declared - listed) == 1
        problems.append(f"{folder}: {seeds_named(declared - listed)} "
                        f"{'is' if one else 'are'} not finished (at least {required} are "
                        f"needed); `{rerun}` runs {'it' if one else 'them'}")
    try:
        text = (folder / RUNS).read_text()
    except FileNotFoundError:
        text = ""
    except (OSError, UnicodeDecodeError) as err:
        return [*problems, f"{folder / RUNS} cannot be read ({err}); the runner repairs it: "
                           f"`{rerun}`"]
    header, rows, junk = split_rows(text)
    mismatch = columns_mismatch(folder, manifest, header)
    if mismatch:
        problems.append(mismatch)
    if junk:
        problems.append(f"{folder / RUNS}: {junk} lines are not whole rows; the runner sets "
                        f"them aside: `{rerun}`")
    if set(rows) - listed:
        problems.append(f"{folder / RUNS}: rows of seeds the manifest does not vouch for "
                        f"({seed_ranges(set(rows) - listed)}); the runner sets them aside: "
                        f"`{rerun}`")
    for seed in sorted(listed):
        problem = seed_problem(folder, seed, manifest["seeds"][str(seed)], rows.get(seed),
                               experiment.runs)
        if problem:
            problems.append(f"{folder}: seed {seed}: {problem}; the runner runs it again: "
                            f"`{rerun}`")
    if not problems:
        for name, text in derived_tables(folder, listed).items():
            path = folder / name
            if not path.exists() or path.read_text() != text:
                problems.append(f"{path} differs from the seed files it is made from; the "
                                f"runner rewrites it: `{rerun}`")
    return problems


def columns_mismatch(folder: Path, manifest: dict, header: str) -> str | None:
    """The refusal when runs.csv's header and the manifest's columns disagree, else None.

    The rows' checksums do not cover either, so nothing tells which of the two was changed:
    neither is rewritten from the other.
    """
    columns = manifest.get("columns")
    found = header.rstrip("\n")
    if columns is None or not found or found == ",".join(columns):
        return None
    return (f"{folder / MANIFEST}: field 'columns' ({', '.join(columns)}) is not the header of "
            f"{RUNS} ({found.replace(',', ', ')}); one of the two was changed and nothing tells "
            f"which: restore it (`git checkout -- {shlex.quote(str(folder))}`, or from a "
            "copy), or set the folder aside and make it again")


def verify_archive(folder: Path) -> list[str]:
    """What is wrong with an archive of earlier code's results, checked against its own manifest.

    Archives hold no seed files or checksums (their code wrote none): the manifest must list the
    seeds its configuration declares, and runs.csv hold every run of each exactly once and
    nothing else. Nothing here can be remade by the current code: the fix is the archive's
    README.
    """
    folder = Path(folder)
    fix = f"restore it from git (`git checkout -- {shlex.quote(str(folder))}`); see its README"
    if not folder.exists():
        return [f"{folder}: the archive holds no such experiment"]
    try:
        manifest = read_json(folder / MANIFEST)
    except FileNotFoundError:
        return [f"{folder}: the archive has no {MANIFEST}; {fix}"]
    except CacheError as err:
        return [f"{err}; {fix}"]
    if not (isinstance(manifest, dict) and isinstance(manifest.get("seeds"), dict)
            and isinstance(manifest.get("config"), dict)):
        return [f"{folder / MANIFEST}: not an archive's manifest (no 'seeds' and 'config'); {fix}"]
    config = manifest["config"]
    seeds, runs = config.get("seeds"), config.get("runs")
    listed = {int(k) for k in manifest["seeds"] if str(k).isdigit()}
    problems = []
    if isinstance(seeds, int) and listed != set(range(seeds)):
        problems.append(f"{folder / MANIFEST}: lists {len(listed)} seeds, not the 0-{seeds - 1} "
                        f"its configuration declares; {fix}")
    try:
        header, rows, junk = split_rows((folder / RUNS).read_text())
    except (OSError, UnicodeDecodeError) as err:
        return [*problems, f"{folder / RUNS} cannot be read ({err}); {fix}"]
    if junk or set(rows) != listed:
        problems.append(f"{folder / RUNS}: holds {junk} lines that are not whole rows and rows "
                        f"of {seeds_named(rows) if rows else 'no seed'}, not of the manifest's "
                        f"{seed_ranges(listed)} alone; {fix}")
    for seed in sorted(set(rows) & listed):
        got = sorted(int(line.split(",", 2)[1]) for line in rows[seed])
        if isinstance(runs, int) and got != list(range(runs)):
            problems.append(f"{folder / RUNS}: seed {seed} holds {len(got)} rows, not each of "
                            f"its {runs} runs once; {fix}")
    return problems


def stale_problem(job, folder: Path, stale: dict[int, str], current: str,
                  data_dir: Path | None = None) -> str:
    """The problem of seeds made by other code than ``current``, with both ways out."""
    made = ", ".join(sorted({h[:12] for h in stale.values()}))
    return (f"{folder}: {seeds_named(stale)} made by other "
            f"code (identity {made}, now {current[:12]}) and not certified for it: "
            f"`{_command(job.name, data_dir, verb='recertify')}` reruns them and certifies them "
            f"if they come out the same, or remake them with "
            f"`{_command(job.name, data_dir, '--fresh')}`")


def seeds_named(seeds) -> str:
    """"seed 3" or "seeds 0-4, 7": the word agrees with how many."""
    seeds = sorted(seeds)
    return f"seed{'s' if len(seeds) != 1 else ''} {seed_ranges(seeds)}"


def seed_ranges(seeds) -> str:
    """Seeds as short ranges: 0-4, 7."""
    seeds, parts = sorted(seeds), []
    for s in seeds:
        if parts and s == parts[-1][1] + 1:
            parts[-1][1] = s
        else:
            parts.append([s, s])
    return ", ".join(f"{a}" if a == b else f"{a}-{b}" for a, b in parts)


def _experiment(name_or_experiment):
    if isinstance(name_or_experiment, str):
        from hrl.registry import get  # by name: the registry, one role below
        return get(name_or_experiment)
    return name_or_experiment


def _archived(folder: Path) -> bool:
    return any(Path(folder).resolve().is_relative_to(a.resolve()) for a in ARCHIVES)


#: The caches this process has loaded through the checks below, in order (a page lists them).
_LOADED: dict[str, None] = {}


def loaded() -> list[str]:
    """The names of the caches this process has loaded, checked, in the order first loaded."""
    return list(_LOADED)


def checked(name_or_experiment, data_dir: Path | None = None) -> Path:
    """The folder of a sound cache of the experiment; a ``CacheError`` says what is wrong."""
    experiment = _experiment(name_or_experiment)
    folder = experiment_dir(experiment.name, data_dir)
    problems = verify(experiment, data_dir)
    if problems:
        raise CacheError("the cached results cannot be used:\n  " + "\n  ".join(problems))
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
    return pd.read_csv(folder / RUNS).sort_values(["seed", "run"]).reset_index(drop=True)


def load_manifest(name: str, data_dir: Path | None = None) -> dict:
    """The manifest of experiment ``name``; a clear error names it if missing or unreadable."""
    path = experiment_dir(name, data_dir) / MANIFEST
    if not path.exists():
        raise FileNotFoundError(f"no manifest at {path}; make it with "
                                f"`{_command(name, data_dir)}`")
    return read_manifest(path)


def load_seed(name, seed: int, data_dir: Path | None = None) -> dict[str, np.ndarray]:
    """The per-seed arrays (policy maps, trajectories) of an experiment.

    Checked against the manifest's checksum; a ``CacheError`` names the file if it is missing
    or damaged.
    """
    experiment = _experiment(name)
    folder = experiment_dir(experiment.name, data_dir)
    path = seed_path(folder, seed)
    rerun = _command(experiment.name, data_dir)
    if not _archived(folder):
        record = load_manifest(experiment.name, data_dir).get("seeds", {}).get(str(seed))
        if record is None:
            raise CacheError(f"{folder / MANIFEST} does not vouch for seed {seed}; "
                             f"`{rerun}` runs it")
        if not path.exists() or sha256_file(path) != record.get("npz_sha256"):
            raise CacheError(f"{path} is {'damaged' if path.exists() else 'missing'}; the "
                             f"runner repairs it: `{rerun}`")
        manifest = load_manifest(experiment.name, data_dir)
        current = identity.identity(experiment)
        if seed_identity(record) not in certified(manifest, current):
            raise CacheError(stale_problem(experiment, folder, {seed: seed_identity(record)},
                                           current, data_dir))
        if data_dir is None:
            _LOADED[experiment.name] = None
    try:
        with np.load(path) as f:
            return dict(f)
    except FileNotFoundError:
        raise CacheError(f"no cached arrays at {path}") from None
    except Exception as err:  # a damaged zip or pickle: name the file
        raise CacheError(f"{path} cannot be read ({type(err).__name__}: {err}); the runner "
                         f"repairs it: `{rerun}`") from None
