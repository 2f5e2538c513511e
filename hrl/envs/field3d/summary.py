"""Chapter 1's tables and plots: read from the model, the gait tables and ``data/field3d``.

Every table function takes what it shows (the model, or a frame read from a CSV of
``data/field3d``) and returns a frame of text cells with readable headers and units, for
:func:`hrl.tables.markdown`. Numbers are printed as the thesis prints them (three significant
figures through :mod:`hrl.tables`); a value that does not exist prints as
:data:`hrl.tables.MISSING` and the chapter's caption says why.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np
import pandas as pd

from hrl import tables
from hrl.envs.field3d import gait, walker

#: The 2008 Nao's published values and the calibrated ones, under readable names with units.
BODY_AND_GAIT_PARAMETERS: tuple[tuple[str, str], ...] = (
    ("step_scale", "Stepping amplitude scale (Table 1.2's A)"),
    ("sagittal_scale", "Forward/backward overlay scale (Table 1.3a, b)"),
    ("lateral_scale", "Sideways overlay scale (Table 1.3c, d)"),
    ("hip_pitch_offset", "Hip pitch C (deg)"),
    ("lateral_hip_pitch_offset", "Hip pitch C in the sideways gaits (deg)"),
    ("turn_overlay", "Hip yaw-pitch overlay A in the sideways gaits (deg)"),
    ("servo_gain", "Servo gain K (N·m·s/rad)"),
    ("foot_scale", "Sole size, times the published 0.08 × 0.16 m"),
    ("timestep", "Physics step (ms)"),
)
#: Leg joints of the gait tables by their number in the leg (Table 1.1's LEG1..LEG6).
LEG_JOINTS = {1: "hip yaw-pitch", 2: "hip pitch", 3: "hip roll", 4: "knee", 5: "ankle pitch",
              6: "ankle roll"}
#: How the gait report's and the stand-ups' variants and motion sets are named in the book.
VARIANTS = {"literal": "published", "calibrated": "calibrated"}
MOTIONS = {"adapted": "ours", "spec": "published keyframes"}


def _num(x: float, places: int) -> str:
    """``x`` with ``places`` decimals and a true minus sign; a dash if not a number."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return tables.MISSING
    return f"{x:.{places}f}".replace("-", "−")


def _plain(x: float) -> str:
    """A setting as printed: 2.5, 10, 1.3, 36 (no trailing zeros), a true minus sign."""
    return f"{float(x):g}".replace("-", "−")


def _pm(mean: float, sd: float, places: int = 3) -> str:
    """``mean ± sd`` with ``places`` decimals."""
    if mean is None or (isinstance(mean, float) and math.isnan(mean)):
        return tables.MISSING
    return f"{_num(mean, places)} ± {_num(sd, places)}"


def _percent(x: float, places: int = 1) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return tables.MISSING
    return f"{100 * x:.{places}f}%"


def _phase(phi: float) -> str:
    """A phase in rad as the thesis prints it: 0, π/2, π."""
    for value, text in ((0.0, "0"), (np.pi / 2, "π/2"), (np.pi, "π"), (-np.pi / 2, "−π/2")):
        if abs(phi - value) < 1e-9:
            return text
    return _num(phi, 3)


def _frame(rows: list[dict]) -> pd.DataFrame:
    return pd.DataFrame(rows, dtype=object)


# ------------------------------------------------------------------------- the robot
def joint_table(model) -> pd.DataFrame:
    """Table 1.1: the 22 joints, their ranges in the compiled model beside the thesis's."""
    rows = []
    for number, (name, description, _) in enumerate(walker.JOINT_TABLE, start=1):
        lo, hi = np.rad2deg(model.joint("nao/" + name).range)
        t_lo, t_hi = walker.THESIS_TABLE_RANGES_DEG[name]
        rows.append({"No.": str(number), "Name": name, "Description": description,
                     "Range, ours (deg)": f"{_num(lo, 0)} .. {_num(hi, 0)}",
                     "Range, thesis (deg)": f"{_plain(t_lo)} .. {_plain(t_hi)}"})
    return _frame(rows)


