"""The continuous 2D two-room world of thesis §1.4 and §2.3.1 (Fig. 2.1).

The agent is a point in a 105 × 50 m field split by two obstacles into two rooms joined by a
10 m doorway. Each action moves it 5 m up, down, left or right; a move whose straight segment
would touch an obstacle or leave the field fails and the agent stays put (the step still counts).
Arriving within 5 m of the goal pays 1000 and ends the run; every other step pays 0 (or a cost,
``step_reward``, which a search over the thesis's open readings tries); a run is cut after 1000
steps.
"""

from __future__ import annotations

import dataclasses
import math

import dm_env
import numpy as np
from dm_env import specs

from hrl.core import checks

#: Action indices, in the thesis's order (§1.4): up, down, left, right.
UP, DOWN, LEFT, RIGHT = 0, 1, 2, 3
ACTION_NAMES = ("up", "down", "left", "right")
#: Unit displacement of each action.
DIRECTIONS = np.array([[0.0, 1.0], [0.0, -1.0], [-1.0, 0.0], [1.0, 0.0]])

#: The longest run a configuration may ask for: the compiled run reserves room for two samples
#: a step in every learner before it starts (about 3 kB a step each, index nodes included), and
#: 100 times the thesis's 1000-step limit (§2.3.1) is already far beyond any run of ours.
MAX_STEPS_MAX = 100_000

Box = tuple[float, float, float, float]  # (x_min, x_max, y_min, y_max), closed


