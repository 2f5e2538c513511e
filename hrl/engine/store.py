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
import csv
import errno
import fcntl
import functools
import hashlib
import io
import json
import os
import platform
import re
import shlex
import shutil
import stat
import subprocess
import sys
import tempfile
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd

from hrl.engine import identity


def _data_dir() -> tuple[Path, str | None]:
    """``$HRL_DATA_DIR``, or ``data/`` at the top of the repository; why not, where unusable.

    The variable must name a folder (or one to be made) by an absolute path: a relative one
    would mean one folder to ``hrl run`` at the repository's root and another to a chapter,
    which runs in ``book/``.
    """
    value = os.environ.get("HRL_DATA_DIR")
    if value is None:
        return Path(__file__).resolve().parents[2] / "data", None
    if not value.strip():
        return Path(), ("HRL_DATA_DIR is set but empty: unset it (the default is the "
                        "repository's data/) or give the folder of the results")
    path = Path(value).expanduser()
    if not path.is_absolute():
        return path, (f"HRL_DATA_DIR is {value!r}, a relative path, which each process would "
                      "take from its own folder (a chapter runs in book/): give it as an "
                      f"absolute path ({path.absolute()}, say)")
    if path.is_symlink() and not path.exists():
        return path, (f"HRL_DATA_DIR is {path}, a symbolic link to {os.readlink(path)}, which "
                      "does not exist: make that folder, or give another")
    if path.exists() and not path.is_dir():
        return path, f"HRL_DATA_DIR is {path}, which is not a folder: give the folder of results"
    return path, None


#: Where the cached results live: ``data/`` at the top of the repository, or ``$HRL_DATA_DIR``
#: (absolute); :data:`DATA_DIR_PROBLEM` says why not, where the variable is unusable.
DATA_DIR, DATA_DIR_PROBLEM = _data_dir()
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
    try:  # what parse_json refuses is never written: no NaN, no Infinity
        text = json.dumps(obj, indent=2, sort_keys=True, allow_nan=False) + "\n"
    except ValueError as err:
        raise ValueError(f"{path}: {err} (a value of not-a-number or infinity); JSON has none, "
                         "so give a finite number") from None
    atomic_write(path, lambda p: p.write_text(text))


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

    None where every seed is the current code's own. A certification by a sample (its first
    runs) is left out where one by every seed whole leads from the same code to the same; and
    where certifications into ``current`` reran every seed whole against the cache, they alone
    are used: the current code itself gave every cached row, whatever the chain before them.
    """
    made = {seed_identity(r) for r in manifest.get("seeds", {}).values()}
    if made <= {current}:
        return None
    reach = certified(manifest, current)
    used = [c for c in manifest.get("certifications", []) if c.get("to") in reach]
    last = [c for c in used if c.get("to") == current and not c.get("runs")
            and c.get("against", "cache") == "cache"]
    stale = {seed_key(k) for k, r in manifest.get("seeds", {}).items()
             if seed_identity(r) != current}
    if last and stale <= {int(s) for c in last for s in c.get("seeds", [])}:
        return last
    whole = {(c["from"], c["to"]) for c in used if not c.get("runs")}
    return [c for c in used if not c.get("runs") or (c["from"], c["to"]) not in whole]


def certified_by(c: dict, unit: str = "seed") -> str:
    """What a certification reran: "all 30 seeds whole", "2 of 12 seeds whole, the rest to run 5".

    ``unit``: "seed", or "unit" for a measurement's.
    """
    seeds, full = c.get("seeds") or [], c.get("seeds_in_full") or []
    if not c.get("runs"):
        return f"all {len(seeds)} {unit}s whole" if seeds else f"every {unit} whole"
    return f"{len(full)} of {len(seeds)} {unit}s whole, the rest to run {c['runs']}"


def provenance(manifest: dict, current: str, unit: str = "seed") -> str:
    """How a sound cache's seeds stand to the current code, in a few words for a reader.

    ``unit``: what its seeds are called (:func:`certified_by`).
    """
    used = certifications_used(manifest, current)
    if used is None:
        return "made by the current code"
    parts = []
    for c in used:
        how = ("as cached" if c.get("against", "cache") == "cache" else
               f"as the earlier code (commit {c.get('baseline_commit', '?')[:7]}) reruns them "
               f"on one machine ({c.get('machine', {}).get('cpu', '?')}; the cache was made on "
               f"{manifest.get('machine', {}).get('cpu', 'another')})")
        parts.append(f"by {certified_by(c, unit)}, rerun exactly {how} ({c.get('date', '?')[:10]})")
    return "certified for the current code " + "; ".join(parts)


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
    """Holds ``folder``'s lock, so that two runs never write one experiment's cache at once.

    The lock is a regular file in the folder, made if missing and never written to; a link or
    anything else in its place is refused (:func:`strange_entries`) rather than followed.
    """
    path = Path(folder) / LOCK
    try:
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK
                     | os.O_CLOEXEC, 0o644)
    except OSError as err:
        raise CacheError(f"{path} is {entry_kind(path)}, not a regular file ({err.strerror}): "
                         "the store never follows a link out of an experiment's folder; move "
                         "it away yourself and run again") from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise CacheError(f"{path} is {entry_kind(path)}, not a regular file; move it away "
                         "yourself and run again")
    with os.fdopen(fd, "a") as f:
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
    """The folder of experiment ``name`` (under ``$HRL_DATA_DIR`` unless ``data_dir``)."""
    if data_dir is None and DATA_DIR_PROBLEM:
        raise CacheError(DATA_DIR_PROBLEM)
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


class Unreadable(CacheError):
    """A cached file that its permissions keep from being read: not damage, so never set aside."""


def seed_path(folder: Path, seed: int) -> Path:
    """The seed file of ``seed`` in an experiment's folder."""
    return Path(folder) / SEEDS / f"{seed:03d}.npz"


