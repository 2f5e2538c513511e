"""Named experiments, the runner that makes their results, and the cache under ``data/``."""

from hrl.experiments.registry import EXPERIMENTS, Experiment, get, of_chapter
from hrl.experiments.runner import parse_seeds, run, run_seed

__all__ = ["EXPERIMENTS", "Experiment", "get", "of_chapter", "parse_seeds", "run", "run_seed"]
