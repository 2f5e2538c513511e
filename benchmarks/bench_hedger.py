"""Cost of HEDGER's predictions and updates against the number of stored samples.

Definitions (printed with the results):

* **query**: one (state, action) prediction, ``QFunction.predict`` on a batch of one.
* **agent step**: everything HEDGER does per step of experience: one greedy choice
  (``predict_all`` over the 4 actions at a state, then ``greedy_action``) plus one Algorithm-2
  update (``QFunction.train``: 4 predictions at s', one at s, the insert and the neighbours'
  updates).

Implementations, timed in one run and interleaved call by call on the same data:

* ``compiled``: ``hrl.core.hedger.QFunction``, the compiled kernels of ``hrl.core.kernels``
  (the default);
* ``reference``: ``QFunction(compiled=False)``, the numpy reference: brute-force distances to
  every sample of the query's action, then the pure functions of ``hrl.core.hedger``;
* ``previous`` (with ``--compare FILE``): another version of ``hedger.py``, e.g. the numpy
  implementation before the compiled core (a cKDTree bulk and a brute-force tail).

Workloads: 2D states uniform in the 105 x 50 field with Table 2.1's parameters, and 4D states
uniform in a 12 x 8 x 12 x 8 box (the humanoid's two field corners) with Table 2.2's (d_max 5,
h 2.5); 4 actions, values uniform in [0, 1000); WA and LWR; hull test with the intercept.

Each cost is a distribution over many timed calls (``time.perf_counter_ns`` around each call);
the table gives the median and the interquartile range in microseconds, and the mean. Agent
steps grow the sample set, so each timed sequence of steps starts from a freshly built set and
adds at most 5% to it.

Run with one process on a quiet machine: ``python benchmarks/bench_hedger.py`` (``--help`` for
the options).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import time

import numpy as np
import results  # benchmarks/results.py, beside this script

import hrl.core.hedger as H
from hrl.core.agent import greedy_action

N_ACTIONS = 4
#: Per state dimension: the box the states are drawn from, the length of a move, and HEDGER's
#: parameters (Table 2.1 for the 2D world, Table 2.2 for the humanoid's 4D corner state).
WORKLOADS = {
    2: (np.array([105.0, 50.0]), 5.0, {}),
    4: (np.array([12.0, 8.0, 12.0, 8.0]), 0.5, {"d_max": 5.0, "h": 2.5}),
}
SIZES = (1_000, 3_000, 10_000, 30_000, 100_000)
COLUMNS = ("impl", "dim", "method", "n_samples", "op", "reps", "median_us", "q25_us",
           "q75_us", "mean_us")


# ----------------------------------------------------------------------------------------------
# Workload.


def build(factory, n: int, seed: int, field: np.ndarray):
    """A Q-function of ``n`` samples, states uniform in ``field``, values uniform in [0, 1000)."""
    rng = np.random.default_rng(seed)
    qf = factory()
    states = rng.uniform(0.0, 1.0, (n, len(field))) * field
    actions = rng.integers(N_ACTIONS, size=n)
    values = rng.uniform(0.0, 1000.0, n)
    for s, a, v in zip(states, actions, values, strict=True):
        qf.add(s, int(a), float(v))
    return qf


def time_queries(qfs: dict, reps: int, rng: np.random.Generator, field: np.ndarray) -> dict:
    """Times ``reps`` random single queries on each Q-function, interleaved call by call."""
    states = rng.uniform(0.0, 1.0, (reps, len(field))) * field
    actions = rng.integers(N_ACTIONS, size=reps)
    out = {label: np.empty(reps) for label in qfs}
    for i in range(reps):
        s, a = states[i: i + 1], actions[i: i + 1]
        for label, qf in qfs.items():
            t0 = time.perf_counter_ns()
            qf.predict(s, a)
            out[label][i] = time.perf_counter_ns() - t0
    return {label: us / 1e3 for label, us in out.items()}


def time_steps(factories: dict, n: int, reps: int, seed: int, field: np.ndarray,
               step: float) -> dict:
    """Agent steps: greedy choice + Algorithm 2, from fresh sets grown by at most 5% each.

    Every implementation gets the same sample sets and the same experiences (each its own
    generator for the greedy tie-breaks, seeded alike), interleaved step by step.
    """
    per_build = max(50, n // 20)
    out = {label: [] for label in factories}
    rng = np.random.default_rng(seed + 1)
    build_seed = seed
    gamma = H.HedgerParams().gamma
    dim = len(field)
    moves = np.vstack([np.eye(dim), -np.eye(dim)]) * step
    done = 0
    while done < reps:
        qfs = {label: build(f, n, build_seed, field) for label, f in factories.items()}
        tie_rngs = {label: np.random.default_rng(build_seed) for label in factories}
        build_seed += 1
        todo = min(per_build, reps - done)
        states = rng.uniform(0.0, 1.0, (todo, dim)) * field
        nexts = np.clip(states + moves[rng.integers(len(moves), size=todo)], 0.0, field)
        rewards = np.where(rng.random(todo) < 0.01, 1000.0, 0.0)
        for i in range(todo):
            for label, qf in qfs.items():
                t0 = time.perf_counter_ns()
                a = greedy_action(qf.predict_all(states[i]), tie_rngs[label])
                qf.train(states[i], a, rewards[i], nexts[i], gamma)
                out[label].append(time.perf_counter_ns() - t0)
        done += todo
    return {label: np.array(us) / 1e3 for label, us in out.items()}


def summary(impl, dim, method, n, op, us: np.ndarray) -> dict:
    q25, med, q75 = np.percentile(us, [25, 50, 75])
    return dict(impl=impl, dim=dim, method=method, n_samples=n, op=op, reps=len(us),
                median_us=med, q25_us=q25, q75_us=q75, mean_us=us.mean())


# ----------------------------------------------------------------------------------------------
# Output.


def print_table(rows: list[dict]) -> None:
    print(f"{'impl':<11}{'dim':>4} {'method':<7}{'n':>8}  {'op':<7}{'median':>10}{'IQR':>22}"
          f"{'mean':>10}   (microseconds)")
    for r in rows:
        iqr = f"[{r['q25_us']:.1f}, {r['q75_us']:.1f}]"
        print(f"{r['impl']:<11}{r['dim']:>4} {r['method']:<7}{r['n_samples']:>8}  {r['op']:<7}"
              f"{r['median_us']:>10.1f}{iqr:>22}{r['mean_us']:>10.1f}")


def print_checks(rows: list[dict]) -> None:
    """The ratios and the targets (WA step <= 25 us, LWR <= 40 us, growth 1k -> 100k <= 1.5x)."""
    med = {(r["impl"], r["dim"], r["method"], r["n_samples"], r["op"]): r["median_us"]
           for r in rows}
    impls = list(dict.fromkeys(r["impl"] for r in rows))
    print("\nRatios of medians (agent steps): other implementation / compiled")
    for (impl, dim, method, n, op), us in med.items():
        if impl == "compiled" and op == "step":
            parts = [f"{dim}D {method:<4}{n:>8}  compiled {us:7.1f} us"]
            for other in impls:
                if other != "compiled" and (other, dim, method, n, op) in med:
                    parts.append(f"{other} {med[(other, dim, method, n, op)] / us:7.1f}x")
            print("  ".join(parts))
    print("\nTargets (compiled, median agent step):")
    for (dim, method), target in {(d, m): (25.0 if m == "wa" else 40.0)
                                  for (_, d, m, _, _) in med}.items():
        steps = {n: us for (i, d, m, n, op), us in med.items()
                 if (i, d, m, op) == ("compiled", dim, method, "step")}
        if not steps:
            continue
        worst = max(steps.values())
        line = (f"  {dim}D {method}: <= {target:.0f} us at every size: "
                f"{'met' if worst <= target else 'NOT met'} (worst {worst:.1f} us)")
        if 1_000 in steps and 100_000 in steps:
            g = steps[100_000] / steps[1_000]
            line += f"; growth 1k -> 100k <= 1.5x: {'met' if g <= 1.5 else 'NOT met'} ({g:.2f}x)"
        print(line)


def load_hedger(path: str):
    spec = importlib.util.spec_from_file_location("hedger_under_test", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="'query' = one (state, action) prediction; 'agent step' "
                                        "= predict_all over the 4 actions + one QFunction.train.")
    ap.add_argument("--sizes", type=int, nargs="+", default=list(SIZES),
                    help="numbers of stored samples (default: %(default)s)")
    ap.add_argument("--dims", type=int, nargs="+", default=sorted(WORKLOADS),
                    choices=sorted(WORKLOADS), help="state dimensions (default: %(default)s)")
    ap.add_argument("--methods", nargs="+", default=["wa", "lwr"], choices=H.METHODS)
    ap.add_argument("--reps", type=int, default=2000,
                    help="timed queries and timed agent steps per case (default: %(default)s)")
    ap.add_argument("--slow-reps", type=int, default=200,
                    help="timed calls per case for the numpy implementations (default: "
                         "%(default)s)")
    ap.add_argument("--no-reference", action="store_true", help="skip the numpy reference")
    ap.add_argument("--compare", default=None, metavar="FILE",
                    help="also time this hedger.py file (e.g. the previous numpy version: "
                         "git show 8c4725e:hrl/hedger.py > /tmp/hedger_previous.py)")
    ap.add_argument("--compare-label", default="previous",
                    help="its name in the output (default: %(default)s)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="data/benchmarks/hedger.csv",
                    help="CSV output; a JSON manifest is written beside it (default: %(default)s)")
    args = ap.parse_args(argv)
    for what, values in (("sizes", args.sizes), ("reps", [args.reps]),
                         ("slow-reps", [args.slow_reps])):
        if min(values) < 1:
            ap.error(f"--{what} must be >= 1, got {min(values)}")

    H.warm_up()
    print(__doc__.split("\n\n", 1)[1].rsplit("\n\n", 1)[0])
    print(f"\nOPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')}\n")
    previous = load_hedger(args.compare) if args.compare else None
    rows = []
    for dim in args.dims:
        field, step, params = WORKLOADS[dim]
        for method in args.methods:
            def make(module, dim=dim, method=method, params=params, **kw):
                return lambda: module.QFunction(N_ACTIONS, dim,
                                                module.HedgerParams(method=method, **params),
                                                **kw)
            groups = [({"compiled": make(H)}, args.reps)]
            slow = {} if args.no_reference else {"reference": make(H, compiled=False)}
            if previous is not None:
                slow[args.compare_label] = make(previous)
            if slow:
                groups.append((slow, args.slow_reps))
            for n in args.sizes:
                for group, reps in groups:
                    qfs = {label: build(f, n, args.seed, field) for label, f in group.items()}
                    time_queries(qfs, min(reps, 50), np.random.default_rng(args.seed + 99), field)
                    queries = time_queries(qfs, reps, np.random.default_rng(args.seed + 7), field)
                    steps = time_steps(group, n, reps, args.seed, field, step)
                    new = []
                    for label in group:
                        new.append(summary(label, dim, method, n, "query", queries[label]))
                        new.append(summary(label, dim, method, n, "step", steps[label]))
                    rows += new
                    print_table(new)
                    sys.stdout.flush()

    print()
    print_table(rows)
    print_checks(rows)

    results.write(
        args.out, rows, COLUMNS, "benchmarks/bench_hedger.py", argv, decimals=3,
        hedger=H.__file__,
        compare=(args.compare and {"label": args.compare_label, "file": args.compare}),
        openblas_coretype=os.environ.get("OPENBLAS_CORETYPE"),
        definitions={"query": "one (state, action) prediction (QFunction.predict, batch of 1)",
                     "step": "predict_all over the 4 actions + greedy_action + one "
                             "QFunction.train (Algorithm 2)"},
        units="microseconds per call; median, 25th/75th percentiles, mean")


if __name__ == "__main__":
    main()