#: The most a cached file is read to: ten times the largest the runner writes (a 3D seed's file,
#: about 2 MB, its rows, its manifest), so that a file swollen past it is refused unread.
MAX_FILE_BYTES = 256 * 2**20


def open_regular(path: Path, limit: int = MAX_FILE_BYTES):
    """``path`` opened for reading in binary, if it is a regular file of at most ``limit`` bytes.

    Never follows a symbolic link at the last step and never opens a named pipe or a device (the
    type is read with ``lstat`` before opening, and again from the opened file before a byte of
    it); a ``CacheError`` names the file and what it is otherwise (:func:`entry_kind`). A
    missing file raises ``FileNotFoundError``; one that cannot be read for its permissions,
    :class:`Unreadable`.
    """
    path = Path(path)
    kind = entry_kind(path)  # before opening: a pipe or a device is never opened at all
    if kind is None:
        raise FileNotFoundError(errno.ENOENT, "no such file", str(path))
    if kind != "file":
        raise CacheError(f"{path} is {said(kind)}; cached files are regular files")
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as err:
        if err.errno == errno.ENOENT:
            raise
        if err.errno in (errno.EACCES, errno.EPERM):
            raise Unreadable(f"{path} cannot be read ({err.strerror}): nothing is wrong with it "
                             "that a rerun would mend; give yourself read access to it and to "
                             "its folder (chmod u+r) and run again") from None
        kind = entry_kind(path)
        raise CacheError(f"{path} is {kind if kind != 'file' else 'unreadable'} "
                         f"({err.strerror}); cached files are regular files") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode) or info.st_size > limit:
        os.close(fd)
        what = (f"{info.st_size} bytes, more than the {limit} a cached file of its kind can be"
                if stat.S_ISREG(info.st_mode) else _kind(info.st_mode))
        raise CacheError(f"{path} is {what}; cached files are regular files, never read past "
                         "that size")
    os.set_blocking(fd, True)
    return os.fdopen(fd, "rb")


