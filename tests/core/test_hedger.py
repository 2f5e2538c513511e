"""Tests of HEDGER (hrl/core/hedger.py): neighbour search, hull test, WA, LWR, Algorithms 1 and 2.

Every reference here is computed independently of hrl.core.hedger (brute-force numpy,
np.linalg.pinv, np.linalg.lstsq or numbers worked out by hand), so that a wrong formula fails.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hrl.core.hedger import HedgerParams, QFunction
from hrl.core.reference import (
    RANK_RTOL,
    gaussian_weights,
    hull_inside,
    local_regression,
    weighted_average,
)

# ----------------------------------------------------------------------------------------------
# Independent references.


def brute_neighbours(states, actions, q_states, q_actions, k_max, d_max):
    """Brute force: per query, the samples of its action with d <= d_max, k_max nearest.

    Returns a list of (indices, distances) sorted by (distance, index).
    """
    out = []
    for x, a in zip(q_states, q_actions, strict=True):
        d = np.sqrt(np.sum(np.square(states - x), axis=1))
        ok = np.flatnonzero((actions == a) & (d <= d_max))
        ok = ok[np.lexsort((ok, d[ok]))][:k_max]
        out.append((ok, d[ok]))
    return out


def checkpoints(n_total):
    """Sample counts at which to compare with brute force: early, around leaf splits, late."""
    return {1, 2, 7, 15, 16, 17, 33, 100, 257, 600, n_total}


def pinv_hull(nb, x, intercept):
    """The ledger's hull test (eq. dev-hull), directly: x̃ᵀ(K̃ᵀK̃)⁺x̃ <= max diag(K̃(K̃ᵀK̃)⁺K̃ᵀ)."""
    nb, x = np.asarray(nb, float), np.asarray(x, float)
    if intercept:
        nb = np.c_[nb, np.ones(len(nb))]
        x = np.r_[x, 1.0]
    g_pinv = np.linalg.pinv(nb.T @ nb)
    lev = np.diag(nb @ g_pinv @ nb.T)
    return x @ g_pinv @ x, lev.max()


def lstsq_lwr(nb, q, w, x):
    """Weighted least squares (rows scaled by √w) with a free intercept and min-norm slopes."""
    nb, q, w = np.asarray(nb, float), np.asarray(q, float), np.asarray(w, float)
    share = w / w.sum()
    nb_mean, q_mean = share @ nb, share @ q
    sw = np.sqrt(w)
    # the same rank decision as hrl: singular values below √RANK_RTOL of the largest are zero
    slopes = np.linalg.lstsq((nb - nb_mean) * sw[:, None], (q - q_mean) * sw,
                             rcond=np.sqrt(RANK_RTOL))[0]
    return q_mean + slopes @ (x - nb_mean)


def qf_with(samples, n_actions, state_dim, **params):
    qf = QFunction(n_actions, state_dim, HedgerParams(**params))
    for s, a, v in samples:
        qf.add(s, a, v)
    return qf


def sorted_pairs(idx, dist):
    keep = idx >= 0
    return idx[keep], dist[keep]


# ----------------------------------------------------------------------------------------------
# Neighbour search.

SEARCH_CASES = [  # (k_max, d_max, state_dim, n_actions)
    (10, 30.0, 2, 4),
    (5, 8.0, 2, 1),
    (1, 15.0, 2, 3),
    (10, 5.0, 4, 4),
    (3, 2.0, 4, 2),
    (20, 100.0, 2, 2),
]


@pytest.mark.parametrize("k_max,d_max,state_dim,n_actions", SEARCH_CASES)
def test_neighbours_equal_brute_force_continuous(k_max, d_max, state_dim, n_actions):
    rng = np.random.default_rng(k_max * 1000 + state_dim * 10 + n_actions)
    scale = np.array([105.0, 50.0, 20.0, 20.0])[:state_dim]
    n_total = 1500
    states = rng.uniform(0, 1, (n_total, state_dim)) * scale
    actions = rng.integers(n_actions, size=n_total)
    qf = QFunction(n_actions, state_dim, HedgerParams(k_min=1, k_max=k_max, d_max=d_max))
    checks = checkpoints(n_total)
    for n in range(n_total):
        qf.add(states[n], int(actions[n]), float(n))
        if n + 1 in checks:
            m = 40
            qs = rng.uniform(-0.1, 1.1, (m, state_dim)) * scale
            qs[:5] = states[rng.integers(n + 1, size=5)]  # queries on samples: distance 0
            qa = rng.integers(n_actions, size=m)
            idx, dist = qf.neighbours(qs, qa)
            assert idx.shape == dist.shape == (m, k_max)
            ref = brute_neighbours(states[: n + 1], actions[: n + 1], qs, qa, k_max, d_max)
            for row, (r_idx, r_d) in enumerate(ref):
                got_i, got_d = sorted_pairs(idx[row], dist[row])
                np.testing.assert_array_equal(got_i, r_idx)
                np.testing.assert_allclose(got_d, r_d, rtol=1e-12, atol=1e-12)
                assert np.all(idx[row, len(r_idx):] == -1)
                assert np.all(np.isinf(dist[row, len(r_idx):]))
    assert len(qf) == n_total


