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
# # 03 · Predictive-sampling MPC and its tuning
#
# **What you will learn.** How predictive sampling (the planner of MuJoCo MPC that the paper
# used) chooses joint targets: splines of a few knots over a short horizon, noisy copies of the
# previous best, rollouts of all of them and the cheapest wins. You will see the candidates of one
# replan, the cost terms that score them, what the paper's own settings do on our Go1, and a sweep
# over candidates × horizon × exploration (then knots) that shows tracking error, falls and compute
# per replan, from which the tuned planner is chosen. Videos show the chosen walker on its own and
# under a 150 N push.
#
# **How long it takes.** About 25 minutes on a 2-core machine without a GPU: the sweep is
# 27 settings × 2 seeds × 5 simulated seconds, and the planner runs at roughly a third of real
# time (1 simulated second costs about 3 s of wall time). Every trial is cached by the hash of
# its config, so a rerun takes seconds and an interrupted sweep resumes where it stopped. In fast
# mode (`GO1STUDY_FAST=1`) the same cells run a 2 × 2 sweep of 1 s walks with tiny planners:
# well under a minute.

# %% tags=["parameters"]
from go1study import fastmode

FAST = fastmode.is_fast()
#: The main sweep: PlannerConfig fields and their values (the rest comes from planner.tuned()).
GRID = fastmode.pick(
    {"n_samples": [16, 32, 64], "horizon_s": [0.2, 0.3, 0.4], "exploration": [0.05, 0.1, 0.2]},
    {"n_samples": [4, 8], "horizon_s": [0.05, 0.1], "exploration": [0.1]},
)
#: The second sweep, around the winner of the first: spline knots.
KNOT_GRID = fastmode.pick({"n_knots": [2, 3, 4, 6]}, {"n_knots": [2, 3]})
#: Seeds and simulated length (s) of each sweep walk.
SWEEP_SEEDS = fastmode.pick([0, 1], [0])
SWEEP_S = fastmode.pick(5.0, 1.0)
#: Simulated length (s) of the paper-settings walk and of the chosen walker's video.
PAPER_S = fastmode.pick(5.0, 1.0)
WALK_S = fastmode.pick(8.0, 0.5)
#: The push: force (N) along +x for 0.2 s; in full mode at the seed's push time (4–6 s).
PUSH_FORCE_N = 150.0
PUSH_SEED = 0
#: Refinement demo: the seed and direction of a push that plain predictive sampling does not survive.
REFINE_SEED, REFINE_DIRECTION = 3, "-x"
#: Video frame rate and size in pixels (width, height).
VIDEO_FPS = fastmode.pick(30, 5)
VIDEO_SIZE = fastmode.pick((480, 360), (96, 72))

# %%
import dataclasses

import matplotlib.pyplot as plt
import mediapy as media
import mujoco
import numpy as np
import pandas as pd
import seaborn as sns

from go1study import configdoc, costs, experiments, render, runner, tuning
from go1study import model as go1
from go1study import planner

pd.set_option("display.max_colwidth", 100)
sns.set_theme(style="whitegrid")
WIDTH, HEIGHT = VIDEO_SIZE
BASE = planner.tuned()
# In fast mode the single-replan figure uses a small planner too, so the cell takes a second.
FIGURE_CONFIG = BASE if not FAST else dataclasses.replace(BASE, n_samples=8, horizon_s=0.1)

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
# factor depends on it. The settings, with what each one does:

# %%
configdoc.config_table(BASE)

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
sampler = planner.PredictiveSampler(FIGURE_CONFIG, scene, seed=0)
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
       title=f"{sampler.N} sampled {FIGURE_CONFIG.interpolation} splines of {FIGURE_CONFIG.n_knots} knots "
             f"over {FIGURE_CONFIG.horizon_s} s, one replan")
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
# ## The sweep
#
# Every combination of the grid below, on flat ground at 0.5 m/s, for each seed. Each row of the
# result is one walk: the grid values, the mean forward velocity after the start-up (a quarter of
# the walk, at most 2 s), the tracking error |mean vx − 0.5|, the lateral-velocity variance,
# whether and when it fell, the wall time per replan and the real-time factor, as measured when
# the trial ran (on this 2-core machine, possibly sharing it with other work; the falls and
# velocities do not depend on that, the timings do).

