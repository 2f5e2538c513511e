"""What the chapters compute from cached runs: per-experiment summaries and Welch's tests.

Also what a comparison can and cannot claim: :func:`welch_interval` (a difference of means
with its Welch interval), :func:`tost_welch` (equivalence within a margin), :func:`paired`
and :func:`unpaired_on_common` (two conditions on the seeds both have) and :func:`verdict`
(a scorecard's fixed vocabulary, :data:`VERDICTS`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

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


# --- What a comparison can claim ------------------------------------------------------------

#: The scorecard's verdicts, see :func:`verdict`.
REPRODUCED = "reproduced"
SAME_DIRECTION = "same direction, not significant"
NOT_REPRODUCED = "not reproduced"
CONTRADICTED = "contradicted"
NOT_TESTABLE = "not testable here"
VERDICTS = (REPRODUCED, SAME_DIRECTION, NOT_REPRODUCED, CONTRADICTED, NOT_TESTABLE)


@dataclass(frozen=True)
class WelchInterval:
    """A difference of means ``diff`` = mean(a) − mean(b) with its Welch interval.

    ``low``/``high`` bound the ``confidence`` interval, ``se`` is sqrt(s_a²/n_a + s_b²/n_b),
    ``df`` the Welch–Satterthwaite degrees of freedom (eq. C.4), ``t`` = diff / se and ``p``
    the two-sided p-value of Welch's test of equal means.
    """

    diff: float
    low: float
    high: float
    confidence: float
    se: float
    df: float
    t: float
    p: float
    n_a: int
    n_b: int


@dataclass(frozen=True)
class Equivalence:
    """Two one-sided Welch tests (TOST) of |mean(a) − mean(b)| < ``margin``.

    ``p`` = max(``p_lower``, ``p_upper``) is the TOST p-value: small when the difference is
    shown to lie inside (−margin, margin). ``p_lower`` tests H0 diff ≤ −margin against
    diff > −margin, ``p_upper`` tests H0 diff ≥ margin against diff < margin.
    """

    p: float
    p_lower: float
    p_upper: float
    margin: float
    diff: float
    se: float
    df: float
    n_a: int
    n_b: int


@dataclass(frozen=True)
class Paired:
    """Two conditions compared seed by seed on the ``n`` seeds both have.

    ``diff`` is the mean over the common seeds of a − b, ``low``/``high`` its paired t
    interval at ``confidence`` (n − 1 degrees of freedom), ``p`` the two-sided paired t-test
    p-value (``scipy.stats.ttest_rel``) and ``p_wilcoxon`` the two-sided Wilcoxon signed-rank
    p-value (``scipy.stats.wilcoxon`` with its defaults: seeds with a zero difference are
    dropped, exact distribution for small samples without ties). ``n_a``/``n_b`` count the
    seeds each condition had, ``seeds`` lists the common ones.
    """

    diff: float
    low: float
    high: float
    confidence: float
    p: float
    p_wilcoxon: float
    n: int
    n_a: int
    n_b: int
    seeds: tuple


def _sample(values, name: str) -> np.ndarray:
    """``values`` as a 1-D float array of at least 2 finite values, else a ValueError."""
    x = np.asarray(values, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"{name} must be 1-dimensional, got shape {x.shape}")
    if len(x) < 2:
        raise ValueError(f"{name} must hold at least 2 values, got {len(x)}: {x.tolist()}")
    bad = ~np.isfinite(x)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name} must hold finite values, got {x[i]} at position {i}")
    return x


def _check_confidence(confidence: float, name: str = "confidence") -> float:
    if not 0.0 < confidence < 1.0:  # also rejects nan
        raise ValueError(f"{name} must be in (0, 1), got {confidence!r}")
    return float(confidence)


def _welch_parts(a, b) -> tuple[float, float, float, int, int]:
    """diff, se and df of Welch's test on the validated samples, with their sizes."""
    x, y = _sample(a, "a"), _sample(b, "b")
    n, m = len(x), len(y)
    vx, vy = x.var(ddof=1) / n, y.var(ddof=1) / m
    if vx + vy == 0:
        raise ValueError(f"a and b both have zero variance (a = {x[0]}, b = {y[0]} throughout)")
    se = np.sqrt(vx + vy)
    df = (vx + vy) ** 2 / (vx**2 / (n - 1) + vy**2 / (m - 1))
    return float(x.mean() - y.mean()), float(se), float(df), n, m


