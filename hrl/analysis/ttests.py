"""Student's and Welch's t-tests as the thesis's Appendix C writes them (eqs. C.1–C.4).

From two samples, or from a table's printed means and variances, with the p-value of each
alternative; :mod:`hrl.analysis.stats` is where the chapters import them from.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

ALTERNATIVES = ("two-sided", "less", "greater")


def _check_sizes(n: int, m: int, test: str) -> None:
    if n < 2 or m < 2:
        raise ValueError(f"{test}'s test needs at least 2 values per sample, got {n} and {m}")


def _two_samples(x, y, test: str) -> tuple[np.ndarray, np.ndarray]:
    """``x`` and ``y`` as float arrays of at least 2 values each, for ``test``'s test."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    _check_sizes(len(x), len(y), test)
    return x, y


def welch_statistic(x, y) -> tuple[float, float]:
    """Welch's t and its degrees of freedom r, eqs. C.3 and C.4 of the thesis's Appendix C.

    t = (x̄ − ȳ) / sqrt(s_x²/n + s_y²/m) and r = (s_x²/n + s_y²/m)² /
    ((s_x²/n)²/(n − 1) + (s_y²/m)²/(m − 1)), with sample variances s² (ddof 1).
    """
    x, y = _two_samples(x, y, "Welch")
    return welch_from_summary(x.mean(), x.var(ddof=1), len(x), y.mean(), y.var(ddof=1), len(y))


def welch_from_summary(mean_x: float, var_x: float, n: int, mean_y: float, var_y: float,
                       m: int) -> tuple[float, float]:
    """Eqs. C.3 and C.4 from the samples' means, sample variances (ddof 1) and sizes.

    This is what a table such as Table 2.3 allows: Welch's t and r from its printed means and
    variances over n and m experiments.
    """
    _check_sizes(n, m, "Welch")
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
    x, y = _two_samples(x, y, "Student")
    n, m = len(x), len(y)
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
