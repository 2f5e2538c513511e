"""Tests of the humanoid's measurements: their objectives by hand, their tasks, and the chain of
the calibration's and the stand-up search's stages in the cached results."""

import dataclasses
import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from hrl import registry  # noqa: E402
from hrl.engine import seedfiles, store  # noqa: E402
from hrl.envs.field3d import gait, standup, walker  # noqa: E402
from hrl.jobs.field3d import calibration, measure, renders, report, standups  # noqa: E402
from hrl.jobs.measurement import Measurement  # noqa: E402
from hrl.registry.field3d import MEASUREMENTS  # noqa: E402

CALIBRATION_KEYS = ("step_scale", "sagittal_scale", "hip_pitch_offset", "foot_scale",
                    "servo_gain")


# ------------------------------------------------------------------------------ objectives
def test_long_score_prefers_fewer_falls_among_feasible():
    ok = {f"{g}_along_mean": 0.3 for g in gait.GAIT_NAMES}
    ok.update({f"{g}_abs_turn_mean": 10.0 for g in gait.GAIT_NAMES})
    ok.update({f"{g}_fall_rate": 0.0 for g in gait.GAIT_NAMES}, fall_rate=0.04, right_fall_rate=0.1)
    # Margins: distance 0.3/0.2 - 1 = 0.5, turn (20 - 10)/20 = 0.5.
    assert measure.long_score(ok) == pytest.approx(1 - (0.04 + 0.1) / 2 + 0.0005)
    assert measure.long_score(dict(ok, forward_along_mean=0.22)) == pytest.approx(
        1 - (0.04 + 0.1) / 2 + 0.0001)
    # Left at 0.05 m is half its 0.1 m target: infeasible, scored -(1 - 0.5).
    assert measure.long_score(dict(ok, left_along_mean=0.05)) == pytest.approx(-0.5)


def test_stage_score_ranks_feasible_above_infeasible():
    ok = {"forward_abs_turn_mean": 5.0, "backward_abs_turn_mean": 10.0,
          "forward_along_mean": 0.3, "backward_along_mean": 0.25, "fall_rate": 0.0}
    assert measure.stage_score(ok, ("forward", "backward")) == pytest.approx(0.25)
    # One fall in 16 options and a 30° turn: -(1/16 + 10/20) - 1.
    bad = dict(ok, fall_rate=1 / 16, backward_abs_turn_mean=30.0)
    assert measure.stage_score(bad, ("forward", "backward")) == pytest.approx(-1.5625)
    assert measure.stage_score(dict(ok, forward_along_mean=np.nan),
                               ("forward", "backward")) == -10.0


def test_combined_score_by_hand():
    ok = {f"{g}_along_mean": 0.3 for g in gait.GAIT_NAMES}
    ok.update({f"{g}_abs_turn_mean": 10.0 for g in gait.GAIT_NAMES}, fall_rate=0.04,
              left_along_mean=0.12)
    assert measure.combined_score(ok) == pytest.approx(1.2)  # left: 0.12 / 0.1
    # 10% falls, a 25° turn: -(0.1 + 5/20) - 1
    bad = dict(ok, fall_rate=0.1, right_abs_turn_mean=25.0)
    assert measure.combined_score(bad) == pytest.approx(-1.35)


# ------------------------------------------------------------------------------ the tasks
def test_grids_hold_every_setting_once_and_skip_moot_phases():
    lateral = MEASUREMENTS["field3d-calibration-lateral"].task
    settings = lateral.settings()
    # 5 scales x 6 hip pitches x (overlay 0 with phase 0, four overlays x two phases)
    assert len(settings) == lateral.units == 5 * 6 * (1 + 4 * 2) == 270
    assert len({tuple(s.items()) for s in settings}) == 270
    assert all(s["turn_phase"] == 0.0 for s in settings if s["turn_overlay"] == 0.0)
    assert all(dict(calibration.SAGITTAL_CHOICE).items() <= s.items() for s in settings)
    assert MEASUREMENTS["field3d-calibration-sagittal"].task.units == 4 * 6 * 3 * 2 * 2
    assert MEASUREMENTS["field3d-calibration-longchain"].task.units == 32


def test_split_setting_refuses_unknown_keys():
    body, params = calibration.split_setting({"servo_gain": 7.0, "lateral_scale": 2.0})
    assert body.servo_gain == 7.0 and params.lateral_scale == 2.0
    with pytest.raises(ValueError, match="unknown setting keys"):
        calibration.split_setting({"servo": 7.0})


