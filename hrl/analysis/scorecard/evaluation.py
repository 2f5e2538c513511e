"""The statistics of each claim: the test its kind calls for, its interval, and the verdict.

:func:`evaluate` computes one claim's row (a :class:`Result`) from the cached results and gives
it a verdict by :func:`hrl.analysis.stats.verdict` (a size's by
:func:`hrl.analysis.stats.size_verdict`), unadjusted; :mod:`hrl.analysis.scorecard.holm`
adjusts the conclusions' p-values together.

How a verdict follows from the statistics (the page states the same rule):

* a claimed difference between two learners (direction ±1): Welch's two-sided test of the
  difference of their per-experiment means on the seeds both have (:func:`stats.
  unpaired_on_common`), the thesis's own test; the paired test on the same seeds is shown
  beside when the two start every run from the same place (:func:`shared_starts`);
* a claimed change within one learner (run 1 against run 0, late runs against early ones):
  the paired test over its experiments, or, where each experiment gives one yes or no (run 1
  cut or not), the exact McNemar test on the experiments where the two differ;
* a claim about one learner's level (under 200 steps, within a day): the one-sample t-test
  against the thesis's number;
* a claim of no difference (direction 0): the Welch interval and the two one-sided tests
  (TOST) at the margin :data:`MARGIN` × the reference's mean (the second learner's, or the
  thesis's number), the thesis's p-value beside; a claim that a learner is *not slower* uses
  the one-sided half of the TOST (non-inferiority);
* a claim of a size ("40% fewer", "one sixth"): the ratio of means, tested as a − ρ·b against
  0 with the same margin on ρ;
* a claim of the run from which a learner has learned ("after about 20 runs"): the settling
  run of its learning curve, its interval by the bootstrap over experiments, judged as a size
  against the runs that round to the thesis's number (:func:`_settles`);
* a claim that holds for several cases at once ("every learner"): each case tested alone, and
  the verdict of the weakest (an intersection–union test: all must hold, no correction needed);
* an exact identity (eq. A.6): computed without sampling error, so a difference beyond
  rounding is shown (p taken as 0) and none is an equivalence (p taken as 0 for the TOST).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import optimize
from scipy import stats as sps

from hrl.analysis import ch2, common, stats
from hrl.analysis.scorecard.claims import Claim
from hrl.analysis.scorecard.sources import (
    CUM_DECISIONS,
    CUM_STEPS,
    Source,
    Stat,
    per_seed,
    shared_starts,
)
from hrl.analysis.tables import p_value, sig, whole

#: The equivalence margin: a difference smaller than this share of the reference's mean
#: counts as none. The thesis calls its own 4% difference in steps (4160 against 4340)
#: "almost equal" and its fifth less run time a real, if not significant, advantage (§2.5);
#: a tenth lies between the two.
MARGIN = 0.10

#: The significance level of every verdict.
ALPHA = 0.05

#: Runs whose mean steps at most this count as learned (the book's Table 2.E, "learned after").
LEARNED_STEPS = common.SETTLED_BELOW

#: Of the verdicts, the weakest first: for a claim that must hold in every case.
_ORDER = (stats.NOT_TESTABLE, stats.CONTRADICTED, stats.NOT_REPRODUCED, stats.SAME_DIRECTION,
          stats.REPRODUCED)


# --- Evaluating one claim --------------------------------------------------------------------

@dataclass(frozen=True)
class Result:
    """One claim's row: our statistic, its interval, the test and the verdict.

    ``diff`` is ours minus the claim's reference (a − b, a − value, or the ratio minus ρ);
    ``low``/``high`` its 95% interval; ``p`` the two-sided p-value of a difference, ``tost_p``
    the equivalence (or non-inferiority) p-value, ``paired`` the paired test where valid, and
    ``seeds`` how many experiments stand behind each side.

    A size claim's ``p`` tests no effect (None without a null), ``p_beyond`` our value lying
    outside the claim's band, and ``size`` says what the interval shows
    (:func:`hrl.analysis.stats.size_verdict`). In a scorecard
    (:func:`hrl.analysis.scorecard.holm.scorecard`) ``p_holm``, ``tost_holm`` and
    ``beyond_holm`` are those p-values adjusted by Holm's rule over every conclusion's tests
    (:func:`hrl.analysis.scorecard.holm.adjust`), ``verdict`` follows from the adjusted ones
    and ``raw_verdict`` from the unadjusted; outside a scorecard they are None and ``verdict``
    is the unadjusted one.
    """

    claim: Claim
    verdict: str
    ours: str
    p: float | None = None
    diff: float | None = None
    tost_p: float | None = None
    low: float | None = None
    high: float | None = None
    paired: stats.Paired | None = None
    seeds: str = ""
    margin: float | None = None
    parts: tuple = ()
    p_beyond: float | None = None
    size: str = ""
    p_holm: float | None = None
    tost_holm: float | None = None
    beyond_holm: float | None = None
    raw_verdict: str = ""


def number(x: float, unit: str = "") -> str:
    """A number of a row in its unit: counts and seconds whole from 100 on, shares to 2 figures."""
    if unit.startswith("standard deviation"):
        text = sig(x, 2)
    elif unit.startswith("m ") or unit.startswith("%"):
        text = f"{x:.2f}" if unit.startswith("m ") else f"{x:.1f}"
    elif unit in ("primitive steps", "seconds", "simulated seconds") and abs(x) >= 100:
        text = whole(x)
    else:
        text = sig(x)
    return text.replace("-", "−")


def _interval(low, high, unit) -> str:
    """An interval in its unit: "low to high" (:func:`number`)."""
    return f"{number(low, unit)} to {number(high, unit)}"


def weakest(results):
    """The weakest of several results (the first of :data:`_ORDER`, then the largest p)."""
    return min(results, key=lambda r: (_ORDER.index(r.verdict),
                                       -(r.p if r.p is not None else 1.0)))


def _mean_interval(x: np.ndarray) -> tuple[float, float, float]:
    """The mean of ``x``, its standard error, and the t quantile of its 95% interval."""
    n = len(x)
    return float(x.mean()), float(x.std(ddof=1) / np.sqrt(n)), float(sps.t.ppf(0.975, n - 1))


def _one(claim: Claim, x: np.ndarray, value: float) -> Result:
    n = len(x)
    mean, se, q = _mean_interval(x)
    diff = mean - value
    p = float(2 * sps.t.sf(abs(diff) / se, n - 1)) if se > 0 else float(diff == 0) * 1.0
    tost_p = margin = None
    if claim.direction == 0:
        margin = MARGIN * abs(value)
        tost_p = max(float(sps.t.sf((diff + margin) / se, n - 1)),
                     float(sps.t.cdf((diff - margin) / se, n - 1)))
    u = claim.unit
    ours = (f"{number(mean, u)} (95%: {_interval(mean - q * se, mean + q * se, u)}) against "
            f"{number(value, u)}; t-test p = {p_value(p)}")
    if tost_p is not None:
        ours += f"; equivalence within ±{number(margin, u)}: p = {p_value(tost_p)}"
    return Result(claim, stats.verdict(claim.direction, p, diff, tost_p, ALPHA), ours, p, diff,
                  tost_p, diff - q * se, diff + q * se, seeds=f"{n}", margin=margin)


def _ratio_interval(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """The 95% interval of mean(a) / mean(b): the ρ for which Welch's interval of a − ρb holds 0.

    Fieller's construction with Welch's standard error; NaN where a bound does not exist.
    """
    r = a.mean() / b.mean()

    def bound(rho, side):
        w = stats.welch_interval(a, rho * b)
        return w.low if side == "low" else w.high

    out = []
    for side, lo, hi in (("low", r * 1e-3, r), ("high", r, r * 1e3)):
        try:
            out.append(float(optimize.brentq(bound, lo, hi, args=(side,))))
        except ValueError:
            out.append(float("nan"))
    return out[0], out[1]


def band(claim: Claim) -> tuple[float, float]:
    """The values a size claim's number stands for: its ``band``, else ``value`` ± MARGIN."""
    if claim.band is not None:
        return claim.band
    return (float(claim.value) * (1 - MARGIN), float(claim.value) * (1 + MARGIN))


