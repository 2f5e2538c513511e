"""The cache's files on disk: where they lie, read within bounds, written atomically, locked.

Layout of ``data/NAME/``:

- ``runs.csv``: one row per seed and run (``seed``, ``run``, then the job's own columns: steps,
  times, what the agent did; a measurement's unit, as many rows as it gives).
- ``seeds/NNN.npz``: per seed, what the figures need beyond the table (policy maps, the first
  runs' trajectories, the sub-goals found).
- ``manifest.json``: what made them and their checksums (:mod:`hrl.engine.manifests`).

Every read is of a regular file, within a size bound, never through a link out of the folder
(:func:`open_regular`); every write replaces its file atomically (:func:`atomic_write`); JSON is
parsed strictly (:func:`parse_json`) and arrays are read without unpickling (:func:`read_arrays`).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
import shlex
import stat
import tempfile
from datetime import UTC, datetime
from pathlib import Path

import numpy as np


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


def restore_hint(path: Path) -> str:
    """How to restore ``path``: by git where it lies in this repository, else from a copy."""
    try:
        Path(path).resolve().relative_to(PACKAGE_DIR.parent)
    except ValueError:
        return "restore it from a copy"
    return f"restore it (`git checkout -- {shlex.quote(str(path))}`, or from a copy)"
