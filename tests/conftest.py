"""What several tests share."""

import re

import pytest

from hrl.engine import store


def made_on(name: str, seed: int) -> str:
    """The processor that made a cached seed: its record's, else (older records) the manifest's."""
    manifest = store.load_manifest(name)
    return manifest["seeds"][str(seed)].get("cpu") or manifest["machine"]["cpu"]


def _on_the_cache_machine(name: str, seed: int = 0) -> None:
    """Skips a test that reruns a humanoid seed against its cache on another kind of processor.

    The humanoid's results differ in the last digits between processors (and then, the physics
    being chaotic, in whole walks): the code that made a seed reproduces it bit for bit only on
    the kind of processor it ran on (the ledger's 'Results and the machine'). Elsewhere,
    ``hrl recertify --baseline`` compares code with code on one machine instead.
    """
    here, there = store.machine()["cpu"], made_on(name, seed)
    if there != here:
        pytest.skip(f"seed {seed} of {name} was made on {there!r}; this machine is {here!r}, "
                    "whose floating point differs in the last digits")


def _seed_made_here(name: str) -> int:
    """A cached seed of ``name`` made on this kind of processor; the test skips if none is."""
    here = store.machine()["cpu"]
    for seed in sorted(int(s) for s in store.load_manifest(name)["seeds"]):
        if made_on(name, seed) == here:
            return seed
    pytest.skip(f"no seed of {name} was made on this kind of processor ({here!r}), whose "
                "floating point differs in the last digits from the cache's")


@pytest.fixture
def on_the_cache_machine():
    """A test that reruns the humanoid calls it with the cache's name (and seed) first."""
    return _on_the_cache_machine


@pytest.fixture
def seed_made_here():
    """A test that reruns the humanoid asks it for a seed made on this kind of processor."""
    return _seed_made_here


def _raises_naming(owner: str, field: str, shown: str):
    """pytest.raises for the checks' ValueError naming ``owner.field`` and the value shown."""
    return pytest.raises(ValueError, match=rf"^{re.escape(owner)}\.{re.escape(field)} must be "
                                           rf".+, got {re.escape(shown)}$")


@pytest.fixture
def raises_naming():
    """The config checks' tests: ``with raises_naming("HedgerParams", "k_min", "nan"): ...``."""
    return _raises_naming
