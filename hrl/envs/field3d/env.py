"""``HumanoidField``: the 3D field task of thesis §2.3.2 as a ``dm_env.Environment``.

Each action is one primitive option (0 forward, 1 backward, 2 left, 3 right) that walks its gait
for 2 s, open loop inside ``mujoco.rollout``. If the torso tilts past the fall threshold the
option stops there and a physically simulated stand-up runs, its seconds counting toward the
run's 3600 s (:meth:`hrl.envs.field3d.body.Body.recover`: lying still for a second, turning
over face down if need be, the front motion, the blend into the stance and a hold). A stand-up
that leaves the robot lying is retried; after ``standup.MAX_ATTEMPTS`` failures the robot is put
back on its feet where it lies (an *assisted* stand-up, a fallback counted separately; the gait
report measures how often it is needed). The body's behaviours are :class:`Body`'s, shared
with the gait's measurements.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import dm_env
import numpy as np
from dm_env import specs

from hrl.core import checks
from hrl.envs.field3d import arena, gait, task, walker
from hrl.envs.field3d.body import Body

if TYPE_CHECKING:  # the config builds this environment: no import of it here
    from hrl.envs.field3d.config import HumanoidFieldConfig

#: The actions' gaits, in the order of the action indices.
ACTION_GAITS = gait.GAIT_NAMES


class HumanoidField(dm_env.Environment):
    """The humanoid walking to the goal corner of the 5 × 5 m field.

    Args:
        seed: seeds the generator that draws the start positions.
        config: the task's settings (:class:`hrl.envs.field3d.config.HumanoidFieldConfig`,
            which builds the task with ``make``).
    """

    action_names = ACTION_GAITS

    def __init__(self, seed: int | np.random.SeedSequence | np.random.Generator | None,
                 config: HumanoidFieldConfig):
        self._config = config
        self._gait_params = gait.gait_parameters(self._config.variant)
        body = walker.walker_config(self._config.variant)
        root = arena.build_field(self._config.field, body)
        self._physics = task.FieldPhysics.from_xml_string(root.to_xml_string(),
                                                          assets=root.get_assets())
        self._task = task.FieldTask(self._config.field, np.random.default_rng(seed))
        self._body = Body(self._physics.model.ptr, self._physics.data.ptr, self._gait_params,
                          self._config.fall_tilt_deg, self._config.standup_motions)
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
    def body(self) -> Body:
        """The humanoid's body (its pose, its clock; for measurements and renders)."""
        return self._body

    @property
    def sim_time(self) -> float:
        """Simulated seconds since the run's start, stand-ups included."""
        return self._body.sim_time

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
        return {"sim_seconds": round(self.sim_time, 6), "falls": self._falls,
                "standups": self._standups, "assisted_standups": self._assisted}

    def pose(self) -> tuple[float, float, float]:
        """(x, y, heading) of the torso on the field; heading in rad, 0 facing +y, CCW."""
        return self._body.pose()

    # ------------------------------------------------------------------ dm_env
    def reset(self) -> dm_env.TimeStep:
        """Starts a run standing still at a random point of the start area, facing +y."""
        self._body.stand(self._task.sample_start(), 0.0)
        self._body.sim_time = 0.0  # the run's clock starts standing at the start
        self._falls = self._standups = self._attempts = self._assisted = 0
        self._reset_next_step = False
        return dm_env.restart(self._task.get_observation(self._physics))

    def step(self, action) -> dm_env.TimeStep:
        """Runs one 2-s option; pays 1000 and ends in the goal area; cuts the run at the limit."""
        if self._reset_next_step:
            return self.reset()
        action_int = checks.action(action, ACTION_GAITS)
        if self._body.option(ACTION_GAITS[action_int]).fell:
            self._falls += 1
            recovery = self._body.recover()
            self._attempts += len(recovery.attempts)
            self._standups += recovery.standups
            self._assisted += recovery.assisted
        observation = self._task.get_observation(self._physics)
        reward = self._task.get_reward(self._physics)
        if reward > 0:
            self._reset_next_step = True
            return dm_env.termination(reward=reward, observation=observation)
        if self.sim_time >= self._config.time_limit:
            self._reset_next_step = True
            return dm_env.truncation(reward=reward, observation=observation)
        return dm_env.transition(reward=reward, observation=observation)

    def observation_spec(self) -> specs.Array:
        """S = (f1x, f1y, f2x, f2y) in metres, in the torso's frame."""
        return specs.Array(shape=(4,), dtype=np.float64, name="corners_in_torso_frame")

    def action_spec(self) -> specs.DiscreteArray:
        """Four options: 0 forward, 1 backward, 2 left, 3 right."""
        return specs.DiscreteArray(num_values=len(ACTION_GAITS), dtype=int, name="option")
