"""``HumanoidField``: the 3D field task of thesis §2.3.2 as a ``dm_env.Environment``.

Each action is one primitive option (0 forward, 1 backward, 2 left, 3 right) that walks its gait
for 2 s, open loop inside ``mujoco.rollout``. If the torso tilts past the fall threshold the
option stops there and a physically simulated stand-up runs, its seconds counting toward the
run's 3600 s (:func:`hrl.envs.field3d.standup.get_up`: lying still for a second, turning over
face down if need be, the front motion, the blend into the stance and a hold). A stand-up
that leaves the robot lying is retried; after ``standup.MAX_ATTEMPTS`` failures the robot is put
back on its feet where it lies (an *assisted* stand-up, a fallback counted separately; the gait
report measures how often it is needed).
"""

from __future__ import annotations

import dataclasses

import dm_env
import numpy as np
from dm_env import specs

from hrl.envs.field3d import arena, gait, sim, standup, task, walker
from hrl.envs.field3d.measure import SETTLE_TIME

#: The actions' gaits, in the order of the action indices.
ACTION_GAITS = gait.GAIT_NAMES


@dataclasses.dataclass(frozen=True)
class HumanoidFieldConfig:
    """Settings of the field task; the thesis's values are the defaults."""

    variant: str = "calibrated"
    """Gait and body parameter set, 'calibrated' or 'literal' (gait.py, walker.py)."""
    time_limit: float = 3600.0
    """A run is cut after this many simulated seconds, stand-ups included (§2.3.2)."""
    field: arena.FieldConfig = arena.FieldConfig()
    """The field's geometry."""
    fall_tilt_deg: float = sim.FALL_TILT_DEG
    """Torso tilt from vertical (deg) that counts as a fall."""
    standup_motions: str = "adapted"
    """Stand-up motions: 'adapted' (ours, see standup.py) or 'spec' (the published keyframes)."""

    def __post_init__(self):
        gait.gait_parameters(self.variant)
        walker.walker_config(self.variant)
        standup.check_motion_set(self.standup_motions)
        if not self.time_limit > 0:
            raise ValueError(f"time_limit must be > 0, got {self.time_limit}")

    def make(self, rng: np.random.Generator) -> HumanoidField:
        """The field task, drawing its starts from ``rng``."""
        return HumanoidField(rng, self)


