
import numpy as np
import pytest

from hrl.core.agent import Agent, AgentParams, Experience, Learner, greedy_action, run_episode
from hrl.core.hedger import HedgerParams
from hrl.core.options import primitives
from hrl.envs.two_room import RIGHT, TwoRoom, TwoRoomConfig


def test_greedy_ties_broken_uniformly():
    rng = np.random.default_rng(0)
    q = np.array([1.0, 3.0, 3.0, 3.0])
    picks = np.bincount([greedy_action(q, rng) for _ in range(6000)], minlength=4)
    assert picks[0] == 0
    # each of the three tied actions about 2000 times: 4 standard deviations of a binomial
    assert np.all(np.abs(picks[1:] - 2000) < 4 * np.sqrt(6000 * (1 / 3) * (2 / 3)))
    assert greedy_action(np.array([0.0, 5.0, 1.0]), rng) == 1


def test_greedy_ties_broken_by_the_first_index_draw_nothing():
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    assert greedy_action(np.array([1.0, 3.0, 3.0, 3.0]), rng, "first") == 1
    assert greedy_action(np.array([-np.inf, 2.0, 7.0, 7.0]), rng, "first") == 2
    assert rng.bit_generator.state == state
    with pytest.raises(ValueError, match=r"AgentParams.ties must be one of .*'random'.*got 'last'"):
        AgentParams(ties="last")


@pytest.mark.parametrize("epsilon", [0.0, 0.1, 0.5])
def test_exploration_rate(epsilon):
    # With a Q-function that prefers RIGHT everywhere, a non-RIGHT action only comes from
    # exploring: P = epsilon * 3/4.
    agent = Learner(4, 2, HedgerParams(k_min=1, hull="none"), AgentParams(epsilon=epsilon),
                    np.random.default_rng(1))
    for a in range(4):
        agent.q.add([10.0, 10.0], a, 10.0 if a == RIGHT else 1.0)
    n = 4000
    other = sum(agent.act(np.array([10.0, 10.0])) != RIGHT for _ in range(n))
    p = epsilon * 0.75
    assert abs(other - n * p) <= 4 * np.sqrt(n * p * (1 - p)) + 1e-9


class RecordingQ:
    """Stands in for the Q-function and records the order of training."""

    def __init__(self):
        self.trained = []
        self.params = HedgerParams()
        self.n_actions = 4

    def train(self, state, action, reward, next_state, discount, available=None):
        self.trained.append(int(state[0]))

    def train_batch(self, states, actions, rewards, next_states, discounts, available=None):
        for e in zip(states, actions, rewards, next_states, discounts, strict=True):
            self.train(*e)


def make_agent(replay):
    agent = Learner(4, 2, HedgerParams(), AgentParams(replay=replay), np.random.default_rng(0))
    agent.q = RecordingQ()
    return agent


def exp(i, reward=0.0):
    return Experience(np.array([i, 0.0]), 0, reward, np.array([i + 1, 0.0]), 0.99)


@pytest.mark.parametrize("replay, after_failure, after_success", [
    ("reward", [], [3, 2, 1, 0]),
    ("episode_end", [2, 1, 0], [3, 2, 1, 0]),
    ("online", [0, 1, 2], [0, 1, 2, 3, 3, 2, 1, 0]),
])
def test_reverse_experience_cache(replay, after_failure, after_success):
    agent = make_agent(replay)
    for i in range(3):                       # a run without reward
        agent.observe(exp(i))
    agent.end_run()
    assert agent.q.trained == after_failure
    agent.q.trained = []
    for i in range(3):                       # a run ending in reward: newest first
        agent.observe(exp(i))
    agent.observe(exp(3, reward=1000.0))
    agent.end_run()
    assert agent.q.trained == after_success


def flat_agent(params, rng, hedger=None):
    return Agent(primitives("udlr"), 2, hedger or HedgerParams(), params, rng)


def test_run_learns_only_from_reward_and_records_trajectory():
    env = TwoRoom(seed=0, config=TwoRoomConfig(max_steps=30))
    agent = flat_agent(AgentParams(), np.random.default_rng(0))
    result = run_episode(env, agent)
    assert result.steps == 30 and not result.reached_goal and len(agent.q) == 0
    assert result.trajectory.shape == (31, 2)
    # a run that starts next to the goal: RIGHT reaches it; every step of it is replayed once
    env = TwoRoom(seed=0, config=TwoRoomConfig(start_area=(85.0, 85.0, 5.0, 5.0)))
    agent = flat_agent(AgentParams(epsilon=1.0), np.random.default_rng(3))
    result = run_episode(env, agent)
    assert result.reached_goal and len(agent.q) == result.steps
    # replayed newest first: the first sample stored is the step into the goal
    assert agent.q.states[0] == pytest.approx(result.trajectory[-2])


