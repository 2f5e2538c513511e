"""The gait's calibration, in four stages and a check of the physics step (chapter 1).

Each stage is a measurement's task: a grid of the body's and the gait's settings, or the ten
best of an earlier stage, each unit scored on seeded random chains of options
(:mod:`hrl.jobs.field3d.measure`). The stages are sequential: a later stage starts from an
earlier one's choice, frozen here in its task (the values the earlier stage chose, which the
presets of ``walker.py`` and ``gait.py`` hold), so that every stage's units are independent;
a test reads the cached stages and checks the chain.
"""

from __future__ import annotations

import dataclasses
import itertools
import time

import numpy as np
import pandas as pd

from hrl.core import checks
from hrl.envs.field3d import gait as gait_lib
from hrl.envs.field3d import standup, walker
from hrl.envs.field3d.body import Body
from hrl.jobs.field3d import measure
from hrl.jobs.measurement import Setting, check_setting

#: Grid axes: (parameter, the values it takes), the first varying slowest.
Axes = tuple[tuple[str, tuple[float, ...]], ...]


def split_setting(setting: dict) -> tuple[walker.WalkerConfig, gait_lib.GaitParameters]:
    """The body and gait parameters of a flat setting dict (missing keys keep the defaults)."""
    body_keys = {f.name for f in dataclasses.fields(walker.WalkerConfig)}
    gait_keys = {f.name for f in dataclasses.fields(gait_lib.GaitParameters)}
    unknown = set(setting) - body_keys - gait_keys
    if unknown:
        raise ValueError(f"unknown setting keys {sorted(unknown)}")
    return (walker.WalkerConfig(**{k: v for k, v in setting.items() if k in body_keys}),
            gait_lib.GaitParameters(**{k: v for k, v in setting.items() if k in gait_keys}))


def _check_axes(owner: str, axes: Axes) -> None:
    """A ValueError unless every value of every axis is a finite number."""
    for name, values in axes:
        checks.sequence(owner, f"axes {name}", values)


def grid(base: Setting, axes: Axes) -> list[dict]:
    """Every setting of ``axes`` over ``base``, the first axis varying slowest.

    A hip yaw-pitch overlay of amplitude 0 has no phase: such settings keep phase 0 only.
    """
    names = [name for name, _ in axes]
    out = []
    for values in itertools.product(*(v for _, v in axes)):
        setting = dict(base, **dict(zip(names, map(float, values), strict=True)))
        if setting.get("turn_overlay", 1.0) == 0.0 and setting.get("turn_phase", 0.0) != 0.0:
            continue
        out.append(setting)
    return out


class _Grid:
    """A grid of settings, ``axes`` over ``base``: one unit and one row per setting.

    A grid's ``measure(setting)`` gives the row's values beside the setting's own.
    """

    def settings(self) -> list[dict]:
        """The grid's settings, in unit order."""
        return grid(self.base, self.axes)

    @property
    def units(self) -> int:
        """One unit per setting."""
        return len(self.settings())

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The setting's row."""
        setting = self.settings()[unit]
        return pd.DataFrame([dict(setting, **self.measure(setting))]), {}


#: Seed of every random sequence of the calibration (stage 1 and 2: one sequence shared by all
#: settings; stage 3 and 4 offset it).
CALIBRATION_SEED = 20080701

#: Stage 1's choice (the best of its grid): the body and the forward/backward gaits.
SAGITTAL_CHOICE: Setting = (("step_scale", 2.0), ("sagittal_scale", 4.0),
                            ("hip_pitch_offset", 60.0), ("foot_scale", 1.3), ("servo_gain", 10.0))
#: Stage 2's choice of the sideways gaits (on stage 1's best body).
LATERAL_CHOICE: Setting = (("lateral_scale", 6.0), ("lateral_hip_pitch_offset", 36.0),
                           ("turn_overlay", 0.0), ("turn_phase", 0.0))
