"""What the chapters compute from cached runs: per-experiment summaries and Welch's tests."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

ALTERNATIVES = ("two-sided", "less", "greater")


def per_experiment(runs: pd.DataFrame) -> pd.DataFrame:
    """Cumulative measures of each experiment (seed) after all its runs (Table 2.3).

    Columns: ``steps`` (cumulative steps to goal), ``seconds`` (cumulative run time) and
    ``seconds_per_step`` (their ratio, Table 2.3c's RT/STG).
    """
    g = runs.groupby("seed")
    out = pd.DataFrame({"steps": g["steps"].sum(), "seconds": g["seconds"].sum()})
    out["seconds_per_step"] = out["seconds"] / out["steps"]
    return out


def mean_variance(values) -> tuple[float, float]:
    """Sample mean and sample variance (ddof 1), as Table 2.3 reports them."""
    values = np.asarray(values, dtype=float)
    return float(values.mean()), float(values.var(ddof=1))


def welch(a, b, alternative: str = "two-sided") -> float:
    """The p-value of Welch's t-test of mean(a) against mean(b).

    ``alternative`` is H1: ``"two-sided"`` μ_a ≠ μ_b, ``"less"`` μ_a < μ_b, ``"greater"``
    μ_a > μ_b.
    """
    if alternative not in ALTERNATIVES:
        raise ValueError(f"alternative must be one of {ALTERNATIVES}, got {alternative!r}")
    return float(stats.ttest_ind(a, b, equal_var=False, alternative=alternative).pvalue)


def curve(runs: pd.DataFrame, value: str = "steps", cumulative: bool = False) -> pd.DataFrame:
    """Mean over experiments of ``value`` per run, with a 95% band (±1.96 standard errors).

    Returns a frame indexed by run with columns ``mean``, ``lo``, ``hi``.
    """
    wide = runs.pivot(index="run", columns="seed", values=value).astype(float)
    if cumulative:
        wide = wide.cumsum()
    mean = wide.mean(axis=1)
    half = 1.96 * wide.std(axis=1, ddof=1) / np.sqrt(wide.shape[1])
    return pd.DataFrame({"mean": mean, "lo": mean - half, "hi": mean + half})
