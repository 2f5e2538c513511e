import dataclasses
import json
import os
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
from cases import DyingTask

from hrl.analysis import common
from hrl.core.hedger import HedgerParams, QFunction
from hrl.engine import admission, disk, identity, seedfiles, store
from hrl.engine.cli import main
from hrl.engine.executors import WorkerLost
from hrl.engine.runner import parse_seeds, run
from hrl.engine.seedfiles import rows_equal
from hrl.jobs.learning import greedy_map, run_seed
from hrl.jobs.measurement import Measurement
from hrl.registry import EXPERIMENTS, get, measurements

SHORT = dataclasses.replace(get("2d-flat-wa"), name="short", runs=4, seeds=3)


@pytest.mark.parametrize("text, seeds", [
    ("0-29", list(range(30))), ("3", [3]), ("0,2,5-7", [0, 2, 5, 6, 7]), ("4,4", [4]),
])
def test_parse_seeds(text, seeds):
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["5-2", "-1", "a", "1-", "0-x"])
def test_parse_seeds_rejects(text):
    with pytest.raises(ValueError, match="bad seed range"):
        parse_seeds(text)


def test_unknown_experiment_names_the_known_ones():
    with pytest.raises(ValueError, match="2d-flat-wa"):
        get("2d-flat-xx")


@pytest.mark.parametrize("name", ["2d-flat-wa", "2d-flat-lwr", "2d-option-init",
                                  "2d-discovery-filter", "2d-discovery-mcgovern"])
def test_rerun_reproduces_cached_rows(name):
    # The committed cache must be what the committed code produces: rerun the first runs of
    # seed 0 (a shorter run gives exactly the first rows of the full one).
    cached = store.load_runs(name)
    experiment = get(name)
    rows, arrays = run_seed(experiment, 0, runs=8)
    assert rows_equal(rows, cached[(cached.seed == 0) & (cached.run < 8)])
    np.testing.assert_array_equal(arrays["trajectory_1"],
                                  store.load_seed(name, 0)["trajectory_1"])


@pytest.mark.parametrize("name", ["3d-flat", "3d-option-uninit", "3d-discovery-filter",
                                  "3d-discovery-pose"])
def test_rerun_reproduces_cached_humanoid_rows(name, replays_here):
    # The humanoid's cache too: the first run of a cached seed again, physics and stand-ups
    # included, exactly (times aside). Of the seeds whose first run has a stand-up (and an
    # option that runs for more than a step, where the learner has options), the one of the
    # fewest steps: a run of the humanoid costs some ten milliseconds a step. (A run that starts
    # from what the ones before learned: test_bitwise reruns the humanoid's second, of the flat
    # learner with discovery, and test_rerun_reproduces_cached_rows the 2D world's, options'
    # included.)
    replays_here()
    cached = common.load_humanoid(name)
    first = cached[cached.run == 0].set_index("seed")
    exercised = first[(first.standups > 0)
                      & (((first.option_calls > 0) & (first.option_steps > first.option_calls))
                         | (first.option_offered.max() == 0))]
    seed = int(exercised.steps.idxmin())
    rows, arrays = run_seed(get(name), seed, runs=1)
    assert rows_equal(rows, cached[(cached.seed == seed) & (cached.run == 0)])
    np.testing.assert_array_equal(arrays["trajectory_0"],
                                  store.load_seed(name, seed)["trajectory_0"])


def test_flat_agent_is_the_options_agent_with_primitives_only():
    # Chapter 2's flat learner is the options engine with no option beyond the primitive moves:
    # whole experiments of 2d-flat-wa give exactly the cached rows, maps and trajectories (its
    # three cheapest seeds: a third of a second each, where seeds 0-2 take three seconds).
    cached = store.load_runs("2d-flat-wa")
    for seed in (4, 18, 19):
        rows, arrays = run_seed(get("2d-flat-wa"), seed)
        assert rows_equal(rows, cached[cached.seed == seed])
        assert (rows.decisions == rows.steps).all() and (rows.option_calls == 0).all()
        old = store.load_seed("2d-flat-wa", seed)
        assert old.keys() == arrays.keys()
        for key in old:
            np.testing.assert_array_equal(arrays[key], old[key])


def test_measurements_and_experiments_are_named_apart():
    assert not set(measurements()) & set(EXPERIMENTS)
    assert all(m.startswith("field3d-") for m in measurements())


@dataclasses.dataclass(frozen=True)
class CountTask:
    """A measurement's task: unit u gives u + 1 rows of squares."""

    units: int

    def run(self, unit):
        return pd.DataFrame({"square": [k * k for k in range(unit + 1)]}), {"u": np.array([unit])}


