"""The humanoid's rows do not depend on numpy's processor-dispatched code.

numpy chooses the machine code of its transcendental functions and its BLAS products by
processor (Intel's SVML routines on AVX-512, another OpenBLAS kernel), and they differ there in
the last bit. A result that passes through one of them is not the same on every machine. So the
guard: rerun a gait cycle, an open-ground chain and runs of a 3D experiment that discovers in
field pose (whose rows are the flat learner's, whose cache they must match too) with every
such numpy function moved by one ulp, here; and all of them, with the first two runs of a seed
whose run 1 has an assisted stand-up, in a process whose OpenBLAS runs another kernel, the
functions moved there too; and require the same rows to the last bit as the caches' (times
aside). Either fails if one of them comes back onto the simulation's or the measurements' path.
"""

import functools
import os
import subprocess
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

pytest.importorskip("mujoco")

from hrl import registry  # noqa: E402
from hrl.engine import seedfiles, store  # noqa: E402

#: numpy's transcendental functions (each has machine code of its own for some processor levels)
#: and its BLAS products.
DISPATCHED = ("sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh",
              "tanh", "arcsinh", "arccosh", "arctanh", "exp", "exp2", "expm1", "log", "log2",
              "log10", "log1p", "cbrt", "power", "dot", "matmul")
#: numpy's float64 functions with machine code per processor level whose results IEEE fixes to
#: the bit (arithmetic, comparisons, rounding, selection), so that which code runs cannot matter.
EXACT = {"add", "subtract", "multiply", "divide", "negative", "absolute", "sqrt", "square",
         "reciprocal", "maximum", "minimum", "fmax", "fmin", "equal", "not_equal", "less",
         "less_equal", "greater", "greater_equal", "isfinite", "isinf", "isnan", "signbit",
         "ceil", "floor", "rint", "trunc", "frexp", "ldexp", "argmax", "argmin"}
#: The modules on the humanoid's path, read for what must not be there.
PATH_MODULES = (*sorted((Path(__file__).parents[2] / "hrl" / "envs" / "field3d").glob("*.py")),
                *sorted((Path(__file__).parents[2] / "hrl" / "jobs" / "field3d").glob("*.py")),
                *(Path(__file__).parents[2] / "hrl" / m for m in (
                    "jobs/learning.py", "jobs/measurement.py", "core/agent.py",
                    "core/options.py", "core/exact.py")))
# (Discovery's module holds numpy references of its compiled kernel, which alone runs on the
# path; the nudged runs cover it.)
#: (job, unit, runs): a gait cycle, an open-ground chain of the calibrated gait, and the first
#: two runs of seed 23 of discovery in field pose: fifteen stand-ups in 598 steps, one of them
#: assisted in run 1 (its robot placed standing again at the heading it lay at), the fewest steps
#: of the seeds with an assisted stand-up (a step of the humanoid costs some ten milliseconds).
#: Rerun under the other BLAS kernel and the nudge at once.
GUARDED = (("field3d-gait-cycle", 1, None), ("field3d-open-ground", 5, None),
           ("3d-discovery-pose+discovery.h=0.5", 23, 2))
#: What is rerun here under the nudge alone: the same, but of the learner only the first run of
#: seed 21, four stand-ups in 129 steps (the assisted stand-up's path is nudged in GUARDED's run).
NUDGED = (*GUARDED[:2], ("3d-discovery-pose+discovery.h=0.5", 21, 1))
#: A guarded job whose rows are also another experiment's, on that one's columns: discovery in
#: field pose is the flat learner with discovery added, and finds no sub-goal in those runs,
#: so they are the flat learner's seed 23 step for step (test_the_guarded_learner_is_the_flat_
#: learner_with_discovery), and are compared with 3d-flat's cache as well.
ALSO = {"3d-discovery-pose+discovery.h=0.5": "3d-flat"}
#: An OpenBLAS kernel other than this machine's: SSE3 only, no fused multiply-add.
OTHER_KERNEL = "Prescott"


def rows(name: str, unit: int, runs: int | None) -> pd.DataFrame:
    """The job's rows of ``unit`` (its first ``runs`` runs), computed now."""
    return registry.get(name).run(unit, runs)[0]


@functools.cache
def _cached_table(name: str) -> pd.DataFrame:
    return store.load_runs(name)  # checked as it is read (a second or so): once per process


def cached(name: str, unit: int, length: int) -> pd.DataFrame:
    table = _cached_table(name)
    return table[table.seed == unit].head(length)


def differences(name: str, unit: int, got: pd.DataFrame) -> list[str]:
    """How ``got`` (the job's rerun rows of ``unit``) differs from the cache, and from ALSO's."""
    found = []
    for other in (name, *([ALSO[name]] if name in ALSO else [])):
        expected = cached(other, unit, len(got))
        # the job's own cache: every column; the other's: its columns
        mine = got if other == name else got.reindex(columns=expected.columns)
        difference = seedfiles.first_difference(expected, mine)
        if difference is not None:
            found.append(f"{other} unit {unit}: {difference}")
    return found


