import dataclasses
import math

import numpy as np
import pytest

from hrl.core.agent import Agent, AgentParams, Learner, run_episode, smdp_return
from hrl.core.hedger import HedgerParams
from hrl.core.options import (
    Subgoal,
    SubgoalOption,
    gauss,
    inside,
    inside_all,
    pretrain,
    primitives,
)
from hrl.envs.two_room import RIGHT, UP, TwoRoom, TwoRoomConfig
from hrl.jobs.learning import run_seed
from hrl.registry import FIELD3D_FLAT, TO_DOOR_INITIATION, get, to_door

TO_DOOR = to_door()


def subgoal(spec=TO_DOOR, hedger=None, params=None, seed=0):
    return Subgoal(spec, 4, hedger or HedgerParams(), params or AgentParams(),
                   np.random.default_rng(seed))


def test_smdp_return_hand_worked():
    # three steps, reward 10 on the third: R = 0.9^2 * 10 = 8.1, and gamma^3 = 0.729
    assert smdp_return([0.0, 0.0, 10.0], 0.9) == pytest.approx((8.1, 0.729), rel=1e-12)
    # one step is chapter 2's update: (r, gamma)
    assert smdp_return([5.0], 0.99) == (5.0, 0.99)


def test_to_door_is_table_3_1_at_the_doorway():
    assert TO_DOOR.centre == (50.0, 25.0) and TO_DOOR.initiation == TO_DOOR_INITIATION
    option = subgoal()
    assert option.available(np.array([49.9, 3.0])) and not option.available(np.array([50.0, 3.0]))
    # gauss(s, c, h) = exp(-(d/h)^2): 5 m from the doorway with h = 10, exp(-0.25)
    assert option.termination(np.array([45.0, 25.0])) == pytest.approx(math.exp(-0.25))
    assert option.termination(np.array([50.0, 25.0])) == 1.0  # outside I: always ends
    assert inside(np.array([1.0, 2.0]), ((None, 2.0), (2.0, None)))
    assert not inside(np.array([1.0, 1.9]), ((None, 2.0), (2.0, None)))


def test_smdp_update_of_a_three_step_option():
    # The top level chooses the option in (10, 10); its policy moves right until it leaves
    # I = {x < 25} at (25, 10), after 3 steps with no reward. With online training the sample
    # stored for (s, option) is alpha * (0 + gamma^3 * max_{o' in O_s'} Q(s', o')): the option
    # itself is not available in s', so its high value there must not count.
    spec = SubgoalOption("right", centre=(100.0, 10.0), initiation=((None, 25.0), (None, None)))
    hedger = HedgerParams(gamma=0.9, alpha=0.2, k_min=1, hull="none", d_max=10.0)
    params = AgentParams(replay="online")
    env = TwoRoom(np.random.default_rng(0), TwoRoomConfig(start_area=(10.0, 10.0, 10.0, 10.0)))
    rng = np.random.default_rng(1)
    option = Subgoal(spec, 4, hedger, params, rng)
    option.act = lambda state: RIGHT
    agent = Agent(primitives("udlr") + [option], 2, hedger, params, rng)
    agent.q.add([25.0, 10.0], 0, 100.0)   # max over the options available at s' = (25, 10)
    agent.q.add([30.0, 10.0], 4, 500.0)   # the option's value near s', where it is unavailable
    seen, real_act, real_observe = [], agent.top.act, agent.top.observe
    agent.top.act = lambda s, available: 4 if not seen else real_act(s, available)

    def observe(e):
        real_observe(e)
        if not seen:
            first = np.flatnonzero(agent.q.actions == 4)[-1]
            seen.append((e, float(agent.q.values[first])))
    agent.top.observe = observe
    result = run_episode(env, agent)
    e, stored = seen[0]
    assert e.action == 4 and e.reward == 0.0 and e.discount == pytest.approx(0.729)
    np.testing.assert_array_equal(e.next_state, [25.0, 10.0])
    np.testing.assert_array_equal(e.next_available, [True] * 4 + [False])
    assert stored == pytest.approx(0.2 * 0.729 * 100.0, rel=1e-12)  # 14.58
    assert result.option_calls >= 1 and result.option_steps >= 3
    assert result.decisions == result.steps - result.option_steps + result.option_calls