def test_the_engine_runs_measurements_unit_by_unit(tmp_path):
    m = Measurement("count", "squares", CountTask(3))
    folder = run(m, [0, 2], out=tmp_path, progress=False)
    rows = pd.read_csv(folder / "runs.csv")
    assert rows.to_dict("list") == {"seed": [0, 2, 2, 2], "run": [0, 0, 1, 2],
                                    "square": [0, 0, 1, 4]}
    assert admission.verify(m, tmp_path) == [f"{folder}: seed 1 is not finished (at least 3 are "
                                         "needed); "
                                         f"`hrl run count --out {tmp_path}` runs it"]
    run(m, [0, 1, 2], out=tmp_path, progress=False)
    assert admission.verify(m, tmp_path) == []
    manifest = disk.read_json(folder / disk.MANIFEST)
    assert manifest["config"] == {"task_type": "CountTask", "task": {"units": 3}}
    assert manifest["seeds"]["1"]["runs"] == 2
    # a unit's rows altered on disk are caught, whatever their number
    text = (folder / "runs.csv").read_text().replace("2,2,4", "2,2,5")
    (folder / "runs.csv").write_text(text)
    assert "seed 2: its rows" in " ".join(admission.verify(m, tmp_path))


def test_running_an_experiment_never_imports_presentation_or_the_registry_into_its_job():
    # A whole seed (and the command line) runs without importing presentation; the job's code
    # identity is what its seed run imports, and the registry is only read for its config.
    code = ("import sys; from hrl.engine.cli import main; from hrl.registry import get; "
            "from hrl.jobs.learning import run_seed; "
            "run_seed(get('2d-option-init'), 0, runs=1); get('3d-flat'); "
            "print(','.join(sorted(m for m in sys.modules if m.startswith('hrl'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip().split(",")
    assert "hrl.core.options" in out and "hrl.engine.runner" in out
    assert not [m for m in out if m.startswith("hrl.analysis")]
    # the humanoid's config is read without loading its simulation
    assert "hrl.envs.field3d.config" in out and "hrl.envs.field3d.env" not in out


def test_serial_and_parallel_agree_and_resume(tmp_path):
    run(SHORT, [0, 1], jobs=1, out=tmp_path / "serial", progress=False)
    run(SHORT, [0, 1], jobs=2, out=tmp_path / "parallel", progress=False)
    a = pd.read_csv(tmp_path / "serial" / "short" / "runs.csv")
    b = pd.read_csv(tmp_path / "parallel" / "short" / "runs.csv")
    assert rows_equal(a, b) and len(a) == 2 * SHORT.runs
    # two of the three declared seeds: the chapters' loader refuses the folder, and says why
    with pytest.raises(disk.CacheError, match="seed 2 is not finished"):
        store.load_runs(SHORT, tmp_path / "serial")
    for seed in (0, 1):
        sa, sb = store.load_seed(SHORT, seed, tmp_path / "serial"), store.load_seed(
            SHORT, seed, tmp_path / "parallel")
        assert sa.keys() == sb.keys()
        for key in sa:
            np.testing.assert_array_equal(sa[key], sb[key])
    # resuming runs only the missing seed and leaves the finished ones as they were
    before = store.load_manifest("short", tmp_path / "serial")["seeds"]
    run(SHORT, [0, 1, 2], jobs=1, out=tmp_path / "serial", progress=False)
    after = store.load_manifest("short", tmp_path / "serial")
    assert {k: after["seeds"][k] for k in before} == before
    assert sorted(after["seeds"]) == ["0", "1", "2"]
    assert sorted(store.load_runs(SHORT, tmp_path / "serial").seed.unique()) == [0, 1, 2]
    assert after["config"] == SHORT.config()
    assert {"numpy", "scipy", "python"} <= set(after["packages"])
    assert after["seeds"]["2"]["code"]["identity"] == identity.identity(SHORT)
    assert set(after["identities"][identity.identity(SHORT)]) == set(
        identity.closure(SHORT.code_roots()))


def test_resume_refuses_other_config(tmp_path):
    run(SHORT, [0], out=tmp_path, progress=False)
    other = dataclasses.replace(SHORT, runs=5)
    with pytest.raises(ValueError, match="another configuration"):
        run(other, [1], out=tmp_path, progress=False)


def test_atomic_write_keeps_old_file_on_failure(tmp_path):
    path = tmp_path / "x.json"
    disk.write_json(path, {"a": 1})

    def broken(p):
        p.write_text("half")
        raise RuntimeError("interrupted")
    with pytest.raises(RuntimeError):
        disk.atomic_write(path, broken)
    assert json.loads(path.read_text()) == {"a": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["x.json"]


def test_greedy_map_marks_ties():
    q = QFunction(2, 2, HedgerParams(k_min=1, hull="none", d_max=3.0))
    q.add([1.0, 1.0], 1, 5.0)  # only action 1 is known, near (1, 1)
    states = np.array([[0.5, 0.5], [1.5, 0.5], [9.5, 0.5], [0.5, 9.5]])
    m = greedy_map(q, states)
    # within 3 m of (1, 1): action 1 beats the default 0; elsewhere both are 0 and tie
    np.testing.assert_array_equal(m, [1, 1, -1, -1])
    # with action 1 unavailable the only choice left is 0; with none available, undefined
    available = np.array([[True, False], [True, True], [False, False], [True, True]])
    np.testing.assert_array_equal(greedy_map(q, states, available), [0, 1, -2, -1])


def test_cli(capsys, tmp_path):
    assert main(["list"]) == 0
    assert "2d-flat-lwr" in capsys.readouterr().out
    assert main(["run", "nope"]) == 2
    assert "unknown experiment 'nope'" in capsys.readouterr().err
    assert main(["run", "2d-flat-wa", "--seeds", "3-1"]) == 2
    assert "bad seed range" in capsys.readouterr().err
    for command in (["run", "2d-flat-wa"], ["sweep", "2d-flat-wa", "--param", "k_max=5,20"]):
        with pytest.raises(SystemExit) as stop:   # refused as the arguments are read
            main([*command, "--jobs", "0", "--out", str(tmp_path)])
        assert stop.value.code == 2
        assert ("argument --jobs: give a whole number of processes >= 1, got '0'"
                in capsys.readouterr().err)
    assert not list(tmp_path.iterdir())
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    assert "resumes" in capsys.readouterr().out


def test_rows_equal_compares_floats_exactly():
    a = pd.DataFrame({"seed": [0, 0], "run": [0, 1], "steps": [3, 4], "zeta": [0.25, np.nan],
                      "seconds": [1.0, 2.0]})
    b = a.assign(seconds=[5.0, 6.0])
    assert rows_equal(a, b)                                  # times differ: still equal
    assert not rows_equal(a, b.assign(zeta=[0.2500001, np.nan]))  # int casting would pass it
    assert not rows_equal(a, b.assign(steps=[3, 5])) and not rows_equal(a, b.iloc[:1])


@dataclasses.dataclass(frozen=True)
class ShiftingTask:
    """A measurement's task whose unit 1 gives other columns than unit 0."""

    units: int = 2

    def run(self, unit):
        return pd.DataFrame({"a" if unit == 0 else "b": [1.0]}), {}


def test_a_unit_with_other_columns_is_refused(tmp_path):
    m = Measurement("shifting", "columns that change", ShiftingTask())
    run(m, [0], out=tmp_path, progress=False)
    before = (tmp_path / "shifting" / "runs.csv").read_text()
    with pytest.raises(disk.CacheError, match=r"seed 1 gives the columns \['seed', 'run', 'b'\]"):
        run(m, [1], out=tmp_path, progress=False)
    assert (tmp_path / "shifting" / "runs.csv").read_text() == before
    assert list(store.load_manifest("shifting", tmp_path)["seeds"]) == ["0"]


def test_rows_are_compared_as_text_where_they_are_text():
    a = pd.DataFrame({"seed": [0, 0], "run": [0, 1], "variant": ["literal", "calibrated"],
                      "along": [0.25, np.nan], "seconds": [1.0, 2.0]})
    assert seedfiles.rows_equal(a, a.assign(seconds=[5.0, 6.0]))          # times may differ
    assert seedfiles.first_difference(a, a.assign(variant=["literal", "spec"])) == (
        "seed 0, run 1, column variant: cached 'calibrated', rerun 'spec'")
    assert seedfiles.first_difference(a, a.assign(along=[0.25000000000000006, np.nan])) == (
        "seed 0, run 0, column along: cached '0.25', rerun '0.25000000000000006'")
    assert "columns differ" in seedfiles.first_difference(a, a.drop(columns="variant"))
    assert seedfiles.first_difference(a, a.iloc[:1]) == "the cached rows are 2, the rerun's 1"
    # row order does not matter, (seed, run) does
    assert seedfiles.rows_equal(a, a.iloc[::-1])


def test_a_killed_worker_has_its_seed_run_again(tmp_path, capsys):
    marks = tmp_path / "marks"
    marks.mkdir()
    m = Measurement("dying", "a worker killed once", DyingTask(str(marks), deaths=1, units=4,
                                                                 pause=0.2))
    folder = run(m, [0, 1, 2, 3], jobs=2, out=tmp_path / "out", progress=False)
    assert admission.verify(m, tmp_path / "out") == []
    assert sorted(pd.read_csv(folder / "runs.csv").square) == [0, 1, 4, 9]
    assert ("the worker running seed 1 of dying died (exit status -9); running it again"
            in capsys.readouterr().err)


def test_a_seed_whose_worker_dies_twice_is_named(tmp_path):
    marks = tmp_path / "marks"
    marks.mkdir()
    m = Measurement("dying", "a worker killed twice", DyingTask(str(marks), deaths=2, units=4,
                                                                 pause=0.2))
    start = time.monotonic()
    with pytest.raises(WorkerLost, match="the worker running seed 1 of dying died twice"):
        run(m, [0, 1, 2, 3], jobs=2, out=tmp_path / "out", progress=False)
    assert time.monotonic() - start < 30
    kept = store.load_manifest("dying", tmp_path / "out")["seeds"]
    assert "1" not in kept


def test_kernels_count_as_compiled_once_any_has_numbas_index(tmp_path):
    from types import SimpleNamespace

    from hrl.engine.runner import kernels_compiled

    def kernel(name):
        return SimpleNamespace(_cache=SimpleNamespace(_cache_file=SimpleNamespace(
            _index_path=str(tmp_path / f"{name}.nbi"))))

    module = SimpleNamespace(wa=kernel("wa"), lwr=kernel("lwr"), constant=3)
    assert not kernels_compiled([module])                    # a fresh machine: none compiled
    (tmp_path / "wa.nbi").write_text("")
    assert kernels_compiled([module])                        # LWR's not needed yet


#: Builds a typed list of an item type no other test uses, after what a process running units
#: is set up with, and says what numba's list helpers compiled (misses) and loaded (hits).
LIST_HELPERS = """
import json, numpy as np
from numba.typed import List, typedlist
from hrl.engine import executors
executors.cache_list_helpers()
made = List([np.zeros((2, 2, 2), dtype=np.int16)])
print(json.dumps({f.py_func.__name__: [len(f.stats.cache_hits), len(f.stats.cache_misses)]
                  for f in (typedlist._make_list, typedlist._append)}))
"""


def test_a_process_set_up_for_units_loads_numbas_list_helpers_from_its_cache(tmp_path):
    # the first process compiles them and keeps them in the cache; the second only loads
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))

    def said():
        done = subprocess.run([sys.executable, "-c", LIST_HELPERS], capture_output=True,
                              text=True, env=env, check=True)
        return json.loads(done.stdout)

    assert said() == {"_make_list": [0, 1], "_append": [0, 1]}
    assert list(tmp_path.rglob("typedlist._make_list-*.nbi"))
    assert said() == {"_make_list": [1, 0], "_append": [1, 0]}


