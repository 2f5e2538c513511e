"""Experiments of one's own: ``--set``, ``hrl sweep`` and the names they are cached under."""

import json

import pandas as pd
import pytest

from hrl.engine import admission, store
from hrl.engine.cli import main
from hrl.registry import get, sweeps


def test_a_derived_experiment_is_named_from_its_changes_and_found_by_that_name():
    base = get("2d-discovery-filter")
    derived = sweeps.derive(base, {"theta_rho": 1.0, "lam": 0.5})
    assert derived.name == "2d-discovery-filter+lam=0.5+theta_rho=1.0"  # keys sorted
    assert derived.discovery.lam == 0.5 and derived.discovery.theta_rho == 1.0
    assert derived.hedger == base.hedger and derived.env == base.env
    assert derived.ablation_of == base.name
    again = get(derived.name)
    assert again.config() == derived.config() and again.name == derived.name
    changed = {k for k in base.config() if base.config()[k] != derived.config()[k]}
    assert changed == {"discovery"}


def test_changes_equal_to_the_base_are_dropped():
    base = get("2d-flat-wa")
    assert sweeps.derive(base, {"k_max": 10}) is base
    assert sweeps.derive(base, {"k_max": 20, "hedger.h": 10.0}).name == "2d-flat-wa+k_max=20"
    with pytest.raises(ValueError, match="changes nothing of 2d-flat-wa"):
        get("2d-flat-wa+k_max=10")


@pytest.mark.parametrize("name, message", [
    ("2d-flat-wa+zz=1", "2d-flat-wa has no parameter 'zz'; allowed: runs, hedger.alpha"),
    ("2d-flat-wa+k_max=2.5", "hedger.k_max='2.5': 2d-flat-wa's hedger.k_max is an integer"),
    ("2d-flat-wa+k_max=1", r"HedgerParams.k_max must be an integer in \[5, 1000\], got 1"),
    ("2d-flat-wa+d_max=nan", "HedgerParams.d_max must be a finite number"),
    ("2d-discovery-filter+h=3.0", "ambiguous: say hedger.h or discovery.h"),
    ("2d-flat-wa+k_max", "'k_max' is not KEY=VALUE"),
    ("2d-flat-wa+k_max=20.0", "hedger.k_max='20.0'"),
    ("2d-flat-wa+hedger.k_max=20", "not the canonical name of that experiment: "
                                   "'2d-flat-wa\\+k_max=20'"),
])
def test_bad_names_are_refused_in_one_line(name, message):
    with pytest.raises(ValueError, match=message) as refused:
        get(name)
    assert "\n" not in str(refused.value)


def test_a_misspelt_name_gets_the_nearest_names():
    with pytest.raises(ValueError, match="did you mean 2d-flat-wa"):
        get("2d-flat-wx")


def test_the_books_sweeps_have_the_thesis_values_at_their_centre():
    first = {}  # a point two sweeps share is labelled with the first that declares it
    for sweep in sweeps.SWEEPS.values():
        for p in sweep.points(get):
            first.setdefault(p.name, sweep.name)
    assert first["2d-flat-wa+epsilon=0.3"] == "2d-flat-wa:epsilon,replay,q_default"
    for sweep in sweeps.SWEEPS.values():
        points = sweep.points(get)
        size = 1
        for _, values in sweep.grid:
            size *= len(values)
        assert len(points) == size >= 3 and len({p.name for p in points}) == size
        base = get(sweep.base)
        if sweep.base.startswith("2d-"):   # centred on the thesis's values: the base itself
            assert base in points
        assert all(p.seeds == sweeps.POINT_SEEDS.get(p.name, sweep.seeds)
                   for p in points if p is not base)
        assert all(sweeps.sweep_of(p.name) == first[p.name] for p in points if p is not base)
    assert sweeps.sweep_of("2d-flat-wa+epsilon=0.2") == "2d-flat-wa:epsilon,replay,q_default"
    assert sweeps.sweep_of("2d-flat-wa+epsilon=0.2+k_max=20") is None   # across two sweeps
    assert [p.name for p in sweeps.SWEEPS["3d-discovery-pose:h"].points(get)] == [
        "3d-discovery-pose+discovery.h=0.25", "3d-discovery-pose+discovery.h=0.5",
        "3d-discovery-pose+discovery.h=1.0"]
    # The chosen point runs as a condition of its own, whichever way it is named.
    chosen = "3d-discovery-pose+discovery.h=0.5"
    assert [p.seeds for p in sweeps.SWEEPS["3d-discovery-pose:h"].points(get)] == [10, 30, 10]
    assert get(chosen).seeds == 30 and get("3d-discovery-pose+discovery.h=0.25").seeds == 10


