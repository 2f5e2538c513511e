"""The scorecard in words: each verdict said, the tables' rows, and the notes on the tests.

:func:`said` and :func:`verdict_text` give a verdict for a sentence and for a table,
:func:`describe` what our number of a claim is, :func:`table` the scorecard's rows for reading,
:func:`summary` the verdicts' tally in a sentence, and :func:`holm_note` and
:func:`paired_note` which verdicts Holm's rule changes and which the paired test would.
"""

from __future__ import annotations

import pandas as pd

from hrl.analysis import common, stats
from hrl.analysis.scorecard.claims import Claim
from hrl.analysis.scorecard.evaluation import Result, weakest
from hrl.analysis.scorecard.holm import changed, deciding, holm_changes, paired_would_change
from hrl.analysis.tables import p_value


def said(r: Result) -> str:
    """A claim's verdict as what the claim does, with its two-sided p where it has one.

    For example "is reproduced (two-sided p = 0.012)".
    """
    words = _phrase(r.verdict, 1)
    if changed(r):
        words += f" after Holm's correction ({r.raw_verdict} before it)"
    tests = ([] if r.p is None else [f"two-sided p = {p_value(r.p)}"]) + (
        [] if r.tost_p is None else [f"equivalence p = {p_value(r.tost_p)}"])
    adjusted = deciding(r)[1]
    if adjusted is not None:
        tests.append(f"Holm-adjusted p = {p_value(adjusted)}")
    if not tests:
        return words
    if words.endswith(")"):
        return f"{words[:-1]}; {'; '.join(tests)})"
    return f"{words} ({'; '.join(tests)})"


def inline(text: str) -> str:
    """A claim's text for the middle of a sentence: its first letter lower, unless an acronym's."""
    if len(text) > 1 and text[1].isupper():
        return text.rstrip(".")
    return f"{text[:1].lower()}{text[1:]}".rstrip(".")


def paired_note(results) -> str:
    """In a sentence, which verdicts the paired test would change.

    The comparisons of :func:`hrl.analysis.scorecard.holm.paired_would_change`.
    """
    said = [f"that {inline(r.claim.text)} ({r.claim.where}; p = {p_value(r.paired.p)} on "
            f"{r.paired.n} experiments, {r.raw_verdict or r.verdict} unpaired, {other} paired)"
            for r, other in paired_would_change(results)]
    return _changes("Before Holm's correction, the paired test would change", said)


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
        raw, adjusted = deciding(r)
        said.append(f"that {inline(r.claim.text)} ({r.claim.where}; p = {p_value(raw)}, "
                    f"adjusted {p_value(adjusted)}: {r.raw_verdict} before, {r.verdict} after)")
    return _changes("Holm's rule changes", said)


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
        least = weakest(r.parts)
        held = sum(p.verdict == stats.REPRODUCED for p in r.parts)
        what = describe(least.claim)
        return (f"{held} of {len(r.parts)} cases hold. The least certain (the worst "
                f"verdict, then the largest p), "
                f"{least.claim.text}: {what + ', ' if what else ''}{least.ours}.")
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
    if changed(r):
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


#: Where the book shows a claim's section (:attr:`hrl.analysis.scorecard.claims.Claim.section`).
_SECTION = {"2": "chapter 2", "3": "chapter 3", "4": "chapter 4", "A": "Appendix A",
            "C": "Appendix C"}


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
