"""The field task's geometry and constants, pure maths that imports without MuJoCo.

The field's shape (thesis §2.3.2, Fig. 2.2), the goal reward and fall threshold, and the maps
from a torso pose to the 4D state of §2.3.2 and from states into the spaces that options and
discovery read (field position, field pose).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hrl.core import checks, exact

#: Reward on reaching the goal area (Table 2.2).
GOAL_REWARD = 1000.0
#: Torso tilt from vertical (deg) beyond which the walker counts as fallen.
FALL_TILT_DEG = 60.0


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
        own = "FieldConfig"
        checks.number(own, "size", self.size, low=0, low_open=True)
        checks.number(own, "wall_height", self.wall_height, low=0, low_open=True)
        checks.number(own, "start_margin", self.start_margin, low=0, high=self.size / 4,
                      high_open=True)
        # the start area, the left half less the obstacles' half thickness and the margin on
        # each side, must keep a width
        checks.number(own, "wall_thickness", self.wall_thickness, low=0, low_open=True,
                      high=self.size - 4 * self.start_margin, high_open=True)
        # the goal area round the upper-right corner stays in the right half
        checks.number(own, "goal_radius", self.goal_radius, low=0, low_open=True,
                      high=self.size / 2)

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
    c, s = math.cos(heading), math.sin(heading)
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
    heading = wrap_angle(math.atan2(d[1], d[0]) - exact.atan2(v[..., 1], v[..., 0]))
    c, si = exact.cos(heading), exact.sin(heading)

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
        return np.concatenate([pose[..., :2], exact.cos(pose[..., 2:]), exact.sin(pose[..., 2:])],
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
        pose = np.column_stack([p[:, 0], p[:, 1], exact.atan2(p[:, 3], p[:, 2])])
        states = np.array([field_state(config, *q) for q in pose]).reshape(len(p), 4)
    else:
        raise ValueError(f"unknown space {space!r}; the field task's spaces: {', '.join(SPACES)}")
    return {"f1x": states[:, 0], "f1y": states[:, 1], "f2x": states[:, 2], "f2y": states[:, 3],
            "x": pose[:, 0], "y": pose[:, 1], "heading_deg": np.degrees(pose[:, 2])}
