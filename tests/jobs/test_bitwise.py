"""The humanoid's rows do not depend on numpy's processor-dispatched code.

numpy chooses the machine code of its transcendental functions and its BLAS products by
processor (Intel's SVML routines on AVX-512, another OpenBLAS kernel), and they differ there in
the last bit. A result that passes through one of them is not the same on every machine. So the
guard: rerun a gait cycle, an open-ground chain, and the first two runs of two 3D experiments
(one whose run 1 ends in an assisted stand-up, one that discovers in field pose), first with
every such numpy function moved by one ulp, then in a process whose OpenBLAS runs another
kernel, and require the same rows to the last bit as the cache's (times aside). Either fails if
one of them comes back onto the simulation's or the measurements' path.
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
#: two runs of 3D experiments: the flat learner's seed 23 (an assisted stand-up in run 1, its
#: robot placed standing again at the heading it lay at) and discovery in field pose, seed 4
#: (six stand-ups in 289 steps, the fewest steps of the seeds with a stand-up: a step of the
#: humanoid costs some ten milliseconds).
GUARDED = (("field3d-gait-cycle", 1, None), ("field3d-open-ground", 5, None),
           ("3d-flat", 23, 2), ("3d-discovery-pose+discovery.h=0.5", 4, 2))
#: An OpenBLAS kernel other than this machine's: SSE3 only, no fused multiply-add.
OTHER_KERNEL = "Prescott"


def rows(name: str, unit: int, runs: int | None) -> pd.DataFrame:
    """The job's rows of ``unit`` (its first ``runs`` runs), computed now."""
    return registry.get(name).run(unit, runs)[0]


def cached(name: str, unit: int, length: int) -> pd.DataFrame:
    table = store.load_runs(name)
    return table[table.seed == unit].head(length)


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


def test_rows_do_not_move_with_numpys_dispatched_functions(monkeypatch, replays_here):
    replays_here()
    compiled_first()
    for name in DISPATCHED:
        monkeypatch.setattr(np, name, nudged(getattr(np, name)))
    assert np.exp(0.0) != 1.0  # the nudge is in force
    for name, unit, runs in GUARDED:
        got = rows(name, unit, runs)
        difference = seedfiles.first_difference(cached(name, unit, len(got)), got)
        assert difference is None, (f"{name} unit {unit}, with numpy's {', '.join(DISPATCHED)} "
                                    f"moved by one ulp: {difference}")


def test_rows_do_not_move_with_another_blas_kernel(tmp_path, replays_here):
    replays_here()
    script = (
        "import sys\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "from test_bitwise import GUARDED, rows\n"
        "for i, (name, unit, runs) in enumerate(GUARDED):\n"
        f"    rows(name, unit, runs).to_pickle({str(tmp_path)!r} + f'/{{i}}.pkl')\n")
    env = dict(os.environ, OPENBLAS_CORETYPE=OTHER_KERNEL)
    done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                          text=True, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    for i, (name, unit, _) in enumerate(GUARDED):
        got = pd.read_pickle(tmp_path / f"{i}.pkl")
        difference = seedfiles.first_difference(cached(name, unit, len(got)), got)
        assert difference is None, (f"{name} unit {unit}, with OPENBLAS_CORETYPE="
                                    f"{OTHER_KERNEL}: {difference}")
