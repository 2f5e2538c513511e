import functools
import math
from collections import deque

import numpy as np
import pytest

from hrl.analysis.lattice import epsilon_greedy_floor, random_walk_stats
from hrl.analysis.markov import lattice_chain, optimal_policy, random_walk_on_chain
from hrl.envs.two_room import LEFT, RIGHT, TwoRoom, TwoRoomConfig, in_goal, next_position

DEFAULT = TwoRoomConfig()

# A 1-row corridor, hand-worked. Width 20, height 1, no obstacles: the lattice from offset
# (u, v), 0 < u < 5, v <= 1, is the 4 points x = u, u+5, u+10, u+15, and up/down always fail.
# The goal circle (centre 1015, radius 1000) is, within 1e-4 m, the half-plane x > 15: it holds
# the last point only. So a uniform random walk steps right w.p. 1/4, left w.p. 1/4 (which fails,
# staying put, at k = 0) and stays w.p. 1/2: a symmetric walk reflected at 0, slowed by 2. With
# d_k = h(k) - h(k+1): d_0 = 4, d_k = d_{k-1} + 8, so h(k) = 2 [N(N+1) - k(k+1)] with N = 3:
# h = (24, 20, 12) from k = 0, 1, 2.
CORRIDOR = TwoRoomConfig(width=20.0, height=1.0, obstacles=(), start_area=(0.0, 15.0, 0.0, 1.0),
                         goal=(1015.0, 0.5), goal_radius=1000.0)
CORRIDOR_H = (24.0, 20.0, 12.0)

# A small two-room world whose critical values are not multiples of 5 (obstacle edge at x = 17,
# doorway y in (6, 14), start area x in [0, 12]): the doorway has 1 or 2 rows and the start area 2
# or 3 columns depending on the offset.
SMALL = TwoRoomConfig(width=30.0, height=20.0, obstacles=((15.0, 17.0, 0.0, 6.0),
                                                          (15.0, 17.0, 14.0, 20.0)),
                      start_area=(0.0, 12.0, 0.0, 20.0), goal=(27.0, 3.0), goal_radius=4.0,
                      max_steps=200)


@functools.cache
def walk(config=DEFAULT, grid=100):
    return random_walk_stats(config, grid=grid)


@functools.cache
def floor_of(epsilon, config=DEFAULT, grid=100):
    return epsilon_greedy_floor(epsilon, config, grid=grid)


def grid_offsets(grid, step=5.0):
    axis = (np.arange(grid) + 0.5) * step / grid
    return [(float(u), float(v)) for u in axis for v in axis]


def pair_average(config, grid, per_chain):
    """Brute force: every (grid offset, lattice start point) pair weighs the same."""
    total, count = 0.0, 0
    for offset in grid_offsets(grid, config.step_size):
        chain = lattice_chain(offset, config)
        n = int(chain.start.sum())
        if n:
            total += n * per_chain(chain)
            count += n
    return total / count


def within_sigma(samples, expected, k=4.0):
    samples = np.asarray(samples, dtype=float)
    se = samples.std(ddof=1) / math.sqrt(len(samples))
    assert abs(samples.mean() - expected) <= k * se, (samples.mean(), expected, se)


# --- the lattice ------------------------------------------------------------------------------

def test_lattice_structure_depends_on_offset():
    zero = lattice_chain((0.0, 0.0))
    assert len(np.unique(zero.points[:, 0])) == 22 and len(np.unique(zero.points[:, 1])) == 11
    # Columns x = 50 and 55 touch the obstacles except in the single doorway row y = 25.
    assert zero.n_states == 22 * 11 - 2 * 10
    assert zero.points[np.isin(zero.points[:, 0], (50.0, 55.0)), 1].tolist() == [25.0, 25.0]
    assert zero.goal.sum() == 1 and zero.points[zero.goal].tolist() == [[95.0, 5.0]]
    assert zero.start.sum() == 10 * 11  # the closed start area's edge points (u or v = 0)

    off = lattice_chain((1.3, 2.2))
    assert len(np.unique(off.points[:, 0])) == 21 and len(np.unique(off.points[:, 1])) == 10
    in_wall = np.isclose(off.points[:, 0], 51.3)
    assert np.allclose(off.points[in_wall, 1], [22.2, 27.2])  # two doorway rows
    assert off.n_states == 21 * 10 - 8 and off.start.sum() == 9 * 10
    # Goal points (95 + du, 5 + dv), du in {u - 5, u}, dv in {v - 5, v}, strictly within 5 m.
    for offset, n_goal in [((2.5, 2.5), 4), ((0.1, 0.1), 3), ((2.5, 0.1), 2), ((0.0, 0.0), 1),
                           ((1.3, 2.2), 4)]:
        assert lattice_chain(offset).goal.sum() == n_goal, offset


