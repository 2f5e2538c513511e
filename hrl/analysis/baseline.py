"""The search for the thesis's baseline: can any reading give its flat learner's numbers?

The thesis reports its flat 2D learner by four numbers: run 0 under 200 steps and run 1 about
600 (§2.5), settled after about 20 runs (§2.5, Fig. 2.3), and 4160 cumulative steps after 100
runs (Table 2.3a). Three kinds of reading are left open by its text, and each is searched here:

* how its statistic is computed from the runs (:data:`STATISTICS`), from the cache alone;
* its world: the goal's radius and whether a move into a wall counts a step; the radius is
  solved exactly for run 0 (:func:`goal_radius_for_run0`), the steps from the cache;
* its learner: the sweeps of :data:`SWEEPS` in the registry.

Every reading is measured by its distance to the thesis (:func:`distance`): the largest factor,
over the four numbers, by which ours differs from the thesis's. A reading *comes within 25%*
(:func:`within`) when every one of our four numbers lies within 25% of the thesis's.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from hrl.analysis import thesis
from hrl.analysis.common import SETTLED_BELOW, SETTLED_WINDOW, cut_share, settled_run
from hrl.analysis.tables import sig, whole

#: The four numbers, as :func:`summary` gives them, and the thesis's value of each.
THESIS = {"run0": thesis.RUN0_UNDER, "run1": thesis.RUN1_ABOUT,
          "settled": float(thesis.LEARNED_AFTER_RUNS),
          "cumulative": thesis.TABLE_2_3["steps"]["wa"][0]}
NUMBERS = tuple(THESIS)

#: The numbers but run 0, which is one random walk for every learner that does not learn during
#: it (its unknown predictions all tie), and so sets most readings at one distance.
AFTER_RUN0 = NUMBERS[1:]

#: How near a reading must come on every number to count as giving the thesis's baseline.
WITHIN = 0.25

#: The readings of the thesis's "average steps to the goal area" and of its cumulative curve,
#: each with what it computes (a reader's description).
STATISTICS = {
    "every run": "every run counts, a run cut at 1000 steps as 1000 (ours)",
    "runs that reached": "each run's mean over the experiments whose run reached the goal; "
                         "the cumulative sums those means",
    "cut runs left out": "as the last for each run, but the cumulative is each experiment's "
                         "sum over its runs that reached the goal",
    "medians": "the median over the experiments instead of the mean, for each run and for "
               "the cumulative",
    "moves only": "every run counts, but only the steps that moved the agent (a move into a "
                  "wall or obstacle is not counted)",
}


def steps_matrix(runs: pd.DataFrame, column: str = "steps") -> np.ndarray:
    """``column`` as an (experiments, runs) array, experiments by seed and runs by number.

    Raises a ``ValueError`` unless every experiment has every run once.
    """
    table = runs.pivot(index="seed", columns="run", values=column).sort_index()
    if table.isna().any().any():
        raise ValueError("every experiment must have every run once to be read as a matrix")
    return table.sort_index(axis=1).to_numpy(dtype=float)


def reading_curve(steps: np.ndarray, reached: np.ndarray, statistic: str,
                  moved: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The per-run curve and the running cumulative under one reading.

    Args:
        steps: (experiments, runs) steps to goal, a cut run counting the cap.
        reached: (experiments, runs) whether the run reached the goal.
        statistic: a key of :data:`STATISTICS`.
        moved: (experiments, runs) steps that moved the agent; needed for "moves only".

    Returns:
        ``(curve, running)``: ``running[r]`` is the cumulative after runs 0 … r, so
        ``running[-1]`` is the cumulative after the last run. A run that no experiment reached
        is NaN in the curve of the readings that leave cut runs out, and adds nothing to their
        cumulative. The cumulative of each experiment's own runs is averaged ("every run",
        "cut runs left out", "moves only") or its median taken ("medians"); "runs that
        reached" sums its curve.
    """
    steps, reached = np.asarray(steps, dtype=float), np.asarray(reached, dtype=bool)
    if steps.shape != reached.shape or steps.ndim != 2:
        raise ValueError(f"steps {steps.shape} and reached {reached.shape} must be one "
                         "(experiments, runs) shape")
    if statistic == "every run":
        return steps.mean(axis=0), np.cumsum(steps, axis=1).mean(axis=0)
    if statistic in ("runs that reached", "cut runs left out"):
        kept = np.where(reached, steps, 0.0)
        count = reached.sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            curve = np.where(count > 0, kept.sum(axis=0) / np.maximum(count, 1), np.nan)
        if statistic == "runs that reached":
            return curve, np.nancumsum(curve)
        return curve, np.cumsum(kept, axis=1).mean(axis=0)
    if statistic == "medians":
        return np.median(steps, axis=0), np.median(np.cumsum(steps, axis=1), axis=0)
    if statistic == "moves only":
        if moved is None:
            raise ValueError("the reading 'moves only' needs the steps that moved the agent")
        moved = np.asarray(moved, dtype=float)
        return moved.mean(axis=0), np.cumsum(moved, axis=1).mean(axis=0)
    raise _unknown(statistic)


