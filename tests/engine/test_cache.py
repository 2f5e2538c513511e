"""The cache checks itself: damaged, partial or stale results are repaired or refused."""

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from cases import small

from hrl.engine import admission, disk, identity, store
from hrl.engine.cli import main
from hrl.engine.runner import Interrupted, parse_seeds, run
from hrl.engine.seedfiles import rows_equal
from hrl.registry import get

SMALL = small(runs=5)


@pytest.fixture
def cache(tmp_path, sound_cache):
    """A sound cache of SMALL (3 seeds x 5 runs) and a copy of its rows."""
    sound_cache(SMALL, [0, 1, 2], tmp_path)
    return tmp_path, store.load_runs(SMALL, tmp_path)


def folder(out):
    return out / SMALL.name


def rerun(out, capsys=None):
    run(SMALL, [0, 1, 2], out=out, progress=False)
    return capsys.readouterr().err if capsys else ""


def assert_repaired(out, rows):
    assert admission.verify(SMALL, out) == []
    assert rows_equal(store.load_runs(SMALL, out), rows)


def test_a_sound_cache_verifies_and_loads(cache):
    out, rows = cache
    assert admission.verify(SMALL, out) == [] and len(rows) == 15
    manifest = store.load_manifest(SMALL.name, out)
    assert manifest["seeds"]["1"]["runs"] == 5 and len(manifest["seeds"]["1"]["npz_sha256"]) == 64
    assert manifest["columns"] == list(rows.columns)


def cut_runs(out, keep_lines):
    path = folder(out) / "runs.csv"
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:keep_lines]))


def test_runs_cut_at_a_row_boundary(cache, capsys):
    out, rows = cache
    cut_runs(out, 1 + 5 + 5 + 2)   # seed 2 keeps 2 of its 5 runs
    problems = admission.verify(SMALL, out)
    assert any("seed 2: runs.csv holds 2 of its 5 runs" in p for p in problems)
    with pytest.raises(disk.CacheError, match="seed 2: runs.csv holds 2 of its 5 runs"):
        store.load_runs(SMALL, out)
    assert "seed 2 of small is damaged (runs.csv holds 2 of its 5 runs)" in rerun(out, capsys)
    assert_repaired(out, rows)


def test_runs_cut_mid_line(cache, capsys):
    out, rows = cache
    path = folder(out) / "runs.csv"
    text = path.read_text()
    path.write_text(text[: len(text) - 20])  # the last row loses its end
    assert any("1 lines are not whole rows" in p for p in admission.verify(SMALL, out))
    err = rerun(out, capsys)
    assert "1 lines are not whole rows; they are set aside" in err
    assert "seed 2 of small is damaged" in err
    assert_repaired(out, rows)
    assert "2013.0" not in path.read_text() and pd.read_csv(path).samples.dtype == np.int64


def test_duplicated_rows(cache, capsys):
    out, rows = cache
    path = folder(out) / "runs.csv"
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines + lines[1:3]))   # seed 0's first two runs again
    assert any("seed 0: runs.csv holds 7 rows for its 5 runs" in p
               for p in admission.verify(SMALL, out))
    assert "seed 0 of small is damaged" in rerun(out, capsys)
    assert_repaired(out, rows)


def test_empty_runs_and_edited_rows(cache, capsys):
    out, rows = cache
    path = folder(out) / "runs.csv"
    path.write_text("")
    assert len([p for p in admission.verify(SMALL, out) if "holds 0 of its 5 runs" in p]) == 3
    rerun(out, capsys)
    assert_repaired(out, rows)
    lines = path.read_text().splitlines(keepends=True)
    lines[3] = lines[3].replace(",False,", ",True,") if ",False," in lines[3] else \
        lines[3].replace(",True,", ",False,")
    path.write_text("".join(lines))
    assert any("seed 0: its rows in runs.csv differ" in p for p in admission.verify(SMALL, out))
    rerun(out, capsys)
    assert_repaired(out, rows)


