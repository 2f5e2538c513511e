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

from hrl.envs.field3d import arena, sim, walker

#: Reward on reaching the goal area (Table 2.2).
GOAL_REWARD = 1000.0


def in_torso_frame(point: tuple[float, float], x: float, y: float, heading: float
                   ) -> np.ndarray:
    """``point`` (field coordinates) relative to a torso at (x, y) facing ``heading``.

    Returns (right, forward) coordinates: the torso's x axis points to its right, its y axis to
    its front; heading is counter-clockwise with 0 facing +y.
    """
    dx, dy = point[0] - x, point[1] - y
    c, s = np.cos(heading), np.sin(heading)
    return np.array([c * dx + s * dy, -s * dx + c * dy])


def field_state(config: arena.FieldConfig, x: float, y: float, heading: float) -> np.ndarray:
    """The 4D state (f1x, f1y, f2x, f2y) of §2.3.2 for a torso pose."""
    return np.concatenate([in_torso_frame(config.corner_f1, x, y, heading),
                           in_torso_frame(config.corner_f2, x, y, heading)])


def field_pose(config: arena.FieldConfig, states) -> np.ndarray:
    """(x, y, heading) of the torso from 4D states (shape (4,) or (n, 4)); inverts field_state.

    f2 − f1, seen from the torso, is the field's vector from f1 to f2 turned by −heading, so
    heading = angle(F2 − F1) − angle(f2 − f1); each corner then gives the position,
    F_i − R(heading)·f_i, and the two are averaged. Heading in [−π, π).
    """
    s = np.asarray(states, dtype=float)
    f1, f2 = s[..., 0:2], s[..., 2:4]
    c1, c2 = np.asarray(config.corner_f1), np.asarray(config.corner_f2)
    d = c2 - c1
    v = f2 - f1
    heading = sim.wrap_angle(np.arctan2(d[1], d[0]) - np.arctan2(v[..., 1], v[..., 0]))
    c, si = np.cos(heading), np.sin(heading)

    def position(corner, f):
        return corner[0] - (c * f[..., 0] - si * f[..., 1]), corner[1] - (si * f[..., 0]
                                                                        + c * f[..., 1])

    (x1, y1), (x2, y2) = position(c1, f1), position(c2, f2)
    return np.stack([(x1 + x2) / 2, (y1 + y2) / 2, heading], axis=-1)


#: The spaces an option's sub-goal or discovery's concepts can live in.
SPACES = {
    "state": "the 4D state (f1x, f1y, f2x, f2y) itself",
    "field": "the field position (x, y), m",
    "pose": "the field position and heading as a unit vector, (x, y, cos θ, sin θ)",
}


def to_space(config: arena.FieldConfig, space: str, states) -> np.ndarray:
    """4D states (shape (4,) or (n, 4)) mapped into ``space`` (one of :data:`SPACES`).

    ``"pose"`` writes the heading θ as (cos θ, sin θ): no wrap at ±π, and for small turns the
    distance is the angle in radians, weighed like metres.
    """
    if space == "state":
        return np.asarray(states, dtype=float)
    pose = field_pose(config, states)
    if space == "field":
        return pose[..., :2]
    if space == "pose":
        return np.concatenate([pose[..., :2], np.cos(pose[..., 2:]), np.sin(pose[..., 2:])],
                              axis=-1)
    raise ValueError(f"unknown space {space!r}; the field task's spaces: {', '.join(SPACES)}")


def describe(config: arena.FieldConfig, space: str, points) -> dict[str, np.ndarray]:
    """Columns for a table of points of ``space`` (n, dim): where each is on the field.

    The 4D state and the field pose (x, y, heading in degrees) for 'state' and 'pose' points;
    the position alone for 'field' points.
    """
    p = np.asarray(points, dtype=float)
    if space == "field":
        return {"x": p[:, 0], "y": p[:, 1]}
    if space == "state":
        states = p
        pose = field_pose(config, p)
    elif space == "pose":
        pose = np.column_stack([p[:, 0], p[:, 1], np.arctan2(p[:, 3], p[:, 2])])
        states = np.array([field_state(config, *q) for q in pose]).reshape(len(p), 4)
    else:
        raise ValueError(f"unknown space {space!r}; the field task's spaces: {', '.join(SPACES)}")
    return {"f1x": states[:, 0], "f1y": states[:, 1], "f2x": states[:, 2], "f2y": states[:, 3],
            "x": pose[:, 0], "y": pose[:, 1], "heading_deg": np.degrees(pose[:, 2])}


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

    def __init__(self, config: arena.FieldConfig, rng: np.random.Generator):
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
