"""Cost per primitive step of the options agent against the flat agent, on whole experiments.

Each named experiment (default: chapter 2's flat WA learner and chapter 3's two to-door
variants) runs the same seeds through the one engine (``hrl.jobs.learning.run_seed``), the
experiments interleaved seed by seed so that the machine's load falls on all alike. A seed's
cost per primitive step is its CPU seconds over its primitive steps, learning included (for the
options agent: the top level's decisions and updates, the option's choices, terminations and its
own learning). The table gives per experiment the median over seeds and the ratio of pooled costs
(all CPU seconds over all steps) to the first experiment's.

Run with one process on a quiet machine: ``python benchmarks/bench_agent.py`` (``--help`` for
the options). The pre-training of a pre-initialised option happens before the runs and is not
counted.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np
import results  # benchmarks/results.py, beside this script

from hrl.core.hedger import warm_up
from hrl.jobs.learning import run_seed
from hrl.registry import get

DEFAULT = ("2d-flat-wa", "2d-option-init", "2d-option-uninit")
COLUMNS = ("library", "experiment", "seeds", "steps", "decisions", "cpu_seconds",
           "median_us_per_step", "pooled_us_per_step", "ratio_to_first")


#: Runs one seed of one experiment in a fresh process of the library found at sys.argv[1].
CHILD = ("import sys; sys.path.insert(0, sys.argv[1])\n"
         "try:\n"  # the library laid out by role, or as it was before (hrl.experiments)
         "    from hrl.registry import get; from hrl.jobs.learning import run_seed\n"
         "    from hrl.core.hedger import warm_up\n"
         "except ImportError:\n"
         "    from hrl.experiments import get, run_seed; from hrl.hedger import warm_up\n"
         "warm_up(); rows, _ = run_seed(get(sys.argv[2]), int(sys.argv[3])); "
         "print(rows.cpu_seconds.sum(), rows.steps.sum(), rows.decisions.sum())")


def one_seed(name: str, seed: int, library: Path | None) -> tuple[float, int, int]:
    """CPU seconds, steps and decisions of one seed: here, or with the library at ``library``."""
    if library is None:
        rows, _ = run_seed(get(name), seed)
        return float(rows.cpu_seconds.sum()), int(rows.steps.sum()), int(rows.decisions.sum())
    out = subprocess.run([sys.executable, "-c", CHILD, str(library), name, str(seed)],
                         capture_output=True, text=True, check=True).stdout.split()
    return float(out[0]), int(out[1]), int(out[2])


def measure(names: list[str], seeds: list[int], libraries: dict) -> list[dict]:
    """Runs every seed of every experiment with every library, interleaved seed by seed; one
    summary row per (library, experiment). ``libraries``: label → checkout (None: this one)."""
    per = {(lib, n): [] for lib in libraries for n in names}
    for seed in seeds:
        for name in names:
            for lib, path in libraries.items():
                per[lib, name].append(one_seed(name, seed, path))
                cpu, steps, _ = per[lib, name][-1]
                print(f"  seed {seed:>3} {lib:<8} {name:<22} {1e6 * cpu / steps:7.1f} us per "
                      "step", flush=True)
    out = []
    for (lib, name), values in per.items():
        cpu, steps, decisions = (np.array(c, dtype=float) for c in zip(*values, strict=True))
        out.append({"library": lib, "experiment": name, "seeds": len(seeds),
                    "steps": int(steps.sum()), "decisions": int(decisions.sum()),
                    "cpu_seconds": float(cpu.sum()),
                    "median_us_per_step": float(np.median(1e6 * cpu / steps)),
                    "pooled_us_per_step": float(1e6 * cpu.sum() / steps.sum())})
    for row in out:
        first = next(r for r in out if r["library"] == row["library"])
        row["ratio_to_first"] = row["pooled_us_per_step"] / first["pooled_us_per_step"]
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--experiments", nargs="+", default=list(DEFAULT),
                    help="experiments to compare; the first is the baseline "
                         "(default: %(default)s)")
    ap.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 (default %(default)s)")
    ap.add_argument("--against", default=None, metavar="DIR",
                    help="also time the library of another checkout (e.g. a `git worktree` of "
                         "the commit before an optimisation), interleaved seed by seed; both "
                         "then run in fresh processes")
    ap.add_argument("--out", default="data/benchmarks/agent.csv",
                    help="CSV output; a JSON manifest is written beside it (default: %(default)s)")
    args = ap.parse_args(argv)
    if args.seeds < 1:
        ap.error(f"--seeds must be >= 1, got {args.seeds}")
    for name in args.experiments:
        try:
            get(name)  # a clear error for an unknown name, before anything runs
        except ValueError as err:
            ap.error(str(err))
    if args.against is not None and not (Path(args.against) / "hrl" / "__init__.py").is_file():
        ap.error(f"--against {args.against}: no checkout of this library there (no "
                 "hrl/__init__.py); give a `git worktree` of the commit to compare with")
    warm_up()
    here = Path(__file__).resolve().parents[1]
    libraries = {"this": None} if args.against is None else {
        "this": here, "against": Path(args.against).resolve()}
    rows = measure(args.experiments, list(range(args.seeds)), libraries)
    print(f"\n{'library':<9}{'experiment':<24}{'steps':>9}{'decisions':>11}"
          f"{'median us/step':>16}{'pooled us/step':>16}{'ratio':>8}")
    for r in rows:
        print(f"{r['library']:<9}{r['experiment']:<24}{r['steps']:>9}{r['decisions']:>11}"
              f"{r['median_us_per_step']:>16.1f}{r['pooled_us_per_step']:>16.1f}"
              f"{r['ratio_to_first']:>7.2f}x")
    if args.against is not None:
        for name in args.experiments:
            a, b = (next(r for r in rows if (r["library"], r["experiment"]) == (lib, name))
                    for lib in ("against", "this"))
            print(f"{name}: against / this = "
                  f"{a['pooled_us_per_step'] / b['pooled_us_per_step']:.2f}x per step")
    results.write(args.out, rows, COLUMNS, "benchmarks/bench_agent.py", argv,
                  units="CPU microseconds per primitive step, learning included")


if __name__ == "__main__":
    main()
