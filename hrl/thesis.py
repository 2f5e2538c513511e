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

#: Table 3.1: the 2D to-door option: I = {s : s_x < 50}, beta = gauss(s, (50, 50), h).
TABLE_3_1 = {"initiation_x_below": 50.0, "centre": (50.0, 50.0)}

#: Table 3.3: cumulative steps to goal after 100 runs over 30 experiments, mean and sample
#: variance (the unit is not stated; the text of §3.4 calls it Table 3.4).
TABLE_3_3 = {
    "flat": (4160.0, 8.91e6),
    "init": (1280.0, 5.21e5),
    "uninit": (2880.0, 2.04e6),
}

#: §3.5: Welch's t-tests on Table 3.3's distributions: (a, b, alternative for a against b, p).
WELCH_3_5 = (
    ("flat", "init", "greater", 6.5e-6),
    ("flat", "uninit", "greater", 0.020),
    ("init", "uninit", "less", 1.1e-6),
)

#: §3.5, read from the text: with the pre-initialised option the agent needs about 40% fewer
#: steps in the first runs, and has learned a good policy after about 10 runs.
FIRST_RUNS_FEWER = 0.40
INIT_LEARNED_AFTER_RUNS = 10
