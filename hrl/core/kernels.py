"""HEDGER's hot path, compiled with numba: the sample index, Algorithm 1 and Algorithm 2.

Everything here computes what the pure numpy functions of :mod:`hrl.core.reference` compute
(:func:`~hrl.core.reference.nearest`, :func:`~hrl.core.reference.hull_inside`,
:func:`~hrl.core.reference.weighted_average`, :func:`~hrl.core.reference.local_regression`),
one query at a time and without the overhead of small numpy calls;
``tests/core/test_kernels.py`` checks that the two agree. :class:`hrl.core.hedger.QFunction`
owns the arrays and calls these kernels.

**The index.** Each action's samples sit in their own bucket kd-tree that grows with every
insert, as the thesis's kd-tree does: an insert walks down to a leaf and joins its bucket; a
bucket of more than :data:`LEAF_SIZE` samples splits at the median of its widest coordinate. A
bucket of identical states (repeated lattice states) cannot split; it grows as a chain of
blocks, splits as soon as a different state joins it, and is otherwise read only as far as its
first k_max samples (the rest tie with them and come later). A leaf keeps copies of its
samples' states in its blocks, so that a search reads them contiguously. The arrays (``tree``,
a tuple):

* ``nodes`` (node_cap, 9) int64: per node the split coordinate (-1 for a leaf), the two
  children, the leaf's size, the size at which it tries a split again, the block's fill, the
  next block of the chain, the chain's last block, and whether the leaf holds one state only;
* ``splits`` (node_cap,): split values (a sample goes left iff its coordinate <= split);
* ``leaf_points`` (node_cap, LEAF_SIZE, d) and ``leaf_samples`` (node_cap, LEAF_SIZE): each
  block's states and sample indices;
* ``roots`` (n_actions,): each action's root; ``counts``: samples, nodes, deepest leaf.

Samples themselves are ``points`` (cap, d), ``values`` (cap,) and ``actions`` (cap,), numbered
in the order they are stored. Every insert needs room for one sample and three nodes.

**The search rule** is brute force's: the at most k_max samples of the action with
d = sqrt(Σ_j (s_j − x_j)²) <= d_max, by (d, index). Subtrees are pruned only where their
distance bound exceeds the current k-th squared distance by more than rounding, so that a
sample whose rounded distance ties the k-th is always seen.

**The pseudo-inverses** of eqs. 2.15–2.20 and of the LWR normal equations: where a small
symmetric matrix G is well conditioned, tr(G) · tr(G⁻¹) < ``0.5 / RANK_RTOL`` (a bound on its
condition number, so that every eigenvalue is above twice ``RANK_RTOL`` times the largest and the
pseudo-inverse is the inverse), it is solved by Cholesky; otherwise (rank-deficient
neighbourhoods: collinear lattice states) by cyclic Jacobi rotations, with eigenvalues at or
below ``RANK_RTOL`` times the largest (for LWR: times the trace of the whole design's Gram
matrix, if that is larger) taken as zero, as :mod:`hrl.core.reference` does.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import njit

from hrl.core import reference

if numba.config.USING_SVML:
    raise ImportError("numba was imported before hrl with Intel's SVML switched on, and SVML's "
                      "last bits differ from the C library's: import hrl before numba, or set "
                      "NUMBA_DISABLE_INTEL_SVML=1 in the environment")

#: Most samples in a leaf (and in each block of a chain) before it splits.
LEAF_SIZE = 16
#: Node fields in ``nodes``.
DIM, LEFT, RIGHT, SIZE, RETRY, FILL, NEXT, LAST, UNIFORM = range(9)
N_NODE_FIELDS = 9
#: Fields of ``counts``.
SAMPLES, NODES, DEPTH = range(3)
#: Fields of the parameter vector ``cfg``.
(ALPHA, K_MIN, K_MAX, D_MAX, H, Q_DEFAULT, METHOD, HULL, RANK_RTOL, HULL_RTOL, LWR_FIT,
 LWR_RIDGE) = range(12)
N_CFG = 12
#: Codes of ``cfg[METHOD]`` and ``cfg[HULL]`` (the order of hedger.METHODS and hedger.HULLS).
WA, LWR = 0, 1
INTERCEPT, ORIGIN, NO_HULL = 0, 1, 2
MINNORM, LSTSQ, RIDGE = 0, 1, 2  # the order of hedger.LWR_FITS
#: A subtree is skipped when its squared distance bound exceeds the k-th squared distance by
#: more than this relative margin: two squared distances closer than that may round to one
#: distance, and then the lower index must win.
PRUNE_SLACK = 1e-12
#: New nodes an insert may need (a block for its chain, two leaves for a split).
NODES_PER_INSERT = 3


# ----------------------------------------------------------------------------------------------
# The index.


@njit(cache=True)
def new_node(tree):
    """Appends an empty leaf (or block) and returns its id; the caller ensures the capacity."""
    nodes, splits, _, _, _, counts = tree
    i = counts[NODES]
    nodes[i, DIM] = -1
    nodes[i, LEFT] = -1
    nodes[i, RIGHT] = -1
    nodes[i, SIZE] = 0
    nodes[i, RETRY] = LEAF_SIZE + 1
    nodes[i, UNIFORM] = 0
    nodes[i, FILL] = 0
    nodes[i, NEXT] = -1
    nodes[i, LAST] = i
    splits[i] = 0.0
    counts[NODES] = i + 1
    return i


@njit(cache=True)
def _append(tree, leaf, sample, point, spare, n_spare):
    """Appends a sample to a leaf's chain; a full chain takes a spare block or a new node.

    Returns how many spare blocks are left.
    """
    nodes, _, leaf_points, leaf_samples, _, _ = tree
    block = nodes[leaf, LAST]
    if nodes[block, FILL] == LEAF_SIZE:
        if n_spare > 0:
            n_spare -= 1
            extra = spare[n_spare]
            nodes[extra, FILL] = 0
            nodes[extra, NEXT] = -1
        else:
            extra = new_node(tree)
        nodes[block, NEXT] = extra
        nodes[leaf, LAST] = extra
        block = extra
    f = nodes[block, FILL]
    leaf_points[block, f] = point
    leaf_samples[block, f] = sample
    nodes[block, FILL] = f + 1
    nodes[leaf, SIZE] += 1
    return n_spare


@njit(cache=True)
def _split(tree, leaf, points, depth):
    """Splits a leaf at the median of its widest coordinate, if its states have any spread.

    The chain's blocks are handed on to the two new leaves, so a split needs two new nodes.
    """
    nodes, splits, _, leaf_samples, _, counts = tree
    size = nodes[leaf, SIZE]
    members = np.empty(size, dtype=np.int64)
    spare = np.empty(size // LEAF_SIZE + 1, dtype=np.int64)
    n_spare, j, block = 0, 0, leaf
    while block >= 0:
        for f in range(nodes[block, FILL]):
            members[j] = leaf_samples[block, f]
            j += 1
        if block != leaf:
            spare[n_spare] = block
            n_spare += 1
        block = nodes[block, NEXT]
    dim, spread = -1, 0.0
    for c in range(points.shape[1]):
        lo = hi = points[members[0], c]
        for j in range(1, size):
            v = points[members[j], c]
            lo = min(lo, v)
            hi = max(hi, v)
        if hi - lo > spread:
            dim, spread = c, hi - lo
    if dim < 0:  # identical states: try again when the leaf has doubled or a new state comes
        nodes[leaf, RETRY] = 2 * size
        nodes[leaf, UNIFORM] = 1
        return
    coords = np.sort(points[members, dim])
    split = coords[(size - 1) // 2]
    if split == coords[size - 1]:  # the upper half is one value: split just below it
        j = size - 1
        while coords[j] == split:
            j -= 1
        split = coords[j]
    left, right = new_node(tree), new_node(tree)
    for j in range(size):
        s = members[j]
        child = left if points[s, dim] <= split else right
        n_spare = _append(tree, child, s, points[s], spare, n_spare)
    nodes[leaf, DIM] = dim
    nodes[leaf, LEFT] = left
    nodes[leaf, RIGHT] = right
    nodes[leaf, SIZE] = 0
    nodes[leaf, FILL] = 0
    nodes[leaf, NEXT] = -1
    nodes[leaf, UNIFORM] = 0
    splits[leaf] = split
    counts[DEPTH] = max(counts[DEPTH], depth + 1)


@njit(cache=True)
def insert(state, action, value, points, values, actions, tree):
    """Stores a sample and indexes it; returns its index."""
    nodes, splits, _, _, roots, counts = tree
    i = counts[SAMPLES]
    points[i] = state
    values[i] = value
    actions[i] = action
    node, depth = roots[action], 0
    while nodes[node, DIM] >= 0:
        node = nodes[node, LEFT] if state[nodes[node, DIM]] <= splits[node] else nodes[node, RIGHT]
        depth += 1
    if nodes[node, UNIFORM] and not (state == tree[2][node, 0]).all():
        nodes[node, UNIFORM] = 0  # no longer all one state: split at once
        nodes[node, RETRY] = 0
    _append(tree, node, i, state, np.empty(0, dtype=np.int64), 0)
    counts[SAMPLES] = i + 1
    if nodes[node, SIZE] >= nodes[node, RETRY]:
        _split(tree, node, points, depth)
    return i


@njit(cache=True)
def search(x, action, k_max, d_max, tree, out_idx, out_dist):
    """The at most ``k_max`` nearest samples of ``action`` within ``d_max`` of ``x``.

    Writes them into ``out_idx``/``out_dist`` by (distance, index), pads with -1 and inf, and
    returns how many were found.
    """
    nodes, splits, leaf_points, leaf_samples, roots, counts = tree
    for j in range(k_max):
        out_idx[j] = -1
        out_dist[j] = np.inf
    n_found = 0
    best_sq = np.empty(k_max)
    limit = d_max * d_max * (1.0 + 1e-9)  # the squared bound until k_max are found
    # pending subtrees, each with the query's offset from its cell along every coordinate
    # and the squared distance bound that these give (Arya and Mount's incremental bound)
    d = len(x)
    stack = np.empty(counts[DEPTH] + 2, dtype=np.int64)
    bound = np.empty(counts[DEPTH] + 2)
    offset = np.zeros((counts[DEPTH] + 2, d))
    stack[0], bound[0], top = roots[action], 0.0, 1
    while top > 0:
        top -= 1
        node = stack[top]
        if bound[top] > limit:
            continue
        dim = nodes[node, DIM]
        if dim >= 0:
            diff = x[dim] - splits[node]
            near, far = nodes[node, LEFT], nodes[node, RIGHT]
            if diff > 0.0:
                near, far = far, near
            offset[top + 1] = offset[top]  # the near cell: as its parent
            stack[top + 1], bound[top + 1] = near, bound[top]
            offset[top, dim] = abs(diff)  # the far cell lies beyond the split
            total = 0.0
            for c in range(d):
                total += offset[top, c] * offset[top, c]
            stack[top], bound[top] = far, total
            top += 2
            continue
        # a leaf's samples run in index order, so of a leaf of identical states only the
        # first k_max can be among the nearest: the rest tie with them and come later
        budget = k_max if nodes[node, UNIFORM] else nodes[node, SIZE]
        block = node
        while block >= 0 and budget > 0:
            for f in range(min(nodes[block, FILL], budget)):
                sq = 0.0
                for c in range(d):
                    t = leaf_points[block, f, c] - x[c]
                    sq += t * t
                if sq > limit:
                    continue
                dist = np.sqrt(sq)
                s = leaf_samples[block, f]
                if dist > d_max or (n_found == k_max and (
                        dist > out_dist[k_max - 1]
                        or (dist == out_dist[k_max - 1] and s > out_idx[k_max - 1]))):
                    continue
                j = min(n_found, k_max - 1)
                while j > 0 and (out_dist[j - 1] > dist
                                 or (out_dist[j - 1] == dist and out_idx[j - 1] > s)):
                    out_dist[j], out_idx[j], best_sq[j] = (out_dist[j - 1], out_idx[j - 1],
                                                           best_sq[j - 1])
                    j -= 1
                out_dist[j], out_idx[j], best_sq[j] = dist, s, sq
                n_found = min(n_found + 1, k_max)
                if n_found == k_max:
                    limit = best_sq[k_max - 1] * (1.0 + PRUNE_SLACK)
            budget -= nodes[block, FILL]
            block = nodes[block, NEXT]
    return n_found


# ----------------------------------------------------------------------------------------------
# The maths of one neighbourhood.


@njit(cache=True)
def symmetric_eig(a):
    """Eigenvalues and eigenvectors (columns) of a small symmetric matrix, by cyclic Jacobi."""
    p = a.shape[0]
    a = a.copy()
    v = np.eye(p)
    for _ in range(60):
        off, diag = 0.0, 0.0
        for i in range(p):
            diag += a[i, i] * a[i, i]
            for j in range(i + 1, p):
                off += a[i, j] * a[i, j]
        if off <= 1e-36 * diag or off == 0.0:
            break
        for i in range(p - 1):
            for j in range(i + 1, p):
                if a[i, j] == 0.0:
                    continue
                theta = (a[j, j] - a[i, i]) / (2.0 * a[i, j])
                if abs(theta) > 1e150:
                    t = 0.5 / theta
                else:
                    t = 1.0 / (abs(theta) + np.sqrt(theta * theta + 1.0))
                    if theta < 0.0:
                        t = -t
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                for k in range(p):  # A <- A J
                    aki, akj = a[k, i], a[k, j]
                    a[k, i] = c * aki - s * akj
                    a[k, j] = s * aki + c * akj
                for k in range(p):  # A <- Jᵀ A
                    aik, ajk = a[i, k], a[j, k]
                    a[i, k] = c * aik - s * ajk
                    a[j, k] = s * aik + c * ajk
                for k in range(p):  # V <- V J
                    vki, vkj = v[k, i], v[k, j]
                    v[k, i] = c * vki - s * vkj
                    v[k, j] = s * vki + c * vkj
    w = np.empty(p)
    for i in range(p):
        w[i] = a[i, i]
    return w, v


@njit(cache=True, inline="always")
def _cholesky(g, low):
    """Writes G's lower Cholesky factor into ``low``; False if a pivot is not positive."""
    p = g.shape[0]
    for j in range(p):
        s = g[j, j]
        for k in range(j):
            s -= low[j, k] * low[j, k]
        if not s > 0.0:
            return False
        low[j, j] = np.sqrt(s)
        for i in range(j + 1, p):
            t = g[i, j]
            for k in range(j):
                t -= low[i, k] * low[j, k]
            low[i, j] = t / low[j, j]
    return True