def _size(claim: Claim, x: np.ndarray, y: np.ndarray | None = None, seeds: str = "") -> Result:
    """A claim of a size: our 95% interval against the band of the thesis's number.

    With ``y``, the size is mean(x)/mean(y) with Fieller's interval, no effect is a ratio of 1
    (Welch's test of x against y); without, it is mean(x) with the t interval, no effect is
    ``claim.null`` (one-sample t-test).
    """
    low, high = band(claim)
    u = claim.unit
    if y is not None:
        ours = float(x.mean() / y.mean())
        lo, hi = _ratio_interval(x, y)
        null = 1.0 if claim.null is None else float(claim.null)
        # a claimed ratio of no effect (1) has no null of its own to exclude
        p_null = None if null == float(claim.value) else stats.welch_interval(x, null * y).p
        shown = (f"ratio {sig(ours)} (95%: {sig(lo)} to {sig(hi)}) against {sig(claim.value)}"
                 f" ({sig(low)} to {sig(high)}: {claim.band_why or 'within the margin'})")
        null_text = f"a ratio of {sig(null)}, no effect"
    else:
        ours, se, q = _mean_interval(x)
        lo, hi = ours - q * se, ours + q * se
        p_null = (None if claim.null is None else
                  float(sps.ttest_1samp(x, float(claim.null)).pvalue))
        shown = (f"{number(ours, u)} (95%: {_interval(lo, hi, u)}) against "
                 f"{number(claim.value, u)} ({claim.band_why or 'within the margin'})")
        null_text = "" if claim.null is None else f"{number(claim.null, u)}"
        seeds = f"{len(x)}"
    p_beyond = stats.beyond_band(x, low, high, y)
    verdict, size = stats.size_verdict(p_null, p_beyond, ALPHA)
    if size == stats.BEYOND:
        reach = "lies wholly beyond those values"
    elif p_null is None:
        reach = "reaches those values"
    else:
        held = "excludes" if size == stats.CONSISTENT else "also holds"
        reach = f"reaches those values and {held} {null_text}"
    ours_text = f"{shown}; the interval {reach}"
    tests = [f"beyond them: p = {p_value(p_beyond)}"]
    if p_null is not None:
        tests.append(f"against {null_text}: p = {p_value(p_null)}")
    ours_text += f" ({'; '.join(tests)})"
    value = float(claim.value)
    return Result(claim, verdict, ours_text, p_null, ours - value, None, lo - value, hi - value,
                  seeds=seeds, p_beyond=p_beyond, size=size)


