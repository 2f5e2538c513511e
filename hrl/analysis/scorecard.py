"""The scorecard: each claim of the thesis, the statistic that tests it on our caches, a verdict.

The claims are data (:data:`CLAIMS`): a paraphrase, the thesis's section and evidence, the
experiments and the per-experiment statistic that measure it, the claimed direction and the
unit. :func:`evaluate` computes one claim's row from the cached results and gives it a verdict
by :func:`hrl.analysis.stats.verdict`; :func:`scorecard` does all of them, :func:`table` prints
them for reading and :func:`counts` tallies the verdicts.

How a verdict follows from the statistics (the page states the same rule):

* a claimed difference between two learners (direction ±1): Welch's two-sided test of the
  difference of their per-experiment means on the seeds both have (:func:`stats.
  unpaired_on_common`), the thesis's own test; the paired test on the same seeds is shown
  beside when the two start every run from the same place (:func:`shared_starts`);
* a claimed change within one learner (run 1 against run 0, late runs against early ones):
  the paired test over its experiments, or, where each experiment gives one yes or no (run 1
  cut or not), the exact McNemar test on the experiments where the two differ;
* a claim about one learner's level (under 200 steps, within a day): the one-sample t-test
  against the thesis's number;
* a claim of no difference (direction 0): the Welch interval and the two one-sided tests
  (TOST) at the margin :data:`MARGIN` × the reference's mean (the second learner's, or the
  thesis's number), the thesis's p-value beside; a claim that a learner is *not slower* uses
  the one-sided half of the TOST (non-inferiority);
* a claim of a size ("40% fewer", "one sixth"): the ratio of means, tested as a − ρ·b against
  0 with the same margin on ρ;
* a claim of the run from which a learner has learned ("after about 20 runs"): the settling
  run of its learning curve, its interval by the bootstrap over experiments, judged as a size
  against the runs that round to the thesis's number (:func:`_settles`);
* a claim that holds for several cases at once ("every learner"): each case tested alone, and
  the verdict of the weakest (an intersection–union test: all must hold, no correction needed);
* an exact identity (eq. A.6): computed without sampling error, so a difference beyond
  rounding is shown (p taken as 0) and none is an equivalence (p taken as 0 for the TOST).
"""

from __future__ import annotations

import dataclasses
import functools
import html
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import optimize
from scipy import stats as sps

from hrl.analysis import ch2, ch4, common, stats, thesis
from hrl.analysis.tables import p_value, sig, whole
from hrl.envs.two_room import TwoRoomConfig
from hrl.registry import get
from hrl.registry.sweeps import FIELD_POSE

#: The equivalence margin: a difference smaller than this share of the reference's mean
#: counts as none. The thesis calls its own 4% difference in steps (4160 against 4340)
#: "almost equal" and its fifth less run time a real, if not significant, advantage (§2.5);
#: a tenth lies between the two.
MARGIN = 0.10

#: The significance level of every verdict.
ALPHA = 0.05

#: Runs whose mean steps at most this count as learned (the book's Table 2.E, "learned after").
LEARNED_STEPS = common.SETTLED_BELOW

#: The share of the 2D world's free field near the doorway (within chapter 4's
#: :data:`hrl.analysis.ch4.NEAR_DOORWAY`): what a uniform spread of sub-goals would put there.
_WORLD = TwoRoomConfig()
UNIFORM_NEAR = ch4.uniform_share(_WORLD, _WORLD.doorway, ch4.NEAR_DOORWAY)

#: The kinds of claim (:attr:`Claim.kind`): the thesis's conclusions, which the headline counts;
#: numbers it prints that we checked; and properties of our own apparatus that it states of its
#: own (our simulator's speed, our robot's stride), which say nothing of its conclusions.
CONCLUSION, ERRATUM, APPARATUS = "conclusion", "erratum", "apparatus"

#: Of the verdicts, the weakest first: for a claim that must hold in every case.
_ORDER = (stats.NOT_TESTABLE, stats.CONTRADICTED, stats.NOT_REPRODUCED, stats.SAME_DIRECTION,
          stats.REPRODUCED)


# --- Where the numbers come from -------------------------------------------------------------

class Source:
    """The cached results a scorecard reads: runs, per-seed arrays and sub-goals, checked.

    The humanoid's experiments are read with :func:`hrl.analysis.common.load_humanoid`
    (however many seeds are finished), the others with :func:`hrl.engine.store.load_runs`.
    Each table is read once. A test may hand :func:`evaluate` another source with the same
    three methods.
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


# --- The claims ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Claim:
    """One claim of the thesis and how our caches test it.

    ``test``: ``"two"`` (condition ``a`` against ``b``, per-experiment ``stat``), ``"within"``
    (in condition ``a``, ``stat`` against ``stat_b`` on the same experiments), ``"one"``
    (``a``'s ``stat`` against the number ``value``), ``"ratio"`` (mean ``a`` / mean ``b`` against
    ``value``), ``"spread"`` (the relative spread of ``a``'s ``stat`` against ``value``),
    ``"settles"`` (the run from which ``a`` has learned, against ``value``,
    :func:`_settles`), ``"all"`` (every one of ``parts`` holds), ``"exact"`` (``compute``
    returns ours and the thesis's number, no sampling), ``"none"`` (nothing of ours can test
    it; ``compute`` returns what we can say).

    ``direction``: +1 claims a > b (or a > value), −1 a < b, 0 no difference; ``one_sided``
    for a claim of no difference only one way (a not above b by more than the margin).

    ``kind``: :data:`CONCLUSION` (a conclusion of the thesis, counted in the headline),
    :data:`ERRATUM` (a number the thesis prints, checked) or :data:`APPARATUS` (a property of
    our own apparatus that the thesis states of its own).

    A claim of a size (``test`` ``"ratio"``, or ``"one"`` with a ``band``): ``value`` is the
    thesis's number, ``band`` the values it stands for (those that round to it, said in
    ``band_why``; for a ratio without one, ``value`` ± :data:`MARGIN`), ``null`` the value of
    no effect (1 for a ratio), judged by :func:`hrl.analysis.stats.size_verdict`.
    """

    key: str
    where: str
    text: str
    thesis: str
    test: str
    ref: str
    section: str
    a: str = ""
    b: str = ""
    stat: Stat | None = None
    stat_b: Stat | None = None
    direction: int = 0
    value: float | None = None
    unit: str = ""
    why_unit: str = ""
    one_sided: bool = False
    parts: tuple = ()
    sample: str = "experiments"
    compute: Callable | None = field(default=None, compare=False)
    kind: str = CONCLUSION
    band: tuple[float, float] | None = None
    band_why: str = ""
    null: float | None = None


def _eq_a6(source: Source):
    """Fig. A.2's two waves: the amplitude of their sum, measured, and eq. A.6's as printed."""
    from hrl.analysis import functions
    (a1, period, ph1, c1), (a2, _, ph2, c2) = thesis.FIG_A_2
    t = np.linspace(0.0, 3 * period, 1501)
    measured = functions.fit_sine(t, functions.sine_sum(t, thesis.FIG_A_2), period)[0]
    printed = functions.sine_sum_as_printed(a1, ph1, a2, ph2)[0]
    measured, printed = (float(abs(v)) if abs(v) > 1e-12 else 0.0 for v in (measured, printed))
    return (measured, printed, f"the sum of Fig. A.2's two waves is a sine of amplitude "
            f"{sig(measured)}; eq. A.6 gives {sig(printed)}")


def _door_used(source: Source):
    from hrl.analysis import ch3
    shares = [100 * ch3.chosen_when_offered(source.runs(n))
              for n in ("2d-option-init", "2d-option-uninit")]
    return (f"the thesis shows one policy map; ours: to-door chosen at {sig(shares[0])}% "
            f"(pre-initialised) and {sig(shares[1])}% (uninitialised) of the decisions where "
            "it was offered, so most of the left room is crossed by moves")


#: Discovery in field position and heading with the 2D world's kernel scaled to the field.
POSE_3D = FIELD_POSE


def _headings(source: Source):
    from hrl.analysis import ch4
    found = source.subgoals("3d-discovery-filter")
    spread = ch4.headings_spread(found) if len(found) else float("nan")
    pose = source.subgoals(POSE_3D)
    same, both = identical_condition(source=source)
    wide = len(source.subgoals("3d-discovery-pose"))
    return (f"the 4D state's sub-goals' headings spread {whole(spread)}° (circular standard "
            f"deviation); with concepts in field position and heading and the kernel scaled "
            f"from the 2D world ({len(pose)} sub-goals) the claim on the thesis's remedy tests "
            f"it; with Table 2.2's kernel that condition made {wide} sub-goals and is the flat "
            f"learner run for run in {same} of the {both} experiments both have")


def _step_length(source: Source) -> pd.Series:
    """Each primitive option's distance along its gait on open ground (m), falls left out."""
    from hrl.engine import store
    from hrl.registry import FIELD3D_FLAT
    options = store.load_runs("field3d-open-ground")
    options = options[(options.variant == FIELD3D_FLAT.env.variant)
                      & ~options.fell.astype(bool)]
    return options.along.astype(float).reset_index(drop=True)


