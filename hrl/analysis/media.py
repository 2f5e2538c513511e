"""The humanoid's videos in the book: a cached video's files beside the pages, and its HTML.

The videos are cached in ``field3d-videos``' seed files (the MP4's bytes and a poster frame). A
chapter writes each into the book's static folder, which the build copies next to the pages,
and shows a ``<video>`` element that plays offline in every browser.
"""

from __future__ import annotations

import html
import io
from pathlib import Path

import numpy as np

from hrl.engine import store

#: Where the chapters write the videos (the book's static folder; ignored by git).
FOLDER = Path(__file__).resolve().parents[2] / "book" / "_static" / "videos"
#: The videos' address from a built page (pages are in ``book/``, static files in ``_static/``).
ADDRESS = "../_static/videos"


def png(image: np.ndarray) -> bytes:
    """PNG bytes of an RGB image (height, width, 3) uint8."""
    from PIL import Image

    out = io.BytesIO()
    Image.fromarray(np.asarray(image, np.uint8)).save(out, format="PNG", optimize=True)
    return out.getvalue()


def video_files(arrays: dict[str, np.ndarray], video: str, folder: Path = FOLDER
                ) -> tuple[Path, Path]:
    """Writes video ``video``'s MP4 and poster from a seed's ``arrays`` into ``folder``.

    Written atomically, and only where the bytes differ, so a rebuild leaves them untouched.
    """
    if f"{video}_mp4" not in arrays:
        known = sorted(k[:-4] for k in arrays if k.endswith("_mp4"))
        raise ValueError(f"no video {video!r} in these arrays; they hold {known}")
    paths = folder / f"{video}.mp4", folder / f"{video}.png"
    for path, content in zip(paths, (arrays[f"{video}_mp4"].tobytes(),
                                     png(arrays[f"{video}_poster"])), strict=True):
        if not path.exists() or path.read_bytes() != content:
            store.atomic_write(path, lambda tmp, c=content: Path(tmp).write_bytes(c))
    return paths


def video_html(video: str, width: int, height: int, label: str, address: str = ADDRESS) -> str:
    """A ``<video>`` element for video ``video``'s files, with its poster and controls.

    ``label`` is its accessible name. It loads only its first bytes until played
    (``preload="metadata"``), is muted (it has no sound) and fits its column.
    """
    name = html.escape(video, quote=True)
    return (f'<video class="hrl-video" controls muted playsinline preload="metadata" '
            f'width="{width}" height="{height}" poster="{address}/{name}.png" '
            f'aria-label="{html.escape(label, quote=True)}">'
            f'<source src="{address}/{name}.mp4" type="video/mp4">'
            f'<a href="{address}/{name}.mp4">{html.escape(label)} (MP4)</a></video>')


def representative_seed(runs, made_on: dict[int, str], cpu: str) -> int:
    """The seed a video replays: the most typical of those made on processor ``cpu``.

    Of those seeds, the one whose last run took nearest the median last run of all of
    ``runs``' experiments (the lowest on a tie). ``runs``: a humanoid experiment's runs;
    ``made_on``: each seed's processor.
    """
    last = runs[runs.run == runs.run.max()].set_index("seed").sim_seconds
    here = sorted(s for s in last.index if made_on.get(int(s)) == cpu)
    if not here:
        raise ValueError(f"no seed of these runs was made on {cpu!r}")
    median = float(last.median())
    return int(min(here, key=lambda s: (abs(float(last.loc[s]) - median), s)))


def check_videos(videos, cpu: str, load_runs=store.load_runs, load_manifest=store.load_manifest
                 ) -> None:
    """Raises ValueError, naming each fault, unless the cached videos still show the cached runs.

    ``videos``: ``field3d-videos``' rows, made on processor ``cpu``. Each replayed run must have
    its cached run's options, falls and decisions and, to 1e-6 s, its simulated seconds; and each
    experiment's videos must replay the seed :func:`representative_seed` picks now.
    """
    faults = []
    for experiment, rows in videos.groupby("experiment", sort=False):
        runs = load_runs(experiment)
        cached = runs.set_index(["seed", "run"])
        for r in rows.itertuples():
            if (r.replay_seed, r.replay_run) not in cached.index:
                faults.append(f"video {r.video!r} replays run {r.replay_run} of {experiment} "
                              f"seed {r.replay_seed}, which is not cached")
                continue
            c = cached.loc[(r.replay_seed, r.replay_run)]
            if ((r.steps, r.falls, r.decisions) != (c.steps, c.falls, c.decisions)
                    or abs(r.sim_seconds - c.sim_seconds) > 1e-6):
                faults.append(f"video {r.video!r} replays run {r.replay_run} of {experiment} "
                              f"seed {r.replay_seed} as {r.steps} options, {r.falls} falls, "
                              f"{r.decisions} decisions and {r.sim_seconds:.6f} s, but the "
                              f"cached run has {int(c.steps)}, {int(c.falls)}, "
                              f"{int(c.decisions)} and {c.sim_seconds:.6f} s")
        chosen = representative_seed(runs, made_on(load_manifest(experiment)), cpu)
        filmed = sorted({int(s) for s in rows.replay_seed})
        if filmed != [chosen]:
            faults.append(f"the videos replay {experiment} seed(s) {filmed}, but the seed the "
                          f"rule picks is now {chosen}: set it in hrl/registry/field3d.py")
    if faults:
        raise ValueError("; ".join(faults) + "; then rerun `hrl run field3d-videos --fresh`")


def made_on(manifest: dict) -> dict[int, str]:
    """Each cached seed's processor, from its record (older records: the manifest's machine)."""
    return {int(s): record.get("cpu") or manifest["machine"]["cpu"]
            for s, record in manifest["seeds"].items()}