def test_option_offered_only_in_its_initiation_set():
    rng = np.random.default_rng(2)
    option = subgoal(seed=3)
    agent = Agent(primitives("udlr") + [option], 2, HedgerParams(), AgentParams(epsilon=1.0), rng)
    mask = agent.available(np.array([60.0, 10.0]))
    np.testing.assert_array_equal(mask, [True, True, True, True, False])
    assert agent.available(np.array([10.0, 10.0])).all()
    chosen, real_act = [], agent.top.act
    agent.top.act = lambda s, available: chosen.append((s[0], real_act(s, available))) or \
        chosen[-1][1]
    env = TwoRoom(np.random.default_rng(4), TwoRoomConfig())
    for _ in range(5):
        run_episode(env, agent)
    right = [c for x, c in chosen if x >= 50.0]
    left = [c for x, c in chosen if x < 50.0]
    assert right and 4 not in right
    # exploring uniformly among the five options available in the left room
    n, p = len(left), 0.2
    assert abs(left.count(4) - n * p) < 4 * math.sqrt(n * p * (1 - p))


def test_termination_frequency_matches_beta():
    option, rng = subgoal(), np.random.default_rng(5)
    state = np.array([45.0, 25.0])   # beta = exp(-0.25) = 0.7788
    n, p = 20000, math.exp(-0.25)
    ends = sum(option.terminates(state, rng) for _ in range(n))
    assert abs(ends - n * p) < 4 * math.sqrt(n * p * (1 - p))
    state = np.array([10.0, 5.0])    # beta = exp(-(1600 + 400)/100) = 2.06e-9
    assert sum(option.terminates(state, rng) for _ in range(1000)) == 0
    before = rng.bit_generator.state
    assert option.terminates(np.array([70.0, 5.0]), rng)  # outside I: beta = 1, no draw
    assert rng.bit_generator.state == before


@pytest.mark.parametrize("reward, paid", [("termination", 1000.0),
                                           ("gauss", 1000.0 * math.exp(-0.25))])
def test_termination_reward_is_learned_by_the_option(reward, paid):
    # The option's sub-task pays at termination: r_term (the default, whose expectation per
    # step is beta * r_term, as §3.2.4 defines it) or r_term * gauss(s', c, h) (the ablation);
    # the terminal step has no next value, the others discount it by gamma.
    spec = dataclasses.replace(TO_DOOR, reward=reward)
    option = subgoal(spec=spec, hedger=HedgerParams(alpha=0.2, gamma=0.9, k_min=1, hull="none",
                                                    d_max=3.0))
    s, s_next = np.array([40.0, 25.0]), np.array([45.0, 25.0])
    option.learner.q.add(s_next + [1.0, 0.0], RIGHT, 500.0)  # RIGHT's value near s_next
    option.learner.q.add(s_next, UP, 900.0)                  # the best value at s_next
    assert option.reward(s_next) == pytest.approx(paid)
    option.observe(s, RIGHT, s_next, terminated=False)   # no reward: stacked
    assert len(option.learner.q) == 2
    option.observe(s_next, RIGHT, s_next, terminated=True)  # reward: replayed, newest first
    q = option.learner.q
    terminal, before = q.values[2], q.values[3]
    # the terminal step: q_t = 500 (its one neighbour), target r, no next value
    assert terminal == pytest.approx(500.0 + 0.2 * (paid - 500.0), rel=1e-12)
    # the step before: nothing known near s, target 0 + 0.9 * max_a Q(s_next, a) = 0.9 * 900
    assert before == pytest.approx(0.2 * 0.9 * 900.0, rel=1e-12)


def test_goal_and_cut_inside_an_option():
    # The default replay: the option moves right from (80, 5) and reaches the goal (95, 5)
    # on its third step: R = gamma^2 * 1000 (eq. 3.9 read with gamma^(i-1)), terminal, so the
    # stored value is alpha * R = 0.2 * 810 = 162 (gamma^3 would give 145.8).
    spec = SubgoalOption("right", centre=(200.0, 5.0), initiation=((None, None), (None, None)))
    hedger = HedgerParams(gamma=0.9, alpha=0.2)
    config = TwoRoomConfig(start_area=(80.0, 80.0, 5.0, 5.0))
    rng = np.random.default_rng(3)
    option = Subgoal(spec, 4, hedger, AgentParams(), rng)
    option.act = lambda state: RIGHT
    agent = Agent(primitives("udlr") + [option], 2, hedger, AgentParams(), rng)
    agent.top.act = lambda s, available: 4
    result = run_episode(TwoRoom(np.random.default_rng(0), config), agent)
    assert result.reached_goal and result.steps == 3 and result.option_steps == 3
    assert agent.q.values.tolist() == [pytest.approx(162.0, rel=1e-12)]
    assert len(option.learner.q) == 0  # the option did not terminate: its sub-task is unpaid
    # cut after 2 steps inside the option: not terminal, no reward, nothing learned
    agent = Agent(primitives("udlr") + [option], 2, hedger, AgentParams(), rng)
    seen, agent.top.act = [], lambda s, available: 4
    agent.top.observe = seen.append
    result = run_episode(TwoRoom(np.random.default_rng(0),
                                 dataclasses.replace(config, max_steps=2)), agent)
    assert not result.reached_goal and len(seen) == 1
    assert seen[0].reward == 0.0 and seen[0].discount == pytest.approx(0.81)