@pytest.mark.parametrize("damage", ["missing", "truncated", "garbage"])
def test_seed_files_missing_or_damaged(cache, capsys, damage):
    out, rows = cache
    path = disk.seed_path(folder(out), 1)
    before = path.read_bytes()
    if damage == "missing":
        path.unlink()
    else:
        path.write_bytes(before[:100] if damage == "truncated" else b"not a zip file")
    word = "missing" if damage == "missing" else "damaged"
    assert any(f"seed 1: seeds/001.npz is {word}" in p for p in admission.verify(SMALL, out))
    with pytest.raises(disk.CacheError, match=f"001.npz is {word}.*; the runner repairs it"):
        store.load_seed(SMALL, 1, out)
    assert "seed 1 of small is damaged" in rerun(out, capsys)
    assert path.read_bytes() == before
    assert_repaired(out, rows)


def test_invalid_manifest_is_named_and_repaired(cache, capsys):
    out, rows = cache
    path = folder(out) / "manifest.json"
    path.write_text('{"seeds": {"0": \x01}')
    with pytest.raises(disk.CacheError, match="manifest.json cannot be read as JSON"):
        store.load_runs(SMALL, out)
    assert "nothing in" in rerun(out, capsys)
    assert_repaired(out, rows)


def test_edited_config_is_refused_until_fresh(cache):
    out, rows = cache
    path = folder(out) / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["config"]["hedger"]["alpha"] = 0.5
    path.write_text(json.dumps(manifest))
    with pytest.raises(disk.CacheError, match="another configuration of small"):
        store.load_runs(SMALL, out)
    with pytest.raises(disk.CacheError, match=r"remake it with `hrl run small .*--fresh` \(without "
                                                r"--seeds\), or choose another --out"):
        rerun(out)
    run(SMALL, [0, 1, 2], out=out, progress=False, fresh=True)
    assert_repaired(out, rows)


def test_seeds_of_other_code_are_refused(cache):
    out, _ = cache
    path = folder(out) / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["seeds"]["2"]["code"]["identity"] = "0" * 64
    path.write_text(json.dumps(manifest))
    with pytest.raises(disk.CacheError, match="seed 2 made by other code \\(identity "
                                               "000000000000, now [0-9a-f]{12}\\) and not "
                                               "certified for it: `hrl recertify small"):
        store.load_runs(SMALL, out)
    with pytest.raises(disk.CacheError, match="not certified for it"):
        rerun(out)
    with pytest.raises(disk.CacheError, match="seed 2 made by other code"):
        store.load_seed(SMALL, 2, out)
    # a certification from that identity to the current one makes the seed acceptable again
    manifest["certifications"] = [{"from": "0" * 64, "to": "1" * 64},
                                  {"from": "1" * 64, "to": identity.identity(SMALL)}]
    path.write_text(json.dumps(manifest))
    assert admission.verify(SMALL, out) == []
    assert len(store.load_runs(SMALL, out)) == 15 and store.load_seed(SMALL, 2, out)
    rerun(out)  # the runner accepts it too: nothing to do
    assert admission.verify(SMALL, out) == []
    manifest = json.loads(path.read_text())
    manifest["certifications"] = [{"from": "0" * 64, "to": "1" * 64}]  # a chain that stops short
    path.write_text(json.dumps(manifest))
    assert "seed 2 made by other code" in admission.verify(SMALL, out)[0]
    assert main(["verify", "2d-flat-wa", "--out", str(out)]) == 1  # not cached there at all


def test_missing_and_foreign_seeds(cache, capsys):
    out, rows = cache
    path = folder(out) / "manifest.json"
    manifest = json.loads(path.read_text())
    del manifest["seeds"]["1"]
    path.write_text(json.dumps(manifest))
    problems = admission.verify(SMALL, out)
    assert any("seed 1 is not finished" in p for p in problems)
    assert any("rows of seeds the manifest does not vouch for (1)" in p for p in problems)
    assert "the rows of seed 1, which the manifest does not vouch for, are set aside" in rerun(
        out, capsys)
    assert_repaired(out, rows)


