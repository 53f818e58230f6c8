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
# # 04 · The standardized task: walking straight at 0.5 m/s
#
# **What you will learn.** How the study compares two controllers on the paper's standardized
# task: the PPO policy ("RL") and predictive-sampling MPC walk along +x at 0.5 m/s on flat ground,
# on several seeds, through the same closed loop. We measure the mean forward velocity, the
# variance of the lateral velocity (the paper's number: RL 0.0012, MPC 0.056 m²/s²), the heading
# drift and the cost of transport, with a mean ± standard deviation across seeds (the paper shows
# a single run without error bars).
#
# **How long it takes.** On this 2-core machine: 5 seeds × 20 s per controller. PPO runs at about
# 30× real time (a few seconds in all); MPC at about 0.7× real time, so 100 simulated seconds take
# about 2.5 minutes; the two videos add about a minute. **About 5 minutes** (measured in the last
# full run) in all. Trials are cached by their config, so a rerun takes seconds. Fast mode
# (`GO1STUDY_FAST=1`) runs 1 seed × 2 s with a smaller planner in well under a minute.

# %% tags=["parameters"]
from go1study import experiments, fastmode

FAST = fastmode.is_fast()
#: Seeds (initial joint perturbation) and length of each walk (simulated s).
SEEDS = fastmode.pick([0, 1, 2, 3, 4], [0])
DURATION_S = fastmode.pick(20.0, 2.0)
#: Start-up left out of the statistics (s): the robot accelerates from standing.
WARMUP_S = fastmode.pick(2.0, 0.5)
COMMAND_VX_MPS = 0.5
#: The planner: go1study.planner.tuned(); in fast mode with experiments.FAST_PLANNER_OVERRIDES.
MPC_PLANNER = experiments.study_planner()
#: Videos: simulated seconds shown, frame rate, size in pixels (width, height).
VIDEO_S = fastmode.pick(6.0, 0.4)
VIDEO_FPS = fastmode.pick(20, 5)
VIDEO_SIZE = fastmode.pick((320, 240), (96, 72))

# %%
import functools

import matplotlib.pyplot as plt
import mediapy as media
import numpy as np
import pandas as pd
import seaborn as sns

from go1study import configdoc, metrics

sns.set_theme(style="whitegrid")
pd.set_option("display.max_colwidth", 90)
CONTROLLERS = [experiments.ppo(), experiments.mpc(MPC_PLANNER)]
PAPER = experiments.PAPER

# %% [markdown]
# ## The two controllers and the trial
#
# A controller is named by a serializable `ControllerSpec`: `experiments.ppo()` loads the shipped
# policy from `data/policies/ppo_tuned`, `experiments.mpc(planner)` runs predictive sampling with
# the planner settings below. Every trial is cached under a hash of the spec, the scenario and the
# source of the simulating code, so rerunning this notebook only re-plots.

# %%
configdoc.config_table(MPC_PLANNER).drop(columns="doc").set_index("field").T

# %%
scenarios = [experiments.walk_scenario(seed, duration_s=DURATION_S, command_vx_mps=COMMAND_VX_MPS)
             for seed in SEEDS]
configdoc.config_table(scenarios[0])

# %% [markdown]
# ## Run
#
# One trial per controller and seed; `sweep` returns one summary row per trial (see
# `experiments.walk_summary` for each column) and we keep the trajectories for the plots.

# %%
trajectories = []
trials = experiments.sweep(CONTROLLERS, scenarios, keep=trajectories,
                           summarize=functools.partial(experiments.walk_summary, after_s=WARMUP_S))
path = experiments.write_results("standardized_task", trials, config={
    "seeds": SEEDS, "duration_s": DURATION_S, "warmup_s": WARMUP_S, "command_vx_mps": COMMAND_VX_MPS,
    "controllers": CONTROLLERS})
print(f"wrote {len(trials)} trials to {path}")
trials[["controller", "seed", "failed", "mean_vx_mps", "vy_variance", "yaw_drift_deg", "final_y_m",
        "cot_paper", "realtime_factor"]].round(4)

# %% [markdown]
# ## Across seeds
#
# Mean ± standard deviation over the seeds (with one seed the standard deviation is undefined).
# `vy_variance` is the variance of the CoM lateral velocity over the walk after the start-up, in
# m²/s², the paper's metric; `yaw_drift_deg` is the change of heading over the whole walk;
# `cot_paper` is the paper's cost of transport (notebook 08 treats it properly, over 50 s).

