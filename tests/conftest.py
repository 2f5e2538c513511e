"""What several tests share."""

import pytest

from hrl.engine import store


def _on_the_cache_machine(name: str) -> None:
    """Skips a test that reruns the humanoid against its cache on another kind of processor.

    The humanoid's results differ in the last digits between processors (and then, the physics
    being chaotic, in whole walks): the code that made a cache reproduces it bit for bit only on
    the kind of processor it ran on (the ledger's 'Results and the machine'). Elsewhere,
    ``hrl recertify --baseline`` compares code with code on one machine instead.
    """
    made_on = store.load_manifest(name)["machine"]["cpu"]
    here = store.machine()["cpu"]
    if made_on != here:
        pytest.skip(f"{name} was cached on {made_on!r}; this machine is {here!r}, whose "
                    "floating point differs in the last digits")


@pytest.fixture
def on_the_cache_machine():
    """A test that reruns the humanoid calls it with the cache's name first."""
    return _on_the_cache_machine
