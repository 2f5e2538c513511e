"""Whether a cache may be used: the one admission policy of ``hrl run`` and ``hrl verify``.

:func:`admission_problems` decides whether a folder's results may be extended or loaded by a
job: the same experiment, its configuration (or one it only adds fields to), and every seed
made by the current code or certified for it. :func:`verify` adds what the chapters need
beyond it: the seeds declared, each whole, and runs.csv as the runner writes it. Each problem
says its fix (:func:`command`).
"""

from __future__ import annotations

import shlex
from pathlib import Path

from hrl.engine import disk, identity, manifests, quarantines, seedfiles


def command(name: str, data_dir: Path | None, *flags: str, verb: str = "run") -> str:
    """The ``hrl`` command line that acts on ``name`` under ``data_dir``, quoted for the shell."""
    words = ["hrl", verb, name]
    if data_dir is not None and Path(data_dir).resolve() != disk.DATA_DIR.resolve():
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
    folder = disk.experiment_dir(name, data_dir)
    if quarantines.archived(folder):
        return quarantines.verify_archive(folder)
    rerun = command(name, data_dir)
    strange = quarantines.strange_problems(folder, rerun)
    if strange:
        return strange
    if not (folder / disk.MANIFEST).exists():
        return [f"{folder}: no cached results; make them with `{rerun}`"]
    try:
        manifest = manifests.read_manifest(folder / disk.MANIFEST)
    except disk.Unreadable as err:
        return [str(err)]
    except disk.CacheError as err:
        return [f"{err}; the runner rebuilds it from what checks out and sets the rest aside: "
                f"`{rerun}`"]
    foreign = foreign_problem(experiment, folder, manifest, data_dir)
    if foreign:
        return [foreign]
    problems = []
    if code:
        made = code_problem(experiment, folder, manifest, identity.identity(experiment), data_dir)
        problems += [made] if made else []
    declared = set(range(experiment.seeds))
    malformed = {k: manifests.record_problem(k, r) for k, r in manifest["seeds"].items()}
    for key, problem in malformed.items():
        if problem and manifests.seed_key(key) is None:
            problems.append(f"{folder / disk.MANIFEST}: field 'seeds': {problem}; the runner "
                            f"sets it aside: `{rerun}`")
    listed = {manifests.seed_key(k) for k in manifest["seeds"] if manifests.seed_key(k) is not None}
    if listed - declared:
        beyond = manifests.seed_ranges(listed - declared).replace(" ", "")
        problems.append(f"{folder}: seeds beyond the declared 0-{experiment.seeds - 1} "
                        f"({manifests.seed_ranges(listed - declared)}); set them aside with "
                        f"`{command(name, data_dir, '--drop-seeds', beyond)}`")
    required = experiment.required_seeds or experiment.seeds
    if complete and declared - listed and len(listed & declared) < required:
        one = len(declared - listed) == 1
        problems.append(f"{folder}: {manifests.seeds_named(declared - listed)} "
                        f"{'is' if one else 'are'} not finished (at least {required} are "
                        f"needed); `{rerun}` runs {'it' if one else 'them'}")
    try:
        text = disk.read_text(folder / disk.RUNS)
    except FileNotFoundError:
        if listed:  # one line, not one per seed
            return [*problems, f"{folder / disk.RUNS} is missing, so none of the "
                               f"{len(listed)} seeds the manifest lists can be checked; "
                               f"{disk.restore_hint(folder / disk.RUNS)}, or the runner runs "
                               f"them again: `{rerun}`"]
        text = ""
    except disk.Unreadable as err:
        return [*problems, str(err)]
    except (OSError, UnicodeDecodeError, disk.CacheError) as err:
        return [*problems, f"{folder / disk.RUNS} cannot be read ({err}); the runner repairs it: "
                           f"`{rerun}`"]
    header, rows, junk = seedfiles.split_rows(text)
    mismatch = seedfiles.columns_mismatch(folder, manifest, header)
    if mismatch:
        problems.append(mismatch)
    if junk:
        problems.append(f"{folder / disk.RUNS}: {junk} lines are not whole rows; the runner sets "
                        f"them aside: `{rerun}`")
    if set(rows) - listed:
        problems.append(f"{folder / disk.RUNS}: rows of seeds the manifest does not vouch for "
                        f"({manifests.seed_ranges(set(rows) - listed)}); the runner sets them "
                        f"aside: `{rerun}`")
    for seed in sorted(listed):
        problem = seedfiles.seed_problem(folder, seed, manifest["seeds"][str(seed)], rows.get(seed),
                               experiment.runs)
        if problem:
            fix = "runs it again" if seed in declared else "sets it aside"
            problems.append(f"{folder}: seed {seed}: {problem}; the runner {fix}: `{rerun}`")
    vouched = {disk.seed_path(folder, seed) for seed in listed}
    for path in seedfiles.stray_seed_files(folder, vouched):
        problems.append(f"{disk.shown(path)}: no record of {disk.MANIFEST} vouches for it; the "
                        f"runner sets it aside: `{rerun}`")
    header = ",".join(manifest.get("columns", [])) + "\n"
    if not problems and text != seedfiles.table_text(header, rows):
        problems.append(f"{folder / disk.RUNS} holds the rows the manifest vouches for, but not as "
                        "the runner writes them (line ends, quotes or the order of its seeds "
                        f"differ); the runner rewrites it, its values unchanged: `{rerun}`")
    if not problems:
        for name in seedfiles.derived_to_write(folder, listed):
            problems.append(f"{folder / name} differs from the seed files it is made from; "
                            f"the runner rewrites it: `{rerun}`")
    return problems


