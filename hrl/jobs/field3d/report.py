"""The gait report (chapter 1): open ground, into the wall, the stand-up trials, speed, a cycle.

Every stand, option, stand-up and recovery goes through :class:`hrl.envs.field3d.body.Body`,
for each of the body and gait variants (the literal reading and the calibrated one); chapter 1
summarises the raw rows (:mod:`hrl.analysis.ch1`).
"""

from __future__ import annotations

import dataclasses
import math
import time

import mujoco
import numpy as np
import pandas as pd

from hrl.core import checks
from hrl.envs.field3d import gait as gait_lib
from hrl.envs.field3d import sim, standup, walker
from hrl.envs.field3d.body import Body
from hrl.jobs.field3d import measure

#: Seed of the gait report (open ground, the wall, the stand-up trials).
REPORT_SEED = 20080702
#: The body and gait variants the report compares.
VARIANTS = ("literal", "calibrated")


def _attempts(recovery) -> dict:
    """Columns of a recovery's attempts (at most ``standup.MAX_ATTEMPTS``), empty if none."""
    out = {"attempts": 0, "standups": 0, "assisted": False, "recovery_sim_seconds": 0.0}
    attempts = () if recovery is None else recovery.attempts
    if recovery is not None:
        out.update(attempts=len(attempts), standups=recovery.standups,
                   assisted=recovery.assisted, recovery_sim_seconds=recovery.seconds)
    for i in range(standup.MAX_ATTEMPTS):
        a = attempts[i] if i < len(attempts) else None
        out[f"attempt{i}_side"] = None if a is None else a.side
        out[f"attempt{i}_turns"] = np.nan if a is None else a.turns
        out[f"attempt{i}_success"] = None if a is None else a.success
        out[f"attempt{i}_sim_seconds"] = np.nan if a is None else a.seconds
    return out


@dataclasses.dataclass(frozen=True)
class OpenGround:
    """Chained random options on open ground, from random headings, for each variant.

    After a fall the robot gets up physically where it lies (:meth:`Body.recover`: up to
    ``standup.MAX_ATTEMPTS`` attempts, else assisted). One unit per variant and chain, one row
    per option: its gait, along, across, turn (rad), whether it fell, and the recovery that
    followed (attempts, stand-ups, assisted, and each attempt's lying side, turn-overs, success
    and simulated seconds).
    """

    variants: tuple[str, ...] = VARIANTS
    """The body and gait variants."""
    chains: int = 5
    """Chains per variant."""
    options: int = 100
    """Options per chain."""
    seed: int = REPORT_SEED
    """Chain c of variant v draws from the seed sequence (seed, v, c)."""

    def __post_init__(self):
        own = "OpenGround"
        checks.number(own, "chains", self.chains, low=1, integer=True)
        checks.number(own, "options", self.options, low=1, integer=True)
        checks.number(own, "seed", self.seed, low=0, integer=True)

    @property
    def units(self) -> int:
        """One unit per variant and chain."""
        return len(self.variants) * self.chains

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The chain's rows."""
        v, chain = divmod(unit, self.chains)
        rng = np.random.default_rng([self.seed, v, chain])
        heading = float(rng.uniform(-np.pi, np.pi))
        recoveries = []
        records = measure.chained_options(Body.variant(self.variants[v]),
                                          measure.random_sequence(rng, self.options), heading,
                                          lambda body: recoveries.append(body.recover()))
        after = iter(recoveries)
        rows = [{"variant": self.variants[v], "chain": chain, "option": i,
                 **dataclasses.asdict(r), **_attempts(next(after) if r.fell else None)}
                for i, r in enumerate(records)]
        return pd.DataFrame(rows), {}


