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
# # 07 · The standardized task: walking straight at 0.5 m/s
#
# **What you will learn.** How the study compares two controllers on the paper's standardized
# task: the PPO policy ("RL") and predictive-sampling MPC walk along +x at 0.5 m/s on flat ground,
# on several seeds, through the same closed loop. We measure the mean forward velocity, the
# variance of the lateral velocity (the paper's number: RL 0.0012, MPC 0.056 m²/s²), the heading
# drift and the cost of transport, with a mean ± standard deviation across seeds (the paper shows
# a single run without error bars).
#
# **How long it takes.** On a 2-core machine: 10 evaluation seeds × 20 s per controller. PPO runs at
# about 30× real time (a few seconds in all); MPC at about 0.7× real time, so 200 simulated seconds
# take about 5 minutes; the two videos add about a minute. **About 6 minutes** in all (an estimate
# from the real-time factors). Trials are cached by their config, so a rerun takes seconds. Fast mode
# (`GO1STUDY_FAST=1`) runs 1 seed × 2 s with a smaller planner in well under a minute.

# %% tags=["parameters"]
from go1study import experiments, fastmode

#: The walks: seeds (initial joint perturbation), length of each walk (simulated s), the start-up
#: left out of the statistics (s; the robot accelerates from standing) and the command (m/s).
CONFIG = fastmode.pick(experiments.WalkStudyConfig.paper(), experiments.WalkStudyConfig.fast())
#: The planner: go1study.planner.study(), or go1study.planner.fast() in fast mode.
MPC_PLANNER = experiments.study_planner()
#: Videos: frame rate, size in pixels and simulated seconds shown.
VIDEO = fastmode.pick(experiments.VideoConfig.paper(), experiments.VideoConfig.fast())

# %%
import dataclasses  # noqa: F401  (the "Try it" exercises use it)
import functools

import matplotlib.pyplot as plt
import mediapy as media
import numpy as np
import pandas as pd
import seaborn as sns

from go1study import configdoc, metrics

sns.set_theme(style="whitegrid")
pd.set_option("display.max_colwidth", 90)
CONTROLLERS = experiments.study_controllers(MPC_PLANNER)
PAPER = experiments.PAPER

# %% [markdown]
# ## The two controllers and the trial
#
# A controller is named by a serializable `ControllerSpec`: `experiments.ppo(folder)` loads a shipped
# policy, `experiments.mpc(planner)` runs predictive sampling with the planner settings below.
# `experiments.study_controllers` gives the RL side as the three shipped policies of the study's
# recipe (`rl.longfall()` trained with seeds 0, 1 and 2, `data/policies/ppo_longfall`, `ppo_longfall_s1`,
# `ppo_longfall_s2`), all labelled RL: a trained policy is one draw of its recipe, so every table pools
# the three and says which row came from which (`policy_seed`). Every trial is cached under a hash of the spec, the scenario and the
# source of the simulating code, so rerunning this notebook only re-plots.

# %%
configdoc.config_table(MPC_PLANNER).drop(columns="doc").set_index("field").T

# %%
scenarios = [experiments.walk_scenario(seed, duration_s=CONFIG.duration_s, command_vx_mps=CONFIG.command_vx_mps)
             for seed in CONFIG.seeds]
configdoc.config_table(scenarios[0])

# %% [markdown]
# ## Run
#
# One trial per controller and seed; `sweep` returns one summary row per trial (see
# `experiments.walk_summary` for each column) and we keep the trajectories for the plots.

# %%
trajectories = []
trials = experiments.sweep(CONTROLLERS, scenarios, keep=trajectories,
                           summarize=functools.partial(experiments.walk_summary, after_s=CONFIG.warmup_s))
path = experiments.write_results("standardized_task", trials, config=CONFIG, controllers=CONTROLLERS)
print(f"wrote {len(trials)} trials to {path}")
trials[["controller", "policy_seed", "seed", "failed", "mean_vx_mps", "vy_variance", "yaw_drift_deg", "final_y_m",
        "cot_paper", "realtime_factor"]].round(4)

# %% [markdown]
# ## Across seeds
#
# Mean ± standard deviation over the seeds (with one seed the standard deviation is undefined).
# `vy_variance` is the variance of the CoM lateral velocity over the walk after the start-up, in
# m²/s², the paper's metric; `yaw_drift_deg` is the change of heading over the whole walk;
# `cot_paper` is the paper's cost of transport (notebook 10 treats it properly, over 50 s).

# %%
metrics_cols = ["mean_vx_mps", "vy_variance", "yaw_drift_deg", "final_y_m", "cot_paper", "mean_trunk_height_m"]
summary = experiments.summary_table(trials, metrics_cols)
summary["failed trials"] = trials.groupby("controller")["failed"].sum()
summary["paper vy_variance"] = [PAPER["vy_variance"].get(c, np.nan) for c in summary.index]
summary

# %% [markdown]
# The RL row pools the three trained policies; per policy (training seed), the spread between
# draws of the recipe:

