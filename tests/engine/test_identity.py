"""A job's code identity follows what its code does, and only the code it imports."""

import ast
import concurrent.futures
import glob
import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from cases import edit

from hrl.engine import identity
from hrl.jobs.measurement import Measurement
from hrl.registry import get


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
                   "hrl.core.options", "hrl.jobs", "hrl.jobs.learning"):
        assert module in closure2d and module in closure3d
    # sub-goal discovery only where a job discovers
    assert "hrl.core.discovery" not in closure2d and "hrl.core.discovery" not in closure3d
    assert "hrl.core.discovery" in identity.closure(get("2d-discovery-filter").code_roots())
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
    # experiments of one world and learner share their code: their configs tell them apart
    assert identity.identity(flat2d) == identity.identity(get("2d-option-init"))
    assert identity.identity(flat2d) != identity.identity(get("2d-discovery-filter"))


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
    assert "hrl.jobs.field3d.report" in closure and "hrl.envs.field3d.body" in closure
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


#: Read as text only (never imported): a source using every construct the library's code uses and
#: more, whose canonical text must not depend on the Python that reads it.
CONSTRUCTS = Path(__file__).resolve().parent / "identity_constructs.py"

TINY = 'def f(x):\n    """doc"""\n    return x + 1\n'


def digest(source: str) -> str:
    return hashlib.sha256(identity.canonical(source).encode()).hexdigest()


def test_the_canonical_text_of_a_tiny_module():
    # written out by hand: a change of the format shows here (and changes every cache's identity)
    assert identity.canonical(TINY) == (
        "Module(body=[FunctionDef(name='f', args=arguments(args=[arg(arg='x')]), "
        "body=[Return(value=BinOp(left=Name(id='x', ctx=Load()), op=Add(), "
        "right=Constant(value=1)))])])")
    # None is written where it is a value; strings by ascii(); a constant's kind when it has one
    source = "x = None\nmatch x:\n    case None:\n        y = u'é' + b'\\xff'\n"
    assert identity.canonical(source) == (
        "Module(body=[Assign(targets=[Name(id='x', ctx=Store())], value=Constant(value=None)), "
        "Match(subject=Name(id='x', ctx=Load()), cases=[match_case(pattern=MatchSingleton("
        "value=None), body=[Assign(targets=[Name(id='y', ctx=Store())], value=BinOp(left="
        "Constant(value='\\xe9', kind='u'), op=Add(), right=Constant(value=b'\\xff')))])])])")
    # U+1F6DC came with Unicode 15: repr() escapes it under 3.11 and not under 3.12; ascii() always
    assert identity.canonical('x = "\U0001F6DC"') == (
        "Module(body=[Assign(targets=[Name(id='x', ctx=Store())], "
        "value=Constant(value='\\U0001f6dc'))])")


def test_a_module_digest_is_the_sha256_of_its_canonical_text(tree):
    path = tree / "core" / "agent.py"
    expected = hashlib.sha256(identity.canonical(path.read_bytes()).encode()).hexdigest()
    assert identity.module_digest("hrl.core.agent") == expected
    path.write_text(TINY)
    assert identity.module_digest("hrl.core.agent") == digest(TINY)


def test_behaviour_changes_a_digest_and_nothing_else_does():
    before = digest(TINY)
    # comments, docstrings, blank lines, parentheses and line breaks: no change of behaviour
    for same in ('def f(x):\n    return x + 1\n',
                 'def f(x):  # a comment\n    """Another docstring."""\n\n    return (x +\n'
                 '            1)\n',
                 '"""A module docstring."""\n# a comment\ndef f(x):\n    "doc"\n    return x+1\n'):
        assert digest(same) == before, same
    # what the code does: an operand, an operator, a name, a default, an added statement
    changed = ['def f(x):\n    return x + 2\n', 'def f(x):\n    return x - 1\n',
               'def f(y):\n    return y + 1\n', 'def f(x=0):\n    return x + 1\n',
               'def f(x):\n    return x + 1.0\n', 'def f(x):\n    return x + True\n',
               'def f(x):\n    y = 0\n    return x + 1\n', 'async def f(x):\n    return x + 1\n']
    digests = [digest(source) for source in changed]
    assert before not in digests and len(set(digests)) == len(digests)
    with_default = "def g(a, b=1.5, *, c='c'):\n    return a\n"
    assert digest(with_default) != digest(with_default.replace("1.5", "2.5"))
    assert digest(with_default) != digest(with_default.replace("'c'", "'d'"))
    # a string that is an expression's value is code; a bare one is a docstring
    assert digest('x = "a"\n') != digest('x = "b"\n')
    assert digest('x = 1\n"an attribute docstring"\n') == digest('x = 1\n')


