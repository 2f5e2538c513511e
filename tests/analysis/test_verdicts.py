"""Tests of hrl.analysis.verdicts: the scorecard's verdicts, Holm's rule, a size's p-values."""

import numpy as np
import pytest
from scipy import stats as sps

from hrl.analysis import verdicts as _v
from hrl.analysis.intervals import tost_welch, welch_interval
from hrl.analysis.verdicts import (
    CONTRADICTED,
    NOT_REPRODUCED,
    NOT_TESTABLE,
    REPRODUCED,
    SAME_DIRECTION,
    VERDICTS,
    verdict,
)


def test_verdict_on_claims_of_a_difference():
    assert set(VERDICTS) == {"reproduced", "same direction, not significant",
                             "not reproduced", "contradicted", "not testable here"}
    for claim in (1, -1):
        assert verdict(claim, 0.01, 2.0 * claim) == REPRODUCED
        assert verdict(claim, 0.01, -2.0 * claim) == CONTRADICTED
        assert verdict(claim, 0.3, 2.0 * claim) == SAME_DIRECTION
        assert verdict(claim, 0.3, -2.0 * claim) == NOT_REPRODUCED
        assert verdict(claim, 1.0, 0.0) == NOT_REPRODUCED
        assert verdict(claim, None, None) == NOT_TESTABLE
        # the rule is strict at alpha, and alpha is a parameter
        assert verdict(claim, 0.05, claim) == SAME_DIRECTION
        assert verdict(claim, 0.05, claim, alpha=0.1) == REPRODUCED
        assert verdict(claim, 0.02, claim, alpha=0.01) == SAME_DIRECTION
        assert verdict(claim, 0.01, claim, tost_p=0.001) == REPRODUCED  # tost_p is ignored


def test_verdict_on_claims_of_no_difference():
    assert verdict(0, 0.6, 0.1, tost_p=0.01) == REPRODUCED
    assert verdict(0, 0.01, 0.1, tost_p=0.01) == REPRODUCED  # within the margin counts as none
    assert verdict(0, 0.01, 3.0, tost_p=0.4) == CONTRADICTED
    assert verdict(0, 0.01, -3.0, tost_p=0.4) == CONTRADICTED
    assert verdict(0, 0.4, 0.5, tost_p=0.2) == NOT_REPRODUCED  # inconclusive
    assert verdict(0, 0.01, 3.0) == NOT_TESTABLE  # no margin, no test of equivalence


def test_verdict_from_the_tests_agrees_with_the_intervals():
    rng = np.random.default_rng(29)
    b = rng.normal(0, 1, 15)
    for shift in np.linspace(-2, 2, 21):
        a = b[::-1] + shift + rng.normal(0, 0.2, 15)
        w = welch_interval(a, b)
        v = verdict(1, w.p, w.diff)
        assert v == (REPRODUCED if w.low > 0 else CONTRADICTED if w.high < 0
                     else SAME_DIRECTION if w.diff > 0 else NOT_REPRODUCED)
        e = tost_welch(a, b, 0.5)
        v0 = verdict(0, w.p, w.diff, e.p)
        ninety = welch_interval(a, b, 0.90)
        if -0.5 < ninety.low and ninety.high < 0.5:
            assert v0 == REPRODUCED
        else:
            assert v0 == (CONTRADICTED if w.low > 0 or w.high < 0 else NOT_REPRODUCED)


@pytest.mark.parametrize("call, match", [
    (lambda: verdict(2, 0.01, 1.0), r"claim must be -1, 0 or \+1, got 2"),
    (lambda: verdict(1, 1.5, 1.0), r"p must be in \[0, 1\], got 1.5"),
    (lambda: verdict(1, np.nan, 1.0), r"p must be in \[0, 1\], got nan"),
    (lambda: verdict(0, 0.5, 1.0, tost_p=-0.1), r"tost_p must be in \[0, 1\], got -0.1"),
    (lambda: verdict(1, 0.5, np.nan), r"diff must be finite, got nan"),
    (lambda: verdict(1, 0.5, 1.0, alpha=0.0), r"alpha must be in \(0, 1\), got 0.0"),
])
def test_bad_input_raises_value_error_naming_argument_and_value(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_holm_by_hand():
    # sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1: 0.02, 0.03, 0.06, 0.04 -> 0.04 raised to 0.06
    assert _v.holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert _v.holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])  # capped at 1
    assert _v.holm([0.02]) == pytest.approx([0.02])            # one test: unchanged
    assert len(_v.holm([])) == 0
    with pytest.raises(ValueError, match=r"p_values\[1\] must be in \[0, 1\], got 1.5"):
        _v.holm([0.1, 1.5])


