"""The executors: where a job's units run, and what happens when a worker dies.

:func:`results` is the one place that executes units, for the runner and for recertification
alike: in this process, in forked local workers, or through any ``concurrent.futures``
executor (a dask.distributed client's: :func:`cluster_executor`). Every executor follows one
worker-death policy (:class:`_Deaths`), and a cluster's worker must run this process's code and
package versions (:class:`ForeignWorker`).
"""

from __future__ import annotations

import concurrent.futures
import ctypes
import functools
import multiprocessing
import multiprocessing.connection
import os
import signal
import socket
import sys
import time
from typing import NamedTuple

import pandas as pd

from hrl.engine import identity, machines
from hrl.jobs import Job


class Unit(NamedTuple):
    """A finished unit: a seed's rows and arrays, with what it cost and where it ran."""

    seed: int
    rows: pd.DataFrame
    arrays: dict
    wall_seconds: float
    load_average: float
    cpu_seconds: float
    cpu: str
    """The processor it ran on (the model name)."""
    isa: str | None = None
    """Its instruction-set level (:func:`hrl.engine.machines.isa_level`): results replay bit for bit
    only within a class of levels (:func:`hrl.engine.machines.replay_class`)."""
    packages: dict | None = None
    """The package versions it ran with (:func:`hrl.engine.machines.package_versions`)."""


def run_unit(job: Job, task: tuple[int, int | None]) -> Unit:
    """Runs a unit; where it ran (processor, level, packages) is this process's machine's."""
    seed, runs = task
    start, load, cpu_start = time.perf_counter(), os.getloadavg()[0], time.process_time()
    rows, arrays = job.run(seed, runs)
    wall, cpu_seconds = time.perf_counter() - start, time.process_time() - cpu_start
    here = machines.machine()
    return Unit(seed, rows, arrays, wall, (load + os.getloadavg()[0]) / 2, cpu_seconds,
                here["cpu"], here.get("isa"), machines.package_versions())


def prepare(job: Job) -> None:
    """Sets this process up to run ``job``'s units: numba's list helpers cached, then the job's own.

    Called once per process before the first unit (forked workers inherit it), so that no unit's
    time includes it.
    """
    cache_list_helpers()
    job.prepare()


@functools.cache
def cache_list_helpers() -> None:
    """Keeps what numba compiles to build a typed list from Python in its on-disk cache.

    numba compiles the helpers behind ``numba.typed.List`` (making a list, appending to it) for
    each item type in every process, without keeping them: some two seconds in the first run of
    the compiled 2D world, which passes its learners' arrays as typed lists. From here on they
    are cached beside numba's own sources (or in ``NUMBA_CACHE_DIR``) as our kernels are beside
    ours, and later processes load them. The machine code is the same either way; only where it
    comes from changes. Where no cache can be written they are compiled, as before.
    """
    from numba.typed import typedlist

    for helper in (typedlist._make_list, typedlist._append):
        try:
            helper.enable_caching()
        except RuntimeError:  # no cache folder can be written: compiled in each process
            return


class ForeignWorker(RuntimeError):
    """A worker of a cluster runs other code or other package versions than this process."""


#: What this process, as a cluster's worker, runs each job with (by the job's name): its code
#: identity and package versions, read when it first ran the job, as the code it then loaded.
_PREPARED: dict[str, dict] = {}


def remote_unit(job: Job, task: tuple[int, int | None]) -> tuple[Unit, dict]:
    """A unit on a cluster's worker, with the code identity and versions it ran under.

    The first unit of a job in a worker process prepares the job there (its kernels compiled or
    loaded), so that no unit's time includes it, as in the local pool. The identity reported is
    of the code the worker has loaded (:func:`hrl.engine.identity.loaded_identity`), checked
    before every unit: a worker whose modules' files changed after it started refuses with
    :class:`~hrl.engine.identity.CodeChanged`, naming itself.
    """
    worker = f"{socket.gethostname()}:{os.getpid()}"
    try:
        loaded = identity.loaded_identity(job)
    except identity.CodeChanged as err:
        raise identity.CodeChanged(f"worker {worker}: {err}; nothing of it written") from None
    if job.name not in _PREPARED:
        prepare(job)
        _PREPARED[job.name] = {"identity": loaded, "packages": machines.package_versions(),
                               "host": socket.gethostname(), "pid": os.getpid()}
    if loaded != _PREPARED[job.name]["identity"]:
        raise identity.CodeChanged(f"worker {worker}: the code of {job.name} on disk is not "
                                   "the code it prepared the job with: restart it; nothing of "
                                   "it written")
    return run_unit(job, task), _PREPARED[job.name]