@njit(cache=True, inline="always")
def _solve_norm(low, v, y):
    """||L⁻¹v||² for a lower-triangular L, i.e. vᵀ(LLᵀ)⁻¹v; L⁻¹v is left in ``y``."""
    out = 0.0
    for i in range(len(v)):
        t = v[i]
        for k in range(i):
            t -= low[i, k] * y[k]
        y[i] = t / low[i, i]
        out += y[i] * y[i]
    return out


@njit(cache=True, inline="always")
def _well_conditioned_factor(g, rank_rtol, scale, low, e, y):
    """Writes G's Cholesky factor into ``low`` where no eigenvalue can be dropped.

    That is where tr(G⁻¹) · max(tr(G), scale) < 0.5 / rank_rtol: then every eigenvalue exceeds
    2 · rank_rtol · max(λ_max, scale), so the pseudo-inverse of :func:`_pinv_spectrum` is the
    inverse and a solve with the factor gives its numbers. Returns False otherwise. ``e``
    (zeros) and ``y`` are scratch vectors.
    """
    if not _cholesky(g, low):
        return False
    tr_g, tr_inv = 0.0, 0.0
    for c in range(g.shape[0]):
        tr_g += g[c, c]
        e[c] = 1.0
        tr_inv += _solve_norm(low, e, y)  # tr(G⁻¹) = Σ_c ||L⁻¹e_c||²
        e[c] = 0.0
    return tr_inv * max(tr_g, scale) < 0.5 / rank_rtol