#: How many times :func:`_settles` draws the experiments again, and the seed of its draws.
BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED = 10_000, 0


def _settles(claim: Claim, source: Source) -> Result:
    """A claim of the run from which a learner has learned ("after about 20 runs").

    Ours is the settling run of the learning curve (:func:`hrl.analysis.common.settled_run`,
    the book's Table 2.E), its 95% interval the percentile interval of the settling runs of
    :data:`BOOTSTRAP_RESAMPLES` curves of experiments drawn again with replacement
    (:func:`hrl.analysis.common.settled_run_bootstrap`), "never" counted as later than any run.
    The band is the runs that round to the thesis's number; no effect is a curve that never
    settles. Judged by :func:`hrl.analysis.stats.size_verdict` on the bootstrap p-values.
    """
    runs = source.runs(claim.a)
    steps = runs.pivot(index="seed", columns="run", values="steps").sort_index(axis=1)
    settled = common.learned_after(runs)
    reps = common.settled_run_bootstrap(steps.to_numpy(), BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED)
    lo, hi = (float(q) for q in np.quantile(reps, [0.025, 0.975], method="inverted_cdf"))
    low, high = band(claim)
    p_never = stats.bootstrap_share(reps, np.inf)
    p_beyond = stats.bootstrap_outside(reps, low, high)
    verdict, size = stats.size_verdict(p_never, p_beyond, ALPHA)

    def run(x):
        return "never" if not np.isfinite(x) else f"run {whole(x)}"

    reach = ("lies wholly beyond those runs" if size == stats.BEYOND else
             "reaches those runs and " + ("excludes" if size == stats.CONSISTENT
                                          else "also holds") + " never settling")
    ours = (f"{'never settles' if settled is None else f'settles from run {settled}'} (95%, "
            f"bootstrap over the experiments: {run(lo)} to {run(hi)}) against about run "
            f"{whole(claim.value)} ({whole(low)} to {whole(high)}: {claim.band_why}); the "
            f"interval {reach} (beyond them: p = {p_value(p_beyond)}; against never settling: "
            f"p = {p_value(p_never)})")
    value = float(claim.value)
    ours_value = np.inf if settled is None else float(settled)
    return Result(claim, verdict, ours, p_never, ours_value - value, None, lo - value,
                  hi - value, seeds=f"{len(steps)}", p_beyond=p_beyond, size=size)


