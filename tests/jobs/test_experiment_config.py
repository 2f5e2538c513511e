"""An experiment's checks of its own fields, and that every registered configuration passes."""

import dataclasses

import pytest

from hrl.envs.two_room import TwoRoomConfig
from hrl.jobs.learning import Experiment
from hrl.registry import EXPERIMENTS

NAN, INF = float("nan"), float("inf")



@pytest.mark.parametrize("kwargs,field,shown", [
    (dict(runs=0), "runs", "0"), (dict(runs=NAN), "runs", "nan"), (dict(runs=INF), "runs", "inf"),
    (dict(runs=2.5), "runs", "2.5"), (dict(runs=True), "runs", "True"),
    (dict(runs="100"), "runs", "'100'"), (dict(seeds=0), "seeds", "0"),
    (dict(seeds=NAN), "seeds", "nan"), (dict(seeds=1.5), "seeds", "1.5"),
    (dict(seeds=False), "seeds", "False"), (dict(required_seeds=0), "required_seeds", "0"),
    (dict(required_seeds=31), "required_seeds", "31"),
    (dict(required_seeds=NAN), "required_seeds", "nan"),
    (dict(required_seeds=True), "required_seeds", "True"), (dict(chapter=0), "chapter", "0"),
    (dict(chapter=2.5), "chapter", "2.5"), (dict(chapter=NAN), "chapter", "nan"),
])
def test_experiment_checks_every_field(kwargs, field, shown, raises_naming):
    with raises_naming("Experiment('x')", field, shown):
        Experiment(name="x", description="x", env=TwoRoomConfig(), **kwargs)


def rebuilt(config):
    """``config`` built again from its fields, every nested configuration first (which runs
    every ``__post_init__`` once more)."""
    if isinstance(config, tuple):
        return tuple(rebuilt(c) for c in config)
    if not dataclasses.is_dataclass(config):
        return config
    fields = {f.name: rebuilt(getattr(config, f.name)) for f in dataclasses.fields(config)}
    return type(config)(**fields)


@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_every_registered_experiment_still_constructs(name):
    experiment = EXPERIMENTS[name]
    again = rebuilt(experiment)
    assert again == experiment
    assert again.config() == experiment.config()
