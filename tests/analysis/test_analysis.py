"""Chapter 2's analysis: hand-worked examples, brute force and scipy."""

import dataclasses
import itertools
import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from hrl.analysis import ch2, ch2_field, ch2_parameters, ch3, ch4, common, learners, stats, thesis
from hrl.analysis.tables import MISSING, markdown, p_value
from hrl.envs.field3d import geometry
from hrl.registry import EXPERIMENTS, get, measurements


def make_runs(steps, reached=None, seconds=None, cpu=None):
    """A runs table from ``steps[seed][run]`` (and the same shapes for the other columns).

    By default a run reached the goal unless it took 1000 steps, and took 1 ms per step."""
    steps = np.asarray(steps, dtype=int)
    reached = steps < 1000 if reached is None else np.asarray(reached, dtype=bool)
    seconds = steps * 1e-3 if seconds is None else np.asarray(seconds, dtype=float)
    cpu = seconds if cpu is None else np.asarray(cpu, dtype=float)
    rows = [{"seed": s, "run": r, "steps": int(steps[s, r]), "seconds": float(seconds[s, r]),
             "cpu_seconds": float(cpu[s, r]), "reached_goal": bool(reached[s, r]), "samples": 0}
            for s, r in itertools.product(range(steps.shape[0]), range(steps.shape[1]))]
    return pd.DataFrame(rows)


def test_every_experiment_has_a_readable_label():
    assert set(common.LABELS) == set(EXPERIMENTS) | set(measurements())
    labels = list(common.LABELS.values())
    assert len(set(labels)) == len(labels)
    assert not any(n in text or "_" in text for text in labels for n in ("2d-", "3d-", "field3d"))
    with pytest.raises(KeyError, match="no reader's label"):
        common.label("2d-flat-unknown")


def test_window_mean_and_cut_share_by_hand():
    runs = make_runs([[1000, 10, 20], [1000, 1000, 40]])
    assert common.window_mean(runs, 1) == pytest.approx((10 + 20 + 1000 + 40) / 4)
    assert common.window_mean(runs, 0, 1) == 1000
    assert common.cut_share(runs) == pytest.approx(100 * 3 / 6)
    assert common.cut_share(runs, 1, 2) == pytest.approx(50)
    assert common.cut_share_per_run(runs).tolist() == pytest.approx([100, 50, 0])
    with pytest.raises(ValueError):
        common.window_mean(runs, 5)


def test_learned_after_by_hand():
    # one experiment; windows of 2: means 750, 275, 50, 50 -> learned from run 2
    runs = make_runs([[1000, 500, 50, 50, 50]])
    assert common.learned_after(runs, threshold=100, window=2) == 2
    # a relapse at run 3 (window means 750, 275, 125, 125): learned only... never
    runs = make_runs([[1000, 500, 50, 200, 50]])
    assert common.learned_after(runs, threshold=100, window=2) is None
    # everything below the threshold: learned from run 0
    assert common.learned_after(make_runs([[10] * 12]), threshold=100) == 0
    # the curve is the mean over experiments: (150 + 50) / 2 = 100 <= 100
    runs = make_runs([[1000, 150, 150, 150], [1000, 50, 50, 50]])
    assert common.learned_after(runs, threshold=100, window=1) == 1


def brute_learned_after(curve, threshold, window):
    starts = range(len(curve) - window + 1)
    for r in starts:
        if all(np.mean(curve[q:q + window]) <= threshold for q in starts if q >= r):
            return r
    return None


def test_learned_after_against_brute_force():
    rng = np.random.default_rng(7)
    for _ in range(200):
        n_runs, window = int(rng.integers(5, 30)), int(rng.integers(1, 5))
        steps = rng.integers(5, 250, size=(3, n_runs))
        curve = steps.mean(axis=0)
        got = common.learned_after(make_runs(steps), threshold=100, window=window)
        assert got == brute_learned_after(curve, 100, window)


def test_the_settling_run_of_experiments_drawn_again():
    # identical experiments: every draw has the same curve, so every replicate is its run
    steps = np.tile([1000, 500, 50, 50, 50], (4, 1))
    reps = common.settled_run_bootstrap(steps, resamples=50, window=2)
    assert (reps == common.settled_run(steps[0], window=2)).all() and reps[0] == 2
    # one experiment never settles and one settles from run 0: by brute force, every draw's
    # replicate is the settling run of the mean of the rows it drew (inf for never)
    steps = np.array([[1000, 1000, 1000, 1000], [10, 10, 10, 10], [300, 50, 50, 50]])
    reps = common.settled_run_bootstrap(steps, resamples=200, seed=3, window=1)
    draws = np.random.default_rng(3).integers(0, 3, size=(200, 3))
    for rows, got in zip(draws, reps, strict=True):
        run = brute_learned_after(steps[rows].mean(axis=0), 100, 1)
        assert got == (np.inf if run is None else run)
    assert np.isinf(reps).any() and (reps == 0).any()
    # the same seed gives the same replicates
    assert (common.settled_run_bootstrap(steps, 200, 3, window=1) == reps).all()
    with pytest.raises(ValueError, match="at least 2 experiments"):
        common.settled_run_bootstrap(steps[:1])
    with pytest.raises(ValueError, match="without NaN"):
        common.settled_run_bootstrap(np.array([[1.0, np.nan], [1.0, 2.0]]))


def test_run_summary_and_late_runs_by_hand():
    steps = np.full((2, 25), 30)
    steps[:, 0] = [1000, 400]
    steps[:, 1] = [200, 600]
    steps[0, 20:] = [1000, 1000, 1000, 30, 30]  # experiment 0: 3 of 5 late runs cut
    runs = make_runs(steps)
    s = ch2.run_summary(runs)
    assert s["run0"] == 700 and s["run1"] == 400 and s["run0_reached"] == 50
    assert s["late"] == pytest.approx((3 * 1000 + 7 * 30) / 10)
    assert s["late_cut"] == pytest.approx(30)
    assert s["cumulative"] == pytest.approx(steps.sum(axis=1).mean())
    late = ch2.late_runs(runs)
    assert late == {"cut": pytest.approx(30), "reached_mean": 30.0, "reached_median": 30.0,
                    "stuck": 1}


