"""The agent: ε-greedy HEDGER learners over options, and the one loop that runs them (§2.2, §3.2).

A ``Learner`` acts ε-greedily on a HEDGER Q-function among the choices available in a state. Its
experiences go on a stack; when a non-zero reward arrives the stack is replayed newest first
through Algorithm 2 and emptied (Smart's reverse experience cache). With the default
``replay="reward"`` that is the only learning: nothing is learned during a run, and a run that
ends without reward leaves nothing (§2.5).

An ``Agent`` is a top-level learner over options (:mod:`hrl.core.options`). ``run_episode`` lets it
choose an option among those whose initiation set holds, runs the option's policy step by step
until it terminates, and trains the top level with the SMDP update of eq. 3.9. With primitive
options only, this is exactly the flat learner of chapter 2: one step per decision, discount γ.
"""

from __future__ import annotations

import dataclasses
import time
from typing import NamedTuple

import dm_env
import numpy as np

from hrl.core import checks
from hrl.core.hedger import HedgerParams, QFunction

REPLAYS = ("reward", "episode_end", "online")
#: How a greedy choice among equal values is made: ``"random"`` (uniformly, the ledger's) or
#: ``"first"`` (the lowest index: the actions' order up, down, left, right, or the options').
TIES = ("random", "first")


@dataclasses.dataclass(frozen=True)
class AgentParams:
    """The learning loop's parameters."""

    epsilon: float = 0.1
    """Exploration rate ε (Table 2.1)."""
    replay: str = "reward"
    """When the experience stack is replayed: ``"reward"`` (on a non-zero reward, the ledger's),
    ``"episode_end"`` (also at the end of every run) or ``"online"`` (train on every step as it
    happens, and replay the stack on a reward)."""
    ties: str = "random"
    """How the greedy choice breaks ties between equal values: ``"random"`` (uniformly, the
    ledger's reading; the thesis does not say) or ``"first"`` (the lowest index)."""

    def __post_init__(self):
        checks.number("AgentParams", "epsilon", self.epsilon, low=0, high=1)
        checks.choice("AgentParams", "replay", self.replay, REPLAYS)
        checks.choice("AgentParams", "ties", self.ties, TIES)


def greedy_action(q_values: np.ndarray, rng: np.random.Generator, ties: str = "random") -> int:
    """Index of a greedy entry; ties broken at random with ``rng``, or by the lowest index.

    Ties are broken uniformly at random, or with ``ties="first"`` by the lowest index. The
    generator is drawn from only when there is a tie broken at random (plain Python: for a
    handful of values it is several times faster than numpy).
    """
    values = q_values.tolist()
    top = max(values)
    best = [i for i, v in enumerate(values) if v == top]
    if len(best) == 1 or ties == "first":
        return best[0]
    return best[int(rng.integers(len(best)))]


def smdp_return(rewards, gamma: float) -> tuple[float, float]:
    """The discounted reward of an option that ran ``k = len(rewards)`` steps, and γ^k.

    R = Σ_{i=1..k} γ^{i−1} r_{t+i} (eq. 3.9 as the ledger reads it); γ^k discounts the value of
    the state the option ended in. For k = 1 this is (r, γ): the one-step update of chapter 2.
    """
    if len(rewards) == 1:  # a primitive step: (r, γ) exactly as the loop below gives it
        return 0.0 + float(rewards[0]), gamma
    total, discount = 0.0, 1.0
    for r in rewards:
        total += discount * float(r)
        discount *= gamma
    return total, discount


class Experience(NamedTuple):
    """One experience (s, o, R, s′): a step, or a whole option's execution (SMDP)."""

    state: np.ndarray
    action: int
    """The action, or at the top level the option, chosen in ``state``."""
    reward: float
    """The (discounted) reward received until ``next_state``."""
    next_state: np.ndarray
    discount: float
    """γ^k on the next value; 0 where ``next_state`` is terminal."""
    next_available: np.ndarray | None = None
    """The choices available in ``next_state`` (None: all), over which eq. 3.9 maximises."""


