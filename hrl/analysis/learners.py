"""The learners compared: their cumulative measures for reading and their Welch tests.

Tables 3.3 and 4.2 (steps and decisions per learner, beside the thesis's) with §3.5's and
§4.5's tests, the humanoid's learners (simulated time, decisions, falls) with theirs, and the
options' use. ``per``: learner's key → :func:`hrl.analysis.common.cumulative` of its runs.
:func:`per_learner_values` and :func:`per_learner_table` build every such table, here and in
:mod:`hrl.analysis.ch2_field`.
"""

from __future__ import annotations

from collections.abc import Callable

import pandas as pd

from hrl.analysis import stats
from hrl.analysis.tables import p_value, sig, whole

SIDES = {"greater": ">", "less": "<", "two-sided": "≠"}


def per_learner_values(per: dict, row: Callable, columns: list[str]) -> pd.DataFrame:
    """One row of numbers per learner: ``row(key, p)`` for each ``key → p`` of ``per``.

    Indexed by the learners' keys, in the order of ``per``, with ``columns``.
    """
    return pd.DataFrame.from_dict({key: row(key, p) for key, p in per.items()}, orient="index",
                                  columns=columns)


def per_learner_table(values: pd.DataFrame, labels: dict, shown: dict) -> pd.DataFrame:
    """``values`` (one row per learner) for reading: the learner's label, then ``shown``.

    ``labels``: key → the learner's label; ``shown``: header → (column of ``values``, how a
    number of it prints), in the order of the table's columns.
    """
    return pd.DataFrame({
        "Learner": [labels[k] for k in values.index],
        **{header: [show(v) for v in values[column]] for header, (column, show) in shown.items()},
    })


def _hypotheses(tests: pd.DataFrame, mean: Callable) -> list[str]:
    """Each test's H₁ for reading, the mean of learner ``k`` said as ``mean(k)``."""
    return [f"{mean(a)} {SIDES[alt]} {mean(b)}"
            for a, b, alt in zip(tests.a, tests.b, tests.alternative, strict=True)]


def learner_table_values(per: dict, printed: dict) -> pd.DataFrame:
    """Tables 3.3 and 4.2's numbers: mean and variance of cumulative steps and of decisions.

    One row per learner, beside the thesis's (NaN where the thesis has none). ``per``: key →
    :func:`~hrl.analysis.common.cumulative`.
    """
    def row(key, p):
        return (*stats.mean_variance(p.steps), *stats.mean_variance(p.decisions),
                *printed.get(key, (float("nan"), float("nan"))))

    return per_learner_values(per, row, [
        "steps_mean", "steps_var", "decisions_mean", "decisions_var", "thesis_mean",
        "thesis_var"])


def learner_table(values: pd.DataFrame, labels: dict) -> pd.DataFrame:
    """Table 3.3 or 4.2 for reading: means as whole numbers (1280), variances to 3 figures."""
    return per_learner_table(values, labels, {
        "X̄, primitive steps": ("steps_mean", whole),
        "s², primitive steps": ("steps_var", sig),
        "X̄, decisions": ("decisions_mean", whole),
        "s², decisions": ("decisions_var", sig),
        "X̄, thesis": ("thesis_mean", whole),
        "s², thesis": ("thesis_var", sig),
    })


def learner_welch_tests(per: dict, printed) -> pd.DataFrame:
    """§3.5's or §4.5's Welch tests on Table 3.3's or 4.2's distributions, in both units.

    With the thesis's sidedness and p-values. Columns: ``a``, ``b``, ``alternative`` (for μ_a
    against μ_b), ``p_steps``, ``p_decisions``, ``p_thesis``.
    """
    return _welch_tests(per, printed, "steps").rename(
        columns={"p_value": "p_steps", "thesis": "p_thesis"})


def _welch_tests(per: dict, pairs, column: str) -> pd.DataFrame:
    """Welch's tests of ``column`` and of the decisions, one row per (a, b, alternative, thesis).

    Columns: ``a``, ``b``, ``alternative``, ``p_value`` (of ``column``), ``p_decisions``,
    ``thesis`` (what the thesis printed or said, passed through).
    """
    rows = [(a, b, alternative, stats.welch(per[a][column], per[b][column], alternative),
             stats.welch(per[a].decisions, per[b].decisions, alternative), thesis)
            for a, b, alternative, thesis in pairs]
    return pd.DataFrame(rows, columns=["a", "b", "alternative", "p_value", "p_decisions",
                                       "thesis"])


