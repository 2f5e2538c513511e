"""Videos of the humanoid's runs: a cached experiment's seed replayed exactly and filmed.

The :class:`Videos` measurement runs one experiment seed again from its start (the seed's runs
reproduce exactly on every machine that replays the cache: README, "Which machines replay the
cache"), and for the runs it films it keeps, at
every option's start, MuJoCo's full state and the controls. Afterwards each option is walked
again from that state on a second copy of the physics, keeping every physics step, and the
replay must end in exactly the state the run reached (else the video is refused: it would not be
of the run the tables count). Frames are then drawn offscreen from those states by a camera that
follows the torso from above and behind, with the simulated time and the option being walked in
the top-left corner, and encoded as H.264 MP4 (which the book's browser test plays in Debian's
Chromium, and which Firefox and Safari support too).

The maths is in small pure functions: :func:`playback_speed`, :func:`frame_times`,
:func:`held`, :func:`follow`.
"""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import tempfile
from typing import NamedTuple

import mujoco
import numpy as np
import pandas as pd

from hrl.core import checks
from hrl.core.agent import run_episode
from hrl.core.hedger import warm_up
from hrl.envs.field3d import sim, standup
from hrl.envs.field3d.body import Body
from hrl.envs.field3d.config import HumanoidFieldConfig
from hrl.envs.field3d.env import ACTION_GAITS
from hrl.envs.field3d.walker import root_qpos_index
from hrl.jobs.learning import Experiment, build

#: Playback speeds a video may use (× real time): the smallest that fits the length limit.
SPEEDS = (1, 2, 5, 10, 20, 50, 100, 200)


# ----------------------------------------------------------------------------- pure functions
def playback_speed(sim_seconds: float, max_seconds: float, speeds=SPEEDS) -> int:
    """The smallest of ``speeds`` that shows ``sim_seconds`` in at most ``max_seconds``.

    A ValueError if even the fastest is too slow.
    """
    for speed in sorted(speeds):
        if sim_seconds / speed <= max_seconds:
            return speed
    raise ValueError(f"{sim_seconds} simulated seconds do not fit in {max_seconds} s of video "
                     f"at any of the speeds {sorted(speeds)}")


def frame_times(start: float, end: float, speed: float, fps: int) -> np.ndarray:
    """Simulated times of the frames showing ``start``..``end`` at ``speed`` × real time.

    One frame every ``speed / fps`` simulated seconds from ``start``, the last at or before
    ``end``.
    """
    step = speed / fps
    return start + step * np.arange(int(np.floor((end - start) / step + 1e-9)) + 1)


def held(sample_times: np.ndarray, times: np.ndarray) -> np.ndarray:
    """For each of ``times``, the index of the latest sample at or before it (sample and hold).

    ``sample_times`` must be sorted and start at or before the first of ``times``.
    """
    sample_times = np.asarray(sample_times, float)
    if len(sample_times) == 0 or np.any(np.diff(sample_times) < 0):
        raise ValueError("sample_times must be a non-empty sorted sequence")
    index = np.searchsorted(sample_times, times, side="right") - 1
    if np.any(index < 0):
        raise ValueError(f"a frame at {float(np.min(times))} s comes before the first sample "
                         f"at {float(sample_times[0])} s")
    return index


def run_index(run: int, runs: int) -> int:
    """Run ``run`` of ``runs`` counted from 0, or from the end where negative (-1: the last).

    A ValueError names a run outside -runs..runs-1.
    """
    if not -runs <= run < runs:
        raise ValueError(f"run must be in {-runs}..{runs - 1} (of {runs} runs), got {run}")
    return run % runs


