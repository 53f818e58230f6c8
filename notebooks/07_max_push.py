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
# # 07 · The largest push each controller survives
#
# **What you will learn.** How to find the maximum allowable push of 0.2 s along ±x and ±y by
# bisection on the force, what counts as failure (the paper's: any part of the robot other than the
# four feet touches the ground, whether or not it gets up again), how to check bisection's
# assumption that failure is monotone in the force, and how our limits compare with the paper's:
# RL +x 520, −x 950, +y 210, −y 250 N; MPC +x 260, −x 330, +y 290, −y 340 N.
#
# **How long it takes.** On this 2-core machine: 3 seeds (the paper ran one) × 4 directions per
# controller, each search about 9 trials of about 8 s (from 0 N and 1200 N down to a 10 N bracket).
# PPO (about 30× real time) needs under a minute; MPC (about 0.7× real time) about 8 minutes.
# **About 22 minutes** (measured, from an empty cache) in all; every probe is cached, so an
# interrupted run resumes where it stopped. Fast mode (`GO1STUDY_FAST=1`): 1 seed, 1.5 s trials, a
# 300 N bracket, a smaller planner.

# %% tags=["parameters"]
from go1study import experiments, fastmode

FAST = fastmode.is_fast()
SEEDS = fastmode.pick([0, 1, 2], [0])
DIRECTIONS = ("+x", "-x", "+y", "-y")
PUSH_DURATION_S = 0.2
#: The bisection's bracket (N) and the width at which it stops (N).
LO_N = 0.0
HI_N = fastmode.pick(1200.0, 600.0)
TOL_N = fastmode.pick(10.0, 300.0)
#: Push timing as in notebook 05 (s), and the walking watched after the push for a failure (s).
EARLIEST_S = fastmode.pick(4.0, 0.5)
SPREAD_S = fastmode.pick(2.0, 0.2)
AFTER_PUSH_S = fastmode.pick(2.5, 0.8)
#: The planner: go1study.planner.tuned(); in fast mode with experiments.FAST_PLANNER_OVERRIDES.
MPC_PLANNER = experiments.study_planner()
#: Video of the smallest push that fails, per controller: frame rate and size in pixels.
VIDEO_FPS = fastmode.pick(20, 5)
VIDEO_SIZE = fastmode.pick((320, 240), (96, 72))

# %%
import matplotlib.pyplot as plt
import mediapy as media
import numpy as np
import seaborn as sns

sns.set_theme(style="whitegrid")
CONTROLLERS = [experiments.ppo(), experiments.mpc(MPC_PLANNER)]
PAPER_MAX = experiments.PAPER["max_push_n"]

# %% [markdown]
# ## The search
#
# `experiments.max_push_force` runs the push trial of notebook 05 at `LO_N` and `HI_N`, then halves
# the bracket until it is narrower than `TOL_N`: a probe **survives** when no failure happens from
# the push's start to the end of the trial, `AFTER_PUSH_S` after the push. It reports the largest
# force survived and the smallest that failed; the true limit lies between them. A search on a seed
# whose walk fails before any push has no answer (NaN).

# %%
results, probes = experiments.max_push_sweep(
    CONTROLLERS, DIRECTIONS, SEEDS, lo_n=LO_N, hi_n=HI_N, tol_n=TOL_N, duration_push_s=PUSH_DURATION_S,
    earliest_s=EARLIEST_S, spread_s=SPREAD_S, after_push_s=AFTER_PUSH_S)
results["paper_max_force_n"] = [PAPER_MAX.get(c, {}).get(d, np.nan)
                                for c, d in zip(results["controller"], results["direction"])]
config = {"seeds": SEEDS, "directions": DIRECTIONS, "lo_n": LO_N, "hi_n": HI_N, "tol_n": TOL_N,
          "push_duration_s": PUSH_DURATION_S, "earliest_s": EARLIEST_S, "spread_s": SPREAD_S,
          "after_push_s": AFTER_PUSH_S, "controllers": CONTROLLERS}
print("wrote", experiments.write_results("max_push", results, config=config))
print("wrote", experiments.write_results("max_push_probes", probes, config=config))
results

# %% [markdown]
# ## Our limits against the paper's
#
# Mean ± standard deviation over seeds of the largest force survived:

# %%
labels = [c.label for c in CONTROLLERS]
summary = experiments.summary_table(results, ["max_force_n", "min_failed_force_n"], by=["direction", "controller"],
                                    order={"direction": DIRECTIONS, "controller": labels})
