"""The command line: ``hrl list`` and ``hrl run NAME``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hrl.experiments import EXPERIMENTS, get, parse_seeds, run


def _list(args) -> int:
    width = max(map(len, EXPERIMENTS))
    for e in EXPERIMENTS.values():
        print(f"{e.name:<{width}}  {e.seeds} seeds x {e.runs} runs  {e.description}")
    return 0


def _run(args) -> int:
    experiment = get(args.name)
    seeds = parse_seeds(args.seeds) if args.seeds else list(range(experiment.seeds))
    folder = run(experiment, seeds, jobs=args.jobs, out=args.out, progress=not args.quiet)
    print(f"{experiment.name}: seeds {args.seeds or f'0-{experiment.seeds - 1}'} in {folder}")
    return 0


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``hrl``."""
    p = argparse.ArgumentParser(
        prog="hrl", description="Run the experiments of the replication and cache their results.")
    sub = p.add_subparsers(dest="command", required=True)
    ls = sub.add_parser("list", help="list the named experiments")
    ls.set_defaults(func=_list)
    r = sub.add_parser(
        "run", help="run an experiment's seeds, resuming those already cached",
        description="Run the seeds of a named experiment and write data/NAME/ (runs.csv, "
                    "seeds/NNN.npz, manifest.json). Seeds already in the folder are skipped, so "
                    "an interrupted run resumes. Serial and parallel runs give the same numbers.")
    r.add_argument("name", help="experiment name (see `hrl list`)")
    r.add_argument("--seeds", help="seeds to run, e.g. 0-29, 3 or 0,2,5-7 (default: all)")
    r.add_argument("--jobs", type=int, default=1, help="parallel processes (default 1)")
    r.add_argument("--out", type=Path, default=None,
                   help="parent folder of the results (default: the repository's data/)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_run)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hrl`` command."""
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as err:
        print(f"hrl: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
