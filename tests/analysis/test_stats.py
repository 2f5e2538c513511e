import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from hrl.analysis import stats as _st
from hrl.analysis.stats import (
    CONTRADICTED,
    NOT_REPRODUCED,
    NOT_TESTABLE,
    REPRODUCED,
    SAME_DIRECTION,
    VERDICTS,
    Equivalence,
    Paired,
    WelchInterval,
    common_seeds,
    compare_runs,
    curve,
    mcnemar,
    mean_variance,
    paired,
    per_experiment,
    relative_margin,
    tost_welch,
    unpaired_on_common,
    verdict,
    welch,
    welch_interval,
    welch_statistic,
)


def test_welch_against_hand_formula():
    a = np.array([1.0, 2.0, 3.0, 4.0])
    b = np.array([2.0, 4.0, 6.0, 8.0, 10.0])
    # t = (2.5 - 6) / sqrt(1.6667/4 + 10/5) = -3.5 / 1.5546 = -2.2514; Welch-Satterthwaite
    # df = (0.41667 + 2)^2 / (0.41667^2 / 3 + 2^2 / 4) = 5.8403 / 1.05787 = 5.5208
    from scipy import stats
    t = -3.5 / np.sqrt((5 / 3) / 4 + 10 / 5)
    df = (5 / 12 + 2) ** 2 / ((5 / 12) ** 2 / 3 + 4 / 4)
    assert t == pytest.approx(-2.2514, abs=1e-4) and df == pytest.approx(5.5208, abs=1e-4)
    assert welch(a, b, "less") == pytest.approx(stats.t.cdf(t, df), rel=1e-10)
    assert welch(a, b) == pytest.approx(2 * stats.t.cdf(t, df), rel=1e-10)
    assert welch(a, b, "greater") == pytest.approx(1 - stats.t.cdf(t, df), rel=1e-10)
    with pytest.raises(ValueError, match="alternative must be one of"):
        welch(a, b, "bigger")


def test_welch_statistic_equals_scipy_and_eqs_c3_c4():
    rng = np.random.default_rng(5)
    for n, m in ((30, 30), (5, 12), (2, 3)):
        x, y = rng.normal(0, 1, n), rng.normal(0.5, 3, m)
        t, r = welch_statistic(x, y)
        ref = sps.ttest_ind(x, y, equal_var=False)
        assert t == pytest.approx(ref.statistic, rel=1e-12)
        assert r == pytest.approx(ref.df, rel=1e-12)
    # by hand: x = (1, 2, 3), y = (2, 4, 6, 8): s_x²/n = 1/3, s_y²/m = (20/3)/4 = 5/3, so
    # t = (2 − 5)/sqrt(2) = −2.1213 and r = 4 / ((1/9)/2 + (25/9)/3) = 4 / (1/18 + 25/27) = 4.0755
    t, r = welch_statistic([1.0, 2.0, 3.0], [2.0, 4.0, 6.0, 8.0])
    assert t == pytest.approx(-3 / np.sqrt(2), rel=1e-12)
    assert r == pytest.approx(4 / (1 / 18 + 25 / 27), rel=1e-12)
    with pytest.raises(ValueError, match="at least 2 values"):
        welch_statistic([1.0], [1.0, 2.0])


def test_per_experiment_and_curve():
    runs = pd.DataFrame({"seed": [0, 0, 1, 1], "run": [0, 1, 0, 1],
                         "steps": [100, 20, 300, 40], "seconds": [1.0, 0.2, 2.0, 0.5]})
    per = per_experiment(runs)
    assert per.steps.tolist() == [120, 340] and per.seconds.tolist() == [1.2, 2.5]
    assert per.seconds_per_step.tolist() == pytest.approx([0.01, 2.5 / 340])
    assert mean_variance(per.steps) == (230.0, pytest.approx(24200.0))  # (110² · 2) / 1
    c = curve(runs)
    assert c["mean"].tolist() == [200.0, 30.0]
    # the band is t(0.975, 1) = 12.706 standard errors for 2 experiments: sd of (100, 300) is
    # 141.42, / sqrt(2) = 100
    assert (c["hi"] - c["mean"]).tolist() == pytest.approx([1270.62, 127.062], rel=1e-5)
    assert curve(runs, cumulative=True)["mean"].tolist() == [200.0, 230.0]


def test_compare_runs_counts_identical_seeds_and_tests_the_means():
    rng = np.random.default_rng(0)
    old = pd.DataFrame({"seed": np.repeat(np.arange(6), 3), "run": np.tile(np.arange(3), 6),
                        "steps": rng.integers(10, 1000, 18), "seconds": 1.0})
    new = old.copy()
    new.loc[new.seed == 2, "steps"] += 5  # one seed moved in all three runs
    new.loc[(new.seed == 4) & (new.run == 1), "steps"] -= 1
    got = compare_runs(new.sample(frac=1, random_state=1), old)
    assert got["identical_seeds"] == 4 and got["seeds"] == 6
    assert got["identical_runs"] == (18 - 4) / 18
    cn, co = new.groupby("seed").steps.sum(), old.groupby("seed").steps.sum()
    assert got["steps_new"] == cn.mean() and got["steps_old"] == co.mean()
    assert got["p"] == sps.ttest_ind(cn, co, equal_var=False).pvalue
    with pytest.raises(ValueError, match="same seeds"):
        compare_runs(new[new.seed < 5], old)


