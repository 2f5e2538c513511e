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


def hull_inside(neighbours: np.ndarray, mask: np.ndarray, query: np.ndarray,
                intercept: bool = True) -> np.ndarray:
    """Cook's hidden-extrapolation test (eq. 2.20): is each query inside its neighbours' ellipse?

    With ``intercept`` the rows are K̃ = [K 1] and the query x̃ = [x 1] (DESIGN.md); without it,
    K and x as eq. 2.20 prints them. Inside iff x̃ᵀ(K̃ᵀK̃)⁺x̃ <= max_i v_ii with V = K̃(K̃ᵀK̃)⁺K̃ᵀ.

    Args:
        neighbours: (m, k, d) neighbour states; rows where ``mask`` is False are ignored.
        mask: (m, k) which rows are real neighbours.
        query: (m, d) the query states.
        intercept: whether to add the intercept column.

    Returns:
        (m,) boolean array.
    """
    rows = np.where(mask[..., None], neighbours, 0.0)
    x = query[:, None, :]
    if intercept:
        rows = np.concatenate([rows, mask[..., None].astype(float)], axis=-1)
        x = np.concatenate([x, np.ones(x.shape[:-1] + (1,))], axis=-1)
    gram = np.swapaxes(rows, -1, -2) @ rows
    forms = _pinv_quadratic_forms(gram, np.concatenate([rows, x], axis=1))
    leverage_max = forms[:, :-1].max(axis=1)
    return forms[:, -1] <= leverage_max * (1.0 + HULL_RTOL)