def stale_problem(job, folder: Path, stale: dict[int, str], current: str,
                  data_dir: Path | None = None) -> str:
    """The problem of seeds made by other code than ``current``, with both ways out."""
    made = ", ".join(sorted({h[:12] for h in stale.values()}))
    return (f"{folder}: {manifests.seeds_named(stale)} made by other "
            f"code (identity {made}, now {current[:12]}) and not certified for it: "
            f"`{command(job.name, data_dir, verb='recertify')}` reruns them and certifies them "
            f"if they come out the same, or remake them with "
            f"`{command(job.name, data_dir, '--fresh')}`")


def foreign_problem(job, folder: Path, manifest: dict, data_dir: Path | None = None
                    ) -> str | None:
    """Why ``folder``'s results are not ``job``'s at all, or None: the first half of the policy.

    They are not where the manifest names another experiment, or a configuration that differs
    from the job's otherwise than by fields it gained since (:func:`code_problem` judges those).
    Nothing else of such a folder can be said or used.
    """
    name, path = job.name, folder / disk.MANIFEST
    if manifest.get("experiment", name) != name:
        return (f"{path}: field 'experiment' is {manifest['experiment']!r}, not {name!r}: the "
                "folder holds another experiment's results; choose another --out")
    if manifests.config_additions(manifest.get("config"), job.config()) is None:
        return (f"{path}: made with another configuration of {name} than the registry's; remake "
                f"it with `{command(name, data_dir, '--fresh')}` (without --seeds), or choose "
                "another --out")
    return None


def code_problem(job, folder: Path, manifest: dict, current: str,
                 data_dir: Path | None = None, remade=()) -> str | None:
    """Why ``job``'s seeds in ``folder`` cannot be used by the code ``current``, or None.

    The second half of the policy, for a folder that :func:`foreign_problem` accepts: every
    seed was made by the current code or certified for it (:func:`~hrl.engine.manifests.
    certified`), and the configuration gained no field since (a recertification records it).
    ``remade``: seeds that a run makes again, which need neither. One line and one fix for
    both.
    """
    added = manifests.config_additions(manifest.get("config"), job.config())
    stale = {s: h for s, h in manifests.stale_seeds(manifest, current).items()
             if s not in set(remade)}
    if stale:
        return (stale_problem(job, folder, stale, current, data_dir)
                + (" (without --seeds, to remake them all)" if remade else "")
                + (f" (the rerun records the fields its configuration gained since: "
                   f"{manifests.fields_text(added)})" if added else ""))
    if added:
        return additions_problem(job, folder, added, data_dir)
    return None


def additions_problem(job, folder: Path, added: dict, data_dir: Path | None = None) -> str:
    """The problem of a cache made before its configuration gained the fields ``added``."""
    fields = manifests.fields_text(added)
    it = "it" if len(added) == 1 else "them"
    return (f"{folder}: made before its configuration gained {fields}: "
            f"`{command(job.name, data_dir, verb='recertify')}` reruns its seeds with {it} "
            f"and records {it} if every row comes out the same, or remake them with "
            f"`{command(job.name, data_dir, '--fresh')}`")
