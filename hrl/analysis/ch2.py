"""What chapter 2 computes from the cached runs of its 2D learners, WA and LWR.

Table 2.3 and the Welch tests of §2.5 with what they say in words, the run-0 table, Table 2.F
(the thesis's results beside ours), the compiled core against the previous implementation
(Table 2.A), the LWR fits (Table 2.C) and the benchmark (Table 2.B). The parameter tables
(2.1, 2.2) are in
:mod:`hrl.analysis.ch2_parameters`, the humanoid's flat learner in
:mod:`hrl.analysis.ch2_field`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from hrl.analysis import stats, thesis
from hrl.analysis.common import cut_share, label, learned_after, window_mean, window_runs
from hrl.analysis.tables import MISSING, p_value, sig, whole


def step_time(runs: pd.DataFrame) -> float:
    """Wall-clock seconds per step over all runs and experiments pooled."""
    return float(runs.seconds.sum() / runs.steps.sum())


def cpu_seconds_per_step(runs: pd.DataFrame) -> pd.Series:
    """CPU seconds per step of each experiment (seed), over all its runs."""
    g = runs.groupby("seed")[["cpu_seconds", "steps"]].sum()
    return g.cpu_seconds / g.steps


def run_summary(runs: pd.DataFrame) -> dict:
    """The numbers of the run-0 table for one experiment (all means over its experiments).

    ``run0``, ``run1``: mean steps of runs 0 and 1; ``run0_reached``: % of run 0s that reached
    the goal; ``late``: mean steps of runs 20 on; ``late_cut``: % of those cut;
    ``learned_after``: :func:`learned_after`; ``cumulative``: mean cumulative steps.
    """
    return {
        "run0": window_mean(runs, 0, 1),
        "run0_reached": 100.0 - cut_share(runs, 0, 1),
        "run1": window_mean(runs, 1, 2),
        "late": window_mean(runs, 20),
        "late_cut": cut_share(runs, 20),
        "learned_after": learned_after(runs),
        "cumulative": float(stats.per_experiment(runs).steps.mean()),
    }


def late_runs(runs: pd.DataFrame, start: int = 20) -> dict:
    """How the runs from ``start`` on end.

    ``cut``: the % of them cut; ``reached_mean``, ``reached_median``: the mean and median steps
    of those that reached the goal; ``stuck``: the number of experiments in which more than half
    of them were cut.
    """
    late = window_runs(runs, start)
    reached = late[late.reached_goal]
    per_seed_cut = 1.0 - late.groupby("seed").reached_goal.mean()
    return {"cut": cut_share(runs, start), "reached_mean": float(reached.steps.mean()),
            "reached_median": float(reached.steps.median()),
            "stuck": int((per_seed_cut > 0.5).sum())}


def phases(runs: pd.DataFrame) -> dict:
    """The late runs (where our LWR used to unlearn), over all experiments.

    ``mid``, ``end``: mean steps of runs 20–59 and 60–99; ``end_cut``: % of runs 80–99 cut.
    """
    return {"mid": window_mean(runs, 20, 60), "end": window_mean(runs, 60),
            "end_cut": cut_share(runs, 80)}


def run1_outcomes(runs: pd.DataFrame) -> tuple[list[int], list[int]]:
    """The experiments whose run 0 reached the goal, split by how their run 1 ended (Fig. 2.8).

    Returns (reached, cut): the seeds whose run 1 reached the goal and those whose run 1 was
    cut, each in increasing order.
    """
    first_two = runs[runs.run <= 1].pivot(index="seed", columns="run", values="reached_goal")
    found = first_two[first_two[0].astype(bool)].sort_index()
    ok = found[1].astype(bool)
    return [int(s) for s in found.index[ok]], [int(s) for s in found.index[~ok]]


#: Table 2.3's measures: column of stats.per_experiment → (its part and name, unit, scale from
#: the cached unit to the shown one).
MEASURES = {
    "steps": ("(a) steps to goal", "", 1.0),
    "seconds": ("(b) run time", "s", 1.0),
    "seconds_per_step": ("(c) run time per step", "ms", 1e3),
}


def table_2_3_values(ours: dict, previous: dict) -> pd.DataFrame:
    """Table 2.3's numbers: sample mean and variance after all runs over the experiments.

    ``ours`` and ``previous`` map a method ("wa", "lwr") to its runs table. One row per
    (method, source) with source "ours", "previous" or "thesis"; columns ``(measure, "mean")``
    and ``(measure, "var")`` for each measure of :data:`MEASURES`, in its shown unit (run time
    per step in ms, its variance in ms²).
    """
    rows, index = [], []
    for m in ("wa", "lwr"):
        per = {"ours": stats.per_experiment(ours[m]),
               "previous": stats.per_experiment(previous[m])}
        for source in ("ours", "previous", "thesis"):
            row = {}
            for key, (_, _, scale) in MEASURES.items():
                if source == "thesis":
                    mean, var = thesis.TABLE_2_3[key][m]
                else:
                    mean, var = stats.mean_variance(per[source][key])
                row[key, "mean"], row[key, "var"] = mean * scale, var * scale**2
            rows.append(row)
            index.append((m, source))
    columns = pd.MultiIndex.from_tuples([(key, part) for key in MEASURES
                                         for part in ("mean", "var")])
    return pd.DataFrame([[row[c] for c in columns] for row in rows], columns=columns,
                        index=pd.MultiIndex.from_tuples(index, names=["method", "source"]))


SOURCES = {"ours": "ours", "previous": "ours, previous implementation", "thesis": "thesis"}


def table_2_3(ours: dict, previous: dict) -> pd.DataFrame:
    """Table 2.3 for reading: a row per method and source, X̄ and s² of each measure.

    Steps are whole numbers (4160), the rest three significant figures (97.3, 8.91·10⁶).
    """
    values = table_2_3_values(ours, previous)
    out = {"Method": [f"{m.upper()}, {SOURCES[s]}" for m, s in values.index]}
    for key, (name, unit, _) in MEASURES.items():
        mean_unit = f" ({unit})" if unit else ""
        var_unit = f" ({unit}²)" if unit else ""
        show_mean = whole if key == "steps" and values[key, "mean"].max() < 1e5 else sig
        out[f"{name}: X̄{mean_unit}"] = [show_mean(v) for v in values[key, "mean"]]
        out[f"s²{var_unit}"] = [sig(v) for v in values[key, "var"]]
    return pd.DataFrame(out)


WELCH_MEASURES = {
    "steps": "(a) cumulative steps to goal",
    "seconds": "(b) cumulative run time",
    "seconds_per_step": "(c) run time per step",
    "cpu_seconds_per_step": "(c′) CPU time per step",
}


HYPOTHESES = {"two-sided": "μ_WA ≠ μ_LWR", "less": "μ_WA < μ_LWR", "greater": "μ_WA > μ_LWR"}


def printed_welch(key: str, variance_scale: float = 1.0) -> tuple[float, float, float]:
    """§2.5's Welch test of measure ``key`` recomputed from Table 2.3's printed numbers.

    Welch's t, its degrees of freedom r and the p-value of the thesis's alternative, from the
    table's means and variances (times ``variance_scale``, to try a reading of a misprint) for
    its 30 experiments a method.
    """
    (mw, vw), (ml, vl) = thesis.TABLE_2_3[key]["wa"], thesis.TABLE_2_3[key]["lwr"]
    t, r = stats.welch_from_summary(mw, vw * variance_scale, 30, ml, vl * variance_scale, 30)
    return t, r, stats.p_from_t(t, r, thesis.WELCH_2_5[key][0])


def welch_tests(wa: pd.DataFrame, lwr: pd.DataFrame) -> pd.DataFrame:
    """§2.5's Welch tests of WA against LWR on Table 2.3's per-experiment measures.

    With the thesis's alternatives, and test (c) again on CPU rather than wall-clock time.

    Index: the measures of :data:`WELCH_MEASURES`; columns ``alternative``, ``p`` (ours) and
    ``p_thesis`` (NaN where the thesis has no test).
    """
    per_wa, per_lwr = stats.per_experiment(wa), stats.per_experiment(lwr)
    rows = {}
    for key, (alternative, p_thesis) in thesis.WELCH_2_5.items():
        rows[key] = (alternative, stats.welch(per_wa[key], per_lwr[key], alternative), p_thesis)
    rows["cpu_seconds_per_step"] = (
        "less", stats.welch(cpu_seconds_per_step(wa), cpu_seconds_per_step(lwr), "less"),
        float("nan"))
    return pd.DataFrame.from_dict(rows, orient="index", columns=["alternative", "p", "p_thesis"])


def welch_table(tests: pd.DataFrame) -> pd.DataFrame:
    """The Welch tests for reading: measure, H₁, our p and the thesis's (a dash where none)."""
    return pd.DataFrame({
        "Measure": [WELCH_MEASURES[k] for k in tests.index],
        "H₁": [HYPOTHESES[a] for a in tests.alternative],
        "p, ours": [p_value(p) for p in tests.p],
        "p, thesis (§2.5)": [p_value(p) for p in tests.p_thesis],
    })


