"""Tests of the humanoid's videos: the frame maths by hand and by brute force, the replay against
the engine's own run of the seed, the check that a film shows the run, the encoder, and the
cached videos against the cached experiments they replay."""

import dataclasses
import os
import subprocess

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from hrl import registry  # noqa: E402
from hrl.analysis import media  # noqa: E402
from hrl.engine import disk, store  # noqa: E402
from hrl.jobs.field3d import film  # noqa: E402
from hrl.jobs.learning import run_seed  # noqa: E402


def short(name: str, runs: int, seconds: float):
    """Experiment ``name`` cut to ``runs`` runs of at most ``seconds`` simulated seconds."""
    e = registry.get(name)
    return dataclasses.replace(e, runs=runs, env=dataclasses.replace(e.env, time_limit=seconds))


# ------------------------------------------------------------------------------ pure functions
def test_playback_speed_is_the_smallest_that_fits():
    assert film.playback_speed(325.5, 30.0) == 20        # 325.5/10 = 32.6 s > 30; /20 = 16.3
    assert film.playback_speed(30.0, 30.0) == 1
    assert film.playback_speed(3307.0, 30.0) == 200
    assert film.playback_speed(100.0, 30.0, speeds=(7, 3)) == 7
    with pytest.raises(ValueError, match="6001 simulated seconds do not fit in 30.0 s"):
        film.playback_speed(6001, 30.0)


def test_frame_times_by_hand():
    np.testing.assert_allclose(film.frame_times(0.0, 1.0, 1, 4), [0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_allclose(film.frame_times(10.0, 31.0, 20, 2), [10, 20, 30])
    assert len(film.frame_times(0.0, 325.533333, 20, 25)) == 407   # the smoke run's 16.28 s


def test_held_is_the_latest_sample_at_or_before_each_time():
    rng = np.random.default_rng(4)
    samples = np.sort(rng.uniform(0, 10, 50))
    samples[3] = samples[4]                                       # a repeated time
    times = np.concatenate([rng.uniform(samples[0], 12, 200), samples])
    brute = [max(i for i, s in enumerate(samples) if s <= t) for t in times]
    np.testing.assert_array_equal(film.held(samples, times), brute)
    with pytest.raises(ValueError, match="comes before the first sample"):
        film.held(samples, [samples[0] - 1])
    with pytest.raises(ValueError, match="sorted"):
        film.held([2.0, 1.0], [2.0])


def test_follow_smooths_positions_and_turns_the_short_way():
    xy = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 0.0]])
    lookat, heading = film.follow(xy, np.zeros(3), 0.5)
    np.testing.assert_allclose(lookat[:, 0], [0.0, 1.0, 1.5])
    same, _ = film.follow(xy, np.zeros(3), 1.0)
    np.testing.assert_array_equal(same, xy)
    # From just below +π to just above -π is a turn of 0.2 rad, not of 2π - 0.2.
    _, turned = film.follow(np.zeros((2, 2)), np.array([np.pi - 0.1, -np.pi + 0.1]), 0.5)
    assert turned[1] == pytest.approx(np.pi)
    with pytest.raises(ValueError, match="alpha must be in"):
        film.follow(xy, np.zeros(3), 0.0)


# ------------------------------------------------------------------------------ the replay
def test_replay_gives_the_engines_rows_and_films_only_the_runs_asked():
    experiment = short("3d-flat", 2, 12.0)
    rows, _ = run_seed(experiment, 2)
    env, replayed = film.replay(experiment, 2, (-1,))
    assert set(env.films) == {1}
    engine = rows.iloc[1]
    got = replayed.iloc[0]
    assert (got.replay_run, got.steps, got.falls, got.decisions) == (
        1, engine.steps, engine.falls, engine.decisions)
    assert got.sim_seconds == engine.sim_seconds
    assert len(env.films[1]) == engine.steps
    for before, after in zip(env.films[1], env.films[1][1:], strict=False):
        assert before.end_time == after.start_time
        np.testing.assert_array_equal(before.end_state, after.state)


def test_the_option_agents_steps_are_labelled_with_its_option():
    env, _ = film.replay(short("3d-option-uninit", 1, 20.0), 0, (0,))
    labels = {s.label for s in env.films[0]}
    assert any(label.startswith("to-door option: ") for label in labels)
    assert labels <= {"forward", "backward", "left", "right"} | {
        f"to-door option: {g}" for g in ("forward", "backward", "left", "right")}