def test_greedy_choice_respects_the_mask():
    learner = Learner(3, 2, HedgerParams(k_min=1, hull="none"), AgentParams(epsilon=0.0),
                      np.random.default_rng(0))
    for a, v in enumerate((1.0, 2.0, 9.0)):
        learner.q.add([0.0, 0.0], a, v)
    state = np.array([0.0, 0.0])
    assert learner.act(state) == 2
    assert learner.act(state, np.array([True, True, False])) == 1


def test_pretraining_learns_then_freezes():
    option = subgoal(spec=to_door(pretrain_runs=200), seed=6)
    task_rng = option.learner.rng
    before = task_rng.bit_generator.state
    env = TwoRoom(np.random.default_rng(7), TwoRoomConfig())
    steps = pretrain(option, env, 200, np.random.default_rng(8))
    assert steps.shape == (200,) and option.learner.rng is task_rng
    assert task_rng.bit_generator.state == before  # pre-training draws from its own stream
    assert not option.learner.learning and not option.learner.greedy
    # it learned to reach the doorway: the last 50 runs are far shorter than the first 50
    assert steps[-50:].mean() < 0.5 * steps[:50].mean()
    samples = len(option.learner.q)
    option.observe(np.array([40.0, 25.0]), RIGHT, np.array([45.0, 25.0]), True)
    assert len(option.learner.q) == samples  # frozen: no more learning


def test_bad_option_configuration():
    with pytest.raises(ValueError,
                       match=r"initiation\[0\] must be a non-empty bound.*got \(50.0, 10.0\)"):
        SubgoalOption("x", (1.0, 1.0), ((50.0, 10.0), (None, None)))
    with pytest.raises(ValueError, match="initiation must be one bound .* 1-dimensional centre"):
        SubgoalOption("x", (1.0,), ((None, None), (None, None)))
    with pytest.raises(ValueError, match="greedy applies to a pre-initialised"):
        SubgoalOption("x", (1.0,), ((None, None),), greedy=True)
    with pytest.raises(ValueError, match=r"\.h must be a finite number in \[1e-06, inf\), got 0.0"):
        SubgoalOption("x", (1.0,), ((None, None),), h=0.0)


def test_option_experiments_record_option_use():
    rows, arrays = run_seed(get("2d-option-init"), 0, runs=3)
    assert {"decisions", "option_calls", "option_steps"} <= set(rows.columns)
    assert (rows.option_calls > 0).any() and (rows.option_offered >= rows.option_calls).all()
    assert (rows.option_offered <= rows.decisions).all()
    assert arrays["to-door_pretrain_steps"].shape == (200,)
    policy = arrays["to-door_policy_pretrained"]
    xs = arrays["map_x"]
    assert (policy[:, xs >= 50] == -2).all() and (policy[:, xs < 50] >= -1).all()
    assert (policy[:, xs < 50] >= 0).mean() > 0.5  # 200 runs cover most of the left room
    top = arrays["policy_after_2"]
    assert top.shape == policy.shape
    assert (top[:, xs >= 50] != 4).all()   # to-door is never offered outside I
    # the world's stream is the flat learner's: the same first start, whatever the options
    _, uninit = run_seed(get("2d-option-uninit"), 0, runs=1)
    _, flat_arrays = run_seed(get("2d-flat-wa"), 0, runs=1)
    np.testing.assert_array_equal(arrays["trajectory_0"][0], flat_arrays["trajectory_0"][0])
    np.testing.assert_array_equal(uninit["trajectory_0"][0], flat_arrays["trajectory_0"][0])


