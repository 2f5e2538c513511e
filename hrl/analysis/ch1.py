"""Chapter 1's tables: read from the model, the gait tables and the measurements.

The measurements (the tasks of :mod:`hrl.jobs.field3d`) cache raw rows and arrays under
``data/field3d-NAME/``; the functions here summarise them (the per-variant statistics of the
gait report, the stand-up rates), and :mod:`hrl.analysis.ch1_figures` draws them. Every table
function takes what it shows (the model, or the rows of a measurement as ``store.load_runs``
gives them) and returns a frame of text cells with readable headers and units, for
:func:`hrl.analysis.tables.markdown`. Numbers are printed as the thesis prints them (three
significant figures through :mod:`hrl.analysis.tables`); a value that does not exist prints as
:data:`~hrl.analysis.tables.MISSING` and the chapter's caption says why.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np
import pandas as pd

from hrl.analysis import tables
from hrl.analysis.tables import fixed, percent, phase, pm, setting
from hrl.envs.field3d import gait, walker
from hrl.jobs.field3d import measure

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
                     "Range, ours (deg)": f"{fixed(lo, 0)} .. {fixed(hi, 0)}",
                     "Range, thesis (deg)": f"{setting(t_lo)} .. {setting(t_hi)}"})
    return _frame(rows)


# ------------------------------------------------------------------------- the gait
def stepping_table(params: gait.GaitParameters) -> pd.DataFrame:
    """Table 1.2: the stepping pattern, the thesis's terms beside the ones ``params`` give."""
    ours = gait.leg_terms("forward", params)[:len(gait.STEPPING_TABLE)]
    sideways = gait.leg_terms("left", params)[:len(gait.STEPPING_TABLE)]
    rows = []
    for (joint, a, period, phi, c), (_, a2, _, _, c2), (_, _, _, _, c3) in zip(
            gait.STEPPING_TABLE, ours, sideways, strict=True):
        c_ours = setting(c2) if c2 == c3 else f"{setting(c2)} ({setting(c3)} sideways)"
        rows.append({"Joint": f"{joint} ({LEG_JOINTS[joint]})",
                     "A, thesis (deg)": setting(a), "A, ours (deg)": setting(a2),
                     "T (s)": setting(period), "φ (rad)": phase(phi),
                     "C, thesis (deg)": setting(c), "C, ours (deg)": c_ours})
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
                         "A, thesis (deg)": setting(a), "A, ours (deg)": setting(a2),
                         "T (s)": setting(period), "φ (rad)": phase(phi), "C (deg)": setting(c)})
        for joint, a2, period, phi, c in extra:  # the hip yaw-pitch overlay, if any
            rows.append({"Gait": f"({letter}) {name}", "Joint": f"{joint} ({LEG_JOINTS[joint]})",
                         "A, thesis (deg)": tables.MISSING, "A, ours (deg)": setting(a2),
                         "T (s)": setting(period), "φ (rad)": phase(phi), "C (deg)": setting(c)})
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
                     "Thesis / 2008 Nao": setting(round(lit, 2)),
                     "Calibrated": setting(round(cal, 2))})
    return _frame(rows)


# ------------------------------------------------------------------------- the calibration
def _best(frame: pd.DataFrame, n: int) -> pd.DataFrame:
    return frame.sort_values("score", ascending=False, kind="stable").head(n)


def sagittal_table(stage1: pd.DataFrame, n: int = 8) -> pd.DataFrame:
    """Stage 1's ``n`` best settings (field3d-calibration-sagittal), best first."""
    rows = []
    for _, r in _best(stage1, n).iterrows():
        rows.append({"Stepping, sagittal scale": f"{setting(r.step_scale)}, "
                                                 f"{setting(r.sagittal_scale)}",
                     "Hip pitch C (deg)": setting(r.hip_pitch_offset),
                     "Sole scale": setting(r.foot_scale),
                     "Servo gain (N·m·s/rad)": setting(r.servo_gain),
                     "Forward, backward (m)": f"{fixed(r.forward_along_mean, 3)}, "
                                              f"{fixed(r.backward_along_mean, 3)}",
                     "Falls": percent(r.fall_rate, 0), "Score (m)": fixed(r.score, 3)})
    return _frame(rows)


