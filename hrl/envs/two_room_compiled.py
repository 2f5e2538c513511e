"""Whole runs of the options agent in the 2D world, compiled: the same numbers, without Python.

:func:`hrl.core.agent.run_episode` runs the options agent step by step in Python, calling
HEDGER's compiled kernels (:mod:`hrl.core.kernels`) for every prediction and update. Here the
whole run is one compiled call: the world's step (:mod:`hrl.envs.two_room`), the ε-greedy choice
and its tie-breaking, each option's execution, termination and sub-task learning, the reverse
experience caches and their replay, and the top level's SMDP update (eq. 3.9). It draws from
the same generators in the same order (numba's ``numpy.random.Generator`` gives numpy's own
streams and shares their state), computes every number with the same operations, and calls the
same HEDGER kernels, so a run gives exactly the reference's result: ``tests/envs/
test_two_room_compiled.py`` checks that it does, run for run, over the agent's readings.

:func:`run_episode` takes what the reference takes, a :class:`~hrl.envs.two_room.TwoRoom` world
and an :class:`~hrl.core.agent.Agent` whose options are primitive or sub-goal options in the
world's own states, and leaves both as the reference leaves them. :func:`supports` says whether
a pair qualifies.

One number is computed by another implementation of the same function: the distance to the
goal, ``math.hypot``, CPython's own algorithm in the reference and the C library's here (they
differ in the last bit for about one pair in two hundred). It decides only whether the agent is
within the goal's radius, which the last bit can turn only for a distance within an ulp of it.
Every other function is the C library's in both (``exp``, and ``pow`` for Python's ``** 2``).
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

import numpy as np
from numba import njit
from numba.typed import List

from hrl.core import kernels
from hrl.core.agent import REPLAYS, TIES, Agent, RunResult
from hrl.core.options import REWARDS, Primitive, Subgoal

if TYPE_CHECKING:  # the world's own module imports this one (TwoRoom.run_agent)
    from hrl.envs.two_room import TwoRoom

#: How the world's step ended (the second value of :func:`step`).
MOVED, GOAL, CUT = 0, 1, 2
#: Fields of the world's parameter vector (:func:`world`).
(WIDTH, HEIGHT, STEP, GOAL_X, GOAL_Y, RADIUS, GOAL_REWARD, STEP_REWARD, MAX_STEPS,
 X0, X1, Y0, Y1, TWO) = range(14)
N_WORLD = 14
#: Option kinds in the options' table.
PRIMITIVE, SUBGOAL = 0, 1


# --- The world -------------------------------------------------------------------------------

def world(env: TwoRoom) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The world's parameters, its obstacles (n, 4) and the actions' directions, as arrays."""
    c = env.config
    params = np.zeros(N_WORLD)
    params[[WIDTH, HEIGHT, STEP]] = c.width, c.height, c.step_size
    params[[GOAL_X, GOAL_Y, RADIUS]] = c.goal[0], c.goal[1], c.goal_radius
    params[[GOAL_REWARD, STEP_REWARD, MAX_STEPS]] = c.goal_reward, c.step_reward, c.max_steps
    params[[X0, X1, Y0, Y1]] = c.start_area
    params[TWO] = 2.0  # the exponent of gauss's squares, unknown to the compiler
    obstacles = np.array(c.obstacles, dtype=float).reshape(-1, 4)
    return params, obstacles, np.ascontiguousarray(env.directions, dtype=float)


@njit(cache=True)
def blocked(p0, p1, q0, q1, params, obstacles):
    """:func:`hrl.envs.two_room.segment_blocked` for the move (p0, p1) → (q0, q1)."""
    if not (0.0 <= q0 <= params[WIDTH] and 0.0 <= q1 <= params[HEIGHT]):
        return True
    x_lo, x_hi = min(p0, q0), max(p0, q0)
    y_lo, y_hi = min(p1, q1), max(p1, q1)
    for i in range(len(obstacles)):
        bx0, bx1, by0, by1 = obstacles[i, 0], obstacles[i, 1], obstacles[i, 2], obstacles[i, 3]
        if x_lo <= bx1 and bx0 <= x_hi and y_lo <= by1 and by0 <= y_hi:
            return True
    return False


@njit(cache=True)
def step(position, action, steps, params, obstacles, directions):
    """:meth:`hrl.envs.two_room.TwoRoom.step`: moves ``position`` in place by ``action``.

    ``steps`` is the run's step count before this one. Returns the reward and how the step
    ended (:data:`MOVED`, :data:`GOAL` or :data:`CUT`).
    """
    p0, p1 = position[0], position[1]
    q0 = p0 + params[STEP] * directions[action, 0]
    q1 = p1 + params[STEP] * directions[action, 1]
    if not blocked(p0, p1, q0, q1, params, obstacles):
        position[0], position[1] = q0, q1
    if math.hypot(position[0] - params[GOAL_X], position[1] - params[GOAL_Y]) < params[RADIUS]:
        return params[GOAL_REWARD], GOAL
    if steps + 1 >= params[MAX_STEPS]:
        return params[STEP_REWARD], CUT
    return params[STEP_REWARD], MOVED