# %%
print({k: v for k, v in GRID.items()}, f"x seeds {SWEEP_SEEDS}, {SWEEP_S} s each")
sweep = tuning.sweep_planner(BASE, GRID, seeds=SWEEP_SEEDS, duration_s=SWEEP_S)
sweep.drop(columns=["label", "trial_key"]).round(3)

# %% [markdown]
# Seeds folded, one heatmap per measure and exploration value (rows: horizon, columns:
# candidates). Falls count over all seeds.

# %%
summary = tuning.summarize_sweep(sweep)
measures = {"vx_tracking_error_mps": ("|mean vx − 0.5| (m/s)", "rocket_r"),
            "falls": (f"falls (of {len(SWEEP_SEEDS)} seeds)", "Reds"),
            "plan_ms_mean": ("wall time per replan (ms)", "mako_r")}
explorations = sorted(summary["exploration"].unique())
fig, axes = plt.subplots(len(measures), len(explorations), figsize=(4.2 * len(explorations), 3.4 * len(measures)),
                         squeeze=False)
for r, (col, (what, cmap)) in enumerate(measures.items()):
    for c, expl in enumerate(explorations):
        table = summary[summary["exploration"] == expl].pivot_table(index="horizon_s", columns="n_samples", values=col)
        sns.heatmap(table, annot=True, fmt=".2f" if col != "falls" else ".0f", cmap=cmap, cbar=False, ax=axes[r, c],
                    vmin=summary[col].min(), vmax=summary[col].max())
        axes[r, c].set(title=f"{what}\nexploration {expl}", xlabel="candidates (n_samples)", ylabel="horizon (s)")
fig.suptitle("Predictive-sampling sweep on flat ground at 0.5 m/s", y=1.0)
fig.tight_layout()
plt.show()

# %% [markdown]
# ### Choosing
#
# `tuning.choose` ranks the settings by falls (fewest first), then by tracking error (errors
# within 0.02 m/s of the best count as a tie), then by compute per replan (cheapest first):

# %%
first = tuning.choose(sweep)
chosen = tuning.config_of(BASE, first)
first

# %% [markdown]
# Then the knots, around that winner:

# %%
knot_sweep = tuning.sweep_planner(chosen, KNOT_GRID, seeds=SWEEP_SEEDS, duration_s=SWEEP_S)
knot_summary = tuning.summarize_sweep(knot_sweep)
fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
sns.barplot(data=knot_summary, x="n_knots", y="vx_tracking_error_mps", ax=ax[0], color="tab:blue")
sns.barplot(data=knot_summary, x="n_knots", y="plan_ms_mean", ax=ax[1], color="tab:gray")
ax[0].set(xlabel="spline knots", ylabel="|mean vx − 0.5| (m/s)", title="Tracking error by knots")
ax[1].set(xlabel="spline knots", ylabel="wall time per replan (ms)", title="Compute by knots")
plt.show()
knot_summary.drop(columns="label").round(3)

# %%
chosen = tuning.config_of(chosen, tuning.choose(knot_sweep))
fields = list(GRID) + list(KNOT_GRID)
pd.DataFrame({"field": fields, "chosen by this sweep": [getattr(chosen, f) for f in fields],
              "planner.tuned()": [getattr(planner.tuned(), f) for f in fields],
              "planner.paper()": [getattr(planner.paper(), f) for f in fields]}, dtype=object)