def _settled(key, where, text, a, runs, ref, section, thesis_text="") -> Claim:
    """A claim that learner ``a`` has learned after about ``runs`` runs (:func:`_settles`)."""
    return Claim(key, where, text, thesis_text, "settles", ref, section, a=a, value=runs,
                 band=(runs - 5, runs + 5), band_why=f"the runs that round to {runs}",
                 unit="runs", why_unit=_SETTLED_WHY)


def _two(key, where, text, thesis_text, a, b, direction, ref, section, stat=CUM_STEPS,
         unit="primitive steps", why="", **kw) -> Claim:
    return Claim(key, where, text, thesis_text, "two", ref, section, a=a, b=b, stat=stat,
                 direction=direction, unit=unit, why_unit=why, **kw)


_SETTLED_WHY = (f"the run from which every {common.SETTLED_WINDOW}-run mean of the learning "
                f"curve is at most {whole(common.SETTLED_BELOW)} steps, Table 2.E's rule")
_STEPS_WHY = "the unit of learning speed; one decision of an option spans several steps"
_TIME_WHY = "what a humanoid's run costs; one decision lasts from 2 s to minutes"
_COST_WHY = "computation per step, the thesis's second measure (§1.5)"

_LEARNERS_2D = ("2d-flat-wa", "2d-flat-lwr", "2d-option-init", "2d-option-uninit",
                "2d-discovery-filter", "2d-discovery-nofilter")
_LEARNERS_3D = ("3d-flat", "3d-option-uninit", "3d-discovery-filter")

