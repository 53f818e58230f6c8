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
# # 09 · The largest push each controller survives
#
# **What you will learn.** How large a push of 0.2 s along ±x and ±y each controller survives, as
# a survival curve: the probability of surviving against the force, from a grid of forces over the
# evaluation seeds, with the forces at 50 % and 90 % survival and their intervals. What counts as
# survival (no part of the robot other than the four feet touches the ground, and it walks again),
# why a robot that skids away on its feet is counted apart, and how our limits compare with the
# paper's: RL +x 520, −x 950, +y 210, −y 250 N; MPC +x 260, −x 330, +y 290, −y 340 N. Then the
# paper-like search by bisection, and a check of the assumption it rests on: that failure is
# monotone in the force.
#
# **How long it takes.** Measured on a 2-core machine with `GO1STUDY_EXECUTOR=processes` (two
# trials at a time) from an empty trial cache: **about 70 minutes** (4,200 s). The curves, 10
# seeds × 7 forces × 4 directions per controller (280 trials of about 8 s each for the MPC and
# for each of the three RL policies), took 50 minutes, nearly all of it the MPC's 280 at about
# 0.2× real time per worker; the bisections, 3 seeds × 4 directions per controller, each about 9
# trials, 13 minutes; the "Try it" solutions 5. Each seed's trials of one controller walk the same
# seconds before the push; `go1study.branching` simulates that walk once per worker and branches
# every push from a copy of it, with the same trajectories as trials run alone.
# Every trial is cached, so an interrupted run resumes where it stopped. Fast mode
# (`GO1STUDY_FAST=1`): one seed, two directions, 5 forces, short trials, a smaller planner.

# %% tags=["parameters"]
from go1study import experiments, fastmode

#: The searches: seeds, directions, the push's duration and timing (as in notebook 08, with
#: push.after_push_s of walking watched for a failure), the bisection's bracket (lo_n, hi_n, N), the
#: width at which it stops (tol_n, N) and the most probes per search.
CONFIG = fastmode.pick(experiments.MaxPushConfig.paper(), experiments.MaxPushConfig.fast())
#: The survival curves: evaluation seeds, directions, a grid of n_forces forces per controller and
#: direction (from low to high times the paper's limit), the push's timing and the survival rule.
CURVE = experiments.PushCurveConfig.study()
#: Bootstrap resamples of the curves' intervals (whole seeds are resampled).
CURVE_RESAMPLES = fastmode.pick(1999, 199)
#: The planner: go1study.planner.study(), or go1study.planner.fast() in fast mode.
MPC_PLANNER = experiments.study_planner()
#: Video of the smallest push that fails, per controller: frame rate, size in pixels, seconds shown.
VIDEO = fastmode.pick(experiments.VideoConfig(duration_s=1.8), experiments.VideoConfig.fast())

# %%
import dataclasses  # noqa: F401  (the "Try it" exercises use it)

import matplotlib.pyplot as plt
import mediapy as media
import numpy as np
import seaborn as sns

from go1study import survival

sns.set_theme(style="whitegrid")
CONTROLLERS = experiments.study_controllers(MPC_PLANNER)
PAPER_MAX = experiments.PAPER["max_push_n"]
DIRECTIONS = CONFIG.directions

# %% [markdown]
# ## Survival against force
#
# Bisection assumes that a robot which survives a force survives every smaller one. It need not:
# where in its stride the push lands matters. So each controller is also pushed with a grid of
# forces along each direction, over the evaluation seeds (`CURVE`, an
# `experiments.PushCurveConfig`: seeds 100-109, 7 forces from 0.3× to 2× the paper's limit).
# Each trial is one of three outcomes:
#
# * **survived**: no non-foot contact after the push, and vx back within 0.2 m/s of the command
#   within 2.5 s after it;
# * **fell**: a non-foot geom touched the ground (the paper's failure);
# * **skidded**: on its feet, but not walking again in time (pushed away, sliding): not a survival,
#   counted on its own.
#
# A logistic model of survival in force, fitted by Firth's penalized maximum likelihood (finite
# even when the forces separate survivals from failures completely: `separated`), gives the force
# at 50 % and at 90 % survival; the intervals resample whole seeds (a cluster bootstrap). A force
# outside the grid is reported as such, not extrapolated.

