"""The 5 × 5 m field of thesis §2.3.2 (Fig. 2.2), built in code with ``dm_control.mjcf``.

Field coordinates: x ∈ [0, 5] to the right, y ∈ [0, 5] upwards in Fig. 2.2 (the robot's forward
at the start). Walls surround the field; two obstacles on the line x = 2.5, each a third of the
field's width long, leave a doorway a third wide in the middle (as in the 2D world of Fig. 2.1).
The start area (light green) and the goal area (red, within 2 m of the upper-right corner) are
drawn on the floor and do not collide.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from dm_control import mjcf

from hrl.core import checks
from hrl.envs.field3d import walker as walker_lib
from hrl.envs.field3d.geometry import FieldConfig

#: RGBA of the start and goal areas (Fig. 2.2: light green and red).
START_RGBA = (0.6, 0.95, 0.6, 0.6)
GOAL_RGBA = (0.95, 0.2, 0.2, 0.5)
#: Strips approximating the quarter disc of the goal area.
GOAL_STRIPS = 24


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
    walker_lib.set_physics_options(root, walker_config)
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
    # The drawn areas sit in a body of their own, fixed to the world: the collision search then
    # runs over the world body's floor and walls only, not over 25 geoms that never collide.
    markings = world.add("body", name="markings")
    x0, x1, y0, y1 = config.start_area
    _box(markings, "start_area", x0, x1, y0, y1, 0, 0.002, START_RGBA, collide=False)
    gx, gy = config.corner_f2
    edges = np.linspace(gx - config.goal_radius, gx, GOAL_STRIPS + 1)
    for i, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        reach = np.sqrt(max(config.goal_radius**2 - (gx - (a + b) / 2) ** 2, 0.0))
        _box(markings, f"goal_area{i}", a, b, gy - reach, gy, 0, 0.003, GOAL_RGBA,
             collide=False)
    frame = root.attach(walker_lib.build_walker(walker_config))
    frame.add("freejoint")
    return root


# ------------------------------------------------------------------------- Fig. 1.1's field
@dataclasses.dataclass(frozen=True)
class FootballConfig:
    """The football field of the RoboCup 3D simulation league as the thesis's Fig. 1.1 shows it.

    The thesis gives the field's size (12 × 8 m), two coloured goals and a ball; the goals', the
    ball's and the lines' sizes are ours, of the order of the league's at the time. Coordinates:
    the centre spot at the origin, x along the field towards the blue goal, z up.
    """

    length: float = 12.0
    """Length of the field, goal line to goal line (m), §1.3.1."""
    width: float = 8.0
    """Width of the field, touchline to touchline (m), §1.3.1."""
    goal_width: float = 1.4
    """Inner width of a goal between its posts (m)."""
    goal_height: float = 0.8
    """Height of the crossbar (m)."""
    goal_depth: float = 0.4
    """Depth of a goal behind the goal line (m)."""
    post_radius: float = 0.03
    """Radius of the posts and the crossbar (m)."""
    ball_radius: float = 0.042
    """Radius of the ball (m)."""
    ball_mass: float = 0.026
    """Mass of the ball (kg)."""
    line_width: float = 0.05
    """Width of the white lines (m)."""
    centre_circle_radius: float = 1.0
    """Radius of the centre circle (m)."""
    border: float = 1.0
    """Grass beyond the lines on every side (m)."""

    def __post_init__(self):
        for name in ("length", "width", "goal_width", "goal_height", "goal_depth",
                     "post_radius", "ball_radius", "ball_mass", "line_width",
                     "centre_circle_radius"):
            checks.number("FootballConfig", name, getattr(self, name), low=0, low_open=True)
        checks.number("FootballConfig", "goal_width", self.goal_width, high=self.width,
                      high_open=True)  # narrower than the field
        checks.number("FootballConfig", "border", self.border, low=0)

    @property
    def goal_centres(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The middles of the two goal lines (x, y): the yellow goal's, then the blue goal's."""
        return ((-self.length / 2, 0.0), (self.length / 2, 0.0))


#: RGBA of the two goals (the thesis: "two coloured goals"), the yellow one at x < 0.
GOAL_COLOURS = ((0.95, 0.85, 0.1, 1.0), (0.15, 0.35, 0.95, 1.0))
#: RGBA of the two robots' torsos, so that the two teams can be told apart.
TEAM_COLOURS = ((0.85, 0.25, 0.2, 1.0), (0.2, 0.4, 0.85, 1.0))
#: Segments approximating the centre circle.
CIRCLE_SEGMENTS = 48


