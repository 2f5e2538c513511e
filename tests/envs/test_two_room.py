
import dm_env
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

from hrl.envs.two_room import (
    DIRECTIONS,
    DOWN,
    LEFT,
    RIGHT,
    UP,
    TwoRoom,
    TwoRoomConfig,
    in_goal,
    next_position,
    segment_blocked,
)

CFG = TwoRoomConfig()


class TwoRoomContractTest(test_utils.EnvironmentTestMixin, absltest.TestCase):
    """dm_env's protocol checks; a short run cut lets them see ends of runs too."""

    def make_object_under_test(self):
        return TwoRoom(seed=0, config=TwoRoomConfig(max_steps=7))

    def make_action_sequence(self):
        return [a % 4 for a in range(40)]


def at(x, y):
    return np.array([x, y], dtype=float)


@pytest.mark.parametrize("p, action", [
    (at(47.0, 10.0), RIGHT),   # 47 -> 52 crosses into the lower obstacle
    (at(45.0, 10.0), RIGHT),   # 45 -> 50 touches its left face
    (at(57.0, 40.0), LEFT),    # 57 -> 52 enters the upper obstacle from the right
    (at(52.5, 25.0), DOWN),    # inside the doorway, 25 -> 20 touches the lower obstacle's top
    (at(52.5, 27.0), UP),      # 27 -> 32 enters the upper obstacle
    (at(2.0, 30.0), LEFT),     # would leave the field at x < 0
    (at(100.5, 30.0), RIGHT),  # would leave at x > 105
    (at(20.0, 47.0), UP),      # y > 50
    (at(20.0, 3.0), DOWN),     # y < 0
])
def test_blocked_moves_leave_agent_in_place(p, action):
    assert segment_blocked(p, p + 5.0 * DIRECTIONS[action], CFG)
    np.testing.assert_array_equal(next_position(p, action, CFG), p)


@pytest.mark.parametrize("p, action, expected", [
    (at(47.0, 25.0), RIGHT, at(52.0, 25.0)),   # through the doorway
    (at(52.0, 25.0), RIGHT, at(57.0, 25.0)),
    (at(52.5, 22.0), UP, at(52.5, 27.0)),      # up and down inside the doorway
    (at(10.0, 45.0), UP, at(10.0, 50.0)),      # onto the field's edge is allowed
    (at(49.0, 10.0), LEFT, at(44.0, 10.0)),
])
def test_free_moves(p, action, expected):
    np.testing.assert_allclose(next_position(p, action, CFG), expected)


def test_walk_through_doorway_to_goal_pays_1000_and_ends():
    env = TwoRoom(seed=0)
    env.reset()
    env._position = at(45.0, 25.0)
    for _ in range(9):                      # 45 -> 90 along y = 25
        ts = env.step(RIGHT)
        assert ts.mid() and ts.reward == 0.0
    for _ in range(3):                      # 25 -> 10
        ts = env.step(DOWN)
        assert ts.mid()
    ts = env.step(DOWN)                     # (90, 5): distance 5 is not < 5
    assert ts.mid() and not in_goal(at(90.0, 5.0), CFG)
    ts = env.step(RIGHT)                    # (95, 5): the goal
    assert ts.last() and ts.discount == 0.0 and ts.reward == 1000.0
    assert env.step(UP).first()             # the next step starts a new run


def test_cut_at_1000_steps():
    env = TwoRoom(seed=3)
    env.reset()
    env._position = at(0.0, 0.0)
    for i in range(1, 1001):
        ts = env.step(LEFT if i % 2 else DOWN)  # always blocked in the corner
        np.testing.assert_array_equal(ts.observation, [0.0, 0.0])
        if i < 1000:
            assert ts.mid()
    assert ts.last() and ts.discount == 1.0  # a truncation, not a termination


