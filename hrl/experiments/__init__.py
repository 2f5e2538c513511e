"""Named experiments, the runner that makes their results, and the cache under ``data/``."""

from hrl.experiments.registry import EXPERIMENTS, Experiment, get
from hrl.experiments.runner import parse_seeds, run, run_seed

__all__ = ["EXPERIMENTS", "Experiment", "get", "parse_seeds", "run", "run_seed"]