#: Stage 1's ten best settings, best first, which stage 3 re-examines.
SAGITTAL_BEST: tuple[Setting, ...] = tuple(
    (("step_scale", s), ("sagittal_scale", a), ("hip_pitch_offset", h), ("foot_scale", f),
     ("servo_gain", k))
    for s, a, h, f, k in ((2.0, 4.0, 60.0, 1.3, 10.0), (4.0, 4.0, 60.0, 1.3, 5.0),
                          (3.0, 3.0, 60.0, 1.3, 10.0), (3.0, 4.0, 60.0, 1.3, 5.0),
                          (2.0, 5.0, 60.0, 1.3, 5.0), (2.0, 3.0, 60.0, 1.3, 10.0),
                          (4.0, 2.0, 60.0, 1.0, 10.0), (4.0, 3.0, 60.0, 1.3, 5.0),
                          (4.0, 2.0, 46.0, 1.3, 10.0), (1.0, 6.0, 60.0, 1.3, 5.0)))
#: Stage 3's choice, around which stage 4 searches.
COMBINED_CHOICE: Setting = (("step_scale", 3.0), ("sagittal_scale", 3.0),
                            ("hip_pitch_offset", 60.0), ("foot_scale", 1.3), ("servo_gain", 10.0),
                            *LATERAL_CHOICE)


@dataclasses.dataclass(frozen=True)
class PairGrid(_Grid):
    """Stages 1 and 2: a grid of settings, each on one seeded random chain of two gaits.

    One row per setting: the setting, its options' statistics for the two gaits
    (:func:`measure.summarise`) and :func:`measure.stage_score`.
    """

    axes: Axes
    """The parameters searched and their values."""
    gaits: tuple[str, str]
    """The two opposite gaits the chain draws from."""
    base: Setting = ()
    """The parameters held fixed (an earlier stage's choice)."""
    seed: int = CALIBRATION_SEED
    """Seed of the chain (the same for every setting)."""
    options: int = 16
    """Options per setting."""

    def __post_init__(self):
        own = "PairGrid"
        _check_axes(own, self.axes)
        check_setting(own, "base", self.base)
        checks.number(own, "seed", self.seed, low=0, integer=True)
        checks.number(own, "options", self.options, low=1, integer=True)

    def measure(self, setting: dict) -> dict:
        """The setting's statistics and score."""
        rng = np.random.default_rng(self.seed)
        sequence = [self.gaits[i] for i in rng.integers(0, 2, size=self.options)]
        records = measure.chained_options(Body.alone(*split_setting(setting)), sequence)
        summary = measure.summarise(records)
        keep = {k: v for k, v in summary.items()
                if k.split("_")[0] in self.gaits or k == "fall_rate"}
        return dict(keep, score=measure.stage_score(summary, self.gaits))


def long_chains(setting: dict, seeds, options: int, random_heading: bool,
                body: Body | None = None) -> list:
    """Random chains of all four gaits, one per seed; the options' records.

    After a fall the robot is placed on its feet where it lies. ``body``: the robot of
    ``setting`` to walk (a new one by default).
    """
    w = body if body is not None else Body.alone(*split_setting(setting))
    records = []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        heading = float(rng.uniform(-np.pi, np.pi)) if random_heading else 0.0
        records += measure.chained_options(w, measure.random_sequence(rng, options), heading)
    return records


@dataclasses.dataclass(frozen=True)
class CombinedChains:
    """Stage 3: stage 1's best bodies with stage 2's sideways setting, in chains of all gaits.

    One row per body: the setting, its options' statistics and :func:`measure.combined_score`.
    """

    bodies: tuple[Setting, ...] = SAGITTAL_BEST
    """Stage 1's best settings, best first."""
    sideways: Setting = LATERAL_CHOICE
    """Stage 2's sideways setting, added to each."""
    seed: int = CALIBRATION_SEED
    """Chain i starts from seed + 1 + i (facing +y)."""
    chains: int = 3
    """Chains per setting."""
    options: int = 40
    """Options per chain."""

    def __post_init__(self):
        own = "CombinedChains"
        for i, body in enumerate(self.bodies):
            check_setting(own, f"bodies[{i}]", body)
        check_setting(own, "sideways", self.sideways)
        checks.number(own, "seed", self.seed, low=0, integer=True)
        checks.number(own, "chains", self.chains, low=1, integer=True)
        checks.number(own, "options", self.options, low=1, integer=True)

    @property
    def units(self) -> int:
        """One unit per body."""
        return len(self.bodies)

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The body's row."""
        setting = dict(self.bodies[unit], **dict(self.sideways))
        seeds = [self.seed + 1 + i for i in range(self.chains)]
        summary = measure.summarise(long_chains(setting, seeds, self.options, False))
        return pd.DataFrame([dict(setting, **summary, score=measure.combined_score(summary))]), {}