def test_run_set_and_sweep_on_the_command_line(tmp_path, capsys):
    # Seed 4: of the declared seeds 0-9, the cheapest at these points (a third of seed 0's time).
    assert main(["run", "2d-flat-wa", "--set", "k_max=20", "--seeds", "4", "--out",
                 str(tmp_path), "--quiet"]) == 0
    assert "2d-flat-wa's own cache is untouched" in capsys.readouterr().err
    manifest = store.load_manifest("2d-flat-wa+k_max=20", tmp_path)
    assert manifest["config"]["hedger"]["k_max"] == 20
    assert manifest["sweep"] == "2d-flat-wa:k_max,d_max,h"
    assert main(["verify", "2d-flat-wa+k_max=20", "--out", str(tmp_path)]) == 0
    assert main(["sweep", "2d-flat-wa", "--param", "k_max=5,20", "--param", "epsilon=0.1",
                 "--seeds", "4", "--out", str(tmp_path), "--quiet"]) == 0
    assert "2 points x 1 seeds" in capsys.readouterr().err
    assert admission.verify(get("2d-flat-wa+k_max=5"), tmp_path) == []
    five = json.loads((tmp_path / "2d-flat-wa+k_max=5" / "manifest.json").read_text())
    assert five["sweep"] == "2d-flat-wa:k_max,epsilon"
    twenty = pd.read_csv(tmp_path / "2d-flat-wa+k_max=20" / "runs.csv")
    assert len(twenty) == 100   # resumed: the --set run's seed, not run again
    capsys.readouterr()
    assert main(["list", "--out", str(tmp_path)]) == 0
    assert any(line.startswith("2d-flat-wa+k_max=20 ") and "1 cached" in line
               for line in capsys.readouterr().out.splitlines())
    # --set on a derived name: the changes together, under the canonical name
    assert main(["run", "2d-flat-wa+k_max=20", "--set", "h=5", "--seeds", "4", "--out",
                 str(tmp_path), "--quiet"]) == 0
    assert (tmp_path / "2d-flat-wa+h=5.0+k_max=20" / "manifest.json").exists()
    assert not (tmp_path / "2d-flat-wa+k_max=20+h=5.0").exists()
    assert main(["verify", "--out", str(tmp_path), "2d-flat-wa+h=5.0+k_max=20"]) == 0
    # setting aside a seed that is not cached says so, and not that it was set aside
    capsys.readouterr()
    assert main(["run", "2d-flat-wa+k_max=20", "--drop-seeds", "7", "--out", str(tmp_path),
                 "--quiet"]) == 0
    said = capsys.readouterr()
    assert "seed 7 of 2d-flat-wa+k_max=20 is not cached" in said.err
    assert "set aside from" not in said.out


@pytest.mark.parametrize("argv, message", [
    (["sweep", "2d-flat-wa", "--param", "zz=1,2"], "has no parameter 'zz'"),
    (["sweep", "2d-flat-wa", "--param", "k_max=5,x"], "hedger.k_max='x'"),
    (["sweep", "2d-flat-wa", "--param", "k_max"], "give KEY=V1,V2"),
    (["sweep", "2d-flat-wa", "--param", "k_max=5", "--param", "k_max=6"], "given twice"),
    (["run", "2d-flat-wa", "--set", "k_max=10"], "changes nothing of 2d-flat-wa"),
    (["run", "2d-flat-wa", "--set", "k_max"], "give KEY=VALUE"),
    (["run", "2d-flat-wa", "--set", "k_max=20", "--set", "k_max=30"], "k_max is given twice"),
    (["run", "2d-flat-wa+k_max=20", "--set", "k_max=30"], "k_max is given twice"),
    (["run", "2d-flat-wa+k_max=20", "--set", "h=10"], "changes nothing of 2d-flat-wa+k_max=20"),
    (["run", "field3d-renders", "--set", "runs=2"], "field3d-renders is a measurement; --set"),
    (["run", "2d-flat-wa", "--scheduler", "tcp://127.0.0.1:9", "--jobs", "2"],
     "--jobs is the local pool's"),
])
def test_bad_sweeps_and_settings_are_one_line(tmp_path, capsys, argv, message):
    assert main([*argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())


def test_a_derived_name_longer_than_a_folder_name_can_be_is_refused_whole():
    base = get("2d-flat-wa")
    changes = {"alpha": 0.1234567890123456, "gamma": 0.9876543210123456,
               "h": 2.123456789012345, "k_max": 12, "k_min": 4, "d_max": 4.123456789012345,
               "epsilon": 0.2123456789012345, "q_default": 0.5123456789012345,
               "lwr_ridge": 0.01123456789012345, "runs": 50, "env.goal_reward": 1.123456789012345,
               "env.step_size": 0.5123456789012345}
    with pytest.raises(ValueError, match=r"would be (\d+) bytes, more than the 255 a folder's "
                                         r"name can have: make fewer changes at once \(12 here\)"
                       ) as refused:
        sweeps.derive(base, changes)
    assert int(refused.value.args[0].split(" would be ")[1].split()[0]) > 255
    assert sweeps.derive(base, dict(list(changes.items())[:5])).name.startswith("2d-flat-wa+")