def _line(parent, name, x0, y0, x1, y1, width):
    """A white line from (x0, y0) to (x1, y1) painted on the grass (no collision)."""
    length = float(np.hypot(x1 - x0, y1 - y0))
    angle = math.atan2(y1 - y0, x1 - x0)
    parent.add("geom", name=name, type="box", pos=[(x0 + x1) / 2, (y0 + y1) / 2, 0.001],
               size=[length / 2 + width / 2, width / 2, 0.001],
               euler=[0, 0, angle], rgba=[1, 1, 1, 1], contype=0, conaffinity=0)


def _goal(world, name, x, direction, config: FootballConfig, rgba):
    """A goal on the goal line at ``x``, opening towards the field (``direction`` = ±1 outwards)."""
    r, h, half, d = (config.post_radius, config.goal_height, config.goal_width / 2,
                     config.goal_depth)
    solid = dict(contype=walker_lib.WORLD_CONTYPE, conaffinity=walker_lib.WORLD_CONAFFINITY,
                 rgba=list(rgba))
    for side, y in (("left", -half - r), ("right", half + r)):
        world.add("geom", name=f"{name}_post_{side}", type="cylinder", size=[r, h / 2],
                  pos=[x + direction * r, y, h / 2], **solid)
        world.add("geom", name=f"{name}_side_{side}", type="box",
                  size=[d / 2, r / 2, h / 2], pos=[x + direction * d / 2, y, h / 2],
                  **dict(solid, rgba=list(rgba[:3]) + [0.5]))
    world.add("geom", name=f"{name}_bar", type="cylinder", size=[r, half + 2 * r],
              pos=[x + direction * r, 0, h], euler=[np.pi / 2, 0, 0], **solid)
    world.add("geom", name=f"{name}_back", type="box", size=[r / 2, half + r, h / 2],
              pos=[x + direction * d, 0, h / 2], **dict(solid, rgba=list(rgba[:3]) + [0.5]))
    world.add("geom", name=f"{name}_roof", type="box", size=[d / 2, half + r, r / 2],
              pos=[x + direction * d / 2, 0, h], **dict(solid, rgba=list(rgba[:3]) + [0.5]))


