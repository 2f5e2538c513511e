"""What a comparison can claim: the scorecard's verdicts and the p-values they read.

:func:`verdict` (a claimed difference or its absence, in the fixed vocabulary
:data:`VERDICTS`), :func:`size_verdict` (a claimed size against our interval) with the p-values of
a value beyond a band (:func:`beyond_band`, :func:`bootstrap_outside`, :func:`bootstrap_share`),
and :func:`holm` for a family of claims; :mod:`hrl.analysis.stats` is where the chapters import
them from.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from hrl.analysis.intervals import checked_sample
from hrl.analysis.ttests import welch

#: The scorecard's verdicts, see :func:`verdict`.
REPRODUCED = "reproduced"
SAME_DIRECTION = "same direction, not significant"
NOT_REPRODUCED = "not reproduced"
CONTRADICTED = "contradicted"
NOT_TESTABLE = "not testable here"
VERDICTS = (REPRODUCED, SAME_DIRECTION, NOT_REPRODUCED, CONTRADICTED, NOT_TESTABLE)


def _check_p(p: float, name: str) -> float:
    if not 0.0 <= p <= 1.0:  # also rejects nan
        raise ValueError(f"{name} must be in [0, 1], got {p!r}")
    return float(p)


def verdict(claim: int, p: float | None, diff: float | None, tost_p: float | None = None,
            alpha: float = 0.05) -> str:
    """A scorecard's verdict on one of the thesis's claims, one of :data:`VERDICTS`.

    Args:
        claim: the thesis's claimed direction: +1 for a > b, −1 for a < b, 0 for no difference.
        p: our two-sided p-value of a difference (e.g.
            :attr:`~hrl.analysis.intervals.WelchInterval.p` or
            :attr:`~hrl.analysis.intervals.Paired.p`); None when we have no such test.
        diff: our difference a − b (only its sign is used); None when we have no test.
        tost_p: for a claim of no difference, our equivalence p-value
            (:attr:`~hrl.analysis.intervals.Equivalence.p`); None when no margin was set.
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
    x = checked_sample(a, "a")
    if b is None:
        below = float(stats.ttest_1samp(x, low, alternative="less").pvalue)
        above = float(stats.ttest_1samp(x, high, alternative="greater").pvalue)
    else:
        y = checked_sample(b, "b")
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