def test_phases_by_hand():
    steps = np.full((1, 100), 10)
    steps[0, 20:60] = 200
    steps[0, 90:] = 1000
    ph = ch2.phases(make_runs(steps))
    assert ph["mid"] == 200
    assert ph["end"] == pytest.approx((30 * 10 + 10 * 1000) / 40)
    assert ph["end_cut"] == pytest.approx(50)


def test_run1_outcomes():
    runs = make_runs([[500, 1000], [1000, 20], [30, 40], [40, 1000]])
    assert ch2.run1_outcomes(runs) == ([2], [0, 3])


def test_step_times_and_standard_error():
    runs = make_runs([[100, 300]], seconds=[[1.0, 1.0]], cpu=[[0.5, 1.5]])
    assert ch2.step_time(runs) == pytest.approx(2 / 400)
    assert ch2.cpu_seconds_per_step(runs).tolist() == pytest.approx([2 / 400])
    fast = make_runs([[100, 300]], seconds=[[0.1, 0.1]])
    assert ch2.speedup(runs, fast) == pytest.approx(10)
    assert common.standard_error([1, 2, 3]) == pytest.approx(1 / np.sqrt(3))


def test_table_2_1_is_the_thesis_s():
    rows = ch2_parameters.table_2_1_values(get("2d-flat-wa"))
    assert all(ours == theirs for _, ours, theirs in rows[:-1])
    assert rows[-1][2] is None
    table = ch2_parameters.table_2_1(get("2d-flat-wa"))
    assert table.Ours.tolist()[:3] == ["0.2", "0.99", "0.1"]
    assert table["Thesis (Table 2.1)"].iloc[-1] == "not stated"
    markdown(table)


def test_table_2_2_is_the_thesis_s_and_follows_the_config():
    from hrl.registry import FIELD3D_FLAT

    rows = {text: (ours, theirs)
            for text, ours, theirs in ch2_parameters.table_2_2_values(FIELD3D_FLAT)}
    assert rows["Max. neighbour distance d_max (m)"] == (5.0, 5.0)
    assert rows["Bandwidth h (m)"] == (2.5, 2.5)
    assert rows["Reward at the goal"] == (geometry.GOAL_REWARD, 1000.0)
    assert rows["Goal radius: reward if |f₂| < this (m)"] == (2.0, 2.0)
    assert rows["Run cut after (simulated s)"] == (3600.0, 3600.0)
    assert rows["Default value of an unknown prediction q_default"][1] is None
    assert all(ours == theirs for ours, theirs in rows.values() if theirs is not None)
    # only d_max and h differ from Table 2.1's
    t21 = {text: theirs for text, _, theirs in ch2_parameters.table_2_1_values(get("2d-flat-wa"))}
    assert {t for t, (_, theirs) in rows.items() if t21.get(t, theirs) != theirs} == {
        "Max. neighbour distance d_max (m)", "Bandwidth h (m)"}
    # a changed configuration shows up in "Ours", not in the thesis's column
    changed = dataclasses.replace(
        FIELD3D_FLAT, hedger=dataclasses.replace(FIELD3D_FLAT.hedger, h=3.0),
        env=dataclasses.replace(FIELD3D_FLAT.env, time_limit=1800.0, field=dataclasses.replace(
            FIELD3D_FLAT.env.field, goal_radius=1.5)))
    table = ch2_parameters.table_2_2(changed).set_index("Parameter")
    assert table.loc["Bandwidth h (m)"].tolist() == ["3", "2.5"]
    assert table.loc["Goal radius: reward if |f₂| < this (m)"].tolist() == ["1.5", "2"]
    assert table.loc["Run cut after (simulated s)"].tolist() == ["1800", "3600"]
    assert table.loc["Max. neighbour distance d_max (m)"].tolist() == ["5", "5"]
    assert table["Thesis (Table 2.2)"].iloc[-1] == "not stated"
    markdown(table.reset_index())


def two_methods():
    wa = make_runs([[100, 200], [300, 400], [500, 1000]],
                   seconds=[[0.1, 0.2], [0.3, 0.4], [0.6, 1.0]],
                   cpu=[[0.1, 0.2], [0.3, 0.5], [0.5, 1.0]])
    lwr = make_runs([[200, 200], [100, 100], [900, 1000]],
                    seconds=[[0.4, 0.4], [0.2, 0.3], [1.8, 2.0]])
    return wa, lwr


def test_table_2_3_values_by_hand():
    wa, lwr = two_methods()
    values = ch2.table_2_3_values({"wa": wa, "lwr": lwr}, {"wa": lwr, "lwr": wa})
    # WA's cumulative steps per experiment: 300, 700, 1500
    assert values.loc[("wa", "ours"), ("steps", "mean")] == pytest.approx(2500 / 3)
    assert values.loc[("wa", "ours"), ("steps", "var")] == pytest.approx(
        np.var([300, 700, 1500], ddof=1))
    # WA's ms per step: 0.3/300, 0.7/700 and 1.6/1500 seconds, so 1, 1 and 16/15 ms
    per_step = [1.0, 1.0, 16 / 15]
    assert values.loc[("wa", "ours"), ("seconds_per_step", "mean")] == pytest.approx(
        np.mean(per_step))
    assert values.loc[("wa", "ours"), ("seconds_per_step", "var")] == pytest.approx(
        np.var(per_step, ddof=1))
    # LWR's: 2, 2.5 and 2 ms per step; the previous WA is our LWR here
    assert values.loc[("wa", "previous"), ("seconds_per_step", "mean")] == pytest.approx(6.5 / 3)
    assert values.loc[("lwr", "ours"), ("seconds", "mean")] == pytest.approx(5.1 / 3)
    # the thesis's row, in ms and ms²
    assert values.loc[("wa", "thesis"), ("steps", "mean")] == 4160
    assert values.loc[("wa", "thesis"), ("seconds_per_step", "mean")] == pytest.approx(22.6)
    assert values.loc[("lwr", "thesis"), ("seconds_per_step", "var")] == pytest.approx(321)