def read_bytes(path: Path, limit: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of a cached file, read through :func:`open_regular`."""
    with open_regular(path, limit) as f:
        return f.read(limit + 1)


def read_text(path: Path, limit: int = MAX_FILE_BYTES) -> str:
    """The text (UTF-8) of a cached file, read through :func:`open_regular`."""
    return read_bytes(path, limit).decode()


def sha256_file(path: Path, limit: int = MAX_FILE_BYTES) -> str:
    """SHA-256 of a regular file's bytes, read in blocks (:func:`open_regular`)."""
    digest = hashlib.sha256()
    with open_regular(path, limit) as f:
        for block in iter(lambda: f.read(2**20), b""):
            digest.update(block)
    return digest.hexdigest()


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISLNK, "a symbolic link"), (stat.S_ISDIR, "a folder"),
                       (stat.S_ISFIFO, "a named pipe"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "file" if stat.S_ISREG(mode) else "not a file"


def entry_kind(path: Path) -> str | None:
    """What ``path`` is, without following it: "file", "folder", or what else, or None if absent.

    A symbolic link is "a symbolic link (to TARGET)", whatever it points at.
    """
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return None
    except OSError as err:
        return f"unreadable ({err.strerror})"
    if stat.S_ISLNK(mode):
        try:
            return f"a symbolic link (to {os.readlink(path)})"
        except OSError:
            return "a symbolic link"
    return "folder" if stat.S_ISDIR(mode) else _kind(mode)


def shown(path) -> str:
    """A path as a message can print it: a name that is no UTF-8 shows its bytes escaped."""
    return os.fsencode(path).decode("utf-8", "backslashreplace")


def said(kind: str) -> str:
    """An :func:`entry_kind` for a sentence: "a folder", "a regular file", or as it is."""
    return {"folder": "a folder", "file": "a regular file"}.get(kind, kind)


#: The lock's file in an experiment's folder (:func:`exclusive`).
LOCK = ".lock"


def _entries() -> dict[str, str]:
    """The entries of an experiment's folder that the store reads or writes, each with its kind."""
    return {LOCK: "file", MANIFEST: "file", RUNS: "file", SEEDS: "folder", QUARANTINE: "folder",
            **{name: "file" for name in DERIVED}}


def strange_entries(folder: Path) -> dict[Path, str]:
    """The entries of an experiment's folder that the store would touch and are not as expected.

    The folder is the boundary: no link out of it is followed, and nothing but a regular file is
    opened. Each entry found with what it is: the folder itself, its lock, manifest, rows,
    derived tables, ``seeds/`` and ``quarantine/`` (a file or a folder as each should be, never a
    link), and each entry of ``seeds/`` (a regular file). Found with ``lstat`` alone: nothing is
    followed or opened. Empty where all is as the runner writes it.
    """
    folder = Path(folder)
    kind = entry_kind(folder)
    if kind not in (None, "folder"):
        return {folder: kind}
    found = {}
    for name, want in _entries().items():
        got = entry_kind(folder / name)
        if got not in (None, want):
            found[folder / name] = got
    if kind and entry_kind(folder / SEEDS) == "folder":
        try:
            inside = sorted((folder / SEEDS).iterdir())
        except OSError as err:
            return {**found, folder / SEEDS: f"unreadable ({err.strerror})"}
        for path in inside:
            got = entry_kind(path)
            if got != "file":
                found[path] = got
    return found


def _unmovable(folder: Path) -> tuple[Path, Path, Path]:
    """What a runner cannot set aside, as it needs them: the folder, its lock, its quarantine."""
    return Path(folder), Path(folder) / LOCK, Path(folder) / QUARANTINE


def _strange(folder: Path, path: Path, kind: str, rerun: str) -> str:
    """The problem of one strange entry, with its fix: the runner's, or the user's own."""
    want = ("folder" if path == Path(folder) or path.name in (SEEDS, QUARANTINE)
            and path.parent == Path(folder) else "regular file")
    unmovable = path in _unmovable(folder)
    fix = (f"move it away yourself (the runner needs it as a real {want}) and run again"
           if unmovable else f"the runner sets it aside, unopened: `{rerun}`")
    return (f"{path} is {said(kind)}, not a {want}: the store never follows a link out of an "
            f"experiment's folder nor opens anything but a regular file; {fix}")


def strange_problems(folder: Path, rerun: str) -> list[str]:
    """:func:`strange_entries` as problems for :func:`verify`, each with its fix."""
    return [_strange(folder, path, kind, rerun) for path, kind in strange_entries(folder).items()]


def unmovable_problem(folder: Path) -> str | None:
    """Where the folder itself, its lock or its quarantine is strange: the runner cannot go on.

    A runner that sets strange entries aside (:func:`set_aside_strange`) needs all three as it
    writes them; None where they are (or are still to be made).
    """
    folder = Path(folder)
    for path, kind in strange_entries(folder).items():
        if path in _unmovable(folder):
            return _strange(folder, path, kind, "")
    return None


def rows_digest(lines: list[str]) -> str:
    """SHA-256 of a seed's rows, as the lines of runs.csv that hold them."""
    return hashlib.sha256("".join(lines).encode()).hexdigest()


def csv_lines(frame: pd.DataFrame) -> tuple[str, list[str]]:
    """The header line and the row lines of ``frame`` exactly as runs.csv holds them."""
    lines = [line + "\n" for line in frame.to_csv(index=False, lineterminator="\n")
             .split("\n")[:-1]]
    return lines[0], lines[1:]


def split_rows(text: str) -> tuple[str, dict[int, list[str]], int]:
    """runs.csv's text as its header line, the row lines of each seed, and a count of the rest.

    Read with pandas, every field as the text it holds; each row is written back exactly as
    :func:`csv_lines` writes it (so its digest is that of the lines the runner wrote). The rest
    are lines that are not whole rows: cut, with the wrong number of fields, or without a seed.
    """
    if not text.strip():
        return "", {}, 0
    text = text.replace("\r\n", "\n")  # a checkout that turned line ends into CRLF: the values
    header = text.splitlines(keepends=True)[0]  # are the same (verify says it is rewritten)
    bad: list = []
    cut = not text.endswith("\n")
    try:
        frame = pd.read_csv(io.StringIO(text), dtype=str, na_filter=False, engine="python",
                            on_bad_lines=lambda fields: bad.append(fields))
    except (pd.errors.ParserError, pd.errors.EmptyDataError, ValueError):
        return header, {}, max(0, len(text.splitlines()) - 1)
    if not isinstance(frame.index, pd.RangeIndex):  # a field more than the header in every
        return header, {}, len(frame) + len(bad)  # row, which pandas takes as an index
    if cut and len(frame):
        frame = frame.iloc[:-1]
    plain = ~frame.apply(lambda column: column.str.contains(
        '["\x00-\x1f\x7f\x85\u2028\u2029]')).any(axis=1)
    whole = (frame.notna().all(axis=1) & frame.iloc[:, 0].str.fullmatch(_SEED.pattern)
             & plain)
    junk = len(bad) + int(cut) + int((~whole).sum())
    frame = frame[whole]
    physical = sum(1 for line in text.split("\n")[1:] if line.strip())
    junk = max(junk, physical - len(frame))  # lines the parser dropped unsaid (a huge field,
    # a quote never closed) are not whole rows either
    rows: dict[int, list[str]] = {}
    if len(frame):
        _, lines = csv_lines(frame)
        for seed, line in zip(frame.iloc[:, 0].astype(int), lines, strict=True):
            rows.setdefault(int(seed), []).append(line)
    return header, rows, junk


def table_text(header: str, rows: dict[int, list[str]]) -> str:
    """runs.csv as the runner writes it: the header and every seed's rows, by seed."""
    if not rows:
        return ""
    return header + "".join(line for s in sorted(rows) for line in rows[s])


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


#: The most digits a number in a manifest may have: SHA-256 digests are strings, sizes and times
#: have at most 12, so anything longer is damage (and Python refuses integers of 4,300 digits).
MAX_DIGITS = 30


class _BadJSON(ValueError):
    """What the JSON parser's hooks refuse: a duplicated key, a number too long, NaN."""


def _object(pairs: list[tuple[str, object]]) -> dict:
    out = {}
    for key, value in pairs:
        if key in out:
            raise _BadJSON(f"the key {key!r} appears twice in one object (which one holds "
                           "cannot be told)")
        out[key] = value
    return out


def _number(text: str, parse):
    if len(text) > MAX_DIGITS + 8:
        raise _BadJSON(f"a number of {len(text)} characters ({text[:12]}...), more than a "
                       f"manifest's numbers have ({MAX_DIGITS} digits)")
    return parse(text)


def _constant(name: str):
    raise _BadJSON(f"it holds {name}, which JSON does not have (the store never writes it)")


def parse_json(text: str):
    """JSON text as Python, refusing what :func:`json.loads` would read silently or crash on.

    A key twice in one object (the last would win), a number of more than :data:`MAX_DIGITS`
    digits, ``NaN`` or ``Infinity`` (Python's extensions to JSON), nesting deeper than the
    interpreter can follow: each a ``ValueError`` that says so.
    """
    try:
        return json.loads(text, object_pairs_hook=_object, parse_constant=_constant,
                          parse_int=lambda t: _number(t, int),
                          parse_float=lambda t: _number(t, float))
    except RecursionError:
        raise _BadJSON("its values are nested deeper than it can be read") from None


def config_problem(config: dict) -> str | None:
    """Why a manifest could not hold ``config`` (what :func:`parse_json` would refuse), or None.

    A number of more digits than a manifest's (:data:`MAX_DIGITS`) or one that JSON has not
    (NaN, infinity), checked before anything runs: a seed made under it could never be read
    back.
    """
    try:
        parse_json(json.dumps(config, allow_nan=False))
    except ValueError as err:
        return str(err).replace("it holds", "a value is")
    return None


def read_json(path: Path) -> dict:
    """A JSON file (:func:`parse_json`); a clear error names it if it cannot be read as JSON."""
    try:
        return parse_json(read_text(path))
    except (FileNotFoundError, CacheError):
        raise
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise CacheError(f"{path} cannot be read as JSON ({err})") from None


#: The largest seed: numpy's generators take any, but a seed past it is no experiment of ours.
MAX_SEED = 2**31 - 1
_SEED = re.compile(r"0|[1-9][0-9]{0,9}")


def seed_key(key) -> int | None:
    """The seed a manifest's key names ("0" to "2147483647", ASCII digits, no leading zero)."""
    if isinstance(key, str) and _SEED.fullmatch(key) and int(key) <= MAX_SEED:
        return int(key)
    return None


_TEXT = {"type": "string"}
_DIGEST = {"type": "string", "pattern": "^[0-9a-f]{64}$"}
_VERSIONS = {"type": "object", "additionalProperties": _TEXT}
_SEEDS = {"type": "array", "items": {"type": "integer", "minimum": 0, "maximum": 2**31 - 1}}
#: The schema every manifest is read against (JSON Schema, draft 2020-12): the fields the runner
#: writes, each of its type. A seed's record has its own (:data:`RECORD_SCHEMA`), so that one
#: malformed record costs that seed alone. A new field is validated by declaring it here.
MANIFEST_SCHEMA = {
    "type": "object",
    "required": ["seeds", "config"],
    "properties": {
        "seeds": {"type": "object"},
        "config": {"type": "object"},
        "columns": {"type": "array", "items": _TEXT, "uniqueItems": True,
                    "prefixItems": [{"const": "seed"}, {"const": "run"}], "minItems": 2},
        "certifications": {"type": "array", "items": {
            "type": "object", "required": ["from", "to"],
            "properties": {"from": _TEXT, "to": _TEXT, "date": _TEXT, "against": _TEXT,
                           "baseline_commit": _TEXT, "machine": {"type": "object"},
                           "runs": {"type": ["integer", "null"], "minimum": 1},
                           "seeds": _SEEDS, "seeds_in_full": _SEEDS}}},
        "identities": {"type": "object", "additionalProperties": _VERSIONS},
        "experiment": _TEXT, "description": _TEXT, "packages": _VERSIONS,
        "machine": {"type": "object"}, "updated": _TEXT, "sweep": _TEXT,
        "jobs": {"type": "integer", "minimum": 1}, "wall_seconds": {"type": "number"},
    },
}
#: The schema of one seed's record in a manifest's ``seeds``.
RECORD_SCHEMA = {
    "type": "object",
    "required": ["runs", "rows_sha256", "npz_sha256", "code"],
    "properties": {
        "runs": {"type": "integer", "minimum": 1},
        "rows_sha256": _DIGEST, "npz_sha256": _DIGEST,
        "npz_bytes": {"type": "integer", "minimum": 1, "maximum": MAX_FILE_BYTES},
        "code": {"type": "object", "anyOf": [
            {"required": ["identity"], "properties": {"identity": _TEXT}},
            {"required": ["source_sha256"], "properties": {"source_sha256": _TEXT}}]},
        "isa": {"type": ["string", "null"], "minLength": 1},
        "packages": _VERSIONS,
        "cpu": {"type": ["string", "null"]},
        "wall_seconds": {"type": "number", "minimum": 0},
    },
}
_WHAT = {"columns": "distinct names beginning with 'seed', 'run'",
         "certifications": "an object leading from one code identity to another ('from' and "
                           "'to')",
         "identities": "an object of module names and their digests",
         "code": "naming the code identity that made it",
         "rows_sha256": "a SHA-256 in hexadecimal", "npz_sha256": "a SHA-256 in hexadecimal",
         "runs": "a whole number >= 1",
         "npz_bytes": f"a size in bytes from 1 to {MAX_FILE_BYTES}",
         "isa": "the name of an instruction-set level",
         "packages": "an object of package names and their versions"}


def _json_type(value) -> str:
    return {dict: "an object", list: "an array", str: "a string", bool: "a boolean",
            type(None): "null"}.get(type(value), "a number")


@functools.cache
def _validator(which: str):
    import jsonschema

    schema = {"manifest": MANIFEST_SCHEMA, "record": RECORD_SCHEMA}[which]
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _schema_problem(value, which: str) -> tuple[list, str] | None:
    """Where ``value`` first breaks schema ``which`` (the path to the field) and what it is."""
    errors = sorted(_validator(which).iter_errors(value),
                    key=lambda e: (len(e.absolute_path), list(map(str, e.absolute_path))))
    if not errors:
        return None
    error = errors[0]
    if error.validator == "required":
        missing = next(f for f in error.validator_value if f not in error.instance)
        return list(error.absolute_path), f"has no field {missing!r}"
    return list(error.absolute_path), _json_type(error.instance)


def manifest_problem(manifest, path: Path) -> str | None:
    """What makes a manifest unusable as a whole, naming the file and the field; None if sound.

    Checked against :data:`MANIFEST_SCHEMA`; a seed's own record is checked by
    :func:`record_problem`.
    """
    found = _schema_problem(manifest, "manifest")
    if found is None:
        return None
    where, what = found
    if not where:
        return (f"{path} {what}" if what.startswith("has no field")
                else f"{path} holds {what}, not an object of fields")
    field, what = where[0], _WHAT.get(where[0], "of its type")
    if len(where) > 1 and field != "columns":
        item = f"item {where[1]}" if isinstance(where[1], int) else f"key {where[1]!r}"
        return f"{path}: field {field!r}, {item}, is not {what}"
    value = manifest[field]
    shown = f"{value!r}" if field == "columns" and isinstance(value, list) else _json_type(value)
    return f"{path}: field {field!r} is {shown}, not {what}"


def record_problem(key, record) -> str | None:
    """What is malformed in the record of seed ``key`` in a manifest's ``seeds``; None if sound."""
    if seed_key(key) is None:
        return (f"its key {key!r} is not a seed number (0 to {MAX_SEED} in ASCII digits, "
                "without leading zeros)")
    found = _schema_problem(record, "record")
    if found is None:
        return None
    where, what = found
    if what.startswith("has no field"):
        return f"its field {what.split()[-1]} is missing"
    if not where:
        return f"its record is {what}, not an object"
    field = where[0]
    value = record.get(field)
    return (f"its field {field!r} is {value!r}, not {_WHAT.get(field, 'of its type')}"
            if not isinstance(value, (dict, list)) else
            f"its field {field!r} is not {_WHAT.get(field, 'of its type')}")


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
                             capture_output=True, check=False, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return None
    if got.returncode != 0 or len(got.stdout) > MAX_FILE_BYTES:
        return None
    try:  # read as the working copy's is (parse_json): a damaged commit is no better
        manifest = parse_json(got.stdout.decode())
    except (UnicodeDecodeError, ValueError):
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
            while os.path.lexists(self.path):
                self.path, n = base.with_name(f"{stamp}-{n}"), n + 1
            self.path.mkdir(parents=True)
        relative = Path(path).relative_to(self.folder)
        dest = self.path / relative
        dest.parent.mkdir(parents=True, exist_ok=True)
        if move:
            os.replace(path, dest)
        else:
            shutil.copy2(path, dest)
        with open(self.path / "WHY.txt", "a", errors="backslashreplace") as f:
            f.write(f"{shown(relative)}: {why}\n")
        return dest


def set_aside_strange(folder: Path, quarantine: Quarantine) -> dict[Path, str]:
    """Moves each :func:`strange_entries` entry into ``quarantine``, unopened; returns them.

    A link is moved as a link (what it points at is not touched), a pipe or a folder as the
    entry it is. The folder itself, its lock and its quarantine cannot be moved by the runner
    that needs them: a ``CacheError`` names them first.
    """
    problem = unmovable_problem(folder)
    if problem:
        raise CacheError(problem)
    strange = strange_entries(folder)
    for path, kind in strange.items():
        quarantine.keep(path, f"it is {said(kind)}, not what the store writes there, and was not "
                              "opened")
    return strange


#: The name :func:`atomic_write` gives a temporary file: ``.NAME.XXXXXXXX.tmp``, NAME one of the
#: files the store writes (tempfile's eight random characters); no other file is removed.
TEMPORARY = re.compile(r"\.(manifest\.json|runs\.csv|subgoals\.csv|[0-9]{3,10}\.npz)"
                       r"\.[a-z0-9_]{8}\.tmp")


def remove_temporary(folder: Path) -> list[Path]:
    """Removes the temporary files that an interrupted atomic write left; returns them.

    Only regular files in the folder and in ``seeds/`` as real folders (:func:`entry_kind`).
    """
    found = [p for d in (Path(folder), Path(folder) / SEEDS) if entry_kind(d) == "folder"
             for p in d.glob(".*.tmp") if TEMPORARY.fullmatch(p.name)
             and entry_kind(p) == "file"]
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
    elif record.get("runs") is not None and int(record["runs"]) != runs:
        return (f"{MANIFEST} records {record['runs']} runs for it, not the {runs} each seed of "
                "the experiment has")
    runs_of = sorted(-1 if run is None else run
                     for run in (seed_key((line.split(",", 2) + [""])[1]) for line in lines))
    if len(lines) < runs:
        return f"{RUNS} holds {len(lines)} of its {runs} runs"
    if runs_of != list(range(runs)):
        return f"{RUNS} holds {len(lines)} rows for its {runs} runs (duplicated or foreign rows)"
    if rows_digest(lines) != record.get("rows_sha256"):
        return f"its rows in {RUNS} differ from those the manifest vouches for"
    return seed_file_problem(folder, seed, record)


def seed_file_problem(folder: Path, seed: int, record: dict) -> str | None:
    """What is wrong with a seed's file, by the manifest's record of it, or None if it checks out.

    It must be a regular file (never followed if a link, never opened if anything else), of the
    record's size where the record gives it (``npz_bytes``), with the record's checksum, and hold
    plain arrays alone (:func:`arrays_problem`), its derived tables as they must be.
    """
    for part in (Path(folder), Path(folder) / SEEDS):
        kind = entry_kind(part)
        if kind not in (None, "folder"):
            return f"{part} is {said(kind)}, not a folder"
    path = seed_path(folder, seed)
    kind = entry_kind(path)
    if kind is None:
        return f"{SEEDS}/{path.name} is missing"
    if kind != "file":
        return f"{SEEDS}/{path.name} is {said(kind)}, not a regular file"
    size = record.get("npz_bytes")
    try:
        found = os.lstat(path).st_size
        if size is not None and found != size:
            return (f"{SEEDS}/{path.name} is damaged ({found} bytes, not the "
                    f"{size} the manifest records; it was not read)")
        digest = sha256_file(path, size or MAX_FILE_BYTES)
    except (OSError, CacheError) as err:
        return f"{SEEDS}/{path.name} cannot be read ({err})"
    if digest != record.get("npz_sha256"):
        return f"{SEEDS}/{path.name} is damaged (its checksum differs from the manifest's)"
    problem = arrays_problem(path, record.get("npz_bytes") or MAX_FILE_BYTES)
    if problem:
        return f"{SEEDS}/{path.name} {problem}"
    for key in DERIVED.values():
        try:
            _derived_rows(path, seed, key)
        except _NotTable as err:
            return f"{SEEDS}/{path.name} {err}"
        except CacheError as err:
            return str(err)
    return None


#: The most a seed file's arrays may hold unpacked (ours hold at most 8 MiB): an archive whose
#: members say they unpack to more is refused before any is read (a zip bomb).
MAX_ARRAY_BYTES = 2**30


def _members(archive):
    """Each member of a seed file's archive as (key, zip entry, shape, dtype), from headers alone.

    A ``CacheError`` (a phrase to follow the file's name) says what is not plain arrays: a
    member that is no ``.npy`` (or of a format this reader does not know), an object array
    (which loading would unpickle), members that unpack to more than :data:`MAX_ARRAY_BYTES`, a
    header promising more data than its member holds.
    """
    import math

    readers = {(1, 0): np.lib.format.read_array_header_1_0,
               (2, 0): np.lib.format.read_array_header_2_0}
    import zipfile

    infos = archive.infolist()
    names = [info.filename for info in infos]
    if len(set(names)) < len(names):
        twice = sorted({n for n in names if names.count(n) > 1})
        raise CacheError(f"holds {_cut(', '.join(twice))} twice (which one holds cannot be told)")
    total = sum(info.file_size for info in infos)
    if total > MAX_ARRAY_BYTES:
        raise CacheError(f"would unpack to {total} bytes, more than "
                         f"the {MAX_ARRAY_BYTES} a seed file may hold")
    found = []
    for info in infos:
        name = _cut(info.filename)
        if not name.endswith(".npy"):
            raise CacheError(f"holds {name!r}, which is no array (.npy)")
        if info.flag_bits & 1 or info.compress_type not in (zipfile.ZIP_STORED,
                                                            zipfile.ZIP_DEFLATED):
            raise CacheError(f"holds {name} encrypted or compressed otherwise than the store "
                             "writes (stored or deflated)")
        with archive.open(info) as member:
            version = np.lib.format.read_magic(member)
            if version not in readers:
                raise CacheError(f"holds {name} (an .npy format "
                                 f"{version[0]}.{version[1]}, which the store does not read)")
            shape, _, dtype = readers[version](member)
            if dtype.hasobject:
                raise CacheError(f"holds an object array ({name}), which loading "
                                 "would unpickle and the store never loads")
            elements = math.prod(shape)
            if (any(d < 0 for d in shape) or elements * max(dtype.itemsize, 1)
                    > max(info.file_size, 1)):  # an item of 0 bytes still counts one
                raise CacheError(f"holds {name}, whose header promises an array of shape "
                                 f"{_cut(str(shape))}, not what its {info.file_size} bytes "
                                 "can hold")
        found.append((name[:-4], info, shape, dtype))
    return found


def _cut(text: str, most: int = 80) -> str:
    """``text`` for a message: at most ``most`` characters (a forged name or shape can be MBs)."""
    return text if len(text) <= most else text[:most] + f"... ({len(text)} characters)"


def arrays_problem(path: Path, limit: int = MAX_FILE_BYTES) -> str | None:
    """What keeps a seed file from being read as plain arrays (:func:`_members`), or None."""
    import zipfile

    try:
        with open_regular(path, limit) as f, zipfile.ZipFile(f) as archive:
            _members(archive)
    except CacheError as err:
        return str(err)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, RuntimeError,
            NotImplementedError) as err:
        return f"is no archive of arrays ({_cut(str(err), 200)})"
    return None


