"""What chapter 3 computes from the cached runs.

How the options are used and pre-trained, and what its tests of the ranking say.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from hrl.analysis.tables import p_value

#: Chapter 3's learners, in the order of Table 3.3: the thesis's three, then our ablation.
LEARNERS_3 = {"flat": "2d-flat-wa", "init": "2d-option-init", "uninit": "2d-option-uninit",
              "greedy": "2d-option-init-greedy", "gauss": "2d-option-uninit-reward-gauss"}


def chosen_when_offered(runs: pd.DataFrame) -> float:
    """The share of the decisions at which an option was offered that chose it."""
    return float(runs.option_calls.sum() / runs.option_offered.sum())


def unmoved_share(runs: pd.DataFrame, cut_only: bool = True) -> float:
    """The share of primitive steps that did not move (blocked moves).

    In the runs cut at the step limit (``cut_only``), or in all runs.
    """
    if cut_only:
        runs = runs[~runs.reached_goal.astype(bool)]
    return float(runs.unmoved_steps.sum() / runs.steps.sum())


def pretraining_runs(steps: dict) -> pd.DataFrame:
    """A runs table (seed, run, steps) from each experiment's pre-training steps per run."""
    return pd.concat([pd.DataFrame({"seed": seed, "run": np.arange(len(s)), "steps": s})
                      for seed, s in sorted(steps.items())], ignore_index=True)


#: Each step of the ranking of §3.5, by the pair Table 3.A tests, as the text names it.
LEADS_3 = {("flat", "init"): "the pre-initialised option's lead over the flat learner",
           ("flat", "uninit"): "the uninitialised option's lead over the flat learner",
           ("init", "uninit"): "the pre-initialised option's lead over the uninitialised one"}
#: The thesis's ranking, best first: the pre-initialised option, the uninitialised, flat.
THESIS_ORDER_3 = ["init", "uninit", "flat"]


def ranking_verdict(tests: pd.DataFrame, means: dict, alpha: float = 0.05) -> str:
    """What the ranking of the means can claim: its order, and which of its steps are significant.

    Args:
        tests: Table 3.A's tests (``a``, ``b``, ``p_steps``), one-sided as in the thesis.
        means: each learner's mean cumulative primitive steps.
        alpha: the level of each test.
    """
    order = sorted(THESIS_ORDER_3, key=lambda k: means[k])
    held = [LEADS_3[t.a, t.b] for t in tests.itertuples() if t.p_steps < alpha]
    if not held:
        steps = "none is significant in primitive steps"
    elif len(held) == len(LEADS_3):
        steps = "all three are significant in primitive steps"
    else:
        steps = (f"only {' and '.join(held)} {'is' if len(held) == 1 else 'are'} significant "
                 "in primitive steps")
    ours = ("it is the thesis's (the pre-initialised option first, the uninitialised second, "
            "flat last)" if order == THESIS_ORDER_3 else "it is not the thesis's")
    return (f"the order of the means can, and {ours}; but of its three steps {steps} (Table 3.A, "
            "one-sided as in the thesis).")


def leads_said(p_init: float, p_uninit: float, judged_init: str, judged_uninit: str,
               alpha: float = 0.05) -> str:
    """The two options' leads over the flat learner, one-sided as in the thesis and as judged.

    ``p_init``, ``p_uninit``: Table 3.A's one-sided p of each lead; ``judged_*``: what the
    scorecard's two-sided test of the same claim says (its verdict in words).
    """
    first = "significant" if p_init < alpha else "not significant"
    second = "is too" if p_uninit < alpha else "is not"
    return (f"one-sided as in the thesis, the pre-initialised one's lead is {first} "
            f"(p = {p_value(p_init)}) and the uninitialised one's {second} "
            f"(p = {p_value(p_uninit)}); two-sided, as the scorecard tests, the first claim "
            f"{judged_init} and the second {judged_uninit}")