def lateral_table(stage2: pd.DataFrame, n: int = 8) -> pd.DataFrame:
    """Stage 2's ``n`` best settings (field3d-calibration-lateral), best first."""
    rows = []
    for _, r in _best(stage2, n).iterrows():
        overlay = (setting(r.turn_overlay) if r.turn_overlay == 0
                   else f"{setting(r.turn_overlay)}, φ = {phase(r.turn_phase)}")
        rows.append({"Sideways scale": setting(r.lateral_scale),
                     "Sideways hip pitch C (deg)": setting(r.lateral_hip_pitch_offset),
                     "Hip yaw-pitch overlay A (deg)": overlay,
                     "Left, right (m)": f"{fixed(r.left_along_mean, 3)}, "
                                        f"{fixed(r.right_along_mean, 3)}",
                     "Turn left, right (deg)": f"{fixed(r.left_turn_mean, 1)}, "
                                               f"{fixed(r.right_turn_mean, 1)}",
                     "Falls": percent(r.fall_rate, 0), "Score (m)": fixed(r.score, 3)})
    return _frame(rows)


def long_chain_table(stage4: pd.DataFrame, n: int = 12) -> pd.DataFrame:
    """Stage 4's ``n`` best settings (field3d-calibration-longchain), best first."""
    rows = []
    for _, r in _best(stage4, n).iterrows():
        along = ", ".join(fixed(r[f"{g}_along_mean"], 2) for g in gait.GAIT_NAMES)
        rows.append({"Stepping, sagittal, sideways scale":
                     ", ".join(setting(r[k]) for k in ("step_scale", "sagittal_scale",
                                                      "lateral_scale")),
                     "Sideways hip pitch C (deg)": setting(r.lateral_hip_pitch_offset),
                     "Forward, backward, left, right (m)": along,
                     "Mean absolute turn left, right (deg)": f"{fixed(r.left_abs_turn_mean, 1)}, "
                                                      f"{fixed(r.right_abs_turn_mean, 1)}",
                     "Falls: all, right": f"{percent(r.fall_rate)}, "
                                          f"{percent(r.right_fall_rate)}",
                     "Margin to the nearest target": percent(measure.target_margin(r), 0)})
    return _frame(rows)


# ------------------------------------------------------------------------- the engine's records
def with_units(rows: pd.DataFrame, manifest: Mapping) -> pd.DataFrame:
    """``rows`` with what the manifest records of each unit (its ``seed``).

    Adds ``load_average`` (the machine's, averaged over the unit's start and end) and
    ``finished`` (when the unit was written, UTC).
    """
    units = manifest["seeds"]
    out = rows.copy()
    out["load_average"] = [float(units[str(s)]["load_average"]) for s in rows.seed]
    out["finished"] = [str(units[str(s)]["finished"]) for s in rows.seed]
    return out


# ------------------------------------------------------------------------- the physics step
def timestep_table(check: pd.DataFrame) -> pd.DataFrame:
    """The chosen gait and the stand-ups at each physics step (field3d-timestep-check).

    ``check``: its rows :func:`with_units` (for the load average).
    """
    check = check.sort_values("timestep")
    steps = [f"{setting(round(1000 * t, 2))} ms" for t in check.timestep]
    measures: list[tuple[str, list[str]]] = []
    for g in gait.GAIT_NAMES:
        measures.append((f"{g}: along (m)", [pm(r[f"{g}_along_mean"], r[f"{g}_along_sd"])
                                            for _, r in check.iterrows()]))
    for g in gait.GAIT_NAMES:
        measures.append((f"{g}: mean absolute turn (deg)", [fixed(r[f"{g}_abs_turn_mean"], 1)
                                                    for _, r in check.iterrows()]))
    measures += [
        ("Falls", [percent(x) for x in check.fall_rate]),
        ("Stand-ups from the back, front", [f"{percent(b, 0)}, {percent(f, 0)}" for b, f in
                                            zip(check.standup_back_success,
                                                check.standup_front_success, strict=True)]),
        ("Simulated s per CPU s", [tables.whole(x) for x in
                                   check.simulated_seconds / check.cpu_seconds]),
        ("Load average", [fixed(x, 2) for x in check.load_average]),
    ]
    return _frame([{"Measure": label, **dict(zip(steps, cells, strict=True))}
                   for label, cells in measures])


