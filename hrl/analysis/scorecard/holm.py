"""Many claims at once: the scorecard, Holm's rule over its conclusions, and counts over them.

:func:`scorecard` evaluates every claim (:func:`hrl.analysis.scorecard.evaluation.evaluate`) and
adjusts the p-values of the thesis's conclusions together by Holm's rule (:func:`adjust`);
:func:`result` gives one claim's row of it. The rest select and count rows: the conclusions and
the errata, the verdicts' tally, the verdicts Holm's rule changes, and the comparisons of two
learners with what the paired test would say of them.
"""

from __future__ import annotations

import dataclasses
import functools

from hrl.analysis import stats
from hrl.analysis.scorecard.claims import CONCLUSION, all_claims
from hrl.analysis.scorecard.evaluation import ALPHA, Result, evaluate
from hrl.analysis.scorecard.sources import Source


def scorecard(source: Source | None = None, claims=None) -> list[Result]:
    """Every claim's row, computed from the cached results, the conclusions' adjusted by Holm.

    ``claims``: the claims to evaluate, by default every claim (:func:`all_claims`).
    """
    source = Source() if source is None else source
    claims = all_claims() if claims is None else claims
    return adjust([evaluate(c, source) for c in claims])


def conclusions(results) -> list[Result]:
    """The rows of the thesis's conclusions (Table V.A)."""
    return [r for r in results if r.claim.kind == CONCLUSION]


def errata(results) -> list[Result]:
    """The rows of numbers the thesis prints and of our apparatus (Table V.B)."""
    return [r for r in results if r.claim.kind != CONCLUSION]


def counts(results) -> dict[str, int]:
    """How many conclusions got each verdict, in the order of :data:`stats.VERDICTS`.

    Errata and apparatus rows are not counted.
    """
    results = conclusions(results)
    return {v: sum(r.verdict == v for r in results) for v in stats.VERDICTS}


# --- Holm's rule ----------------------------------------------------------------------------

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
    return sum(len(_tests(r)) for r in conclusions(results))


def adjust(results) -> list[Result]:
    """The results with every conclusion's p-values adjusted together by Holm's rule.

    The family is every test a conclusion's verdict rests on (:func:`family`): the difference's
    p, the equivalence p and a size's p of lying beyond its band; a claim that must hold in
    several cases counts once, by :func:`hrl.analysis.scorecard.evaluation.claim_p`. Errata and
    apparatus rows are left out and keep their p-values. Each verdict is decided again on the
    adjusted p-values; ``raw_verdict`` keeps the unadjusted one.
    """
    results = list(results)
    leaves = conclusions(results)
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


def changed(r: Result) -> bool:
    """Whether Holm's rule changed ``r``'s verdict."""
    return bool(r.raw_verdict) and r.raw_verdict != r.verdict


def holm_changes(results) -> list[Result]:
    """The conclusions whose verdict Holm's rule changes."""
    return [r for r in conclusions(results) if changed(r)]


def deciding(r: Result) -> tuple[float | None, float | None]:
    """The p-value (raw, adjusted) that decided ``r``'s verdict, or the one nearest to."""
    if r.p_beyond is not None and (r.verdict == stats.CONTRADICTED
                                   or r.raw_verdict == stats.CONTRADICTED):
        return r.p_beyond, r.beyond_holm
    if r.tost_p is not None and stats.REPRODUCED in (r.verdict, r.raw_verdict):
        return r.tost_p, r.tost_holm
    return r.p, r.p_holm


@functools.cache
def _card() -> dict[str, Result]:
    """The whole scorecard by claim, computed once per process."""
    return {r.claim.key: r for r in scorecard()}


def result(key: str) -> Result:
    """Claim ``key``'s row from the cached results: what a chapter says of the claim's test.

    Taken from the whole scorecard, computed once per process, so a chapter and the scorecard
    page give the same verdict on the same (Holm-adjusted) p-values.
    """
    claims = {c.key: c for c in all_claims()}
    if key not in claims:
        raise ValueError(f"no claim {key!r} on the scorecard; its claims are {sorted(claims)}")
    return _card()[key]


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