def summary_table(variants: dict, walk, floor) -> pd.DataFrame:
    """Run 0, run 1 and learning speed of each experiment, for reading.

    ``variants`` maps an experiment's name to its runs; ``walk`` is the exact uniform random
    walk (``capped_mean``, ``p_reach``) and ``floor`` the best ε-greedy policy (``mean``), from
    :mod:`hrl.analysis.lattice`. "never" where the curve never settles; a dash where a row has no
    value.
    """
    rows = []
    for name, runs in variants.items():
        s = run_summary(runs)
        rows.append((label(name), whole(s["run0"]), whole(s["run0_reached"]), whole(s["run1"]),
                     whole(s["late"]),
                     "never" if s["learned_after"] is None else str(s["learned_after"]),
                     whole(s["cumulative"])))
    rows += [
        ("Thesis (§2.5, Table 2.3a, WA)", f"< {whole(thesis.RUN0_UNDER)}", MISSING,
         f"≈ {whole(thesis.RUN1_ABOUT)}", MISSING, f"≈ {thesis.LEARNED_AFTER_RUNS}",
         whole(thesis.TABLE_2_3["steps"]["wa"][0])),
        ("Uniform random walk (exact)", whole(walk.capped_mean), whole(100 * walk.p_reach),
         MISSING, MISSING, MISSING, MISSING),
        ("Best ε-greedy policy (exact)", MISSING, MISSING, MISSING, whole(floor.mean), MISSING,
         whole(100 * floor.mean)),
    ]
    return pd.DataFrame(rows, columns=[
        "Learner", "Run 0 (steps)", "Run 0 reached the goal (%)", "Run 1 (steps)",
        "Runs 20–99 (mean steps)", "Learned after run", "Cumulative steps"])


