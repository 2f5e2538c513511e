"""A cached seed stays valid while its code behaves the same, shown by an exact rerun.

Each test makes a small cache (3 seeds x 5 runs of the 2D flat learner), then changes a copy of
the library's sources, from which the job's identity is computed, and where the change alters
behaviour, the running code too.
"""

import dataclasses
import os
import shutil
import signal
import subprocess

import numpy as np
import pytest
from cases import edit, small

from hrl.engine import admission, disk, executors, identity, manifests, recertify, runner, store
from hrl.engine.runner import run
from hrl.envs import two_room
from hrl.registry import get

SMALL = small(runs=5)


@pytest.fixture
def cache(tmp_path, sound_cache):
    """A sound cache of SMALL (3 seeds x 5 runs) in ``tmp_path``."""
    return sound_cache(SMALL, [0, 1, 2], tmp_path)


def manifest_bytes(out):
    return (out / SMALL.name / disk.MANIFEST).read_bytes()


def test_a_docstring_or_comment_edit_leaves_the_cache_valid(cache, tree):
    edit(tree / "core" / "agent.py", '"""', '"""Said otherwise. ')
    edit(tree / "envs" / "two_room.py", "\nimport ", "\n# a comment\nimport ")
    assert admission.verify(SMALL, cache) == []
    assert store.load_runs(SMALL, cache).shape[0] == 15


def test_a_code_edit_is_refused_until_recertified(cache, tree, capsys):
    made = identity.identity(SMALL)
    edit(tree / "core" / "agent.py", "import dataclasses\n", "import dataclasses\n_UNUSED = 0\n")
    now = identity.identity(SMALL)
    assert now != made
    problems = admission.verify(SMALL, cache)
    assert len(problems) == 1 and "seeds 0-2 made by other code" in problems[0]
    assert f"hrl recertify small --out {cache}" in problems[0]
    with pytest.raises(disk.CacheError, match="not certified"):
        store.load_runs(SMALL, cache)
    with pytest.raises(disk.CacheError, match="not certified"):
        run(SMALL, [0, 1, 2], out=cache, progress=False)
    # a cheap cache: every seed rerun whole (runs=2 would be the sample's), and it agrees
    records = recertify.recertify(SMALL, runs=2, out=cache, progress=False)
    assert len(records) == 1
    record = records[0]
    assert (record["from"], record["to"], record["runs"]) == (made, now, None)
    assert record["seeds"] == [0, 1, 2] and record["seeds_in_full"] == [0, 1, 2]
    assert {"numpy", "python"} <= set(record["packages"]) and record["date"]
    assert admission.verify(SMALL, cache) == []
    manifest = store.load_manifest("small", cache)
    assert manifest["certifications"][-1] == record and now in manifest["identities"]
    assert manifests.provenance(manifest, now).startswith(
        "certified for the current code by all 3 seeds whole, rerun exactly as cached (")
    # recertifying again has nothing to do; a further seed is made by the current code
    assert recertify.recertify(SMALL, runs=2, out=cache, progress=False) == []
    bigger = dataclasses.replace(SMALL, seeds=4)
    run(bigger, [3], out=cache, progress=False)
    assert admission.verify(bigger, cache) == []
    # a second edit chains: made -> now -> later
    edit(tree / "core" / "agent.py", "_UNUSED = 0\n", "_UNUSED = 1\n")
    assert "seeds 0-3 made by other code" in admission.verify(bigger, cache)[0]
    recertify.recertify(bigger, runs=2, out=cache, progress=False, jobs=2)
    assert admission.verify(bigger, cache) == []


def test_fewer_seeds_than_the_chapters_need_are_recertified_and_then_extended(cache, tree):
    # Seeds set aside to be made again leave fewer than the chapters need: what remains is
    # certified for the current code all the same, and the runner then adds the others.
    needing = dataclasses.replace(SMALL, seeds=6, required_seeds=4)
    edit(tree / "core" / "agent.py", "import dataclasses\n", "import dataclasses\n_UNUSED = 0\n")
    problems = admission.verify(needing, cache)
    assert any("not finished (at least 4 are needed)" in p for p in problems)
    with pytest.raises(disk.CacheError, match="made by other code"):
        run(needing, [3], out=cache, progress=False)
    [record] = recertify.recertify(needing, runs=2, out=cache, progress=False)
    assert record["seeds"] == [0, 1, 2]
    run(needing, [3], out=cache, progress=False)
    assert admission.verify(needing, cache) == []


