"""Sphinx extension: a chapter that cannot load its cache fails the build with the reason.

When a chapter's loader refuses a cache (a ``CacheError``: a seed damaged, made by other code,
missing), MyST-NB reports only "Executing notebook failed: CellExecutionError" and leaves the
traceback in a log file. With ``nb_execution_show_tb`` the traceback is in the warning; this
extension cuts it down to what a reader can act on: the CacheError's lines, one per failing
cache, each with its fix. It rewrites the warning before Sphinx's ``-W`` turns it into the
error that stops the build, so the console shows the reason either way.
"""

from __future__ import annotations

import logging
import re
from typing import Any

from sphinx.application import Sphinx

__version__ = "0.1.0"

_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_FAILED = "Executing notebook failed"


def cache_error_lines(traceback: str) -> list[str]:
    """The message of the last ``CacheError`` in a (possibly coloured) traceback, by line."""
    text = _ANSI.sub("", traceback)
    found = list(re.finditer(r"CacheError: (.*)", text))
    if not found:
        return []
    lines = [found[-1][1].strip()]
    for line in text[found[-1].end():].splitlines()[1:]:
        if not line.startswith("  ") or not line.strip():
            break
        lines.append(line.strip())
    return [line for line in lines if line]


class _CacheErrorsFirst(logging.Filter):
    """Rewrites MyST-NB's "Executing notebook failed" warning to the CacheError it hides."""

    def filter(self, record: logging.LogRecord) -> bool:
        message = str(record.msg)
        if message.startswith(_FAILED) and "CacheError" in message:
            lines = cache_error_lines(message)
            record.msg = f"{_FAILED}: " + "\n  ".join(lines)
            record.args = ()
        return True


def _on_builder_inited(app: Sphinx) -> None:
    for handler in logging.getLogger("sphinx").handlers:
        if any(type(f).__name__ == "WarningIsErrorFilter" for f in handler.filters):
            handler.filters.insert(0, _CacheErrorsFirst())


def setup(app: Sphinx) -> dict[str, Any]:
    """Register the extension (``nb_execution_show_tb: true`` puts the traceback in the warning)."""
    app.connect("builder-inited", _on_builder_inited)
    return {"version": __version__, "parallel_read_safe": True, "parallel_write_safe": True}
