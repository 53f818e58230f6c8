# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 05 · Pushes along the walking direction (+x and −x)
#
# **What you will learn.** How each controller rejects a push of 150 N for 0.2 s at the trunk's
# centre of mass, forward (+x) and backward (−x), while walking at 0.5 m/s; how "overshoot" and
# "settling time" are defined here (the paper does not define them); and how our numbers compare
# with the paper's: for +x, an x deviation of 0.4 for RL against 0.65 for MPC and RL settling about
# 0.25 s sooner; for −x, RL deviates slightly more and takes 0.3 s longer to recover.
#
# **How long it takes.** On this 2-core machine: 2 directions × 5 seeds, each trial about 8 s (the
# push comes 4 to 6 s into the walk, then 3 s are watched). PPO (about 30× real time) needs seconds;
# MPC (about 0.7× real time) about 3 minutes; the videos about half a minute: **about 5 minutes**
# (measured in the last full run). Cached trials make a rerun take seconds. Fast mode
# (`GO1STUDY_FAST=1`): 1 seed, a push at about 0.5 s, 1.5 s trials, a smaller planner; well under a
# minute.

# %% tags=["parameters"]
from go1study import experiments, fastmode

FAST = fastmode.is_fast()
SEEDS = fastmode.pick([0, 1, 2, 3, 4], [0])
DIRECTIONS = ("+x", "-x")
#: The paper's push: 150 N for 0.2 s, world frame, at the trunk's centre of mass.
FORCE_N = 150.0
PUSH_DURATION_S = 0.2
#: The push starts at a seed-dependent time in [EARLIEST_S, EARLIEST_S + SPREAD_S] (s), the same for both
#: controllers; AFTER_PUSH_S of walking are watched after it ends.
EARLIEST_S = fastmode.pick(4.0, 0.5)
SPREAD_S = fastmode.pick(2.0, 0.2)
AFTER_PUSH_S = fastmode.pick(3.0, 0.8)
#: Settling band (m/s) around the pre-push velocity; the other push-response settings are
#: experiments.PUSH_RESPONSE.
BAND_MPS = experiments.PUSH_RESPONSE["band"]
#: The planner: go1study.planner.tuned(); in fast mode with experiments.FAST_PLANNER_OVERRIDES.
MPC_PLANNER = experiments.study_planner()
#: Videos around the push: frame rate and size in pixels (width, height).
VIDEO_FPS = fastmode.pick(20, 5)
VIDEO_SIZE = fastmode.pick((320, 240), (96, 72))

# %%
import matplotlib.pyplot as plt
import mediapy as media
import numpy as np
import pandas as pd
import seaborn as sns
from IPython.display import Markdown, display

sns.set_theme(style="whitegrid")
CONTROLLERS = [experiments.ppo(), experiments.mpc(MPC_PLANNER)]
PAPER = experiments.PAPER

# %% [markdown]
# ## The trials
#
# `experiments.push_scenario(seed, direction, ...)` is the standardized walk with one push. Its
# start is drawn from the seed (`experiments.push_time`), so both controllers get the same push at
# the same moment, and each seed a different moment of the gait cycle.

# %%
study = experiments.push_study("push_x", CONTROLLERS, DIRECTIONS, SEEDS, force_n=FORCE_N,
                               duration_push_s=PUSH_DURATION_S, earliest_s=EARLIEST_S, spread_s=SPREAD_S,
                               after_push_s=AFTER_PUSH_S, band_mps=BAND_MPS)
trials, trajectories = study.trials, study.trajectories
print(f"wrote {len(trials)} trials to {study.path}")
study.scenarios

# %%
trials[["controller", "direction", "seed", "push_start_s", "position_deviation_m", "velocity_overshoot_mps",
        "settling_time_s", "vx_back_to_command_s", "failed_after_push", "meets_push_bar"]].round(3)

# %% [markdown]
# ## Overshoot and settling time: the definitions
#
# The paper does not define them. Ours, verbatim from `metrics.push_response`'s docstring (here
# `v` is the CoM velocity along the push axis, vx for these pushes):

# %%
settings = experiments.PUSH_RESPONSE
display(Markdown(experiments.push_definitions().replace("``", "`") + "\n\n" +
                 f"Settings: `band` = {BAND_MPS} m/s, `smooth_s` = {settings['smooth_s']} s, "
                 f"`window_s` = {settings['window_s']} s (cut to the data after the push), `baseline_s` = "
                 f"{settings['baseline_s']} s. **Position deviation** (the paper's \"deviation\", read from its "
                 "position plots, units not stated there; ours in m) = peak |x − its straight-line trend over the "
                 "`baseline_s` before the push| from the push start to the end of the window."))

# %% [markdown]
# ## Results across seeds
#
# Mean ± standard deviation over seeds; a settling time of ∞ means the velocity was still outside
# the band at the end of the window (counted, and left out of the mean). `meets the push bar`
# counts the trials with no failure in which vx came back within 0.1 m/s of the 0.5 m/s command
# within 2 s of the push's end (`vx_back_to_command_s`), the bar the controllers were built to.

# %%
labels = [c.label for c in CONTROLLERS]
summary = experiments.push_table(trials, DIRECTIONS, labels)
summary["paper deviation"] = [PAPER["push_+x_deviation"].get(c, np.nan) if d == "+x" else np.nan
                              for d, c in summary.index]
summary

# %% [markdown]
# The paper compares settling times as a difference: RL settles about 0.25 s sooner than MPC after
# a +x push, and takes 0.3 s longer after a −x push. Ours, mean RL minus mean MPC (finite values only):

# %%
diff = experiments.rl_minus_mpc(trials, "settling_time_s").rename("ours: RL − MPC (s)").to_frame()
diff["paper: RL − MPC (s)"] = [-PAPER["push_+x_settling_advantage_rl_s"] if d == "+x"
                               else PAPER["push_-x_settling_disadvantage_rl_s"] for d in diff.index]
diff.round(3)

# %% [markdown]
# ## Through the push
#
# Velocity along the push (top) and position deviation from the pre-push trend (bottom), mean over
# seeds with a band of one standard deviation, on a clock that starts with the push. The red band
# is the push; the dashed lines in the +x panel are the paper's deviations.

# %%
aligned = experiments.push_aligned(trajectories)
fig = experiments.plot_push_response(aligned, directions=DIRECTIONS, after_s=AFTER_PUSH_S, force_n=FORCE_N,
                                     paper_deviation={"+x": PAPER["push_+x_deviation"]})
plt.show()

# %% [markdown]
# ## Videos
#
# The first seed's +x push for each controller, from half a second before the push to 1.5 s after it
# (the red arrow is the push).

# %%
videos = experiments.push_videos(trajectories, seed=SEEDS[0], direction=DIRECTIONS[0], fps=VIDEO_FPS,
                                 size=VIDEO_SIZE, duration_s=fastmode.pick(2.2, 0.4))
media.show_videos(videos, fps=VIDEO_FPS)

# %% [markdown]
# ## Try it
#
# 1. Double the push, `FORCE_N = 300.0`. Predict first: does the position deviation double, and
#    which controller is first to fall (look at `falls after the push`)?
# 2. Narrow the settling band, `BAND_MPS = 0.05`.
#    Which settling times grow most, and why does the trot's stride-by-stride oscillation matter here?
# 3. Push for longer with the same impulse, `FORCE_N = 75.0, PUSH_DURATION_S = 0.4`. Is the response
#    set by the impulse alone?