def test_per_experiment_sums_decisions_and_option_use():
    runs = pd.DataFrame({"seed": [0, 0, 1], "run": [0, 1, 0], "steps": [10, 4, 7],
                         "seconds": [1.0, 0.5, 2.0], "decisions": [6, 4, 7],
                         "option_calls": [1, 0, 0], "option_steps": [5, 0, 0]})
    per = per_experiment(runs)
    assert per.loc[0].tolist() == [14, 1.5, 1.5 / 14, 10, 1, 5]
    assert per.loc[1, "decisions"] == 7 and "falls" not in per


def test_band_quantile_is_students_t_for_the_number_of_seeds():
    from hrl.analysis.stats import band_quantile
    # printed tables of Student's t: t(0.975, 29) = 2.045, t(0.975, 1) = 12.706
    assert abs(band_quantile(30) - 2.045) < 1e-3
    assert abs(band_quantile(2) - 12.706) < 1e-3
    assert abs(band_quantile(30, 0.90) - 1.699) < 1e-3
    with pytest.raises(ValueError):
        band_quantile(1)


def test_welch_statistic_fails_when_a_formula_is_off():
    # guards that the scipy comparison above can fail: a pooled t, or ddof 0, differs from
    # Welch's on unequal samples by far more than the tolerance used
    rng = np.random.default_rng(11)
    x, y = rng.normal(0, 1, 5), rng.normal(1, 4, 12)
    t, r = welch_statistic(x, y)
    ref = sps.ttest_ind(x, y, equal_var=False)
    pooled = sps.ttest_ind(x, y, equal_var=True)
    assert t != pytest.approx(pooled.statistic, rel=1e-3) and r != pytest.approx(pooled.df)
    biased = (x.mean() - y.mean()) / np.sqrt(x.var() / 5 + y.var() / 12)
    assert biased != pytest.approx(ref.statistic, rel=1e-3)


def test_welch_statistic_on_chapter_2s_cumulative_steps_equals_scipy():
    from hrl.engine import store
    wa, lwr = (per_experiment(store.load_runs(name)).steps
               for name in ("2d-flat-wa", "2d-flat-lwr"))
    t, r = welch_statistic(wa, lwr)
    ref = sps.ttest_ind(wa, lwr, equal_var=False)
    assert (t, r) == (pytest.approx(ref.statistic, rel=1e-12), pytest.approx(ref.df, rel=1e-12))
    assert welch(wa, lwr) == pytest.approx(ref.pvalue, rel=1e-10)


def test_welch_from_summary_equals_scipy_and_reproduces_section_2_5():
    from hrl.analysis import thesis
    from hrl.analysis.stats import p_from_t, welch_from_summary
    rng = np.random.default_rng(2)
    x, y = rng.normal(3, 2, 9), rng.normal(1, 5, 14)
    assert welch_from_summary(x.mean(), x.var(ddof=1), 9, y.mean(), y.var(ddof=1), 14) == \
        pytest.approx(welch_statistic(x, y), rel=1e-14)
    # Table 2.3a's printed means and variances over 30 experiments give §2.5's p = 0.82, and
    # Table 2.3b's give its one-sided p = 0.18
    (mw, vw), (ml, vl) = thesis.TABLE_2_3["steps"]["wa"], thesis.TABLE_2_3["steps"]["lwr"]
    t, r = welch_from_summary(mw, vw, 30, ml, vl, 30)
    ref = sps.ttest_ind_from_stats(mw, np.sqrt(vw), 30, ml, np.sqrt(vl), 30, equal_var=False)
    assert t == pytest.approx(ref.statistic, rel=1e-12)
    assert round(p_from_t(t, r), 2) == thesis.WELCH_2_5["steps"][1] == 0.82
    (mw, vw), (ml, vl) = thesis.TABLE_2_3["seconds"]["wa"], thesis.TABLE_2_3["seconds"]["lwr"]
    assert round(p_from_t(*welch_from_summary(mw, vw, 30, ml, vl, 30), "less"), 2) == 0.18
    with pytest.raises(ValueError, match="at least 2"):
        welch_from_summary(0.0, 1.0, 1, 0.0, 1.0, 5)
    with pytest.raises(ValueError, match="variances"):
        welch_from_summary(0.0, 0.0, 3, 0.0, 0.0, 5)