def check_worker(job: Job, said: dict, current: str, versions: dict, worker: str) -> None:
    """A :class:`ForeignWorker` error unless the worker ran this code with these versions."""
    if said["identity"] != current:
        raise ForeignWorker(
            f"worker {worker} ran {job.name} with other code (identity "
            f"{said['identity'][:12]}, here {current[:12]}): install this checkout there "
            "(the same commit, `pip install -c constraints.txt -e .`); nothing of it written")
    differ = {k: (v, said["packages"].get(k)) for k, v in versions.items()
              if said["packages"].get(k) != v}
    if differ:
        what = ", ".join(f"{k} {theirs} (here {ours})" for k, (ours, theirs) in differ.items())
        raise ForeignWorker(f"worker {worker} ran {job.name} with other package versions: "
                            f"{what}; install constraints.txt's pins there; nothing of it "
                            "written")


def _worker_start(parent: int) -> None:
    """A worker leaves signals to its parent and dies with it (Linux: PR_SET_PDEATHSIG)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


class WorkerLost(RuntimeError):
    """A worker process died twice while running the same seed (killed, out of memory)."""


class _Deaths:
    """The one worker-death policy of every executor, local or a cluster's.

    A seed whose worker dies (killed by a signal, out of memory) is run again once, said on
    stderr; a second death raises :class:`WorkerLost` naming the seed.
    """

    def __init__(self, job: Job):
        self.job, self.count = job, {}

    def died(self, seed: int, cause: str) -> None:
        """Counts a death of the worker running ``seed``: ``cause`` says how it was seen."""
        self.count[seed] = self.count.get(seed, 0) + 1
        who = f"the worker running seed {seed} of {self.job.name}"
        if self.count[seed] > 1:
            raise WorkerLost(f"{who} died twice ({cause}: killed by a signal, out of memory?); "
                             "the seeds finished before are kept") from None
        print(f"hrl: {who} died ({cause}); running it again", file=sys.stderr)


class SchedulerLost(RuntimeError):
    """The cluster's scheduler stopped answering during a run: the finished seeds are kept."""


def _worker_loop(conn, job: Job, parent: int) -> None:
    """A worker: runs the units its parent sends, and sends back each result or error."""
    _worker_start(parent)
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        try:
            conn.send(("done", run_unit(job, task)))
        except Exception as err:  # the parent raises it
            conn.send(("failed", err))