@njit(cache=True)
def _pinv_spectrum(g, rank_rtol, scale):
    """G's eigenvectors and its pseudo-inverse's eigenvalues.

    Eigenvalues at or below ``rank_rtol · max(λ_max, scale)`` count as zero.
    """
    lam, vec = symmetric_eig(g)
    floor = rank_rtol * max(lam.max(), scale)
    inv = np.zeros(len(lam))
    for j in range(len(lam)):
        if lam[j] > floor:
            inv[j] = 1.0 / lam[j]
    return vec, inv


@njit(cache=True)
def _spectral_form(u, v, vec, inv):
    """uᵀ G⁺ v from G⁺'s spectrum."""
    out = 0.0
    for j in range(len(inv)):
        if inv[j] != 0.0:
            pu, pv = 0.0, 0.0
            for c in range(len(u)):
                pu += u[c] * vec[c, j]
                pv += v[c] * vec[c, j]
            out += pu * inv[j] * pv
    return out


@njit(cache=True)
def hull_inside(rows, x, intercept, rank_rtol, hull_rtol):
    """Cook's test (eq. 2.20) for one neighbourhood ``rows`` (n, d) and query ``x`` (d,).

    Inside iff x̃ᵀ(K̃ᵀK̃)⁺x̃ <= max_i v_ii (1 + hull_rtol), with K̃ = [K 1] and x̃ = [x 1] if
    ``intercept``, else K and x.
    """
    n, d = rows.shape
    p = d + 1 if intercept else d
    gram = np.zeros((p, p))
    for i in range(n):
        for a in range(d):
            for b in range(a, d):
                gram[a, b] += rows[i, a] * rows[i, b]
            if intercept:
                gram[a, d] += rows[i, a]
    if intercept:
        gram[d, d] = n
    for a in range(p):
        for b in range(a):
            gram[a, b] = gram[b, a]
    low, v, y = np.zeros((p, p)), np.ones(p), np.zeros(p)
    fast = _well_conditioned_factor(gram, rank_rtol, 0.0, low, np.zeros(p), y)
    if not fast:
        vec, inv = _pinv_spectrum(gram, rank_rtol, 0.0)
    lev_max, form = 0.0, 0.0
    for i in range(n + 1):
        for a in range(d):  # v: a row of K̃, or x̃ (its last entry stays 1)
            v[a] = rows[i, a] if i < n else x[a]
        form = _solve_norm(low, v, y) if fast else _spectral_form(v, v, vec, inv)
        if i < n:
            lev_max = max(lev_max, form)
    return form <= lev_max * (1.0 + hull_rtol)


