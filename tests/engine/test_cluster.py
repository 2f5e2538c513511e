"""The runner on a dask.distributed cluster: a LocalCluster of two worker processes here.

The parent stays the only writer; the rows equal the committed cache; a killed worker is
survived; a worker that runs other code is refused.
"""

import dataclasses
import signal
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from cases import DyingTask

from hrl.engine import admission, executors, identity, machines, seedfiles, store
from hrl.engine.executors import ForeignWorker, WorkerLost
from hrl.engine.runner import run
from hrl.jobs.measurement import Measurement
from hrl.registry import get

distributed = pytest.importorskip("distributed")
dask = pytest.importorskip("dask")


@pytest.fixture(scope="module")
def executor():
    """A client's executor on a LocalCluster of two single-threaded worker processes.

    ``allowed-failures`` 0: the scheduler gives up on a task at its first dead worker, so the
    runner's own resubmission is what is tested; ``worker-saturation`` 1: a worker holds only
    the task it runs, so that a death fails no other seed's task.
    """
    with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                          "distributed.scheduler.worker-saturation": 1.0}):
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                           host="127.0.0.1", dashboard_address=None)
        client = distributed.Client(cluster)
        yield client.get_executor(pure=False)
        client.close()
        cluster.close()


# The cheapest seeds of 2d-flat-wa's cache, whole (a third of a second each), and the first ten
# runs of 2d-discovery-filter's seed 0, which discover its first two sub-goals (a whole seed of
# discovery takes seconds; a shorter run gives exactly the first rows of the whole one).
@pytest.mark.parametrize("name, seeds, runs", [("2d-flat-wa", [4, 18, 19], None),
                                               ("2d-discovery-filter", [0], 10)])
def test_a_cluster_gives_the_cached_rows(tmp_path, executor, name, seeds, runs):
    job = get(name) if runs is None else dataclasses.replace(get(name), runs=runs)
    folder = run(job, seeds, out=tmp_path, progress=False, executor=executor)
    cached = store.load_runs(name)
    assert seedfiles.rows_equal(pd.read_csv(folder / "runs.csv"),
                            cached[cached.seed.isin(seeds) & (cached.run < job.runs)])
    records = store.load_manifest(name, tmp_path)["seeds"]
    assert all(r["code"]["identity"] == identity.identity(job) for r in records.values())
    for seed in seeds:
        arrays, kept = store.load_seed(job, seed, tmp_path), store.load_seed(name, seed)
        if runs is None:
            assert arrays.keys() == kept.keys()
        for key in ("trajectory_0", "trajectory_1", "policy_after_0"):  # of the first runs
            np.testing.assert_array_equal(arrays[key], kept[key])


def test_a_worker_with_other_code_is_refused(tmp_path, executor, monkeypatch):
    job = get("2d-flat-wa")
    real = identity.identity(job)
    monkeypatch.setattr(executors.identity, "identity", lambda j: "0" * 64 if j is job else real)
    with pytest.raises(ForeignWorker, match=r"worker \S+:\d+ ran 2d-flat-wa with other code "
                                            r"\(identity [0-9a-f]{12}, here 000000000000\)"):
        run(job, [19], out=tmp_path, progress=False, executor=executor)  # its cheapest seed
    assert not store.load_manifest("2d-flat-wa", tmp_path)["seeds"]


def test_other_package_versions_are_refused():
    job = get("2d-flat-wa")
    said = {"identity": "a" * 64, "packages": {"numpy": "1.0"}}
    with pytest.raises(ForeignWorker, match="numpy 1.0 \\(here 2"):
        executors.check_worker(job, said, "a" * 64, machines.package_versions(), "w:1")


def test_no_scheduler_is_a_clear_error(monkeypatch):
    # The runner's client waits 30 s for a scheduler to answer; this one gives up after 1 s,
    # with the same refusal behind it and so the same error.
    client = distributed.Client
    monkeypatch.setattr(distributed, "Client",
                        lambda address, **kwargs: client(address, **{**kwargs, "timeout": "1s"}))
    with pytest.raises(ValueError, match="no dask scheduler answers at --scheduler "
                                         "tcp://127.0.0.1:9"):
        executors.cluster_executor("tcp://127.0.0.1:9")


def test_sigterm_cancels_the_cluster_run_and_keeps_what_was_written(tmp_path, executor):
    import json
    import subprocess
    import sys
    address = executor._client.scheduler.address
    cmd = [sys.executable, "-m", "hrl.engine.cli", "run", "2d-flat-wa", "--seeds", "0-9",
           "--scheduler", address, "--quiet", "--out", str(tmp_path)]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    manifest = tmp_path / "2d-flat-wa" / "manifest.json"
    deadline = time.time() + 120
    while time.time() < deadline and not (manifest.exists()
                                          and json.loads(manifest.read_text())["seeds"]):
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 143, err
    lines = [line for line in err.splitlines() if line.startswith("hrl:")]
    assert lines and "interrupted by SIGTERM" in lines[-1] and "Traceback" not in err
    kept = json.loads(manifest.read_text())["seeds"]
    assert 0 < len(kept) < 10
    assert admission.verify(get("2d-flat-wa"), tmp_path)[0].endswith("runs them")  # resumable