def test_stray_temporary_files_are_removed(cache, capsys):
    out, _ = cache
    stray = folder(out) / ".runs.csv.abcd_123.tmp"
    stray.write_text("half")
    assert "left by an interrupted write" in rerun(out, capsys)
    assert not stray.exists()


def test_a_folder_removed_while_writing_stops_the_run(tmp_path, monkeypatch):
    import hrl.engine.writer as writer
    real = writer.Writer.add
    calls = []

    def add(self, *result):
        calls.append(result[0])
        if len(calls) == 2:  # someone removes the folder after the first seed
            import shutil
            shutil.rmtree(self.folder)
            self.folder.mkdir()
        return real(self, *result)
    monkeypatch.setattr(writer.Writer, "add", add)
    with pytest.raises(disk.CacheError, match="was removed while this run wrote to it"):
        run(SMALL, [0, 1, 2], out=tmp_path, progress=False)


@pytest.mark.parametrize("text, message", [
    ("", "no seeds given"), ("  ", "no seeds given"), ("0-999999999", "too many seeds"),
    ("0-9999999999", "at most 2147483647"),
    ("5-2", "bad seed range"),
])
def test_bad_seed_lists(text, message):
    with pytest.raises(ValueError, match=message):
        parse_seeds(text)


def test_bad_input_on_the_command_line(tmp_path, capsys):
    def fails(*argv):
        assert main(list(argv)) == 2
        err = capsys.readouterr().err
        assert err.startswith("hrl: error:") and len(err.strip().splitlines()) == 1, err
        return err
    assert "too many seeds" in fails("run", "2d-flat-wa", "--seeds", "0-100000")
    assert "30-31 lie beyond 2d-flat-wa's declared 0-29" in fails(
        "run", "2d-flat-wa", "--seeds", "0-31", "--out", str(tmp_path))
    assert "no seeds given" in fails("run", "2d-flat-wa", "--seeds", "")
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert f"--out {afile} is a file" in fails("run", "2d-flat-wa", "--out", str(afile))
    assert "--out is empty" in fails("run", "2d-flat-wa", "--out", "")
    assert "cannot be created" in fails("run", "2d-flat-wa", "--out", "/proc/hrl-no")
    assert "its parent folder /proc/hrl-no does not exist (a typo?)" in fails(
        "run", "2d-flat-wa", "--out", "/proc/hrl-no/such")
    assert f"--out {tmp_path / 'none'} does not exist" in fails(
        "verify", "--out", str(tmp_path / "none"))
    assert "--out is empty" in fails("verify", "--out", "")
    with pytest.raises(ValueError, match="beyond small's declared"):
        run(SMALL, [3], out=tmp_path, progress=False)
    run(SMALL, [3], out=tmp_path, progress=False, beyond_declared=True)
    assert any("beyond the declared 0-2 (3)" in p for p in admission.verify(SMALL, tmp_path))


def _children(pid):
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    stat = Path(f"/proc/{pid}/stat")
    return stat.exists() and stat.read_text().split()[2] != "Z"


SIGNALLED = "4,17-19"


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signals_stop_workers_and_keep_finished_seeds(tmp_path, signum, code):
    # the four seeds of 2d-flat-wa that cost least (about 0.6 s each); the signal follows the
    # first seed written within a poll (50 ms), while two or more are still to run
    cmd = [sys.executable, "-m", "hrl.engine.cli", "run", "2d-flat-wa", "--seeds", SIGNALLED,
           "--jobs", "2", "--quiet", "--out", str(tmp_path)]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    manifest = tmp_path / "2d-flat-wa" / "manifest.json"
    deadline = time.time() + 120
    while time.time() < deadline:   # until a seed is written and workers run
        if manifest.exists() and json.loads(manifest.read_text())["seeds"] and \
                len(_children(proc.pid)) >= 2:
            break
        time.sleep(0.05)
    workers = _children(proc.pid)
    assert workers, "no workers started"
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == code, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "interrupted by" in lines[0] and "Traceback" not in err, err
    deadline = time.time() + 10
    while time.time() < deadline and [w for w in workers if _alive(w)]:
        time.sleep(0.1)
    assert not [w for w in workers if _alive(w)]
    assert not list((tmp_path / "2d-flat-wa").rglob(".*.tmp"))
    kept = set(json.loads(manifest.read_text())["seeds"])
    assert 0 < len(kept) < 4
    # the resume (here, in this process) equals an uninterrupted run: the committed cache's
    # rows for these seeds
    assert main(["run", "2d-flat-wa", "--seeds", SIGNALLED, "--jobs", "1", "--quiet",
                 "--out", str(tmp_path)]) == 0
    resumed = pd.read_csv(tmp_path / "2d-flat-wa" / "runs.csv")
    cached = store.load_runs("2d-flat-wa")
    assert sorted(resumed.seed.unique()) == [4, 17, 18, 19]
    assert rows_equal(resumed, cached[cached.seed.isin([4, 17, 18, 19])])


