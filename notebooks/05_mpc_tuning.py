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
# # 05 · Tuning the planner
#
# **What you will learn.** How the tuned planner was chosen: a sweep over candidates × horizon ×
# exploration (then knots) that shows tracking error, falls and compute per replan; the rule that
# picks a winner; the chosen walker on its own and under a 150 N push; a derivative-free
# refinement (one cross-entropy iteration per replan) that catches pushes plain sampling does not;
# and what else was tried. Notebook 04 explains the planner itself.
#
# **How long it takes.** 14 minutes on a 2-core machine without a GPU (840 s measured, nothing
# cached): the sweep is 27 settings × 2 seeds × 5 simulated seconds, and the planner runs at
# roughly a third of real time, so the sweep's 270 simulated seconds are most of it. Every trial
# is cached by the hash of its config, so a rerun takes seconds and an interrupted sweep resumes where it stopped. In fast
# mode (`GO1STUDY_FAST=1`) the same cells run a 2 × 2 sweep of 1 s walks with tiny planners:
# well under a minute.

# %% tags=["parameters"]
from go1study import experiments, fastmode
from go1study import planner

#: The planner the sweeps change (every field not swept comes from it).
BASE = planner.tuned()
#: The main sweep: PlannerConfig fields and their values.
GRID = fastmode.pick(
    {"n_samples": [16, 32, 64], "horizon_s": [0.2, 0.3, 0.4], "exploration": [0.05, 0.1, 0.2]},
    {"n_samples": [4, 8], "horizon_s": [0.05, 0.1], "exploration": [0.1]},
)
#: The second sweep, around the winner of the first: spline knots.
KNOT_GRID = fastmode.pick({"n_knots": [2, 3, 4, 6]}, {"n_knots": [2, 3]})
#: Seeds and simulated length (s) of each sweep walk.
SWEEP_SEEDS = fastmode.pick([0, 1], [0])
SWEEP_S = fastmode.pick(5.0, 1.0)
#: Simulated length (s) of the chosen walker's walk.
WALK_S = fastmode.pick(8.0, 0.5)
#: The push trial (150 N for 0.2 s at the seed's push time) and the seed of the chosen walker's push.
PUSH = fastmode.pick(experiments.PushTrialConfig.paper(), experiments.PushTrialConfig.fast())
PUSH_SEED = 0
#: Refinement: a push that plain predictive sampling does not survive, and the two planners run on it.
REFINE_SEED, REFINE_DIRECTION = 3, "-x"
REFINE_PAIR = fastmode.pick({"tuned": planner.tuned(), "refined": planner.refined()},
                            {"tuned": planner.fast(), "refined": planner.with_refinement(planner.fast())})
#: Videos: frame rate, size in pixels and simulated seconds shown.
VIDEO = fastmode.pick(experiments.VideoConfig(fps=30, width=480, height=360, duration_s=8.0),
                      experiments.VideoConfig.fast())

# %%
import dataclasses  # noqa: F401  (the "Try it" exercises use it)

import matplotlib.pyplot as plt
import mediapy as media
import pandas as pd
import seaborn as sns

from go1study import ablations, costs, tuning  # noqa: F401  (costs: the "Try it" exercises)

pd.set_option("display.max_colwidth", 100)
sns.set_theme(style="whitegrid")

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
# ## Choosing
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
# (0.15) and its planning model's friction cone (pyramidal, cheaper per step than the
# simulation's elliptic cone) were then chosen on 5 seeds × 20 s ("What was tried" below).
# Larger noise gives each replan more authority over the immediate action, which is how it
# catches a stumble.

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
media.show_video(experiments.video(walk, fps=VIDEO.fps, width=VIDEO.width, height=VIDEO.height,
                                   duration_s=min(VIDEO.duration_s, WALK_S)), fps=VIDEO.fps)

# %% [markdown]
# ## Under a 150 N push
#
# 150 N along +x for 0.2 s at the trunk's centre of mass, at the seed's push time (the same time
# for both controllers given the seed), then 3 s more of walking: the push trial of notebook 08.
# The video shows a window around the push, with the red arrow while it acts.

# %%
pushed = experiments.run_cached(chosen_spec, PUSH.scenario(PUSH_SEED, "+x"))
push = experiments.trial_push(pushed)
pf = pushed.frame
print(f"pushed at {push.start_s:.2f} s: failed {pushed.failed} ({pushed.failure_reason})")
fig, ax = plt.subplots(figsize=(8, 3.5))
ax.axvspan(push.start_s, push.end_s, color="tab:red", alpha=0.2, label=f"push {PUSH.force_n:.0f} N along +x")
ax.plot(pf["t"], pf["vx"], label="vx")
ax.plot(pf["t"], pf["vy"], label="vy")
ax.axhline(0.5, color="k", ls="--", lw=0.8, label="command 0.5 m/s")
ax.set(xlabel="time (s)", ylabel="CoM velocity (m/s)", title="Chosen MPC walker: CoM velocity through a +x push")
ax.legend(fontsize=8)
plt.show()
window_s = min(VIDEO.duration_s, 0.5 + PUSH.duration_push_s + 2.0)
media.show_videos(experiments.push_videos([pushed], seed=PUSH_SEED, direction="+x", fps=VIDEO.fps, size=VIDEO.size,
                                          duration_s=window_s), fps=VIDEO.fps)