CLAIMS: tuple[Claim, ...] = (
    # §2.5
    Claim("learned-2d", "§2.5", "After about 20 runs the flat learner, WA or LWR, reaches the "
          "goal quickly and reliably",
          f"Fig. 2.3, about {thesis.LEARNED_AFTER_RUNS} runs; no test", "all", "tab-2-e",
          "2", unit="runs", why_unit=_SETTLED_WHY, parts=tuple(
              _settled(f"learned-2d-{m}", "§2.5", m.upper(), f"2d-flat-{m}",
                       thesis.LEARNED_AFTER_RUNS, "tab-2-e", "2") for m in ("wa", "lwr"))),
    Claim("run0", "§2.5", "Run 0 takes under 200 steps on average",
          f"under {whole(thesis.RUN0_UNDER)} (Fig. 2.3); no test", "one", "ch2-run0", "2",
          a="2d-flat-wa", stat=window(0, 1), direction=-1, value=thesis.RUN0_UNDER,
          unit="primitive steps", why_unit="run 0 is the same random walk for WA and LWR"),
    Claim("run1-rise", "§2.5", "From run 0 to run 1 the mean steps rise steeply",
          "Fig. 2.3: under 200, then about 600; no test", "within", "fig-2-3", "2",
          a="2d-flat-wa", stat=window(1, 2), stat_b=window(0, 1), direction=+1,
          unit="primitive steps", why_unit="the same experiments, paired"),
    Claim("run1-level", "§2.5", "Run 1 takes about 600 steps on average",
          f"about {whole(thesis.RUN1_ABOUT)} (Fig. 2.3); no test", "one", "fig-2-3", "2",
          a="2d-flat-wa", stat=window(1, 2), direction=0, value=thesis.RUN1_ABOUT,
          unit="primitive steps", band=(thesis.RUN1_ABOUT - 50, thesis.RUN1_ABOUT + 50),
          band_why="550 to 650, the means that round to 600", null=thesis.RUN0_UNDER),
    Claim("run1-stuck", "§2.5", "Run 1 fails in many experiments: the policy learned from "
          "run 0 leads the agent astray (Fig. 2.8)", "Fig. 2.8, one example; no count",
          "within", "fig-2-8", "2", a="2d-flat-wa", stat=cut(1, 2), stat_b=cut(0, 1),
          direction=+1, unit="% of runs cut", why_unit="the same experiments, paired"),
    _two("online", "§2.5", "Learning during the run, instead of from the stack after a "
         "rewarded run, would let the agent escape the trap of run 1",
         "a suggestion; not run", "2d-flat-wa-replay-online", "2d-flat-wa", -1, "ch2-gap",
         "2", stat=window(1, 2), why="run 1 is where the thesis sees the trap"),
    _two("wa-lwr-steps", "§2.5, ch. 5", "WA and LWR learn equally fast",
         f"Welch, two-sided: p = {p_value(thesis.WELCH_2_5['steps'][1])} (Table 2.3a)",
         "2d-flat-wa", "2d-flat-lwr", 0, "tab-2-d", "2", why=_STEPS_WHY),
    _two("wa-lwr-time", "§2.5", "WA's total run time is shorter than LWR's (by about a "
         "fifth, not significantly)",
         f"Welch, H₁ μ_WA < μ_LWR: p = {p_value(thesis.WELCH_2_5['seconds'][1])} (Table 2.3b)",
         "2d-flat-wa", "2d-flat-lwr", -1, "tab-2-d", "2", stat=CUM_SECONDS, unit="seconds",
         why=_COST_WHY + ", summed over the runs"),
    _two("wa-lwr-step-time", "§2.5, ch. 5", "WA costs less time per step than LWR",
         f"Welch, H₁ μ_WA < μ_LWR: p = {p_value(thesis.WELCH_2_5['seconds_per_step'][1])} "
         "(Table 2.3c)", "2d-flat-wa", "2d-flat-lwr", -1, "tab-2-d", "2",
         stat=SECONDS_PER_STEP, unit="µs per primitive step", why=_COST_WHY),
    Claim("table-2-3c", "Table 2.3c", "Run time per step varies between experiments as much "
          "as Table 2.3c's variances say", "s² = 3.05·10⁻⁴ s² for WA, a standard deviation "
          "of 0.77 of the mean; §2.5's p = 2.2·10⁻¹¹ does not follow from them",
          "spread", "tab-c-b", "C", a="2d-flat-wa", stat=SECONDS_PER_STEP, direction=0,
          value=float(np.sqrt(thesis.TABLE_2_3["seconds_per_step"]["wa"][1])
                      / thesis.TABLE_2_3["seconds_per_step"]["wa"][0]),
          unit="standard deviation / mean", why_unit="machine-independent: our machine and "
          "implementation differ from the thesis's", kind=ERRATUM),
    Claim("learned-3d", "§2.5", "On the humanoid, too, the time to the goal falls clearly "
          "over the 100 runs", "Fig. 2.7, 'a clear downwards trend'; no test", "within",
          "fig-2-7", "2", a="3d-flat", stat=window(90, None, "sim_seconds", "simulated seconds"),
          stat_b=window(0, 10, "sim_seconds", "simulated seconds"), direction=-1,
          unit="simulated seconds", why_unit=_TIME_WHY),
    # §3.5
    _two("flat-init", "§3.5, ch. 5", "The pre-initialised to-door option learns faster than "
         "the flat learner", f"Welch, H₁ μ_flat > μ_init: p = {p_value(thesis.WELCH_3_5[0][3])}"
         " (Table 3.3)", "2d-flat-wa", "2d-option-init", +1, "tab-3-a", "3", why=_STEPS_WHY),
    _two("flat-uninit", "§3.5, ch. 5", "So does the uninitialised option: a sub-goal without "
         "its policy already helps", "Welch, H₁ μ_flat > μ_uninit: p = "
         f"{p_value(thesis.WELCH_3_5[1][3])} (Table 3.3)", "2d-flat-wa", "2d-option-uninit",
         +1, "tab-3-a", "3", why=_STEPS_WHY),
    _two("init-uninit", "§3.5", "The pre-initialised option learns faster than the "
         "uninitialised one", "Welch, H₁ μ_init < μ_uninit: p = "
         f"{p_value(thesis.WELCH_3_5[2][3])} (Table 3.3)", "2d-option-init",
         "2d-option-uninit", -1, "tab-3-a", "3", why=_STEPS_WHY),
    Claim("init-early", "§3.5", "With the pre-initialised option the first runs take about "
          "40% fewer steps", f"about {whole(100 * thesis.FIRST_RUNS_FEWER)}% fewer (Fig. 3.2);"
          " no test", "ratio", "fig-3-2", "3", a="2d-option-init", b="2d-flat-wa",
          stat=window(0, 5), value=1 - thesis.FIRST_RUNS_FEWER, unit="primitive steps",
          why_unit=_STEPS_WHY, band=(0.55, 0.65), null=1.0,
          band_why="35% to 45% fewer, the shares that round to 40%"),
    _settled("init-learned", "§3.5", "With the pre-initialised option a good policy is "
             "learned after about 10 runs", "2d-option-init", thesis.INIT_LEARNED_AFTER_RUNS,
             "fig-3-2", "3", f"about {thesis.INIT_LEARNED_AFTER_RUNS} runs (Fig. 3.2); no "
             "test"),
    _two("init-stuck", "§3.5", "After the first runs the agent with the pre-initialised "
         "option hardly gets stuck any more", "Fig. 3.2, fewer fluctuations; no test",
         "2d-option-init", "2d-flat-wa", -1, "fig-3-2", "3", stat=cut(10, None),
         unit="% of runs cut", why="a stuck run is cut at 1000 steps"),
    Claim("door-used", "§3.5", "The gain comes from choosing to-door in the left room",
          "Figs. 3.4 and 3.5, one experiment each", "none", "fig-3-4", "3",
          compute=_door_used),
    _two("3d-option", "§3.5", "On the humanoid the to-door option also learns faster than "
         "the flat learner", "'almost 3 hours faster'; no test", "3d-flat",
         "3d-option-uninit", +1, "tab-3-b", "3", stat=CUM_HOURS, unit="simulated hours",
         why=_TIME_WHY),
    Claim("3d-option-size", "§3.5", "On the humanoid the to-door option saves about one "
          "sixth of the flat learner's time",
          "about 3 h of about 18 h; no test", "ratio", "tab-3-b", "3", a="3d-option-uninit",
          b="3d-flat", stat=CUM_HOURS, value=1 - thesis.SAVED_3D_SHARE_ABOUT,
          unit="simulated hours", why_unit=_TIME_WHY + "; a share, since our gait's shorter "
          "steps lengthen every run", band=(1 - 1 / 5.5, 1 - 1 / 6.5), null=1.0,
          band_why="a saving between 1/6.5 and 1/5.5, nearer one sixth than one fifth or "
          "one seventh"),
    # §4.5
    Claim("doorway", "§4.5", "The sub-goals that discovery finds (with the filter) lie "
          "close to the doorway, the to-door option's goal", "Fig. 4.5; no count", "one",
          "tab-4-a", "4",
          a="2d-discovery-filter", stat=Stat("near_doorway", "% of an experiment's "
                                             f"sub-goals within {whole(ch4.NEAR_DOORWAY)} m of "
                                             "the doorway"),
          direction=+1, value=100 * UNIFORM_NEAR, unit="% of sub-goals",
          why_unit=f"'close': within {whole(ch4.NEAR_DOORWAY)} m of the doorway's centre, "
          "chapter 4's radius; held if more of them lie there than a uniform spread over the "
          f"free field would put there ({100 * UNIFORM_NEAR:.1f}%, the disc's share of it)"),
    _two("filter-closer", "§4.5", "With the filter the sub-goals lie closer round the doorway "
         "than without", "Figs. 4.5 and 4.6; no count", "2d-discovery-filter",
         "2d-discovery-nofilter", +1, "tab-4-a", "4",
         stat=Stat("near_doorway", f"% of an experiment's sub-goals within "
                   f"{whole(ch4.NEAR_DOORWAY)} m of the doorway"), unit="% of sub-goals",
         why="experiments without sub-goals left out"),
    _two("nofilter-flat", "§4.5, ch. 5", "Without the filter discovery learns slower than "
         "the flat learner (premature sub-goals hurt)", "Welch, H₁ μ_flat < μ_nofilter: p = "
         f"{p_value(thesis.WELCH_4_5[1][3])} (Table 4.2)", "2d-flat-wa",
         "2d-discovery-nofilter", -1, "tab-4-b", "4", why=_STEPS_WHY),
    _two("filter-nofilter", "§4.5", "With the filter discovery learns faster than without",
         f"Welch, H₁ μ_filter < μ_nofilter: p = {p_value(thesis.WELCH_4_5[2][3])} "
         "(Table 4.2)", "2d-discovery-filter", "2d-discovery-nofilter", -1, "tab-4-b", "4",
         why=_STEPS_WHY),
    _two("filter-flat", "§4.5, ch. 5", "With the filter discovery seems faster than the flat "
         "learner, not significantly", f"Welch, H₁ μ_flat > μ_filter: p = "
         f"{p_value(thesis.WELCH_4_5[0][3])} (Table 4.2)", "2d-flat-wa",
         "2d-discovery-filter", +1, "tab-4-b", "4", why=_STEPS_WHY),
    _two("3d-level", "§4.5", "On the humanoid, discovery does nearly as well as the flat "
         "learner until run 50", "Figs. 4.7 and 4.8; no test", "3d-discovery-filter",
         "3d-flat", 0, "tab-4-d", "4",
         stat=window(0, thesis.DISCOVERY_3D_LEVEL_UNTIL_RUN, "sim_seconds", "simulated seconds"),
         unit="simulated seconds", why=_TIME_WHY),
    _two("3d-later", "§4.5", "On the humanoid, discovery does worse than the flat learner "
         "after run 50", "Figs. 4.7 and 4.8; no test",
         "3d-discovery-filter", "3d-flat", +1, "tab-4-d", "4",
         stat=window(thesis.DISCOVERY_3D_LEVEL_UNTIL_RUN, None, "sim_seconds", "simulated seconds"),
         unit="simulated seconds", why=_TIME_WHY),
    _two("3d-discovery", "§4.5", "After 100 runs the humanoid's discovery and flat learner "
         "do not differ significantly", "'not significant'; no p-value printed",
         "3d-discovery-filter", "3d-flat", 0, "tab-4-d", "4", stat=CUM_HOURS,
         unit="simulated hours", why=_TIME_WHY),
    Claim("3d-headings", "§4.5", "The humanoid's sub-goals fix headings far from the robot's, "
          "which is why they do not help", "an explanation; not tested", "none", "fig-4-9",
          "4", compute=_headings),
    _two("3d-pose", "§4.5, ch. 6", "Sub-goals in field position and heading would help the "
         "humanoid (the thesis's proposed remedy)", "a proposal; not run", "3d-flat", POSE_3D,
         +1, "tab-4-d", "4", stat=CUM_HOURS, unit="simulated hours",
         why=_TIME_WHY + "; the kernel is the 2D world's scaled to the field (h = "
         f"{get(FIELD_POSE).discovery.h:g} m), fixed before any of its experiments ran"),
    # chapter 5
    Claim("all-learn", "ch. 5", "Every learner cuts its time to the goal significantly within "
          "100 runs", "Figs. 2.3–4.8; no test", "all", "tab-2-e", "2", direction=-1,
          unit="primitive steps (2D), simulated seconds (humanoid)", why_unit=(
              "runs 90–99 against runs 0–9 of the same experiments, paired"),
          parts=tuple(
              Claim(f"all-learn-{n}", "ch. 5", common.label(n), "", "within", "", "",
                    a=n, stat=window(90, None, *(("sim_seconds", "simulated seconds")
                                                 if n.startswith("3d-") else ())),
                    stat_b=window(0, 10, *(("sim_seconds", "simulated seconds")
                                           if n.startswith("3d-") else ())), direction=-1,
                    unit="simulated seconds" if n.startswith("3d-") else "primitive steps")
              for n in (*_LEARNERS_2D, *_LEARNERS_3D))),
    Claim("3d-day", "ch. 5", "On the humanoid a reliable policy is learned within a day",
          "'within a day' (100 runs); no test", "one", "fig-2-7", "2", a="3d-flat",
          stat=CUM_HOURS, direction=-1, value=24.0, unit="simulated hours",
          why_unit="the thesis's simulator runs in real time"),
    Claim("knowledge", "ch. 5", "The more the designer gives, the fewer trials: "
          "pre-initialised option, then uninitialised option, then discovery, then flat",
          "chapters 3 and 4's tests", "all", "tab-4-b", "4", direction=-1,
          unit="primitive steps", why_unit=_STEPS_WHY, parts=(
              _two("k1", "", "pre-initialised < uninitialised", "", "2d-option-init",
                   "2d-option-uninit", -1, "", ""),
              _two("k2", "", "uninitialised < discovery", "", "2d-option-uninit",
                   "2d-discovery-filter", -1, "", ""),
              _two("k3", "", "discovery < flat", "", "2d-discovery-filter", "2d-flat-wa", -1,
                   "", ""))),
    _two("discovery-not-slower", "ch. 5", "Good sub-goal discovery does not increase "
         "learning time", "Table 4.2: 3860 against 4160 steps (p = 0.33)",
         "2d-discovery-filter", "2d-flat-wa", 0, "tab-4-b", "4", why=_STEPS_WHY,
         one_sided=True),
    Claim("real-time", "ch. 5", "The methods run in real time in a realistic environment",
          "on the league's real-time simulator; no measure", "all", "tab-2-g", "2",
          direction=+1, unit="simulated seconds per computing second",
          why_unit="above 1: faster than real time, physics and learning together",
          parts=tuple(Claim(f"real-time-{n}", "ch. 5", common.label(n), "", "one", "", "",
                            a=n, stat=REAL_TIME, direction=+1, value=1.0)
                      for n in _LEARNERS_3D), kind=APPARATUS),
    # §1.3.4 and §2.3.2, Appendix A
    Claim("step-length", "§1.3.4, §2.3.2", "One primitive option (2 s of a gait) moves the "
          "robot about half a metre", f"about {thesis.OPTION_DISTANCE_ABOUT:g} m; not "
          "measured", "one", "ch2-3d", "2", a="field3d-open-ground", direction=0,
          stat=Stat("cumulative", "distance one option carries the robot along its gait"),
          sample="options",
          value=thesis.OPTION_DISTANCE_ABOUT, unit="m per option",
          why_unit="options on open ground that did not fall", compute=_step_length,
          kind=APPARATUS),
    Claim("eq-a-6", "App. A", "Two sines of one period add up to a sine of amplitude "
          "2√(A₁² + A₂²)·cos((φ₁ − φ₂)/2) (eq. A.6)", "Fig. A.2 'shows' it", "exact",
          "tab-a-a", "A", direction=0, unit="amplitude", compute=_eq_a6, kind=ERRATUM),
)


