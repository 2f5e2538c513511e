"""The compiled run against the reference: each piece on its own, then whole runs, bit for bit."""

import dataclasses
import math

import numpy as np
import pytest

from hrl.core import agent as reference
from hrl.core.agent import Agent, AgentParams, Learner
from hrl.core.hedger import HedgerParams
from hrl.core.options import Subgoal, SubgoalOption, gauss, inside
from hrl.envs import two_room_compiled as tc
from hrl.envs.two_room import TwoRoom, TwoRoomConfig, in_goal, next_position, segment_blocked
from hrl.jobs import learning
from hrl.registry import get

CFG = TwoRoomConfig()


def test_the_world_s_step_is_the_reference_s():
    # every action from random points, lattice points on the obstacles' faces and the field's
    # edges, and points round the goal's circle (moves that graze, cross or stay)
    env = TwoRoom(0, CFG)
    params, obstacles, directions = tc.world(env)
    rng = np.random.default_rng(1)
    points = [rng.uniform((0, 0), (105, 50)) for _ in range(3000)]
    points += [np.array([x, y], float) for x in (0, 45, 47.5, 50, 55, 57.5, 100, 105)
               for y in (0, 15, 20, 22.5, 25, 30, 35, 50)]
    # one step up from the goal's circle: the move down lands on it
    points += [np.array([95 + 5 * math.cos(t), 10 + 5 * math.sin(t)])
               for t in np.linspace(0, 2 * math.pi, 200)]
    for p in points:
        for action in range(4):
            q = p + CFG.step_size * np.asarray(directions[action])
            assert tc.blocked(p[0], p[1], q[0], q[1], params, obstacles) == segment_blocked(
                p, q, CFG)
            position = p.copy()
            reward, status = tc.step(position, action, 0, params, obstacles, directions)
            moved = next_position(p, action, CFG)
            assert np.array_equal(position, moved)
            goal = in_goal(moved, CFG)
            assert status == (tc.GOAL if goal else tc.MOVED)
            assert reward == (CFG.goal_reward if goal else CFG.step_reward)
    # the cut: the step that reaches max_steps, unless it reaches the goal
    position = np.array([10.0, 10.0])
    assert tc.step(position, 0, CFG.max_steps - 1, params, obstacles, directions)[1] == tc.CUT
    position = np.array([95.0, 12.0])
    assert tc.step(position, 1, CFG.max_steps - 1, params, obstacles, directions)[1] == tc.GOAL


def test_gauss_and_inside_are_the_options_own():
    rng = np.random.default_rng(2)
    low, high = np.array([-np.inf, 10.0]), np.array([50.0, np.inf])
    bounds = ((None, 50.0), (10.0, None))
    two = tc.world(TwoRoom(0, CFG))[0][tc.TWO]
    for _ in range(5000):
        x, c = rng.normal(30, 40, 2), rng.normal(30, 40, 2)
        h = float(rng.uniform(0.1, 20))
        assert tc.gauss(x, c, h, two) == gauss(x, c.tolist(), h)   # bit for bit
        assert tc.inside(x, low, high) == inside(x, bounds)
    assert tc.inside(np.array([50.0, 10.0]), low, high) is False   # high is open
    assert tc.inside(np.array([49.9, 10.0]), low, high) is True    # low is closed


@pytest.mark.parametrize("ties", ["random", "first"])
@pytest.mark.parametrize("epsilon", [0.0, 0.3, 1.0])
def test_the_choice_draws_as_the_learner_does(ties, epsilon):
    # a Q-function whose values tie often (few samples, many unknown), masks of every kind
    hedger = HedgerParams(k_min=1)
    params = AgentParams(epsilon=epsilon, ties=ties)
    learner = Learner(4, 2, hedger, params, np.random.default_rng(3))
    fill = np.random.default_rng(4)
    for _ in range(40):
        learner.q.add(fill.uniform(0, 50, 2), int(fill.integers(4)), float(fill.integers(3)))
    q = learner.q
    twin = np.random.default_rng(3)
    for _ in range(400):
        x = fill.uniform(0, 50, 2)
        mask = fill.random(4) < 0.7
        mask[int(fill.integers(4))] = True
        want = learner.act(x, mask)
        got = tc.choose(twin, epsilon, False, ties == "first", x, mask, q._cfg, q._points, q._q,
                        q._tree)
        assert got == want
        assert twin.random() == learner.rng.random()   # the same draws, in the same order
    # a greedy learner never explores, whatever its ε
    learner.greedy = True
    x = np.array([10.0, 10.0])
    every = np.ones(4, dtype=bool)
    assert learner.act(x) == tc.choose(twin, epsilon, True, ties == "first", x, every, q._cfg,
                                       q._points, q._q, q._tree)


