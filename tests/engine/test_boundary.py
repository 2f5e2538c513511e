"""The experiment's folder as a boundary: hostile entries in a cache from someone else's clone.

Each test puts a link or a special file where the store expects its own files, with a canary
outside the folder, and checks that the loaders name the entry, that the runner sets aside (as
the entry itself, unopened) what it can and refuses what it cannot, and that the canary comes
through unchanged: nothing outside the experiment's folder is written, moved or deleted, and
nothing but a regular file is opened.
"""

import os
import re
import signal
from pathlib import Path

import numpy as np
import pytest
from cases import small

from hrl.engine import admission, disk, manifests, quarantines, seedfiles, store
from hrl.engine.runner import run

SMALL = small(runs=3)


@pytest.fixture
def cache(tmp_path, sound_cache):
    """A sound cache of SMALL under ``tmp_path/out``, and a canary folder outside it."""
    out = sound_cache(SMALL, [0, 1, 2], tmp_path / "out")
    canary = tmp_path / "outside"
    canary.mkdir()
    (canary / "000.npz").write_bytes(b"a user's file")
    (canary / ".000.npz.abc.tmp").write_bytes(b"another user's file")
    return out, canary


def contents(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture
def prompt():
    """Fails a call that would block (a named pipe opened for reading) instead of hanging."""
    def expire(*_):
        raise TimeoutError("the store blocked")
    old = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, 60)
    yield
    signal.setitimer(signal.ITIMER_REAL, 0)
    signal.signal(signal.SIGALRM, old)


def named(problems: list[str], path: Path, kind: str) -> bool:
    return any(p.startswith(f"{path} is {kind}") for p in problems)


def test_seeds_linked_outside_are_set_aside_as_a_link_and_the_outside_kept(cache):
    out, canary = cache
    base = out / SMALL.name
    before = contents(canary)
    (base / "seeds").rename(base / "seeds-real")
    (base / "seeds").symlink_to(canary)
    assert named(admission.verify(SMALL, out), base / "seeds", f"a symbolic link (to {canary})")
    with pytest.raises(disk.CacheError, match="symbolic link"):
        store.load_seed(SMALL, 0, out)
    run(SMALL, [0, 1, 2], out=out, progress=False)
    assert contents(canary) == before
    kept = list((base / "quarantine").glob("*/seeds"))
    assert len(kept) == 1 and kept[0].is_symlink()      # the link itself, moved
    assert admission.verify(SMALL, out) == []                # its seeds run again


def test_a_quarantine_linked_outside_is_refused_before_anything_is_written(cache):
    out, canary = cache
    base = out / SMALL.name
    disk.seed_path(base, 1).write_bytes(b"damaged")     # a repair would set it aside
    (base / "quarantine").symlink_to(canary)
    before, inside = contents(canary), contents(base / "seeds")
    problems = admission.verify(SMALL, out)
    assert named(problems, base / "quarantine", "a symbolic link")
    assert "move it away yourself" in problems[0]
    with pytest.raises(disk.CacheError, match=r"quarantine is a symbolic link .* move it away"):
        run(SMALL, [0, 1, 2], out=out, progress=False)
    assert contents(canary) == before and contents(base / "seeds") == inside


def test_a_lock_linked_outside_is_refused_and_its_target_never_made(cache):
    out, canary = cache
    base = out / SMALL.name
    (base / ".lock").unlink()
    (base / ".lock").symlink_to(canary / "made-by-the-lock")
    with pytest.raises(disk.CacheError, match=r"\.lock is a symbolic link"):
        run(SMALL, [0, 1, 2], out=out, progress=False)
    with pytest.raises(disk.CacheError, match=r"\.lock is a symbolic link"):
        with disk.exclusive(base):
            pass
    assert not (canary / "made-by-the-lock").exists()


def test_an_experiment_folder_linked_elsewhere_is_refused(cache, tmp_path):
    out, canary = cache
    (out / SMALL.name).rename(tmp_path / "moved")
    (out / SMALL.name).symlink_to(tmp_path / "moved")
    before = {p: p.read_bytes() for p in (tmp_path / "moved").rglob("*") if p.is_file()}
    assert named(admission.verify(SMALL, out), out / SMALL.name, "a symbolic link")
    with pytest.raises(disk.CacheError, match="small is a symbolic link"):
        run(SMALL, [0, 1, 2], out=out, progress=False, fresh=True)
    assert {p: p.read_bytes() for p in (tmp_path / "moved").rglob("*") if p.is_file()} == before