def _library_copy(tmp_path) -> Path:
    """A copy of the library, its files' times kept (older than this process, as checked out)."""
    import shutil

    copy = tmp_path / "hrl"
    shutil.copytree(identity.PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    return copy


def _edit(copy: Path) -> None:
    """Changes what HEDGER's module does, as an edit on disk would (its time now)."""
    path = copy / "core" / "hedger.py"
    path.write_text(path.read_text() + "\nCHANGED = 1\n")


def test_workers_that_outlived_an_edit_of_the_code_are_refused(tmp_path, executor):
    """The workers keep running the modules they imported; the files they would report change."""
    job = get("2d-flat-wa")
    copy = _library_copy(tmp_path)
    client = executor._client

    def point_at(folder):
        from hrl.engine import identity as worker_identity
        worker_identity.PACKAGE_DIR = Path(folder)

    client.run(point_at, str(copy))
    try:
        run(job, [0], out=tmp_path / "before", progress=False, executor=executor)  # loaded
        _edit(copy)
        with pytest.raises(identity.CodeChanged, match=r"^worker \S+:\d+: hrl.core.hedger "
                                                       r"changed on disk after this process"):
            run(job, [1], out=tmp_path / "before", progress=False, executor=executor)
    finally:
        client.run(point_at, str(identity.PACKAGE_DIR))
    assert list(store.load_manifest("2d-flat-wa", tmp_path / "before")["seeds"]) == ["0"]


def test_a_seed_finished_after_the_code_changed_on_disk_is_not_written(tmp_path, monkeypatch):
    copy = _library_copy(tmp_path)
    monkeypatch.setattr(identity, "PACKAGE_DIR", copy)
    small = dataclasses.replace(get("2d-flat-wa"), name="small", runs=2, seeds=3)
    real = type(small).run

    def run_then_edit(self, seed, runs=None):
        out = real(self, seed, runs)
        if seed == 1:
            _edit(copy)
        return out

    monkeypatch.setattr(type(small), "run", run_then_edit)
    with pytest.raises(identity.CodeChanged, match=r"changed on disk while this run went on .*"
                                                   r"seed 1, finished after, is not written"):
        run(small, [0, 1, 2], out=tmp_path, progress=False)
    assert list(store.load_manifest("small", tmp_path)["seeds"]) == ["0"]
    with pytest.raises(identity.CodeChanged, match=r"hrl.core.hedger changed on disk after "
                                                   r"this process .* restart it"):
        run(small, [1], out=tmp_path, progress=False)    # this process loaded the old code


# After the tests that run the 2D world on the module's cluster: a killed worker's replacement
# starts cold, and its first 2D unit would compile what its predecessor had (seconds).
def test_a_killed_worker_is_survived_and_a_second_death_named(tmp_path, executor, capsys):
    marks = tmp_path / "marks"
    marks.mkdir()
    once = Measurement("dying", "a worker killed once", DyingTask(str(marks), deaths=1))
    folder = run(once, [0, 1, 2], out=tmp_path / "once", progress=False, executor=executor)
    assert sorted(pd.read_csv(folder / "runs.csv").square) == [0, 1, 4]
    assert "the worker running seed 1 of dying died (KilledWorker); running it again" in \
        capsys.readouterr().err
    twice = Measurement("dying", "a worker killed twice", DyingTask(str(marks), deaths=3))
    start = time.monotonic()
    with pytest.raises(WorkerLost, match="the worker running seed 1 of dying died twice"):
        run(twice, [0, 1, 2], out=tmp_path / "twice", progress=False, executor=executor)
    assert time.monotonic() - start < 60
    assert "1" not in store.load_manifest("dying", tmp_path / "twice")["seeds"]


@dataclasses.dataclass(frozen=True)
class SlowTask:
    """A measurement's task whose units take a second each."""

    units: int = 6

    def run(self, unit):
        time.sleep(1.0)
        return pd.DataFrame({"square": [unit * unit]}), {}


def test_a_scheduler_that_stops_mid_run_ends_it_in_one_line_keeping_the_seeds(tmp_path):
    import threading

    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None)
    client = distributed.Client(cluster)
    slow = Measurement("slow", "units of a second each", SlowTask())
    done = threading.Event()

    def stop_after_the_first_seed():
        manifest = tmp_path / "slow" / "manifest.json"
        while not done.wait(0.2):
            if manifest.exists() and '"0"' in manifest.read_text():
                cluster.close()                      # the scheduler stops mid-run
                return

    stopper = threading.Thread(target=stop_after_the_first_seed)
    stopper.start()
    try:
        with pytest.raises(executors.SchedulerLost, match=r"^the cluster stopped answering "
                                                       r"\(its scheduler ended\?\) while seed"):
            run(slow, list(range(6)), out=tmp_path, progress=False,
                executor=client.get_executor(pure=False))
    finally:
        done.set()
        stopper.join()
        client.close()
        cluster.close()
    kept = store.load_manifest("slow", tmp_path)["seeds"]
    assert 0 < len(kept) < 6 and admission.verify(slow, tmp_path, complete=False) == []
