"""The figures read at the book's column width: no text below 9 pt once shown, marks apart.

Each drawing function of hrl.analysis.figures is drawn on small made-up data with the book's
style (figures.STYLE, as the chapters set it) and must fit the content column at its natural
size (so that the browser does not scale it down) with no text smaller than SMALLEST_PT.
"""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from hrl.analysis import appendix_figures, ch4, figures  # noqa: E402
from hrl.envs.field3d.geometry import FieldConfig  # noqa: E402
from hrl.envs.two_room import ACTION_NAMES, TwoRoomConfig  # noqa: E402


@pytest.fixture(autouse=True)
def book_style():
    with plt.rc_context(figures.STYLE):
        yield
    plt.close("all")


def _curve(n=100, level=500.0, seed=0):
    rng = np.random.default_rng(seed)
    mean = level * np.exp(-np.arange(n) / 20) + 50 + rng.normal(0, 5, n)
    return pd.DataFrame({"mean": mean, "lo": mean - 30, "hi": mean + 30}, index=np.arange(n))


def _subgoals(rows):
    return pd.DataFrame(rows, columns=["seed", "run", "x", "y"])


def _runs(n=100):
    run = np.arange(n)
    return pd.DataFrame({"run": run, "log_dd_max": np.log1p(run) * 3, "log_dd_min": -run * 0.5,
                         "zeta": 2 + np.log1p(run)})


def _drawings():
    world = TwoRoomConfig()
    field = FieldConfig()
    xs, ys = np.arange(0.5, 105, 1.0), np.arange(0.5, 50, 1.0)
    policy = (np.arange(xs.size * ys.size).reshape(ys.size, xs.size) % 5) - 1
    goals = _subgoals([(0, 5, 45, 25), (0, 12, 63, 21), (0, 30, 50, 24)])
    pose = np.column_stack([np.linspace(1, 4, 20), np.linspace(1, 4, 20), np.zeros(20)])
    field_goals = pd.DataFrame({"x": [2.4, 2.6], "y": [2.5, 2.4], "heading_deg": [0.0, 30.0]})
    t = np.linspace(0, 9, 200)
    ring = np.column_stack([np.cos(np.linspace(0, 2 * np.pi, 50)),
                            np.sin(np.linspace(0, 2 * np.pi, 50))])
    d = np.linspace(0, 30, 100)
    return {
        "world": lambda: figures.world_figure(world),
        "learning curves with marks": lambda: figures.learning_curves(
            {"WA": _curve(), "LWR": _curve(seed=1)}, "mean steps to goal", floor=25.0,
            floor_label="best ε-greedy policy (25.2 steps)",
            refs={"thesis WA after 100 runs: 4160": (99, 4160.0),
                  "thesis LWR after 100 runs: 4340": (99, 4340.0)}),
        "policy map": lambda: figures.policy_map(policy, xs, ys, world,
                                                 title="Greedy action after 100 runs"),
        "policy map with options": lambda: figures.policy_map(
            np.clip(policy, -2, 4), xs, ys, world, names=(*ACTION_NAMES, "to-door"),
            title="Top-level policy"),
        "log DD′": lambda: figures.dd_history(_runs(), goals),
        "ζ": lambda: figures.zeta_history({"experiment 0 (filter)": (_runs(), goals),
                                           "experiment 3 (filter)": (_runs(), goals)}, 2.0),
        "sub-goal map": lambda: figures.subgoal_map(world, {"Filter: 3 sub-goals": goals},
                                                    (50, 25), 10),
        "field paths": lambda: figures.field_paths(field, {"run 0: 19 options": pose}),
        "field sub-goals": lambda: figures.field_subgoal_map(
            field, {"Discovery, filter (3D):\n2 sub-goals": field_goals,
                    "Discovery, filter, concepts in field pose (3D):\n2 sub-goals": field_goals}),
        "sine": lambda: appendix_figures.sine_figure(
            t, 2 * np.sin(2 * np.pi * t / 3 + np.pi / 4) + 1, 2.0, 3.0, np.pi / 4, 1.0),
        "sine sum": lambda: appendix_figures.sine_sum_figure(
            t, {"y₁(t)": np.sin(t), "y₂(t)": np.cos(t)}, np.sin(t) + np.cos(t),
            printed=np.zeros_like(t)),
        "metrics": lambda: appendix_figures.metrics_figure(
            (1, 1), (6, 4), {"Manhattan": 8.0, "Euclidean": 5.83, "Chebyshev": 5.0},
            {"Manhattan (p = 1)": ring, "Euclidean (p = 2)": ring, "Chebyshev (p = ∞)": ring}),
        "kernels": lambda: appendix_figures.kernels_figure(
            d, {"Triangular (eq. A.11)": {h: np.clip(1 - d / h, 0, 1) for h in (2.5, 10)},
                "Gaussian (eq. A.12)": {h: np.exp(-(d / h) ** 2) for h in (2.5, 10)}}),
    }


@pytest.mark.parametrize("name", sorted(_drawings()))
def test_figure_fits_the_column_with_legible_text(name):
    fig = _drawings()[name]()
    seen = figures.legibility(fig)
    assert seen["natural_px"] <= figures.COLUMN_PX, seen
    assert seen["shown_pt"] >= figures.SMALLEST_PT, seen