@dataclasses.dataclass(frozen=True)
class IntoWall:
    """Walking forward into the field's top wall, in the field task itself.

    Each trial places the robot (``env.body.stand``) facing the wall 0.6 m from it at a random
    x and walks ``options`` forward options, recovering from falls as the task does. One unit
    per variant and trial, one row per option: whether it fell, the stand-up attempts, those
    that got up, the assisted stand-ups, and its simulated seconds with the recovery.
    """

    variants: tuple[str, ...] = VARIANTS
    """The body and gait variants."""
    trials: int = 12
    """Trials per variant."""
    options: int = 4
    """Forward options per trial."""
    start_y: float = 4.4
    """Where each trial starts (m; the wall is at 5 m)."""
    start_x: tuple[float, float] = (0.5, 2.0)
    """The range of its x (m), uniform."""
    seed: int = REPORT_SEED
    """Trial t of variant v draws from the seed sequence (seed, 1, v, t)."""

    def __post_init__(self):
        own = "IntoWall"
        checks.number(own, "trials", self.trials, low=1, integer=True)
        checks.number(own, "options", self.options, low=1, integer=True)
        checks.number(own, "start_y", self.start_y)
        checks.sequence(own, "start_x", self.start_x, length=2)
        checks.number(own, "start_x[1]", self.start_x[1], low=self.start_x[0])
        checks.number(own, "seed", self.seed, low=0, integer=True)

    @property
    def units(self) -> int:
        """One unit per variant and trial."""
        return len(self.variants) * self.trials

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The trial's rows."""
        from hrl.envs.field3d.config import HumanoidFieldConfig
        from hrl.envs.field3d.env import HumanoidField

        v, trial = divmod(unit, self.trials)
        rng = np.random.default_rng([self.seed, 1, v, trial])
        env = HumanoidField(rng, HumanoidFieldConfig(variant=self.variants[v], time_limit=1e9))
        env.reset()
        x = float(rng.uniform(*self.start_x))
        env.body.stand((x, self.start_y), 0.0)
        rows = []
        for option in range(self.options):
            before = (env.falls, env.standup_attempts, env.standups, env.assisted_standups,
                      env.sim_time)
            env.step(0)
            after = (env.falls, env.standup_attempts, env.standups, env.assisted_standups,
                     env.sim_time)
            fell, attempts, ups, assisted, seconds = (b - a for a, b in zip(before, after,
                                                                            strict=True))
            rows.append({"variant": self.variants[v], "trial": trial, "option": option,
                         "start_x": x, "fell": bool(fell), "attempts": attempts,
                         "standups": ups, "assisted": bool(assisted), "sim_seconds": seconds})
        return pd.DataFrame(rows), {}


#: The stand-up trials per variant: (motion set, start, trials); a start is a lying side the
#: robot is dropped on, or 'push' (pushed while walking until that many falls).
STANDUP_GROUPS: tuple[tuple[str, str, int], ...] = (
    ("adapted", "back", 25), ("adapted", "front", 25), ("adapted", "side", 25),
    ("spec", "back", 10), ("spec", "front", 10), ("adapted", "push", 40))


@dataclasses.dataclass(frozen=True)
class Standups:
    """Single stand-up attempts after a drop on each side, or after a push while walking.

    A drop lies the robot on its back, front or a side in a random pose
    (:func:`standup.drop_lying`). A push: the robot stands at a random heading, walks a random
    gait for 0.25–1.25 s, gets a horizontal kick of 0.8–1.6 m/s in a random direction and walks
    a whole option of the same gait; if it falls, one attempt is recorded, until the group's
    count of falls (or ``push_tries`` pushes). One unit per variant and group, one row per
    attempt: how it started, the gait (pushes), how the robot lay, its turn-overs, success and
    simulated seconds.
    """

    variants: tuple[str, ...] = VARIANTS
    """The body and gait variants."""
    groups: tuple[tuple[str, str, int], ...] = STANDUP_GROUPS
    """(motion set, start, attempts) per group."""
    push_tries: int = 400
    """The most pushes a push group tries."""
    seed: int = REPORT_SEED
    """Group g of variant v draws from the seed sequence (seed, 2, v, g)."""

    def __post_init__(self):
        own = "Standups"
        for i, group in enumerate(self.groups):
            checks.number(own, f"groups[{i}] attempts", group[2], low=1, integer=True)
        checks.number(own, "push_tries", self.push_tries, low=1, integer=True)
        checks.number(own, "seed", self.seed, low=0, integer=True)

    @property
    def units(self) -> int:
        """One unit per variant and group."""
        return len(self.variants) * len(self.groups)

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The group's rows."""
        v, g = divmod(unit, len(self.groups))
        motions, start, count = self.groups[g]
        variant = self.variants[v]
        rng = np.random.default_rng([self.seed, 2, v, g])
        w = Body.variant(variant, standup_motions=motions)
        rows = []

        def attempt(trial: int, how: str, gait: str) -> None:
            result = w.get_up()
            rows.append({"variant": variant, "motions": motions, "start": how, "trial": trial,
                         "gait": gait, "side": result.side, "turns": result.turns,
                         "success": result.success, "sim_seconds": result.seconds})

        if start != "push":
            for trial in range(count):
                standup.drop_lying(w.model, w.data, rng, start, w.stance_deg)
                attempt(trial, f"dropped on {start}", "")
            return pd.DataFrame(rows), {}
        free = int(np.flatnonzero(w.model.jnt_type == mujoco.mjtJoint.mjJNT_FREE)[0])
        dof = int(w.model.jnt_dofadr[free])
        for trial in range(self.push_tries):
            if len(rows) == count:
                break
            w.stand((0.0, 0.0), float(rng.uniform(-np.pi, np.pi)))
            gait = gait_lib.GAIT_NAMES[int(rng.integers(len(gait_lib.GAIT_NAMES)))]
            w.run(w.controls(gait)[:int(rng.uniform(0.25, 1.25) / w.timestep)])
            angle, speed = rng.uniform(-np.pi, np.pi), rng.uniform(0.8, 1.6)
            w.data.qvel[dof:dof + 2] += speed * np.array([math.cos(angle), math.sin(angle)])
            if w.option(gait).fell:
                attempt(trial, "pushed while walking", gait)
        return pd.DataFrame(rows), {}