def test_table_2_3_prints_as_the_thesis():
    wa, lwr = two_methods()
    table = ch2.table_2_3({"wa": wa, "lwr": lwr}, {"wa": wa, "lwr": lwr})
    thesis_wa = table[table.Method == "WA, thesis"].iloc[0].tolist()
    assert thesis_wa == ["WA, thesis", "4160", "8.91·10⁶", "97.3", "5250", "22.6", "305"]
    assert table[table.Method == "WA, ours"].iloc[0, 1] == "833"
    assert list(table.columns)[1:] == [
        "(a) steps to goal: X̄", "s²", "(b) run time: X̄ (s)", "s² (s²)",
        "(c) run time per step: X̄ (ms)", "s² (ms²)"]
    text = markdown(table)
    assert "e+" not in text and "nan" not in text.lower()


def test_welch_tests_against_scipy():
    wa, lwr = two_methods()
    tests = ch2.welch_tests(wa, lwr)
    per_wa, per_lwr = stats.per_experiment(wa), stats.per_experiment(lwr)
    for key, (alternative, p_thesis) in thesis.WELCH_2_5.items():
        expected = sps.ttest_ind(per_wa[key], per_lwr[key], equal_var=False,
                                 alternative=alternative).pvalue
        assert tests.loc[key, "p"] == pytest.approx(expected)
        assert tests.loc[key, "p_thesis"] == p_thesis
    # CPU seconds over steps per experiment: WA 0.3/300, 0.8/700, 1.5/1500; LWR as wall clock
    cpu = sps.ttest_ind([1e-3, 0.8 / 700, 1e-3], [2e-3, 2.5e-3, 3.8 / 1900], equal_var=False,
                        alternative="less").pvalue
    assert tests.loc["cpu_seconds_per_step", "p"] == pytest.approx(cpu)
    table = ch2.welch_table(tests)
    assert table["p, thesis (§2.5)"].tolist() == ["0.82", "0.18", "2.2·10⁻¹¹", MISSING]
    assert table["H₁"].tolist()[:2] == ["μ_WA ≠ μ_LWR", "μ_WA < μ_LWR"]


def test_summary_table_has_no_blank_or_internal_name():
    steps = np.full((2, 30), 500)
    steps[1, 0] = 1000
    fast = np.full((2, 30), 50)
    fast[:, :5] = 1000
    variants = {"2d-flat-wa": make_runs(steps), "2d-flat-lwr": make_runs(fast)}
    walk = SimpleNamespace(capped_mean=800.4, p_reach=0.44)
    floor = SimpleNamespace(mean=21.93)
    table = ch2.summary_table(variants, walk, floor)
    assert table["Learned after run"].tolist()[:2] == ["never", "5"]
    assert table.iloc[0].tolist() == ["WA", "750", "50", "500", "500", "never", "15250"]
    assert table.iloc[-2].tolist()[:3] == ["Uniform random walk (exact)", "800", "44"]
    assert table.iloc[-1].tolist()[-3:] == ["22", MISSING, "2193"]
    text = markdown(table)
    assert "2d-" not in text and "nan" not in text.lower() and "None" not in text


def test_core_and_lwr_fit_tables():
    comparisons = {
        "2d-flat-wa": {"steps_old": 100.0, "steps_new": 100.0, "identical_seeds": 30,
                       "seeds": 30, "identical_runs": 1.0, "p": float("nan")},
        "2d-flat-lwr": {"steps_old": 4950.6, "steps_new": 3364.1, "identical_seeds": 3,
                        "seeds": 30, "identical_runs": 0.318, "p": 0.0551},
    }
    table = ch2.core_table(comparisons)
    assert table.iloc[0].tolist() == ["WA", "100", "100", "30 of 30", "100", MISSING]
    assert table.iloc[1].tolist() == ["LWR", "4951", "3364", "3 of 30", "32", "0.055"]
    wa = make_runs(np.full((3, 100), 100) + np.arange(3)[:, None])
    steps = np.full((3, 100), 100)
    steps[:, 80:] = 1000
    steps[0, 0] = 400
    late = make_runs(steps)
    fits = ch2.lwr_fit_table({"LWR": late, "WA": wa}, wa)
    cum_late = stats.per_experiment(late).steps
    assert fits.iloc[0].tolist() == [
        "LWR", "28100", "100", "550", "100",
        p_value(stats.welch(stats.per_experiment(wa).steps, cum_late))]
    assert fits.iloc[1, -1] == MISSING


def bench_frame():
    rows = []
    for dim, method, n, compiled, previous, query in [
            (2, "wa", 1000, 40.0, 800.0, 10.0), (2, "wa", 100000, 50.0, 600.0, 12.0),
            (2, "lwr", 1000, 20.0, 200.0, 9.0), (2, "lwr", 100000, 30.0, 900.0, 11.0),
            (4, "wa", 1000, 60.0, 100.0, 13.0), (4, "wa", 100000, 90.0, 100.0, 14.0)]:
        for impl, value in (("compiled", compiled), ("previous", previous),
                            ("reference", 10 * compiled)):
            rows.append({"impl": impl, "dim": dim, "method": method, "op": "step",
                         "n_samples": n, "median_us": value})
            rows.append({"impl": impl, "dim": dim, "method": method, "op": "query",
                         "n_samples": n, "median_us": query})
    return pd.DataFrame(rows)


def test_benchmark_summary_by_hand():
    s = ch2.benchmark_summary(bench_frame())
    assert s["worst"] == {(2, "lwr"): 30.0, (2, "wa"): 50.0, (4, "wa"): 90.0}
    assert s["growth"][2, "wa"] == pytest.approx(1.25)
    assert s["growth"][4, "wa"] == pytest.approx(1.5)
    # 2D ratios: 800/40 = 20, 600/50 = 12, 200/20 = 10, 900/30 = 30 -> median 16
    assert s["speedup"] == pytest.approx(16)


