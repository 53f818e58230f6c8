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
# # 10 · Cost of transport over a 50 s walk
#
# **What you will learn.** How much actuator energy each controller spends per unit weight and
# distance, the dimensionless cost of transport (CoT), computed with the paper's formula over a
# 50 s walk (paper: RL 1.768, MPC 2.993), and how much the number depends on choices that authors
# make differently: the mass (the paper's 12.0 kg or the model's own) and whether negative
# (braking) power counts as zero or as |τ·q̇|.
#
# **How long it takes.** On a 2-core machine: 10 evaluation seeds × 50 s per controller. PPO (about
# 30× real time) needs about 20 s; MPC (about 0.7× real time) about 12 minutes: **about 12 minutes**
# in all (an estimate from the real-time factors). Cached trials make a rerun take seconds. Fast mode
# (`GO1STUDY_FAST=1`): 1 seed × 2 s with a smaller planner.

# %% tags=["parameters"]
from go1study import experiments, fastmode

#: The paper's walk: seeds, 50 s at 0.5 m/s along +x on flat ground, and the time from which energy
#: and distance are counted (after_s; the paper uses the whole walk).
CONFIG = fastmode.pick(experiments.CotConfig.paper(), experiments.CotConfig.fast())
#: The planner: go1study.planner.study(), or go1study.planner.fast() in fast mode.
MPC_PLANNER = experiments.study_planner()

# %%
import dataclasses  # noqa: F401  (the "Try it" exercises use it)
import functools

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns

from go1study import metrics

sns.set_theme(style="whitegrid")
CONTROLLERS = experiments.study_controllers(MPC_PLANNER)
PAPER_COT = experiments.PAPER["cot"]

# %% [markdown]
# ## The formula, and its variants
#
# The paper's cost of transport (its Equation for CoT):
#
# $$\mathrm{CoT} = \frac{\sum_t \sum_j \max(0,\ \tau_{tj}\,\dot q_{tj})\,\Delta t}{m\,g\,d}$$
#
# with joint torques τ (N·m) and velocities q̇ (rad/s) of the 12 motors, Δt the sample period,
# m = 12.0 kg, g = 9.81 m/s² and d the distance travelled (m). We report three labelled variants
# per trial (`experiments.cot_summary`):
#
# | column | power counted | mass |
# | --- | --- | --- |
# | `cot_paper` | max(0, τ·q̇), braking counts as zero (the paper's) | 12.0 kg (the paper's) |
# | `cot_model_mass` | max(0, τ·q̇) | the model's own mass |
# | `cot_abs` | \|τ·q̇\|, braking costs as much as driving | 12.0 kg |
#
# Power is summed over every physics step (the walks log every 0.01 s step,
# `experiments.STUDY_LOG_DT_S`): the PPO policy changes its targets every 0.02 s, and a sum over
# only the control instants, where the torque has just jumped, comes out several times too small.
# d is the net horizontal CoM displacement.

# %%
scenarios = [experiments.walk_scenario(seed, duration_s=CONFIG.duration_s, command_vx_mps=CONFIG.command_vx_mps)
             for seed in CONFIG.seeds]
trajectories = []
trials = experiments.sweep(CONTROLLERS, scenarios, keep=trajectories,
                           summarize=functools.partial(experiments.cot_summary, after_s=CONFIG.after_s))
path = experiments.write_results("cost_of_transport", trials, config=CONFIG, controllers=CONTROLLERS,
                                 extra={"paper_mass_kg": metrics.PAPER_MASS_KG, "gravity": metrics.GRAVITY})
print(f"wrote {len(trials)} trials to {path}; model mass {trials['model_mass_kg'].iloc[0]:.2f} kg")
trials[["controller", "policy_seed", "seed", "failed", "distance_m", "mean_vx_mps", "mean_positive_power_w",
        "cot_paper", "cot_model_mass", "cot_abs"]].round(3)

# %% [markdown]
# ## Across seeds
#
# Mean ± standard deviation over seeds. A trial that fell still counts (the paper's walks did not
# fall); its row above says so.

# %%
variants = ["cot_paper", "cot_model_mass", "cot_abs"]
summary = experiments.summary_table(trials, ["distance_m", "mean_positive_power_w", *variants])
summary["paper cot_paper"] = [PAPER_COT.get(c, np.nan) for c in summary.index]
summary

# %% [markdown]
# The RL row pools the three trained policies of the recipe; per policy (training seed):

# %%
experiments.per_policy_table(trials, ["distance_m", "mean_positive_power_w", "cot_paper"])

