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
#: The significance level of the verdicts.
ALPHA = 0.05
#: What the swept parameters are called on the page (by dotted name).
SYMBOLS = {f"{part}.{key}": common.PARAMETERS[key if part != "discovery" or key != "h"
                                              else "discovery.h"]
           for part, key in (("discovery", "lam"), ("discovery", "theta_rho"),
                             ("discovery", "theta_zeta"), ("hedger", "k_max"),
                             ("hedger", "d_max"), ("hedger", "h"), ("discovery", "h"))}


#: The swept parameters as the figures write them (matplotlib's mathtext), by dotted name.
AXES = {"discovery.lam": r"$\lambda$", "discovery.theta_rho": r"$\theta_\rho$",
        "discovery.theta_zeta": r"$\theta_\zeta$", "hedger.k_max": r"$k_\mathrm{max}$",
        "hedger.d_max": r"$d_\mathrm{max}$ (m)", "hedger.h": r"$h$ (m)",
        "discovery.h": r"kernel $h$ (m)"}


def _first(frame: pd.DataFrame, seeds: int) -> pd.DataFrame:
    """The rows of seeds 0..seeds-1 (a sweep's base, with more cached seeds, gives its first)."""
    return frame[frame.seed < seeds]


def per_point(sweep: sweeps.Sweep) -> pd.DataFrame:
    """One row per point of ``sweep``: its parameters and what its experiments did.

    Columns: each swept parameter; ``name``; ``n`` (experiments); ``steps`` and ``steps_se``
    (mean cumulative steps after all runs and its standard error); against the flat learner on
    the common seeds, ``diff``, ``low``, ``high``, ``p`` (Welch's) and ``p_paired``, and
    ``identical`` (every experiment the flat learner's own, run for run; such a point is the
    flat learner, and :func:`adjusted` leaves it out of the comparisons); for
    discovery ``subgoals`` (per experiment) and ``near`` (their share within
    :data:`hrl.analysis.ch4.NEAR_DOORWAY` m of the doorway); ``core_seconds`` (the
    experiments' summed wall time, as the manifest records).
    """
    flat_runs = _first(store.load_runs(FLAT), sweep.seeds)
    flat = common.cumulative(flat_runs).steps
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
        row["identical"] = common.identical_experiments(runs, _first(flat_runs, sweep.seeds)) \
            == len(steps)
        if point.discovery is not None:
            found = common.load_subgoals(point)
            found = _first(found, sweep.seeds)
            row["subgoals"] = float(ch4.subgoal_counts(found, steps.index).mean())
            row["near"] = ch4.near_share(found, point.env.doorway, ch4.NEAR_DOORWAY)
        manifest = store.load_manifest(point.name)
        row["core_seconds"] = sum(r["wall_seconds"] for s, r in manifest["seeds"].items()
                                  if int(s) < sweep.seeds)
        rows.append(row)
    return pd.DataFrame(rows)


def _value(point, key: str):
    part, _, field = key.rpartition(".")
    return getattr(getattr(point, part), field) if part else getattr(point, field)


def said(key: str, value, symbols: dict = SYMBOLS) -> str:
    """A parameter's setting for the page: "λ = 0.7", "d_max = 15 m".

    ``symbols``: how the parameters are written (:data:`AXES` for a figure's mathtext).
    """
    symbol = symbols[key]
    unit = " m" if symbol.endswith(" (m)") else ""
    return f"{symbol.removesuffix(' (m)')} = {value:g}{unit}"


def ceiling(lam: float) -> float:
    """The largest value the running average ρ reaches: a peak every run adds 1, then ρ ← λρ.

    ρ_n = 1 + λ + … + λ^(n−1) < 1/(1 − λ), so θ_ρ ≥ 1/(1 − λ) lets no peak become a sub-goal.
    """
    return 1.0 / (1.0 - lam)


def adjusted(table: pd.DataFrame) -> pd.DataFrame:
    """``table`` with Welch's and the paired p of each point adjusted by Holm over the sweep.

    The family is the points compared with the flat learner: a point whose every experiment is
    the flat learner's own, run for run (``identical``), is that learner, not compared, and
    gets adjusted p-values of 1. A paired test that cannot be run counts as p = 1. Adds
    ``p_holm`` and ``p_paired_holm``.
    """
    out = table.copy()
    compared = ~out.identical.astype(bool)
    for raw, name in (("p", "p_holm"), ("p_paired", "p_paired_holm")):
        out[name] = 1.0
        if compared.any():
            out.loc[compared, name] = stats.holm(out.loc[compared, raw].fillna(1.0).to_numpy())
    return out


def _significant(t: pd.DataFrame, column: str, sign: int) -> pd.Series:
    """Points significantly slower (``sign`` +1) or faster (−1) than flat by ``column``'s p."""
    return (t[column] < ALPHA) & (np.sign(t["diff"]) == sign)


def speed(table: pd.DataFrame) -> dict:
    """How many of a sweep's compared points learn significantly slower or faster than flat.

    By Welch's and by the paired test, each adjusted by Holm over the compared points
    (:func:`adjusted`): ``{"compared": n, "slower": {"Welch": k, "paired": k}, "faster": …}``.
    """
    t = adjusted(table)
    compared = ~t.identical.astype(bool)
    out = {"compared": int(compared.sum())}
    for word, sign in (("slower", 1), ("faster", -1)):
        out[word] = {test: int((_significant(t, column, sign) & compared).sum())
                     for test, column in (("Welch", "p_holm"), ("paired", "p_paired_holm"))}
    return out