@pytest.mark.parametrize("make, kind", [
    (lambda p: os.mkfifo(p), "a named pipe"),
    (lambda p: p.symlink_to("/dev/zero"), "a symbolic link (to /dev/zero)"),
    (lambda p: p.mkdir(), "a folder"),
])
def test_a_seed_file_that_is_no_regular_file_is_named_unopened_and_run_again(cache, prompt,
                                                                               make, kind):
    out, _ = cache
    path = disk.seed_path(out / SMALL.name, 2)
    path.unlink()
    make(path)
    problems = admission.verify(SMALL, out)
    assert named(problems, path, kind) and "the runner sets it aside" in problems[0]
    with pytest.raises(disk.CacheError, match=kind.split(" (")[0]):
        store.load_seed(SMALL, 2, out)
    run(SMALL, [0, 1, 2], out=out, progress=False)
    assert admission.verify(SMALL, out) == []
    assert len(list((out / SMALL.name / "quarantine").glob("*/seeds/002.npz"))) == 1


def test_a_manifest_or_rows_linked_outside_are_set_aside_and_the_outside_kept(cache):
    out, canary = cache
    base = out / SMALL.name
    for name in ("manifest.json", "runs.csv"):
        (base / name).rename(canary / name)
        (base / name).symlink_to(canary / name)
    before = contents(canary)
    problems = admission.verify(SMALL, out)
    assert named(problems, base / "manifest.json", "a symbolic link")
    assert named(problems, base / "runs.csv", "a symbolic link")
    with pytest.raises(disk.CacheError):
        store.load_runs(SMALL, out)
    run(SMALL, [0, 1, 2], out=out, progress=False)
    assert contents(canary) == before
    assert admission.verify(SMALL, out) == []


def test_rows_that_are_a_named_pipe_do_not_block_the_loaders(cache, prompt):
    out, _ = cache
    path = out / SMALL.name / "runs.csv"
    path.unlink()
    os.mkfifo(path)
    assert named(admission.verify(SMALL, out), path, "a named pipe")
    run(SMALL, [0, 1, 2], out=out, progress=False)
    assert admission.verify(SMALL, out) == []


def test_a_seed_file_past_its_recorded_size_is_refused_unread(cache):
    out, _ = cache
    path = disk.seed_path(out / SMALL.name, 0)
    record = store.load_manifest(SMALL.name, out)["seeds"]["0"]
    assert record["npz_bytes"] == path.stat().st_size
    with open(path, "ab") as f:
        f.truncate(path.stat().st_size + 2**30)           # a sparse gigabyte more
    problem = seedfiles.seed_file_problem(out / SMALL.name, 0, record)
    assert problem == (f"seeds/000.npz is damaged ({record['npz_bytes'] + 2**30} bytes, not the "
                       f"{record['npz_bytes']} the manifest records; it was not read)")


def _zip(path: Path, members: dict[str, bytes], method=None) -> None:
    import zipfile
    with zipfile.ZipFile(path, "w", method or zipfile.ZIP_STORED) as z:
        for name, data in members.items():
            z.writestr(name, data)


def _npy_header(shape) -> bytes:
    import io
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False,
                                               "shape": shape})
    return buf.getvalue()


def _object_array(path):
    with open(path, "wb") as f:
        np.savez(f, trap=np.array([{"a": 1}], dtype=object))


def _zip_bomb(path):   # 2 GiB of zeros in about 2 MB
    """A deflated member that unpacks to 2 GiB of zeros, its sizes and CRC true.

    Deflating the 2 GiB would take 20 s: one MiB of zeros is deflated instead, ending in a full
    flush (which starts the next block afresh), and that block is repeated 2048 times.
    """
    import struct
    import zipfile
    import zlib

    mib, count, name = bytes(2**20), 2**11, b"huge.npy"
    deflate = zlib.compressobj(9, zlib.DEFLATED, -15)
    block = deflate.compress(mib) + deflate.flush(zlib.Z_FULL_FLUSH)
    data = block * count + deflate.flush()
    crc = 0
    for _ in range(count):
        crc = zlib.crc32(mib, crc)
    # version 2.0, no flags, deflated, 1980-01-01, CRC, sizes
    fields = struct.pack("<HHHHHIII", 20, 0, zipfile.ZIP_DEFLATED, 0, 0x21, crc, len(data),
                         count * len(mib))
    local = b"PK\x03\x04" + fields + struct.pack("<HH", len(name), 0) + name
    central = (b"PK\x01\x02" + struct.pack("<H", 20) + fields
               + struct.pack("<HHHHHII", len(name), 0, 0, 0, 0, 0, 0) + name)
    end = b"PK\x05\x06" + struct.pack("<HHHHIIH", 0, 0, 1, 1, len(central),
                                       len(local) + len(data), 0)
    path.write_bytes(local + data + central + end)


