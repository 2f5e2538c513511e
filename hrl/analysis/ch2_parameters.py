"""Tables 2.1 and 2.2: the learners' parameters, ours beside the thesis's.

Ours are read from an experiment's configuration (the 2D world's for Table 2.1, the humanoid
field's for Table 2.2), the thesis's from :mod:`hrl.analysis.thesis`.
"""

from __future__ import annotations

from operator import attrgetter

import pandas as pd

from hrl.analysis import thesis
from hrl.analysis.tables import plain
from hrl.envs.field3d import geometry

#: The learning rows that Tables 2.1 and 2.2 share: key of thesis.TABLE_2_1 / TABLE_2_2 →
#: (reader's label, where the experiment holds it).
_LEARNING_ROWS = {
    "alpha": ("Learning rate α", attrgetter("hedger.alpha")),
    "gamma": ("Discount factor γ", attrgetter("hedger.gamma")),
    "epsilon": ("Exploration rate ε", attrgetter("agent.epsilon")),
    "k_min": ("Min. nearest neighbours k_min", attrgetter("hedger.k_min")),
    "k_max": ("Max. nearest neighbours k_max", attrgetter("hedger.k_max")),
    "d_max": ("Max. neighbour distance d_max (m)", attrgetter("hedger.d_max")),
    "h": ("Bandwidth h (m)", attrgetter("hedger.h")),
}


_Q_DEFAULT_ROW = {"q_default": ("Default value of an unknown prediction q_default",
                                attrgetter("hedger.q_default"))}


#: Table 2.1's rows, in the 2D world; q_default is not in the thesis.
TABLE_2_1_ROWS = {
    **_LEARNING_ROWS,
    "goal_reward": ("Reward at the goal", attrgetter("env.goal_reward")),
    "goal_radius": ("Goal radius: reward if dist(s, g) < this (m)", attrgetter("env.goal_radius")),
    **_Q_DEFAULT_ROW,
}


def _field3d_goal_reward(_experiment) -> float:
    """The field task's reward at the goal (a constant of the task, not of its configuration)."""
    return geometry.GOAL_REWARD


#: Table 2.2's rows, in the humanoid field: the goal reward is the field task's constant, the
#: goal radius the field's; the time limit is from §2.3.2's text, q_default not in the thesis.
TABLE_2_2_ROWS = {
    **_LEARNING_ROWS,
    "goal_reward": ("Reward at the goal", _field3d_goal_reward),
    "goal_radius": ("Goal radius: reward if |f₂| < this (m)",
                    attrgetter("env.field.goal_radius")),
    "time_limit": ("Run cut after (simulated s)", attrgetter("env.time_limit")),
    **_Q_DEFAULT_ROW,
}


def parameter_values(experiment, rows, printed) -> list[tuple[str, float, float | None]]:
    """(label, ours, thesis's) for each of ``rows``: key → (label, value in an experiment).

    Ours are read from ``experiment``'s configuration, the thesis's from ``printed`` (key →
    value); a key that ``printed`` lacks has None, a value the thesis does not state.
    """
    return [(text, value(experiment), printed.get(key)) for key, (text, value) in rows.items()]


def parameter_table(values, source: str) -> pd.DataFrame:
    """A parameter table for reading: parameter, ours, the thesis's ("not stated" where none).

    ``values`` come from :func:`parameter_values`; ``source`` names the thesis's table.
    """
    return pd.DataFrame(
        [(text, plain(ours), "not stated" if theirs is None else plain(theirs))
         for text, ours, theirs in values],
        columns=["Parameter", "Ours", f"Thesis ({source})"])


def table_2_1_values(experiment) -> list[tuple[str, float, float | None]]:
    """(label, ours, thesis's) for each parameter of Table 2.1, the 2D experiments'.

    Ours are read from ``experiment``'s configuration; a last row gives the default value of an
    unknown prediction, which the thesis does not state (None).
    """
    return parameter_values(experiment, TABLE_2_1_ROWS, thesis.TABLE_2_1)


def table_2_1(experiment) -> pd.DataFrame:
    """Table 2.1 for reading: parameter, ours, the thesis's ("not stated" where it has none)."""
    return parameter_table(table_2_1_values(experiment), "Table 2.1")


def table_2_2_values(experiment) -> list[tuple[str, float, float | None]]:
    """(label, ours, thesis's) for each parameter of Table 2.2, the 3D experiments'.

    Ours are read from ``experiment``'s configuration; the last two rows give the time limit of
    a run (the thesis's from §2.3.2's text) and the default value of an unknown prediction,
    which the thesis does not state (None).
    """
    return parameter_values(experiment, TABLE_2_2_ROWS,
                            {**thesis.TABLE_2_2, "time_limit": thesis.TIME_LIMIT_3D})


def table_2_2(experiment) -> pd.DataFrame:
    """Table 2.2 for reading: parameter, ours, the thesis's ("not stated" where it has none)."""
    return parameter_table(table_2_2_values(experiment), "Table 2.2")
