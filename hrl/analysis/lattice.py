"""Exact baselines for the 2D world: its 5 m lattice seen as a finite Markov chain.

In the 2D world (thesis §1.4, §2.3.1) every action moves the agent exactly one step (5 m) along
an axis or leaves it where it is, so from a start (x0, y0) the agent only ever stands on the
lattice {(x0 + 5i, y0 + 5j)} inside the field. The lattice, and so the world seen from that
start, is fixed by the start's *offset* (u, v) = (x0 mod 5, y0 mod 5): with u = 0 the field has
22 columns, otherwise 21; the doorway holds one row of y when v = 0, otherwise two; and 1 to 4
lattice points lie strictly within 5 m of the goal (95, 5), depending on (u, v) (2, 3 or 4 off a
set of measure zero; just 1 only at u = v = 0). Each offset thus gives a small absorbing Markov
chain (at most 22 × 11 states, 4 actions), and questions about random or epsilon-greedy
behaviour have exact answers:

* :func:`random_walk_stats`: the length of a uniform random walk from a uniform start to the
  goal, capped at the run limit and uncapped. Nothing is learned before the first reward
  (§2.5 says the agent does not learn during a run), so this is the expected length of run 0,
  which §2.5 reports as under 200 steps (the ledger's known discrepancy 1, 'Run 0').
* :func:`epsilon_greedy_floor`: the expected steps to goal of the best policy when each action
  is replaced by a uniformly random one with probability epsilon (Table 2.1 uses 0.1): no
  epsilon-greedy learner can do better on average, so the learning curves can at best approach
  it.

Averaging over the continuous start area: a uniform start x0 in [a, b] is the same as a pair
(offset u, lattice index i) with u + 5i in [a, b], every such pair having the same density. So
offsets are taken on a midpoint grid over [0, 5)², and every (grid offset, lattice start point)
pair gets the same weight (a 100 × 100 grid by default). An offset therefore weighs in proportion
to its number of lattice start points. For Fig. 2.1 that number is 9 × 10 at every offset off a
set of measure zero, because the start area's sides (45 and 50 m) are whole multiples of 5 m; the
closed area's extra edge points at u = 0 or v = 0 (10 × 11 there) never occur on the grid, since
midpoints are never 0. The chain only changes when the offset crosses a critical value (a field,
obstacle or start-area edge, mod 5 m) or a lattice point crosses the goal circle, so offsets are
grouped by that signature and each distinct chain is solved once, weighted by its share of the
(offset, start point) pairs.

Each chain, and its answers, come from :mod:`hrl.analysis.markov`, which takes the geometry from
the world itself (:func:`hrl.envs.two_room.segment_blocked`,
:func:`~hrl.envs.two_room.next_position` and :func:`~hrl.envs.two_room.in_goal`); this module
groups the offsets and averages over the start area.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hrl.analysis.markov import (
    ChainWalk,
    check_config,
    check_epsilon,
    check_int,
    lattice_chain,
    lattice_point,
    optimal_policy,
    random_walk_on_chain,
)
from hrl.envs.two_room import TwoRoomConfig, in_goal

#: Default number of midpoint offsets per axis: the grid is ``DEFAULT_GRID`` × ``DEFAULT_GRID``.
DEFAULT_GRID = 100


@dataclasses.dataclass(frozen=True)
class OffsetClass:
    """A set of grid offsets that all give the same chain."""

    offset: tuple[float, float]
    """A representative offset (the first one on the grid)."""
    n_offsets: int
    """Number of grid offsets in the class."""
    n_goal: int
    """Number of goal states of the chain."""
    n_start: int
    """Number of lattice start points per offset."""
    share: float
    """The class's share of the (offset, start point) pairs, i.e. of the start distribution."""


@dataclasses.dataclass(frozen=True)
class RandomWalkStats:
    """Uniform random walk from a uniform start in the start area (run 0 of any learner)."""

    capped_mean: float
    """E[min(T, cap)]: the mean steps to goal as the learning curves count them."""
    p_reach: float
    """P(T <= cap): the chance that the walk reaches the goal before the run is cut."""
    uncapped_mean: float
    """E[T], the expected hitting time of the goal without a cap."""
    cap: int
    """The step cap used."""
    grid: int
    """Offsets were a ``grid`` × ``grid`` midpoint grid over [0, step)²."""
    classes: tuple[OffsetClass, ...]
    """The distinct chains on the grid."""
    per_class: tuple[ChainWalk, ...]
    """The walk's statistics on each class's chain, in the order of ``classes``."""


@dataclasses.dataclass(frozen=True)
class EpsilonGreedyFloor:
    """Expected steps to goal of the best policy acted epsilon-greedily, from a uniform start."""

    epsilon: float
    """Probability that an action is replaced by a uniformly random one."""
    mean: float
    """The expected steps to goal, averaged over the start area (uncapped)."""
    grid: int
    """Offsets were a ``grid`` × ``grid`` midpoint grid over [0, step)²."""
    classes: tuple[OffsetClass, ...]
    """The distinct chains on the grid."""
    per_class: tuple[float, ...]
    """The expected steps on each class's chain, in the order of ``classes``."""


def _offset_grid(grid: int, step: float) -> np.ndarray:
    return (np.arange(grid) + 0.5) * (step / grid)


def _axis_signature(c: float, critical: list[float], step: float) -> tuple[int, ...]:
    # Whether c + step·i <= e holds for an index i changes only where c crosses e mod step.
    return tuple(int(np.sign(c - e % step)) for e in critical)