def test_a_behavioural_change_is_refused_with_the_first_differing_row(cache, tree,
                                                                       monkeypatch):
    # the 2D world's step a tenth longer, in code: the identity changes and so do the rows
    edit(tree / "envs" / "two_room.py", "q = p + config.step_size * DIRECTIONS[action]",
         "q = p + 1.1 * config.step_size * DIRECTIONS[action]")
    step = two_room.next_position
    monkeypatch.setattr(two_room, "next_position", lambda p, a, c: step(
        p, a, dataclasses.replace(c, step_size=1.1 * c.step_size)))
    monkeypatch.setattr(two_room.TwoRoom, "run_agent", lambda env, agent: None)  # the loop's step
    before = manifest_bytes(cache)
    with pytest.raises(recertify.NotCertified,
                       match=r"seed 0 rerun .* differs from the cache: seed 0, run 0, column "
                             r"[a-z_]+: cached '\d+', rerun '\d+'; nothing certified"):
        recertify.recertify(SMALL, runs=2, out=cache, progress=False)
    assert manifest_bytes(cache) == before
    assert "not certified" in admission.verify(SMALL, cache)[0]


def test_arrays_are_compared_too(cache, tree, monkeypatch):
    # rows equal, a stored trajectory not: refused, naming the array
    from hrl.jobs import learning

    edit(tree / "jobs" / "learning.py", "import dataclasses\n", "import dataclasses\n_X = 0\n")
    real = learning.run_seed

    def shifted(experiment, seed, runs=None):
        rows, arrays = real(experiment, seed, runs)
        arrays["trajectory_0"] = arrays["trajectory_0"] + np.float32(1)
        return rows, arrays

    monkeypatch.setattr(learning, "run_seed", shifted)
    with pytest.raises(recertify.NotCertified, match="array trajectory_0"):
        recertify.recertify(SMALL, runs=2, out=cache, progress=False)


def test_a_damaged_cache_is_not_recertified(cache, tree):
    edit(tree / "core" / "agent.py", "import dataclasses\n", "import dataclasses\n_UNUSED = 0\n")
    path = cache / SMALL.name / disk.RUNS
    path.write_text(path.read_text().replace("\n1,2,", "\n1,2,9", 1))
    before = manifest_bytes(cache)
    with pytest.raises(disk.CacheError, match="must be sound"):
        recertify.recertify(SMALL, out=cache, progress=False)
    assert manifest_bytes(cache) == before


def test_an_interrupted_recertification_leaves_the_manifest(cache, tree, monkeypatch):
    edit(tree / "core" / "agent.py", "import dataclasses\n", "import dataclasses\n_UNUSED = 0\n")
    before = manifest_bytes(cache)
    real, calls = executors.run_unit, []

    def unit(job, task):  # Ctrl-C while the second seed reruns
        calls.append(task)
        if len(calls) == 2:
            os.kill(os.getpid(), signal.SIGINT)
        return real(job, task)

    monkeypatch.setattr(executors, "run_unit", unit)
    with pytest.raises(runner.Interrupted) as stop:
        recertify.recertify(SMALL, runs=2, out=cache, progress=False)
    assert stop.value.exit_code == 130 and "nothing done" in stop.value.message()
    assert "`hrl recertify` command again" in stop.value.message()
    assert manifest_bytes(cache) == before


def _cheapest(out) -> int:
    wall = {s: r["wall_seconds"] for s, r in store.load_manifest("small", out)["seeds"].items()}
    return int(min(wall, key=lambda s: (wall[s], int(s))))


