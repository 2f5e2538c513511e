"""Chapter 2's humanoid flat learner: its numbers, its cost and the shortest way through the field.

Fig. 2.7's numbers for the text (:func:`humanoid_summary`), how far the gait carries the robot
against the field's ways (:func:`gait_reach`, from :func:`field_shortest_way`) and what each
humanoid experiment cost (:func:`field_cost_values`, :func:`field_cost_table`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from hrl.analysis import thesis
from hrl.analysis.common import cumulative, cut_share, window_mean
from hrl.analysis.learners import per_learner_table, per_learner_values
from hrl.analysis.tables import sig, whole


def real_time_factor(runs: pd.DataFrame) -> float:
    """Simulated seconds per wall-clock second over all of an experiment's runs."""
    return float(runs.sim_seconds.sum() / runs.seconds.sum())


def crosses(a: np.ndarray, b: np.ndarray, boxes) -> bool:
    """Whether the segment a→b passes through the inside of any box (x0, x1, y0, y1).

    Liang–Barsky clipping against each open box: running along an edge or touching a corner
    does not count.
    """
    d = b - a
    for x0, x1, y0, y1 in boxes:
        lo, hi = 0.0, 1.0
        for p, q in ((-d[0], a[0] - x0), (d[0], x1 - a[0]), (-d[1], a[1] - y0), (d[1], y1 - a[1])):
            if p == 0:
                if q <= 0:  # parallel to this side and not strictly inside its slab
                    break
            elif p < 0:
                lo = max(lo, q / p)
            else:
                hi = min(hi, q / p)
        else:
            if lo < hi - 1e-9:
                return True
    return False


def field_shortest_way(field, start=None) -> float:
    """The shortest way (m) of a point from ``start`` (x, y) to the goal area, round the obstacles.

    A taut string bends only at the obstacles' free corners (not those against the outer
    walls), so the way is the shortest path over the start and those corners (each leg clear
    of the obstacles), then straight towards the goal corner as far as the goal circle. The
    robot's width is left out, so a real walk is longer. ``start`` is the start area's centre
    by default.
    """
    if start is None:
        x0, x1, y0, y1 = field.start_area
        start = ((x0 + x1) / 2, (y0 + y1) / 2)
    goal, radius = np.asarray(field.corner_f2, dtype=float), field.goal_radius
    boxes = field.obstacles
    nodes = [np.asarray(start, dtype=float)] + [  # corners against the outer walls are shut
        np.array([x, y]) for x0, x1, y0, y1 in boxes for x in (x0, x1) for y in (y0, y1)
        if 0 < x < field.size and 0 < y < field.size]

    def to_goal(p):
        d = float(np.linalg.norm(p - goal))
        if d <= radius:
            return 0.0
        edge = goal + radius * (p - goal) / d
        return np.inf if crosses(p, edge, boxes) else d - radius

    # Dijkstra over the few nodes
    best, left = [0.0] + [np.inf] * (len(nodes) - 1), set(range(len(nodes)))
    while left:
        i = min(left, key=best.__getitem__)
        left.remove(i)
        for j in left:
            if not crosses(nodes[i], nodes[j], boxes):
                best[j] = min(best[j], best[i] + float(np.linalg.norm(nodes[j] - nodes[i])))
    return min(b + to_goal(p) for b, p in zip(best, nodes, strict=True))


def field_start_ways(field, step: float = 0.05) -> np.ndarray:
    """:func:`field_shortest_way` from each point of a grid of ``step`` m over the start area."""
    x0, x1, y0, y1 = field.start_area
    xs = np.linspace(x0, x1, max(2, round((x1 - x0) / step) + 1))
    ys = np.linspace(y0, y1, max(2, round((y1 - y0) / step) + 1))
    return np.array([field_shortest_way(field, (x, y)) for x in xs for y in ys])


