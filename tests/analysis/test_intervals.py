"""Tests of hrl.analysis.intervals: differences with their intervals, equivalence, paired seeds."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from hrl.analysis.intervals import (
    Equivalence,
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


def test_welch_interval_equals_scipy():
    rng = np.random.default_rng(21)
    for n, m, conf in ((30, 30, 0.95), (5, 12, 0.90), (2, 3, 0.99), (8, 4, 0.5)):
        a, b = rng.normal(1, 1, n), rng.normal(0, 3, m)
        got = welch_interval(a, b, conf)
        ref = sps.ttest_ind(a, b, equal_var=False)
        ci = ref.confidence_interval(conf)
        assert isinstance(got, WelchInterval)
        assert got.diff == pytest.approx(a.mean() - b.mean(), rel=1e-12)
        assert (got.low, got.high) == (pytest.approx(ci.low, rel=1e-10),
                                       pytest.approx(ci.high, rel=1e-10))
        assert got.t == pytest.approx(ref.statistic, rel=1e-12)
        assert got.df == pytest.approx(ref.df, rel=1e-12)
        assert got.p == pytest.approx(ref.pvalue, rel=1e-10)
        assert (got.n_a, got.n_b, got.confidence) == (n, m, conf)
        # a pooled (Student) interval differs, so the comparison above can fail
        pooled = sps.ttest_ind(a, b, equal_var=True).confidence_interval(conf)
        assert got.low != pytest.approx(pooled.low, rel=1e-3)


def test_welch_interval_by_hand():
    # a = (1, 2, 3), b = (2, 4, 6, 8): diff = 2 − 5 = −3, se = sqrt(1/3 + 5/3) = sqrt(2),
    # r = 4 / (1/18 + 25/27) = 216/53 = 4.0755, so the 95% half width is t(0.975, 4.0755)·√2,
    # between the printed t(0.975, 5)·√2 = 2.571·√2 = 3.636 and t(0.975, 4)·√2 = 2.776·√2 = 3.926
    got = welch_interval([1.0, 2.0, 3.0], [2.0, 4.0, 6.0, 8.0])
    assert got.diff == -3.0 and got.se == pytest.approx(np.sqrt(2), rel=1e-12)
    assert got.df == pytest.approx(216 / 53, rel=1e-12)
    half = got.high - got.diff
    assert got.diff - got.low == pytest.approx(half, rel=1e-12)
    assert half == pytest.approx(sps.t.ppf(0.975, 216 / 53) * np.sqrt(2), rel=1e-12)
    assert 3.636 < half < 3.926
    assert got.low < 0 < got.high and got.p > 0.05  # the interval covers 0 iff p ≥ 0.05


def test_welch_interval_properties():
    rng = np.random.default_rng(3)
    a, b = rng.normal(2, 1, 10), rng.normal(0, 2, 7)
    ab, ba = welch_interval(a, b), welch_interval(b, a)
    assert (ba.diff, ba.low, ba.high) == pytest.approx((-ab.diff, -ab.high, -ab.low))
    assert ba.p == pytest.approx(ab.p)
    # wider at higher confidence, and shifting a shifts the interval alone
    assert welch_interval(a, b, 0.99).low < ab.low < welch_interval(a, b, 0.8).low
    moved = welch_interval(a + 10, b)
    assert (moved.low, moved.high) == pytest.approx((ab.low + 10, ab.high + 10))
    # p < 1 − confidence exactly when the interval excludes 0
    for shift in np.linspace(-3, 1, 41):
        w = welch_interval(a + shift, b, 0.95)
        assert (w.p < 0.05) == (w.low > 0 or w.high < 0)


def test_tost_welch_equals_shifted_one_sided_welch_tests():
    rng = np.random.default_rng(8)
    for n, m, margin in ((30, 30, 0.5), (6, 11, 2.0), (3, 2, 10.0)):
        a, b = rng.normal(0.2, 1, n), rng.normal(0, 2, m)
        got = tost_welch(a, b, margin)
        lower = sps.ttest_ind(a + margin, b, equal_var=False, alternative="greater").pvalue
        upper = sps.ttest_ind(a - margin, b, equal_var=False, alternative="less").pvalue
        assert isinstance(got, Equivalence)
        assert got.p_lower == pytest.approx(lower, rel=1e-10)
        assert got.p_upper == pytest.approx(upper, rel=1e-10)
        assert got.p == max(got.p_lower, got.p_upper)
        assert (got.margin, got.n_a, got.n_b) == (margin, n, m)


def test_tost_welch_by_hand():
    # a = (1, 2, 3), b = (2, 4, 6, 8), margin 4: d = −3, se = √2, r = 216/53;
    # p_lower = P(T ≥ (−3 + 4)/√2 = 0.7071), p_upper = P(T ≤ (−3 − 4)/√2 = −4.9497)
    got = tost_welch([1.0, 2.0, 3.0], [2.0, 4.0, 6.0, 8.0], 4.0)
    assert got.p_lower == pytest.approx(sps.t.sf(1 / np.sqrt(2), 216 / 53), rel=1e-12)
    assert got.p_upper == pytest.approx(sps.t.cdf(-7 / np.sqrt(2), 216 / 53), rel=1e-12)
    assert got.p == got.p_lower and 0.2 < got.p < 0.3  # t(0.75, 4) = 0.741 > 0.7071
    assert got.p_upper < 0.01  # t(0.995, 4) = 4.604 < 4.9497


def test_tost_welch_p_below_005_iff_90_percent_interval_inside_margin():
    rng = np.random.default_rng(13)
    seen = set()
    for _ in range(300):
        n, m = rng.integers(2, 25, 2)
        a, b = rng.normal(rng.normal(0, 1), 1, n), rng.normal(0, rng.uniform(0.3, 3), m)
        margin = rng.uniform(0.05, 4)
        inside = welch_interval(a, b, 0.90)
        equivalent = tost_welch(a, b, margin).p < 0.05
        assert equivalent == (-margin < inside.low and inside.high < margin)
        seen.add(equivalent)
    assert seen == {True, False}  # both outcomes were exercised


def test_tost_welch_properties():
    rng = np.random.default_rng(1)
    a, b = rng.normal(0, 1, 20), rng.normal(0.1, 1, 20)
    ps = [tost_welch(a, b, margin).p for margin in (0.1, 0.3, 0.6, 1.0, 3.0)]
    assert ps == sorted(ps, reverse=True) and ps[-1] < 1e-6  # wider margins are easier
    assert tost_welch(a, b, 0.5).p == pytest.approx(tost_welch(b, a, 0.5).p)
    # a far-apart pair is not equivalent within a small margin
    assert tost_welch(a, b + 5, 0.5).p > 0.99


def test_relative_margin():
    assert relative_margin([90.0, 110.0], 0.1) == pytest.approx(10.0)
    assert relative_margin([-90.0, -110.0], 0.1) == pytest.approx(10.0)
    a, b = np.array([99.0, 101.0, 100.5]), np.array([100.0, 98.0, 102.0, 100.0])
    assert tost_welch(a, b, relative_margin(b, 0.05)).margin == pytest.approx(5.0)
    with pytest.raises(ValueError, match=r"fraction must be .*> 0, got 0"):
        relative_margin(b, 0)
    with pytest.raises(ValueError, match="non-zero mean"):
        relative_margin([-1.0, 1.0], 0.1)


def test_paired_equals_scipy_on_common_seeds():
    rng = np.random.default_rng(17)
    base = rng.normal(100, 30, 12)
    a = pd.Series(base + rng.normal(2, 1, 12), index=range(12))
    b = {seed: float(v) for seed, v in enumerate(base + rng.normal(0, 1, 12)) if seed != 5}
    b[40] = 1e6  # a seed only b has, and seeds 5 only a has: both are ignored
    got = paired(a, b, 0.9)
    seeds = [s for s in range(12) if s != 5]
    x, y = a[seeds].to_numpy(), np.array([b[s] for s in seeds])
    ref = sps.ttest_rel(x, y)
    ci = ref.confidence_interval(0.9)
    assert isinstance(got, Paired)
    assert (got.n, got.n_a, got.n_b, got.seeds) == (11, 12, 12, tuple(seeds))
    assert got.diff == pytest.approx((x - y).mean(), rel=1e-12)
    assert (got.low, got.high) == (pytest.approx(ci.low, rel=1e-10),
                                   pytest.approx(ci.high, rel=1e-10))
    assert got.p == pytest.approx(ref.pvalue, rel=1e-10)
    assert got.p_wilcoxon == pytest.approx(sps.wilcoxon(x, y).pvalue, rel=1e-10)
    assert common_seeds(a, b) == seeds
    # the seeds' shared part cancels when paired, so pairing is far sharper here
    un = unpaired_on_common(a, b, 0.9)
    assert (un.n_a, un.n_b) == (11, 11)
    assert un.diff == pytest.approx(got.diff) and un.high - un.low > 10 * (got.high - got.low)
    ref_un = sps.ttest_ind(x, y, equal_var=False)
    assert un.p == pytest.approx(ref_un.pvalue, rel=1e-10)
    assert got.p < 0.01 < 0.05 < un.p


def test_paired_by_hand():
    # differences (1, 2, 3, 4, 5): mean 3, sd sqrt(2.5), se sqrt(0.5), t = 3/sqrt(0.5) = 4.243
    # on 4 df; 95% half width t(0.975, 4)·sqrt(0.5) = 2.776 · 0.7071 = 1.963. Wilcoxon: all
    # 5 differences positive, the exact two-sided p is 2/2⁵ = 0.0625
    a = {"s1": 11.0, "s2": 22.0, "s3": 33.0, "s4": 44.0, "s5": 55.0, "only-a": 0.0}
    b = {"s1": 10.0, "s2": 20.0, "s3": 30.0, "s4": 40.0, "s5": 50.0}
    got = paired(a, b)
    assert (got.n, got.n_a, got.n_b, got.diff) == (5, 6, 5, 3.0)
    assert got.high - 3 == pytest.approx(sps.t.ppf(0.975, 4) * np.sqrt(0.5), rel=1e-12)
    assert got.high - 3 == pytest.approx(1.963, abs=1e-3)
    assert got.p == pytest.approx(2 * sps.t.sf(3 / np.sqrt(0.5), 4), rel=1e-12)
    assert got.p_wilcoxon == pytest.approx(0.0625, rel=1e-12)
    swapped = paired(b, a)
    assert (swapped.diff, swapped.low, swapped.p) == (-3.0, pytest.approx(-got.high), got.p)


def test_common_seeds_keeps_the_order_of_a():
    a = pd.Series([1.0, 2.0, 3.0, 4.0], index=[7, 3, 9, 1])
    assert common_seeds(a, {1: 0.0, 9: 0.0, 7: 0.0, 100: 0.0}) == [7, 9, 1]
    assert common_seeds(a, {5: 0.0}) == []


@pytest.mark.parametrize("call, match", [
    (lambda: welch_interval([1.0], [1.0, 2.0]), r"a must hold at least 2 values, got 1: \[1.0\]"),
    (lambda: welch_interval([1.0, 2.0], []), r"b must hold at least 2 values, got 0"),
    (lambda: welch_interval([1.0, np.nan, 3.0], [1.0, 2.0]),
     r"a must hold finite values, got nan at position 1"),
    (lambda: welch_interval([1.0, 2.0], [1.0, np.inf]), r"b must hold finite values, got inf"),
    (lambda: welch_interval([1.0, 2.0], [1.0, 3.0], 1.0),
     r"confidence must be in \(0, 1\), got 1.0"),
    (lambda: welch_interval([1.0, 2.0], [1.0, 3.0], 0), r"confidence must be in \(0, 1\), got 0"),
    (lambda: welch_interval([1.0, 2.0], [1.0, 3.0], np.nan), r"confidence .* got nan"),
    (lambda: welch_interval([1.0, 1.0], [2.0, 2.0]), r"zero variance"),
    (lambda: tost_welch([1.0, 2.0], [1.0, 3.0], 0.0), r"margin must be .*> 0, got 0.0"),
    (lambda: tost_welch([1.0, 2.0], [1.0, 3.0], -1), r"margin must be .*> 0, got -1"),
    (lambda: tost_welch([1.0, 2.0], [1.0, 3.0], np.inf), r"margin must be .* got inf"),
    (lambda: tost_welch([1.0], [1.0, 3.0], 1.0), r"a must hold at least 2 values"),
    (lambda: paired({0: 1.0, 1: 2.0}, {1: 2.0, 2: 3.0}),
     r"must share at least 2 seeds, got 1: \[1\]"),
    (lambda: paired({0: 1.0, 1: np.nan}, {0: 1.0, 1: 2.0}),
     r"a_by_seed must hold finite values, got nan for seed 1"),
    (lambda: paired({0: 1.0, 1: 2.0}, pd.Series([1.0, 2.0], index=[0, 0])),
     r"b_by_seed must hold each seed once, got seed 0"),
    (lambda: paired([1.0, 2.0], {0: 1.0}), r"a_by_seed must be a mapping .* got list"),
    (lambda: paired({0: 1.0, 1: 2.0}, {0: 0.0, 1: 1.0}), r"is 1.0 on all 2 common seeds"),
    (lambda: paired({0: 1.0, 1: 2.0}, {0: 0.0, 1: 0.0}, 1.5), r"confidence .* got 1.5"),
    (lambda: unpaired_on_common({0: 1.0}, {0: 1.0}), r"share at least 2 seeds, got 1"),
])
def test_bad_input_raises_value_error_naming_argument_and_value(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_results_are_frozen():
    got = welch_interval([1.0, 2.0, 3.0], [2.0, 4.0, 6.0, 8.0])
    with pytest.raises(AttributeError):
        got.diff = 0.0


def test_mcnemar_by_hand_on_the_discordant_seeds_only():
    # seeds 0-7: a yes, b no; seed 8: b yes, a no; seeds 9-10 agree; seed 11 only in a
    a = pd.Series([1] * 8 + [0, 1, 0, 1], index=range(12)).astype(bool)
    b = pd.Series([0] * 8 + [1, 1, 0], index=range(11)).astype(bool)
    m = mcnemar(a, b)
    assert (m.a_only, m.b_only, m.n) == (8, 1, 11)
    assert m.p == pytest.approx(2 * (1 + 9) / 2**9)        # P(≤ 1 of 9 at ½), both tails
    assert m.diff == pytest.approx(7 / 11)
    assert mcnemar(b[:10], b[:10]).p == 1.0                # none discordant
    with pytest.raises(ValueError, match=r"a_by_seed must hold only True/False .*got \[100"):
        mcnemar(pd.Series([0, 100]), pd.Series([0, 1]))