def nudged(function):
    """``function`` with every floating-point result moved one ulp up."""
    @functools.wraps(function)
    def moved(*args, **kwargs):
        out = function(*args, **kwargs)
        if np.issubdtype(np.asarray(out).dtype, np.floating):
            return np.nextafter(out, np.inf)
        return out
    return moved


def test_every_function_numpy_dispatches_by_processor_is_nudged_or_exact():
    from numpy.lib.introspect import opt_func_info

    dispatched = {name for name, loops in opt_func_info(signature="float64").items()
                  if any(len(t["available"].split()) > 1 for t in loops.values())}
    assert dispatched - EXACT <= set(DISPATCHED), sorted(dispatched - EXACT - set(DISPATCHED))


def test_the_path_calls_no_dispatched_function_nor_a_matrix_product():
    # What the nudges cannot see: the @ operator and methods (a.dot(b)) run numpy's code
    # without looking up np.matmul or np.dot, so the source itself is read.
    import ast

    banned = {*DISPATCHED, "linalg", "einsum", "inner", "tensordot", "vdot"}
    found = []
    for path in PATH_MODULES:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.BinOp) and isinstance(node.op, ast.MatMult):
                found.append(f"{path.name}:{node.lineno}: @")
            elif (isinstance(node, ast.Attribute) and node.attr in banned
                  and isinstance(node.value, ast.Name) and node.value.id == "np"):
                found.append(f"{path.name}:{node.lineno}: np.{node.attr}")
            elif isinstance(node, ast.Attribute) and node.attr == "dot" and not (
                    isinstance(node.value, ast.Name) and node.value.id == "exact"):
                found.append(f"{path.name}:{node.lineno}: .dot")
    assert not found, found


def test_the_guarded_learner_is_the_flat_learner_with_discovery():
    # What lets one rerun stand for both: the same configuration but discovery, no sub-goal
    # found in the guarded runs, and in them the assisted stand-up the guard is there for.
    for name, other in ALSO.items():
        config, flat = registry.get(name).config(), registry.get(other).config()
        assert config["discovery"]["space"] == "pose" and flat["discovery"] is None
        assert {**config, "discovery": None} == flat
        for guarded, assisted in ((GUARDED, True), (NUDGED, False)):
            [(unit, runs)] = [(u, r) for n, u, r in guarded if n == name]
            first = cached(name, unit, runs)
            assert len(first) == runs and (first.subgoals == 0).all()
            assert first.standups.sum() > 0
            assert (first.assisted_standups.sum() > 0) == assisted
            flat = cached(other, unit, runs)
            assert seedfiles.first_difference(flat, first[list(flat.columns)]) is None


def test_the_nudge_moves_what_it_wraps():
    nudged_exp = nudged(np.exp)
    assert nudged_exp(0.0) == np.nextafter(1.0, 2.0) != 1.0
    assert nudged(np.dot)(np.array([1, 2]), np.array([3, 4])) == 11  # integers stay


def compiled_first() -> None:
    """numba's compiled kernels loaded, and numba's table of numpy's functions read, unnudged."""
    import numba.np.npyimpl  # noqa: F401  (reads numpy's ufuncs as it is imported)

    from hrl.core.discovery import bag_evidence
    from hrl.core.hedger import warm_up

    warm_up()
    bag_evidence(np.zeros((1, 2)), np.zeros((1, 2)), 1.0)


def nudge(monkeypatch=None) -> None:
    """Every function of DISPATCHED moved by one ulp in numpy's namespace, from now on."""
    for name in DISPATCHED:
        if monkeypatch is None:
            setattr(np, name, nudged(getattr(np, name)))
        else:
            monkeypatch.setattr(np, name, nudged(getattr(np, name)))
    assert np.exp(0.0) != 1.0  # the nudge is in force


def test_rows_do_not_move_with_numpys_dispatched_functions(monkeypatch, replays_here):
    replays_here()
    compiled_first()
    nudge(monkeypatch)
    for name, unit, runs in NUDGED:
        found = differences(name, unit, rows(name, unit, runs))
        assert not found, (f"with numpy's {', '.join(DISPATCHED)} moved by one ulp: "
                           + "; ".join(found))


def test_rows_do_not_move_with_another_blas_kernel(tmp_path, replays_here):
    # The nudge as well, there: one rerun of GUARDED for both, as either moves the rows it
    # touches (a product nudged after another kernel's sum is another number still).
    replays_here()
    script = (
        "import sys\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "from test_bitwise import GUARDED, compiled_first, nudge, rows\n"
        "compiled_first()\n"
        "nudge()\n"
        "for i, (name, unit, runs) in enumerate(GUARDED):\n"
        f"    rows(name, unit, runs).to_pickle({str(tmp_path)!r} + f'/{{i}}.pkl')\n")
    env = dict(os.environ, OPENBLAS_CORETYPE=OTHER_KERNEL)
    done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                          text=True, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    for i, (name, unit, _) in enumerate(GUARDED):
        found = differences(name, unit, pd.read_pickle(tmp_path / f"{i}.pkl"))
        assert not found, (f"with OPENBLAS_CORETYPE={OTHER_KERNEL} and numpy's "
                           f"{', '.join(DISPATCHED)} moved by one ulp: " + "; ".join(found))
