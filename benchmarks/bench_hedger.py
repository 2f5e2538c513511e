"""Cost of HEDGER's predictions and updates against the number of stored samples.

Definitions (printed with the results):

* **query**: one (state, action) prediction, ``QFunction.predict`` on a batch of one.
* **agent step**: everything HEDGER does per step of experience: one greedy choice
  (``predict_all`` over the 4 actions at a state, then ``greedy_action``) plus one Algorithm-2
  update (``QFunction.train``: 4 predictions at s', one at s, the insert and the neighbours'
  updates; tree rebuilds included when they fall in the timed step).

Setting: 2D states uniform in the 105 x 50 field, 4 actions, Table 2.1's parameters, with WA
and LWR. The baseline, in the same run, makes the same predictions by brute force: the distances
to every sample of the query's action (numpy), the k_max nearest within d_max, then the same
hull test and WA/LWR through ``hrl.hedger``'s pure functions.

Each cost is a distribution over many timed calls (``time.perf_counter_ns`` around each call);
the table gives the median and the interquartile range in microseconds, and the mean (which,
for agent steps, includes the amortised tree rebuilds). Agent steps grow the sample set, so
each timed sequence of steps starts from a freshly built set and adds at most 5% to it.

Run with one process: ``python benchmarks/bench_hedger.py`` (``--help`` for the options);
``--compare FILE`` also times another version of ``hedger.py`` (e.g. a saved copy of the
previous one), interleaved call by call with the installed one on the same data, so that the
speed-up is measured under the same load.
"""

from __future__ import annotations

import argparse
import datetime
import importlib.util
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy

import hrl.hedger as H
from hrl.agent import greedy_action

FIELD = np.array([105.0, 50.0])
N_ACTIONS = 4
STEP = 5.0  # length of a primitive move in the 2D world (a 5 m step)
SIZES = (1_000, 3_000, 10_000, 30_000, 50_000, 100_000)
COLUMNS = ("impl", "method", "n_samples", "op", "reps", "median_us", "q25_us", "q75_us",
           "mean_us")


# ----------------------------------------------------------------------------------------------
# The brute-force baseline.


class BruteQ:
    """The same Q-function as ``hrl.hedger.QFunction`` with exhaustive neighbour search.

    Each action's samples are kept in their own array; a query computes the distances to all of
    them. Hull test, weights and WA/LWR are ``hrl.hedger``'s pure functions.
    """

    def __init__(self, n_actions: int, state_dim: int, params: H.HedgerParams):
        self.params = params
        self.n_actions = n_actions
        self.state_dim = state_dim
        self._s = [np.empty((1024, state_dim)) for _ in range(n_actions)]
        self._q = [np.empty(1024) for _ in range(n_actions)]
        self._n = [0] * n_actions

    def add(self, state, action: int, q: float) -> None:
        n = self._n[action]
        if n == len(self._q[action]):
            self._s[action] = np.concatenate([self._s[action], np.empty_like(self._s[action])])
            self._q[action] = np.concatenate([self._q[action], np.empty_like(self._q[action])])
        self._s[action][n] = state
        self._q[action][n] = q
        self._n[action] = n + 1

    def _predict_one(self, x: np.ndarray, a: int):
        """Prediction, neighbour indices (within action a) and weights for one query."""
        p = self.params
        n = self._n[a]
        pts = self._s[a][:n]
        d = np.sqrt(np.sum(np.square(pts - x), axis=1))
        cand = np.flatnonzero(d <= p.d_max)
        if len(cand) > p.k_max:
            cand = cand[np.argpartition(d[cand], p.k_max - 1)[: p.k_max]]
        cand = cand[np.lexsort((cand, d[cand]))]
        if len(cand) < p.k_min:
            return p.q_default, cand[:0], np.zeros(0)
        nb = pts[cand][None]
        x1 = x[None]
        if p.hull != "none":
            mask = np.ones((1, len(cand)), dtype=bool)
            if not H.hull_inside(nb, mask, x1, intercept=p.hull == "intercept")[0]:
                return p.q_default, cand[:0], np.zeros(0)
        w = H.gaussian_weights(d[cand], p.h)[None]
        vals = self._q[a][cand][None]
        if p.method == "wa":
            q = H.weighted_average(vals, w)[0]
        else:
            q = H.local_regression(nb, vals, w, x1)[0]
        return float(q), cand, w[0]

    def predict(self, states, actions) -> np.ndarray:
        states = np.asarray(states, dtype=float).reshape(-1, self.state_dim)
        return np.array([self._predict_one(x, int(a))[0] for x, a in
                         zip(states, actions, strict=True)])

    def predict_all(self, state) -> np.ndarray:
        return self.predict(np.broadcast_to(state, (self.n_actions, self.state_dim)),
                            range(self.n_actions))

    def train(self, state, action, reward, next_state, discount) -> float:
        p = self.params
        state = np.asarray(state, dtype=float)
        q_next = self.predict_all(next_state).max() if discount > 0 else 0.0
        q_t, used, w = self._predict_one(state, action)
        q_new = q_t + p.alpha * (reward + discount * q_next - q_t)
        self.add(state, action, q_new)
        qa = self._q[action]
        qa[used] += p.alpha * w * (q_new - qa[used])
        return q_new


