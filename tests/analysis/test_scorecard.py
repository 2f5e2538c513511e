"""The scorecard: its rule on hand-made data, every claim on the cache, pairing on common seeds."""

import dataclasses

import numpy as np
import pandas as pd
import pytest

from hrl.analysis import common, stats
from hrl.analysis import scorecard as sc
from hrl.analysis.tables import markdown


class Fake(sc.Source):
    """A source of hand-made runs: ``cumulative`` maps a condition to {seed: steps of run 0}.

    Every condition has one run per seed, so its cumulative steps are that run's steps; its
    start positions are ``starts[name][seed]`` (the seed's number by default) and asking for a
    seed a condition does not have fails, as the store does.
    """

    def __init__(self, cumulative, starts=None):
        super().__init__()
        self._runs = {name: pd.DataFrame({"seed": list(values), "run": 0,
                                          "steps": list(values.values()),
                                          "reached_goal": True, "seconds": 1.0})
                      for name, values in cumulative.items()}
        self._given = starts or {}
        self.asked: list[tuple[str, int]] = []

    def seed(self, name, seed):
        if seed not in set(self._runs[name].seed):
            raise KeyError(f"{name} has no seed {seed}")
        self.asked.append((name, seed))
        start = self._given.get(name, {}).get(seed, float(seed))
        return {"trajectory_0": np.array([[start, 0.0]]), "trajectory_1": np.array([[start, 1.0]])}


def two(direction, **kw):
    return sc.Claim("t", "§0", "a against b", "", "two", "x", "2", a="a", b="b",
                    stat=sc.CUM_STEPS, direction=direction, unit="primitive steps", **kw)


RNG = np.random.default_rng(0)
NOISE = RNG.normal(0, 1, 30)
NOISE2 = NOISE[::-1]  # the same mean and spread: the difference of means is exactly the shift


def fake(mean_a, mean_b, sd=1.0):
    a = {s: 1000 + mean_a + sd * NOISE[s] for s in range(30)}
    b = {s: 1000 + mean_b + sd * NOISE2[s] for s in range(30)}
    return Fake({"a": a, "b": b})


@pytest.mark.parametrize(("direction", "mean_a", "mean_b", "sd", "expected"), [
    (+1, 10.0, 0.0, 1.0, stats.REPRODUCED),           # clearly a > b, as claimed
    (-1, 10.0, 0.0, 1.0, stats.CONTRADICTED),         # clearly a > b, a < b claimed
    (+1, 0.1, 0.0, 5.0, stats.SAME_DIRECTION),        # a little above, far within the noise
    (-1, 0.1, 0.0, 5.0, stats.NOT_REPRODUCED),        # the same, the other way claimed
    (0, 0.0, 0.0, 1.0, stats.REPRODUCED),             # equal within 10% of 1000
    (0, 500.0, 0.0, 1.0, stats.CONTRADICTED),         # a half more: a difference, beyond it
    (0, 0.0, 0.0, 2000.0, stats.NOT_REPRODUCED),      # too spread to tell
])
def test_the_rule_on_two_hand_made_learners(direction, mean_a, mean_b, sd, expected):
    source = fake(mean_a, mean_b, sd)
    result = sc.evaluate(two(direction), source)
    assert result.verdict == expected
    assert result.paired is not None  # the fake's learners start alike: paired beside
    if direction == 0:
        assert result.margin == pytest.approx(0.1 * source.runs("b").steps.mean())


def test_not_testable_and_the_exact_identity():
    none = sc.Claim("n", "§0", "an explanation", "", "none", "x", "2",
                    compute=lambda source: "nothing measures it")
    assert sc.evaluate(none, Fake({})).verdict == stats.NOT_TESTABLE
    exact = sc.Claim("e", "§0", "1 = 1", "", "exact", "x", "2",
                     compute=lambda source: (1.0, 1.0, "one"))
    assert sc.evaluate(exact, Fake({})).verdict == stats.REPRODUCED
    wrong = dataclasses.replace(exact, compute=lambda source: (0.5, 0.0, "a half"))
    assert sc.evaluate(wrong, Fake({})).verdict == stats.CONTRADICTED


