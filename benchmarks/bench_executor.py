"""What a seed costs through the dask.distributed executor against the local pool.

Runs the same seeds of one experiment with ``hrl run``'s local pool (``--jobs N``) and through a
``distributed.LocalCluster`` of N single-threaded worker processes on this machine, alternating
round by round, each into a fresh folder, and reports the wall seconds per seed of each and
their ratio. The cluster's start-up is timed apart; the kernels are compiled before anything is
timed. Needs the ``cluster`` extra.

    .venv/bin/python benchmarks/bench_executor.py --help
    .venv/bin/python benchmarks/bench_executor.py --experiment 2d-flat-wa --seeds 10 --rounds 3
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import results  # benchmarks/results.py, beside this script

from hrl.engine import executors
from hrl.engine.runner import run
from hrl.registry import get

COLUMNS = ("round", "executor", "seeds", "wall_seconds", "seconds_per_seed")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--experiment", default="2d-flat-wa", help="default: %(default)s")
    ap.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 (default %(default)s)")
    ap.add_argument("--workers", type=int, default=2,
                    help="local processes and cluster workers alike (default %(default)s)")
    ap.add_argument("--rounds", type=int, default=3, help="default %(default)s")
    ap.add_argument("--out", default="data/benchmarks/executor.csv",
                    help="CSV output; a JSON manifest is written beside it (default: %(default)s)")
    args = ap.parse_args(argv)
    for what in ("seeds", "workers", "rounds"):
        if getattr(args, what) < 1:
            ap.error(f"--{what} must be >= 1, got {getattr(args, what)}")
    try:
        job = get(args.experiment)
    except ValueError as err:
        ap.error(str(err))
    try:
        import distributed
    except ImportError:
        ap.error("needs the cluster extra: pip install -c constraints.txt -e '.[cluster]'")
    executors.prepare(job)
    start = time.perf_counter()
    cluster = distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                       processes=True, host="127.0.0.1",
                                       dashboard_address=None)
    client = distributed.Client(cluster)
    executor = client.get_executor(pure=False)
    client.run(executors.prepare, job)  # every worker set up before the clock starts
    startup = time.perf_counter() - start
    seeds, rows = list(range(args.seeds)), []
    try:
        for r in range(args.rounds):
            for name, kwargs in (("local", {"jobs": args.workers}),
                                 ("dask", {"executor": executor})):
                with tempfile.TemporaryDirectory() as tmp:
                    t0 = time.perf_counter()
                    run(job, seeds, out=Path(tmp), progress=False, **kwargs)
                    wall = time.perf_counter() - t0
                rows.append({"round": r, "executor": name, "seeds": len(seeds),
                             "wall_seconds": wall, "seconds_per_seed": wall / len(seeds)})
                print(f"round {r}  {name:<6} {wall:8.2f} s  {wall / len(seeds):6.3f} s/seed")
    finally:
        client.close()
        cluster.close()
    median = {e: statistics.median(x["seconds_per_seed"] for x in rows if x["executor"] == e)
              for e in ("local", "dask")}
    ratio = median["dask"] / median["local"]
    print(f"\nmedian s/seed: local {median['local']:.3f}, dask {median['dask']:.3f}; "
          f"dask / local = {ratio:.3f}; cluster start-up {startup:.1f} s")
    results.write(args.out, rows, COLUMNS, "benchmarks/bench_executor.py", argv,
                  experiment=job.name, workers=args.workers, startup_seconds=round(startup, 2),
                  median_seconds_per_seed=median, ratio_dask_to_local=round(ratio, 4),
                  units="wall seconds per seed, whole runs written to a fresh folder")


if __name__ == "__main__":
    main()