def conclusions(table: pd.DataFrame, uniform: float) -> pd.DataFrame:
    """At how many points of a discovery sweep each of chapter 4's conclusions holds.

    Conclusions: discovery with the filter makes sub-goals; more of them lie near the doorway
    than ``uniform`` (the share a uniform spread over the free field would put there,
    :func:`hrl.analysis.ch4.uniform_share`); it is not significantly slower than the flat
    learner; it is significantly faster. The two on speed are judged by Welch's test
    (``holds at``) and by the paired test (``holds at, paired``), two-sided at :data:`ALPHA`,
    each adjusted by Holm over the sweep's compared points (:func:`adjusted`). Where a
    conclusion fails at a few points (by Welch's test), they are named; otherwise counted.
    """
    keys = [c for c in table.columns if c in SYMBOLS]
    t = adjusted(table)
    made = t.subgoals > 0
    gathered = t.near > uniform
    slower, faster = _significant(t, "p_holm", 1), _significant(t, "p_holm", -1)
    slower_paired = _significant(t, "p_paired_holm", 1)
    faster_paired = _significant(t, "p_paired_holm", -1)

    def where(mask):
        if not mask.any():
            return "none"
        if mask.sum() > 6:
            return f"{int(mask.sum())} points (Figure S.A)"
        return "; ".join(", ".join(said(k, row[k]) for k in keys)
                         for _, row in table[mask].iterrows())

    return pd.DataFrame([
        {"conclusion": "makes sub-goals", "holds at": int(made.sum()), "holds at, paired": None,
         "fails at": where(~made)},
        {"conclusion": f"a larger share of sub-goals near the doorway than a uniform spread "
                       f"({uniform:.1%}; the mean share, untested)",
         "holds at": int(gathered.sum()), "holds at, paired": None, "fails at": where(~gathered)},
        {"conclusion": "not significantly slower than flat", "holds at": int((~slower).sum()),
         "holds at, paired": int((~slower_paired).sum()), "fails at": where(slower)},
        {"conclusion": "significantly faster than flat", "holds at": int(faster.sum()),
         "holds at, paired": int(faster_paired.sum()), "fails at": where(~faster)},
    ])


def heatmaps(table: pd.DataFrame, row: str, col: str, panel: str, values: dict,
             width: float = 6.0, same: str | None = None):
    """A grid of heat maps, each cell written with its number.

    One row of maps per measure in ``values`` (column → label), one column per value of
    ``panel``; each map over ``row`` × ``col``. ``width`` (inches) fits the book's column
    (hrl.analysis.figures.COLUMN_INCHES), so that the cells' numbers are shown at 9 pt.
    ``same``: a boolean column; its cells are written "= flat" (the flat learner's own runs).
    """
    panels = sorted(table[panel].unique())
    fig, axes = plt.subplots(len(values), len(panels), squeeze=False, constrained_layout=True,
                             figsize=(width, 2.1 * len(values) + 0.4))
    for i, (measure, label) in enumerate(values.items()):
        lo, hi = np.nanmin(table[measure]), np.nanmax(table[measure])
        scale = 1000.0 if hi >= 10_000 else 1.0   # five-digit counts in thousands: they fit
        if scale != 1.0:
            label = f"{label} (thousands)"
        for j, p in enumerate(panels):
            ax = axes[i][j]
            sub = table[table[panel] == p].pivot(index=row, columns=col, values=measure)
            image = ax.imshow(sub.to_numpy(), origin="lower", cmap="viridis", vmin=lo, vmax=hi,
                              aspect="auto")
            flat = (table[table[panel] == p].pivot(index=row, columns=col, values=same)
                    .to_numpy() if same else np.zeros(sub.shape, dtype=bool))
            for (r, c), v in np.ndenumerate(sub.to_numpy()):
                text = ("–" if np.isnan(v) else f"{v:.2f}" if hi <= 1 else
                        f"{v / scale:.1f}" if scale != 1.0 else f"{v:,.0f}")
                ax.text(c, r, text + ("\n= flat" if flat[r, c] else ""), ha="center",
                        va="center", fontsize=9,
                        color="black" if np.isnan(v) or v >= (lo + hi) / 2 else "white")
            ax.set_xticks(range(len(sub.columns)), [f"{v:g}" for v in sub.columns])
            ax.set_yticks(range(len(sub.index)), [f"{v:g}" for v in sub.index])
            ax.set_xlabel(AXES[col])
            if j == 0:
                ax.set_ylabel(AXES[row])
            ax.set_title(said(panel, p, AXES), fontsize=10)
        bar = fig.colorbar(image, ax=axes[i], label=label, shrink=0.9)
        if scale != 1.0:
            bar.formatter = plt.FuncFormatter(lambda v, _, scale=scale: f"{v / scale:g}")
            bar.update_ticks()
    return fig


def cost(table: pd.DataFrame) -> dict:
    """A sweep's size and cost: points, experiments, core-hours (summed wall time of its seeds)."""
    return {"points": len(table), "experiments": int(table.n.sum()),
            "core_hours": float(table.core_seconds.sum() / 3600)}