def read_arrays(path: Path, limit: int = MAX_FILE_BYTES, keys=None) -> dict[str, np.ndarray]:
    """The arrays of a seed file (those of ``keys`` alone if given), read without unpickling.

    A regular file (:func:`open_regular`) of plain arrays within bounds (:func:`_members`); a
    ``CacheError`` names what is wrong.
    """
    import zipfile

    try:
        with open_regular(path, limit) as f, zipfile.ZipFile(f) as archive:
            out = {}
            for key, info, _, _ in _members(archive):
                if keys is not None and key not in keys:
                    continue
                with archive.open(info) as member:
                    out[key] = np.lib.format.read_array(member, allow_pickle=False)
            return out
    except FileNotFoundError:
        raise
    except CacheError as err:
        raise CacheError(f"{shown(path)} {err}") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, RuntimeError,
            NotImplementedError) as err:
        raise CacheError(f"{shown(path)} cannot be read as arrays ({type(err).__name__}: "
                         f"{_cut(str(err), 200)})") from None


#: Tables derived from the seed files, for reading: file name → the array key; the array's
#: columns after ``run`` are named in the array ``KEY_columns``. ``subgoals.csv``: every
#: sub-goal discovery made (chapters 4), by seed and run, and where it is.
DERIVED = {"subgoals.csv": "subgoals"}


