"""Measuring the gait: displacement, heading change and falls per 2-s option, and the scores.

Used by the humanoid's measurements (``measurements.py``) on a :class:`Body`; the maths of
turning two poses into "along" and "across" distances is the pure function
:func:`option_displacement`, and each calibration stage's objective a pure function of a
:func:`summarise` of its options.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from hrl.core import exact
from hrl.envs.field3d import gait as gait_lib
from hrl.envs.field3d import geometry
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
    right = np.array([math.cos(h0), math.sin(h0)])
    forward = np.array([-math.sin(h0), math.cos(h0)])
    dx, dy = GAIT_DIRECTIONS[gait]
    direction = dx * right + dy * forward
    left_of = (-direction[1], direction[0])
    delta = (x1 - x0, y1 - y0)
    return (exact.dot(delta, direction), exact.dot(delta, left_of),
            float(geometry.wrap_angle(h1 - h0)))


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


# ----------------------------------------------------------------------------- the objectives
#: Limit on the mean absolute heading change per option (deg): the issue's target.
MAX_MEAN_TURN_DEG = 20.0
#: Limit on the fraction of options that fall in chained random sequences: the issue's target.
MAX_FALL_RATE = 0.05
#: The issue's targets for the distance along each gait's direction per option (m).
TARGET_ALONG: dict[str, float] = {"forward": 0.2, "backward": 0.2, "left": 0.1, "right": 0.1}


def stage_score(summary: dict, gaits: tuple[str, str]) -> float:
    """The calibration objective for a pair of opposite gaits (stages 1 and 2).

    The smaller of the two mean distances along their own directions, if no option fell and
    both gaits' mean absolute heading change is under :data:`MAX_MEAN_TURN_DEG`; otherwise
    minus the constraint violation (fall rate + excess turn in units of the limit), so that
    infeasible settings rank below every feasible one and among themselves by how far off they
    are.
    """
    turn = max(summary[f"{g}_abs_turn_mean"] for g in gaits)
    along = min(summary[f"{g}_along_mean"] for g in gaits)
    falls = summary["fall_rate"]
    if not np.isfinite(along):
        return -10.0
    if falls == 0 and turn < MAX_MEAN_TURN_DEG:
        return float(along)
    return -float(falls + max(0.0, turn - MAX_MEAN_TURN_DEG) / MAX_MEAN_TURN_DEG) - 1.0


def combined_score(summary: dict) -> float:
    """Stage 3's objective, over random chains of all four gaits.

    The smallest of the four gaits' mean distance along its direction divided by its target
    (:data:`TARGET_ALONG`), if under :data:`MAX_FALL_RATE` of the options fell and every gait's
    mean absolute turn is under the limit; else minus the violation, less 1.
    """
    ratios = [summary[f"{g}_along_mean"] / TARGET_ALONG[g] for g in gait_lib.GAIT_NAMES]
    turn = max(summary[f"{g}_abs_turn_mean"] for g in gait_lib.GAIT_NAMES)
    falls = summary["fall_rate"]
    if not np.all(np.isfinite(ratios)):
        return -10.0
    if falls < MAX_FALL_RATE and turn < MAX_MEAN_TURN_DEG:
        return float(min(ratios))
    return -float(falls + max(0.0, turn - MAX_MEAN_TURN_DEG) / MAX_MEAN_TURN_DEG) - 1.0


def target_margin(summary) -> float:
    """How far a setting clears its nearest target (stage 4's tie-break).

    The least of each gait's distance over its target, minus 1, and of each gait's
    (limit − mean absolute turn) / limit.
    """
    ratios = [summary[f"{g}_along_mean"] / TARGET_ALONG[g] for g in gait_lib.GAIT_NAMES]
    turn = max(summary[f"{g}_abs_turn_mean"] for g in gait_lib.GAIT_NAMES)
    return float(min(min(ratios) - 1.0, (MAX_MEAN_TURN_DEG - turn) / MAX_MEAN_TURN_DEG))


def long_score(summary: dict) -> float:
    """Stage 4's objective over long random chains.

    For settings whose every gait meets its distance target and the turn limit:
    1 − (fall rate + the worst gait's fall rate) / 2 + 0.001 × :func:`target_margin`, so that
    fewer falls come first and among equally few the setting with the most room to spare wins.
    Otherwise minus the violation (the shortfall of the worst distance ratio plus the excess
    turn in units of the limit), so that infeasible settings rank below every feasible one.
    """
    ratios = [summary[f"{g}_along_mean"] / TARGET_ALONG[g] for g in gait_lib.GAIT_NAMES]
    turns = [summary[f"{g}_abs_turn_mean"] for g in gait_lib.GAIT_NAMES]
    if not np.all(np.isfinite(ratios)):
        return -10.0
    if min(ratios) >= 1.0 and max(turns) < MAX_MEAN_TURN_DEG:
        worst = max(summary[f"{g}_fall_rate"] for g in gait_lib.GAIT_NAMES)
        return float(1.0 - (summary["fall_rate"] + worst) / 2 + 0.001 * target_margin(summary))
    return -float(max(0.0, 1.0 - min(ratios))
                  + max(0.0, max(turns) - MAX_MEAN_TURN_DEG) / MAX_MEAN_TURN_DEG)