def test_one_sample_ratio_and_several_cases():
    source = fake(0.0, 0.0, 1.0)
    under = sc.Claim("o", "§0", "under 2000", "", "one", "x", "2", a="a", stat=sc.CUM_STEPS,
                     direction=-1, value=2000.0, unit="primitive steps")
    assert sc.evaluate(under, source).verdict == stats.REPRODUCED
    about = dataclasses.replace(under, direction=0, value=1000.0)  # about 1000: within 100
    assert sc.evaluate(about, source).verdict == stats.REPRODUCED
    ratio = sc.Claim("r", "§0", "a half", "", "ratio", "x", "2", a="a", b="b",
                     stat=sc.CUM_STEPS, value=0.5, unit="primitive steps")
    assert sc.evaluate(ratio, source).verdict == stats.CONTRADICTED  # the ratio is 1
    same = dataclasses.replace(ratio, value=1.0)
    result = sc.evaluate(same, source)
    assert result.verdict == stats.REPRODUCED and result.low < 0 < result.high
    both = sc.Claim("all", "§0", "both", "", "all", "x", "2", parts=(under, ratio))
    weakest = sc.evaluate(both, source)
    assert weakest.verdict == stats.CONTRADICTED and len(weakest.parts) == 2
    assert sc.counts([weakest, sc.evaluate(under, source)]) == {
        stats.REPRODUCED: 1, stats.SAME_DIRECTION: 0, stats.NOT_REPRODUCED: 0,
        stats.CONTRADICTED: 1, stats.NOT_TESTABLE: 0}


def test_summary_says_every_verdict():
    text = sc.summary({stats.REPRODUCED: 1, stats.SAME_DIRECTION: 2, stats.NOT_REPRODUCED: 0,
                       stats.CONTRADICTED: 3, stats.NOT_TESTABLE: 1})
    assert text == ("Of the 7 conclusions, 1 is reproduced, 2 go the thesis's way without being "
                    "significant, 3 are contradicted and 1 is not testable here.")


def test_pairing_uses_only_the_common_seeds():
    # a has seeds 0-19, b seeds 5-29; off the common seeds the values are wild outliers
    rng = np.random.default_rng(1)
    a = {s: 100.0 + rng.normal() + (1e6 if s < 5 else 0.0) for s in range(20)}
    b = {s: 100.0 + rng.normal() - (1e6 if s >= 20 else 0.0) for s in range(5, 30)}
    source = Fake({"a": a, "b": b})
    result = sc.evaluate(two(+1), source)
    common = list(range(5, 20))
    assert result.paired is not None and list(result.paired.seeds) == common
    assert result.paired.n == len(common) and (result.paired.n_a, result.paired.n_b) == (20, 25)
    assert result.seeds == "15 common (of 20 and 25)"
    assert abs(result.diff) < 10 and abs(result.paired.diff) < 10  # no outlier got in
    assert {seed for _, seed in source.asked} <= set(common)  # starts read on common seeds only
    # and changing what lies off the common seeds changes nothing
    moved = Fake({"a": {s: v * (3.0 if s < 5 else 1.0) for s, v in a.items()},
                  "b": {s: v * (3.0 if s >= 20 else 1.0) for s, v in b.items()}})
    again = sc.evaluate(two(+1), moved)
    assert (again.p, again.diff, again.paired.p) == (result.p, result.diff, result.paired.p)


def test_no_pairing_where_the_starts_differ():
    source = fake(10.0, 0.0)
    source._given = {"b": {3: -1.0}}  # experiment 3 of b starts elsewhere
    result = sc.evaluate(two(+1), source)
    assert result.paired is None and result.verdict == stats.REPRODUCED