@njit(cache=True)
def weighted_average(values, weights):
    """Eq. 2.26: Σ w_i q_i / Σ w_i."""
    num, den = 0.0, 0.0
    for i in range(len(values)):
        num += weights[i] * values[i]
        den += weights[i]
    return num / den


@njit(cache=True)
def _lstsq_fit(rows, values, weights, x):
    """``fit=LSTSQ``: the minimum-norm least-squares fit on [K 1] scaled by √w, at x."""
    n, d = rows.shape
    design = np.ones((n, d + 1))
    target = np.empty(n)
    for i in range(n):
        sw = np.sqrt(weights[i])
        for a in range(d):
            design[i, a] = rows[i, a] * sw
        design[i, d] = sw
        target[i] = values[i] * sw
    beta = np.linalg.lstsq(design, target, rcond=np.finfo(np.float64).eps * max(n, d + 1))[0]
    pred = beta[d]
    for a in range(d):
        pred += x[a] * beta[a]
    return pred


@njit(cache=True)
def local_regression(rows, values, weights, x, rank_rtol, fit=MINNORM, ridge=0.0):
    """LWR at ``x``: weighted least squares with a free intercept and minimum-norm slopes.

    With c_i = K_i − x, weighted means c̄ and q̄, S = Σ w_i (c_i − c̄)(c_i − c̄)ᵀ and
    β = S⁺ Σ w_i (c_i − c̄)(q_i − q̄), the prediction is q̄ − βᵀc̄ = q̄ − c̄ᵀS⁺r. S's
    eigenvalues at or below ``rank_rtol · Σ w_i (1 + |c_i|²)`` (the trace of the whole design's
    Gram matrix) count as zero. ``fit=LSTSQ`` and ``fit=RIDGE`` (S + ridge · I in place of S) are
    the ablations of :data:`hrl.core.hedger.LWR_FITS`.
    """
    if fit == LSTSQ:
        return _lstsq_fit(rows, values, weights, x)
    n, d = rows.shape
    total, design = 0.0, 0.0
    for i in range(n):
        total += weights[i]
        sq = 1.0
        for a in range(d):
            sq += (rows[i, a] - x[a]) ** 2
        design += weights[i] * sq
    c_mean = np.zeros(d)
    q_mean = 0.0
    for i in range(n):
        share = weights[i] / total
        q_mean += share * values[i]
        for a in range(d):
            c_mean[a] += share * (rows[i, a] - x[a])
    scatter = np.zeros((d, d))
    rhs = np.zeros(d)
    dc = np.empty(d)
    for i in range(n):
        for a in range(d):
            dc[a] = rows[i, a] - x[a] - c_mean[a]
        dq = values[i] - q_mean
        for a in range(d):
            rhs[a] += weights[i] * dc[a] * dq
            for b in range(a, d):
                scatter[a, b] += weights[i] * dc[a] * dc[b]
    for a in range(d):
        for b in range(a):
            scatter[a, b] = scatter[b, a]
        if fit == RIDGE:
            scatter[a, a] += ridge
    low, y, z = np.zeros((d, d)), np.zeros(d), np.zeros(d)
    if _well_conditioned_factor(scatter, rank_rtol, design, low, np.zeros(d), y):
        # c̄ᵀS⁻¹r = (L⁻¹c̄)·(L⁻¹r)
        _solve_norm(low, c_mean, y)
        _solve_norm(low, rhs, z)
        return q_mean - (y * z).sum()
    vec, inv = _pinv_spectrum(scatter, rank_rtol, design)
    return q_mean - _spectral_form(c_mean, rhs, vec, inv)