def test_legibility_sees_a_wide_figure_scaled_down():
    fig, ax = plt.subplots(figsize=(12, 3))
    ax.set_title("a title", fontsize=10)
    seen = figures.legibility(fig)
    assert seen["scale"] < 0.7
    assert seen["shown_pt"] < figures.SMALLEST_PT


def test_marks_at_the_same_run_stand_apart():
    fig = figures.learning_curves(
        {"WA": _curve()}, "cumulative steps",
        refs={"a": (99, 4160.0), "b": (99, 4340.0), "c": (50, 4000.0)})
    ax = fig.axes[0]
    fig.canvas.draw()
    marks = [line for line in ax.get_lines() if line.get_label() in ("a", "b", "c")]
    at = {line.get_label(): line.get_transform().transform(line.get_xydata())[0]
          for line in marks}
    # the two marks at run 99 are a few points apart sideways; the lone one is where it is
    points = fig.dpi / 72
    assert abs(at["a"][0] - at["b"][0]) == pytest.approx(9 * points, rel=0.01)
    lone = ax.transData.transform((50, 4000.0))
    assert at["c"] == pytest.approx(lone)


def test_the_humanoid_goal_circle_is_clipped_to_the_field():
    fig, ax = plt.subplots()
    figures.draw_field(ax, FieldConfig())
    ring = next(p for p in ax.patches if type(p).__name__ == "Circle")
    fig.canvas.draw()
    box = ring.get_clip_box()
    assert box is not None
    corners = ax.transData.transform([(0, 0), (5, 5)])
    assert box.extents == pytest.approx(corners.ravel())


def test_zeta_history_labels_the_first_sub_goals_with_their_coordinates():
    fig = figures.zeta_history({"e0": (_runs(), _subgoals([(0, 5, 45, 25), (0, 12, 63, 21),
                                                           (0, 30, 50, 24)]))}, 2.0)
    texts = {t.get_text() for t in fig.axes[0].texts}
    assert {"(45, 25)", "(63, 21)"} <= texts
    assert "(50, 24)" not in texts


def test_first_usable_experiment():
    goals = _subgoals([(0, 3, 20, 40), (0, 9, 50, 25), (1, 2, 80, 10), (2, 4, 52, 27),
                       (3, 1, 49, 24)])
    # seed 0's first is far from the doorway; seeds 2's and 3's first are near it
    assert ch4.first_usable_experiment(goals, (50, 25), 10) == 2
    assert ch4.first_usable_experiment(goals, (50, 25), 10, exclude=(2,)) == 3
    assert ch4.first_usable_experiment(goals, (50, 25), 10, exclude=(2, 3)) is None
    assert ch4.first_usable_experiment(goals, (0, 0), 1) is None


def test_the_legend_of_learning_curves_covers_no_data():
    fig = figures.learning_curves({"WA": _curve(), "LWR": _curve(seed=1)}, "steps",
                                  refs={"thesis": (99, 4160.0)})
    fig.canvas.draw()
    ax = fig.axes[0]
    legend = ax.get_legend().get_window_extent()
    axes = ax.get_window_extent()
    assert legend.y1 <= axes.y0  # wholly below the axes, where no curve is drawn


def test_beyond_two_curves_the_bands_are_drawn_as_edges():
    two = figures.learning_curves({"a": _curve(), "b": _curve(seed=1)}, "steps")
    four = figures.learning_curves({k: _curve(seed=i) for i, k in enumerate("abcd")}, "steps")
    assert len(two.axes[0].collections) == 2           # two filled bands
    assert len(four.axes[0].collections) == 0          # no fill hides another
    assert len(four.axes[0].get_lines()) == 4 * 3      # each curve with its two band edges


def test_the_field_sub_goal_panels_stand_one_above_the_other():
    field = FieldConfig()
    goals = pd.DataFrame({"x": [2.4], "y": [2.5], "heading_deg": [0.0]})
    fig = figures.field_subgoal_map(field, {"a": goals, "b": goals})
    top, bottom = (ax.get_position() for ax in fig.axes)
    assert top.y0 > bottom.y1 and top.width == pytest.approx(bottom.width)


def test_a_figure_that_names_code_is_refused_and_one_in_words_glued(monkeypatch):
    import myst_nb

    glued = []
    monkeypatch.setattr(myst_nb, "glue", lambda name, fig, display: glued.append(name))
    fig, ax = plt.subplots()
    ax.plot([0, 1], label="2d-flat-wa")
    ax.legend()
    ax.set_xlabel("run")
    assert figures.code_names(fig) == ["2d-flat-wa"]
    with pytest.raises(ValueError, match=r"figure fig-x names code in its text: \['2d-flat-wa'\]"):
        figures.show("fig-x", fig)
    assert not plt.fignum_exists(fig.number) and glued == []
    fig, ax = plt.subplots()
    ax.plot([0, 1], label="flat WA")
    ax.legend()
    ax.set_title("data in words: hrl's learner (k_max = 10)")
    figures.show("fig-y", fig)
    assert glued == ["fig-y"] and not plt.fignum_exists(fig.number)
