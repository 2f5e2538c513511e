"""HEDGER: nearest-neighbour Q-value prediction and training (thesis §2.2.6, Algorithms 1 and 2).

A Q-function is a set of samples (state, q) for each action. A prediction for (s, a) takes the
at most ``k_max`` nearest samples of action a within ``d_max`` of s; with fewer than ``k_min`` of
them, or with s outside the ellipse round them (Cook's hidden-extrapolation test, eq. 2.20), the
prediction is *unknown* and returns ``q_default``. Otherwise it is the Gaussian-weighted average
of the neighbours' values (WA, eq. 2.26) or a locally weighted linear regression (LWR, eqs.
2.21–2.25). Training (Algorithm 2) adds the new value as a sample and pulls the neighbours used in
the prediction towards it.

The maths lives in small pure functions (:func:`gaussian_weights`, :func:`hull_inside`,
:func:`weighted_average`, :func:`local_regression`) that work on stacks of neighbourhoods, so
that one call serves every action of a state. :class:`QFunction` holds the samples and the index.

Speed (``benchmarks/bench_hedger.py``): the pseudo-inverses of eqs. 2.15–2.20 and of the LWR
normal equations are eigen-decompositions only where a neighbourhood is rank-deficient or nearly
so; for 2D states the well-conditioned rest (nearly all) is computed in closed form in centred
coordinates, which gives the same numbers up to rounding. The tail of recent inserts is
screened with one matrix product and merged into the tree's answer only where it can change it.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

METHODS = ("wa", "lwr")
HULLS = ("intercept", "origin", "none")

#: Eigenvalues of a neighbourhood's Gram matrix below this fraction of the largest are taken as
#: zero, which makes the inverse of eq. 2.15 a pseudo-inverse for rank-deficient neighbourhoods
#: (states on the 5 m lattice are often collinear).
RANK_RTOL = 1e-10
#: The index is asked for this many times k_max candidates, so that exact ties (repeated
#: states) can be settled by sample index as brute force does.
TIE_WIDTH = 2
#: Relative slack on the hull test's ``<=``: a query that coincides with a neighbour has exactly
#: that neighbour's leverage, and rounding must not decide whether it is inside.
HULL_RTOL = 1e-9


@dataclasses.dataclass(frozen=True)
class HedgerParams:
    """HEDGER's parameters; the defaults are Table 2.1's (the 2D experiments).

    The exploration rate of Table 2.1 belongs to the learning loop: see
    :class:`hrl.agent.AgentParams`.
    """

    alpha: float = 0.2
    """Learning rate α (Table 2.1)."""
    gamma: float = 0.99
    """Discount factor γ (Table 2.1)."""
    k_min: int = 5
    """Fewest neighbours for a known prediction (Table 2.1)."""
    k_max: int = 10
    """Most neighbours used in a prediction (Table 2.1)."""
    d_max: float = 30.0
    """Neighbours lie within this Euclidean distance of the query (Table 2.1), inclusive."""
    h: float = 10.0
    """Bandwidth of the Gaussian kernel exp(-(d/h)²) (Table 2.1, eq. 2.24)."""
    q_default: float = 0.0
    """Value of an unknown prediction; not stated in the thesis (DESIGN.md: 0)."""
    method: str = "wa"
    """Prediction from the neighbours: ``"wa"`` (eq. 2.26) or ``"lwr"`` (eqs. 2.21–2.25)."""
    hull: str = "intercept"
    """Hidden-extrapolation test: ``"intercept"`` (DESIGN.md), ``"origin"`` (eq. 2.20 as
    printed, without an intercept column) or ``"none"`` (no test)."""

    def __post_init__(self):
        if not 0.0 <= self.alpha <= 1.0:
            raise ValueError(f"alpha must be in [0, 1], got {self.alpha}")
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {self.gamma}")
        if self.k_min < 1:
            raise ValueError(f"k_min must be >= 1, got {self.k_min}")
        if self.k_max < self.k_min:
            raise ValueError(f"k_max must be >= k_min ({self.k_min}), got {self.k_max}")
        if not self.d_max > 0:
            raise ValueError(f"d_max must be > 0, got {self.d_max}")
        if not self.h > 0:
            raise ValueError(f"bandwidth h must be > 0, got {self.h}")
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {self.method!r}")
        if self.hull not in HULLS:
            raise ValueError(f"hull must be one of {HULLS}, got {self.hull!r}")


# ----------------------------------------------------------------------------------------------
# The maths, on stacks of m neighbourhoods of k rows (padded rows have mask False).


def gaussian_weights(distances: np.ndarray, h: float) -> np.ndarray:
    """The Gaussian kernel of eq. 2.24, exp(-(d/h)²)."""
    return np.exp(-np.square(np.asarray(distances) / h))


def _pinv_quadratic_forms(gram: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``vᵀ G⁺ v`` for each vector v (..., n, p) against its stack's Gram matrix G (..., p, p)."""
    eigval, eigvec = np.linalg.eigh(gram)
    keep = eigval > RANK_RTOL * eigval[..., -1:]
    inv = np.where(keep, 1.0 / np.where(keep, eigval, 1.0), 0.0)
    proj = vectors @ eigvec  # coordinates in the eigenbasis
    return np.einsum("...np,...p->...n", np.square(proj), inv)


