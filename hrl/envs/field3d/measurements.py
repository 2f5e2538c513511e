"""The humanoid's measurements, run, cached and checked by the engine like experiments.

Each is a :class:`hrl.experiments.registry.Measurement`: a frozen task whose units the runner
computes independently (in parallel, resuming, with manifests), under ``data/NAME/``.
"""

from __future__ import annotations

from hrl.experiments.registry import Measurement

#: The named measurements, in the order chapter 1 shows them.
MEASUREMENTS: dict[str, Measurement] = {}
