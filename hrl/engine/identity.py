"""A job's code identity: the code that can change its results, hashed by behaviour.

A module's digest is the SHA-256 of a canonical text of its syntax tree with every docstring
removed (a module's, a class's, a function's, and an attribute's: every statement that is a bare
string), so comments, docstrings and formatting leave it unchanged and any change to what the
code does changes it.
The canonical text (:func:`canonical`) is written here rather than by :func:`ast.dump`, whose
output differs between the Pythons the library supports (3.11 to 3.13) for the same source: 3.12
adds an empty ``type_params`` to every function and class, 3.13 leaves out empty fields, and a
new version may add optional fields. Each node is written as its class's name and, in the order
of its ``_fields``, ``name=value`` for each field that is neither None nor an empty list (a
constant's value always, and its ``kind`` when it has one); lists in order; strings by
:func:`ascii` (which, unlike :func:`repr`, does not depend on the Unicode tables of the version)
and other constants by :func:`repr`; no positions. The literal parts of an f-string are written
as the f-string evaluates them: 3.12 leaves empty strings around a format specification's
replacement fields (``f"{x:{w}}"``) that 3.11 and 3.13 do not, so empty parts are dropped and
adjacent ones joined. Every supported Python thus gives a module the same digest, and a cache made
under one is recognised under another.

A job's identity hashes the digests of its import closure: the modules its
:meth:`~hrl.jobs.Job.code_roots` name, every ``hrl`` module they import (at the top or inside a
function: read from the source, not from what happens to be loaded; an import for annotations
under ``if TYPE_CHECKING:`` never runs and does not count), the packages that hold them, and so
on. The registry is left out: a job's frozen configuration, which the manifest
compares in full, is all of it that reaches a result. Third-party code is covered by the pinned
package versions the manifest records.

A process runs the code it imported, which is the code on disk only while the files are not
changed under it: :func:`loaded_identity` is the identity of what a process runs, refused where a
module file of the job changed after the process started (a worker that outlived an edit).

Only the standard library is imported, so any interpreter can load this file on its own to
compare the digests it computes.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib.util
import os
import sys
import time
from pathlib import Path

#: The library's root folder; tests point it at a copy to see what an edit does to identities.
PACKAGE_DIR = Path(__file__).resolve().parents[1]
PACKAGE = "hrl"
#: Modules never part of an identity: the registry is plain data compared in the manifest.
LEFT_OUT = ("hrl.registry",)


def library_modules() -> list[str]:
    """Every module of the library under :data:`PACKAGE_DIR`, by name, sorted by file."""
    found = []
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        parts = path.relative_to(PACKAGE_DIR.parent).with_suffix("").parts
        found.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return found


def module_file(name: str) -> Path | None:
    """The source file of module ``name`` (a package's ``__init__.py``), or None.

    ``hrl`` modules are read under :data:`PACKAGE_DIR`; a module of another package (a job
    defined outside the library) where Python would import it from.
    """
    parts = name.split(".")
    if parts[0] != PACKAGE:
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            return None
        origin = getattr(spec, "origin", None)
        return Path(origin) if origin and origin.endswith(".py") else None
    base = PACKAGE_DIR.joinpath(*parts[1:])
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _strip_docstrings(tree: ast.AST) -> ast.AST:
    """The tree without docstrings: every statement that is a bare string does nothing.

    A module's, class's or function's docstring, and the attribute docstrings under a field or a
    constant, alike.
    """
    for node in ast.walk(tree):
        for field in ("body", "orelse", "finalbody"):
            block = getattr(node, field, None)
            if not isinstance(block, list):
                continue
            kept = [n for n in block if not (isinstance(n, ast.Expr)
                                             and isinstance(n.value, ast.Constant)
                                             and isinstance(n.value.value, str))]
            if len(kept) != len(block):
                setattr(node, field, kept or ([] if field != "body" else [ast.Pass()]))
    return tree


def _type_checking(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
        or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


def _without_type_checking(tree: ast.AST) -> ast.AST:
    """The tree without what runs only under ``if TYPE_CHECKING:`` (its ``else`` runs)."""
    for node in ast.walk(tree):
        for field in ("body", "orelse", "finalbody"):
            block = getattr(node, field, None)
            if isinstance(block, list):
                setattr(node, field, [m for n in block
                                      for m in (n.orelse if _type_checking(n) else [n])])
    return tree


def _absolute(module: str | None, level: int, name: str, package: bool) -> str | None:
    """The module a ``from`` import names, relative imports resolved against ``name``."""
    if level == 0:
        return module
    parts = name.split(".") if package else name.split(".")[:-1]
    if level - 1 > len(parts) - 1:
        return None
    base = parts[:len(parts) - (level - 1)]
    return ".".join([*base, *([module] if module else [])])


#: Fields whose None is a value to write (``None``, ``case None:``), not an absent part.
_NONE_IS_A_VALUE = {(ast.Constant, "value"), (ast.MatchSingleton, "value")}


def _literal_parts(values: list[ast.expr]) -> list[ast.expr]:
    """An f-string's parts with empty literal parts dropped and adjacent ones joined."""
    parts: list[ast.expr] = []
    for value in values:
        if isinstance(value, ast.Constant) and isinstance(value.value, str):
            if not value.value:
                continue
            last = parts[-1] if parts else None
            if isinstance(last, ast.Constant) and isinstance(last.value, str):
                parts[-1] = ast.Constant(value=last.value + value.value, kind=last.kind)
                continue
        parts.append(value)
    return parts


def _write(node: object, out: list[str]) -> None:
    """Append the canonical text of ``node`` (a node, a list of them, or a value) to ``out``."""
    if isinstance(node, ast.AST):
        out.append(type(node).__name__ + "(")
        first = True
        for field in node._fields:
            value = getattr(node, field, None)
            if isinstance(node, ast.JoinedStr) and field == "values":
                value = _literal_parts(value)
            if ((value is None and (type(node), field) not in _NONE_IS_A_VALUE)
                    or (isinstance(value, list) and not value)):
                continue
            out.append(("" if first else ", ") + field + "=")
            first = False
            _write(value, out)
        out.append(")")
    elif isinstance(node, list):
        out.append("[")
        for i, item in enumerate(node):
            if i:
                out.append(", ")
            _write(item, out)
        out.append("]")
    elif isinstance(node, str):
        out.append(ascii(node))
    else:
        out.append(repr(node))


def _canonical(tree: ast.AST) -> str:
    out: list[str] = []
    _write(tree, out)
    return "".join(out)


def canonical(source: str | bytes) -> str:
    """The canonical text of ``source``'s code: its syntax tree without docstrings.

    Written alike by every supported Python (the module's docstring says how); a module's digest
    is its SHA-256.
    """
    return _canonical(_strip_docstrings(ast.parse(source)))


@functools.lru_cache(maxsize=512)
def _parsed(name: str, path: Path, content: bytes) -> tuple[str, tuple[str, ...]]:
    tree = _strip_docstrings(ast.parse(content, filename=str(path)))
    digest = hashlib.sha256(_canonical(tree).encode()).hexdigest()
    found = []
    package = path.name == "__init__.py"
    for node in ast.walk(_without_type_checking(tree)):
        if isinstance(node, ast.Import):
            found += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            module = _absolute(node.module, node.level, name, package)
            if module:
                found += [module, *(f"{module}.{alias.name}" for alias in node.names)]
    return digest, tuple(found)


def _read(name: str, path: Path) -> tuple[str, tuple[str, ...]]:
    return _parsed(name, path, path.read_bytes())


def module_digest(name: str) -> str:
    """SHA-256 of the canonical text of module ``name``'s code (:func:`canonical`)."""
    path = module_file(name)
    if path is None:
        raise ValueError(f"no module {name!r} under {PACKAGE_DIR}")
    return _read(name, path)[0]


def imports(name: str) -> set[str]:
    """The ``hrl`` modules that module ``name`` imports anywhere in its source.

    ``from a.b import c`` counts ``a.b.c`` where that is a module, else ``a.b``.
    """
    path = module_file(name)
    if path is None:
        raise ValueError(f"no module {name!r} under {PACKAGE_DIR}")
    return {target for target in _read(name, path)[1]
            if target.split(".")[0] == PACKAGE and module_file(target) is not None}


def _packages(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def closure(roots) -> list[str]:
    """Every ``hrl`` module that importing ``roots`` can run, with the packages holding them."""
    seen: set[str] = set()
    todo = [r for r in roots if module_file(r) is not None]
    missing = [r for r in roots if module_file(r) is None]
    if missing:
        raise ValueError(f"no module {missing[0]!r} under {PACKAGE_DIR}")
    while todo:
        name = todo.pop()
        if name in seen or any(name == m or name.startswith(m + ".") for m in LEFT_OUT):
            continue
        seen.add(name)
        todo += [m for m in (*imports(name), *_packages(name))
                 if m not in seen and m.split(".")[0] == PACKAGE]
    return sorted(seen)


def modules(job) -> dict[str, str]:
    """The modules of ``job``'s identity, each with its digest."""
    return {name: module_digest(name) for name in closure(job.code_roots())}


def identity(job) -> str:
    """The code identity of ``job``: a SHA-256 over its import closure's digests."""
    return of(modules(job))


def of(digests: dict[str, str]) -> str:
    """The identity of the modules ``digests`` names, each with its digest."""
    h = hashlib.sha256()
    for name, digest in sorted(digests.items()):
        h.update(f"{name} {digest}\n".encode())
    return h.hexdigest()


class CodeChanged(RuntimeError):
    """Code on disk that differs from the code a process has loaded and runs."""


def _process_started_ns() -> int:
    """When this process started, in ns since the epoch.

    Linux: from /proc; elsewhere this module's first import, the latest it can be said to have
    loaded the library's code.
    """
    try:
        fields = Path(f"/proc/{os.getpid()}/stat").read_text().rsplit(")", 1)[1].split()
        ticks = int(fields[19])  # field 22, starttime: clock ticks after boot
        for line in Path("/proc/stat").read_text().splitlines():
            if line.startswith("btime "):
                return int(line.split()[1]) * 10**9 + ticks * 10**9 // os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        pass
    return _IMPORTED_NS


_IMPORTED_NS = time.time_ns()
#: One-second grace: /proc gives the start in clock ticks from a boot time given in seconds.
_GRACE_NS = 10**9


def changed_since_loaded(names) -> list[str]:
    """Those of modules ``names`` this process imported whose files changed after it started.

    What runs here of them may not be what their files say.
    """
    started = _process_started_ns() + _GRACE_NS
    changed = []
    for name in names:
        path = module_file(name)
        if name in sys.modules and path is not None and path.stat().st_mtime_ns > started:
            changed.append(name)
    return changed


def loaded_modules(job) -> dict[str, str]:
    """The modules of the code this process runs ``job`` with, each with its digest.

    The files' (:func:`modules`), where no module of the job that this process has imported was
    changed on disk after the process started; a :class:`CodeChanged` names them otherwise
    (restart the process: it cannot tell what it runs).
    """
    digests = modules(job)
    changed = changed_since_loaded(digests)
    if changed:
        raise CodeChanged(f"{', '.join(changed)} changed on disk after this process (pid "
                          f"{os.getpid()}) loaded {'it' if len(changed) == 1 else 'them'}, so "
                          f"what it runs for {job.name} is not what the files say: restart it")
    return digests


def loaded_identity(job) -> str:
    """The identity of the code this process runs ``job`` with (:func:`loaded_modules`)."""
    return of(loaded_modules(job))