class Learner:
    """An ε-greedy HEDGER learner with a reverse experience cache.

    Args:
        n_actions: number of choices (actions, or options at the top level).
        state_dim: dimension of the observations.
        hedger: HEDGER's parameters.
        params: the learning loop's parameters.
        rng: the generator for exploration and tie-breaking.
    """

    def __init__(self, n_actions: int, state_dim: int, hedger: HedgerParams,
                 params: AgentParams, rng: np.random.Generator):
        self.q = QFunction(n_actions, state_dim, hedger)
        self.params = params
        self.rng = rng
        self.learning = True
        """Whether experiences are learned from; a frozen learner only acts."""
        self.greedy = False
        """Whether to act purely greedily (no exploration)."""
        self._stack: list[Experience] = []

    def act(self, state: np.ndarray, available: np.ndarray | None = None) -> int:
        """Chooses ε-greedily among the ``available`` choices (all if None).

        The predictions are skipped when exploring; exploring picks uniformly among the
        available choices.
        """
        if not self.greedy and self.rng.random() < self.params.epsilon:
            if available is None:
                return int(self.rng.integers(self.q.n_actions))
            choices = np.flatnonzero(available)
            return int(choices[self.rng.integers(len(choices))])
        return greedy_action(self.q.predict_all(state, available), self.rng, self.params.ties)

    def observe(self, experience: Experience) -> None:
        """Pushes an experience; trains on it at once if online; replays the stack on reward."""
        if not self.learning:
            return
        if self.params.replay == "online":
            self._train(experience)
        self._stack.append(experience)
        if experience.reward != 0.0:
            self.replay()

    def end_run(self) -> None:
        """Ends a run: replays what is left if ``replay="episode_end"``, then drops the stack."""
        if self.params.replay == "episode_end":
            self.replay()
        self._stack.clear()

    def replay(self) -> None:
        """Replays the stacked experiences newest first through Algorithm 2 and empties it."""
        if not self._stack:
            return
        batch = self._stack[::-1]
        self._stack.clear()
        available = None
        if any(e.next_available is not None for e in batch):
            every = np.ones(self.q.n_actions, dtype=bool)
            available = np.array([every if e.next_available is None else e.next_available
                                  for e in batch])
        self.q.train_batch(np.array([e.state for e in batch]), [e.action for e in batch],
                           [e.reward for e in batch], np.array([e.next_state for e in batch]),
                           [e.discount for e in batch], available)

    def learn(self, experiences: list[Experience]) -> None:
        """Replays ``experiences`` (given oldest first) newest first.

        As the reverse experience cache does at a reward; what the stack held is replayed too.
        """
        self._stack.extend(experiences)
        self.replay()

    def learn_trajectory(self, states: np.ndarray, actions: np.ndarray, rewards: np.ndarray,
                         discounts: np.ndarray) -> None:
        """:meth:`learn` for one trajectory given as arrays, oldest step first.

        ``states`` (k+1, dim) are s_0..s_k, ``actions``, ``rewards`` and ``discounts`` (k,) the
        steps' a_t, r_t and factors; every next state may take every choice.
        """
        k = len(actions)
        if self._stack:  # the stack's experiences come after these: learn's own order
            self.learn([Experience(states[t], int(actions[t]), float(rewards[t]), states[t + 1],
                                   float(discounts[t])) for t in range(k)])
            return
        newest = slice(k - 1, None, -1)
        self.q.train_batch(states[:k][newest], actions[newest], rewards[newest],
                           states[1:][newest], discounts[newest])

    def _train(self, e: Experience) -> None:
        self.q.train(e.state, e.action, e.reward, e.next_state, e.discount, e.next_available)


class Agent:
    """The options agent: a top-level ``Learner`` over ``options``.

    Args:
        options: the options, primitive ones first (:mod:`hrl.core.options`); the top level's choice
            ``i`` is ``options[i]``.
        state_dim: dimension of the observations.
        hedger: HEDGER's parameters of the top level.
        params: the learning loop's parameters of the top level.
        rng: the generator for exploration, tie-breaking and the options' terminations.
    """

    def __init__(self, options, state_dim: int, hedger: HedgerParams, params: AgentParams,
                 rng: np.random.Generator):
        if not options:
            raise ValueError("an agent needs at least one option")
        self.options = list(options)
        self.top = Learner(len(self.options), state_dim, hedger, params, rng)
        self.rng = rng
        self.everywhere = all(o.everywhere for o in self.options)
        """Whether every option may be taken in every state (primitive options only)."""
        self._conditional = [o for o in self.options if not o.everywhere]
        self._masks: dict[tuple[bool, ...], tuple[np.ndarray, bool]] = {}

    def add_option(self, option) -> int:
        """Offers a new option from now on (sub-goal discovery); returns its index."""
        option.learner.rng = self.rng
        self.options.append(option)
        index = self.top.q.add_action()
        self.everywhere = False
        self._conditional.append(option)
        self._masks.clear()
        return index

    @property
    def q(self) -> QFunction:
        """The top level's Q-function over options."""
        return self.top.q

    @property
    def gamma(self) -> float:
        """The discount factor γ."""
        return self.top.q.params.gamma

    def available(self, state: np.ndarray) -> np.ndarray | None:
        """The options whose initiation set holds ``state`` (None: all, as with primitives)."""
        return self.choices(state)[0]

    def available_all(self, states: np.ndarray) -> np.ndarray | None:
        """:meth:`available` for each of ``states``: (n, options) booleans (None: all)."""
        if self.everywhere:
            return None
        return np.column_stack([o.available_all(states) for o in self.options])

    def choices(self, state: np.ndarray) -> tuple[np.ndarray | None, bool]:
        """``available(state)``, and whether a non-primitive option is among them."""
        if self.everywhere:
            return None, False
        key = tuple([o.available(state) for o in self._conditional])
        found = self._masks.get(key)
        if found is None:  # one read-only array per combination, shared by the experiences
            it = iter(key)
            mask = np.array([True if o.everywhere else next(it) for o in self.options])
            if not mask.any():
                raise ValueError(f"no option is available in state {state}: every agent needs "
                                 "options whose initiation sets cover the state space")
            mask.flags.writeable = False
            found = self._masks[key] = (mask, any(key))
        return found

    def end_run(self) -> None:
        """Ends a run for the top level and every learning option."""
        self.top.end_run()
        for option in self.options:
            option.end_run()