def _goal_signature(offset: tuple[float, float], config: TwoRoomConfig) -> frozenset:
    """Lattice indices (i, j) of the points of ``offset``'s lattice that are in the goal.

    Only indices whose coordinate is within the goal radius of the goal's, and at most one
    past the field, are tried; ``in_goal`` decides.
    """
    step, r = config.step_size, config.goal_radius

    def index_range(centre: float, c: float, extent: float) -> range:
        last = int((extent - c) // step) + 1
        lo = max(0, math.floor((centre - r - c) / step))
        return range(lo, min(last, math.ceil((centre + r - c) / step)) + 1)

    i_range = index_range(config.goal[0], offset[0], config.width)
    j_range = index_range(config.goal[1], offset[1], config.height)
    return frozenset((i, j) for i in i_range for j in j_range
                     if in_goal(lattice_point(offset, i, j, step), config))


def _offset_classes(config: TwoRoomConfig, grid: int) -> list[tuple[tuple[float, float], int]]:
    """Group the grid's offsets by the chain they give: (representative offset, count) each."""
    step = config.step_size
    x0, x1, y0, y1 = config.start_area
    critical_x = [0.0, config.width, x0, x1] + [e for b in config.obstacles for e in b[:2]]
    critical_y = [0.0, config.height, y0, y1] + [e for b in config.obstacles for e in b[2:]]
    axis = _offset_grid(grid, step)
    sig_x = [_axis_signature(u, critical_x, step) for u in axis]
    sig_y = [_axis_signature(v, critical_y, step) for v in axis]
    classes: dict[tuple, list] = {}
    for a, u in enumerate(axis):
        for b, v in enumerate(axis):
            offset = (float(u), float(v))
            key = (sig_x[a], sig_y[b], _goal_signature(offset, config))
            if key in classes:
                classes[key][1] += 1
            else:
                classes[key] = [offset, 1]
    return [(offset, count) for offset, count in classes.values()]


def _solved_classes(config: TwoRoomConfig, grid: int, solve):
    """Build each distinct chain once, solve it, and weight it by its (offset, start) pairs."""
    rows = []
    for offset, count in _offset_classes(config, grid):
        chain = lattice_chain(offset, config)
        n_start = int(chain.start.sum())
        if n_start:
            rows.append((offset, count, int(chain.goal.sum()), n_start, solve(chain)))
    total = sum(count * n_start for _, count, _, n_start, _ in rows)
    if total == 0:
        raise ValueError(
            f"the start area {config.start_area} holds no lattice point inside the field")
    classes = tuple(OffsetClass(offset=offset, n_offsets=count, n_goal=n_goal, n_start=n_start,
                                share=count * n_start / total)
                    for offset, count, n_goal, n_start, _ in rows)
    return classes, tuple(result for *_, result in rows)


def _weighted(classes: tuple[OffsetClass, ...], values) -> float:
    return float(sum(c.share * value for c, value in zip(classes, values, strict=True)))


def random_walk_stats(config: TwoRoomConfig | None = None, cap: int | None = None,
                      grid: int = DEFAULT_GRID) -> RandomWalkStats:
    """Length of a uniform random walk from a uniform start in the start area to the goal.

    Each step takes one of the four actions with probability 1/4, as run 0 of a learner does
    (nothing is learned before the first reward). Offsets are a ``grid`` × ``grid`` midpoint
    grid; every (offset, lattice start point) pair weighs the same (see the module docstring).

    Args:
        config: the world; Fig. 2.1's by default.
        cap: the step cap, an integer >= 1; ``config.max_steps`` (1000) by default.
        grid: offsets per axis, an integer >= 1.

    Returns:
        E[min(T, cap)], P(T <= cap), E[T] and the per-class breakdown.

    Raises:
        ValueError: if cap or grid is below 1 or not an integer, or the start area holds no
            lattice point.
    """
    config = check_config(config if config is not None else TwoRoomConfig())
    cap = check_int("cap", config.max_steps if cap is None else cap, 1)
    grid = check_int("grid", grid, 1)
    classes, walks = _solved_classes(config, grid, lambda c: random_walk_on_chain(c, cap))
    return RandomWalkStats(
        capped_mean=_weighted(classes, (w.capped_mean for w in walks)),
        p_reach=_weighted(classes, (w.p_reach for w in walks)),
        uncapped_mean=_weighted(classes, (w.uncapped_mean for w in walks)),
        cap=cap, grid=grid, classes=classes, per_class=walks,
    )


def epsilon_greedy_floor(epsilon: float = 0.1, config: TwoRoomConfig | None = None,
                         grid: int = DEFAULT_GRID) -> EpsilonGreedyFloor:
    """Expected steps to goal of the best epsilon-greedy policy, from a uniform start.

    On each lattice chain the policy minimising expected steps under epsilon action noise is
    found by policy iteration (:func:`optimal_policy`); its expected steps are averaged over the
    start area as in :func:`random_walk_stats`. The value is uncapped; with the 1000-step cap it
    would be lower only by the negligible mass of runs longer than the cap.

    Args:
        epsilon: probability that an action is replaced by a uniformly random one, in [0, 1].
        config: the world; Fig. 2.1's by default.
        grid: offsets per axis, an integer >= 1.

    Returns:
        The floor and its per-class breakdown.

    Raises:
        ValueError: if epsilon is outside [0, 1], grid is below 1 or not an integer, or the
            start area holds no lattice point.
    """
    epsilon = check_epsilon(epsilon)
    config = check_config(config if config is not None else TwoRoomConfig())
    grid = check_int("grid", grid, 1)
    classes, means = _solved_classes(
        config, grid,
        lambda c: float(optimal_policy(c, epsilon).values[c.start].mean()))
    return EpsilonGreedyFloor(epsilon=epsilon, mean=_weighted(classes, means), grid=grid,
                              classes=classes, per_class=means)
