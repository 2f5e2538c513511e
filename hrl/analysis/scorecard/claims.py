"""The thesis's claims as data: what each says, where, and what of ours measures it.

A :class:`Claim` holds a paraphrase, the thesis's section and evidence, the experiments and the
per-experiment statistic (:class:`hrl.analysis.scorecard.sources.Stat`) that measure it, the
claimed direction and the unit; :func:`all_claims` gives every claim of the scorecard, in the
order of the thesis. Which test each kind of claim gets, and its verdict, is
:mod:`hrl.analysis.scorecard.evaluation`'s concern.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from hrl.analysis import ch4, common, thesis
from hrl.analysis.scorecard.sources import (
    CUM_HOURS,
    CUM_SECONDS,
    CUM_STEPS,
    NEAR_DOORWAY_SHARE,
    REAL_TIME,
    SECONDS_PER_STEP,
    Source,
    Stat,
    cut,
    identical_condition,
    window,
)
from hrl.analysis.tables import p_value, sig, whole
from hrl.envs.two_room import TwoRoomConfig
from hrl.registry import get
from hrl.registry.sweeps import FIELD_POSE

#: The kinds of claim (:attr:`Claim.kind`): the thesis's conclusions, which the headline counts;
#: numbers it prints that we checked; and properties of our own apparatus that it states of its
#: own (our simulator's speed, our robot's stride), which say nothing of its conclusions.
CONCLUSION, ERRATUM, APPARATUS = "conclusion", "erratum", "apparatus"


@functools.cache
def uniform_near() -> float:
    """The share of the 2D world's free field near the doorway: a uniform spread's share there.

    Near: within chapter 4's :data:`hrl.analysis.ch4.NEAR_DOORWAY` of the doorway's centre.
    Computed on first use, once per process.
    """
    world = TwoRoomConfig()
    return ch4.uniform_share(world, world.doorway, ch4.NEAR_DOORWAY)


# --- The claims ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Claim:
    """One claim of the thesis and how our caches test it.

    ``test``: ``"two"`` (condition ``a`` against ``b``, per-experiment ``stat``), ``"within"``
    (in condition ``a``, ``stat`` against ``stat_b`` on the same experiments), ``"one"``
    (``a``'s ``stat`` against the number ``value``), ``"ratio"`` (mean ``a`` / mean ``b`` against
    ``value``), ``"spread"`` (the relative spread of ``a``'s ``stat`` against ``value``),
    ``"settles"`` (the run from which ``a`` has learned, against ``value``, the learning
    curve's settling run), ``"all"`` (every one of ``parts`` holds), ``"exact"`` (``compute``
    returns ours and the thesis's number, no sampling), ``"none"`` (nothing of ours can test
    it; ``compute`` returns what we can say).

    ``direction``: +1 claims a > b (or a > value), −1 a < b, 0 no difference; ``one_sided``
    for a claim of no difference only one way (a not above b by more than the margin).

    ``kind``: :data:`CONCLUSION` (a conclusion of the thesis, counted in the headline),
    :data:`ERRATUM` (a number the thesis prints, checked) or :data:`APPARATUS` (a property of
    our own apparatus that the thesis states of its own).

    A claim of a size (``test`` ``"ratio"``, or ``"one"`` with a ``band``): ``value`` is the
    thesis's number, ``band`` the values it stands for (those that round to it, said in
    ``band_why``; for a ratio without one, ``value`` ± the scorecard's margin,
    :data:`hrl.analysis.scorecard.evaluation.MARGIN`), ``null`` the value of no effect (1 for a
    ratio), judged by :func:`hrl.analysis.stats.size_verdict`.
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


def settled_claim(key, where, text, a, runs, ref, section, thesis_text="") -> Claim:
    """A claim that learner ``a`` has learned after about ``runs`` runs (its settling run)."""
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

#: The claims of §2.5 and Table 2.3c (chapter 2), in the thesis's order.
_CHAPTER_2 = (
    Claim("learned-2d", "§2.5", "After about 20 runs the flat learner, WA or LWR, reaches the "
          "goal quickly and reliably",
          f"Fig. 2.3, about {thesis.LEARNED_AFTER_RUNS} runs; no test", "all", "tab-2-e",
          "2", unit="runs", why_unit=_SETTLED_WHY, parts=tuple(
              settled_claim(f"learned-2d-{m}", "§2.5", m.upper(), f"2d-flat-{m}",
                            thesis.LEARNED_AFTER_RUNS, "tab-2-e", "2")
              for m in ("wa", "lwr"))),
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
)

#: The claims of §3.5 (chapter 3).
_CHAPTER_3 = (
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
    settled_claim("init-learned", "§3.5", "With the pre-initialised option a good policy is "
                  "learned after about 10 runs", "2d-option-init",
                  thesis.INIT_LEARNED_AFTER_RUNS, "fig-3-2", "3",
                  f"about {thesis.INIT_LEARNED_AFTER_RUNS} runs (Fig. 3.2); no test"),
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
)


def _doorway() -> Claim:
    """§4.5's first claim: the sub-goals lie near the doorway, more than a uniform spread's."""
    uniform = 100 * uniform_near()
    return Claim("doorway", "§4.5", "The sub-goals that discovery finds (with the filter) lie "
                 "close to the doorway, the to-door option's goal", "Fig. 4.5; no count",
                 "one", "tab-4-a", "4", a="2d-discovery-filter", stat=NEAR_DOORWAY_SHARE,
                 direction=+1, value=uniform, unit="% of sub-goals",
                 why_unit=f"'close': within {whole(ch4.NEAR_DOORWAY)} m of the doorway's "
                 "centre, chapter 4's radius; held if more of them lie there than a uniform "
                 f"spread over the free field would put there ({uniform:.1f}%, the disc's "
                 "share of it)")


#: The rest of §4.5's claims (chapter 4), after :func:`_doorway`.
_CHAPTER_4 = (
    _two("filter-closer", "§4.5", "With the filter the sub-goals lie closer round the doorway "
         "than without", "Figs. 4.5 and 4.6; no count", "2d-discovery-filter",
         "2d-discovery-nofilter", +1, "tab-4-a", "4",
         stat=NEAR_DOORWAY_SHARE, unit="% of sub-goals",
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
)

#: The claims of chapter 5, the thesis's conclusions.
_CHAPTER_5 = (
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
)

#: The claims of §1.3.4 and §2.3.2 on the robot's stride, and of Appendix A.
_APPENDICES = (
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


@functools.cache
def all_claims() -> tuple[Claim, ...]:
    """Every claim of the scorecard, in the thesis's order (built on first use, once)."""
    return (*_CHAPTER_2, *_CHAPTER_3, _doorway(), *_CHAPTER_4, *_CHAPTER_5, *_APPENDICES)