def learner_welch_table(tests: pd.DataFrame, section: str) -> pd.DataFrame:
    """The tests for reading: H₁ and the p-values, ours in both units and the thesis's."""
    return pd.DataFrame({
        "H₁ (H₀: equal means)": _hypotheses(tests, lambda k: f"μ_{k}"),
        "p, primitive steps (ours)": [p_value(p) for p in tests.p_steps],
        "p, decisions (ours)": [p_value(p) for p in tests.p_decisions],
        f"p, thesis ({section})": [p_value(p) for p in tests.p_thesis],
    })


def option_use(per: pd.DataFrame, runs: int) -> tuple[float, float]:
    """Option calls per run, and primitive steps per call, over all experiments.

    ``per``: :func:`~hrl.analysis.common.cumulative`; ``runs``: runs per experiment.
    """
    calls = per.option_calls.sum()
    return float(calls / (runs * len(per))), float(per.option_steps.sum() / calls)


def field_table_values(per: dict) -> pd.DataFrame:
    """Cumulative simulated time after all runs (hours), decisions and falls, per learner.

    ``per``: key → :func:`~hrl.analysis.common.cumulative` of a 3D experiment. Columns: ``n``
    (experiments), ``hours_mean``, ``hours_var``, ``decisions_mean``, ``decisions_var``,
    ``falls_mean``.
    """
    def row(_key, p):
        return (len(p), *stats.mean_variance(p.sim_seconds / 3600.0),
                *stats.mean_variance(p.decisions), float(p.falls.mean()))

    return per_learner_values(per, row, [
        "n", "hours_mean", "hours_var", "decisions_mean", "decisions_var", "falls_mean"])


def field_table(values: pd.DataFrame, labels: dict) -> pd.DataFrame:
    """The 3D learners' cumulative time, decisions and falls for reading."""
    return per_learner_table(values, labels, {
        "Experiments": ("n", whole),
        "X̄ (h)": ("hours_mean", sig),
        "s² (h²)": ("hours_var", sig),
        "X̄ decisions": ("decisions_mean", whole),
        "s² decisions": ("decisions_var", sig),
        "Falls": ("falls_mean", sig),
    })


def field_welch_tests(per: dict, tests) -> pd.DataFrame:
    """The 3D learners compared on cumulative simulated time after all runs, seed for seed.

    ``per``: key → :func:`~hrl.analysis.common.cumulative` of a 3D experiment (indexed by
    seed); ``tests``: (a, b, alternative for μ_a against μ_b, the thesis's statement) tuples.
    Each pair is compared on the experiments both have (experiment k of every condition starts
    its runs where the others' do, so pairing them is valid): ``n`` of them, the difference
    ``hours`` = a − b with Welch's 95% interval ``hours_lo``/``hours_hi``, Welch's ``p_time``
    (the alternative given) and ``p_decisions``, and the paired t-test's two-sided ``p_paired``
    with its interval ``paired_lo``/``paired_hi``.
    """
    rows = []
    for a, b, alternative, thesis in tests:
        seeds = stats.common_seeds(per[a].sim_seconds, per[b].sim_seconds)
        x, y = per[a].loc[seeds], per[b].loc[seeds]
        interval = stats.welch_interval(x.sim_seconds / 3600.0, y.sim_seconds / 3600.0)
        pair = stats.paired(x.sim_seconds / 3600.0, y.sim_seconds / 3600.0)
        rows.append({"a": a, "b": b, "alternative": alternative, "n": len(seeds),
                     "hours": interval.diff, "hours_lo": interval.low,
                     "hours_hi": interval.high,
                     "p_time": stats.welch(x.sim_seconds, y.sim_seconds, alternative),
                     "p_decisions": stats.welch(x.decisions, y.decisions, alternative),
                     "p_paired": pair.p, "paired_lo": pair.low, "paired_hi": pair.high,
                     "thesis": thesis})
    return pd.DataFrame(rows)


def field_welch_table(tests: pd.DataFrame, labels: dict) -> pd.DataFrame:
    """The 3D tests for reading: H₁, the experiments compared, the difference and the p-values."""
    return pd.DataFrame({
        "H₁ (H₀: equal means)": _hypotheses(tests, lambda k: f"μ({labels[k]})"),
        "n": [whole(n) for n in tests.n],
        "First − second (h), 95%": [f"{sig(d)} ({sig(lo)} to {sig(hi)})" for d, lo, hi in
                                zip(tests.hours, tests.hours_lo, tests.hours_hi, strict=True)],
        "p, Welch": [p_value(p) for p in tests.p_time],
        "p, paired": [p_value(p) for p in tests.p_paired],
        "p, decisions": [p_value(p) for p in tests.p_decisions],
        "Thesis": list(tests.thesis),
    })
