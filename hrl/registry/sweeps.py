"""Experiments of the user's own, derived from a named one: ``--set`` and ``hrl sweep``.

A derived experiment is a named experiment with some parameters changed, named from the base and
its changes in a canonical form (``2d-flat-wa+k_max=20``, keys sorted, values as Python writes
them), so that ``hrl run``, ``hrl verify`` and the chapters find it by that name alone and every
other cache stays valid. A parameter is a field of the experiment's HEDGER, agent, discovery or
world configuration (``hedger.k_max``, or ``k_max`` where only one of them has it), or ``runs``.

A sweep is the product of values of some parameters over a base; each point is a derived
experiment of its own, cached, resumed and verified like any other. :data:`SWEEPS` holds the
sweeps the book's sensitivity chapter shows.
"""

from __future__ import annotations

import dataclasses
import itertools
import re

from hrl.jobs.learning import Experiment

#: The parts of an experiment whose fields can be changed, by the prefix that names them.
PARTS = ("hedger", "agent", "discovery", "env")
#: Fields of the experiment itself that can be changed.
OWN = ("runs",)
_VALUE = re.compile(r"[A-Za-z0-9_.\-]+")


def parameters(base: Experiment) -> dict[str, type]:
    """The parameters of ``base`` that can be changed, by dotted name, with their types.

    Numbers, flags and names only (not tuples such as the world's obstacles).
    """
    out = {key: type(getattr(base, key)) for key in OWN}
    for part in PARTS:
        config = getattr(base, part)
        if config is None or not dataclasses.is_dataclass(config):
            continue
        for f in dataclasses.fields(config):
            value = getattr(config, f.name)
            if isinstance(value, (bool, int, float, str)):
                out[f"{part}.{f.name}"] = type(value)
    return out


def resolve(base: Experiment, key: str) -> str:
    """The dotted name of parameter ``key`` of ``base``; a clear error lists the allowed keys."""
    known = parameters(base)
    if key in known:
        return key
    matches = [k for k in known if k.split(".")[-1] == key]
    if len(matches) == 1:
        return matches[0]
    allowed = ", ".join(known)
    if matches:
        raise ValueError(f"parameter {key!r} of {base.name} is ambiguous: say "
                         f"{' or '.join(matches)}")
    raise ValueError(f"{base.name} has no parameter {key!r}; allowed: {allowed}")


def parse_value(base: Experiment, key: str, text: str):
    """The value ``text`` of parameter ``key`` (dotted) as the type the parameter has."""
    kind = parameters(base)[key]
    what = {bool: "True or False", int: "an integer", float: "a number", str: "a name"}[kind]
    try:
        if kind is bool:
            if text not in ("True", "False", "true", "false"):
                raise ValueError
            return text in ("True", "true")
        if kind is int:
            return int(text)
        if kind is float:
            return float(text)
    except ValueError:
        raise ValueError(f"{key}={text!r}: {base.name}'s {key} is {what}") from None
    if not _VALUE.fullmatch(text):
        raise ValueError(f"{key}={text!r}: a name of letters, digits, '_', '.' and '-'")
    return text


def _shown(value) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def _short(base: Experiment, key: str) -> str:
    """The shortest unambiguous name of dotted ``key``: the field alone where it is unique."""
    field = key.split(".")[-1]
    matches = [k for k in parameters(base) if k.split(".")[-1] == field]
    return field if matches == [key] else key


#: The most bytes a derived experiment's name (its folder's) may have: a file system's limit.
MAX_NAME_BYTES = 255