def _last_run_moved(monkeypatch, seed):
    """The learner's rows as before but for ``seed``'s last run, one step longer."""
    from hrl.jobs import learning

    real = learning.run_seed

    def moved(experiment, s, runs=None):
        rows, arrays = real(experiment, s, runs)
        if s == seed:
            rows.loc[rows.run == SMALL.runs - 1, "steps"] += 1
        return rows, arrays

    monkeypatch.setattr(learning, "run_seed", moved)


def test_a_cheap_cache_is_rerun_whole_so_a_change_in_its_last_run_is_caught(cache, tree,
                                                                            monkeypatch):
    # a change that shows in the last run of a seed that a sample would rerun only in part
    edit(tree / "jobs" / "learning.py", "import dataclasses\n", "import dataclasses\n_X = 0\n")
    seed = next(s for s in (0, 1, 2) if s != _cheapest(cache))
    _last_run_moved(monkeypatch, seed)
    with pytest.raises(recertify.NotCertified, match=rf"seed {seed}, run 4, column steps"):
        recertify.recertify(SMALL, runs=2, out=cache, progress=False)
    monkeypatch.undo()                       # the change undone: every seed whole, certified
    monkeypatch.setattr(identity, "PACKAGE_DIR", tree)
    [record] = recertify.recertify(SMALL, runs=2, out=cache, progress=False)
    assert record["runs"] is None and record["seeds_in_full"] == [0, 1, 2]
    assert manifests.provenance(store.load_manifest("small", cache), identity.identity(SMALL)) \
        .startswith("certified for the current code by all 3 seeds whole, rerun exactly as")


def test_a_costly_cache_is_certified_by_a_sample_that_says_so_and_whole_reruns_all(
        cache, tree, monkeypatch):
    from hrl.engine.cli import parser

    monkeypatch.setattr(recertify, "WHOLE_SECONDS", 0.0)   # as the humanoid's: a sample
    edit(tree / "core" / "agent.py", "import dataclasses\n", "import dataclasses\n_UNUSED = 0\n")
    [sample] = recertify.recertify(SMALL, runs=2, out=cache, progress=False)
    assert sample["runs"] == 2 and sample["seeds_in_full"] == [_cheapest(cache)]
    assert manifests.certified_by(sample) == "1 of 3 seeds whole, the rest to run 2"
    assert admission.verify(SMALL, cache) == []
    assert manifests.provenance(store.load_manifest("small", cache), identity.identity(SMALL)) \
        .startswith("certified for the current code by 1 of 3 seeds whole, the rest to run 2, ")
    # a change in a seed's last run, which the sample did not rerun: --whole finds it
    seed = next(s for s in (0, 1, 2) if s != _cheapest(cache))
    _last_run_moved(monkeypatch, seed)
    with pytest.raises(recertify.NotCertified, match=rf"seed {seed}, run 4, column steps"):
        recertify.recertify(SMALL, out=cache, progress=False, whole=True)
    monkeypatch.undo()
    monkeypatch.setattr(identity, "PACKAGE_DIR", tree)
    [record] = recertify.recertify(SMALL, out=cache, progress=False, whole=True)
    assert record["runs"] is None and record["seeds_in_full"] == [0, 1, 2]
    assert manifests.certified_by(record) == "all 3 seeds whole"
    assert parser().parse_args(["recertify", "3d-flat", "--whole"]).whole


def test_plan_reruns_the_cheapest_seed_of_each_identity_whole():
    manifest = {"seeds": {"0": {"wall_seconds": 5.0}, "1": {"wall_seconds": 2.0},
                          "2": {"wall_seconds": 1.0}, "3": {"wall_seconds": 9.0}}}
    todo, whole = recertify.plan(manifest, {0: "a", 1: "a", 2: "b", 3: "b"}, 15)
    assert whole == [1, 2]
    assert todo == [(0, 15), (1, None), (2, None), (3, 15)]
    # units that are not made of runs are all rerun whole
    assert recertify.plan(manifest, {0: "a", 3: "a"}, None) == ([(0, None), (3, None)], [0, 3])