def build_football_field(config: FootballConfig | None = None,
                         walker_config: walker_lib.WalkerConfig | None = None,
                         robots: int = 2) -> tuple[mjcf.RootElement, list[str]]:
    """The 12 × 8 m football field of Fig. 1.1 with two goals, a ball and ``robots`` humanoids.

    Returns:
        The model, and the robots' name prefixes in it (``"red/"``, ``"blue/"``, …), each robot
        attached on a free joint and its torso in its team's colour. The ball is the body
        ``ball`` on a free joint.
    """
    config = config or FootballConfig()
    walker_config = walker_config or walker_lib.WalkerConfig()
    if not 0 <= robots <= len(TEAM_COLOURS):
        raise ValueError(f"robots must be in 0..{len(TEAM_COLOURS)}, got {robots}")
    root = mjcf.RootElement(model="football")
    root.compiler.angle = "radian"
    walker_lib.set_physics_options(root, walker_config)
    root.visual.headlight.ambient = [0.35, 0.35, 0.35]
    root.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    root.visual.__getattr__("global").offwidth = 1920
    root.visual.__getattr__("global").offheight = 1080
    root.visual.quality.shadowsize = 8192
    root.asset.add("texture", name="sky", type="skybox", builtin="gradient", width=512,
                   height=512, rgb1=[0.55, 0.7, 0.9], rgb2=[0.1, 0.15, 0.3])
    root.asset.add("texture", name="grass", type="2d", builtin="checker", width=512,
                   height=512, rgb1=[0.28, 0.56, 0.25], rgb2=[0.25, 0.52, 0.22])
    root.asset.add("material", name="grass", texture="grass",
                   texrepeat=[(config.length + 2 * config.border) / 2,
                              (config.width + 2 * config.border) / 2])
    world = root.worldbody
    half_l, half_w = config.length / 2, config.width / 2
    world.add("geom", name="floor", type="plane",
              size=[half_l + config.border, half_w + config.border, 0.1], material="grass",
              contype=walker_lib.WORLD_CONTYPE, conaffinity=walker_lib.WORLD_CONAFFINITY,
              friction=[walker_config.friction, 0.005, 0.0001])
    world.add("light", pos=[0, -3, 8], dir=[0, 0.35, -1], diffuse=[0.6, 0.6, 0.6],
              castshadow=True)
    w = config.line_width
    corners = [(-half_l, -half_w), (half_l, -half_w), (half_l, half_w), (-half_l, half_w)]
    for i, (a, b) in enumerate(zip(corners, corners[1:] + corners[:1], strict=True)):
        _line(world, f"boundary{i}", *a, *b, w)
    _line(world, "halfway", 0, -half_w, 0, half_w, w)
    angles = np.linspace(0, 2 * np.pi, CIRCLE_SEGMENTS + 1)
    rc = config.centre_circle_radius
    for i, (a, b) in enumerate(zip(angles[:-1], angles[1:], strict=True)):
        _line(world, f"circle{i}", rc * math.cos(a), rc * math.sin(a), rc * math.cos(b),
              rc * math.sin(b), w)
    for (x, _), direction, rgba, name in zip(config.goal_centres, (-1, 1), GOAL_COLOURS,
                                            ("goal_yellow", "goal_blue"), strict=True):
        _goal(world, name, x, direction, config, rgba)
    ball = world.add("body", name="ball", pos=[0, 0, config.ball_radius])
    ball.add("freejoint", name="ball")
    ball.add("geom", name="ball_geom", type="sphere", size=[config.ball_radius],
             mass=config.ball_mass, rgba=[1.0, 0.45, 0.05, 1],
             contype=walker_lib.WORLD_CONTYPE | walker_lib.ROBOT_CONTYPE,
             conaffinity=walker_lib.WORLD_CONAFFINITY | walker_lib.ROBOT_CONTYPE)
    prefixes = []
    for team, rgba in zip(("red", "blue"), TEAM_COLOURS[:robots], strict=False):
        robot = walker_lib.build_walker(walker_config)
        robot.model = team
        robot.find("geom", "torso_geom").rgba = list(rgba)
        frame = root.attach(robot)
        frame.add("freejoint")
        prefixes.append(f"{team}/")
    return root, prefixes


def free_joint_qpos(model, body: str) -> int:
    """The qpos address of the free joint that moves ``body`` (its own or its parent's)."""
    import mujoco

    b = model.body(body).id
    for candidate in (b, int(model.body_parentid[b])):
        for j in np.flatnonzero(model.jnt_bodyid == candidate):
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
                return int(model.jnt_qposadr[j])
    raise ValueError(f"no free joint moves body {body!r}")


def place_football_scene(model, data, walker_config: walker_lib.WalkerConfig,
                         stance_rad: np.ndarray, robots: dict[str, tuple[float, float, float]],
                         ball_xy: tuple[float, float], ball_radius: float) -> None:
    """Puts each robot standing in ``stance_rad`` at (x, y, heading) and the ball at ``ball_xy``.

    Each robot's free joint gets the pose :func:`hrl.envs.field3d.walker.place_standing` gives
    the robot alone on a floor (feet level, 1 mm above it); heading in rad, 0 facing +y, CCW.
    """
    import mujoco

    solo = mjcf.Physics.from_mjcf_model(walker_lib.standalone(walker_config))
    sm, sd = solo.model.ptr, solo.data.ptr
    mujoco.mj_resetData(model, data)
    for prefix, (x, y, heading) in robots.items():
        walker_lib.place_standing(sm, sd, stance_rad, (x, y), heading)
        source = walker_lib.root_qpos_index(sm)
        target = free_joint_qpos(model, prefix + "torso")
        data.qpos[target:target + 7] = sd.qpos[source:source + 7]
        data.qpos[walker_lib.joint_qpos_indices(model, prefix)] = stance_rad
        data.ctrl[walker_lib.actuator_indices(model, prefix)] = stance_rad
    ball = free_joint_qpos(model, "ball")
    data.qpos[ball:ball + 7] = [ball_xy[0], ball_xy[1], ball_radius, 1, 0, 0, 0]
    mujoco.mj_forward(model, data)
