"""Faults: damaged manifests, archives, --fresh and --drop-seeds, and what a repair keeps.

Each test damages a small cache as a careful tester would and checks that the runner and the
loaders say what is wrong, naming the file and the field, and that no row or file that verified
before is lost: what a repair cannot vouch for goes to ``NAME/quarantine/``, never away.
"""

import dataclasses
import errno
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
import pytest
from cases import small

from hrl.engine import admission, disk, machines, quarantines, runner, seedfiles, store, writer
from hrl.engine.cli import main
from hrl.engine.runner import Interrupted, run
from hrl.registry import get

SMALL = small(runs=3)


def folder(out: Path) -> Path:
    return out / SMALL.name


@pytest.fixture
def cache(tmp_path, sound_cache):
    """A sound cache of SMALL (3 seeds x 3 runs) under ``tmp_path/out``."""
    return sound_cache(SMALL, [0, 1, 2], tmp_path / "out")


def snapshot(out: Path) -> dict[str, bytes]:
    """Every file under the experiment's folder, quarantine excluded, by relative path."""
    base = folder(out)
    return {str(p.relative_to(base)): p.read_bytes() for p in sorted(base.rglob("*"))
            if p.is_file() and "quarantine" not in p.parts and p.name != ".lock"}


def everything_kept(before: dict[str, bytes], out: Path) -> None:
    """Every row line and seed file of ``before`` is in the folder or in its quarantine."""
    base = folder(out)
    text = "".join(p.read_text() for p in base.rglob("runs.csv"))
    for line in before["runs.csv"].decode().splitlines()[1:]:
        assert line in text, f"row lost: {line}"
    files = [p.read_bytes() for p in base.rglob("*.npz")]
    for name, data in before.items():
        if name.endswith(".npz"):
            assert data in files, f"{name} lost"


def test_a_run_with_nothing_to_do_changes_no_file(cache):
    before = snapshot(cache)
    stamps = {p: p.stat().st_mtime_ns for p in folder(cache).rglob("*") if p.is_file()}
    run(SMALL, [0, 1, 2], out=cache, progress=False)
    assert snapshot(cache) == before
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    assert not (folder(cache) / "quarantine").exists()


def _git(cwd, *args):
    subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True,
                   env={**os.environ, "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t",
                        "GIT_COMMITTER_NAME": "t", "GIT_COMMITTER_EMAIL": "t@t"})


