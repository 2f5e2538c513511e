"""The humanoid's videos in the book: a cached video's files beside the pages, and its HTML.

The videos are cached in ``field3d-videos``' seed files (the MP4's bytes and a poster frame). A
chapter writes each into the static folder of the book being built (:func:`static_folder`, found
from the folder the chapter runs in), which the build copies next to the pages, and shows a
``<video>`` element that plays offline in every browser.
"""

from __future__ import annotations

import html
import io
from pathlib import Path

import numpy as np

from hrl.engine import disk, manifests, store
from hrl.engine.machines import REPLAY_V3, replay_class

#: The book's configuration, at its root: the folder :func:`static_folder` looks for.
CONFIG = "_config.yml"
#: Where the videos go under the book's root: its ``html_static_path`` (``book/_static``),
#: ignored by git.
STATIC = Path("book") / "_static" / "videos"
#: The videos' address from a built page (pages are in ``book/``, static files in ``_static/``).
ADDRESS = "../_static/videos"


def png(image: np.ndarray) -> bytes:
    """PNG bytes of an RGB image (height, width, 3) uint8."""
    from PIL import Image

    out = io.BytesIO()
    Image.fromarray(np.asarray(image, np.uint8)).save(out, format="PNG", optimize=True)
    return out.getvalue()


def static_folder(start: Path | None = None) -> Path:
    """The videos' folder in the static files of the book that holds ``start``.

    Walks up from ``start`` (by default the working directory: the build and ``jupytext
    --execute`` run a chapter in its own folder, ``book/``) to the first folder holding
    ``_config.yml``, the book's root, and returns its ``book/_static/videos``. Nothing is read,
    so a second checkout or an installed ``hrl`` writes beside the book being built.
    """
    start = Path.cwd() if start is None else Path(start)
    here = start.resolve()
    for folder in (here, *here.parents):
        if (folder / CONFIG).is_file():
            return folder / STATIC
    raise FileNotFoundError(
        f"no {CONFIG} in {here} or any folder above it, so no book to write the videos into: "
        f"run the chapter from inside the book (its folder book/, as the build does), or pass "
        f"the folder to write them into")


def video_files(arrays: dict[str, np.ndarray], video: str, folder: Path | None = None
                ) -> tuple[Path, Path]:
    """Writes video ``video``'s MP4 and poster from a seed's ``arrays`` into ``folder``.

    ``folder``: by default :func:`static_folder`, the book's that the working directory is in.
    Written atomically, and only where the bytes differ, so a rebuild leaves them untouched.
    """
    if f"{video}_mp4" not in arrays:
        known = sorted(k[:-4] for k in arrays if k.endswith("_mp4"))
        raise ValueError(f"no video {video!r} in these arrays; they hold {known}")
    folder = static_folder() if folder is None else Path(folder)
    paths = folder / f"{video}.mp4", folder / f"{video}.png"
    for path, content in zip(paths, (arrays[f"{video}_mp4"].tobytes(),
                                     png(arrays[f"{video}_poster"])), strict=True):
        if not path.exists() or path.read_bytes() != content:
            disk.atomic_write(path, lambda tmp, c=content: Path(tmp).write_bytes(c))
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


def machines(manifest: dict) -> dict[int, dict]:
    """Each cached seed's machine, from its record: ``cpu`` and ``isa``.

    ``cpu``: its processor (older records: the manifest's machine's); ``isa``: its
    instruction-set level, None where the record does not name it (made before records held it).
    """
    return {int(s): manifests.seed_machine(manifest, record)
            for s, record in manifest["seeds"].items()}


def _machine(machine: dict | str) -> dict:
    """A machine as :func:`machines` gives it, from itself or a processor's name alone."""
    return {"cpu": machine, "isa": None} if isinstance(machine, str) else machine


