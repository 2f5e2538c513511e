"""What several chapters compute from cached runs.

Labels, pooled runs, the comparisons of learners (chapters 3 and 4, in 2D and on the humanoid)
and the loaders that check the cache.

Functions named ``*_table`` return a frame of text ready for
:func:`hrl.analysis.tables.markdown`, with readable labels (never an experiment's identifier or
a column name) and numbers printed as the thesis prints them; the others return numbers, which
the tests check. A runs table has one row per run, as :func:`hrl.engine.store.load_runs` gives
it.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

from hrl.analysis import stats
from hrl.analysis.tables import p_value, sig, whole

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


def _window(runs: pd.DataFrame, start: int = 0, stop: int | None = None) -> pd.DataFrame:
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
    return float(_window(runs, start, stop)[column].mean())


def cut_share(runs: pd.DataFrame, start: int = 0, stop: int | None = None) -> float:
    """Percentage of the runs ``start <= run < stop`` that were cut (did not reach the goal)."""
    return float(100.0 * (1.0 - _window(runs, start, stop).reached_goal.mean()))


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


SIDES = {"greater": ">", "less": "<", "two-sided": "≠"}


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


def learner_table_values(per: dict, printed: dict) -> pd.DataFrame:
    """Tables 3.3 and 4.2's numbers: mean and variance of cumulative steps and of decisions.

    One row per learner, beside the thesis's (NaN where the thesis has none). ``per``: key →
    :func:`cumulative`.
    """
    rows = {}
    for key, p in per.items():
        s_mean, s_var = stats.mean_variance(p.steps)
        d_mean, d_var = stats.mean_variance(p.decisions)
        t_mean, t_var = printed.get(key, (float("nan"), float("nan")))
        rows[key] = (s_mean, s_var, d_mean, d_var, t_mean, t_var)
    return pd.DataFrame.from_dict(rows, orient="index", columns=[
        "steps_mean", "steps_var", "decisions_mean", "decisions_var", "thesis_mean",
        "thesis_var"])


def learner_table(values: pd.DataFrame, labels: dict) -> pd.DataFrame:
    """Table 3.3 or 4.2 for reading: means as whole numbers (1280), variances to 3 figures."""
    return pd.DataFrame({
        "Learner": [labels[k] for k in values.index],
        "X̄, primitive steps": [whole(v) for v in values.steps_mean],
        "s², primitive steps": [sig(v) for v in values.steps_var],
        "X̄, decisions": [whole(v) for v in values.decisions_mean],
        "s², decisions": [sig(v) for v in values.decisions_var],
        "X̄, thesis": [whole(v) for v in values.thesis_mean],
        "s², thesis": [sig(v) for v in values.thesis_var],
    })


def learner_welch_tests(per: dict, printed) -> pd.DataFrame:
    """§3.5's or §4.5's Welch tests on Table 3.3's or 4.2's distributions, in both units.

    With the thesis's sidedness and p-values. Columns: ``a``, ``b``, ``alternative`` (for μ_a
    against μ_b), ``p_steps``, ``p_decisions``, ``p_thesis``.
    """
    return _welch_tests(per, printed, "steps").rename(
        columns={"p_value": "p_steps", "thesis": "p_thesis"})


def _welch_tests(per: dict, pairs, column: str) -> pd.DataFrame:
    """Welch's tests of ``column`` and of the decisions, one row per (a, b, alternative, thesis).

    Columns: ``a``, ``b``, ``alternative``, ``p_value`` (of ``column``), ``p_decisions``,
    ``thesis`` (what the thesis printed or said, passed through).
    """
    rows = [(a, b, alternative, stats.welch(per[a][column], per[b][column], alternative),
             stats.welch(per[a].decisions, per[b].decisions, alternative), thesis)
            for a, b, alternative, thesis in pairs]
    return pd.DataFrame(rows, columns=["a", "b", "alternative", "p_value", "p_decisions",
                                       "thesis"])


def learner_welch_table(tests: pd.DataFrame, section: str) -> pd.DataFrame:
    """The tests for reading: H₁ and the p-values, ours in both units and the thesis's."""
    return pd.DataFrame({
        "H₁ (H₀: equal means)": [f"μ_{a} {SIDES[alt]} μ_{b}"
                                 for a, b, alt in zip(tests.a, tests.b, tests.alternative,
                                                      strict=True)],
        "p, primitive steps (ours)": [p_value(p) for p in tests.p_steps],
        "p, decisions (ours)": [p_value(p) for p in tests.p_decisions],
        f"p, thesis ({section})": [p_value(p) for p in tests.p_thesis],
    })