def test_a_manifest_cut_in_half_is_rebuilt_from_the_commit_keeping_every_seed(tmp_path, capsys):
    repo = tmp_path / "repo"
    run(SMALL, [0, 1, 2], out=repo / "data", progress=False)
    _git(repo, "init", "-q")
    _git(repo, "add", ".")
    _git(repo, "commit", "-qm", "cache")
    out = repo / "data"
    before = snapshot(out)
    path = folder(out) / "manifest.json"
    text = path.read_text()
    path.write_text(text[: len(text) // 2])
    problems = admission.verify(SMALL, out)
    assert len(problems) == 1 and "manifest.json cannot be read as JSON" in problems[0]
    run(SMALL, [0], out=out, progress=False)
    err = capsys.readouterr().err
    assert "rebuilt from the last commit's manifest" in err and "quarantine" in err
    assert admission.verify(SMALL, out) == []
    assert snapshot(out)["runs.csv"] == before["runs.csv"]   # 3 seeds' rows, none lost
    # the rebuilt manifest is the committed one byte for byte, but for the time it was written
    # again (the same as the committed one's only within the same second)
    rebuilt, committed = snapshot(out)["manifest.json"], before["manifest.json"]
    now, then = (json.loads(m)["updated"] for m in (rebuilt, committed))
    assert now >= then
    assert rebuilt == committed.replace(f'"updated": "{then}"'.encode(),
                                        f'"updated": "{now}"'.encode())
    kept = list((folder(out) / "quarantine").rglob("manifest.json"))
    assert len(kept) == 1 and kept[0].read_text() == text[: len(text) // 2]


def test_a_damaged_manifest_outside_git_sets_everything_aside_and_deletes_nothing(cache, capsys):
    before = snapshot(cache)
    (folder(cache) / "manifest.json").write_text('{"seeds": {"0": \x01}')
    run(SMALL, [0], out=cache, progress=False)
    err = capsys.readouterr().err
    assert "no committed manifest to rebuild it from" in err and "nothing was deleted" in err
    everything_kept(before, cache)
    assert sorted(store.load_manifest(SMALL.name, cache)["seeds"]) == ["0"]
    why = next((folder(cache) / "quarantine").rglob("WHY.txt")).read_text()
    assert "manifest.json: damaged" in why and "seeds/001.npz" in why


@pytest.mark.parametrize("text, field", [
    ("[]", "holds an array, not an object of fields"),
    ('"x"', "holds a string, not an object of fields"),
    ('{"config": {}}', "has no field 'seeds'"),
    ('{"seeds": [], "config": {}}', "field 'seeds' is an array"),
    ('{"seeds": {}, "config": {}, "columns": "seed"}', "field 'columns' is a string"),
    ('{"seeds": {}, "config": {}, "columns": ["run", "seed"]}', "field 'columns' is"),
    ('{"seeds": {}, "config": {}, "certifications": [{"from": 1}]}',
     "field 'certifications', item 0"),
])
def test_a_manifest_of_the_wrong_shape_is_named_by_file_and_field(cache, capsys, text, field):
    before = snapshot(cache)
    path = folder(cache) / "manifest.json"
    path.write_text(text)
    problems = admission.verify(SMALL, cache)
    assert len(problems) == 1 and str(path) in problems[0] and field in problems[0]
    with pytest.raises(disk.CacheError, match="cannot be used"):
        store.load_runs(SMALL, cache)
    run(SMALL, [0, 1, 2], out=cache, progress=False)   # no traceback: set aside, run again
    assert field in capsys.readouterr().err
    everything_kept(before, cache)
    assert admission.verify(SMALL, cache) == []


def _edit_manifest(out, edit):
    path = folder(out) / "manifest.json"
    manifest = json.loads(path.read_text())
    edit(manifest)
    path.write_text(json.dumps(manifest))


def test_reordered_columns_are_refused_and_nothing_is_rewritten(cache):
    rows = store.load_runs(SMALL, cache)
    _edit_manifest(cache, lambda m: m["columns"].insert(2, m["columns"].pop()))
    before = snapshot(cache)
    problems = admission.verify(SMALL, cache)
    assert len(problems) == 1 and "field 'columns'" in problems[0] and "header" in problems[0]
    with pytest.raises(disk.CacheError, match="field 'columns'"):
        run(SMALL, [0, 1, 2], out=cache, progress=False)
    assert snapshot(cache) == before
    assert main(["verify", "2d-flat-wa", "--out", str(cache)]) == 1  # not there: refused too
    _edit_manifest(cache, lambda m: m.update(columns=list(rows.columns)))
    assert store.load_runs(SMALL, cache).steps.mean() == rows.steps.mean() > 0


def test_a_record_without_code_costs_that_seed_alone(cache, capsys):
    records = store.load_manifest(SMALL.name, cache)["seeds"]
    rows = store.load_runs(SMALL, cache)
    _edit_manifest(cache, lambda m: m["seeds"]["1"].pop("code"))
    problems = admission.verify(SMALL, cache)
    assert len(problems) == 1 and "seed 1: its field 'code'" in problems[0]
    assert "--fresh" not in problems[0]
    run(SMALL, [0, 1, 2], out=cache, progress=False)
    assert "seed 1 of small is damaged" in capsys.readouterr().err
    after = store.load_manifest(SMALL.name, cache)["seeds"]
    assert after["0"] == records["0"] and after["2"] == records["2"]   # untouched
    assert admission.verify(SMALL, cache) == []
    assert seedfiles.rows_equal(store.load_runs(SMALL, cache), rows)   # rerun exactly


def test_a_seed_key_that_is_no_number_is_named_and_set_aside(cache, capsys):
    _edit_manifest(cache, lambda m: m["seeds"].update(abc=m["seeds"]["0"]))
    problems = admission.verify(SMALL, cache)
    assert len(problems) == 1 and "its key 'abc' is not a seed number" in problems[0]
    run(SMALL, [0, 1, 2], out=cache, progress=False)
    said = capsys.readouterr().err
    assert "its key 'abc' is not a seed number (0 to 2147483647" in said
    assert "; its record is set aside" in said
    assert admission.verify(SMALL, cache) == []
    assert list((folder(cache) / "quarantine").rglob("manifest.json"))


def test_seeds_beyond_the_declared_ones_are_dropped_by_name(cache):
    run(SMALL, [3], out=cache, progress=False, beyond_declared=True)
    npz = disk.seed_path(folder(cache), 3).read_bytes()
    problems = admission.verify(SMALL, cache)
    assert len(problems) == 1 and "hrl run small --out" in problems[0]
    assert problems[0].endswith("--drop-seeds 3`")
    kept = {s: r for s, r in store.load_manifest(SMALL.name, cache)["seeds"].items() if s != "3"}
    run(SMALL, [], out=cache, progress=False, drop=[3])
    assert admission.verify(SMALL, cache) == []
    assert store.load_manifest(SMALL.name, cache)["seeds"] == kept
    assert [p.read_bytes() for p in (folder(cache) / "quarantine").rglob("003.npz")] == [npz]


def test_fresh_with_seeds_remakes_those_and_keeps_the_others(cache):
    records = store.load_manifest(SMALL.name, cache)["seeds"]
    rows = store.load_runs(SMALL, cache)
    run(SMALL, [0], out=cache, progress=False, fresh=True)
    after = store.load_manifest(SMALL.name, cache)["seeds"]
    assert after["1"] == records["1"] and after["2"] == records["2"]
    assert after["0"]["finished"] >= records["0"]["finished"]
    assert admission.verify(SMALL, cache) == []
    assert seedfiles.rows_equal(store.load_runs(SMALL, cache), rows)   # remade exactly
    assert len(list((folder(cache) / "quarantine").rglob("000.npz"))) == 1


def test_fresh_with_seeds_names_the_others_of_other_code_and_keeps_them(cache):
    _edit_manifest(cache, lambda m: m["seeds"]["2"]["code"].update(identity="0" * 64))
    before = snapshot(cache)
    with pytest.raises(disk.CacheError, match=r"seed 2 made by other code.*without --seeds"):
        run(SMALL, [0], out=cache, progress=False, fresh=True)
    assert snapshot(cache) == before
    run(SMALL, [0, 1, 2], out=cache, progress=False, fresh=True)   # all of them: set aside
    assert admission.verify(SMALL, cache) == []
    everything_kept(before, cache)


def test_archives_are_read_only_and_verified_against_their_own_manifests(tmp_path, monkeypatch):
    archive = tmp_path / "archive"
    run(SMALL, [0, 1, 2], out=archive, progress=False)
    _edit_manifest(archive, lambda m: m["config"].update(seeds=3))
    monkeypatch.setattr(quarantines, "ARCHIVES", (archive,))
    before = snapshot(archive)
    for fresh in (False, True):
        with pytest.raises(ValueError, match="an archive of earlier code's results, read-only"):
            run(SMALL, [0], out=archive, progress=False, fresh=fresh)
    assert snapshot(archive) == before
    assert admission.verify(SMALL, archive) == []
    assert len(store.load_runs(SMALL, archive)) == 9
    path = folder(archive) / "runs.csv"
    path.write_text("".join(path.read_text().splitlines(keepends=True)[:4]))  # seed 0 only
    problems = admission.verify(SMALL, archive)
    assert problems and all("--fresh" not in p and "README" in p for p in problems)
    with pytest.raises(disk.CacheError, match="not of the manifest's 0-2 alone"):
        store.load_runs(SMALL, archive)


def test_the_committed_archive_is_refused_by_the_command_line(capsys):
    def files():
        base = disk.PREVIOUS_CORE_DIR / "2d-flat-wa"
        return {p.name: p.read_bytes() for p in base.rglob("*") if p.is_file()}
    before = files()
    assert set(before) == {"manifest.json", "runs.csv"}
    assert main(["run", "2d-flat-wa", "--out", str(disk.PREVIOUS_CORE_DIR), "--fresh",
                 "--quiet"]) == 2
    assert "read-only to the runner" in capsys.readouterr().err
    assert files() == before
    assert main(["recertify", "2d-flat-wa", "--out", str(disk.PREVIOUS_CORE_DIR)]) == 2
    assert "it is not recertified" in capsys.readouterr().err
    assert files() == before
    assert main(["verify", "2d-flat-wa", "--out", str(disk.PREVIOUS_CORE_DIR)]) == 0
    assert "an archive of earlier code" in capsys.readouterr().out


def test_fix_commands_are_quoted_for_the_shell(tmp_path):
    out = tmp_path / "with space"
    problems = admission.verify(SMALL, out)
    assert f"`hrl run small --out '{out}'`" in problems[0]


def test_a_full_disk_names_the_file(tmp_path, capsys, monkeypatch):
    def full(path):
        raise OSError(errno.ENOSPC, "No space left on device")
    target = tmp_path / "runs.csv"
    target.write_text("kept")
    with pytest.raises(OSError) as caught:
        disk.atomic_write(target, full)
    assert caught.value.filename == str(target) and caught.value.errno == errno.ENOSPC
    assert target.read_text() == "kept" and list(tmp_path.iterdir()) == [target]

    def refuse(*args, **kwargs):
        disk.atomic_write(target, full)
    monkeypatch.setattr("hrl.engine.cli.run", refuse)
    assert main(["run", "2d-flat-wa", "--seeds", "0", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"{target}: No space left on device" in err and len(err.splitlines()) == 1


def test_ctrl_c_during_start_up_is_one_line(capsys, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr("hrl.engine.cli.run", interrupted)
    assert main(["run", "2d-flat-wa", "--seeds", "0", "--quiet"]) == 130
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "nothing changed" in err


def test_a_signal_during_the_last_write_counts_that_seed_as_kept(tmp_path, monkeypatch):
    add = writer.Writer.add

    def add_then_signal(self, seed, *rest):
        os.kill(os.getpid(), signal.SIGTERM)  # arrives while the seed is being written
        add(self, seed, *rest)
    monkeypatch.setattr(writer.Writer, "add", add_then_signal)
    with pytest.raises(Interrupted) as caught:
        run(SMALL, [0, 1], out=tmp_path, progress=False)
    assert caught.value.kept == [0] and caught.value.todo == [1]
    assert sorted(store.load_manifest(SMALL.name, tmp_path)["seeds"]) == ["0"]


def test_seeds_made_on_another_processor_keep_their_own(cache, monkeypatch):
    def made_elsewhere(m):  # as manifests were before seeds recorded their processor
        m["machine"].update(cpu="Another CPU")
        for record in m["seeds"].values():
            record.pop("cpu")
    _edit_manifest(cache, made_elsewhere)
    monkeypatch.setattr(machines, "machine", lambda: {"cpu": "This CPU", "cores": 2})
    run(SMALL, [3], out=cache, progress=False, beyond_declared=True)
    seeds = store.load_manifest(SMALL.name, cache)["seeds"]
    assert {s: r["cpu"] for s, r in seeds.items()} == {
        "0": "Another CPU", "1": "Another CPU", "2": "Another CPU", "3": "This CPU"}


def test_rows_not_vouched_for_are_set_aside_not_deleted(cache):
    before = snapshot(cache)
    _edit_manifest(cache, lambda m: m["seeds"].pop("1"))
    run(SMALL, [0, 2], out=cache, progress=False)
    everything_kept(before, cache)
    assert sorted(pd.read_csv(folder(cache) / "runs.csv").seed.unique()) == [0, 2]


def _children(pid):
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def test_sigterm_ends_a_run_promptly_after_a_worker_was_killed(tmp_path):
    # Four seeds: the workers are killed and signalled before the first of them can finish.
    cmd = [sys.executable, "-m", "hrl.engine.cli", "run", "2d-flat-wa", "--seeds", "0-3",
           "--jobs", "2", "--quiet", "--out", str(tmp_path)]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and len(_children(proc.pid)) < 2:
        time.sleep(0.1)
    first = _children(proc.pid)
    assert len(first) == 2, "no workers started"
    os.kill(first[0], signal.SIGKILL)   # as the out-of-memory killer does
    while time.time() < deadline and not (set(_children(proc.pid)) - set(first)):
        time.sleep(0.1)
    assert set(_children(proc.pid)) - set(first), "the dead worker was not replaced"
    proc.send_signal(signal.SIGTERM)
    start = time.monotonic()
    _, err = proc.communicate(timeout=30)
    assert time.monotonic() - start < 10 and proc.returncode == 143, err
    assert "died (exit status -9); running it again" in err and "interrupted by SIGTERM" in err
    assert "Traceback" not in err
    assert main(["run", "2d-flat-wa", "--seeds", "0-3", "--jobs", "2", "--quiet",
                 "--out", str(tmp_path)]) == 0
    problems = admission.verify(get("2d-flat-wa"), tmp_path)   # seeds 0-3 whole, the rest not run
    assert len(problems) == 1 and "seeds 4-29 are not finished" in problems[0]


@pytest.mark.parametrize("text, said", [
    ('{"seeds": {}, "seeds": {}, "config": {}}', "the key 'seeds' appears twice in one object"),
    ('{"seeds": {}, "config": {"n": 1' + "0" * 5000 + '}}', "a number of 5001 characters"),
    ("[" * 100_000 + "]" * 100_000, "nested deeper than it can be read"),
    ('{"seeds": {}, "config": {"h": NaN}}', "it holds NaN, which JSON does not have"),
    ('{"seeds": {}, "config": {"h": -Infinity}}', "it holds -Infinity, which JSON does not"),
])
def test_json_that_would_be_read_silently_or_crash_is_refused_by_name(cache, capsys, text, said):
    before = snapshot(cache)
    path = folder(cache) / "manifest.json"
    path.write_text(text)
    problems = admission.verify(SMALL, cache)
    assert len(problems) == 1 and problems[0].startswith(f"{path} cannot be read as JSON")
    assert said in problems[0]
    run(SMALL, [0, 1, 2], out=cache, progress=False)   # set aside, not deleted; run again
    assert said in capsys.readouterr().err
    everything_kept(before, cache)
    assert admission.verify(SMALL, cache) == []


@pytest.mark.parametrize("key", ["00", "²", "١", "2147483648", " 1"])
def test_a_seed_key_in_other_digits_or_out_of_range_is_named_and_set_aside(cache, capsys, key):
    _edit_manifest(cache, lambda m: m["seeds"].update({key: m["seeds"]["0"]}))
    problems = admission.verify(SMALL, cache)
    assert len(problems) == 1 and f"its key {key!r} is not a seed number (0 to 2147483647" \
        in problems[0]
    run(SMALL, [0, 1, 2], out=cache, progress=False)
    assert f"its key {key!r} is not a seed number" in capsys.readouterr().err
    assert admission.verify(SMALL, cache) == []


@pytest.mark.parametrize("field", ['"1\f2"', '"a\nb"', '"x""y"'])
def test_rows_with_control_characters_or_quotes_are_set_aside_as_not_whole(cache, field):
    path = folder(cache) / "runs.csv"
    lines = path.read_text().splitlines(keepends=True)
    parts = lines[2].split(",")
    parts[2] = field
    lines[2] = ",".join(parts)
    path.write_text("".join(lines))
    problems = admission.verify(SMALL, cache)
    assert any("lines are not whole rows" in p for p in problems), problems
    run(SMALL, [0, 1, 2], out=cache, progress=False)
    assert admission.verify(SMALL, cache) == []


def test_seeds_are_bounded_where_they_are_read():
    assert runner.parse_seeds("2147483647") == [2147483647]
    for text in ("2147483648", "1" * 24, "١", "0-99999999999"):
        with pytest.raises(ValueError, match="use non-negative integers"):
            runner.parse_seeds(text)


@pytest.mark.parametrize("value, said", [
    ("", "HRL_DATA_DIR is set but empty"),
    ("relative/data", "HRL_DATA_DIR is 'relative/data', a relative path"),
    ("/etc/hostname", "HRL_DATA_DIR is /etc/hostname, which is not a folder"),
    ("dangling", None),                      # a symbolic link to a folder that is not there
])
def test_an_unusable_data_folder_is_refused_in_one_line(value, said):
    if value == "dangling":
        value = os.path.join(tempfile.mkdtemp(), "link")
        os.symlink(os.path.join(os.path.dirname(value), "missing"), value)
        said = f"HRL_DATA_DIR is {value}, a symbolic link to "
    done = subprocess.run([sys.executable, "-m", "hrl.engine.cli", "verify", "2d-flat-wa"],
                          env={**os.environ, "HRL_DATA_DIR": value}, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.startswith(f"hrl: error: {said}")
    assert len(done.stderr.splitlines()) == 1 and not done.stdout


def test_verify_over_everything_names_a_stray_folder_and_goes_on(tmp_path, capsys):
    run(SMALL, [0], out=tmp_path, progress=False)
    stray = tmp_path / "2d-flat-wa+nosuchfield=1"
    stray.mkdir()
    (stray / "manifest.json").write_text("{}")
    assert main(["verify", "--out", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "FAIL  2d-flat-wa+nosuchfield=1" in out
    assert "FAIL  2d-flat-wa\n" in out          # the others verified (here: not cached)


def test_rows_missing_are_said_in_one_line_with_the_fix(cache):
    (folder(cache) / "runs.csv").unlink()
    problems = admission.verify(SMALL, cache)
    assert len(problems) == 1 and "runs.csv is missing, so none of the 3 seeds" in problems[0]
    assert "restore it from a copy, or the runner" in problems[0]   # not a git checkout here
    inside = disk.DATA_DIR / "2d-flat-wa" / "runs.csv"                # but in the repository
    assert disk.restore_hint(inside) == f"restore it (`git checkout -- {inside}`, or from a copy)"
    with pytest.raises(disk.CacheError, match="runs.csv is missing") as refused:
        store.load_runs(SMALL, cache)
    assert len(str(refused.value).splitlines()) == 2      # the heading and the one problem


def test_a_second_sweep_over_a_cached_point_changes_no_file(tmp_path):
    run(SMALL, [0], out=tmp_path, progress=False, labels={"sweep": "small:h"})
    path = folder(tmp_path) / "manifest.json"
    before = path.read_bytes()
    run(SMALL, [0], out=tmp_path, progress=False, labels={"sweep": "small:h,k_max"})
    run(SMALL, [0], out=tmp_path, progress=False)
    assert path.read_bytes() == before
    assert store.load_manifest("small", tmp_path)["sweep"] == "small:h"


def test_a_sweep_over_a_point_made_without_one_changes_no_file(tmp_path):
    run(SMALL, [0], out=tmp_path, progress=False)
    path = folder(tmp_path) / "manifest.json"
    before = path.read_bytes()
    run(SMALL, [0], out=tmp_path, progress=False, labels={"sweep": "small:h"})
    assert path.read_bytes() == before and "sweep" not in store.load_manifest("small", tmp_path)


def test_a_configuration_no_manifest_could_hold_is_refused_before_anything_runs(tmp_path):
    huge = dataclasses.replace(SMALL, runs=10**40)
    with pytest.raises(ValueError, match=r"small: its configuration cannot be recorded in a "
                                         r"manifest: a number of 41 characters \(1000000000"):
        run(huge, [0], out=tmp_path, progress=False)
    assert not (tmp_path / "small").exists()
    assert disk.config_problem(SMALL.config()) is None


def test_an_out_folder_that_is_a_dangling_link_is_refused_naming_it(tmp_path):
    link = tmp_path / "link"
    link.symlink_to(tmp_path / "missing")
    with pytest.raises(ValueError, match=rf"--out {link} is a symbolic link to .*missing, "
                                         "which does not exist: make that folder"):
        run(SMALL, [0], out=link, progress=False)
    assert not (tmp_path / "missing").exists()


def test_a_byte_order_mark_in_the_rows_is_shown_not_printed_alike(cache):
    path = folder(cache) / "runs.csv"
    path.write_bytes("\ufeff".encode() + path.read_bytes())
    [problem] = admission.verify(SMALL, cache)
    assert "is not the header of runs.csv ('\\ufeffseed,run," in problem
    assert "which holds characters that do not print" in problem


@pytest.mark.parametrize("key", ["abc", "1e3", "²"])
def test_a_seed_key_that_int_cannot_read_does_not_stop_the_command_line(tmp_path, capsys, key):
    command = ["run", "2d-flat-wa", "--set", "runs=2", "--seeds", "0-1", "--out",
               str(tmp_path), "--quiet"]
    assert main(command) == 0
    path = tmp_path / "2d-flat-wa+runs=2" / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["seeds"][key] = manifest["seeds"].pop("1")
    path.write_text(json.dumps(manifest))
    assert main(command) == 0
    assert f"its key {key!r} is not a seed number" in capsys.readouterr().err
    assert sorted(json.loads(path.read_text())["seeds"]) == ["0", "1"]


def test_only_the_stores_own_temporary_files_are_removed(cache, capsys):
    base = folder(cache)
    notes, ours = base / ".notes.tmp", base / "seeds" / ".001.npz.abcd_123.tmp"
    notes.write_text("a user's notes")
    ours.write_bytes(b"half a seed file")
    run(SMALL, [0, 1, 2], out=cache, progress=False)
    assert notes.read_text() == "a user's notes" and not ours.exists()


@pytest.mark.parametrize("damage", ["one column", "extra leading field", "line separator"])
def test_rows_that_verify_would_misread_are_not_vouched_for(cache, damage):
    path = folder(cache) / "runs.csv"
    lines = path.read_text().splitlines(keepends=True)
    if damage == "one column":
        text = "seed\n" + "0\n" * 6
    elif damage == "extra leading field":
        text = lines[0] + "".join("JUNK," + line for line in lines[1:])
    else:
        text = "".join(lines).replace(",False,", ",Fa\u2028lse,", 1).replace(
            ",True,", ",Tr\u2028ue,", 1)
    path.write_text(text)
    problems = admission.verify(SMALL, cache)
    if damage == "one column":   # the header changed: refused, nothing tells which is right
        assert "is not the header of runs.csv (seed)" in problems[0]   # and no IndexError
        return
    assert any("lines are not whole rows" in p for p in problems), problems
    run(SMALL, [0, 1, 2], out=cache, progress=False)
    assert admission.verify(SMALL, cache) == []


def test_an_unreadable_rows_file_is_kept_not_replaced(cache):
    path = folder(cache) / "runs.csv"
    path.write_bytes(path.read_bytes()[:200] + b"\xff" + path.read_bytes()[201:])
    run(SMALL, [0, 1, 2], out=cache, progress=False)
    kept = list((folder(cache) / "quarantine").glob("*/runs.csv"))
    assert len(kept) == 1 and b"\xff" in kept[0].read_bytes()
    assert admission.verify(SMALL, cache) == []


@pytest.mark.parametrize("edit, said", [
    (lambda m: m["certifications"].append({"from": "a" * 64, "to": "b" * 64, "date": 5}),
     "field 'certifications', item 0, is not an object leading from one code identity"),
    (lambda m: m["certifications"].append({"from": "a" * 64, "to": "b" * 64, "seeds": 3}),
     "field 'certifications', item 0, is not an object leading from one code identity"),
    (lambda m: m["seeds"]["0"].update(cpu={"m": 1}), "seed 0: its field 'cpu' is not of its"),
    (lambda m: m["seeds"]["0"].update(wall_seconds="abc"),
     "seed 0: its field 'wall_seconds' is 'abc', not of its type"),
])
def test_fields_read_elsewhere_are_in_the_schema_too(cache, edit, said):
    _edit_manifest(cache, lambda m: (m.setdefault("certifications", []), edit(m)))
    problems = admission.verify(SMALL, cache)
    assert len(problems) == 1 and said in problems[0]
    run(SMALL, [0, 1, 2], out=cache, progress=False)    # repaired, no traceback
    assert admission.verify(SMALL, cache) == []


def test_the_store_never_writes_json_it_would_refuse(tmp_path):
    with pytest.raises(ValueError, match="not-a-number or infinity"):
        disk.write_json(tmp_path / "m.json", {"h": float("inf")})
    assert not (tmp_path / "m.json").exists()


@pytest.mark.parametrize("form", ["CRLF line ends", "every field quoted", "seeds reordered"])
def test_rows_in_another_form_are_said_and_rewritten_with_their_values(cache, form):
    """A checkout that changed line ends, a tool that quoted every field: same values, so no seed
    is run again, but verify does not call the file as the runner wrote it, and the runner
    writes it back so (the file as it was kept)."""
    path = folder(cache) / "runs.csv"
    written = path.read_text()
    header, *rows = written.splitlines(keepends=True)
    if form == "CRLF line ends":
        text = written.replace("\n", "\r\n")
    elif form == "every field quoted":
        text = "".join(",".join(f'"{f}"' for f in line.rstrip("\n").split(",")) + "\n"
                       for line in [header, *rows])
    else:
        text = header + "".join(sorted(rows, key=lambda line: -int(line.split(",")[0])))
    path.write_bytes(text.encode())
    problems = admission.verify(SMALL, cache)
    assert len(problems) == 1 and "not as the runner writes them" in problems[0], problems
    seeds = {s: r["finished"] for s, r in store.load_manifest(SMALL.name, cache)["seeds"].items()}
    run(SMALL, [0, 1, 2], out=cache, progress=False)
    assert path.read_text() == written and admission.verify(SMALL, cache) == []
    assert {s: r["finished"] for s, r in
            store.load_manifest(SMALL.name, cache)["seeds"].items()} == seeds   # none rerun
    assert [p.read_bytes() for p in folder(cache).glob("quarantine/*/runs.csv")] == [
        text.encode()]


def test_a_damaged_seed_beyond_the_declared_ones_is_set_aside_not_run(cache, capsys):
    _edit_manifest(cache, lambda m: m["seeds"].update({"7": dict(m["seeds"]["0"])}))
    problems = admission.verify(SMALL, cache)
    assert any("seed 7: runs.csv holds 0 of its 3 runs; the runner sets it aside" in p
               for p in problems), problems
    run(SMALL, [0, 1, 2], out=cache, progress=False)
    assert "not run again, as it lies beyond the declared 0-2" in capsys.readouterr().err
    assert admission.verify(SMALL, cache) == []
    assert not disk.seed_path(folder(cache), 7).exists()


def test_a_stray_seed_file_is_named_by_verify_and_set_aside_by_the_runner(cache):
    stray = folder(cache) / "seeds" / "007.npz"
    stray.write_bytes((folder(cache) / "seeds" / "001.npz").read_bytes())
    problems = admission.verify(SMALL, cache)
    assert len(problems) == 1 and problems[0].startswith(f"{stray}: no record of manifest.json "
                                                         "vouches for it; the runner sets it aside")
    run(SMALL, [0, 1, 2], out=cache, progress=False)
    assert not stray.exists() and admission.verify(SMALL, cache) == []
    assert any(p.name.startswith("007") for p in (folder(cache) / "quarantine").rglob("*.npz"))


def test_a_record_whose_count_of_runs_is_not_the_experiments_is_run_again(cache, capsys):
    _edit_manifest(cache, lambda m: m["seeds"]["1"].update(runs=2))
    problems = admission.verify(SMALL, cache)
    assert problems == [f"{folder(cache)}: seed 1: manifest.json records 2 runs for it, not the 3 "
                        "each seed of the experiment has; the runner runs it again: "
                        f"`hrl run small --out {cache}`"]
    run(SMALL, [0, 1, 2], out=cache, progress=False)
    assert admission.verify(SMALL, cache) == []
    assert "seed 1 of small is damaged (manifest.json records 2 runs" in capsys.readouterr().err