class _NotTable(CacheError):
    """A seed file's derived table that is not one (said without the file's name)."""


def _derived_rows(path: Path, seed: int, key: str) -> tuple[tuple[str, ...], list[str]] | None:
    """A seed file's rows of the derived table ``key`` and its columns; None if it has none.

    The table must be a 2-D array of finite numbers, a run and one value for each of the names
    in ``KEY_columns`` (an array of text); anything else is a ``_NotTable``.
    """
    arrays = read_arrays(path, keys=(key, f"{key}_columns"))
    if key not in arrays:
        return None
    table, names = arrays[key], arrays.get(f"{key}_columns")
    numbers = table.ndim == 2 and table.dtype.kind in "iuf" and np.isfinite(table).all()
    named = names is not None and names.ndim == 1 and names.dtype.kind == "U"
    if not (numbers and named and table.shape[1] == len(names) + 1):
        raise _NotTable(f"holds a {key!r} that is no table of finite numbers, a run and one "
                        f"value for each name of {key}_columns")
    columns = ("run", *(str(c) for c in names))
    rows = [",".join([str(seed), str(int(row[0])), *(repr(float(v)) for v in row[1:])]) + "\n"
            for row in table]
    return columns, rows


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
            try:
                made = _derived_rows(path, seed, key)
            except _NotTable as err:
                raise CacheError(f"{shown(path)} {err}") from None
            if made is not None:
                found = True
                columns, more = made
                rows.extend(more)
        if found:
            out[name] = ",".join(("seed", *columns)) + "\n" + "".join(rows)
    return out


