"""A job's code identity follows what its code does, and only the code it imports."""

import ast
import shutil

import pytest

from hrl.engine import identity
from hrl.jobs.measurement import Measurement
from hrl.registry import get


@pytest.fixture
def tree(tmp_path, monkeypatch):
    """A copy of the library's sources, which identities are then computed from."""
    copy = tmp_path / "hrl"
    shutil.copytree(identity.PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(identity, "PACKAGE_DIR", copy)
    return copy


def edit(path, old, new):
    text = path.read_text()
    assert old in text, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, 1))


def test_docstrings_comments_and_formatting_leave_a_digest_unchanged(tree):
    before = identity.module_digest("hrl.core.agent")
    path = tree / "core" / "agent.py"
    text = path.read_text()
    # a docstring of the module, a comment, blank lines and a line wrapped differently
    text = text.replace('"""', '"""Reworded. ', 1)
    text = text.replace("\nimport ", "\n# a comment\n\nimport ", 1)
    path.write_text(text)
    assert identity.module_digest("hrl.core.agent") == before
    edit(path, "import dataclasses\n", "import dataclasses\n_UNUSED = 0\n")
    assert identity.module_digest("hrl.core.agent") != before


def test_a_function_docstring_is_not_code_but_a_string_constant_is(tree):
    path = tree / "envs" / "two_room.py"
    before = identity.module_digest("hrl.envs.two_room")
    edit(path, '"""The position after ``action`` from ``p``', '"""Where ``action`` takes ``p``')
    assert identity.module_digest("hrl.envs.two_room") == before
    edit(path, "q = p + config.step_size * DIRECTIONS[action]",
         "q = p + 1.0 * config.step_size * DIRECTIONS[action]")
    assert identity.module_digest("hrl.envs.two_room") != before


def test_a_job_hashes_its_import_closure_only():
    flat2d, flat3d = get("2d-flat-wa"), get("3d-flat")
    closure2d = identity.closure(flat2d.code_roots())
    closure3d = identity.closure(flat3d.code_roots())
    # the learning loop and its algorithms in both, with the packages that hold them
    for module in ("hrl", "hrl.core", "hrl.core.agent", "hrl.core.hedger", "hrl.core.kernels",
                   "hrl.core.options", "hrl.core.discovery", "hrl.jobs", "hrl.jobs.learning"):
        assert module in closure2d and module in closure3d
    # each its own world: the 2D world has nothing of the humanoid's, and neither imports the
    # registry, the engine or presentation
    assert "hrl.envs.two_room" in closure2d and "hrl.envs.two_room" not in closure3d
    assert {"hrl.envs.field3d.env", "hrl.envs.field3d.body", "hrl.envs.field3d.config"} <= set(
        closure3d)
    assert not any(m.startswith("hrl.envs.field3d") for m in closure2d)
    for closure in (closure2d, closure3d):
        assert not any(m.startswith(("hrl.registry", "hrl.engine", "hrl.analysis"))
                       for m in closure)
    assert identity.identity(flat2d) != identity.identity(flat3d)
    # experiments of one world share their code: their configs tell them apart
    assert identity.identity(flat2d) == identity.identity(get("2d-discovery-filter"))


def test_function_level_imports_count():
    # the field config builds the simulation with an import inside make(): still in the closure
    assert "hrl.envs.field3d.env" in identity.imports("hrl.envs.field3d.config")
    assert "hrl.envs.field3d.body" in identity.closure(["hrl.envs.field3d.config"])


def test_editing_a_module_changes_only_the_jobs_that_import_it(tree):
    flat2d, flat3d = get("2d-flat-wa"), get("3d-flat")
    speed = get("field3d-speed")
    before = {j.name: identity.identity(j) for j in (flat2d, flat3d, speed)}
    edit(tree / "envs" / "field3d" / "body.py", "from __future__ import annotations\n",
         "from __future__ import annotations\n\n_UNUSED = 0\n")
    after = {j.name: identity.identity(j) for j in (flat2d, flat3d, speed)}
    assert after["2d-flat-wa"] == before["2d-flat-wa"]
    assert after["3d-flat"] != before["3d-flat"] and after["field3d-speed"] != before[
        "field3d-speed"]
    # the registry and presentation are in no job's identity
    for module in ("registry/__init__.py", "analysis/ch2.py", "engine/runner.py"):
        edit(tree / module, "from __future__ import annotations\n",
             "from __future__ import annotations\n\n_UNUSED = 0\n")
    assert {j.name: identity.identity(j) for j in (flat2d, flat3d, speed)} == after


def test_a_measurement_hashes_its_task_module():
    speed = get("field3d-speed")
    assert isinstance(speed, Measurement)
    closure = identity.closure(speed.code_roots())
    assert "hrl.jobs.field3d.tasks" in closure and "hrl.envs.field3d.body" in closure
    assert "hrl.jobs.measurement" in closure  # it numbers every unit's rows
    assert "hrl.jobs.learning" not in closure and "hrl.core.hedger" not in closure


def test_an_unknown_module_is_named():
    with pytest.raises(ValueError, match="hrl.nothing"):
        identity.closure(["hrl.nothing"])


def test_no_docstring_or_comment_anywhere_changes_an_identity(tree):
    jobs = [get(n) for n in ("2d-flat-wa", "2d-discovery-filter", "3d-flat", "field3d-speed",
                             "field3d-renders")]
    before = [identity.identity(j) for j in jobs]
    edited = 0
    for path in sorted(tree.rglob("*.py")):
        text = path.read_text()
        body = ast.parse(text).body
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
            start = text.index(body[0].value.value[:20])
            text = text[:start] + "Edited. " + text[start:]
            edited += 1
        path.write_text("# a comment added at the top\n\n" + text)
    assert edited > 40
    assert [identity.identity(j) for j in jobs] == before


def test_attribute_docstrings_are_docstrings(tree):
    path = tree / "jobs" / "learning.py"
    before = identity.module_digest("hrl.jobs.learning")
    edit(path, '"""Its name, which is also its folder under ``data/``."""',
         '"""Its name: its folder under ``data/`` too."""')
    assert identity.module_digest("hrl.jobs.learning") == before


def test_type_checking_imports_do_not_count_but_their_else_does(tree):
    path = tree / "core" / "agent.py"
    edit(path, "import dataclasses\n", "import dataclasses\nfrom typing import TYPE_CHECKING\n"
         "if TYPE_CHECKING:\n    from hrl.envs import two_room\n"
         "else:\n    from hrl.core import kernels\n")
    found = identity.imports("hrl.core.agent")
    assert "hrl.envs.two_room" not in found and "hrl.core.kernels" in found


def test_relative_imports_are_resolved(tree):
    path = tree / "core" / "options.py"
    edit(path, "import dataclasses\n", "import dataclasses\nfrom . import kernels\n"
         "from ..envs import two_room\n")
    found = identity.imports("hrl.core.options")
    assert {"hrl.core.kernels", "hrl.envs.two_room"} <= found
    # in a package's __init__, "." is the package itself
    edit(tree / "jobs" / "__init__.py", "import numpy as np\n",
         "import numpy as np\nfrom . import learning\n")
    assert "hrl.jobs.learning" in identity.imports("hrl.jobs")