def _unknown(statistic: str) -> ValueError:
    return ValueError(f"statistic {statistic!r} is none of {', '.join(map(repr, STATISTICS))}")


def _arrays(runs: pd.DataFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    steps = steps_matrix(runs)
    reached = steps_matrix(runs, "reached_goal").astype(bool)
    moved = steps - steps_matrix(runs, "unmoved_steps")
    return steps, reached, moved


def _summary(curve: np.ndarray, running: np.ndarray) -> dict:
    return {"run0": float(curve[0]), "run1": float(curve[1]), "settled": settled_run(curve),
            "cumulative": float(running[-1])}


def summary(runs: pd.DataFrame, statistic: str = "every run") -> dict:
    """Run 0, run 1, the settling run (None: never) and the cumulative under one reading."""
    steps, reached, moved = _arrays(runs)
    return _summary(*reading_curve(steps, reached, statistic, moved))


def ratios(numbers: dict) -> dict:
    """Each of the four numbers over the thesis's; a curve that never settles is infinite."""
    return {k: math.inf if numbers[k] is None else numbers[k] / THESIS[k] for k in NUMBERS}


def distance(ratio: dict, numbers=NUMBERS) -> float:
    """The largest factor by which a number differs from the thesis's: max |log r|, as a factor.

    1 is the thesis's numbers exactly; 2 is, at worst, twice or half of one of them. A ratio
    of 0 or infinity is infinitely far. ``numbers``: those to take the largest over (all four
    by default; :data:`AFTER_RUN0` leaves run 0 out).
    """
    worst = 0.0
    for k in numbers:
        r = ratio[k]
        worst = max(worst, math.inf if r <= 0 or math.isinf(r) else abs(math.log(r)))
    return math.exp(worst)


def within(ratio: dict, share: float = WITHIN) -> bool:
    """Whether every number lies within ``share`` of the thesis's (|r − 1| <= share)."""
    return all(abs(ratio[k] - 1.0) <= share for k in NUMBERS)


def bootstrap_ratios(runs: pd.DataFrame, statistics=("every run",), n: int = 2000,
                     seed: int = 0, confidence: float = 0.95) -> dict:
    """Percentile intervals of the four ratios, resampling the experiments with replacement.

    Returns statistic → number → (low, high), every statistic of ``statistics`` computed on
    the same resamples; a settling run that the resample never reaches counts as infinite, so
    an interval can be open at the top; a resample in which no experiment reached the run is
    left out of that number's interval (the readings that leave cut runs out have no value
    there). The resamples are drawn from ``numpy.random.default_rng(seed)``, so the intervals
    are the same on every call, and a statistic's do not depend on which others are asked for.
    """
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence!r}")
    statistics = tuple(statistics)
    for statistic in statistics:
        if statistic not in STATISTICS:
            raise _unknown(statistic)
    steps, reached, moved = _arrays(runs)
    rng = np.random.default_rng(seed)
    draws = {st: {k: [] for k in NUMBERS} for st in statistics}
    for _ in range(n):
        pick = rng.integers(len(steps), size=len(steps))
        drawn = steps[pick], reached[pick], moved[pick]   # one resample for every statistic
        for statistic in statistics:
            one = ratios(_summary(*reading_curve(drawn[0], drawn[1], statistic, drawn[2])))
            for k in NUMBERS:
                draws[statistic][k].append(one[k])
    tail = (1 - confidence) / 2  # quantiles that are drawn values: an infinite one stays so
    return {st: {k: tuple(float(v) for v in np.nanquantile(
        np.array(draws[st][k]), [tail, 1 - tail], method="inverted_cdf"))
        for k in NUMBERS} for st in statistics}  # NaN: no resample reached that run, left out


