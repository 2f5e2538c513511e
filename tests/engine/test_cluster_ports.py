"""The README's cluster commands, run as written: who can reach what they listen on.

The first test starts the README's ``dask scheduler`` and ``dask worker`` for one machine and
reads the socket table of their processes: every listener (scheduler, its dashboard, each
nanny, each worker and its dashboard) must be bound to 127.0.0.1 or ::1. The second makes the
README's certificates, starts its TLS scheduler and workers, runs a function through ``hrl``'s
own client given the README's environment variables, and finds every one of their listeners
either a dashboard on loopback or a TLS port that closes a connection without a certificate
signed by the README's ``ca.pem``. Only port numbers (and ``HOST``) are substituted, so that a
port taken on this machine does not fail the test.
"""

import asyncio
import contextlib
import os
import re
import shlex
import signal
import socket
import ssl
import subprocess
import sys
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip(
    "distributed", reason="the cluster extra (distributed) is not installed")
import psutil  # noqa: E402  (a dependency of distributed)
from distributed.comm import CommClosedError, connect  # noqa: E402
from distributed.security import Security  # noqa: E402

README = Path(__file__).resolve().parents[2] / "README.md"
SECTION = "## On a cluster: `--scheduler`"
LOOPBACK = {"127.0.0.1", "::1"}
DASK = Path(sys.executable).with_name("dask")


def _section() -> str:
    text = README.read_text()
    assert SECTION in text, f"README.md has no section {SECTION!r}"
    return text.split(SECTION, 1)[1].split("\n## ", 1)[0]


def _commands(block: str) -> list[list[str]]:
    """The block's commands as argument lists: comments, continuations and ``&`` removed."""
    commands = []
    for line in block.replace("\\\n", " ").splitlines():
        argv = shlex.split(line, comments=True)
        if argv and argv[-1] == "&":
            argv = argv[:-1]
        if argv:
            commands.append(argv)
    return commands


def _block(predicate) -> list[list[str]]:
    """The commands of the section's first ``bash`` block for which ``predicate(text)``."""
    blocks = re.findall(r"```bash\n(.*?)```", _section(), re.S)
    found = [b for b in blocks if predicate(b)]
    assert found, f"README.md's section {SECTION!r} has no such bash block"
    return _commands(found[0])


def _one(commands, *head) -> list[str]:
    found = [c for c in commands if c[:len(head)] == list(head)]
    assert len(found) == 1, f"expected one `{' '.join(head)}` command in the block, got {found}"
    return found[0]


def _scheduler_address(argv) -> str:
    """The scheduler's address in ``hrl run ... --scheduler ADDRESS`` or ``dask worker ADDRESS``."""
    if "--scheduler" in argv:
        return argv[argv.index("--scheduler") + 1]
    return next(a for a in argv[2:] if "://" in a)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _substitute(argv, ports, host=None):
    """``argv`` with each fixed port of the README a free one here (0 stays 0), HOST a host."""
    def port(number):
        if number == "0":
            return number
        return str(ports.setdefault(number, _free_port()))
    out = []
    for i, arg in enumerate(argv):
        if host is not None:
            arg = arg.replace("HOST", host)
        if i and argv[i - 1] == "--port" and arg.isdigit():
            arg = port(arg)
        else:
            arg = re.sub(r"(?<=:)(\d+)$", lambda m: port(m.group(1)), arg)
        out.append(arg)
    return out


class Processes:
    """Started commands, each in a process group of its own, all killed at the end."""

    def __init__(self, folder: Path):
        self.folder, self.started = folder, []
        self.env = {k: v for k, v in os.environ.items() if not k.startswith("DASK_")}
        self.env["TMPDIR"] = str(folder)      # the workers' dask-scratch-space

    def start(self, argv, cwd):
        assert argv[0] == "dask", f"expected a dask command, got {argv}"
        log = self.folder / f"{len(self.started)}-{argv[1]}.log"
        proc = subprocess.Popen([str(DASK), *argv[1:]], cwd=cwd, env=self.env,
                                stdout=log.open("w"), stderr=subprocess.STDOUT,
                                start_new_session=True)
        self.started.append((proc, log))
        return proc

    def logs(self) -> str:
        return "\n".join(f"--- {' '.join(p.args)} (exit {p.poll()}):\n"
                         + "\n".join(log.read_text().splitlines()[-15:])
                         for p, log in self.started)

    def pids(self) -> set[int]:
        """The started processes and all their descendants (the nannies' worker processes)."""
        pids = set()
        for proc, _ in self.started:
            parent = psutil.Process(proc.pid)
            pids |= {parent.pid} | {c.pid for c in parent.children(recursive=True)}
        return pids

    def kill(self):
        for proc, _ in self.started:
            with contextlib.suppress(ProcessLookupError):    # group ended
                os.killpg(proc.pid, signal.SIGTERM)
        deadline = time.monotonic() + 10
        for proc, _ in self.started:
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
            with contextlib.suppress(ProcessLookupError):    # group ended
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