@pytest.mark.parametrize("k_max,d_max,state_dim", [(10, 30.0, 2), (5, 10.0, 2), (7, 10.0, 4)])
def test_neighbours_equal_brute_force_lattice_ties(k_max, d_max, state_dim):
    """Lattice states with repeats: many exact ties, settled as brute force does (lower index
    first), so the very samples must agree, not only their distances."""
    rng = np.random.default_rng(state_dim + k_max)
    n_actions, n_total = 3, 1200
    states = rng.integers(0, 8, (n_total, state_dim)) * 5.0
    actions = rng.integers(n_actions, size=n_total)
    qf = QFunction(n_actions, state_dim, HedgerParams(k_min=1, k_max=k_max, d_max=d_max))
    checks = checkpoints(n_total)
    for n in range(n_total):
        qf.add(states[n], int(actions[n]), 0.0)
        if n + 1 in checks:
            qs = rng.integers(-1, 9, (30, state_dim)) * 5.0 + rng.choice([0.0, 2.5], (30, 1))
            qa = rng.integers(n_actions, size=30)
            idx, dist = qf.neighbours(qs, qa)
            ref = brute_neighbours(states[: n + 1], actions[: n + 1], qs, qa, k_max, d_max)
            for row, (r_idx, r_d) in enumerate(ref):
                got_i, got_d = sorted_pairs(idx[row], dist[row])
                np.testing.assert_array_equal(got_i, r_idx)
                np.testing.assert_allclose(got_d, r_d, rtol=1e-12, atol=1e-12)
                # the reported distances are the returned samples' distances, same action
                own = np.sqrt(np.sum(np.square(states[got_i] - qs[row]), axis=1))
                np.testing.assert_allclose(got_d, own, rtol=1e-12, atol=1e-12)
                assert np.all(actions[got_i] == qa[row])
                assert np.all(np.diff(got_d) >= 0)


def test_neighbours_ties_lower_index_first():
    # 60 samples all 2.5 m from the query: the ten earliest win, in order, whether they sit in
    # the tree or in the tail, and whatever the index's internal order.
    qf = qf_with([((0.0, 0.0), 0, 1.0), ((5.0, 0.0), 0, 1.0)] * 30, 1, 2, k_min=1)
    idx, dist = qf.neighbours([[2.5, 0.0]] * 3, [0, 0, 0])
    assert idx.tolist() == [list(range(10))] * 3
    np.testing.assert_array_equal(dist, 2.5)
    for i in range(400):  # move them all into the tree
        qf.add((200.0 + i, 0.0), 0, 0.0)
    assert qf.neighbours([[2.5, 0.0]], [0])[0].tolist() == [list(range(10))]


def test_neighbours_d_max_inclusive():
    # distances 30 (exactly, on the axis) and 30 + 1e-6: the first is in, the second out.
    samples = [((30.0, 0.0), 0, 1.0), ((0.0, 30.000001), 0, 1.0), ((0.0, 0.0), 1, 1.0)]
    qf = qf_with(samples, 2, 2, k_min=1)
    idx, dist = qf.neighbours([[0.0, 0.0]], [0])
    assert idx[0].tolist() == [0] + [-1] * 9
    assert dist[0, 0] == 30.0
    # the same after many inserts elsewhere have moved the samples into the tree
    for i in range(300):
        qf.add((100.0 + i, 0.0), 0, 0.0)
    idx, dist = qf.neighbours([[0.0, 0.0]], [0])
    assert idx[0].tolist() == [0] + [-1] * 9


def test_neighbours_of_an_added_action():
    qf = qf_with([((1.0, 1.0), 0, 1.0)], 1, 2, k_min=1)
    a = qf.add_action()
    assert a == 1 and qf.n_actions == 2
    assert qf.neighbours([[1.0, 1.0]], [1])[0][0, 0] == -1
    qf.add((1.0, 1.0), 1, 2.0)
    assert qf.neighbours([[1.0, 1.0]], [1])[0][0, 0] == 1
    np.testing.assert_array_equal(qf.counts(), [1, 1])