def test_benchmark_table_prints_ratios():
    table = ch2.benchmark_table(bench_frame())
    first = table.iloc[0].tolist()
    assert first == ["2D", "LWR", "1,000", "9.00", "20.0", "200 (10×)", "200 (10×)"]
    assert len(table) == 6
    markdown(table)


def _option_runs(steps, decisions, calls, option_steps):
    """Two experiments of two runs each."""
    return pd.DataFrame({"seed": [0, 0, 1, 1], "run": [0, 1, 0, 1], "steps": steps,
                         "seconds": [1.0] * 4, "decisions": decisions, "option_calls": calls,
                         "option_steps": option_steps})


def test_cumulative_counts_a_flat_learners_steps_as_decisions():
    flat = pd.DataFrame({"seed": [0, 0, 1], "run": [0, 1, 0], "steps": [5, 3, 4],
                         "seconds": [1.0, 1.0, 1.0]})
    per = common.cumulative(flat)
    assert per.decisions.tolist() == [8, 4] and per.option_calls.tolist() == [0, 0]


def test_table_3_3_and_welch_3_5_hand_worked():
    per = {"flat": common.cumulative(_option_runs([500, 500, 700, 700], [500, 500, 700, 700],
                                                    [0] * 4, [0] * 4)),
           "init": common.cumulative(_option_runs([100, 100, 200, 200], [60, 60, 150, 150],
                                                    [2, 2, 1, 1], [42, 42, 51, 51])),
           "uninit": common.cumulative(_option_runs([300, 300, 300, 500], [200, 200, 250, 350],
                                                      [1, 1, 1, 1], [101, 101, 51, 151]))}
    values = learners.learner_table_values(per, thesis.TABLE_3_3)
    # init: cumulative steps 200 and 400: mean 300, variance 20000; decisions 120, 300
    assert values.loc["init"].tolist()[:4] == [300.0, 20000.0, 210.0, 16200.0]
    assert values.loc["init", "thesis_mean"] == 1280.0
    table = learners.learner_table(values, {"flat": "Flat", "init": "Init", "uninit": "Uninit"})
    assert table.iloc[1].tolist() == ["Init", "300", "2.00·10⁴", "210", "1.62·10⁴", "1280",
                                      "5.21·10⁵"]
    tests = learners.learner_welch_tests(per, thesis.WELCH_3_5)
    assert tests[["a", "b", "alternative"]].values.tolist() == [
        ["flat", "init", "greater"], ["flat", "uninit", "greater"], ["init", "uninit", "less"]]
    expected = sps.ttest_ind([1000, 1400], [200, 400], equal_var=False,
                             alternative="greater").pvalue
    assert tests.p_steps[0] == pytest.approx(expected, rel=1e-12)
    assert tests.p_thesis.tolist() == [6.5e-6, 0.020, 1.1e-6]
    assert learners.learner_welch_table(tests, "§3.5").iloc[0, 0] == "μ_flat > μ_init"
    # init calls: 4 + 2 = 6 over 2 experiments x 2 runs; 84 + 102 = 186 steps in 6 calls
    assert learners.option_use(per["init"], 2) == (1.5, 31.0)


def test_pretraining_runs_table():
    table = ch3.pretraining_runs({1: np.array([7, 3]), 0: np.array([9, 5])})
    assert table.values.tolist() == [[0, 0, 9], [0, 1, 5], [1, 0, 7], [1, 1, 3]]
    assert stats.curve(table)["mean"].tolist() == [8.0, 4.0]


def test_chosen_when_offered_and_unmoved_share():
    runs = pd.DataFrame({"option_calls": [1, 3], "option_offered": [4, 4],
                         "steps": [1000, 20], "unmoved_steps": [600, 2],
                         "reached_goal": [False, True]})
    assert ch3.chosen_when_offered(runs) == 0.5
    assert ch3.unmoved_share(runs) == 0.6
    assert ch3.unmoved_share(runs, cut_only=False) == pytest.approx(602 / 1020)


def test_subgoal_summaries_hand_worked():
    goals = pd.DataFrame({"seed": [0, 0, 2], "run": [5, 9, 3], "x": [50.0, 20.0, 55.0],
                          "y": [25.0, 40.0, 30.0]})
    # distances to (50, 25): 0, 33.5, 7.07: two of three within 10 m
    assert ch4.near_share(goals, (50.0, 25.0), 10.0) == pytest.approx(2 / 3)
    assert ch4.subgoal_counts(goals, range(3)).tolist() == [2, 0, 1]
    assert ch4.first_subgoal_runs(goals).to_dict() == {0: 5, 2: 3}
    assert np.isnan(ch4.near_share(goals.iloc[:0], (0.0, 0.0), 1.0))


def test_discovery_cost_separates_runs_that_made_a_subgoal():
    runs = pd.DataFrame({"seed": [0] * 4 + [1] * 4, "run": [88, 89, 90, 91] * 2,
                         "subgoals": [0, 1, 1, 1, 0, 0, 1, 1],
                         "discovery_cpu_seconds": [0.001, 0.1, 0.003, 0.005,
                                                   0.002, 0.002, 0.2, 0.004]})
    bookkeeping, teaching = ch4.discovery_cost(runs)
    # runs >= 90 without a new sub-goal: 3, 5 and 4 ms; runs that made one: 100 and 200 ms
    assert bookkeeping == pytest.approx(4.0) and teaching == pytest.approx(150.0)


def test_identical_experiments():
    a = pd.DataFrame({"seed": [0, 0, 1, 1], "run": [0, 1, 0, 1], "steps": [5, 3, 4, 4]})
    b = a.copy()
    b.loc[3, "steps"] = 9
    assert common.identical_experiments(a, b) == 1 and common.identical_experiments(a, a) == 2


# -- the humanoid's learning runs --------------------------------------------------------------

def _field_runs(hours_by_seed, decisions=10, falls=1, spread=0):
    rows = []
    for seed, hours in enumerate(hours_by_seed):
        for run in range(2):  # two runs of half the time each
            d = decisions + spread * seed
            rows.append({"seed": seed, "run": run, "steps": d, "seconds": 1.0, "decisions": d,
                         "sim_seconds": hours * 1800.0, "falls": falls})
    return pd.DataFrame(rows)