def _committed() -> bool:
    """Whether the library's files are exactly those of the checkout's commit."""
    repo = identity.PACKAGE_DIR.parent
    status = subprocess.run(["git", "status", "--porcelain", "--", "hrl"], cwd=repo,
                            capture_output=True, text=True)
    return status.returncode == 0 and not status.stdout.strip()


def test_a_baseline_commit_is_compared_code_with_code(tmp_path, monkeypatch):
    # A measurement cached by this code; then a change of code (in a copy of the sources) makes
    # it stale, and the commit that made it is rerun beside the current code on this machine.
    pytest.importorskip("mujoco")
    if not _committed():
        pytest.skip("the library has uncommitted changes: HEAD is not the code that runs")
    job = get("field3d-gait-cycle")
    run(job, [0, 1], out=tmp_path, progress=False)
    made = identity.identity(job)
    copy = tmp_path / "src" / "hrl"
    shutil.copytree(identity.PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(identity, "PACKAGE_DIR", copy)
    edit(copy / "jobs" / "field3d" / "report.py", "import dataclasses\n",
         "import dataclasses\n_UNUSED = 0\n")
    assert "not certified" in admission.verify(job, tmp_path)[0]
    with pytest.raises(ValueError, match="not a commit"):
        recertify.recertify(job, out=tmp_path, progress=False, baseline="no-such-commit")
    [record] = recertify.recertify(job, out=tmp_path, progress=False, baseline="HEAD")
    assert record["against"] == "earlier code" and record["from"] == made
    assert record["seeds_in_full"] == [0, 1] and record["runs"] is None
    assert len(record["baseline_commit"]) == 40 and record["machine"]["cpu"]
    assert record["baseline_wall_seconds"] > 0
    assert admission.verify(job, tmp_path) == []
    provenance = manifests.provenance(store.load_manifest(job.name, tmp_path),
                                  identity.identity(job))
    assert "as the earlier code (commit" in provenance


def test_a_baseline_that_is_no_commit_is_refused_even_with_nothing_to_do(capsys):
    from hrl.engine.cli import main

    assert main(["recertify", "2d-flat-wa", "--baseline", "nothex"]) == 2
    assert "--baseline nothex: not a commit of" in capsys.readouterr().err


def test_a_whole_certification_supersedes_a_sample_of_the_same_change():
    sample = {"from": "a", "to": "b", "runs": 15, "seeds": [0, 1], "seeds_in_full": [0]}
    whole = {"from": "a", "to": "b", "runs": None, "seeds": [0, 1], "seeds_in_full": [0, 1]}
    other = {"from": "z", "to": "a", "runs": 15, "seeds": [2], "seeds_in_full": [2]}
    manifest = {"seeds": {"0": {"code": {"identity": "a"}}, "2": {"code": {"identity": "z"}}},
                "certifications": [other, sample, whole]}
    assert manifests.certifications_used(manifest, "b") == [other, whole]
    manifest["certifications"] = [other, sample]
    assert manifests.certifications_used(manifest, "b") == [other, sample]


def test_a_whole_rerun_of_every_seed_against_the_cache_stands_alone():
    # a chain of samples, then every seed rerun whole by the current code and found as cached:
    # that rerun alone vouches for the rows, whatever certified them before
    chain = [{"from": "a", "to": "b", "runs": 15, "seeds": [0, 1], "seeds_in_full": [0]},
             {"from": "b", "to": "c", "runs": 15, "seeds": [0, 1], "seeds_in_full": [1]}]
    whole = {"from": "c", "to": "d", "runs": None, "seeds": [0, 1], "seeds_in_full": [0, 1]}
    manifest = {"seeds": {"0": {"code": {"identity": "a"}}, "1": {"code": {"identity": "a"}}},
                "certifications": [*chain, whole]}
    assert manifests.certifications_used(manifest, "d") == [whole]
    assert manifests.provenance({**manifest, "certifications": [*chain, {**whole, "date": "2026"}]},
                            "d") == ("certified for the current code by all 2 seeds whole, "
                                     "rerun exactly as cached (2026)")
    # one seed it did not rerun, or a rerun against earlier code: the chain is said in full
    partial = {**whole, "seeds": [0], "seeds_in_full": [0]}
    assert manifests.certifications_used({**manifest, "certifications": [*chain, partial]}, "d") \
        == [*chain, partial]
    earlier = {**whole, "against": "earlier code"}
    assert manifests.certifications_used({**manifest, "certifications": [*chain, earlier]}, "d") \
        == [*chain, earlier]


def test_config_additions_names_each_added_field_and_refuses_any_other_change():
    old = {"agent": {"epsilon": 0.1}, "options": [{"h": 1.0}], "runs": 5}
    new = {"agent": {"epsilon": 0.1, "ties": "random"}, "options": [{"h": 1.0, "x": 2}],
           "runs": 5, "extra": None}
    assert manifests.config_additions(old, new) == {"agent.ties": "random", "options[0].x": 2,
                                                "extra": None}
    assert manifests.config_additions(old, old) == {}
    assert manifests.config_additions(old, {**new, "runs": 6}) is None       # a value changed
    assert manifests.config_additions(new, old) is None                      # fields went
    assert manifests.config_additions(old, {**new, "options": []}) is None   # a list changed


def _made_before_ties(monkeypatch, out):
    """SMALL's cache as made by a library whose agent had no ``ties`` field."""
    from hrl.jobs import learning

    real = learning.Experiment.config

    def without_ties(self):
        config = real(self)
        del config["agent"]["ties"]
        return config

    monkeypatch.setattr(learning.Experiment, "config", without_ties)
    run(SMALL, [0, 1, 2], out=out, progress=False)
    monkeypatch.setattr(learning.Experiment, "config", real)


def test_a_field_added_to_the_configuration_is_certified_by_a_rerun(tmp_path, monkeypatch):
    _made_before_ties(monkeypatch, tmp_path)
    [problem] = admission.verify(SMALL, tmp_path)
    assert "made before its configuration gained agent.ties = 'random'" in problem
    assert f"hrl recertify small --out {tmp_path}" in problem
    with pytest.raises(disk.CacheError, match="gained agent.ties"):
        store.load_runs(SMALL, tmp_path)
    with pytest.raises(disk.CacheError, match="gained agent.ties"):
        run(SMALL, [0], out=tmp_path, progress=False)
    # the same code: every seed rerun whole with the new field, and the config then recorded
    [record] = recertify.recertify(SMALL, out=tmp_path, progress=False)
    assert record["config_added"] == {"agent.ties": "random"}
    assert record["seeds_in_full"] == [0, 1, 2]
    assert store.load_manifest("small", tmp_path)["config"] == SMALL.config()
    assert admission.verify(SMALL, tmp_path) == []


def test_a_field_added_whose_default_changes_the_rows_is_not_certified(tmp_path, monkeypatch):
    _made_before_ties(monkeypatch, tmp_path)
    first = dataclasses.replace(SMALL, agent=dataclasses.replace(SMALL.agent, ties="first"))
    before = manifest_bytes(tmp_path)
    with pytest.raises(recertify.NotCertified, match="differs from the cache"):
        recertify.recertify(first, out=tmp_path, progress=False)
    assert manifest_bytes(tmp_path) == before


def test_other_code_and_an_added_field_are_one_problem_with_one_fix(tmp_path, monkeypatch, tree):
    _made_before_ties(monkeypatch, tmp_path)
    monkeypatch.setattr(identity, "PACKAGE_DIR", tree)
    edit(tree / "core" / "agent.py", "import dataclasses\n", "import dataclasses\n_UNUSED = 0\n")
    [problem] = admission.verify(SMALL, tmp_path)
    assert "seeds 0-2 made by other code" in problem
    assert problem.endswith("(the rerun records the fields its configuration gained since: "
                            "agent.ties = 'random')")
    [record] = recertify.recertify(SMALL, out=tmp_path, progress=False)
    assert record["config_added"] == {"agent.ties": "random"}
    assert admission.verify(SMALL, tmp_path) == []
