"""The scorecard: each claim of the thesis, the statistic that tests it on our caches, a verdict.

This package's names are the scorecard's interface (``scorecard.scorecard()``,
``scorecard.result(key)``, ``scorecard.table(results)``, …); each concern lives in a module:

* :mod:`~hrl.analysis.scorecard.sources`: where the numbers come from, the cached results
  (:class:`Source`) and each experiment's statistic (:class:`Stat`, :func:`per_seed`);
* :mod:`~hrl.analysis.scorecard.claims`: the claims as data (:class:`Claim`, :data:`CLAIMS`);
* :mod:`~hrl.analysis.scorecard.evaluation`: the test of one claim and its verdict
  (:func:`evaluate`, :class:`Result`), and the rule by which a verdict follows;
* :mod:`~hrl.analysis.scorecard.holm`: every claim at once (:func:`scorecard`,
  :func:`result`), Holm's rule over the conclusions, and the counts over them;
* :mod:`~hrl.analysis.scorecard.words`: the verdicts in words and the tables for reading;
* :mod:`~hrl.analysis.scorecard.glance`: the first screen, every conclusion at a glance.

:data:`CLAIMS` and :data:`UNIFORM_NEAR` are computed on first use, not at import
(:func:`all_claims`, :func:`uniform_near`).
"""

from __future__ import annotations

from hrl.analysis.scorecard.claims import (
    APPARATUS,
    CONCLUSION,
    ERRATUM,
    POSE_3D,
    Claim,
    all_claims,
    settled_claim,
    uniform_near,
)
from hrl.analysis.scorecard.evaluation import (
    ALPHA,
    BOOTSTRAP_RESAMPLES,
    BOOTSTRAP_SEED,
    LEARNED_STEPS,
    MARGIN,
    Result,
    band,
    claim_p,
    evaluate,
    number,
    weakest,
)
from hrl.analysis.scorecard.glance import GROUPS, SHORT, badge, grid, groups, headline
from hrl.analysis.scorecard.holm import (
    adjust,
    changed,
    comparisons,
    conclusions,
    counts,
    deciding,
    errata,
    family,
    holm_changes,
    paired_checks,
    paired_would_change,
    result,
    scorecard,
)
from hrl.analysis.scorecard.sources import (
    CUM_DECISIONS,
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
    per_seed,
    shared_starts,
    window,
)
from hrl.analysis.scorecard.words import (
    describe,
    holm_note,
    inline,
    paired_note,
    said,
    summary,
    table,
    verdict_text,
)

#: The names computed on first use (by module ``__getattr__``), each by its function.
_ON_FIRST_USE = {"CLAIMS": all_claims, "UNIFORM_NEAR": uniform_near}


def __getattr__(name: str):
    """:data:`CLAIMS` (every claim, :func:`all_claims`) and :data:`UNIFORM_NEAR`, on first use."""
    if name in _ON_FIRST_USE:
        return _ON_FIRST_USE[name]()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "ALPHA", "APPARATUS", "BOOTSTRAP_RESAMPLES", "BOOTSTRAP_SEED", "CLAIMS", "CONCLUSION",
    "CUM_DECISIONS", "CUM_HOURS", "CUM_SECONDS", "CUM_STEPS", "ERRATUM", "GROUPS",
    "LEARNED_STEPS", "MARGIN", "NEAR_DOORWAY_SHARE", "POSE_3D", "REAL_TIME", "SECONDS_PER_STEP",
    "SHORT", "UNIFORM_NEAR", "Claim", "Result", "Source", "Stat", "adjust", "all_claims",
    "badge", "band", "changed", "claim_p", "comparisons", "conclusions", "counts", "cut",
    "deciding", "describe", "errata", "evaluate", "family", "grid", "groups", "headline",
    "holm_changes", "holm_note", "identical_condition", "inline", "number", "paired_checks",
    "paired_note", "paired_would_change", "per_seed", "result", "said", "scorecard",
    "settled_claim", "shared_starts", "summary", "table", "uniform_near", "verdict_text",
    "weakest", "window",
]
