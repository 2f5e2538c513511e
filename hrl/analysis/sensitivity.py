"""What the sensitivity chapter computes from the cached sweeps (``sweeps.SWEEPS``).

Per point of a sweep: the experiments' cumulative steps after 100 runs, against the flat learner
on the seeds both have (Welch's interval and, the two starting every run k of seed s from the
same position, the paired test), and for discovery the sub-goals per experiment and their share
near the doorway; the sweep's cost; and which of chapter 4's conclusions hold at which points.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from hrl.analysis import ch4, common, stats
from hrl.engine import store
from hrl.registry import get, sweeps

#: The flat learner every point is compared with, on the seeds both have.
FLAT = "2d-flat-wa"
#: Within this many metres of the doorway's centre a sub-goal is "near the doorway" (chapter 4).
NEAR = 10.0
#: The significance level of the verdicts.
ALPHA = 0.05
#: What the parameters are called on the page.
SYMBOLS = {"discovery.lam": "λ", "discovery.theta_rho": "θ_ρ", "discovery.theta_zeta": "θ_ζ",
           "hedger.k_max": "k_max", "hedger.d_max": "d_max (m)", "hedger.h": "h (m)",
           "discovery.h": "kernel h (m)"}


def _first(frame: pd.DataFrame, seeds: int) -> pd.DataFrame:
    """The rows of seeds 0..seeds-1 (a sweep's base, with more cached seeds, gives its first)."""
    return frame[frame.seed < seeds]


def per_point(sweep: sweeps.Sweep) -> pd.DataFrame:
    """One row per point of ``sweep``: its parameters and what its experiments did.

    Columns: each swept parameter; ``name``; ``n`` (experiments); ``steps`` and ``steps_se``
    (mean cumulative steps after all runs and its standard error); against the flat learner on
    the common seeds, ``diff``, ``low``, ``high``, ``p`` (Welch's) and ``p_paired``; for
    discovery ``subgoals`` (per experiment) and ``near`` (their share within :data:`NEAR` m of
    the doorway); ``core_seconds`` (the experiments' summed wall time, as the manifest records).
    """
    flat = common.cumulative(_first(store.load_runs(FLAT), sweep.seeds)).steps
    rows = []
    for point in sweep.points(get):
        runs = _first(store.load_runs(point), sweep.seeds)
        steps = common.cumulative(runs).steps
        row = {key: _value(point, key) for key, _ in sweep.grid}
        row.update(name=point.name, n=len(steps), steps=float(steps.mean()),
                   steps_se=common.standard_error(steps))
        welch = stats.unpaired_on_common(steps, flat)
        row.update(diff=welch.diff, low=welch.low, high=welch.high, p=welch.p)
        try:
            row["p_paired"] = stats.paired(steps, flat).p
        except ValueError:  # identical to flat on every seed: no paired test
            row["p_paired"] = float("nan")
        if point.discovery is not None:
            found = common.load_subgoals(point)
            found = _first(found, sweep.seeds)
            row["subgoals"] = float(ch4.subgoal_counts(found, steps.index).mean())
            row["near"] = ch4.near_share(found, point.env.doorway, NEAR)
        manifest = store.load_manifest(point.name)
        row["core_seconds"] = sum(r["wall_seconds"] for s, r in manifest["seeds"].items()
                                  if int(s) < sweep.seeds)
        rows.append(row)
    return pd.DataFrame(rows)


def _value(point, key: str):
    part, _, field = key.rpartition(".")
    return getattr(getattr(point, part), field) if part else getattr(point, field)


def conclusions(table: pd.DataFrame) -> pd.DataFrame:
    """At how many points each of chapter 4's conclusions holds, and where it does not.

    Conclusions: discovery with the filter finds the doorway (most sub-goals near it); it is
    not significantly slower than the flat learner (Welch, two-sided, :data:`ALPHA`); it is
    significantly faster. Counted over the points of the sweep.
    """
    keys = [c for c in table.columns if c in SYMBOLS]
    found = table.near >= 0.5
    slower = (table.p < ALPHA) & (table["diff"] > 0)
    faster = (table.p < ALPHA) & (table["diff"] < 0)

    def where(mask):
        if not mask.any():
            return "none"
        return "; ".join(", ".join(f"{SYMBOLS[k]} = {row[k]:g}" for k in keys)
                         for _, row in table[mask].iterrows())

    return pd.DataFrame([
        {"conclusion": "most sub-goals lie near the doorway", "holds at": int(found.sum()),
         "fails at": where(~found)},
        {"conclusion": "not significantly slower than flat", "holds at": int((~slower).sum()),
         "fails at": where(slower)},
        {"conclusion": "significantly faster than flat", "holds at": int(faster.sum()),
         "fails at": "the other points"},
    ])


def heatmaps(table: pd.DataFrame, row: str, col: str, panel: str, values: dict,
             width: float = 6.8):
    """A grid of heat maps, each cell written with its number.

    One row of maps per measure in ``values`` (column → label), one column per value of
    ``panel``; each map over ``row`` × ``col``.
    """
    panels = sorted(table[panel].unique())
    fig, axes = plt.subplots(len(values), len(panels), squeeze=False, constrained_layout=True,
                             figsize=(width, 2.1 * len(values) + 0.4))
    for i, (measure, label) in enumerate(values.items()):
        lo, hi = np.nanmin(table[measure]), np.nanmax(table[measure])
        for j, p in enumerate(panels):
            ax = axes[i][j]
            sub = table[table[panel] == p].pivot(index=row, columns=col, values=measure)
            image = ax.imshow(sub.to_numpy(), origin="lower", cmap="viridis", vmin=lo, vmax=hi,
                              aspect="auto")
            for (r, c), v in np.ndenumerate(sub.to_numpy()):
                ax.text(c, r, f"{v:.2f}" if hi <= 1 else f"{v:,.0f}", ha="center",
                        va="center", fontsize=9,
                        color="white" if v < (lo + hi) / 2 else "black")
            ax.set_xticks(range(len(sub.columns)), [f"{v:g}" for v in sub.columns])
            ax.set_yticks(range(len(sub.index)), [f"{v:g}" for v in sub.index])
            ax.set_xlabel(SYMBOLS[col])
            if j == 0:
                ax.set_ylabel(f"{SYMBOLS[row]}")
            ax.set_title(f"{SYMBOLS[panel]} = {p:g}", fontsize=10)
        fig.colorbar(image, ax=axes[i], label=label, shrink=0.9)
    return fig


def cost(table: pd.DataFrame) -> dict:
    """A sweep's size and cost: points, experiments, core-hours (summed wall time of its seeds)."""
    return {"points": len(table), "experiments": int(table.n.sum()),
            "core_hours": float(table.core_seconds.sum() / 3600)}
