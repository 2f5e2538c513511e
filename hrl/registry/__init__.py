"""The named jobs, as plain data.

One frozen configuration per thesis experiment, its labelled ablations built from one default,
and (in :mod:`hrl.registry.field3d`) the humanoid's measurements.

An experiment is a :class:`hrl.jobs.learning.Experiment`; the registry only names and configures
them, so it is not part of any result's code identity (the manifest compares the frozen config
in full instead).
"""

from __future__ import annotations

import dataclasses
import difflib
import functools

from hrl.core.agent import AgentParams
from hrl.core.discovery import DiscoveryParams
from hrl.core.hedger import HedgerParams
from hrl.core.options import SubgoalOption
from hrl.envs.field3d.config import HumanoidFieldConfig
from hrl.envs.two_room import TwoRoomConfig
from hrl.jobs import Job
from hrl.jobs.learning import Experiment


def _flat(method: str) -> Experiment:
    return Experiment(
        name=f"2d-flat-{method}", env=TwoRoomConfig(),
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


#: HEDGER's parameters in the humanoid field (Table 2.2): as in 2D but for the neighbourhood,
#: d_max = 5 and h = 2.5, in metres of the corner coordinates.
FIELD3D_HEDGER = HedgerParams(d_max=5.0, h=2.5)
#: The flat learner in the humanoid field (§2.3.2, Table 2.2): 100 runs of at most 3600
#: simulated seconds, the state of the two corners in the torso's frame.
FIELD3D_FLAT = Experiment(
    name="3d-flat",
    description="Flat HEDGER with WA predictions walking the humanoid through the doorway "
                "(§2.3.2; Figs. 2.7, 3.7-3.8, 4.7-4.8).",
    env=HumanoidFieldConfig(), hedger=FIELD3D_HEDGER, required_seeds=10,
)


def to_door_3d() -> SubgoalOption:
    """The humanoid's to-door option of Table 3.2, learned during the task.

    I = {s : |f1| < |f2|}: nearer the upper-left corner than the upper-right one, which on
    the field is the left half, x < 2.5 m. β = gauss(p(s), field centre, h) with p(s) the
    field position the state maps to, and Table 2.2's h = 2.5; the field's centre is the
    doorway's. Both are read in the field's ``"field"`` space.
    """
    field = HumanoidFieldConfig().field
    half = field.size / 2
    return SubgoalOption(name="to-door", centre=(half, half), initiation=((None, half),
                         (None, None)), h=FIELD3D_HEDGER.h, r_term=1000.0, space="field")


def _field3d(name: str, description: str, chapter: int, **changes) -> Experiment:
    return dataclasses.replace(FIELD3D_FLAT, name=f"3d-{name}", description=description,
                               chapter=chapter, **changes)


#: to-door's initiation set (Table 3.1): the left room, s_x < 50.
TO_DOOR_INITIATION = ((None, 50.0), (None, None))
#: Pre-training runs of the pre-initialised to-door on its sub-task (the ledger's reading).
TO_DOOR_PRETRAIN_RUNS = 200


def to_door(pretrain_runs: int = 0, greedy: bool = False, reward: str = "termination"
            ) -> SubgoalOption:
    """The 2D to-door option of Table 3.1, centred on the doorway's entrance (50, 25).

    Table 3.1 prints the centre (50, 50), a point on the field's top edge; §3.3.1 says the option
    takes the agent to the doorway (the ledger's 'to-door in 2D').
    """
    return SubgoalOption(name="to-door", centre=TwoRoomConfig().doorway,
                         initiation=TO_DOOR_INITIATION, h=HedgerParams().h, r_term=1000.0,
                         pretrain_runs=pretrain_runs, greedy=greedy, reward=reward)


def _options(name: str, option: SubgoalOption, what: str) -> Experiment:
    return Experiment(
        name=f"2d-option-{name}", env=TwoRoomConfig(),
        description=f"WA with {what} to-door option beside the primitive moves (§3.3.1; "
                    "Figs. 3.1-3.6, Table 3.3).",
        options=(option,), chapter=3,
    )


def _discovery(name: str, what: str, **params) -> Experiment:
    return Experiment(
        name=f"2d-discovery-{name}", env=TwoRoomConfig(),
        description=f"WA with sub-goal discovery, {what} (§4.3.1; Figs. 4.1-4.6, Table 4.2).",
        discovery=DiscoveryParams(**params), chapter=4,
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
        _options("init", to_door(TO_DOOR_PRETRAIN_RUNS), "the pre-initialised"),
        _options("uninit", to_door(), "the uninitialised"),
        dataclasses.replace(
            _options("init-greedy", to_door(TO_DOOR_PRETRAIN_RUNS, greedy=True), "the "
                     "pre-initialised"),
            description="Ablation of 2d-option-init: the frozen to-door acts purely greedily.",
            ablation_of="2d-option-init"),
        dataclasses.replace(
            _options("uninit-reward-gauss", to_door(reward="gauss"), "the uninitialised"),
            description="Ablation of 2d-option-uninit: to-door is paid r_term·gauss(s', c, h) "
                        "at termination instead of r_term.",
            ablation_of="2d-option-uninit"),
        _discovery("filter", "the premature sub-goal filter on (Algorithm 4)"),
        _discovery("nofilter", "the premature sub-goal filter off", zeta_filter=False),
        _discovery("mcgovern", "McGovern's binary method with a static filter (beyond the "
                   "thesis)", method="mcgovern"),
        dataclasses.replace(
            _discovery("filter-log10", "zeta in base-10 logarithms", zeta_base=10.0),
            description="Ablation of 2d-discovery-filter: zeta measured in base-10 logarithms "
                        "against its threshold 2.", ablation_of="2d-discovery-filter"),
        FIELD3D_FLAT,
        _field3d("option-uninit", "WA with the uninitialised to-door option walking the "
                 "humanoid (§3.3.2, Table 3.2; Figs. 3.7-3.8).", 3, options=(to_door_3d(),)),
        _field3d("discovery-filter", "WA with sub-goal discovery, the premature sub-goal "
                 "filter on, concepts in the 4D state (§4.3.2, Table 4.1; Figs. 4.7-4.9).", 4,
                 discovery=DiscoveryParams(h=FIELD3D_HEDGER.h)),
        _field3d("discovery-pose", "WA with sub-goal discovery whose concepts are field "
                 "position and heading (beyond the thesis: its §6 proposal).", 4,
                 discovery=DiscoveryParams(h=FIELD3D_HEDGER.h, space="pose")),
    )
}


