"""One offset's 5 m lattice of the 2D world as an absorbing Markov chain, solved exactly.

:func:`lattice_chain` builds the chain (states, moves, goal and start states) from the world's
own geometry (:func:`hrl.envs.two_room.segment_blocked`, :func:`~hrl.envs.two_room.next_position`
and :func:`~hrl.envs.two_room.in_goal`); :func:`random_walk_on_chain` gives a uniform random
walk's length on it and :func:`optimal_policy` the best policy under epsilon-greedy action noise.
:mod:`hrl.analysis.lattice` averages them over the start area.
"""

from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from hrl.envs.two_room import DIRECTIONS, TwoRoomConfig, in_goal, next_position, segment_blocked

N_ACTIONS = len(DIRECTIONS)


@dataclasses.dataclass(frozen=True, eq=False)
class LatticeChain:
    """The 5 m lattice from one offset, as a finite Markov chain with 4 actions.

    States are the lattice points inside the field that touch no obstacle, in order of their
    lattice index (i, j). A run ends on *arriving* in a goal state, so goal states are absorbing
    once entered; their own moves are still recorded, for a run that would start in the goal.
    """

    offset: tuple[float, float]
    """(u, v): the lattice is {(u + step·i, v + step·j)}."""
    step: float
    """The lattice spacing (the config's step size)."""
    points: np.ndarray
    """(n, 2) positions of the states."""
    indices: np.ndarray
    """(n, 2) lattice indices (i, j) of the states."""
    next_index: np.ndarray
    """(n, 4) state reached by each action (up, down, left, right); a failed move stays put."""
    goal: np.ndarray
    """(n,) whether the state is strictly within the goal radius."""
    start: np.ndarray
    """(n,) whether the state lies in the (closed) start area."""
    state_at: np.ndarray
    """Lattice index (i, j) to state number, -1 where the point is not a state."""

    @property
    def n_states(self) -> int:
        """Number of states."""
        return len(self.points)

    def index_of(self, position) -> int:
        """The state at ``position`` (a point of this lattice, up to rounding error).

        Raises:
            ValueError: if ``position`` is not within 1 mm of a state of this lattice.
        """
        position = np.asarray(position, dtype=float)
        ij = np.rint((position - np.asarray(self.offset)) / self.step).astype(int)
        inside = np.all(ij >= 0) and np.all(ij < self.state_at.shape)
        k = int(self.state_at[ij[0], ij[1]]) if inside else -1
        if k < 0 or np.max(np.abs(self.points[k] - position)) > 1e-3:
            raise ValueError(f"position {position.tolist()} is not a state of this lattice")
        return k


@dataclasses.dataclass(frozen=True)
class ChainWalk:
    """A uniform random walk on one chain, from a uniform start state."""

    capped_mean: float
    """E[min(T, cap)], T the number of steps to the goal."""
    p_reach: float
    """P(T <= cap)."""
    uncapped_mean: float
    """E[T] (inf if some start cannot reach the goal)."""


@dataclasses.dataclass(frozen=True)
class ChainPolicy:
    """The policy minimising expected steps to goal under epsilon-greedy action noise."""

    epsilon: float
    """Probability that the action is replaced by a uniformly random one."""
    actions: np.ndarray
    """(n,) best action per state (-1 where the goal cannot be reached)."""
    values: np.ndarray
    """(n,) expected steps to goal from each state when starting there (inf if unreachable)."""


def lattice_point(offset: tuple[float, float], i: int, j: int, step: float) -> np.ndarray:
    """The lattice point (u + step·i, v + step·j); one formula for chains and their grouping."""
    return np.array([offset[0] + step * i, offset[1] + step * j])


def check_config(config) -> TwoRoomConfig:
    """``config`` itself if it is a :class:`~hrl.envs.two_room.TwoRoomConfig`, else a ValueError."""
    if not isinstance(config, TwoRoomConfig):
        raise ValueError(f"config must be a TwoRoomConfig, got {type(config).__name__}")
    return config


def _check_offset(offset, config: TwoRoomConfig) -> tuple[float, float]:
    try:
        u, v = (float(c) for c in offset)
    except (TypeError, ValueError):
        raise ValueError(f"offset must be a pair of numbers (u, v), got {offset!r}") from None
    for name, c in (("u", u), ("v", v)):
        if not (math.isfinite(c) and 0.0 <= c < config.step_size):
            raise ValueError(
                f"offset {name} must be in [0, step_size) = [0, {config.step_size}), got {c}")
    return u, v


