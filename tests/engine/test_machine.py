"""Where a seed was made: its processor's instruction-set level and its package versions.

Results replay bit for bit only within a class of machines (x86-64-v3 and v4 together, every
other level or architecture on its own) with the same packages: each seed records both, and
`hrl verify` notes, without failing, where this machine differs from those that made a cache.
"""

import concurrent.futures
import json
import threading

import pytest
from cases import small

from hrl.engine import admission, disk, executors, machines, manifests, recertify, store
from hrl.engine.cli import main
from hrl.engine.machines import isa_level, replay_class
from hrl.engine.manifests import replay_note
from hrl.engine.runner import run

SMALL = small(runs=5)

BASE = {"fpu", "cmov", "cx8", "fxsr", "mmx", "sse", "sse2", "syscall", "lm"}
V2 = BASE | {"cx16", "lahf_lm", "popcnt", "pni", "sse4_1", "sse4_2", "ssse3"}
V3 = V2 | {"avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "abm", "movbe", "xsave"}
V4 = V3 | {"avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl"}
#: /proc/cpuinfo's flags of an AMD EPYC (a virtual machine's: no AVX-512).
EPYC = set("""fpu de pse tsc msr pae mce cx8 apic sep mtrr pge mca cmov pat pse36 clflush mmx fxsr
sse sse2 ht syscall nx mmxext fxsr_opt pdpe1gb rdtscp lm constant_tsc rep_good nopl xtopology
nonstop_tsc cpuid extd_apicid tsc_known_freq pni pclmulqdq ssse3 fma cx16 sse4_1 sse4_2 x2apic
movbe popcnt tsc_deadline_timer aes xsave avx f16c rdrand hypervisor lahf_lm cmp_legacy
cr8_legacy abm sse4a misalignsse 3dnowprefetch osvw topoext ssbd ibrs ibpb stibp vmmcall
fsgsbase tsc_adjust bmi1 avx2 smep bmi2 rdseed adx smap clflushopt clwb sha_ni xsaveopt xsavec
xgetbv1 clzero xsaveerptr wbnoinvd arat umip rdpid""".split())


@pytest.mark.parametrize("flags, arch, level", [
    (BASE, "x86_64", "x86-64"),
    (V2, "x86_64", "x86-64-v2"),
    (V3, "x86_64", "x86-64-v3"),
    (V4, "x86_64", "x86-64-v4"),
    (EPYC, "x86_64", "x86-64-v3"),
    (V4, "AMD64", "x86-64-v4"),                        # Windows' name for it
    (V3 - {"fma"}, "x86_64", "x86-64-v2"),             # a missing flag drops a level
    (V3 - {"abm"}, "x86_64", "x86-64-v2"),             # LZCNT
    (V4 - {"avx512vl"}, "x86_64", "x86-64-v3"),
    (V2 - {"popcnt"}, "x86_64", "x86-64"),
    (V4 - {"sse4_2"}, "x86_64", "x86-64"),             # the levels build on each other
    ({"fp", "asimd", "evtstrm", "aes", "fphp"}, "aarch64", "aarch64"),
    (set(), "arm64", "arm64"),                         # macOS on Apple silicon
])
def test_isa_level_follows_the_psabi_flag_lists(flags, arch, level):
    assert isa_level(flags, arch) == level


def test_v3_and_v4_machines_replay_one_another_and_no_others():
    assert replay_class("x86-64-v3") == replay_class("x86-64-v4") == "x86-64-v3"
    assert {replay_class(x) for x in ("x86-64", "x86-64-v2", "aarch64")} == {
        "x86-64", "x86-64-v2", "aarch64"}
    assert replay_class(None) is None


def test_the_machine_reports_its_level():
    here = machines.machine()
    assert isinstance(here["isa"], str) and here["isa"]
    if machines.platform.system() == "Linux" and machines.platform.machine() == "x86_64":
        assert here["isa"].startswith("x86-64")


def test_each_seed_records_its_level_and_packages(tmp_path):
    run(SMALL, [0, 1, 2], out=tmp_path, progress=False)
    manifest = store.load_manifest(SMALL.name, tmp_path)
    versions = machines.package_versions()
    assert {"numpy", "scipy", "numba", "llvmlite", "mujoco", "dm-control"} <= set(machines.PACKAGES)
    assert {"python", "numpy", "scipy", "numba"} <= set(versions)   # mujoco with the 3d extra
    for record in manifest["seeds"].values():
        assert record["isa"] == machines.machine()["isa"] and record["packages"] == versions
    assert admission.verify(SMALL, tmp_path) == []
    assert replay_note(manifest, SMALL.name) is None


def _edit_manifest(out, change):
    path = out / SMALL.name / disk.MANIFEST
    manifest = json.loads(path.read_text())
    change(manifest)
    path.write_text(json.dumps(manifest))


def test_old_records_without_level_or_packages_load_and_keep_the_manifests(tmp_path):
    run(SMALL, [0, 1, 2], out=tmp_path, progress=False)

    def made_before(m):  # as manifests were before seeds recorded their level and packages
        m["packages"] = dict(m["packages"], numpy="2.0.0")
        for record in m["seeds"].values():
            del record["isa"], record["packages"]
    _edit_manifest(tmp_path, made_before)
    assert admission.verify(SMALL, tmp_path) == []
    run(SMALL, [3], out=tmp_path, progress=False, beyond_declared=True)
    seeds = store.load_manifest(SMALL.name, tmp_path)["seeds"]
    assert [s for s, r in seeds.items() if "isa" in r] == ["3"]     # no level guessed
    assert {s: r["packages"]["numpy"] for s, r in seeds.items()} == {
        "0": "2.0.0", "1": "2.0.0", "2": "2.0.0", "3": machines.package_versions()["numpy"]}


@pytest.mark.parametrize("field, value", [
    ("isa", 3), ("isa", ""), ("packages", ["numpy"]), ("packages", {"numpy": 2})])
def test_a_record_with_a_malformed_level_or_packages_is_named(field, value):
    record = {"runs": 1, "rows_sha256": "a" * 64, "npz_sha256": "a" * 64,
              "code": {"identity": "a" * 64}}
    assert manifests.record_problem("0", record) is None
    assert f"its field {field!r}" in manifests.record_problem("0", {**record, field: value})


def test_a_cluster_unit_records_the_level_of_the_worker_that_ran_it(tmp_path, monkeypatch):
    real = machines.machine

    def machine():  # the "workers" are threads here: the level they say is not this one's
        here = real()
        worker = threading.current_thread() is not threading.main_thread()
        return {**here, "isa": "aarch64" if worker else "x86-64-v3"}
    monkeypatch.setattr(machines, "machine", machine)
    monkeypatch.setattr(executors, "_PREPARED", {})
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        run(SMALL, [0], out=tmp_path, progress=False, executor=pool)
    manifest = store.load_manifest(SMALL.name, tmp_path)
    assert manifest["seeds"]["0"]["isa"] == "aarch64"
    assert manifest["machine"]["isa"] == "x86-64-v3"


def test_a_certification_records_the_machine_and_its_level(tmp_path, monkeypatch):
    run(SMALL, [0, 1, 2], out=tmp_path, progress=False)
    monkeypatch.setattr(manifests, "stale_seeds", lambda m, c: {0: "b" * 64})
    [record] = recertify.recertify(SMALL, runs=2, out=tmp_path, progress=False)
    assert record["machine"]["isa"] == machines.machine()["isa"] and record["machine"]["cpu"]


H = "a" * 64


def _record(**fields):
    return {"runs": 1, "rows_sha256": H, "npz_sha256": H, "code": {"identity": H}, **fields}


VERSIONS = {"python": "3.11.7", "numpy": "2.4.6", "scipy": "1.17.1", "mujoco": "4.0.1"}


def test_no_note_where_class_and_packages_agree():
    manifest = {"seeds": {"0": _record(isa="x86-64-v4", cpu="Intel Xeon", packages=VERSIONS),
                          "1": _record(isa="x86-64-v3", cpu="AMD EPYC", packages=VERSIONS)},
                "config": {}, "packages": VERSIONS}
    assert replay_note(manifest, "3d-flat", "x86-64-v3", VERSIONS) is None
    assert replay_note(manifest, "3d-flat", "x86-64-v4", VERSIONS) is None
    # a package this machine does not have (the 3d extra) is no other version of it
    assert replay_note(manifest, "3d-flat", "x86-64-v3",
                       {k: v for k, v in VERSIONS.items() if k != "mujoco"}) is None


def test_no_note_for_another_python_whose_identities_are_the_same():
    manifest = {"seeds": {"0": _record(isa="x86-64-v3", cpu="AMD EPYC", packages=VERSIONS)},
                "config": {}}
    assert replay_note(manifest, "3d-flat", "x86-64-v3", dict(VERSIONS, python="3.12.1")) is None
    note = replay_note(manifest, "3d-flat", "x86-64-v3",
                       dict(VERSIONS, python="3.12.1", numpy="2.5.0"))
    assert "numpy 2.4.6" in note and "python" not in note


def test_the_c_library_is_recorded_beside_the_packages():
    versions = machines.package_versions()
    if machines.platform.libc_ver()[0] == "glibc":
        assert versions["glibc"] == machines.platform.libc_ver()[1]
    manifest = {"seeds": {"0": _record(isa="x86-64-v3", packages=dict(VERSIONS, glibc="2.36"))},
                "config": {}}
    assert "glibc 2.36" in replay_note(manifest, "3d-flat", "x86-64-v3",
                                       dict(VERSIONS, glibc="2.39"))


def test_a_note_names_the_differing_package_and_both_versions():
    older = dict(VERSIONS, numpy="2.4.5")
    manifest = {"seeds": {str(s): _record(isa="x86-64-v3", cpu="AMD EPYC",
                                          packages=older if s < 20 else VERSIONS)
                          for s in range(30)}, "config": {}}
    note = replay_note(manifest, "3d-flat", "x86-64-v4", VERSIONS)
    assert note.startswith("note: seeds 0-19 were made with numpy 2.4.5; this machine has "
                           "numpy 2.4.6: a rerun here may differ in the last digits; ")
    assert "`hrl run 3d-flat --seeds 0 --out /tmp/check`" in note and "\n" not in note
    assert "x86-64" not in note


def test_a_note_names_the_differing_level_and_processor():
    manifest = {"seeds": {"0": _record(isa="x86-64-v4", cpu="Intel Xeon", packages=VERSIONS),
                          "1": _record(isa="x86-64-v2", cpu="Old Opteron", packages=VERSIONS),
                          "2": _record(isa="aarch64", cpu="", packages=VERSIONS)},
                "config": {}}
    note = replay_note(manifest, "3d-flat", "aarch64", dict(VERSIONS, numpy="2.4.7"))
    assert note.startswith(
        "note: seed 0 was made on x86-64-v4 (Intel Xeon) with numpy 2.4.6; seed 1 was made on "
        "x86-64-v2 (Old Opteron) with numpy 2.4.6; seed 2 was made with numpy 2.4.6; "
        "this machine is aarch64 with numpy 2.4.7: a rerun here may differ in the last digits")
    assert replay_note(manifest, "3d-flat", "x86-64-v3", VERSIONS) == (
        "note: seed 1 was made on x86-64-v2 (Old Opteron); seed 2 was made on aarch64; this "
        "machine is x86-64-v3: a rerun here may differ in the last digits; rerunning a seed "
        "(`hrl run 3d-flat --seeds 1 --out /tmp/check`) and comparing its rows with the "
        "cache's is the test (README, \"Which machines replay the cache\")")


def test_old_records_fall_back_on_the_manifests_packages_and_say_no_level():
    manifest = {"seeds": {"0": _record(cpu="Intel Xeon"), "1": _record()}, "config": {},
                "packages": dict(VERSIONS, scipy="1.16.0"), "machine": {"cpu": "Intel Xeon"}}
    assert replay_note(manifest, "3d-flat", "aarch64", dict(VERSIONS, scipy="1.16.0")) is None
    assert replay_note(manifest, "3d-flat", "aarch64", VERSIONS) == (
        "note: seeds 0-1 were made with scipy 1.16.0; this machine has scipy 1.17.1: a rerun "
        "here may differ in the last digits; rerunning a seed (`hrl run 3d-flat --seeds 0 --out "
        "/tmp/check`) and comparing its rows with the cache's is the test (README, \"Which "
        "machines replay the cache\")")
    assert replay_note({"seeds": {"0": _record()}, "config": {}}, "x", "aarch64", VERSIONS) \
        is None


def test_verify_notes_other_packages_in_one_line_and_passes(tmp_path, monkeypatch, capsys):
    run(SMALL, [0, 1, 2], out=tmp_path, progress=False)
    monkeypatch.setattr("hrl.engine.cli.get", lambda name: SMALL)
    capsys.readouterr()
    assert main(["verify", "small", "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().out.splitlines()[1:] == []
    here = machines.package_versions()
    monkeypatch.setattr(machines, "package_versions", lambda: dict(here, numpy="9.9.9"))
    assert main(["verify", "small", "--out", str(tmp_path)]) == 0
    ok, note = capsys.readouterr().out.splitlines()
    assert ok.startswith("ok    small")
    assert note == (f"      note: seeds 0-2 were made with numpy {here['numpy']}; this machine "
                    "has numpy 9.9.9: a rerun here may differ in the last digits; rerunning a "
                    "seed (`hrl run small --seeds 0 --out /tmp/check`) and comparing its rows "
                    "with the cache's is the test (README, \"Which machines replay the cache\")")


def test_git_never_rewrites_the_caches_line_ends():
    """A checkout with core.autocrlf (Windows' default) would turn runs.csv's line ends into CRLF
    and the manifests' with them; .gitattributes marks data/ as not text, so git leaves it as
    committed, with or without it."""
    import subprocess
    said = subprocess.run(["git", "check-attr", "text", "--", "data/2d-flat-wa/runs.csv",
                           "data/2d-flat-wa/manifest.json"], cwd=disk.PACKAGE_DIR.parent,
                          capture_output=True, text=True, check=True).stdout.splitlines()
    assert said == ["data/2d-flat-wa/runs.csv: text: unset",
                    "data/2d-flat-wa/manifest.json: text: unset"]