def test_walked_again_a_film_ends_where_the_run_did_and_a_tampered_one_is_refused():
    env, _ = film.replay(short("3d-flat", 1, 30.0), 2, (0,))   # seed 2 falls once in 30 s
    steps = env.films[0]
    assert sum(s.fell for s in steps) == 1
    model = env.physics.model.ptr
    samples = film.walk_again(model, env, steps)
    assert np.all(np.diff(samples.times) >= 0)
    assert samples.times[0] == 0.0 and samples.times[-1] == pytest.approx(steps[-1].end_time)
    assert "standing up" in samples.labels
    # every physics step of every 2 s option is a state, a fall's option fewer, plus each start
    per_option = round(2.0 / env.physics.model.opt.timestep)
    assert per_option >= 200 and len(samples.times) > per_option * (len(steps) - 1)
    tampered = list(steps)
    k = next(i for i, s in enumerate(steps) if s.fell)
    state = steps[k].state.copy()
    state[-1] += 1e-9
    tampered[k] = steps[k]._replace(state=state)
    with pytest.raises(ValueError, match=f"option {k} of the filmed run .* ended in another "
                                         "state"):
        film.walk_again(model, env, tampered)


def test_only_a_humanoid_experiment_without_discovery_is_filmed():
    with pytest.raises(ValueError, match="only an experiment without discovery"):
        film.replay(registry.get("3d-discovery-filter"), 0, (0,))
    with pytest.raises(ValueError, match="only the humanoid field"):
        film.replay(registry.get("2d-flat-wa"), 0, (0,))


# ------------------------------------------------------------------------------ encoding
def _decoded_frames(video: bytes) -> int:
    import imageio_ffmpeg

    done = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", "-",
                           "-f", "null", "-"], input=video, capture_output=True, check=True)
    line = [x for x in done.stderr.decode().split("\r")[-1].splitlines() if "frame=" in x][-1]
    return int(line.split("frame=")[1].split()[0])


def test_encode_mp4_is_h264_bit_exact_and_keeps_every_frame():
    rng = np.random.default_rng(0)
    frames = np.repeat(rng.integers(0, 255, (10, 1, 1, 3), dtype=np.uint8), 32, axis=1)
    frames = np.repeat(frames, 48, axis=2)
    video = film.encode_mp4(frames, 25, 30)
    assert video[4:8] == b"ftyp" and b"avc1" in video[:4096]
    assert video.index(b"moov") < video.index(b"mdat")              # faststart: plays at once
    assert film.encode_mp4(frames, 25, 30) == video
    assert _decoded_frames(video) == 10
    with pytest.raises(ValueError, match="even height and width, got 31×48"):
        film.encode_mp4(frames[:, :31], 25, 30)


def test_videos_settings_are_checked(raises_naming):
    videos = registry.get("field3d-videos").task
    with raises_naming("Videos", "fps", "0"):
        dataclasses.replace(videos, fps=0)
    with raises_naming("Videos", "elevation", "10.0"):
        dataclasses.replace(videos, elevation=10.0)
    with pytest.raises(ValueError, match="Replay: films must name at least one video"):
        dataclasses.replace(videos.replays[0], films=())


# ------------------------------------------------------------------------------ the cache
def test_the_cached_videos_show_the_cached_runs():
    if not (disk.experiment_dir("field3d-videos") / disk.MANIFEST).exists():
        pytest.skip("field3d-videos is not cached: hrl run field3d-videos")
    rows = store.load_runs("field3d-videos")
    assert list(rows.video) == ["flat-first", "flat-learned", "flat-standup", "option-learned"]
    media.check_videos(rows)
    for row in rows.itertuples():
        assert row.video_seconds <= 31 and row.bytes < 4e6
        arrays = store.load_seed("field3d-videos", row.seed)
        video = arrays[f"{row.video}_mp4"].tobytes()
        assert len(video) == row.bytes and _decoded_frames(video) == row.frames
        assert arrays[f"{row.video}_poster"].shape == (360, 640, 3)
    assert list(rows.query("video == 'flat-standup'").speed) == [1]


def test_runs_and_films_outside_what_is_allowed_are_named():
    assert film.run_index(-1, 100) == 99 and film.run_index(0, 100) == 0
    with pytest.raises(ValueError, match=r"run must be in -100\.\.99 \(of 100 runs\), got 100"):
        film.run_index(100, 100)
    videos = registry.get("field3d-videos").task
    first = videos.replays[0]
    with pytest.raises(ValueError, match="run must be in -100..99"):
        dataclasses.replace(first, films=(film.Film("late", 100),))
    with pytest.raises(ValueError, match=r"Videos.size must be even .* got \(361, 640\)"):
        dataclasses.replace(videos, size=(361, 640))
    with pytest.raises(ValueError, match=r"'flat-standup'\] repeat"):
        dataclasses.replace(videos, replays=(first, first))
    with pytest.raises(ValueError, match="Film.name must be a file name"):
        film.Film("a/b", 0)
