"""A job's code identity: the code that can change its results, hashed by behaviour.

A module's digest is the SHA-256 of its syntax tree with every docstring removed, so comments,
docstrings and formatting leave it unchanged and any change to what the code does changes it.
A job's identity hashes the digests of its import closure: the modules its
:meth:`~hrl.jobs.Job.code_roots` name, every ``hrl`` module they import (at the top or inside a
function: read from the source, not from what happens to be loaded; an import for annotations
under ``if TYPE_CHECKING:`` never runs and does not count), the packages that hold them, and so
on. The registry is left out: a job's frozen configuration, which the manifest
compares in full, is all of it that reaches a result. Third-party code is covered by the pinned
package versions the manifest records.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib.util
from pathlib import Path

#: The library's root folder; tests point it at a copy to see what an edit does to identities.
PACKAGE_DIR = Path(__file__).resolve().parents[1]
PACKAGE = "hrl"
#: Modules never part of an identity: the registry is plain data compared in the manifest.
LEFT_OUT = ("hrl.registry",)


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
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if (body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                    and isinstance(body[0].value.value, str)):
                node.body = body[1:] or [ast.Pass()]
    return tree


def _type_checking(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
        or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


def _without_type_checking(tree: ast.AST) -> ast.AST:
    """The tree without ``if TYPE_CHECKING:`` blocks: imports for annotations never run."""
    for node in ast.walk(tree):
        for field in ("body", "orelse"):
            block = getattr(node, field, None)
            if isinstance(block, list):
                setattr(node, field, [n for n in block if not _type_checking(n)])
    return tree


@functools.lru_cache(maxsize=512)
def _parsed(path: Path, mtime_ns: int, size: int) -> tuple[str, tuple[str, ...]]:
    source = path.read_text(encoding="utf-8")
    tree = _strip_docstrings(ast.parse(source, filename=str(path)))
    digest = hashlib.sha256(ast.dump(tree, annotate_fields=True).encode()).hexdigest()
    found = []
    for node in ast.walk(_without_type_checking(tree)):
        if isinstance(node, ast.Import):
            found += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found += [node.module, *(f"{node.module}.{alias.name}" for alias in node.names)]
    return digest, tuple(found)


def _read(path: Path) -> tuple[str, tuple[str, ...]]:
    stat = path.stat()
    return _parsed(path, stat.st_mtime_ns, stat.st_size)


def module_digest(name: str) -> str:
    """SHA-256 of module ``name``'s syntax tree without docstrings."""
    path = module_file(name)
    if path is None:
        raise ValueError(f"no module {name!r} under {PACKAGE_DIR}")
    return _read(path)[0]


def imports(name: str) -> set[str]:
    """The ``hrl`` modules that module ``name`` imports anywhere in its source.

    ``from a.b import c`` counts ``a.b.c`` where that is a module, else ``a.b``.
    """
    path = module_file(name)
    if path is None:
        raise ValueError(f"no module {name!r} under {PACKAGE_DIR}")
    return {target for target in _read(path)[1]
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
        if name in seen or name.startswith(LEFT_OUT):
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
    h = hashlib.sha256()
    for name, digest in modules(job).items():
        h.update(f"{name} {digest}\n".encode())
    return h.hexdigest()