def welch_interval(a, b, confidence: float = 0.95) -> WelchInterval:
    """The difference of means mean(a) − mean(b) and its Welch ``confidence`` interval.

    diff ± t((1 + confidence)/2, r) · sqrt(s_a²/n_a + s_b²/n_b), with unequal variances and
    the Welch–Satterthwaite r of eq. C.4; the same interval as ``scipy.stats.ttest_ind(a, b,
    equal_var=False).confidence_interval(confidence)``.
    """
    confidence = _check_confidence(confidence)
    diff, se, df, n, m = _welch_parts(a, b)
    half = float(stats.t.ppf((1.0 + confidence) / 2.0, df)) * se
    t = diff / se
    return WelchInterval(diff=diff, low=diff - half, high=diff + half, confidence=confidence,
                         se=se, df=df, t=t, p=p_from_t(t, df), n_a=n, n_b=m)


def _check_margin(margin: float, name: str = "margin") -> float:
    if not (np.isfinite(margin) and margin > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {margin!r}")
    return float(margin)


def tost_welch(a, b, margin: float) -> Equivalence:
    """Two one-sided Welch tests that |mean(a) − mean(b)| < ``margin`` (in the data's unit).

    With d = mean(a) − mean(b), se and r as in Welch's test: p_lower = P(T_r ≥ (d + margin)/se)
    and p_upper = P(T_r ≤ (d − margin)/se); the TOST p-value is their maximum. p < α exactly
    when the (1 − 2α) Welch interval (90% for α = 0.05) lies inside (−margin, margin).
    """
    margin = _check_margin(margin)
    diff, se, df, n, m = _welch_parts(a, b)
    p_lower = float(stats.t.sf((diff + margin) / se, df))
    p_upper = float(stats.t.cdf((diff - margin) / se, df))
    return Equivalence(p=max(p_lower, p_upper), p_lower=p_lower, p_upper=p_upper,
                       margin=margin, diff=diff, se=se, df=df, n_a=n, n_b=m)


def relative_margin(reference, fraction: float) -> float:
    """An equivalence margin of ``fraction`` of |mean(reference)|, e.g. 0.1 for ±10%.

    For :func:`tost_welch`: ``tost_welch(a, b, relative_margin(b, 0.1))``. The margin is
    taken as fixed; the uncertainty of the reference mean is not part of the test.
    """
    fraction = _check_margin(fraction, "fraction")
    mean = float(_sample(reference, "reference").mean())
    if mean == 0:
        raise ValueError("reference must have a non-zero mean for a relative margin, got 0.0")
    return fraction * abs(mean)


def _plain(value):
    """A numpy scalar as the Python value it holds (for messages and tuples of seeds)."""
    return value.item() if isinstance(value, np.generic) else value


def _by_seed(values, name: str) -> pd.Series:
    """``values`` (a mapping or a Series indexed by seed) as a float Series of finite values."""
    if isinstance(values, pd.Series):
        series = values.astype(float)
    elif isinstance(values, Mapping):
        series = pd.Series(dict(values), dtype=float)
    else:
        raise ValueError(f"{name} must be a mapping or a pandas Series indexed by seed, "
                         f"got {type(values).__name__}")
    if series.index.has_duplicates:
        dup = _plain(series.index[series.index.duplicated()][0])
        raise ValueError(f"{name} must hold each seed once, got seed {dup!r} twice or more")
    bad = ~np.isfinite(series.to_numpy())
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name} must hold finite values, got {series.iloc[i]} for seed "
                         f"{_plain(series.index[i])!r}")
    return series


def common_seeds(a_by_seed, b_by_seed) -> list:
    """The seeds both ``a_by_seed`` and ``b_by_seed`` have, in the order of ``a_by_seed``."""
    a, b = _by_seed(a_by_seed, "a_by_seed"), _by_seed(b_by_seed, "b_by_seed")
    shared = set(b.index)
    return [_plain(seed) for seed in a.index if seed in shared]


