"""What several tests share."""

import re
import shutil
from pathlib import Path

import pytest

from hrl.engine import machines


@pytest.fixture(scope="session", autouse=True)
def _list_helpers_cached():
    """Each process that runs tests set up as one that runs units is: numba's list helpers cached.

    A fixture, not a configure hook: xdist's controller runs no test and need not import numba.
    """
    from hrl.engine import executors

    executors.cache_list_helpers()


def pytest_collection_modifyitems(config, items):
    """The built book's browser tests first, the others as collected.

    They take longest, and share one browser and the pages they open again (test_book_html's
    ``opened``) within a process: first, they go to one worker together (pytest-xdist hands
    out the first tests in large consecutive batches), and the run does not end waiting on them.
    """
    first = [item for item in items if item.path.name == "test_book_html.py"]
    items[:] = first + [item for item in items if item.path.name != "test_book_html.py"]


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
    Meanwhile three checks the loaders repeat for each of the 330 seed files read (first as a
    cache is verified, then as the seed's arrays are loaded) are remembered by their inputs:
    a manifest's check against the schema (the same manifest's, by its path and content), a
    job's code identity (the same job's, by the library folder and the job's modules; the code
    does not change meanwhile) and a seed file's check against its record (the same file, by
    its inode, time and size, and the same record). Each cache is still checked whole, and each
    seed file against its manifest, once.
    """
    import json
    import os

    from hrl.analysis import scorecard
    from hrl.engine import disk, identity, manifests, seedfiles

    schema_check, code_identity = manifests.manifest_problem, identity.identity
    file_check = seedfiles.seed_file_problem
    said: dict[tuple, object] = {}

    def once(key, check, *args):
        if key not in said:
            said[key] = check(*args)
        return said[key]

    def manifest_problem(manifest, path):
        return once(("schema", str(path), json.dumps(manifest, sort_keys=True)), schema_check,
                    manifest, path)

    def job_identity(job):
        return once(("identity", str(identity.PACKAGE_DIR), tuple(job.code_roots())),
                    code_identity, job)

    def seed_file_problem(folder, seed, record):
        try:
            found = os.lstat(disk.seed_path(folder, seed))
        except OSError:
            return file_check(folder, seed, record)
        return once(("seed file", str(folder), seed, json.dumps(record, sort_keys=True),
                     found.st_ino, found.st_mtime_ns, found.st_size), file_check,
                    folder, seed, record)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(manifests, "manifest_problem", manifest_problem)
        patch.setattr(identity, "identity", job_identity)
        patch.setattr(seedfiles, "seed_file_problem", seed_file_problem)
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
