"""The humanoid field task's configuration and geometry, importable without MuJoCo.

What an experiment's frozen config says about the 3D world (thesis §2.3.2, Table 2.2): the
field's geometry, the task's settings, and the pure maths that maps a torso pose to the 4D state
and states into the spaces that options and discovery read. Building the simulation itself
(:meth:`HumanoidFieldConfig.make`) needs the ``3d`` extra.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable

import numpy as np

#: Reward on reaching the goal area (Table 2.2).
GOAL_REWARD = 1000.0
#: Torso tilt from vertical (deg) beyond which the walker counts as fallen.
FALL_TILT_DEG = 60.0
#: The body and gait parameter sets (walker.WALKER_PRESETS, gait.GAIT_PRESETS).
VARIANTS = ("literal", "calibrated")
#: The stand-up motion sets (standup.MOTION_SETS): ours, and the published keyframes.
MOTION_SETS = ("adapted", "spec")


@dataclasses.dataclass(frozen=True)
class FieldConfig:
    """Geometry of the field (§2.3.2; the ledger's 'Field and start')."""

    size: float = 5.0
    """Side of the square field (m)."""
    wall_height: float = 0.3
    """Height of the walls and obstacles (m)."""
    wall_thickness: float = 0.1
    """Thickness of the walls and obstacles (m); the field's inside stays size × size."""
    start_margin: float = 0.4
    """Distance (m) kept between the start area and any wall or obstacle (§2.3.2's border)."""
    goal_radius: float = 2.0
    """The goal area: within this distance (m) of the upper-right corner (Table 2.2)."""

    def __post_init__(self):
        if not self.size > 0:
            raise ValueError(f"size must be > 0, got {self.size}")
        if not 0 <= self.start_margin < self.size / 4:
            raise ValueError(f"start_margin must be in [0, size/4), got {self.start_margin}")

    @property
    def obstacles(self) -> tuple[tuple[float, float, float, float], ...]:
        """The two obstacles as (x_min, x_max, y_min, y_max) rectangles."""
        half = self.wall_thickness / 2
        mid, third = self.size / 2, self.size / 3
        return ((mid - half, mid + half, 0.0, third),
                (mid - half, mid + half, 2 * third, self.size))

    @property
    def start_area(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the start area: the left half less the margin."""
        m = self.start_margin
        return (m, self.size / 2 - self.wall_thickness / 2 - m, m, self.size - m)

    @property
    def doorway(self) -> tuple[float, float]:
        """The doorway's centre, between the two obstacles: the field's centre."""
        return (self.size / 2, self.size / 2)

    @property
    def corner_f1(self) -> tuple[float, float]:
        """The upper-left corner (f1 of the state)."""
        return (0.0, self.size)

    @property
    def corner_f2(self) -> tuple[float, float]:
        """The upper-right corner, the goal area's centre (f2 of the state)."""
        return (self.size, self.size)


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [−π, π)."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def in_torso_frame(point: tuple[float, float], x: float, y: float, heading: float
                   ) -> np.ndarray:
    """``point`` (field coordinates) relative to a torso at (x, y) facing ``heading``.

    Returns (right, forward) coordinates: the torso's x axis points to its right, its y axis to
    its front; heading is counter-clockwise with 0 facing +y.
    """
    dx, dy = point[0] - x, point[1] - y
    c, s = np.cos(heading), np.sin(heading)
    return np.array([c * dx + s * dy, -s * dx + c * dy])


def field_state(config: FieldConfig, x: float, y: float, heading: float) -> np.ndarray:
    """The 4D state (f1x, f1y, f2x, f2y) of §2.3.2 for a torso pose."""
    return np.concatenate([in_torso_frame(config.corner_f1, x, y, heading),
                           in_torso_frame(config.corner_f2, x, y, heading)])


def field_pose(config: FieldConfig, states) -> np.ndarray:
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
    heading = wrap_angle(np.arctan2(d[1], d[0]) - np.arctan2(v[..., 1], v[..., 0]))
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


def to_space(config: FieldConfig, space: str, states) -> np.ndarray:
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


def describe(config: FieldConfig, space: str, points) -> dict[str, np.ndarray]:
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
        if self.variant not in VARIANTS:
            raise ValueError(f"unknown variant {self.variant!r}; expected one of {list(VARIANTS)}")
        if self.standup_motions not in MOTION_SETS:
            raise ValueError(f"unknown stand-up motion set {self.standup_motions!r}; expected "
                             f"one of {list(MOTION_SETS)}")
        if not self.time_limit > 0:
            raise ValueError(f"time_limit must be > 0, got {self.time_limit}")

    def make(self, rng: np.random.Generator):
        """The field task (:class:`hrl.envs.field3d.env.HumanoidField`), drawing its starts from
        ``rng``; needs the ``3d`` extra.
        """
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
