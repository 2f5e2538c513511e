"""What one unit of work computes: a learning experiment's seed, or a measurement's unit.

Both kinds are :class:`Job` s (:class:`hrl.jobs.learning.Experiment`,
:class:`hrl.jobs.measurement.Measurement`): the engine runs, caches, resumes, verifies and
recertifies them alike and knows nothing else of them. A job's results depend only on its frozen
configuration, the seed, and the code its :meth:`Job.code_roots` import.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import pandas as pd


class Job(Protocol):
    """A named, frozen unit of work that the engine runs seed by seed."""

    name: str
    """Its name, which is also its folder under ``data/``."""
    description: str
    """One line on what it computes and which thesis figure or table it serves."""
    chapter: int
    """The chapter that shows it."""
    seeds: int
    """How many units it declares (seed i is unit i)."""
    required_seeds: int | None
    """If set, the chapters may use a cache of at least this many finished seeds."""
    runs: int | None
    """Rows per unit (runs of a learning experiment); None where a unit gives as many as it
    gives (a measurement)."""
    ablation_of: str | None
    """The job this one varies, if it is an ablation."""
    extra: str | None
    """The optional dependency group (``pip install -e '.[EXTRA]'``) it needs, if any."""

    def config(self) -> dict:
        """Everything that determines the results, as plain JSON data (for the manifest)."""

    def code_roots(self) -> tuple[str, ...]:
        """The modules whose import closure is the code that can change its results."""

    def prepare(self) -> None:
        """Set-up once per process before units run (compiling kernels); workers inherit it."""

    def run(self, seed: int, runs: int | None = None) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """Unit ``seed``'s rows (``seed`` and ``run`` first) and arrays; the same on every call.

        ``runs``: only the first this many runs, exactly the first rows of the whole unit (for a
        job whose rows are runs; None: the whole unit).
        """
