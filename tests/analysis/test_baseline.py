"""The search for the thesis's baseline: each reading by hand, the search's rules by property."""

import itertools
import math

import numpy as np
import pandas as pd
import pytest

from hrl.analysis import baseline, common, lattice
from hrl.envs.two_room import TwoRoomConfig


def runs_of_table(steps, unmoved=None):
    steps = np.asarray(steps, dtype=int)
    unmoved = np.zeros_like(steps) if unmoved is None else np.asarray(unmoved, dtype=int)
    return pd.DataFrame([{"seed": s, "run": r, "steps": int(steps[s, r]),
                          "reached_goal": bool(steps[s, r] < 1000),
                          "unmoved_steps": int(unmoved[s, r])}
                         for s, r in itertools.product(*map(range, steps.shape))])


# two experiments, three runs; experiment 1's run 1 is cut
STEPS = [[100, 40, 20], [300, 1000, 30]]


@pytest.mark.parametrize("statistic, curve, cumulative", [
    ("every run", [200, 520, 25], (160 + 1330) / 2),
    ("runs that reached", [200, 40, 25], 200 + 40 + 25),
    ("cut runs left out", [200, 40, 25], (160 + 330) / 2),
    ("medians", [200, 520, 25], (160 + 1330) / 2),        # the median of two is their mean
    ("moves only", [190, 515, 25], (150 + 1310) / 2),
])
def test_each_reading_of_the_statistic_by_hand(statistic, curve, cumulative):
    got_curve, running = baseline.reading_curve(
        np.array(STEPS), np.array(STEPS) < 1000, statistic,
        moved=np.array(STEPS) - np.array([[10, 0, 0], [10, 10, 0]]))
    assert got_curve.tolist() == pytest.approx(curve) and running[-1] == pytest.approx(
        cumulative)
    assert running[0] == pytest.approx(curve[0])          # after run 0: run 0's own
    assert np.all(np.diff(running) >= 0)                  # steps only add up


def test_medians_differ_from_means_with_three_experiments():
    steps = np.array([[10, 10], [20, 10], [90, 10]])
    curve, running = baseline.reading_curve(steps, steps < 1000, "medians")
    assert curve.tolist() == [20, 10] and running.tolist() == [20, 30]


def test_a_run_that_no_experiment_reached_is_unknown_and_adds_nothing():
    steps = np.array([[100, 1000, 20], [300, 1000, 30]])
    curve, running = baseline.reading_curve(steps, steps < 1000, "runs that reached")
    assert math.isnan(curve[1]) and running.tolist() == [200, 200, 200 + 25]
    assert common.settled_run([50, math.nan, 50], window=1) == 2   # NaN is not settled


def test_summary_reads_the_runs_table():
    got = baseline.summary(runs_of_table([[800, 600] + [20] * 18, [800, 600] + [30] * 18]))
    # settled from run 1: its 10-run mean is (600 + 9 · 25) / 10 = 82.5 <= 100
    assert got == {"run0": 800, "run1": 600, "settled": 1, "cumulative": 800 + 600 + 25 * 18}
    with pytest.raises(ValueError, match="is none of"):
        baseline.summary(runs_of_table([[1] * 10]), "mean")


def test_ratios_distance_and_within_by_hand():
    numbers = {"run0": 400.0, "run1": 600.0, "settled": 10, "cumulative": 4160.0}
    r = baseline.ratios(numbers)
    assert r == {"run0": 2.0, "run1": 1.0, "settled": 0.5, "cumulative": 1.0}
    assert baseline.distance(r) == pytest.approx(2.0) and not baseline.within(r)
    near = baseline.ratios({"run0": 240.0, "run1": 460.0, "settled": 24, "cumulative": 5200.0})
    assert baseline.within(near) and baseline.distance(near) == pytest.approx(600 / 460)
    assert not baseline.within({**near, "cumulative": 1.26})
    never = baseline.ratios({**numbers, "settled": None})
    assert never["settled"] == math.inf and baseline.distance(never) == math.inf
    assert baseline.distance(baseline.ratios(baseline.THESIS)) == 1.0


