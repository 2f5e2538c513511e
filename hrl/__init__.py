"""hrl: a replication of 'Practical Hierarchical Reinforcement Learning in Continuous Domains'."""

__version__ = "0.1.0"