# ----------------------------------------------------------------------------------------------
# Workload.


def build(factory, n: int, seed: int):
    """A Q-function of ``n`` samples, states uniform in the field, values uniform in [0, 1000)."""
    rng = np.random.default_rng(seed)
    qf = factory()
    states = rng.uniform(0.0, 1.0, (n, 2)) * FIELD
    actions = rng.integers(N_ACTIONS, size=n)
    values = rng.uniform(0.0, 1000.0, n)
    for s, a, v in zip(states, actions, values, strict=True):
        qf.add(s, int(a), float(v))
    return qf


def time_queries(qfs: dict, reps: int, rng: np.random.Generator) -> dict:
    """Times ``reps`` random single queries on each Q-function, interleaved call by call."""
    states = rng.uniform(0.0, 1.0, (reps, 2)) * FIELD
    actions = rng.integers(N_ACTIONS, size=reps)
    out = {label: np.empty(reps) for label in qfs}
    for i in range(reps):
        s, a = states[i: i + 1], actions[i: i + 1]
        for label, qf in qfs.items():
            t0 = time.perf_counter_ns()
            qf.predict(s, a)
            out[label][i] = time.perf_counter_ns() - t0
    return {label: us / 1e3 for label, us in out.items()}


def time_steps(factories: dict, n: int, reps: int, seed: int) -> dict:
    """Agent steps: greedy choice + Algorithm 2, from fresh sets grown by at most 5% each.

    Every implementation gets the same sample sets and the same experiences (each its own
    generator for the greedy tie-breaks, seeded alike), interleaved step by step.
    """
    per_build = max(50, n // 20)
    out = {label: [] for label in factories}
    rng = np.random.default_rng(seed + 1)
    build_seed = seed
    gamma = H.HedgerParams().gamma
    moves = np.array([[STEP, 0.0], [-STEP, 0.0], [0.0, STEP], [0.0, -STEP]])
    done = 0
    while done < reps:
        qfs = {label: build(f, n, build_seed) for label, f in factories.items()}
        tie_rngs = {label: np.random.default_rng(build_seed) for label in factories}
        build_seed += 1
        todo = min(per_build, reps - done)
        states = rng.uniform(0.0, 1.0, (todo, 2)) * FIELD
        nexts = np.clip(states + moves[rng.integers(N_ACTIONS, size=todo)], 0.0, FIELD)
        rewards = np.where(rng.random(todo) < 0.01, 1000.0, 0.0)
        for i in range(todo):
            for label, qf in qfs.items():
                t0 = time.perf_counter_ns()
                a = greedy_action(qf.predict_all(states[i]), tie_rngs[label])
                qf.train(states[i], a, rewards[i], nexts[i], gamma)
                out[label].append(time.perf_counter_ns() - t0)
        done += todo
    return {label: np.array(us) / 1e3 for label, us in out.items()}


def summary(impl, method, n, op, us: np.ndarray) -> dict:
    q25, med, q75 = np.percentile(us, [25, 50, 75])
    return dict(impl=impl, method=method, n_samples=n, op=op, reps=len(us), median_us=med,
                q25_us=q25, q75_us=q75, mean_us=us.mean())


# ----------------------------------------------------------------------------------------------
# Output.


def write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def git_commit() -> str:
    try:
        root = Path(__file__).resolve().parent.parent
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                             text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "hrl/hedger.py"],
                               capture_output=True, text=True, check=True).stdout.strip()
        return out + ("+dirty(hrl/hedger.py)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def print_table(rows: list[dict]) -> None:
    print(f"{'impl':<10}{'method':<7}{'n':>8}  {'op':<11}{'median':>10}{'IQR':>20}{'mean':>10}"
          "   (microseconds)")
    for r in rows:
        iqr = f"[{r['q25_us']:.1f}, {r['q75_us']:.1f}]"
        print(f"{r['impl']:<10}{r['method']:<7}{r['n_samples']:>8}  {r['op']:<11}"
              f"{r['median_us']:>10.1f}{iqr:>20}{r['mean_us']:>10.1f}")


def print_checks(rows: list[dict], compare: str | None) -> None:
    med = {(r["impl"], r["method"], r["n_samples"], r["op"]): r["median_us"] for r in rows}
    sizes = sorted({r["n_samples"] for r in rows})
    impls = [i for i in dict.fromkeys(r["impl"] for r in rows) if i != "brute"]
    print("\nRatios of medians: growth = step(n) / step(smallest n); vs brute = brute / impl"
          + (f"; speed-up = {compare} / impl" if compare else ""))
    for impl in impls:
        for method in dict.fromkeys(r["method"] for r in rows):
            for n in sizes:
                def get(who, op, n=n, method=method):
                    return med.get((who, method, n, op))
                parts = [f"{impl:<8}{method:<4}{n:>8}"]
                if get(impl, "step") and get(impl, "step", sizes[0]):
                    growth = get(impl, "step") / get(impl, "step", sizes[0])
                    parts.append(f"step growth {growth:5.2f}x")
                for op in ("query", "step"):
                    if get(impl, op) and get("brute", op):
                        parts.append(f"{op} vs brute {get('brute', op) / get(impl, op):6.1f}x")
                    if compare and impl != compare and get(impl, op) and get(compare, op):
                        parts.append(f"{op} speed-up {get(compare, op) / get(impl, op):5.2f}x")
                print("  ".join(parts))
    for impl in impls:
        wa = [n for n in sizes if (impl, "wa", n, "step") in med]
        if not wa:
            continue
        print(f"\nTargets ({impl}, WA agent step, medians):")
        worst = max(med[(impl, "wa", n, "step")] for n in wa)
        print(f"  <= 100 us at every size: {'met' if worst <= 100 else 'NOT met'} "
              f"(worst {worst:.1f} us)")
        if 1_000 in wa and 100_000 in wa:
            g = med[(impl, "wa", 100_000, "step")] / med[(impl, "wa", 1_000, "step")]
            print(f"  growth 1k -> 100k <= 2x: {'met' if g <= 2 else 'NOT met'} ({g:.2f}x)")
        if ("brute", "wa", 50_000, "step") in med and 50_000 in wa:
            r = med[("brute", "wa", 50_000, "step")] / med[(impl, "wa", 50_000, "step")]
            print(f"  >= 5x faster than brute force at 50k: {'met' if r >= 5 else 'NOT met'} "
                  f"({r:.1f}x)")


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
    ap.add_argument("--methods", nargs="+", default=["wa", "lwr"], choices=H.METHODS)
    ap.add_argument("--reps", type=int, default=2000,
                    help="timed queries and timed agent steps per case (default: %(default)s)")
    ap.add_argument("--brute-reps", type=int, default=500,
                    help="timed calls per case for the brute-force baseline (default: %(default)s)")
    ap.add_argument("--no-brute", action="store_true", help="skip the brute-force baseline")
    ap.add_argument("--label", default="hedger",
                    help="name of the installed hrl.hedger in the output (default: %(default)s)")
    ap.add_argument("--compare", default=None, metavar="FILE",
                    help="also time this hedger.py file (e.g. a saved previous version), "
                         "interleaved call by call with hrl.hedger on the same data")
    ap.add_argument("--compare-label", default="before",
                    help="its name in the output (default: %(default)s)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="data/benchmarks/hedger.csv",
                    help="CSV output; a JSON manifest is written beside it (default: %(default)s)")
    args = ap.parse_args(argv)

    mods = {args.label: H}
    if args.compare:
        mods = {args.compare_label: load_hedger(args.compare), **mods}
    print(__doc__.split("\n\n")[1])
    print(f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')}\n")
    rows = []
    for method in args.methods:
        factories = {label: (lambda m=m, method=method:
                             m.QFunction(N_ACTIONS, 2, m.HedgerParams(method=method)))
                     for label, m in mods.items()}
        brute = {"brute": lambda method=method: BruteQ(N_ACTIONS, 2,
                                                       H.HedgerParams(method=method))}
        groups = [(factories, args.reps)] + ([] if args.no_brute else [(brute, args.brute_reps)])
        for n in args.sizes:
            for group, reps in groups:
                qfs = {label: build(f, n, args.seed) for label, f in group.items()}
                time_queries(qfs, min(reps, 100), np.random.default_rng(args.seed + 99))
                queries = time_queries(qfs, reps, np.random.default_rng(args.seed + 7))
                steps = time_steps(group, n, reps, args.seed)
                new = []
                for label in group:
                    new.append(summary(label, method, n, "query", queries[label]))
                    new.append(summary(label, method, n, "step", steps[label]))
                rows += new
                print_table(new)
                sys.stdout.flush()

    print()
    print_table(rows)
    print_checks(rows, args.compare_label if args.compare else None)

    out = Path(args.out)
    lines = [",".join(COLUMNS)]
    for r in rows:
        lines.append(",".join(f"{r[c]:.3f}" if isinstance(r[c], float) else str(r[c])
                              for c in COLUMNS))
    write_atomic(out, "\n".join(lines) + "\n")
    manifest = dict(
        script="benchmarks/bench_hedger.py", argv=sys.argv[1:] if argv is None else argv,
        date=datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        git_commit=git_commit(), hedger=H.__file__,
        compare=(args.compare and {"label": args.compare_label, "file": args.compare}),
        numpy=np.__version__, scipy=scipy.__version__, python=platform.python_version(),
        machine=platform.machine(), processor=platform.processor(), node=platform.node(),
        platform=platform.platform(), cpu_count=os.cpu_count(),
        openblas_coretype=os.environ.get("OPENBLAS_CORETYPE"),
        definitions={"query": "one (state, action) prediction (QFunction.predict, batch of 1)",
                     "step": "predict_all over the 4 actions + greedy_action + one "
                             "QFunction.train (Algorithm 2)"},
        units="microseconds per call; median, 25th/75th percentiles, mean")
    write_atomic(out.with_suffix(".json"), json.dumps(manifest, indent=2) + "\n")
    print(f"\nwrote {out} and {out.with_suffix('.json')}")


if __name__ == "__main__":
    main()
