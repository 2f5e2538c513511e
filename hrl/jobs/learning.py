"""A learning experiment: its frozen configuration, and what one of its seeds computes.

:class:`Experiment` is a :class:`hrl.jobs.Job`: a world (any environment configuration that can
``make`` its environment: the 2D world, the humanoid field), HEDGER's parameters, the learning
loop's, the options beyond the primitive ones, discovery, and how many runs and seeds.
:func:`run_seed` is the whole of one experiment (one seed): it depends on nothing but the
experiment and the seed, so serial and parallel runs give the same numbers and a finished seed
need never be run again. Experiment i of a condition uses seed i (the ledger's 'Experiments and
seeds'), from which the world's and the agent's generators are spawned.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

import dm_env
import numpy as np
import pandas as pd

from hrl.core import checks
from hrl.core.agent import Agent, AgentParams, RunResult, run_episode
from hrl.core.hedger import HedgerParams, QFunction, warm_up
from hrl.core.options import Subgoal, SubgoalOption, pretrain, primitives

if TYPE_CHECKING:  # discovery's module is part of an experiment's code only if it discovers
    from hrl.core.discovery import DiscoveryParams


class EnvConfig(Protocol):
    """What an experiment's world must offer: a frozen dataclass that builds its environment."""

    goal: tuple[float, ...]
    """The goal as a state (sub-goal discovery filters round it)."""

    def make(self, rng: np.random.Generator) -> dm_env.Environment:
        """The environment, drawing its starts from ``rng``."""

    def project(self, space: str) -> Callable[[np.ndarray], np.ndarray] | None:
        """The map from states into a named space (None for ``"state"``).

        An unknown space raises a ValueError naming the spaces it has.
        """

    def describe(self, space: str, points: np.ndarray) -> dict[str, np.ndarray]:
        """Columns for a table of points of a space (where discovery's sub-goals are)."""


@dataclasses.dataclass(frozen=True)
class Experiment:
    """A named experiment: what to run, and for how long."""

    name: str
    """Its name, which is also its folder under ``data/``."""
    description: str
    """One line on what it is and which thesis figure or table it regenerates."""
    env: EnvConfig
    """The world: a frozen configuration with ``make(rng)`` (the 2D world, the humanoid field)."""
    hedger: HedgerParams = HedgerParams()
    """HEDGER's parameters (Table 2.1 by default)."""
    agent: AgentParams = AgentParams()
    """The learning loop's parameters (of the top level and of every learning option)."""
    options: tuple[SubgoalOption, ...] = ()
    """Options offered beside the primitive ones (none: the flat agent of chapter 2)."""
    discovery: DiscoveryParams | None = None
    """Sub-goal discovery after every run, handing new options to the agent (chapter 4)."""
    runs: int = 100
    """Runs per experiment (§2.3.1)."""
    seeds: int = 30
    """Number of experiments; experiment i uses seed i (§2.3.1: 30 experiments)."""
    required_seeds: int | None = None
    """If set, the chapters may use a cache of at least this many finished seeds (the humanoid's
    slow experiments, extended over several sessions); otherwise every declared one."""
    ablation_of: str | None = None
    """The default experiment this one varies, if it is an ablation."""
    chapter: int = 2
    """The chapter that shows it."""

    def __post_init__(self):
        own = f"Experiment({self.name!r})"
        checks.number(own, "runs", self.runs, low=1, integer=True)
        checks.number(own, "seeds", self.seeds, low=1, integer=True)
        if self.required_seeds is not None:
            checks.number(own, "required_seeds", self.required_seeds, low=1, high=self.seeds,
                          integer=True)
        checks.number(own, "chapter", self.chapter, low=1, integer=True)
        if not callable(getattr(self.env, "make", None)):
            raise TypeError(f"env must be an environment configuration with make(rng), got "
                            f"{type(self.env).__name__}")
        spaces = [o.space for o in self.options]
        if self.discovery is not None:
            spaces.append(self.discovery.space)
        for space in spaces:
            self.env.project(space)  # a clear error if the world has no such space

    @property
    def extra(self) -> str | None:
        """The optional dependency group its world needs (the humanoid field: ``"3d"``)."""
        return getattr(self.env, "extra", None)

    def code_roots(self) -> tuple[str, ...]:
        """This module (the learning loop), its world's module, and discovery's if it discovers.

        A flat learner's results do not depend on discovery's code, so it is not theirs.
        """
        discovery = () if self.discovery is None else (type(self.discovery).__module__,)
        return (__name__, type(self.env).__module__, *discovery)

    def prepare(self) -> None:
        """Compiles HEDGER's kernels once, so that no run's time includes it."""
        warm_up()

    def run(self, seed: int, runs: int | None = None
            ) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """Experiment ``seed``: :func:`run_seed`."""
        return run_seed(self, seed, runs)

    def config(self) -> dict:
        """Everything that determines the results, as plain JSON data (for the manifest)."""
        return json.loads(json.dumps({
            "env_type": type(self.env).__name__,
            "env": dataclasses.asdict(self.env),
            "hedger": dataclasses.asdict(self.hedger),
            "agent": dataclasses.asdict(self.agent),
            "options": [dataclasses.asdict(o) for o in self.options],
            "discovery": None if self.discovery is None else dataclasses.asdict(self.discovery),
            "runs": self.runs,
        }))



