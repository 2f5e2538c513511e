"""Tests of hrl.analysis.stats: the per-experiment summaries and the names it gives the chapters."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from hrl.analysis import intervals, stats, ttests, verdicts
from hrl.analysis.stats import band_quantile, compare_runs, curve, mean_variance, per_experiment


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
    # printed tables of Student's t: t(0.975, 29) = 2.045, t(0.975, 1) = 12.706
    assert abs(band_quantile(30) - 2.045) < 1e-3
    assert abs(band_quantile(2) - 12.706) < 1e-3
    assert abs(band_quantile(30, 0.90) - 1.699) < 1e-3
    with pytest.raises(ValueError):
        band_quantile(1)


def test_stats_gives_the_tests_intervals_and_verdicts_under_their_own_names():
    # the chapters and the scorecard take them from stats: the objects their own modules hold
    for name in stats.__all__:
        home = next((m for m in (ttests, intervals, verdicts) if name in vars(m)), stats)
        assert getattr(stats, name) is getattr(home, name), name
    assert {"welch", "welch_interval", "paired", "mcnemar", "verdict", "holm",
            "VERDICTS"} <= set(stats.__all__)