def derive(base: Experiment, changes: dict) -> Experiment:
    """``base`` with ``changes`` (dotted or short keys to values), named from them.

    Changes equal to the base's values are dropped; with none left, the base itself.
    Each part's own checks refuse a bad value, naming the field, the value and what is allowed.
    """
    resolved = {resolve(base, k): v for k, v in changes.items()}
    parts: dict[str, dict] = {}
    kept = {}
    for key, value in resolved.items():
        part, _, field = key.rpartition(".")
        current = getattr(getattr(base, part), field) if part else getattr(base, field)
        if value == current and type(value) is type(current):
            continue
        kept[key] = value
        parts.setdefault(part, {})[field] = value
    if not kept:
        return base
    own = parts.pop("", {})
    replaced = {part: dataclasses.replace(getattr(base, part), **fields)
                for part, fields in parts.items()}
    name = "+".join([base.name, *(f"{_short(base, k)}={_shown(v)}"
                                  for k, v in sorted(kept.items()))])
    if len(name.encode()) > MAX_NAME_BYTES:
        raise ValueError(f"the derived experiment's name, {name[:40]}..., would be "
                         f"{len(name.encode())} bytes, more than the {MAX_NAME_BYTES} a folder's "
                         f"name can have: make fewer changes at once ({len(kept)} here)")
    said = ", ".join(f"{_short(base, k)} = {_shown(v)}" for k, v in sorted(kept.items()))
    return dataclasses.replace(
        base, **own, **replaced, name=name, ablation_of=base.name,
        description=f"{base.name} with {said} (an experiment derived from it).",
        required_seeds=1)


def parse_name(name: str, get) -> Experiment:
    """The derived experiment called ``name`` (``BASE+key=value+...``); ``get`` finds BASE."""
    base_name, *parts = name.split("+")
    base = get(base_name)
    if not isinstance(base, Experiment):
        raise ValueError(f"{name}: only a learning experiment can be derived from, not "
                         f"{base_name}")
    changes = {}
    for part in parts:
        key, sep, text = part.partition("=")
        if not sep:
            raise ValueError(f"{name}: {part!r} is not KEY=VALUE")
        key = resolve(base, key)
        changes[key] = parse_value(base, key, text)
    derived = derive(base, changes)
    if derived is base:
        raise ValueError(f"{name!r} changes nothing of {base_name}: it is {base_name} itself")
    if derived.name != name:
        raise ValueError(f"{name!r} is not the canonical name of that experiment: "
                         f"{derived.name!r}")
    return in_sweep(derived)


def parse_settings(base: Experiment, settings: list[str]) -> dict:
    """``KEY=VALUE`` texts as changes of ``base`` (dotted keys to typed values)."""
    changes = {}
    for text in settings:
        key, sep, value = text.partition("=")
        if not sep or not key:
            raise ValueError(f"--set {text!r}: give KEY=VALUE, e.g. k_max=20")
        key = resolve(base, key.strip())
        if key in changes:
            raise ValueError(f"--set {key} is given twice (in the name or --set): give each "
                             "key once")
        changes[key] = parse_value(base, key, value.strip())
    return changes


def parse_grid(base: Experiment, params: list[str]) -> dict[str, tuple]:
    """``KEY=V1,V2,...`` texts as a grid: dotted key to its values."""
    grid = {}
    for text in params:
        key, sep, values = text.partition("=")
        if not sep or not key or not values:
            raise ValueError(f"--param {text!r}: give KEY=V1,V2,..., e.g. lam=0.5,0.7,0.9")
        key = resolve(base, key.strip())
        if key in grid:
            raise ValueError(f"--param {key} is given twice")
        grid[key] = tuple(dict.fromkeys(parse_value(base, key, v.strip())
                                        for v in values.split(",")))
    return grid


@dataclasses.dataclass(frozen=True)
class Sweep:
    """The product of ``grid``'s values over the experiment ``base``, ``seeds`` each."""

    base: str
    grid: tuple[tuple[str, tuple], ...]
    seeds: int = 10
    description: str = ""

    @property
    def name(self) -> str:
        """``BASE:key,key``: the sweep's name, as its points' manifests record it."""
        return f"{self.base}:{','.join(k.split('.')[-1] for k, _ in self.grid)}"

    def points(self, get) -> list[Experiment]:
        """Every point of the sweep, in the grid's order (the base, where it is one)."""
        base = get(self.base)
        keys = [k for k, _ in self.grid]
        return [in_sweep(p) if p is not base else base
                for p in (derive(base, dict(zip(keys, values, strict=True)))
                          for values in itertools.product(*(v for _, v in self.grid)))]


