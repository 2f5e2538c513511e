"""What several chapters read from the cached runs: labels, windows of runs, settling, loaders.

The reader's label of each experiment (:func:`label`), means and cut shares over a window of
runs, the book's settling rule (:func:`learned_after`), cumulative measures per experiment and
the loaders that check the cache (:func:`load_humanoid`, :func:`load_subgoals`). The comparisons
of learners are in :mod:`hrl.analysis.learners`, how the caches stand to the code in
:mod:`hrl.analysis.provenance`. A runs table has one row per run, as
:func:`hrl.engine.store.load_runs` gives it.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from hrl.analysis import stats
from hrl.engine import disk, seedfiles, store
from hrl.registry import get

#: A reader's label for each experiment of the registry (``hrl list`` gives their identifiers).
LABELS = {
    "2d-flat-wa": "WA",
    "2d-flat-lwr": "LWR",
    "2d-flat-wa-hull-origin": "WA, hull test without intercept",
    "2d-flat-wa-hull-none": "WA, no hull test",
    "2d-flat-wa-replay-episode-end": "WA, replay after every run",
    "2d-flat-wa-replay-online": "WA, training at every step",
    "2d-flat-wa-online-optimistic": "WA, training at every step, unknown values 1000",
    "2d-flat-lwr-fit-lstsq": "LWR, joint minimum norm",
    "2d-flat-lwr-fit-ridge": "LWR, ridge 10⁻³",
    "2d-option-init": "Pre-initialised option",
    "2d-option-uninit": "Uninitialised option",
    "2d-option-init-greedy": "Pre-initialised option, acting greedily",
    "2d-option-uninit-reward-gauss": "Uninitialised option, Gaussian termination reward",
    "2d-discovery-filter": "Discovery, filter",
    "2d-discovery-nofilter": "Discovery, no filter",
    "2d-discovery-mcgovern": "Discovery, McGovern's method",
    "2d-discovery-filter-log10": "Discovery, filter, ζ in base 10",
    "3d-flat": "Flat (3D)",
    "3d-option-uninit": "Uninitialised to-door option (3D)",
    "3d-discovery-filter": "Discovery, filter (3D)",
    "3d-discovery-pose": "Discovery in field pose (3D)",
    "field3d-gait-cycle": "One gait cycle's joint angles",
    "field3d-videos": "Videos of the humanoid",
    "field3d-calibration-sagittal": "Calibration, stage 1 (forward and backward)",
    "field3d-calibration-lateral": "Calibration, stage 2 (sideways)",
    "field3d-calibration-combined": "Calibration, stage 3 (four gaits)",
    "field3d-calibration-longchain": "Calibration, stage 4 (long chains)",
    "field3d-timestep-check": "Physics step check",
    "field3d-standup-front-grid": "Front stand-up, tuck grid",
    "field3d-standup-search": "Roll from the back, search",
    "field3d-renders": "Renders",
    "field3d-open-ground": "Options on open ground",
    "field3d-wall": "Walking into the wall",
    "field3d-standups": "Stand-ups after drops and pushes",
    "field3d-speed": "Simulation speed",
}


#: What the parameters that ``--set`` and the sweeps change are called on the page.
PARAMETERS = {"lam": "λ", "theta_rho": "θ_ρ", "theta_zeta": "θ_ζ", "k_max": "k_max",
              "d_max": "d_max (m)", "h": "h (m)", "discovery.h": "kernel h (m)",
              "hedger.h": "h (m)", "epsilon": "ε", "alpha": "α", "gamma": "γ", "runs": "runs"}


def label(name: str) -> str:
    """The reader's label of experiment ``name``.

    An experiment derived from a named one (``BASE+key=value``) is the base's label with its
    changes: "WA, k_max = 20".
    """
    if "+" in name:
        base, *changes = name.split("+")
        said = []
        for change in changes:
            key, _, value = change.partition("=")
            said.append(f"{PARAMETERS.get(key, key).removesuffix(' (m)')} = {value}"
                        + (" m" if PARAMETERS.get(key, "").endswith("(m)") else ""))
        return f"{label(base)}, {', '.join(said)}"
    try:
        return LABELS[name]
    except KeyError:
        raise KeyError(f"no reader's label for experiment {name!r}; add one to "
                       "hrl.analysis.common.LABELS") from None


def window_runs(runs: pd.DataFrame, start: int = 0, stop: int | None = None) -> pd.DataFrame:
    """The runs ``start <= run < stop`` of all experiments (to the last if ``stop`` is None).

    A ValueError if there are none.
    """
    keep = runs.run >= start
    if stop is not None:
        keep &= runs.run < stop
    selected = runs[keep]
    if selected.empty:
        raise ValueError(f"no runs in [{start}, {stop})")
    return selected


def window_mean(runs: pd.DataFrame, start: int = 0, stop: int | None = None,
                column: str = "steps") -> float:
    """Mean of ``column`` over the runs ``start <= run < stop`` of all experiments."""
    return float(window_runs(runs, start, stop)[column].mean())


def cut_share(runs: pd.DataFrame, start: int = 0, stop: int | None = None) -> float:
    """Percentage of the runs ``start <= run < stop`` that were cut (did not reach the goal)."""
    return float(100.0 * (1.0 - window_runs(runs, start, stop).reached_goal.mean()))


def cut_share_per_run(runs: pd.DataFrame) -> pd.Series:
    """Percentage of the experiments whose run was cut, indexed by run."""
    return 100.0 * (1.0 - runs.groupby("run").reached_goal.mean())


#: The book's settling rule (:func:`learned_after`): the first run from which every 10-run mean
#: of the learning curve is at most 100 steps.
SETTLED_BELOW, SETTLED_WINDOW = 100.0, 10


def settled_run(curve, below: float = SETTLED_BELOW, window: int = SETTLED_WINDOW) -> int | None:
    """The first run from which every ``window``-run mean of ``curve`` is at most ``below``.

    None if there is none (the curve never settles). :func:`learned_after`'s rule, on a curve
    given as numbers.
    """
    curve = np.asarray(curve, dtype=float)
    if curve.ndim != 1 or len(curve) < window:
        raise ValueError(f"need a curve of at least {window} runs, got shape {curve.shape}")
    means = np.convolve(curve, np.ones(window) / window, mode="valid")
    bad = np.flatnonzero(~(means <= below))       # a NaN mean (no run reached) is not settled
    first = 0 if len(bad) == 0 else int(bad[-1]) + 1
    return first if first < len(means) else None


def settled_run_bootstrap(steps, resamples: int = 10_000, seed: int = 0,
                          below: float = SETTLED_BELOW, window: int = SETTLED_WINDOW
                          ) -> np.ndarray:
    """Settling runs of the learning curves of experiments drawn again with replacement.

    The experiments are the rows of ``steps`` (experiments × runs), drawn ``resamples`` times;
    each replicate is the settling run (:func:`settled_run`) of its draw's mean curve, +inf
    for one that never settles. The draws come from ``numpy.random.default_rng(seed)``, so the same
    arguments give the same replicates.
    """
    steps = np.asarray(steps, dtype=float)
    if steps.ndim != 2 or steps.shape[0] < 2 or np.isnan(steps).any():
        raise ValueError(f"need experiments × runs of steps without NaN, at least 2 "
                         f"experiments, got shape {steps.shape}")
    if resamples < 1:
        raise ValueError(f"resamples must be at least 1, got {resamples!r}")
    n = steps.shape[0]
    draws = np.random.default_rng(seed).integers(0, n, size=(resamples, n))
    out = np.empty(resamples)
    for i, rows in enumerate(draws):
        run = settled_run(steps[rows].mean(axis=0), below, window)
        out[i] = np.inf if run is None else run
    return out


def learned_after(runs: pd.DataFrame, threshold: float = SETTLED_BELOW,
                  window: int = SETTLED_WINDOW) -> int | None:
    """The first run from which the learning curve stays at or below ``threshold`` steps.

    The curve is the mean steps per run over the experiments; a run r counts as learned from
    when the mean of that curve over runs r … r + window − 1 is at most ``threshold`` for r and
    for every later r whose window lies inside the runs. None if there is no such run ("never").
    """
    return settled_run(runs.groupby("run").steps.mean().sort_index(), threshold, window)


def standard_error(values) -> float:
    """Standard error of the mean: sample standard deviation (ddof 1) over √n."""
    values = np.asarray(values, dtype=float)
    return float(values.std(ddof=1) / np.sqrt(len(values)))


def cumulative(runs: pd.DataFrame) -> pd.DataFrame:
    """Per experiment: cumulative steps, decisions, option calls and steps inside options.

    A flat learner, which records no decisions, decides once per step.
    """
    per = stats.per_experiment(runs)
    if "decisions" not in per:
        per["decisions"] = per["steps"]
    for column in ("option_calls", "option_steps"):
        if column not in per:
            per[column] = 0
    return per


def load_subgoals(name, minimum: int | None = None) -> pd.DataFrame:
    """The checked ``subgoals.csv`` of a discovery experiment (its name, or itself).

    Columns seed, run and where each sub-goal is: x, y in 2D; on the humanoid's field also its
    4D state (f1x, f1y, f2x, f2y) and heading_deg. ``minimum``: accept a humanoid cache with
    at least this many finished seeds (as :func:`load_humanoid`).
    """
    experiment = get(name) if isinstance(name, str) else name
    if minimum is not None:
        experiment = dataclasses.replace(experiment,
                                         required_seeds=min(minimum, experiment.seeds))
    folder = store.checked(experiment)
    path = folder / "subgoals.csv"
    if not path.exists():  # no experiment made a sub-goal
        return pd.DataFrame(columns=["seed", "run", "x", "y"])
    return pd.read_csv(path)


def identical_experiments(a: pd.DataFrame, b: pd.DataFrame, columns=("steps",)) -> int:
    """How many experiments (seeds) both ``a`` and ``b`` hold agree run for run exactly.

    In ``columns`` (the steps of every run by default: the same walks, whatever a learner
    records beside them), compared as the cache's checks compare a rerun
    (:func:`hrl.engine.seedfiles.first_difference`).
    """
    keep = ["seed", "run", *columns]
    return sum(seedfiles.first_difference(a.loc[a.seed == s, keep], b.loc[b.seed == s, keep])
               is None for s in sorted(set(a.seed) & set(b.seed)))


def split_cached(experiments) -> tuple[list, list]:
    """``experiments`` split into those with a cache (a manifest under ``data/``) and the rest."""
    have = [e for e in experiments if (disk.experiment_dir(e.name) / disk.MANIFEST).exists()]
    return have, [e for e in experiments if e not in have]


def load_humanoid(name: str, minimum: int = 2) -> pd.DataFrame:
    """The checked runs of a humanoid experiment, however many of its seeds are finished.

    Every check of :func:`hrl.engine.store.load_runs` but one: the cache may hold fewer
    than the experiment's ``required_seeds`` (but at least ``minimum``), while its later
    seeds are still being run; :func:`humanoid_note` then says so beside the results.
    """
    experiment = get(name)
    return store.load_runs(dataclasses.replace(
        experiment, required_seeds=min(minimum, experiment.seeds)))


def humanoid_note(counts: dict, required: int) -> str:
    """One sentence: how many experiments stand behind each learner's curves.

    ``counts``: the learners' labels → experiments cached. Says "preliminary" when any has
    fewer than ``required``.
    """
    parts = ", ".join(f"{label} {n}" for label, n in counts.items())
    if min(counts.values()) >= required:
        return f"Experiments behind these results: {parts}."
    return (f"Preliminary: experiments behind these results: {parts}, while the book needs "
            f"at least {required} of each; the rest are still being run "
            "(`hrl run NAME` adds them).")
