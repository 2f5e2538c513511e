"""The field task of thesis §2.3.2, in the style of dm-control's suite.

A Physics with named state queries, and a Task that draws starts and computes the observation
and reward.

The state is s = (f1x, f1y, f2x, f2y): the upper-left corner f1 and the upper-right corner f2
(the goal area's centre) in the torso's frame, x to its right, y to its front. Reward 1000 when
|f2| < 2 m (Table 2.2).
"""

from __future__ import annotations

import numpy as np
from dm_control import mujoco as dm_mujoco

from hrl.envs.field3d import sim, walker
from hrl.envs.field3d.geometry import GOAL_REWARD, FieldConfig, field_state


class FieldPhysics(dm_mujoco.Physics):
    """Physics of the field with the walker's named state queries."""

    def root_index(self) -> int:
        """qpos address of the walker's free joint."""  # noqa: D403
        return walker.root_qpos_index(self.model.ptr)

    def torso_pose(self) -> tuple[float, float, float, float]:
        """(x, y, heading, tilt) of the torso; angles in rad."""
        return sim.torso_pose(self.data.qpos, self.root_index())

    def torso_forward_z(self) -> float:
        """Vertical component of the torso's forward axis (> 0: lying on its back)."""
        return float(self.named.data.xmat["nao/torso"].reshape(3, 3)[2, 1])


class FieldTask:
    """Starts, observations and rewards of the field task.

    Args:
        config: the field's geometry.
        rng: draws the start positions.
    """

    def __init__(self, config: FieldConfig, rng: np.random.Generator):
        self.config = config
        self._rng = rng

    def sample_start(self) -> tuple[float, float]:
        """A start position uniform in the start area (left half, a margin from the walls)."""
        x0, x1, y0, y1 = self.config.start_area
        return float(self._rng.uniform(x0, x1)), float(self._rng.uniform(y0, y1))

    def get_observation(self, physics: FieldPhysics) -> np.ndarray:
        """The 4D state of §2.3.2."""
        x, y, heading, _ = physics.torso_pose()
        return field_state(self.config, x, y, heading)

    def in_goal(self, physics: FieldPhysics) -> bool:
        """Whether |f2| < goal radius."""
        x, y, _, _ = physics.torso_pose()
        gx, gy = self.config.corner_f2
        return bool(np.hypot(gx - x, gy - y) < self.config.goal_radius)

    def get_reward(self, physics: FieldPhysics) -> float:
        """1000 in the goal area, else 0 (Table 2.2)."""
        return GOAL_REWARD if self.in_goal(physics) else 0.0
