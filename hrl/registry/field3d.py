"""The humanoid's named measurements (chapter 1): plain data, each a task and its settings.

Imported only when asked for (:func:`hrl.registry.measurements`), since their tasks need the
``3d`` extra; no experiment's result depends on them.
"""

from __future__ import annotations

import numpy as np

from hrl.jobs.field3d.calibration import (
    SAGITTAL_CHOICE,
    CombinedChains,
    LongChainGrid,
    PairGrid,
    TimestepCheck,
)
from hrl.jobs.field3d.film import Film, Replay, Videos
from hrl.jobs.field3d.renders import Renders
from hrl.jobs.field3d.report import GaitCycle, IntoWall, OpenGround, Speed, Standups
from hrl.jobs.field3d.standups import FrontGrid, RollSearch
from hrl.jobs.learning import Experiment
from hrl.jobs.measurement import Measurement


def _measurement(name: str, description: str, task, chapter: int = 1) -> Measurement:
    return Measurement(name=f"field3d-{name}", description=description, task=task,
                       chapter=chapter)


def videos(experiments: dict[str, Experiment]) -> Measurement:
    """The videos of the humanoid, replaying seeds of ``experiments`` (the registry's).

    The seeds, chosen when the videos were made (:func:`hrl.analysis.media.representative_seed`):
    of those the filming machine replayed (3d-flat's 20-29, 3d-option-uninit's 21-29, made on an
    x86-64-v3 machine), the one whose last run took nearest its condition's median last run over
    all 30 experiments then cached (3d-flat: seed 24, 108 s against 101 s; 3d-option-uninit:
    seed 29, 66 s against 58 s). The chapters say how typical they are of what is cached now.
    """
    flat, option = experiments["3d-flat"], experiments["3d-option-uninit"]
    films = Videos(replays=(
        Replay(flat, "flat agent", 24, (Film("flat-first", 0), Film("flat-learned", -1),
                                        Film("flat-standup", 0, True))),
        Replay(option, "to-door option agent", 29, (Film("option-learned", -1),)),
    ))
    return _measurement("videos", "Videos of a flat experiment's first and last runs and a "
                        "stand-up, and of the to-door option's last run, replayed from their "
                        "seeds (chapter 2's Videos 2.A-2.C, chapter 3's Video 3.A).", films,
                        chapter=2)


#: The named measurements, in the order chapter 1 shows them and in which to run them.
MEASUREMENTS: dict[str, Measurement] = {m.name: m for m in (
    _measurement("gait-cycle", "One gait cycle's commanded and achieved joint angles, per "
                 "variant (Fig. 1.A).", GaitCycle()),
    _measurement("calibration-sagittal", "Calibration stage 1: the body and the forward/"
                 "backward gaits, one row per setting (Table 1.A).", PairGrid(
                     axes=(("step_scale", (1.0, 2.0, 3.0, 4.0)),
                           ("sagittal_scale", (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)),
                           ("hip_pitch_offset", (32.0, 46.0, 60.0)),
                           ("foot_scale", (1.0, 1.3)), ("servo_gain", (5.0, 10.0))),
                     gaits=("forward", "backward"))),
    _measurement("calibration-lateral", "Calibration stage 2: the sideways gaits on stage 1's "
                 "best body, one row per setting (Table 1.B, Fig. 1.B).", PairGrid(
                     axes=(("lateral_scale", (2.0, 3.0, 4.0, 5.0, 6.0)),
                           ("lateral_hip_pitch_offset", (32.0, 36.0, 40.0, 44.0, 48.0, 60.0)),
                           ("turn_overlay", (0.0, -4.0, 4.0, -8.0, 8.0)),
                           ("turn_phase", (0.0, np.pi / 2))),
                     gaits=("left", "right"), base=SAGITTAL_CHOICE)),
    _measurement("calibration-combined", "Calibration stage 3: stage 1's ten best bodies with "
                 "stage 2's sideways setting in chains of all four gaits (the chapter's "
                 "calibration text).", CombinedChains()),
    _measurement("calibration-longchain", "Calibration stage 4: long chains around stage 3's "
                 "choice, one row per setting; its best is the calibrated preset (Tables 1.C, "
                 "1.D).", LongChainGrid(
                     axes=(("step_scale", (2.5, 3.0)), ("sagittal_scale", (2.5, 3.0)),
                           ("lateral_scale", (3.0, 4.0, 5.0, 6.0)),
                           ("lateral_hip_pitch_offset", (36.0, 40.0))))),
    _measurement("timestep-check", "The chosen gait and the stand-ups at four physics steps "
                 "(Table 1.E).", TimestepCheck()),
    _measurement("standup-front-grid", "The front stand-up motion's grid of tuck angles "
                 "(Table 1.F).", FrontGrid()),
    _measurement("standup-search", "The search for the roll from the back, one unit per stage "
                 "(Table 1.G; standup.ROLL_PARAMETERS).", RollSearch()),
    _measurement("renders", "Renders of the football field, the robot, the task field and a "
                 "stand-up from each side (Figs. 1.1, 1.3, 2.2, 1.C).", Renders()),
    _measurement("open-ground", "Chained random options on open ground per variant, with the "
                 "recoveries after falls (Tables 1.H, 1.I, 1.L).", OpenGround()),
    _measurement("wall", "Walking forward into the field's wall per variant (Table 1.I).",
                 IntoWall()),
    _measurement("standups", "Stand-up attempts after drops on each side and pushes while "
                 "walking, ours and the published keyframes (Table 1.L).", Standups()),
    _measurement("speed", "Simulated seconds per wall-clock and CPU second of the gait on one "
                 "core (Tables 1.I-1.K).", Speed()),
)}