# ----------------------------------------------------------------------------------------------
# Hull test.


def _hull_cases(rng):
    """(neighbourhood, kind) pairs: full rank, collinear, repeated points, a single point."""
    cases = []
    for _ in range(30):
        k = int(rng.integers(3, 11))
        cases.append((rng.uniform(0, 1, (k, 2)) * [105, 50], "full"))
    for _ in range(10):
        k = int(rng.integers(3, 11))
        p0, v = rng.uniform(0, 50, 2), rng.normal(size=2)
        cases.append((p0 + np.outer(rng.uniform(-10, 10, k), v), "collinear"))
    cases.append((np.array([[10.0, 5.0], [15.0, 5.0], [20.0, 5.0], [25.0, 5.0]]), "collinear"))
    cases.append((np.array([[30.0, 0.0], [30.0, 5.0], [30.0, 10.0], [30.0, 10.0]]), "collinear"))
    cases.append((np.array([[40.0, 20.0]] * 5), "repeated"))
    cases.append((np.array([[40.0, 20.0]] * 3 + [[45.0, 20.0]] * 3), "repeated"))
    cases.append((np.array([[40.0, 20.0]] * 4 + [[45.0, 20.0], [40.0, 25.0]]), "repeated"))
    return cases


@pytest.mark.parametrize("intercept", [True, False])
def test_hull_equals_pinv_formula(intercept):
    rng = np.random.default_rng(1 + intercept)
    for nb, _kind in _hull_cases(rng):
        k = len(nb)
        centroid = nb.mean(axis=0)
        far = centroid + 1e4 * np.array([1.0, 0.7])
        # queries: every neighbour, the centroid, random points near and around, a far point
        queries = np.vstack([nb, centroid, centroid + rng.normal(0, 8, (20, 2)), far])
        pad = 12
        nbs = np.zeros((len(queries), pad, 2))
        nbs[:, :k] = nb
        nbs[:, k:] = 1e6  # padded rows hold garbage and must be ignored
        mask = np.zeros((len(queries), pad), bool)
        mask[:, :k] = True
        got = hull_inside(nbs, mask, queries, intercept=intercept)
        for j, x in enumerate(queries):
            form, lev = pinv_hull(nb, x, intercept)
            margin = 1e-6 * max(lev, 1e-300)
            if abs(form - lev) > margin:  # not within rounding of the boundary
                assert got[j] == (form <= lev), (nb, x, form, lev)
        assert got[:k].all(), "every neighbour is inside its own hull"
        if intercept:
            assert got[k], "the centroid is inside"
        assert not got[-1], "a far point is outside"


@pytest.mark.parametrize("intercept", [True, False])
@pytest.mark.parametrize("dim,spread,centre", [
    (2, 1.0, (100.0, 48.0)),  # a dense cluster far from the origin: ill-conditioned K̃ᵀK̃
    (2, 0.01, (3.0, 2.0)),
    (4, 5.0, (10.0, -3.0, 7.0, 2.0)),  # 4D states (the 3D world)
])
def test_hull_equals_pinv_formula_clusters(intercept, dim, spread, centre):
    rng = np.random.default_rng(dim + int(100 * spread) + intercept)
    m, k = 60, 10
    nbs = np.asarray(centre) + rng.normal(0, spread, (m, k, dim))
    nbs[:10, :, 1] = centre[1]  # some flat (rank-deficient) neighbourhoods
    nbs[10:15, 5:] = nbs[10:15, :5]  # some repeated points
    mask = np.ones((m, k), bool)
    mask[::3, 7:] = False
    queries = nbs[:, 0] + rng.normal(0, 1.5 * spread, (m, dim))
    queries[::4] = nbs[::4, 2]  # on a neighbour
    got = hull_inside(nbs, mask, queries, intercept=intercept)
    full = np.flatnonzero(mask.all(axis=1))  # a batch without padding takes another path
    got_full = hull_inside(nbs[full], mask[full], queries[full], intercept=intercept)
    np.testing.assert_array_equal(got_full, got[full])
    for j in range(m):
        form, lev = pinv_hull(nbs[j][mask[j]], queries[j], intercept)
        if abs(form - lev) > 1e-6 * lev:
            assert got[j] == (form <= lev), j
    assert got[::4].all()


