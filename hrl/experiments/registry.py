"""Named experiments: one frozen configuration per thesis experiment, and its labelled ablations.

Every experiment is a plain value: the world, HEDGER's parameters, the learning loop's and how
many runs and seeds. Experiment i of a condition uses seed i (the ledger's 'Experiments and
seeds'), from which the world's and the agent's generators are spawned.
"""

from __future__ import annotations

import dataclasses
import json

from hrl.agent import AgentParams
from hrl.envs.two_room import TwoRoomConfig
from hrl.hedger import HedgerParams


@dataclasses.dataclass(frozen=True)
class Experiment:
    """A named experiment: what to run, and for how long."""

    name: str
    """Its name, which is also its folder under ``data/``."""
    description: str
    """One line on what it is and which thesis figure or table it regenerates."""
    env: TwoRoomConfig = TwoRoomConfig()
    """The world."""
    hedger: HedgerParams = HedgerParams()
    """HEDGER's parameters (Table 2.1 by default)."""
    agent: AgentParams = AgentParams()
    """The learning loop's parameters."""
    runs: int = 100
    """Runs per experiment (§2.3.1)."""
    seeds: int = 30
    """Number of experiments; experiment i uses seed i (§2.3.1: 30 experiments)."""
    ablation_of: str | None = None
    """The default experiment this one varies, if it is an ablation."""

    def __post_init__(self):
        if self.runs < 1:
            raise ValueError(f"runs must be >= 1, got {self.runs}")
        if self.seeds < 1:
            raise ValueError(f"seeds must be >= 1, got {self.seeds}")

    def config(self) -> dict:
        """Everything that determines the results, as plain JSON data (for the manifest)."""
        return json.loads(json.dumps({
            "env": dataclasses.asdict(self.env),
            "hedger": dataclasses.asdict(self.hedger),
            "agent": dataclasses.asdict(self.agent),
            "runs": self.runs,
        }))


def _flat(method: str) -> Experiment:
    return Experiment(
        name=f"2d-flat-{method}",
        description=f"Flat HEDGER with {method.upper()} predictions in the 2D world "
                    "(§2.3.1; Figs. 2.3–2.6, 2.8, Table 2.3).",
        hedger=HedgerParams(method=method),
    )


def _ablation(name: str, what: str, base: str = "wa", **changes) -> Experiment:
    base = _flat(base)
    hedger = {k: v for k, v in changes.items() if k in HedgerParams.__dataclass_fields__}
    agent = {k: v for k, v in changes.items() if k in AgentParams.__dataclass_fields__}
    unknown = set(changes) - set(hedger) - set(agent)
    if unknown:
        raise ValueError(f"unknown parameters {sorted(unknown)} for ablation {name!r}")
    return dataclasses.replace(
        base, name=f"{base.name}-{name}", description=f"Ablation of {base.name}: {what}.",
        hedger=dataclasses.replace(base.hedger, **hedger),
        agent=dataclasses.replace(base.agent, **agent), ablation_of=base.name,
    )


EXPERIMENTS: dict[str, Experiment] = {
    e.name: e
    for e in (
        _flat("wa"),
        _flat("lwr"),
        _ablation("hull-origin", "the hull test as eq. 2.20 prints it, without intercept",
                  hull="origin"),
        _ablation("hull-none", "no hull test", hull="none"),
        _ablation("replay-episode-end", "the stack is also replayed after runs without reward",
                  replay="episode_end"),
        _ablation("replay-online", "training on every step as well as the replay on reward",
                  replay="online"),
        _ablation("fit-lstsq", "LWR's rank-deficient fits by the joint minimum norm over slopes "
                  "and intercept in field coordinates (numpy.linalg.lstsq on [K 1])",
                  base="lwr", lwr_fit="lstsq"),
        _ablation("fit-ridge", "LWR's fits with a ridge of 1e-3 on the slopes",
                  base="lwr", lwr_fit="ridge"),
        _ablation("online-optimistic",
                  "online training with unknown values at the goal reward, 1000 (the "
                  "optimistic initial value of §2.2.3; beyond the ledger's readings)",
                  replay="online", q_default=1000.0),
    )
}


def get(name: str) -> Experiment:
    """The experiment called ``name``; a clear error lists the known ones."""
    try:
        return EXPERIMENTS[name]
    except KeyError:
        known = ", ".join(EXPERIMENTS)
        raise ValueError(f"unknown experiment {name!r}; known experiments: {known} "
                       "(see `hrl list`)") from None