def replays_on(made: dict | str, there: dict | str) -> bool:
    """Whether a seed made on machine ``made`` replays bit for bit on machine ``there``.

    Each: a seed's machine (:func:`machines`) or a processor's name. Where both name their
    level, when the levels are of one class (:func:`hrl.engine.machines.replay_class`: x86-64-v3
    and v4 replay each other, no numpy function that picks its code by processor being on the
    simulation's path); where either does not (a seed from before records named it, made by
    code that had such functions on its path), only on the processor that made it.
    """
    made, there = _machine(made), _machine(there)
    if made.get("isa") and there.get("isa"):
        return replay_class(made["isa"]) == replay_class(there["isa"])
    return made["cpu"] == there["cpu"]


def _named(machine: dict | str) -> str:
    machine = _machine(machine)
    return repr(machine["cpu"]) + (f" ({machine['isa']})" if machine.get("isa") else "")


def replayable(made: dict[int, dict | str], there: dict | str) -> str:
    """For a page: how many of the seeds ``made`` (:func:`machines`) replay on ``there``, and why.

    "all 30: each made on an x86-64 processor at level x86-64-v3 or above" (both name their
    levels), "10 of 30: those made on an AMD EPYC" (neither does), or, where the seeds replay
    in both ways, "all 12: 2 made on an x86-64 processor at level x86-64-v3 or above, 10 on an
    AMD EPYC before seed records named the level".
    """
    from hrl.analysis.provenance import processor_name

    here = sorted(s for s, m in made.items() if replays_on(m, there))
    if not here:
        raise ValueError(f"no seed of these was made on a machine that {_named(there)} replays")
    there = _machine(there)
    name = processor_name(there["cpu"])
    by_cpu = f"on {'an' if name[:1].upper() in 'AEIOU' else 'a'} {name}"
    ways: dict[str, int] = {}
    for s in here:
        level = _machine(made[s]).get("isa") and there.get("isa") and replay_class(
            _machine(made[s])["isa"])
        way = (by_cpu if not level else
               f"on an x86-64 processor at level {level} or above" if level == REPLAY_V3[0]
               else f"at level {level}")
        ways[way] = ways.get(way, 0) + 1
    if len(ways) == 1:
        how = ("each made " if len(here) == len(made) else "those made ") + next(iter(ways))
    else:
        how = ", ".join(f"{n} made {way}" + (" before seed records named the level"
                                               if way == by_cpu else "")
                        for way, n in sorted(ways.items(), key=lambda item: item[0] == by_cpu))
    return f"all {len(here)}: {how}" if len(here) == len(made) else (
        f"{len(here)} of {len(made)}: {how}")


def representative_seed(runs, made: dict[int, dict | str], there: dict | str) -> int:
    """The seed a video replays: the most typical of those that replay bit for bit ``there``.

    Of the seeds made on a machine whose results machine ``there`` replays (:func:`replays_on`),
    the one whose last run took nearest the median last run of all of ``runs``' experiments (the
    lowest on a tie). ``runs``: a humanoid experiment's runs; ``made``: each seed's machine
    (:func:`machines`, or a processor's name).
    """
    last = runs[runs.run == runs.run.max()].set_index("seed").sim_seconds
    here = sorted(s for s in last.index
                  if int(s) in made and replays_on(made[int(s)], there))
    if not here:
        raise ValueError(f"no seed of these runs was made on a machine that {_named(there)} "
                         "replays bit for bit")
    median = float(last.median())
    return int(min(here, key=lambda s: (abs(float(last.loc[s]) - median), s)))


def check_videos(videos, load_runs=store.load_runs) -> None:
    """Raises ValueError, naming each fault, unless the cached videos still show the cached runs.

    ``videos``: ``field3d-videos``' rows. Each replayed run must have its cached run's options,
    falls and decisions and, to 1e-6 s, its simulated seconds. (Which seed a video replays was
    chosen by :func:`representative_seed` when it was made; the chapters say how typical it is
    of the experiments cached now.)
    """
    faults = []
    for experiment, rows in videos.groupby("experiment", sort=False):
        cached = load_runs(experiment).set_index(["seed", "run"])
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
    if faults:
        raise ValueError("; ".join(faults) + "; then rerun `hrl run field3d-videos --fresh`")