def test_hull_simple_cases_by_hand():
    square = np.array([[[0.0, 0.0], [10.0, 0.0], [0.0, 10.0], [10.0, 10.0]]])
    mask = np.ones((1, 4), bool)
    # with an intercept the ellipse through the square's corners is the circle round (5, 5)
    # of radius 5√2 (leverages 1/4 + |x - c|²/100 all equal 0.75 at the corners).
    for x, inside in [((5.0, 5.0), True), ((5.0, 12.0), True), ((5.0, 12.1), False),
                      ((-2.0, 5.0), True), ((15.0, 15.0), False)]:
        assert hull_inside(square, mask, np.array([x]), intercept=True)[0] == inside, x
    # collinear: points on y = 0 from 0 to 10; the line's direction is all that counts, so
    # (5, 3) projects inside and (12, 0) lies beyond the end.
    line = np.array([[[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]]])
    m3 = np.ones((1, 3), bool)
    assert hull_inside(line, m3, np.array([[10.0, 0.0]]))[0]
    assert not hull_inside(line, m3, np.array([[12.0, 0.0]]))[0]


def test_hull_none_never_rejects():
    samples = [((float(x), float(y)), 0, 1.0) for x in range(3) for y in range(2)]
    qf = qf_with(samples, 1, 2, k_min=5, hull="none")
    pred = qf.predict([[2.0, 20.0]], [0])
    assert pred.known[0] and pred.q[0] == pytest.approx(1.0)
    qf2 = qf_with(samples, 1, 2, k_min=5, hull="intercept")
    assert not qf2.predict([[2.0, 20.0]], [0]).known[0]


# ----------------------------------------------------------------------------------------------
# WA and LWR.


def test_weighted_average_by_hand():
    # values (1, 2, 4) with weights (1, 1, 2): (1 + 2 + 8) / 4 = 2.75
    # values (10, 0) with weights (0.5, 0) (a padded row): 5 / 0.5 = 10
    values = np.array([[1.0, 2.0, 4.0], [10.0, 0.0, 0.0]])
    weights = np.array([[1.0, 1.0, 2.0], [0.5, 0.0, 0.0]])
    np.testing.assert_allclose(weighted_average(values, weights), [2.75, 10.0], rtol=1e-15)


def test_gaussian_weights_by_hand():
    # exp(-(d/h)²): d = 0 -> 1, d = h -> e⁻¹, d = 2h -> e⁻⁴
    np.testing.assert_allclose(gaussian_weights(np.array([0.0, 10.0, 20.0]), 10.0),
                               [1.0, math.exp(-1), math.exp(-4)], rtol=1e-15)
    assert gaussian_weights(np.array([np.inf]), 10.0)[0] == 0.0


def test_local_regression_by_hand():
    # q = 3 + 2x - y exactly on three points: any weights reproduce the plane, so at the
    # query (1, 1) the prediction is 3 + 2 - 1 = 4.
    nb = np.array([[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [5.0, 5.0]]])
    q = 3 + 2 * nb[..., 0] - nb[..., 1]
    w = np.array([[1.0, 0.3, 0.7, 0.0]])  # the last row is padding
    np.testing.assert_allclose(local_regression(nb, q, w, np.array([[1.0, 1.0]])), [4.0],
                               rtol=1e-12)
    # two points at x = 0 (q = 1) and x = 2 (q = 5) on the line y = 0, weights 1 and 1: the
    # weighted means are (1, 0) and q̄ = 3, the slope along x is (5 - 1) / 2 = 2, and y, along
    # which the points do not vary, gets no slope. So the prediction is 3 + 2 (x - 1): 3 at
    # (1, 0) and at (1, 7), 5 at (2, 7), 1 at (0, -4); it does not shrink towards 0 off the line.
    nb2 = np.array([[[0.0, 0.0], [2.0, 0.0]]] * 4)
    got = local_regression(nb2, np.array([[1.0, 5.0]] * 4), np.ones((4, 2)),
                           np.array([[1.0, 0.0], [1.0, 7.0], [2.0, 7.0], [0.0, -4.0]]))
    np.testing.assert_allclose(got, [3.0, 3.0, 5.0, 1.0], rtol=1e-12)
    # constant data on a line is reproduced anywhere
    nb3 = np.array([[[x, 0.0] for x in (0.0, 5.0, 10.0, 15.0, 20.0)]])
    got = local_regression(nb3, np.ones((1, 5)), np.full((1, 5), 0.4), np.array([[10.0, 25.0]]))
    np.testing.assert_allclose(got, [1.0], rtol=1e-12)


