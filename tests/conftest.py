"""What several tests share."""

import re

import pytest

from hrl.engine import store


def _replays_here() -> None:
    """Skips a test that reruns the humanoid against its cache where the cache cannot replay.

    The humanoid's caches replay bit for bit on x86-64 processors at level x86-64-v3 or above
    (README, "Which machines replay the cache"); elsewhere the last digits differ, and then,
    the physics being chaotic, whole walks.
    """
    level = store.machine()["isa"]
    if store.replay_class(level) != store.REPLAY_V3[0]:
        pytest.skip(f"this machine is {level}; the humanoid's caches replay bit for bit on "
                    f"x86-64-v3 and above only")


@pytest.fixture
def replays_here():
    """A test that reruns the humanoid against its cache calls it first."""
    return _replays_here


def _raises_naming(owner: str, field: str, shown: str):
    """pytest.raises for the checks' ValueError naming ``owner.field`` and the value shown."""
    return pytest.raises(ValueError, match=rf"^{re.escape(owner)}\.{re.escape(field)} must be "
                                           rf".+, got {re.escape(shown)}$")


@pytest.fixture
def raises_naming():
    """The config checks' tests: ``with raises_naming("HedgerParams", "k_min", "nan"): ...``."""
    return _raises_naming