# ------------------------------------------------------------------------- the gait
def stepping_table(params: gait.GaitParameters) -> pd.DataFrame:
    """Table 1.2: the stepping pattern, the thesis's terms beside the ones ``params`` give."""
    ours = gait.leg_terms("forward", params)[:len(gait.STEPPING_TABLE)]
    sideways = gait.leg_terms("left", params)[:len(gait.STEPPING_TABLE)]
    rows = []
    for (joint, a, period, phi, c), (_, a2, _, _, c2), (_, _, _, _, c3) in zip(
            gait.STEPPING_TABLE, ours, sideways, strict=True):
        c_ours = _plain(c2) if c2 == c3 else f"{_plain(c2)} ({_plain(c3)} sideways)"
        rows.append({"Joint": f"{joint} ({LEG_JOINTS[joint]})",
                     "A, thesis (deg)": _plain(a), "A, ours (deg)": _plain(a2),
                     "T (s)": _plain(period), "φ (rad)": _phase(phi),
                     "C, thesis (deg)": _plain(c), "C, ours (deg)": c_ours})
    return _frame(rows)


def overlay_table(params: gait.GaitParameters) -> pd.DataFrame:
    """Table 1.3 (a)–(d): the directional overlays, the thesis's amplitudes beside ours."""
    rows = []
    n = len(gait.STEPPING_TABLE)
    for letter, name in zip("abcd", gait.GAIT_NAMES, strict=True):
        ours = gait.leg_terms(name, params)[n:]
        extra = ours[len(gait.DIRECTION_TABLES[name]):]
        for (joint, a, period, phi, c), (_, a2, _, _, _) in zip(
                gait.DIRECTION_TABLES[name], ours, strict=False):
            rows.append({"Gait": f"({letter}) {name}", "Joint": f"{joint} ({LEG_JOINTS[joint]})",
                         "A, thesis (deg)": _plain(a), "A, ours (deg)": _plain(a2),
                         "T (s)": _plain(period), "φ (rad)": _phase(phi), "C (deg)": _plain(c)})
        for joint, a2, period, phi, c in extra:  # the hip yaw-pitch overlay, if any
            rows.append({"Gait": f"({letter}) {name}", "Joint": f"{joint} ({LEG_JOINTS[joint]})",
                         "A, thesis (deg)": tables.MISSING, "A, ours (deg)": _plain(a2),
                         "T (s)": _plain(period), "φ (rad)": _phase(phi), "C (deg)": _plain(c)})
    return _frame(rows)


def parameter_table() -> pd.DataFrame:
    """The body's and the gait's free parameters: the published ('literal') and calibrated."""
    values = {}
    for variant in ("literal", "calibrated"):
        merged = dataclasses.asdict(gait.gait_parameters(variant))
        merged.update(dataclasses.asdict(walker.walker_config(variant)))
        if merged["lateral_hip_pitch_offset"] is None:
            merged["lateral_hip_pitch_offset"] = merged["hip_pitch_offset"]
        merged["timestep"] *= 1000.0
        values[variant] = merged
    rows = []
    for key, label in BODY_AND_GAIT_PARAMETERS:
        lit, cal = values["literal"][key], values["calibrated"][key]
        rows.append({"Parameter": label,
                     "Thesis / 2008 Nao": _plain(round(lit, 2)),
                     "Calibrated": _plain(round(cal, 2))})
    return _frame(rows)


# ------------------------------------------------------------------------- the calibration
def _best(frame: pd.DataFrame, n: int) -> pd.DataFrame:
    return frame.sort_values("score", ascending=False).head(n)


def sagittal_table(stage1: pd.DataFrame, n: int = 8) -> pd.DataFrame:
    """Stage 1's ``n`` best settings (calibration_sagittal.csv), best first."""
    rows = []
    for _, r in _best(stage1, n).iterrows():
        rows.append({"Stepping, sagittal scale": f"{_plain(r.step_scale)}, "
                                                 f"{_plain(r.sagittal_scale)}",
                     "Hip pitch C (deg)": _plain(r.hip_pitch_offset),
                     "Sole scale": _plain(r.foot_scale),
                     "Servo gain (N·m·s/rad)": _plain(r.servo_gain),
                     "Forward, backward (m)": f"{_num(r.forward_along_mean, 3)}, "
                                              f"{_num(r.backward_along_mean, 3)}",
                     "Falls": _percent(r.fall_rate, 0), "Score (m)": _num(r.score, 3)})
    return _frame(rows)


