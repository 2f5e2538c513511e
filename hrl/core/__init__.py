"""The algorithms, with no I/O.

HEDGER (its numpy reference and compiled kernels), the agent and its one run loop, options, and
sub-goal discovery.
"""
