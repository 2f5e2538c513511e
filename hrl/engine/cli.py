"""The command line: ``hrl list``, ``run``, ``sweep``, ``verify`` and ``recertify``.

NAME is an experiment (a learning run of chapters 2-4) or a measurement of the humanoid
(chapter 1: its gait's calibration, its stand-ups, its speed, its renders); the engine runs,
caches and checks both alike.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hrl.engine import admission, disk, identity, machines, manifests, quarantines, recertify, store
from hrl.engine.executors import ForeignWorker, SchedulerLost, WorkerLost, cluster_executor
from hrl.engine.runner import Interrupted, check_out, parse_seeds, run
from hrl.jobs.learning import Experiment
from hrl.registry import EXPERIMENTS, get, measurements, sweeps


def _everything(say_missing: bool = False) -> dict:
    try:
        return {**EXPERIMENTS, **measurements()}
    except ImportError as err:
        if say_missing:
            print(f"hrl: {err}; listing the experiments only", file=sys.stderr)
        return dict(EXPERIMENTS)


def _size(e, finished: int | None = None) -> str:
    if e.runs is None:
        return f"{e.seeds} units"
    seeds = e.seeds if finished in (None, e.seeds) else f"{finished} of {e.seeds}"
    return f"{seeds} seeds x {e.runs} runs"


def _cached(e, out) -> str:
    """How many of the declared seeds (or units) the cache under ``out`` holds."""
    try:
        listed = manifests.sound_records(store.load_manifest(e.name, out))
    except (FileNotFoundError, disk.CacheError):
        listed = {}
    return f"{len(set(listed) & set(range(e.seeds)))} cached"


def _derived(out) -> list[str]:
    """The experiments derived by --set or hrl sweep that are cached under ``out``."""
    return sorted(p.name for p in (out or disk.DATA_DIR).glob("*+*")
                  if (p / disk.MANIFEST).exists())


def _list(args) -> int:
    named = _everything(say_missing=True)
    out = check_out(args.out, create=False)
    for name in _derived(out):
        try:
            named[name] = get(name)
        except ValueError:
            continue
    rows = [(e.name, _size(e), _cached(e, out), e.description) for e in named.values()]
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    for r in rows:
        print("  ".join(f"{r[i]:<{widths[i]}}" for i in range(3)) + f"  {r[3]}")
    return 0


def _executor(args):
    """The cluster executor of ``--scheduler``, or None for the local pool."""
    if getattr(args, "scheduler", None) is None:
        return None
    if args.jobs != 1:
        raise ValueError("--jobs is the local pool's; with --scheduler the cluster's workers "
                         "run the seeds")
    return cluster_executor(args.scheduler)


def _new_out(out) -> None:
    """``--out`` to write under: refused if even its parent folder is missing (a typo?)."""
    if out and str(out).strip() and not Path(out).exists() and not Path(out).parent.is_dir():
        raise ValueError(f"--out {out}: its parent folder {Path(out).parent} does not exist (a "
                         "typo?); create it first if it is the folder you mean")


def _run(args) -> int:
    _new_out(args.out)
    experiment = get(args.name)
    if args.set:
        if not isinstance(experiment, Experiment):
            raise ValueError(f"{args.name} is a measurement; --set changes a learning "
                             "experiment's parameters (see `hrl list`)")
        # a derived NAME's own changes and --set's together, under the one canonical name
        base_name, *own = args.name.split("+")
        base = get(base_name)
        changes = sweeps.parse_settings(base, [*own, *args.set])
        derived = sweeps.derive(base, changes)
        if derived is base or derived.name == experiment.name:
            raise ValueError(f"--set {' '.join(args.set)} changes nothing of {args.name}")
        experiment = sweeps.in_sweep(derived)
        print(f"hrl: {experiment.name}: {experiment.description} Cached under that name; "
              f"{args.name}'s own cache is untouched", file=sys.stderr)
    drop = parse_seeds(args.drop_seeds) if args.drop_seeds is not None else []
    before = _records(experiment.name, args.out)
    had = set(before)
    if args.seeds is not None:
        seeds = parse_seeds(args.seeds)
    else:
        seeds = [] if drop else list(range(experiment.seeds))
    executor = _executor(args)
    try:
        sweep = sweeps.sweep_of(experiment.name)
        folder = run(experiment, seeds, jobs=args.jobs, out=args.out, progress=not args.quiet,
                     fresh=args.fresh, beyond_declared=args.beyond_declared, drop=drop,
                     executor=executor, labels={"sweep": sweep} if sweep else None)
    finally:
        if executor is not None:
            executor.client.close()
    if set(drop) & had:
        print(f"{experiment.name}: {manifests.seeds_named(sorted(set(drop) & had))} set aside from "
              f"{folder}")
    if seeds:
        after = _records(experiment.name, args.out)
        ran = [s for s in seeds if after.get(s) != before.get(s)]
        print(f"{experiment.name}: {manifests.seeds_named(seeds)} in {folder}"
              + ("" if ran else " (already cached: nothing ran)"))
    return 0


def _records(name: str, out) -> dict[int, dict]:
    """The cached seeds' records of experiment ``name`` under ``out`` (none if not cached)."""
    try:
        return manifests.sound_records(store.load_manifest(name, out))
    except (FileNotFoundError, disk.CacheError):
        return {}