@pytest.fixture
def processes(tmp_path):
    procs = Processes(tmp_path)
    try:
        yield procs
    finally:
        procs.kill()


def _wait_for_workers(client, n, processes):
    try:
        client.wait_for_workers(n, timeout=25)
    except TimeoutError:
        pytest.fail(f"{n} workers did not connect in 25 s:\n{processes.logs()}")


def _listeners(pids) -> list[tuple[int, str, int]]:
    """(pid, ip, port) of each listening TCP socket and unconnected UDP socket of ``pids``."""
    found = []
    for pid in pids:
        for c in psutil.Process(pid).net_connections(kind="inet"):
            if (c.type == socket.SOCK_STREAM and c.status == psutil.CONN_LISTEN) or \
                    (c.type == socket.SOCK_DGRAM and not c.raddr):
                found.append((pid, c.laddr.ip, c.laddr.port))
    return found


def _roles(info) -> dict[int, str]:
    """Port -> what the scheduler says listens there (its own, each worker's, each nanny's)."""
    port = lambda address: int(address.rsplit(":", 1)[1])  # noqa: E731
    roles = {port(info["address"]): f"scheduler {info['address']}"}
    if "dashboard" in info["services"]:
        roles[info["services"]["dashboard"]] = "the scheduler's dashboard"
    for address, worker in info["workers"].items():
        roles[port(address)] = f"worker {address}"
        if worker.get("nanny"):
            roles[port(worker["nanny"])] = f"nanny {worker['nanny']}"
        if "dashboard" in worker["services"]:
            roles[worker["services"]["dashboard"]] = f"the dashboard of worker {address}"
    return roles


def _exposed(listeners, roles) -> list[str]:
    return sorted(f"{roles.get(port, 'an unnamed listener')} (pid {pid}) on {ip}:{port}"
                  for pid, ip, port in listeners if ip not in LOOPBACK)


def test_the_readme_cluster_listens_on_loopback_only(tmp_path, processes):
    commands = _block(lambda b: "dask scheduler" in b and "--tls" not in b)
    ports = {}
    scheduler = _substitute(_one(commands, "dask", "scheduler"), ports)
    worker = _substitute(_one(commands, "dask", "worker"), ports)
    address = _scheduler_address(_substitute(_one(commands, ".venv/bin/hrl", "run"), ports))
    assert address == _scheduler_address(worker), "hrl run and dask worker name other addresses"
    n = int(worker[worker.index("--nworkers") + 1])
    processes.start(scheduler, tmp_path)
    processes.start(worker, tmp_path)   # it retries until the scheduler listens
    with distributed.Client(address, timeout="20s") as client:
        _wait_for_workers(client, n, processes)
        pids = processes.pids()
        assert client.submit(os.getpid, pure=False).result(timeout=20) in pids
        roles = _roles(client.scheduler_info())
        listeners = _listeners(pids)
    assert _exposed(listeners, roles) == [], \
        "the README's commands listen beyond loopback:\n" + "\n".join(_exposed(listeners, roles))
    # what was read is theirs: the scheduler and its dashboard; per worker itself, its nanny and
    # its dashboard, each found listening
    assert len(roles) == 2 + 3 * n
    assert set(roles) <= {port for _, _, port in listeners}


def _setup(argv, cwd):
    assert argv[0] in {"openssl", "chmod"}, f"expected an openssl command, got {argv}"
    done = subprocess.run(argv, cwd=cwd, capture_output=True, text=True)
    assert done.returncode == 0, f"{shlex.join(argv)} failed:\n{done.stderr}"


def _contexts(folder: Path) -> dict[str, ssl.SSLContext | None]:
    """Clients: with the README's certificate; with none; with a stranger's; plain TCP."""
    def context(cert=None):
        ctx = ssl.create_default_context(ssl.Purpose.SERVER_AUTH, cafile=folder / "ca.pem")
        ctx.check_hostname = False
        if cert:
            ctx.load_cert_chain(folder / f"{cert}.pem", folder / f"{cert}.key")
        return ctx
    _setup(shlex.split("openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=stranger "
                         "-keyout stranger.key -out stranger.pem"), folder)
    return {"the README's certificate": context("me"), "no certificate": context(),
            "a certificate not signed by ca.pem": context("stranger"), "plain tcp": None}