def test_transitions_follow_next_position():
    chain = lattice_chain((1.3, 2.2))
    k = chain.index_of([1.3, 2.2])
    assert chain.next_index[k, LEFT] == k  # wall
    assert np.allclose(chain.points[chain.next_index[k, RIGHT]], [6.3, 2.2])
    k = chain.index_of([46.3, 12.2])
    assert chain.next_index[k, RIGHT] == k  # the obstacle [50, 55] x [0, 20]
    k = chain.index_of([46.3, 22.2])
    assert np.allclose(chain.points[chain.next_index[k, RIGHT]], [51.3, 22.2])  # doorway
    for k in range(0, chain.n_states, 7):
        for a in range(4):
            q = next_position(chain.points[k], a, DEFAULT)
            assert np.allclose(chain.points[chain.next_index[k, a]], q)
    assert np.array_equal(chain.goal, [in_goal(p, DEFAULT) for p in chain.points])


# --- hand-worked corridor ---------------------------------------------------------------------

def test_corridor_random_walk_by_hand():
    chain = lattice_chain((2.0, 0.5), CORRIDOR)
    assert chain.n_states == 4 and chain.goal.tolist() == [False, False, False, True]
    assert random_walk_on_chain(chain, 10**5).uncapped_mean == pytest.approx(56 / 3)
    stats = random_walk_stats(CORRIDOR, grid=10)
    assert stats.uncapped_mean == pytest.approx(sum(CORRIDOR_H) / 3)
    # cap 1: T >= 1 always. cap 2: T = 1 only from k = 2 stepping right (1/4), so
    # E[min(T, 2)] = 1 + (1 - 1/12). P(T <= 2) = (1/3)(1/4 + 1/2 * 1/4 [k=2] + 1/16 [k=1]).
    # cap 3: the surviving mass on k = 0, 1, 2 goes (1/3, 1/3, 1/3) -> (1/3, 1/3, 1/4)
    # -> (16, 15, 10)/48 -> (63, 56, 35)/192, so P(T > 2) = 41/48, E[min(T, 3)] = 1 + 44/48 + 41/48
    # = 133/48 and P(T <= 3) = 1 - 154/192 = 19/96.
    assert random_walk_stats(CORRIDOR, cap=1, grid=10).capped_mean == pytest.approx(1.0)
    two = random_walk_stats(CORRIDOR, cap=2, grid=10)
    assert (two.capped_mean, two.p_reach) == pytest.approx((23 / 12, 7 / 48))
    three = random_walk_stats(CORRIDOR, cap=3, grid=10)
    assert (three.capped_mean, three.p_reach) == pytest.approx((133 / 48, 19 / 96))
    # A long cap converges to the uncapped mean.
    assert random_walk_stats(CORRIDOR, cap=5000, grid=10).capped_mean == pytest.approx(56 / 3)


def test_start_weighting_counts_offset_start_pairs():
    # Start x0 uniform in [0, 7]: index 0 (h = 24) for x0 < 5, index 1 (h = 20) for x0 in [5, 7],
    # so E = (5 * 24 + 2 * 20) / 7 = 160/7. Offsets u <= 2 have 2 start points, u > 2 only 1;
    # weighting offsets equally instead would give (2/5) 22 + (3/5) 24 = 23.2.
    config = TwoRoomConfig(width=20.0, height=1.0, obstacles=(), start_area=(0.0, 7.0, 0.0, 1.0),
                           goal=(1015.0, 0.5), goal_radius=1000.0)
    assert random_walk_stats(config, grid=5).uncapped_mean == pytest.approx(160 / 7)
    assert epsilon_greedy_floor(1.0, config, grid=5).mean == pytest.approx(160 / 7)
    assert epsilon_greedy_floor(0.0, config, grid=5).mean == pytest.approx((5 * 3 + 2 * 2) / 7)