# --- The agent -------------------------------------------------------------------------------

@njit(cache=True)
def choose(rng, epsilon, greedy, first, x, mask, cfg, points, values, tree):
    """:meth:`hrl.core.agent.Learner.act` with :func:`hrl.core.agent.greedy_action`.

    Explores with probability ``epsilon`` (not when ``greedy``), uniformly among the True
    entries of ``mask``; else takes a greedy one, ties broken at random or, with ``first``, by
    the lowest index.
    """
    n = len(mask)
    if not greedy and rng.random() < epsilon:
        count = 0
        for i in range(n):
            count += mask[i]
        k = rng.integers(0, count)
        for i in range(n):
            if mask[i]:
                if k == 0:
                    return i
                k -= 1
    q = kernels.action_values(x, mask, cfg, points, values, tree)
    top = q[0]
    for i in range(1, n):
        if q[i] > top:
            top = q[i]
    best = np.empty(n, dtype=np.int64)
    count = 0
    for i in range(n):
        if q[i] == top:
            best[count] = i
            count += 1
    if count == 1 or first:
        return best[0]
    return best[rng.integers(0, count)]


@njit(cache=True)
def inside(x, low, high):
    """:func:`hrl.core.options.inside` with unbounded ends as ∓inf."""
    for j in range(len(x)):
        if x[j] < low[j] or x[j] >= high[j]:
            return False
    return True


@njit(cache=True)
def gauss(x, centre, h, two):
    """:func:`hrl.core.options.gauss`: exp(−|x − c|² / h²).

    The squares as Python's ``(s − c) ** 2`` computes them: the C library's pow(d, 2.0), which
    differs from d·d in the last bit for about one value in a thousand. ``two`` is 2.0, handed
    in at run time: a constant exponent would be compiled as d·d.
    """
    d2 = 0.0
    for j in range(len(x)):
        d2 += math.pow(x[j] - centre[j], two)
    return math.exp(-d2 / (h * h))


@njit(cache=True)
def _replay(stack, count, n_choices, cfg, points, values, actions, tree):
    """Replays the first ``count`` experiences of ``stack`` newest first (Algorithm 2)."""
    states, choices, rewards, nexts, discounts, masks = stack
    m = count
    s = np.empty((m, states.shape[1]))
    a = np.empty(m, dtype=np.int64)
    r = np.empty(m)
    nx = np.empty((m, states.shape[1]))
    d = np.empty(m)
    av = np.empty((m, n_choices), dtype=np.bool_)
    for i in range(m):
        j = count - 1 - i
        s[i] = states[j]
        a[i] = choices[j]
        r[i] = rewards[j]
        nx[i] = nexts[j]
        d[i] = discounts[j]
        av[i] = masks[j]
    kernels.train_batch(s, a, r, nx, d, av, cfg, points, values, actions, tree)


@njit(cache=True)
def _new_stack(cap, dim, n_choices):
    return (np.empty((cap, dim)), np.empty(cap, dtype=np.int64), np.empty(cap),
            np.empty((cap, dim)), np.empty(cap), np.ones((cap, n_choices), dtype=np.bool_))


@njit(cache=True)
def _push(stack, count, state, choice, reward, nxt, discount, mask):
    states, choices, rewards, nexts, discounts, masks = stack
    states[count] = state
    choices[count] = choice
    rewards[count] = reward
    nexts[count] = nxt
    discounts[count] = discount
    masks[count] = mask
    return count + 1


@njit(cache=True)
def _available(x, kinds, lows, highs, mask):
    """Fills ``mask``, the top level's choices in state ``x``; whether a sub-goal is among them.

    Every primitive option, and the sub-goal options whose initiation set holds ``x``.
    """
    offered = False
    for i in range(len(kinds)):
        if kinds[i] == PRIMITIVE:
            mask[i] = True
        else:
            mask[i] = inside(x, lows[i], highs[i])
            offered = offered or mask[i]
    return offered