def derived_to_write(folder: Path, seeds) -> dict[str, str]:
    """The derived tables (:func:`derived_tables`) whose files do not hold their text yet."""
    out = {}
    for name, text in derived_tables(folder, seeds).items():
        path = Path(folder) / name
        try:
            same = path.exists() and read_text(path) == text
        except (OSError, UnicodeDecodeError, CacheError):  # derived: made again
            same = False
        if not same:
            out[name] = text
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
    strange = strange_problems(folder, rerun)
    if strange:
        return strange
    if not (folder / MANIFEST).exists():
        return [f"{folder}: no cached results; make them with `{rerun}`"]
    try:
        manifest = read_manifest(folder / MANIFEST)
    except Unreadable as err:
        return [str(err)]
    except CacheError as err:
        return [f"{err}; the runner rebuilds it from what checks out and sets the rest aside: "
                f"`{rerun}`"]
    if manifest.get("experiment", name) != name:
        return [f"{folder / MANIFEST}: field 'experiment' is {manifest['experiment']!r}, not "
                f"{name!r}: the folder holds another experiment's results"]
    added = config_additions(manifest.get("config"), experiment.config())
    if added is None:
        return [f"{folder / MANIFEST}: made with another configuration of {name} than the "
                f"registry's; remake it with `{fresh}`"]
    problems = []
    current = identity.identity(experiment)
    stale = stale_seeds(manifest, current)
    if stale and code:  # one line, and one fix, for other code and the fields added with it
        problems.append(stale_problem(experiment, folder, stale, current, data_dir)
                        + (f" (the rerun records the fields its configuration gained since: "
                           f"{_fields(added)})" if added else ""))
    elif added and code:
        problems.append(additions_problem(experiment, folder, added, data_dir))
    declared = set(range(experiment.seeds))
    malformed = {k: record_problem(k, r) for k, r in manifest["seeds"].items()}
    for key, problem in malformed.items():
        if problem and seed_key(key) is None:
            problems.append(f"{folder / MANIFEST}: field 'seeds': {problem}; the runner sets it "
                            f"aside: `{rerun}`")
    listed = {seed_key(k) for k in manifest["seeds"] if seed_key(k) is not None}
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
        text = read_text(folder / RUNS)
    except FileNotFoundError:
        if listed:  # one line, not one per seed
            return [*problems, f"{folder / RUNS} is missing, so none of the "
                               f"{len(listed)} seeds the manifest lists can be checked; "
                               f"{_restore(folder / RUNS)}, or the runner runs them again: "
                               f"`{rerun}`"]
        text = ""
    except Unreadable as err:
        return [*problems, str(err)]
    except (OSError, UnicodeDecodeError, CacheError) as err:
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
            fix = "runs it again" if seed in declared else "sets it aside"
            problems.append(f"{folder}: seed {seed}: {problem}; the runner {fix}: `{rerun}`")
    vouched = {seed_path(folder, seed) for seed in listed}
    for path in stray_seed_files(folder, vouched):
        problems.append(f"{shown(path)}: no record of {MANIFEST} vouches for it; the runner sets "
                        f"it aside: `{rerun}`")
    if not problems and text != table_text(",".join(manifest.get("columns", [])) + "\n", rows):
        problems.append(f"{folder / RUNS} holds the rows the manifest vouches for, but not as "
                        "the runner writes them (line ends, quotes or the order of its seeds "
                        f"differ); the runner rewrites it, its values unchanged: `{rerun}`")
    if not problems:
        for name in derived_to_write(folder, listed):
            problems.append(f"{folder / name} differs from the seed files it is made from; "
                            f"the runner rewrites it: `{rerun}`")
    return problems


