"""The first screen: every conclusion's verdict at a glance, grouped by the thesis's chapter.

:func:`grid` is the HTML table at the top of the scorecard's page: each conclusion's short name
(:data:`SHORT`), section, verdict as a badge (:func:`badge`), one number (:func:`headline`) and
the Holm-adjusted p-value its verdict rests on.
"""

from __future__ import annotations

import html

import numpy as np

from hrl.analysis import stats
from hrl.analysis.scorecard.evaluation import Result, number
from hrl.analysis.scorecard.holm import changed, conclusions, deciding
from hrl.analysis.tables import p_value, sig, whole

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
GROUPS = {"§2.5": "Chapter 2: learning without options", "§3.5": "Chapter 3: options",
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
        if first not in GROUPS:
            raise ValueError(f"claim {r.claim.key!r}: no group for section {first!r}; the "
                             f"groups are {sorted(GROUPS)}")
        out.setdefault(GROUPS[first], []).append(r)
    return [(g, out[g]) for g in GROUPS.values() if g in out]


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
        level = number(r.diff + float(c.value), c.unit)
        return f"{level}%" if c.unit.startswith("%") else f"{level} {unit}".strip()
    sign = "+" if r.diff > 0 else ""
    return f"{sign}{number(r.diff, c.unit)} {unit}".strip()


def badge(verdict: str) -> str:
    """A verdict as a badge: its word, coloured by the CSS class ``hrl-verdict-<word>``."""
    cls = "hrl-verdict-" + verdict.split(",")[0].replace(" ", "-")
    return f'<span class="hrl-verdict {cls}">{html.escape(verdict)}</span>'


def grid(results) -> str:
    """Every conclusion's verdict at a glance, grouped by chapter, as HTML for the page's top.

    A dagger marks a verdict that Holm's rule changed
    (:func:`hrl.analysis.scorecard.words.holm_note` says which and how).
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
            p = deciding(r)[1]
            dagger = (f' <span class="hrl-changed" title="{html.escape(r.raw_verdict)} before '
                      'Holm\'s correction">†</span>' if changed(r) else "")
            parts.append(
                f'<tr data-claim="{html.escape(r.claim.key)}">'
                f"<td>{html.escape(SHORT[r.claim.key])}</td>"
                f"<td>{html.escape(r.claim.where)}</td><td>{badge(r.verdict)}{dagger}</td>"
                f"<td>{html.escape(headline(r))}</td>"
                f"<td>{'—' if p is None else html.escape(p_value(p))}</td></tr>")
        parts.append("</tbody></table>")
    parts.append("</div>")
    return "".join(parts)
