"""The compiled kernels (hrl/core/kernels.py) against the numpy reference (hrl/core/hedger.py).

Random data over several state dimensions, sample counts and parameter settings, with exact
ties (repeated lattice states), collinear and identical neighbourhoods, and far-from-origin
clusters. Where the maths is well conditioned the two paths agree to 1e-12 (relative); where it
is not (rank-deficient neighbourhoods) they must still take the same rank decision.
"""

from __future__ import annotations

import os
import zlib

import numpy as np
import pytest

from hrl.core import hedger as H
from hrl.core import kernels as K
from hrl.core import reference as R
from hrl.core.hedger import HedgerParams, QFunction


def seed_of(*case) -> int:
    """A generator seed fixed by the test case (``hash`` of strings changes per process)."""
    return zlib.crc32(repr(case).encode())


def random_states(rng, n, dim, kind):
    scale = np.array([105.0, 50.0, 20.0, 20.0, 10.0])[:dim]
    if kind == "continuous":
        return rng.uniform(0, 1, (n, dim)) * scale
    if kind == "lattice":  # repeated states: exact ties everywhere
        return rng.integers(0, 8, (n, dim)) * 5.0
    # runs on lattices with different continuous offsets, as the 2D experiments make them
    offsets = rng.uniform(0, 5, (max(1, n // 40), dim))
    return (offsets[rng.integers(len(offsets), size=n)]
            + rng.integers(0, 10, (n, dim)) * 5.0)


def pair(n_actions, dim, **params):
    p = HedgerParams(**params)
    return QFunction(n_actions, dim, p), QFunction(n_actions, dim, p, compiled=False)


# ----------------------------------------------------------------------------------------------
# The index.


@pytest.mark.parametrize("dim", [1, 2, 4])
@pytest.mark.parametrize("kind", ["continuous", "lattice", "offset-lattices"])
@pytest.mark.parametrize("k_max,d_max", [(10, 30.0), (3, 6.0), (25, 100.0)])
def test_search_equals_brute_force(dim, kind, k_max, d_max):
    rng = np.random.default_rng(seed_of(dim, kind, k_max))
    n_actions, n = 3, 2000
    states = random_states(rng, n, dim, kind)
    actions = rng.integers(n_actions, size=n)
    qf = QFunction(n_actions, dim, HedgerParams(k_min=1, k_max=k_max, d_max=d_max))
    checks = {1, 16, 17, 40, 300, n}
    for i in range(n):
        qf.add(states[i], int(actions[i]), 0.0)
        if i + 1 not in checks:
            continue
        queries = np.vstack([random_states(rng, 30, dim, kind) + rng.choice([0.0, 2.5], (30, 1)),
                             states[rng.integers(i + 1, size=10)]])
        q_actions = rng.integers(n_actions, size=len(queries))
        idx, dist = qf.neighbours(queries, q_actions)
        for row, (x, a) in enumerate(zip(queries, q_actions, strict=True)):
            own = np.flatnonzero(actions[: i + 1] == a)
            found, d = R.nearest(states[own], x, k_max, d_max)
            m = len(found)
            np.testing.assert_array_equal(idx[row, :m], own[found])  # ties: the lower index
            np.testing.assert_array_equal(dist[row, :m], d)
            assert np.all(idx[row, m:] == -1) and np.all(np.isinf(dist[row, m:]))


def test_search_identical_states_beyond_a_leaf():
    # 5 leaves' worth of one state cannot split; a different state then splits them off, and
    # the tie among the identical ones still goes to the lowest indices
    qf = QFunction(1, 2, HedgerParams(k_min=1))
    for _ in range(5 * K.LEAF_SIZE):
        qf.add((10.0, 10.0), 0, 1.0)
    qf.add((12.0, 10.0), 0, 2.0)
    for i in range(200):
        qf.add((float(i % 17), 30.0 + i % 13), 0, 0.0)
    idx, dist = qf.neighbours([[11.0, 10.0], [10.0, 10.0]], [0, 0])
    assert idx[0].tolist() == list(range(10))  # all at distance 1, the earliest ten
    assert 5 * K.LEAF_SIZE not in idx[0]  # (12, 10) is also at distance 1 but comes later
    np.testing.assert_array_equal(dist[0], 1.0)
    assert idx[1].tolist() == list(range(10)) and np.all(dist[1] == 0.0)


def test_samples_of_an_added_action():
    qf = QFunction(2, 4, HedgerParams(k_min=1))
    rng = np.random.default_rng(0)
    for _ in range(100):
        qf.add(rng.uniform(0, 10, 4), int(rng.integers(2)), 1.0)
    a = qf.add_action()
    assert a == 2 and qf.neighbours([np.zeros(4)], [2])[0][0, 0] == -1
    i = qf.add(np.ones(4), 2, 7.0)
    assert qf.neighbours([np.zeros(4)], [2])[0][0].tolist() == [i] + [-1] * 9
    assert qf.counts()[2] == 1


# ----------------------------------------------------------------------------------------------
# The maths of one neighbourhood.


def neighbourhoods(rng, dim):
    """(rows, query) cases: full rank, collinear, identical, far from the origin, tiny spread."""
    out = []
    for _ in range(40):
        k = int(rng.integers(dim + 2, 11))
        rows = rng.uniform(0, 1, (k, dim)) * 30 + rng.uniform(0, 80)
        out.append((rows, rows.mean(0) + rng.normal(size=dim) * rng.choice([0.1, 3.0, 20.0])))
    for _ in range(10):
        k = int(rng.integers(3, 11))
        p0, v = rng.uniform(0, 50, dim), rng.normal(size=dim)
        rows = p0 + np.outer(rng.integers(-4, 5, k) * 5.0, v)
        out.append((rows, p0 + rng.choice([0.0, 1.0]) * rng.normal(size=dim)))
    out.append((np.full((6, dim), 40.0), np.full(dim, 40.0)))
    out.append((np.full((6, dim), 40.0), np.full(dim, 45.0)))
    out.append((np.array([[40.0] * dim] * 3 + [[45.0] * dim] * 3), np.full(dim, 42.5)))
    return out


@pytest.mark.parametrize("dim", [1, 2, 3, 4])
@pytest.mark.parametrize("intercept", [True, False])
def test_hull_equals_reference(dim, intercept):
    rng = np.random.default_rng(dim + 10 * intercept)
    for rows, x in neighbourhoods(rng, dim):
        ref = R.hull_inside(rows[None], np.ones((1, len(rows)), bool), x[None], intercept)[0]
        got = K.hull_inside(rows, x, intercept, R.RANK_RTOL, R.HULL_RTOL)
        assert got == ref, (rows, x)


@pytest.mark.parametrize("dim", [1, 2, 3, 4])
@pytest.mark.parametrize("fit", H.LWR_FITS)
def test_local_regression_equals_reference(dim, fit):
    rng = np.random.default_rng(dim)
    code = H.LWR_FITS.index(fit)
    for rows, x in neighbourhoods(rng, dim):
        values = rng.uniform(0, 1000, len(rows))
        w = R.gaussian_weights(np.sqrt(((rows - x) ** 2).sum(1)), 10.0) + 1e-3
        ref = R.local_regression(rows[None], values[None], w[None], x[None], fit, 0.01)[0]
        got = K.local_regression(rows, values, w, x, R.RANK_RTOL, code, 0.01)
        # lstsq works in field coordinates, where a fit far from the origin loses digits
        assert got == pytest.approx(ref, rel=1e-12 if fit != "lstsq" else 1e-9, abs=1e-9), (
            rows, x)


def test_lwr_fits_by_hand():
    # query at 0, neighbours at 1 and 3 with values 1 and 3 (q = c), weights 1: c̄ = q̄ = 2,
    # S = 2, r = 2, so β = 2 / (2 + λ) and the prediction is 2 − 2β: 0 exactly (the line through
    # both) without a ridge, 1 with λ = 2; lstsq fits the same line: 0.
    rows, values, w, x = np.array([[1.0], [3.0]]), np.array([1.0, 3.0]), np.ones(2), np.zeros(1)
    for fit, ridge, want in (("minnorm", 0.0, 0.0), ("ridge", 2.0, 1.0), ("lstsq", 0.0, 0.0)):
        got = K.local_regression(rows, values, w, x, R.RANK_RTOL, H.LWR_FITS.index(fit), ridge)
        assert got == pytest.approx(want, abs=1e-12), fit
        ref = R.local_regression(rows[None], values[None], w[None], x[None], fit, ridge)[0]
        assert ref == pytest.approx(want, abs=1e-12), fit
    # identical states: lstsq's joint minimum norm is not the weighted mean (it spreads the fit
    # over slope and intercept in field coordinates), the other two are
    rows = np.full((3, 1), 10.0)
    values, w = np.array([2.0, 2.0, 2.0]), np.ones(3)
    lstsq = K.local_regression(rows, values, w, np.array([20.0]), R.RANK_RTOL, H.LWR_FITS.index(
        "lstsq"), 0.0)
    # min |β|² with 10 β₁ + β₀ = 2: β = (2/101)(10, 1), so at x = 20 the fit is 2 · 201 / 101
    assert lstsq == pytest.approx(2.0 * 201.0 / 101.0, rel=1e-12)


def test_local_regression_of_identical_states_is_their_weighted_mean():
    # S = 0 exactly; in floating point its rounding noise (~1e-31) must not pass for a slope:
    # the fit is the weighted mean, (1·3 + 3·7) / 4 = 6.
    rows = np.full((4, 2), [81.00442996436777, 0.991648870983596])
    values, w = np.array([3.0, 7.0, 7.0, 7.0]), np.array([0.5, 0.5, 0.5, 0.5])
    x = np.array([81.00442996436777, 5.991648870983596])
    assert K.local_regression(rows, values, w, x, R.RANK_RTOL) == pytest.approx(6.0, rel=1e-14)
    assert R.local_regression(rows[None], values[None], w[None], x[None])[0] == pytest.approx(
        6.0, rel=1e-14)


@pytest.mark.parametrize("p", [1, 2, 3, 5])
def test_symmetric_eig_equals_lapack(p):
    rng = np.random.default_rng(p)
    for rank in range(1, p + 1):
        a = rng.normal(size=(p, rank)) * rng.uniform(0.1, 100)
        g = a @ a.T
        lam, vec = K.symmetric_eig(g)
        np.testing.assert_allclose(np.sort(lam), np.linalg.eigvalsh(g), rtol=1e-12,
                                   atol=1e-12 * np.abs(g).max())
        np.testing.assert_allclose(vec @ np.diag(lam) @ vec.T, g, atol=1e-12 * np.abs(g).max())
        np.testing.assert_allclose(vec.T @ vec, np.eye(p), atol=1e-13)


# ----------------------------------------------------------------------------------------------
# Algorithms 1 and 2, whole.


@pytest.mark.parametrize("dim", [2, 4])
@pytest.mark.parametrize("method", ["wa", "lwr", "lwr-lstsq", "lwr-ridge"])
@pytest.mark.parametrize("hull", ["intercept", "origin", "none"])
@pytest.mark.parametrize("kind", ["continuous", "offset-lattices"])
def test_predict_equals_reference(dim, method, hull, kind):
    rng = np.random.default_rng(seed_of(dim, method, hull, kind))
    method, _, fit = method.partition("-")
    fast, ref = pair(4, dim, method=method, hull=hull, d_max=30.0 if dim == 2 else 12.0,
                     lwr_fit=fit or "minnorm")
    states = random_states(rng, 1500, dim, kind)
    for s in states:
        a, v = int(rng.integers(4)), float(rng.uniform(0, 1000))
        fast.add(s, a, v)
        ref.add(s, a, v)
    queries = np.vstack([random_states(rng, 150, dim, kind) + rng.normal(size=(150, dim)),
                         states[:50]])
    q_actions = rng.integers(4, size=len(queries))
    got, want = fast.predict(queries, q_actions), ref.predict(queries, q_actions)
    np.testing.assert_array_equal(got.known, want.known)
    assert got.known.sum() > 20
    np.testing.assert_array_equal(got.neighbours, want.neighbours)
    np.testing.assert_allclose(got.weights, want.weights, rtol=1e-12, atol=0)
    rtol = np.full(len(queries), 1e-12 if fit != "lstsq" else 1e-9)
    if (method, hull) == ("lwr", "none"):
        # without the hull test LWR also extrapolates far beyond its neighbours (-2.5e6 from
        # values in [0, 1000)), where rounding is amplified by the distance (to ~1e-8)
        inside = np.array([K.hull_inside(ref.states[i[i >= 0]], x, True, R.RANK_RTOL,
                                         R.HULL_RTOL) if k else True
                           for i, x, k in zip(want.neighbours, queries, want.known, strict=True)])
        rtol[~inside] = 1e-6
    np.testing.assert_array_less(np.abs(got.q - want.q), rtol * np.abs(want.q) + 1e-9)


@pytest.mark.parametrize("method", ["wa", "lwr"])
@pytest.mark.parametrize("dim", [2, 4])
def test_training_equals_reference(method, dim):
    """Hundreds of Algorithm-2 updates, single and batched, on 5 m moves as the world makes."""
    rng = np.random.default_rng(len(method) + dim)
    fast, ref = pair(4, dim, method=method)
    moves = np.vstack([np.eye(dim), -np.eye(dim)]) * 5.0
    s = rng.uniform(0, 1, dim) * 40
    batch = []
    for i in range(300):  # some 300 samples: nearly twenty leaves of the index
        nxt = s + moves[rng.integers(len(moves))]
        a, r = int(rng.integers(4)), float(rng.random() < 0.05) * 1000.0
        d = 0.0 if r else 0.99
        if i % 3:
            assert fast.train(s, a, r, nxt, d) == pytest.approx(ref.train(s, a, r, nxt, d),
                                                                 rel=1e-12, abs=1e-9)
        else:
            batch.append((s, a, r, nxt, d))
        if len(batch) == 20:
            cols = [np.array(c) for c in zip(*batch, strict=True)]
            np.testing.assert_allclose(fast.train_batch(*cols), ref.train_batch(*cols),
                                       rtol=1e-12, atol=1e-9)
            batch = []
        s = nxt if rng.random() < 0.9 else rng.uniform(0, 1, dim) * 40
    assert len(fast) == len(ref) > 250
    np.testing.assert_allclose(fast.values, ref.values, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(fast.actions, ref.actions)


def test_bad_input_names_the_value():
    qf = QFunction(2, 2)
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        qf.add([1.0, 2.0, 3.0], 0, 1.0)
    with pytest.raises(ValueError, match="0..1, got 5"):
        qf.predict([[0.0, 0.0]], [5])
    with pytest.raises(ValueError, match="discount must be in"):
        qf.train([0.0, 0.0], 0, 1.0, [1.0, 0.0], 1.5)
    with pytest.raises(ValueError, match="2 states but 1 actions"):
        qf.predict([[0.0, 0.0], [1.0, 1.0]], [0])


def test_numba_compiles_without_intels_svml_and_refuses_a_numba_with_it():
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_DISABLE_INTEL_SVML": "0"}
    said = subprocess.run([sys.executable, "-c", "import hrl.core.kernels, numba; "
                           "print(numba.config.DISABLE_INTEL_SVML)"],
                          env=env, capture_output=True, text=True, check=True)
    assert said.stdout.strip() == "1"
    # a numba imported first with SVML on (as icc_rt would switch it on): refused, saying why
    refused = subprocess.run([sys.executable, "-c", "import numba; numba.config.USING_SVML = True; "
                              "import hrl.core.kernels"], env=env, capture_output=True, text=True)
    assert refused.returncode == 1
    assert "ImportError: numba was imported before hrl with Intel's SVML switched on" \
        in refused.stderr
