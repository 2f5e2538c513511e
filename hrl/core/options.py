"""Options ⟨I, π, β⟩ (thesis §3.2.2–3.2.4): primitive options, and sub-goal options that learn.

A *primitive option* wraps one action: available everywhere, it takes its action and ends after
one step (β = 1). A *sub-goal option* such as to-door is available where its initiation set
holds, ends after each step with probability β(s′) = gauss(s′, c, h) (and always outside its
initiation set), and learns its own policy as a separate SMDP over the primitive actions
(§3.2.4): its own HEDGER and reverse experience cache, the reward r_term·gauss(s′, c, h) when it
terminates at s′ and 0 on every other step.

``SubgoalOption`` is the frozen configuration an experiment holds; ``Subgoal`` is the option at
run time.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from hrl.core import checks
from hrl.core.agent import AgentParams, Experience, Learner, execute
from hrl.core.hedger import HedgerParams

#: How a sub-goal option's sub-task pays at termination (``SubgoalOption.reward``).
REWARDS = ("termination", "gauss")

Bound = tuple[float | None, float | None]
"""(low, high) of one state coordinate: low <= s_i < high; None is unbounded."""


def check_space(what: str, space: str, project: Callable | None) -> None:
    """A ValueError unless ``project`` maps states into ``space`` (None exactly for 'state')."""
    if (project is None) != (space == "state"):
        raise ValueError(f"{what} lives in the space {space!r}: give the map into it as "
                         "project (and none for 'state')")


@dataclasses.dataclass(frozen=True)
class SubgoalOption:
    """A sub-goal option's configuration (Table 3.1 for to-door)."""

    name: str
    """How the book and the tables call it."""
    centre: tuple[float, ...]
    """The sub-goal c: β and the termination reward are Gaussian in the distance to it."""
    initiation: tuple[Bound, ...]
    """The initiation set I, one (low, high) bound per state coordinate."""
    h: float = 10.0
    """Width of the Gaussian (Table 2.1's h)."""
    r_term: float = 1000.0
    """The option's reward for terminating (§3.2.4; its value is not given, the ledger's)."""
    reward: str = "termination"
    """How the sub-task pays: ``"termination"``, r_term whenever the option terminates, so
    that the expected reward of a step is β(s′)·r_term as §3.2.4 defines it; or ``"gauss"``,
    r_term·gauss(s′, c, h) at termination (an ablation: the Gaussian then counts twice)."""
    pretrain_runs: int = 0
    """0: the policy is learned during the task (uninitialised). Otherwise it is learned first
    on the sub-task alone for this many runs, then frozen (pre-initialised)."""
    greedy: bool = False
    """Whether the frozen policy acts purely greedily (an ablation; ε-greedy by default)."""
    space: str = "state"
    """Where ``centre`` and ``initiation`` live: ``"state"``, the agent's state itself, or a
    space the environment maps states into (the humanoid field's ``"field"`` position or
    ``"pose"``, see its configuration's ``project``). The option's policy always learns over
    the states."""

    def __post_init__(self):
        own = f"SubgoalOption({self.name!r})"
        checks.sequence(own, "centre", self.centre)
        if not isinstance(self.initiation, (tuple, list)) or len(self.initiation) != len(
                self.centre):
            checks.fail(own, "initiation", self.initiation,
                        "one bound (low, high) per coordinate of the "
                        f"{len(self.centre)}-dimensional centre")
        for i, bound in enumerate(self.initiation):
            if not isinstance(bound, (tuple, list)) or len(bound) != 2:
                checks.fail(own, f"initiation[{i}]", bound, "a bound (low, high)")
            for end, value in zip(("low", "high"), bound, strict=True):
                if value is not None:
                    checks.number(own, f"initiation[{i}] {end}", value)
            low, high = bound
            if low is not None and high is not None and not low < high:
                checks.fail(own, f"initiation[{i}]", bound,
                            "a non-empty bound: low < high, or None for unbounded")
        checks.bandwidth(own, "h", self.h)
        checks.number(own, "r_term", self.r_term, low=0, low_open=True)
        checks.choice(own, "reward", self.reward, REWARDS)
        checks.number(own, "pretrain_runs", self.pretrain_runs, low=0, integer=True)
        checks.flag(own, "greedy", self.greedy)
        if self.greedy and not self.pretrain_runs:
            checks.fail(own, "greedy", self.greedy, "False for a policy learned during the task "
                        "(greedy applies to a pre-initialised, frozen one: set pretrain_runs)")


def _values(state) -> list[float]:
    return state.tolist() if isinstance(state, np.ndarray) else state


def inside(state, bounds: tuple[Bound, ...]) -> bool:
    """Whether ``state`` (an array or a list) lies in the box: low <= s_i < high for all i."""
    for s, (low, high) in zip(_values(state), bounds, strict=True):
        if (low is not None and s < low) or (high is not None and s >= high):
            return False
    return True


