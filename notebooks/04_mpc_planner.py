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
# # 04 · The predictive-sampling planner
#
# **What you will learn.** How predictive sampling (the planner of MuJoCo MPC that the paper
# used) chooses joint targets: splines of a few knots over a short horizon, noisy copies of the
# previous best, rollouts of all of them, and the cheapest wins. You will see the candidates of one
# replan, the cost terms that score them, and what the paper's own settings do on our Go1.
# Notebook 05 tunes the planner; notebook 06 measures how reliably it walks.
#
# **How long it takes.** Half a minute on a 2-core machine (29 s measured): one replan for the figure and a 5 s
# walk with the paper's settings (cached afterwards). Fast mode (`GO1STUDY_FAST=1`): a smaller
# planner (`planner.fast()`) and a 1 s walk; seconds.

# %% tags=["parameters"]
from go1study import fastmode
from go1study import planner

#: The planner whose replan is drawn: planner.tuned(), or planner.fast() in fast mode.
FIGURE_PLANNER = fastmode.pick(planner.tuned(), planner.fast())
#: Simulated length (s) of the walk with the paper's settings.
PAPER_S = fastmode.pick(5.0, 1.0)

# %%
import matplotlib.pyplot as plt
import mujoco
import numpy as np
import pandas as pd
import seaborn as sns

from go1study import ablations, configdoc, costs, experiments
from go1study import model as go1

pd.set_option("display.max_colwidth", 100)
sns.set_theme(style="whitegrid")

# %% [markdown]
# ## How predictive sampling works
#
# Every `replan_period_s` of *simulated* time the planner
#
# 1. reads the true state of the simulation;
# 2. makes `n_samples` candidate plans, each a spline of `n_knots` knots spread over the
#    `horizon_s` ahead (12 joint targets per knot). Candidate 0 is the previous best plan
#    resampled at the current time, so the plan can never get worse; every other candidate adds
#    Gaussian noise of std `exploration × half the control range` at every knot, clamped to the
#    range;
# 3. rolls every candidate out on a planning model (the same robot with feet-only collisions,
#    stepped at `planning_timestep_s`) with `mujoco.rollout`, on all cores;
# 4. scores each rollout with the cost below, summed over the horizon, and keeps the cheapest.
#
# Between replans the controller applies the best spline evaluated at the current time. Planning
# in simulated time makes every result independent of the computer's speed; only the real-time
# factor depends on it. The settings of `planner.tuned()`, with what each one does:

# %%
configdoc.config_table(planner.tuned())

# %% [markdown]
# ### The candidates of one replan
#
# One replan from the home pose, twice (the second starts from the first's winner, as in a run).
# Each thin line is one candidate's target for the front-left hip (thigh) joint over the horizon;
# the dots are its knots; the winner is drawn thick. Candidate 0 (dashed) is the previous winner,
# resampled.

# %%
scene = go1.scene("flat")
sim_model = go1.make_model(scene)
sim_data = mujoco.MjData(sim_model)
go1.reset_to_home(sim_model, sim_data)
sampler = planner.PredictiveSampler(FIGURE_PLANNER, scene, seed=0)
sampler.plan(sim_data)
sampler.plan(sim_data)
cand = sampler.rollout_candidates()
sampler.close()
best = int(np.argmin(cand["costs"]))
joint = go1.JOINT_NAMES.index("FL_thigh_joint")
t_steps = sampler.plan_t0 + sampler.step_offsets

fig, ax = plt.subplots(figsize=(8, 4))
for i in range(sampler.N):
    style = dict(color="tab:gray", lw=0.8, alpha=0.6)
    if i == 0:
        style = dict(color="tab:blue", lw=1.5, ls="--", label="candidate 0: previous best, resampled")
    ax.plot(t_steps, cand["ctrl"][i, :, joint], **style)
    ax.plot(cand["knot_times"], cand["knots"][i, :, joint], "o", ms=3, color=style["color"], alpha=0.7)
ax.plot(t_steps, cand["ctrl"][best, :, joint], color="tab:red", lw=3, label=f"winner (candidate {best})")
ax.axhline(go1.HOME_JOINTS[joint], color="k", lw=0.8, ls=":", label="home")
ax.set(xlabel="time (s)", ylabel="FL hip (thigh) target (rad)",
       title=f"{sampler.N} sampled {FIGURE_PLANNER.interpolation} splines of {FIGURE_PLANNER.n_knots} knots "
             f"over {FIGURE_PLANNER.horizon_s} s, one replan")
ax.legend(loc="best", fontsize=8)
plt.show()
print(f"costs of the candidates: best {cand['costs'][best]:.2f}, candidate 0 {cand['costs'][0]:.2f}, "
      f"median {np.median(cand['costs']):.2f}, worst {np.max(cand['costs']):.2f}")

# %% [markdown]
# ## The costs
#
# A cost is data: each term is a residual (a vector computed from the rollout), a norm that turns
# it into a number per step, and a weight. Norms: `quadratic` ½Σr², `smooth_abs`
# Σ(√(r²+p²) − p) and `l2` √(Σr² + p²) − p. The authors' own Go1 task (`costs.paper_task()`)
# has four terms:

# %%
costs.paper_task().table()

# %% [markdown]
# The walking cost (`costs.walking()`, the default of `planner.tuned()`) follows MuJoCo MPC's
# quadruped task: it keeps the trunk upright and at height, asks the feet to follow a 2 Hz trot
# schedule, keeps the capture point over the feet, and adds effort, posture, velocity and
# heading terms, plus a knee-clearance term (knee strikes are how sampled plans usually fall):

