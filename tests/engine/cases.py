"""What the engine's tests share: a small experiment, a task whose worker dies, source edits.

Imported by the test modules beside it (pytest puts this folder on the path); the fixtures that
use these (``tree``, ``cache``) are in ``tests/conftest.py``.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import time
from pathlib import Path

import pandas as pd

from hrl.registry import get


def small(runs: int):
    """2d-flat-wa cut to 3 seeds of ``runs`` runs, named "small": seconds to run, any cache."""
    return dataclasses.replace(get("2d-flat-wa"), name="small", runs=runs, seeds=3)


def edit(path: Path, old: str, new: str) -> None:
    """Edits a source file of the copy as if before this process started (its time set back).

    The process runs the code it loaded, so a file changed after it started would be refused
    (:func:`hrl.engine.identity.loaded_modules`); each test makes what runs what the edit says
    (a monkeypatch), or the edit changes no behaviour.
    """
    text = path.read_text()
    assert old in text, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, 1))
    os.utime(path, ns=(0, 0))


@dataclasses.dataclass(frozen=True)
class DyingTask:
    """A measurement's task whose worker is killed (as by the out-of-memory killer) in unit 1.

    ``deaths``: how many times unit 1 dies before it succeeds, counted in files under
    ``marks``; ``pause``: seconds each unit takes (so that others are still running).
    """

    marks: str
    deaths: int
    units: int = 3
    pause: float = 0.0

    def run(self, unit):
        if unit == 1 and len(list(Path(self.marks).glob("*"))) < self.deaths:
            (Path(self.marks) / f"{os.getpid()}").write_text("died")
            os.kill(os.getpid(), signal.SIGKILL)
        time.sleep(self.pause)
        return pd.DataFrame({"square": [unit * unit]}), {}