# %%
long = trials.melt(id_vars=["controller", "seed"], value_vars=variants, var_name="variant", value_name="cot")
long["variant"] = long["variant"].map({
    "cot_paper": "paper: max(0, τq̇), 12.0 kg", "cot_model_mass": "max(0, τq̇), model mass",
    "cot_abs": "|τq̇|, 12.0 kg"})
colours = experiments.palette(trials["controller"])
fig, ax = plt.subplots(figsize=(9, 4.5))
sns.barplot(data=long, x="variant", y="cot", hue="controller", palette=colours, errorbar="sd", capsize=0.1, ax=ax)
for ctrl, value in PAPER_COT.items():
    ax.axhline(value, color=colours.get(ctrl, "k"), linestyle="--", label=f"paper {ctrl}: {value}")
ax.set(xlabel="CoT variant", ylabel="cost of transport (dimensionless)",
       title=f"Cost of transport over a {CONFIG.duration_s:g} s walk (bars: mean ± std over seeds)")
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
fig.tight_layout()
plt.show()

# %% [markdown]
# ## Where the energy goes
#
# Positive actuator energy against distance for each trial: the slope of each line is CoT × m g,
# so a steeper line is a more expensive gait. The dashed lines are the paper's CoT at 12.0 kg.

# %%
energy = pd.concat([metrics.cumulative_energy(traj.frame).assign(controller=traj.meta["label"],
                                                                      seed=traj.meta["seed"], trial=i)
                    for i, traj in enumerate(trajectories)], ignore_index=True)
fig, ax = plt.subplots(figsize=(8, 4.5))
sns.lineplot(data=energy, x="distance_m", y="energy_j", hue="controller", units="trial", estimator=None,
             palette=colours, ax=ax)
d = np.linspace(0, energy["distance_m"].max(), 10)
for ctrl, value in PAPER_COT.items():
    ax.plot(d, value * metrics.PAPER_MASS_KG * metrics.GRAVITY * d, color=colours.get(ctrl, "k"), linestyle="--",
            label=f"paper {ctrl}: CoT {value}")
ax.set(xlabel="distance from the start (m)", ylabel="positive actuator energy (J)",
       title="Energy spent against distance walked (one line per trial: seed, and for RL each trained policy)")
ax.legend(fontsize="small")
plt.show()

# %% [markdown]
# ## Try it
#
# 1. Leave out the start-up, `CONFIG = dataclasses.replace(CONFIG, after_s=5.0)`. Predict first: does the
#    CoT of either controller fall, and which one accelerates more expensively?
# 2. Walk slower, `dataclasses.replace(CONFIG, command_vx_mps=0.3)`. Cost of transport is energy per
#    distance: does walking slower make it cheaper, or do the servos' holding costs dominate?
# 3. Which of the three variants changes the RL/MPC ratio the most? What does that say about how
#    much braking (negative power) each gait does?

# %% [markdown] tags=["solution"]
# ### Solutions
#
# On the first seed (a full answer runs them all).
#
# 1. Accelerating from standing costs energy over little distance, so leaving out the start-up
#    should lower the CoT; the controller whose CoT drops more accelerates more expensively.
# 2. CoT is energy per distance: the servos spend power holding the weight whatever the speed, so
#    at 0.3 m/s that holding cost is spread over less distance. If the 0.3 m/s row is dearer per
#    metre, holding dominates; if cheaper, the power of stepping does.
# 3. Compare the ratio row by row: `cot_abs` counts braking (negative power) as a cost too, so
#    the controller that brakes more in each stride looks worse by it than by `cot_paper`.

# %% tags=["solution"]
SOLUTION_SEEDS = CONFIG.seeds[:1]
cot_cols = [c for c in trials.columns if c.startswith("cot_")]
variants = {"as above": CONFIG, "start-up left out": dataclasses.replace(CONFIG, after_s=min(5.0, CONFIG.duration_s / 2)),
            "0.3 m/s": dataclasses.replace(CONFIG, command_vx_mps=0.3)}
cot_rows = []
for label, cfg in variants.items():
    scs = [experiments.walk_scenario(seed, duration_s=cfg.duration_s, command_vx_mps=cfg.command_vx_mps)
           for seed in SOLUTION_SEEDS]
    cot_rows.append(experiments.sweep(CONTROLLERS, scs, summarize=functools.partial(experiments.cot_summary,
                                                                                     after_s=cfg.after_s)).assign(variant=label))
cot_rows = pd.concat(cot_rows, ignore_index=True)
table = cot_rows.pivot_table(index="variant", columns="controller", values=cot_cols)
for col in cot_cols:
    table[(col, "RL / MPC")] = table[(col, "RL")] / table[(col, "MPC")]
table.sort_index(axis=1).round(3)
