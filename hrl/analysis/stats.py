"""Per-experiment summaries of a runs table, and the one name the chapters use for statistics.

Cumulative measures per experiment (:func:`per_experiment`), mean curves with their bands
(:func:`curve`) and one experiment under two versions of the code (:func:`compare_runs`). The
tests, intervals and verdicts are written in :mod:`hrl.analysis.ttests`,
:mod:`hrl.analysis.intervals` and :mod:`hrl.analysis.verdicts`; the chapters and the scorecard
take them from here, under the same names.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

from hrl.analysis.intervals import (
    Equivalence,
    McNemar,
    Paired,
    WelchInterval,
    common_seeds,
    mcnemar,
    paired,
    relative_margin,
    tost_welch,
    unpaired_on_common,
    welch_interval,
)
from hrl.analysis.ttests import (
    ALTERNATIVES,
    p_from_t,
    student_statistic,
    welch,
    welch_from_summary,
    welch_statistic,
)
from hrl.analysis.verdicts import (
    BEYOND,
    CONSISTENT,
    CONTRADICTED,
    NOT_REPRODUCED,
    NOT_TESTABLE,
    REPRODUCED,
    SAME_DIRECTION,
    TOO_WIDE,
    VERDICTS,
    beyond_band,
    bootstrap_outside,
    bootstrap_share,
    holm,
    size_verdict,
    verdict,
)

__all__ = [
    # the summaries, written here
    "COUNTS", "band_quantile", "compare_runs", "curve", "mean_variance", "per_experiment",
    # hrl.analysis.ttests
    "ALTERNATIVES", "p_from_t", "student_statistic", "welch", "welch_from_summary",
    "welch_statistic",
    # hrl.analysis.intervals
    "Equivalence", "McNemar", "Paired", "WelchInterval", "common_seeds", "mcnemar", "paired",
    "relative_margin", "tost_welch", "unpaired_on_common", "welch_interval",
    # hrl.analysis.verdicts
    "BEYOND", "CONSISTENT", "CONTRADICTED", "NOT_REPRODUCED", "NOT_TESTABLE", "REPRODUCED",
    "SAME_DIRECTION", "TOO_WIDE", "VERDICTS", "beyond_band", "bootstrap_outside",
    "bootstrap_share", "holm", "size_verdict", "verdict",
]

#: Per-run counts that ``per_experiment`` sums when a table of runs has them.
COUNTS = ("decisions", "option_calls", "option_steps", "sim_seconds", "falls")


def per_experiment(runs: pd.DataFrame) -> pd.DataFrame:
    """Cumulative measures of each experiment (seed) after all its runs (Tables 2.3 and 3.3).

    Columns: ``steps`` (cumulative steps to goal), ``seconds`` (cumulative run time) and
    ``seconds_per_step`` (their ratio, Table 2.3c's RT/STG), and the sum of each of ``COUNTS``
    that the runs record (cumulative top-level decisions, option calls, ...).
    """
    g = runs.groupby("seed")
    out = pd.DataFrame({"steps": g["steps"].sum(), "seconds": g["seconds"].sum()})
    out["seconds_per_step"] = out["seconds"] / out["steps"]
    for column in COUNTS:
        if column in runs:
            out[column] = g[column].sum()
    return out


def mean_variance(values) -> tuple[float, float]:
    """Sample mean and sample variance (ddof 1), as Table 2.3 reports them."""
    values = np.asarray(values, dtype=float)
    return float(values.mean()), float(values.var(ddof=1))


def band_quantile(n: int, level: float = 0.95) -> float:
    """How many standard errors a ``level`` confidence band of a mean over ``n`` values spans.

    Either side of the mean: t((1 + level) / 2, n − 1), Student's quantile; 2.05 for 30.
    """
    if n < 2:
        raise ValueError(f"a confidence band needs at least 2 values, got {n}")
    return float(stats.t.ppf((1.0 + level) / 2.0, n - 1))


def curve(runs: pd.DataFrame, value: str = "steps", cumulative: bool = False) -> pd.DataFrame:
    """Mean over experiments of ``value`` per run, with a 95% band of the mean.

    The band is ± t(0.975, n − 1) standard errors, for n experiments.

    Returns a frame indexed by run with columns ``mean``, ``lo``, ``hi``.
    """
    wide = runs.pivot(index="run", columns="seed", values=value).astype(float)
    if cumulative:
        wide = wide.cumsum()
    mean = wide.mean(axis=1)
    n = wide.shape[1]
    half = band_quantile(n) * wide.std(axis=1, ddof=1) / np.sqrt(n)
    return pd.DataFrame({"mean": mean, "lo": mean - half, "hi": mean + half})


def compare_runs(new: pd.DataFrame, old: pd.DataFrame) -> dict:
    """How one experiment's runs moved between two versions of the code, seed by seed.

    Both tables must hold the same seeds and runs. Returns the mean cumulative steps of each,
    how many experiments (seeds) and what share of runs have identical steps, and the p-value
    of the two-sided Welch test of equal mean cumulative steps.
    """
    keys = ["seed", "run"]
    new, old = new.sort_values(keys), old.sort_values(keys)
    if not new[keys].reset_index(drop=True).equals(old[keys].reset_index(drop=True)):
        raise ValueError("the two tables must hold the same seeds and runs")
    cum_new, cum_old = per_experiment(new).steps, per_experiment(old).steps
    same_steps = new.steps.to_numpy() == old.steps.to_numpy()
    same_seed = pd.Series(same_steps).groupby(new.seed.to_numpy()).all()
    return {"steps_new": float(cum_new.mean()), "steps_old": float(cum_old.mean()),
            "identical_seeds": int(same_seed.sum()), "seeds": len(same_seed),
            "identical_runs": float(same_steps.mean()),
            "p": welch(cum_new, cum_old, "two-sided")}