def test_an_f_strings_literal_parts_are_written_as_it_evaluates_them():
    # 3.12 parses f"{x:{w}}" with an empty literal part after {w} (3.11 and 3.13 without): empty
    # parts are dropped and adjacent ones joined, so both trees are written alike
    def name(n):
        return ast.Name(id=n, ctx=ast.Load())

    def field(value, spec=None):
        return ast.FormattedValue(value=value, conversion=-1, format_spec=spec)

    as_311 = ast.JoinedStr(values=[field(name("x"), ast.JoinedStr(values=[field(name("w"))]))])
    as_312 = ast.JoinedStr(values=[field(name("x"), ast.JoinedStr(values=[
        ast.Constant(value=""), field(name("w")), ast.Constant(value="")]))])
    assert identity._canonical(as_311) == identity._canonical(as_312)
    joined = ast.JoinedStr(values=[ast.Constant(value="a"), ast.Constant(value="b"), field(
        name("x")), ast.Constant(value=""), ast.Constant(value="c")])
    assert identity._canonical(joined) == identity._canonical(ast.parse('f"ab{x}c"').body[0]
                                                              .value)
    # what an f-string shows is still code
    assert digest('f"{x:{w}}"') != digest('f"{x:{w}.}"') != digest('f"{x!r:{w}}"')
    assert digest('f"{x=}"') != digest('f"{x}"')


def test_the_constructs_file_covers_the_language():
    """The constructs file parses here and holds each of these, which the cross-interpreter test
    then compares.

    Functions with defaults of every literal kind (int, negative, float, complex, hex, octal,
    binary, underscored, bool, None, Ellipsis, containers), annotations, positional-only, *args,
    keyword-only and **kw parameters; stacked decorators with arguments; classes with bases,
    keywords and a metaclass, properties with setters; a dataclass whose fields have attribute
    docstrings; lambdas; list, set and dict comprehensions, nested and filtered, and generator
    expressions; walrus (also in a comprehension and an f-string); chained comparisons, `in`,
    `is not`, boolean operators, conditional expressions, every arithmetic and bitwise operator,
    unary operators; slices of every form with Ellipsis and tuples; starred and double-starred
    unpacking in displays, calls and assignments; every augmented assignment, annotated
    assignment without a value, chained assignment; string concatenation over quote styles and
    lines, raw, u-prefixed, escaped and non-ASCII strings, bytes of every prefix; f-strings with
    !r/!s/!a conversions, format specs, nested replacement fields in specs (before, between and
    after text), empty specs, = debug specifiers (with spaces, conversions and specs), nested
    f-strings, doubled braces, concatenation with plain and u-strings, raw f-strings, multi-line
    and backslash-continued f-strings; global and nonlocal; try/except (named, tuple,
    bare raise, raise from)/else/finally and try/finally; except* (TryStar); with-statements with
    several items and parenthesised; for/while with else, break and continue; if/elif/else;
    assert with and without a message; del; import and from-import with aliases, relative
    `from . import x` and `from .. import x`; `if TYPE_CHECKING:` with an else; yield, yield as
    an expression and yield from; async def with await, async for (with else), async with of
    several items, async comprehensions and async generators; match statements with literal,
    negative and complex literal, or, None/True/False (MatchSingleton), sequence, star,
    wildcard, mapping with rest, empty mapping, class (positional and keyword), as, value,
    capture with guard and nested patterns; `if __name__ == "__main__":`.
    """
    tree = ast.parse(CONSTRUCTS.read_bytes())
    kinds = {type(node).__name__ for node in ast.walk(tree)}
    for kind in ("FunctionDef", "AsyncFunctionDef", "ClassDef", "Lambda", "ListComp", "SetComp",
                 "DictComp", "GeneratorExp", "NamedExpr", "Compare", "IfExp", "Slice",
                 "Starred", "Global", "Nonlocal", "Try", "TryStar", "With", "AsyncWith",
                 "AsyncFor", "Await", "Match", "MatchValue", "MatchSingleton", "MatchSequence",
                 "MatchStar", "MatchMapping", "MatchClass", "MatchAs", "MatchOr", "Assert",
                 "Delete", "Yield", "YieldFrom", "JoinedStr", "FormattedValue", "AugAssign",
                 "AnnAssign", "ImportFrom", "Raise", "While", "For"):
        assert kind in kinds, kind
    fields = [node for node in ast.walk(tree) if isinstance(node, ast.FormattedValue)]
    assert {f.conversion for f in fields} == {-1, ord("r"), ord("s"), ord("a")}
    assert any(isinstance(f.value, ast.JoinedStr) for f in fields)  # nested f-strings
    constants = [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)]
    assert {int, float, complex, str, bytes, bool, type(None), type(...)} <= set(map(type,
                                                                                   constants))
    assert any(isinstance(n, ast.ImportFrom) and n.level == 1 and n.module is None
               for n in ast.walk(tree))
    assert any(identity._type_checking(n) for n in ast.walk(tree))
    assert 'u"' in CONSTRUCTS.read_text()