def _on_common(a_by_seed, b_by_seed) -> tuple[np.ndarray, np.ndarray, list, int, int]:
    a, b = _by_seed(a_by_seed, "a_by_seed"), _by_seed(b_by_seed, "b_by_seed")
    shared = set(b.index)
    seeds = [seed for seed in a.index if seed in shared]
    if len(seeds) < 2:
        raise ValueError(f"a_by_seed and b_by_seed must share at least 2 seeds, got "
                         f"{len(seeds)}: {seeds}")
    return (a[seeds].to_numpy(), b[seeds].to_numpy(), seeds, len(a), len(b))


def paired(a_by_seed, b_by_seed, confidence: float = 0.95) -> Paired:
    """Condition a against condition b seed by seed, on the seeds both have (see :class:`Paired`).

    ``a_by_seed``/``b_by_seed``: mappings or pandas Series from seed to a value (e.g. a
    column of :func:`per_experiment`). Needs at least 2 common seeds whose differences a − b
    are not all the same (the t interval and p-value would be undefined).
    """
    confidence = _check_confidence(confidence)
    x, y, seeds, n_a, n_b = _on_common(a_by_seed, b_by_seed)
    d = x - y
    n = len(d)
    if np.all(d == d[0]):
        raise ValueError(f"a_by_seed − b_by_seed is {d[0]} on all {n} common seeds; a paired "
                         "t-test of a constant difference is undefined")
    diff = float(d.mean())
    se = float(d.std(ddof=1) / np.sqrt(n))
    half = float(stats.t.ppf((1.0 + confidence) / 2.0, n - 1)) * se
    p = float(stats.ttest_rel(x, y).pvalue)
    return Paired(diff=diff, low=diff - half, high=diff + half, confidence=confidence, p=p,
                  p_wilcoxon=float(stats.wilcoxon(x, y).pvalue), n=n, n_a=n_a, n_b=n_b,
                  seeds=tuple(_plain(seed) for seed in seeds))


@dataclass(frozen=True)
class McNemar:
    """Two yes-or-no outcomes compared seed by seed on the ``n`` seeds both have.

    ``a_only`` seeds have a but not b, ``b_only`` b but not a; ``diff`` is the difference of
    the shares of yes (a − b, between −1 and 1) and ``p`` the exact two-sided McNemar p-value:
    the binomial test of ``a_only`` in ``a_only + b_only`` discordant seeds against 1/2 (1 when
    none are discordant).
    """

    diff: float
    p: float
    a_only: int
    b_only: int
    n: int


def mcnemar(a_by_seed, b_by_seed) -> McNemar:
    """The exact McNemar test of two yes-or-no outcomes on the seeds both have.

    ``a_by_seed``/``b_by_seed``: mappings or pandas Series from seed to True/False (or 1/0).
    """
    x, y, seeds, _, _ = _on_common(a_by_seed, b_by_seed)
    for name, v in (("a_by_seed", x), ("b_by_seed", y)):
        if not np.isin(v, (0, 1)).all():
            raise ValueError(f"{name} must hold only True/False (or 1/0), got "
                             f"{[_plain(u) for u in np.unique(v) if u not in (0, 1)][:5]}")
    a_only, b_only = int(np.sum((x == 1) & (y == 0))), int(np.sum((x == 0) & (y == 1)))
    discordant = a_only + b_only
    p = 1.0 if discordant == 0 else float(stats.binomtest(a_only, discordant, 0.5).pvalue)
    return McNemar(diff=(a_only - b_only) / len(seeds), p=p, a_only=a_only, b_only=b_only,
                   n=len(seeds))


def unpaired_on_common(a_by_seed, b_by_seed, confidence: float = 0.95) -> WelchInterval:
    """:func:`welch_interval` of a against b restricted to the seeds both have.

    ``n_a`` = ``n_b`` = the number of common seeds. The unpaired counterpart of
    :func:`paired` on the same data, to show what pairing the seeds adds.
    """
    x, y, _, _, _ = _on_common(a_by_seed, b_by_seed)
    return welch_interval(x, y, confidence)


