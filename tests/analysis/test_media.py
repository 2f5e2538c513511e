"""Tests of the videos' files and HTML for the book."""

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from hrl.analysis import media


def arrays():
    poster = np.zeros((4, 6, 3), np.uint8)
    poster[1, 2] = (255, 0, 10)
    return {"run_mp4": np.frombuffer(b"\x00\x00\x00\x18ftypmp42", np.uint8),
            "run_poster": poster}


def test_video_files_hold_the_cached_bytes_and_are_not_rewritten(tmp_path):
    mp4, poster = media.video_files(arrays(), "run", tmp_path)
    assert mp4.read_bytes() == b"\x00\x00\x00\x18ftypmp42"
    np.testing.assert_array_equal(np.asarray(Image.open(poster)), arrays()["run_poster"])
    stamp = mp4.stat().st_ino, poster.stat().st_ino  # a rewrite renames a new file in
    media.video_files(arrays(), "run", tmp_path)
    assert (mp4.stat().st_ino, poster.stat().st_ino) == stamp
    changed = dict(arrays(), run_mp4=np.frombuffer(b"other", np.uint8))
    media.video_files(changed, "run", tmp_path)
    assert mp4.read_bytes() == b"other" and not list(tmp_path.glob("*.tmp"))
    assert mp4.stat().st_ino != stamp[0] and poster.stat().st_ino == stamp[1]


def test_the_static_folder_is_the_books_found_from_the_working_directory(tmp_path, monkeypatch):
    (tmp_path / "_config.yml").write_text("title: a book\n")
    chapters = tmp_path / "book"
    chapters.mkdir()
    assert media.static_folder(chapters) == tmp_path / "book" / "_static" / "videos"
    assert media.static_folder(tmp_path) == tmp_path / "book" / "_static" / "videos"
    monkeypatch.chdir(chapters)  # as the build and `jupytext --execute` run a chapter
    assert media.static_folder() == tmp_path / "book" / "_static" / "videos"
    mp4, poster = media.video_files(arrays(), "run")
    assert mp4 == tmp_path / "book" / "_static" / "videos" / "run.mp4" and poster.exists()


def test_without_a_book_the_static_folder_names_where_it_looked(tmp_path):
    nowhere = tmp_path / "elsewhere"
    nowhere.mkdir()
    with pytest.raises(FileNotFoundError, match=rf"no _config.yml in {nowhere} or any folder "
                                                r"above it.*run the chapter from inside the book"):
        media.static_folder(nowhere)


def test_video_files_write_into_the_folder_they_are_given(tmp_path):
    folder = tmp_path / "somewhere" / "videos"
    mp4, poster = media.video_files(arrays(), "run", folder)
    assert (mp4, poster) == (folder / "run.mp4", folder / "run.png")
    assert sorted(p.name for p in folder.iterdir()) == ["run.mp4", "run.png"]


def test_an_unknown_video_is_named_with_the_known_ones(tmp_path):
    with pytest.raises(ValueError, match=r"no video 'walk' in these arrays; they hold \['run'\]"):
        media.video_files(arrays(), "walk", tmp_path)


def test_video_html_has_its_poster_source_and_a_fallback_link():
    html = media.video_html("flat-first", 640, 360, 'run 1 of "24"')
    assert html.startswith('<video class="hrl-video" controls muted playsinline')
    assert 'poster="../_static/videos/flat-first.png"' in html
    assert '<source src="../_static/videos/flat-first.mp4" type="video/mp4">' in html
    assert 'aria-label="run 1 of &quot;24&quot;"' in html and html.endswith("</video>")


def test_the_representative_seed_is_the_nearest_to_the_median_made_here():
    last = {0: 10.0, 1: 50.0, 2: 31.0, 3: 29.0, 4: 90.0}            # median 31
    runs = pd.DataFrame([{"seed": s, "run": r, "sim_seconds": t if r == 1 else 999.0}
                         for s, t in last.items() for r in (0, 1)])
    made = {0: "A", 1: "B", 2: "A", 3: "B", 4: "B"}
    assert media.representative_seed(runs, made, "A") == 2             # 31 itself
    assert media.representative_seed(runs, made, "B") == 3             # 29: 2 from 31
    made[3] = "A"
    assert media.representative_seed(runs, made, "B") == 1             # 50 is nearer than 90
    with pytest.raises(ValueError, match="no seed of these runs was made on a machine that "
                                         "'C' replays bit for bit"):
        media.representative_seed(runs, made, "C")
    manifest = {"machine": {"cpu": "old"},
                "seeds": {"0": {"cpu": "A", "isa": "x86-64-v4"}, "1": {}}}
    assert media.machines(manifest) == {0: {"cpu": "A", "isa": "x86-64-v4"},
                                        1: {"cpu": "old", "isa": None}}


