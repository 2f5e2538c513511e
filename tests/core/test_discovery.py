import math

import numpy as np
import pytest

from hrl.core.agent import AgentParams
from hrl.core.discovery import (
    Discovery,
    DiscoveryParams,
    bag_evidence,
    bounding_box,
    cut_trajectories,
    gauss_matrix,
    log_noisy_or,
    log_not_any,
    zeta,
)
from hrl.core.hedger import HedgerParams
from hrl.jobs.learning import run_seed
from hrl.registry import get

NEVER = 1e9  # a threshold no running average reaches: no option is made


def finder(goal=(1000.0, 1000.0), **params):
    return Discovery(DiscoveryParams(**params), goal, 4, HedgerParams(), AgentParams())


def run(d, states, reward=1000.0, reached=True, gamma=0.99):
    states = np.asarray(states, dtype=float)
    actions = np.zeros(len(states) - 1, dtype=int)
    rewards = np.zeros(len(states) - 1)
    rewards[-1] = reward
    return d.after_run(states, actions, rewards, reached, gamma)


def test_online_dd_equals_brute_force_eq_4_19():
    # log DD'(c) = sum_j log(1 - gauss(goal, c)) + sum over bags with R > 0 of
    # [log R + log P(c | B+)], every concept ever visited, recomputed from scratch
    rng = np.random.default_rng(0)
    d = finder(goal=(9.0, 9.0), theta_rho=NEVER, h=2.0)
    bags = []
    for n in range(12):
        states = np.round(rng.uniform(0, 10, size=(int(rng.integers(2, 9)), 2)), 1)
        reward = 0.0 if n % 4 == 1 else float(rng.uniform(1, 1000))
        run(d, states, reward, gamma=0.9)
        R = reward * 0.9 ** (len(states) - 2)
        bags.append((np.unique(states, axis=0), R))
    concepts = np.unique(np.concatenate([b for b, _ in bags]), axis=0)
    expected = log_not_any(np.array([[9.0, 9.0]]), concepts, 2.0)
    for bag, R in bags:
        if R > 0:
            expected = expected + math.log(R) + log_noisy_or(bag, concepts, 2.0)
    order = [d._index[tuple(c)] for c in concepts]
    np.testing.assert_allclose(d.log_dd[order], expected, rtol=1e-10, atol=1e-10)
    assert d.skipped == 3   # the zero-return bags carry no evidence and are counted
    # the literal Algorithm 4 line 12: a new concept starts from the filter alone
    d2 = finder(goal=(9.0, 9.0), theta_rho=NEVER, h=2.0, new_concepts="prior_only")
    run(d2, [[0.0, 0.0], [1.0, 0.0]], 10.0)
    run(d2, [[5.0, 5.0], [6.0, 5.0]], 10.0)
    i = d2._index[(5.0, 5.0)]
    assert d2.log_dd[i] == pytest.approx(log_not_any(np.array([[9.0, 9.0]]),
                                                     np.array([[5.0, 5.0]]), 2.0)[0])


def test_noisy_or_is_stable_for_tiny_and_near_one_probabilities():
    concepts = np.array([[0.0, 0.0], [200.0, 0.0], [0.5, 0.0], [1e-9, 0.0]])
    bag = np.array([[0.0, 0.0], [1.0, 1.0]])
    plain = log_noisy_or(bag, concepts, 10.0)
    compiled = bag_evidence(bag, concepts, 10.0)
    assert not np.isnan(plain).any() and not np.isnan(compiled).any()
    assert plain[0] == 0.0 and compiled[0] == 0.0     # a bag state on the concept: P = 1
    # far away: P = sum of the Gaussians, log taken without underflow
    g = gauss_matrix(concepts[1:2], bag, 10.0).sum()
    assert compiled[1] == pytest.approx(math.log(g), rel=1e-9) and np.isfinite(compiled[1])
    np.testing.assert_allclose(compiled, plain, rtol=1e-12, atol=1e-15)
    assert -1e-3 < compiled[2] < 0.0 and compiled[3] == 0.0   # near one: no log of 0 or > 0
    neg = bag_evidence(bag, concepts, 10.0, negative=True)
    np.testing.assert_allclose(neg, log_not_any(bag, concepts, 10.0), rtol=1e-12)
    assert neg[0] == -np.inf and neg[1] < 0.0