def goal_radius_for_run0(target: float = thesis.RUN0_UNDER, config=None, low: float = 5.0,
                         high: float = 105.0, tolerance: float = 0.5, grid: int = 20) -> float:
    """The goal radius at which run 0, a uniform random walk, averages ``target`` steps.

    Solved exactly on the lattice (:func:`hrl.analysis.lattice.random_walk_stats`), by bisection
    to within ``tolerance`` metres; the walk's mean falls as the radius grows. Returns the
    smallest radius found whose capped mean is at most ``target``.
    """
    import dataclasses

    from hrl.analysis import lattice
    from hrl.envs.two_room import TwoRoomConfig

    config = config if config is not None else TwoRoomConfig()

    def walk(radius: float) -> float:
        return lattice.random_walk_stats(dataclasses.replace(config, goal_radius=radius),
                                         grid=grid).capped_mean

    if walk(high) > target:
        raise ValueError(f"no goal radius up to {high} m gives a run 0 of {target} steps")
    if walk(low) <= target:
        return low
    while high - low > tolerance:
        middle = (low + high) / 2
        low, high = (low, middle) if walk(middle) <= target else (middle, high)
    return high


#: The registry's sweeps of the learner's readings: the learning loop's, and the step's reward
#: with the tie-breaking.
SWEEPS = ("2d-flat-wa:epsilon,replay,q_default", "2d-flat-wa:epsilon,step_reward,ties")
#: The seeds every point of the search is read on (the sweep's; the base has more).
SEEDS = 10
#: How each reading of when the stack is replayed is said in a table.
REPLAYS = {"reward": "replay on reward", "episode_end": "replay after every run",
           "online": "training at every step"}


def learner_label(experiment) -> str:
    """A point of the search as a reader's label: "ε 0.1 · replay on reward · unknown 0".

    A cost per step and ties broken by the first action are added where a point has them:
    "ε 0.3 · replay on reward · unknown 0 · step cost 1 · first of ties".
    """
    a, h, env = experiment.agent, experiment.hedger, experiment.env
    label = f"ε {a.epsilon:g} · {REPLAYS[a.replay]} · unknown {h.q_default:g}"
    if env.step_reward:
        label += f" · step cost {-env.step_reward:g}"
    if a.ties == "first":
        label += " · first of ties"
    return label.replace("-", "−")


def search_points() -> list:
    """Every learner of the search, once each, in the order of :data:`SWEEPS`."""
    from hrl.registry import get, sweeps

    points = [p for name in SWEEPS for p in sweeps.SWEEPS[name].points(get)]
    return list({p.name: p for p in points}.values())


def search_runs() -> dict:
    """The cached runs of every learner of the search, by :func:`learner_label`.

    Each on its first :data:`SEEDS` seeds, checked by the store's loader.
    """
    from hrl.engine import store

    return {learner_label(p): first_seeds(store.load_runs(p)) for p in search_points()}


def learner_summaries(points, runs_of: dict) -> pd.DataFrame:
    """Every learner of the search under our statistic (every run counted), one row each.

    Args:
        points: the search's experiments (:func:`search_points`).
        runs_of: :func:`learner_label` → that learner's runs (:func:`search_runs`).

    Returns:
        ``learner``, its readings (``epsilon``, ``replay``, ``q_default``, ``step_cost``, the
        cost per step, and ``first_of_ties``), the four numbers of :func:`summary` and ``cut``,
        the share of its runs cut at the step limit.
    """
    rows = []
    for p in points:
        label = learner_label(p)
        runs = runs_of[label]
        rows.append({"learner": label, "epsilon": p.agent.epsilon, "replay": p.agent.replay,
                     "q_default": p.hedger.q_default, "step_cost": -p.env.step_reward,
                     "first_of_ties": p.agent.ties == "first", **summary(runs),
                     "cut": cut_share(runs) / 100})
    return pd.DataFrame(rows)