@dataclasses.dataclass(frozen=True)
class LongChainGrid(_Grid):
    """Stage 4 (and its settings at other physics steps): long chains from random headings.

    One row per setting: the setting, its options' statistics and :func:`measure.long_score`.
    """

    axes: Axes
    """The parameters searched and their values."""
    base: Setting = COMBINED_CHOICE
    """The parameters held fixed (stage 3's choice)."""
    seed: int = CALIBRATION_SEED + 100
    """Chain i starts from seed + i, at a heading drawn from it."""
    chains: int = 6
    """Chains per setting."""
    options: int = 50
    """Options per chain."""

    def __post_init__(self):
        own = "LongChainGrid"
        _check_axes(own, self.axes)
        check_setting(own, "base", self.base)
        checks.number(own, "seed", self.seed, low=0, integer=True)
        checks.number(own, "chains", self.chains, low=1, integer=True)
        checks.number(own, "options", self.options, low=1, integer=True)

    def measure(self, setting: dict) -> dict:
        """The setting's statistics and score."""
        seeds = [self.seed + i for i in range(self.chains)]
        summary = measure.summarise(long_chains(setting, seeds, self.options, True))
        return dict(summary, score=measure.long_score(summary))


#: The calibrated setting: the body's and the gait's presets (at the calibration's 5-ms step).
CALIBRATED: Setting = (("step_scale", 2.5), ("sagittal_scale", 3.0), ("hip_pitch_offset", 60.0),
                       ("foot_scale", 1.3), ("servo_gain", 10.0), ("lateral_scale", 5.0),
                       ("lateral_hip_pitch_offset", 36.0), ("turn_overlay", 0.0),
                       ("turn_phase", 0.0))


@dataclasses.dataclass(frozen=True)
class TimestepCheck:
    """The chosen gait and the stand-ups at several physics steps.

    One row per step: stage 4's chains (the same seeds at every step) and their statistics,
    the share of ``standups`` drops on each side that got up, the simulated seconds of the
    chains as the body's clock counts them (falls end an option early; each chain starts with
    a half-second stance) and the CPU seconds they took (``cpu_seconds``), the model built
    before the clock starts.
    """

    setting: Setting = CALIBRATED
    """The setting checked (the calibration's choice)."""
    timesteps: tuple[float, ...] = (0.005, 1 / 150, 0.008, 0.01)
    """The physics steps (s): the literal body's, the field task's, 8 and 10 ms."""
    seed: int = 500
    """Chain i starts from seed + i; the drops draw from the seed."""
    chains: int = 6
    """Chains per step."""
    options: int = 50
    """Options per chain."""
    standups: int = 10
    """Stand-up attempts per lying side."""

    def __post_init__(self):
        own = "TimestepCheck"
        check_setting(own, "setting", self.setting)
        checks.sequence(own, "timesteps", self.timesteps, low=0, low_open=True)
        checks.number(own, "seed", self.seed, low=0, integer=True)
        for field in ("chains", "options", "standups"):
            checks.number(own, field, getattr(self, field), low=1, integer=True)

    @property
    def units(self) -> int:
        """One unit per physics step."""
        return len(self.timesteps)

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The step's row."""
        setting = dict(self.setting, timestep=self.timesteps[unit])
        w = Body.alone(*split_setting(setting))
        cpu = time.process_time()
        records = long_chains(setting, [self.seed + i for i in range(self.chains)],
                              self.options, True, w)
        cpu = time.process_time() - cpu
        simulated = w.sim_time
        row = dict(setting, **measure.summarise(records))
        rng = np.random.default_rng(self.seed)
        for side in ("back", "front"):
            ok = 0
            for _ in range(self.standups):
                standup.drop_lying(w.model, w.data, rng, side, w.stance_deg)
                ok += w.get_up().success
            row[f"standup_{side}_success"] = ok / self.standups
        row.update(simulated_seconds=simulated, cpu_seconds=cpu)
        return pd.DataFrame([row]), {}
