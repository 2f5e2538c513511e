"""A measurement of the humanoid (its gait, its stand-ups, its speed, its renders) as a job.

A :class:`Measurement` is a :class:`hrl.jobs.Job` whose units are the seeds: unit i is the i-th
setting, stage, variant or figure of its task, each unit's rows numbered from 0 in ``run``,
however many a unit gives. Its tasks are in :mod:`hrl.jobs.field3d.tasks`.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Protocol

import numpy as np
import pandas as pd

from hrl.core import checks


class Task(Protocol):
    """What a measurement computes: a frozen dataclass of its settings, in independent units."""

    units: int
    """How many units (unit i is the measurement's 'seed' i)."""

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The rows and the arrays of one unit; the same on every call."""


@dataclasses.dataclass(frozen=True)
class Measurement:
    """A named measurement of the humanoid (its gait, its stand-ups, its speed, its renders).

    The engine runs, caches, resumes and checks it like an experiment: its units are the
    experiment's seeds, each unit's rows numbered from 0 in the ``run`` column, however many a
    unit gives.
    """

    name: str
    """Its name, which is also its folder under ``data/``."""
    description: str
    """One line on what it measures and what it serves (a figure, a table, a choice)."""
    task: Task
    """What to compute, in units."""
    chapter: int = 1
    """The chapter that shows it."""
    required_seeds = None
    """Every unit is needed."""
    runs = None
    """Rows per unit: as many as a unit gives."""
    ablation_of = None
    """A measurement varies no other."""
    extra = "3d"
    """The humanoid's measurements need MuJoCo and dm-control."""

    def __post_init__(self):
        checks.number(f"Measurement({self.name!r})", "chapter", self.chapter, low=1,
                      integer=True)

    @property
    def seeds(self) -> int:
        """Its units."""
        return self.task.units

    def code_roots(self) -> tuple[str, ...]:
        """This module (which numbers a unit's rows) and its task's (and what they import)."""
        return (__name__, type(self.task).__module__)

    def prepare(self) -> None:
        """Nothing to prepare."""

    def run(self, seed: int, runs: int | None = None
            ) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """Unit ``seed``'s rows, numbered from 0 in ``run``, and its arrays.

        A unit is indivisible: ``runs`` must be None.
        """
        if runs is not None:
            raise ValueError(f"{self.name}'s units are not made of runs: a unit is run whole")
        rows, arrays = self.task.run(seed)
        rows.insert(0, "seed", seed)
        rows.insert(1, "run", np.arange(len(rows)))
        return rows, arrays

    def config(self) -> dict:
        """Everything that determines the results, as plain JSON data (for the manifest)."""
        return json.loads(json.dumps({"task_type": type(self.task).__name__,
                                      "task": dataclasses.asdict(self.task)}))
