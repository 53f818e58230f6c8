# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python (go1study)
#     language: python
#     name: go1study
# ---

# %% [markdown]
# # 08 · Pushes from four directions
#
# **What you will learn.** How each controller rejects a push of 150 N for 0.2 s at the trunk's
# centre of mass while walking along +x at 0.5 m/s: forward (+x), backward (−x), to its right (−y)
# and to its left (+y). One code path runs all four directions; how "overshoot" and "settling time"
# are defined here (the paper does not define them); and how our numbers compare with the paper's:
# for +x an x deviation of 0.4 for RL against 0.65 for MPC, RL settling about 0.25 s sooner; for −x
# RL deviates slightly more and takes 0.3 s longer; sideways RL recovers 0.33 s sooner while MPC's
# lateral velocity deviates less.
#
# **How long it takes.** On a 2-core machine: 4 directions × 30 evaluation seeds (more than the
# study's usual 10: the response metrics leave out the pushes that fell), each trial about 8 s (the
# push comes 4 to 6 s into the walk, then 3 s are watched). The three PPO policies' 360 trials take
# a few minutes; the MPC's 120 (`planner.study()`, two rounds of planning per replan, at about 0.2
# of real time per one-thread worker) most of the rest: **48 minutes** measured (2,869 s with
# `GO1STUDY_EXECUTOR=processes` and an empty cache for the MPC's trials). Cached trials make a rerun
# take seconds. Fast mode (`GO1STUDY_FAST=1`): 1 seed, a push at about 0.5 s,
# 1.5 s trials, a smaller planner (`planner.fast()`); well under a minute.

# %% tags=["parameters"]
from go1study import experiments, fastmode

#: The push study: seeds, directions, the paper's push (150 N for 0.2 s) and its timing (the push
#: starts at a seed-dependent time in [earliest_s, earliest_s + spread_s], the same for both
#: controllers; after_push_s of walking are watched after it ends), and the settling band (m/s).
CONFIG = fastmode.pick(experiments.PushStudyConfig.paper(), experiments.PushStudyConfig.fast())
#: The planner: go1study.planner.study(), or go1study.planner.fast() in fast mode.
MPC_PLANNER = experiments.study_planner()
#: Videos around the push: frame rate, size in pixels and simulated seconds shown.
VIDEO = fastmode.pick(experiments.VideoConfig(duration_s=2.2), experiments.VideoConfig.fast())

# %%
import dataclasses  # noqa: F401  (the "Try it" exercises use it)

import matplotlib.pyplot as plt
import mediapy as media
import numpy as np
import pandas as pd
import seaborn as sns
from IPython.display import Markdown, display

sns.set_theme(style="whitegrid")
CONTROLLERS = experiments.study_controllers(MPC_PLANNER)
PAPER = experiments.PAPER
DIRECTIONS = CONFIG.directions

# %% [markdown]
# ## The trials
#
# `experiments.push_scenario(seed, direction, ...)` is the standardized walk with one push. Its
# start is drawn from the seed (`experiments.push_time`), so both controllers get the same push at
# the same moment, and each seed a different moment of the gait cycle. `experiments.push_study`
# runs every controller, direction and seed (cached) and writes the pushes along x to the results
# table `push_x` and those along y to `push_y`, each with its config and provenance.

# %%
study = experiments.push_study(CONTROLLERS, CONFIG)
trials, trajectories = study.trials, study.trajectories
print("wrote", {axis: str(path) for axis, path in study.paths.items()})
study.scenarios

# %%
trials[["controller", "policy_seed", "direction", "seed", "push_start_s", "position_deviation_m", "velocity_overshoot_mps",
        "settling_time_s", "vx_back_to_command_s", "failed_after_push", "meets_push_bar"]].round(3)

# %% [markdown]
# ## Overshoot and settling time: the definitions
#
# The paper does not define them. Ours, verbatim from `metrics.push_response`'s docstring (here
# `v` is the CoM velocity along the push axis: vx for ±x pushes, vy for ±y pushes):

# %%
settings = experiments.PUSH_RESPONSE
display(Markdown(experiments.push_definitions().replace("``", "`") + "\n\n" +
                 f"Settings: `band` = {CONFIG.band_mps} m/s, `smooth_s` = {settings['smooth_s']} s, "
                 f"`window_s` = {settings['window_s']} s (cut to the data after the push), `baseline_s` = "
                 f"{settings['baseline_s']} s. **Position deviation** (the paper's \"deviation\", read from its "
                 "position plots, units not stated there; ours in m) = peak |position along the push axis − "
                 "its straight-line trend over the `baseline_s` before the push| from the push start to the "
                 "end of the window."))

# %% [markdown]
# ## Results across seeds
#
# Mean ± standard deviation over seeds; a settling time of ∞ means the velocity was still outside
# the band at the end of the window (counted, and left out of the mean). `meets the push bar`
# counts the trials with no failure in which vx came back within 0.1 m/s of the 0.5 m/s command
# within 2 s of the push's end (`vx_back_to_command_s`), the bar the controllers were built to.

# %%
labels = experiments.labels(CONTROLLERS)
summary = experiments.push_table(trials, DIRECTIONS, labels)
summary["paper deviation"] = [PAPER["push_+x_deviation"].get(c, np.nan) if d == "+x" else np.nan
                              for d, c in summary.index]
summary

# %% [markdown]
# The RL rows pool the three trained policies (training seeds 0, 1 and 2 of the study's recipe,
# `rl.STUDY_RECIPE`); per policy:

# %%
experiments.per_policy_table(trials, ["position_deviation_m", "settling_time_s"], by=["direction"],
                             sums={"falls after the push": "failed_after_push"})

# %% [markdown]
# The paper compares the controllers as differences: RL settles about 0.25 s sooner than MPC after
# a +x push and takes 0.3 s longer after a −x push; sideways it settles 0.33 s sooner, while MPC's
# lateral velocity overshoots less (a positive RL − MPC overshoot). Ours, mean RL minus mean MPC
# (finite values only):

# %%
PAPER_SETTLING = {"+x": -PAPER["push_+x_settling_advantage_rl_s"], "-x": PAPER["push_-x_settling_disadvantage_rl_s"],
                  "+y": -PAPER["push_y_settling_advantage_rl_s"], "-y": -PAPER["push_y_settling_advantage_rl_s"]}
diff = pd.concat([experiments.rl_minus_mpc(trials, "settling_time_s").rename("ours: settling RL − MPC (s)"),
                  experiments.rl_minus_mpc(trials, "velocity_overshoot_mps").rename("ours: overshoot RL − MPC (m/s)")],
                 axis=1)
diff["paper: settling RL − MPC (s)"] = [PAPER_SETTLING[d] for d in diff.index]
diff["paper: overshoot RL − MPC"] = ["> 0" if d[1] == "y" else "—" for d in diff.index]
diff.round(3)

# %% [markdown]
# ## Through the push
#
# Velocity along the push (top) and position deviation from the pre-push trend (bottom), mean over
# seeds with a band of one standard deviation, on a clock that starts with the push. The red band
# is the push; the dashed lines in the +x panel are the paper's deviations (it gives no numbers for
# the other directions).

# %%
aligned = experiments.push_aligned(trajectories)
fig = experiments.plot_push_response(aligned, directions=DIRECTIONS, after_s=CONFIG.push.after_push_s,
                                     force_n=CONFIG.push.force_n, paper_deviation={"+x": PAPER["push_+x_deviation"]})
plt.show()

# %% [markdown]
# ## Videos
#
# The first seed's push along each direction for each controller (for RL, the policy of training
# seed 0), from half a second before the push
# (the red arrow is the push).

# %%
for direction in DIRECTIONS:
    videos = experiments.push_videos(trajectories, seed=CONFIG.seeds[0], direction=direction, fps=VIDEO.fps,
                                     size=VIDEO.size, duration_s=VIDEO.duration_s)
    print(f"push along {direction}")
    media.show_videos(videos, fps=VIDEO.fps)

# %% [markdown]
# ## Try it
#
# 1. Double the push, `CONFIG = dataclasses.replace(CONFIG, push=dataclasses.replace(CONFIG.push, force_n=300.0))`.
#    Predict first: does the position deviation double, and which controller and direction fall
#    first (look at `falls after the push`)?
# 2. Narrow the settling band, `dataclasses.replace(CONFIG, band_mps=0.05)`. Which settling times
#    grow most, and why does the trot's stride-by-stride oscillation matter here?
# 3. Compare `+y` with `−y` in the summary. The robot is left-right symmetric: is the difference
#    between the two directions smaller than the spread across seeds? If not, what in the gait could
#    break the symmetry?

# %% [markdown] tags=["solution"]
# ### Solutions
#
# On the first seed (a full answer runs them all).
#
# 1. Twice the impulse gives more than twice the deviation once the feet slip or a step is lost,
#    and the side pushes (±y) fall first (`failed_after_push`): the stance is narrow across the trunk.
# 2. With the band at 0.05 m/s the settling times grow most for the controller whose velocity
#    oscillates more within a stride: a trot's CoM velocity swings with every step, and a band
#    narrower than that swing is never entered for good (infinite settling time).
# 3. With one seed there is no spread to compare; with all seeds, compare the ±y difference with
#    the standard deviation across seeds in the summary. A larger difference points at the gait: a
#    push lands at a different phase of the diagonal pair in stance, and the schedule starts with
#    one pair, which breaks the left-right symmetry.

# %% tags=["solution"]
SOLUTION_SEEDS = CONFIG.seeds[:1]
strong = dataclasses.replace(CONFIG.push, force_n=2 * CONFIG.push.force_n)
doubled = experiments.sweep(CONTROLLERS, [strong.scenario(s, d) for d in DIRECTIONS for s in SOLUTION_SEEDS],
                            summarize=lambda traj: experiments.push_summary(traj, band_mps=CONFIG.band_mps))
compare = pd.concat([trials[trials["seed"].isin(SOLUTION_SEEDS)].assign(force_n=CONFIG.push.force_n),
                     doubled.assign(force_n=strong.force_n)], ignore_index=True)
compare.pivot_table(index=["controller", "direction"], columns="force_n",
                    values=["position_deviation_m", "failed_after_push"]).round(3)

# %% tags=["solution"]
narrow = pd.DataFrame([{"controller": t.meta["label"], "direction": experiments.push_direction(experiments.trial_push(t).force_n),
                        "seed": t.meta["seed"],
                        **{f"settling_s@{band}": experiments.push_summary(t, band_mps=band)["settling_time_s"]
                           for band in (CONFIG.band_mps, 0.05)}}
                       for t in trajectories])
display(narrow.groupby(["controller", "direction"]).mean(numeric_only=True).drop(columns="seed").round(3))
sides = trials[trials["direction"].isin(["+y", "-y"])]
sides.groupby(["controller", "direction"])[["position_deviation_m", "settling_time_s"]].agg(["mean", "std"]).round(3)