# ------------------------------------------------------------------------- the stand-ups
def front_grid_table(grid: pd.DataFrame) -> pd.DataFrame:
    """The front motion's grid (field3d-standup-front-grid): the tuck's ankle, hip yaw-pitch."""
    return _frame([{"Ankle pitch in the tuck (deg)": setting(r.tuck_ankle_pitch),
                    "Hip yaw-pitch in the tuck (deg)": setting(r.tuck_hip_yaw_pitch),
                    "Lying poses": tables.whole(r.poses), "Got up": percent(r.success, 0)}
                   for _, r in grid.iterrows()])


#: The roll-over search's stages (field3d-standup-search's ``stage``) as the chapter says them.
SEARCH_STAGES = {"random": "random search", "add-tuck": "hill climb, a third (tuck) pose added",
                 "add-relax": "hill climb, a return to rest added", "refine": "hill climb, refined"}


def search_table(search: pd.DataFrame) -> pd.DataFrame:
    """The roll-over search (field3d-standup-search) per stage: evaluations, best results."""
    rows = []
    for stage, d in search.groupby("stage", sort=False):
        rows.append({"Stage": SEARCH_STAGES.get(stage, stage),
                     "Motions tried": tables.whole(len(d)),
                     "Best share left face down": percent(d.frac.max(), 0),
                     "Best score": fixed(d.score.max(), 3)})
    return _frame(rows)


def _truth(values: pd.Series) -> pd.Series:
    """Booleans of a column read back from CSV (True/False, 1/0, or text)."""
    return values.map(lambda v: str(v).strip().lower() in ("true", "1", "1.0"))


def standup_attempts(open_ground: pd.DataFrame, standups: pd.DataFrame) -> pd.DataFrame:
    """Every stand-up attempt, one row each: variant, motions, start, side, success, seconds.

    Per variant, the attempts after the falls on open ground (start 'gait fall',
    field3d-open-ground's ``attempt<i>_*`` columns) come first, then the trials of
    field3d-standups in their order.
    """
    parts = []
    for variant in dict.fromkeys([*open_ground.variant, *standups.variant]):
        fell = open_ground[(open_ground.variant == variant) & _truth(open_ground.fell)]
        attempts = []
        for _, r in fell.iterrows():
            for i in range(int(r.attempts)):
                attempts.append({"variant": variant, "motions": "adapted", "start": "gait fall",
                                 "attempt": i, "side": r[f"attempt{i}_side"],
                                 "turns": r[f"attempt{i}_turns"],
                                 "success": r[f"attempt{i}_success"],
                                 "seconds": r[f"attempt{i}_sim_seconds"]})
        parts.append(pd.DataFrame(attempts, columns=["variant", "motions", "start", "attempt",
                                                     "side", "turns", "success", "seconds"]))
        trials = standups[standups.variant == variant]
        parts.append(pd.DataFrame({"variant": variant, "motions": trials.motions,
                                   "start": trials.start, "attempt": 0, "side": trials.side,
                                   "turns": trials.turns, "success": trials.success,
                                   "seconds": trials.sim_seconds}))
    out = pd.concat(parts, ignore_index=True)
    out["success"] = _truth(out.success)
    return out