def lateral_table(stage2: pd.DataFrame, n: int = 8) -> pd.DataFrame:
    """Stage 2's ``n`` best settings (calibration_lateral.csv), best first."""
    rows = []
    for _, r in _best(stage2, n).iterrows():
        overlay = (_plain(r.turn_overlay) if r.turn_overlay == 0
                   else f"{_plain(r.turn_overlay)}, φ = {_phase(r.turn_phase)}")
        rows.append({"Sideways scale": _plain(r.lateral_scale),
                     "Sideways hip pitch C (deg)": _plain(r.lateral_hip_pitch_offset),
                     "Hip yaw-pitch overlay A (deg)": overlay,
                     "Left, right (m)": f"{_num(r.left_along_mean, 3)}, "
                                        f"{_num(r.right_along_mean, 3)}",
                     "Turn left, right (deg)": f"{_num(r.left_turn_mean, 1)}, "
                                               f"{_num(r.right_turn_mean, 1)}",
                     "Falls": _percent(r.fall_rate, 0), "Score (m)": _num(r.score, 3)})
    return _frame(rows)


def long_chain_margin(row) -> float:
    """Stage 4's margin to the nearest target (``report.long_score``).

    The least of each gait's distance over its target, minus 1, and of each gait's
    (20° − mean absolute turn) / 20°.
    """
    from hrl.envs.field3d import report

    ratios = [row[f"{g}_along_mean"] / report.TARGET_ALONG[g] for g in gait.GAIT_NAMES]
    turn = max(row[f"{g}_abs_turn_mean"] for g in gait.GAIT_NAMES)
    return float(min(min(ratios) - 1.0,
                     (report.MAX_MEAN_TURN_DEG - turn) / report.MAX_MEAN_TURN_DEG))


def long_chain_table(stage4: pd.DataFrame, n: int = 12) -> pd.DataFrame:
    """Stage 4's ``n`` best settings (calibration_longchain.csv), best first."""
    rows = []
    for _, r in _best(stage4, n).iterrows():
        along = ", ".join(_num(r[f"{g}_along_mean"], 2) for g in gait.GAIT_NAMES)
        rows.append({"Stepping, sagittal, sideways scale":
                     ", ".join(_plain(r[k]) for k in ("step_scale", "sagittal_scale",
                                                      "lateral_scale")),
                     "Sideways hip pitch C (deg)": _plain(r.lateral_hip_pitch_offset),
                     "Forward, backward, left, right (m)": along,
                     "Mean absolute turn left, right (deg)": f"{_num(r.left_abs_turn_mean, 1)}, "
                                                      f"{_num(r.right_abs_turn_mean, 1)}",
                     "Falls: all, right": f"{_percent(r.fall_rate)}, "
                                          f"{_percent(r.right_fall_rate)}",
                     "Margin to the nearest target": _percent(long_chain_margin(r), 0)})
    return _frame(rows)