# %%
costs.walking().table()

# %% [markdown]
# The cost terms tried beside `walking()` and what each measured (`data/ablations/costs.csv`,
# written by `python -m go1study.ablations write`; `changed_fields` relative to the preset named in
# `planner`):

# %%
ablations.read("costs")[["variant", "changed_fields", "planner", "walks_n", "walk_falls", "push_n", "push_falls",
                         "schedule_agreement_min", "schedule_agreement_max", "chosen", "notes"]]

# %% [markdown]
# ## The paper's settings on our Go1
#
# `planner.paper()`: 10 candidates, 0.35 s horizon, 3 cubic knots, exploration 0.1 and the
# authors' four-term cost. The paper's MJPC planned asynchronously, as fast as its computer
# allowed; here it replans every 0.01 s of simulated time. Forward velocity and trunk height
# over the walk, with the failure (any robot part other than a foot touching the ground) marked:

# %%
paper_traj = experiments.run_cached(experiments.mpc(planner.paper(), label="MPC, paper settings"),
                                    experiments.walk_scenario(0, duration_s=PAPER_S))
pf = paper_traj.frame
print(f"paper settings: failed {paper_traj.failed} at {paper_traj.failure_time_s} s "
      f"({paper_traj.failure_reason}); real-time factor {paper_traj.meta['realtime_factor']:.2f}, "
      f"{paper_traj.meta['controller']['plan_ms_mean']:.1f} ms per replan")

fig, axes = plt.subplots(1, 2, figsize=(11, 3.5))
axes[0].plot(pf["t"], pf["vx"], label="vx")
axes[0].axhline(0.5, color="k", ls="--", lw=0.8, label="command 0.5 m/s")
axes[1].plot(pf["t"], pf["trunk_height"])
for ax in axes:
    if paper_traj.failed:
        ax.axvline(paper_traj.failure_time_s, color="tab:red", label="failure")
axes[0].set(xlabel="time (s)", ylabel="forward CoM velocity (m/s)", title="planner.paper(): forward velocity")
axes[1].set(xlabel="time (s)", ylabel="trunk height above ground (m)", title="planner.paper(): trunk height")
axes[0].legend(fontsize=8)
plt.show()

# %% [markdown]
# ## Try it
#
# 1. Draw the replan of `planner.paper()` (`FIGURE_PLANNER = planner.paper()`). Predict first: with
#    10 candidates instead of 32, how far is the winner from candidate 0?
# 2. Double the exploration, `FIGURE_PLANNER = dataclasses.replace(planner.tuned(), exploration=0.3)`
#    (`import dataclasses`). How do the candidates spread, and do any hit the joint range?
# 3. Give the paper's settings the walking cost:
#    `dataclasses.replace(planner.paper(), cost=costs.walking())`. Does the walk still fall, and when?

# %% [markdown] tags=["solution"]
# ### Solutions
#
# 1. With 10 candidates (the paper's) there are fewer chances to beat candidate 0, the previous
#    winner resampled: the table prints which candidate won and how far (RMS, rad) it lies from
#    candidate 0. The fewer the candidates, the less a plan can change from one replan to the next.
# 2. Doubling the exploration doubles the spread of the knots around the previous winner; the
#    cell counts the targets clipped at the joints' control range, which appear as the spread grows.
# 3. The last table puts the paper's settings with their own cost beside the same settings with
#    the walking cost. If the second walks further or does not fall within `PAPER_S`, the fall came
#    from the cost; if both fall, 10 candidates over the paper's horizon are too few as well.

# %% tags=["solution"]
import dataclasses

rows = []
for label, cfg in {"FIGURE_PLANNER": FIGURE_PLANNER, "planner.paper()": planner.paper(),
                   "exploration doubled": dataclasses.replace(FIGURE_PLANNER, exploration=2 * FIGURE_PLANNER.exploration)}.items():
    s = planner.PredictiveSampler(cfg, scene, seed=0)
    s.plan(sim_data)
    s.plan(sim_data)
    c = s.rollout_candidates()
    s.close()
    winner = int(np.argmin(c["costs"]))
    lo, hi = sim_model.actuator_ctrlrange[:, 0], sim_model.actuator_ctrlrange[:, 1]
    rows.append({"planner": label, "candidates": s.N, "exploration": cfg.exploration, "winner": winner,
                 "winner_vs_candidate_0_rad": float(np.sqrt(np.mean((c["ctrl"][winner] - c["ctrl"][0]) ** 2))),
                 "spread_rad": float(c["knots"].std(axis=0).mean()),
                 "targets_at_range_limit": int(((c["ctrl"] <= lo + 1e-9) | (c["ctrl"] >= hi - 1e-9)).sum())})
pd.DataFrame(rows).round(4)

# %% tags=["solution"]
walking = experiments.run_cached(
    experiments.mpc(dataclasses.replace(planner.paper(), cost=costs.walking()), label="paper settings, walking cost"),
    experiments.walk_scenario(0, duration_s=PAPER_S))
pd.DataFrame([{"planner": t.meta["label"], "failed": t.failed, "failure_time_s": t.failure_time_s,
               "distance_m": t.frame["x"].iloc[-1] - t.frame["x"].iloc[0]} for t in (paper_traj, walking)]).round(3)
