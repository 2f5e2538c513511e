"""The humanoid's body in a physics model: it stands, walks an option, gets up after a fall.

One :class:`Body` serves the field task (:class:`hrl.envs.field3d.env.HumanoidField`) and every
measurement of the gait and the stand-ups (``measure.py``, ``measurements.py``), so each of these
behaviours exists once:

- :meth:`Body.stand`: put the robot still in the gait's stance at a pose and let it settle;
- :meth:`Body.option`: walk one 2-s option of a gait open loop (inside ``mujoco.rollout``),
  stopping at the first state whose torso tilts past the fall threshold;
- :meth:`Body.recover`: after a fall, physical stand-up attempts (:func:`standup.get_up`) until
  the robot is upright, at most ``standup.MAX_ATTEMPTS``; if all fail, it is put back on its
  feet where it lies (an *assisted* stand-up);
- :meth:`Body.pose`: the torso's (x, y, heading).

Its clock ``sim_time`` counts every simulated second (options, stand-ups, settling).
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
from dm_control import mjcf

from hrl.envs.field3d import gait as gait_lib
from hrl.envs.field3d import sim, standup, walker
from hrl.envs.field3d.geometry import FALL_TILT_DEG

#: Seconds the robot stands in its stance after being placed, before it moves.
SETTLE_TIME = 0.5


@dataclasses.dataclass(frozen=True)
class Move:
    """What one option did to the body."""

    gait: str
    """The gait that ran."""
    start: tuple[float, float, float]
    """(x, y, heading) at the option's start."""
    end: tuple[float, float, float]
    """(x, y, heading) where it stopped: after 2 s, or at the fall."""
    fell: bool
    """Whether the torso tilted past the fall threshold (the option stopped there)."""
    seconds: float
    """Simulated seconds it ran."""


@dataclasses.dataclass(frozen=True)
class Recovery:
    """What getting up after a fall took."""

    attempts: tuple[standup.StandupResult, ...]
    """The physical stand-up attempts, in order."""
    assisted: bool
    """Whether every attempt failed and the robot was put back on its feet."""
    seconds: float
    """Simulated seconds of the attempts (and of the settling after an assisted stand-up)."""

    @property
    def standups(self) -> int:
        """Attempts that got the robot up (0 or 1)."""
        return sum(a.success for a in self.attempts)


class Body:
    """The walker inside a compiled model.

    Args:
        model, data: a MuJoCo model containing the walker under ``nao/``, and its data.
        gait_params: the gait's parameter set (its stance and its options' controls).
        fall_tilt_deg: torso tilt from vertical (deg) that counts as a fall.
        standup_motions: 'adapted' or 'spec' (:mod:`hrl.envs.field3d.standup`).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData,
                 gait_params: gait_lib.GaitParameters, fall_tilt_deg: float = FALL_TILT_DEG,
                 standup_motions: str = "adapted"):
        standup.check_motion_set(standup_motions)
        self.model, self.data = model, data
        self.gait_params = gait_params
        self.fall_tilt_deg = fall_tilt_deg
        self.standup_motions = standup_motions
        self.actuators = walker.actuator_indices(model)
        self.root = walker.root_qpos_index(model)
        self.timestep = float(model.opt.timestep)
        self.stance_deg = gait_lib.stance_deg(gait_params)
        self._stance = np.deg2rad(self.stance_deg)
        self._controls = {g: gait_lib.option_controls(g, gait_params, self.timestep)
                          for g in gait_lib.GAIT_NAMES}
        self.sim_time = 0.0

    @classmethod
    def alone(cls, walker_config: walker.WalkerConfig, gait_params: gait_lib.GaitParameters,
              **kwargs) -> Body:
        """The robot alone on an open floor (for measuring its gait and its stand-ups)."""
        physics = mjcf.Physics.from_mjcf_model(walker.standalone(walker_config))
        model = physics.model.ptr
        return cls(model, mujoco.MjData(model), gait_params, **kwargs)

    @classmethod
    def variant(cls, name: str, timestep: float | None = None, **kwargs) -> Body:
        """The robot of body and gait variant ``name`` alone on an open floor."""
        body = walker.walker_config(name)
        if timestep is not None:
            body = dataclasses.replace(body, timestep=timestep)
        return cls.alone(body, gait_lib.gait_parameters(name), **kwargs)

    # ------------------------------------------------------------------ queries
    def pose(self) -> tuple[float, float, float]:
        """(x, y, heading) of the torso; heading in rad, 0 facing +y, counter-clockwise."""
        x, y, heading, _ = sim.torso_pose(self.data.qpos, self.root)
        return x, y, heading

    def controls(self, gait: str) -> np.ndarray:
        """The position targets of one option of ``gait``, one row per physics step."""
        gait_lib.check_gait(gait)
        return self._controls[gait]

    # ------------------------------------------------------------------ behaviours
    def run(self, controls: np.ndarray) -> np.ndarray:
        """Steps the physics once per row of ``controls``; the states after each step."""
        states = sim.run_controls(self.model, self.data, controls, self.actuators)
        self.sim_time += len(controls) * self.timestep
        return states

    def stand(self, xy: tuple[float, float] | None = None, heading: float | None = None
              ) -> None:
        """Puts the robot still in its stance at ``xy`` facing ``heading`` and lets it settle.

        Either left out: where it is now (getting it back on its feet where it lies).
        """
        if xy is None or heading is None:
            x, y, h = self.pose()
            xy = (x, y) if xy is None else xy
            heading = h if heading is None else heading
        walker.place_standing(self.model, self.data, self._stance, xy, heading)
        self.run(np.tile(self._stance, (int(round(SETTLE_TIME / self.timestep)), 1)))

    def option(self, gait: str) -> Move:
        """Walks one 2-s option of ``gait``, stopping at the first fallen state."""
        start = self.pose()
        states = sim.run_controls(self.model, self.data, self.controls(gait), self.actuators)
        fall = sim.first_fall(self.model, states, self.fall_tilt_deg)
        steps = len(states) if fall is None else fall + 1
        if fall is not None:
            sim.set_state(self.model, self.data, states[fall])
        self.sim_time += steps * self.timestep
        return Move(gait, start, self.pose(), fall is not None, steps * self.timestep)

    def get_up(self, on_step=None, every: float = 0.5) -> standup.StandupResult:
        """One physical stand-up attempt from wherever the robot lies.

        ``on_step(model, data)``, if given, is called every ``every`` seconds of it (to render a
        filmstrip; it must not change the state).
        """
        result = standup.get_up(self.model, self.data, self.stance_deg, self.standup_motions,
                                on_step=on_step, every=every)
        self.sim_time += result.seconds
        return result

    def recover(self) -> Recovery:
        """Stand-up attempts until upright (at most ``standup.MAX_ATTEMPTS``), else assisted."""
        before = self.sim_time
        attempts = []
        for _ in range(standup.MAX_ATTEMPTS):
            attempts.append(self.get_up())
            if attempts[-1].success:
                return Recovery(tuple(attempts), False, self.sim_time - before)
        self.stand()
        return Recovery(tuple(attempts), True, self.sim_time - before)
