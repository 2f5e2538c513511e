"""HEDGER: nearest-neighbour Q-value prediction and training (thesis §2.2.6, Algorithms 1 and 2).

A Q-function is a set of samples (state, q) for each action. A prediction for (s, a) takes the
at most ``k_max`` nearest samples of action a within ``d_max`` of s; with fewer than ``k_min`` of
them, or with s outside the ellipse round them (Cook's hidden-extrapolation test, eq. 2.20), the
prediction is *unknown* and returns ``q_default``. Otherwise it is the Gaussian-weighted average
of the neighbours' values (WA, eq. 2.26) or a locally weighted linear regression (LWR, eqs.
2.21–2.25). Training (Algorithm 2) adds the new value as a sample and pulls the neighbours used in
the prediction towards it.

The maths is written twice, on purpose. :mod:`hrl.core.reference` states it plainly, by brute
force and pseudo-inverses: the reference that a reader follows and that the tests check the fast
path against. :class:`QFunction` holds the samples and runs the compiled kernels of
:mod:`hrl.core.kernels`, which compute the same numbers one query at a time
(``QFunction(..., compiled=False)`` runs the reference instead, for tests and benchmarks).
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from hrl.core import checks, kernels, reference

METHODS = ("wa", "lwr")
HULLS = ("intercept", "origin", "none")
LWR_FITS = ("minnorm", "lstsq", "ridge")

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
        cfg[kernels.RANK_RTOL], cfg[kernels.HULL_RTOL] = reference.RANK_RTOL, reference.HULL_RTOL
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
        found, d = reference.nearest(self.states[own], x, self.params.k_max, self.params.d_max)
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
            mask = np.ones((1, len(found)), bool)
            if p.hull != "none" and not reference.hull_inside(
                    pts, mask, x[None], intercept=p.hull == "intercept")[0]:
                continue
            wi = reference.gaussian_weights(d, p.h)
            vals = self._q[found]
            q[i] = (reference.weighted_average(vals, wi) if p.method == "wa"
                    else reference.local_regression(pts, vals[None], wi[None], x[None],
                                                    p.lwr_fit, p.lwr_ridge)[0])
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
        q_new = reference.learning_rule(q_t, reward, discount, q_next, p.alpha)
        used = pred.neighbours[0]
        used_w = pred.weights[0][used >= 0]
        used = used[used >= 0]
        self.add(x, a, q_new)
        self._q[used] = reference.neighbour_rule(self._q[used], used_w, q_new, p.alpha)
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