def test_zeta_hand_worked():
    assert zeta(np.array([-10.0, 2.0, -np.inf, 4.0]), 7) == 2.0   # (4 - (-10)) / 7
    assert zeta(np.array([-np.inf]), 3) == 0.0 and zeta(np.array([1.0]), 0) == 0.0
    # in base 10: the same spread of natural logarithms, divided by ln 10
    assert zeta(np.array([0.0, math.log(100.0)]), 1, 10.0) == pytest.approx(2.0)


def test_running_average_passes_theta_on_the_third_consecutive_peak():
    # (0, 0) is in every bag, so from the second run on it alone has the largest DD'; with
    # lambda = 0.7 its rho goes 1, 1.7, 2.19: only the third peak passes theta_rho = 2
    d = finder(zeta_filter=False)
    made = [run(d, [[30.0 * k, 30.0], [0.0, 0.0], [30.0, 30.0 * k]]) for k in (1, 2, 3, 4)]
    assert [len(m) for m in made] == [0, 0, 1, 0]
    np.testing.assert_array_equal(made[2][0], [0.0, 0.0])
    assert len(d.subgoals) == 1 and np.allclose(d.subgoals[0], [0.0, 0.0])
    # the premature sub-goal filter holds the same peak back while zeta <= theta_zeta
    d = finder(theta_zeta=NEVER)
    made = [run(d, [[30.0 * k, 30.0], [0.0, 0.0], [30.0, 30.0 * k]]) for k in (1, 2, 3, 4)]
    assert not any(made) and d.zeta < NEVER


def test_option_creation_on_hand_made_trajectories():
    goal = np.array([10.0, 0.0])
    t1 = (np.array([[0.0, 0.0], [5.0, 0.0], [11.0, 0.0], [20.0, 0.0]]), np.array([3, 3, 3]))
    t2 = (np.array([[0.0, 5.0], [8.0, 4.0], [9.0, 2.0]]), np.array([3, 1]))
    t3 = (np.array([[10.0, 0.0], [30.0, 0.0]]), np.array([3]))  # closest state first: no steps
    cut = cut_trajectories([t1, t2, t3], goal, 10.0, 1000.0)
    assert len(cut) == 2
    states, actions, rewards, points = cut[0]
    np.testing.assert_array_equal(points, states)         # no map: the states themselves
    np.testing.assert_array_equal(states, t1[0][:3])      # cut after (11, 0)
    np.testing.assert_array_equal(actions, [3, 3])
    assert rewards.tolist() == [0.0, pytest.approx(1000.0 * math.exp(-0.01))]
    assert cut[1][2][-1] == pytest.approx(1000.0 * math.exp(-(1 + 4) / 100))
    # I: the bounding rectangle of every cut trajectory's states but its last
    (x0, x1), (y0, y1) = bounding_box(cut)
    assert (x0, y0) == (0.0, 0.0) and x1 == np.nextafter(8.0, np.inf) and \
        y1 == np.nextafter(5.0, np.inf)


def test_a_new_option_is_taught_and_filters_concepts_near_it():
    d = finder(zeta_filter=False)
    for k in (1, 2):
        run(d, [[30.0 * k, 30.0], [0.0, 0.0], [30.0, 30.0 * k]])
    before = d.log_dd.copy()
    run(d, [[90.0, 30.0], [0.0, 0.0], [30.0, 90.0]])
    assert len(d.new_options) == 1
    option = d.new_options[0]
    assert option.spec.centre == (0.0, 0.0) and len(option.learner.q) > 0
    # every concept is lowered by log(1 - gauss(g, c, h)): the sub-goal itself to -inf
    i, j = d._index[(0.0, 0.0)], d._index[(30.0, 30.0)]
    assert d.log_dd[i] == -np.inf
    gain = log_not_any(np.array([[0.0, 0.0]]), np.array([[30.0, 30.0]]), 10.0)[0]
    assert gain < 0
    assert d.log_dd[j] < before[j]