def cost_and_ties(learners: pd.DataFrame, values: pd.DataFrame, ours: str,
                  epsilon: float) -> dict[str, str]:
    """What the second sweep found (a cost per step, the first of ties), in words for the page.

    Args:
        learners: :func:`learner_summaries` of every learner of the search.
        values: :func:`search_values` of the same learners, nearest first.
        ours: the label of our default learner.
        epsilon: its exploration rate.

    Returns:
        ``cost-run0`` (the shortest run 0 with a cost), ``cost-run0-learner`` (whose),
        ``cost-run0-ratio`` (over the thesis's bound), ``cost-cum-low``/``cost-cum-high`` (the
        range of the cumulative steps with a cost), ``cost-never`` (how many settle),
        ``cost-any`` (whether any settles under another statistic), ``cost-ours-cum`` (our
        default's cumulative), ``ties-cut`` (the least % of runs cut with the first of ties and
        no cost), ``ties-cost-run0``/``cost1-run0`` (run 0 at a cost of 1 and ``epsilon``,
        ties broken by the first action and at random).
    """
    costly = learners[learners.step_cost > 0]
    fastest = costly.sort_values("run0", kind="stable").iloc[0]
    one = costly[(costly.step_cost == 1) & (costly.epsilon == epsilon)].set_index("first_of_ties")
    first_only = learners[learners.first_of_ties & (learners.step_cost == 0)]
    asked = values[values.learner.isin(set(costly.learner))]
    settling = asked[asked.settled.notna()]
    return {
        "cost-run0": whole(fastest.run0), "cost-run0-learner": fastest.learner,
        "cost-run0-ratio": sig(fastest.run0 / THESIS["run0"], 2),
        "cost-cum-low": whole(costly.cumulative.min()),
        "cost-cum-high": whole(costly.cumulative.max()),
        "cost-never": ("none of the learners with a cost settles" if costly.settled.isna().all()
                       else f"{int(costly.settled.notna().sum())} of the learners with a cost "
                       f"{'settles' if costly.settled.notna().sum() == 1 else 'settle'}"),
        "cost-any": ("nor under any other reading of the statistic, so each lies infinitely far "
                     "from the thesis" if settling.empty else
                     f"under other readings of the statistic {settling.learner.nunique()} of "
                     f"them do, the nearest ({settling.learner.iloc[0]}, "
                     f"“{settling.statistic.iloc[0]}”) {settling.distance.iloc[0]:.2f} times from "
                     "the thesis"),
        "cost-ours-cum": whole(learners[learners.learner == ours].cumulative.iloc[0]),
        "ties-cut": whole(100 * first_only.cut.min()),
        "ties-cost-run0": whole(one.loc[True].run0), "cost1-run0": whole(one.loc[False].run0),
    }


def first_seeds(runs: pd.DataFrame, seeds: int = SEEDS) -> pd.DataFrame:
    """The runs of the first ``seeds`` seeds (the base point has 30; the others 10)."""
    return runs[runs.seed.isin(sorted(runs.seed.unique())[:seeds])]


def search_values(runs_of: dict) -> pd.DataFrame:
    """Every learner reading under every reading of the statistic, nearest first.

    Args:
        runs_of: label → runs table of one learner reading.

    Returns:
        One row per (learner, statistic): ``learner``, ``statistic``, the four numbers, their
        ratios to the thesis's (``r_run0`` ...), ``distance``, ``rest`` (the distance over
        :data:`AFTER_RUN0`) and ``within``; sorted by distance, then by ``rest`` (further ties
        in the order given).
    """
    rows = []
    for learner, runs in runs_of.items():
        steps, reached, moved = _arrays(runs)
        for statistic in STATISTICS:
            numbers = _summary(*reading_curve(steps, reached, statistic, moved))
            ratio = ratios(numbers)
            rows.append({"learner": learner, "statistic": statistic, **numbers,
                         **{f"r_{k}": v for k, v in ratio.items()},
                         "distance": distance(ratio), "rest": distance(ratio, AFTER_RUN0),
                         "within": within(ratio)})
    return (pd.DataFrame(rows).sort_values(["distance", "rest"], kind="stable")
            .reset_index(drop=True))