def _seed_text(n: int, a: pd.Series, b: pd.Series) -> str:
    return f"{n}" if len(a) == len(b) == n else f"{n} common (of {len(a)} and {len(b)})"


def _two_result(claim: Claim, a: pd.Series, b: pd.Series, source: Source | None) -> Result:
    seeds = stats.common_seeds(a, b)
    w = stats.unpaired_on_common(a, b)
    tost_p = margin = None
    u = claim.unit
    if claim.direction == 0:
        x, y = a[seeds].to_numpy(), b[seeds].to_numpy()
        margin = MARGIN * abs(float(y.mean()))
        eq = stats.tost_welch(x, y, margin)
        tost_p = eq.p_upper if claim.one_sided else eq.p
    pair = None
    if source is not None and shared_starts(claim.a, claim.b, seeds, source):
        pair = stats.paired(a, b)
    ours = (f"{number(w.diff, u)} (95%: {_interval(w.low, w.high, u)}); Welch p = "
            f"{p_value(w.p)}")
    if tost_p is not None:
        ours += (f"; {'not above' if claim.one_sided else 'equivalence within'} "
                 f"±{number(margin, u)}: p = {p_value(tost_p)}")
    if pair is not None:
        ours += f"; paired: p = {p_value(pair.p)}"
    if source is not None and claim.stat == CUM_STEPS:
        da, db = (per_seed(CUM_DECISIONS, n, source) for n in (claim.a, claim.b))
        if not (da.equals(a) and db.equals(b)):  # a learner with options: decisions differ
            ours += (f"; in decisions (not a unit of learning speed): Welch p = "
                     f"{p_value(stats.unpaired_on_common(da, db).p)}")
    return Result(claim, stats.verdict(claim.direction, w.p, w.diff, tost_p, ALPHA), ours,
                  w.p, w.diff, tost_p, w.low, w.high, pair, _seed_text(len(seeds), a, b),
                  margin)


def _yes_or_no(stat: Stat) -> bool:
    """Whether ``stat`` is one yes-or-no outcome per experiment (one run, cut or not)."""
    return stat.kind == "cut" and stat.stop is not None and stat.stop - stat.start == 1


def _within(claim: Claim, source: Source) -> Result:
    a, b = per_seed(claim.stat, claim.a, source), per_seed(claim.stat_b, claim.a, source)
    u = claim.unit
    if _yes_or_no(claim.stat) and _yes_or_no(claim.stat_b):   # the exact test for pairs of yes/no
        m = stats.mcnemar(a > 0, b > 0)
        first, second = (f"run {s.start}" for s in (claim.stat, claim.stat_b))
        ours = (f"{number(100 * m.diff, u)} ({m.a_only} experiments with {first} cut and "
                f"{second} not, {m.b_only} the other way); exact McNemar p = {p_value(m.p)}")
        return Result(claim, stats.verdict(claim.direction, m.p, m.diff, None, ALPHA), ours,
                      m.p, 100 * m.diff, seeds=f"{m.n}")
    pair = stats.paired(a, b)
    ours = (f"{number(pair.diff, u)} (95%: {_interval(pair.low, pair.high, u)}); paired "
            f"p = {p_value(pair.p)}")
    return Result(claim, stats.verdict(claim.direction, pair.p, pair.diff, None, ALPHA), ours,
                  pair.p, pair.diff, None, pair.low, pair.high, pair, f"{pair.n}")