# %% [markdown]
# ## A derivative-free refinement: one cross-entropy iteration
#
# The 150 N pushes of notebook 08 knock plain predictive sampling over in some trials. Sampling
# more does not fix that (64 candidates fell more often than 32), but spending the same extra
# rollouts *around the best candidates* does: `planner.refined()` is `tuned()` plus one
# cross-entropy iteration per replan, which draws 31 new candidates around the mean of the best 4
# with half the spread and keeps the better winner (`planner.with_refinement(cfg)` adds it to any
# config). It doubles the rollouts per replan; to win part of that back, its planning model leaves
# out the joints' dry friction and starts the constraint solver cold (the simulation keeps both).
# Predictive sampling stays the paper's method and the comparison's default. Here both run the
# same push, one that `tuned()` does not survive (in fast mode: `planner.fast()` and its
# refinement, a short trial).

# %%
refine_scenario = PUSH.scenario(REFINE_SEED, REFINE_DIRECTION)
refine_runs = {name: experiments.run_cached(experiments.mpc(cfg, label=f"planner.{name}()"), refine_scenario)
               for name, cfg in REFINE_PAIR.items()}
push_spec = refine_scenario.pushes[0]
rows = []
fig, ax = plt.subplots(figsize=(8, 3.5))
ax.axvspan(push_spec.start_s, push_spec.end_s, color="tab:red", alpha=0.2,
           label=f"push {PUSH.force_n:.0f} N along {REFINE_DIRECTION}")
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
       title=f"Seed {REFINE_SEED}, {PUSH.force_n:.0f} N along {REFINE_DIRECTION}: "
             "plain sampling against one refinement")
ax.legend(fontsize=8)
plt.show()
pd.DataFrame(rows)

# %%
media.show_videos(experiments.push_videos([refine_runs["refined"]], seed=REFINE_SEED, direction=REFINE_DIRECTION,
                                          fps=VIDEO.fps, size=VIDEO.size, duration_s=window_s), fps=VIDEO.fps)

# %% [markdown]
# ## What was tried
#
# The planner variants measured around `planner.tuned()` and `planner.refined()`, one row per
# variant (`data/ablations/planner.csv`, written by `python -m go1study.ablations write`; its
# `.meta.json` says what each column means and how the rows were measured). `changed_fields` is
# relative to the preset in `base`; `chosen` marks what each preset uses. Falls and the push bar
# are counts of the trials run (`walks_n`, `push_n`); the real-time factors and replan times were
# measured on a 2-core machine.

# %%
ablations.read("planner")[["variant", "changed_fields", "base", "walks_n", "walk_falls", "push_n", "push_falls",
                           "push_met_bar", "vx_min_mps", "vx_max_mps", "realtime_factor_min",
                           "realtime_factor_max", "chosen", "notes"]]

# %% [markdown]
# ## Try it
#
# 1. Set `GRID = {"n_samples": [32], "horizon_s": [0.3], "replan_period_s": [0.01, 0.02, 0.04]}`
#    (any `PlannerConfig` field can be swept). Predict first: which goes up when replanning less
#    often, the falls or the real-time factor — or both?
# 2. Sweep the cost instead: `BASE = dataclasses.replace(planner.tuned(), cost=costs.walking().with_weight("gait", 0.0))`.
#    Without the trot schedule, does the planner still lift its feet? Watch the video.
# 3. Try two cross-entropy iterations, `REFINE_PAIR["refined"] = dataclasses.replace(planner.refined(),
#    refine_iterations=2)`. It triples the rollouts per replan: is what it buys under the push worth
#    the compute?

# %% [markdown] tags=["solution"]
# ### Solutions
#
# Run around the chosen walker (`chosen`), on the sweep's seeds and length.
#
# 1. Replanning less often makes every replan count for more simulated time: the real-time
#    factor goes up almost in proportion to the period; whether the falls go up too depends on
#    how far the robot drifts from a plan it holds for 0.04 s. Read both columns of the table.
# 2. Without the gait term the planner has no reason to lift its feet in a trot: the diagonal
#    pairs agree less and the feet stay down longer (`duty_*` up), shuffling rather than trotting.
# 3. Two cross-entropy iterations add another round of candidates per replan; compare the
#    failure and the wall time per replan in the last table: if the push is survived with one
#    iteration already, the second only costs compute.

# %% tags=["solution"]
from go1study import metrics

replan = tuning.sweep_planner(chosen, {"replan_period_s": [0.01, 0.02, 0.04]}, seeds=SWEEP_SEEDS, duration_s=SWEEP_S)
replan[[c for c in ["replan_period_s", "seed", "failed", "mean_vx_mps", "plan_ms_mean", "realtime_factor"]
        if c in replan]].round(3)

# %% tags=["solution"]
no_gait = dataclasses.replace(chosen, cost=chosen.cost.with_weight("gait", 0.0))
gaits = []
for label, cfg in {"chosen": chosen, "gait weight 0": no_gait}.items():
    traj = experiments.run_cached(experiments.mpc(cfg, label=label), experiments.walk_scenario(SWEEP_SEEDS[0], duration_s=SWEEP_S))
    gaits.append({"planner": label, "failed": traj.failed,
                  **metrics.gait_pattern(traj.frame, after_s=min(0.5, SWEEP_S / 2), cadence_hz=2.0)})
pd.DataFrame(gaits).round(2)

# %% tags=["solution"]
twice = dataclasses.replace(REFINE_PAIR["refined"], refine_iterations=2)
runs = {**refine_runs, "refined, 2 iterations": experiments.run_cached(experiments.mpc(twice, label="two iterations"),
                                                                         refine_scenario)}
pd.DataFrame([{"planner": name, "failed": t.failed, "failure_time_s": t.failure_time_s,
               "plan_ms_mean": t.meta["controller"]["plan_ms_mean"], "realtime_factor": t.meta["realtime_factor"]}
              for name, t in runs.items()]).round(3)