def test_bad_agent_params():
    with pytest.raises(ValueError, match=r"epsilon must be a finite number in \[0, 1\], got 1.5"):
        AgentParams(epsilon=1.5)
    with pytest.raises(ValueError, match="replay must be one of"):
        AgentParams(replay="sometimes")


def recording_agent(action, gamma=0.9):
    """A flat agent that always takes ``action`` and records what its top level observes."""
    agent = flat_agent(AgentParams(epsilon=0.0), np.random.default_rng(0),
                       HedgerParams(gamma=gamma))
    agent.seen = []
    agent.top.act = lambda state, available=None: action
    agent.top.observe = agent.seen.append
    return agent


def test_run_episode_discounts():
    # into the goal: the last experience is terminal (discount 0), the others carry gamma
    env = TwoRoom(seed=0, config=TwoRoomConfig(start_area=(80.0, 80.0, 5.0, 5.0)))
    agent = recording_agent(RIGHT)
    result = run_episode(env, agent)
    assert result.reached_goal and result.steps == 3 and result.decisions == 3
    assert result.option_calls == 0 and result.option_steps == 0
    assert [e.discount for e in agent.seen] == [0.9, 0.9, 0.0]
    assert [e.reward for e in agent.seen] == [0.0, 0.0, 1000.0]
    # a cut run is not terminal: every experience keeps gamma
    env = TwoRoom(seed=0, config=TwoRoomConfig(max_steps=4))
    agent = recording_agent(RIGHT)
    result = run_episode(env, agent)
    assert not result.reached_goal and [e.discount for e in agent.seen] == [0.9] * 4
    assert result.option_offered == 0


def test_run_episode_counts_blocked_moves():
    # from the left wall, moving left never moves: every step is unmoved
    env = TwoRoom(seed=0, config=TwoRoomConfig(start_area=(0.0, 0.0, 10.0, 10.0), max_steps=6))
    result = run_episode(env, recording_agent(2))
    assert result.steps == 6 and result.unmoved_steps == 6
    env = TwoRoom(seed=0, config=TwoRoomConfig(start_area=(80.0, 80.0, 5.0, 5.0)))
    assert run_episode(env, recording_agent(RIGHT)).unmoved_steps == 0


NAN, INF = float("nan"), float("inf")



@pytest.mark.parametrize("kwargs,field,shown", [
    (dict(epsilon=NAN), "epsilon", "nan"), (dict(epsilon=INF), "epsilon", "inf"),
    (dict(epsilon=-0.01), "epsilon", "-0.01"), (dict(epsilon="0.1"), "epsilon", "'0.1'"),
    (dict(epsilon=True), "epsilon", "True"), (dict(replay=None), "replay", "None"),
])
def test_agent_params_check_every_field(kwargs, field, shown, raises_naming):
    with raises_naming("AgentParams", field, shown):
        AgentParams(**kwargs)


@pytest.mark.parametrize("stacked", [0, 3])
def test_a_trajectory_learned_from_arrays_is_learned_as_its_experiences(stacked):
    # learn_trajectory gives the samples, values and order of learn on the same experiences,
    # with and without experiences already on the stack (they are replayed after, as learn does)
    rng = np.random.default_rng(5)
    states = rng.uniform(0, 30, (9, 2))
    actions, rewards = rng.integers(0, 4, 8), np.r_[np.zeros(7), 1000.0]
    discounts = np.r_[np.full(7, 0.99), 0.0]
    before = [Experience(rng.uniform(0, 30, 2), 1, 0.0, rng.uniform(0, 30, 2), 0.99)
              for _ in range(stacked)]
    learners = [Learner(4, 2, HedgerParams(k_min=1), AgentParams(), rng) for _ in range(2)]
    for learner in learners:
        learner._stack.extend(before)
    learners[0].learn([Experience(states[t], int(actions[t]), float(rewards[t]), states[t + 1],
                                  float(discounts[t])) for t in range(8)])
    learners[1].learn_trajectory(states, actions, rewards, discounts)
    a, b = (learner.q for learner in learners)
    assert len(a) == len(b) == 8 + stacked
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.values, b.values)
    np.testing.assert_array_equal(a.actions, b.actions)
    assert a.values.max() > 0  # the reward was learned