@njit(cache=True)
def run(rng, position, params, obstacles, directions, kinds, option_action, option_learner,
        lows, highs, centres, widths, r_terms, gauss_reward, epsilon, greedy, learning,
        replay, first, cfgs, points, values, actions, trees, gamma, conditional):
    """One run of the options agent from ``position``: :func:`hrl.core.agent.run_episode`.

    Learner 0 is the top level (choices: the options), learner ``option_learner[i]`` option i's
    (choices: the world's actions); each learner's HEDGER arrays are the i-th of ``cfgs``,
    ``points``, ``values``, ``actions`` and ``trees``, with room for every sample the run can
    add. ``conditional``: whether any option has an initiation set (else every option is
    available everywhere and no initiation set is tested). Returns the trajectory, the actions
    and rewards of every primitive step, whether the goal was reached, and the counts of
    decisions, option calls, steps inside options and decisions at which an option was
    offered; ``-1`` decisions if a state had no option available.
    """
    max_steps = int(params[MAX_STEPS])
    dim = len(position)
    n_options = len(kinds)
    n_actions = len(directions)
    trajectory = np.empty((max_steps + 1, dim))
    taken = np.empty(max_steps, dtype=np.int64)
    paid = np.empty(max_steps)
    trajectory[0] = position
    n_learners = len(cfgs)
    stacks = [_new_stack(max_steps, dim, n_options if j == 0 else n_actions)
              for j in range(n_learners)]
    counts = np.zeros(n_learners, dtype=np.int64)
    mask = np.ones(n_options, dtype=np.bool_)
    next_mask = np.ones(n_options, dtype=np.bool_)
    every = np.ones(n_actions, dtype=np.bool_)
    offered_here = False
    if conditional:
        offered_here = _available(position, kinds, lows, highs, mask)
    state = position.copy()
    steps = decisions = option_calls = option_steps = offered = 0
    status = MOVED
    while True:
        choice = choose(rng, epsilon[0], greedy[0], first[0], state, mask, cfgs[0], points[0],
                        values[0], trees[0])
        offered += offered_here
        # -- execute the option (hrl.core.agent.execute)
        j = option_learner[choice]
        start = steps
        here = state.copy()
        while True:
            if kinds[choice] == PRIMITIVE:
                action = option_action[choice]
            else:
                action = choose(rng, epsilon[j], greedy[j], first[j], here, every, cfgs[j],
                                points[j], values[j], trees[j])
            reward, status = step(position, action, steps, params, obstacles, directions)
            taken[steps], paid[steps] = action, reward
            steps += 1
            trajectory[steps] = position
            if kinds[choice] == PRIMITIVE:
                terminated = True
            else:
                if not inside(position, lows[choice], highs[choice]):
                    beta = 1.0
                else:
                    beta = gauss(position, centres[choice], widths[choice], params[TWO])
                terminated = beta >= 1.0 or (beta > 0.0 and rng.random() < beta)
                if learning[j]:  # the sub-task's experience (Subgoal.observe)
                    if terminated:
                        r_sub = r_terms[choice]
                        if gauss_reward[choice]:
                            r_sub = r_terms[choice] * gauss(position, centres[choice],
                                                            widths[choice], params[TWO])
                        d_sub = 0.0
                    else:
                        r_sub, d_sub = 0.0, gamma
                    if replay[j] == 2:
                        kernels.train(here, action, r_sub, position, d_sub, every, cfgs[j],
                                      points[j], values[j], actions[j], trees[j])
                    counts[j] = _push(stacks[j], counts[j], here, action, r_sub, position,
                                      d_sub, every)
                    if r_sub != 0.0:
                        _replay(stacks[j], counts[j], n_actions, cfgs[j], points[j],
                                values[j], actions[j], trees[j])
                        counts[j] = 0
            here[:] = position
            if terminated or status != MOVED:
                if kinds[choice] == SUBGOAL:  # the sub-task's run ends (Learner.end_run)
                    if replay[j] == 1 and counts[j] > 0:
                        _replay(stacks[j], counts[j], n_actions, cfgs[j], points[j],
                                values[j], actions[j], trees[j])
                    counts[j] = 0
                break
        k = steps - start
        # -- the SMDP return (hrl.core.agent.smdp_return)
        if k == 1:
            total, discount = 0.0 + paid[start], gamma
        else:
            total, discount = 0.0, 1.0
            for i in range(start, steps):
                total += discount * paid[i]
                discount *= gamma
        next_offered = False
        if conditional:
            next_offered = _available(position, kinds, lows, highs, next_mask)
            if not next_mask.any():
                return trajectory[:steps + 1], taken[:steps], paid[:steps], False, -1, 0, 0, 0
        if learning[0]:
            d_top = 0.0 if status == GOAL else discount
            if replay[0] == 2:
                kernels.train(state, choice, total, position, d_top, next_mask, cfgs[0],
                              points[0], values[0], actions[0], trees[0])
            counts[0] = _push(stacks[0], counts[0], state, choice, total, position, d_top,
                              next_mask)
            if total != 0.0:
                _replay(stacks[0], counts[0], n_options, cfgs[0], points[0],
                        values[0], actions[0], trees[0])
                counts[0] = 0
        decisions += 1
        if kinds[choice] == SUBGOAL:
            option_calls += 1
            option_steps += k
        state[:] = position
        mask[:] = next_mask
        offered_here = next_offered
        if status != MOVED:
            break
    if learning[0] and replay[0] == 1 and counts[0] > 0:  # the top level's end of run
        _replay(stacks[0], counts[0], n_options, cfgs[0], points[0], values[0],
                actions[0], trees[0])
    return (trajectory[:steps + 1], taken[:steps], paid[:steps], status == GOAL, decisions,
            option_calls, option_steps, offered)


