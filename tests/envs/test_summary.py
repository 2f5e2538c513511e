"""Tests of chapter 1's tables (hrl.envs.field3d.summary): numbers by hand, and properties."""

import json
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from dm_control import mjcf  # noqa: E402

from hrl import tables  # noqa: E402
from hrl.envs.field3d import gait, summary, walker  # noqa: E402

DATA = Path(__file__).resolve().parents[2] / "data" / "field3d"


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
    chosen = json.loads((DATA / "calibration_chosen.json").read_text())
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
    speed = pd.DataFrame({"timestep": [0.005] * 4, "sim_speed": [100.0, 300.0, 120.0, 999.0],
                          "sim_speed_cpu": [101.0, 301.0, 121.0, 999.0],
                          "load_before": [0.2, 0.5, 0.9, 3.0]})
    table = summary.quiet_speeds(speed)
    assert table.iloc[0].to_dict() == {"Physics step": "5 ms", "Quiet repeats": "3",
                                       "Simulated s per wall s (median)": "120",
                                       "Simulated s per CPU s (median)": "121"}


def test_long_chain_margin_by_hand():
    row = {"forward_along_mean": 0.3, "backward_along_mean": 0.26, "left_along_mean": 0.15,
           "right_along_mean": 0.2, "forward_abs_turn_mean": 2.0, "backward_abs_turn_mean": 3.0,
           "left_abs_turn_mean": 10.0, "right_abs_turn_mean": 4.0}
    # left: 0.15 / 0.1 − 1 = 0.5; backward: 0.26 / 0.2 − 1 = 0.3; turn: (20 − 10) / 20 = 0.5
    assert summary.long_chain_margin(row) == pytest.approx(0.3)
    row["left_abs_turn_mean"] = 17.0  # (20 − 17) / 20 = 0.15 < 0.3
    assert summary.long_chain_margin(row) == pytest.approx(0.15)


def test_every_table_of_the_chapter_is_readable():
    model = mjcf.Physics.from_mjcf_model(walker.standalone()).model.ptr
    read = {name: pd.read_csv(DATA / f"{name}.csv") for name in (
        "calibration_sagittal", "calibration_lateral", "calibration_longchain",
        "timestep_check", "standup_front_grid", "standup_search", "standups", "gait_report",
        "speed")}
    built = [
        summary.joint_table(model), summary.stepping_table(gait.gait_parameters("calibrated")),
        summary.overlay_table(gait.gait_parameters("calibrated")), summary.parameter_table(),
        summary.sagittal_table(read["calibration_sagittal"]),
        summary.lateral_table(read["calibration_lateral"]),
        summary.long_chain_table(read["calibration_longchain"]),
        summary.timestep_table(read["timestep_check"]),
        summary.front_grid_table(read["standup_front_grid"]),
        summary.search_table(read["standup_search"]), summary.standup_summary(read["standups"]),
        summary.gait_report_table(read["gait_report"], {"forward": 0.2, "backward": 0.2,
                                                        "left": 0.1, "right": 0.1}),
        summary.report_measures_table(read["gait_report"]),
        summary.quiet_speeds(read["speed"]), summary.speed_table(read["speed"])]
    for table in built:
        text = tables.markdown(table)  # refuses anything but text cells
        cells = [str(c) for c in table.to_numpy().ravel()] + list(table.columns)
        assert not any("|" in c or "nan" in c.lower() or "_" in c for c in cells), text
        assert all(len(line.split("|")) == len(table.columns) + 2 for line in text.splitlines())