def lateral_turn_plot(stage2: pd.DataFrame):
    """Stage 2's mean turn of the left gait against its scale, one line per sideways hip pitch."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for h, d in stage2.groupby("lateral_hip_pitch_offset"):
        d0 = d[d.turn_overlay == 0].sort_values("lateral_scale")
        ax.plot(d0.lateral_scale, d0.left_turn_mean, "o-", label=f"hip pitch C = {h:.0f}°")
    ax.axhspan(-20, 20, color="0.9", label="|turn| < 20°")
    ax.set_xlabel("sideways overlay scale")
    ax.set_ylabel("mean turn per 'left' option (deg)")
    ax.legend(fontsize=7, ncols=2)
    fig.tight_layout()
    return fig


def gait_cycle_plot(cycle: pd.DataFrame):
    """One 0.5-s cycle of the left hip, knee and ankle pitch: commanded and achieved angles."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(10, 3.2), sharex=True)
    for ax, (joint, what) in zip(axes, (("LLEG2", "hip pitch"), ("LLEG4", "knee"),
                                        ("LLEG5", "ankle pitch")), strict=True):
        for variant, colour in (("literal", "tab:blue"), ("calibrated", "tab:red")):
            d = cycle[(cycle.joint == joint) & (cycle.variant == variant)]
            ax.plot(d.t, d.commanded_deg, "--", color=colour,
                    label=f"{VARIANTS[variant]}, commanded")
            ax.plot(d.t, d.achieved_deg, "-", color=colour,
                    label=f"{VARIANTS[variant]}, achieved")
        ax.set_title(f"{joint} ({what})", fontsize=10)
        ax.set_xlabel("time in the cycle (s)")
    axes[0].set_ylabel("angle (deg)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncols=4, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    return fig


# ------------------------------------------------------------------------- the physics step
def timestep_table(check: pd.DataFrame) -> pd.DataFrame:
    """The chosen gait and the stand-ups at each physics step (timestep_check.csv)."""
    check = check.sort_values("timestep")
    steps = [f"{_plain(round(1000 * t, 2))} ms" for t in check.timestep]
    measures: list[tuple[str, list[str]]] = []
    for g in gait.GAIT_NAMES:
        measures.append((f"{g}: along (m)", [_pm(r[f"{g}_along_mean"], r[f"{g}_along_sd"])
                                            for _, r in check.iterrows()]))
    for g in gait.GAIT_NAMES:
        measures.append((f"{g}: mean absolute turn (deg)", [_num(r[f"{g}_abs_turn_mean"], 1)
                                                    for _, r in check.iterrows()]))
    measures += [
        ("Falls", [_percent(x) for x in check.fall_rate]),
        ("Stand-ups from the back, front", [f"{_percent(b, 0)}, {_percent(f, 0)}" for b, f in
                                            zip(check.standup_back_success,
                                                check.standup_front_success, strict=True)]),
        ("Simulated s per CPU s", [tables.whole(x) for x in check.sim_speed_cpu]),
        ("Load average", [_num(x, 2) for x in check.load]),
    ]
    return _frame([{"Measure": label, **dict(zip(steps, cells, strict=True))}
                   for label, cells in measures])


# ------------------------------------------------------------------------- the stand-ups
def front_grid_table(grid: pd.DataFrame) -> pd.DataFrame:
    """The front motion's grid (standup_front_grid.csv): ankle and hip yaw-pitch in the tuck."""
    return _frame([{"Ankle pitch in the tuck (deg)": _plain(r.tuck_ankle_pitch),
                    "Hip yaw-pitch in the tuck (deg)": _plain(r.tuck_hip_yaw_pitch),
                    "Lying poses": tables.whole(r.poses), "Got up": _percent(r.success, 0)}
                   for _, r in grid.iterrows()])


#: The roll-over search's stages (standup_search.csv's ``stage``) as the chapter describes them.
SEARCH_STAGES = {"random": "random search", "add-tuck": "hill climb, a third (tuck) pose added",
                 "add-relax": "hill climb, a return to rest added", "refine": "hill climb, refined"}


def search_table(search: pd.DataFrame) -> pd.DataFrame:
    """The roll-over search (standup_search.csv) per stage: evaluations, best results."""
    rows = []
    for stage, d in search.groupby("stage", sort=False):
        rows.append({"Stage": SEARCH_STAGES.get(stage, stage),
                     "Motions tried": tables.whole(len(d)),
                     "Best share left face down": _percent(d.frac.max(), 0),
                     "Best score": _num(d.score.max(), 3)})
    return _frame(rows)


def standup_summary(ups: pd.DataFrame) -> pd.DataFrame:
    """Attempts, successes, rate and mean seconds per body, motion set and start (standups.csv).

    After a real fall (a fall in the gait's chains, or a push while walking) the start also says
    how the robot lay.
    """
    ups = ups.copy()
    real = ups.start.isin(["gait fall", "pushed while walking"])
    ups["how"] = np.where(real, ups.start + ", lying on its " + ups.side, ups.start)
    ups["success"] = ups.success.map(lambda v: str(v).strip().lower() in ("true", "1", "1.0"))
    rows = []
    for (variant, motions, how), d in ups.groupby(["variant", "motions", "how"], sort=False):
        rows.append({"Body": VARIANTS.get(variant, variant),
                     "Motions": MOTIONS.get(motions, motions), "Start": how,
                     "Attempts": tables.whole(len(d)),
                     "Got up": tables.whole(int(d.success.sum())),
                     "Rate": _percent(d.success.mean(), 0),
                     "Mean time (s)": tables.sig(float(d.seconds.mean()))})
    return _frame(rows)


# ------------------------------------------------------------------------- the gait report
def gait_report_table(report: pd.DataFrame, targets: Mapping[str, float]) -> pd.DataFrame:
    """Per gait and variant: distance along and across, mean |turn| and falls per 2-s option."""
    rows = []
    for g in gait.GAIT_NAMES:
        for _, r in report.iterrows():
            rows.append({"Gait": g, "Body and gait": VARIANTS.get(r.variant, r.variant),
                         "Target along (m)": f"≥ {_plain(targets[g])}",
                         "Along (m)": _pm(r[f"{g}_along_mean"], r[f"{g}_along_sd"]),
                         "Across (m)": _pm(r[f"{g}_across_mean"], r[f"{g}_across_sd"]),
                         "Mean absolute turn (deg)": _num(r[f"{g}_abs_turn_mean"], 1),
                         "Falls": _percent(r[f"{g}_fall_rate"])})
    return _frame(rows)


#: The gait report's other measures (gait_report.csv), readable, and how each prints.
REPORT_MEASURES: tuple[tuple[str, str, str], ...] = (
    ("fall_rate", "Falls per option, open ground", "percent"),
    ("open_falls", "Falls on open ground", "whole"),
    ("open_assisted", "Assisted stand-ups on open ground", "whole"),
    ("wall_options", "Options walking forward into a wall", "whole"),
    ("wall_fall_rate", "Falls per option, into a wall", "percent"),
    ("wall_standup_attempts", "Stand-up attempts, into a wall", "whole"),
    ("wall_standups", "Stand-ups that got up, into a wall", "whole"),
    ("wall_assisted", "Assisted stand-ups, into a wall", "whole"),
    ("sim_speed", "Simulated s per wall-clock s", "whole"),
    ("sim_speed_cpu", "Simulated s per CPU s", "whole"),
    ("load_before", "Load average before the speed test", "2"),
    ("load_after", "Load average after the speed test", "2"),
)


def report_measures_table(report: pd.DataFrame) -> pd.DataFrame:
    """Falls, walking into a wall and the speed of simulation, one column per variant."""
    rows = []
    for key, label, how in REPORT_MEASURES:
        row = {"Measure": label}
        for _, r in report.iterrows():
            x = float(r[key])
            row[VARIANTS.get(r.variant, r.variant).capitalize()] = (
                _percent(x) if how == "percent" else tables.whole(x) if how == "whole"
                else _num(x, int(how)))
        rows.append(row)
    return _frame(rows)


#: A repeat of the speed test counts as made on a quiet machine under this load average.
QUIET_LOAD = 1.0


def quiet_speeds(speed: pd.DataFrame) -> pd.DataFrame:
    """Median simulated seconds per wall and per CPU second of the quiet repeats, per step."""
    quiet = speed[speed.load_before < QUIET_LOAD]
    rows = []
    for step, d in quiet.groupby("timestep"):
        rows.append({"Physics step": f"{_plain(round(1000 * step, 2))} ms",
                     "Quiet repeats": tables.whole(len(d)),
                     "Simulated s per wall s (median)": tables.whole(d.sim_speed.median()),
                     "Simulated s per CPU s (median)": tables.whole(d.sim_speed_cpu.median())})
    return _frame(rows)


def speed_table(speed: pd.DataFrame) -> pd.DataFrame:
    """Every repeat of the speed test (speed.csv)."""
    return _frame([{"Date (UTC)": str(r.date)[:16].replace("T", " "),
                    "Repeat": tables.whole(r["repeat"]),
                    "Physics step": f"{_plain(round(1000 * r.timestep, 2))} ms",
                    "Simulated s per wall s": tables.whole(r.sim_speed),
                    "Simulated s per CPU s": tables.whole(r.sim_speed_cpu),
                    "Load average before": _num(r.load_before, 2)}
                   for _, r in speed.iterrows()])