def results(job: Job, todo: list[tuple[int, int | None]], jobs: int = 1,
            executor: concurrent.futures.Executor | None = None):
    """Units of ``job`` as they finish (:class:`Unit`): ``todo`` holds (seed, runs) pairs.

    ``runs`` None runs a seed whole. The units are computed in this process, in ``jobs`` forked
    workers that stop with it, or, given an ``executor`` (the ``concurrent.futures`` interface:
    a dask.distributed client's, :func:`cluster_executor`), wherever it sends them. A worker
    that dies while it runs a seed (killed by a signal, as the out-of-memory killer does) is
    replaced and its seed run again once; a second death raises :class:`WorkerLost` naming the
    seed. A unit from an executor's worker that ran other code or other package versions raises
    :class:`ForeignWorker` naming the worker.
    """
    if executor is not None:
        yield from _executor_results(job, todo, executor)
        return
    if jobs == 1 or len(todo) == 1:
        yield from map(functools.partial(run_unit, job), todo)
        return
    ctx = multiprocessing.get_context("fork")

    def start():
        mine, theirs = ctx.Pipe()
        process = ctx.Process(target=_worker_loop, args=(theirs, job, os.getpid()), daemon=True)
        process.start()
        theirs.close()
        return process, mine

    pending, busy, deaths = list(todo), {}, _Deaths(job)
    workers = []
    try:
        workers = [start() for _ in range(min(jobs, len(todo)))]
        while pending or busy:
            for i, (_, conn) in enumerate(workers):
                if i not in busy and pending:
                    busy[i] = pending.pop(0)
                    conn.send(busy[i])
            ready = multiprocessing.connection.wait(
                [conn for _, conn in workers] + [process.sentinel for process, _ in workers])
            for i, (process, conn) in enumerate(workers):
                if conn in ready or process.sentinel in ready:
                    try:
                        status, result = conn.recv() if conn.poll() else (None, None)
                    except (EOFError, OSError):
                        status, result = None, None
                    if status == "failed":
                        raise result
                    if status == "done":
                        del busy[i]
                        yield result
                        continue
                    if process.is_alive():
                        continue
                    task = busy.pop(i, None)  # the worker died: rerun its seed, in another
                    if task is not None:
                        deaths.died(task[0], f"exit status {process.exitcode}")
                        pending.insert(0, task)
                    conn.close()
                    workers[i] = start()
    finally:
        for process, _ in workers:
            if process.is_alive():
                process.terminate()
        for process, conn in workers:
            process.join(timeout=5)
            if process.is_alive():  # not yet able to take a signal as Python: kill it
                process.kill()
                process.join()
            conn.close()


def _died(err: BaseException) -> bool:
    """Whether a future's error says that the worker running it died (not that the unit failed)."""
    return type(err).__name__ in ("KilledWorker", "BrokenProcessPool", "BrokenExecutor")


def _executor_results(job: Job, todo: list[tuple[int, int | None]],
                      executor: concurrent.futures.Executor):
    current, versions = identity.identity(job), machines.package_versions()
    pending = {executor.submit(remote_unit, job, task): task for task in todo}
    deaths = _Deaths(job)
    try:
        while pending:
            done, _ = concurrent.futures.wait(pending, timeout=1.0,
                                              return_when=concurrent.futures.FIRST_COMPLETED)
            for future in done:
                task = pending.pop(future)
                try:
                    unit, said = future.result()
                except concurrent.futures.CancelledError:
                    raise SchedulerLost(
                        f"the cluster stopped answering (its scheduler ended?) while seed "
                        f"{task[0]} of {job.name} was out; the seeds finished before are kept: "
                        "start the scheduler again and run the same command") from None
                except Exception as err:
                    if not _died(err):
                        raise
                    deaths.died(task[0], type(err).__name__)
                    pending[executor.submit(remote_unit, job, task)] = task
                    continue
                check_worker(job, said, current, versions, f"{said['host']}:{said['pid']}")
                yield unit
    finally:
        for future in pending:
            future.cancel()


def cluster_executor(address: str):
    """A ``concurrent.futures`` executor that sends units to the dask scheduler at ``address``.

    Needs the ``cluster`` extra. The caller closes the returned client (``executor.client``).
    """
    try:
        from distributed import Client
    except ImportError:
        raise ValueError("--scheduler needs the cluster extra (distributed not installed): "
                         "pip install -c constraints.txt -e '.[cluster]'") from None
    import dask

    if address.startswith("tls://") and not all(
            dask.config.get(f"distributed.comm.tls.{key}", None)
            for key in ("ca-file", "client.cert", "client.key")):
        raise ValueError(f"--scheduler {address} needs this client's certificate: set "
                         "DASK_DISTRIBUTED__COMM__TLS__CA_FILE, "
                         "DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT and "
                         "DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY (README, \"On a cluster\")")
    try:
        client = Client(address, timeout="30s")
    except (OSError, TimeoutError) as err:
        raise ValueError(f"no dask scheduler answers at --scheduler {address} ({err}); start "
                         "one (`dask scheduler`) or check the address") from None
    executor = client.get_executor(pure=False)
    executor.client = client
    return executor
