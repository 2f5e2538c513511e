"""What cannot be vouched for: set aside in the folder's quarantine, never deleted; archives.

Entries a cache folder should not hold (links, devices, strangers) are set aside unopened
(:func:`set_aside_strange`); files left by an interrupted write are removed
(:func:`remove_temporary`). An archive of earlier code's results is checked against its own
manifest only (:func:`verify_archive`).
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
from datetime import UTC, datetime
from pathlib import Path

from hrl.engine import disk, manifests, seedfiles

#: Folders of results kept as evidence of earlier code (their README says how they were made):
#: read-only to the runner, and checked against their own manifests, not against the current
#: registry and code (:func:`verify_archive`).
ARCHIVES = (disk.PREVIOUS_CORE_DIR,)


def _entries() -> dict[str, str]:
    """The entries of an experiment's folder that the store reads or writes, each with its kind."""
    return {disk.LOCK: "file", disk.MANIFEST: "file", disk.RUNS: "file", disk.SEEDS: "folder",
            QUARANTINE: "folder", **{name: "file" for name in seedfiles.DERIVED}}


def strange_entries(folder: Path) -> dict[Path, str]:
    """The entries of an experiment's folder that the store would touch and are not as expected.

    The folder is the boundary: no link out of it is followed, and nothing but a regular file is
    opened. Each entry found with what it is: the folder itself, its lock, manifest, rows,
    derived tables, ``seeds/`` and ``quarantine/`` (a file or a folder as each should be, never a
    link), and each entry of ``seeds/`` (a regular file). Found with ``lstat`` alone: nothing is
    followed or opened. Empty where all is as the runner writes it.
    """
    folder = Path(folder)
    kind = disk.entry_kind(folder)
    if kind not in (None, "folder"):
        return {folder: kind}
    found = {}
    for name, want in _entries().items():
        got = disk.entry_kind(folder / name)
        if got not in (None, want):
            found[folder / name] = got
    if kind and disk.entry_kind(folder / disk.SEEDS) == "folder":
        try:
            inside = sorted((folder / disk.SEEDS).iterdir())
        except OSError as err:
            return {**found, folder / disk.SEEDS: f"unreadable ({err.strerror})"}
        for path in inside:
            got = disk.entry_kind(path)
            if got != "file":
                found[path] = got
    return found


def _unmovable(folder: Path) -> tuple[Path, Path, Path]:
    """What a runner cannot set aside, as it needs them: the folder, its lock, its quarantine."""
    return Path(folder), Path(folder) / disk.LOCK, Path(folder) / QUARANTINE


def _strange(folder: Path, path: Path, kind: str, rerun: str) -> str:
    """The problem of one strange entry, with its fix: the runner's, or the user's own."""
    want = ("folder" if path == Path(folder) or path.name in (disk.SEEDS, QUARANTINE)
            and path.parent == Path(folder) else "regular file")
    unmovable = path in _unmovable(folder)
    fix = (f"move it away yourself (the runner needs it as a real {want}) and run again"
           if unmovable else f"the runner sets it aside, unopened: `{rerun}`")
    return (f"{path} is {disk.said(kind)}, not a {want}: the store never follows a link out of an "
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
            f.write(f"{disk.shown(relative)}: {why}\n")
        return dest


def set_aside_strange(folder: Path, quarantine: Quarantine) -> dict[Path, str]:
    """Moves each :func:`strange_entries` entry into ``quarantine``, unopened; returns them.

    A link is moved as a link (what it points at is not touched), a pipe or a folder as the
    entry it is. The folder itself, its lock and its quarantine cannot be moved by the runner
    that needs them: a ``CacheError`` names them first.
    """
    problem = unmovable_problem(folder)
    if problem:
        raise disk.CacheError(problem)
    strange = strange_entries(folder)
    for path, kind in strange.items():
        quarantine.keep(path, f"it is {disk.said(kind)}, not what the store writes there, and "
                              "was not opened")
    return strange


#: The name :func:`atomic_write` gives a temporary file: ``.NAME.XXXXXXXX.tmp``, NAME one of the
#: files the store writes (tempfile's eight random characters); no other file is removed.
TEMPORARY = re.compile(r"\.(manifest\.json|runs\.csv|subgoals\.csv|[0-9]{3,10}\.npz)"
                       r"\.[a-z0-9_]{8}\.tmp")


def remove_temporary(folder: Path) -> list[Path]:
    """Removes the temporary files that an interrupted atomic write left; returns them.

    Only regular files in the folder and in ``seeds/`` as real folders (:func:`entry_kind`).
    """
    found = [p for d in (Path(folder), Path(folder) / disk.SEEDS) if disk.entry_kind(d) == "folder"
             for p in d.glob(".*.tmp") if TEMPORARY.fullmatch(p.name)
             and disk.entry_kind(p) == "file"]
    for p in found:
        p.unlink(missing_ok=True)
    return found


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
        manifest = disk.read_json(folder / disk.MANIFEST)
    except FileNotFoundError:
        return [f"{folder}: the archive has no {disk.MANIFEST}; {fix}"]
    except disk.CacheError as err:
        return [f"{err}; {fix}"]
    if not (isinstance(manifest, dict) and isinstance(manifest.get("seeds"), dict)
            and isinstance(manifest.get("config"), dict)):
        return [f"{folder / disk.MANIFEST}: not an archive's manifest (no 'seeds' and "
                f"'config'); {fix}"]
    config = manifest["config"]
    seeds, runs = config.get("seeds"), config.get("runs")
    listed = {manifests.seed_key(str(k)) for k in manifest["seeds"]} - {None}
    problems = []
    if isinstance(seeds, int) and listed != set(range(seeds)):
        problems.append(f"{folder / disk.MANIFEST}: lists {len(listed)} seeds, not the "
                        f"0-{seeds - 1} its configuration declares; {fix}")
    try:
        header, rows, junk = seedfiles.split_rows((folder / disk.RUNS).read_text())
    except (OSError, UnicodeDecodeError) as err:
        return [*problems, f"{folder / disk.RUNS} cannot be read ({err}); {fix}"]
    if junk or set(rows) != listed:
        problems.append(f"{folder / disk.RUNS}: holds {junk} lines that are not whole rows and "
                        f"rows of {manifests.seeds_named(rows) if rows else 'no seed'}, not of the "
                        f"manifest's {manifests.seed_ranges(listed)} alone; {fix}")
    for seed in sorted(set(rows) & listed):
        got = sorted(int(line.split(",", 2)[1]) for line in rows[seed])
        if isinstance(runs, int) and got != list(range(runs)):
            problems.append(f"{folder / disk.RUNS}: seed {seed} holds {len(got)} rows, not each of "
                            f"its {runs} runs once; {fix}")
    return problems


def archived(folder: Path) -> bool:
    """Whether ``folder`` lies in an archive of earlier code's results (:data:`ARCHIVES`)."""
    return any(Path(folder).resolve().is_relative_to(a.resolve()) for a in ARCHIVES)
