"""The cache writer: a folder's manifest read or rebuilt, repaired, and each finished seed written.

The runner holds the folder's lock (:func:`hrl.engine.disk.exclusive`) while these run; every
file is written atomically, and what cannot be vouched for is set aside in the folder's
quarantine, never deleted.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from hrl.engine import disk, machines, manifests, quarantines, seedfiles


def _say(text: str) -> None:
    print(f"hrl: {text}", file=sys.stderr)


def read_manifest(folder: Path, quarantine: quarantines.Quarantine) -> dict | None:
    """The folder's manifest, rebuilt from the last commit's if damaged; None if there is none."""
    path = folder / disk.MANIFEST
    if not path.exists():
        return None
    try:
        return manifests.read_manifest(path)
    except disk.Unreadable:  # its permissions, not damage: nothing is set aside
        raise
    except disk.CacheError as err:
        committed = manifests.committed_manifest(path)
        kept = quarantine.keep(path, f"damaged: {err}", move=committed is None)
        if committed is not None:
            _say(f"{err}: rebuilt from the last commit's manifest, keeping the seeds whose rows "
                 f"and files still check out; the damaged file is set aside as {kept}")
            return committed
        _say(f"{err}: no committed manifest to rebuild it from, so nothing in {folder} can be "
             f"vouched for; the damaged file is set aside as {kept}, and the seeds run again")
        return None


def repair(experiment, folder, manifest, lines, junk, quarantine, remake) -> set[int]:
    """Takes out of ``manifest`` and ``lines`` what cannot be vouched for; returns seeds to rerun.

    Those are the declared seeds among them (one beyond the declared is set aside alone).

    Malformed records, seeds whose rows or file do not check out, and the seeds in ``remake``
    lose their records, their rows and (set aside) their seed files; rows and seed files that no
    record vouches for are set aside too.
    """
    runs_path = folder / disk.RUNS
    if junk:
        _say(f"{runs_path}: {junk} lines are not whole rows; they are set aside")
    damaged = set()
    for key in sorted(manifest["seeds"], key=lambda k: (manifests.seed_key(k) is None,
                                                         manifests.seed_key(k) or 0, k)):
        record = manifest["seeds"][key]
        seed = manifests.seed_key(key)
        if seed in remake:
            problem = None
        else:
            problem = seedfiles.seed_problem(folder, seed, record, lines.get(seed),
                                         experiment.runs) if seed is not None else \
                manifests.record_problem(key, record)
            if problem is None:
                continue
        if not quarantine.path or not (quarantine.path / disk.MANIFEST).exists():
            quarantine.keep(folder / disk.MANIFEST, "the manifest as it was before the "
                            "records below were taken out of it", move=False)
        del manifest["seeds"][key]
        if seed is None:
            _say(f"{folder / disk.MANIFEST}: field 'seeds': {problem}; its record is set aside")
            continue
        lines.pop(seed, None)
        path = disk.seed_path(folder, seed)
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
    for path in seedfiles.stray_seed_files(folder, {disk.seed_path(folder, s) for s in vouched}):
        quarantine.keep(path, "no record of the manifest vouches for it")
    return damaged


class Writer:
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
            raise disk.CacheError(f"{self.folder} was removed while this run wrote to it; "
                                   "stopped, and nothing more written: run the same `hrl run` "
                                   "again")

    def table_text(self) -> str:
        """runs.csv as it should read: the header and every kept seed's rows, by seed."""
        return seedfiles.table_text(self.header, self.lines)

    def write_table(self) -> None:
        """Writes runs.csv as :meth:`table_text` says."""
        self._check_folder()
        text = self.table_text()
        disk.atomic_write(self.folder / disk.RUNS, lambda p: p.write_text(text))

    def write_derived(self) -> None:
        """Writes the tables derived from the finished seeds' files (subgoals.csv)."""
        self._check_folder()
        seeds = [int(s) for s in self.manifest["seeds"]]
        for name, text in seedfiles.derived_to_write(self.folder, seeds).items():
            disk.atomic_write(self.folder / name, lambda p, text=text: p.write_text(text))

    def write_manifest(self) -> None:
        """Writes the manifest, unless it would say what the file says (``updated`` aside)."""
        self._check_folder()
        m = self.manifest
        m["seeds"] = dict(sorted(m["seeds"].items(), key=lambda kv: int(kv[0])))
        m["wall_seconds"] = round(sum(s.get("wall_seconds", 0.0) for s in m["seeds"].values()), 3)
        path = self.folder / disk.MANIFEST
        try:
            old = json.loads(disk.read_text(path))
        except (OSError, ValueError):
            old = None
        if isinstance(old, dict) and ({k: v for k, v in old.items() if k != "updated"}
                                      == {k: v for k, v in m.items() if k != "updated"}):
            m["updated"] = old.get("updated")
            return
        m["updated"] = disk.now()
        disk.write_json(path, m)

    def add(self, seed, rows, arrays, wall, load, cpu_seconds, cpu, isa=None,
            packages=None) -> None:
        """Writes a finished unit: its seed file, its rows, and its record in the manifest.

        The record names where it ran: ``cpu``, ``isa`` (its level) and ``packages`` (the
        versions), each as the process that ran it said (a cluster's worker, its own).
        """
        self._check_folder()
        columns = self.manifest.get("columns")
        if columns is not None and self.manifest["seeds"] and list(rows.columns) != columns:
            raise disk.CacheError(f"seed {seed} gives the columns {list(rows.columns)}, not the "
                                   f"{columns} of the seeds cached in {self.folder}; nothing of "
                                   "it written")
        path = disk.seed_path(self.folder, seed)
        disk.write_npz(path, **arrays)
        header, lines = seedfiles.csv_lines(rows)
        self.header, self.lines[seed] = header, lines
        self.write_table()
        self.manifest["columns"] = list(rows.columns)
        here = machines.machine()  # this process's: the manifest's machine (workers have theirs)
        versions = machines.package_versions()
        made_on = self.manifest.get("machine", {}).get("cpu")
        made_with = self.manifest.get("packages")
        for record in self.manifest["seeds"].values():  # before the manifest's machine changes
            record.setdefault("cpu", made_on)
            if manifests.versions_like(made_with):
                record.setdefault("packages", dict(made_with))
            # no "isa": a record made before they held it says nothing of its level
        record = {"runs": len(lines), "rows_sha256": seedfiles.rows_digest(lines),
                  "npz_sha256": disk.sha256_file(path),
                  "npz_bytes": path.stat().st_size, "wall_seconds": round(wall, 3),
                  "finished": disk.now(), "load_average": round(load, 2), "jobs": self.jobs,
                  "code": self.code, "cpu": cpu, "packages": packages or versions}
        if isa:
            record["isa"] = isa
        self.manifest["seeds"][str(seed)] = record
        self.manifest.setdefault("identities", {})[self.code["identity"]] = self.modules
        self.manifest.update(packages=versions, machine=here, jobs=self.jobs)
        self.write_manifest()
        self.write_derived()