def test_local_regression_equals_lstsq():
    rng = np.random.default_rng(5)
    cases = []
    for _ in range(40):  # full rank
        k = int(rng.integers(3, 11))
        cases.append(rng.uniform(0, 1, (k, 2)) * [105, 50])
    for _ in range(15):  # collinear
        k = int(rng.integers(2, 11))
        p0, v = rng.uniform(0, 100, 2), rng.normal(size=2)
        cases.append(p0 + np.outer(rng.uniform(-10, 10, k), v))
    cases.append(np.array([[20.0, 30.0]] * 6))  # all one point
    cases.append(np.array([[20.0, 30.0]] * 3 + [[25.0, 30.0]] * 3))
    for nb in cases:
        k = len(nb)
        q = rng.uniform(0, 1000, k)
        x = nb.mean(axis=0) + rng.normal(0, 5, 2)
        w = gaussian_weights(np.sqrt(np.sum(np.square(nb - x), axis=1)), 10.0)
        pad = 10 - k + 2
        nbs = np.concatenate([nb, np.full((pad, 2), 77.0)])[None]
        qs = np.concatenate([q, np.full(pad, 5e3)])[None]
        ws = np.concatenate([w, np.zeros(pad)])[None]
        got = local_regression(nbs, qs, ws, x[None])[0]
        ref = lstsq_lwr(nb, q, w, x)
        assert got == pytest.approx(ref, rel=1e-8, abs=1e-8 * np.abs(q).max()), nb


# ----------------------------------------------------------------------------------------------
# Algorithm 1: predictions.


def test_local_regression_equals_lstsq_4d_and_far_clusters():
    rng = np.random.default_rng(9)
    for dim, centre, spread in [(4, 0.0, 3.0), (2, 100.0, 1.0), (2, 50.0, 0.05)]:
        for j in range(20):
            k = int(rng.integers(3, 11))
            nb = centre + rng.normal(0, spread, (k, dim))
            if j % 5 == 0:
                nb[:, 0] = nb[0, 0]  # rank-deficient
            q = rng.uniform(0, 1000, k)
            x = nb.mean(axis=0) + rng.normal(0, spread, dim)
            w = gaussian_weights(np.sqrt(np.sum(np.square(nb - x), axis=1)), 2 * spread)
            got = local_regression(nb[None], q[None], w[None], x[None])[0]
            assert got == pytest.approx(lstsq_lwr(nb, q, w, x), rel=1e-7, abs=1e-6), (dim, j)


def test_predict_unknown_with_too_few_neighbours():
    samples = [((0.0, 0.0), 0, 5.0), ((1.0, 0.0), 0, 5.0), ((0.0, 1.0), 0, 5.0),
               ((50.0, 0.0), 0, 5.0), ((1.0, 1.0), 1, 5.0)]
    qf = qf_with(samples, 2, 2, k_min=4, q_default=-3.0)
    pred = qf.predict([[0.3, 0.3]], [0])
    assert not pred.known[0] and pred.q[0] == -3.0
    assert np.all(pred.neighbours[0] == -1) and np.all(pred.weights[0] == 0)
    qf.add((0.5, 0.5), 0, 5.0)
    pred = qf.predict([[0.3, 0.3]], [0])
    assert pred.known[0] and pred.q[0] == pytest.approx(5.0)
    assert sorted(pred.neighbours[0][pred.neighbours[0] >= 0].tolist()) == [0, 1, 2, 5]


def test_predict_unknown_outside_hull():
    samples = [((float(x), float(y)), 0, 7.0) for x in range(3) for y in range(3)]
    qf = qf_with(samples, 1, 2, k_min=5, d_max=30.0, q_default=1.5)
    pred = qf.predict([[1.0, 1.0], [8.0, 8.0], [1.0, 6.0]], [0, 0, 0])
    assert pred.known.tolist() == [True, False, False]
    assert pred.q[0] == pytest.approx(7.0) and pred.q[1] == 1.5 and pred.q[2] == 1.5
    assert np.all(pred.neighbours[1:] == -1) and np.all(pred.weights[1:] == 0)