def test_field_table_values_by_hand():
    per = {"flat": common.cumulative(_field_runs([1.0, 3.0])),
           "to-door": common.cumulative(_field_runs([1.0, 1.0, 1.0], decisions=5))}
    v = learners.field_table_values(per)
    assert v.loc["flat"].tolist() == [2, 2.0, 2.0, 20.0, 0.0, 2.0]
    assert v.loc["to-door", "hours_var"] == 0.0 and v.loc["to-door", "decisions_mean"] == 10.0
    table = learners.field_table(v, {"flat": "Flat", "to-door": "To-door"})
    assert table["X̄ (h)"].tolist() == ["2.00", "1.00"]


def test_field_welch_tests_compare_the_common_seeds_against_scipy():
    rng = np.random.default_rng(1)
    a, b = rng.normal(18, 3, 12), rng.normal(15, 2, 10)
    per = {"flat": common.cumulative(_field_runs(a, spread=1)),
           "opt": common.cumulative(_field_runs(b, spread=2))}
    t = learners.field_welch_tests(per, [("flat", "opt", "greater", "about 3 h faster")])
    on = a[:10]  # seeds 0-9: the ones both have
    assert t.n[0] == 10
    assert t.p_time[0] == pytest.approx(
        sps.ttest_ind(on, b, equal_var=False, alternative="greater").pvalue)
    ci = sps.ttest_ind(on, b, equal_var=False).confidence_interval(0.95)
    assert (t.hours[0], t.hours_lo[0], t.hours_hi[0]) == pytest.approx(
        (on.mean() - b.mean(), ci.low, ci.high))
    paired = sps.ttest_rel(on, b)
    assert t.p_paired[0] == pytest.approx(paired.pvalue)
    assert (t.paired_lo[0], t.paired_hi[0]) == pytest.approx(
        tuple(paired.confidence_interval(0.95)))
    decisions = [10 + s for s in range(10)], [10 + 2 * s for s in range(10)]
    assert t.p_decisions[0] == pytest.approx(sps.ttest_ind(
        *(np.array(d) * 2 for d in decisions), equal_var=False, alternative="greater").pvalue)
    table = learners.field_welch_table(t, {"flat": "Flat", "opt": "To-door"})
    assert table.iloc[0, 0] == "μ(Flat) > μ(To-door)" and table.n[0] == "10"
    assert table.iloc[0, -1] == "about 3 h faster"


def test_real_time_factor_and_heading_spread():
    runs = pd.DataFrame({"sim_seconds": [300.0, 900.0], "seconds": [1.0, 3.0]})
    assert ch2_field.real_time_factor(runs) == 300.0
    same = pd.DataFrame({"heading_deg": [30.0, 30.0, 30.0]})
    assert ch4.headings_spread(same) == pytest.approx(0.0, abs=1e-6)
    # two headings 90 degrees apart: R = cos 45 deg, spread = sqrt(-2 ln R) rad
    pair = pd.DataFrame({"heading_deg": [-45.0, 45.0]})
    assert ch4.headings_spread(pair) == pytest.approx(
        np.degrees(np.sqrt(-2 * np.log(np.cos(np.pi / 4)))))
    assert ch4.headings_spread(pd.DataFrame({"heading_deg": [0.0, 180.0]})) == np.inf


def test_field_shortest_way_by_hand():
    from hrl.envs.field3d.geometry import FieldConfig
    field = FieldConfig()
    # obstacles at x in [2.45, 2.55] below y = 5/3 and above y = 10/3; goal circle r = 2 at (5, 5)
    # From (2.05, 2.9) the line to (5, 5) is at y = 3.18 and 3.26 on the obstacles' faces:
    # straight through the doorway.
    assert ch2_field.field_shortest_way(field, (2.05, 2.9)) == pytest.approx(
        np.hypot(2.95, 2.1) - 2.0)
    # From the start area's centre (1.225, 2.5) the straight line leaves the doorway at
    # y = 3.377 > 10/3: the way bends round the upper obstacle's far corner (2.55, 10/3).
    corner = np.array([2.55, 10 / 3])
    expected = np.hypot(*(corner - (1.225, 2.5))) + np.hypot(*(corner - (5, 5))) - 2.0
    assert ch2_field.field_shortest_way(field) == pytest.approx(expected)
    # From high up in the left room: down to the near corner, along the obstacle's end to the
    # far one, then on.
    near = np.array([2.45, 10 / 3])
    expected = np.hypot(*(near - (2.0, 4.5))) + 0.1 + np.hypot(*(corner - (5, 5))) - 2.0
    assert ch2_field.field_shortest_way(field, (2.0, 4.5)) == pytest.approx(expected)
    # inside the goal circle: no way left
    assert ch2_field.field_shortest_way(field, (4.0, 4.0)) == 0.0


def test_field_shortest_way_against_a_grid_search():
    """On a fine grid of points off the obstacles (8-neighbour moves, none over the obstacles'
    ends at the outer walls), no way is shorter than ours, and the grid's way is at most a few
    per cent longer (its moves bend in 45° steps)."""
    from scipy.sparse import lil_matrix
    from scipy.sparse.csgraph import dijkstra

    from hrl.envs.field3d.geometry import FieldConfig
    field, step = FieldConfig(), 0.05
    xs = np.arange(0, 5 + step / 2, step)
    points = np.array([(x, y) for x in xs for y in xs])
    inside = np.zeros(len(points), bool)
    for x0, x1, y0, y1 in field.obstacles:
        inside |= ((points[:, 0] > x0 - 1e-9) & (points[:, 0] < x1 + 1e-9)
                   & (points[:, 1] > y0 - 1e-9) & (points[:, 1] < y1 + 1e-9))
    index = {(round(x / step), round(y / step)): i for i, (x, y) in enumerate(points)}
    graph = lil_matrix((len(points) + 1, len(points) + 1))
    goal = len(points)
    for (i, j), k in index.items():
        if inside[k]:
            continue
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
            m = index.get((i + di, j + dj))
            if m is not None and not inside[m] and not ch2_field.crosses(
                    points[k], points[m], field.obstacles):
                graph[k, m] = graph[m, k] = step * np.hypot(di, dj)
        d = np.hypot(*(points[k] - (5, 5)))
        if d <= 2.0:
            graph[k, goal] = 1e-12
    grid = dijkstra(graph.tocsr(), directed=False, indices=goal)
    for start in [(0.4, 0.4), (1.2, 2.5), (2.05, 4.6), (2.0, 1.0), (0.5, 4.5), (2.0, 4.5)]:
        ours = ch2_field.field_shortest_way(field, start)
        theirs = grid[index[(round(start[0] / step), round(start[1] / step))]]
        assert ours <= theirs + 1e-9
        assert theirs <= 1.09 * ours + step


