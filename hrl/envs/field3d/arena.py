"""The 5 × 5 m field of thesis §2.3.2 (Fig. 2.2), built in code with ``dm_control.mjcf``.

Field coordinates: x ∈ [0, 5] to the right, y ∈ [0, 5] upwards in Fig. 2.2 (the robot's forward
at the start). Walls surround the field; two obstacles on the line x = 2.5, each a third of the
field's width long, leave a doorway a third wide in the middle (as in the 2D world of Fig. 2.1).
The start area (light green) and the goal area (red, within 2 m of the upper-right corner) are
drawn on the floor and do not collide.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from dm_control import mjcf

from hrl.envs.field3d import walker as walker_lib

#: RGBA of the start and goal areas (Fig. 2.2: light green and red).
START_RGBA = (0.6, 0.95, 0.6, 0.6)
GOAL_RGBA = (0.95, 0.2, 0.2, 0.5)
#: Strips approximating the quarter disc of the goal area.
GOAL_STRIPS = 24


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
    def corner_f1(self) -> tuple[float, float]:
        """The upper-left corner (f1 of the state)."""
        return (0.0, self.size)

    @property
    def corner_f2(self) -> tuple[float, float]:
        """The upper-right corner, the goal area's centre (f2 of the state)."""
        return (self.size, self.size)


def _box(parent, name, x0, x1, y0, y1, z0, z1, rgba, collide=True):
    parent.add("geom", name=name, type="box",
               pos=[(x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2],
               size=[(x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2], rgba=list(rgba),
               contype=walker_lib.WORLD_CONTYPE if collide else 0,
               conaffinity=walker_lib.WORLD_CONAFFINITY if collide else 0)


def build_field(config: FieldConfig | None = None,
                walker_config: walker_lib.WalkerConfig | None = None) -> mjcf.RootElement:
    """The field with the walker attached on a free joint (its names prefixed ``nao/``)."""
    config = config or FieldConfig()
    walker_config = walker_config or walker_lib.WalkerConfig()
    root = mjcf.RootElement(model="field3d")
    root.compiler.angle = "radian"
    root.option.timestep = walker_config.timestep
    root.option.integrator = "implicitfast"
    root.visual.headlight.ambient = [0.4, 0.4, 0.4]
    root.visual.__getattr__("global").offwidth = 1280
    root.visual.__getattr__("global").offheight = 960
    root.asset.add("texture", name="grid", type="2d", builtin="checker", width=512, height=512,
                   rgb1=[0.35, 0.55, 0.35], rgb2=[0.32, 0.5, 0.32])
    root.asset.add("material", name="grid", texture="grid", texrepeat=[5, 5])
    s, t, h = config.size, config.wall_thickness, config.wall_height
    world = root.worldbody
    world.add("geom", name="floor", type="plane", size=[s / 2 + 1, s / 2 + 1, 0.1],
              pos=[s / 2, s / 2, 0], material="grid", contype=walker_lib.WORLD_CONTYPE,
              conaffinity=walker_lib.WORLD_CONAFFINITY,
              friction=[walker_config.friction, 0.005, 0.0001])
    world.add("light", pos=[s / 2, s / 2, 6], dir=[0, 0, -1], diffuse=[0.6, 0.6, 0.6])
    wall = (0.8, 0.8, 0.75, 1)
    _box(world, "wall_left", -t, 0, -t, s + t, 0, h, wall)
    _box(world, "wall_right", s, s + t, -t, s + t, 0, h, wall)
    _box(world, "wall_bottom", 0, s, -t, 0, 0, h, wall)
    _box(world, "wall_top", 0, s, s, s + t, 0, h, wall)
    for i, (x0, x1, y0, y1) in enumerate(config.obstacles):
        _box(world, f"obstacle{i}", x0, x1, y0, y1, 0, h, (0.55, 0.4, 0.3, 1))
    x0, x1, y0, y1 = config.start_area
    _box(world, "start_area", x0, x1, y0, y1, 0, 0.002, START_RGBA, collide=False)
    gx, gy = config.corner_f2
    edges = np.linspace(gx - config.goal_radius, gx, GOAL_STRIPS + 1)
    for i, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        reach = np.sqrt(max(config.goal_radius**2 - (gx - (a + b) / 2) ** 2, 0.0))
        _box(world, f"goal_area{i}", a, b, gy - reach, gy, 0, 0.003, GOAL_RGBA, collide=False)
    frame = root.attach(walker_lib.build_walker(walker_config))
    frame.add("freejoint")
    return root