def test_seeds_replay_within_a_class_of_levels_and_otherwise_on_their_processor():
    v3, v4 = {"cpu": "AMD EPYC", "isa": "x86-64-v3"}, {"cpu": "Intel Xeon", "isa": "x86-64-v4"}
    old = {"cpu": "Intel Xeon", "isa": None}
    assert media.replays_on(v4, v3) and media.replays_on(v3, v4)
    assert not media.replays_on({"cpu": "AMD EPYC", "isa": "x86-64-v2"}, v3)
    assert not media.replays_on(old, v3) and media.replays_on(old, v4)  # no level: processor
    assert media.replays_on(v3, "AMD EPYC") and not media.replays_on(v4, "AMD EPYC")
    made = {0: v4, 1: {"cpu": "Intel(R) Xeon(R) Processor", "isa": None}, 2: v3}
    assert media.replayable(made, v3) == ("2 of 3: those made on an x86-64 processor at level "
                                           "x86-64-v3 or above")
    assert media.replayable({0: v4, 2: v3}, v3) == ("all 2: each made on an x86-64 processor "
                                                     "at level x86-64-v3 or above")
    assert media.replayable(made, "Intel(R) Xeon(R) Processor") == (
        "1 of 3: those made on an Intel Xeon")
    assert media.replayable({0: old, 1: {"cpu": "AMD EPYC", "isa": None}},
                             {"cpu": "AMD EPYC", "isa": "x86-64-v3"}) == (
        "1 of 2: those made on an AMD EPYC")
    assert media.replayable({0: v3, 1: {"cpu": "AMD EPYC", "isa": None}, 2: v4,
                             3: {"cpu": "AMD EPYC", "isa": None}, 4: old}, v3) == (
        "4 of 5: 2 made on an x86-64 processor at level x86-64-v3 or above, 2 made on an AMD "
        "EPYC before seed records named the level")
    runs = pd.DataFrame([{"seed": s, "run": 0, "sim_seconds": t}
                         for s, t in {0: 30.0, 1: 31.0, 2: 50.0}.items()])     # median 31
    assert media.representative_seed(runs, made, v3) == 0    # seed 1 replays on its own alone
    assert media.representative_seed(runs, made, {"cpu": "Intel(R) Xeon(R) Processor",
                                                  "isa": "x86-64-v4"}) == 1    # all three
    with pytest.raises(ValueError, match="no seed of these was made on a machine that 'M1' "):
        media.replayable(made, {"cpu": "M1", "isa": "arm64"})


def test_check_videos_names_a_replay_that_differs_or_is_not_cached():
    last = {0: 10.0, 1: 30.0, 2: 80.0}
    runs = pd.DataFrame([{"seed": s, "run": r, "steps": 5 + r, "falls": r, "decisions": 7,
                          "sim_seconds": t if r == 1 else 500.0}
                         for s, t in last.items() for r in (0, 1)])
    video = {"video": "walk", "experiment": "3d-flat", "replay_seed": 1, "replay_run": 1,
             "steps": 6, "falls": 1, "decisions": 7, "sim_seconds": 30.0 + 1e-7}

    def check(rows):
        media.check_videos(pd.DataFrame(rows), lambda name: runs)

    check([video, dict(video, video="stand", replay_run=0, steps=5, falls=0,
                       sim_seconds=500.0)])
    with pytest.raises(ValueError, match=r"video 'walk' replays run 1 of 3d-flat seed 1 as 6 "
                                         r"options, 2 falls, 7 decisions and 30\.000000 s, but "
                                         r"the cached run has 6, 1, 7 and 30\.000000 s"):
        check([dict(video, falls=2)])
    with pytest.raises(ValueError, match=r"and 30\.000010 s, but"):
        check([dict(video, sim_seconds=30.00001)])
    # Another seed's run, replayed as cached, is a sound video too (the seed was chosen when
    # the videos were made; the chapters say how typical it is now).
    check([dict(video, replay_seed=0, sim_seconds=500.0, replay_run=0, steps=5, falls=0)])
    with pytest.raises(ValueError, match=r"video 'walk' replays run 1 of 3d-flat seed 7, which "
                                         r"is not cached"):
        check([dict(video, replay_seed=7)])