def test_a_run_says_when_everything_was_cached_already(tmp_path, capsys):
    argv = ["run", "2d-flat-wa", "--seeds", "0", "--out", str(tmp_path), "--quiet"]
    assert main(argv) == 0
    assert "nothing ran" not in capsys.readouterr().out
    assert main(argv) == 0
    assert capsys.readouterr().out.strip().endswith("(already cached: nothing ran)")


def test_greedy_map_predicts_only_what_is_available_and_chooses_as_a_full_prediction():
    # the brute-force oracle: every value predicted, the unavailable ones then set to -inf
    rng = np.random.default_rng(8)
    q = QFunction(3, 2, HedgerParams(k_min=2))
    for _ in range(120):
        q.add(rng.uniform(0, 40, 2), int(rng.integers(3)), float(rng.normal(0, 10)))
    states = rng.uniform(0, 40, (200, 2))
    available = rng.random((200, 3)) < 0.6
    values = q.predict(np.repeat(states, 3, axis=0), np.tile(np.arange(3), 200)).q.reshape(200, 3)
    values = np.where(available, values, -np.inf)
    got = greedy_map(q, states, available)
    defined = available.any(axis=1)
    top = values.max(axis=1)
    single = defined & ((values == top[:, None]).sum(axis=1) < available.sum(axis=1))
    single |= defined & (available.sum(axis=1) == 1)
    np.testing.assert_array_equal(got[single], values[single].argmax(axis=1))
    assert (got[~defined] == -2).all() and 0 < single.sum() < 200