def option_use(per: pd.DataFrame, runs: int) -> tuple[float, float]:
    """Option calls per run, and primitive steps per call, over all experiments.

    ``per``: :func:`cumulative`; ``runs``: runs per experiment.
    """
    calls = per.option_calls.sum()
    return float(calls / (runs * len(per))), float(per.option_steps.sum() / calls)


def load_subgoals(name, minimum: int | None = None) -> pd.DataFrame:
    """The checked ``subgoals.csv`` of a discovery experiment (its name, or itself).

    Columns seed, run and where each sub-goal is: x, y in 2D; on the humanoid's field also its
    4D state (f1x, f1y, f2x, f2y) and heading_deg. ``minimum``: accept a humanoid cache with
    at least this many finished seeds (as :func:`load_humanoid`).
    """
    import dataclasses

    from hrl.engine import store
    from hrl.registry import get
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
    (:func:`hrl.engine.store.first_difference`).
    """
    from hrl.engine import store

    keep = ["seed", "run", *columns]
    return sum(store.first_difference(a.loc[a.seed == s, keep], b.loc[b.seed == s, keep])
               is None for s in sorted(set(a.seed) & set(b.seed)))


def field_table_values(per: dict) -> pd.DataFrame:
    """Cumulative simulated time after all runs (hours), decisions and falls, per learner.

    ``per``: key → :func:`cumulative` of a 3D experiment. Columns: ``n`` (experiments),
    ``hours_mean``, ``hours_var``, ``decisions_mean``, ``decisions_var``, ``falls_mean``.
    """
    rows = {}
    for key, p in per.items():
        h_mean, h_var = stats.mean_variance(p.sim_seconds / 3600.0)
        d_mean, d_var = stats.mean_variance(p.decisions)
        rows[key] = (len(p), h_mean, h_var, d_mean, d_var, float(p.falls.mean()))
    return pd.DataFrame.from_dict(rows, orient="index", columns=[
        "n", "hours_mean", "hours_var", "decisions_mean", "decisions_var", "falls_mean"])


def field_table(values: pd.DataFrame, labels: dict) -> pd.DataFrame:
    """The 3D learners' cumulative time, decisions and falls for reading."""
    return pd.DataFrame({
        "Learner": [labels[k] for k in values.index],
        "Experiments": [whole(v) for v in values.n],
        "X̄ (h)": [sig(v) for v in values.hours_mean],
        "s² (h²)": [sig(v) for v in values.hours_var],
        "X̄ decisions": [whole(v) for v in values.decisions_mean],
        "s² decisions": [sig(v) for v in values.decisions_var],
        "Falls": [sig(v) for v in values.falls_mean],
    })


def field_welch_tests(per: dict, tests) -> pd.DataFrame:
    """The 3D learners compared on cumulative simulated time after all runs, seed for seed.

    ``per``: key → :func:`cumulative` of a 3D experiment (indexed by seed); ``tests``: (a, b,
    alternative for μ_a against μ_b, the thesis's statement) tuples. Each pair is compared on
    the experiments both have (experiment k of every condition starts its runs where the
    others' do, so pairing them is valid): ``n`` of them, the difference ``hours`` = a − b with
    Welch's 95% interval ``hours_lo``/``hours_hi``, Welch's ``p_time`` (the alternative given)
    and ``p_decisions``, and the paired t-test's two-sided ``p_paired`` with its interval
    ``paired_lo``/``paired_hi``.
    """
    rows = []
    for a, b, alternative, thesis in tests:
        seeds = stats.common_seeds(per[a].sim_seconds, per[b].sim_seconds)
        x, y = per[a].loc[seeds], per[b].loc[seeds]
        interval = stats.welch_interval(x.sim_seconds / 3600.0, y.sim_seconds / 3600.0)
        pair = stats.paired(x.sim_seconds / 3600.0, y.sim_seconds / 3600.0)
        rows.append({"a": a, "b": b, "alternative": alternative, "n": len(seeds),
                     "hours": interval.diff, "hours_lo": interval.low,
                     "hours_hi": interval.high,
                     "p_time": stats.welch(x.sim_seconds, y.sim_seconds, alternative),
                     "p_decisions": stats.welch(x.decisions, y.decisions, alternative),
                     "p_paired": pair.p, "paired_lo": pair.low, "paired_hi": pair.high,
                     "thesis": thesis})
    return pd.DataFrame(rows)