# %%
metrics_cols = ["mean_vx_mps", "vy_variance", "yaw_drift_deg", "final_y_m", "cot_paper", "mean_trunk_height_m"]
summary = experiments.summary_table(trials, metrics_cols)
summary["failed trials"] = trials.groupby("controller")["failed"].sum()
summary["paper vy_variance"] = [PAPER["vy_variance"].get(c, np.nan) for c in summary.index]
summary

# %% [markdown]
# ## Velocities over time
#
# The CoM velocity in the world frame, mean over seeds with a band of one standard deviation. The
# dashed lines mark the command (top) and, for the lateral velocity, ±1 standard deviation of the
# paper's lateral velocity (√variance) for each controller.

# %%
long = experiments.timeseries(trajectories, ["vx", "vy"])
colours = experiments.palette(long["controller"])
fig, axes = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
sns.lineplot(data=long, x="t", y="vx", hue="controller", palette=colours, errorbar="sd", ax=axes[0])
axes[0].axhline(COMMAND_VX_MPS, color="k", linestyle="--", label=f"command {COMMAND_VX_MPS} m/s")
axes[0].set(ylabel="forward velocity vx (m/s)", title="Standardized task: forward CoM velocity (flat ground)")
sns.lineplot(data=long, x="t", y="vy", hue="controller", palette=colours, errorbar="sd", ax=axes[1])
for ctrl, var in PAPER["vy_variance"].items():
    for sign in (1, -1):
        axes[1].axhline(sign * np.sqrt(var), color=colours.get(ctrl, "k"), linestyle="--",
                        label=f"paper {ctrl}: ±√{var} m/s" if sign == 1 else None)
axes[1].set(xlabel="time (s)", ylabel="lateral velocity vy (m/s)",
            title="Standardized task: lateral CoM velocity")
for ax in axes:
    ax.axvspan(0, WARMUP_S, color="gray", alpha=0.1)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
fig.tight_layout()
plt.show()

# %% [markdown]
# The paper's headline number of this task, per seed, against the paper (a log scale: the two
# paper values differ by a factor of about 50).

# %%
fig, ax = plt.subplots(figsize=(6, 4))
sns.stripplot(data=trials, x="controller", y="vy_variance", hue="controller", palette=colours, size=8, ax=ax)
for i, ctrl in enumerate(trials["controller"].unique()):
    if ctrl in PAPER["vy_variance"]:
        ax.hlines(PAPER["vy_variance"][ctrl], i - 0.3, i + 0.3, color="k", linestyle="--",
                  label="paper" if i == 0 else None)
ax.set(yscale="log", xlabel="controller", ylabel="vy variance (m²/s²)",
       title="Lateral-velocity variance per seed (dashed: paper)")
ax.legend(fontsize="small")
plt.show()

# %% [markdown]
# ## The gait
#
# How the feet meet the ground (`metrics.gait_pattern`, start-up skipped): the fraction of time each
# foot is down (a trot: about 0.5 each; a foot near 0 or 1 means a three-legged gait), how often
# the two feet of each diagonal pair agree (a trot: near 1), and how often a foot's contact matches
# the 2 Hz trot schedule both controllers were given (down in its stance half, up in its swing half).

# %%
gait_rows = [{"controller": traj.meta["label"], "seed": traj.meta["seed"],
              **metrics.gait_pattern(traj.frame, after_s=min(WARMUP_S, DURATION_S / 2), cadence_hz=2.0)}
             for traj in trajectories]
pd.DataFrame(gait_rows).groupby("controller", sort=False).mean(numeric_only=True).drop(columns="seed").round(2)

# %% [markdown]
# ## Videos
#
# The first seed of each controller, from the end of the start-up, replayed offscreen at the video
# rate (software rendering: about 0.3 s per frame).

# %%
width, height = VIDEO_SIZE
first = {traj.meta["label"]: traj for traj in trajectories if traj.meta["seed"] == SEEDS[0]}
videos = {label: experiments.video(traj, fps=VIDEO_FPS, width=width, height=height,
                                   start_s=min(WARMUP_S, DURATION_S - VIDEO_S), duration_s=VIDEO_S)
          for label, traj in first.items()}
media.show_videos(videos, fps=VIDEO_FPS)

# %% [markdown]
# ## Try it
#
# 1. Command a faster walk, `COMMAND_VX_MPS = 0.8`. Predict first: which controller's lateral
#    variance grows more, and does either fall?
# 2. Give the planner more candidates, `MPC_PLANNER = dataclasses.replace(MPC_PLANNER, n_samples=64)`
#    (import `dataclasses`). Does the MPC's lateral variance move toward the paper's RL value, and
#    what happens to the real-time factor in the table?
# 3. Set `WARMUP_S = 0.0`. Which statistics change most, and why does the start-up inflate the
#    lateral variance more for one controller than for the other?
