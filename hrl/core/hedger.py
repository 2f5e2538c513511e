"""HEDGER: nearest-neighbour Q-value prediction and training (thesis §2.2.6, Algorithms 1 and 2).

A Q-function is a set of samples (state, q) for each action. A prediction for (s, a) takes the
at most ``k_max`` nearest samples of action a within ``d_max`` of s; with fewer than ``k_min`` of
them, or with s outside the ellipse round them (Cook's hidden-extrapolation test, eq. 2.20), the
prediction is *unknown* and returns ``q_default``. Otherwise it is the Gaussian-weighted average
of the neighbours' values (WA, eq. 2.26) or a locally weighted linear regression (LWR, eqs.
2.21–2.25). Training (Algorithm 2) adds the new value as a sample and pulls the neighbours used in
the prediction towards it.

The maths is written twice, on purpose. The small numpy functions below (:func:`nearest`,
:func:`gaussian_weights`, :func:`hull_inside`, :func:`weighted_average`,
:func:`local_regression`) state it plainly, by brute force and pseudo-inverses; they are the
reference that a reader follows and that the tests check the fast path against.
:class:`QFunction` holds the samples and runs the compiled kernels of :mod:`hrl.core.kernels`, which
compute the same numbers one query at a time (``QFunction(..., compiled=False)`` runs the
reference instead, for tests and benchmarks).
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from hrl.core import checks, kernels

METHODS = ("wa", "lwr")
HULLS = ("intercept", "origin", "none")
LWR_FITS = ("minnorm", "lstsq", "ridge")

#: Eigenvalues of a Gram or scatter matrix at or below this fraction of the largest are taken as
#: zero, which makes the inverses of eq. 2.15 and of the LWR normal equations pseudo-inverses for
#: rank-deficient neighbourhoods (states on the 5 m lattice are often collinear).
RANK_RTOL = 1e-10
#: Relative slack on the hull test's ``<=``: a query that coincides with a neighbour has exactly
#: that neighbour's leverage, and rounding must not decide whether it is inside.
HULL_RTOL = 1e-9


@dataclasses.dataclass(frozen=True)
class HedgerParams:
    """HEDGER's parameters; the defaults are Table 2.1's (the 2D experiments).

    The exploration rate of Table 2.1 belongs to the learning loop: see
    :class:`hrl.core.agent.AgentParams`.
    """

    alpha: float = 0.2
    """Learning rate α (Table 2.1)."""
    gamma: float = 0.99
    """Discount factor γ (Table 2.1)."""
    k_min: int = 5
    """Fewest neighbours for a known prediction (Table 2.1)."""
    k_max: int = 10
    """Most neighbours used in a prediction (Table 2.1); at most
    :data:`~hrl.core.checks.NEIGHBOURS_MAX`."""
    d_max: float = 30.0
    """Neighbours lie within this Euclidean distance of the query (Table 2.1), inclusive."""
    h: float = 10.0
    """Bandwidth of the Gaussian kernel exp(-(d/h)²) (Table 2.1, eq. 2.24); at least
    :data:`~hrl.core.checks.BANDWIDTH_MIN`."""
    q_default: float = 0.0
    """Value of an unknown prediction; not stated in the thesis (the ledger reads 0)."""
    method: str = "wa"
    """Prediction from the neighbours: ``"wa"`` (eq. 2.26) or ``"lwr"`` (eqs. 2.21–2.25)."""
    hull: str = "intercept"
    """Hidden-extrapolation test: ``"intercept"`` (the ledger's reading), ``"origin"`` (eq. 2.20 as
    printed, without an intercept column) or ``"none"`` (no test)."""
    lwr_fit: str = "minnorm"
    """How LWR solves rank-deficient neighbourhoods: ``"minnorm"`` (the ledger's reading: a free
    intercept and minimum-norm slopes in query-centred coordinates), ``"lstsq"`` (the joint
    minimum-norm solution over slopes and intercept in field coordinates, as
    ``numpy.linalg.lstsq`` gives it on [K 1]) or ``"ridge"`` (a ridge ``lwr_ridge`` on the
    slopes). Not stated in the thesis; the last two are ablations."""
    lwr_ridge: float = 1e-3
    """The ridge λ of ``lwr_fit="ridge"``, added to the weighted scatter matrix (weight · m²)."""

    def __post_init__(self):
        own = "HedgerParams"
        checks.number(own, "alpha", self.alpha, low=0, high=1)
        checks.number(own, "gamma", self.gamma, low=0, high=1)
        checks.number(own, "k_min", self.k_min, low=1, integer=True)
        checks.number(own, "k_max", self.k_max, low=self.k_min, high=checks.NEIGHBOURS_MAX,
                      integer=True)
        checks.number(own, "d_max", self.d_max, low=0, low_open=True)
        checks.bandwidth(own, "h", self.h)
        checks.number(own, "q_default", self.q_default)
        checks.choice(own, "method", self.method, METHODS)
        checks.choice(own, "hull", self.hull, HULLS)
        checks.choice(own, "lwr_fit", self.lwr_fit, LWR_FITS)
        checks.number(own, "lwr_ridge", self.lwr_ridge, low=0)


# ----------------------------------------------------------------------------------------------
# The maths, plainly: the reference for the compiled kernels. Neighbourhoods come in stacks of m,
# each of k rows (padded rows have mask False or weight 0).


def nearest(states: np.ndarray, x: np.ndarray, k_max: int, d_max: float
            ) -> tuple[np.ndarray, np.ndarray]:
    """Brute force: the at most ``k_max`` rows of ``states`` within ``d_max`` of ``x``.

    Distances are Euclidean, d = sqrt(Σ_j (s_j − x_j)²), and ``d <= d_max`` is inclusive; rows
    come nearest first, and among rows at exactly the same distance the lower index first.

    Returns:
        ``(indices, distances)`` of the rows found, each of length <= k_max.
    """
    d = np.sqrt(np.sum(np.square(states - x), axis=1))
    found = np.flatnonzero(d <= d_max)
    found = found[np.lexsort((found, d[found]))][:k_max]
    return found, d[found]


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

    With ``intercept`` the rows are K̃ = [K 1] and the query x̃ = [x 1] (the ledger's reading);
    without it, K and x as eq. 2.20 prints them. Inside iff x̃ᵀ(K̃ᵀK̃)⁺x̃ <= max_i v_ii with
    V = K̃(K̃ᵀK̃)⁺K̃ᵀ, up to a relative slack of :data:`HULL_RTOL`.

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
    return (weights * values).sum(axis=-1) / weights.sum(axis=-1)


def local_regression(neighbours: np.ndarray, values: np.ndarray, weights: np.ndarray,
                     query: np.ndarray, fit: str = "minnorm", ridge: float = 0.0) -> np.ndarray:
    """Locally weighted linear regression with an intercept, evaluated at each query.

    Weighted least squares: minimise Σ w_i (β₀ + βᵀ(K_i − x) − q_i)², i.e. rows scaled by √w_i,
    so the prediction at the query is β₀. With c_i = K_i − x, weighted means c̄ and q̄, and the
    weighted scatter S = Σ w_i (c_i − c̄)(c_i − c̄)ᵀ, the slopes are β = S⁺ Σ w_i (c_i − c̄)(q_i − q̄)
    and β₀ = q̄ − βᵀc̄.

    Where the neighbours do not span the space (collinear or repeated lattice states) the
    pseudo-inverse leaves the intercept free and gives the slopes the minimum norm (no ridge):
    the limit of a vanishing ridge on the slopes alone, which reproduces constant data exactly
    and does not depend on where the field's origin lies. Whether they span it is decided on
    the whole design [K − x, 1] (rows scaled by √w), as a least-squares solver decides its
    rank: a direction of S counts only if its eigenvalue exceeds :data:`RANK_RTOL` times the
    trace of the design's Gram matrix, Σ w_i (1 + |c_i|²). Relative to S alone, the rounding
    noise of a neighbourhood of identical states (S = 0 exactly, ~1e-31 in floating point)
    would pass for a direction and give it an arbitrary slope.

    Args:
        neighbours: (m, k, d) neighbour states (padded rows must have weight 0).
        values: (m, k) their Q-values.
        weights: (m, k) kernel weights.
        query: (m, d) the query states.
        fit: ``"minnorm"`` (above), ``"lstsq"`` (``numpy.linalg.lstsq`` on the field-coordinate
            design [K 1] scaled by √w: the minimum norm over slopes and intercept together) or
            ``"ridge"`` (slopes (S + ridge · I)⁻¹ Σ w_i (c_i − c̄)(q_i − q̄)).
        ridge: the ridge of ``fit="ridge"``.

    Returns:
        (m,) predictions.
    """
    if fit == "lstsq":
        return np.array([_lstsq_fit(k, q, w, x)
                         for k, q, w, x in zip(neighbours, values, weights, query, strict=True)])
    c = neighbours - query[:, None]
    share = weights / weights.sum(axis=1)[:, None]
    c_mean = (share[:, None] @ c)[:, 0]
    q_mean = (share * values).sum(axis=1)
    dc = c - c_mean[:, None]
    wdc = np.swapaxes(dc * weights[..., None], 1, 2)
    scatter = wdc @ dc
    if fit == "ridge":
        scatter = scatter + ridge * np.eye(c.shape[-1])
    eigval, eigvec = np.linalg.eigh(scatter)
    design = (weights * (1.0 + np.square(c).sum(axis=-1))).sum(axis=1)
    keep = eigval > RANK_RTOL * np.maximum(eigval[..., -1], design)[:, None]
    inv = np.where(keep, 1.0 / np.where(keep, eigval, 1.0), 0.0)
    rhs = np.swapaxes(eigvec, -1, -2) @ (wdc @ (values - q_mean[:, None])[..., None])
    beta = eigvec @ (inv[..., None] * rhs)
    return q_mean - (beta[..., 0] * c_mean).sum(axis=1)


def _lstsq_fit(neighbours, values, weights, x) -> float:
    """``lwr_fit="lstsq"`` for one neighbourhood (padded rows have weight 0 and drop out)."""
    sw = np.sqrt(weights)
    design = np.column_stack([neighbours, np.ones(len(neighbours))]) * sw[:, None]
    rcond = np.finfo(float).eps * max(design.shape)
    beta = np.linalg.lstsq(design, values * sw, rcond=rcond)[0]
    return float(np.append(x, 1.0) @ beta)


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

    Samples are numbered in the order they are stored, across all actions; each action's set
    has its own growing kd-tree (:mod:`hrl.core.kernels`), and searches give brute force's answer.

    Args:
        n_actions: number of actions (each has its own sample set; more can be added later).
        state_dim: dimension of the states.
        params: HEDGER's parameters.
        compiled: run the compiled kernels (the default) or, with False, the numpy reference
            (brute-force search and the pure functions above; slow, for tests and benchmarks).
    """

    def __init__(self, n_actions: int, state_dim: int, params: HedgerParams | None = None,
                 compiled: bool = True):
        if n_actions < 1:
            raise ValueError(f"n_actions must be >= 1, got {n_actions}")
        if state_dim < 1:
            raise ValueError(f"state_dim must be >= 1, got {state_dim}")
        self.params = p = params or HedgerParams()
        self.state_dim = state_dim
        self.compiled = compiled
        cfg = np.zeros(kernels.N_CFG)
        cfg[kernels.ALPHA], cfg[kernels.K_MIN], cfg[kernels.K_MAX] = p.alpha, p.k_min, p.k_max
        cfg[kernels.D_MAX], cfg[kernels.H], cfg[kernels.Q_DEFAULT] = p.d_max, p.h, p.q_default
        cfg[kernels.METHOD], cfg[kernels.HULL] = METHODS.index(p.method), HULLS.index(p.hull)
        cfg[kernels.RANK_RTOL], cfg[kernels.HULL_RTOL] = RANK_RTOL, HULL_RTOL
        cfg[kernels.LWR_FIT], cfg[kernels.LWR_RIDGE] = LWR_FITS.index(p.lwr_fit), p.lwr_ridge
        self._cfg = cfg
        # the samples, numbered in the order they are stored
        self._points = np.zeros((1024, state_dim))
        self._q = np.zeros(1024)
        self._actions = np.zeros(1024, dtype=np.int64)
        # the index (see hrl.core.kernels): nodes, splits, leaf_points, leaf_samples, roots, counts
        self._nodes = np.zeros((256, kernels.N_NODE_FIELDS), dtype=np.int64)
        self._splits = np.zeros(256)
        self._leaf_points = np.zeros((256, kernels.LEAF_SIZE, state_dim))
        self._leaf_samples = np.zeros((256, kernels.LEAF_SIZE), dtype=np.int64)
        self._roots = np.zeros(0, dtype=np.int64)
        self._counts = np.zeros(3, dtype=np.int64)
        self._tree = ()
        self._all = np.ones(0, dtype=bool)
        self._trusted: list[np.ndarray] = []
        for _ in range(n_actions):
            self.add_action()

    # -- storage -------------------------------------------------------------------------------

    def __len__(self) -> int:
        return int(self._counts[kernels.SAMPLES])

    @property
    def n_actions(self) -> int:
        """Number of actions (sample sets)."""
        return len(self._roots)

    @property
    def states(self) -> np.ndarray:
        """(n, state_dim) the stored states, in insertion order (a view)."""
        return self._points[: len(self)]

    @property
    def values(self) -> np.ndarray:
        """(n,) the stored Q-values (a view)."""
        return self._q[: len(self)]

    @property
    def actions(self) -> np.ndarray:
        """(n,) the action of each stored sample (a view)."""
        return self._actions[: len(self)]

    def counts(self) -> np.ndarray:
        """Number of samples in each action's set."""
        return np.bincount(self.actions, minlength=self.n_actions)

    def _reserve(self, samples: int) -> None:
        """Makes room for ``samples`` more samples and the index nodes their inserts may need."""
        n, nodes = self._counts[kernels.SAMPLES], self._counts[kernels.NODES]
        need = kernels.NODES_PER_INSERT * samples + 1
        if n + samples <= len(self._q) and nodes + need <= len(self._splits) and self._tree:
            return
        if n + samples > len(self._q):
            grow = max(len(self._q), samples)
            self._points = _grow(self._points, grow)
            self._q = _grow(self._q, grow)
            self._actions = _grow(self._actions, grow)
        if nodes + need > len(self._splits):
            grow = max(len(self._splits), need)
            self._nodes = _grow(self._nodes, grow)
            self._splits = _grow(self._splits, grow)
            self._leaf_points = _grow(self._leaf_points, grow)
            self._leaf_samples = _grow(self._leaf_samples, grow)
        self._tree = (self._nodes, self._splits, self._leaf_points, self._leaf_samples,
                      self._roots, self._counts)

    def kernel_arrays(self, samples: int) -> tuple:
        """Room for ``samples`` more samples, and the arrays :mod:`hrl.core.kernels` takes.

        Returns ``(cfg, points, values, actions, tree)``: compiled code that trains on them in
        place (:mod:`hrl.envs.two_room_compiled`) leaves this Q-function as :meth:`train` would.
        """
        self._reserve(samples)
        return self._cfg, self._points, self._q, self._actions, self._tree

    def add_action(self) -> int:
        """Adds an empty sample set for a new action (an option found later); returns its id."""
        self._reserve(0)
        self._roots = np.append(self._roots, kernels.new_node(self._tree))
        self._all = np.ones(self.n_actions, dtype=bool)
        self._trusted = []  # masks of the old length no longer fit
        self._tree = ()  # rebuilt with the new roots
        self._reserve(0)
        return self.n_actions - 1

    def _action(self, action) -> int:
        a = int(action)
        if not 0 <= a < self.n_actions:
            raise ValueError(f"action must be in 0..{self.n_actions - 1}, got {action}")
        return a

    def _state(self, state) -> np.ndarray:
        x = np.asarray(state, dtype=float)
        if x.shape != (self.state_dim,):
            raise ValueError(f"a state must have shape ({self.state_dim},), got {x.shape}")
        return x

    def add(self, state, action: int, q: float) -> int:
        """Stores the sample (state, q) in ``action``'s set; returns its index."""
        a, x = self._action(action), self._state(state)
        self._reserve(1)
        return int(kernels.insert(x, a, float(q), self._points, self._q, self._actions,
                                  self._tree))

    def _queries(self, states, actions) -> tuple[np.ndarray, np.ndarray]:
        states = np.ascontiguousarray(states, dtype=float).reshape(-1, self.state_dim)
        actions = np.asarray(actions, dtype=np.int64).reshape(-1)
        if len(states) != len(actions):
            raise ValueError(f"got {len(states)} states but {len(actions)} actions")
        if len(actions) and not 0 <= actions.min() <= actions.max() < self.n_actions:
            bad = actions[(actions < 0) | (actions >= self.n_actions)][0]
            raise ValueError(f"actions must be in 0..{self.n_actions - 1}, got {bad}")
        return states, actions

    # -- search --------------------------------------------------------------------------------

    def neighbours(self, states, actions) -> tuple[np.ndarray, np.ndarray]:
        """The at most ``k_max`` nearest samples of each query's action within ``d_max``.

        Args:
            states: (m, state_dim) query states.
            actions: (m,) query actions.

        Returns:
            ``(indices, distances)``, each (m, k_max), by (distance, index), padded with -1
            and inf.
        """
        states, actions = self._queries(states, actions)
        k, p = self.params.k_max, self.params
        idx, dist = np.full((len(states), k), -1), np.full((len(states), k), np.inf)
        for i, (x, a) in enumerate(zip(states, actions, strict=True)):
            if self.compiled:
                kernels.search(x, a, k, p.d_max, self._tree, idx[i], dist[i])
            else:
                found, d = self._nearest_reference(x, a)
                idx[i, : len(found)], dist[i, : len(found)] = found, d
        return idx, dist

    def _nearest_reference(self, x, a):
        own = np.flatnonzero(self.actions == a)
        found, d = nearest(self.states[own], x, self.params.k_max, self.params.d_max)
        return own[found], d

    # -- Algorithm 1 ---------------------------------------------------------------------------

    def predict(self, states, actions) -> Prediction:
        """Algorithm 1 for a batch of (state, action) queries."""
        states, actions = self._queries(states, actions)
        if self.compiled:
            return Prediction(*kernels.predict_batch(states, actions, self._cfg, self._points,
                                                     self._q, self._tree))
        return self._predict_reference(states, actions)

    def _predict_reference(self, states, actions) -> Prediction:
        p = self.params
        m = len(states)
        q, known = np.full(m, p.q_default), np.zeros(m, dtype=bool)
        idx, w = np.full((m, p.k_max), -1), np.zeros((m, p.k_max))
        for i, (x, a) in enumerate(zip(states, actions, strict=True)):
            found, d = self._nearest_reference(x, a)
            if len(found) < p.k_min:
                continue
            pts = self._points[found][None]
            if p.hull != "none" and not hull_inside(pts, np.ones((1, len(found)), bool), x[None],
                                                    intercept=p.hull == "intercept")[0]:
                continue
            wi = gaussian_weights(d, p.h)
            vals = self._q[found]
            q[i] = (weighted_average(vals, wi) if p.method == "wa"
                    else local_regression(pts, vals[None], wi[None], x[None], p.lwr_fit,
                                          p.lwr_ridge)[0])
            known[i] = True
            idx[i, : len(found)], w[i, : len(found)] = found, wi
        return Prediction(q=q, known=known, neighbours=idx, weights=w)

    def predict_all(self, state, available=None) -> np.ndarray:
        """Predicted values of every action in one state; -inf where not ``available``.

        Args:
            state: the state.
            available: (n_actions,) booleans, the actions that may be taken there (all by
                default).
        """
        x = self._state(state)
        mask = self._available(available)
        if self.compiled:
            return kernels.action_values(x, mask, self._cfg, self._points, self._q, self._tree)
        q = np.full(self.n_actions, -np.inf)
        acts = np.flatnonzero(mask)
        q[acts] = self.predict(np.tile(x, (len(acts), 1)), acts).q
        return q

    def _available(self, available) -> np.ndarray:
        if available is None:
            return self._all
        for trusted in self._trusted:  # read-only masks checked before (the agent's)
            if available is trusted:
                return trusted
        mask = np.asarray(available, dtype=bool)
        if mask.shape != (self.n_actions,) or not mask.any():
            raise ValueError(f"available must be {self.n_actions} booleans with at least one "
                             f"True, got {available!r}")
        if mask is available and not mask.flags.writeable and len(self._trusted) < 8:
            self._trusted.append(mask)  # it cannot change: no need to check it again
        return mask

    # -- Algorithm 2 ---------------------------------------------------------------------------

    def train(self, state, action: int, reward: float, next_state, discount: float,
              available=None) -> float:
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
            available: the actions that may be taken in ``next_state`` (all by default).
        """
        a, x, nxt = self._action(action), self._state(state), self._state(next_state)
        mask = self._available(available)
        if not 0.0 <= discount <= 1.0:
            raise ValueError(f"discount must be in [0, 1], got {discount}")
        if self.compiled:
            self._reserve(1)
            return float(kernels.train(x, a, float(reward), nxt, float(discount), mask,
                                       self._cfg, self._points, self._q, self._actions,
                                       self._tree))
        p = self.params
        q_next = self.predict_all(nxt, mask).max() if discount > 0.0 else 0.0
        pred = self.predict(x[None], [a])
        q_t = pred.q[0]
        q_new = kernels.learning_rule(q_t, reward, discount, q_next, p.alpha)
        used = pred.neighbours[0]
        used_w = pred.weights[0][used >= 0]
        used = used[used >= 0]
        self.add(x, a, q_new)
        self._q[used] = kernels.neighbour_rule(self._q[used], used_w, q_new, p.alpha)
        return float(q_new)

    def train_batch(self, states, actions, rewards, next_states, discounts,
                    available=None) -> np.ndarray:
        """:meth:`train` on m experiences in the order given; returns the new values.

        Args:
            states: (m, state_dim) s_t.
            actions: (m,) a_t.
            rewards: (m,) r.
            next_states: (m, state_dim) s_{t+k}.
            discounts: (m,) the factors on the next values, as :meth:`train` takes them.
            available: (m, n_actions) booleans per experience (all actions by default).
        """
        states, actions = self._queries(states, actions)
        m = len(actions)
        next_states = np.ascontiguousarray(next_states, dtype=float).reshape(m, self.state_dim)
        rewards = np.asarray(rewards, dtype=float).reshape(m)
        discounts = np.asarray(discounts, dtype=float).reshape(m)
        if ((discounts < 0.0) | (discounts > 1.0)).any():
            raise ValueError(f"discounts must be in [0, 1], got {discounts.min()}..."
                             f"{discounts.max()}")
        if available is None:
            available = np.ones((m, self.n_actions), dtype=bool)
        available = np.asarray(available, dtype=bool)
        if available.shape != (m, self.n_actions) or not available.any(axis=1).all():
            raise ValueError(f"available must be ({m}, {self.n_actions}) booleans with a True "
                             "in every row")
        if not self.compiled:
            return np.array([self.train(*e) for e in zip(states, actions, rewards, next_states,
                                                          discounts, available, strict=True)])
        self._reserve(m)
        return kernels.train_batch(states, actions, rewards, next_states, discounts, available,
                                   self._cfg, self._points, self._q, self._actions, self._tree)


def _grow(a: np.ndarray, rows: int) -> np.ndarray:
    """``a`` with ``rows`` more zero rows."""
    return np.concatenate([a, np.zeros((rows,) + a.shape[1:], dtype=a.dtype)])


def warm_up() -> None:
    """Loads (or, the first time on a machine, compiles) every kernel, so no timing includes it.

    numba keeps the compiled code in ``__pycache__`` beside :mod:`hrl.core.kernels`, so only the
    first process on a machine compiles (tens of seconds); later ones load it (under a second).
    """
    for method in METHODS:
        qf = QFunction(2, 2, HedgerParams(method=method, k_min=1))
        for i in range(2 * kernels.LEAF_SIZE + 1):
            qf.add((float(i % 5), float(i % 3)), i % 2, 1.0)
        qf.predict([[1.0, 1.0]], [0])
        qf.neighbours([[1.0, 1.0]], [0])
        qf.train((1.0, 1.0), 0, 1.0, (2.0, 1.0), 0.5)
        qf.train_batch([[1.0, 1.0]], [1], [0.0], [[1.0, 2.0]], [0.5])