def test_start_in_goal_takes_a_step():
    # Start area [0, 20] also holds the goal point k = 3: up, down and right fail and stay in the
    # goal (T = 1); left goes to k = 2 (then 12 more): h(3) = 1 + 12/4 = 4.
    config = TwoRoomConfig(width=20.0, height=1.0, obstacles=(), start_area=(0.0, 20.0, 0.0, 1.0),
                           goal=(1015.0, 0.5), goal_radius=1000.0)
    stats = random_walk_stats(config, grid=10)
    assert stats.uncapped_mean == pytest.approx((24 + 20 + 12 + 4) / 4)
    # P(T <= 1) = (1/4)(3/4 [k=3] + 1/4 [k=2]).
    assert random_walk_stats(config, cap=1, grid=10).p_reach == pytest.approx(0.25)


def test_corridor_floor_by_hand():
    # Always right is optimal. Under epsilon it happens w.p. p = 1 - 3e/4; left w.p. q = e/4
    # (staying at k = 0); else stay. d_0 = 1/p and d_k = (1 + q d_{k-1}) / p.
    for eps in (0.0, 0.1, 0.5, 1.0):
        p, q = 1 - 0.75 * eps, 0.25 * eps
        d = [1 / p]
        for _ in range(2):
            d.append((1 + q * d[-1]) / p)
        h = [sum(d[k:]) for k in range(3)]
        policy = optimal_policy(lattice_chain((2.0, 0.5), CORRIDOR), eps)
        assert policy.values[:3] == pytest.approx(h)
        if eps < 1:
            assert (policy.actions[:3] == RIGHT).all()
        assert epsilon_greedy_floor(eps, CORRIDOR, grid=10).mean == pytest.approx(np.mean(h))


# --- grouping the offsets ---------------------------------------------------------------------

@pytest.mark.parametrize("config, grid", [(DEFAULT, 4), (SMALL, 6)])
def test_grouped_chains_equal_brute_force(config, grid):
    cap = config.max_steps
    stats = random_walk_stats(config, grid=grid)
    assert stats.capped_mean == pytest.approx(
        pair_average(config, grid, lambda c: random_walk_on_chain(c, cap).capped_mean))
    assert stats.p_reach == pytest.approx(
        pair_average(config, grid, lambda c: random_walk_on_chain(c, cap).p_reach))
    assert sum(c.share for c in stats.classes) == pytest.approx(1.0)
    assert sum(c.n_offsets for c in stats.classes) == grid * grid
    floor = epsilon_greedy_floor(0.1, config, grid=grid)
    assert floor.mean == pytest.approx(
        pair_average(config, grid, lambda c: optimal_policy(c, 0.1).values[c.start].mean()))


def test_default_grid_has_the_nine_goal_patterns():
    stats = walk()
    assert stats.grid == 100 and stats.cap == 1000 and len(stats.classes) == 9
    assert sorted(c.n_goal for c in stats.classes) == [2, 2, 2, 2, 3, 3, 3, 3, 4]
    assert all(c.n_start == 90 for c in stats.classes)
    # Converged in the grid: halving it moves the numbers by far less than their MC error.
    coarse = walk(grid=50)
    assert coarse.capped_mean == pytest.approx(stats.capped_mean, abs=0.1)
    assert coarse.uncapped_mean == pytest.approx(stats.uncapped_mean, abs=0.5)
    assert floor_of(0.1, grid=50).mean == pytest.approx(floor_of(0.1).mean, abs=0.01)


# --- Monte Carlo in the actual environment ----------------------------------------------------

def simulate(config, episodes, seed, choose):
    """Steps and success of ``episodes`` runs of TwoRoom; ``choose(start)`` gives the actor."""
    env = TwoRoom(seed=seed, config=config)
    rng = np.random.default_rng(seed + 1000)
    steps = np.empty(episodes)
    reached = np.empty(episodes, dtype=bool)
    for e in range(episodes):
        timestep = env.reset()
        act = choose(timestep.observation, rng)
        n = 0
        while not timestep.last():
            timestep = env.step(act(env.position))
            n += 1
        steps[e], reached[e] = n, timestep.reward > 0
    return steps, reached