def test_the_bootstrap_is_repeatable_and_collapses_on_identical_experiments():
    same = runs_of_table([[400, 1200 // 2] + [20] * 18] * 4)
    intervals = baseline.bootstrap_ratios(same, n=50)["every run"]
    assert intervals["run0"] == (2.0, 2.0) and intervals["run1"] == (1.0, 1.0)
    varied = runs_of_table(np.random.default_rng(3).integers(10, 900, size=(6, 12)))
    assert baseline.bootstrap_ratios(varied, n=200) == baseline.bootstrap_ratios(varied, n=200)
    lo, hi = baseline.bootstrap_ratios(varied, n=200)["every run"]["run0"]
    point = baseline.ratios(baseline.summary(varied))["run0"]
    assert lo < point < hi
    # asked together, each statistic gets the intervals it gets alone: the same resamples
    together = baseline.bootstrap_ratios(varied, ("medians", "every run"), n=200)
    for statistic in ("medians", "every run"):
        assert together[statistic] == baseline.bootstrap_ratios(varied, (statistic,), n=200)[
            statistic]
    with pytest.raises(ValueError, match="'mean' is none of"):
        baseline.bootstrap_ratios(varied, ("mean",))


def test_the_goal_radius_found_gives_run0_at_the_target_and_no_smaller_one_does():
    def walk(r):
        return lattice.random_walk_stats(TwoRoomConfig(goal_radius=r), grid=4).capped_mean
    radius = baseline.goal_radius_for_run0(600.0, tolerance=4.0, grid=4)
    assert walk(radius) <= 600.0 < walk(radius - 4.0)
    assert baseline.goal_radius_for_run0(900.0, grid=4) == 5.0       # ours already does
    with pytest.raises(ValueError, match="no goal radius up to 10"):
        baseline.goal_radius_for_run0(10.0, high=10.0, grid=4)


def test_the_thesis_budget_by_hand():
    assert baseline.left_per_run() == pytest.approx((4160 - 200 - 600) / 98)
    assert baseline.left_per_run(settling=True) == pytest.approx((4160 - 800 - 1000) / 88)


def test_the_verdict_names_the_nearest_and_whether_any_qualifies():
    far = {"learner": "A", "statistic": "medians", "run0": 400.0, "run1": 600.0, "settled": 20,
           "cumulative": 4160.0}
    near = {**far, "learner": "B", "run0": 210.0}
    rows = [{**row, **{f"r_{k}": v for k, v in baseline.ratios(row).items()}} for row in
            (far, near)]
    for row in rows:
        ratio = {k: row[f"r_{k}"] for k in baseline.NUMBERS}
        row.update(distance=baseline.distance(ratio), within=baseline.within(ratio),
                   rest=baseline.distance(ratio, baseline.AFTER_RUN0))
    table = pd.DataFrame(rows).sort_values("distance").reset_index(drop=True)
    assert baseline.verdict(table).startswith("1 of the readings come within 25%")
    assert "B under “medians”, 1.05 times away" in baseline.verdict(table)
    only_far = table[table.learner == "A"].reset_index(drop=True)
    assert baseline.verdict(only_far) == (
        "No reading comes within 25% of the thesis on all four numbers. The nearest, A under "
        "“medians”, lies 2.00 times away, farthest on run 0. Leaving out run 0, where most "
        "readings share the random walk's value, the nearest is A under “medians”, 1.00 times "
        "away, farthest on run 1.")


def test_the_search_sorts_by_distance_then_without_run0():
    tail = [200] * 18 + [20] * 20          # settles after run 16 (mean of runs 16-25: 92)
    runs_of = {"never": runs_of_table([[800] + [500] * 39]),
               "half": runs_of_table([[800, 300] + tail]),
               "near": runs_of_table([[800, 600] + tail])}
    values = baseline.search_values(runs_of)
    every = values[values.statistic == "every run"].reset_index(drop=True)
    # run 0 is 4 times the thesis's for all three: "near" is nearer without it (run 1 600)
    assert every.learner.tolist() == ["near", "half", "never"]
    assert every.distance.tolist() == pytest.approx([4.0, 4.0, math.inf])
    assert every.settled[0] == 16
    assert every.rest.tolist() == pytest.approx([(800 + 600 + 3600 + 400) / 4160, 2.0, math.inf])
    table = baseline.search_table(every)
    assert table.columns.tolist() == ["Learner", "Statistic", "Run 0", "Run 1", "Settled",
                                      "Cumulative", "Distance (without run 0)"]
    assert table.iloc[2]["Settled"] == "∞" and table.iloc[0]["Run 0"] == "4.00"
    assert table.iloc[0]["Distance (without run 0)"] == "4.00 (1.30)"
    shown = baseline.search_table(every.head(1), {("near", "every run"): {"run1": (0.5, 2.0)}})
    assert shown.iloc[0]["Run 1"] == "1.00 (0.50–2.00)" and shown.iloc[0]["Run 0"] == "4.00"


def test_each_learner_is_summarised_with_its_readings_and_its_cut_share():
    from hrl.registry import get, sweeps

    base = get("2d-flat-wa")
    costly = sweeps.derive(base, {"env.step_reward": -10.0, "agent.ties": "first"})
    steps = [[100] * 10, [300, 1000] + [30] * 8]           # ten runs each; one run cut
    runs_of = {baseline.learner_label(base): runs_of_table(steps),
               baseline.learner_label(costly): runs_of_table([[1000] * 10, [5] * 10])}
    table = baseline.learner_summaries([base, costly], runs_of).set_index("learner")
    ours = table.loc["ε 0.1 · replay on reward · unknown 0"]
    assert (ours.step_cost, ours.first_of_ties, ours.run0, ours.run1, ours.cumulative) == (
        0.0, False, 200.0, 550.0, (1000 + 1540) / 2)
    assert ours.cut == pytest.approx(1 / 20)
    other = table.loc["ε 0.1 · replay on reward · unknown 0 · step cost 10 · first of ties"]
    assert (other.step_cost, other.first_of_ties, other.cut) == (10.0, True, 0.5)
    assert (other.epsilon, other.replay, other.q_default) == (0.1, "reward", 0.0)


def test_what_the_cost_and_ties_sweep_found_is_said_from_its_rows():
    learners = pd.DataFrame([
        # learner, epsilon, step_cost, first_of_ties, run0, settled, cumulative, cut
        ("ours", 0.1, 0.0, False, 800.0, None, 30000.0, 0.2),
        ("first", 0.1, 0.0, True, 1000.0, None, 100000.0, 1.0),
        ("cost 1", 0.1, 1.0, False, 487.0, None, 29568.0, 0.04),
        ("cost 1 first", 0.1, 1.0, True, 744.0, None, 35808.0, 0.05),
        ("cost 10", 0.1, 10.0, False, 404.0, None, 49967.0, 0.15),
        ("cost 1 at 0.3", 0.3, 1.0, False, 556.0, None, 36192.0, 0.08),
    ], columns=["learner", "epsilon", "step_cost", "first_of_ties", "run0", "settled",
                "cumulative", "cut"])
    values = pd.DataFrame({"learner": ["ours", "cost 1", "cost 10"],
                           "statistic": ["every run"] * 3, "settled": [None, None, None],
                           "distance": [4.0, math.inf, math.inf]})
    said = baseline.cost_and_ties(learners, values, "ours", 0.1)
    assert said == {
        "cost-run0": "404", "cost-run0-learner": "cost 10", "cost-run0-ratio": "2.0",
        "cost-cum-low": "29568", "cost-cum-high": "49967",
        "cost-never": "none of the learners with a cost settles",
        "cost-any": "nor under any other reading of the statistic, so each lies infinitely far "
                    "from the thesis",
        "cost-ours-cum": "30000", "ties-cut": "100", "ties-cost-run0": "744",
        "cost1-run0": "487"}
    values.loc[2, ["settled", "statistic", "distance"]] = [40.0, "medians", 3.5]
    learners.loc[4, "settled"] = 40.0
    again = baseline.cost_and_ties(learners, values, "ours", 0.1)
    assert again["cost-never"] == "1 of the learners with a cost settles"
    assert again["cost-any"] == ("under other readings of the statistic 1 of them do, the "
                                 "nearest (cost 10, “medians”) 3.50 times from the thesis")
