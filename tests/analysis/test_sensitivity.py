"""The sensitivity chapter's summaries, on hand-made sweeps."""

import matplotlib
import pandas as pd
import pytest

from hrl.analysis import ch4, sensitivity

matplotlib.use("Agg")


def table():
    # three points of a discovery sweep over lam: slower, no difference, faster than flat
    return pd.DataFrame({
        "discovery.lam": [0.5, 0.7, 0.9], "name": ["a", "b", "c"], "n": [10, 10, 10],
        "steps": [5000.0, 4000.0, 3000.0], "steps_se": [100.0] * 3,
        "diff": [900.0, -50.0, -1100.0], "low": [400.0, -600.0, -1500.0],
        "high": [1400.0, 500.0, -700.0], "p": [0.001, 0.8, 0.0004],
        "p_paired": [0.002, 0.7, 0.001], "subgoals": [1.0, 2.0, 3.0],
        "near": [0.2, 0.9, 1.0], "core_seconds": [36.0, 36.0, 72.0],
        "identical": [False, False, False]})


def test_conclusions_count_the_points_where_each_holds_and_name_the_others():
    t = table().assign(subgoals=[0.0, 2.0, 3.0], near=[float("nan"), 0.05, 0.3])
    found = sensitivity.conclusions(t, uniform=0.1).set_index("conclusion")
    assert found.loc["makes sub-goals", "holds at"] == 2
    assert found.loc["makes sub-goals", "fails at"] == "λ = 0.5"
    near = ("a larger share of sub-goals near the doorway than a uniform spread (10.0%; the "
            "mean share, untested)")
    assert found.loc[near, "holds at"] == 1
    assert found.loc[near, "fails at"] == "λ = 0.5; λ = 0.7"
    assert found.loc["not significantly slower than flat", "holds at"] == 2
    assert found.loc["not significantly slower than flat", "fails at"] == "λ = 0.5"
    assert found.loc["significantly faster than flat", "holds at"] == 1
    assert found.loc["significantly faster than flat", "holds at, paired"] == 1


def test_holm_over_the_compared_points_and_the_flat_learner_left_out():
    # Welch p 0.001, 0.8, 0.0004 on three points: Holm gives 0.002, 0.8, 0.0012; a fourth point
    # that is the flat learner itself is not compared and changes nothing
    t = table()
    t = pd.concat([t, t.iloc[[1]].assign(name="flat", p=float("nan"), p_paired=float("nan"),
                                         identical=True)], ignore_index=True)
    got = sensitivity.adjusted(t)
    assert got.p_holm.tolist()[:3] == pytest.approx([0.002, 0.8, 0.0012])
    assert got.p_paired_holm.tolist()[:3] == pytest.approx([0.004, 0.7, 0.003])
    assert got.p_holm.iloc[3] == 1.0
    assert sensitivity.speed(t) == {"compared": 3, "slower": {"Welch": 1, "paired": 1},
                                    "faster": {"Welch": 1, "paired": 1}}
    # at four compared points with p just under 0.05 each, Holm keeps none of them
    close = table().assign(p=[0.03, 0.04, 0.045], p_paired=[0.03, 0.04, 0.045],
                           diff=[1.0, 1.0, 1.0])
    assert sensitivity.speed(close)["slower"] == {"Welch": 0, "paired": 0}


def test_the_running_averages_ceiling_is_never_passed():
    # rho after n consecutive peaks: 1 + lam + ... + lam^(n-1), below 1/(1 - lam)
    for lam in (0.5, 0.7, 0.9):
        rho = 0.0
        for _ in range(500):
            rho = lam * rho + 1
            assert rho < sensitivity.ceiling(lam) or abs(rho - sensitivity.ceiling(lam)) < 1e-9
    assert sensitivity.ceiling(0.5) == 2.0


def test_the_uniform_share_is_the_free_discs_area_over_the_free_fields():
    from hrl.envs.two_room import TwoRoomConfig
    open_field = TwoRoomConfig(obstacles=())
    share = ch4.uniform_share(open_field, (50.0, 25.0), 10.0, step=0.05)
    assert abs(share - 3.141592653589793 * 100 / (105 * 50)) < 2e-4
    walled = ch4.uniform_share(TwoRoomConfig(), (50.0, 25.0), 10.0, step=0.05)
    assert walled < share   # the obstacles take part of the disc and of the field


def test_cost_sums_the_experiments_and_their_wall_time():
    assert sensitivity.cost(table()) == {"points": 3, "experiments": 30, "core_hours": 0.04}


def test_heatmaps_draw_one_map_per_panel_and_measure():
    t = pd.concat([table().assign(**{"discovery.theta_rho": r, "discovery.theta_zeta": z})
                   for r in (1.0, 2.0) for z in (2.0, 4.0)])
    fig = sensitivity.heatmaps(t, "discovery.lam", "discovery.theta_rho",
                               "discovery.theta_zeta", {"steps": "steps", "near": "near"})
    maps = [ax for ax in fig.axes if ax.images]
    assert len(maps) == 4   # 2 measures x 2 values of the panel parameter
    assert [ax.get_title() for ax in maps[:2]] == [r"$\theta_\zeta$ = 2", r"$\theta_\zeta$ = 4"]
    assert maps[0].images[0].get_array().shape == (3, 2)   # lam x theta_rho


def test_every_swept_parameter_has_a_typeset_axis_label():
    from matplotlib import mathtext
    parser = mathtext.MathTextParser("path")
    assert set(sensitivity.AXES) == set(sensitivity.SYMBOLS)
    for key, text in sensitivity.AXES.items():
        assert "_" not in text.replace(r"_\rho", "").replace(r"_\zeta", "").replace(
            r"_\mathrm", ""), key          # no raw subscript outside the maths
        parser.parse(text)                 # matplotlib can typeset it