def test_a_step_cost_is_paid_by_every_step_but_the_goal_and_replays_the_stack_each_step():
    cost = TwoRoomConfig(step_reward=-1.0, max_steps=4)
    env = TwoRoom(seed=0, config=cost)
    env.reset()
    env._position = at(85.0, 5.0)
    ts = env.step(LEFT)                     # a move: the cost
    assert ts.mid() and ts.reward == -1.0
    assert [env.step(RIGHT).reward for _ in range(2)] == [-1.0, -1.0]
    ts = env.step(RIGHT)                    # (95, 5): the goal pays its reward alone
    assert ts.last() and ts.discount == 0.0 and ts.reward == 1000.0
    env.reset()
    env._position = at(0.0, 0.0)
    rewards = [env.step(LEFT).reward for _ in range(4)]  # blocked moves cost too; cut at 4
    assert rewards == [-1.0] * 4 and env._reset_next_step
    # the learner replays its stack on every non-zero reward: at every step, with a cost
    from hrl.core.agent import AgentParams, Experience, Learner
    from hrl.core.hedger import HedgerParams

    learner = Learner(4, 2, HedgerParams(), AgentParams(), np.random.default_rng(0))
    for x in (10.0, 15.0):
        learner.observe(Experience(at(x, 5.0), RIGHT, -1.0, at(x + 5, 5.0), 0.99))
        assert learner._stack == []
    assert len(learner.q) == 2              # each step learned at once, one sample each


def test_same_seed_same_episode():
    def episode(seed):
        env, rng = TwoRoom(seed=seed), np.random.default_rng(99)
        obs = [env.reset().observation]
        for _ in range(50):
            obs.append(env.step(rng.integers(4)).observation)
        return np.array(obs)
    np.testing.assert_array_equal(episode(7), episode(7))
    assert not np.array_equal(episode(7), episode(8))


def test_starts_uniform_in_start_area():
    env = TwoRoom(seed=1)
    starts = np.array([env.reset().observation for _ in range(4000)])
    assert starts[:, 0].min() >= 0 and starts[:, 0].max() <= 45
    assert starts[:, 1].min() >= 0 and starts[:, 1].max() <= 50
    # uniform: means within 4 standard errors of the centre (22.5, 25)
    se = np.array([45, 50]) / np.sqrt(12 * len(starts))
    assert np.all(np.abs(starts.mean(0) - [22.5, 25.0]) < 4 * se)


def test_bad_action_and_config():
    env = TwoRoom(seed=0)
    env.reset()
    for bad in (4, -1, 1.7, 1.0, True, "1"):  # the humanoid's contract: 1.7 is not 1
        with pytest.raises(ValueError, match=r"action must be an integer, one of 0 \(up\)"):
            env.step(bad)
    start = env._position.copy()
    env.step(np.int64(3))  # a numpy integer, as agents draw them: 5 m right
    np.testing.assert_array_equal(env._position, start + [5.0, 0.0])
    for bad in (0, 100_001):
        with pytest.raises(ValueError, match=r"max_steps must be an integer in \[1, 100000\]"):
            TwoRoomConfig(max_steps=bad)
    assert TwoRoomConfig(max_steps=100_000).max_steps == 100_000


def test_specs():
    env = TwoRoom(seed=0)
    assert env.action_spec().num_values == 4
    ts = env.reset()
    assert isinstance(ts, dm_env.TimeStep)
    env.observation_spec().validate(ts.observation)


NAN, INF = float("nan"), float("inf")



