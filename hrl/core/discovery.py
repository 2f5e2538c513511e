"""Sub-goal discovery by diverse density (thesis §4.2, Algorithm 4), and McGovern's original.

After every run the agent's trajectory becomes a *bag* of the distinct states it visited, and
every distinct state ever visited is a *concept*: a candidate sub-goal. Each concept keeps the
logarithm of its diverse density DD′ (eq. 4.20): a bag with discounted return R_n > 0 adds
log R_n + log P(c | B_n⁺) to every concept, with the noisy-or P(c | B⁺) = 1 − Π_j (1 − gauss(B_j,
c, h)) (eqs. 4.12, 4.16); a bag with R_n = 0 would multiply every DD′ by zero and is skipped (and
counted). A new concept starts from the filter of every option's terminal centre, Σ_j log(1 −
gauss(centre_j, c, h)) (eqs. 4.25–4.26, the goal included), plus the evidence of every bag so far
(§4.2.5; ``new_concepts="prior_only"`` is Algorithm 4 line 12's literal reading). The concepts
of maximal DD′ gain ρ ← ρ + 1, every ρ then decays by λ (eq. 4.8); a peak whose ρ exceeds θ_ρ
becomes a sub-goal when the evidence measure ζ = (max log DD′ − min log DD′) / |T| (eq. 4.27)
exceeds θ_ζ (the premature sub-goal filter; off in the 'no filter' condition). Its option is
taught from the stored trajectories (eq. 4.21) and handed to the agent.

McGovern's method (``method="mcgovern"``): binary labels, positive bags (runs that reached the
goal) and negative bags (the others), log DD = Σ⁺ log P(c | B⁺) + Σ⁻ Σ_j log(1 − gauss(B_j, c, h))
(eqs. 4.2, 4.5–4.6), a static filter round the goal and round sub-goals already made, no ζ.

The maths is in small numpy functions (``gauss_matrix``, ``log_noisy_or``, ``log_not_any``);
``_log_noisy_or_kernel`` is their compiled form for many concepts, checked against them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import NamedTuple

import numba
import numpy as np

from hrl.core import checks
from hrl.core.agent import AgentParams, smdp_return
from hrl.core.hedger import HedgerParams
from hrl.core.options import Subgoal, SubgoalOption, check_space, gauss

METHODS = ("thesis", "mcgovern")
NEW_CONCEPTS = ("history", "prior_only")


@dataclasses.dataclass(frozen=True)
class DiscoveryParams:
    """Sub-goal discovery's parameters; the thesis's values are the defaults."""

    method: str = "thesis"
    """``"thesis"`` (Algorithm 4) or ``"mcgovern"`` (McGovern's binary method, Algorithm 3)."""
    lam: float = 0.7
    """Running average gain λ (Table 4.1)."""
    theta_rho: float = 2.0
    """Running average threshold θ_ρ (Table 4.1, printed as θ_λ)."""
    theta_zeta: float = 2.0
    """Premature sub-goal filter threshold θ_ζ (Table 4.1, §4.2.6)."""
    zeta_filter: bool = True
    """Whether the premature sub-goal filter applies (the thesis's 'no filter' turns it off)."""
    h: float = 10.0
    """Bandwidth of the Gaussian kernel of eqs. 4.16, 4.21 and 4.26 (Table 2.1's h)."""
    r_term: float = 1000.0
    """Termination reward of a discovered option (eq. 4.21; as §3.2.4's, the ledger's 1000)."""
    new_concepts: str = "history"
    """How a new concept's DD′ starts: ``"history"`` (the filter and every bag so far, §4.2.5)
    or ``"prior_only"`` (the filter alone, Algorithm 4 line 12)."""
    zeta_base: float = math.e
    """The logarithm's base in which ζ is measured against θ_ζ (the thesis does not say; the
    natural logarithm by default, 10 as an ablation)."""
    static_radius: float = 20.0
    """McGovern's static filter: no sub-goal within this many metres of the goal or of a
    sub-goal already made (a designer's choice: twice h)."""
    space: str = "state"
    """Where the concepts live: the states themselves, or a space the environment maps them
    into (the humanoid field's ``"pose"``: position and heading); the options made live there
    too, and their policies learn over the states."""

    def __post_init__(self):
        own = "DiscoveryParams"
        checks.choice(own, "method", self.method, METHODS)
        checks.number(own, "lam", self.lam, low=0, high=1, low_open=True, high_open=True)
        checks.number(own, "theta_rho", self.theta_rho)
        checks.number(own, "theta_zeta", self.theta_zeta)
        checks.flag(own, "zeta_filter", self.zeta_filter)
        checks.bandwidth(own, "h", self.h)
        checks.number(own, "r_term", self.r_term, low=0, low_open=True)
        checks.choice(own, "new_concepts", self.new_concepts, NEW_CONCEPTS)
        checks.number(own, "zeta_base", self.zeta_base, low=1, low_open=True)
        checks.number(own, "static_radius", self.static_radius, low=0)

    def finder(self, goal, n_actions: int, hedger: HedgerParams, agent_params: AgentParams,
               project: Callable[[np.ndarray], np.ndarray] | None = None) -> Discovery:
        """A :class:`Discovery` with these parameters (its arguments as Discovery's)."""
        return Discovery(self, goal, n_actions, hedger, agent_params, project)


# -- the maths, plain ----------------------------------------------------------------------------

def gauss_matrix(points: np.ndarray, centres: np.ndarray, h: float) -> np.ndarray:
    """gauss(p, c, h) = exp(−|p − c|² / h²) for every point (rows) and centre (columns)."""
    d2 = ((points[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2)
    return np.exp(-d2 / (h * h))


def log_noisy_or(bag: np.ndarray, concepts: np.ndarray, h: float) -> np.ndarray:
    """The noisy-or, log P(c | B⁺) = log(1 − Π_j (1 − gauss(B_j, c, h))), per concept (eq. 4.12).

    Computed in logs, stably: with s = Σ_j log1p(−g_j) ≤ 0, log P = log(−expm1(s)); s = −∞
    (a bag state on the concept) gives 0, tiny g gives log(Σ g) without underflow to −∞ until
    the Gaussians themselves underflow.
    """
    with np.errstate(divide="ignore"):
        s = np.log1p(-gauss_matrix(concepts, bag, h)).sum(axis=1)
        return np.log(-np.expm1(s))


def log_not_any(bag: np.ndarray, concepts: np.ndarray, h: float) -> np.ndarray:
    """The negative bag's log P(c | B⁻) = Σ_j log(1 − gauss(B_j, c, h)), per concept (eq. 4.13)."""
    with np.errstate(divide="ignore"):
        return np.log1p(-gauss_matrix(concepts, bag, h)).sum(axis=1)


def zeta(log_dd: np.ndarray, runs: int, base: float = math.e) -> float:
    """ζ = (max log DD′ − min log DD′) / |T| over the finite values (eq. 4.27).

    ``log_dd`` holds natural logarithms; ζ is given in the logarithm of ``base``.
    """
    finite = log_dd[np.isfinite(log_dd)]
    if runs < 1 or finite.size == 0:
        return 0.0
    return float((finite.max() - finite.min()) / runs / math.log(base))


@numba.njit(cache=True)
def _log_noisy_or_kernel(bag, concepts, h, negative):
    """Compiled ``log_noisy_or`` (``negative``: ``log_not_any``) for many concepts."""
    n, m, dim = concepts.shape[0], bag.shape[0], concepts.shape[1]
    out = np.empty(n)
    inv = 1.0 / (h * h)
    for i in range(n):
        s = 0.0
        for j in range(m):
            d2 = 0.0
            for k in range(dim):
                diff = concepts[i, k] - bag[j, k]
                d2 += diff * diff
            g = math.exp(-d2 * inv)
            if g >= 1.0:
                s = -np.inf
                break
            s += math.log1p(-g)
        if negative:
            out[i] = s
        elif s == -np.inf:
            out[i] = 0.0
        else:
            v = -math.expm1(s)
            out[i] = math.log(v) if v > 0.0 else -np.inf
    return out


def bag_evidence(bag: np.ndarray, concepts: np.ndarray, h: float, negative: bool = False
                 ) -> np.ndarray:
    """``log_noisy_or`` (or ``log_not_any`` if ``negative``) for every concept, compiled."""
    if len(concepts) == 0:
        return np.zeros(0)
    return _log_noisy_or_kernel(np.ascontiguousarray(bag, dtype=float),
                                np.ascontiguousarray(concepts, dtype=float), float(h),
                                bool(negative))


# -- teaching a new option (§4.2.5) -----------------------------------------------------------

class Cut(NamedTuple):
    """A stored trajectory cut after its state closest to a sub-goal (§4.2.5)."""

    states: np.ndarray
    """The states up to and including the closest one."""
    actions: np.ndarray
    """The actions between them."""
    rewards: np.ndarray
    """Eq. 4.21's rewards: r_term·gauss on the step into the closest state, 0 before it."""
    points: np.ndarray
    """The states in discovery's space (the states themselves unless it maps them)."""


def cut_trajectories(trajectories, goal: np.ndarray, h: float, r_term: float) -> list[Cut]:
    """Each stored trajectory cut after its state closest to ``goal``, with eq. 4.21's reward.

    ``trajectories``: (states (k+1, dim), actions (k,)) pairs, or (states, actions, points)
    with the states mapped into discovery's space, where ``goal`` and the distances live.
    Trajectories whose closest state is their first give no cut.
    """
    out = []
    for states, actions, *rest in trajectories:
        points = rest[0] if rest else states
        i = int(np.argmin(((points - goal) ** 2).sum(axis=1)))
        if i == 0:
            continue
        rewards = np.zeros(i)
        rewards[-1] = r_term * gauss(points[i], goal.tolist(), h)
        out.append(Cut(states[: i + 1], actions[:i], rewards, points[: i + 1]))
    return out


def bounding_box(cut: list[Cut]) -> tuple[tuple[float, float], ...]:
    """The initiation set: the bounding box of every cut trajectory's points but its last.

    As (low, high) bounds with ``low <= s < high``: high is the next float above the maximum.
    """
    points = np.concatenate([c.points[:-1] for c in cut])
    lo, hi = points.min(axis=0), points.max(axis=0)
    return tuple((float(a), float(np.nextafter(b, np.inf))) for a, b in zip(lo, hi, strict=True))


def teach(option: Subgoal, cut: list[Cut], gamma: float) -> None:
    """Replays the cut trajectories into the option's learner.

    Newest trajectory first, each newest step first (the reverse experience cache); the last
    step of each is terminal.
    """
    for states, actions, rewards, _ in reversed(cut):
        discounts = np.full(len(actions), gamma)
        discounts[-1] = 0.0
        option.learner.learn_trajectory(states, actions, rewards, discounts)


# -- the discoverer ----------------------------------------------------------------------------

class Discovery:
    """Sub-goal discovery for one experiment, run after every run (the engine's end-of-run hook).

    Args:
        params: discovery's parameters.
        goal: the task's goal as a state (the top level's terminal state, filtered like an
            option's; McGovern's static filter is ``static_radius`` round it).
        n_actions, hedger, agent_params: for the options it makes (the top level's, as the
            uninitialised to-door's).
        project: maps states into ``params.space`` (None: the states themselves).
    """

    def __init__(self, params: DiscoveryParams, goal, n_actions: int, hedger: HedgerParams,
                 agent_params: AgentParams,
                 project: Callable[[np.ndarray], np.ndarray] | None = None):
        check_space("discovery's concepts", params.space, project)
        self.params = params
        self._project = project
        self.state_dim = len(goal)
        self.goal = self._points(np.asarray(goal, dtype=float)[None])[0]
        self.n_actions, self.hedger, self.agent_params = n_actions, hedger, agent_params
        dim = len(self.goal)
        self.concepts = np.zeros((0, dim))
        self.log_dd = np.zeros(0)
        self.rho = np.zeros(0)
        self._index: dict[tuple, int] = {}
        self.bags: list[tuple[np.ndarray, float, bool]] = []   # (bag, R, reached) per run
        self.trajectories: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self.centres = [self.goal.copy()]
        self.subgoals: list[np.ndarray] = []
        self.skipped = 0
        self.runs = 0

    def _points(self, states: np.ndarray) -> np.ndarray:
        """States (n, state_dim) in discovery's space."""
        return states if self._project is None else self._project(states)

    def _evidence(self, bag: np.ndarray, R: float, reached: bool, concepts: np.ndarray
                  ) -> np.ndarray | None:
        """What one bag adds to the log DD′ of ``concepts`` (None: it carries no evidence)."""
        h = self.params.h
        if self.params.method == "mcgovern":
            return bag_evidence(bag, concepts, h, negative=not reached)
        if R <= 0.0:
            return None
        return math.log(R) + bag_evidence(bag, concepts, h)

    def _filter(self, concepts: np.ndarray, centres) -> np.ndarray:
        """Σ_j log(1 − gauss(centre_j, c, h)) (eq. 4.26): the probabilistic filter."""
        if self.params.method == "mcgovern" or not len(centres):
            return np.zeros(len(concepts))
        return bag_evidence(np.array(centres), concepts, self.params.h, negative=True)

    def after_run(self, states: np.ndarray, actions: np.ndarray, rewards, reached: bool,
                  gamma: float) -> list[np.ndarray]:
        """Learns from one run; returns the sub-goals it makes now.

        Their options, taught and ready, are in ``self.new_options``.
        """
        p = self.params
        self.runs += 1
        self.new_options: list[Subgoal] = []
        points = self._points(states)
        self.trajectories.append((states, np.asarray(actions), points))
        bag = np.unique(points, axis=0)
        R = smdp_return(rewards, gamma)[0]  # eq. 4.14's R_i; its power scales all DD′ alike
        evidence = self._evidence(bag, R, reached, self.concepts)
        if evidence is None:
            self.skipped += 1
        else:
            self.log_dd += evidence
        self.bags.append((bag, R, reached))
        new = np.array([s for s in bag if tuple(s) not in self._index]).reshape(-1, bag.shape[1])
        if len(new):
            start = self._filter(new, self.centres)
            history = self.bags if p.new_concepts == "history" else []
            for b, r, ok in history:
                e = self._evidence(b, r, ok, new)
                if e is not None:
                    start = start + e
            for s in new:
                self._index[tuple(s)] = len(self._index)
            self.concepts = np.vstack([self.concepts, new])
            self.log_dd = np.concatenate([self.log_dd, start])
            self.rho = np.concatenate([self.rho, np.zeros(len(new))])
        self.zeta = zeta(self.log_dd, self.runs, p.zeta_base)
        made = []
        eligible = self._eligible()
        finite = np.where(eligible & np.isfinite(self.log_dd), self.log_dd, -np.inf)
        top = finite.max() if finite.size else -np.inf
        if np.isfinite(top):
            for i in np.flatnonzero(finite == top):
                self.rho[i] += 1.0
                passes = self.rho[i] > p.theta_rho and (
                    p.method == "mcgovern" or not p.zeta_filter or self.zeta > p.theta_zeta)
                if passes and not made:   # at most one new option per run
                    made.append(self.concepts[i].copy())
        made = [g for g in made if self._make_option(g, gamma)]
        self.rho *= p.lam
        self.peak = self.concepts[int(np.argmax(finite))].copy() if np.isfinite(top) else None
        return made

    def _eligible(self) -> np.ndarray:
        """Concepts that may become sub-goals (McGovern: outside the static filter)."""
        if self.params.method != "mcgovern":
            return np.ones(len(self.concepts), dtype=bool)
        ok = np.ones(len(self.concepts), dtype=bool)
        for c in [self.goal, *self.subgoals]:
            ok &= ((self.concepts - c) ** 2).sum(axis=1) > self.params.static_radius ** 2
        return ok

    def _make_option(self, g: np.ndarray, gamma: float) -> bool:
        """Makes and teaches the option for sub-goal ``g`` (False if no trajectory leads there)."""
        p = self.params
        cut = cut_trajectories(self.trajectories, g, p.h, p.r_term)
        if not cut:
            return False
        spec = SubgoalOption(name=f"subgoal-{len(self.subgoals) + 1}",
                             centre=tuple(float(v) for v in g), initiation=bounding_box(cut),
                             h=p.h, r_term=p.r_term, space=p.space)
        option = Subgoal(spec, self.n_actions, self.hedger, self.agent_params, None,
                         self.state_dim, self._project)
        teach(option, cut, gamma)
        self.subgoals.append(g)
        self.centres.append(g)
        if p.method != "mcgovern":
            self.log_dd = self.log_dd + self._filter(self.concepts, [g])
        self.new_options.append(option)
        return True

    def record(self) -> dict:
        """The run's record: log DD′'s extremes, ζ, the peak concept and the options made."""
        finite = self.log_dd[np.isfinite(self.log_dd)]
        peak = self.peak if self.peak is not None else np.full(len(self.goal), np.nan)
        return {"log_dd_min": float(finite.min()) if finite.size else float("nan"),
                "log_dd_max": float(finite.max()) if finite.size else float("nan"),
                "zeta": self.zeta, "peak_x": float(peak[0]), "peak_y": float(peak[1]),
                "concepts": len(self.concepts), "subgoals": len(self.subgoals),
                "skipped_bags": self.skipped}