def _check_p(p: float, name: str) -> float:
    if not 0.0 <= p <= 1.0:  # also rejects nan
        raise ValueError(f"{name} must be in [0, 1], got {p!r}")
    return float(p)


def verdict(claim: int, p: float | None, diff: float | None, tost_p: float | None = None,
            alpha: float = 0.05) -> str:
    """A scorecard's verdict on one of the thesis's claims, one of :data:`VERDICTS`.

    Args:
        claim: the thesis's claimed direction: +1 for a > b, −1 for a < b, 0 for no difference.
        p: our two-sided p-value of a difference (e.g. :attr:`WelchInterval.p` or
            :attr:`Paired.p`); None when we have no such test.
        diff: our difference a − b (only its sign is used); None when we have no test.
        tost_p: for a claim of no difference, our equivalence p-value
            (:attr:`Equivalence.p`); None when no margin was set.
        alpha: the significance level.

    Rule, for a claimed difference (claim ±1), with "same sign" meaning sign(diff) = claim:

    * **reproduced**: p < alpha and same sign;
    * **contradicted**: p < alpha and the opposite sign;
    * **same direction, not significant**: p ≥ alpha and same sign;
    * **not reproduced**: p ≥ alpha and the opposite sign, or diff = 0 (no direction).

    For a claim of no difference (claim 0):

    * **reproduced**: tost_p < alpha, equivalent within the margin (even if p < alpha: a
      difference smaller than the margin counts as none);
    * **contradicted**: otherwise, if p < alpha: a difference not shown to be within the margin;
    * **not reproduced**: otherwise: inconclusive, neither equivalence nor a difference shown.

    **not testable here**: p or diff is None, or the claim is of no difference and tost_p is
    None (without a margin, no difference can be shown).
    """
    if claim not in (-1, 0, 1):
        raise ValueError(f"claim must be -1, 0 or +1, got {claim!r}")
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must be in (0, 1), got {alpha!r}")
    if p is None or diff is None or (claim == 0 and tost_p is None):
        return NOT_TESTABLE
    p = _check_p(p, "p")
    if not np.isfinite(diff):
        raise ValueError(f"diff must be finite, got {diff!r}")
    if claim == 0:
        if _check_p(tost_p, "tost_p") < alpha:
            return REPRODUCED
        return CONTRADICTED if p < alpha else NOT_REPRODUCED
    if diff == 0:
        return NOT_REPRODUCED
    same = np.sign(diff) == claim
    if p < alpha:
        return REPRODUCED if same else CONTRADICTED
    return SAME_DIRECTION if same else NOT_REPRODUCED


def holm(p_values) -> np.ndarray:
    """Holm's step-down adjustment of ``p_values`` for their number (family-wise error).

    The i-th smallest of m p-values is multiplied by m − i + 1 (i from 1), each adjusted value is
    at least the one before it in that order, and none exceeds 1; a hypothesis is rejected at
    level α when its adjusted p is below α. Holm's rule controls the chance of any false
    rejection among the m at α, whatever their dependence, and rejects everything Bonferroni's
    does. The adjusted values come back in the order given.
    """
    p = np.asarray(p_values, dtype=float)
    if p.ndim != 1:
        raise ValueError(f"p_values must be one-dimensional, got shape {p.shape}")
    for i, x in enumerate(p):
        _check_p(float(x), f"p_values[{i}]")
    m = len(p)
    order = np.argsort(p, kind="stable")
    scaled = p[order] * (m - np.arange(m))
    adjusted = np.empty(m)
    adjusted[order] = np.minimum(1.0, np.maximum.accumulate(scaled))
    return adjusted


#: What a size claim's interval says (:func:`size_verdict`): it reaches the values the thesis's
#: number stands for and excludes no effect; it reaches them but holds no effect too; or it
#: lies wholly beyond them.
CONSISTENT = "consistent"
TOO_WIDE = "too wide to tell"
BEYOND = "beyond the thesis's number"