def _build(name: str, seed: int, **changes):
    e = get(name)
    for part, fields in changes.items():
        e = dataclasses.replace(e, **{part: dataclasses.replace(getattr(e, part), **fields)})
    return learning.build(e, seed)[:2]


def _same_runs(build, runs: int) -> None:
    """``runs`` runs of the reference and of the compiled run from the same build agree."""
    (env_a, agent_a), (env_b, agent_b) = build(), build()
    for r in range(runs):
        a, b = reference.run_episode(env_a, agent_a), tc.run_episode(env_b, agent_b)
        for field in a._fields:
            if field not in ("seconds", "cpu_seconds"):
                assert np.array_equal(getattr(a, field), getattr(b, field)), (r, field)
    for x, y in zip([agent_a.top, *[o.learner for o in agent_a.options if not o.primitive]],
                    [agent_b.top, *[o.learner for o in agent_b.options if not o.primitive]],
                    strict=True):
        assert np.array_equal(x.q.states, y.q.states) and np.array_equal(x.q.values, y.q.values)
        assert np.array_equal(x.q.actions, y.q.actions)
    assert agent_a.rng.random() == agent_b.rng.random()
    assert np.array_equal(env_a.reset().observation, env_b.reset().observation)


@pytest.mark.parametrize(("name", "changes"), [
    ("2d-flat-wa", {}),
    ("2d-flat-lwr", {}),
    ("2d-flat-wa", {"agent": {"replay": "online"}}),
    ("2d-flat-wa", {"agent": {"replay": "episode_end", "epsilon": 0.3}}),
    ("2d-flat-wa", {"agent": {"ties": "first"}, "env": {"step_reward": -1.0}}),
    ("2d-flat-wa", {"hedger": {"hull": "none", "q_default": 1000.0}}),
    ("2d-option-uninit", {}),
    ("2d-option-uninit", {"agent": {"replay": "online"}}),
    ("2d-option-uninit", {"agent": {"replay": "episode_end"}}),
    ("2d-option-uninit-reward-gauss", {}),
    ("2d-option-init-greedy", {}),
])
def test_whole_runs_are_the_reference_s(name, changes):
    _same_runs(lambda: _build(name, 5, **changes), 8)


def test_a_pre_initialised_option_and_short_cut_runs():
    # pre-trained (frozen, ε-greedy) to-door, and runs cut after 40 steps mid-option
    _same_runs(lambda: _build("2d-option-init", 1, env={"max_steps": 40}), 6)


def test_discovery_s_experiment_is_the_reference_s(monkeypatch):
    # options appear between runs: the whole seed through the job, rows and arrays
    e = dataclasses.replace(get("2d-discovery-filter"), runs=25)
    rows_a, arrays_a = learning.run_seed(e, 2)
    monkeypatch.setattr(learning, "run_episode", tc.run_episode)
    rows_b, arrays_b = learning.run_seed(e, 2)
    assert rows_a.subgoals.iloc[-1] > 0   # the seed made options: the case is exercised
    kept = [c for c in rows_a.columns if "seconds" not in c]
    assert rows_a[kept].equals(rows_b[kept])
    assert set(arrays_a) == set(arrays_b)
    for key, value in arrays_a.items():
        assert np.array_equal(value, arrays_b[key]), key


def test_what_it_cannot_run_is_refused_by_name():
    env, agent = _build("2d-flat-wa", 0)
    assert tc.supports(env, agent)

    class Other(TwoRoom):
        pass
    with pytest.raises(ValueError, match="use hrl.core.agent.run_episode"):
        tc.run_episode(Other(0, CFG), agent)
    # an agent whose only option is not available at the start: the reference's error
    spec = SubgoalOption("nowhere", (10.0, 10.0), ((200.0, 300.0), (None, None)))
    rng = np.random.default_rng(0)
    hedger, params = HedgerParams(), AgentParams()
    lonely = Agent([Subgoal(spec, 4, hedger, params, rng)], 2, hedger, params, rng)
    with pytest.raises(ValueError, match="no option is available"):
        tc.run_episode(TwoRoom(0, CFG), lonely)
