"""The sensitivity chapter's summaries, on hand-made sweeps."""

import matplotlib
import pandas as pd

from hrl.analysis import sensitivity

matplotlib.use("Agg")


def table():
    # three points of a discovery sweep over lam: slower, no difference, faster than flat
    return pd.DataFrame({
        "discovery.lam": [0.5, 0.7, 0.9], "name": ["a", "b", "c"], "n": [10, 10, 10],
        "steps": [5000.0, 4000.0, 3000.0], "steps_se": [100.0] * 3,
        "diff": [900.0, -50.0, -1100.0], "low": [400.0, -600.0, -1500.0],
        "high": [1400.0, 500.0, -700.0], "p": [0.001, 0.8, 0.0004],
        "p_paired": [0.002, 0.7, 0.001], "subgoals": [1.0, 2.0, 3.0],
        "near": [0.2, 0.9, 1.0], "core_seconds": [36.0, 36.0, 72.0]})


def test_conclusions_count_the_points_where_each_holds_and_name_the_others():
    found = sensitivity.conclusions(table()).set_index("conclusion")
    assert found.loc["most sub-goals lie near the doorway", "holds at"] == 2
    assert found.loc["most sub-goals lie near the doorway", "fails at"] == "λ = 0.5"
    assert found.loc["not significantly slower than flat", "holds at"] == 2
    assert found.loc["not significantly slower than flat", "fails at"] == "λ = 0.5"
    assert found.loc["significantly faster than flat", "holds at"] == 1


def test_cost_sums_the_experiments_and_their_wall_time():
    assert sensitivity.cost(table()) == {"points": 3, "experiments": 30, "core_hours": 0.04}


def test_heatmaps_draw_one_map_per_panel_and_measure():
    t = pd.concat([table().assign(**{"discovery.theta_rho": r, "discovery.theta_zeta": z})
                   for r in (1.0, 2.0) for z in (2.0, 4.0)])
    fig = sensitivity.heatmaps(t, "discovery.lam", "discovery.theta_rho",
                               "discovery.theta_zeta", {"steps": "steps", "near": "near"})
    maps = [ax for ax in fig.axes if ax.images]
    assert len(maps) == 4   # 2 measures x 2 values of the panel parameter
    assert [ax.get_title() for ax in maps[:2]] == ["θ_ζ = 2", "θ_ζ = 4"]
    assert maps[0].images[0].get_array().shape == (3, 2)   # lam x theta_rho