def field_welch_table(tests: pd.DataFrame, labels: dict) -> pd.DataFrame:
    """The 3D tests for reading: H₁, the experiments compared, the difference and the p-values."""
    return pd.DataFrame({
        "H₁ (H₀: equal means)": [f"μ({labels[a]}) {SIDES[alt]} μ({labels[b]})"
                                 for a, b, alt in zip(tests.a, tests.b, tests.alternative,
                                                      strict=True)],
        "n": [whole(n) for n in tests.n],
        "First − second (h), 95%": [f"{sig(d)} ({sig(lo)} to {sig(hi)})" for d, lo, hi in
                                zip(tests.hours, tests.hours_lo, tests.hours_hi, strict=True)],
        "p, Welch": [p_value(p) for p in tests.p_time],
        "p, paired": [p_value(p) for p in tests.p_paired],
        "p, decisions": [p_value(p) for p in tests.p_decisions],
        "Thesis": list(tests.thesis),
    })


def split_cached(experiments) -> tuple[list, list]:
    """``experiments`` split into those with a cache (a manifest under ``data/``) and the rest."""
    from hrl.engine import store

    have = [e for e in experiments if (store.experiment_dir(e.name) / store.MANIFEST).exists()]
    return have, [e for e in experiments if e not in have]


def load_humanoid(name: str, minimum: int = 2) -> pd.DataFrame:
    """The checked runs of a humanoid experiment, however many of its seeds are finished.

    Every check of :func:`hrl.engine.store.load_runs` but one: the cache may hold fewer
    than the experiment's ``required_seeds`` (but at least ``minimum``), while its later
    seeds are still being run; :func:`humanoid_note` then says so beside the results.
    """
    import dataclasses

    from hrl.engine import store
    from hrl.registry import get
    experiment = get(name)
    return store.load_runs(dataclasses.replace(
        experiment, required_seeds=min(minimum, experiment.seeds)))


def cache_status(name: str) -> str:
    """How experiment or measurement ``name``'s cached seeds stand to the current code.

    "made by the current code", or how they were certified for it (which runs of which seeds
    were rerun exactly, against the cache or against the earlier code), as
    :func:`hrl.engine.store.provenance` says it.
    """
    from hrl.engine import identity, store
    from hrl.registry import get

    job = get(name)
    return store.provenance(store.load_manifest(name), identity.identity(job),
                            "unit" if job.runs is None else "seed")


def cache_brief(names) -> str:
    """In a few words, how the caches ``names`` stand to the current code (the index's column).

    "current code", or "certified" with how: "every seed rerun" or "a sample rerun" (the first
    runs of every seed and one whole, the humanoid's), "as cached" or "as the earlier code
    reruns it" (a cache this machine could not reproduce); several at once are joined.
    """
    from hrl.engine import identity, store
    from hrl.registry import get

    said = []
    for name in names:
        used = store.certifications_used(store.load_manifest(name),
                                         identity.identity(get(name)))
        ways = ["current code"] if used is None else sorted({
            "certified: " + ("a sample rerun" if c.get("runs") else "every seed rerun") + ", "
            + ("as cached" if c.get("against", "cache") == "cache" else
               "as the earlier code reruns it") for c in used})
        said += [way for way in ways if way not in said]
    return "; ".join(said) if said else "–"


