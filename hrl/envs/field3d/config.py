"""The humanoid field task's settings, importable without MuJoCo.

What an experiment's frozen config says about the 3D world (thesis §2.3.2, Table 2.2): its
variant, time limit, geometry, fall threshold and stand-up motions, and the maps into the spaces
options and discovery read. Building the simulation (:meth:`HumanoidFieldConfig.make`) needs the
``3d`` extra.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable

import numpy as np

from hrl.core import checks
from hrl.envs.field3d.geometry import (
    FALL_TILT_DEG,
    SPACES,
    FieldConfig,
    describe,
    field_state,
    to_space,
)

#: The body and gait parameter sets (walker.WALKER_PRESETS, gait.GAIT_PRESETS).
VARIANTS = ("literal", "calibrated")
#: The stand-up motion sets (standup.MOTION_SETS): ours, and the published keyframes.
MOTION_SETS = ("adapted", "spec")


@dataclasses.dataclass(frozen=True)
class HumanoidFieldConfig:
    """Settings of the field task; the thesis's values are the defaults."""

    extra = "3d"
    """The optional dependencies its environment needs (MuJoCo and dm-control)."""

    variant: str = "calibrated"
    """Gait and body parameter set, 'calibrated' or 'literal' (gait.py, walker.py)."""
    time_limit: float = 3600.0
    """A run is cut after this many simulated seconds, stand-ups included (§2.3.2)."""
    field: FieldConfig = FieldConfig()
    """The field's geometry."""
    fall_tilt_deg: float = FALL_TILT_DEG
    """Torso tilt from vertical (deg) that counts as a fall."""
    standup_motions: str = "adapted"
    """Stand-up motions: 'adapted' (ours, see standup.py) or 'spec' (the published keyframes)."""

    def __post_init__(self):
        own = "HumanoidFieldConfig"
        checks.choice(own, "variant", self.variant, VARIANTS)
        checks.number(own, "time_limit", self.time_limit, low=0, low_open=True)
        if not isinstance(self.field, FieldConfig):
            checks.fail(own, "field", self.field, "a FieldConfig")
        checks.number(own, "fall_tilt_deg", self.fall_tilt_deg, low=0, high=180, low_open=True,
                      high_open=True)
        checks.choice(own, "standup_motions", self.standup_motions, MOTION_SETS)

    def make(self, rng: np.random.Generator):
        """The field task (a ``HumanoidField``), drawing its starts from ``rng``; needs ``3d``."""
        from hrl.envs.field3d.env import HumanoidField

        return HumanoidField(rng, self)

    @property
    def goal(self) -> tuple[float, ...]:
        """The goal as a state: standing on the goal corner, facing +y as at the start."""
        x, y = self.field.corner_f2
        return tuple(float(v) for v in field_state(self.field, x, y, 0.0))

    def project(self, space: str) -> Callable[[np.ndarray], np.ndarray] | None:
        """The map from states into ``space`` (:data:`SPACES`); None for the state."""
        if space not in SPACES:
            raise ValueError(f"unknown space {space!r}; the field task's spaces: "
                             f"{', '.join(SPACES)}")
        return None if space == "state" else functools.partial(to_space, self.field, space)

    def describe(self, space: str, points: np.ndarray) -> dict[str, np.ndarray]:
        """Columns for a table of points of ``space``: their states and field poses."""
        return describe(self.field, space, points)
