import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from hrl.analysis.stats import (
    compare_runs,
    curve,
    mean_variance,
    per_experiment,
    welch,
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
