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
# # 12 · Falling, getting up, and how each controller uses its joints
#
# **What you will learn.** What each controller does after a push big enough that its trunk touches
# the ground (the paper's failure): does it get back on its feet and resume walking? The paper
# reports that RL does not and MPC does, and explains it by joint usage: RL relies on the knee
# (and on hip flexion under x pushes), MPC spreads its effort over the three joints of each leg. We
# measure both: recovery after the smallest push (of a ladder of forces) that makes each controller
# fall, and the RMS torque and range of motion per joint kind while walking and under ±x pushes.
#
# **How long it takes.** On a 2-core machine, for 10 evaluation seeds. Falls: per controller and seed,
# pushes of increasing force until one fails, each trial about 13 s (8 s watched after the push). The
# MPC (`planner.study()`, about 0.2 of real time per one-thread worker) survives most rungs of the
# ladder, so it needs about 5 minutes per seed; PPO (about 30× real time) under a
# minute. Joint usage reuses notebook 07's walks and notebook 08's pushes from the cache where those
# ran; videos about a minute: **45 minutes** measured (2,672 s with `GO1STUDY_EXECUTOR=processes`,
# notebooks 07 and 08 run before it). Fast mode (`GO1STUDY_FAST=1`): 1
# seed, short trials, a smaller planner.

# %% tags=["parameters"]
from go1study import experiments, fastmode

#: The falls: seeds, a push along fall_direction trying each of fall_forces_n (N) in turn until the
#: robot fails (the paper's −x push nearly grounded the RL robot's base already at 150 N), and the
#: push's timing (fall.after_push_s: how long the recovery is watched). Joint usage: the walks of
#: notebook 07 (usage_walk) and the 150 N ±x pushes of notebook 08 (usage_push), the same trials, so
#: they come from the cache when those notebooks ran.
CONFIG = fastmode.pick(experiments.RecoveryConfig.paper(), experiments.RecoveryConfig.fast())
#: The planner: go1study.planner.study(), or go1study.planner.fast() in fast mode.
MPC_PLANNER = experiments.study_planner()
#: Videos of the falls: frame rate, size in pixels, simulated seconds from just before the push.
VIDEO = fastmode.pick(experiments.VideoConfig(duration_s=4.0), experiments.VideoConfig.fast())

# %%
import dataclasses  # noqa: F401  (the "Try it" exercises use it)

import matplotlib.pyplot as plt
import mediapy as media
import pandas as pd
import seaborn as sns
from IPython.display import Markdown, display

sns.set_theme(style="whitegrid")
CONTROLLERS = experiments.study_controllers(MPC_PLANNER)
labels = experiments.labels(CONTROLLERS)
colours = experiments.palette(labels)
WALK = CONFIG.usage_walk

# %% [markdown]
# ## Making each controller fall
#
# `experiments.first_failing_push` pushes with each force of `CONFIG.fall_forces_n` in turn and stops at the
# first trial in which a part of the robot other than the feet touches the ground after the push
# (the runner's failure; the trial goes on, so the recovery can be watched). The definitions of a
# fall and a recovery, verbatim from `experiments.recovery_summary`:

# %%
display(Markdown(experiments.recovery_definitions().replace("``", "`") +
                 "\n\nSettings: `stable_s` = 0.5 s, `height_fraction` = 0.7, `resume_window_s` = 2 s, "
                 "`resume_vx_fraction` = 0.5 (the defaults)."))

# %%
rows, falls = [], {}
shown = experiments.one_per_label(CONTROLLERS)  # plotted and filmed: for RL, the policy of training seed 0
for spec in CONTROLLERS:
    for seed in CONFIG.seeds:
        sc, traj = experiments.first_failing_push(spec, CONFIG.fall_direction, CONFIG.fall_forces_n, seed=seed,
                                                  **CONFIG.fall.timing())
        rows.append({**experiments.trial_row(spec, sc, traj), **experiments.recovery_summary(traj)})
        if spec in shown:
            falls[(spec.label, seed)] = traj
recovery = pd.DataFrame(rows)
path = experiments.write_results("failure_recovery", recovery, config=CONFIG, controllers=CONTROLLERS)
print(f"wrote {len(recovery)} trials to {path}")
recovery[["controller", "policy_seed", "seed", "force_n", "fell", "fall_time_s", "failure_reason", "back_on_feet_s",
          "time_to_stand_s", "final_vx_mps", "final_trunk_height_m", "resumed_walking"]].round(3)

# %% [markdown]
# Per controller: how many seeds fell, and how many of those falls ended walking again (the paper:
# RL none, MPC all).

