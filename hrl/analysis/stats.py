"""What the chapters compute from cached runs: per-experiment summaries and Welch's tests."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

ALTERNATIVES = ("two-sided", "less", "greater")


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


def welch_statistic(x, y) -> tuple[float, float]:
    """Welch's t and its degrees of freedom r, eqs. C.3 and C.4 of the thesis's Appendix C.

    t = (x̄ − ȳ) / sqrt(s_x²/n + s_y²/m) and r = (s_x²/n + s_y²/m)² /
    ((s_x²/n)²/(n − 1) + (s_y²/m)²/(m − 1)), with sample variances s² (ddof 1).
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n, m = len(x), len(y)
    if n < 2 or m < 2:
        raise ValueError(f"Welch's test needs at least 2 values per sample, got {n} and {m}")
    return welch_from_summary(x.mean(), x.var(ddof=1), n, y.mean(), y.var(ddof=1), m)


def welch_from_summary(mean_x: float, var_x: float, n: int, mean_y: float, var_y: float,
                       m: int) -> tuple[float, float]:
    """Eqs. C.3 and C.4 from the samples' means, sample variances (ddof 1) and sizes.

    This is what a table such as Table 2.3 allows: Welch's t and r from its printed means and
    variances over n and m experiments.
    """
    if n < 2 or m < 2:
        raise ValueError(f"Welch's test needs at least 2 values per sample, got {n} and {m}")
    if not (var_x >= 0 and var_y >= 0 and var_x + var_y > 0):
        raise ValueError(f"variances must be >= 0 and not both 0, got {var_x} and {var_y}")
    vx, vy = var_x / n, var_y / m
    t = (mean_x - mean_y) / np.sqrt(vx + vy)
    r = (vx + vy) ** 2 / (vx**2 / (n - 1) + vy**2 / (m - 1))
    return float(t), float(r)


def p_from_t(t: float, r: float, alternative: str = "two-sided") -> float:
    """The p-value of a t statistic with r degrees of freedom under H1 ``alternative``.

    ``"two-sided"``: μ_x ≠ μ_y; ``"less"``: μ_x < μ_y; ``"greater"``: μ_x > μ_y.
    """
    if alternative not in ALTERNATIVES:
        raise ValueError(f"alternative must be one of {ALTERNATIVES}, got {alternative!r}")
    if alternative == "less":
        return float(stats.t.cdf(t, r))
    if alternative == "greater":
        return float(stats.t.sf(t, r))
    return float(2.0 * stats.t.sf(abs(t), r))


def student_statistic(x, y) -> tuple[float, float]:
    """Student's t and its degrees of freedom, eqs. C.1 and C.2 (equal variances assumed).

    t = (x̄ − ȳ) / (S_p sqrt(1/n + 1/m)) with the pooled S_p² = ((n − 1)s_x² + (m − 1)s_y²) /
    (n + m − 2), and r = n + m − 2.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n, m = len(x), len(y)
    if n < 2 or m < 2:
        raise ValueError(f"Student's test needs at least 2 values per sample, got {n} and {m}")
    pooled = np.sqrt(((n - 1) * x.var(ddof=1) + (m - 1) * y.var(ddof=1)) / (n + m - 2))
    t = (x.mean() - y.mean()) / (pooled * np.sqrt(1.0 / n + 1.0 / m))
    return float(t), float(n + m - 2)


def welch(a, b, alternative: str = "two-sided") -> float:
    """The p-value of Welch's t-test of mean(a) against mean(b) (eqs. C.3–C.4).

    ``alternative`` is H1: ``"two-sided"`` μ_a ≠ μ_b, ``"less"`` μ_a < μ_b, ``"greater"``
    μ_a > μ_b.
    """
    if alternative not in ALTERNATIVES:
        raise ValueError(f"alternative must be one of {ALTERNATIVES}, got {alternative!r}")
    return p_from_t(*welch_statistic(a, b), alternative)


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
