"""Cost per primitive step of the options agent against the flat agent, on whole experiments.

Each named experiment (default: chapter 2's flat WA learner and chapter 3's two to-door
variants) runs the same seeds through the one engine (``hrl.experiments.run_seed``), the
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
import datetime
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np

from hrl.experiments import get, run_seed, store
from hrl.hedger import warm_up

DEFAULT = ("2d-flat-wa", "2d-option-init", "2d-option-uninit")
COLUMNS = ("experiment", "seeds", "steps", "decisions", "cpu_seconds", "median_us_per_step",
           "pooled_us_per_step", "ratio_to_first")


def measure(names: list[str], seeds: list[int]) -> list[dict]:
    """Runs every seed of every experiment, interleaved; one summary row per experiment."""
    per = {n: [] for n in names}
    for seed in seeds:
        for name in names:
            rows, _ = run_seed(get(name), seed)
            per[name].append((rows.cpu_seconds.sum(), rows.steps.sum(), rows.decisions.sum()))
            print(f"  seed {seed:>3} {name:<22} {1e6 * per[name][-1][0] / per[name][-1][1]:7.1f}"
                  " us per step", flush=True)
    out = []
    for name in names:
        cpu, steps, decisions = (np.array(c, dtype=float) for c in zip(*per[name], strict=True))
        out.append({"experiment": name, "seeds": len(seeds), "steps": int(steps.sum()),
                    "decisions": int(decisions.sum()), "cpu_seconds": float(cpu.sum()),
                    "median_us_per_step": float(np.median(1e6 * cpu / steps)),
                    "pooled_us_per_step": float(1e6 * cpu.sum() / steps.sum())})
    for row in out:
        row["ratio_to_first"] = row["pooled_us_per_step"] / out[0]["pooled_us_per_step"]
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--experiments", nargs="+", default=list(DEFAULT),
                    help="experiments to compare; the first is the baseline "
                         "(default: %(default)s)")
    ap.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 (default %(default)s)")
    ap.add_argument("--out", default="data/benchmarks/agent.csv",
                    help="CSV output; a JSON manifest is written beside it (default: %(default)s)")
    args = ap.parse_args(argv)
    if args.seeds < 1:
        ap.error(f"--seeds must be >= 1, got {args.seeds}")
    for name in args.experiments:
        get(name)  # a clear error for an unknown name, before anything runs
    warm_up()
    rows = measure(args.experiments, list(range(args.seeds)))
    print(f"\n{'experiment':<24}{'steps':>9}{'decisions':>11}{'median us/step':>16}"
          f"{'pooled us/step':>16}{'ratio':>8}")
    for r in rows:
        print(f"{r['experiment']:<24}{r['steps']:>9}{r['decisions']:>11}"
              f"{r['median_us_per_step']:>16.1f}{r['pooled_us_per_step']:>16.1f}"
              f"{r['ratio_to_first']:>7.2f}x")
    out = Path(args.out)
    lines = [",".join(COLUMNS)] + [",".join(f"{r[c]:.4f}" if isinstance(r[c], float)
                                            else str(r[c]) for c in COLUMNS) for r in rows]
    store.atomic_write(out, lambda p: p.write_text("\n".join(lines) + "\n"))
    manifest = dict(script="benchmarks/bench_agent.py",
                    argv=sys.argv[1:] if argv is None else argv,
                    date=datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
                    code=store.git_version(), source_sha256=store.source_hash(),
                    packages=store.package_versions(), machine=store.machine(),
                    load_average=os.getloadavg(), python=platform.python_version(),
                    units="CPU microseconds per primitive step, learning included")
    store.atomic_write(out.with_suffix(".json"),
                       lambda p: p.write_text(json.dumps(manifest, indent=2) + "\n"))
    print(f"\nwrote {out} and {out.with_suffix('.json')}")


if __name__ == "__main__":
    main()