def _sweep(args) -> int:
    _new_out(args.out)
    base = get(args.name)
    if not isinstance(base, Experiment):
        raise ValueError(f"{args.name} is a measurement; a sweep is over a learning experiment")
    grid = sweeps.parse_grid(base, args.param)
    sweep = sweeps.Sweep(base.name, tuple(grid.items()))
    declared = sweeps.SWEEPS.get(sweep.name)
    points = sweep.points(get)
    for point in points:  # every value checked before anything runs
        sweeps.parameters(point)
    seeds = parse_seeds(args.seeds) if args.seeds is not None else list(
        range(declared.seeds if declared else sweep.seeds))
    print(f"hrl sweep {sweep.name}: {len(points)} points x {len(seeds)} seeds", file=sys.stderr)
    executor = _executor(args)
    try:
        for i, point in enumerate(points, 1):
            print(f"hrl: point {i}/{len(points)}: {point.name}", file=sys.stderr)
            labels = None if point.name == base.name else {"sweep": sweep.name}
            run(point, seeds, jobs=args.jobs, out=args.out, progress=not args.quiet,
                executor=executor, labels=labels)
    finally:
        if executor is not None:
            executor.client.close()
    print(f"{sweep.name}: {len(points)} points, {manifests.seeds_named(seeds)} each")
    return 0


def _replay_note(name: str, out, isa: str, versions: dict) -> str | None:
    """:func:`store.replay_note` for a cache under ``out``; None for an archive or no manifest."""
    if quarantines.archived(disk.experiment_dir(name, out)):
        return None
    try:
        manifest = store.load_manifest(name, out)
    except (FileNotFoundError, disk.CacheError):
        return None
    return manifests.replay_note(manifest, name, isa, versions)


def _verify(args) -> int:
    out = check_out(args.out, create=False)
    names = args.names or [*_everything(), *_derived(out)]
    isa, versions = machines.machine()["isa"], machines.package_versions()
    failed = 0
    for name in names:
        try:
            experiment = get(name)
        except ValueError as err:  # a stray folder: said, and the others verified all the same
            failed += 1
            print(f"FAIL  {name}\n      {err}")
            continue
        problems = admission.verify(experiment, out)
        if problems:
            failed += 1
            print(f"FAIL  {name}")
            for problem in problems:
                print(f"      {problem}")
        else:
            manifest = store.load_manifest(name, out)
            if quarantines.archived(disk.experiment_dir(name, out)):
                print(f"ok    {name}  ({len(manifest['seeds'])} seeds; an archive of earlier "
                      "code, whole as its own manifest lists it)")
                continue
            current = identity.identity(experiment)
            print(f"ok    {name}  ({_size(experiment, len(manifest['seeds']))}; "
                  f"{manifests.provenance(manifest, current, _unit(experiment))}; identity "
                  f"{current[:12]})")
        note = _replay_note(name, out, isa, versions)
        if note:
            print(f"      {note}")
    if failed:
        print(f"hrl verify: {failed} of {len(names)} experiments cannot be used as cached",
              file=sys.stderr)
    return 1 if failed else 0