summary["paper (N)"] = [PAPER_MAX.get(c, {}).get(d, np.nan) for d, c in summary.index]
summary

# %%
means = results.groupby(["direction", "controller"])["max_force_n"].agg(["mean", "std"])
colours = experiments.palette(labels)
x = np.arange(len(DIRECTIONS))
width = 0.8 / len(labels)
fig, ax = plt.subplots(figsize=(9, 4.5))
for k, ctrl in enumerate(labels):
    offset = (k - (len(labels) - 1) / 2) * width
    m = [means["mean"].get((d, ctrl), np.nan) for d in DIRECTIONS]
    s = [means["std"].get((d, ctrl), np.nan) for d in DIRECTIONS]
    ax.bar(x + offset, m, width * 0.9, yerr=np.nan_to_num(s), capsize=3, color=colours[ctrl], label=f"ours {ctrl}")
    paper = [PAPER_MAX.get(ctrl, {}).get(d, np.nan) for d in DIRECTIONS]
    ax.scatter(x + offset, paper, marker="_", s=900, linewidths=2.5, color="k", zorder=3,
               label="paper" if k == 0 else None)
ax.axhline(HI_N, color="gray", linestyle=":", label=f"top of the search ({HI_N:g} N)")
ax.set_xticks(x, [d.replace("-", "−") for d in DIRECTIONS])
ax.set(xlabel="push direction (world frame)", ylabel="largest push survived (N, 0.2 s)",
       title="Maximum allowable push per direction (bars: ours, mean ± std; black: paper)")
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
fig.tight_layout()
plt.show()

# %% [markdown]
# ## Is failure monotone in the force?
#
# Bisection is only right if every force above a failure also fails. Each probe, by outcome (a
# survived probe drawn above a failed one in the same search would break the assumption):

# %%
fig, axes = plt.subplots(1, len(labels), figsize=(5 * len(labels), 4), sharey=True, squeeze=False)
for ax, ctrl in zip(axes[0], labels):
    part = probes[probes["controller"] == ctrl].assign(outcome=lambda p: np.where(p["survived"], "survived", "failed"))
    sns.stripplot(data=part, x="direction", y="force_n", hue="outcome", order=list(DIRECTIONS),
                  palette={"survived": "tab:green", "failed": "tab:red"}, dodge=True, size=6, ax=ax)
    ax.set(xlabel="push direction", ylabel="probe force (N)", title=f"{ctrl}: bisection probes")
fig.tight_layout()
plt.show()
violations = experiments.monotonicity_violations(probes)
print("non-monotone searches:", "none" if violations.empty else "")
violations

# %% [markdown]
# ## Video: the smallest failing push
#
# For each controller, the first seed's smallest failing probe along the first direction that has
# one: from 0.3 s before the push to 1.5 s after it. The trial comes from the cache.

# %%
width_px, height_px = VIDEO_SIZE
videos = {}
for spec in CONTROLLERS:
    rows = results[(results["controller"] == spec.label) & (results["seed"] == SEEDS[0])
                   & results["min_failed_force_n"].notna()]
    if rows.empty:
        continue
    row = rows.iloc[0]
    sc = experiments.push_scenario(SEEDS[0], row["direction"], force_n=row["min_failed_force_n"],
                                   duration_push_s=PUSH_DURATION_S, duration_s=0.0, earliest_s=EARLIEST_S,
                                   spread_s=SPREAD_S, after_push_s=AFTER_PUSH_S)
    traj = experiments.run_cached(spec, sc)
    label = f"{spec.label}: {row['min_failed_force_n']:.0f} N along {row['direction']}"
    videos[label] = experiments.video(traj, fps=VIDEO_FPS, width=width_px, height=height_px,
                                      start_s=sc.pushes[0].start_s - 0.3, duration_s=fastmode.pick(1.8, 0.4))
if videos:
    media.show_videos(videos, fps=VIDEO_FPS)

# %% [markdown]
# ## Try it
#
# 1. Halve the push's duration, `PUSH_DURATION_S = 0.1`. Predict first: does the limit in newtons
#    double (the same impulse), or is it the peak force that matters?
# 2. Watch longer after each push, `AFTER_PUSH_S = 5.0`. Which limits drop, and what does that say
#    about falls that happen well after the push ends?
# 3. Narrow the bracket, `TOL_N = 2.0`, on one seed. How much of the spread across seeds is the
#    search's tolerance and how much is the gait phase at which the push lands?