#: Resolution of the stored policy maps (Figs. 2.6, 2.8 and 3.1-3.6), in metres.
MAP_RESOLUTION = 1.0
#: Runs after which the policy maps are stored: run 0 (Fig. 2.8) and the last run (Fig. 2.6).
MAP_AFTER_RUNS = (0, -1)
#: Runs whose trajectories are stored (Fig. 2.8 overlays run 1 on the policy after run 0).
TRAJECTORY_RUNS = (0, 1)
#: Map values where no choice is preferred (all values tie) and where none is available.
TIE, UNDEFINED = -1, -2


def greedy_map(q: QFunction, states: np.ndarray, available: np.ndarray | None = None
               ) -> np.ndarray:
    """The greedy choice at each of ``states``.

    ``TIE`` where the values of all the (two or more) available choices tie, ``UNDEFINED``
    where nothing is available (``available``: (n, n_actions) booleans, all by default).
    """
    n = len(states)
    if available is None:
        rows, acts = np.repeat(np.arange(n), q.n_actions), np.tile(np.arange(q.n_actions), n)
    else:
        rows, acts = np.nonzero(available)  # nothing predicted where it is not available
    values = np.full((n, q.n_actions), -np.inf)
    values[rows, acts] = q.predict(states[rows], acts).q
    best = values.argmax(axis=1)
    top = values[np.arange(n), best][:, None]
    choices = np.full(n, q.n_actions) if available is None else available.sum(axis=1)
    best[(np.sum(values == top, axis=1) == choices) & (choices > 1)] = TIE
    if available is not None:
        best[~available.any(axis=1)] = UNDEFINED
    return best.astype(np.int8)


def seed_generators(seed: int) -> tuple[np.random.Generator, ...]:
    """The generators of experiment ``seed``.

    The world's and the agent's, then the world's and the learner's of the options'
    pre-training (a stream of their own).
    """
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    return tuple(np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(4))


def build(experiment: Experiment, seed: int) -> tuple[dm_env.Environment, Agent, dict]:
    """The environment and the agent of experiment ``seed``, options pre-trained.

    Returns them with the arrays the pre-training leaves (each pre-trained option's steps per
    pre-training run, for the record).
    """
    env_rng, agent_rng, pre_env_rng, pre_agent_rng = seed_generators(seed)
    env = experiment.env.make(env_rng)
    n_actions = env.action_spec().num_values
    dim = env.observation_spec().shape[0]
    options = primitives(env.action_names)
    arrays = {}
    for spec in experiment.options:
        if spec.space == "state" and len(spec.centre) != dim:
            raise ValueError(f"option {spec.name!r} has a {len(spec.centre)}-dimensional centre "
                             f"in a {dim}-dimensional state space")
        option = Subgoal(spec, n_actions, experiment.hedger, experiment.agent, agent_rng, dim,
                         experiment.env.project(spec.space))
        if spec.pretrain_runs:
            arrays[f"{spec.name}_pretrain_steps"] = pretrain(
                option, experiment.env.make(pre_env_rng), spec.pretrain_runs, pre_agent_rng)
        options.append(option)
    return env, Agent(options, dim, experiment.hedger, experiment.agent, agent_rng), arrays


