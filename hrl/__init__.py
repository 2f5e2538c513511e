"""hrl: a replication of 'Practical Hierarchical Reinforcement Learning in Continuous Domains'."""

import os

# numba compiles the kernels' exponentials and logarithms with Intel's SVML where it finds it (the
# icc_rt package), whose last bits differ from the C library's; it reads this switch when it is
# first imported, so it is set before any kernel is (hrl.core.kernels refuses a numba that
# was imported earlier with SVML on).
os.environ["NUMBA_DISABLE_INTEL_SVML"] = "1"

__version__ = "0.1.0"
