"""Numbers the thesis reports, each with the table or section it comes from.

The chapters print these beside our own results; nothing in the library computes with them.
"""

#: Table 2.3: cumulative measures after 100 runs over 30 experiments, mean and sample variance.
TABLE_2_3 = {
    "steps": {"wa": (4160.0, 8.91e6), "lwr": (4340.0, 9.38e6)},          # (a) steps to goal
    "seconds": {"wa": (97.3, 5250.0), "lwr": (116.0, 7290.0)},           # (b) run time, s
    "seconds_per_step": {"wa": (2.26e-2, 3.05e-4), "lwr": (2.63e-2, 3.21e-4)},  # (c)
}

#: §2.5: Welch's t-tests of WA against LWR on Table 2.3's distributions: (alternative, p).
#: 'two-sided' is H1: μ_WA ≠ μ_LWR; 'less' is H1: μ_WA < μ_LWR.
WELCH_2_5 = {
    "steps": ("two-sided", 0.82),
    "seconds": ("less", 0.18),
    "seconds_per_step": ("less", 2.2e-11),
}

#: §2.5 and Fig. 2.3, read from the text: the mean steps of run 0 is under 200, run 1 rises to
#: about 600, and both methods find the goal quickly and reliably after about 20 runs.
RUN0_UNDER = 200.0
RUN1_ABOUT = 600.0
LEARNED_AFTER_RUNS = 20

#: Table 2.1: the 2D experiments' parameters as printed.
TABLE_2_1 = {
    "alpha": 0.2, "gamma": 0.99, "epsilon": 0.1, "k_min": 5, "k_max": 10, "d_max": 30.0,
    "h": 10.0, "goal_reward": 1000.0, "goal_radius": 5.0,
}

#: §2.3.2: a primitive option (2 s of one gait) moves the robot about half a metre.
OPTION_DISTANCE_ABOUT = 0.5