def _recertify(args) -> int:
    out = check_out(args.out, create=False)
    for name in args.names:
        job = get(name)
        records = recertify.recertify(job, runs=args.runs, jobs=args.jobs, out=out,
                                      progress=not args.quiet, baseline=args.baseline,
                                      whole=args.whole)
        if not records:
            print(f"{name}: every seed is already the current code's own or certified for it")
        for r in records:
            against = ("as cached" if r["against"] == "cache"
                       else f"as the code at {r['baseline_commit'][:7]} reruns them here")
            print(f"{name}: certified {r['from'][:12]} -> {r['to'][:12]} by "
                  f"{manifests.certified_by(r, _unit(job))}, exactly {against} "
                  f"({r['cpu_seconds']:.0f} CPU seconds)")
    return 0


def _unit(job) -> str:
    """What a job's seeds are called: a measurement's are "units"."""
    return "unit" if job.runs is None else "seed"


def _jobs(text: str) -> int:
    """``--jobs``: a whole number of processes, at least 1."""
    try:
        jobs = int(text)
    except ValueError:
        jobs = 0
    if jobs < 1 or str(jobs) != text.strip():
        raise argparse.ArgumentTypeError(f"give a whole number of processes >= 1, got {text!r}")
    return jobs


def _parents() -> tuple[argparse.ArgumentParser, ...]:
    """The options several commands share, each declared once: where, how, and on what."""
    out = argparse.ArgumentParser(add_help=False)
    out.add_argument("--out", default=None,
                     help="parent folder of the results (default: $HRL_DATA_DIR, else the "
                          "repository's data/)")
    work = argparse.ArgumentParser(add_help=False)
    work.add_argument("--jobs", type=_jobs, default=1, help="parallel processes (default 1)")
    work.add_argument("--quiet", action="store_true", help="no progress bar")
    cluster = argparse.ArgumentParser(add_help=False)
    cluster.add_argument("--scheduler", metavar="ADDRESS", default=None,
                         help="send the seeds to the dask.distributed scheduler at ADDRESS "
                              "(e.g. tcp://127.0.0.1:8786; needs the cluster extra); this "
                              "process writes the results")
    return out, work, cluster


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``hrl``."""
    p = argparse.ArgumentParser(
        prog="hrl", description="Run the experiments of the replication and cache their results.")
    sub = p.add_subparsers(dest="command", required=True)
    out, work, cluster = _parents()
    ls = sub.add_parser(
        "list", parents=[out],
        help="list the named experiments and measurements, with their cached seeds",
        description="List every named experiment and measurement (and the experiments derived "
                    "from them that are cached), its declared seeds and runs, how many of the "
                    "declared seeds are cached, and what it is.")
    ls.set_defaults(func=_list)
    r = sub.add_parser(
        "run", parents=[out, work, cluster],
        help="run an experiment's seeds, resuming those already cached",
        description="Run the seeds of a named experiment and write data/NAME/ (runs.csv, "
                    "seeds/NNN.npz, manifest.json). Seeds already cached whole are skipped, so "
                    "an interrupted run resumes; incomplete or damaged seeds are run again. "
                    "Serial and parallel runs give the same numbers. Ctrl-C or SIGTERM keeps "
                    "every finished seed.")
    r.add_argument("name", help="experiment or measurement name (see `hrl list`)")
    r.add_argument("--seeds", help="seeds (a measurement's units) to run, e.g. 0-29, 3 or "
                                   "0,2,5-7 (default: all the declared ones)")
    r.add_argument("--fresh", action="store_true",
                   help="remake the seeds instead of resuming: with --seeds only those (the "
                        "others are kept), without it every seed, whatever code or "
                        "configuration made them; what is replaced is set aside in "
                        "NAME/quarantine/, never deleted")
    r.add_argument("--drop-seeds", metavar="SEEDS", default=None,
                   help="set these cached seeds aside in NAME/quarantine/ (seeds beyond the "
                        "declared ones, say); without --seeds nothing is run")
    r.add_argument("--beyond-declared", action="store_true",
                   help="allow seeds beyond the experiment's declared ones (the chapters and "
                        "`hrl verify` refuse such a folder)")
    r.add_argument("--set", action="append", metavar="KEY=VALUE", default=[],
                   help="change a parameter (hedger.k_max, or k_max where unambiguous; "
                        "repeatable): an experiment of your own, cached under a name derived "
                        "from NAME and the changes (NAME+k_max=20), leaving NAME's cache valid")
    r.set_defaults(func=_run)
    sw = sub.add_parser(
        "sweep", parents=[out, work, cluster],
        help="run an experiment over the product of parameter values",
        description="Run every point of the product of the given values over the experiment "
                    "NAME: each point is an experiment of its own (NAME+key=value+...), with "
                    "its full configuration and the sweep's name in its manifest, cached, "
                    "resumed and verified like any other. The point equal to NAME is NAME "
                    "itself.")
    sw.add_argument("name", help="the experiment to sweep over (see `hrl list`)")
    sw.add_argument("--param", action="append", metavar="KEY=V1,V2,...", required=True,
                    help="a parameter and its values (repeatable): e.g. lam=0.5,0.7,0.9")
    sw.add_argument("--seeds", help="seeds of every point (default: 0-9, or the sweep's own "
                                    "where the book declares it)")
    sw.set_defaults(func=_sweep)
    v = sub.add_parser(
        "verify", parents=[out],
        help="check cached experiments as the chapters' loaders do",
        description="Check each cached experiment (by default all: the named ones and those "
                    "derived from them that are cached) as the chapters' loaders "
                    "do: configuration, code, seeds, runs and checksums. One line each: ok, or "
                    "what is wrong and the command that fixes it; and a note where this "
                    "machine's class of processor or its package versions differ from those "
                    "that made the seeds (a rerun here may then differ; the cache stays "
                    "usable). Exit status 1 if any fails.")
    v.add_argument("names", nargs="*", metavar="NAME", help="experiments (default: all)")
    v.set_defaults(func=_verify)
    c = sub.add_parser(
        "recertify", parents=[out, work],
        help="show by an exact rerun that cached seeds hold for the current code",
        description="For each named experiment or measurement whose cached seeds were made by "
                    "other code (a changed module it imports), rerun under the current code "
                    "every such seed whole (where that costs at most "
                    f"{recertify.WHOLE_SECONDS:.0f} s by their recorded wall times, as every "
                    "2D experiment's, or with --whole), else the first RUNS runs of every such "
                    "seed and the whole of the cheapest one, and compare rows and arrays "
                    "exactly with the cache. If all agree, append a "
                    "certification to the manifest (from and to code identity, runs, seeds, "
                    "date, package versions), after which verify, run and the chapters accept "
                    "the seeds; on any difference refuse, naming the first differing seed, run "
                    "and column, and change nothing. A measurement's units are rerun whole. "
                    "A cache made before its configuration gained a field (a new option, at "
                    "the value that keeps the old behaviour) is rerun with it alike, and the "
                    "field recorded.")
    c.add_argument("names", nargs="+", metavar="NAME", help="experiments or measurements")
    c.add_argument("--runs", type=int, default=recertify.RUNS,
                   help=f"runs of every seed to rerun where not every seed is rerun whole "
                        f"(default {recertify.RUNS}: the first sub-goal of three in four "
                        "discovery experiments falls within them)")
    c.add_argument("--whole", action="store_true",
                   help="rerun every seed whole, however long it takes (a certification by a "
                        "sample says which seeds and runs it compared)")
    c.add_argument("--baseline", metavar="COMMIT", default=None,
                   help="compare with the reruns of the code at this git commit (the code that "
                        "made the seeds) on this machine, not with the cache: for a cache made "
                        "on another machine that this one cannot reproduce even with that code")
    c.set_defaults(func=_recertify)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hrl`` command."""
    try:
        args = parser().parse_args(argv)
        if disk.DATA_DIR_PROBLEM and getattr(args, "out", None) is None:
            raise ValueError(disk.DATA_DIR_PROBLEM)
        return args.func(args)
    except KeyboardInterrupt:
        print("hrl: interrupted by SIGINT before any seed started; nothing changed",
              file=sys.stderr)
        return 130
    except Interrupted as stop:
        print(f"hrl: {stop.message()}", file=sys.stderr)
        return stop.exit_code
    except (ValueError, FileNotFoundError, WorkerLost, SchedulerLost, ForeignWorker,
            identity.CodeChanged) as err:
        print(f"hrl: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        name = f" {err.filename}:" if err.filename else ""
        print(f"hrl: error:{name} {err.strerror or err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