def test_every_claim_computes_from_the_cache(cached_scorecard):
    results = cached_scorecard
    assert len(results) == len(sc.CLAIMS) >= 30
    assert {r.claim.key for r in results} == {c.key for c in sc.CLAIMS}
    for r in results:
        assert r.verdict in stats.VERDICTS, r.claim.key
        if r.verdict != stats.NOT_TESTABLE:
            assert r.p is not None and 0 <= r.p <= 1, r.claim.key
    table = sc.table(results)
    assert list(table.Verdict) == [sc.verdict_text(r) for r in results]
    assert all(t.startswith(r.verdict) for t, r in zip(table.Verdict, results, strict=True))
    text = markdown(table)
    assert "3d-" not in text and "2d-" not in text  # no experiment's identifier on the page
    assert sum(sc.counts(results).values()) == len(sc.conclusions(results))
    assert {r.claim.kind for r in sc.errata(results)} == {sc.ERRATUM, sc.APPARATUS}


def test_the_grid_holds_every_conclusion_once_grouped_by_chapter(cached_scorecard):
    results = cached_scorecard
    html = sc.grid(results)
    keys = [c.key for c in sc.CLAIMS if c.kind == sc.CONCLUSION]
    for key in keys:
        assert html.count(f'data-claim="{key}"') == 1, key
    for c in sc.CLAIMS:
        if c.kind != sc.CONCLUSION:
            assert f'data-claim="{c.key}"' not in html
    assert [g for g, _ in sc.groups(results)] == list(sc.GROUPS.values())
    assert set(sc.SHORT) == {c.key for c in sc.CLAIMS}


def test_the_claims_cover_the_thesis_s_conclusions():
    where = " ".join(c.where for c in sc.CLAIMS)
    for section in ("§2.5", "§3.5", "§4.5", "ch. 5", "Table 2.3c", "App. A", "§2.3.2"):
        assert section in where
    humanoid = [c for c in sc.CLAIMS if "3d-" in c.a + c.b or any(
        "3d-" in p.a for p in c.parts)]
    assert len(humanoid) >= 6
    assert len({c.key for c in sc.CLAIMS}) == len(sc.CLAIMS)
    assert all(c.direction in (-1, 0, 1) for c in sc.CLAIMS)


def test_the_pose_condition_repeats_the_flat_learner():
    same, both = sc.identical_condition()
    assert both >= 2 and same == both


def test_a_claims_verdict_in_words_and_an_unknown_claim_named():
    claim = two(+1)
    assert sc.said(sc.Result(claim, stats.SAME_DIRECTION, "", p=0.0712)) == (
        "goes the thesis's way without being significant (two-sided p = 0.071)")
    assert sc.said(sc.Result(claim, stats.REPRODUCED, "")) == "is reproduced"
    assert sc.said(sc.Result(two(0), stats.NOT_REPRODUCED, "", p=0.97, tost_p=0.33)) == (
        "is not reproduced (neither shown nor refuted; two-sided p = 0.97; equivalence "
        "p = 0.33)")
    with pytest.raises(ValueError, match=r"no claim 'wa-lwr' on the scorecard; its claims are "
                                         r"\[.*'wa-lwr-steps'"):
        sc.result("wa-lwr")


def test_a_yes_or_no_outcome_within_a_condition_is_judged_by_mcnemar():
    # 12 experiments: run 1 cut and run 0 not in 10, the other way in 1, both reached in 1
    reached = [(True, False)] * 10 + [(False, True)] + [(True, True)]
    source = Fake({})
    source._runs["a"] = pd.DataFrame(
        [{"seed": s, "run": r, "steps": 5, "reached_goal": pair[r]}
         for s, pair in enumerate(reached) for r in (0, 1)])
    claim = sc.Claim("w", "§0", "run 1 fails more", "", "within", "x", "2", a="a",
                     stat=sc.cut(1, 2), stat_b=sc.cut(0, 1), direction=+1, unit="% of runs cut")
    r = sc.evaluate(claim, source)
    assert r.p == pytest.approx(2 * (1 + 11) / 2**11)             # P(≤ 1 of 11 at ½), both tails
    assert r.diff == pytest.approx(100 * 9 / 12) and r.verdict == stats.REPRODUCED
    assert "10 experiments with run 1 cut and run 0 not, 1 the other way" in r.ours