# %% [markdown]
# `planner.tuned()` is the preset the comparison notebooks use. Its candidates, horizon and knots
# were chosen with this sweep in full mode (in fast mode the grid is too small to contain it). The
# sweep's 5 s walks cannot see the falls that came 7–15 s into a 20 s walk, so its exploration
# (0.15) and its planning model's friction cone (pyramidal, about 1.45× cheaper per step than the
# simulation's elliptic cone) were then chosen on 5 seeds × 20 s: exploration 0.05 fell in 5 of 5
# walks, 0.1 in 3 of 5, 0.15 in none, 0.2 in 1 of 5 (`planner.tuned`'s docstring). Larger noise
# gives each replan more authority over the immediate action, which is how it catches a stumble.

# %% [markdown]
# ## The chosen walker
#
# A straight walk at 0.5 m/s. The video replays the logged states at the video rate; the feet
# should lift on the trot schedule (diagonal pairs together, 2 steps per second).

# %%
chosen_spec = experiments.mpc(chosen, label="MPC, chosen")
walk = experiments.run_cached(chosen_spec, experiments.walk_scenario(PUSH_SEED, duration_s=WALK_S))
wf = walk.frame
after = min(2.0, WALK_S / 4)
print(f"chosen: failed {walk.failed}; mean vx after {after:g} s {wf.loc[wf.t >= after, 'vx'].mean():.3f} m/s; "
      f"vy variance {wf.loc[wf.t >= after, 'vy'].var(ddof=0):.4f} m²/s² (paper's MPC 0.056); "
      f"real-time factor {walk.meta['realtime_factor']:.2f}, {walk.meta['controller']['plan_ms_mean']:.1f} ms per replan")
frames = render.render_trajectory(go1.make_model(scene), wf, fps=VIDEO_FPS, width=WIDTH, height=HEIGHT)
media.show_video(frames, fps=VIDEO_FPS)

# %% [markdown]
# ## Under a 150 N push
#
# 150 N along +x for 0.2 s at the trunk's centre of mass, at the seed's push time (the same time
# for both controllers given the seed); the walk goes on 2.5 s after the push. The video shows a
# window around the push, with the red arrow while it acts.

# %%
push_start = fastmode.pick(experiments.push_time(PUSH_SEED), 0.3)
push = runner.push_along("+x", force_n=PUSH_FORCE_N, start_s=push_start, duration_s=0.2)
push_s = fastmode.pick(push.end_s + 2.5, push.end_s + 0.3)
pushed = experiments.run_cached(chosen_spec, experiments.walk_scenario(PUSH_SEED, duration_s=push_s, pushes=(push,)))
pf = pushed.frame
print(f"pushed at {push.start_s:.2f} s: failed {pushed.failed} ({pushed.failure_reason})")
fig, ax = plt.subplots(figsize=(8, 3.5))
ax.axvspan(push.start_s, push.end_s, color="tab:red", alpha=0.2, label=f"push {PUSH_FORCE_N:.0f} N along +x")
ax.plot(pf["t"], pf["vx"], label="vx")
ax.plot(pf["t"], pf["vy"], label="vy")
ax.axhline(0.5, color="k", ls="--", lw=0.8, label="command 0.5 m/s")
ax.set(xlabel="time (s)", ylabel="CoM velocity (m/s)", title="Chosen MPC walker: CoM velocity through a +x push")
ax.legend(fontsize=8)
plt.show()
window = pf[(pf["t"] >= push.start_s - fastmode.pick(1.0, 0.1)) & (pf["t"] <= push.end_s + fastmode.pick(2.0, 0.3))]
frames = render.render_trajectory(go1.make_model(scene), window, fps=VIDEO_FPS, width=WIDTH, height=HEIGHT)
media.show_video(frames, fps=VIDEO_FPS)