def stray_seed_files(folder: Path, vouched) -> list[Path]:
    """The seed files (``seeds/*.npz``) in ``folder`` that are not among ``vouched``.

    What the runner sets aside as no record of the manifest vouches for them.
    """
    if entry_kind(Path(folder) / SEEDS) != "folder":
        return []
    vouched = set(vouched)
    return [p for p in sorted((Path(folder) / SEEDS).glob("*.npz")) if p not in vouched]


def columns_mismatch(folder: Path, manifest: dict, header: str) -> str | None:
    """The refusal when runs.csv's header and the manifest's columns disagree, else None.

    The rows' checksums do not cover either, so nothing tells which of the two was changed:
    neither is rewritten from the other.
    """
    columns = manifest.get("columns")
    found = header.rstrip("\n")
    if columns is None or not found or next(csv.reader([found])) == columns:
        return None  # read as CSV: quoted names are the same columns (verify says the form)
    shown = found.replace(",", ", ")
    if not found.isprintable():  # a byte-order mark, say: two lists that would print alike
        shown = f"{ascii(found)}, which holds characters that do not print"
    return (f"{folder / MANIFEST}: field 'columns' ({', '.join(columns)}) is not the header of "
            f"{RUNS} ({shown}); one of the two was changed and nothing tells "
            f"which: {_restore(folder)}, or set the folder aside and make it again")