@pytest.mark.parametrize("kwargs,field,shown", [
    (dict(width=NAN), "width", "nan"), (dict(width=INF), "width", "inf"),
    (dict(width=0.0), "width", "0.0"), (dict(height=NAN), "height", "nan"),
    (dict(height=True), "height", "True"), (dict(step_size=NAN), "step_size", "nan"),
    (dict(step_size=INF), "step_size", "inf"), (dict(step_size="5"), "step_size", "'5'"),
    (dict(goal_radius=NAN), "goal_radius", "nan"), (dict(goal_radius=INF), "goal_radius", "inf"),
    (dict(goal_radius=0.0), "goal_radius", "0.0"), (dict(goal_reward=NAN), "goal_reward", "nan"),
    (dict(goal_reward=INF), "goal_reward", "inf"), (dict(step_reward=NAN), "step_reward", "nan"),
    (dict(max_steps=NAN), "max_steps", "nan"),
    (dict(max_steps=INF), "max_steps", "inf"), (dict(max_steps=2.5), "max_steps", "2.5"),
    (dict(max_steps=True), "max_steps", "True"), (dict(max_steps="1000"), "max_steps", "'1000'"),
    (dict(max_steps=0), "max_steps", "0"),
    # the goal: two finite numbers whose goal area reaches into the field, out of the obstacles
    (dict(goal=(200.0, 5.0)), "goal", "(200.0, 5.0)"),
    (dict(goal=(95.0, -5.0)), "goal", "(95.0, -5.0)"),   # exactly goal_radius away: never
    (dict(goal=(108.0, 54.0)), "goal", "(108.0, 54.0)"),  # 5 m from the corner, diagonally
    (dict(goal=(NAN, 5.0)), "goal[0]", "nan"), (dict(goal=(95.0, INF)), "goal[1]", "inf"),
    (dict(goal=(95.0,)), "goal", "(95.0,)"),
    (dict(goal=(52.5, 10.0), goal_radius=2.5), "goal", "(52.5, 10.0)"),  # inside an obstacle
    # the start area: a box inside the field, low <= high
    (dict(start_area=(0.0, 200.0, 0.0, 50.0)), "start_area[1]", "200.0"),
    (dict(start_area=(40.0, 30.0, 0.0, 50.0)), "start_area[1]", "30.0"),
    (dict(start_area=(0.0, 45.0, 10.0, 5.0)), "start_area[3]", "5.0"),
    (dict(start_area=(-1.0, 45.0, 0.0, 50.0)), "start_area[0]", "-1.0"),
    (dict(start_area=(0.0, 45.0, NAN, 50.0)), "start_area[2]", "nan"),
    (dict(start_area=(0.0, 45.0, 0.0)), "start_area", "(0.0, 45.0, 0.0)"),
    # the obstacles: boxes inside the field, low <= high
    (dict(obstacles=((50.0, 55.0, 0.0, 60.0),)), "obstacles[0][3]", "60.0"),
    (dict(obstacles=((50.0, 55.0, 0.0, 20.0), (55.0, 50.0, 30.0, 50.0))), "obstacles[1][1]",
     "50.0"),
    (dict(obstacles=((NAN, 55.0, 0.0, 20.0),)), "obstacles[0][0]", "nan"),
    (dict(obstacles=(50.0, 55.0, 0.0, 20.0)), "obstacles[0]", "50.0"),
    (dict(obstacles=None), "obstacles", "None"),
])
def test_config_checks_every_field(kwargs, field, shown, raises_naming):
    with raises_naming("TwoRoomConfig", field, shown):
        TwoRoomConfig(**kwargs)


def test_config_accepts_its_edge_cases():
    TwoRoomConfig(start_area=(85.0, 85.0, 5.0, 5.0), goal=(105.0, 50.0), max_steps=np.int64(1),
                  obstacles=())
    TwoRoomConfig(goal=(np.float64(95.0), 5), width=105, goal_reward=-1.0)
    TwoRoomConfig(goal=(95.0, -4.9))             # outside, but its area reaches in
    TwoRoomConfig(goal=(52.0, 10.0))             # in an obstacle, its area reaching out
    TwoRoomConfig(width=20.0, height=1.0, obstacles=(), start_area=(0.0, 15.0, 0.0, 1.0),
                  goal=(1015.0, 0.5), goal_radius=1000.0)   # a half-plane of a goal
