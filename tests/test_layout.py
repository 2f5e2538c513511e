"""The library's folders are its architecture: each role uses only the roles below it.

core (the algorithms) < envs (simulators) < jobs (what one unit computes) < registry (plain
data) < engine (runner, store, command line) < analysis (presentation). The imports are read
from the sources with ``ast`` (at the top of a module or inside a function), so a lazy import
counts as much as any other.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd

from hrl.engine import identity, seedfiles, store

ROLES = ("core", "envs", "jobs", "registry", "engine", "analysis")
ROOT = Path(__file__).resolve().parents[1]


def role(module: str) -> int:
    parts = module.split(".")
    return ROLES.index(parts[1]) if len(parts) > 1 else -1


def test_every_module_has_a_role():
    assert [m for m in identity.library_modules() if role(m) < 0] == ["hrl"]


def test_no_module_imports_a_role_above_its_own():
    wrong = [(m, i) for m in identity.library_modules() for i in identity.imports(m)
             if role(i) > role(m)]
    assert wrong == [], "\n".join(f"{m} imports {i}" for m, i in wrong)


def test_no_import_circle():
    graph = {m: {i for i in identity.imports(m) if i != m} for m in identity.library_modules()}
    state: dict[str, int] = {}

    def visit(m, path):
        state[m] = 1
        for i in sorted(graph[m]):
            if state.get(i) == 1:
                raise AssertionError("import circle: " + " -> ".join([*path, m, i]))
            if i not in state:
                visit(i, [*path, m])
        state[m] = 2

    for m in identity.library_modules():
        if m not in state:
            visit(m, [])


def test_the_walk_sees_what_it_must():
    # a module-level and a function-level import, and a package's own __init__
    assert "hrl.core.hedger" in identity.imports("hrl.core.agent")
    assert "hrl.registry" in identity.imports("hrl.engine.store")  # inside a function
    assert "hrl.envs.field3d.env" in identity.imports("hrl.envs.field3d.config")  # in make()
    assert "hrl.jobs" in identity.closure(["hrl.jobs.learning"])  # its package


BLOCK = """
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('mujoco', 'dm_control'):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
sys.meta_path.insert(0, Block())
import importlib.util
importlib.util.find_spec = lambda name, *a: None if name.split('.')[0] in (
    'mujoco', 'dm_control') else _find(name, *a)
"""


#: Runs each command line given (a JSON list of argument lists) through the command's main, in
#: turn, in this one process, and prints each one's exit status, output and errors as JSON.
COMMANDS = """
import contextlib, io, json, sys
from hrl.engine.cli import main
said = []
for argv in json.loads(sys.argv[1]):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as stop:
            code = stop.code
    said.append({"returncode": code, "stdout": out.getvalue(), "stderr": err.getvalue()})
print(json.dumps(said))
"""


def without_3d(*commands: list[str]) -> list[dict]:
    """What ``hrl`` says to each command line, in one Python where mujoco and dm_control are not.

    One process for all of them (a Python's start costs more than most commands here); each
    gives its exit status, ``stdout`` and ``stderr``.
    """
    code = "import importlib.util; _find = importlib.util.find_spec\n" + BLOCK + COMMANDS
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-c", code, json.dumps(commands)],
                          capture_output=True, text=True, env=env, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_2d_runs_without_the_3d_extra(tmp_path):
    # seed 19 of 2d-flat-wa: its cheapest (a third of a second)
    listed, ran, refused, measurement = without_3d(
        ["list"], ["run", "2d-flat-wa", "--seeds", "19", "--out", str(tmp_path), "--quiet"],
        ["run", "3d-flat", "--seeds", "0", "--out", str(tmp_path)],
        ["run", "field3d-speed", "--out", str(tmp_path)])
    assert listed["returncode"] == 0, listed["stderr"]
    assert "2d-flat-wa" in listed["stdout"] and "3d-flat" in listed["stdout"]
    assert "need the 3d extra" in listed["stderr"]
    assert ran["returncode"] == 0, ran["stderr"]
    rows = pd.read_csv(tmp_path / "2d-flat-wa" / "runs.csv")
    cached = store.load_runs("2d-flat-wa")
    assert sorted(rows.seed.unique()) == [19]
    assert seedfiles.first_difference(cached[cached.seed == 19], rows) is None
    assert refused["returncode"] == 2
    assert refused["stderr"].strip().splitlines() == [
        "hrl: error: 3d-flat needs the 3d extra (mujoco, dm_control not installed): "
        "pip install -c constraints.txt -e '.[3d]'"]
    assert measurement["returncode"] == 2
    assert len(measurement["stderr"].strip().splitlines()) == 1
    assert "3d extra" in measurement["stderr"]