# %%
experiments.per_policy_table(trials, ["mean_vx_mps", "vy_variance", "yaw_drift_deg", "final_y_m"])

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
axes[0].axhline(CONFIG.command_vx_mps, color="k", linestyle="--", label=f"command {CONFIG.command_vx_mps} m/s")
axes[0].set(ylabel="forward velocity vx (m/s)", title="Standardized task: forward CoM velocity (flat ground)")
sns.lineplot(data=long, x="t", y="vy", hue="controller", palette=colours, errorbar="sd", ax=axes[1])
for ctrl, var in PAPER["vy_variance"].items():
    for sign in (1, -1):
        axes[1].axhline(sign * np.sqrt(var), color=colours.get(ctrl, "k"), linestyle="--",
                        label=f"paper {ctrl}: ±√{var} m/s" if sign == 1 else None)
axes[1].set(xlabel="time (s)", ylabel="lateral velocity vy (m/s)",
            title="Standardized task: lateral CoM velocity")
for ax in axes:
    ax.axvspan(0, CONFIG.warmup_s, color="gray", alpha=0.1)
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
              **metrics.gait_pattern(traj.frame, after_s=min(CONFIG.warmup_s, CONFIG.duration_s / 2), cadence_hz=2.0)}
             for traj in trajectories]
pd.DataFrame(gait_rows).groupby("controller", sort=False).mean(numeric_only=True).drop(columns="seed").round(2)

# %% [markdown]
# ## Videos
#
# The first seed of each controller (for RL, the policy of training seed 0), from the end of the start-up, replayed offscreen at the video
# rate (software rendering: about 0.3 s per frame).

# %%
width, height = VIDEO.size
first = {}
for traj in trajectories:
    if traj.meta["seed"] == CONFIG.seeds[0]:
        first.setdefault(traj.meta["label"], traj)
start_s = min(CONFIG.warmup_s, CONFIG.duration_s - VIDEO.duration_s)
videos = {label: experiments.video(traj, fps=VIDEO.fps, width=width, height=height, start_s=start_s,
                                   duration_s=VIDEO.duration_s)
          for label, traj in first.items()}
media.show_videos(videos, fps=VIDEO.fps)

# %% [markdown]
# ## Try it
#
# 1. Command a faster walk, `CONFIG = dataclasses.replace(CONFIG, command_vx_mps=0.8)`. Predict first:
#    which controller's lateral variance grows more, and does either fall?
# 2. Give the planner more candidates, `MPC_PLANNER = dataclasses.replace(MPC_PLANNER, n_samples=64)`.
#    Does the MPC's lateral variance move toward the paper's RL value, and what happens to the
#    real-time factor in the table?
# 3. Set `CONFIG = dataclasses.replace(CONFIG, warmup_s=0.0)`. Which statistics change most, and why does
#    the start-up inflate the lateral variance more for one controller than for the other?

# %% [markdown] tags=["solution"]
# ### Solutions
#
# On the first seed (a full answer runs them all).
#
# 1. The policy was trained at 0.5 m/s: compare its `mean_vx_mps` with 0.8 to see whether it
#    follows a command it never saw. The planner plans for any command, but a faster trot over
#    the same horizon sways more; compare the two `vy_variance` rows and `failed`.
# 2. Twice the candidates cost twice the rollouts per replan, so the real-time factor roughly
#    halves; compare the MPC's `vy_variance` with the row above it and with the paper's RL value
#    (0.0012 m²/s²) to see how much of the gap more sampling closes.
# 3. With no start-up left out, the lateral variance grows most, and more for the MPC, whose first
#    second (standing up into a trot from the home pose) sways more than the policy's.

# %% tags=["solution"]
SOLUTION_SEEDS = CONFIG.seeds[:1]
summary_cols = ["controller", "variant", "failed", "mean_vx_mps", "vy_variance", "yaw_drift_deg", "realtime_factor"]


def walks(config, controllers, variant):
    scs = [experiments.walk_scenario(seed, duration_s=config.duration_s, command_vx_mps=config.command_vx_mps)
           for seed in SOLUTION_SEEDS]
    return experiments.sweep(controllers, scs, summarize=functools.partial(experiments.walk_summary, after_s=config.warmup_s)
                             ).assign(variant=variant)


faster = walks(dataclasses.replace(CONFIG, command_vx_mps=0.8), CONTROLLERS, "0.8 m/s")
more = walks(CONFIG, [experiments.mpc(dataclasses.replace(MPC_PLANNER, n_samples=2 * MPC_PLANNER.n_samples))],
             f"{2 * MPC_PLANNER.n_samples} candidates")
no_warmup = pd.DataFrame([{"controller": t.meta["label"], "failed": t.failed, **experiments.walk_summary(t, after_s=0.0)}
                          for t in trajectories if t.meta["seed"] in SOLUTION_SEEDS]).assign(variant="warmup_s = 0")
base_rows = trials[trials["seed"].isin(SOLUTION_SEEDS)].assign(variant="as above")
pd.concat([base_rows, faster, more, no_warmup], ignore_index=True)[summary_cols].round(4)