@dataclasses.dataclass(frozen=True)
class Speed:
    """Simulated seconds per wall-clock second of the gait, in one process on one core.

    Each unit stands the robot, warms up with one forward option, then times ``options``
    forward options (inside ``mujoco.rollout``, single-threaded; placed back on its feet after
    a fall). One row per unit: the variant, the physics step, the repeat, the simulated seconds
    and the wall-clock (``seconds``) and CPU seconds (``cpu_seconds``) they took; the manifest
    records the load average while each unit ran.
    """

    tests: tuple[tuple[str, float], ...] = (("literal", 0.005), ("calibrated", 1 / 150),
                                            ("calibrated", 0.005))
    """(variant, physics step in s) per test."""
    repeats: int = 3
    """Repeats of each test."""
    options: int = 200
    """Forward options timed."""

    def __post_init__(self):
        own = "Speed"
        for i, (_, timestep) in enumerate(self.tests):
            checks.number(own, f"tests[{i}] timestep", timestep, low=0, low_open=True)
        checks.number(own, "repeats", self.repeats, low=1, integer=True)
        checks.number(own, "options", self.options, low=1, integer=True)

    @property
    def units(self) -> int:
        """One unit per test and repeat."""
        return len(self.tests) * self.repeats

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The repeat's row."""
        test, repeat = divmod(unit, self.repeats)
        variant, timestep = self.tests[test]
        w = Body.variant(variant, timestep)
        w.stand()
        w.option("forward")
        start = w.sim_time
        wall, cpu = time.perf_counter(), time.process_time()
        for _ in range(self.options):
            if w.option("forward").fell:
                w.stand()
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        return pd.DataFrame([{"variant": variant, "timestep": timestep, "repeat": repeat,
                        "options": self.options, "simulated_seconds": w.sim_time - start,
                        "seconds": wall, "cpu_seconds": cpu}]), {}


@dataclasses.dataclass(frozen=True)
class GaitCycle:
    """One gait cycle of a forward option: the commanded and the achieved joint angles.

    One unit per variant, one row per physics step of the cycle and joint: the time in the
    cycle (s), the joint, and its commanded and achieved angle (deg).
    """

    variants: tuple[str, ...] = VARIANTS
    """The body and gait variants."""
    joints: tuple[str, ...] = ("LLEG2", "LLEG4", "LLEG5")
    """The joints recorded: the left hip, knee and ankle pitch."""
    start: float = 1.0
    """Where the cycle starts in the option (s)."""
    length: float = 0.5
    """The cycle's length (s)."""

    def __post_init__(self):
        checks.number("GaitCycle", "start", self.start, low=0)
        checks.number("GaitCycle", "length", self.length, low=0, low_open=True)

    @property
    def units(self) -> int:
        """One unit per variant."""
        return len(self.variants)

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The variant's rows."""
        variant = self.variants[unit]
        w = Body.variant(variant)
        w.stand()
        controls = w.controls("forward")
        states = w.run(controls)
        q = states[:, sim.qpos_slice(w.model)][:, walker.joint_qpos_indices(w.model)]
        dt = w.timestep
        rows = []
        for k in range(int(self.start / dt), int((self.start + self.length) / dt)):
            for joint in self.joints:
                j = walker.JOINT_NAMES.index(joint)
                rows.append({"variant": variant, "t": round((k + 1) * dt - self.start, 6),
                             "joint": joint, "commanded_deg": np.rad2deg(controls[k, j]),
                             "achieved_deg": np.rad2deg(q[k, j])})
        return pd.DataFrame(rows), {}