def _ratio_text(ratio: float, interval: tuple[float, float] | None) -> str:
    def one(x):
        return "∞" if math.isinf(x) else f"{x:.2f}"
    if interval is None:
        return one(ratio)
    return f"{one(ratio)} ({one(interval[0])}–{one(interval[1])})"


def search_table(values: pd.DataFrame, intervals: dict | None = None) -> pd.DataFrame:
    """:func:`search_values` for reading: each number as our ratio to the thesis's.

    The columns Run 0, Run 1, Settled and Cumulative, each divided by :data:`THESIS`'s value,
    with its bootstrap interval where ``intervals`` gives one ((learner, statistic) → the
    intervals of :func:`bootstrap_ratios`).
    """
    intervals = intervals or {}
    heads = {"run0": "Run 0", "run1": "Run 1", "settled": "Settled", "cumulative": "Cumulative"}
    out = pd.DataFrame({"Learner": values.learner, "Statistic": values.statistic})
    for k, head in heads.items():
        out[head] = [_ratio_text(r, intervals.get((le, st), {}).get(k)) for r, le, st in
                     zip(values[f"r_{k}"], values.learner, values.statistic, strict=True)]

    def factor(d):
        return "∞" if math.isinf(d) else f"{d:.2f}"
    out["Distance (without run 0)"] = [f"{factor(d)} ({factor(r)})"
                                       for d, r in zip(values.distance, values.rest, strict=True)]
    return out


def curve_frames(runs: pd.DataFrame, statistic: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The per-run and the cumulative curve of one reading, as frames with a ``mean`` column.

    What :func:`hrl.analysis.figures.learning_curves` draws.
    """
    steps, reached, moved = _arrays(runs)
    curve, running = reading_curve(steps, reached, statistic, moved)
    index = pd.RangeIndex(len(curve), name="run")
    return pd.DataFrame({"mean": curve}, index=index), pd.DataFrame({"mean": running},
                                                                    index=index)


def left_per_run(runs: int = 100, settling: bool = False) -> float:
    """The steps a run that the thesis's numbers leave for its other runs.

    Its cumulative after ``runs`` runs, less its run 0 (at the bound, 200) and run 1 (600), over
    the other ``runs - 2``. With ``settling``, less also the least that the 10 runs before it
    settles must take by the settling rule (their mean is above 100, so more than 1000 steps),
    over the other ``runs - 12``.
    """
    left = THESIS["cumulative"] - THESIS["run0"] - THESIS["run1"]
    if not settling:
        return left / (runs - 2)
    return (left - SETTLED_BELOW * SETTLED_WINDOW) / (runs - 2 - SETTLED_WINDOW)


def verdict(values: pd.DataFrame) -> str:
    """What the search found: which readings come within 25%, or how near the nearest comes.

    ``values`` as :func:`search_values` gives it, nearest first; where none qualifies, the
    sentence names the number on which the nearest falls farthest short.
    """
    qualified = values[values.within]
    if len(qualified):
        best = qualified.iloc[0]
        return (f"{len(qualified)} of the readings come within {WITHIN:.0%} of the thesis on "
                f"all four numbers; the nearest is {best.learner} under “{best.statistic}”, "
                f"{best.distance:.2f} times away.")
    best = values.iloc[0]
    rest = values.sort_values("rest", kind="stable").iloc[0]
    return (f"No reading comes within {WITHIN:.0%} of the thesis on all four numbers. The "
            f"nearest, {best.learner} under “{best.statistic}”, lies {best.distance:.2f} times "
            f"away, farthest on {_NAMES[_worst(best, NUMBERS)]}. Leaving out run 0, where most "
            f"readings share the random walk's value, the nearest is {rest.learner} under "
            f"“{rest.statistic}”, "
            f"{rest.rest:.2f} times away, farthest on {_NAMES[_worst(rest, AFTER_RUN0)]}.")


_NAMES = {"run0": "run 0", "run1": "run 1", "settled": "the settling run",
          "cumulative": "the cumulative steps"}


def _worst(row, numbers) -> str:
    """The number of ``row`` farthest from the thesis's (the first, on a tie)."""
    def far(k):
        r = row[f"r_{k}"]
        return abs(math.log(r)) if 0 < r < math.inf else math.inf
    return max(numbers, key=far)
