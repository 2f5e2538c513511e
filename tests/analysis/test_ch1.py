"""Tests of chapter 1's tables (hrl.analysis.ch1): numbers by hand, and properties."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from dm_control import mjcf  # noqa: E402

from hrl.analysis import ch1 as summary  # noqa: E402
from hrl.analysis import tables  # noqa: E402
from hrl.engine import store  # noqa: E402
from hrl.envs.field3d import gait, walker  # noqa: E402
from hrl.jobs.field3d import measure  # noqa: E402


def cached(name):
    return store.load_runs(f"field3d-{name}")


def with_units(name):
    return summary.with_units(cached(name), store.load_manifest(f"field3d-{name}"))


def test_joint_table_reads_the_compiled_model():
    model = mjcf.Physics.from_mjcf_model(walker.standalone()).model.ptr
    table = summary.joint_table(model)
    assert len(table) == 22 and list(table["Name"]) == list(walker.JOINT_NAMES)
    assert (table["Range, ours (deg)"] == table["Range, thesis (deg)"]).all()
    assert table.loc[table.Name == "RARM2", "Range, ours (deg)"].item() == "−95 .. 1"


def test_gait_tables_scale_the_thesis_terms():
    literal = summary.stepping_table(gait.gait_parameters("literal"))
    assert (literal["A, thesis (deg)"] == literal["A, ours (deg)"]).all()
    assert list(literal["C, ours (deg)"]) == ["60", "−50", "18"]
    calibrated = summary.stepping_table(gait.gait_parameters("calibrated"))
    assert list(calibrated["A, ours (deg)"]) == ["10", "−20", "10"]  # 2.5 × (4, −8, 4)
    assert calibrated["C, ours (deg)"].iloc[0] == "60 (36 sideways)"
    overlay = summary.overlay_table(gait.gait_parameters("calibrated"))
    assert len(overlay) == 8
    forward = overlay[overlay.Gait == "(a) forward"]
    assert list(forward["A, ours (deg)"]) == ["−12", "−12"]  # 3 × −4
    left = overlay[overlay.Gait == "(c) left"]
    assert list(left["A, ours (deg)"]) == ["−20", "20"]  # 5 × (−4, 4)
    assert set(overlay["φ (rad)"]) == {"π/2"}
    twisted = summary.overlay_table(gait.GaitParameters(turn_overlay=4.0))
    extra = twisted[twisted["A, thesis (deg)"] == tables.MISSING]
    assert list(extra["Joint"]) == ["1 (hip yaw-pitch)", "1 (hip yaw-pitch)"]
    assert list(extra["A, ours (deg)"]) == ["4", "−4"] and list(extra["C (deg)"]) == ["−4", "−4"]


def test_parameter_table_is_the_searchs_choice():
    table = summary.parameter_table().set_index("Parameter")["Calibrated"]
    stage4 = cached("calibration-longchain")
    chosen = stage4.loc[stage4.score.idxmax()].drop(["seed", "run"])
    chosen = {k: float(v) for k, v in chosen.items()
              if k in dict(summary.BODY_AND_GAIT_PARAMETERS) or k == "turn_phase"}
    assert len(chosen) == 9
    labels = dict(summary.BODY_AND_GAIT_PARAMETERS)
    for key, value in chosen.items():
        if key == "turn_phase":  # moot at turn_overlay = 0
            assert chosen["turn_overlay"] == 0
            continue
        assert float(table[labels[key]]) == pytest.approx(value), key
    assert table[labels["timestep"]] == "6.67"


def test_standup_summary_by_hand():
    ups = pd.DataFrame({
        "variant": ["calibrated"] * 5, "motions": ["adapted"] * 4 + ["spec"],
        "start": ["dropped on back"] * 3 + ["gait fall", "dropped on back"],
        "side": ["back", "back", "front", "side", "back"],
        "success": [True, False, True, True, False], "seconds": [9.0, 16.0, 8.0, 6.0, 6.0]})
    table = summary.standup_summary(ups)
    assert list(table.Start) == ["dropped on back", "gait fall, lying on its side",
                                 "dropped on back"]
    first = table.iloc[0]
    assert (first.Attempts, first["Got up"], first.Rate, first["Mean time (s)"]) == (
        "3", "2", "67%", "11.0")
    assert table.iloc[2].Motions == "published keyframes" and table.iloc[2].Rate == "0%"


def test_quiet_speeds_median_of_quiet_repeats():
    speed = pd.DataFrame({"timestep": [0.005] * 4 + [0.01], "simulated_seconds": 400.0,
                          "seconds": [4.0, 4 / 3, 10 / 3, 0.4, 1.0],
                          "cpu_seconds": [400 / 101, 400 / 301, 400 / 121, 0.4, 1.0],
                          "load_average": [0.2, 0.5, 0.9, 3.0, 2.0]})
    table = summary.quiet_speeds(speed)
    assert table.iloc[0].to_dict() == {"Physics step": "5 ms", "Quiet repeats": "3",
                                       "Simulated s per wall s (median)": "120",
                                       "Simulated s per CPU s (median)": "121"}
    assert table.iloc[1].to_dict() == {"Physics step": "10 ms", "Quiet repeats": "0",
                                       "Simulated s per wall s (median)": tables.MISSING,
                                       "Simulated s per CPU s (median)": tables.MISSING}


def test_with_units_reads_the_manifest():
    rows = pd.DataFrame({"seed": [0, 1, 1], "run": [0, 0, 1]})
    manifest = {"seeds": {"0": {"load_average": 0.5, "finished": "2026-01-01T00:00:00+00:00"},
                          "1": {"load_average": 2.25, "finished": "2026-01-02T00:00:00+00:00"}}}
    out = summary.with_units(rows, manifest)
    assert list(out.load_average) == [0.5, 2.25, 2.25]
    assert out.finished[2].startswith("2026-01-02") and "load_average" not in rows


def _option(variant, gait, along, fell, attempts=(), assisted=False):
    row = {"variant": variant, "gait": gait, "along": along, "across": 0.0, "turn": 0.1,
           "fell": fell, "attempts": len(attempts), "standups": sum(a[1] for a in attempts),
           "assisted": assisted}
    for i in range(3):
        side, ok, seconds = attempts[i] if i < len(attempts) else (None, None, float("nan"))
        row.update({f"attempt{i}_side": side, f"attempt{i}_turns": 0,
                    f"attempt{i}_success": ok, f"attempt{i}_sim_seconds": seconds})
    return row


def test_gait_report_summaries_by_hand():
    options = pd.DataFrame([
        _option("calibrated", "forward", 0.3, False), _option("calibrated", "forward", 0.2, False),
        _option("calibrated", "left", 0.0, True, [("back", False, 9.0), ("front", True, 6.0)]),
        _option("calibrated", "left", 0.12, False),
        _option("literal", "forward", 0.01, True, [("back", False, 9.0)] * 3, assisted=True)])
    stats = summary.gait_statistics(options).set_index("variant")
    assert stats.loc["calibrated", "forward_along_mean"] == pytest.approx(0.25)
    assert stats.loc["calibrated", "left_fall_rate"] == 0.5
    assert stats.loc["calibrated", "left_along_mean"] == pytest.approx(0.12)  # the fall left out
    assert stats.loc["calibrated", "fall_rate"] == 0.25
    assert stats.loc["calibrated", "forward_turn_mean"] == pytest.approx(np.degrees(0.1))
    wall = pd.DataFrame({"variant": ["calibrated"] * 4 + ["literal"] * 4,
                         "fell": [True, False, False, False] + [True] * 4,
                         "attempts": [1, 0, 0, 0] + [3] * 4, "standups": [1, 0, 0, 0] + [0] * 4,
                         "assisted": [False] * 4 + [True] * 4})
    speed = pd.DataFrame({"variant": ["calibrated", "calibrated", "calibrated", "literal"],
                          "timestep": [1 / 150, 1 / 150, 0.005, 0.005],
                          "simulated_seconds": 400.0, "seconds": [2.0, 4.0, 1.0, 8.0],
                          "cpu_seconds": [2.0, 2.0, 1.0, 4.0],
                          "load_average": [1.0, 2.0, 0.0, 3.0]})
    report = summary.report_measures(options, wall, speed).set_index("variant")
    cal, lit = report.loc["calibrated"], report.loc["literal"]
    assert (cal.open_falls, cal.open_assisted, lit.open_falls, lit.open_assisted) == (1, 0, 1, 1)
    assert (cal.wall_options, cal.wall_fall_rate, cal.wall_standups) == (4, 0.25, 1)
    assert (lit.wall_standup_attempts, lit.wall_assisted) == (12, 4)
    # each body at its own step: the calibrated at 1/150 s (400/2 and 400/4), the literal at 5 ms
    assert (cal.sim_speed, cal.sim_speed_cpu, cal.load) == (150.0, 200.0, 1.5)
    assert (lit.sim_speed, lit.sim_speed_cpu) == (50.0, 100.0)
    ups = summary.standup_attempts(options, pd.DataFrame({
        "variant": ["calibrated"], "motions": ["spec"], "start": ["dropped on back"],
        "side": ["back"], "turns": [0], "success": [False], "sim_seconds": [4.0]}))
    assert list(ups.start) == ["gait fall"] * 2 + ["dropped on back"] + ["gait fall"] * 3
    assert list(ups.success) == [False, True, False, False, False, False]
    assert list(ups.seconds[:3]) == [9.0, 6.0, 4.0]
    assert summary.success_rate(ups, "calibrated", "adapted", "gait fall") == 0.5
    assert summary.success_rate(ups, "calibrated", "spec") == 0.0
    assert summary.success_rate(ups, "calibrated", "adapted") == 0.5
    table = summary.standup_summary(ups)
    assert list(table.Start)[:2] == ["gait fall, lying on its back",
                                     "gait fall, lying on its front"]


def test_long_chain_margin_by_hand():
    row = {"forward_along_mean": 0.3, "backward_along_mean": 0.26, "left_along_mean": 0.15,
           "right_along_mean": 0.2, "forward_abs_turn_mean": 2.0, "backward_abs_turn_mean": 3.0,
           "left_abs_turn_mean": 10.0, "right_abs_turn_mean": 4.0}
    # left: 0.15 / 0.1 − 1 = 0.5; backward: 0.26 / 0.2 − 1 = 0.3; turn: (20 − 10) / 20 = 0.5
    assert measure.target_margin(row) == pytest.approx(0.3)
    row["left_abs_turn_mean"] = 17.0  # (20 − 17) / 20 = 0.15 < 0.3
    assert measure.target_margin(row) == pytest.approx(0.15)


def test_every_table_of_the_chapter_is_readable():
    model = mjcf.Physics.from_mjcf_model(walker.standalone()).model.ptr
    read = {name: cached(name) for name in (
        "calibration-sagittal", "calibration-lateral", "calibration-longchain",
        "standup-front-grid", "standup-search", "open-ground", "wall", "standups")}
    speed = with_units("speed")
    built = [
        summary.joint_table(model), summary.stepping_table(gait.gait_parameters("calibrated")),
        summary.overlay_table(gait.gait_parameters("calibrated")), summary.parameter_table(),
        summary.sagittal_table(read["calibration-sagittal"]),
        summary.lateral_table(read["calibration-lateral"]),
        summary.long_chain_table(read["calibration-longchain"]),
        summary.timestep_table(with_units("timestep-check")),
        summary.front_grid_table(read["standup-front-grid"]),
        summary.search_table(read["standup-search"]),
        summary.standup_summary(summary.standup_attempts(read["open-ground"],
                                                         read["standups"])),
        summary.gait_report_table(summary.gait_statistics(read["open-ground"]),
                                  measure.TARGET_ALONG),
        summary.report_measures_table(summary.report_measures(read["open-ground"],
                                                              read["wall"], speed)),
        summary.quiet_speeds(speed[speed.variant == "calibrated"]), summary.speed_table(speed)]
    for table in built:
        text = tables.markdown(table)  # refuses anything but text cells
        cells = [str(c) for c in table.to_numpy().ravel()] + list(table.columns)
        assert not any("|" in c or "nan" in c.lower() or "_" in c for c in cells), text
        assert all(len(line.split("|")) == len(table.columns) + 2 for line in text.splitlines())