def test_workers_die_with_their_parent(tmp_path):
    cmd = [sys.executable, "-m", "hrl.engine.cli", "run", "2d-flat-wa", "--seeds", "0-11",
           "--jobs", "2", "--quiet", "--out", str(tmp_path)]
    proc = subprocess.Popen(cmd, stderr=subprocess.DEVNULL)
    deadline = time.time() + 60
    while time.time() < deadline and len(_children(proc.pid)) < 2:
        time.sleep(0.2)
    workers = _children(proc.pid)
    assert workers
    proc.kill()
    proc.wait()
    deadline = time.time() + 2       # they are gone within two seconds
    while time.time() < deadline and [w for w in workers if _alive(w)]:
        time.sleep(0.05)
    assert not [w for w in workers if _alive(w)]


def test_interrupted_says_what_was_kept():
    stop = Interrupted(signal.SIGTERM, Path("data/x"), "x", [0, 1, 2, 5], [3, 4])
    assert stop.exit_code == 143
    assert stop.message() == ("interrupted by SIGTERM: x kept seeds 0-2, 5 in data/x; 2 left, "
                              "resume with the same `hrl run` command")


def test_an_experiment_with_required_seeds_may_be_used_partly_finished(tmp_path):
    partial = dataclasses.replace(get("2d-flat-wa"), name="partial", runs=2, seeds=4,
                                  required_seeds=2)
    run(partial, [1], out=tmp_path, progress=False)
    problems = admission.verify(partial, tmp_path)
    assert len(problems) == 1 and "seeds 0, 2-3 are not finished (at least 2 are needed)" in \
        problems[0]
    run(partial, [3], out=tmp_path, progress=False)
    assert admission.verify(partial, tmp_path) == []
    assert sorted(store.load_runs(partial, tmp_path).seed.unique()) == [1, 3]
    assert main(["verify", "2d-flat-wa", "--out", str(tmp_path)]) == 1  # not partial: refused
    with pytest.raises(ValueError, match=r"required_seeds must be an integer in \[1, 4\], got 5"):
        dataclasses.replace(partial, required_seeds=5)


def _other_code(manifest):
    for record in manifest["seeds"].values():
        record["code"]["identity"] = "0" * 64


def _new_field(manifest):
    del manifest["config"]["agent"]["ties"]  # made before the configuration gained it


@pytest.mark.parametrize("damage, said", [
    (lambda m: m.update(experiment="other"), "field 'experiment' is 'other', not 'small'"),
    (lambda m: m["config"]["hedger"].update(alpha=0.5), "another configuration of small"),
    (_other_code, "seeds 0-2 made by other code"),
    (_new_field, "made before its configuration gained agent.ties = 'random'"),
])
def test_run_and_verify_refuse_a_cache_by_one_policy_in_the_same_words(cache, damage, said):
    out, _ = cache
    path = folder(out) / "manifest.json"
    manifest = json.loads(path.read_text())
    damage(manifest)
    path.write_text(json.dumps(manifest))
    before = path.read_bytes()
    [verified] = admission.verify(SMALL, out)
    with pytest.raises(disk.CacheError) as refused:
        rerun(out)
    assert str(refused.value) == verified and said in verified
    assert path.read_bytes() == before  # refused before anything was written