def test_field_start_ways_cover_the_start_area():
    from hrl.envs.field3d.geometry import FieldConfig
    field = FieldConfig()
    ways = ch2_field.field_start_ways(field, step=0.05)
    assert len(ways) == 34 * 85  # x 0.4..2.05 and y 0.4..4.6 in steps of 0.05, ends included
    # the nearest start: on the start area's right edge, level with the doorway's upper end
    assert ways.min() == pytest.approx(min(ch2_field.field_shortest_way(field, (2.05, y))
                                           for y in np.linspace(0.4, 4.6, 85)))
    assert ways.max() == pytest.approx(ch2_field.field_shortest_way(field, (0.4, 0.4)))


def test_option_distance_by_hand():
    options = pd.DataFrame({"gait": ["forward", "forward", "left", "left", "left"],
                            "along": [0.2, 0.4, 0.1, 0.3, 5.0], "fell": [0, 0, 0, 0, 1]})
    assert ch2_field.option_distance(options) == pytest.approx((0.3 + 0.2) / 2)


def test_field_cost_values_by_hand():
    r = pd.DataFrame({"seed": [0, 0, 1], "steps": [10, 20, 20], "seconds": [1.0, 1.0, 2.0],
                      "sim_seconds": [1800.0, 3600.0, 1800.0], "falls": [1, 1, 2],
                      "assisted_standups": [0, 1, 0]})
    v = ch2_field.field_cost_values({"flat": r}).loc["flat"]
    assert v.tolist() == pytest.approx([2, 2.0, 4 / 3600, 1800.0, 8.0, 25.0])
    table = ch2_field.field_cost_table(ch2_field.field_cost_values({"flat": r}), {"flat": "Flat"})
    assert table.iloc[0].tolist() == ["Flat", "2", "2", "1.11·10⁻³", "1800", "8.00", "25.0%"]


def test_humanoid_note_says_when_results_are_preliminary():
    assert common.humanoid_note({"Flat": 12, "To-door": 10}, 10) == \
        "Experiments behind these results: Flat 12, To-door 10."
    note = common.humanoid_note({"Flat": 12, "To-door": 4}, 10)
    assert note.startswith("Preliminary") and "To-door 4" in note and "at least 10" in note


def _pose_runs(hours_by_seed, calls=0):
    rows = [{"seed": s, "run": r, "steps": int(h * 100), "seconds": 1.0, "decisions": 10,
             "sim_seconds": h * 1800.0, "falls": 0, "option_calls": calls, "option_steps": 0}
            for s, h in enumerate(hours_by_seed) for r in range(2)]
    return pd.DataFrame(rows)


def test_pose_sweep_compares_each_width_with_flat_on_the_same_experiments():
    rng = np.random.default_rng(3)
    flat_hours = rng.normal(20, 4, 12)
    narrow = flat_hours[:8] - rng.normal(3, 1, 8)          # 8 experiments, faster
    flat = _pose_runs(flat_hours)
    subgoals = pd.DataFrame({"seed": [0, 0, 1, 5], "run": [3, 4, 2, 9],
                             "x": [2.5, 2.6, 4.0, 2.0], "y": [2.5, 2.4, 1.0, 2.5],
                             "heading_deg": [10.0, -50.0, 170.0, 0.0]})
    none = subgoals.iloc[:0]
    values = ch4.pose_sweep({0.5: (_pose_runs(narrow, calls=2), subgoals),
                             2.5: (flat[flat.seed < 6], none)}, flat, (2.5, 2.5), 1.0)
    first, wide = values.iloc[0], values.iloc[1]
    assert list(values.h) == [0.5, 2.5] and (first.n, wide.n) == (8, 6)
    assert first.subgoals == pytest.approx(4 / 8)
    assert first.near == pytest.approx(75.0)                  # 3 of 4 within 1 m
    assert first.calls == pytest.approx(2.0)
    paired = sps.ttest_rel(narrow, flat_hours[:8])
    assert first["diff"] == pytest.approx((narrow - flat_hours[:8]).mean())
    assert (first.low, first.high) == pytest.approx(tuple(paired.confidence_interval(0.95)))
    assert first.p_paired == pytest.approx(paired.pvalue)
    assert first.p_welch == pytest.approx(
        sps.ttest_ind(narrow, flat_hours[:8], equal_var=False).pvalue)
    assert first.identical == 0
    # the width that made nothing repeats the flat runs: no test, all identical
    assert wide["diff"] == 0 and np.isnan(wide.p_paired) and wide.identical == 6
    assert np.isnan(wide.near)
    table = ch4.pose_sweep_table(values, 1.0)
    assert list(table["Within 1 m of the doorway"]) == ["75%", "–"]
    assert table["Difference from flat (h), 95%"][1] == "0 (identical runs)"
    with pytest.raises(ValueError, match="h = 1 m has 1 experiment.s. in common"):
        ch4.pose_sweep({1.0: (flat[flat.seed == 0], none)}, flat, (2.5, 2.5), 1.0)


