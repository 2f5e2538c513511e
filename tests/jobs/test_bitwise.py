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
from hrl.engine import store  # noqa: E402

#: numpy's functions whose machine code depends on the processor.
DISPATCHED = ("arctan2", "arccos", "arcsin", "exp", "log", "power", "tanh", "dot", "matmul")
#: (job, unit, runs): a gait cycle, an open-ground chain of the calibrated gait, and the first
#: two runs of 3D experiments: the flat learner's seed 23 (an assisted stand-up in run 1, its
#: robot placed standing again at the heading it lay at) and discovery in field pose.
GUARDED = (("field3d-gait-cycle", 1, None), ("field3d-open-ground", 5, None),
           ("3d-flat", 23, 2), ("3d-discovery-pose+discovery.h=0.5", 23, 2))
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
        difference = store.first_difference(cached(name, unit, len(got)), got)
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
        difference = store.first_difference(cached(name, unit, len(got)), got)
        assert difference is None, (f"{name} unit {unit}, with OPENBLAS_CORETYPE="
                                    f"{OTHER_KERNEL}: {difference}")