def random_actor(start, rng):
    actions = iter(rng.integers(0, 4, size=1000).tolist())  # max_steps <= 1000 here
    return lambda position: next(actions)


# Four standard errors of these episodes are a tenth of a random walk's mean steps (whose spread
# is about their mean), and some 4 % of the epsilon-greedy floor's (test_floor_matches_...).
@pytest.mark.parametrize("config, episodes", [(SMALL, 600), (DEFAULT, 200)])
def test_random_walk_matches_monte_carlo(config, episodes):
    stats = walk(config)
    steps, reached = simulate(config, episodes, seed=7, choose=random_actor)
    within_sigma(steps, stats.capped_mean)
    within_sigma(reached, stats.p_reach)


def chain_key(offset, config):
    """What fixes the chain (independently of hrl.analysis.lattice's own grouping): where the offset
    lies
    relative to every edge mod 5 m, and which lattice points are in the goal."""
    step = config.step_size
    x0, x1, y0, y1 = config.start_area
    xs = [0.0, config.width, x0, x1] + [e for b in config.obstacles for e in b[:2]]
    ys = [0.0, config.height, y0, y1] + [e for b in config.obstacles for e in b[2:]]
    goal = frozenset(
        (i, j) for i in range(int(config.width // step) + 1)
        for j in range(int(config.height // step) + 1)
        if in_goal(np.array([offset[0] + step * i, offset[1] + step * j]), config))
    return (tuple(np.sign(offset[0] - np.mod(xs, step))),
            tuple(np.sign(offset[1] - np.mod(ys, step))), goal)


def epsilon_greedy_actor(config, epsilon):
    """The optimal policy of the start's chain (cached per chain_key), acted epsilon-greedily."""
    cache = {}

    def choose(start, rng):
        offset = np.mod(start, config.step_size)
        key = chain_key(offset, config)
        if key not in cache:
            chain = lattice_chain(tuple(offset), config)
            cache[key] = (chain.state_at, optimal_policy(chain, epsilon).actions)
        state_at, actions = cache[key]

        def act(position):
            if rng.random() < epsilon:
                return int(rng.integers(4))
            i, j = np.rint((position - offset) / config.step_size).astype(int)
            return int(actions[state_at[i, j]])
        return act
    return choose


@pytest.mark.parametrize("config, episodes", [(SMALL, 500), (DEFAULT, 600)])
def test_floor_matches_monte_carlo(config, episodes):
    floor = floor_of(0.1, config)
    steps, reached = simulate(config, episodes, seed=11,
                              choose=epsilon_greedy_actor(config, 0.1))
    assert reached.all()
    within_sigma(steps, floor.mean)


# --- the floor --------------------------------------------------------------------------------

def bfs_steps(offset, config):
    """Fewest steps from each lattice start point to the goal, by BFS over next_position."""
    def key(p):
        return tuple(np.rint((p - offset) / config.step_size).astype(int))

    x0, x1, y0, y1 = config.start_area
    step = config.step_size
    starts = [np.array([offset[0] + step * i, offset[1] + step * j])
              for i in range(int(x1 // step) + 2) for j in range(int(y1 // step) + 2)]
    starts = [p for p in starts if x0 <= p[0] <= x1 and y0 <= p[1] <= y1]
    # Forward graph from all starts, then BFS backwards from the goal.
    succ, frontier = {}, deque(starts)
    while frontier:
        p = frontier.popleft()
        if key(p) in succ:
            continue
        succ[key(p)] = []
        for a in range(4):
            q = next_position(p, a, config)
            succ[key(p)].append((key(q), in_goal(q, config)))
            if not in_goal(q, config) and key(q) not in succ:
                frontier.append(q)
    pred = {}
    dist = {}
    queue = deque()
    for s, moves in succ.items():
        for q, goal in moves:
            if goal and s not in dist:
                dist[s] = 1
                queue.append(s)
            pred.setdefault(q, []).append(s)
    while queue:
        s = queue.popleft()
        for r in pred.get(s, []):
            if r not in dist:
                dist[r] = dist[s] + 1
                queue.append(r)
    return [dist[key(p)] for p in starts]


@pytest.mark.parametrize("config, grid", [(DEFAULT, 4), (SMALL, 6)])
def test_floor_at_zero_epsilon_is_the_shortest_path(config, grid):
    lengths = [d for offset in grid_offsets(grid, config.step_size)
               for d in bfs_steps(offset, config)]
    assert epsilon_greedy_floor(0.0, config, grid=grid).mean == pytest.approx(np.mean(lengths))


def test_floor_increases_with_epsilon_up_to_the_random_walk():
    epsilons = [0.0, 0.05, 0.1, 0.3, 0.6, 1.0]
    floors = [epsilon_greedy_floor(e, grid=10).mean for e in epsilons]
    assert np.all(np.diff(floors) > 0)
    assert floors[-1] == pytest.approx(random_walk_stats(grid=10).uncapped_mean)


def evaluate(chain, actions, epsilon):
    """Expected steps of a fixed policy under epsilon noise, by a dense solve."""
    n = chain.n_states
    probs = np.full((n, 4), epsilon / 4)
    probs[np.arange(n), actions] += 1 - epsilon
    m = np.zeros((n, n))
    for a in range(4):
        np.add.at(m, (np.arange(n), chain.next_index[:, a]), probs[:, a])
    m[:, chain.goal] = 0.0
    t = ~chain.goal
    h = np.zeros(n)
    h[t] = np.linalg.solve(np.eye(t.sum()) - m[np.ix_(t, t)], np.ones(t.sum()))
    return h


def test_optimal_policy_beats_the_noisy_shortest_path_policy():
    chain = lattice_chain((1.3, 2.2))
    best = optimal_policy(chain, 0.1)
    t = ~chain.goal
    assert np.allclose(evaluate(chain, best.actions, 0.1)[t], best.values[t])
    shortest = optimal_policy(chain, 0.0)
    noisy = evaluate(chain, shortest.actions, 0.1)
    assert np.all(best.values[t] <= noisy[t] + 1e-9)
    # Any single change of action makes some state worse or none better.
    for k in np.flatnonzero(t)[::40]:
        for a in range(4):
            other = best.actions.copy()
            other[k] = a
            assert np.all(evaluate(chain, other, 0.1)[t] >= best.values[t] - 1e-9)


def test_default_numbers():
    floor, zero, stats = floor_of(0.1), floor_of(0.0), walk()
    assert zero.mean < floor.mean < stats.capped_mean < stats.uncapped_mean
    assert floor.mean == pytest.approx(21.93, abs=0.01)
    assert zero.mean == pytest.approx(19.714, abs=0.001)
    assert stats.capped_mean == pytest.approx(800.0, abs=0.1)
    assert stats.p_reach == pytest.approx(0.4422, abs=1e-4)
    assert stats.uncapped_mean == pytest.approx(1544.0, abs=0.2)


# --- bad inputs -------------------------------------------------------------------------------

@pytest.mark.parametrize("call, match", [
    (lambda: epsilon_greedy_floor(-0.1), "epsilon"),
    (lambda: epsilon_greedy_floor(1.5), "epsilon"),
    (lambda: epsilon_greedy_floor(float("nan")), "epsilon"),
    (lambda: optimal_policy(lattice_chain((1.0, 1.0)), 2.0), "epsilon"),
    (lambda: random_walk_stats(cap=0), "cap"),
    (lambda: random_walk_stats(cap=2.5), "cap"),
    (lambda: random_walk_on_chain(lattice_chain((1.0, 1.0)), 0), "cap"),
    (lambda: random_walk_stats(grid=0), "grid"),
    (lambda: epsilon_greedy_floor(0.1, grid=True), "grid"),
    (lambda: lattice_chain((5.0, 0.0)), "offset u"),
    (lambda: lattice_chain((0.0, -1.0)), "offset v"),
    (lambda: lattice_chain((float("nan"), 0.0)), "offset u"),
    (lambda: lattice_chain("ab"), "offset"),
    (lambda: random_walk_stats(config="default"), "TwoRoomConfig"),
    (lambda: lattice_chain((1.0, 1.0)).index_of([3.0, 3.0]), "not a state"),
])
def test_bad_inputs_raise(call, match):
    with pytest.raises(ValueError, match=match):
        call()