def inside_all(points: np.ndarray, bounds: tuple[Bound, ...]) -> np.ndarray:
    """:func:`inside` for every row of ``points`` (n, d) at once, as (n,) booleans."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != len(bounds):
        raise ValueError(f"points must be (n, {len(bounds)}), got shape {points.shape}")
    keep = np.ones(len(points), dtype=bool)
    for i, (low, high) in enumerate(bounds):  # as inside's tests, negated: the same for any value
        if low is not None:
            keep &= ~(points[:, i] < low)
        if high is not None:
            keep &= ~(points[:, i] >= high)
    return keep


def gauss(state, centre, h: float) -> float:
    """The Gaussian kernel of eq. 2.24 at ``state`` around ``centre``: exp(−(|s − c| / h)²)."""
    d2 = sum((s - c) ** 2 for s, c in zip(_values(state), centre, strict=True))
    return math.exp(-d2 / (h * h))


class Primitive:
    """The primitive option of one action: I = S, π = the action, β = 1 (§3.2.2)."""

    primitive = True
    everywhere = True

    def __init__(self, action: int, name: str):
        self.action, self.name = action, name

    def available(self, state) -> bool:
        """I = S: always."""
        return True

    def available_all(self, states: np.ndarray) -> np.ndarray:
        """:meth:`available` for each of ``states``: all True."""
        return np.ones(len(states), dtype=bool)

    def termination(self, state) -> float:
        """β = 1."""
        return 1.0

    def terminates(self, state, rng) -> bool:
        """Always, without drawing from ``rng``."""
        return True

    def act(self, state) -> int:
        """π: its action."""
        return self.action

    def observe(self, state, action, next_state, terminated) -> None:
        """Nothing to learn."""

    def end_execution(self) -> None:
        """Nothing to end."""

    def end_run(self) -> None:
        """Nothing to end."""


class Subgoal:
    """A sub-goal option at run time, with its own ε-greedy HEDGER learner over actions.

    Args:
        spec: its configuration.
        n_actions: the primitive actions its policy chooses among.
        hedger, params: its learner's parameters (the top level's, by the ledger's reading).
        rng: the generator its learner explores with.
        state_dim: the states' dimension (that of ``spec.centre`` by default).
        project: maps a state into ``spec.space`` (None: the state itself).
    """

    primitive = False
    everywhere = False

    def __init__(self, spec: SubgoalOption, n_actions: int, hedger: HedgerParams,
                 params: AgentParams, rng: np.random.Generator, state_dim: int | None = None,
                 project: Callable[[np.ndarray], np.ndarray] | None = None):
        check_space(f"option {spec.name!r}", spec.space, project)
        self.spec, self.name = spec, spec.name
        self.project = project
        """The map from states into the option's space (None: the states themselves)."""
        dim = len(spec.centre) if state_dim is None else state_dim
        self.learner = Learner(n_actions, dim, hedger, params, rng)

    def point(self, state: np.ndarray) -> list[float]:
        """Where ``state`` lies in the option's space, as a list."""
        return _values(state if self.project is None else self.project(state))

    def available(self, state: np.ndarray) -> bool:
        """S ∈ I."""
        return inside(self.point(state), self.spec.initiation)

    def available_all(self, states: np.ndarray) -> np.ndarray:
        """:meth:`available` for each of ``states`` (n, state_dim), as (n,) booleans."""
        if self.project is not None:
            return np.array([self.available(s) for s in states], dtype=bool)
        return inside_all(states, self.spec.initiation)

    def termination(self, state: np.ndarray) -> float:
        """β(s): gauss(s, c, h) inside I, 1 outside."""
        xs = self.point(state)  # once, for both tests
        if not inside(xs, self.spec.initiation):
            return 1.0
        return gauss(xs, self.spec.centre, self.spec.h)

    def terminates(self, state: np.ndarray, rng: np.random.Generator) -> bool:
        """Draws whether the option ends in ``state`` (no draw where β is 0 or 1)."""
        beta = self.termination(state)
        return beta >= 1.0 or (beta > 0.0 and rng.random() < beta)

    def reward(self, state: np.ndarray) -> float:
        """The sub-task's reward for terminating in ``state``.

        r_term, or r_term·gauss(s, c, h) with ``reward="gauss"``.
        """
        if self.spec.reward == "gauss":
            return self.spec.r_term * gauss(self.point(state), self.spec.centre, self.spec.h)
        return self.spec.r_term

    def act(self, state: np.ndarray) -> int:
        """π: its learner's ε-greedy (or, frozen greedy, greedy) action."""
        return self.learner.act(state)

    def observe(self, state, action, next_state, terminated: bool) -> None:
        """Learns from one step of its sub-task: the termination reward, else 0 and γ."""
        if terminated:
            self.learner.observe(Experience(state, action, self.reward(next_state), next_state,
                                            0.0))
        else:
            self.learner.observe(Experience(state, action, 0.0, next_state,
                                            self.learner.q.params.gamma))

    def end_execution(self) -> None:
        """An execution ended: the sub-task's run ends with it."""
        self.learner.end_run()

    def end_run(self) -> None:
        """Nothing beyond the executions' ends."""

    def freeze(self) -> None:
        """Stops learning; acts ε-greedily, or greedily if its configuration says so."""
        self.learner.learning = False
        self.learner.greedy = self.spec.greedy


def primitives(action_names) -> list[Primitive]:
    """One primitive option per action."""
    return [Primitive(a, name) for a, name in enumerate(action_names)]


def pretrain(option: Subgoal, env, runs: int, rng: np.random.Generator) -> np.ndarray:
    """Learns ``option``'s policy on its sub-task alone, then freezes it (pre-initialised).

    Each of the ``runs`` runs starts where ``env`` starts a run and executes the option until it
    terminates or the environment cuts the run; ``rng`` is the pre-training's own generator,
    for exploring and for the terminations. Returns the primitive steps of each run.
    """
    task_rng = option.learner.rng
    option.learner.rng = rng
    steps = np.zeros(runs, dtype=np.int64)
    for r in range(runs):
        state = env.reset().observation
        if not option.available(state):
            raise ValueError(f"option {option.name!r} cannot be pre-trained from {state}: the "
                             "environment's starts must lie in its initiation set")
        steps[r] = len(execute(env, option, state, rng).states)
    option.learner.rng = task_rng
    option.freeze()
    return steps