# %%
fell = recovery[recovery["fell"]]
pd.DataFrame({
    "falls": recovery.groupby("controller", sort=False)["fell"].sum(),
    "walks again after the fall": fell.groupby("controller", sort=False)["resumed_walking"].sum(),
    "time to stand (s)": fell.groupby("controller", sort=False)["time_to_stand_s"].agg(experiments.fmt_mean_std),
    "paper": pd.Series({"RL": "does not recover", "MPC": "recovers and resumes walking"}),
}).reindex(labels)

# %% [markdown]
# The trunk's height and forward velocity through the fall (one line per seed, for RL the policy of
# training seed 0; the red band is the push).

# %%
fig, axes = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
for (label, seed), traj in falls.items():
    push = experiments.trial_push(traj)
    f = traj.frame
    t = f["t"] - push.start_s
    axes[0].plot(t, f["trunk_height"], color=colours[label], alpha=0.8, label=f"{label}, seed {seed}")
    axes[1].plot(t, f["vx"], color=colours[label], alpha=0.8, label=f"{label}, seed {seed}")
for ax in axes:
    ax.axvspan(0, CONFIG.fall.duration_push_s, color="tab:red", alpha=0.15)
axes[1].axhline(0.5, color="k", linestyle="--", label="command 0.5 m/s")
axes[0].set(ylabel="trunk height above ground (m)",
            title=f"Falls: pushes along {CONFIG.fall_direction} (force per row above)")
axes[1].set(xlabel="time since the push starts (s)", ylabel="CoM vx (m/s)", title="Forward velocity through the fall")
axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
fig.tight_layout()
plt.show()

# %% [markdown]
# ## Videos of the falls
#
# The first seed of each controller (for RL, the policy of training seed 0), from 0.3 s before the push.

# %%
videos = {}
for (label, seed), traj in falls.items():
    if seed == CONFIG.seeds[0]:
        push = experiments.trial_push(traj)
        videos[f"{label}: {push.magnitude_n:.0f} N"] = experiments.video(
            traj, fps=VIDEO.fps, width=VIDEO.width, height=VIDEO.height, start_s=push.start_s - 0.3,
            duration_s=VIDEO.duration_s)
media.show_videos(videos, fps=VIDEO.fps)

# %% [markdown]
# ## Joint usage
#
# RMS torque and range of motion of each joint kind, all four legs pooled
# (`metrics.joint_usage`): abduction (`hip` joints), hip flexion (`thigh`) and knee (`calf`).
# The knee's share is knee / (sum of the three kinds): 1/3 would be perfectly balanced. Note that
# the knee motors are stronger (35.55 against 23.7 N·m) and carry most of the weight, so a knee share
# of torque above 1/3 is expected from any gait; the share of motion is closer to what the paper
# plots (the amplitude of each joint's command). Conditions: the standardized walk (after the
# start-up) and the 150 N ±x pushes (from the push on).

# %%
walks = [experiments.walk_scenario(seed, duration_s=WALK.duration_s, command_vx_mps=WALK.command_vx_mps)
         for seed in WALK.seeds]
pushes = [CONFIG.usage_push.scenario(seed, d) for d in ("+x", "-x") for seed in CONFIG.seeds]
walk_trajs = []
usage = pd.concat([
    experiments.sweep(CONTROLLERS, walks, keep=walk_trajs,
                      summarize=lambda traj: experiments.joint_usage_summary(traj, after_s=WALK.warmup_s))
    .assign(condition="walk"),
    experiments.sweep(CONTROLLERS, pushes, summarize=lambda traj: {
        "condition": experiments.push_direction(experiments.trial_push(traj).force_n) + " push",
        **experiments.joint_usage_summary(traj)}),
], ignore_index=True)
path = experiments.write_results("joint_usage", usage, config=CONFIG, controllers=CONTROLLERS)
print(f"wrote {len(usage)} trials to {path}")
experiments.summary_table(usage, ["knee_torque_share", "knee_motion_share", "rms_torque_abduction_nm",
                                  "rms_torque_hip_nm", "rms_torque_knee_nm"],
                          by=["condition", "controller"], order={"condition": ["walk", "+x push", "-x push"],
                                                                  "controller": labels})