def test_holm_rejects_what_the_step_down_procedure_rejects():
    # the oracle: reject the smallest p while p_(i) < alpha / (m - i + 1), stop at the first not
    rng = np.random.default_rng(3)
    for _ in range(200):
        m = int(rng.integers(1, 12))
        p = rng.uniform(0, 0.1, m) ** rng.uniform(0.5, 2)
        alpha = 0.05
        rejected = set()
        for i, k in enumerate(np.argsort(p, kind="stable")):
            if p[k] < alpha / (m - i):
                rejected.add(int(k))
            else:
                break
        assert {int(k) for k in np.flatnonzero(_v.holm(p) < alpha)} == rejected


def test_size_verdict_says_what_the_interval_shows():
    assert _v.size_verdict(0.001, 0.8) == (_v.REPRODUCED, _v.CONSISTENT)
    assert _v.size_verdict(0.3, 0.8) == (_v.NOT_REPRODUCED, _v.TOO_WIDE)
    assert _v.size_verdict(0.001, 0.01) == (_v.CONTRADICTED, _v.BEYOND)
    assert _v.size_verdict(None, 0.8) == (_v.REPRODUCED, _v.CONSISTENT)


def test_bootstrap_p_values_by_hand():
    reps = np.array([10.0, 20.0, 30.0, np.inf])       # B = 4: (k + 1) / 5
    # at or below 25: 2 of 4 -> 3/5; at or above 15: 3 of 4 -> 4/5; twice the smaller, capped
    assert _v.bootstrap_outside(reps, 15, 25) == 1.0
    # the band 1 to 5: no replicate at or below 5 -> 1/5, so twice: 2/5
    assert _v.bootstrap_outside(reps, 1, 5) == pytest.approx(0.4)
    # every replicate beyond: the smallest p B replicates can give, 2/(B + 1)
    assert _v.bootstrap_outside(np.full(999, 50.0), 15, 25) == pytest.approx(2 / 1000)
    assert _v.bootstrap_outside(np.full(999, 5.0), 15, 25) == pytest.approx(2 / 1000)
    assert _v.bootstrap_share(reps, np.inf) == pytest.approx(0.8)   # 2 (1 + 1) / 5
    assert _v.bootstrap_share(np.full(999, 5.0), np.inf) == pytest.approx(2 / 1000)
    with pytest.raises(ValueError, match="low <= high"):
        _v.bootstrap_outside(reps, 25, 15)
    with pytest.raises(ValueError, match="without NaN"):
        _v.bootstrap_outside([1.0, np.nan], 1, 2)


def test_bootstrap_outside_is_below_alpha_exactly_when_the_percentile_interval_misses():
    rng = np.random.default_rng(5)
    for centre in np.linspace(0, 40, 41):
        reps = rng.normal(centre, 4, 9999)
        low, high = np.quantile(reps, [0.025, 0.975], method="inverted_cdf")
        missed = high < 15 or low > 25
        p = _v.bootstrap_outside(reps, 15, 25)
        if missed:
            assert p < 0.05, centre
        elif not (abs(high - 15) < 0.5 or abs(low - 25) < 0.5):   # clear of the edge
            assert p >= 0.05, centre


def test_beyond_band_is_below_alpha_exactly_when_the_interval_misses_the_band():
    rng = np.random.default_rng(4)
    for shift in np.linspace(-3, 3, 25):
        x = rng.normal(10 + shift, 2, 20)
        low, high = 9.5, 10.5
        ci = sps.ttest_1samp(x, 0).confidence_interval(0.95)
        missed = ci.high < low or ci.low > high
        assert (_v.beyond_band(x, low, high) < 0.05) == missed
    # a ratio: Welch's test of a against rho * b at the band's nearer edge
    a, b = rng.normal(6, 1, 30), rng.normal(10, 1, 30)
    expected = 2 * sps.ttest_ind(a, 0.55 * b, equal_var=False, alternative="greater").pvalue
    assert _v.beyond_band(a, 0.5, 0.55, b) == pytest.approx(expected)
    assert _v.beyond_band(a, 0.55, 0.65, b) == 1.0  # the ratio lies inside the band
    with pytest.raises(ValueError, match="low <= high"):
        _v.beyond_band(a, 0.7, 0.6)