def check_int(name: str, value, minimum: int) -> int:
    """``value`` as an int if it is an integer (not a bool) >= ``minimum``, else a ValueError."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def check_epsilon(epsilon) -> float:
    """``epsilon`` as a float if it is a probability in [0, 1] (not a bool), else a ValueError."""
    if isinstance(epsilon, bool) or not isinstance(epsilon, numbers.Real) or not (
            0.0 <= float(epsilon) <= 1.0):
        raise ValueError(f"epsilon must be a probability in [0, 1], got {epsilon!r}")
    return float(epsilon)


def lattice_chain(offset: tuple[float, float], config: TwoRoomConfig | None = None
                  ) -> LatticeChain:
    """The lattice from ``offset`` as a Markov chain: states, moves, goal and start states.

    Args:
        offset: (u, v), each in [0, config.step_size): the lattice is {(u + 5i, v + 5j)}.
        config: the world; Fig. 2.1's by default.

    Returns:
        The chain. States are the lattice points in the field touching no obstacle; the
        moves come from ``next_position``, the goal states from ``in_goal``, and the start
        states are the states inside the closed start area.

    Raises:
        ValueError: if an offset component is outside [0, step_size) or config is not a
            ``TwoRoomConfig``.
    """
    config = check_config(config if config is not None else TwoRoomConfig())
    offset = _check_offset(offset, config)
    step = config.step_size
    # One extra index per axis: whether the last candidate is in the field is segment_blocked's
    # call, not this rounding's.
    shape = (int((config.width - offset[0]) // step) + 2,
             int((config.height - offset[1]) // step) + 2)
    state_at = np.full(shape, -1, dtype=int)
    points, indices = [], []
    for i in range(shape[0]):
        for j in range(shape[1]):
            p = lattice_point(offset, i, j, step)
            if not segment_blocked(p, p, config):  # in the field and touching no obstacle
                state_at[i, j] = len(points)
                points.append(p)
                indices.append((i, j))
    n = len(points)
    points_arr = np.array(points, dtype=float).reshape(n, 2)
    indices_arr = np.array(indices, dtype=int).reshape(n, 2)
    next_index = np.empty((n, N_ACTIONS), dtype=int)
    for k, p in enumerate(points):
        for a in range(N_ACTIONS):
            i, j = np.rint((next_position(p, a, config) - offset) / step).astype(int)
            next_index[k, a] = state_at[i, j]
    if np.any(next_index < 0):  # a successful move ends on a free point, which is a state
        raise AssertionError("a move left the lattice's states")
    x0, x1, y0, y1 = config.start_area
    goal = np.array([in_goal(p, config) for p in points], dtype=bool)
    start = np.array([x0 <= p[0] <= x1 and y0 <= p[1] <= y1 for p in points], dtype=bool)
    for array in (points_arr, indices_arr, next_index, goal, start, state_at):
        array.setflags(write=False)
    return LatticeChain(offset=offset, step=step, points=points_arr, indices=indices_arr,
                        next_index=next_index, goal=goal, start=start, state_at=state_at)


def _can_reach(chain: LatticeChain, targets: np.ndarray) -> np.ndarray:
    """States from which some path of moves through non-goal states reaches ``targets``."""
    reach = targets.copy()
    while True:
        new = reach | (~chain.goal & np.any(reach[chain.next_index], axis=1))
        if np.array_equal(new, reach):
            return reach
        reach = new


def _proper_states(chain: LatticeChain) -> np.ndarray:
    """Non-goal states that reach the goal w.p. 1 whenever every action has positive probability.

    They are those that cannot wander to a state with no path to the goal.
    """
    reaches_goal = _can_reach(chain, chain.goal)
    trapped = ~chain.goal & ~reaches_goal
    return ~chain.goal & ~_can_reach(chain, trapped)


def _transition_matrix(chain: LatticeChain, action_probs: np.ndarray) -> sp.csr_array:
    """Transition matrix with action a taken w.p. ``action_probs[state, a]``, goal columns removed.

    Mass that arrives in the goal is absorbed, so the rows sum to 1 minus the absorption.
    """
    n = chain.n_states
    rows = np.repeat(np.arange(n), N_ACTIONS)
    cols = chain.next_index.ravel()
    data = np.asarray(action_probs, dtype=float).ravel()
    keep = ~chain.goal[cols]
    return sp.csr_array((data[keep], (rows[keep], cols[keep])), shape=(n, n))


def _expected_steps(chain: LatticeChain, matrix: sp.csr_array, finite: np.ndarray
                    ) -> np.ndarray:
    """Expected steps to goal from every state, for the chain with (goal-removed) ``matrix``.

    Solves (I - Q) h = 1 on the ``finite`` states; a start in the goal takes one step first.
    """
    h = np.full(chain.n_states, np.inf)
    f = np.flatnonzero(finite)
    if len(f):
        q = matrix[f][:, f]
        h[f] = spla.spsolve(sp.csc_array(sp.eye_array(len(f)) - q), np.ones(len(f)))
    # One step from a goal state (only matters for a run that starts in the goal).
    h_next = np.where(chain.goal, 0.0, h)
    g = np.flatnonzero(chain.goal)
    if len(g):
        rows = matrix[g]
        finite_part = rows @ np.where(np.isfinite(h_next), h_next, 0.0)
        leaks = rows @ (~np.isfinite(h_next)).astype(float)
        h[g] = np.where(leaks > 0, np.inf, 1.0 + finite_part)
    return h


def random_walk_on_chain(chain: LatticeChain, cap: int) -> ChainWalk:
    """The uniform random walk on ``chain`` from a uniform start state.

    E[min(T, cap)] = sum over t < cap of P(T > t), with P(T > t) from propagating the start
    distribution over the non-goal states exactly; E[T] from the absorbing chain's linear system.

    Args:
        chain: the lattice chain; it must have at least one start state.
        cap: the step cap, an integer >= 1.

    Returns:
        The capped mean, P(T <= cap) and the uncapped mean.

    Raises:
        ValueError: if cap < 1 or the chain has no start state.
    """
    cap = check_int("cap", cap, 1)
    n_start = int(chain.start.sum())
    if n_start == 0:
        raise ValueError("the chain has no start state (no lattice point in the start area)")
    matrix = _transition_matrix(chain, np.full((chain.n_states, N_ACTIONS), 1.0 / N_ACTIONS))
    step = matrix.T.tocsr()
    survival = chain.start / n_start
    total = 0.0
    for _ in range(cap):
        total += survival.sum()
        survival = step @ survival
    h = _expected_steps(chain, matrix, _proper_states(chain))
    return ChainWalk(capped_mean=float(total), p_reach=float(1.0 - survival.sum()),
                     uncapped_mean=float(h[chain.start].mean()))


def _shortest_steps(chain: LatticeChain) -> np.ndarray:
    """Fewest steps to arrive in the goal from each state (inf if impossible)."""
    d = np.full(chain.n_states, np.inf)
    while True:
        arrive = np.where(chain.goal, 0.0, d)[chain.next_index]
        new = 1.0 + arrive.min(axis=1)
        new = np.where(chain.goal, new, np.minimum(d, new))
        if np.array_equal(new, d):
            return d
        d = new


def optimal_policy(chain: LatticeChain, epsilon: float = 0.1, max_iterations: int = 200
                   ) -> ChainPolicy:
    """The policy minimising expected steps to goal when actions are epsilon-greedy noisy.

    With probability ``epsilon`` the chosen action is replaced by one of the four drawn
    uniformly (so the chosen one still happens with probability 1 - epsilon + epsilon/4).
    Policy iteration, started from the shortest-path policy (which is proper), evaluates each
    policy exactly with a sparse linear solve.

    Args:
        chain: the lattice chain.
        epsilon: the exploration rate, in [0, 1].
        max_iterations: bound on the policy-iteration steps.

    Returns:
        The best action and the expected steps to goal from every state.

    Raises:
        ValueError: if epsilon is outside [0, 1] or max_iterations < 1.
        RuntimeError: if policy iteration does not settle within ``max_iterations``.
    """
    epsilon = check_epsilon(epsilon)
    max_iterations = check_int("max_iterations", max_iterations, 1)
    n = chain.n_states
    shortest = _shortest_steps(chain)
    finite = ~chain.goal & (np.isfinite(shortest) if epsilon == 0.0 else _proper_states(chain))
    arrive_short = np.where(chain.goal, 0.0, shortest)[chain.next_index]
    actions = np.argmin(arrive_short, axis=1)
    rows = np.arange(n)
    for _ in range(max_iterations):
        probs = np.full((n, N_ACTIONS), epsilon / N_ACTIONS)
        probs[rows, actions] += 1.0 - epsilon
        values = _expected_steps(chain, _transition_matrix(chain, probs), finite)
        arrive = np.where(chain.goal, 0.0, values)[chain.next_index]
        best = arrive.min(axis=1)
        current = arrive[rows, actions]
        improve = current > best + 1e-9 * (1.0 + np.abs(best))
        improve &= finite | chain.goal
        if not improve.any():
            actions = np.where(np.isfinite(values), actions, -1)
            for array in (actions, values):
                array.setflags(write=False)
            return ChainPolicy(epsilon=epsilon, actions=actions, values=values)
        actions = np.where(improve, np.argmin(arrive, axis=1), actions)
    raise RuntimeError(f"policy iteration did not settle in {max_iterations} iterations")