# ----------------------------------------------------------------------------------------------
# Algorithm 1 and Algorithm 2.


@njit(cache=True)
def predict(x, action, cfg, points, values, tree, out_idx, out_w):
    """Algorithm 1 for one (state, action): returns ``(q, known)``.

    The neighbours used and their weights go to ``out_idx``/``out_w`` (all -1 and 0 where the
    prediction is unknown).
    """
    k_max = int(cfg[K_MAX])
    n = search(x, action, k_max, cfg[D_MAX], tree, out_idx, out_w)  # out_w: distances
    known = n >= int(cfg[K_MIN])
    rows = np.empty((n, len(x)))
    for i in range(n):
        rows[i] = points[out_idx[i]]
    hull = int(cfg[HULL])
    if known and hull != NO_HULL:
        known = hull_inside(rows, x, hull == INTERCEPT, cfg[RANK_RTOL], cfg[HULL_RTOL])
    if not known:
        out_idx[:] = -1
        out_w[:] = 0.0
        return cfg[Q_DEFAULT], False
    vals = np.empty(n)
    h = cfg[H]
    for i in range(n):
        out_w[i] = np.exp(-((out_w[i] / h) ** 2))
        vals[i] = values[out_idx[i]]
    out_w[n:] = 0.0
    if int(cfg[METHOD]) == WA:
        return weighted_average(vals, out_w[:n]), True
    return local_regression(rows, vals, out_w[:n], x, cfg[RANK_RTOL], int(cfg[LWR_FIT]),
                            cfg[LWR_RIDGE]), True