#: The prefix of every measurement's name.
MEASUREMENT_PREFIX = "field3d-"


@functools.cache
def measurements() -> dict[str, Job]:
    """The humanoid's named measurements, the videos of its experiments' seeds last.

    They need the ``3d`` extra; without it an ``ImportError`` says so.
    """
    try:
        from hrl.registry.field3d import MEASUREMENTS, videos
    except ModuleNotFoundError as err:
        if (err.name or "").split(".")[0] not in ("mujoco", "dm_control"):
            raise
        raise ImportError(f"the humanoid's measurements need the 3d extra ({err.name} is not "
                          "installed): pip install -c constraints.txt -e '.[3d]'") from None
    film = videos(EXPERIMENTS)  # it replays seeds of this registry's experiments
    return {**MEASUREMENTS, film.name: film}


def of_chapter(chapter: int) -> dict[str, Experiment]:
    """The experiments that chapter ``chapter`` shows, in the registry's order."""
    return {name: e for name, e in EXPERIMENTS.items() if e.chapter == chapter}


def get(name: str) -> Job:
    """The experiment or measurement called ``name``; a clear error names the nearest ones.

    A name ``BASE+key=value+...`` is an experiment derived from BASE (:mod:`hrl.registry.sweeps`).
    """
    if name in EXPERIMENTS:
        return EXPERIMENTS[name]
    if "+" in name:
        from hrl.registry import sweeps
        return sweeps.parse_name(name, get)
    known = list(EXPERIMENTS)
    if name.startswith(MEASUREMENT_PREFIX):
        try:
            found = measurements()
        except ImportError as err:
            raise ValueError(f"{name}: {err}") from None
        if name in found:
            return found[name]
        known += list(found)
    else:
        try:
            known += list(measurements())
        except ImportError:
            pass
    near = difflib.get_close_matches(name, known, n=3, cutoff=0.6)
    hint = f"did you mean {' or '.join(near)}? " if near else ""
    raise ValueError(f"unknown experiment {name!r}; {hint}`hrl list` lists the experiments "
                     f"and the humanoid's measurements ({MEASUREMENT_PREFIX}*)")