# %%
kinds = ["abduction", "hip", "knee"]
long = pd.concat([
    usage.melt(id_vars=["controller", "seed", "condition"], value_vars=[f"rms_torque_{k}_nm" for k in kinds],
               var_name="joint", value_name="value").assign(measure="RMS torque (N·m)"),
    usage.melt(id_vars=["controller", "seed", "condition"], value_vars=[f"motion_std_{k}_rad" for k in kinds],
               var_name="joint", value_name="value").assign(measure="range of motion, std of angle (rad)"),
], ignore_index=True)
long["joint"] = long["joint"].str.extract(r"_(abduction|hip|knee)_")[0]
conditions = ["walk", "+x push", "-x push"]
fig, axes = plt.subplots(2, len(conditions), figsize=(5 * len(conditions), 7), sharey="row", squeeze=False)
for j, cond in enumerate(conditions):
    for i, measure in enumerate(long["measure"].unique()):
        ax = axes[i, j]
        part = long[(long["condition"] == cond) & (long["measure"] == measure)]
        sns.barplot(data=part, x="joint", y="value", hue="controller", order=kinds, palette=colours, errorbar="sd",
                    capsize=0.1, ax=ax, legend=(i == 0 and j == 0))
        ax.set(xlabel="joint kind", ylabel=measure, title=f"{cond}: {measure.split(',')[0].split(' (')[0]}")
fig.tight_layout()
plt.show()

# %% [markdown]
# One limb, as the paper plots it: the front-right leg's three joint angles (minus their mean) and
# torques over two seconds of the first seed's walk.

# %%
fig, axes = plt.subplots(2, len(labels), figsize=(6 * len(labels), 6), sharey="row", squeeze=False)
for j, label in enumerate(labels):
    traj = next(t for t in walk_trajs if t.meta["label"] == label and t.meta["seed"] == WALK.seeds[0])
    f = traj.frame[(traj.frame["t"] >= WALK.warmup_s) & (traj.frame["t"] <= WALK.warmup_s + 2.0)]
    for part, kind in zip(("hip", "thigh", "calf"), kinds):
        axes[0, j].plot(f["t"], f[f"q_FR_{part}"] - f[f"q_FR_{part}"].mean(), label=kind)
        axes[1, j].plot(f["t"], f[f"tau_FR_{part}"], label=kind)
    axes[0, j].set(ylabel="joint angle − mean (rad)", title=f"{label}: front-right leg, joint angles")
    axes[1, j].set(xlabel="time (s)", ylabel="torque (N·m)", title=f"{label}: front-right leg, torques")
    axes[0, j].legend(fontsize="small")
fig.tight_layout()
plt.show()

# %% [markdown]
# ## Try it
#
# 1. Push sideways instead, `CONFIG = dataclasses.replace(CONFIG, fall_direction="+y")`. Predict first: a
#    sideways fall rolls the robot onto its side. Is getting up from there easier or harder than from a
#    backward sit-down?
# 2. Watch longer, `dataclasses.replace(CONFIG, fall=dataclasses.replace(CONFIG.fall, after_push_s=15.0))`.
#    Does a controller that stayed down after 8 s ever get up?
# 3. Compare `knee_torque_share` with `knee_motion_share`. Which one supports the paper's
#    "knee-dominant" reading of the RL gait, and why can the two disagree?

# %% [markdown] tags=["solution"]
# ### Solutions
#
# On the first seed (a full answer runs them all).
#
# 1. A sideways push rolls the robot onto its side: getting up from there needs the legs on one
#    side to lever the trunk over, which is harder than standing up from a backward sit-down with
#    all four feet still near the ground. Compare `resumed_walking` for the two directions.
# 2. A longer watch can only turn "stayed down" into "got up": compare `resumed_walking` of the
#    longer rows with the rows as above. If nothing changes, a robot still down after 8 s stays down.
# 3. `knee_torque_share` is above 1/3 for any gait (the knees carry the weight and are the
#    strongest motors), so it hardly separates the controllers; `knee_motion_share` is closer to
#    what the paper plots (the amplitude of each joint's command) and is the one to read as
#    "knee-dominant". They disagree when a joint works hard without moving much.

# %% tags=["solution"]
SOLUTION_SEEDS = CONFIG.seeds[:1]
long_fall = dataclasses.replace(CONFIG.fall, after_push_s=fastmode.pick(15.0, 2.0))
answers = []
for spec in CONTROLLERS:
    for seed in SOLUTION_SEEDS:
        for label, direction, fall in [("as above", CONFIG.fall_direction, CONFIG.fall), ("sideways +y", "+y", CONFIG.fall),
                                       (f"{long_fall.after_push_s:g} s after", CONFIG.fall_direction, long_fall)]:
            sc, traj = experiments.first_failing_push(spec, direction, CONFIG.fall_forces_n, seed=seed, **fall.timing())
            answers.append({"variant": label, **experiments.trial_row(spec, sc, traj), **experiments.recovery_summary(traj)})
answers = pd.DataFrame(answers)
display(answers[["variant", "controller", "seed", "force_n", "fell", "time_to_stand_s", "resumed_walking"]].round(2))
usage.groupby(["condition", "controller"])[["knee_torque_share", "knee_motion_share"]].mean().round(3)