# --- The bridge from the reference's objects -------------------------------------------------

def supports(env, agent) -> bool:
    """Whether :func:`run_episode` can run ``agent`` in ``env``.

    It can for the 2D world, primitive and sub-goal options in its own states, and one
    generator for the agent and all its learners.
    """
    world_type = type(env)  # the world itself, not a subclass that may step otherwise
    if (world_type.__module__, world_type.__qualname__) != ("hrl.envs.two_room", "TwoRoom") \
            or not isinstance(agent, Agent):
        return False
    for option in agent.options:
        if isinstance(option, Subgoal):
            if option.project is not None or option.learner.rng is not agent.rng:
                return False
        elif type(option) is not Primitive:
            return False
    return agent.top.rng is agent.rng


def run_episode(env: TwoRoom, agent: Agent) -> RunResult:
    """One run, as :func:`hrl.core.agent.run_episode` gives it, computed by :func:`run`.

    Raises a ValueError where :func:`supports` does not hold, or where a state has no option
    available.
    """
    if not supports(env, agent):
        raise ValueError("the compiled run takes the 2D world (TwoRoom) and an Agent of "
                         "primitive and sub-goal options in its states, sharing one generator; "
                         f"got {type(env).__name__} and {type(agent).__name__}: use "
                         "hrl.core.agent.run_episode")
    started, cpu_started = time.perf_counter(), time.process_time()
    params, obstacles, directions = world(env)
    max_steps = int(params[MAX_STEPS])
    position = env.reset().observation.copy()
    agent.choices(position)  # the reference's error where no option is available at the start
    options = agent.options
    n = len(options)
    kinds = np.array([PRIMITIVE if o.primitive else SUBGOAL for o in options], dtype=np.int64)
    learners = [agent.top] + [o.learner for o in options if not o.primitive]
    option_learner = np.zeros(n, dtype=np.int64)
    option_action = np.zeros(n, dtype=np.int64)
    dim = len(position)
    lows, highs = np.full((n, dim), -np.inf), np.full((n, dim), np.inf)
    centres, widths = np.zeros((n, dim)), np.ones(n)
    r_terms, gauss_reward = np.zeros(n), np.zeros(n, dtype=np.bool_)
    j = 0
    for i, o in enumerate(options):
        if o.primitive:
            option_action[i] = o.action
            continue
        j += 1
        option_learner[i] = j
        for d, (low, high) in enumerate(o.spec.initiation):
            lows[i, d] = -np.inf if low is None else low
            highs[i, d] = np.inf if high is None else high
        centres[i], widths[i] = o.spec.centre, o.spec.h
        r_terms[i], gauss_reward[i] = o.spec.r_term, o.spec.reward == "gauss"
    # online replay trains every step and replays the stack too: at most two samples a step
    arrays = [learner.q.kernel_arrays(2 * max_steps) for learner in learners]
    cfgs, points, values, actions, trees = (List([a[i] for a in arrays]) for i in range(5))
    p = [learner.params for learner in learners]
    out = run(agent.rng, position, params, obstacles, directions, kinds, option_action,
              option_learner, lows, highs, centres, widths, r_terms, gauss_reward,
              np.array([x.epsilon for x in p]), np.array([x.greedy for x in learners]),
              np.array([x.learning for x in learners]),
              np.array([REPLAYS.index(x.replay) for x in p], dtype=np.int64),
              np.array([x.ties == TIES[1] for x in p]), cfgs, points, values, actions, trees,
              agent.gamma, not agent.everywhere)
    trajectory, taken, paid, reached, decisions, calls, inside_steps, offered = out
    if decisions < 0:
        raise ValueError(f"no option is available in state {trajectory[-1]}: every agent needs "
                         "options whose initiation sets cover the state space")
    for learner in learners:
        learner.end_run()  # the compiled run kept the stacks: theirs are empty
    env.end_run(trajectory[-1], len(taken))
    seconds, cpu = time.perf_counter() - started, time.process_time() - cpu_started
    unmoved = int(np.all(trajectory[1:] == trajectory[:-1], axis=1).sum())
    return RunResult(len(taken), bool(reached), seconds, cpu, trajectory.copy(), decisions,
                     calls, inside_steps, offered, unmoved, taken.astype(int), paid.copy())


assert REPLAYS == ("reward", "episode_end", "online") and TIES == ("random", "first")
assert REWARDS == ("termination", "gauss")
