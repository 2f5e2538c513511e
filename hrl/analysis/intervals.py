"""Differences of means with their intervals, and what two conditions' seeds show.

:func:`welch_interval` (a difference with its Welch interval), :func:`tost_welch` (equivalence
within a margin), :func:`paired`, :func:`mcnemar` and :func:`unpaired_on_common` (two conditions
on the seeds both have); :mod:`hrl.analysis.stats` is where the chapters import them from.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from hrl.analysis.ttests import p_from_t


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


def checked_sample(values, name: str) -> np.ndarray:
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
    x, y = checked_sample(a, "a"), checked_sample(b, "b")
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
    mean = float(checked_sample(reference, "reference").mean())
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