def standup_summary(ups: pd.DataFrame) -> pd.DataFrame:
    """Attempts, successes, rate and mean seconds per body, motion set and start.

    ``ups``: one row per attempt (:func:`standup_attempts`). After a real fall (a fall in the
    gait's chains, or a push while walking) the start also says how the robot lay.
    """
    ups = ups.copy()
    real = ups.start.isin(["gait fall", "pushed while walking"])
    ups["how"] = np.where(real, ups.start + ", lying on its " + ups.side, ups.start)
    ups["success"] = _truth(ups.success)
    rows = []
    for (variant, motions, how), d in ups.groupby(["variant", "motions", "how"], sort=False):
        rows.append({"Body": VARIANTS.get(variant, variant),
                     "Motions": MOTIONS.get(motions, motions), "Start": how,
                     "Attempts": tables.whole(len(d)),
                     "Got up": tables.whole(int(d.success.sum())),
                     "Rate": percent(d.success.mean(), 0),
                     "Mean time (s)": tables.sig(float(d.seconds.mean()))})
    return _frame(rows)


def success_rate(ups: pd.DataFrame, variant: str, motions: str, start: str | None = None
                 ) -> float:
    """The share of attempts of a variant, motion set and start (every start if None) that got up.

    ``ups``: one row per attempt (:func:`standup_attempts`); not a number if there are none.
    """
    d = ups[(ups.variant == variant) & (ups.motions == motions)
            & ((ups.start == start) if start is not None else True)]
    return float(d.success.mean()) if len(d) else float("nan")


# ------------------------------------------------------------------------- the gait report
def option_records(options: pd.DataFrame) -> list[measure.OptionRecord]:
    """The rows of field3d-open-ground as the options' records."""
    return [measure.OptionRecord(r.gait, float(r.along), float(r.across), float(r.turn),
                                 bool(f))
            for r, f in zip(options.itertuples(), _truth(options.fell), strict=True)]


def gait_statistics(options: pd.DataFrame) -> pd.DataFrame:
    """Per variant, :func:`measure.summarise` of its options on open ground (one row each)."""
    return pd.DataFrame([{"variant": variant, **measure.summarise(option_records(d))}
                         for variant, d in options.groupby("variant", sort=False)])


def gait_report_table(report: pd.DataFrame, targets: Mapping[str, float]) -> pd.DataFrame:
    """Per gait and variant: distance along and across, mean |turn| and falls per 2-s option.

    ``report``: :func:`gait_statistics`.
    """
    rows = []
    for g in gait.GAIT_NAMES:
        for _, r in report.iterrows():
            rows.append({"Gait": g, "Body and gait": VARIANTS.get(r.variant, r.variant),
                         "Target along (m)": f"≥ {setting(targets[g])}",
                         "Along (m)": pm(r[f"{g}_along_mean"], r[f"{g}_along_sd"]),
                         "Across (m)": pm(r[f"{g}_across_mean"], r[f"{g}_across_sd"]),
                         "Mean absolute turn (deg)": fixed(r[f"{g}_abs_turn_mean"], 1),
                         "Falls": percent(r[f"{g}_fall_rate"])})
    return _frame(rows)


def speeds(speed: pd.DataFrame) -> pd.DataFrame:
    """The speed test's rows with their speeds: simulated seconds per wall and per CPU second."""
    return speed.assign(sim_speed=speed.simulated_seconds / speed.seconds,
                        sim_speed_cpu=speed.simulated_seconds / speed.cpu_seconds)