def differences_table(summaries: dict, ablations: dict, walk_mean: float, p_steps: float,
                      equal_shown: bool, tost_p: float, per_step: dict) -> pd.DataFrame:
    """Table 2.F: the thesis's 2D results beside ours, each with what explains the difference.

    Args:
        summaries: :func:`run_summary` of WA and of LWR (``"wa"``, ``"lwr"``).
        ablations: experiment name → its :func:`run_summary`; the row "closest ablation" names
            the one of fewest cumulative steps.
        walk_mean: the exact uniform random walk's mean steps (run 0 of any learner that learns
            nothing before its first reward).
        p_steps: Welch's two-sided p of WA against LWR in cumulative steps.
        equal_shown: whether the equivalence test at a tenth showed them equal.
        tost_p: that test's p.
        per_step: WA's and LWR's run time per step, in µs.
    """
    closest = min(ablations, key=lambda name: ablations[name]["cumulative"])
    thesis_steps = whole(thesis.TABLE_2_3["steps"]["wa"][0])
    printed = thesis.TABLE_2_3["seconds_per_step"]
    wa, lwr = summaries["wa"], summaries["lwr"]
    return pd.DataFrame([
        ("Run 0, mean steps", f"under {whole(thesis.RUN0_UNDER)}", whole(wa["run0"]),
         f"a uniform random walk: {whole(walk_mean)} exactly; nothing is learned before the "
         "first reward, so no learner of the thesis's kind can do better"),
        ("Run 1, mean steps", f"about {whole(thesis.RUN1_ABOUT)}",
         f"{whole(wa['run1'])} (WA), {whole(lwr['run1'])} (LWR)",
         "the same overfitting to run 0's detour (Fig. 2.8)"),
        ("Cumulative steps after 100 runs", thesis_steps, whole(wa["cumulative"]),
         "runs cut at 1000 steps after a stuck policy; see 'Why our learner needs more steps'"),
        ("WA against LWR, steps", "no difference found (p = 0.82)",
         f"{'no difference found' if p_steps >= 0.05 else 'different'} "
         f"(p = {p_value(p_steps)}; equal within a tenth "
         f"{'shown' if equal_shown else 'not shown'}, p = {p_value(tost_p)})",
         "the thesis's verdict; before the compiled core fixed LWR's rank decision, our LWR "
         "unlearned in its late runs and lost to WA"),
        ("Run time per step", f"{sig(1e3 * printed['wa'][0])} ms", f"{whole(per_step['wa'])} µs",
         "another machine and implementation; LWR / WA ratio "
         f"{sig(per_step['lwr'] / per_step['wa'])} (thesis "
         f"{sig(printed['lwr'][0] / printed['wa'][0])})"),
        ("Closest ablation, cumulative steps", thesis_steps,
         f"{whole(ablations[closest]['cumulative'])} ({label(closest)})",
         "learning from runs without reward as well; no ablation brings run 0 under 200 or "
         "settles within 20 runs"),
    ], columns=["Result", "Thesis", "Ours", "Why"])


