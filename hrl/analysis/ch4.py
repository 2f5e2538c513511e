"""What chapter 4 computes from the cached sub-goals.

Where, when, and at what cost, and what its tests of the humanoid's conditions say.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from hrl.analysis.learners import option_use
from hrl.analysis.tables import MISSING, p_value, sig, whole

#: Chapter 4's learners, in the order of Table 4.2, then McGovern's method (ours).
LEARNERS_4 = {"flat": "2d-flat-wa", "filter": "2d-discovery-filter",
              "nofilter": "2d-discovery-nofilter", "mcgovern": "2d-discovery-mcgovern"}

#: How near the doorway's centre a 2D sub-goal counts as at the doorway (m).
NEAR_DOORWAY = 10.0


def near_share(subgoals: pd.DataFrame, centre, radius: float) -> float:
    """The share of sub-goals within ``radius`` of ``centre`` (NaN if there are none)."""
    if subgoals.empty:
        return float("nan")
    d = np.hypot(subgoals.x - centre[0], subgoals.y - centre[1])
    return float((d <= radius).mean())


def subgoal_counts(subgoals: pd.DataFrame, seeds) -> pd.Series:
    """How many sub-goals each experiment made (0 for those that made none)."""
    return subgoals.groupby("seed").size().reindex(sorted(seeds), fill_value=0)


def first_subgoal_runs(subgoals: pd.DataFrame) -> pd.Series:
    """The run at which each experiment made its first sub-goal."""
    return subgoals.groupby("seed").run.min()


def discovery_cost(runs: pd.DataFrame, from_run: int = 90) -> tuple[float, float]:
    """Discovery's CPU milliseconds after a run, as medians.

    Over the runs from ``from_run`` on that made no sub-goal, and over all runs that made one
    (and taught its option).
    """
    runs = runs.sort_values(["seed", "run"])
    made = runs.groupby("seed").subgoals.diff().fillna(runs.subgoals) > 0
    ms = 1e3 * runs.discovery_cpu_seconds
    return float(ms[~made & (runs.run >= from_run)].median()), float(ms[made].median())


def headings_spread(subgoals: pd.DataFrame) -> float:
    """The circular standard deviation of the sub-goals' headings (degrees).

    sqrt(−2 ln R̄) for the mean resultant length R̄ of the unit heading vectors: 0 when every
    sub-goal faces one way, large when they face every way.
    """
    theta = np.radians(subgoals.heading_deg.to_numpy(float))
    r = float(np.hypot(np.cos(theta).mean(), np.sin(theta).mean()))
    return float(np.degrees(np.sqrt(-2.0 * np.log(r)))) if r > 1e-12 else float("inf")


def first_usable_experiment(subgoals: pd.DataFrame, centre, radius: float,
                            exclude=()) -> int | None:
    """The first experiment (by seed) whose first sub-goal lies within ``radius`` of ``centre``.

    The thesis's Fig. 4.2 pairs the experiment of its Fig. 4.1 with "another experiment in which
    the first selected sub-goal is usable"; a usable sub-goal is one near the doorway. Seeds in
    ``exclude`` are passed over; None if no experiment qualifies.
    """
    firsts = subgoals.sort_values(["seed", "run"]).groupby("seed").first()
    near = np.hypot(firsts.x - centre[0], firsts.y - centre[1]) <= radius
    seeds = [int(s) for s in firsts.index[near] if int(s) not in set(exclude)]
    return min(seeds) if seeds else None


def uniform_share(config, centre, radius: float, step: float = 0.1) -> float:
    """The share of the free field (outside the obstacles) within ``radius`` of ``centre``.

    What a sub-goal placed uniformly at random in the reachable field would give as its share
    near the doorway: counted on a grid of ``step``-metre cells, by their centres.
    """
    xs = np.arange(step / 2, config.width, step)
    ys = np.arange(step / 2, config.height, step)
    x, y = np.meshgrid(xs, ys)
    free = np.ones_like(x, dtype=bool)
    for x0, x1, y0, y1 in config.obstacles:
        free &= ~((x >= x0) & (x <= x1) & (y >= y0) & (y <= y1))
    near = np.hypot(x - centre[0], y - centre[1]) <= radius
    return float((near & free).sum() / free.sum())


def pose_sweep(points: dict, flat: pd.DataFrame, door, radius: float) -> pd.DataFrame:
    """What discovery in field position and heading did at each kernel width, against flat.

    ``points``: kernel h (m) → (runs, sub-goals) of that condition; ``flat``: the flat learner's
    runs. One row per h, compared with the flat learner on the experiments both have (the
    same starts, so paired): ``n``, ``subgoals`` per experiment, ``near`` (% of them within
    ``radius`` of ``door``), ``calls``
    (option calls per run), ``hours`` and ``flat_hours`` (mean cumulative simulated hours after
    all runs), the paired difference ``diff`` = hours − flat_hours with its 95% interval
    ``low``/``high`` and two-sided ``p_paired``, Welch's two-sided ``p_welch`` on the same
    experiments, and ``identical``: how many of them repeat the flat learner's runs exactly.
    """
    from hrl.analysis import common, stats

    flat_per = common.cumulative(flat)
    rows = []
    for h, (runs, subgoals) in sorted(points.items()):
        per = common.cumulative(runs)
        seeds = stats.common_seeds(per.sim_seconds, flat_per.sim_seconds)
        a, b = per.loc[seeds].sim_seconds / 3600.0, flat_per.loc[seeds].sim_seconds / 3600.0
        subgoals = subgoals[subgoals.seed.isin(seeds)]
        made = len(subgoals) > 0
        on = runs[runs.seed.isin(seeds)]
        if len(seeds) < 2:
            raise ValueError(f"the kernel h = {h:g} m has {len(seeds)} experiment(s) in common "
                             "with the flat learner; a comparison needs at least 2")
        identical = common.identical_experiments(on, flat[flat.seed.isin(seeds)])
        if identical == len(seeds):  # the flat learner's runs: a difference of 0, no test
            diff, low, high, p_paired = 0.0, np.nan, np.nan, np.nan
        else:
            pair = stats.paired(a, b)
            diff, low, high, p_paired = pair.diff, pair.low, pair.high, pair.p
        rows.append({
            "h": h, "n": len(seeds),
            "subgoals": float(subgoal_counts(subgoals, seeds).mean()),
            "near": 100 * near_share(subgoals, door, radius) if made else np.nan,
            "calls": float(on.option_calls.sum() / len(on)),
            "hours": float(a.mean()), "flat_hours": float(b.mean()), "diff": diff, "low": low,
            "high": high, "p_paired": p_paired,
            "p_welch": stats.welch(a, b) if p_paired == p_paired else np.nan,
            "identical": identical})
    return pd.DataFrame(rows)


def pose_sweep_table(values: pd.DataFrame, radius: float) -> pd.DataFrame:
    """:func:`pose_sweep` for reading (``radius``: its ``near``'s, in m)."""
    from hrl.analysis.tables import MISSING, p_value, sig, whole

    def maybe(v, show):
        return MISSING if v != v else show(v)

    return pd.DataFrame({
        "Kernel h (m)": [f"{h:g}" for h in values.h],
        "n": [whole(n) for n in values.n],
        "Sub-goals per experiment": [sig(v) for v in values.subgoals],
        f"Within {radius:g} m of the doorway": [maybe(v, lambda x: f"{whole(x)}%")
                                                for v in values.near],
        "Option calls per run": [sig(v) for v in values.calls],
        "Hours (flat on the same)": [f"{sig(a)} ({sig(b)})"
                                     for a, b in zip(values.hours, values.flat_hours,
                                                     strict=True)],
        "Difference from flat (h), 95%": [
            f"{sig(d)} ({sig(lo)} to {sig(hi)})" if lo == lo else f"{sig(d)} (identical runs)"
            for d, lo, hi in zip(values["diff"], values.low, values.high, strict=True)],
        "p, paired (Welch)": [maybe(p, lambda x, w=w: f"{p_value(x)} ({p_value(w)})")
                              for p, w in zip(values.p_paired, values.p_welch, strict=True)],
    })


def flat_filter_verdict(test, alpha: float = 0.05) -> str:
    """What Table 4.D's tests of the humanoid's flat learner against discovery with the filter say.

    ``test``: its row (``hours`` flat − discovery, ``p_time`` Welch's two-sided p, ``p_paired``
    the paired test's, ``paired_lo``/``paired_hi`` its 95% interval in hours). Welch's test
    decides, as the thesis's; the paired one is said where it alone finds a difference.
    """
    slower = "slower" if test.hours < 0 else "faster"
    if test.p_time < alpha:
        return f"Unlike the thesis, Welch's test finds discovery {slower}."
    if test.p_paired >= alpha:
        return "Neither test finds a difference, as the thesis finds none."
    return ("Welch's test finds no difference, as the thesis finds none; the paired test, which "
            "compares each experiment with the flat one from the same starts, finds discovery "
            f"{slower} (paired 95% interval of flat minus discovery {sig(test.paired_lo)} to "
            f"{sig(test.paired_hi)} h).")


def pose_compared(test, other: str, alpha: float = 0.05) -> str:
    """What Welch's two-sided test of the field-pose condition against ``other`` shows.

    ``test``: Table 4.D's row of ``other`` (a) against the field-pose condition (b), said here as
    pose − other (hours, Welch's and the paired intervals, both p). Welch's test decides, as on
    the scorecard; the paired test stands beside it.
    """
    interval = (f"Welch's 95% interval {sig(-test.hours_hi)} to {sig(-test.hours_lo)} h on "
                f"{test.n} experiments, p = {p_value(test.p_time)}; paired: "
                f"{sig(-test.paired_hi)} to {sig(-test.paired_lo)} h, p = "
                f"{p_value(test.p_paired)}")
    if test.p_time >= alpha:
        return f"no difference from {other} was found ({sig(-test.hours)} h; {interval})"
    word = "less" if test.hours > 0 else "more"
    return f"it needed {sig(abs(test.hours))} h {word} than {other} ({interval})"


def subgoal_table(subgoals: dict, seeds, labels: dict, door, radius: float) -> pd.DataFrame:
    """Table 4.B: each 2D discovery condition's sub-goals, for reading.

    Args:
        subgoals: condition → its sub-goals (``seed``, ``run``, ``x``, ``y``).
        seeds: the experiments every condition ran.
        labels: condition → its label.
        door: the doorway's centre.
        radius: how near it a sub-goal counts as at the doorway (m).
    """
    rows = []
    for k, found in subgoals.items():
        counts = subgoal_counts(found, seeds)
        firsts = first_subgoal_runs(found)
        share = near_share(found, door, radius)
        rows.append((labels[k], whole(len(found)), sig(counts.mean()),
                     f"{whole(counts.min())}–{whole(counts.max())}",
                     whole(firsts.median()) if len(firsts) else MISSING,
                     f"{100 * share:.0f}%" if share == share else MISSING))
    return pd.DataFrame(rows, columns=["Condition", "Sub-goals", "Per experiment, mean",
                                       "Per experiment, range", "First made at run (median)",
                                       f"Within {radius:.0f} m of the doorway"])


def field_discovery_summary(subgoals: pd.DataFrame, per: pd.DataFrame, runs: pd.DataFrame,
                            n_runs: int, door, radius: float) -> dict:
    """Where one humanoid discovery condition's sub-goals lie and what its options did.

    Args:
        subgoals: its sub-goals (``seed``, ``run``, ``x``, ``y``, ``heading_deg``).
        per: its cumulative numbers per experiment (``sim_seconds``, ``option_calls``, ...).
        runs: its runs (for the experiments it has).
        n_runs: runs per experiment.
        door: the doorway's centre.
        radius: how near it a sub-goal counts as at the doorway (m).

    Returns:
        ``count`` (sub-goals per experiment), ``near`` (% within ``radius`` of the doorway),
        ``spread`` (of the headings), ``facing`` (% facing within 45° of the start's heading),
        ``hours`` (mean cumulative simulated hours), ``calls`` and ``length`` (option calls per
        run and their mean length); NaN where it made no sub-goal, 0 calls where none was used.
    """
    made = len(subgoals) > 0
    calls, length = option_use(per, n_runs) if per.option_calls.sum() else (0.0, 0.0)
    nan = float("nan")
    return {"count": subgoal_counts(subgoals, sorted(runs.seed.unique())).mean(),
            "near": 100 * near_share(subgoals, door, radius) if made else nan,
            "spread": headings_spread(subgoals) if made else nan,
            "facing": 100 * (subgoals.heading_deg.abs() <= 45).mean() if made else nan,
            "hours": per.sim_seconds.mean() / 3600, "calls": calls, "length": length}