@pytest.mark.parametrize("method", ["wa", "lwr"])
@pytest.mark.parametrize("hull", ["intercept", "origin", "none"])
def test_predict_equals_independent_pipeline(method, hull):
    """The whole of Algorithm 1 against brute force + pinv hull + WA/lstsq, incl. lattices."""
    rng = np.random.default_rng(len(method) + len(hull))
    p = HedgerParams(method=method, hull=hull)
    n = 1200
    cont = rng.uniform(0, 1, (n // 2, 2)) * [105, 50]
    latt = rng.integers(0, 21, (n // 2, 2)) * 5.0 + rng.integers(0, 3, (n // 2, 1)) * [2.0, 0.0]
    states = np.vstack([cont, latt])
    perm = rng.permutation(n)
    states = states[perm]
    actions = rng.integers(4, size=n)
    values = rng.uniform(0, 1000, n)
    qf = QFunction(4, 2, p)
    for s, a, v in zip(states, actions, values, strict=True):
        qf.add(s, int(a), float(v))
    qs = np.vstack([rng.uniform(-0.1, 1.1, (150, 2)) * [105, 50],
                    rng.integers(0, 21, (100, 2)) * 5.0, states[:50] + 0.0])
    qa = rng.integers(4, size=len(qs))
    pred = qf.predict(qs, qa)
    ref = brute_neighbours(states, actions, qs, qa, p.k_max, p.d_max)
    n_known = 0
    for row, (r_idx, r_d) in enumerate(ref):
        x = qs[row]
        known = len(r_idx) >= p.k_min
        boundary = False
        if known and hull != "none":
            form, lev = pinv_hull(states[r_idx], x, hull == "intercept")
            boundary = abs(form - lev) <= 1e-7 * lev
            known = form <= lev
        if boundary:
            continue
        assert pred.known[row] == known, (row, x)
        if not known:
            assert pred.q[row] == p.q_default
            continue
        n_known += 1
        w = np.exp(-np.square(r_d / p.h))
        got_i = pred.neighbours[row][pred.neighbours[row] >= 0]
        np.testing.assert_allclose(np.sort(pred.weights[row][pred.neighbours[row] >= 0]),
                                   np.sort(w), rtol=1e-12)
        if method == "wa":
            q_ref = np.sum(w * values[r_idx]) / np.sum(w)
        else:
            q_ref = lstsq_lwr(states[r_idx], values[r_idx], w, x)
        # neighbours may differ only by ties at equal distance; then compare the value
        # computed from the returned set
        if set(got_i.tolist()) != set(r_idx.tolist()):
            r_idx = got_i
            w = pred.weights[row][pred.neighbours[row] >= 0]
            q_ref = (np.sum(w * values[r_idx]) / np.sum(w) if method == "wa"
                     else lstsq_lwr(states[r_idx], values[r_idx], w, x))
        assert pred.q[row] == pytest.approx(q_ref, rel=1e-9, abs=1e-7), row
    assert n_known > 100


def test_predict_all_matches_predict():
    rng = np.random.default_rng(3)
    qf = QFunction(4, 2, HedgerParams())
    for _ in range(500):
        qf.add(rng.uniform(0, 1, 2) * [105, 50], int(rng.integers(4)), float(rng.uniform(0, 9)))
    s = np.array([50.0, 25.0])
    np.testing.assert_array_equal(qf.predict_all(s), qf.predict(np.tile(s, (4, 1)),
                                                                np.arange(4)).q)
    some = qf.predict_all(s, [True, False, True, False])
    np.testing.assert_array_equal(some[[0, 2]], qf.predict_all(s)[[0, 2]])
    assert np.all(some[[1, 3]] == -np.inf)
    with pytest.raises(ValueError, match="available"):
        qf.predict_all(s, [False] * 4)


# ----------------------------------------------------------------------------------------------
# Algorithm 2: training.


def _train_example(**extra):
    # 2D, two actions; α = 0.5, γ = 0.9, k_min = k_max = 2, d_max = 5, h = 1, no hull, WA.
    # action 0: A = (0, 0) q 10   B = (1, 0) q 20   C = (4, 0) q 100
    # action 1: D = (10, 0) q 4   E = (10, 1) q 8
    samples = [((0.0, 0.0), 0, 10.0), ((1.0, 0.0), 0, 20.0), ((4.0, 0.0), 0, 100.0),
               ((10.0, 0.0), 1, 4.0), ((10.0, 1.0), 1, 8.0)]
    params = dict(alpha=0.5, gamma=0.9, k_min=2, k_max=2, d_max=5.0, h=1.0, hull="none")
    return qf_with(samples, 2, 2, **(params | extra))


def test_train_worked_example():
    qf = _train_example()
    e = math.exp(-1.0)
    # s = (0, 0), a = 0: neighbours A (d 0, w 1) and B (d 1, w e⁻¹); C is the third nearest.
    #   q_t = (10 + 20 e⁻¹) / (1 + e⁻¹) = 17.357589 / 1.367879 = 12.689414
    # s' = (10, 0): action 0 has nothing within 5 (C is 6 away) -> unknown, q_default = 0;
    #   action 1: D (d 0, w 1), E (d 1, w e⁻¹): (4 + 8 e⁻¹) / (1 + e⁻¹) = 5.075765
    #   q_next = max(0, 5.075765) = 5.075765
    # r = 1: q_new = q_t + 0.5 (1 + 0.9 · 5.075765 − q_t) = 12.689414 + 0.5 (5.568189 − 12.689414)
    #            = 9.128801
    # new sample 5 = ((0, 0), action 0, 9.128801);
    # A: 10 + 0.5 · 1 · (9.128801 − 10) = 9.564401
    # B: 20 + 0.5 · e⁻¹ · (9.128801 − 20) = 20 − 0.183940 · 10.871199 = 18.000355
    q_t = (10 + 20 * e) / (1 + e)
    q_next = (4 + 8 * e) / (1 + e)
    q_new = q_t + 0.5 * (1 + 0.9 * q_next - q_t)
    assert q_t == pytest.approx(12.689414, abs=1e-6)
    assert q_next == pytest.approx(5.075765, abs=1e-6)
    assert q_new == pytest.approx(9.128801, abs=1e-6)
    pred = qf.predict([[0.0, 0.0]], [0])
    assert pred.q[0] == pytest.approx(q_t, rel=1e-12)
    assert pred.neighbours[0].tolist() == [0, 1]
    np.testing.assert_allclose(pred.weights[0], [1.0, e], rtol=1e-12)
    np.testing.assert_allclose(qf.predict_all([10.0, 0.0]), [0.0, q_next], rtol=1e-12)

    got = qf.train([0.0, 0.0], 0, 1.0, [10.0, 0.0], 0.9)
    assert got == pytest.approx(q_new, rel=1e-12)
    assert len(qf) == 6
    np.testing.assert_array_equal(qf.states[5], [0.0, 0.0])
    assert qf.actions[5] == 0
    np.testing.assert_allclose(
        qf.values, [10 + 0.5 * (q_new - 10), 20 + 0.5 * e * (q_new - 20), 100, 4, 8, q_new],
        rtol=1e-12)
    np.testing.assert_allclose(qf.values[:2], [9.564401, 18.000355], atol=1e-6)
    np.testing.assert_array_equal(qf.counts(), [4, 2])


def test_train_terminal():
    qf = _train_example()
    e = math.exp(-1.0)
    # discount 0: q_new = q_t + 0.5 (r − q_t) with r = 1000, whatever s' is:
    # q_new = 12.689414 + 0.5 (1000 − 12.689414) = 506.344707
    q_t = (10 + 20 * e) / (1 + e)
    q_new = q_t + 0.5 * (1000 - q_t)
    assert q_new == pytest.approx(506.344707, abs=1e-6)
    got = qf.train([0.0, 0.0], 0, 1000.0, [10.0, 0.0], 0.0)
    assert got == pytest.approx(q_new, rel=1e-12)
    np.testing.assert_allclose(qf.values, [10 + 0.5 * (q_new - 10), 20 + 0.5 * e * (q_new - 20),
                                           100, 4, 8, q_new], rtol=1e-12)


def test_train_unknown_moves_nothing():
    qf = _train_example(q_default=2.0)
    # s = (30, 30): no neighbour at all; q_t = 2, s' = (30, 30) also unknown for both
    # actions: q_next = 2; q_new = 2 + 0.5 (0 + 0.9 · 2 − 2) = 1.9; nothing else moves.
    got = qf.train([30.0, 30.0], 1, 0.0, [30.0, 30.0], 0.9)
    assert got == pytest.approx(1.9, rel=1e-12)
    np.testing.assert_allclose(qf.values, [10, 20, 100, 4, 8, 1.9], rtol=1e-12)


def test_train_next_actions_restricts_the_max():
    qf = _train_example()
    e = math.exp(-1.0)
    q_t = (10 + 20 * e) / (1 + e)
    # only action 0 is available at s' (unknown there, 0): q_new = q_t + 0.5 (1 − q_t)
    got = qf.train([0.0, 0.0], 0, 1.0, [10.0, 0.0], 0.9, available=[True, False])
    assert got == pytest.approx(q_t + 0.5 * (1 - q_t), rel=1e-12)


# ----------------------------------------------------------------------------------------------
# Parameters.


@pytest.mark.parametrize("kwargs,needle", [
    (dict(k_min=6, k_max=5), "5"),
    (dict(k_min=0), "0"),
    (dict(h=0.0), "0.0"),
    (dict(h=-1.0), "-1.0"),
    (dict(alpha=1.5), "1.5"),
    (dict(alpha=-0.1), "-0.1"),
    (dict(gamma=1.01), "1.01"),
    (dict(gamma=-0.5), "-0.5"),
    (dict(d_max=0.0), "0.0"),
    (dict(method="knn"), "knn"),
    (dict(hull="box"), "box"),
])
def test_bad_parameters_raise(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        HedgerParams(**kwargs)


def test_bad_action_raises():
    qf = QFunction(2, 2)
    with pytest.raises(ValueError, match="5"):
        qf.add((0.0, 0.0), 5, 1.0)
    with pytest.raises(ValueError, match="-1"):
        qf.add((0.0, 0.0), -1, 1.0)
    with pytest.raises(ValueError):
        QFunction(0, 2)
    with pytest.raises(ValueError):
        QFunction(2, 0)


def test_train_next_state_equal_to_state_and_few_neighbours():
    # A blocked move: s' = s. Action 1 already holds one sample of value 50 at s (k_min = 1,
    # no hull, WA), action 0 one of value 10. The next value is predicted before the new sample
    # joins: q_next = max(10, 50) = 50, q_t = 50, q_new = 50 + 0.2 (0 + 0.9 * 50 - 50) = 49;
    # the neighbour (weight 1, distance 0) moves to 50 + 0.2 * 1 * (49 - 50) = 49.8.
    s = (10.0, 10.0)
    qf = qf_with([(s, 0, 10.0), (s, 1, 50.0)], 2, 2, k_min=1, hull="none")
    assert qf.train(s, 1, 0.0, s, 0.9) == pytest.approx(49.0)
    np.testing.assert_allclose(qf.values, [10.0, 49.8, 49.0])
    # with k_min = 3 the same sample is too few: the prediction is unknown (q_default 0), so
    # q_new = 0 + 0.2 (0 + 0.9 * 0 - 0) = 0 and the lone neighbour keeps its value
    qf = qf_with([(s, 0, 10.0), (s, 1, 50.0), (s, 1, 50.0)], 2, 2, k_min=3, hull="none")
    assert qf.train(s, 1, 0.0, s, 0.9) == pytest.approx(0.0)
    np.testing.assert_allclose(qf.values, [10.0, 50.0, 50.0, 0.0])


NAN, INF = float("nan"), float("inf")



@pytest.mark.parametrize("kwargs,field,shown", [
    (dict(alpha=NAN), "alpha", "nan"), (dict(alpha=INF), "alpha", "inf"),
    (dict(alpha="0.2"), "alpha", "'0.2'"), (dict(gamma=NAN), "gamma", "nan"),
    (dict(gamma=-INF), "gamma", "-inf"), (dict(gamma=True), "gamma", "True"),
    (dict(k_min=NAN), "k_min", "nan"), (dict(k_min=2.5), "k_min", "2.5"),
    (dict(k_min=True), "k_min", "True"), (dict(k_min="5"), "k_min", "'5'"),
    (dict(k_min=INF), "k_min", "inf"), (dict(k_max=NAN), "k_max", "nan"),
    (dict(k_max=10.5), "k_max", "10.5"), (dict(k_max=4), "k_max", "4"),
    (dict(d_max=NAN), "d_max", "nan"), (dict(d_max=INF), "d_max", "inf"),
    (dict(h=NAN), "h", "nan"), (dict(h=INF), "h", "inf"),
    (dict(q_default=INF), "q_default", "inf"), (dict(q_default=-INF), "q_default", "-inf"),
    (dict(q_default=NAN), "q_default", "nan"), (dict(q_default=None), "q_default", "None"),
    (dict(lwr_ridge=NAN), "lwr_ridge", "nan"), (dict(lwr_ridge=INF), "lwr_ridge", "inf"),
    (dict(lwr_ridge=-1e-3), "lwr_ridge", "-0.001"), (dict(method=None), "method", "None"),
    (dict(hull=0), "hull", "0"), (dict(lwr_fit="svd"), "lwr_fit", "'svd'"),
])
def test_hedger_params_check_every_field(kwargs, field, shown, raises_naming):
    with raises_naming("HedgerParams", field, shown):
        HedgerParams(**kwargs)


def test_hedger_params_accept_numpy_numbers_and_their_bounds():
    HedgerParams(alpha=np.float64(0.0), gamma=1, k_min=np.int64(1), k_max=np.int64(1),
                 lwr_ridge=0.0, q_default=-1e9)