# --- Evaluating one claim --------------------------------------------------------------------

@dataclass(frozen=True)
class Result:
    """One claim's row: our statistic, its interval, the test and the verdict.

    ``diff`` is ours minus the claim's reference (a − b, a − value, or the ratio minus ρ);
    ``low``/``high`` its 95% interval; ``p`` the two-sided p-value of a difference, ``tost_p``
    the equivalence (or non-inferiority) p-value, ``paired`` the paired test where valid, and
    ``seeds`` how many experiments stand behind each side.

    A size claim's ``p`` tests no effect (None without a null), ``p_beyond`` our value lying
    outside the claim's band, and ``size`` says what the interval shows
    (:func:`hrl.analysis.stats.size_verdict`). In a scorecard (:func:`scorecard`) ``p_holm``,
    ``tost_holm`` and ``beyond_holm`` are those p-values adjusted by Holm's rule over every
    conclusion's tests (:func:`adjust`), ``verdict`` follows from the adjusted ones and
    ``raw_verdict`` from the unadjusted; outside a scorecard they are None and ``verdict``
    is the unadjusted one.
    """

    claim: Claim
    verdict: str
    ours: str
    p: float | None = None
    diff: float | None = None
    tost_p: float | None = None
    low: float | None = None
    high: float | None = None
    paired: stats.Paired | None = None
    seeds: str = ""
    margin: float | None = None
    parts: tuple = ()
    p_beyond: float | None = None
    size: str = ""
    p_holm: float | None = None
    tost_holm: float | None = None
    beyond_holm: float | None = None
    raw_verdict: str = ""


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


def _num(x: float, unit: str = "") -> str:
    """A number of a row in its unit: counts and seconds whole from 100 on, shares to 2 figures."""
    if unit.startswith("standard deviation"):
        text = sig(x, 2)
    elif unit.startswith("m ") or unit.startswith("%"):
        text = f"{x:.2f}" if unit.startswith("m ") else f"{x:.1f}"
    elif unit in ("primitive steps", "seconds", "simulated seconds") and abs(x) >= 100:
        text = whole(x)
    else:
        text = sig(x)
    return text.replace("-", "−")


def _interval(low, high, unit) -> str:
    return f"{_num(low, unit)} to {_num(high, unit)}"


def _pick(results):
    """The weakest of several results (the first of :data:`_ORDER`, then the largest p)."""
    return min(results, key=lambda r: (_ORDER.index(r.verdict),
                                       -(r.p if r.p is not None else 1.0)))


def _mean_interval(x: np.ndarray) -> tuple[float, float, float]:
    """The mean of ``x``, its standard error, and the t quantile of its 95% interval."""
    n = len(x)
    return float(x.mean()), float(x.std(ddof=1) / np.sqrt(n)), float(sps.t.ppf(0.975, n - 1))


def _one(claim: Claim, x: np.ndarray, value: float) -> Result:
    n = len(x)
    mean, se, q = _mean_interval(x)
    diff = mean - value
    p = float(2 * sps.t.sf(abs(diff) / se, n - 1)) if se > 0 else float(diff == 0) * 1.0
    tost_p = margin = None
    if claim.direction == 0:
        margin = MARGIN * abs(value)
        tost_p = max(float(sps.t.sf((diff + margin) / se, n - 1)),
                     float(sps.t.cdf((diff - margin) / se, n - 1)))
    u = claim.unit
    ours = (f"{_num(mean, u)} (95%: {_interval(mean - q * se, mean + q * se, u)}) against "
            f"{_num(value, u)}; t-test p = {p_value(p)}")
    if tost_p is not None:
        ours += f"; equivalence within ±{_num(margin, u)}: p = {p_value(tost_p)}"
    return Result(claim, stats.verdict(claim.direction, p, diff, tost_p, ALPHA), ours, p, diff,
                  tost_p, diff - q * se, diff + q * se, seeds=f"{n}", margin=margin)