def _spread(claim: Claim, source: Source) -> Result:
    x = per_seed(claim.stat, claim.a, source).to_numpy()
    n, mean, s = len(x), float(x.mean()), float(x.std(ddof=1))
    cv, cv0 = s / mean, float(claim.value)

    def chi(c):  # the statistic of H0: s.d. = c · mean
        return (n - 1) * s**2 / (c * mean) ** 2

    p = float(min(1.0, 2 * min(sps.chi2.cdf(chi(cv0), n - 1), sps.chi2.sf(chi(cv0), n - 1))))
    tost_p = max(float(sps.chi2.sf(chi(cv0 * (1 - MARGIN)), n - 1)),
                 float(sps.chi2.cdf(chi(cv0 * (1 + MARGIN)), n - 1)))
    lo = cv * np.sqrt((n - 1) / sps.chi2.ppf(0.975, n - 1))
    hi = cv * np.sqrt((n - 1) / sps.chi2.ppf(0.025, n - 1))
    printed_p = ch2.printed_welch("seconds_per_step")[2]
    ours = (f"{sig(cv, 2)} (95%: {sig(lo, 2)} to {sig(hi, 2)}) against {sig(cv0, 2)}; "
            f"χ² test p = {p_value(p)}. The printed variances give §2.5's test p = "
            f"{p_value(printed_p)}")
    return Result(claim, stats.verdict(0, p, cv - cv0, tost_p, ALPHA), ours, p, cv - cv0,
                  tost_p, lo - cv0, hi - cv0, seeds=f"{n}", margin=MARGIN * cv0)


def _exact(claim: Claim, source: Source) -> Result:
    ours_value, printed, text = claim.compute(source)
    diff = ours_value - printed
    shown = abs(diff) > 1e-9  # beyond rounding
    p, tost_p = (0.0, 1.0) if shown else (1.0, 0.0)
    return Result(claim, stats.verdict(0, p, diff, tost_p, ALPHA), f"{text} (exact)", p, diff,
                  tost_p, diff, diff)


def evaluate(claim: Claim, source: Source | None = None) -> Result:
    """``claim``'s row computed from the cached results in ``source`` (the checked caches).

    A claim that cannot be computed raises a ValueError that names it.
    """
    source = Source() if source is None else source
    try:
        return _evaluate(claim, source)
    except (ValueError, ZeroDivisionError, KeyError) as e:
        if str(e).startswith("claim "):
            raise
        raise ValueError(f"claim {claim.key!r} ({claim.where}) cannot be computed: {e}") from e


def _evaluate(claim: Claim, source: Source) -> Result:
    if claim.test == "none":
        return Result(claim, stats.NOT_TESTABLE, claim.compute(source))
    if claim.test == "exact":
        return _exact(claim, source)
    if claim.test == "within":
        return _within(claim, source)
    if claim.test == "spread":
        return _spread(claim, source)
    if claim.test == "settles":
        return _settles(claim, source)
    if claim.test == "one":
        x = (claim.compute(source) if claim.compute is not None
             else per_seed(claim.stat, claim.a, source))
        if claim.band is not None:
            return _size(claim, np.asarray(x, dtype=float))
        return _one(claim, np.asarray(x, dtype=float), float(claim.value))
    if claim.test == "two":
        return _two_result(claim, per_seed(claim.stat, claim.a, source),
                           per_seed(claim.stat, claim.b, source), source)
    if claim.test == "ratio":
        a, b = per_seed(claim.stat, claim.a, source), per_seed(claim.stat, claim.b, source)
        seeds = stats.common_seeds(a, b)
        return _size(claim, a[seeds].to_numpy(), b[seeds].to_numpy(), _seed_text(len(seeds), a, b))
    if claim.test == "all":
        parts = tuple(evaluate(part, source) for part in claim.parts)
        return dataclasses.replace(weakest(parts), claim=claim, parts=parts, p=claim_p(parts),
                                   tost_p=None, p_beyond=None)
    raise ValueError(f"unknown test {claim.test!r} of claim {claim.key!r}")


def claim_p(parts) -> float | None:
    """The p-value of a claim that must hold in several cases, from its cases' results.

    The intersection–union test's: the largest of the cases' p-values, below α only when every
    case is. Where a case contradicts the claim, the union's instead (a contradiction in any
    case): the smallest of the contradicting cases' p-values (a size's of lying beyond its
    band) times the number of cases (Bonferroni), at most 1. None where a case has no p-value.
    """
    ps = [r.p for r in parts]
    if not ps or any(p is None for p in ps):
        return None
    against = [r.p_beyond if r.p_beyond is not None else r.p
               for r in parts if r.verdict == stats.CONTRADICTED]
    if against:
        return min(1.0, len(parts) * min(against))
    return max(ps)