@njit(cache=True)
def predict_batch(states, actions, cfg, points, values, tree):
    """Algorithm 1 for m queries: values, known flags, neighbours (m, k_max) and weights."""
    m, k_max = len(actions), int(cfg[K_MAX])
    q = np.empty(m)
    known = np.empty(m, dtype=np.bool_)
    idx = np.empty((m, k_max), dtype=np.int64)
    w = np.empty((m, k_max))
    for i in range(m):
        q[i], known[i] = predict(states[i], actions[i], cfg, points, values, tree, idx[i], w[i])
    return q, known, idx, w


@njit(cache=True)
def action_values(x, available, cfg, points, values, tree):
    """Predicted values of every action in state ``x``; -inf where ``available`` is False."""
    k_max = int(cfg[K_MAX])
    idx = np.empty(k_max, dtype=np.int64)
    w = np.empty(k_max)
    q = np.full(len(available), -np.inf)
    for a in range(len(available)):
        if available[a]:
            q[a] = predict(x, a, cfg, points, values, tree, idx, w)[0]
    return q


#: Algorithm 2's rule, compiled from the reference's own functions (written once).
_learning_rule = njit(cache=True, inline="always")(reference.learning_rule)
_neighbour_rule = njit(cache=True, inline="always")(reference.neighbour_rule)


@njit(cache=True)
def train(state, action, reward, next_state, discount, available, cfg, points, values,
          actions, tree):
    """Algorithm 2 for one experience; returns the new sample's value.

    q_new = q_t + α(r + discount · max_{a′ available} q(s′, a′) − q_t), with no next value
    where ``discount`` is 0; (s, q_new) joins the action's set and each neighbour i used for
    q_t moves q_i ← q_i + α w_i (q_new − q_i).
    """
    alpha = cfg[ALPHA]
    q_next = 0.0
    if discount > 0.0:
        q_next = action_values(next_state, available, cfg, points, values, tree).max()
    k_max = int(cfg[K_MAX])
    used = np.empty(k_max, dtype=np.int64)
    w = np.empty(k_max)
    q_t = predict(state, action, cfg, points, values, tree, used, w)[0]
    q_new = _learning_rule(q_t, reward, discount, q_next, alpha)
    insert(state, action, q_new, points, values, actions, tree)
    for i in range(k_max):
        j = used[i]
        if j >= 0:
            values[j] = _neighbour_rule(values[j], w[i], q_new, alpha)
    return q_new


@njit(cache=True)
def train_batch(states, actions_t, rewards, next_states, discounts, available, cfg, points,
                values, actions, tree):
    """Algorithm 2 for m experiences in the order given."""
    m = len(actions_t)
    out = np.empty(m)
    for i in range(m):
        out[i] = train(states[i], actions_t[i], rewards[i], next_states[i], discounts[i],
                       available[i], cfg, points, values, actions, tree)
    return out