async def _identity(port: int, ctx) -> str:
    """The type a listener names itself (``identity``), or the exception that refused us."""
    try:
        if ctx is None:
            comm = await connect(f"tcp://127.0.0.1:{port}", timeout=3)
        else:
            comm = await connect(f"tls://127.0.0.1:{port}", timeout=3, ssl_context=ctx)
        try:
            await comm.write({"op": "identity"})
            return (await asyncio.wait_for(comm.read(), 3))["type"]
        finally:
            comm.abort()
    except CommClosedError as err:      # closed by the listener; not a timeout
        return f"refused: {type(err).__name__}"


async def _identities(ports, contexts) -> dict[tuple[int, str], str]:
    keys = [(port, name) for port in ports for name in contexts]
    found = await asyncio.gather(*(_identity(port, contexts[name]) for port, name in keys))
    return dict(zip(keys, found, strict=True))


def test_the_readme_tls_cluster_lets_in_its_certificate_only(tmp_path, processes):
    commands = _block(lambda b: "--tls-cert" in b)
    certs = tmp_path / "certs"
    certs.mkdir()
    for argv in commands:
        if argv[0] in {"openssl", "chmod"}:
            _setup(argv, certs)
    assert {p.name for p in certs.iterdir()} >= {"ca.pem", "me.pem", "me.key"}
    assert (certs / "me.key").stat().st_mode & 0o077 == 0, "me.key is readable by others"
    ports = {}
    scheduler = _substitute(_one(commands, "dask", "scheduler"), ports, "127.0.0.1")
    worker = _substitute(_one(commands, "dask", "worker"), ports, "127.0.0.1")
    hrl = _substitute(_one(commands, ".venv/bin/hrl", "run"), ports, "127.0.0.1")
    address = _scheduler_address(hrl)
    assert address == _scheduler_address(worker) and address.startswith("tls://")
    n = int(worker[worker.index("--nworkers") + 1])
    processes.start(scheduler, certs)
    processes.start(worker, certs)   # it retries until the scheduler listens
    ours = Security(tls_ca_file=str(certs / "ca.pem"), tls_client_cert=str(certs / "me.pem"),
                    tls_client_key=str(certs / "me.key"), require_encryption=True)
    with distributed.Client(address, security=ours, timeout="20s") as client:
        _wait_for_workers(client, n, processes)
        pids = processes.pids()
        roles = _roles(client.scheduler_info())
        listeners = _listeners(pids)

    # hrl's own client, given the certificate by the README's environment variables only
    env = {k: v for k, v in processes.env.items() if not k.startswith("DASK_")}
    for argv in commands:
        if argv[0] == "export":
            env.update(a.split("=", 1) for a in argv[1:])
    assert {k for k in env if k.startswith("DASK_")}, "the README exports no DASK_ variable"
    code = ("import sys, os; from hrl.engine.executors import cluster_executor; "
            "ex = cluster_executor(sys.argv[1]); print(ex.submit(os.getpid).result(timeout=20)); "
            "ex.client.close()")
    done = subprocess.run([sys.executable, "-c", code, address], cwd=certs, env=env,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert int(done.stdout.split()[-1]) in pids      # it ran on one of the README's workers
    without = subprocess.run([sys.executable, "-c", code, address], cwd=certs, env=processes.env,
                             capture_output=True, text=True, timeout=60)
    assert without.returncode != 0 and "needs this client's certificate: set " \
        "DASK_DISTRIBUTED__COMM__TLS__CA_FILE" in without.stderr

    # every listener: a dashboard on loopback, or a TLS port that lets in ca.pem's certificates only
    assert len(roles) == 2 + 3 * n
    assert set(roles) <= {port for _, _, port in listeners}
    dashboards = {port for port, role in roles.items() if "dashboard" in role}
    exposed = [x for x in _exposed(listeners, roles) if "dashboard" in x]
    assert exposed == [], "dashboards (plain HTTP) beyond loopback:\n" + "\n".join(exposed)
    comm_ports = sorted({port for _, _, port in listeners} - dashboards)
    assert comm_ports == sorted(set(roles) - dashboards), "a listener the scheduler does not name"
    found = asyncio.run(_identities(comm_ports, _contexts(certs)))
    kinds = {roles[port].split()[0].capitalize() for port in comm_ports}
    assert kinds == {"Scheduler", "Worker", "Nanny"}
    for port in comm_ports:
        assert found[port, "the README's certificate"] == roles[port].split()[0].capitalize()
        for name in ("no certificate", "a certificate not signed by ca.pem", "plain tcp"):
            assert found[port, name].startswith("refused"), \
                f"{roles[port]} answered a client with {name}: {found[port, name]}"