#: The sweeps of the sensitivity chapter: discovery's λ, θ_ρ and θ_ζ around the thesis's
#: values (Table 4.1: 0.7, 2, 2), and flat HEDGER's k_max, d_max and h around Table 2.1's
#: (10, 30 m, 10 m), each at half, once and twice where a ratio makes sense.
SWEEPS = {s.name: s for s in (
    Sweep("2d-discovery-filter", (("discovery.lam", (0.5, 0.7, 0.9)),
                                  ("discovery.theta_rho", (1.0, 2.0, 4.0)),
                                  ("discovery.theta_zeta", (1.0, 2.0, 4.0))),
          description="Discovery with the filter over its three thresholds"),
    Sweep("2d-flat-wa", (("hedger.k_max", (5, 10, 20)), ("hedger.d_max", (15.0, 30.0, 60.0)),
                         ("hedger.h", (5.0, 10.0, 20.0))),
          description="Flat HEDGER over its neighbourhood and bandwidth"),
    # The readings of the learning loop that the thesis leaves open, searched for its baseline
    # (the ledger's "Can any reading give the thesis's baseline?"): exploration around Table
    # 2.1's ε = 0.1 up to the higher rate §2.5 proposes, when the experience stack is replayed,
    # and the value of an unknown prediction (pessimistic, the ledger's 0, optimistic at the
    # goal's reward), all together.
    Sweep("2d-flat-wa", (("agent.epsilon", (0.05, 0.1, 0.2, 0.3)),
                         ("agent.replay", ("reward", "episode_end", "online")),
                         ("hedger.q_default", (-1000.0, 0.0, 1000.0))),
          description="Flat HEDGER over the learning loop's open readings"),
    # Two more readings of the search, in the learner's code since its recertification of
    # 2026-12-24: a cost for every step (Table 2.1 pays only the goal; with a cost the stack is
    # replayed at every step) and ties broken by the first action instead of at random, at the
    # ledger's ε and at the search's nearest (0.3).
    Sweep("2d-flat-wa", (("agent.epsilon", (0.1, 0.3)), ("env.step_reward", (-10.0, -1.0, 0.0)),
                         ("agent.ties", ("random", "first"))),
          description="Flat HEDGER over a cost per step and the tie-breaking"),
    # The thesis's own proposal (§6): sub-goals in field position and heading. The 2D world's
    # discovery kernel, h = 10 m across its 105 m, scaled to the humanoid's 5 m field is
    # h = 0.48 m; the sweep brackets it (the ledger's "Discovery in field position and heading").
    Sweep("3d-discovery-pose", (("discovery.h", (0.25, 0.5, 1.0)),),
          description="Discovery in field position and heading over its kernel's width"),
)}


#: The field-pose discovery whose kernel is the 2D world's scaled to the field (the ledger's
#: "Discovery in field position and heading"), chosen before any of its seeds ran.
FIELD_POSE = "3d-discovery-pose+discovery.h=0.5"

#: The learner of the search for the thesis's baseline that came nearest on its 10 experiments
#: (ε = 0.3, the stack replayed on reward, unknown values 0), chosen after they were seen and run
#: to 30 (the ledger's "The search for the thesis's baseline").
NEAREST_BASELINE = "2d-flat-wa+epsilon=0.3"

#: Points of a sweep that the book runs further than the sweep's seeds, as conditions of their
#: own.
POINT_SEEDS = {FIELD_POSE: 30, NEAREST_BASELINE: 30}


def sweep_of(name: str) -> str | None:
    """The name of the book's sweep that point ``name`` belongs to, if any."""
    for sweep in SWEEPS.values():
        if name.startswith(sweep.base + "+"):
            keys = {k for k, _ in sweep.grid} | {k.split(".")[-1] for k, _ in sweep.grid}
            if {part.split("=")[0] for part in name.split("+")[1:]} <= keys:
                return sweep.name
    return None


def in_sweep(derived: Experiment) -> Experiment:
    """The seeds a derived experiment declares.

    A point of a book's sweep, the sweep's (:data:`POINT_SEEDS`' where it names the point);
    another, its base's.
    """
    sweep = sweep_of(derived.name)
    if not sweep:
        return derived
    return dataclasses.replace(derived, seeds=POINT_SEEDS.get(derived.name, SWEEPS[sweep].seeds))