@dataclasses.dataclass(frozen=True)
class TwoRoomConfig:
    """Geometry and reward of the 2D world (the ledger's 'The 2D world')."""

    width: float = 105.0
    """Field extent along x in metres (Fig. 2.1)."""
    height: float = 50.0
    """Field extent along y in metres (Fig. 2.1)."""
    obstacles: tuple[Box, ...] = ((50.0, 55.0, 0.0, 20.0), (50.0, 55.0, 30.0, 50.0))
    """Closed rectangles the agent may not touch; they leave a doorway at y in (20, 30)."""
    step_size: float = 5.0
    """Length of every move in metres (§1.4)."""
    start_area: Box = (0.0, 45.0, 0.0, 50.0)
    """Starts are uniform in this rectangle (§2.3.1)."""
    goal: tuple[float, float] = (95.0, 5.0)
    """Centre of the goal area (§2.3.1)."""
    goal_radius: float = 5.0
    """The run ends on arriving strictly closer than this to the goal (Table 2.1)."""
    goal_reward: float = 1000.0
    """Reward for reaching the goal (Table 2.1)."""
    step_reward: float = 0.0
    """Reward of every other step, the last of a cut run included: 0 in the ledger's reading
    (Table 2.1 gives the goal's reward alone); a negative value is a cost per step, with which
    the reverse experience cache, replayed at every non-zero reward, replays at every step."""
    max_steps: int = 1000
    """A run is cut after this many steps (§2.3.1)."""

    def __post_init__(self):
        own = "TwoRoomConfig"
        for field in ("width", "height", "step_size", "goal_radius"):
            checks.number(own, field, getattr(self, field), low=0, low_open=True)
        checks.number(own, "goal_reward", self.goal_reward)
        checks.number(own, "step_reward", self.step_reward)
        checks.number(own, "max_steps", self.max_steps, low=1, high=MAX_STEPS_MAX, integer=True)
        if not isinstance(self.obstacles, (tuple, list)):
            checks.fail(own, "obstacles", self.obstacles, "a tuple of boxes")
        for i, box in enumerate(self.obstacles):
            self._check_box(f"obstacles[{i}]", box)
        self._check_box("start_area", self.start_area)
        checks.sequence(own, "goal", self.goal, length=2)
        gx, gy, r = *self.goal, self.goal_radius
        # The goal area must reach into the field (its centre may lie outside, as a half-plane
        # of a goal does), and not lie wholly inside an obstacle, which no move can touch.
        if np.hypot(gx - np.clip(gx, 0, self.width), gy - np.clip(gy, 0, self.height)) >= r:
            checks.fail(own, "goal", self.goal, f"a point closer than goal_radius ({r}) to "
                        f"the field [0, {self.width}] x [0, {self.height}]")
        for bx0, bx1, by0, by1 in self.obstacles:
            if bx0 + r <= gx <= bx1 - r and by0 + r <= gy <= by1 - r:
                checks.fail(own, "goal", self.goal, "a point whose goal area reaches out of "
                            f"every obstacle (goal_radius {r})")

    def _check_box(self, field: str, box) -> None:
        """A ValueError unless ``box`` is (x_min, x_max, y_min, y_max) inside the field."""
        own = "TwoRoomConfig"
        checks.sequence(own, field, box, length=4)
        x0, x1, y0, y1 = box
        checks.number(own, f"{field}[0]", x0, low=0, high=self.width)
        checks.number(own, f"{field}[1]", x1, low=x0, high=self.width)
        checks.number(own, f"{field}[2]", y0, low=0, high=self.height)
        checks.number(own, f"{field}[3]", y1, low=y0, high=self.height)

    @property
    def doorway(self) -> tuple[float, float]:
        """The doorway's entrance from the left room: the obstacles' left edge, mid-gap."""
        (lx0, _, _, gap_low), (_, _, gap_high, _) = sorted(self.obstacles, key=lambda b: b[2])
        return (lx0, (gap_low + gap_high) / 2)

    def make(self, rng: np.random.Generator) -> TwoRoom:
        """The world, drawing its starts from ``rng``."""
        return TwoRoom(rng, self)

    def project(self, space: str) -> None:
        """The map from states into ``space``: the 2D world has only its states, ``"state"``."""
        if space != "state":
            raise ValueError(f"unknown space {space!r}; the 2D world has only 'state'")
        return None

    def describe(self, space: str, points: np.ndarray) -> dict[str, np.ndarray]:
        """Columns for a table of points (positions): x and y."""
        self.project(space)
        p = np.asarray(points, dtype=float).reshape(len(points), 2)
        return {"x": p[:, 0], "y": p[:, 1]}

    def map_states(self, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cell centres of a grid over the field: xs, ys and the (len(ys)·len(xs), 2) states."""
        xs = np.arange(0.0, self.width, resolution) + resolution / 2
        ys = np.arange(0.0, self.height, resolution) + resolution / 2
        gx, gy = np.meshgrid(xs, ys)
        return xs, ys, np.column_stack([gx.ravel(), gy.ravel()])


def segment_blocked(p: np.ndarray, q: np.ndarray, config: TwoRoomConfig) -> bool:
    """Whether the axis-aligned move from ``p`` to ``q`` leaves the field or touches an obstacle.

    Both the segment and the obstacles are closed sets, so grazing an obstacle's edge blocks.
    """
    if not (0.0 <= q[0] <= config.width and 0.0 <= q[1] <= config.height):
        return True
    x_lo, x_hi = min(p[0], q[0]), max(p[0], q[0])
    y_lo, y_hi = min(p[1], q[1]), max(p[1], q[1])
    for bx0, bx1, by0, by1 in config.obstacles:
        if x_lo <= bx1 and bx0 <= x_hi and y_lo <= by1 and by0 <= y_hi:
            return True
    return False


def next_position(p: np.ndarray, action: int, config: TwoRoomConfig) -> np.ndarray:
    """The position after ``action`` from ``p``: moved by one step, or ``p`` if the move fails."""
    q = p + config.step_size * DIRECTIONS[action]
    return p.copy() if segment_blocked(p, q, config) else q


def in_goal(p: np.ndarray, config: TwoRoomConfig) -> bool:
    """Whether ``p`` lies strictly within ``goal_radius`` of the goal."""
    return math.hypot(p[0] - config.goal[0], p[1] - config.goal[1]) < config.goal_radius


def sample_start(rng: np.random.Generator, config: TwoRoomConfig) -> np.ndarray:
    """A start position drawn uniformly from the start area."""
    x0, x1, y0, y1 = config.start_area
    return np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])


class TwoRoom(dm_env.Environment):
    """The 2D two-room world as a ``dm_env.Environment``; the observation is the position (x, y).

    Args:
        seed: seeds the generator that draws the start positions.
        config: the world's geometry and reward; Fig. 2.1's world by default.
    """

    action_names = ACTION_NAMES
    directions = DIRECTIONS
    """Each action's unit displacement (:data:`DIRECTIONS`)."""

    def __init__(self, seed: int | np.random.SeedSequence | np.random.Generator | None = None,
                 config: TwoRoomConfig | None = None):
        self._config = config or TwoRoomConfig()
        self._rng = np.random.default_rng(seed)
        self._position = np.zeros(2)
        self._steps = 0
        self._reset_next_step = True

    @property
    def config(self) -> TwoRoomConfig:
        """The world's configuration."""
        return self._config

    @property
    def position(self) -> np.ndarray:
        """The agent's current position (a copy)."""
        return self._position.copy()

    def reset(self) -> dm_env.TimeStep:
        """Starts a run at a uniformly drawn position in the start area."""
        self._position = sample_start(self._rng, self._config)
        self._steps = 0
        self._reset_next_step = False
        return dm_env.restart(self._position.copy())

    def step(self, action) -> dm_env.TimeStep:
        """Moves the agent; ends the run at the goal (reward 1000) or after ``max_steps``.

        Every step that does not reach the goal pays ``step_reward`` (0 by default).
        """
        if self._reset_next_step:
            return self.reset()
        action = checks.action(action, ACTION_NAMES)
        self._position = next_position(self._position, action, self._config)
        self._steps += 1
        observation = self._position.copy()
        if in_goal(self._position, self._config):
            self._reset_next_step = True
            return dm_env.termination(reward=self._config.goal_reward, observation=observation)
        if self._steps >= self._config.max_steps:
            self._reset_next_step = True
            return dm_env.truncation(reward=self._config.step_reward, observation=observation)
        return dm_env.transition(reward=self._config.step_reward, observation=observation)

    def end_run(self, position: np.ndarray, steps: int) -> None:
        """Leaves the world as :meth:`step` leaves it at the end of a run computed elsewhere.

        The agent stands at ``position`` after ``steps`` steps; the next step starts a new run.
        """
        self._position = np.array(position, dtype=float)
        self._steps = int(steps)
        self._reset_next_step = True

    def run_agent(self, agent):
        """One whole run of ``agent``, compiled, or None where the compiled run cannot run it.

        :mod:`hrl.envs.two_room_compiled` runs the options agent here with the reference's
        numbers (:func:`hrl.core.agent.run_episode`, which the engine runs where this gives None).
        """
        from hrl.envs import two_room_compiled  # it builds on this module

        if not two_room_compiled.supports(self, agent):
            return None
        return two_room_compiled.run_episode(self, agent)

    def observation_spec(self) -> specs.BoundedArray:
        """The position (x, y) in metres, inside the field."""
        return specs.BoundedArray(
            shape=(2,), dtype=np.float64, minimum=[0.0, 0.0],
            maximum=[self._config.width, self._config.height], name="position",
        )

    def action_spec(self) -> specs.DiscreteArray:
        """Four moves: 0 up, 1 down, 2 left, 3 right."""
        return specs.DiscreteArray(num_values=len(DIRECTIONS), dtype=int, name="move")