# %%
curve = experiments.max_push_curve(experiments.by_policy(CONTROLLERS), CURVE)
print("wrote", experiments.write_results("max_push_curve", curve, config=CURVE, controllers=CONTROLLERS))
curve.groupby(["controller", "direction"])[["survived", "fell", "skidded"]].sum()

# %%
curves = survival.survival_curves(curve, n_resamples=CURVE_RESAMPLES)
curves["paper_n"] = [PAPER_MAX.get(c, {}).get(d, np.nan) for c, d in zip(curves["controller"], curves["direction"])]
for q in ("f50", "f90"):
    curves[q] = [survival.fmt_force(r[f"{q}_n"], r[f"{q}_low"], r[f"{q}_high"],
                                    tried=(r["min_force_n"], r["max_force_n"])) for _, r in curves.iterrows()]
curves[["controller", "direction", "n_seeds", "n_forces", "n_survived", "n_fell", "n_skidded", "f50", "f90",
        "separated", "paper_n"]]

# %%
labels = experiments.labels(CONTROLLERS)
fig = survival.plot_survival_curves(curve, curves, paper=PAPER_MAX, palette=experiments.palette(labels))
plt.show()

# %% [markdown]
# The paper's own procedure, read from the same trials: raise the force through the grid until the
# robot falls (a skid does not stop it, as in the paper), per seed; `non_monotone` marks a seed that
# survives a larger force after its first failure.

# %%
paper_way = survival.paper_procedure(curve)
paper_way.groupby(["controller", "direction"]).agg(
    median_n=("max_before_fall_n", "median"), seeds=("seed", "count"), non_monotone=("non_monotone", "sum"))

# %% [markdown]
# ## The paper-like search, by bisection
#
# The paper raised the force until the robot failed. A bisection gets there in fewer trials:
#
# `experiments.max_push_force` runs the push trial of notebook 08 at `lo_n` and `hi_n`, then halves
# the bracket until it is narrower than `tol_n`: a probe **survives** when no failure happens from
# the push's start to the end of the trial, `push.after_push_s` after the push. It reports the largest
# force survived and the smallest that failed; the true limit lies between them. A search on a seed
# whose walk fails before any push has no answer (NaN).

# %%
results, probes = experiments.max_push_sweep(CONTROLLERS, DIRECTIONS, CONFIG.seeds, **CONFIG.search_kwargs())
results["paper_max_force_n"] = [PAPER_MAX.get(c, {}).get(d, np.nan)
                                for c, d in zip(results["controller"], results["direction"])]
print("wrote", experiments.write_results("max_push", results, config=CONFIG, controllers=CONTROLLERS))
print("wrote", experiments.write_results("max_push_probes", probes, config=CONFIG, controllers=CONTROLLERS))
results

# %% [markdown]
# ## Our limits against the paper's
#
# Mean ± standard deviation over seeds of the largest force survived:

# %%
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
ax.axhline(CONFIG.hi_n, color="gray", linestyle=":", label=f"top of the search ({CONFIG.hi_n:g} N)")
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
# For each controller (for RL, the policy of training seed 0), the first seed's smallest failing probe along the first direction that has
# one: from 0.3 s before the push to 1.5 s after it. The trial comes from the cache.

# %%
videos = {}
for spec in experiments.one_per_label(CONTROLLERS):
    rows = results[(results["controller"] == spec.label) & (results["seed"] == CONFIG.seeds[0])
                   & (results["policy_seed"].isna() if spec.policy_seed is None else results["policy_seed"] == spec.policy_seed)
                   & results["min_failed_force_n"].notna()]
    if rows.empty:
        continue
    row = rows.iloc[0]
    sc = CONFIG.push.scenario(CONFIG.seeds[0], row["direction"], force_n=row["min_failed_force_n"])
    traj = experiments.run_cached(spec, sc)
    label = f"{spec.label}: {row['min_failed_force_n']:.0f} N along {row['direction']}"
    videos[label] = experiments.video(traj, fps=VIDEO.fps, width=VIDEO.width, height=VIDEO.height,
                                      start_s=sc.pushes[0].start_s - 0.3, duration_s=VIDEO.duration_s)
