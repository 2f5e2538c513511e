"""Measuring the gait: displacement, heading change and falls per 2-s option.

Used by the calibration search and the gait report (``report.py``) on a :class:`Body`; the
maths of turning two poses into "along" and "across" distances is the pure function
:func:`option_displacement`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from hrl.envs.field3d import gait as gait_lib
from hrl.envs.field3d import sim
from hrl.envs.field3d.body import Body, Move

#: Unit direction of each gait in the robot's frame (x right, y forward).
GAIT_DIRECTIONS: dict[str, tuple[float, float]] = {
    "forward": (0.0, 1.0), "backward": (0.0, -1.0), "left": (-1.0, 0.0), "right": (1.0, 0.0),
}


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
    """Whether the torso tilted past the fall threshold (the option stopped there)."""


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


def record(move: Move) -> OptionRecord:
    """The measurement of one option the body walked."""
    return OptionRecord(move.gait, *option_displacement(move.start, move.end, move.gait),
                        move.fell)


def chained_options(body: Body, gaits: list[str], heading: float = 0.0,
                    on_fall: Callable[[Body], object] | None = Body.stand) -> list[OptionRecord]:
    """Runs ``gaits`` one after another from a fresh stance at the origin facing ``heading``.

    After a fall ``on_fall(body)`` runs, if given: by default the robot is put back on its feet
    where it lies (placed, not a stand-up motion); :meth:`Body.recover` gets it up physically.
    """
    body.stand((0.0, 0.0), heading)
    records = []
    for gait in gaits:
        records.append(record(body.option(gait)))
        if records[-1].fell and on_fall is not None:
            on_fall(body)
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