def _restore(path: Path) -> str:
    """How to restore ``path``: by git where it lies in this repository, else from a copy."""
    try:
        Path(path).resolve().relative_to(PACKAGE_DIR.parent)
    except ValueError:
        return "restore it from a copy"
    return f"restore it (`git checkout -- {shlex.quote(str(path))}`, or from a copy)"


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
    listed = {seed_key(str(k)) for k in manifest["seeds"] if seed_key(str(k)) is not None}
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


def config_additions(cached, current, path: str = "") -> dict | None:
    """The fields ``current`` adds to the ``cached`` configuration, where it only adds.

    By dotted path, each with its value: ``{"agent.ties": "random"}`` where the library gained a
    field since the cache was made; ``{}`` where the two are equal; None where a field of
    ``cached`` changed or went, which no rerun can vouch for.
    """
    if isinstance(cached, dict) and isinstance(current, dict):
        added = {}
        for key, value in cached.items():
            inner = (config_additions(value, current[key], f"{path}{key}.")
                     if key in current else None)
            if inner is None:
                return None
            added.update(inner)
        added.update({f"{path}{k}": v for k, v in current.items() if k not in cached})
        return added
    if isinstance(cached, list) and isinstance(current, list) and len(cached) == len(current):
        added = {}
        for i, (a, b) in enumerate(zip(cached, current, strict=True)):
            inner = config_additions(a, b, f"{path.rstrip('.')}[{i}].")
            if inner is None:
                return None
            added.update(inner)
        return added
    return {} if cached == current else None


def _fields(added: dict) -> str:
    return ", ".join(f"{k} = {v!r}" for k, v in sorted(added.items()))


def additions_problem(job, folder: Path, added: dict, data_dir: Path | None = None) -> str:
    """The problem of a cache made before its configuration gained the fields ``added``."""
    fields = _fields(added)
    it = "it" if len(added) == 1 else "them"
    return (f"{folder}: made before its configuration gained {fields}: "
            f"`{_command(job.name, data_dir, verb='recertify')}` reruns its seeds with {it} "
            f"and records {it} if every row comes out the same, or remake them with "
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
        problem = seed_file_problem(folder, seed, record)
        if problem:
            raise CacheError(f"{folder}: seed {seed}: {problem}; the runner repairs it: "
                             f"`{rerun}`")
        manifest = load_manifest(experiment.name, data_dir)
        current = identity.identity(experiment)
        if seed_identity(record) not in certified(manifest, current):
            raise CacheError(stale_problem(experiment, folder, {seed: seed_identity(record)},
                                           current, data_dir))
        if data_dir is None:
            _LOADED[experiment.name] = None
    try:
        return read_arrays(path)
    except FileNotFoundError:
        raise CacheError(f"no cached arrays at {path}") from None
    except CacheError as err:
        raise CacheError(f"{err}; the runner repairs it: `{rerun}`") from None