def cache_table(names) -> pd.DataFrame:
    """A table for reading: each cache a page shows, its seeds, and how its code stands.

    ``names``: the experiments and measurements, in the order the page shows them.
    """
    from hrl.engine import store
    from hrl.registry import sweeps

    rows, grouped = [], {}
    for name in names:
        sweep = sweeps.sweep_of(name)
        if sweep is not None:  # a sweep's points: one row for all of them
            grouped.setdefault(sweep, []).append(name)
            continue
        seeds = len(store.load_manifest(name)["seeds"])
        rows.append({"Results": label(name), "Experiments (units)": str(seeds),
                     "The code that made them": cache_status(name)})
    for sweep, points in grouped.items():
        s = sweeps.SWEEPS[sweep]
        over = ", ".join(PARAMETERS.get(k.split(".")[-1], k).removesuffix(" (m)")
                         for k, _ in s.grid)
        seeds = sum(len(store.load_manifest(n)["seeds"]) for n in points)
        status = sorted({cache_status(n) for n in points})
        rows.append({"Results": f"{label(s.base)}: {len(points)} points of the sweep over "
                                f"{over}", "Experiments (units)": str(seeds),
                     "The code that made them": "; ".join(status)})
    return pd.DataFrame(rows)


def processor_name(cpu: str | None) -> str:
    """A processor's name as a page prints it: "Intel(R) Xeon(R) Processor" is "Intel Xeon".

    Its model name without (R), (TM), "CPU" or "Processor"; "unknown" where there is none.
    """
    if not cpu:
        return "unknown"
    name = re.sub(r"\((R|TM)\)", "", cpu, flags=re.IGNORECASE)
    name = re.sub(r"\b(CPU|Processor)\b", "", name, flags=re.IGNORECASE)
    return " ".join(name.split()) or cpu


def made_on_counts(manifests: dict[str, dict]) -> pd.DataFrame:
    """How many seeds of each cache were made on each processor, at each level.

    ``manifests``: experiment name → its manifest. One row per experiment, processor (``cpu``:
    the seed's record's, older records the manifest's machine's) and level (``isa``: the
    record's, None where it does not name it), with ``seeds``, the count; in the order given,
    then most seeds first.
    """
    from hrl.engine import store

    rows = []
    for name, manifest in manifests.items():
        counts: dict[tuple, int] = {}
        for record in manifest["seeds"].values():
            made = store.seed_machine(manifest, record)
            key = (made["cpu"], made["isa"])
            counts[key] = counts.get(key, 0) + 1
        for (cpu, isa), n in sorted(counts.items(),
                                    key=lambda c: (-c[1], c[0][0] or "", c[0][1] or "")):
            rows.append({"experiment": name, "cpu": cpu, "isa": isa, "seeds": n})
    frame = pd.DataFrame(rows, columns=["experiment", "cpu", "isa", "seeds"], dtype=object)
    frame["seeds"] = frame.seeds.astype(int)
    return frame.astype({"cpu": object, "isa": object}).where(frame.notna(), None)


def made_on_table(names, labels: dict | None = None) -> pd.DataFrame:
    """A table for reading: each cache's seeds by the processor and level that made them.

    As :func:`made_on_counts` counts them from the seeds' records (the level: the processor's
    instruction-set level, :func:`hrl.engine.store.isa_level`). One row per cache (``labels``
    its names' labels, by default :func:`label`), its seeds in all, and one column per
    processor and level, "–" where none.
    """
    from hrl.engine import store

    labels = labels or {}
    counts = made_on_counts({n: store.load_manifest(n) for n in names})
    where = (counts.groupby(["cpu", "isa"], dropna=False, sort=False).seeds.sum()
             .sort_values(ascending=False, kind="stable"))
    columns = {key: f"{processor_name(key[0])}, "
                    + (key[1] if isinstance(key[1], str) else "level not recorded")
               for key in where.index}
    rows = []
    for name in names:
        mine = counts[counts.experiment == name]
        row = {"Results": labels.get(name, label(name)), "Experiments": whole(mine.seeds.sum())}
        for (cpu, isa), column in columns.items():
            n = mine[(mine.cpu == cpu) & ((mine.isa == isa) if isinstance(isa, str)
                                          else mine.isa.isna())].seeds.sum()
            row[column] = whole(n) if n else "–"
        rows.append(row)
    return pd.DataFrame(rows, columns=["Results", "Experiments", *columns.values()])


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
