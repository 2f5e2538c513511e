"""What several tests share."""

import re
import shutil
from pathlib import Path

import pytest

from hrl.engine import machines


def _replays_here() -> None:
    """Skips a test that reruns the humanoid against its cache where the cache cannot replay.

    The humanoid's caches replay bit for bit on x86-64 processors at level x86-64-v3 or above
    (README, "Which machines replay the cache"); elsewhere the last digits differ, and then,
    the physics being chaotic, whole walks.
    """
    level = machines.machine()["isa"]
    if machines.replay_class(level) != machines.REPLAY_V3[0]:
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


@pytest.fixture
def tree(tmp_path, monkeypatch):
    """A copy of the library's sources, which code identities are then computed from."""
    from hrl.engine import identity

    copy = tmp_path / "src" / "hrl"
    shutil.copytree(identity.PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(identity, "PACKAGE_DIR", copy)
    return copy


@pytest.fixture(scope="session")
def cached_scorecard():
    """Every claim's result computed from the cache, once per test process.

    Computing it reads and verifies every cache (some ten seconds); the tests only read it.
    """
    from hrl.analysis import scorecard

    return scorecard.scorecard()


@pytest.fixture(scope="session")
def sound_cache(tmp_path_factory):
    """``sound_cache(experiment, seeds, out)``: a sound cache of those seeds under ``out``.

    Each experiment's seeds are run once per test process, into a folder of their own; each
    test gets a copy of that experiment's folder (contents and file times) under its ``out``,
    as if it had run them there itself, without paying for the run again. Returns ``out``.
    """
    from hrl.engine.runner import run

    made = {}

    def copy(experiment, seeds, out: Path) -> Path:
        key = (experiment, tuple(seeds))
        if key not in made:
            made[key] = tmp_path_factory.mktemp("sound-cache")
            run(experiment, list(seeds), out=made[key], progress=False)
        shutil.copytree(made[key] / experiment.name, out / experiment.name, symlinks=True)
        return out

    return copy
