"""Tests of Student's and Welch's t-tests (hrl.analysis.ttests, eqs. C.1–C.4)."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from hrl.analysis.stats import per_experiment
from hrl.analysis.ttests import (
    p_from_t,
    student_statistic,
    welch,
    welch_from_summary,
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


def test_welch_statistic_on_cumulative_steps_equals_scipy_and_hand_formula():
    # two learners' runs tables as store.load_runs gives them: one learner's three experiments
    # take 120, 340 and 200 steps in all, the other's four 300, 400, 500 and 600
    a = pd.DataFrame({"seed": [0, 0, 1, 1, 2, 2], "run": [0, 1] * 3,
                      "steps": [100, 20, 300, 40, 150, 50], "seconds": 1.0})
    b = pd.DataFrame({"seed": [0, 0, 1, 1, 2, 2, 3, 3], "run": [0, 1] * 4,
                      "steps": [200, 100, 250, 150, 400, 100, 500, 100], "seconds": 1.0})
    wa, lwr = per_experiment(a).steps, per_experiment(b).steps
    assert wa.tolist() == [120, 340, 200] and lwr.tolist() == [300, 400, 500, 600]
    # by hand: means 220 and 450, s² = 24800/2 and 50000/3, so s²/n = 12400/3 and 12500/3,
    # their sum 8300: t = −230/√8300 = −2.5246, r = 8300² / ((12400/3)²/2 + (12500/3)²/3) = 4.8076
    t, r = welch_statistic(wa, lwr)
    assert t == pytest.approx(-230 / np.sqrt(8300), rel=1e-12)
    assert r == pytest.approx(8300**2 / ((12400 / 3) ** 2 / 2 + (12500 / 3) ** 2 / 3), rel=1e-12)
    assert (t, r) == (pytest.approx(-2.5246, abs=1e-4), pytest.approx(4.8076, abs=1e-4))
    ref = sps.ttest_ind(wa, lwr, equal_var=False)
    assert (t, r) == (pytest.approx(ref.statistic, rel=1e-12), pytest.approx(ref.df, rel=1e-12))
    assert welch(wa, lwr) == pytest.approx(ref.pvalue, rel=1e-10)


def test_welch_from_summary_equals_scipy_and_reproduces_section_2_5():
    from hrl.analysis import thesis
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
    rng = np.random.default_rng(4)
    x, y = rng.normal(0, 1, 7), rng.normal(0.5, 2, 11)
    t, r = student_statistic(x, y)
    ref = sps.ttest_ind(x, y, equal_var=True)
    assert t == pytest.approx(ref.statistic, rel=1e-12) and r == ref.df == 16
    # by hand: x = (1, 2, 3), y = (2, 4, 6, 8): S_p² = (2·1 + 3·20/3)/5 = 22/5,
    # t = −3 / (sqrt(4.4) sqrt(1/3 + 1/4)) = −1.8726
    t, r = student_statistic([1.0, 2.0, 3.0], [2.0, 4.0, 6.0, 8.0])
    assert t == pytest.approx(-3 / (np.sqrt(4.4) * np.sqrt(7 / 12)), rel=1e-12) and r == 5


def test_section_2_5_recomputed_from_table_2_3_as_printed():
    from hrl.analysis import ch2
    assert round(ch2.printed_welch("steps")[2], 2) == 0.82                 # §2.5 prints 0.82
    assert round(ch2.printed_welch("seconds")[2], 2) == 0.18               # and 0.18
    t, r, p = ch2.printed_welch("seconds_per_step")
    assert t < 0 and p > 1e-3                                              # far from 2.2·10⁻¹¹
    t100, r100, p100 = ch2.printed_welch("seconds_per_step", 1e-2)
    assert t100 == pytest.approx(10 * t) and r100 == pytest.approx(r)     # se shrinks tenfold
    assert 1e-12 < p100 < 1e-10                                            # §2.5's 2.2·10⁻¹¹