#: The closed forms below are used where ``tr(G) · tr(G⁻¹)``, an upper bound on the condition
#: number λmax/λmin of the Gram matrix G, is below this. There every eigenvalue is above
#: ``2 · RANK_RTOL · λmax``, a margin far wider than ``eigh``'s rounding (~1e-15 λmax), so the
#: pseudo-inverse is the inverse and the closed form gives the eigen-decomposition's numbers up
#: to rounding (more accurately, being computed in centred coordinates). Other rows, rank-
#: deficient or nearly so, take the eigen-decomposition.
FAST_COND = 0.5 / RANK_RTOL


_ADJUGATE_SIGNS = np.array([[1.0, -1.0], [-1.0, 1.0]])


def _inv2(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverses of a stack of symmetric 2×2 matrices (m, 2, 2) and their determinants (m,).

    The inverse is the adjugate over the determinant, and 0 where the determinant is not
    positive (callers send those rows elsewhere).
    """
    det = s[:, 0, 0] * s[:, 1, 1] - np.square(s[:, 0, 1])
    scale = _ADJUGATE_SIGNS / np.where(det > 0, det, np.inf)[:, None, None]
    return s[:, ::-1, ::-1] * scale, det


def _quadratic_forms(v: np.ndarray, inv: np.ndarray) -> np.ndarray:
    """``vᵀ A v`` for the vectors v (m, n, p) of each stack against its matrix A (m, p, p)."""
    return np.sum((v @ inv) * v, axis=-1)


def _hull_closed_form_2d(rows: np.ndarray, w: np.ndarray, x: np.ndarray, intercept: bool):
    """The hull test for 2D states in closed form: ``(inside, exact)`` per neighbourhood.

    With the intercept, K̃ᵀK̃ = Mᵀ diag(S, n) M with M unit triangular, S the centred scatter
    matrix and n the count, so x̃ᵀ(K̃ᵀK̃)⁻¹x̃ = 1/n + (x − x̄)ᵀS⁻¹(x − x̄) (and likewise each
    leverage), computed in well-conditioned centred coordinates, and
    tr((K̃ᵀK̃)⁻¹) = tr(S⁻¹) + x̄ᵀS⁻¹x̄ + 1/n. ``exact`` is False where the condition bound
    tr(G) · tr(G⁻¹) reaches :data:`FAST_COND` (the caller recomputes those rows).

    Args:
        rows: (m, k, 2) neighbour states, zero where padded.
        w: (m, k) 1.0 for real neighbours, 0.0 for padding; None where all are real.
        x: (m, 2) queries.
        intercept: with the intercept column.
    """
    k = rows.shape[1]
    tr_g = (rows * rows).sum(axis=(1, 2))
    if intercept:
        n = float(k) if w is None else w.sum(axis=1)
        inv_n = 1.0 / n
        mean = rows.sum(axis=1) * (inv_n if w is None else inv_n[:, None])
        # rows: the centred neighbours, the centred query and x̄ itself (2x̄ − x̄ = x̄ exactly)
        v = np.concatenate([rows, x[:, None], 2.0 * mean[:, None]], axis=1) - mean[:, None]
        if w is not None:
            v[:, :k] *= w[..., None]
        tr_g += n
    else:
        inv_n = 0.0  # no intercept term
        v = np.concatenate([rows, x[:, None]], axis=1)
    c = v[:, :k]
    inv, det = _inv2(np.swapaxes(c, 1, 2) @ c)
    forms = _quadratic_forms(v, inv)
    lev_max = forms[:, :k].max(axis=1) + inv_n
    inside = forms[:, k] + inv_n <= lev_max * (1.0 + HULL_RTOL)
    tr_inv = inv[:, 0, 0] + inv[:, 1, 1] + inv_n
    if intercept:
        tr_inv += forms[:, k + 1]
    return inside, (det > 0) & (tr_g * tr_inv < FAST_COND)


def _hull_eigh(rows: np.ndarray, w: np.ndarray, x: np.ndarray, intercept: bool) -> np.ndarray:
    """The hull test through the eigen-decomposition of the Gram matrix (any dimension)."""
    x = x[:, None, :]
    if intercept:
        rows = np.concatenate([rows, w[..., None]], axis=-1)
        x = np.concatenate([x, np.ones(x.shape[:-1] + (1,))], axis=-1)
    gram = np.swapaxes(rows, -1, -2) @ rows
    forms = _pinv_quadratic_forms(gram, np.concatenate([rows, x], axis=1))
    leverage_max = forms[:, :-1].max(axis=1)
    return forms[:, -1] <= leverage_max * (1.0 + HULL_RTOL)


def hull_inside(neighbours: np.ndarray, mask: np.ndarray, query: np.ndarray,
                intercept: bool = True) -> np.ndarray:
    """Cook's hidden-extrapolation test (eq. 2.20): is each query inside its neighbours' ellipse?

    With ``intercept`` the rows are K̃ = [K 1] and the query x̃ = [x 1] (DESIGN.md); without it,
    K and x as eq. 2.20 prints them. Inside iff x̃ᵀ(K̃ᵀK̃)⁺x̃ <= max_i v_ii with V = K̃(K̃ᵀK̃)⁺K̃ᵀ.
    For 2D states, well-conditioned neighbourhoods are computed in closed form (the same
    numbers up to rounding); the others, and other dimensions, through ``eigh``.

    Args:
        neighbours: (m, k, d) neighbour states; rows where ``mask`` is False are ignored.
        mask: (m, k) which rows are real neighbours.
        query: (m, d) the query states.
        intercept: whether to add the intercept column.

    Returns:
        (m,) boolean array.
    """
    w = mask.astype(float)
    full = mask.all()
    rows = neighbours if full else np.where(mask[..., None], neighbours, 0.0)
    if neighbours.shape[-1] != 2:
        return _hull_eigh(rows, w, query, intercept)
    inside, exact = _hull_closed_form_2d(rows, None if full else w, query, intercept)
    if not exact.all():
        redo = ~exact
        inside[redo] = _hull_eigh(rows[redo], w[redo], query[redo], intercept)
    return inside


def weighted_average(values: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Eq. 2.26: Σ w_i q_i / Σ w_i along the last axis (padded rows carry weight 0)."""
    return (weights * values).sum(axis=-1) / weights.sum(axis=-1)


def _lwr_eigh(c: np.ndarray, values: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """LWR through the eigen-decomposition of the weighted scatter matrix (any dimension).

    The intercept is left free and the slopes take the minimum-norm solution: with weighted
    means c̄, q̄, β = S⁺ Σ w_i (c_i − c̄)(q_i − q̄) for S = Σ w_i (c_i − c̄)(c_i − c̄)ᵀ, and the
    prediction at the query (c = 0) is q̄ − βᵀc̄. Where the neighbours span the space this is
    the ordinary weighted fit; where they do not, a direction they do not vary along gets no
    slope, so the prediction there is the fit at the query's projection onto their span.
    """
    share = weights / weights.sum(axis=1)[:, None]
    c_mean = (share[:, None] @ c)[:, 0]
    q_mean = (share * values).sum(axis=1)
    dc = c - c_mean[:, None]
    wdc = np.swapaxes(dc * weights[..., None], 1, 2)
    eigval, eigvec = np.linalg.eigh(wdc @ dc)
    keep = eigval > RANK_RTOL * eigval[..., -1:]
    inv = np.where(keep, 1.0 / np.where(keep, eigval, 1.0), 0.0)
    rhs = np.swapaxes(eigvec, -1, -2) @ (wdc @ (values - q_mean[:, None])[..., None])
    beta = eigvec @ (inv[..., None] * rhs)
    return q_mean - (beta[..., 0] * c_mean).sum(axis=1)


def _lwr_closed_form_2d(c: np.ndarray, values: np.ndarray, weights: np.ndarray):
    """LWR for 2D states in closed form: ``(prediction, exact)`` per neighbourhood.

    With c the query-centred states, the intercept is q̄ − βᵀc̄ with weighted means c̄, q̄ and
    β = S⁻¹ Σ w_i (c_i − c̄)(q_i − q̄), S = Σ w_i (c_i − c̄)(c_i − c̄)ᵀ: the normal equations
    solved by block elimination. As in :func:`_hull_closed_form_2d`, ``exact`` is False where
    the Gram matrix's condition bound reaches :data:`FAST_COND`.
    """
    total = weights.sum(axis=1)
    share = weights / total[:, None]
    c_mean = (share[:, None] @ c)[:, 0]
    q_mean = (share * values).sum(axis=1)
    dc = c - c_mean[:, None]
    wdc = np.swapaxes(dc * weights[..., None], 1, 2)
    inv, det = _inv2(wdc @ dc)
    beta = inv @ (wdc @ (values - q_mean[:, None])[..., None])
    pred = q_mean - (beta[..., 0] * c_mean).sum(axis=1)
    tr_inv = (inv[:, 0, 0] + inv[:, 1, 1] + 1.0 / total
              + _quadratic_forms(c_mean[:, None], inv)[:, 0])
    tr_g = total + (weights[..., None] * c * c).sum(axis=(1, 2))
    return pred, (det > 0) & (tr_g * tr_inv < FAST_COND)


def local_regression(neighbours: np.ndarray, values: np.ndarray, weights: np.ndarray,
                     query: np.ndarray) -> np.ndarray:
    """Locally weighted linear regression with an intercept, evaluated at each query.

    Weighted least squares: minimise Σ w_i (β₀ + βᵀ(K_i − x) − q_i)², i.e. rows scaled by √w_i
    (DESIGN.md), so the prediction at the query is β₀. Where the neighbours do not span the
    space (collinear lattice states), the intercept stays free and the slopes take the
    minimum-norm solution (a pseudo-inverse of the weighted scatter matrix, no ridge): the limit
    of a vanishing ridge on the slopes alone, which reproduces constant data exactly and does not
    depend on where the field's origin lies.
    For 2D states, well-conditioned neighbourhoods are solved in closed form (the same numbers
    up to rounding); the others, and other dimensions, through ``eigh``.

    Args:
        neighbours: (m, k, d) neighbour states (padded rows must have weight 0).
        values: (m, k) their Q-values.
        weights: (m, k) kernel weights.
        query: (m, d) the query states.

    Returns:
        (m,) predictions.
    """
    c = neighbours - query[:, None]
    if neighbours.shape[-1] == 2:
        pred, exact = _lwr_closed_form_2d(c, values, weights)
        if exact.all():
            return pred
        redo = ~exact
        c, values, weights = c[redo], values[redo], weights[redo]
    slow = _lwr_eigh(c, values, weights)
    if neighbours.shape[-1] != 2:
        return slow
    pred[redo] = slow
    return pred


# ----------------------------------------------------------------------------------------------
# The sample sets.


class Prediction(NamedTuple):
    """Predictions for a batch of m (state, action) queries.

    Attributes:
        q: (m,) predicted values (``q_default`` where unknown).
        known: (m,) whether the prediction had enough neighbours inside the hull.
        neighbours: (m, k_max) sample indices used (-1 for none; all -1 where unknown).
        weights: (m, k_max) their kernel weights (0 for none).
    """

    q: np.ndarray
    known: np.ndarray
    neighbours: np.ndarray
    weights: np.ndarray


class QFunction:
    """HEDGER's Q-function: one growing sample set per action, searched by nearest neighbours.

    All actions' samples share one index over the joint space (state, action · spacing), with
    the spacing larger than ``d_max`` so that no neighbour of one action is ever found for
    another; distances within an action are exactly the state distances. The index is a static
    ``cKDTree`` over the bulk of the samples plus a brute-force tail of recent inserts; the tree
    is rebuilt when the tail outgrows ``tail_limit(bulk size)``. Results equal brute force.

    Args:
        n_actions: number of actions (each has its own sample set).
        state_dim: dimension of the states.
        params: HEDGER's parameters.
    """

    def __init__(self, n_actions: int, state_dim: int, params: HedgerParams | None = None):
        if n_actions < 1:
            raise ValueError(f"n_actions must be >= 1, got {n_actions}")
        if state_dim < 1:
            raise ValueError(f"state_dim must be >= 1, got {state_dim}")
        self.params = params or HedgerParams()
        self.n_actions = n_actions
        self.state_dim = state_dim
        self._spacing = 4.0 * self.params.d_max + 1.0
        # zero-filled, so that gathering at the padding index -1 (the buffer's last row) reads
        # finite numbers; padded neighbours carry weight 0 and are masked out of the hull test
        self._points = np.zeros((1024, state_dim + 1))  # joint coordinates
        self._sq_norms = np.zeros(1024)  # |joint point|², for screening the tail
        self._q = np.zeros(1024)
        self._actions = np.zeros(1024, dtype=np.int64)
        self._n = 0
        self._tree: cKDTree | None = None
        self._n_bulk = 0
        self._bound = self.params.d_max * (1.0 + 1e-9) + 1e-9

    # -- storage -------------------------------------------------------------------------------

    def __len__(self) -> int:
        return self._n

    @property
    def states(self) -> np.ndarray:
        """(n, state_dim) the stored states, in insertion order (a view)."""
        return self._points[: self._n, : self.state_dim]

    @property
    def values(self) -> np.ndarray:
        """(n,) the stored Q-values (a view)."""
        return self._q[: self._n]

    @property
    def actions(self) -> np.ndarray:
        """(n,) the action of each stored sample (a view)."""
        return self._actions[: self._n]

    def counts(self) -> np.ndarray:
        """Number of samples in each action's set."""
        return np.bincount(self.actions, minlength=self.n_actions)

    def add_action(self) -> int:
        """Adds an empty sample set for a new action (an option found later); returns its id."""
        self.n_actions += 1
        return self.n_actions - 1

    def add(self, state, action: int, q: float) -> int:
        """Stores the sample (state, q) in ``action``'s set; returns its index."""
        if not 0 <= action < self.n_actions:
            raise ValueError(f"action must be in 0..{self.n_actions - 1}, got {action}")
        if self._n == len(self._q):
            grow = len(self._q)
            self._points = np.concatenate([self._points, np.zeros_like(self._points[:grow])])
            self._sq_norms = np.concatenate([self._sq_norms, np.zeros(grow)])
            self._q = np.concatenate([self._q, np.zeros(grow)])
            self._actions = np.concatenate([self._actions, np.zeros(grow, dtype=np.int64)])
        i = self._n
        self._points[i, : self.state_dim] = state
        self._points[i, self.state_dim] = action * self._spacing
        self._sq_norms[i] = self._points[i] @ self._points[i]
        self._q[i] = q
        self._actions[i] = action
        self._n += 1
        if self._n - self._n_bulk > tail_limit(self._n_bulk):
            # sliding-midpoint splits build about twice as fast and query as fast here
            self._tree = cKDTree(self._points[: self._n], balanced_tree=False,
                                 compact_nodes=False)
            self._n_bulk = self._n
        return i

    # -- search --------------------------------------------------------------------------------

    def _joint(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        x = np.empty((len(states), self.state_dim + 1))
        x[:, : self.state_dim] = states
        x[:, self.state_dim] = actions * self._spacing
        return x

    def neighbours(self, states, actions) -> tuple[np.ndarray, np.ndarray]:
        """The at most ``k_max`` nearest samples of each query's action within ``d_max``.

        Args:
            states: (m, state_dim) query states.
            actions: (m,) query actions.

        Returns:
            ``(indices, distances)``, each (m, k_max), nearest first (ties in a fixed order),
            padded with -1 and inf.
        """
        return self._search(self._joint(np.asarray(states, dtype=float).reshape(-1,
                                                                                self.state_dim),
                                        np.asarray(actions, dtype=np.int64).reshape(-1)))

    def _search(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`neighbours` for joint query points x (m, state_dim + 1).

        The rule is brute force's: nearest first, and among samples at exactly the same
        distance the lower index (the earlier sample) first. Repeated states make such ties the
        rule on the lattice, so the index finds ``TIE_WIDTH`` times more candidates than needed
        and sorts them by (distance, index); a row whose candidates are all as near as its k-th
        (a tie wider than that) takes every sample within that distance from a ball query.
        """
        m, k = len(x), self.params.k_max
        wide = TIE_WIDTH * k
        if self._tree is not None:
            dist, idx = self._tree.query(x, k=wide, distance_upper_bound=self._bound)
        else:
            dist, idx = np.full((m, wide), np.inf), np.full((m, wide), -1)
        if self._n > self._n_bulk:
            dist, idx = self._merge_tail(x, dist, idx)
        last = dist[:, -1]  # the window's farthest candidate (rows come sorted by distance)
        order = np.lexsort((idx, dist), axis=-1)[:, :k]
        rows = np.arange(m)[:, None]
        dist, idx = dist[rows, order], idx[rows, order]
        kth = dist[:, -1]
        for r in np.flatnonzero((last <= kth) & (kth <= self._bound)):
            dist[r], idx[r] = self._exact_row(x[r], kth[r])
        # the tree's misses (index n_bulk, distance inf) and anything beyond d_max go
        if not (dist[:, -1] <= self.params.d_max).all():  # rows are sorted: the last is the max
            outside = ~(dist <= self.params.d_max)
            dist = np.where(outside, np.inf, dist)
            idx = np.where(outside, -1, idx)
        return idx, dist

    def _exact_row(self, x: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """The k_max nearest of one query by (distance, index), from all within ``radius``."""
        reach = radius * (1.0 + 1e-9)
        cand = [] if self._tree is None else self._tree.query_ball_point(x, reach)
        cand = np.asarray(cand, dtype=np.int64)
        if self._n > self._n_bulk:
            tail = np.arange(self._n_bulk, self._n)
            t_dist = np.sqrt(np.square(self._points[tail] - x).sum(axis=-1))
            cand = np.concatenate([cand, tail[t_dist <= reach]])
        d = np.sqrt(np.square(self._points[cand] - x).sum(axis=-1))
        size = self.params.k_max
        order = np.lexsort((cand, d))[:size]
        dist, idx = np.full(size, np.inf), np.full(size, -1)
        dist[: len(order)], idx[: len(order)] = d[order], cand[order]
        return dist, idx

    def _merge_tail(self, x: np.ndarray, dist: np.ndarray, idx: np.ndarray):
        """Merges the brute-force tail of recent inserts into the tree's k nearest.

        A tail sample can only enter a row if it is no farther than the row's k-th distance (or
        the search bound where the row has fewer). A screen, |t|² − 2 x·t <= r² − |x|² with a
        slack above its rounding, finds the tail samples that may; when none does, which is the
        rule once the tree is large, the tree's answer stands. Otherwise the exact distances of
        those samples are merged in (a stable sort: tree first among ties).
        """
        tail = self._points[self._n_bulk: self._n]
        reach2 = np.square(np.minimum(dist[:, -1], self._bound))
        x_sq = (x * x).sum(axis=1)
        limit = reach2 * (1.0 + 1e-12) - x_sq * (1.0 - 1e-12)  # slack 1e-12 (r² + |x|²)
        screen = self._sq_norms[self._n_bulk: self._n] - 2.0 * (x @ tail.T) <= limit[:, None]
        if not screen.any():
            return dist, idx
        cols = np.flatnonzero(screen.any(axis=0))
        diff = tail[cols][None] - x[:, None]
        t_dist = np.sqrt(np.square(diff).sum(axis=-1))
        m, k = dist.shape
        all_d = np.concatenate([dist, t_dist], axis=1)
        all_i = np.empty(all_d.shape, dtype=idx.dtype)
        all_i[:, :k] = idx
        all_i[:, k:] = cols + self._n_bulk
        order = np.argsort(all_d, axis=1, kind="stable")[:, :k]
        rows = np.arange(m)[:, None]
        return all_d[rows, order], all_i[rows, order]

    # -- Algorithm 1 ---------------------------------------------------------------------------

    def predict(self, states, actions) -> Prediction:
        """Algorithm 1 for a batch of (state, action) queries."""
        p = self.params
        states = np.asarray(states, dtype=float).reshape(-1, self.state_dim)
        actions = np.asarray(actions, dtype=np.int64).reshape(-1)
        idx, dist = self._search(self._joint(states, actions))
        known = idx[:, p.k_min - 1] >= 0  # rows are sorted: k_min neighbours or more
        rows = None  # all rows while every one is known, else the known rows' indices
        x = states
        if not known.all():
            rows = np.flatnonzero(known)
            if not len(rows):
                return Prediction(q=np.full(len(states), p.q_default), known=known,
                                  neighbours=np.full(idx.shape, -1), weights=np.zeros(idx.shape))
            idx, dist, x = idx[rows], dist[rows], states[rows]
        pts = self._points[idx, : self.state_dim]  # padding (-1) reads finite numbers
        if p.hull != "none":
            inside = hull_inside(pts, idx >= 0, x, intercept=p.hull == "intercept")
            if not inside.all():
                rows = np.flatnonzero(inside) if rows is None else rows[inside]
                idx, dist, x, pts = idx[inside], dist[inside], x[inside], pts[inside]
        w = gaussian_weights(dist, p.h)  # padded rows: distance inf, weight 0
        vals = self._q[idx]
        if p.method == "wa":
            pred = weighted_average(vals, w)
        else:
            pred = local_regression(pts, vals, w, x)
        if rows is None:
            return Prediction(q=pred, known=known, neighbours=idx, weights=w)
        m = len(states)
        q = np.full(m, p.q_default)
        q[rows] = pred
        known = np.zeros(m, dtype=bool)
        known[rows] = True
        neighbours = np.full((m, p.k_max), -1)
        neighbours[rows] = idx
        weights = np.zeros((m, p.k_max))
        weights[rows] = w
        return Prediction(q=q, known=known, neighbours=neighbours, weights=weights)

    def predict_all(self, state, actions=None) -> np.ndarray:
        """Predicted values of ``actions`` (all actions by default) in one state."""
        actions = np.arange(self.n_actions) if actions is None else np.asarray(actions)
        states = np.empty((len(actions), self.state_dim))
        states[:] = state
        return self.predict(states, actions).q

    # -- Algorithm 2 ---------------------------------------------------------------------------

    def train(self, state, action: int, reward: float, next_state, discount: float,
              next_actions=None) -> float:
        """Algorithm 2: learns from one experience and returns the new sample's value.

        q_new = q_t + α(r + discount · max_a' q(s', a') − q_t), then (s, q_new) joins the
        action's set and each neighbour used for q_t moves q_i ← q_i + α w_i (q_new − q_i).

        Args:
            state: s_t.
            action: a_t.
            reward: the (discounted, for an option) reward r.
            next_state: s_{t+k}.
            discount: the factor on the next value: γ for a step, γ^k for a k-step option, 0
                where s_{t+k} is terminal (then no next value is predicted).
            next_actions: the actions available in ``next_state`` (all by default).
        """
        p = self.params
        state = np.asarray(state, dtype=float).reshape(self.state_dim)
        if discount > 0.0:
            nxt = np.arange(self.n_actions) if next_actions is None else np.asarray(next_actions)
            states = np.empty((len(nxt) + 1, self.state_dim))
            states[:-1] = next_state
            states[-1] = state
            pred = self.predict(states, np.append(nxt, action))
            q_next = pred.q[:-1].max()
        else:
            pred = self.predict(state[None], np.array([action]))
            q_next = 0.0
        q_t = pred.q[-1]
        q_new = q_t + p.alpha * (reward + discount * q_next - q_t)
        used = pred.neighbours[-1]
        used_w = pred.weights[-1][used >= 0]
        used = used[used >= 0]
        self.add(state, action, q_new)
        self._q[used] += p.alpha * used_w * (q_new - self._q[used])
        return float(q_new)


def tail_limit(n_bulk: int) -> int:
    """Largest brute-force tail before the tree is rebuilt over ``n_bulk`` indexed samples.

    Rebuilding costs about n log n and a query screens the tail, so a tail of order √n balances
    the two (see ``benchmarks/bench_hedger.py``: at 100k samples a rebuild takes ~20 ms, i.e.
    ~30 µs per insert, which shows in the mean cost per step but not in the median).
    """
    return max(32, int(2.0 * np.sqrt(n_bulk)))
