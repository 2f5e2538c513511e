"""Where the scorecard's numbers come from: the cached results and each experiment's statistic.

:class:`Source` reads the checked caches (a test may hand the scorecard another);
:class:`Stat` and :func:`per_seed` turn a condition's runs into one number per experiment (its
seed); :func:`shared_starts` and :func:`identical_condition` say how two conditions' experiments
match.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from hrl.analysis import ch4, common
from hrl.analysis.tables import whole
from hrl.registry import get

# --- Where the numbers come from -------------------------------------------------------------

class Source:
    """The cached results a scorecard reads: runs, per-seed arrays and sub-goals, checked.

    The humanoid's experiments are read with :func:`hrl.analysis.common.load_humanoid`
    (however many seeds are finished), the others with :func:`hrl.engine.store.load_runs`.
    Each table is read once. A test may hand :func:`hrl.analysis.scorecard.evaluation.evaluate`
    another source with the same three methods.
    """

    def __init__(self):
        self._runs: dict[str, pd.DataFrame] = {}
        self._starts: dict[tuple[str, int], tuple] = {}

    def runs(self, name: str) -> pd.DataFrame:
        """The checked runs of experiment or measurement ``name``."""
        if name not in self._runs:
            from hrl.engine import store
            self._runs[name] = (common.load_humanoid(name) if name.startswith("3d-")
                                else store.load_runs(name))
        return self._runs[name]

    def seed(self, name: str, seed: int) -> dict:
        """The checked arrays of one seed of ``name``."""
        from hrl.engine import store
        return store.load_seed(name, seed)

    def starts(self, name: str, seed: int) -> tuple:
        """Where runs 0 and 1 of seed ``seed`` of ``name`` start (None where not cached)."""
        if (name, seed) not in self._starts:
            arrays = self.seed(name, seed)
            self._starts[name, seed] = tuple(
                None if f"trajectory_{r}" not in arrays else
                np.asarray(arrays[f"trajectory_{r}"][0]) for r in (0, 1))
        return self._starts[name, seed]

    def subgoals(self, name: str) -> pd.DataFrame:
        """The checked sub-goals of discovery experiment ``name``."""
        return common.load_subgoals(name, minimum=2 if name.startswith("3d-") else None)


# --- Per-experiment statistics ---------------------------------------------------------------

@dataclass(frozen=True)
class Stat:
    """A number per experiment (seed), computed from a condition's runs.

    ``kind``: ``"cumulative"`` (the sum of ``column`` over all runs, times ``scale``),
    ``"ratio"`` (sum of ``column`` over sum of ``over``), ``"window"`` (the mean of ``column``
    over runs ``start <= run < stop``), ``"cut"`` (the % of those runs cut before the goal),
    ``"near_doorway"`` (the % of the experiment's sub-goals within
    :data:`hrl.analysis.ch4.NEAR_DOORWAY` of the doorway, experiments without sub-goals left
    out). ``what`` says it for a reader.
    """

    kind: str
    what: str
    column: str = "steps"
    over: str = ""
    start: int = 0
    stop: int | None = None
    scale: float = 1.0


def per_seed(stat: Stat, name: str, source: Source) -> pd.Series:
    """``stat`` for each experiment of condition ``name``, indexed by seed."""
    if stat.kind == "near_doorway":
        found = source.subgoals(name)
        door = get(name).env.doorway
        near = np.hypot(found.x - door[0], found.y - door[1]) <= ch4.NEAR_DOORWAY
        return 100.0 * near.groupby(found.seed).mean().astype(float)
    runs = source.runs(name)
    if stat.kind == "cumulative":
        return common.cumulative(runs)[stat.column].astype(float) * stat.scale
    g = runs.groupby("seed")
    if stat.kind == "ratio":
        return g[stat.column].sum() / g[stat.over].sum() * stat.scale
    window = runs[(runs.run >= stat.start) & (True if stat.stop is None
                                              else runs.run < stat.stop)]
    if window.empty:
        raise ValueError(f"no runs in [{stat.start}, {stat.stop}) of {name}")
    g = window.groupby("seed")
    if stat.kind == "window":
        return g[stat.column].mean().astype(float) * stat.scale
    if stat.kind == "cut":
        return 100.0 * (1.0 - g.reached_goal.mean().astype(float))
    raise ValueError(f"unknown statistic kind {stat.kind!r}")


CUM_STEPS = Stat("cumulative", "cumulative primitive steps after 100 runs")
CUM_DECISIONS = Stat("cumulative", "cumulative decisions after 100 runs", "decisions")
CUM_HOURS = Stat("cumulative", "cumulative simulated hours after 100 runs", "sim_seconds",
                 scale=1 / 3600)
CUM_SECONDS = Stat("cumulative", "cumulative run time after 100 runs (s, wall clock)",
                   "seconds")
SECONDS_PER_STEP = Stat("ratio", "run time per primitive step (µs, wall clock)", "seconds",
                        "steps", scale=1e6)
REAL_TIME = Stat("ratio", "simulated seconds per computing second (the mean of each "
                 "experiment's own ratio; Table 2.G's is the ratio of the totals)", "sim_seconds",
                 "seconds")
#: The % of an experiment's sub-goals within :data:`hrl.analysis.ch4.NEAR_DOORWAY` of the doorway.
NEAR_DOORWAY_SHARE = Stat("near_doorway", "% of an experiment's sub-goals within "
                          f"{whole(ch4.NEAR_DOORWAY)} m of the doorway")


def window(start: int, stop: int | None, column: str = "steps", unit: str = "primitive steps"
           ) -> Stat:
    """The mean of ``column`` per run over runs ``start`` … ``stop − 1``."""
    last = 99 if stop is None else stop - 1
    runs = f"run {start}" if last == start else f"runs {start}–{last}"
    return Stat("window", f"mean {unit} per run, {runs}", column, start=start, stop=stop)


def cut(start: int, stop: int | None) -> Stat:
    """The % of runs ``start`` … ``stop − 1`` cut before the goal."""
    last = 99 if stop is None else stop - 1
    runs = f"run {start}" if last == start else f"runs {start}–{last}"
    return Stat("cut", f"% of runs cut before the goal, {runs}", start=start, stop=stop)


# --- How two conditions' experiments match -------------------------------------------------

def shared_starts(a: str, b: str, seeds, source: Source) -> bool:
    """Whether conditions ``a`` and ``b`` start runs 0 and 1 of every one of ``seeds`` alike.

    Each seed's world draws its starts from a generator of its own, spawned first from the
    seed and used for nothing else (:func:`hrl.jobs.learning.seed_generators`), so run r of
    experiment i starts at the same point in every condition; this reads it off the cached
    trajectories.
    """
    for seed in seeds:
        for x, y in zip(source.starts(a, int(seed)), source.starts(b, int(seed)), strict=True):
            if x is None or y is None or not np.array_equal(x, y):
                return False
    return True


def identical_condition(a: str = "3d-discovery-pose", b: str = "3d-flat",
                        source: Source | None = None) -> tuple[int, int]:
    """How many experiments of ``a`` repeat ``b``'s run for run, of those both have."""
    source = Source() if source is None else source
    ra, rb = source.runs(a), source.runs(b)
    return (common.identical_experiments(ra, rb), len(set(ra.seed) & set(rb.seed)))