class Execution(NamedTuple):
    """One execution of an option: what it saw and how it ended."""

    timestep: dm_env.TimeStep
    """The environment's last time step."""
    rewards: list[float]
    """The environment's reward of each of its k primitive steps."""
    states: list[np.ndarray]
    """The k states it visited after the one it started in."""
    actions: list[int]
    """The k primitive actions it took."""


def execute(env: dm_env.Environment, option, state: np.ndarray, rng: np.random.Generator
            ) -> Execution:
    """Runs ``option`` from ``state`` until it terminates (β) or the run ends.

    After each primitive step the option terminates with probability β(s′) (``rng`` is drawn
    from only where 0 < β < 1), whatever the environment did; a learning option learns from
    each step of its own sub-task. The execution ends when the option terminates or the run
    ends (at the goal, or cut): then the sub-task's run ends too, rewarded only if the option
    terminated.
    """
    rewards, states, actions = [], [], []
    while True:
        action = option.act(state)
        ts = env.step(action)
        next_state = ts.observation
        rewards.append(float(ts.reward))
        states.append(next_state)
        actions.append(action)
        terminated = option.terminates(next_state, rng)
        option.observe(state, action, next_state, terminated)
        state = next_state
        if terminated or ts.last():
            option.end_execution()
            return Execution(ts, rewards, states, actions)


class RunResult(NamedTuple):
    """What one run yields."""

    steps: int
    """Primitive steps to goal (or to the cut)."""
    reached_goal: bool
    seconds: float
    cpu_seconds: float
    trajectory: np.ndarray
    """(steps + 1, state_dim): every state visited, at the primitive level."""
    decisions: int
    """Top-level decisions (options chosen)."""
    option_calls: int
    """How often a non-primitive option was chosen."""
    option_steps: int
    """Primitive steps taken inside non-primitive options."""
    option_offered: int
    """Decisions at which a non-primitive option was available."""
    unmoved_steps: int
    """Primitive steps after which the state was the same as before (a blocked move)."""
    actions: np.ndarray
    """(steps,) the primitive actions taken."""
    rewards: np.ndarray
    """(steps,) the environment's reward of each primitive step."""


def run_episode(env: dm_env.Environment, agent: Agent) -> RunResult:
    """Runs one run of ``env`` with ``agent``: options chosen, executed and learned from.

    ``seconds`` is the wall-clock time of the whole run, environment and learning together (the
    ledger's 'Run time'); ``cpu_seconds`` is the process's CPU time over the same span, which a
    loaded machine does not inflate.
    """
    start, cpu_start = time.perf_counter(), time.process_time()
    gamma = agent.gamma
    state = env.reset().observation
    available, offered_here = agent.choices(state)
    trajectory, actions, rewards = [state], [], []
    decisions = option_calls = option_steps = offered = 0
    while True:
        choice = agent.top.act(state, available)
        option = agent.options[choice]
        offered += offered_here
        run = execute(env, option, state, agent.rng)
        reward, discount = smdp_return(run.rewards, gamma)
        terminal = run.timestep.last() and run.timestep.discount == 0.0
        next_state = run.states[-1]
        next_available, next_offered = agent.choices(next_state)
        agent.top.observe(Experience(state, choice, reward, next_state,
                                     0.0 if terminal else discount, next_available))
        decisions += 1
        if not option.primitive:
            option_calls += 1
            option_steps += len(run.states)
        trajectory.extend(run.states)
        actions.extend(run.actions)
        rewards.extend(run.rewards)
        state, available, offered_here = next_state, next_available, next_offered
        if run.timestep.last():
            break
    agent.end_run()
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    states = np.array(trajectory)
    unmoved = int(np.all(states[1:] == states[:-1], axis=1).sum())
    return RunResult(len(trajectory) - 1, terminal, seconds, cpu, states, decisions,
                     option_calls, option_steps, offered, unmoved, np.array(actions, dtype=int),
                     np.array(rewards))
