"""Measuring the gait: displacement, heading change and falls per 2-s option.

Used by the calibration search and the gait report (``report.py``); the maths of turning two
poses into "along" and "across" distances is the pure function :func:`option_displacement`.
"""

from __future__ import annotations

import dataclasses
import time

import mujoco
import numpy as np
from dm_control import mjcf

from hrl.envs.field3d import gait as gait_lib
from hrl.envs.field3d import sim, walker

#: Unit direction of each gait in the robot's frame (x right, y forward).
GAIT_DIRECTIONS: dict[str, tuple[float, float]] = {
    "forward": (0.0, 1.0), "backward": (0.0, -1.0), "left": (-1.0, 0.0), "right": (1.0, 0.0),
}
#: Seconds the robot stands in its stance before the first option of a sequence.
SETTLE_TIME = 0.5


@dataclasses.dataclass(frozen=True)
class OptionRecord:
    """What one option did."""

    gait: str
    """The gait that ran."""
    along: float
    """Displacement (m) along the gait's direction in the robot's frame at the option's start."""
    across: float
    """Displacement (m) perpendicular to it, positive to the left of the direction."""
    turn: float
    """Heading change (rad), counter-clockwise positive, wrapped to [−π, π)."""
    fell: bool
    """Whether the torso tilted past the fall threshold during the option."""


def option_displacement(start: tuple[float, float, float], end: tuple[float, float, float],
                        gait: str) -> tuple[float, float, float]:
    """(along, across, turn) of a move from pose ``start`` to pose ``end`` under ``gait``.

    Args:
        start: (x, y, heading) at the option's start; heading in rad, 0 facing +y, CCW positive.
        end: (x, y, heading) at its end.
        gait: one of :data:`GAIT_DIRECTIONS`; its direction is taken in the start pose's frame.

    Returns:
        along: displacement along the gait's direction; across: perpendicular, positive to the
        left of that direction; turn: heading change wrapped to [−π, π).
    """
    gait_lib.check_gait(gait)
    x0, y0, h0 = start
    x1, y1, h1 = end
    right = np.array([np.cos(h0), np.sin(h0)])
    forward = np.array([-np.sin(h0), np.cos(h0)])
    dx, dy = GAIT_DIRECTIONS[gait]
    direction = dx * right + dy * forward
    left_of = np.array([-direction[1], direction[0]])
    delta = np.array([x1 - x0, y1 - y0])
    return float(delta @ direction), float(delta @ left_of), float(sim.wrap_angle(h1 - h0))


class Walker:
    """The robot alone on an open floor, for measuring its gait.

    Args:
        walker_config: the body.
        gait_params: the gait's parameter set.
    """

    def __init__(self, walker_config: walker.WalkerConfig, gait_params: gait_lib.GaitParameters):
        self.walker_config = walker_config
        self.gait_params = gait_params
        physics = mjcf.Physics.from_mjcf_model(walker.standalone(walker_config))
        self.model: mujoco.MjModel = physics.model.ptr
        self.data: mujoco.MjData = mujoco.MjData(self.model)
        self.actuators = walker.actuator_indices(self.model)
        self.root = walker.root_qpos_index(self.model)
        self._controls = {g: gait_lib.option_controls(g, gait_params, self.model.opt.timestep)
                          for g in gait_lib.GAIT_NAMES}
        self._stance = np.deg2rad(gait_lib.stance_deg(gait_params))
        self.sim_time = 0.0
        self.wall_time = 0.0

    def stand(self, xy: tuple[float, float] = (0.0, 0.0), heading: float = 0.0) -> None:
        """Places the robot standing still in its stance and lets it settle."""
        walker.place_standing(self.model, self.data, self._stance, xy, heading)
        n = int(round(SETTLE_TIME / self.model.opt.timestep))
        self._run(np.tile(self._stance, (n, 1)))

    def pose(self) -> tuple[float, float, float]:
        """(x, y, heading) of the torso."""
        x, y, heading, _ = sim.torso_pose(self.data.qpos, self.root)
        return x, y, heading

    def _run(self, controls: np.ndarray) -> np.ndarray:
        start = time.perf_counter()
        states = sim.run_controls(self.model, self.data, controls, self.actuators)
        self.wall_time += time.perf_counter() - start
        self.sim_time += len(controls) * self.model.opt.timestep
        return states

    def option(self, gait: str) -> OptionRecord:
        """Runs one 2-s option of ``gait`` and reports what it did."""
        gait_lib.check_gait(gait)
        start = self.pose()
        states = self._run(self._controls[gait])
        fell = sim.first_fall(self.model, states) is not None
        return OptionRecord(gait, *option_displacement(start, self.pose(), gait), fell)


def chained_options(walker_: Walker, gaits: list[str], restand_on_fall: bool = True
                    ) -> list[OptionRecord]:
    """Runs ``gaits`` one after another from a fresh stance.

    After a fall the robot is stood up again in place (by placing it, not by a stand-up motion)
    if ``restand_on_fall``.
    """
    walker_.stand()
    records = []
    for gait in gaits:
        record = walker_.option(gait)
        records.append(record)
        if record.fell and restand_on_fall:
            x, y, heading = walker_.pose()
            walker_.stand((x, y), heading)
    return records


def summarise(records: list[OptionRecord]) -> dict[str, float]:
    """Per-gait statistics of ``records`` as a flat dict.

    Keys like ``forward_along_mean``: mean and sd of along/across, mean and mean absolute turn
    (deg), fall rate per gait; plus ``fall_rate`` over all options.
    """
    out: dict[str, float] = {}
    for gait in gait_lib.GAIT_NAMES:
        rows = [r for r in records if r.gait == gait and not r.fell]
        along = np.array([r.along for r in rows])
        across = np.array([r.across for r in rows])
        turn = np.degrees([r.turn for r in rows])
        n_all = sum(r.gait == gait for r in records)
        out[f"{gait}_n"] = n_all
        out[f"{gait}_along_mean"] = float(along.mean()) if len(rows) else np.nan
        out[f"{gait}_along_sd"] = float(along.std(ddof=1)) if len(rows) > 1 else np.nan
        out[f"{gait}_across_mean"] = float(across.mean()) if len(rows) else np.nan
        out[f"{gait}_across_sd"] = float(across.std(ddof=1)) if len(rows) > 1 else np.nan
        out[f"{gait}_turn_mean"] = float(turn.mean()) if len(rows) else np.nan
        out[f"{gait}_abs_turn_mean"] = float(np.abs(turn).mean()) if len(rows) else np.nan
        out[f"{gait}_fall_rate"] = (sum(r.fell for r in records if r.gait == gait) / n_all
                                    if n_all else np.nan)
    out["fall_rate"] = sum(r.fell for r in records) / len(records) if records else np.nan
    return out


def random_sequence(rng: np.random.Generator, n: int) -> list[str]:
    """``n`` gaits drawn uniformly with ``rng`` (a chained random sequence)."""
    return [gait_lib.GAIT_NAMES[i] for i in rng.integers(0, len(gait_lib.GAIT_NAMES), size=n)]
