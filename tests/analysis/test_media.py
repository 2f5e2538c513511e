"""Tests of the videos' files and HTML for the book."""

import numpy as np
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


def test_an_unknown_video_is_named_with_the_known_ones(tmp_path):
    with pytest.raises(ValueError, match=r"no video 'walk' in these arrays; they hold \['run'\]"):
        media.video_files(arrays(), "walk", tmp_path)


def test_video_html_has_its_poster_source_and_a_fallback_link():
    html = media.video_html("flat-first", 640, 360, 'run 1 of "24"')
    assert html.startswith('<video class="hrl-video" controls muted playsinline')
    assert 'poster="../_static/videos/flat-first.png"' in html
    assert '<source src="../_static/videos/flat-first.mp4" type="video/mp4">' in html
    assert 'aria-label="run 1 of &quot;24&quot;"' in html and html.endswith("</video>")