def option_map(option: Subgoal, states: np.ndarray, inside: np.ndarray | None = None
               ) -> np.ndarray:
    """A sub-goal option's greedy action on ``states``; ``UNDEFINED`` outside its I.

    ``inside``: whether each state lies in I, if already known.
    """
    if inside is None:
        inside = option.available_all(states)
    return greedy_map(option.learner.q, states,
                      np.repeat(inside[:, None], option.learner.q.n_actions, axis=1))


def policy_maps(agent: Agent, states: np.ndarray, label: str) -> dict[str, np.ndarray]:
    """The top level's greedy option and each sub-goal option's greedy action on ``states``."""
    available = agent.available_all(states)
    maps = {f"policy_{label}": greedy_map(agent.q, states, available)}
    for i, option in enumerate(agent.options):
        if not option.primitive:
            maps[f"{option.name}_policy_{label}"] = option_map(option, states, available[:, i])
    return maps


def episode(env: dm_env.Environment, agent: Agent) -> RunResult:
    """One run of ``agent`` in ``env``, compiled where the world offers it.

    That is ``env.run_agent(agent)`` (the same numbers), else :func:`hrl.core.agent.run_episode`.
    """
    compiled = getattr(env, "run_agent", None)
    result = None if compiled is None else compiled(agent)
    return run_episode(env, agent) if result is None else result


def run_seed(experiment: Experiment, seed: int, runs: int | None = None
             ) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
    """Runs experiment ``seed`` of ``experiment``: its table rows and its arrays.

    Args:
        experiment: what to run.
        seed: the experiment's seed.
        runs: how many runs (the experiment's by default); a shorter run gives exactly the
            first rows of the full one.
    """
    runs = experiment.runs if runs is None else runs
    if not 1 <= runs <= experiment.runs:
        raise ValueError(f"runs must be in 1..{experiment.runs}, got {runs}")
    warm_up()  # so that no run's time includes loading the compiled kernels
    env, agent, arrays = build(experiment, seed)
    grid = getattr(experiment.env, "map_states", None)
    if grid is not None:
        xs, ys, states = grid(MAP_RESOLUTION)
        arrays.update(map_x=xs, map_y=ys)
        shape = (len(ys), len(xs))
        for option in agent.options:
            if not option.primitive and option.spec.pretrain_runs:
                arrays[f"{option.name}_policy_pretrained"] = option_map(option,
                                                                        states).reshape(shape)
    map_runs = {r % runs for r in MAP_AFTER_RUNS}
    record = getattr(env, "run_record", None)
    finder = None if experiment.discovery is None else experiment.discovery.finder(
        experiment.env.goal, env.action_spec().num_values, experiment.hedger, experiment.agent,
        experiment.env.project(experiment.discovery.space))
    rows, subgoals = [], []
    for r in range(runs):
        result = episode(env, agent)
        found = {}
        if finder is not None:  # the end-of-run hook: discovery hands new options over
            start = time.process_time()
            for g in finder.after_run(result.trajectory, result.actions, result.rewards,
                                      result.reached_goal, experiment.hedger.gamma):
                subgoals.append([r, *g])
            for option in finder.new_options:
                agent.add_option(option)
            found = {**finder.record(), "discovery_cpu_seconds": time.process_time() - start}
        rows.append({"seed": seed, "run": r, "steps": result.steps, "seconds": result.seconds,
                     "cpu_seconds": result.cpu_seconds, "reached_goal": result.reached_goal,
                     "samples": len(agent.q), "decisions": result.decisions,
                     "option_calls": result.option_calls, "option_steps": result.option_steps,
                     "option_offered": result.option_offered,
                     "unmoved_steps": result.unmoved_steps,
                     **(record() if record else {}), **found})
        if r in TRAJECTORY_RUNS:
            arrays[f"trajectory_{r}"] = result.trajectory.astype(np.float32)
        if r in map_runs and grid is not None:
            arrays.update({k: v.reshape(shape)
                           for k, v in policy_maps(agent, states, f"after_{r}").items()})
    if finder is not None:
        found = np.array(subgoals, dtype=float).reshape(-1, 1 + len(finder.goal))
        columns = experiment.env.describe(experiment.discovery.space, found[:, 1:])
        arrays["subgoals"] = np.column_stack([found[:, 0], *columns.values()])
        arrays["subgoals_columns"] = np.array(list(columns))
    return pd.DataFrame(rows), arrays