class HumanoidField(dm_env.Environment):
    """The humanoid walking to the goal corner of the 5 × 5 m field.

    Args:
        seed: seeds the generator that draws the start positions.
        config: the task's settings.
    """

    action_names = ACTION_GAITS

    def __init__(self, seed: int | np.random.SeedSequence | np.random.Generator | None = None,
                 config: HumanoidFieldConfig | None = None):
        self._config = config or HumanoidFieldConfig()
        self._gait_params = gait.gait_parameters(self._config.variant)
        body = walker.walker_config(self._config.variant)
        root = arena.build_field(self._config.field, body)
        self._physics = task.FieldPhysics.from_xml_string(root.to_xml_string(),
                                                          assets=root.get_assets())
        self._task = task.FieldTask(self._config.field, np.random.default_rng(seed))
        self._model = self._physics.model.ptr
        self._data = self._physics.data.ptr
        self._actuators = walker.actuator_indices(self._model)
        self._timestep = float(self._model.opt.timestep)
        self._stance = gait.stance_deg(self._gait_params)
        self._controls = [gait.option_controls(g, self._gait_params, self._timestep)
                          for g in ACTION_GAITS]
        self._time = 0.0
        self._falls = self._standups = self._attempts = self._assisted = 0
        self._reset_next_step = True

    # ------------------------------------------------------------------ queries
    @property
    def config(self) -> HumanoidFieldConfig:
        """The task's settings."""
        return self._config

    @property
    def physics(self) -> task.FieldPhysics:
        """The dm-control physics (for rendering and inspection)."""
        return self._physics

    @property
    def sim_time(self) -> float:
        """Simulated seconds since the run's start, stand-ups included."""
        return self._time

    @property
    def falls(self) -> int:
        """Falls in this run."""
        return self._falls

    @property
    def standups(self) -> int:
        """Successful physical stand-ups in this run."""
        return self._standups

    @property
    def standup_attempts(self) -> int:
        """Physical stand-up motions run in this run (successful or not)."""
        return self._attempts

    @property
    def assisted_standups(self) -> int:
        """Times the robot was put back on its feet after every attempt failed."""
        return self._assisted

    def run_record(self) -> dict[str, float | int]:
        """What the experiments record of a run beside the steps: simulated time and falls."""
        return {"sim_seconds": round(self._time, 6), "falls": self._falls,
                "standups": self._standups, "assisted_standups": self._assisted}

    def pose(self) -> tuple[float, float, float]:
        """(x, y, heading) of the torso on the field; heading in rad, 0 facing +y, CCW."""
        x, y, heading, _ = self._physics.torso_pose()
        return x, y, heading

    # ------------------------------------------------------------------ dm_env
    def reset(self) -> dm_env.TimeStep:
        """Starts a run standing still at a random point of the start area, facing +y."""
        self._stand(self._task.sample_start(), 0.0)
        self._time = 0.0
        self._falls = self._standups = self._attempts = self._assisted = 0
        self._reset_next_step = False
        return dm_env.restart(self._task.get_observation(self._physics))

    def step(self, action) -> dm_env.TimeStep:
        """Runs one 2-s option; pays 1000 and ends in the goal area; cuts the run at the limit."""
        if self._reset_next_step:
            return self.reset()
        action_int = int(action)
        if action_int != action or not 0 <= action_int < len(ACTION_GAITS):
            raise ValueError(f"action must be one of 0..3 (forward, backward, left, right), "
                             f"got {action!r}")
        states = sim.run_controls(self._model, self._data, self._controls[action_int],
                                  self._actuators)
        fall = sim.first_fall(self._model, states, self._config.fall_tilt_deg)
        if fall is None:
            self._time += len(states) * self._timestep
        else:
            sim.set_state(self._model, self._data, states[fall])
            self._time += (fall + 1) * self._timestep
            self._falls += 1
            self._recover()
        observation = self._task.get_observation(self._physics)
        reward = self._task.get_reward(self._physics)
        if reward > 0:
            self._reset_next_step = True
            return dm_env.termination(reward=reward, observation=observation)
        if self._time >= self._config.time_limit:
            self._reset_next_step = True
            return dm_env.truncation(reward=reward, observation=observation)
        return dm_env.transition(reward=reward, observation=observation)

    def observation_spec(self) -> specs.Array:
        """S = (f1x, f1y, f2x, f2y) in metres, in the torso's frame."""
        return specs.Array(shape=(4,), dtype=np.float64, name="corners_in_torso_frame")

    def action_spec(self) -> specs.DiscreteArray:
        """Four options: 0 forward, 1 backward, 2 left, 3 right."""
        return specs.DiscreteArray(num_values=len(ACTION_GAITS), dtype=int, name="option")

    # ------------------------------------------------------------------ internals
    def _stand(self, xy: tuple[float, float], heading: float) -> None:
        walker.place_standing(self._model, self._data, np.deg2rad(self._stance), xy, heading)
        n = int(round(SETTLE_TIME / self._timestep))
        sim.run_controls(self._model, self._data, np.tile(np.deg2rad(self._stance), (n, 1)),
                         self._actuators)

    def _recover(self) -> None:
        """Stand-up attempts until upright (at most MAX_ATTEMPTS), else an assisted stand-up."""
        for _ in range(standup.MAX_ATTEMPTS):
            result = standup.get_up(self._model, self._data, self._stance,
                                    self._config.standup_motions)
            self._time += result.seconds
            self._attempts += 1
            if result.success:
                self._standups += 1
                return
        x, y, heading = self.pose()
        self._stand((x, y), heading)
        self._time += SETTLE_TIME
        self._assisted += 1