def size_verdict(p_null: float | None, p_beyond: float, alpha: float = 0.05) -> tuple[str, str]:
    """A claim of a size ("about 40% fewer", "about 600"): our interval against its number.

    ``p_beyond`` is the two-sided p-value of our value lying outside the band of values the
    thesis's number stands for (those that round to it), small when our interval lies wholly
    beyond the band; ``p_null`` the two-sided p-value of no effect (None for a claim without
    one). Returns the scorecard's verdict and what the interval says:

    * the interval lies wholly beyond the band (p_beyond < α): **contradicted**, ``BEYOND``;
    * it reaches the band and excludes no effect (p_null < α, or no null): **reproduced**,
      ``CONSISTENT``;
    * it reaches the band and holds no effect too: **not reproduced**, ``TOO_WIDE``.
    """
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must be in (0, 1), got {alpha!r}")
    if _check_p(p_beyond, "p_beyond") < alpha:
        return CONTRADICTED, BEYOND
    if p_null is None or _check_p(p_null, "p_null") < alpha:
        return REPRODUCED, CONSISTENT
    return NOT_REPRODUCED, TOO_WIDE


def beyond_band(a, low: float, high: float, b=None) -> float:
    """The two-sided p-value of mean(a) (or mean(a)/mean(b)) lying outside [low, high].

    Twice the smaller of the two one-sided p-values, H1 "below ``low``" and H1 "above
    ``high``", capped at 1: below α exactly when the (1 − α) interval lies wholly outside the
    band (for a ratio, Fieller's interval on Welch's test of a − ρb, ρ = low or high). Without
    ``b``, one-sample t-tests of mean(a); with it, Welch's tests of a against ρ·b.
    """
    if not (np.isfinite(low) and np.isfinite(high) and low <= high):
        raise ValueError(f"the band must be finite with low <= high, got [{low!r}, {high!r}]")
    x = _sample(a, "a")
    if b is None:
        below = float(stats.ttest_1samp(x, low, alternative="less").pvalue)
        above = float(stats.ttest_1samp(x, high, alternative="greater").pvalue)
    else:
        y = _sample(b, "b")
        below, above = welch(x, low * y, "less"), welch(x, high * y, "greater")
    return float(min(1.0, 2.0 * min(below, above)))


def bootstrap_outside(replicates, low: float, high: float) -> float:
    """The two-sided bootstrap p-value of a statistic lying outside [low, high].

    ``replicates`` are the statistic's bootstrap values (±inf allowed: "never"). Twice the
    smaller of the two one-sided p-values, H1 "below ``low``" (the share of replicates at or
    above ``low``) and H1 "above ``high``" (the share at or below ``high``), each counted with
    the observed sample as one more replicate ((k + 1)/(B + 1)), capped at 1: below α exactly
    when the percentile interval at 1 − α lies wholly outside the band, as
    :func:`beyond_band` is for a t interval.
    """
    r = np.asarray(replicates, dtype=float)
    if r.ndim != 1 or len(r) == 0 or np.isnan(r).any():
        raise ValueError(f"need a 1-D array of bootstrap replicates without NaN, got {r!r}")
    if not (np.isfinite(low) and np.isfinite(high) and low <= high):
        raise ValueError(f"the band must be finite with low <= high, got [{low!r}, {high!r}]")
    b = len(r)
    below = (np.count_nonzero(r >= low) + 1) / (b + 1)
    above = (np.count_nonzero(r <= high) + 1) / (b + 1)
    return float(min(1.0, 2.0 * min(below, above)))


def bootstrap_share(replicates, value: float) -> float:
    """The two-sided bootstrap p-value of a statistic differing from ``value``, an end of its range.

    No replicate can lie beyond ``value`` (such as "never", +inf): twice the share of
    replicates equal to it, counted as (k + 1)/(B + 1), capped at 1.
    """
    r = np.asarray(replicates, dtype=float)
    if r.ndim != 1 or len(r) == 0:
        raise ValueError(f"need a 1-D array of bootstrap replicates, got {r!r}")
    return float(min(1.0, 2.0 * (np.count_nonzero(r == value) + 1) / (len(r) + 1)))