def _lying_header(path):   # a header that promises 800 GB in a member of a few bytes
    _zip(path, {"big.npy": _npy_header((10**11,)) + b"\0" * 80})


def _not_an_array(path):
    _zip(path, {"notes.txt": b"hello"})


def _forged_subgoals(path):   # text where the derived table wants numbers
    with open(path, "wb") as f:
        np.savez(f, subgoals=np.array([["a", "b"]]), subgoals_columns=np.array(["x"]))


def _patched(path, local_at: int, central_at: int, value: bytes):
    """A stored archive of one array with bytes of its local and central headers replaced."""
    import io
    buf = io.BytesIO()
    np.save(buf, np.zeros(3))
    _zip(path, {"a.npy": buf.getvalue()})
    data = bytearray(path.read_bytes())
    for start, at in ((data.find(b"PK\x03\x04"), local_at), (data.find(b"PK\x01\x02"), central_at)):
        data[start + at:start + at + len(value)] = value
    path.write_bytes(bytes(data))


def _encrypted(path):          # the flag that says "encrypted", which zipfile refuses to read
    _patched(path, 6, 8, b"\x01\x00")


def _other_compression(path):  # compression method 6 (implode), which zipfile cannot read
    _patched(path, 8, 10, b"\x06\x00")


def _negative_shape(path):
    _zip(path, {"z.npy": _npy_header((-1, 8)) + b"\0" * 64})


def _items_of_no_bytes(path):  # a trillion items of 0 bytes each fit in no bytes at all
    import io
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "|V0", "fortran_order": False,
                                               "shape": (2**40,)})
    _zip(path, {"v.npy": buf.getvalue()})


def _twice(path):
    import io
    buf = io.BytesIO()
    np.save(buf, np.zeros(3))
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")       # zipfile warns of the duplicate name
        _zip(path, {"a.npy": buf.getvalue()})
        import zipfile
        with zipfile.ZipFile(path, "a") as z:
            z.writestr("a.npy", buf.getvalue())


@pytest.mark.parametrize("make, said", [
    (_encrypted, "seeds/001.npz holds a.npy encrypted or compressed otherwise than the store "
                 "writes"),
    (_other_compression, "seeds/001.npz holds a.npy encrypted or compressed otherwise"),
    (_negative_shape, "seeds/001.npz holds z.npy, whose header promises an array of shape "
                      "(-1, 8), not what its"),
    (_items_of_no_bytes, "seeds/001.npz holds v.npy, whose header promises an array of shape "
                         "(1099511627776,), not what its"),
    (_twice, "seeds/001.npz holds a.npy twice"),
    (_object_array, "seeds/001.npz holds an object array (trap.npy), which loading would "
                    "unpickle"),
    (_zip_bomb, "seeds/001.npz would unpack to 2147483648 bytes, more than the 1073741824"),
    (_lying_header, "seeds/001.npz holds big.npy, whose header promises an array of shape "
                    "(100000000000,), not what its 208 bytes can hold"),
    (_not_an_array, "seeds/001.npz holds 'notes.txt', which is no array (.npy)"),
    (_forged_subgoals, "seeds/001.npz holds a 'subgoals' that is no table of finite numbers"),
])
def test_a_seed_file_that_is_not_plain_bounded_arrays_is_named_and_run_again(cache, make, said):
    """Its checksum holds (the manifest was forged too): its contents are refused unread."""
    out, _ = cache
    base = out / SMALL.name
    path = disk.seed_path(base, 1)
    make(path)
    manifest = store.load_manifest(SMALL.name, out)
    manifest["seeds"]["1"].update(npz_sha256=disk.sha256_file(path),
                                  npz_bytes=path.stat().st_size)
    disk.write_json(base / "manifest.json", manifest)
    problems = admission.verify(SMALL, out)
    assert len(problems) == 1 and said in problems[0], problems
    with pytest.raises(disk.CacheError, match=re.escape(said)):
        store.load_seed(SMALL, 1, out)
    run(SMALL, [0, 1, 2], out=out, progress=False)
    assert admission.verify(SMALL, out) == []
    assert set(store.load_seed(SMALL, 1, out)) == set(store.load_seed(SMALL, 0, out))
    assert list((base / "quarantine").glob("*/seeds/001.npz"))     # set aside, not deleted