def test_a_claim_that_cannot_be_computed_is_named():
    same = sc.Claim("same", "§9", "a against itself", "", "within", "x", "2", a="a",
                    stat=sc.CUM_STEPS, stat_b=sc.CUM_STEPS, direction=+1)
    with pytest.raises(ValueError, match=r"claim 'same' \(§9\) cannot be computed: .*constant"):
        sc.evaluate(same, fake(0.0, 0.0))
    both = sc.Claim("both", "§9", "all", "", "all", "x", "2", parts=(same,))
    with pytest.raises(ValueError, match=r"^claim 'same' \(§9\)"):
        sc.evaluate(both, fake(0.0, 0.0))


def test_holm_adjusts_the_conclusions_together_and_leaves_the_errata_out():
    # three claims of a > b with raw p about 0.01, 0.03 and 0.2, and an erratum
    shifts = {"a1": 0.9, "a2": 0.7, "a3": 0.4, "e": 0.7}
    source = Fake({**{n: {s: 1000 + shift + NOISE[s] for s in range(30)}
                      for n, shift in shifts.items()},
                   "b": {s: 1000 + NOISE2[s] for s in range(30)}})
    claims = [dataclasses.replace(two(+1), key=n, a=n, b="b") for n in ("a1", "a2", "a3")]
    claims.append(dataclasses.replace(two(+1), key="e", a="e", b="b", kind=sc.ERRATUM))
    raw = [sc.evaluate(c, source) for c in claims]
    card = sc.scorecard(source, claims)
    expected = stats.holm([r.p for r in raw[:3]])
    assert [r.p_holm for r in card[:3]] == pytest.approx(expected)
    assert sc.family(card) == 3
    for r, q in zip(card[:3], expected, strict=True):
        assert r.verdict == (stats.REPRODUCED if q < sc.ALPHA else stats.SAME_DIRECTION)
    assert card[3].p_holm is None and card[3].verdict == raw[3].verdict  # the erratum: as it was
    changed = sc.holm_changes(card)
    assert [r.claim.key for r in changed] == [r.claim.key for r, q in zip(
        raw[:3], expected, strict=True) if (r.p < sc.ALPHA) != (q < sc.ALPHA)]
    assert sum(sc.counts(card).values()) == 3  # the headline counts conclusions only


def test_a_size_claim_is_consistent_too_wide_or_beyond():
    # a's mean is 0.6 of b's: a claimed 0.6 is consistent, 0.9 lies beyond; with a huge spread
    # the interval also holds a ratio of 1
    def ratio(value, sd=1.0):
        a = {s: 600 + sd * NOISE[s] for s in range(30)}
        b = {s: 1000 + sd * NOISE2[s] for s in range(30)}
        claim = sc.Claim("r", "§0", "about x", "", "ratio", "x", "2", a="a", b="b",
                         stat=sc.CUM_STEPS, value=value, band=(value - 0.05, value + 0.05),
                         null=1.0, unit="primitive steps")
        return sc.evaluate(claim, Fake({"a": a, "b": b}))
    assert (ratio(0.6).verdict, ratio(0.6).size) == (stats.REPRODUCED, stats.CONSISTENT)
    assert (ratio(0.9).verdict, ratio(0.9).size) == (stats.CONTRADICTED, stats.BEYOND)
    wide = ratio(0.6, sd=3000.0)
    assert (wide.verdict, wide.size) == (stats.NOT_REPRODUCED, stats.TOO_WIDE)