def test_roll_frames_and_motion_by_hand():
    p = {f"{x}_{n}": v for x, v in (("a", 10.0), ("b", 20.0), ("c", 30.0))
         for n in standup.ROLL_JOINTS}
    p.update(t1=0.2, t2=0.3, t3=0.4, t4=0.5)
    frames, length = standups.roll_frames(p, "abc-rest")
    assert [t for t, _ in frames] == pytest.approx([0.0, 0.2, 0.5, 0.9, 1.4, 1.9])
    assert length == pytest.approx(1.9)
    motion = standups.frames_to_motion(frames)
    # LARM1 rests at -90: it starts there, reaches each pose, returns to rest and holds it
    assert [a for _, a in motion["LARM1"]] == [-90.0, 10.0, 20.0, 30.0, -90.0, -90.0]
    assert standups.roll_frames(p, "ab-rest")[1] == 2.5 and standups.roll_frames(p, "abc")[1] == 3.5


def test_roll_search_stages_start_from_the_previous_best_with_their_additions():
    search = MEASUREMENTS["field3d-standup-search"].task
    assert search.units == 4 and search.start(0) is None
    tuck = search.start(1)
    assert {k: tuck[k] for k in tuck if k.startswith("c_")} == {
        "c_" + n: v for n, v in search.tuck}
    assert tuck["t3"] == min(dict(search.starts[0])["t3"], 0.8)
    assert search.start(2)["t4"] == search.relax and search.start(3) == dict(search.starts[2])
    with pytest.raises(ValueError, match="4 stages need 3 starts"):
        dataclasses.replace(search, starts=search.starts[:2])


def test_front_motion_sets_the_tuck():
    motion = standups.front_motion(10.0, -20.0)
    ankles = [a for _, a in motion["LEG5"]]
    assert standup.FRONT_TUCK_ANKLE not in ankles and 10.0 in ankles
    assert -89.0 not in [a for _, a in motion["LEG1"]]
    assert standups.front_motion(standup.FRONT_TUCK_ANKLE, -89.0) == standup.FROM_FRONT


def test_every_measurement_is_registered_with_a_plain_config():
    found = registry.measurements()
    assert list(found) == [*MEASUREMENTS, "field3d-videos"]
    assert all(n.startswith("field3d-") for n in found)
    for name, m in found.items():
        assert registry.get(name) is m and m.seeds == m.task.units > 0
        assert json.loads(json.dumps(m.config()))["task_type"] == type(m.task).__name__
        assert any(w in m.description for w in ("Table", "Fig", "chapter")), name


def test_a_small_grid_gives_the_same_rows_in_any_order():
    task = calibration.PairGrid(axes=(("sagittal_scale", (1.0, 3.0)),),
                                gaits=("forward", "backward"), base=(("step_scale", 2.5),),
                                options=3)
    later = task.run(1)[0]
    rows = pd.concat([task.run(0)[0], task.run(1)[0]], ignore_index=True)
    pd.testing.assert_frame_equal(rows.iloc[[1]].reset_index(drop=True), later)
    assert list(rows.sagittal_scale) == [1.0, 3.0] and set(rows.step_scale) == {2.5}
    for _, r in rows.iterrows():
        assert r.score == pytest.approx(measure.stage_score(r, ("forward", "backward")))
        assert r.forward_n + r.backward_n == 3
    # the larger overlay walks farther forward
    assert rows.forward_along_mean[1] > rows.forward_along_mean[0] > -0.05


def test_open_ground_rows_record_every_recovery():
    task = report.OpenGround(variants=("calibrated",), chains=1, options=6)
    rows, arrays = task.run(0)
    assert arrays == {} and len(rows) == 6 and list(rows.option) == list(range(6))
    assert set(rows.gait) <= set(gait.GAIT_NAMES)
    for _, r in rows.iterrows():
        assert (r.attempts > 0) == r.fell
        assert r.attempts <= standup.MAX_ATTEMPTS
        assert r.standups == sum(r[f"attempt{i}_success"] is True for i in range(r.attempts))
    again, _ = task.run(0)
    pd.testing.assert_frame_equal(rows, again)