def test_a_seed_file_name_that_is_no_utf8_is_set_aside_and_said(cache, capsys):
    out, _ = cache
    base = out / SMALL.name
    odd = base / "seeds" / os.fsdecode(b"\xff\xfe.npz")
    odd.write_bytes(b"someone's file")
    run(SMALL, [0, 1, 2], out=out, progress=False)
    kept = [p for p in (base / "quarantine").glob("*/seeds/*") if p.name == odd.name]
    assert len(kept) == 1 and kept[0].read_bytes() == b"someone's file"
    why = next((base / "quarantine").glob("*/WHY.txt")).read_text()
    assert "seeds/\\xff\\xfe.npz: no record of the manifest vouches for it" in why
    assert admission.verify(SMALL, out) == []


def test_a_named_pipe_is_never_opened(cache):
    """A writer blocked on a pipe is released when anything opens it for reading: it must stay
    blocked while the store reads the pipe's name."""
    import threading
    out, _ = cache
    pipe = out / SMALL.name / "manifest.json"
    pipe.unlink()
    os.mkfifo(pipe)
    writer = threading.Thread(target=lambda: open(pipe, "w").close(), daemon=True)
    writer.start()
    with pytest.raises(disk.CacheError, match="is a named pipe"):
        disk.read_text(pipe)
    assert any("is a named pipe" in p for p in admission.verify(SMALL, out))
    writer.join(0.5)
    assert writer.is_alive()                  # never opened
    open(pipe).close()                   # release it
    writer.join(5)


def test_a_dangling_link_in_the_quarantine_does_not_block_a_repair(cache, monkeypatch):
    out, canary = cache
    base = out / SMALL.name
    stamp = "20300101T000000"
    (base / "quarantine").mkdir(exist_ok=True)
    os.symlink(canary / "missing", base / "quarantine" / stamp)
    import datetime as dt
    real = dt.datetime

    class Frozen(real):
        @classmethod
        def now(cls, tz=None):
            return real(2030, 1, 1, tzinfo=tz)
    monkeypatch.setattr(quarantines, "datetime", Frozen)
    disk.seed_path(base, 2).write_bytes(b"damaged")
    run(SMALL, [0, 1, 2], out=out, progress=False)
    assert admission.verify(SMALL, out) == []
    assert os.path.islink(base / "quarantine" / stamp) and not (canary / "missing").exists()
    assert (base / "quarantine" / f"{stamp}-1" / "seeds" / "002.npz").read_bytes() == b"damaged"


def test_permissions_are_said_as_such_and_nothing_is_set_aside(cache, monkeypatch):
    out, _ = cache
    base = out / SMALL.name
    real_open = os.open

    def refuse(path, *args, **kwargs):
        if str(path) == str(base / "manifest.json"):
            raise PermissionError(13, "Permission denied")
        return real_open(path, *args, **kwargs)
    monkeypatch.setattr(disk.os, "open", refuse)
    problems = admission.verify(SMALL, out)
    assert len(problems) == 1 and "give yourself read access" in problems[0], problems
    with pytest.raises(disk.Unreadable, match="give yourself read access"):
        run(SMALL, [0, 1, 2], out=out, progress=False)
    assert not (base / "quarantine").exists()


def test_an_unreadable_seeds_folder_is_named_not_a_stop(cache, monkeypatch):
    out, _ = cache
    seeds = out / SMALL.name / "seeds"
    real = Path.iterdir

    def refuse(self):
        if self == seeds:
            raise PermissionError(13, "Permission denied")
        return real(self)
    monkeypatch.setattr(Path, "iterdir", refuse)
    assert quarantines.strange_entries(out / SMALL.name) == {
        seeds: "unreadable (Permission denied)"}


def test_the_committed_manifest_is_read_as_strictly_as_the_working_one(tmp_path):
    import subprocess
    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    path = tmp_path / "manifest.json"
    for text in ("[" * 100_000 + "]" * 100_000, '{"seeds": {}, "n": 1' + "0" * 5000 + "}",
                 '{"seeds": {"0": {"wall_seconds": NaN}}}', '{"seeds": {}, "seeds": {}}'):
        path.write_text(text)
        subprocess.run(["git", "-C", str(tmp_path), "add", "manifest.json"], check=True)
        subprocess.run(["git", "-C", str(tmp_path), "-c", "user.name=t", "-c", "user.email=t@t",
                        "commit", "-qm", "m"], check=True)
        assert manifests.committed_manifest(path) is None, text[:30]


@pytest.mark.parametrize("line", ['0,1,' + "9" * 200_000 + "\n", '"\n'])
def test_a_line_the_parser_drops_is_counted_not_hidden(cache, line):
    out, _ = cache
    path = out / SMALL.name / "runs.csv"
    path.write_text(path.read_text() + line)
    problems = admission.verify(SMALL, out)
    assert any("lines are not whole rows" in p for p in problems), problems