def option_distance(options: pd.DataFrame) -> float:
    """How far one primitive option moves the robot (m), over the options that did not fall.

    The mean over the four gaits of each gait's mean distance along its direction.

    ``options``: one row per option, with columns ``gait``, ``along`` and ``fell``.
    """
    kept = options[~options.fell.astype(bool)]
    return float(kept.groupby("gait").along.mean().mean())


def humanoid_summary(runs: pd.DataFrame) -> dict:
    """The humanoid flat learner's numbers for chapter 2's text (Fig. 2.7).

    Mean simulated seconds of runs 0–9 and 90–99 and their ratio; the % of those runs cut; the
    mean options of runs 90–99; the fastest run that reached the goal (its seconds and
    options); and the mean cumulative simulated hours of an experiment.
    """
    early = window_mean(runs, 0, 10, "sim_seconds")
    late = window_mean(runs, 90, None, "sim_seconds")
    reached = runs[runs.reached_goal.astype(bool)]
    best = reached.loc[reached.sim_seconds.idxmin()]
    return {"early": early, "late": late, "ratio": early / late,
            "cut_early": cut_share(runs, 0, 10), "cut_late": cut_share(runs, 90),
            "options_late": window_mean(runs, 90), "best_seconds": float(best.sim_seconds),
            "best_options": int(best.steps),
            "hours": float(cumulative(runs).sim_seconds.mean() / 3600)}


def gait_reach(field, open_ground: pd.DataFrame, best_options: int) -> dict:
    """How far the gait carries the robot against the field's ways (chapter 2's text).

    ``open_ground``: the task's gait on open ground, one row per option (``gait``, ``along``,
    ``fell``). Returns the shortest way from the start to the goal (m), one option's distance
    (:func:`option_distance`), the options that way takes at the thesis's 0.5 m and at ours and
    their ratio, the shortest way from any start and the options it takes at the fastest gait's
    mean step, that gait and its mean step, the longest single option, and the % of starts
    from which ``best_options`` options of that longest length could reach the goal.
    """
    path = field_shortest_way(field)
    step = option_distance(open_ground)
    walked = open_ground[~open_ground.fell.astype(bool)]
    gait_steps = walked.groupby("gait").along.mean()
    ways = field_start_ways(field)
    top = float(walked.along.max())
    return {"path": path, "step": step, "options_thesis": path / thesis.OPTION_DISTANCE_ABOUT,
            "options_ours": path / step, "ratio": thesis.OPTION_DISTANCE_ABOUT / step,
            "way_min": float(ways.min()),
            "way_min_options": float(np.ceil(ways.min() / gait_steps.max())),
            "step_max": float(gait_steps.max()), "step_max_gait": str(gait_steps.idxmax()),
            "step_top": top, "reach_share": float(100 * (ways <= best_options * top).mean())}


def field_cost_values(runs: dict) -> pd.DataFrame:
    """What each humanoid experiment cost, and how often the robot fell.

    Experiments, simulated and wall-clock hours and their ratio, falls per 100 options and the
    share of falls that needed an assisted stand-up.

    ``runs``: key → runs table of a 3D experiment.
    """
    def row(_key, r):
        falls = r.falls.sum()
        return (r.seed.nunique(), r.sim_seconds.sum() / 3600, r.seconds.sum() / 3600,
                real_time_factor(r), 100 * falls / r.steps.sum(),
                100 * r.assisted_standups.sum() / falls if falls else float("nan"))

    return per_learner_values(runs, row, [
        "n", "sim_hours", "wall_hours", "ratio", "falls_per_100", "assisted_share"])


def field_cost_table(values: pd.DataFrame, labels: dict) -> pd.DataFrame:
    """The humanoid experiments' cost for reading: one row per learner, one column per measure."""
    return per_learner_table(values, labels, {
        "n": ("n", whole),
        "Simulated hours": ("sim_hours", whole),
        "Computing hours": ("wall_hours", sig),
        "Simulated per computing hour": ("ratio", whole),
        "Falls per 100 options": ("falls_per_100", sig),
        "Falls needing an assisted stand-up": ("assisted_share", lambda v: f"{sig(v)}%"),
    })