def test_speed_rows_are_time_like_where_they_vary():
    rows, _ = report.Speed(tests=(("calibrated", 1 / 150),), repeats=1, options=2).run(0)
    r = rows.iloc[0]
    assert r.simulated_seconds == 2 * gait.OPTION_DURATION
    assert r.seconds > 0 and r.cpu_seconds > 0
    varying = {"seconds", "cpu_seconds"}
    assert varying <= set(seedfiles.TIME_COLUMNS)


# ------------------------------------------------------------------------------ the caches
def cached(name):
    return store.load_runs(f"field3d-{name}")


def best(rows, keys):
    """The setting of the best-scoring row (the first of equals, in unit order)."""
    top = rows.sort_values(["seed", "run"]).loc[lambda d: d.score.idxmax()]
    return {k: float(top[k]) for k in keys}


def test_the_calibration_chain_holds_in_the_cached_stages():
    tasks = {n: MEASUREMENTS[f"field3d-calibration-{n}"].task
             for n in ("sagittal", "lateral", "combined", "longchain")}
    s1, s2, s3, s4 = (cached(f"calibration-{n}") for n in tasks)
    assert (best(s1, CALIBRATION_KEYS) == dict(tasks["lateral"].base)
            == dict(calibration.SAGITTAL_CHOICE))
    ranked = s1.sort_values("score", ascending=False, kind="stable").head(len(
        tasks["combined"].bodies))
    assert [tuple((k, float(r[k])) for k in CALIBRATION_KEYS) for _, r in ranked.iterrows()] == \
        list(tasks["combined"].bodies)
    sideways = [k for k, _ in tasks["combined"].sideways]
    assert best(s2, sideways) == dict(tasks["combined"].sideways)
    keys = [k for k, _ in tasks["longchain"].base]
    assert best(s3, keys) == dict(tasks["longchain"].base)
    chosen = best(s4, keys)
    # the final stage's best is the calibrated preset (calibrated at 5 ms; the task runs 1/150 s)
    preset = dataclasses.asdict(gait.gait_parameters("calibrated"))
    preset.update(dataclasses.asdict(walker.walker_config("calibrated")))
    assert chosen["turn_overlay"] == preset["turn_overlay"] == 0.0  # so that the phase is moot
    assert {k: v for k, v in chosen.items() if k != "turn_phase"} == {
        k: pytest.approx(preset[k]) for k in chosen if k != "turn_phase"}
    assert chosen == dict(calibration.CALIBRATED)
    assert dict(MEASUREMENTS["field3d-timestep-check"].task.setting) == chosen


def test_the_roll_search_chain_holds_in_the_cached_stages():
    search = MEASUREMENTS["field3d-standup-search"].task
    rows = cached("standup-search")
    bests = []
    for unit, (name, n_eval, *_) in enumerate(search.stages):
        d = rows[rows.seed == unit]
        assert set(d.stage) == {name} and len(d) == n_eval
        top = d.loc[d.score.idxmax()]
        bests.append({c: float(top[c]) for c in standups.ROLL_COLUMNS if pd.notna(top[c])})
        # each stage's first motion is its start
        if unit:
            first = d.iloc[0]
            assert {c: float(first[c]) for c in standups.ROLL_COLUMNS if pd.notna(first[c])} == \
                search.start(unit)
    assert bests[:-1] == [dict(s) for s in search.starts]
    assert bests[-1] == standup.ROLL_PARAMETERS


def test_the_cached_gait_report_covers_its_settings():
    options = cached("open-ground")
    task = MEASUREMENTS["field3d-open-ground"].task
    assert len(options) == len(task.variants) * task.chains * task.options
    standups = cached("standups")
    groups = MEASUREMENTS["field3d-standups"].task.groups
    for variant in task.variants:
        for motions, start, count in groups:
            how = "pushed while walking" if start == "push" else f"dropped on {start}"
            d = standups[(standups.variant == variant) & (standups.motions == motions)
                         & (standups.start == how)]
            # pushes stop at `count` falls, or after push_tries pushes with fewer
            assert len(d) == count or (start == "push" and 0 < len(d) < count), (variant, start)
    wall = cached("wall")
    assert len(wall) == 2 * 12 * 4 and set(wall.variant) == set(task.variants)


@pytest.mark.parametrize("name, unit", [("field3d-standup-front-grid", 0),
                                        ("field3d-open-ground", 7), ("field3d-wall", 13)])