def test_split_cached_keeps_the_order_and_finds_a_manifest(tmp_path, monkeypatch):
    from types import SimpleNamespace

    from hrl.engine import disk
    monkeypatch.setattr(disk, "DATA_DIR", tmp_path)
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "manifest.json").write_text("{}")
    (tmp_path / "c").mkdir()                                     # a folder without a manifest
    a, b, c = (SimpleNamespace(name=n) for n in "abc")
    assert common.split_cached([c, b, a]) == ([b], [c, a])


def test_the_verdicts_on_wa_against_lwr_in_words():
    from hrl.analysis import ch2
    shared = "an LWR fit adds little to the search and the hull test that both methods share"
    assert ch2.cost_verdict(0.01, True, 0.02) == (
        f"LWR's extra cost is significant, as in the thesis, though in the compiled core {shared}.")
    assert ch2.cost_verdict(0.2, True, 0.4).startswith("LWR's extra cost is not significant")
    assert ch2.cost_verdict(0.9, False, 0.0844) == (
        "unlike the thesis, LWR is the cheaper of the two here, if not significantly (p = 0.084 "
        f"two-sided): in the compiled core {shared}.")
    assert ch2.preference_verdict(0.01, 0.5, True, False) == (
        "here the methods do not even learn alike.")
    assert ch2.preference_verdict(0.97, 0.5, False, False) == (
        "no difference in learning is found, but neither is one ruled out, and WA is not even "
        "the cheaper per step.")
    assert ch2.preference_verdict(0.97, 0.01, True, True) == (
        "the methods are shown to learn alike within the margin, and WA's lower cost per step "
        "is significant.")
    said = ch2.steps_verdict(0.97, -2500.0, 3100.0, 3300.0, 0.33, False)
    assert "90% interval of LWR's minus WA's mean is −2500 to 3100 steps, against a margin of " \
           "±3300" in said and said.endswith("p = 0.33: these experiments cannot show that the "
                                             "two methods learn equally fast")
    assert ch2.steps_verdict(0.01, 0, 1, 1, 0.5, False) == (
        "unlike the thesis, the difference is significant at the 5% level")


def test_the_humanoids_summary_and_the_gaits_reach_by_hand():
    from hrl.envs.field3d.geometry import FieldConfig
    # two experiments of 100 runs: runs 0-9 take 600 s and are cut every other run; later
    # runs take 100 s in 10 options; the fastest reached run is experiment 1's run 50, 40 s
    rows = []
    for seed in (0, 1):
        for run in range(100):
            early = run < 10
            rows.append({"seed": seed, "run": run, "steps": 30 if early else 10,
                         "sim_seconds": 600.0 if early else 100.0,
                         "reached_goal": not (early and run % 2 == 0), "seconds": 1.0})
    runs = pd.DataFrame(rows)
    runs.loc[(runs.seed == 1) & (runs.run == 50), ["sim_seconds", "steps"]] = [40.0, 4]
    got = ch2_field.humanoid_summary(runs)
    assert got["early"] == 600.0 and got["late"] == 100.0 and got["ratio"] == 6.0
    assert got["cut_early"] == 50.0 and got["cut_late"] == 0.0 and got["options_late"] == 10.0
    assert (got["best_seconds"], got["best_options"]) == (40.0, 4)
    assert got["hours"] == pytest.approx((10 * 600 + 90 * 100 - 60 / 2) / 3600)
    # every gait steps 0.25 m but one option of 0.5 m; a fallen option is left out
    ground = pd.DataFrame({"gait": ["forward", "backward", "left", "right", "forward",
                                    "forward"],
                           "along": [0.25, 0.25, 0.25, 0.25, 0.25, 9.0],
                           "fell": [False, False, False, False, False, True]})
    ground.loc[4, "along"] = 0.5
    field = FieldConfig()
    reach = ch2_field.gait_reach(field, ground, best_options=10**6)
    assert reach["step"] == pytest.approx((0.375 + 0.25 * 3) / 4)
    assert reach["ratio"] == pytest.approx(0.5 / reach["step"])
    assert reach["options_thesis"] == pytest.approx(reach["path"] / 0.5)
    assert (reach["step_max_gait"], reach["step_max"], reach["step_top"]) == ("forward", 0.375,
                                                                              0.5)
    assert reach["reach_share"] == 100.0                    # a million options reach anywhere
    assert ch2_field.gait_reach(field, ground, best_options=0)["reach_share"] == 0.0


def _tests3(p_init, p_uninit, p_between):
    return pd.DataFrame({"a": ["flat", "flat", "init"], "b": ["init", "uninit", "uninit"],
                         "p_steps": [p_init, p_uninit, p_between]})


def test_the_ranking_verdict_says_its_order_and_which_steps_hold():
    thesis_order = {"init": 10.0, "uninit": 20.0, "flat": 30.0}
    said = ch3.ranking_verdict(_tests3(0.01, 0.2, 0.3), thesis_order)
    assert said == ("the order of the means can, and it is the thesis's (the pre-initialised "
                    "option first, the uninitialised second, flat last); but of its three steps "
                    "only the pre-initialised option's lead over the flat learner is significant "
                    "in primitive steps (Table 3.A, one-sided as in the thesis).")
    other = ch3.ranking_verdict(_tests3(0.01, 0.04, 0.5), {"init": 10, "uninit": 40, "flat": 30})
    assert "it is not the thesis's" in other
    assert ("only the pre-initialised option's lead over the flat learner and the "
            "uninitialised option's lead over the flat learner are significant") in other
    assert "none is significant" in ch3.ranking_verdict(_tests3(0.5, 0.5, 0.05), thesis_order)
    assert "all three are significant" in ch3.ranking_verdict(_tests3(0.01, 0.01, 0.049),
                                                              thesis_order)


def test_the_leads_are_said_one_sided_and_as_judged():
    said = ch3.leads_said(0.003, 0.2, "is reproduced", "is not reproduced")
    assert said == ("one-sided as in the thesis, the pre-initialised one's lead is significant "
                    f"(p = {p_value(0.003)}) and the uninitialised one's is not "
                    f"(p = {p_value(0.2)}); two-sided, as the scorecard tests, the first claim "
                    "is reproduced and the second is not reproduced")
    assert "lead is not significant" in ch3.leads_said(0.05, 0.01, "a", "b")
    assert "uninitialised one's is too" in ch3.leads_said(0.05, 0.01, "a", "b")