def report_measures(options: pd.DataFrame, wall: pd.DataFrame, speed: pd.DataFrame
                    ) -> pd.DataFrame:
    """Per variant: falls on open ground, walking into a wall, and the speed of simulation.

    ``options``: field3d-open-ground's rows; ``wall``: field3d-wall's; ``speed``:
    field3d-speed's :func:`with_units`, of which each variant's repeats at its own physics
    step count (their medians).
    """
    rows = []
    for variant, d in options.groupby("variant", sort=False):
        fell = _truth(d.fell)
        w = wall[wall.variant == variant]
        step = walker.walker_config(variant).timestep
        s = speeds(speed[(speed.variant == variant) & np.isclose(speed.timestep, step)])
        rows.append({"variant": variant, "fall_rate": fell.mean(),
                     "open_falls": int(fell.sum()),
                     "open_assisted": int(_truth(d.assisted).sum()),
                     "wall_options": len(w), "wall_fall_rate": _truth(w.fell).mean(),
                     "wall_standup_attempts": int(w.attempts.sum()),
                     "wall_standups": int(w.standups.sum()),
                     "wall_assisted": int(_truth(w.assisted).sum()),
                     "sim_speed": s.sim_speed.median(), "sim_speed_cpu": s.sim_speed_cpu.median(),
                     "load": s.load_average.median()})
    return pd.DataFrame(rows)


#: The gait report's other measures (:func:`report_measures`), readable, and how each prints.
REPORT_MEASURES: tuple[tuple[str, str, str], ...] = (
    ("fall_rate", "Falls per option, open ground", "percent"),
    ("open_falls", "Falls on open ground", "whole"),
    ("open_assisted", "Assisted stand-ups on open ground", "whole"),
    ("wall_options", "Options walking forward into a wall", "whole"),
    ("wall_fall_rate", "Falls per option, into a wall", "percent"),
    ("wall_standup_attempts", "Stand-up attempts, into a wall", "whole"),
    ("wall_standups", "Stand-ups that got up, into a wall", "whole"),
    ("wall_assisted", "Assisted stand-ups, into a wall", "whole"),
    ("sim_speed", "Simulated s per wall-clock s (median)", "whole"),
    ("sim_speed_cpu", "Simulated s per CPU s (median)", "whole"),
    ("load", "Load average during the speed test (median)", "2"),
)


def report_measures_table(report: pd.DataFrame) -> pd.DataFrame:
    """Falls, walking into a wall and the speed of simulation, one column per variant.

    ``report``: :func:`report_measures`.
    """
    rows = []
    for key, label, how in REPORT_MEASURES:
        row = {"Measure": label}
        for _, r in report.iterrows():
            x = float(r[key])
            row[VARIANTS.get(r.variant, r.variant).capitalize()] = (
                percent(x) if how == "percent" else tables.whole(x) if how == "whole"
                else fixed(x, int(how)))
        rows.append(row)
    return _frame(rows)


#: A repeat of the speed test counts as made on a quiet machine under this load average.
QUIET_LOAD = 1.0


def quiet_speeds(speed: pd.DataFrame) -> pd.DataFrame:
    """Median simulated seconds per wall and per CPU second of the quiet repeats, per step.

    ``speed``: field3d-speed's rows :func:`with_units`, of the calibrated body; a step without
    quiet repeats shows none and no medians.
    """
    speed = speeds(speed)
    rows = []
    for step, d in speed.groupby("timestep"):
        quiet = d[d.load_average < QUIET_LOAD]

        def median(column, q=quiet):
            return tables.whole(q[column].median()) if len(q) else tables.MISSING

        rows.append({"Physics step": f"{setting(round(1000 * step, 2))} ms",
                     "Quiet repeats": tables.whole(len(quiet)),
                     "Simulated s per wall s (median)": median("sim_speed"),
                     "Simulated s per CPU s (median)": median("sim_speed_cpu")})
    return _frame(rows)


def speed_table(speed: pd.DataFrame) -> pd.DataFrame:
    """Every repeat of the speed test (field3d-speed's rows :func:`with_units`)."""
    return _frame([{"Body and gait": VARIANTS.get(r.variant, r.variant),
                    "Finished (UTC)": str(r.finished)[:16].replace("T", " "),
                    "Repeat": tables.whole(r["repeat"]),
                    "Physics step": f"{setting(round(1000 * r.timestep, 2))} ms",
                    "Simulated s per wall s": tables.whole(r.sim_speed),
                    "Simulated s per CPU s": tables.whole(r.sim_speed_cpu),
                    "Load average": fixed(r.load_average, 2)}
                   for _, r in speeds(speed).iterrows()])