def _ratio_interval(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """The 95% interval of mean(a) / mean(b): the ρ for which Welch's interval of a − ρb holds 0.

    Fieller's construction with Welch's standard error; NaN where a bound does not exist.
    """
    r = a.mean() / b.mean()

    def bound(rho, side):
        w = stats.welch_interval(a, rho * b)
        return w.low if side == "low" else w.high

    out = []
    for side, lo, hi in (("low", r * 1e-3, r), ("high", r, r * 1e3)):
        try:
            out.append(float(optimize.brentq(bound, lo, hi, args=(side,))))
        except ValueError:
            out.append(float("nan"))
    return out[0], out[1]


def band(claim: Claim) -> tuple[float, float]:
    """The values a size claim's number stands for: its ``band``, else ``value`` ± MARGIN."""
    if claim.band is not None:
        return claim.band
    return (float(claim.value) * (1 - MARGIN), float(claim.value) * (1 + MARGIN))


def _size(claim: Claim, x: np.ndarray, y: np.ndarray | None = None, seeds: str = "") -> Result:
    """A claim of a size: our 95% interval against the band of the thesis's number.

    With ``y``, the size is mean(x)/mean(y) with Fieller's interval, no effect is a ratio of 1
    (Welch's test of x against y); without, it is mean(x) with the t interval, no effect is
    ``claim.null`` (one-sample t-test).
    """
    low, high = band(claim)
    u = claim.unit
    if y is not None:
        ours = float(x.mean() / y.mean())
        lo, hi = _ratio_interval(x, y)
        null = 1.0 if claim.null is None else float(claim.null)
        # a claimed ratio of no effect (1) has no null of its own to exclude
        p_null = None if null == float(claim.value) else stats.welch_interval(x, null * y).p
        shown = (f"ratio {sig(ours)} (95%: {sig(lo)} to {sig(hi)}) against {sig(claim.value)}"
                 f" ({sig(low)} to {sig(high)}: {claim.band_why or 'within the margin'})")
        null_text = f"a ratio of {sig(null)}, no effect"
    else:
        ours, se, q = _mean_interval(x)
        lo, hi = ours - q * se, ours + q * se
        p_null = (None if claim.null is None else
                  float(sps.ttest_1samp(x, float(claim.null)).pvalue))
        shown = (f"{_num(ours, u)} (95%: {_interval(lo, hi, u)}) against {_num(claim.value, u)}"
                 f" ({claim.band_why or 'within the margin'})")
        null_text = "" if claim.null is None else f"{_num(claim.null, u)}"
        seeds = f"{len(x)}"
    p_beyond = stats.beyond_band(x, low, high, y)
    verdict, size = stats.size_verdict(p_null, p_beyond, ALPHA)
    if size == stats.BEYOND:
        reach = "lies wholly beyond those values"
    elif p_null is None:
        reach = "reaches those values"
    else:
        held = "excludes" if size == stats.CONSISTENT else "also holds"
        reach = f"reaches those values and {held} {null_text}"
    ours_text = f"{shown}; the interval {reach}"
    tests = [f"beyond them: p = {p_value(p_beyond)}"]
    if p_null is not None:
        tests.append(f"against {null_text}: p = {p_value(p_null)}")
    ours_text += f" ({'; '.join(tests)})"
    value = float(claim.value)
    return Result(claim, verdict, ours_text, p_null, ours - value, None, lo - value, hi - value,
                  seeds=seeds, p_beyond=p_beyond, size=size)


#: How many times :func:`_settles` draws the experiments again, and the seed of its draws.
BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED = 10_000, 0


def _settles(claim: Claim, source: Source) -> Result:
    """A claim of the run from which a learner has learned ("after about 20 runs").

    Ours is the settling run of the learning curve (:func:`hrl.analysis.common.settled_run`,
    the book's Table 2.E), its 95% interval the percentile interval of the settling runs of
    :data:`BOOTSTRAP_RESAMPLES` curves of experiments drawn again with replacement
    (:func:`hrl.analysis.common.settled_run_bootstrap`), "never" counted as later than any run.
    The band is the runs that round to the thesis's number; no effect is a curve that never
    settles. Judged by :func:`hrl.analysis.stats.size_verdict` on the bootstrap p-values.
    """
    runs = source.runs(claim.a)
    steps = runs.pivot(index="seed", columns="run", values="steps").sort_index(axis=1)
    settled = common.learned_after(runs)
    reps = common.settled_run_bootstrap(steps.to_numpy(), BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED)
    lo, hi = (float(q) for q in np.quantile(reps, [0.025, 0.975], method="inverted_cdf"))
    low, high = band(claim)
    p_never = stats.bootstrap_share(reps, np.inf)
    p_beyond = stats.bootstrap_outside(reps, low, high)
    verdict, size = stats.size_verdict(p_never, p_beyond, ALPHA)

    def run(x):
        return "never" if not np.isfinite(x) else f"run {whole(x)}"

    reach = ("lies wholly beyond those runs" if size == stats.BEYOND else
             "reaches those runs and " + ("excludes" if size == stats.CONSISTENT
                                          else "also holds") + " never settling")
    ours = (f"{'never settles' if settled is None else f'settles from run {settled}'} (95%, "
            f"bootstrap over the experiments: {run(lo)} to {run(hi)}) against about run "
            f"{whole(claim.value)} ({whole(low)} to {whole(high)}: {claim.band_why}); the "
            f"interval {reach} (beyond them: p = {p_value(p_beyond)}; against never settling: "
            f"p = {p_value(p_never)})")
    value = float(claim.value)
    ours_value = np.inf if settled is None else float(settled)
    return Result(claim, verdict, ours, p_never, ours_value - value, None, lo - value,
                  hi - value, seeds=f"{len(steps)}", p_beyond=p_beyond, size=size)


def _seed_text(n: int, a: pd.Series, b: pd.Series) -> str:
    return f"{n}" if len(a) == len(b) == n else f"{n} common (of {len(a)} and {len(b)})"


def _two_result(claim: Claim, a: pd.Series, b: pd.Series, source: Source | None) -> Result:
    seeds = stats.common_seeds(a, b)
    w = stats.unpaired_on_common(a, b)
    tost_p = margin = None
    u = claim.unit
    if claim.direction == 0:
        x, y = a[seeds].to_numpy(), b[seeds].to_numpy()
        margin = MARGIN * abs(float(y.mean()))
        eq = stats.tost_welch(x, y, margin)
        tost_p = eq.p_upper if claim.one_sided else eq.p
    pair = None
    if source is not None and shared_starts(claim.a, claim.b, seeds, source):
        pair = stats.paired(a, b)
    ours = (f"{_num(w.diff, u)} (95%: {_interval(w.low, w.high, u)}); Welch p = "
            f"{p_value(w.p)}")
    if tost_p is not None:
        ours += (f"; {'not above' if claim.one_sided else 'equivalence within'} "
                 f"±{_num(margin, u)}: p = {p_value(tost_p)}")
    if pair is not None:
        ours += f"; paired: p = {p_value(pair.p)}"
    if source is not None and claim.stat == CUM_STEPS:
        da, db = (per_seed(CUM_DECISIONS, n, source) for n in (claim.a, claim.b))
        if not (da.equals(a) and db.equals(b)):  # a learner with options: decisions differ
            ours += (f"; in decisions (not a unit of learning speed): Welch p = "
                     f"{p_value(stats.unpaired_on_common(da, db).p)}")
    return Result(claim, stats.verdict(claim.direction, w.p, w.diff, tost_p, ALPHA), ours,
                  w.p, w.diff, tost_p, w.low, w.high, pair, _seed_text(len(seeds), a, b),
                  margin)


def _yes_or_no(stat: Stat) -> bool:
    """Whether ``stat`` is one yes-or-no outcome per experiment (one run, cut or not)."""
    return stat.kind == "cut" and stat.stop is not None and stat.stop - stat.start == 1


def _within(claim: Claim, source: Source) -> Result:
    a, b = per_seed(claim.stat, claim.a, source), per_seed(claim.stat_b, claim.a, source)
    u = claim.unit
    if _yes_or_no(claim.stat) and _yes_or_no(claim.stat_b):   # the exact test for pairs of yes/no
        m = stats.mcnemar(a > 0, b > 0)
        first, second = (f"run {s.start}" for s in (claim.stat, claim.stat_b))
        ours = (f"{_num(100 * m.diff, u)} ({m.a_only} experiments with {first} cut and "
                f"{second} not, {m.b_only} the other way); exact McNemar p = {p_value(m.p)}")
        return Result(claim, stats.verdict(claim.direction, m.p, m.diff, None, ALPHA), ours,
                      m.p, 100 * m.diff, seeds=f"{m.n}")
    pair = stats.paired(a, b)
    ours = (f"{_num(pair.diff, u)} (95%: {_interval(pair.low, pair.high, u)}); paired "
            f"p = {p_value(pair.p)}")
    return Result(claim, stats.verdict(claim.direction, pair.p, pair.diff, None, ALPHA), ours,
                  pair.p, pair.diff, None, pair.low, pair.high, pair, f"{pair.n}")


def _spread(claim: Claim, source: Source) -> Result:
    x = per_seed(claim.stat, claim.a, source).to_numpy()
    n, mean, s = len(x), float(x.mean()), float(x.std(ddof=1))
    cv, cv0 = s / mean, float(claim.value)

    def chi(c):  # the statistic of H0: s.d. = c · mean
        return (n - 1) * s**2 / (c * mean) ** 2

    p = float(min(1.0, 2 * min(sps.chi2.cdf(chi(cv0), n - 1), sps.chi2.sf(chi(cv0), n - 1))))
    tost_p = max(float(sps.chi2.sf(chi(cv0 * (1 - MARGIN)), n - 1)),
                 float(sps.chi2.cdf(chi(cv0 * (1 + MARGIN)), n - 1)))
    lo = cv * np.sqrt((n - 1) / sps.chi2.ppf(0.975, n - 1))
    hi = cv * np.sqrt((n - 1) / sps.chi2.ppf(0.025, n - 1))
    printed_p = ch2.printed_welch("seconds_per_step")[2]
    ours = (f"{sig(cv, 2)} (95%: {sig(lo, 2)} to {sig(hi, 2)}) against {sig(cv0, 2)}; "
            f"χ² test p = {p_value(p)}. The printed variances give §2.5's test p = "
            f"{p_value(printed_p)}")
    return Result(claim, stats.verdict(0, p, cv - cv0, tost_p, ALPHA), ours, p, cv - cv0,
                  tost_p, lo - cv0, hi - cv0, seeds=f"{n}", margin=MARGIN * cv0)


def _exact(claim: Claim, source: Source) -> Result:
    ours_value, printed, text = claim.compute(source)
    diff = ours_value - printed
    shown = abs(diff) > 1e-9  # beyond rounding
    p, tost_p = (0.0, 1.0) if shown else (1.0, 0.0)
    return Result(claim, stats.verdict(0, p, diff, tost_p, ALPHA), f"{text} (exact)", p, diff,
                  tost_p, diff, diff)


def evaluate(claim: Claim, source: Source | None = None) -> Result:
    """``claim``'s row computed from the cached results in ``source`` (the checked caches).

    A claim that cannot be computed raises a ValueError that names it.
    """
    source = Source() if source is None else source
    try:
        return _evaluate(claim, source)
    except (ValueError, ZeroDivisionError, KeyError) as e:
        if str(e).startswith("claim "):
            raise
        raise ValueError(f"claim {claim.key!r} ({claim.where}) cannot be computed: {e}") from e


def _evaluate(claim: Claim, source: Source) -> Result:
    if claim.test == "none":
        return Result(claim, stats.NOT_TESTABLE, claim.compute(source))
    if claim.test == "exact":
        return _exact(claim, source)
    if claim.test == "within":
        return _within(claim, source)
    if claim.test == "spread":
        return _spread(claim, source)
    if claim.test == "settles":
        return _settles(claim, source)
    if claim.test == "one":
        x = (claim.compute(source) if claim.compute is not None
             else per_seed(claim.stat, claim.a, source))
        if claim.band is not None:
            return _size(claim, np.asarray(x, dtype=float))
        return _one(claim, np.asarray(x, dtype=float), float(claim.value))
    if claim.test == "two":
        return _two_result(claim, per_seed(claim.stat, claim.a, source),
                           per_seed(claim.stat, claim.b, source), source)
    if claim.test == "ratio":
        a, b = per_seed(claim.stat, claim.a, source), per_seed(claim.stat, claim.b, source)
        seeds = stats.common_seeds(a, b)
        return _size(claim, a[seeds].to_numpy(), b[seeds].to_numpy(), _seed_text(len(seeds), a, b))
    if claim.test == "all":
        parts = tuple(evaluate(part, source) for part in claim.parts)
        weakest = _pick(parts)
        return dataclasses.replace(weakest, claim=claim, parts=parts, p=claim_p(parts),
                                   tost_p=None, p_beyond=None)
    raise ValueError(f"unknown test {claim.test!r} of claim {claim.key!r}")


def scorecard(source: Source | None = None, claims=CLAIMS) -> list[Result]:
    """Every claim's row, computed from the cached results, the conclusions' adjusted by Holm."""
    source = Source() if source is None else source
    return adjust([evaluate(c, source) for c in claims])


# --- Many claims at once: Holm's rule --------------------------------------------------------

def claim_p(parts) -> float | None:
    """The p-value of a claim that must hold in several cases, from its cases' results.

    The intersection–union test's: the largest of the cases' p-values, below α only when every
    case is. Where a case contradicts the claim, the union's instead (a contradiction in any
    case): the smallest of the contradicting cases' p-values (a size's of lying beyond its
    band) times the number of cases (Bonferroni), at most 1. None where a case has no p-value.
    """
    ps = [r.p for r in parts]
    if not ps or any(p is None for p in ps):
        return None
    against = [r.p_beyond if r.p_beyond is not None else r.p
               for r in parts if r.verdict == stats.CONTRADICTED]
    if against:
        return min(1.0, len(parts) * min(against))
    return max(ps)


def _leaves(results):
    """The conclusions' results, each a member of Holm's family (a claim of cases once)."""
    return [r for r in results if r.claim.kind == CONCLUSION]


def _tests(r: Result) -> list[tuple[str, float]]:
    """The p-values a result's verdict rests on, each with the field its adjusted value fills."""
    if r.verdict == stats.NOT_TESTABLE:
        return []
    return [(name, p) for name, p in (("p_holm", r.p), ("tost_holm", r.tost_p),
                                      ("beyond_holm", r.p_beyond)) if p is not None]


def _decided(r: Result) -> Result:
    """``r`` with its verdict (and a size's word) from its adjusted p-values.

    A claim of several cases keeps its verdict where its adjusted p is below α; otherwise a
    reproduced one goes the claim's way without being significant, and a contradicted one is
    not reproduced.
    """
    if r.parts:
        if r.p_holm < ALPHA or r.verdict not in (stats.REPRODUCED, stats.CONTRADICTED):
            return r
        return dataclasses.replace(r, verdict=stats.SAME_DIRECTION
                                   if r.verdict == stats.REPRODUCED else stats.NOT_REPRODUCED)
    if r.p_beyond is not None:
        verdict, size = stats.size_verdict(r.p_holm, r.beyond_holm, ALPHA)
        return dataclasses.replace(r, verdict=verdict, size=size)
    return dataclasses.replace(r, verdict=stats.verdict(r.claim.direction, r.p_holm, r.diff,
                                                        r.tost_holm, ALPHA))


def family(results) -> int:
    """How many tests Holm's rule adjusts for: every p-value a conclusion's verdict rests on."""
    return sum(len(_tests(r)) for r in _leaves(results))


def adjust(results) -> list[Result]:
    """The results with every conclusion's p-values adjusted together by Holm's rule.

    The family is every test a conclusion's verdict rests on (:func:`family`): the difference's
    p, the equivalence p and a size's p of lying beyond its band; a claim that must hold in
    several cases counts once, by :func:`claim_p`. Errata and apparatus rows are left out and
    keep their p-values. Each verdict is decided again on the adjusted p-values; ``raw_verdict``
    keeps the unadjusted one.
    """
    results = list(results)
    leaves = list(_leaves(results))
    slots = [(i, name, p) for i, r in enumerate(leaves) for name, p in _tests(r)]
    adjusted = stats.holm([p for _, _, p in slots]) if slots else []
    fields: dict[int, dict] = {}
    for (i, name, _), q in zip(slots, adjusted, strict=True):
        fields.setdefault(i, {})[name] = float(q)
    done = {}
    for i, r in enumerate(leaves):
        new = dataclasses.replace(r, raw_verdict=r.verdict, **fields.get(i, {}))
        done[id(r)] = _decided(new) if i in fields else new
    return [done[id(r)] if r.claim.kind == CONCLUSION else
            dataclasses.replace(r, raw_verdict=r.verdict) for r in results]


def _changed(r: Result) -> bool:
    return bool(r.raw_verdict) and r.raw_verdict != r.verdict


def holm_changes(results) -> list[Result]:
    """The conclusions whose verdict Holm's rule changes."""
    return [r for r in results if r.claim.kind == CONCLUSION and _changed(r)]


def _listed(items: list[str], sep: str = "; ", last: str = "; and ") -> str:
    """Items in a sentence: "a", "a and b", "a; b; and c" (with the separators given)."""
    return items[0] if len(items) == 1 else sep.join(items[:-1]) + last + items[-1]


def _changes(lead: str, said: list[str]) -> str:
    """"{lead} n verdict(s): the claim(s) {said, listed}.", or that it changes none."""
    if not said:
        return f"{lead} none of the verdicts."
    n = len(said)
    return (f"{lead} {n} verdict{'s' if n > 1 else ''}: the claim{'s' if n > 1 else ''} "
            f"{_listed(said)}.")


def holm_note(results) -> str:
    """In a sentence, which verdicts Holm's rule changes (:func:`holm_changes`)."""
    said = []
    for r in holm_changes(results):
        raw, adjusted = _deciding(r)
        said.append(f"that {inline(r.claim.text)} ({r.claim.where}; p = {p_value(raw)}, "
                    f"adjusted {p_value(adjusted)}: {r.raw_verdict} before, {r.verdict} after)")
    return _changes("Holm's rule changes", said)


def _deciding(r: Result) -> tuple[float | None, float | None]:
    """The p-value (raw, adjusted) that decided ``r``'s verdict, or the one nearest to."""
    if r.p_beyond is not None and (r.verdict == stats.CONTRADICTED
                                   or r.raw_verdict == stats.CONTRADICTED):
        return r.p_beyond, r.beyond_holm
    if r.tost_p is not None and stats.REPRODUCED in (r.verdict, r.raw_verdict):
        return r.tost_p, r.tost_holm
    return r.p, r.p_holm


@functools.cache
def _card() -> dict[str, Result]:
    return {r.claim.key: r for r in scorecard()}


def result(key: str) -> Result:
    """Claim ``key``'s row from the cached results: what a chapter says of the claim's test.

    Taken from the whole scorecard, computed once per process, so a chapter and the scorecard
    page give the same verdict on the same (Holm-adjusted) p-values.
    """
    claims = {c.key: c for c in CLAIMS}
    if key not in claims:
        raise ValueError(f"no claim {key!r} on the scorecard; its claims are {sorted(claims)}")
    return _card()[key]


def said(r: Result) -> str:
    """A claim's verdict as what the claim does, with its two-sided p where it has one.

    For example "is reproduced (two-sided p = 0.012)".
    """
    words = _phrase(r.verdict, 1)
    if _changed(r):
        words += f" after Holm's correction ({r.raw_verdict} before it)"
    tests = ([] if r.p is None else [f"two-sided p = {p_value(r.p)}"]) + (
        [] if r.tost_p is None else [f"equivalence p = {p_value(r.tost_p)}"])
    adjusted = _deciding(r)[1]
    if adjusted is not None:
        tests.append(f"Holm-adjusted p = {p_value(adjusted)}")
    if not tests:
        return words
    if words.endswith(")"):
        return f"{words[:-1]}; {'; '.join(tests)})"
    return f"{words} ({'; '.join(tests)})"


def comparisons(results) -> list[Result]:
    """The conclusions that compare two learners (cases of a claim of several not counted)."""
    return [r for r in conclusions(results) if r.claim.test == "two"]


def paired_checks(results) -> tuple[int, int]:
    """Of the comparisons of two learners, how many could be paired (same starts), of all."""
    two = comparisons(results)
    return sum(r.paired is not None for r in two), len(two)


def paired_would_change(results) -> list[tuple[Result, str]]:
    """The comparisons whose verdict the paired test (where valid) would change, and to what.

    Both tests are taken unadjusted: the verdict before Holm's correction against the paired
    test's at the same level.
    """
    out = []
    for r in comparisons(results):
        if r.paired is None or r.claim.direction == 0:
            continue
        other = stats.verdict(r.claim.direction, r.paired.p, r.paired.diff, None, ALPHA)
        if other != (r.raw_verdict or r.verdict):
            out.append((r, other))
    return out


def inline(text: str) -> str:
    """A claim's text for the middle of a sentence: its first letter lower, unless an acronym's."""
    if len(text) > 1 and text[1].isupper():
        return text.rstrip(".")
    return f"{text[:1].lower()}{text[1:]}".rstrip(".")


def paired_note(results) -> str:
    """In a sentence, which verdicts the paired test would change (:func:`paired_would_change`)."""
    said = [f"that {inline(r.claim.text)} ({r.claim.where}; p = {p_value(r.paired.p)} on "
            f"{r.paired.n} experiments, {r.raw_verdict or r.verdict} unpaired, {other} paired)"
            for r, other in paired_would_change(results)]
    return _changes("Before Holm's correction, the paired test would change", said)


def identical_condition(a: str = "3d-discovery-pose", b: str = "3d-flat",
                        source: Source | None = None) -> tuple[int, int]:
    """How many experiments of ``a`` repeat ``b``'s run for run, of those both have."""
    source = Source() if source is None else source
    ra, rb = source.runs(a), source.runs(b)
    return (common.identical_experiments(ra, rb), len(set(ra.seed) & set(rb.seed)))


def counts(results) -> dict[str, int]:
    """How many conclusions got each verdict, in the order of :data:`stats.VERDICTS`.

    Errata and apparatus rows are not counted.
    """
    results = [r for r in results if r.claim.kind == CONCLUSION]
    return {v: sum(r.verdict == v for r in results) for v in stats.VERDICTS}


def _label(name: str, other: str) -> str:
    """A condition's label in a comparison: chapter 2's WA is the flat learner beside options."""
    if name == "2d-flat-wa" and other != "2d-flat-lwr":
        return "Flat (WA)"
    return common.label(name)


def describe(claim: Claim) -> str:
    """What our number of ``claim`` is, for a reader: the statistic and who it compares."""
    c = claim
    if c.stat is None:
        return ""
    if c.test in ("two", "ratio"):
        sign = "−" if c.test == "two" else "/"
        return f"{c.stat.what}: {_label(c.a, c.b)} {sign} {_label(c.b, c.a)}"
    if c.test == "within":
        head, _, first = c.stat.what.rpartition(", ")
        return f"{head}, {first} less {c.stat_b.what.rpartition(', ')[2]}"
    if c.test == "spread":
        return f"{c.stat.what}: its standard deviation over its mean ({common.label(c.a)})"
    return c.stat.what


def _ours(r: Result) -> str:
    """The row's "ours" cell: the statistic, our number with its interval and the tests."""
    if r.parts:
        weakest = _pick(r.parts)
        held = sum(p.verdict == stats.REPRODUCED for p in r.parts)
        what = describe(weakest.claim)
        return (f"{held} of {len(r.parts)} cases hold. The least certain (the worst "
                f"verdict, then the largest p), "
                f"{weakest.claim.text}: {what + ', ' if what else ''}{weakest.ours}.")
    what = describe(r.claim)
    text = f"{what}: {r.ours}" if what else r.ours
    return f"{text[:1].upper()}{text[1:]}."


#: How :func:`summary` says each verdict of a number of claims.
_SAID = {stats.REPRODUCED: "reproduced",
         stats.SAME_DIRECTION: "go the thesis's way without being significant",
         stats.NOT_REPRODUCED: "not reproduced (neither shown nor refuted)",
         stats.CONTRADICTED: "contradicted",
         stats.NOT_TESTABLE: "not testable here"}


def _phrase(verdict: str, n: int) -> str:
    """What ``n`` claims of ``verdict`` do: "is reproduced", "go the thesis's way …"."""
    verb = "" if verdict == stats.SAME_DIRECTION else ("is " if n == 1 else "are ")
    return verb + (_SAID[verdict].replace("go ", "goes ") if n == 1 else _SAID[verdict])


def summary(tally: dict[str, int]) -> str:
    """The verdicts' counts in a sentence: "Of the 36 claims, 3 are reproduced, …"."""
    total = sum(tally.values())
    parts = []
    for word, n in tally.items():
        if n:
            parts.append(f"{n} {_phrase(word, n)}")
    if not parts:
        return "There are no claims."
    listed = _listed(parts, ", ", " and ")
    return f"Of the {total} conclusions, {listed}."


def verdict_text(r: Result) -> str:
    """The verdict as the tables give it: the word, a size's reading, a change by Holm's rule."""
    text = r.verdict + (f" ({r.size})" if r.size else "")
    if _changed(r):
        text += f"; {r.raw_verdict} before Holm's correction"
    return text


def _holm_text(r: Result) -> str:
    """The adjusted p-values of a row, for its "ours" cell."""
    said = [f"{what}{p_value(q)}" for what, q in (
        ("p = ", r.p_holm), ("equivalence p = ", r.tost_holm),
        ("beyond p = ", r.beyond_holm)) if q is not None]
    if r.parts and r.p is not None and r.p_holm is not None:
        said[0] = f"the claim's p = {p_value(r.p)}, adjusted {p_value(r.p_holm)}"
    return f" Holm-adjusted: {', '.join(said)}." if said else ""


def table(results) -> pd.DataFrame:
    """The scorecard for reading: claim, the thesis's evidence, ours, verdict, where shown."""
    rows = []
    for r in results:
        c = r.claim
        seeds = f" {c.sample.capitalize()}: {r.seeds}." if r.seeds else ""
        unit = (f" Unit: {c.unit}" + (f" ({c.why_unit})." if c.why_unit else ".")
                if c.unit else "")
        rows.append({"Claim": f"{c.text} ({c.where})", "Thesis": c.thesis,
                     "Ours (95% interval)": f"{_ours(r)}{_holm_text(r)}{seeds}{unit}",
                     "Verdict": verdict_text(r),
                     "Shown in": f"{{ref}}`{_SECTION.get(c.section, c.section)} <{c.ref}>`"})
    return pd.DataFrame(rows)


def conclusions(results) -> list[Result]:
    """The rows of the thesis's conclusions (Table V.A)."""
    return [r for r in results if r.claim.kind == CONCLUSION]


def errata(results) -> list[Result]:
    """The rows of numbers the thesis prints and of our apparatus (Table V.B)."""
    return [r for r in results if r.claim.kind != CONCLUSION]


# --- The first screen: every conclusion's verdict at a glance --------------------------------

#: Each conclusion's name in the grid.
SHORT = {
    "learned-2d": "Learned after about 20 runs", "run0": "Run 0 under 200 steps",
    "run1-rise": "Run 1 rises steeply", "run1-level": "Run 1 about 600 steps",
    "run1-stuck": "Run 1 often stuck", "online": "Learning during the run escapes the trap",
    "wa-lwr-steps": "WA and LWR equally fast", "wa-lwr-time": "WA's run time shorter",
    "wa-lwr-step-time": "WA cheaper per step", "learned-3d": "Humanoid's time falls",
    "flat-init": "Pre-initialised option beats flat",
    "flat-uninit": "Uninitialised option beats flat",
    "init-uninit": "Pre-initialised beats uninitialised",
    "init-early": "First runs about 40% fewer steps",
    "init-learned": "Learned after about 10 runs", "init-stuck": "Hardly stuck after that",
    "door-used": "The gain is to-door's", "3d-option": "Humanoid: option beats flat",
    "3d-option-size": "Humanoid: about one sixth saved",
    "doorway": "Sub-goals near the doorway", "filter-closer": "Filter: sub-goals closer",
    "nofilter-flat": "No filter: slower than flat",
    "filter-nofilter": "Filter faster than no filter",
    "filter-flat": "Filter seems faster than flat",
    "3d-level": "Humanoid: level until run 50", "3d-later": "Humanoid: worse after run 50",
    "3d-discovery": "Humanoid: no difference at 100 runs",
    "3d-headings": "Humanoid: headings are why", "3d-pose": "Humanoid: field pose would help",
    "all-learn": "Every learner learns", "3d-day": "Humanoid: learned within a day",
    "knowledge": "More knowledge, fewer trials",
    "discovery-not-slower": "Discovery not slower",
    "table-2-3c": "Table 2.3c's variances", "real-time": "Runs in real time",
    "step-length": "Half a metre per option", "eq-a-6": "Eq. A.6",
}

#: The grid's groups: the thesis's chapter of a claim's first section, and its heading.
_GROUPS = {"§2.5": "Chapter 2: learning without options", "§3.5": "Chapter 3: options",
           "§4.5": "Chapter 4: discovering sub-goals", "ch. 5": "Chapter 5: conclusions"}

#: Short units for the grid's one number.
_SHORT_UNIT = {"primitive steps": "steps", "simulated hours": "h", "simulated seconds": "s",
               "seconds": "s", "µs per primitive step": "µs/step", "% of runs cut": "points",
               "% of sub-goals": "points"}


def groups(results) -> list[tuple[str, list[Result]]]:
    """The conclusions grouped by the thesis's chapter (of the first section each names)."""
    out: dict[str, list[Result]] = {}
    for r in conclusions(results):
        first = r.claim.where.split(",")[0].strip()
        if first not in _GROUPS:
            raise ValueError(f"claim {r.claim.key!r}: no group for section {first!r}; the "
                             f"groups are {sorted(_GROUPS)}")
        out.setdefault(_GROUPS[first], []).append(r)
    return [(g, out[g]) for g in _GROUPS.values() if g in out]


def headline(r: Result) -> str:
    """A row's one number for the grid: our difference, level, ratio or count of cases."""
    c = r.claim
    if r.parts:
        held = sum(p.verdict == stats.REPRODUCED for p in r.parts)
        return f"{held} of {len(r.parts)} cases"
    if r.diff is None:
        return "—"
    unit = _SHORT_UNIT.get(c.unit, c.unit)
    if c.test == "settles":
        at = r.diff + float(c.value)
        return "never settles" if not np.isfinite(at) else f"settles from run {whole(at)}"
    if c.test == "ratio":
        return f"ratio {sig(r.diff + float(c.value))}"
    if c.test == "one":
        level = _num(r.diff + float(c.value), c.unit)
        return f"{level}%" if c.unit.startswith("%") else f"{level} {unit}".strip()
    number = _num(r.diff, c.unit)
    sign = "+" if r.diff > 0 else ""
    return f"{sign}{number} {unit}".strip()


def badge(verdict: str) -> str:
    """A verdict as a badge: its word, coloured by the CSS class ``hrl-verdict-<word>``."""
    cls = "hrl-verdict-" + verdict.split(",")[0].replace(" ", "-")
    return f'<span class="hrl-verdict {cls}">{html.escape(verdict)}</span>'


def grid(results) -> str:
    """Every conclusion's verdict at a glance, grouped by chapter, as HTML for the page's top.

    A dagger marks a verdict that Holm's rule changed (:func:`holm_note` says which and how).
    """
    missing = [r.claim.key for r in conclusions(results) if r.claim.key not in SHORT]
    if missing:
        raise ValueError(f"claims without a short name in SHORT: {missing}")
    parts = ['<div class="hrl-grid">']
    for heading, rows in groups(results):
        parts.append(f'<table class="hrl-grid-table"><caption>{html.escape(heading)}</caption>'
                     "<thead><tr><th>Claim</th><th>Thesis</th><th>Verdict</th><th>Ours</th>"
                     "<th>p, Holm</th></tr></thead><tbody>")
        for r in rows:
            p = _deciding(r)[1]
            changed = (f' <span class="hrl-changed" title="{html.escape(r.raw_verdict)} before '
                       'Holm\'s correction">†</span>' if _changed(r) else "")
            parts.append(
                f'<tr data-claim="{html.escape(r.claim.key)}">'
                f"<td>{html.escape(SHORT[r.claim.key])}</td>"
                f"<td>{html.escape(r.claim.where)}</td><td>{badge(r.verdict)}{changed}</td>"
                f"<td>{html.escape(headline(r))}</td>"
                f"<td>{'—' if p is None else html.escape(p_value(p))}</td></tr>")
        parts.append("</tbody></table>")
    parts.append("</div>")
    return "".join(parts)


_SECTION = {"2": "chapter 2", "3": "chapter 3", "4": "chapter 4", "A": "Appendix A",
            "C": "Appendix C"}