def test_rerunning_a_cached_unit_gives_its_rows(name, unit, replays_here):
    # The measurements' caches are what the committed code makes, like the experiments': the
    # unit's rows again, as runs.csv holds them, have the digest its manifest vouches for.
    replays_here()
    rows, _ = registry.get(name).run(unit)
    assert len(rows) > 0
    _, lines = seedfiles.csv_lines(rows)
    record = store.load_manifest(name)["seeds"][str(unit)]
    assert seedfiles.rows_digest(lines) == record["rows_sha256"]


NAN, INF = float("nan"), float("inf")



AXES = (("step_scale", (1.0, 2.0)),)


@pytest.mark.parametrize("task,kwargs,field,shown", [
    (calibration.PairGrid, dict(axes=(("step_scale", (1.0, NAN)),)), "axes step_scale[1]", "nan"),
    (calibration.PairGrid, dict(base=(("servo_gain", INF),)), "base servo_gain", "inf"),
    (calibration.PairGrid, dict(seed=-1), "seed", "-1"),
    (calibration.PairGrid, dict(seed=1.5), "seed", "1.5"),
    (calibration.PairGrid, dict(options=0), "options", "0"),
    (calibration.PairGrid, dict(options=True), "options", "True"),
    (calibration.CombinedChains, dict(bodies=((("step_scale", NAN),),)), "bodies[0] step_scale",
     "nan"),
    (calibration.CombinedChains, dict(sideways=(("turn_phase", "0"),)), "sideways turn_phase",
     "'0'"),
    (calibration.CombinedChains, dict(seed=NAN), "seed", "nan"),
    (calibration.CombinedChains, dict(chains=0), "chains", "0"),
    (calibration.CombinedChains, dict(options=2.5), "options", "2.5"),
    (calibration.LongChainGrid, dict(axes=(("step_scale", (INF,)),)), "axes step_scale[0]", "inf"),
    (calibration.LongChainGrid, dict(seed=True), "seed", "True"),
    (calibration.LongChainGrid, dict(chains=NAN), "chains", "nan"),
    (calibration.LongChainGrid, dict(options=-1), "options", "-1"),
    (calibration.TimestepCheck, dict(setting=(("foot_scale", NAN),)), "setting foot_scale", "nan"),
    (calibration.TimestepCheck, dict(timesteps=(0.005, 0.0)), "timesteps[1]", "0.0"),
    (calibration.TimestepCheck, dict(timesteps=(INF,)), "timesteps[0]", "inf"),
    (calibration.TimestepCheck, dict(seed=-5), "seed", "-5"),
    (calibration.TimestepCheck, dict(chains=0), "chains", "0"),
    (calibration.TimestepCheck, dict(options=NAN), "options", "nan"),
    (calibration.TimestepCheck, dict(standups=1.5), "standups", "1.5"),
    (standups.RollSearch, dict(stages=(("random", 0, 4, 0, -0.5, "ab-rest"),), starts=()),
     "stages[0] evaluations", "0"),
    (standups.RollSearch, dict(stages=(("random", 10, 2.5, 0, -0.5, "ab-rest"),), starts=()),
     "stages[0] poses", "2.5"),
    (standups.RollSearch, dict(stages=(("random", 10, 4, -1, -0.5, "ab-rest"),), starts=()),
     "stages[0] seed", "-1"),
    (standups.RollSearch, dict(stages=(("random", 10, 4, 0, NAN, "ab-rest"),), starts=()),
     "stages[0] threshold", "nan"),
    (standups.RollSearch, dict(tuck=(("LARM1", INF),)), "tuck LARM1", "inf"),
    (standups.RollSearch, dict(relax=NAN), "relax", "nan"),
    (standups.RollSearch, dict(relax=0.0), "relax", "0.0"),
    (standups.RollSearch, dict(pose_seed=0.5), "pose_seed", "0.5"),
    (standups.RollSearch, dict(timestep=0.0), "timestep", "0.0"),
    (standups.FrontGrid, dict(ankles=(0.0, NAN)), "ankles[1]", "nan"),
    (standups.FrontGrid, dict(hip_yaw_pitches=(-INF,)), "hip_yaw_pitches[0]", "-inf"),
    (standups.FrontGrid, dict(poses=0), "poses", "0"),
    (standups.FrontGrid, dict(pose_seed=NAN), "pose_seed", "nan"),
    (standups.FrontGrid, dict(timestep=INF), "timestep", "inf"),
    (report.OpenGround, dict(chains=0), "chains", "0"),
    (report.OpenGround, dict(options=NAN), "options", "nan"),
    (report.OpenGround, dict(seed=-1), "seed", "-1"),
    (report.IntoWall, dict(trials=0), "trials", "0"),
    (report.IntoWall, dict(options=1.5), "options", "1.5"),
    (report.IntoWall, dict(start_y=NAN), "start_y", "nan"),
    (report.IntoWall, dict(start_x=(2.0, 0.5)), "start_x[1]", "0.5"),
    (report.IntoWall, dict(start_x=(0.5, INF)), "start_x[1]", "inf"),
    (report.IntoWall, dict(seed=True), "seed", "True"),
    (report.Standups, dict(groups=(("adapted", "back", 0),)), "groups[0] attempts", "0"),
    (report.Standups, dict(groups=(("adapted", "back", NAN),)), "groups[0] attempts", "nan"),
    (report.Standups, dict(push_tries=0), "push_tries", "0"),
    (report.Standups, dict(seed=-1), "seed", "-1"),
    (report.Speed, dict(tests=(("literal", NAN),)), "tests[0] timestep", "nan"),
    (report.Speed, dict(tests=(("literal", 0.0),)), "tests[0] timestep", "0.0"),
    (report.Speed, dict(repeats=0), "repeats", "0"),
    (report.Speed, dict(options=INF), "options", "inf"),
    (report.GaitCycle, dict(start=NAN), "start", "nan"),
    (report.GaitCycle, dict(start=-1.0), "start", "-1.0"),
    (report.GaitCycle, dict(length=0.0), "length", "0.0"),
    (report.GaitCycle, dict(length=INF), "length", "inf"),
    (renders.Renders, dict(football_size=(720, 0)), "football_size[1]", "0"),
    (renders.Renders, dict(field_size=(720.5, 960)), "field_size[0]", "720.5"),
    (renders.Renders, dict(field_size=(720,)), "field_size", "(720,)"),
    (renders.Renders, dict(field_seed=-1), "field_seed", "-1"),
    (renders.Renders, dict(field_pose=(1.2, NAN, 0.0)), "field_pose[1]", "nan"),
    (renders.Renders, dict(robot_height=True), "robot_height", "True"),
    (renders.Renders, dict(robot_widths=(330, NAN)), "robot_widths[1]", "nan"),
    (renders.Renders, dict(standup_size=(0, 400)), "standup_size[0]", "0"),
    (renders.Renders, dict(standup_every=0.0), "standup_every", "0.0"),
])
def test_tasks_check_every_numeric_field(task, kwargs, field, shown, raises_naming):
    required = dict(axes=AXES, gaits=("forward", "backward")) if task is calibration.PairGrid else (
        dict(axes=AXES) if task is calibration.LongChainGrid else {})
    with raises_naming(task.__name__, field, shown):
        task(**dict(required, **kwargs))


@pytest.mark.parametrize("chapter,shown", [(0, "0"), (1.5, "1.5"), (NAN, "nan"), (True, "True")])
def test_measurement_checks_its_chapter(chapter, shown, raises_naming):
    with raises_naming("Measurement('x')", "chapter", shown):
        Measurement(name="x", description="x", task=report.Speed(), chapter=chapter)


@pytest.mark.parametrize("name", list(MEASUREMENTS))
def test_every_registered_measurement_still_constructs(name):
    measurement = MEASUREMENTS[name]
    again = dataclasses.replace(measurement, task=dataclasses.replace(measurement.task))
    assert again == measurement and again.config() == measurement.config()



def test_a_measurement_that_replays_a_job_runs_that_jobs_code():
    from hrl.jobs.field3d.film import Film, Replay, Videos

    def roots(name):
        videos = Videos(replays=(Replay(registry.get(name), "agent", 0, (Film("a", 0),)),))
        return Measurement(name="field3d-x", description="", task=videos).code_roots()

    assert "hrl.core.discovery" in roots("3d-discovery-filter")
    assert "hrl.core.discovery" not in roots("3d-flat")
    assert roots("3d-flat")[:2] == ("hrl.jobs.measurement", "hrl.jobs.field3d.film")