def _row(**fields):
    return SimpleNamespace(**{"hours": -2.0, "p_time": 0.3, "p_paired": 0.3, "paired_lo": -3.25,
                              "paired_hi": -0.5, "hours_lo": -4.0, "hours_hi": 1.5, "n": 28,
                              **fields})


def test_the_flat_against_filter_verdict_follows_welch_then_the_paired_test():
    assert ch4.flat_filter_verdict(_row(p_time=0.01)) == (
        "Unlike the thesis, Welch's test finds discovery slower.")
    assert ch4.flat_filter_verdict(_row(p_time=0.01, hours=1.0)).endswith("discovery faster.")
    assert ch4.flat_filter_verdict(_row()) == (
        "Neither test finds a difference, as the thesis finds none.")
    assert ch4.flat_filter_verdict(_row(p_paired=0.02)) == (
        "Welch's test finds no difference, as the thesis finds none; the paired test, which "
        "compares each experiment with the flat one from the same starts, finds discovery "
        "slower (paired 95% interval of flat minus discovery −3.25 to −0.500 h).")


def test_the_field_pose_comparison_is_said_as_pose_minus_the_other():
    # the row is other − pose: hours −2 means pose needed 2 h more
    interval = (f"Welch's 95% interval −1.50 to 4.00 h on 28 experiments, p = {p_value(0.01)}; "
                f"paired: 0.500 to 3.25 h, p = {p_value(0.3)}")
    assert ch4.pose_compared(_row(p_time=0.01), "the flat learner") == (
        f"it needed 2.00 h more than the flat learner ({interval})")
    assert ch4.pose_compared(_row(p_time=0.01, hours=2.0), "x").startswith("it needed 2.00 h less")
    assert ch4.pose_compared(_row(), "that condition").startswith(
        "no difference from that condition was found (2.00 h; Welch's 95% interval")


def test_table_2_f_names_the_closest_ablation_and_says_each_verdict():
    wa = {"run0": 800.4, "run1": 1500.0, "cumulative": 33388.0}
    lwr = {"run0": 790.0, "run1": 1400.0, "cumulative": 36000.0}
    ablations = {"2d-flat-wa-replay-online": {"cumulative": 20000.0},
                 "2d-flat-wa-replay-episode-end": {"cumulative": 25000.0}}
    table = ch2.differences_table({"wa": wa, "lwr": lwr}, ablations, 800.0, 0.3, False, 0.4,
                                  {"wa": 16.0, "lwr": 48.0})
    rows = table.set_index("Result")
    assert list(table.columns) == ["Result", "Thesis", "Ours", "Why"]
    assert rows.loc["Run 0, mean steps", "Ours"] == "800"
    assert rows.loc["Run 1, mean steps", "Ours"] == "1500 (WA), 1400 (LWR)"
    assert rows.loc["WA against LWR, steps", "Ours"] == (
        f"no difference found (p = {p_value(0.3)}; equal within a tenth not shown, "
        f"p = {p_value(0.4)})")
    assert "LWR / WA ratio 3.00 (thesis" in rows.loc["Run time per step", "Why"]
    closest = rows.loc["Closest ablation, cumulative steps", "Ours"]
    assert closest == f"20000 ({common.label('2d-flat-wa-replay-online')})"
    shown = ch2.differences_table({"wa": wa, "lwr": lwr}, ablations, 800.0, 0.01, True, 0.02,
                                  {"wa": 16.0, "lwr": 48.0}).set_index("Result")
    assert shown.loc["WA against LWR, steps", "Ours"].startswith("different (p = ")
    assert "equal within a tenth shown" in shown.loc["WA against LWR, steps", "Ours"]


def test_table_4_b_counts_each_conditions_sub_goals_by_hand():
    found = {"a": pd.DataFrame({"seed": [0, 0, 1], "run": [3, 7, 5], "x": [50.0, 52.0, 90.0],
                                "y": [25.0, 26.0, 5.0]}),
             "b": pd.DataFrame({"seed": [], "run": [], "x": [], "y": []})}
    table = ch4.subgoal_table(found, [0, 1, 2], {"a": "A", "b": "B"}, (50.0, 25.0), 10.0)
    assert list(table.columns) == ["Condition", "Sub-goals", "Per experiment, mean",
                                   "Per experiment, range", "First made at run (median)",
                                   "Within 10 m of the doorway"]
    # A: 2, 1 and 0 sub-goals in experiments 0-2; first at runs 3 and 5; two of three near
    assert table.iloc[0].tolist() == ["A", "3", "1.00", "0–2", "4", "67%"]
    assert table.iloc[1].tolist() == ["B", "0", "0", "0–0", MISSING, MISSING]


def test_the_humanoids_discovery_summary_by_hand():
    subgoals = pd.DataFrame({"seed": [0, 0, 1], "run": [3, 4, 2], "x": [2.5, 2.6, 4.0],
                             "y": [2.5, 2.4, 1.0], "heading_deg": [10.0, -50.0, 170.0]})
    runs = _pose_runs([2.0, 4.0], calls=3)
    per = common.cumulative(runs)
    got = ch4.field_discovery_summary(subgoals, per, runs, 2, (2.5, 2.5), 1.0)
    assert got["count"] == 1.5 and got["near"] == pytest.approx(200 / 3)
    assert got["facing"] == pytest.approx(100 / 3) and got["hours"] == pytest.approx(3.0)
    assert (got["calls"], got["length"]) == learners.option_use(per, 2)
    none = ch4.field_discovery_summary(subgoals.iloc[:0], per, runs, 2, (2.5, 2.5), 1.0)
    assert none["count"] == 0 and math.isnan(none["near"]) and math.isnan(none["facing"])
    flat = _pose_runs([2.0, 4.0])
    assert ch4.field_discovery_summary(subgoals, common.cumulative(flat), flat, 2, (2.5, 2.5),
                                       1.0)["calls"] == 0.0
