"""A measurement of the humanoid (its gait, its stand-ups, its speed, its renders) as a job.

A :class:`Measurement` is a :class:`hrl.jobs.Job` whose units are the seeds: unit i is the i-th
setting, stage, variant or figure of its task, each unit's rows numbered from 0 in ``run``,
however many a unit gives. Its tasks are in the modules of :mod:`hrl.jobs.field3d`, one per
family (the calibration, the stand-ups' search, the gait report, the renders, the videos), each
its own code identity.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Protocol

import numpy as np
import pandas as pd

from hrl.core import checks

#: A setting of the body's and the gait's parameters, as (name, value) pairs in a fixed order.
Setting = tuple[tuple[str, float], ...]


def check_setting(owner: str, field: str, setting: Setting) -> None:
    """A ValueError unless every value of the (name, value) pairs is a finite number."""
    for name, value in setting:
        checks.number(owner, f"{field} {name}", value)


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
        """This module (which numbers a unit's rows), its task's, and those of the jobs it holds.

        A job it holds (an experiment a video replays) runs its own code: a discovering one's
        includes discovery's module.
        """
        held = [r for job in _held_jobs(self.task) for r in job.code_roots()]
        return tuple(dict.fromkeys((__name__, type(self.task).__module__, *held)))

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
                                      "task": _plain(self.task)}))


def _is_job(value) -> bool:
    return callable(getattr(value, "config", None)) and hasattr(value, "name")


def _held_jobs(task) -> list:
    """The jobs a task holds, anywhere in its fields (the experiments a video replays)."""
    held = []
    _mapped(task, held.append)
    return held


def _plain(task):
    """A task's settings as plain data.

    A job it holds (an experiment a video replays) is its name and its own
    :meth:`~hrl.jobs.Job.config`, as that job's manifest records it.
    """
    return _mapped(task, lambda job: {"name": job.name, "config": job.config()})


def _mapped(value, on_job):
    """``value`` as plain data, with every job it holds replaced by ``on_job(job)``."""
    if _is_job(value):
        return on_job(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _mapped(getattr(value, f.name), on_job)
                for f in dataclasses.fields(value)}
    if isinstance(value, tuple | list):
        return [_mapped(v, on_job) for v in value]
    if isinstance(value, dict):
        return {k: _mapped(v, on_job) for k, v in value.items()}
    return value