def test_mcgovern_binary_toy_case():
    # positive bags all pass (0, 0); negative bags never do: (0, 0) has the largest DD
    d = finder(method="mcgovern", theta_rho=NEVER, static_radius=0.0)
    run(d, [[0.0, 0.0], [40.0, 0.0]], reached=True)
    run(d, [[60.0, 0.0], [80.0, 40.0]], reward=0.0, reached=False)
    run(d, [[0.0, 0.0], [0.0, 40.0]], reached=True)
    best = d.concepts[int(np.argmax(d.log_dd))]
    np.testing.assert_array_equal(best, [0.0, 0.0])
    assert d.log_dd[d._index[(60.0, 0.0)]] == -np.inf    # a state of a negative bag
    # the static filter keeps sub-goals away from the goal
    near = finder(goal=(0.0, 0.0), method="mcgovern", static_radius=20.0)
    for _ in range(4):
        assert not run(near, [[0.0, 0.0], [1.0, 0.0]], reached=True)


def test_discovery_runs_through_the_engine():
    rows, arrays = run_seed(get("2d-discovery-filter"), 0, runs=12)
    assert {"log_dd_min", "log_dd_max", "zeta", "subgoals", "discovery_cpu_seconds"} <= set(
        rows.columns)
    made = arrays["subgoals"]
    assert made.shape[1] == 3 and rows.subgoals.iloc[-1] == len(made)
    # the agent was handed each option: later runs offer them
    if len(made):
        first = int(made[0, 0])
        assert (rows.option_offered[rows.run > first] > 0).any()


def test_bad_discovery_params():
    with pytest.raises(ValueError, match="method must be one of"):
        DiscoveryParams(method="x")
    with pytest.raises(ValueError, match=r"lam must be a finite number in \(0, 1\), got 1.0"):
        DiscoveryParams(lam=1.0)
    with pytest.raises(ValueError, match="new_concepts must be one of"):
        DiscoveryParams(new_concepts="all")


def test_subgoals_csv_is_derived_from_the_seed_files(tmp_path):
    import dataclasses

    from hrl.engine import admission, store
    from hrl.engine.runner import run
    small = dataclasses.replace(get("2d-discovery-filter"), name="disc", runs=15, seeds=2)
    run(small, [0, 1], out=tmp_path, progress=False)
    path = tmp_path / "disc" / "subgoals.csv"
    table = path.read_text().splitlines()
    assert table[0] == "seed,run,x,y"
    made = {s: store.load_seed(small, s, tmp_path)["subgoals"] for s in (0, 1)}
    assert len(table) - 1 == sum(len(m) for m in made.values())
    assert admission.verify(small, tmp_path) == []
    path.write_text(table[0] + "\n")          # damaged: verify says so, a rerun rewrites it
    assert any("subgoals.csv differs" in p for p in admission.verify(small, tmp_path))
    run(small, [0, 1], out=tmp_path, progress=False)
    assert path.read_text().splitlines() == table


NAN, INF = float("nan"), float("inf")



@pytest.mark.parametrize("kwargs,field,shown", [
    (dict(lam=NAN), "lam", "nan"), (dict(lam=0.0), "lam", "0.0"), (dict(lam="0.7"), "lam", "'0.7'"),
    (dict(theta_rho=NAN), "theta_rho", "nan"), (dict(theta_rho=INF), "theta_rho", "inf"),
    (dict(theta_zeta=NAN), "theta_zeta", "nan"), (dict(theta_zeta=-INF), "theta_zeta", "-inf"),
    (dict(zeta_filter=1), "zeta_filter", "1"), (dict(zeta_filter="no"), "zeta_filter", "'no'"),
    (dict(h=NAN), "h", "nan"), (dict(h=INF), "h", "inf"), (dict(h=0.0), "h", "0.0"),
    (dict(r_term=NAN), "r_term", "nan"), (dict(r_term=INF), "r_term", "inf"),
    (dict(r_term=0), "r_term", "0"), (dict(zeta_base=NAN), "zeta_base", "nan"),
    (dict(zeta_base=INF), "zeta_base", "inf"), (dict(zeta_base=1.0), "zeta_base", "1.0"),
    (dict(static_radius=NAN), "static_radius", "nan"),
    (dict(static_radius=INF), "static_radius", "inf"),
    (dict(static_radius=-1.0), "static_radius", "-1.0"),
    (dict(method=None), "method", "None"), (dict(new_concepts=0), "new_concepts", "0"),
])
def test_discovery_params_check_every_field(kwargs, field, shown, raises_naming):
    with raises_naming("DiscoveryParams", field, shown):
        DiscoveryParams(**kwargs)