def test_the_engine_runs_the_humanoid_field():
    # The same loop, with primitive options only, on the humanoid: two short runs.
    env = dataclasses.replace(FIELD3D_FLAT.env, time_limit=6.0)
    rows, arrays = run_seed(dataclasses.replace(FIELD3D_FLAT, env=env, runs=2), 0)
    assert len(rows) == 2 and (rows.decisions == rows.steps).all()
    assert {"sim_seconds", "falls", "standups"} <= set(rows.columns)
    assert (rows.sim_seconds >= 6.0).all() or rows.reached_goal.any()
    assert arrays["trajectory_0"].shape == (rows.steps[0] + 1, 4)
    assert "map_x" not in arrays  # the field's features have no 2D map


def test_gauss_is_eq_2_24():
    assert gauss(np.array([3.0, 4.0]), (0.0, 0.0), 5.0) == pytest.approx(math.exp(-1.0))


NAN, INF = float("nan"), float("inf")



@pytest.mark.parametrize("kwargs,field,shown", [
    (dict(centre=(NAN, 1.0)), "centre[0]", "nan"), (dict(centre=(1.0, INF)), "centre[1]", "inf"),
    (dict(centre=(1.0, "2")), "centre[1]", "'2'"),
    (dict(initiation=((NAN, 1.0), (None, None))), "initiation[0] low", "nan"),
    (dict(initiation=((None, INF), (None, None))), "initiation[0] high", "inf"),
    (dict(initiation=((None, None), (-INF, None))), "initiation[1] low", "-inf"),
    (dict(initiation=((None, None), (True, None))), "initiation[1] low", "True"),
    (dict(initiation=((None, None), (5.0, 5.0))), "initiation[1]", "(5.0, 5.0)"),
    (dict(initiation=((None, None), (None,))), "initiation[1]", "(None,)"),
    (dict(h=NAN), "h", "nan"), (dict(h=INF), "h", "inf"), (dict(h="10"), "h", "'10'"),
    (dict(r_term=NAN), "r_term", "nan"), (dict(r_term=INF), "r_term", "inf"),
    (dict(r_term=0.0), "r_term", "0.0"), (dict(pretrain_runs=NAN), "pretrain_runs", "nan"),
    (dict(pretrain_runs=2.5), "pretrain_runs", "2.5"),
    (dict(pretrain_runs=True), "pretrain_runs", "True"),
    (dict(pretrain_runs=-1), "pretrain_runs", "-1"), (dict(greedy=1), "greedy", "1"),
    (dict(reward=None), "reward", "None"),
])
def test_subgoal_option_checks_every_field(kwargs, field, shown, raises_naming):
    spec = dict(name="x", centre=(1.0, 2.0), initiation=((None, 50.0), (None, None)))
    with raises_naming("SubgoalOption('x')", field, shown):
        SubgoalOption(**dict(spec, **kwargs))


def test_subgoal_option_accepts_numpy_numbers():
    SubgoalOption("x", (np.float64(1.0),), ((np.int64(0), 50.0),), pretrain_runs=np.int64(3))


def test_availability_of_many_states_is_each_states_own():
    # the boxes' edges, inside and out, and unbounded sides: inside_all agrees with inside
    rng = np.random.default_rng(3)
    env = TwoRoom(seed=0)
    states = np.vstack([rng.uniform(-10, 110, (300, 2)), [[50.0, 25.0], [0.0, 0.0]],
                        np.array(TO_DOOR_INITIATION, dtype=float).T])
    hedger, params = HedgerParams(), AgentParams()
    half = SubgoalOption("half", (50.0, 25.0), ((None, 50.0), (25.0, None)))
    options = primitives(env.action_names) + [
        Subgoal(spec, 4, hedger, params, rng, 2) for spec in (to_door(), half)]
    for option in options:
        np.testing.assert_array_equal(option.available_all(states),
                                      [option.available(s) for s in states])
    assert inside_all(states, half.initiation).sum() not in (0, len(states))
    agent = Agent(options, 2, hedger, params, rng)
    np.testing.assert_array_equal(agent.available_all(states),
                                  [agent.available(s) for s in states])
    assert Agent(primitives(env.action_names), 2, hedger, params, rng).available_all(
        states) is None
    with pytest.raises(ValueError, match=r"points must be \(n, 2\), got shape \(3,\)"):
        inside_all(np.zeros(3), half.initiation)
