"""The seed rows and seed files: runs.csv's lines, their digests, derived tables, their checks.

A seed is whole when its rows are every run once with the digest its record gives, and its
seed file has the record's size and checksum (:func:`seed_problem`). Rows compare exactly but
for the time columns (:func:`first_difference`).
"""

from __future__ import annotations

import csv
import hashlib
import io
import os
from pathlib import Path

import numpy as np
import pandas as pd

from hrl.engine import disk, manifests

#: The columns that measure time: they differ between reruns; everything else must not.
TIME_COLUMNS = ("seconds", "cpu_seconds", "discovery_cpu_seconds")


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
    seeds = frame.iloc[:, 0].str.fullmatch(manifests.SEED_PATTERN.pattern)
    whole = frame.notna().all(axis=1) & seeds & plain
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


def seed_problem(folder: Path, seed: int, record: dict, lines: list[str] | None,
                 runs: int | None) -> str | None:
    """What is wrong with a seed that the manifest lists, or None if it is whole.

    ``runs``: the rows a seed must have (None: as many as the manifest says it has).
    """
    malformed = manifests.record_problem(str(seed), record)
    if malformed:
        return f"{malformed} in {disk.MANIFEST}"
    lines = lines or []
    if runs is None:
        runs = int(record.get("runs", -1))
    elif record.get("runs") is not None and int(record["runs"]) != runs:
        return (f"{disk.MANIFEST} records {record['runs']} runs for it, not the {runs} each seed "
                "of the experiment has")
    runs_of = sorted(-1 if run is None else run for run in (
        manifests.seed_key((line.split(",", 2) + [""])[1]) for line in lines))
    if len(lines) < runs:
        return f"{disk.RUNS} holds {len(lines)} of its {runs} runs"
    if runs_of != list(range(runs)):
        return (f"{disk.RUNS} holds {len(lines)} rows for its {runs} runs (duplicated or foreign "
                "rows)")
    if rows_digest(lines) != record.get("rows_sha256"):
        return f"its rows in {disk.RUNS} differ from those the manifest vouches for"
    return seed_file_problem(folder, seed, record)


def seed_file_problem(folder: Path, seed: int, record: dict) -> str | None:
    """What is wrong with a seed's file, by the manifest's record of it, or None if it checks out.

    It must be a regular file (never followed if a link, never opened if anything else), of the
    record's size where the record gives it (``npz_bytes``), with the record's checksum, and hold
    plain arrays alone (:func:`arrays_problem`), its derived tables as they must be.
    """
    for part in (Path(folder), Path(folder) / disk.SEEDS):
        kind = disk.entry_kind(part)
        if kind not in (None, "folder"):
            return f"{part} is {disk.said(kind)}, not a folder"
    path = disk.seed_path(folder, seed)
    kind = disk.entry_kind(path)
    if kind is None:
        return f"{disk.SEEDS}/{path.name} is missing"
    if kind != "file":
        return f"{disk.SEEDS}/{path.name} is {disk.said(kind)}, not a regular file"
    size = record.get("npz_bytes")
    try:
        found = os.lstat(path).st_size
        if size is not None and found != size:
            return (f"{disk.SEEDS}/{path.name} is damaged ({found} bytes, not the "
                    f"{size} the manifest records; it was not read)")
        digest = disk.sha256_file(path, size or disk.MAX_FILE_BYTES)
    except (OSError, disk.CacheError) as err:
        return f"{disk.SEEDS}/{path.name} cannot be read ({err})"
    if digest != record.get("npz_sha256"):
        return f"{disk.SEEDS}/{path.name} is damaged (its checksum differs from the manifest's)"
    problem = disk.arrays_problem(path, record.get("npz_bytes") or disk.MAX_FILE_BYTES)
    if problem:
        return f"{disk.SEEDS}/{path.name} {problem}"
    for key in DERIVED.values():
        try:
            _derived_rows(path, seed, key)
        except _NotTable as err:
            return f"{disk.SEEDS}/{path.name} {err}"
        except disk.CacheError as err:
            return str(err)
    return None


#: Tables derived from the seed files, for reading: file name → the array key; the array's
#: columns after ``run`` are named in the array ``KEY_columns``. ``subgoals.csv``: every
#: sub-goal discovery made (chapters 4), by seed and run, and where it is.
DERIVED = {"subgoals.csv": "subgoals"}


class _NotTable(disk.CacheError):
    """A seed file's derived table that is not one (said without the file's name)."""


def _derived_rows(path: Path, seed: int, key: str) -> tuple[tuple[str, ...], list[str]] | None:
    """A seed file's rows of the derived table ``key`` and its columns; None if it has none.

    The table must be a 2-D array of finite numbers, a run and one value for each of the names
    in ``KEY_columns`` (an array of text); anything else is a ``_NotTable``.
    """
    arrays = disk.read_arrays(path, keys=(key, f"{key}_columns"))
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
            path = disk.seed_path(folder, seed)
            if not path.exists():
                continue
            try:
                made = _derived_rows(path, seed, key)
            except _NotTable as err:
                raise disk.CacheError(f"{disk.shown(path)} {err}") from None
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
            same = path.exists() and disk.read_text(path) == text
        except (OSError, UnicodeDecodeError, disk.CacheError):  # derived: made again
            same = False
        if not same:
            out[name] = text
    return out


def stray_seed_files(folder: Path, vouched) -> list[Path]:
    """The seed files (``seeds/*.npz``) in ``folder`` that are not among ``vouched``.

    What the runner sets aside as no record of the manifest vouches for them.
    """
    if disk.entry_kind(Path(folder) / disk.SEEDS) != "folder":
        return []
    vouched = set(vouched)
    return [p for p in sorted((Path(folder) / disk.SEEDS).glob("*.npz")) if p not in vouched]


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
    return (f"{folder / disk.MANIFEST}: field 'columns' ({', '.join(columns)}) is not the "
            f"header of {disk.RUNS} ({shown}); one of the two was changed and nothing tells "
            f"which: {disk.restore_hint(folder)}, or set the folder aside and make it again")