def test_student_statistic_equals_scipy_and_hand_formula():
    from hrl.analysis.stats import student_statistic
    rng = np.random.default_rng(4)
    x, y = rng.normal(0, 1, 7), rng.normal(0.5, 2, 11)
    t, r = student_statistic(x, y)
    ref = sps.ttest_ind(x, y, equal_var=True)
    assert t == pytest.approx(ref.statistic, rel=1e-12) and r == ref.df == 16
    # by hand: x = (1, 2, 3), y = (2, 4, 6, 8): S_p² = (2·1 + 3·20/3)/5 = 22/5,
    # t = −3 / (sqrt(4.4) sqrt(1/3 + 1/4)) = −1.8726
    t, r = student_statistic([1.0, 2.0, 3.0], [2.0, 4.0, 6.0, 8.0])
    assert t == pytest.approx(-3 / (np.sqrt(4.4) * np.sqrt(7 / 12)), rel=1e-12) and r == 5


# --- what a comparison can claim: intervals, equivalence, paired seeds, verdicts -----------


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


def test_section_2_5_recomputed_from_table_2_3_as_printed():
    from hrl.analysis import ch2
    assert round(ch2.printed_welch("steps")[2], 2) == 0.82                 # §2.5 prints 0.82
    assert round(ch2.printed_welch("seconds")[2], 2) == 0.18               # and 0.18
    t, r, p = ch2.printed_welch("seconds_per_step")
    assert t < 0 and p > 1e-3                                              # far from 2.2·10⁻¹¹
    t100, r100, p100 = ch2.printed_welch("seconds_per_step", 1e-2)
    assert t100 == pytest.approx(10 * t) and r100 == pytest.approx(r)     # se shrinks tenfold
    assert 1e-12 < p100 < 1e-10                                            # §2.5's 2.2·10⁻¹¹


# --- Holm's rule and sizes -------------------------------------------------------------------


def test_holm_by_hand():
    # sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1: 0.02, 0.03, 0.06, 0.04 -> 0.04 raised to 0.06
    assert _st.holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert _st.holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])  # capped at 1
    assert _st.holm([0.02]) == pytest.approx([0.02])            # one test: unchanged
    assert len(_st.holm([])) == 0
    with pytest.raises(ValueError, match=r"p_values\[1\] must be in \[0, 1\], got 1.5"):
        _st.holm([0.1, 1.5])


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
        assert {int(k) for k in np.flatnonzero(_st.holm(p) < alpha)} == rejected


def test_size_verdict_says_what_the_interval_shows():
    assert _st.size_verdict(0.001, 0.8) == (_st.REPRODUCED, _st.CONSISTENT)
    assert _st.size_verdict(0.3, 0.8) == (_st.NOT_REPRODUCED, _st.TOO_WIDE)
    assert _st.size_verdict(0.001, 0.01) == (_st.CONTRADICTED, _st.BEYOND)
    assert _st.size_verdict(None, 0.8) == (_st.REPRODUCED, _st.CONSISTENT)


def test_bootstrap_p_values_by_hand():
    reps = np.array([10.0, 20.0, 30.0, np.inf])       # B = 4: (k + 1) / 5
    # at or below 25: 2 of 4 -> 3/5; at or above 15: 3 of 4 -> 4/5; twice the smaller, capped
    assert _st.bootstrap_outside(reps, 15, 25) == 1.0
    # the band 1 to 5: no replicate at or below 5 -> 1/5, so twice: 2/5
    assert _st.bootstrap_outside(reps, 1, 5) == pytest.approx(0.4)
    # every replicate beyond: the smallest p B replicates can give, 2/(B + 1)
    assert _st.bootstrap_outside(np.full(999, 50.0), 15, 25) == pytest.approx(2 / 1000)
    assert _st.bootstrap_outside(np.full(999, 5.0), 15, 25) == pytest.approx(2 / 1000)
    assert _st.bootstrap_share(reps, np.inf) == pytest.approx(0.8)   # 2 (1 + 1) / 5
    assert _st.bootstrap_share(np.full(999, 5.0), np.inf) == pytest.approx(2 / 1000)
    with pytest.raises(ValueError, match="low <= high"):
        _st.bootstrap_outside(reps, 25, 15)
    with pytest.raises(ValueError, match="without NaN"):
        _st.bootstrap_outside([1.0, np.nan], 1, 2)


def test_bootstrap_outside_is_below_alpha_exactly_when_the_percentile_interval_misses():
    rng = np.random.default_rng(5)
    for centre in np.linspace(0, 40, 41):
        reps = rng.normal(centre, 4, 9999)
        low, high = np.quantile(reps, [0.025, 0.975], method="inverted_cdf")
        missed = high < 15 or low > 25
        p = _st.bootstrap_outside(reps, 15, 25)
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
        assert (_st.beyond_band(x, low, high) < 0.05) == missed
    # a ratio: Welch's test of a against rho * b at the band's nearer edge
    a, b = rng.normal(6, 1, 30), rng.normal(10, 1, 30)
    expected = 2 * sps.ttest_ind(a, 0.55 * b, equal_var=False, alternative="greater").pvalue
    assert _st.beyond_band(a, 0.5, 0.55, b) == pytest.approx(expected)
    assert _st.beyond_band(a, 0.55, 0.65, b) == 1.0  # the ratio lies inside the band
    with pytest.raises(ValueError, match="low <= high"):
        _st.beyond_band(a, 0.7, 0.6)