if videos:
    media.show_videos(videos, fps=VIDEO.fps)

# %% [markdown]
# ## Try it
#
# 1. Halve the push's duration,
#    `CONFIG = dataclasses.replace(CONFIG, push=dataclasses.replace(CONFIG.push, duration_push_s=0.1))`.
#    Predict first: does the limit in newtons double (the same impulse), or is it the peak force that
#    matters?
# 2. Watch longer after each push, `after_push_s=5.0` in the same way. Which limits drop, and what
#    does that say about falls that happen well after the push ends?
# 3. Narrow the bracket, `CONFIG = dataclasses.replace(CONFIG, tol_n=2.0, seeds=(100,))`. How much of
#    the spread across seeds is the search's tolerance and how much is the gait phase at which the
#    push lands?
# 4. Loosen the survival rule, `CURVE = dataclasses.replace(CURVE, rule=survival.SurvivalRule(band_mps=0.3))`.
#    Which 50 % forces move, and do skids turn into survivals?

# %% [markdown] tags=["solution"]
# ### Solutions
#
# Along +x on the first seed (a full answer searches every direction and seed).
#
# 1. Half the duration at the same force is half the impulse: if only the impulse mattered the
#    limit in newtons would double. Compare the 0.1 s rows with the rows above: a limit that rises
#    by less than double says the peak force matters too (the legs resist a short hard push less
#    well than a long gentle one).
# 2. A longer watch can only lower a limit: it adds falls that happen well after the push. A
#    limit that drops means the robot staggered on and lost its balance later, a failure to
#    recover rather than to absorb the push.
# 3. A 2 N bracket on one seed pins that seed's limit down; the spread across seeds in the table
#    above is far wider than the search's tolerance, so it comes from the gait phase at which the
#    push lands.
# 4. A wider band counts a skid that settles within 0.3 m/s as survived: the same trials, judged
#    again, so the 50 % forces can only move up, and most for the controller that skids more
#    (`n_skidded` in the second table; the band is `survival.SurvivalRule`'s).

# %% tags=["solution"]
import pandas as pd

SOLUTION_SEEDS = CONFIG.seeds[:1]
variants = {"as above": CONFIG,
            "0.1 s push": dataclasses.replace(CONFIG, push=dataclasses.replace(CONFIG.push, duration_push_s=0.1)),
            "5 s after": dataclasses.replace(CONFIG, push=dataclasses.replace(CONFIG.push, after_push_s=5.0)),
            "2 N bracket": dataclasses.replace(CONFIG, tol_n=fastmode.pick(2.0, CONFIG.tol_n))}
found = []
for label, cfg in variants.items():
    res, _ = experiments.max_push_sweep(CONTROLLERS, ["+x"], SOLUTION_SEEDS, **cfg.search_kwargs())
    found.append(res.assign(variant=label))
found = pd.concat(found, ignore_index=True)
found[[c for c in found.columns if c in ("variant", "controller", "direction", "seed") or c.endswith("_n")]]

# %% tags=["solution"]
loose = dataclasses.replace(CURVE, rule=dataclasses.replace(CURVE.rule, band_mps=0.3))
loose_curve = experiments.max_push_curve(experiments.by_policy(CONTROLLERS), loose)
loose_curves = survival.survival_curves(loose_curve, n_resamples=CURVE_RESAMPLES)
both = curves[["controller", "direction", "n_skidded", "f50_n"]].merge(
    loose_curves[["controller", "direction", "n_skidded", "f50_n"]], on=["controller", "direction"],
    suffixes=("", " (band 0.3 m/s)"))
both.round(1)