def core_table(comparisons: dict) -> pd.DataFrame:
    """Table 2.A for reading, from experiment name → :func:`hrl.analysis.stats.compare_runs`."""
    rows = []
    for name, c in comparisons.items():
        differ = c["identical_seeds"] < c["seeds"]
        rows.append((label(name), whole(c["steps_old"]), whole(c["steps_new"]),
                     f"{c['identical_seeds']} of {c['seeds']}", whole(100 * c["identical_runs"]),
                     p_value(c["p"]) if differ else MISSING))
    return pd.DataFrame(rows, columns=[
        "Experiment", "Cumulative steps, previous", "Cumulative steps, compiled",
        "Experiments identical run for run", "Runs identical (%)", "Welch p (equal means)"])


def speedup(previous: pd.DataFrame, new: pd.DataFrame) -> float:
    """How many times fewer wall-clock seconds per step ``new`` takes than ``previous``."""
    return step_time(previous) / step_time(new)


def lwr_fit_table(variants: dict, wa: pd.DataFrame) -> pd.DataFrame:
    """Table 2.C for reading, from learner's label → runs.

    Each learner's mean cumulative steps, its late runs (:func:`phases`) and Welch's two-sided
    p against ``wa`` (a dash for WA itself).
    """
    cum_wa = stats.per_experiment(wa).steps
    rows = []
    for text, runs in variants.items():
        cum = stats.per_experiment(runs).steps
        ph = phases(runs)
        rows.append((text, whole(cum.mean()), whole(ph["mid"]), whole(ph["end"]),
                     whole(ph["end_cut"]),
                     MISSING if runs is wa else p_value(stats.welch(cum_wa, cum))))
    return pd.DataFrame(rows, columns=[
        "Learner", "Cumulative steps", "Runs 20–59 (mean steps)", "Runs 60–99 (mean steps)",
        "Runs 80–99 cut at 1000 steps (%)", "Welch p against WA"])


def _medians(bench: pd.DataFrame) -> pd.Series:
    return bench.set_index(["impl", "dim", "method", "op", "n_samples"])["median_us"]


def benchmark_summary(bench: pd.DataFrame) -> dict:
    """What the text says of the benchmark (``data/benchmarks/hedger.csv``).

    ``worst``, ``growth``: for each (dim, method) the compiled core's worst agent step in µs and
    its growth from the fewest to the most samples; ``speedup``: the median over 2D methods and
    sizes of the previous implementation's step time over the compiled core's.
    """
    med = _medians(bench)
    sizes = sorted(bench.n_samples.unique())
    worst, growth = {}, {}
    for dim, method in sorted(set(zip(bench.dim, bench.method, strict=True))):
        steps = [med["compiled", dim, method, "step", n] for n in sizes]
        worst[dim, method] = float(max(steps))
        growth[dim, method] = float(steps[-1] / steps[0])
    ratios = [med["previous", 2, m, "step", n] / med["compiled", 2, m, "step", n]
              for m in sorted(bench[bench.dim == 2].method.unique()) for n in sizes]
    return {"worst": worst, "growth": growth, "speedup": float(np.median(ratios))}