def weighted_average(values: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Eq. 2.26: Σ w_i q_i / Σ w_i along the last axis (padded rows carry weight 0)."""
    return np.sum(weights * values, axis=-1) / np.sum(weights, axis=-1)


def local_regression(neighbours: np.ndarray, values: np.ndarray, weights: np.ndarray,
                     query: np.ndarray) -> np.ndarray:
    """Locally weighted linear regression with an intercept, evaluated at each query.

    Weighted least squares: minimise Σ w_i (β₀ + βᵀ(K_i − x) − q_i)², i.e. rows scaled by √w_i
    (DESIGN.md). The fit is made in coordinates centred on the query, so the prediction is β₀;
    where the neighbours do not span the space the minimum-norm solution is taken (a
    pseudo-inverse, no ridge), which then does not depend on where the field's origin lies.

    Args:
        neighbours: (m, k, d) neighbour states (padded rows must have weight 0).
        values: (m, k) their Q-values.
        weights: (m, k) kernel weights.
        query: (m, d) the query states.

    Returns:
        (m,) predictions.
    """
    sw = np.sqrt(weights)[..., None]
    design = np.concatenate([np.ones(neighbours.shape[:-1] + (1,)), neighbours - query[:, None]],
                            axis=-1) * sw
    target = values[..., None] * sw
    gram = np.swapaxes(design, -1, -2) @ design
    eigval, eigvec = np.linalg.eigh(gram)
    keep = eigval > RANK_RTOL * eigval[..., -1:]
    inv = np.where(keep, 1.0 / np.where(keep, eigval, 1.0), 0.0)
    rhs = np.swapaxes(eigvec, -1, -2) @ (np.swapaxes(design, -1, -2) @ target)
    beta = eigvec @ (inv[..., None] * rhs)
    return beta[:, 0, 0]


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
        self._points = np.empty((1024, state_dim + 1))  # joint coordinates
        self._q = np.empty(1024)
        self._actions = np.empty(1024, dtype=np.int64)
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
            self._points = np.concatenate([self._points, np.empty_like(self._points[:grow])])
            self._q = np.concatenate([self._q, np.empty(grow)])
            self._actions = np.concatenate([self._actions, np.empty(grow, dtype=np.int64)])
        i = self._n
        self._points[i, : self.state_dim] = state
        self._points[i, self.state_dim] = action * self._spacing
        self._q[i] = q
        self._actions[i] = action
        self._n += 1
        if self._n - self._n_bulk > tail_limit(self._n_bulk):
            self._tree = cKDTree(self._points[: self._n])
            self._n_bulk = self._n
        return i

    # -- search --------------------------------------------------------------------------------

    def _joint(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        return np.concatenate([states, actions[:, None] * self._spacing], axis=1)

    def neighbours(self, states, actions) -> tuple[np.ndarray, np.ndarray]:
        """The at most ``k_max`` nearest samples of each query's action within ``d_max``.

        Args:
            states: (m, state_dim) query states.
            actions: (m,) query actions.

        Returns:
            ``(indices, distances)``, each (m, k_max), nearest first (ties in a fixed order),
            padded with -1 and inf.
        """
        x = self._joint(np.asarray(states, dtype=float).reshape(-1, self.state_dim),
                        np.asarray(actions, dtype=np.int64).reshape(-1))
        m, k = len(x), self.params.k_max
        if self._tree is not None:
            dist, idx = self._tree.query(x, k=k, distance_upper_bound=self._bound)
            dist, idx = dist.reshape(m, k), idx.reshape(m, k)
        else:
            dist, idx = np.full((m, k), np.inf), np.full((m, k), self._n_bulk)
        tail = self._n - self._n_bulk
        if tail:
            cols = self._points[self._n_bulk: self._n].T
            t_d2 = np.square(cols[0] - x[:, 0:1])
            for j in range(1, x.shape[1]):
                t_d2 += np.square(cols[j] - x[:, j: j + 1])
            t_dist = np.sqrt(t_d2)
            t_idx = np.arange(self._n_bulk, self._n)
            if tail > k:
                part = np.argpartition(t_dist, k - 1, axis=1)[:, :k]
                t_dist = np.take_along_axis(t_dist, part, axis=1)
                t_idx = part + self._n_bulk
            else:
                t_idx = np.broadcast_to(t_idx, (m, tail))
            dist = np.concatenate([dist, t_dist], axis=1)
            idx = np.concatenate([np.where(idx < self._n_bulk, idx, -1), t_idx], axis=1)
            order = np.argsort(dist, axis=1, kind="stable")[:, :k]
            dist = np.take_along_axis(dist, order, axis=1)
            idx = np.take_along_axis(idx, order, axis=1)
        outside = ~(dist <= self.params.d_max)
        dist[outside] = np.inf
        idx = np.where(outside, -1, idx)
        return idx, dist

    # -- Algorithm 1 ---------------------------------------------------------------------------

    def predict(self, states, actions) -> Prediction:
        """Algorithm 1 for a batch of (state, action) queries."""
        p = self.params
        states = np.asarray(states, dtype=float).reshape(-1, self.state_dim)
        idx, dist = self.neighbours(states, actions)
        mask = idx >= 0
        known = mask.sum(axis=1) >= p.k_min
        q = np.full(len(states), p.q_default)
        weights = np.zeros(idx.shape)
        if known.any():
            rows = np.flatnonzero(known)
            m_mask, m_idx, x = mask[rows], np.where(mask[rows], idx[rows], 0), states[rows]
            pts = self._points[m_idx, : self.state_dim]
            if p.hull != "none":
                inside = hull_inside(pts, m_mask, x, intercept=p.hull == "intercept")
                rows, m_mask, m_idx, x, pts = (a[inside] for a in (rows, m_mask, m_idx, x, pts))
                known[:] = False
                known[rows] = True
            if len(rows):
                w = np.where(m_mask, gaussian_weights(dist[rows], p.h), 0.0)
                vals = self._q[m_idx]
                if p.method == "wa":
                    q[rows] = weighted_average(vals, w)
                else:
                    q[rows] = local_regression(pts, vals, w, x)
                weights[rows] = w
        neighbours = np.where(known[:, None] & mask, idx, -1)
        return Prediction(q=q, known=known, neighbours=neighbours, weights=weights)

    def predict_all(self, state, actions=None) -> np.ndarray:
        """Predicted values of ``actions`` (all actions by default) in one state."""
        actions = np.arange(self.n_actions) if actions is None else np.asarray(actions)
        states = np.broadcast_to(np.asarray(state, dtype=float), (len(actions), self.state_dim))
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
        state = np.asarray(state, dtype=float)
        if discount > 0.0:
            nxt = np.arange(self.n_actions) if next_actions is None else np.asarray(next_actions)
            states = np.vstack([np.broadcast_to(next_state, (len(nxt), self.state_dim)), state])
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

    Rebuilding costs about n log n and a query scans the tail, so a tail of order √n balances
    the two (see ``benchmarks/bench_hedger.py``).
    """
    return max(32, int(2.0 * np.sqrt(n_bulk)))
