"""The book's build extension that puts a chapter's cache refusal on the console."""

import importlib.util
import logging
from pathlib import Path

spec = importlib.util.spec_from_file_location(
    "cache_errors", Path(__file__).resolve().parents[1] / "_ext" / "cache_errors.py")
cache_errors = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cache_errors)

TRACEBACK = (
    "Executing notebook failed: CellExecutionError\n"
    "\x1b[0;31mCacheError\x1b[0m: the cached results cannot be used:\n"
    "  data/x: seed 1 is damaged; the runner runs it again: `hrl run x`\n"
    "  data/y: no cached results; make them with `hrl run y`\n"
    "\n"
    "Some other text\n")


def test_the_cache_error_is_cut_out_of_a_coloured_traceback():
    assert cache_errors.cache_error_lines(TRACEBACK) == [
        "the cached results cannot be used:",
        "data/x: seed 1 is damaged; the runner runs it again: `hrl run x`",
        "data/y: no cached results; make them with `hrl run y`"]
    assert cache_errors.cache_error_lines("ValueError: something else") == []


def test_the_warning_is_rewritten_and_others_left_alone():
    record = logging.LogRecord("sphinx", logging.WARNING, "", 0, TRACEBACK, (), None)
    assert cache_errors._CacheErrorsFirst().filter(record)
    assert record.msg.splitlines() == [
        "Executing notebook failed: the cached results cannot be used:",
        "  data/x: seed 1 is damaged; the runner runs it again: `hrl run x`",
        "  data/y: no cached results; make them with `hrl run y`"]
    other = logging.LogRecord("sphinx", logging.WARNING, "", 0, "Executing notebook failed: "
                              "NameError", (), None)
    cache_errors._CacheErrorsFirst().filter(other)
    assert other.msg == "Executing notebook failed: NameError"