def follow(xy: np.ndarray, heading: np.ndarray, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """A following camera's look-at points and headings: exponentially smoothed, per frame.

    ``alpha`` in (0, 1]: the weight of each frame's own pose (1: no smoothing). Headings are
    unwrapped before smoothing, so a turn through ±π does not swing the camera round.
    """
    if not 0 < alpha <= 1:
        raise ValueError(f"alpha must be in (0, 1], got {alpha}")
    xy, heading = np.asarray(xy, float), np.unwrap(np.asarray(heading, float))
    out_xy, out_h = np.empty_like(xy), np.empty_like(heading)
    out_xy[0], out_h[0] = xy[0], heading[0]
    for i in range(1, len(xy)):
        out_xy[i] = out_xy[i - 1] + alpha * (xy[i] - out_xy[i - 1])
        out_h[i] = out_h[i - 1] + alpha * (heading[i] - out_h[i - 1])
    return out_xy, out_h


# ----------------------------------------------------------------------------- recording
class Step(NamedTuple):
    """One option of a filmed run, as the run walked it."""

    start_time: float
    """Simulated seconds of the run at the option's start."""
    state: np.ndarray
    """MuJoCo's full physics state at its start."""
    ctrl: np.ndarray
    """The controls at its start (the state leaves them out)."""
    action: int
    """The primitive option (gait index)."""
    label: str
    """What was walking: the gait, or the learned option and its gait."""
    fell: bool
    """Whether it ended in a fall (and a stand-up)."""
    end_time: float
    """Simulated seconds at its end, stand-up included."""
    end_state: np.ndarray
    """The full state at its end."""


class FilmedField:
    """A humanoid field environment that keeps every option's start of the runs to be filmed.

    It passes everything through unchanged: the run, and so the learning, is the same.
    """

    def __init__(self, env, runs: set[int]):
        self._env, self._runs = env, runs
        self.run = -1
        self.walking: str | None = None
        """The learned option whose policy chose the next step, if one did."""
        self.films: dict[int, list[Step]] = {}

    def __getattr__(self, name):
        return getattr(self._env, name)

    def reset(self):
        """Starts the next run (filmed if it is one of the runs asked)."""
        self.run += 1
        if self.run in self._runs:
            self.films[self.run] = []
        return self._env.reset()

    def step(self, action):
        """The environment's step; in a filmed run, with the option's start and end kept."""
        film = self.films.get(self.run)
        if film is None:
            self.walking = None
            return self._env.step(action)
        m, d = self._env.physics.model.ptr, self._env.physics.data.ptr
        start, state, ctrl, falls = self._env.sim_time, sim.get_state(m, d), d.ctrl.copy(), \
            self._env.falls
        gait = ACTION_GAITS[int(action)]
        label = gait if self.walking is None else f"{self.walking} option: {gait}"
        self.walking = None
        timestep = self._env.step(action)
        film.append(Step(start, state, ctrl, int(action), label, self._env.falls > falls,
                         self._env.sim_time, sim.get_state(m, d)))
        return timestep


def _labelled(option, env: FilmedField):
    act = option.act

    def labelled_act(state):
        env.walking = option.name
        return act(state)

    option.act = labelled_act


def replay(experiment: Experiment, seed: int, runs: tuple[int, ...]
           ) -> tuple[FilmedField, pd.DataFrame]:
    """Experiment ``seed`` run again from its start up to the last of ``runs``, filmed there.

    Only an experiment without discovery (whose learning loop is ``run_episode`` run after run).
    Returns the environment holding the films and the replay's rows of the filmed runs (steps,
    simulated seconds, falls, decisions), to compare with the cached experiment's.
    """
    if experiment.discovery is not None:
        raise ValueError(f"{experiment.name}: only an experiment without discovery is filmed")
    if not isinstance(experiment.env, HumanoidFieldConfig):
        raise ValueError(f"{experiment.name}: only the humanoid field is filmed")
    wanted = {run_index(r, experiment.runs) for r in runs}
    warm_up()
    env, agent, _ = build(experiment, seed)
    filmed = FilmedField(env, wanted)
    for option in agent.options:
        if not option.primitive:
            _labelled(option, filmed)
    rows = []
    for r in range(max(wanted) + 1):
        result = run_episode(filmed, agent)
        if r in wanted:
            rows.append({"replay_run": r, "steps": result.steps,
                         "sim_seconds": round(env.sim_time, 6), "falls": env.falls,
                         "decisions": result.decisions, "reached_goal": result.reached_goal})
    return filmed, pd.DataFrame(rows)


class Samples(NamedTuple):
    """A run's states at every physics step, walked again, and what was walking."""

    times: np.ndarray
    qpos: np.ndarray
    labels: list[str]


def walk_again(model: mujoco.MjModel, env, film: list[Step]) -> Samples:
    """Every physics step of ``film``'s options, walked again from their starts.

    Each option's replay, its fall and its stand-up included, must end in exactly the state the
    run reached; a ValueError names the first that does not.
    """
    data = mujoco.MjData(model)
    body = Body(model, data, env.body.gait_params, env.body.fall_tilt_deg,
                env.body.standup_motions)
    dt, q = body.timestep, sim.qpos_slice(model)
    times, qpos, labels = [], [], []

    def keep(t, qp, label):
        times.append(t)
        qpos.append(np.array(qp))
        labels.append(label)

    for k, step in enumerate(film):
        sim.set_state(model, data, step.state)
        data.ctrl[:] = step.ctrl
        offset = step.start_time - data.time  # the run's clock against MuJoCo's
        keep(step.start_time, data.qpos, step.label)
        states = sim.run_controls(model, data, body.controls(ACTION_GAITS[step.action]),
                                  body.actuators)
        fall = sim.first_fall(model, states, body.fall_tilt_deg)
        for s in (states if fall is None else states[:fall + 1]):
            keep(s[0] + offset, s[q], step.label)
        if fall is not None:
            sim.set_state(model, data, states[fall])
            for _ in range(standup.MAX_ATTEMPTS):  # as Body.recover does, watched
                if body.get_up(on_step=lambda m, d, o=offset: keep(d.time + o, d.qpos,
                                                                   "standing up"),
                               every=dt).success:
                    break
            else:
                body.stand()
                keep(step.end_time, data.qpos, "put back on its feet")
        if not np.array_equal(sim.get_state(model, data), step.end_state):
            raise ValueError(f"option {k} of the filmed run (at {step.start_time:.2f} s) ended "
                             "in another state when walked again: the film would not show the "
                             "run")
    order = np.argsort(times, kind="stable")
    return Samples(np.array(times)[order], np.array(qpos)[order], [labels[i] for i in order])


# ----------------------------------------------------------------------------- rendering
def _overlay(image: np.ndarray, lines: list[str]) -> np.ndarray:
    """``lines`` written in the top-left corner of ``image``, white on a dark band."""
    from PIL import Image, ImageDraw, ImageFont

    picture = Image.fromarray(image)
    draw = ImageDraw.Draw(picture, "RGBA")
    size = max(12, image.shape[0] // 22)
    font = ImageFont.load_default(size=size)
    height = (size + 4) * len(lines) + 6
    width = max(draw.textlength(line, font=font) for line in lines) + 14
    draw.rectangle((0, 0, width, height), fill=(0, 0, 0, 150))
    for i, line in enumerate(lines):
        draw.text((7, 4 + i * (size + 4)), line, fill=(255, 255, 255), font=font)
    return np.asarray(picture)


def encoder() -> str:
    """The versions that make a video's bytes: ffmpeg's (imageio-ffmpeg's) and Pillow's."""
    from importlib import metadata

    return (f"imageio-ffmpeg {metadata.version('imageio-ffmpeg')}, "
            f"pillow {metadata.version('pillow')}")


def encode_mp4(frames: np.ndarray, fps: int, crf: int) -> bytes:
    """H.264 MP4 (yuv420p, faststart) of ``frames`` (n, height, width, 3) uint8, bit-exact.

    One encoder thread and ffmpeg's bit-exact flags: the same frames give the same bytes with
    the pinned ``imageio-ffmpeg`` (its own ffmpeg binary).
    """
    import imageio_ffmpeg

    n, height, width, _ = frames.shape
    if height % 2 or width % 2:
        raise ValueError(f"H.264 in yuv420p needs an even height and width, got {height}×{width}")
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "video.mp4")
        command = [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-loglevel", "error",
                   "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}",
                   "-r", str(fps), "-i", "-", "-c:v", "libx264", "-preset", "medium",
                   "-crf", str(crf), "-pix_fmt", "yuv420p", "-profile:v", "main",
                   "-threads", "1", "-x264-params", "threads=1", "-movflags", "+faststart",
                   "-fflags", "+bitexact", "-flags:v", "+bitexact", "-map_metadata", "-1",
                   path]
        done = subprocess.run(command, input=np.ascontiguousarray(frames).tobytes(),
                              capture_output=True, check=False)
        if done.returncode:
            raise RuntimeError(f"ffmpeg could not encode the video: {done.stderr.decode()}")
        with open(path, "rb") as f:
            return f.read()


@dataclasses.dataclass(frozen=True)
class Film:
    """One video: which run of the replayed seed, or its first stand-up, and how to show it."""

    name: str
    """Its name in the rows and the arrays."""
    run: int
    """The run it shows (negative: from the end, -1 the last)."""
    standup: bool = False
    """Show the run's first fall and stand-up up close at real speed instead of the run."""

    def __post_init__(self):
        checks.number(f"Film({self.name!r})", "run", self.run, integer=True)
        if not self.name or any(c in self.name for c in "/\\ "):
            raise ValueError(f"Film.name must be a file name without spaces or slashes, got "
                             f"{self.name!r}")


@dataclasses.dataclass(frozen=True)
class Replay:
    """A seed of a cached experiment, replayed, and the films made of it."""

    experiment: Experiment
    """The experiment (its whole frozen configuration)."""
    title: str
    """What the videos call it (the agent)."""
    seed: int
    """The seed replayed."""
    films: tuple[Film, ...]
    """The videos made of it."""

    def __post_init__(self):
        checks.number("Replay", "seed", self.seed, low=0, integer=True)
        if not self.films:
            raise ValueError("Replay: films must name at least one video")
        for film in self.films:
            run_index(film.run, self.experiment.runs)


@dataclasses.dataclass(frozen=True)
class Videos:
    """Short videos of replayed runs, one unit per replayed seed (its films' rows and arrays).

    Rows: one per video with the replayed run's steps, simulated seconds, falls and decisions
    (equal to the cached experiment's row), the span shown, the playback speed, the frames and
    the encoded size. Arrays: ``NAME_mp4`` (the file's bytes) and ``NAME_poster`` (an RGB frame).
    """

    replays: tuple[Replay, ...]
    """What to replay and film."""
    size: tuple[int, int] = (360, 640)
    """Frame (height, width) in pixels."""
    fps: int = 25
    """Frames per second of video."""
    max_seconds: float = 30.0
    """Longest video (s): a run plays at the smallest of :data:`SPEEDS` that fits."""
    distance: float = 3.2
    """The following camera's distance from the torso (m)."""
    elevation: float = -38.0
    """Its elevation (deg, negative: looking down)."""
    smoothing: float = 1.5
    """Time constant of its following, in simulated seconds at real speed; at speed v it is
    ``smoothing`` × √v, so that a fast video's camera swings no more often per second shown."""
    standup_margin: float = 1.5
    """Seconds shown before the fall and after the stand-up in a stand-up video."""
    crf: int = 30
    """H.264 quality (lower: better and larger)."""

    def __post_init__(self):
        own = "Videos"
        checks.sequence(own, "size", self.size, length=2, low=2, integer=True)
        if any(n % 2 for n in self.size):
            raise ValueError(f"Videos.size must be even in height and width (H.264 in yuv420p), "
                             f"got {tuple(self.size)}")
        checks.number(own, "fps", self.fps, low=1, integer=True)
        for field in ("max_seconds", "distance", "smoothing", "standup_margin"):
            checks.number(own, field, getattr(self, field), low=0, low_open=True)
        checks.number(own, "elevation", self.elevation, low=-90, high=0)
        checks.number(own, "crf", self.crf, low=0, high=51, integer=True)
        if not self.replays:
            raise ValueError("Videos: replays must name at least one seed")
        names = [f.name for r in self.replays for f in r.films]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise ValueError(f"Videos: every film needs a name of its own; {repeated} repeat")

    @property
    def units(self) -> int:
        """One unit per replayed seed."""
        return len(self.replays)

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """Replay ``unit``'s seed and make its videos."""
        item = self.replays[unit]
        env, rows = replay(item.experiment, item.seed, tuple(f.run for f in item.films))
        model = env.physics.model.ptr
        out, arrays = [], {}
        for film in item.films:
            run = run_index(film.run, item.experiment.runs)
            try:
                samples = walk_again(model, env, env.films[run])
                start, end, speed, distance = samples.times[0], samples.times[-1], None, None
                if film.standup:
                    start, end = _first_standup(samples, self.standup_margin)
                    speed, distance = 1, self.distance / 2.5
                speed = speed or playback_speed(end - start, self.max_seconds)
            except ValueError as err:
                raise ValueError(f"video {film.name!r} (run {run} of {item.experiment.name}, "
                                 f"seed {item.seed}): {err}") from None
            frames = self.frames(model, samples, start, end, speed, distance or self.distance,
                                 f"{item.title}, run {run}")
            video = encode_mp4(frames, self.fps, self.crf)
            arrays[f"{film.name}_mp4"] = np.frombuffer(video, dtype=np.uint8)
            arrays[f"{film.name}_poster"] = frames[0]
            replayed = rows.set_index("replay_run").loc[run]
            out.append({"video": film.name, "experiment": item.experiment.name,
                        "replay_seed": item.seed, **replayed.to_dict(), "replay_run": run,
                        "standup": film.standup, "shown_from": round(float(start), 6),
                        "shown_to": round(float(end), 6), "speed": speed,
                        "frames": len(frames), "fps": self.fps,
                        "video_seconds": len(frames) / self.fps, "bytes": len(video),
                        "encoder": encoder()})
        return pd.DataFrame(out), arrays

    def frames(self, model, samples: Samples, start: float, end: float, speed: int,
               distance: float, title: str) -> np.ndarray:
        """The video's frames: the followed torso, the time and what is walking written in."""
        times = frame_times(start, end, speed, self.fps)
        index = held(samples.times, times)
        data = mujoco.MjData(model)
        root = root_qpos_index(model)
        poses = np.array([sim.torso_pose(samples.qpos[i], root)[:3] for i in index])
        step = speed / self.fps
        alpha = 1.0 - math.exp(-step / (self.smoothing * max(1.0, speed ** 0.5)))
        lookat, heading = follow(poses[:, :2], poses[:, 2], alpha)
        height, width = self.size
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        out = np.empty((len(times), height, width, 3), np.uint8)
        camera = mujoco.MjvCamera()
        camera.distance, camera.elevation = distance, self.elevation
        with mujoco.Renderer(model, height, width) as renderer:
            for k, i in enumerate(index):
                data.qpos[:] = samples.qpos[i]
                mujoco.mj_forward(model, data)
                camera.lookat[:] = [*lookat[k], 0.25]
                camera.azimuth = 90.0 + float(np.degrees(heading[k]))
                renderer.update_scene(data, camera)
                out[k] = _overlay(renderer.render(), [
                    f"{title}: t = {times[k]:.1f} s",
                    f"{samples.labels[i]}   ({speed}x speed)"])
        return out


def _first_standup(samples: Samples, margin: float) -> tuple[float, float]:
    """The span of the first stand-up in ``samples`` with ``margin`` seconds either side."""
    up = np.flatnonzero(np.array(samples.labels) == "standing up")
    if len(up) == 0:
        raise ValueError("the filmed run has no stand-up to show")
    first = up[0]
    last = first
    while last + 1 < len(samples.labels) and samples.labels[last + 1] == "standing up":
        last += 1
    return (max(samples.times[0], samples.times[first] - margin),
            min(samples.times[-1], samples.times[last] + margin))
