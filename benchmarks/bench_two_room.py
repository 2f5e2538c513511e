"""The 2D reproduction's wall time: the reference run loop against the compiled one.

The workloads are the 2D experiments the chapters show (chapters 2 to 4), every seed the book
runs (30), and the sensitivity chapter's two sweeps (their points, 10 seeds each). Each
implementation runs a workload's seeds whole through the one job (``hrl.jobs.learning.run_seed``)
in a pool of ``--jobs`` processes, as ``hrl run --jobs`` does, and its wall time is the pool's
from the first seed to the last. The run loop is the reference (``hrl.core.agent.run_episode``,
Python calling HEDGER's compiled kernels step by step, which the job runs where the world
offers no compiled run) or the compiled whole run (``hrl.envs.two_room_compiled.run_episode``,
what the job runs); everything else is the same code. The two
implementations alternate workload by workload, each seed's rows are compared between them
(they must be equal, timing columns aside), and the load average is recorded before and after
each phase.

Run on a quiet machine: ``python benchmarks/bench_two_room.py`` (about 45 minutes with the
reference; ``--help`` for the options, ``--seeds 0-2`` for a quick look).
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import time

import results  # benchmarks/results.py, beside this script

from hrl.core.hedger import warm_up
from hrl.engine import executors
from hrl.envs.two_room import TwoRoom, TwoRoomConfig
from hrl.jobs import learning
from hrl.registry import get, of_chapter
from hrl.registry.sweeps import SWEEPS

IMPLEMENTATIONS = ("reference", "compiled")
COLUMNS = ("workload", "impl", "units", "jobs", "wall_seconds", "cpu_seconds", "steps",
           "load_before", "load_after", "ratio")


def chapter_experiments() -> list[str]:
    """The 2D experiments of chapters 2 to 4, in the registry's order."""
    return [name for chapter in (2, 3, 4) for name, e in of_chapter(chapter).items()
            if isinstance(e.env, TwoRoomConfig)]


def sweep_points() -> list[str]:
    """The points of the sensitivity chapter's sweeps (the first two of the registry's)."""
    return [p.name for sweep in list(SWEEPS.values())[:2] for p in sweep.points(get)]


def _init(impl: str) -> None:
    if impl == "reference":  # the world offers no compiled run: the job runs the agent's loop
        TwoRoom.run_agent = lambda env, agent: None
    executors.cache_list_helpers()  # as hrl run's workers are set up
    warm_up()


def _one(unit: tuple[str, int]) -> tuple[str, int, float, int, object]:
    name, seed = unit
    rows, _ = learning.run_seed(get(name), seed)
    kept = rows[[c for c in rows.columns if "seconds" not in c]]
    return name, seed, float(rows.cpu_seconds.sum()), int(rows.steps.sum()), kept


def measure(workload: str, units: list[tuple[str, int]], jobs: int,
            implementations=IMPLEMENTATIONS) -> list[dict]:
    """The implementations on ``units``, one after the other; their rows compared."""
    out, kept = [], {}
    for impl in implementations:
        load = os.getloadavg()[0]
        ctx = multiprocessing.get_context("spawn")
        with ctx.Pool(jobs, initializer=_init, initargs=(impl,)) as pool:
            pool.map(_init, [impl] * jobs)  # every worker warm before the clock starts
            start = time.perf_counter()
            done = pool.map(_one, units, chunksize=1)
            wall = time.perf_counter() - start
        kept[impl] = {(n, s): k for n, s, _, _, k in done}
        out.append({"workload": workload, "impl": impl, "units": len(units), "jobs": jobs,
                    "wall_seconds": wall, "cpu_seconds": sum(d[2] for d in done),
                    "steps": sum(d[3] for d in done), "load_before": load,
                    "load_after": os.getloadavg()[0]})
        print(f"  {workload:<10} {impl:<9} {len(units)} seeds in {wall:7.1f} s wall",
              flush=True)
    if len(kept) == 2:
        differ = [u for u in units if not kept["reference"][u].equals(kept["compiled"][u])]
        if differ:
            raise SystemExit(f"the implementations' rows differ for {differ[:5]}")
    for row in out:  # reference / this, where both ran
        row["ratio"] = (out[0]["wall_seconds"] / row["wall_seconds"] if len(out) == 2
                        else float("nan"))
    return out


def _seeds(text: str) -> list[int]:
    low, _, high = text.partition("-")
    return list(range(int(low), int(high or low) + 1))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", default="0-29", help="the chapters' seeds, as A-B "
                        "(default 0-29, every seed the book runs)")
    parser.add_argument("--sweep-seeds", default="0-9", help="the sweeps' seeds (default 0-9)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--only", choices=("chapters", "sweeps"), help="one workload only")
    parser.add_argument("--impl", choices=IMPLEMENTATIONS, help="one implementation only "
                        "(no ratio, no comparison of rows): e.g. the compiled run on every seed")
    parser.add_argument("--out", default="data/benchmarks/two_room.csv")
    args = parser.parse_args(argv)
    rows, impls = [], (args.impl,) if args.impl else IMPLEMENTATIONS
    if args.only != "sweeps":
        units = [(n, s) for n in chapter_experiments() for s in _seeds(args.seeds)]
        rows += measure("chapters", units, args.jobs, impls)
    if args.only != "chapters":
        units = [(n, s) for n in sweep_points() for s in _seeds(args.sweep_seeds)]
        rows += measure("sweeps", units, args.jobs, impls)
    results.write(args.out, rows, COLUMNS, "benchmarks/bench_two_room.py", argv,
                  experiments=chapter_experiments(), sweep_points=len(sweep_points()))
    for r in rows:
        ratio = "" if r["ratio"] != r["ratio"] else f", reference / this {r['ratio']:.2f}"
        print(f"{r['workload']:<10} {r['impl']:<9} {r['wall_seconds']:8.1f} s wall, "
              f"{r['cpu_seconds']:8.1f} CPU s{ratio}")


if __name__ == "__main__":
    main()