def test_a_claim_of_the_run_from_which_a_learner_has_learned():
    # 30 experiments of 40 runs: 1000 steps until run s, then 20; the curve's 10-run means
    # are at most 100 from the run where the last experiment has settled plus about a window
    def source(first):
        rows = [{"seed": seed, "run": run, "steps": 1000 if run < first[seed] else 20,
                 "reached_goal": True, "seconds": 1.0}
                for seed in range(30) for run in range(40)]
        return _runs_source(pd.DataFrame(rows))

    def claim(runs):
        return sc.settled_claim("s", "§0", "learned after about n runs", "a", runs, "x", "2")
    early = source({s: 15 + s % 5 for s in range(30)})     # every experiment by run 19
    result = sc.evaluate(claim(20), early)
    steps = early.runs("a").pivot(index="seed", columns="run", values="steps")
    assert result.diff + 20 == common.settled_run(steps.mean().to_numpy())
    assert (result.verdict, result.size) == (stats.REPRODUCED, stats.CONSISTENT)
    assert result.p == pytest.approx(2 / (sc.BOOTSTRAP_RESAMPLES + 1))   # never: no draw
    result = sc.evaluate(claim(5), early)                    # settled long after run 10
    assert (result.verdict, result.size) == (stats.CONTRADICTED, stats.BEYOND)
    assert "lies wholly beyond those runs" in result.ours
    never = source({s: 40 if s < 10 else 0 for s in range(30)})   # a third never learn
    result = sc.evaluate(claim(20), never)
    assert np.isinf(result.diff) and result.ours.startswith("never settles")
    assert sc.headline(result) == "never settles"


class _runs_source(sc.Source):
    def __init__(self, runs):
        super().__init__()
        self._runs = {"a": runs}


def _luminance(hex_colour):
    rgb = [int(hex_colour[i:i + 2], 16) / 255 for i in (1, 3, 5)]
    lin = [c / 12.92 if c <= 0.03928 else ((c + 0.055) / 1.055) ** 2.4 for c in rgb]
    return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]


def test_every_verdict_has_a_badge_whose_colours_pass_wcag_aa():
    import re
    from pathlib import Path
    css = (Path(__file__).resolve().parents[2] / "book" / "_static" / "hrl.css").read_text()
    for verdict in stats.VERDICTS:
        cls = re.search(r'class="hrl-verdict ([\w-]+)"', sc.badge(verdict)).group(1)
        rule = re.search(rf"\.{cls} \{{([^}}]*)\}}", css)
        assert rule, f"no CSS rule for .{cls}"
        bg = re.search(r"background-color: (#[0-9a-f]{6})", rule.group(1)).group(1)
        fg = re.search(r"(?<!-)color: (#[0-9a-f]{6})", rule.group(1)).group(1)
        light, dark = sorted((_luminance(bg), _luminance(fg)), reverse=True)
        assert (light + 0.05) / (dark + 0.05) >= 4.5, (verdict, bg, fg)
        assert verdict in sc.badge(verdict)  # the word is always written
    assert _luminance("#ffffff") == pytest.approx(1.0) and _luminance("#000000") == 0.0


def test_a_claim_of_several_cases_counts_once_in_holms_family():
    def case(verdict, p):
        return sc.Result(two(-1), verdict, "", p=p, diff=-1.0)
    # every case holds: the intersection-union p is the largest
    assert sc.claim_p([case(stats.REPRODUCED, 0.001), case(stats.REPRODUCED, 0.004)]) == 0.004
    # a case contradicts: the union's p, the smallest contradicting p times the cases
    assert sc.claim_p([case(stats.CONTRADICTED, 0.01), case(stats.CONTRADICTED, 0.002),
                       case(stats.REPRODUCED, 0.3)]) == pytest.approx(0.006)
    assert sc.claim_p([case(stats.REPRODUCED, 0.01), case(stats.NOT_TESTABLE, None)]) is None
    # in a scorecard the claim is one member of the family, whatever its number of cases
    source = fake(10.0, 0.0)
    parts = tuple(dataclasses.replace(two(+1), key=f"c{i}") for i in range(5))
    several = sc.Claim("all", "§0", "every case", "", "all", "x", "2", direction=+1, parts=parts)
    card = sc.scorecard(source, [several, dataclasses.replace(two(+1), key="other")])
    assert sc.family(card) == 2
    assert card[0].p == pytest.approx(max(r.p for r in card[0].parts))