#: Run by another interpreter: loads identity.py by its path (no hrl package, no numpy) and
#: prints its canonical text of the constructs file and the digest of each module named.
OTHER_INTERPRETER = r"""
import importlib.util, json, sys
spec = importlib.util.spec_from_file_location("_identity", sys.argv[1])
module = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)
names, constructs = json.load(sys.stdin)
with open(constructs, "rb") as f:
    text = module.canonical(f.read())
print(json.dumps({"constructs": text, "digests": {n: module.module_digest(n) for n in names}}))
"""

SUPPORTED = ((3, 11), (3, 12), (3, 13))


def interpreters() -> dict[str, str]:
    """Each Python 3.11 to 3.13 on this machine but the one running (real path to version)."""
    candidates = sorted(glob.glob("/root/.pyenv/versions/3.1[123].*/bin/python3"))
    candidates += sorted(glob.glob("/usr/bin/python3.1[123]") + glob.glob(
        "/usr/local/bin/python3.1[123]"))
    for folder in os.get_exec_path():
        candidates += [shutil.which(f"python{major}.{minor}", path=folder)
                       for major, minor in SUPPORTED]
    here = os.path.realpath(sys.executable)

    def probe(candidate):
        try:
            return subprocess.run(
                [candidate, "-I", "-c", "import os, sys; print(os.path.realpath(sys.executable),"
                 " '.'.join(map(str, sys.version_info[:3])))"],
                capture_output=True, text=True, timeout=60)
        except (OSError, subprocess.TimeoutExpired):
            return None

    # each once (/bin/x and /usr/bin/x alike; the name kept, which a shim reads), all probed
    # at once: a pyenv shim takes a good part of a second to answer
    unique = list(dict.fromkeys(os.path.join(os.path.realpath(os.path.dirname(c)),
                                             os.path.basename(c)) for c in candidates if c))
    found: dict[str, str] = {}
    with concurrent.futures.ThreadPoolExecutor(8) as pool:
        probes = list(pool.map(probe, unique))
    for answer in probes:
        if answer is None or answer.returncode != 0 or len(answer.stdout.split()) != 2:
            continue  # e.g. a pyenv shim for a version that is not selected
        real, version = answer.stdout.split()
        if tuple(map(int, version.split(".")[:2])) in SUPPORTED and real != here:
            found.setdefault(real, version)
    return found


def test_every_supported_python_gives_the_same_digests():
    others = interpreters()
    if not others:
        pytest.skip(f"no Python {', '.join(f'{a}.{b}' for a, b in SUPPORTED)} on this machine "
                    f"other than the one running ({sys.executable})")
    names = identity.library_modules()
    assert len(names) > 40 and "hrl.engine.identity" in names
    text = identity.canonical(CONSTRUCTS.read_bytes())
    here = {name: identity.module_digest(name) for name in names}
    source = Path(identity.__file__).resolve()

    def digests(executable):
        return subprocess.run([executable, "-I", "-c", OTHER_INTERPRETER, str(source)],
                              input=json.dumps([names, str(CONSTRUCTS)]), capture_output=True,
                              text=True, timeout=300)

    with concurrent.futures.ThreadPoolExecutor(len(others)) as pool:   # the Pythons at once
        results = dict(zip(sorted(others), pool.map(digests, sorted(others)), strict=True))
    for executable, version in sorted(others.items()):
        result = results[executable]
        assert result.returncode == 0, f"Python {version} ({executable}): {result.stderr}"
        there = json.loads(result.stdout)
        if there["constructs"] != text:
            at = len(os.path.commonprefix([text, there["constructs"]]))
            pytest.fail(f"Python {version} ({executable}) writes {CONSTRUCTS.name} otherwise "
                        f"than {sys.version.split()[0]}, from ...{text[max(0, at - 80):at]}: "
                        f"here {text[at:at + 80]!r}, there {there['constructs'][at:at + 80]!r}")
        differ = [name for name in names if there["digests"][name] != here[name]]
        assert not differ, (f"Python {version} ({executable}) gives {differ[0]} another digest "
                            f"({len(differ)} of {len(names)} modules differ)")
