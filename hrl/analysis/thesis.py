"""Numbers the thesis reports, each with the table or section it comes from.

The chapters print these beside our own results; nothing in the library computes with them.
"""

import math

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

#: Table 2.2: the 3D experiments' parameters as printed; as Table 2.1 but for d_max and h, and
#: the reward of 1000 if |f2| < 2 (m, the goal corner's distance in the agent's frame).
TABLE_2_2 = {
    "alpha": 0.2, "gamma": 0.99, "epsilon": 0.1, "k_min": 5, "k_max": 10, "d_max": 5.0,
    "h": 2.5, "goal_reward": 1000.0, "goal_radius": 2.0,
}

#: §2.3.2: a 3D run ends after 3600 seconds or on reaching the goal area.
TIME_LIMIT_3D = 3600.0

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


#: Fig. A.1's caption: the wave of eq. A.4, y(t) = A sin(2πt/T + φ) + C.
FIG_A_1 = {"amplitude": 2.0, "period": 3.0, "phase": math.pi / 4, "offset": 1.0}

#: Fig. A.2's caption: the two waves y_1 and y_2 whose sum it plots, as (A_i, T_i, φ_i, C_i).
FIG_A_2 = ((2.0, 5.0, 0.0, 1.0), (2.5, 5.0, math.pi, 0.0))

#: Appendix B, eq. B.2: the blood-test example. P(I) the prior of infection, P(T|I) and P(T|¬I)
#: the chances of a positive test with and without it, and the posterior P(I|T) it prints.
BAYES_B_2 = {"prior": 1e-6, "p_positive_infected": 0.99, "p_positive_healthy": 0.05,
             "posterior": 1.98e-5}


#: §2.3.2: a primitive option (2 s of one gait) moves the robot about half a metre.
OPTION_DISTANCE_ABOUT = 0.5

#: Table 4.1 (titled 3D, used in 2D, §4.3.1): the sub-goal discovery parameters.
TABLE_4_1 = {"lam": 0.7, "theta_rho": 2.0, "theta_zeta": 2.0}

#: Table 4.2: cumulative steps to goal after 100 runs over 30 experiments (the text of §4.4 and
#: §4.5 calls it Table 3.4).
TABLE_4_2 = {
    "flat": (4160.0, 8.91e6),
    "filter": (3860.0, 5.98e6),
    "nofilter": (5480.0, 1.75e7),
}

#: §4.5: Welch's t-tests on Table 4.2's distributions: (a, b, alternative for a against b, p).
WELCH_4_5 = (
    ("flat", "filter", "greater", 0.33),
    ("flat", "nofilter", "less", 0.082),
    ("filter", "nofilter", "less", 0.036),
)

#: §4.5, read from Fig. 4.6: without the filter, a sub-goal in the upper left corner was made
#: twice; Fig. 4.2: ζ's threshold 2 and a good sub-goal found at run 16 in one experiment.
ZETA_GOOD_SUBGOAL_RUN = 16


#: §3.5: with the to-door option the humanoid performs its 100 runs almost 3 hours faster
#: than the flat learner, the total run time down by one sixth (no table or test is printed;
#: the two imply about 18 hours for the flat learner and 15 with the option).
SAVED_3D_HOURS_ABOUT = 3.0
SAVED_3D_SHARE_ABOUT = 1 / 6

#: §4.5, read from Figs. 4.7-4.8: with discovered sub-goals the humanoid does about as well as
#: the flat learner until run 50, then worse; after 100 runs the difference in cumulative time
#: is not significant (no p-value is printed).
DISCOVERY_3D_LEVEL_UNTIL_RUN = 50
