"""The learning loop: ε-greedy choice, the reverse experience cache and runs (thesis §2.2.3–2.2.4).

The agent acts ε-greedily on a HEDGER Q-function. Its experiences go on a stack; when a non-zero
reward arrives the stack is replayed newest first through Algorithm 2 and emptied (Smart's reverse
experience cache). With the default ``replay="reward"`` that is the only learning: nothing is
learned during a run, and a run that ends without reward leaves nothing (§2.5).
"""

from __future__ import annotations

import dataclasses
import time
from typing import NamedTuple

import dm_env
import numpy as np

from hrl.hedger import HedgerParams, QFunction

REPLAYS = ("reward", "episode_end", "online")


@dataclasses.dataclass(frozen=True)
class AgentParams:
    """The learning loop's parameters."""

    epsilon: float = 0.1
    """Exploration rate ε (Table 2.1)."""
    replay: str = "reward"
    """When the experience stack is replayed: ``"reward"`` (on a non-zero reward, the ledger's),
    ``"episode_end"`` (also at the end of every run) or ``"online"`` (train on every step as it
    happens, and replay the stack on a reward)."""

    def __post_init__(self):
        if not 0.0 <= self.epsilon <= 1.0:
            raise ValueError(f"epsilon must be in [0, 1], got {self.epsilon}")
        if self.replay not in REPLAYS:
            raise ValueError(f"replay must be one of {REPLAYS}, got {self.replay!r}")


def greedy_action(q_values: np.ndarray, rng: np.random.Generator) -> int:
    """Index of a greedy entry; ties are broken uniformly at random with ``rng``.

    The generator is drawn from only when there is a tie (plain Python: for a handful of
    values it is several times faster than numpy).
    """
    values = q_values.tolist()
    top = max(values)
    best = [i for i, v in enumerate(values) if v == top]
    return best[0] if len(best) == 1 else best[int(rng.integers(len(best)))]


class Experience(NamedTuple):
    """One step of experience (s, a, r, s′) with the discount on the next value."""

    state: np.ndarray
    action: int
    reward: float
    next_state: np.ndarray
    discount: float


class Agent:
    """An ε-greedy HEDGER learner with a reverse experience cache.

    Args:
        n_actions: number of actions.
        state_dim: dimension of the observations.
        hedger: HEDGER's parameters.
        params: the learning loop's parameters.
        rng: the generator for exploration and tie-breaking.
    """

    def __init__(self, n_actions: int, state_dim: int, hedger: HedgerParams,
                 params: AgentParams, rng: np.random.Generator):
        self.q = QFunction(n_actions, state_dim, hedger)
        self.params = params
        self._rng = rng
        self._stack: list[Experience] = []

    def act(self, state: np.ndarray) -> int:
        """Chooses an action ε-greedily (the predictions are skipped when exploring)."""
        if self._rng.random() < self.params.epsilon:
            return int(self._rng.integers(self.q.n_actions))
        return greedy_action(self.q.predict_all(state), self._rng)

    def observe(self, experience: Experience) -> None:
        """Pushes an experience; trains on it at once if online; replays the stack on reward."""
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
        self.q.train_batch(np.array([e.state for e in batch]), [e.action for e in batch],
                           [e.reward for e in batch], np.array([e.next_state for e in batch]),
                           [e.discount for e in batch])

    def _train(self, e: Experience) -> None:
        self.q.train(e.state, e.action, e.reward, e.next_state, e.discount)


class RunResult(NamedTuple):
    """What one run yields."""

    steps: int
    reached_goal: bool
    seconds: float
    cpu_seconds: float
    trajectory: np.ndarray  # (steps + 1, state_dim) states visited


def run_episode(env: dm_env.Environment, agent: Agent) -> RunResult:
    """Runs one run of ``env`` with ``agent`` learning as its parameters say.

    ``seconds`` is the wall-clock time of the whole run, environment and learning together (the
    ledger's 'Run time'); ``cpu_seconds`` is the process's CPU time over the same span, which a
    loaded machine does not inflate.
    """
    start, cpu_start = time.perf_counter(), time.process_time()
    gamma = agent.q.params.gamma
    ts = env.reset()
    state = ts.observation
    trajectory = [state]
    steps = 0
    reached = False
    while True:
        action = agent.act(state)
        ts = env.step(action)
        steps += 1
        terminal = ts.last() and ts.discount == 0.0
        agent.observe(Experience(state, action, float(ts.reward), ts.observation,
                                 0.0 if terminal else gamma))
        state = ts.observation
        trajectory.append(state)
        if ts.last():
            reached = terminal
            break
    agent.end_run()
    return RunResult(steps, reached, time.perf_counter() - start,
                     time.process_time() - cpu_start, np.array(trajectory))