def benchmark_table(bench: pd.DataFrame) -> pd.DataFrame:
    """Table 2.B for reading.

    The compiled core's median query and agent step, and the previous and reference
    implementations' step with its ratio to the compiled core's.
    """
    med = _medians(bench)
    rows = []
    for (dim, method), group in bench.groupby(["dim", "method"], sort=True):
        for n in sorted(group.n_samples.unique()):
            step = med["compiled", dim, method, "step", n]
            others = [f"{whole(med[impl, dim, method, 'step', n])} "
                      f"({whole(med[impl, dim, method, 'step', n] / step)}×)"
                      for impl in ("previous", "reference")]
            rows.append((f"{dim}D", method.upper(), f"{n:,}",
                         sig(med["compiled", dim, method, "query", n]), sig(step), *others))
    return pd.DataFrame(rows, columns=[
        "State", "Method", "Samples", "Query (µs)", "Agent step (µs)",
        "Previous: step (µs)", "Reference: step (µs)"])


# --- What §2.5's three tests say, in words (the chapter's verdicts on WA against LWR) --------

_SHARED = "an LWR fit adds little to the search and the hull test that both methods share"


def cost_verdict(p_cost: float, lwr_costlier: bool, p_two_sided: float,
                 alpha: float = 0.05) -> str:
    """What the test of the cost per step says of LWR's extra cost, in a sentence.

    ``p_cost``: the thesis's one-sided Welch test (H₁: WA cheaper); ``lwr_costlier``: whether
    LWR's mean is the higher; ``p_two_sided``: the scorecard's two-sided p, said where LWR
    came out the cheaper.
    """
    if p_cost < alpha:
        return ("LWR's extra cost is significant, as in the thesis, though in the compiled core "
                f"{_SHARED}.")
    if lwr_costlier:
        return f"LWR's extra cost is not significant here: in the compiled core {_SHARED}."
    return (f"unlike the thesis, LWR is the cheaper of the two here, if not significantly (p = "
            f"{p_value(p_two_sided)} two-sided): in the compiled core {_SHARED}.")


def preference_verdict(p_steps: float, p_cost: float, lwr_costlier: bool, alike_shown: bool,
                       alpha: float = 0.05) -> str:
    """Whether §2.5's preference for WA stands: alike in learning, cheaper per step.

    ``alike_shown``: whether the scorecard shows the two learning alike within its margin.
    """
    if p_steps < alpha:
        return "here the methods do not even learn alike."
    learning = ("the methods are shown to learn alike within the margin, " if alike_shown else
                "no difference in learning is found, but neither is one ruled out, ")
    cost = ("and WA's lower cost per step is significant." if p_cost < alpha
            else "and WA's lower cost per step is not significant." if lwr_costlier
            else "and WA is not even the cheaper per step.")
    return learning + cost


def steps_verdict(p_steps: float, low: float, high: float, margin: float, tost_p: float,
                  alike_shown: bool, alpha: float = 0.05) -> str:
    """What §2.5's test of the steps says, with the 90% interval against the margin.

    ``low``/``high``: the 90% Welch interval of LWR's minus WA's mean cumulative steps;
    ``margin`` and ``tost_p``: the scorecard's equivalence margin and its two one-sided tests.
    """
    if p_steps < alpha:
        return "unlike the thesis, the difference is significant at the 5% level"
    return (f"as in the thesis, no difference is found at the 5% level; but the 90% interval of "
            f"LWR's minus WA's mean is {whole(low).replace('-', '−')} to "
            f"{whole(high).replace('-', '−')} steps, against a margin of ±{whole(margin)} (a "
            f"tenth of LWR's mean), and the two one-sided tests of a difference within that "
            f"margin give p = {p_value(tost_p)}: "
            + ("the two methods learn equally fast within it" if alike_shown else
               "these experiments cannot show that the two methods learn equally fast"))
