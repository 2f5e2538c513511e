"""Where and with what a result was made: the processor, its instruction-set level, packages.

Results replay bit for bit only within a class of instruction-set levels
(:func:`replay_class`) and with the same package versions (:func:`package_versions`); the
runner records both for every seed.
"""

from __future__ import annotations

import functools
import os
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path

from hrl.engine import disk

PACKAGES = ("numpy", "numba", "llvmlite", "scipy", "pandas", "dm-env", "mujoco",
            "dm-control")


def git_version() -> dict:
    """The checkout's commit and whether the library's files differ from it."""
    def git(*args):
        return subprocess.run(["git", *args], cwd=disk.PACKAGE_DIR, capture_output=True, text=True,
                              check=False).stdout.strip()
    commit = git("rev-parse", "HEAD") or None
    dirty = bool(git("status", "--porcelain", "--", str(disk.PACKAGE_DIR))) if commit else None
    return {"git_commit": commit, "git_dirty": dirty}


def package_versions() -> dict:
    """Versions of Python, of the C library, and of the packages that can change the numbers.

    Read once per process (a fresh copy each call): the versions of what it runs with, even if
    the installation changes under it; reading them costs about 15 ms, which every unit paid.
    """
    return dict(_installed_versions())


@functools.cache
def _installed_versions() -> dict:
    versions = {"python": sys.version.split()[0]}
    libc, libc_version = platform.libc_ver()
    if libc == "glibc" and libc_version:
        versions["glibc"] = libc_version
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return versions


#: The x86-64 psABI's micro-architecture levels, each with the flags of /proc/cpuinfo it adds
#: to the level before (SSE3 shows as ``pni``, LZCNT as ``abm``, OSXSAVE as ``xsave``).
ISA_LEVELS = (
    ("x86-64-v2", frozenset({"cx16", "lahf_lm", "popcnt", "pni", "sse4_1", "sse4_2", "ssse3"})),
    ("x86-64-v3", frozenset({"avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "abm", "movbe",
                             "xsave"})),
    ("x86-64-v4", frozenset({"avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl"})),
)


#: The names ``platform.machine()`` gives x86-64.
X86_64 = ("x86_64", "amd64")


#: The levels whose machines replay one another's results bit for bit (with the pinned packages,
#: on Linux with glibc): glibc's libm takes its FMA variants from v3 on, and a v4 machine runs
#: the code paths of a v3 one (no numpy ufunc, dispatched by processor, is on them).
REPLAY_V3 = ("x86-64-v3", "x86-64-v4")


def isa_level(flags: set[str], arch: str) -> str:
    """The instruction-set level of a processor with ``flags`` (/proc/cpuinfo's) and ``arch``.

    For x86-64 the psABI's level the flags reach: ``x86-64-v4``, ``-v3``, ``-v2`` or
    ``x86-64``; for another architecture its name (``aarch64``, ``arm64``).
    """
    if arch.lower() not in X86_64:
        return arch
    level = "x86-64"
    for name, needs in ISA_LEVELS:
        if not needs <= set(flags):
            break
        level = name
    return level


def replay_class(level: str | None) -> str | None:
    """The class of machines that replay one another's results bit for bit: a level's.

    ``x86-64-v3`` for v3 and v4; any other level is a class of its own (None stays None).
    """
    return REPLAY_V3[0] if level in REPLAY_V3 else level


def machine() -> dict:
    """What the results were computed on: the processor (``cpu``) and its level (``isa``).

    ``isa`` is :func:`isa_level` of /proc/cpuinfo's flags; None where they cannot be read on
    x86-64 (not Linux): a level not known, of which nothing is said.
    """
    cpu, flags = None, None
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and cpu is None:
                cpu = value.strip()
            elif key.strip() == "flags" and flags is None:
                flags = set(value.split())
            if cpu is not None and flags is not None:
                break
    except OSError:
        pass
    cpu, arch = cpu or platform.processor(), platform.machine()
    isa = isa_level(flags, arch) if flags is not None or arch.lower() not in X86_64 else None
    return {"platform": platform.platform(), "cpu": cpu, "isa": isa, "cores": os.cpu_count(),
            "load_average_1min": round(os.getloadavg()[0], 2)}


def environment() -> dict:
    """Where and with what something was computed: date, code, packages, machine.

    The provenance every record of ours carries (a benchmark's, beside a manifest's own).
    """
    return {"date": disk.now(), "code": git_version(), "packages": package_versions(),
            "machine": machine()}
