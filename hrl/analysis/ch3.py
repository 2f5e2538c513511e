"""What chapter 3 computes from the cached runs: how the options are used and pre-trained."""

from __future__ import annotations

import numpy as np
import pandas as pd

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