# %% [markdown]
# ## A derivative-free refinement: one cross-entropy iteration
#
# The 150 N pushes of notebooks 05 and 06 knock plain predictive sampling over in 3 of 20 trials.
# Sampling more does not fix that (64 candidates fell more often than 32), but spending the same
# extra rollouts *around the best candidates* does: `planner.refined()` is `tuned()` plus one
# cross-entropy iteration per replan, which draws 31 new candidates around the mean of the best 4
# with half the spread and keeps the better winner (`planner.with_refinement(cfg)` adds it to any
# config). It doubles the rollouts per replan; to win part of that back, its planning model leaves
# out the joints' dry friction and starts the constraint solver cold (the simulation keeps both).
# Predictive sampling stays the paper's method and the comparison's default; `planner.refined()`'s
# docstring has its numbers over all 20 pushes and its real-time factor. Here
# both run the same push, one that `tuned()` does not survive (in fast mode: tiny planners, a
# short push).

# %%
if FAST:
    small = dataclasses.replace(BASE, n_samples=8, horizon_s=0.1)
    refine_pair = {"tuned": small, "refined": planner.with_refinement(small)}
    refine_scenario = experiments.push_scenario(REFINE_SEED, REFINE_DIRECTION, force_n=PUSH_FORCE_N, duration_s=0.6,
                                                earliest_s=0.2, spread_s=0.0, after_push_s=0.2)
else:
    refine_pair = {"tuned": planner.tuned(), "refined": planner.refined()}
    refine_scenario = experiments.push_scenario(REFINE_SEED, REFINE_DIRECTION, force_n=PUSH_FORCE_N)
refine_runs = {name: experiments.run_cached(experiments.mpc(cfg, label=f"planner.{name}()"), refine_scenario)
               for name, cfg in refine_pair.items()}
push_spec = refine_scenario.pushes[0]
rows = []
fig, ax = plt.subplots(figsize=(8, 3.5))
ax.axvspan(push_spec.start_s, push_spec.end_s, color="tab:red", alpha=0.2,
           label=f"push {PUSH_FORCE_N:.0f} N along {REFINE_DIRECTION}")
for name, traj in refine_runs.items():
    summary = experiments.push_summary(traj)
    rows.append({"planner": f"planner.{name}()", "failed": traj.failed, "failure_time_s": traj.failure_time_s,
                 "meets_push_bar": summary["meets_push_bar"],
                 "vx_back_to_command_s": summary["vx_back_to_command_s"],
                 "ms_per_replan": traj.meta["controller"]["plan_ms_mean"],
                 "realtime_factor": traj.meta["realtime_factor"]})
    ax.plot(traj.frame["t"], traj.frame["vx"], label=f"planner.{name}(){' (fell)' if traj.failed else ''}")
ax.axhline(0.5, color="k", ls="--", lw=0.8, label="command 0.5 m/s")
ax.set(xlabel="time (s)", ylabel="forward CoM velocity vx (m/s)",
       title=f"Seed {REFINE_SEED}, {PUSH_FORCE_N:.0f} N along {REFINE_DIRECTION}: "
             "plain sampling against one refinement")
ax.legend(fontsize=8)
plt.show()
pd.DataFrame(rows)

# %%
refined_frame = refine_runs["refined"].frame
window = refined_frame[(refined_frame["t"] >= push_spec.start_s - fastmode.pick(1.0, 0.1))
                       & (refined_frame["t"] <= push_spec.end_s + fastmode.pick(2.0, 0.2))]
frames = render.render_trajectory(go1.make_model(scene), window, fps=VIDEO_FPS, width=WIDTH, height=HEIGHT)
media.show_video(frames, fps=VIDEO_FPS)

# %% [markdown]
# ## Try it
#
# 1. Set `GRID = {"n_samples": [32], "horizon_s": [0.3], "replan_period_s": [0.01, 0.02, 0.04]}`
#    (any `PlannerConfig` field can be swept). Predict first: which goes up when replanning less
#    often, the falls or the real-time factor — or both?
# 2. Sweep the cost instead: `BASE = dataclasses.replace(planner.tuned(), cost=costs.walking().with_weight("gait", 0.0))`.
#    Without the trot schedule, does the planner still lift its feet? Watch the video.
# 3. Try `refine_iterations=2` in the refinement cells (two cross-entropy iterations per replan).
#    It triples the rollouts per replan: is what it buys under the push worth the compute?
