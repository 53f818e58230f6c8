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
# # 03 · Evaluating the PPO walker
#
# **What you will learn.** How a trained policy is run through the same closed loop as the MPC
# (`runner.run`: same model, pushes, logs and failure rule), how the shipped policy does on the
# paper's standardized task and under 150 N pushes from four directions, which joints it works
# hardest, what its gait looks like, a small Optuna study (the tuning method the paper used), and
# what was tried before the shipped recipe was chosen.
#
# **How long it takes.** On a 2-core machine, **about 30 minutes** (1,782 s measured, nothing
# cached, trials run one at a time): the bars' trials of every shipped policy (15 policies × 70
# trials) are most of it, the walks, pushes and videos before them a few minutes, the Optuna study
# (6 trials of 200 000 steps) and the rest after them about 5 minutes. Finished trials are cached,
# so a rerun takes about a minute.
# Fast mode (`GO1STUDY_FAST=1`): one seed, short walks and a 2-trial study of 512 steps; well under
# a minute.

# %% tags=["parameters"]
from go1study import experiments, fastmode, reliability, rl, seeds, tuning
from go1study.experiments import policies

#: The policy evaluated (a folder written by rl.train; default: the shipped data/policies/ppo_longfall).
POLICY_DIR = rl.default_policy_dir()
#: The standardized walks: evaluation seeds, length and start-up left out of the statistics.
WALKS = fastmode.pick(experiments.WalkStudyConfig.paper(), experiments.WalkStudyConfig.fast())
#: The pushes: the paper's 150 N for 0.2 s, at a seed-dependent time, along each direction.
PUSH = fastmode.pick(experiments.PushTrialConfig.paper(), experiments.PushTrialConfig.fast())
DIRECTIONS = ("+x", "-x", "+y", "-y")
#: Every shipped policy folder, evaluated on the bars' trials (go1study.reliability) on these seeds.
POLICY_DIRS = policies.shipped_policies()
POLICY_SEEDS = seeds.evaluation_seeds()
POLICY_TRIALS = fastmode.pick(reliability.ReliabilityConfig.paper(), reliability.ReliabilityConfig.fast())
#: Optuna: finished trials the study should hold, training steps per trial, the tuning seeds that
#: score a trial (0-99, disjoint from the evaluation seeds above), the preset it samples around and
#: its search space.
OPTUNA_TRIALS = fastmode.pick(6, 2)
OPTUNA_TIMESTEPS = fastmode.pick(200_000, 512)
OPTUNA_SEEDS = seeds.tuning_seeds(1)
OPTUNA_BASE = fastmode.pick(rl.tuned(), rl.fast())
OPTUNA_SPACE = fastmode.pick(tuning.PPOSearchSpace(),
                             tuning.PPOSearchSpace(n_steps=(64, 128), batch_size=(64, 128), n_epochs=(1, 2)))
#: Videos: frame rate, size in pixels and simulated seconds of the walk.
VIDEO = fastmode.pick(experiments.VideoConfig(width=480, height=360), experiments.VideoConfig.fast())

# %%
import dataclasses  # noqa: F401  (the "Try it" exercises use it)
import json

import matplotlib.pyplot as plt
import mediapy as media
import numpy as np
import pandas as pd
import seaborn as sns

from go1study import ablations, configdoc, metrics

pd.set_option("display.max_colwidth", 100)
sns.set_theme(style="whitegrid")

# %% [markdown]
# ## Evaluation through the runner
#
# A policy is evaluated exactly like the MPC: through `runner.run`, the same closed loop, pushes
# and logging (`rl.PPOController` builds the observation from the runner's simulation with the
# env's own code). A PPO policy is a Gaussian: the controller applies either its mean action or a
# sample of it, with the noise seeded by the trial's seed so that every trial is reproducible. The
# policy folder says which (`evaluation.json`); both are evaluated here. The standardized task:
# walk along +x at 0.5 m/s on flat ground, one walk per seed; statistics skip the start-up. The
# bars are a mean forward velocity within 0.5 ± 0.05 m/s and no failure; the paper's RL has a
# lateral velocity variance of 0.0012 m²/s².

# %%
evaluation_file = POLICY_DIR / rl.POLICY_FILES["evaluation"]
evaluation = json.loads(evaluation_file.read_text()) if evaluation_file.is_file() else {"deterministic": True}
print("action mode of the policy folder:", evaluation)
other = "sampled actions" if evaluation["deterministic"] else "mean action"
specs = [experiments.ppo(POLICY_DIR, label="policy"),
         experiments.ppo(POLICY_DIR, label=f"policy, {other}", deterministic=not evaluation["deterministic"])]
walks = []
walk_scenarios = [experiments.walk_scenario(s, duration_s=WALKS.duration_s, command_vx_mps=WALKS.command_vx_mps)
                  for s in WALKS.seeds]
walk_table = experiments.sweep(specs, walk_scenarios, keep=walks,
                               summarize=lambda traj: experiments.walk_summary(traj, after_s=WALKS.warmup_s))
cols = ["controller", "seed", "failed", "failure_time_s", "mean_vx_mps", "vy_variance", "distance_m",
        "yaw_drift_deg", "mean_trunk_height_m", "cot_paper", "realtime_factor"]
walk_table[[c for c in cols if c in walk_table]].round(4)

# %%
paper_vy = experiments.PAPER["vy_variance"]["RL"]
command = WALKS.command_vx_mps
bars = walk_table.groupby("controller", sort=False).agg(
    falls=("failed", "sum"), mean_vx_mps=("mean_vx_mps", "mean"), min_vx_mps=("mean_vx_mps", "min"),
    max_vx_mps=("mean_vx_mps", "max"), vy_variance=("vy_variance", "mean"))
bars["vx within 0.5 ± 0.05 in every seed"] = (bars["min_vx_mps"] >= command - 0.05) & (bars["max_vx_mps"] <= command + 0.05)
bars["paper's RL vy variance"] = paper_vy
bars.round(4)

# %% [markdown]
# ### Pushes
#
# The paper's push: 150 N for 0.2 s at the trunk's centre of mass along +x, −x, +y and −y, at a
# seed-dependent time (the same for both controllers given the seed), then 3 s more of walking
# (`experiments.PushTrialConfig`, the trials of notebook 08). The bar: no failure, and the forward
# velocity back within 0.1 m/s of the 0.5 m/s command within 2 s after the push ends
# (`vx_back_to_command_s`, `meets_push_bar`). The definitions of the other numbers, verbatim from
# the metrics module:

# %%
print(experiments.push_definitions())

# %%
push_scenarios = [PUSH.scenario(s, d) for d in DIRECTIONS for s in WALKS.seeds]
pushed = []
push_table = experiments.sweep(specs, push_scenarios, summarize=experiments.push_summary, keep=pushed)
push_cols = ["controller", "direction", "seed", "push_start_s", "failed_after_push", "vx_back_to_command_s",
             "meets_push_bar", "velocity_overshoot_mps", "settling_time_s", "position_deviation_m"]
push_table[push_cols].round(3)

# %%
push_table.groupby(["controller", "direction"], sort=False).agg(
    trials=("seed", "count"), failures=("failed_after_push", "sum"),
    meets_push_bar=("meets_push_bar", "sum"),
    mean_vx_back_to_command_s=("vx_back_to_command_s", lambda s: s[np.isfinite(s)].mean()))

# %% [markdown]
# ### Every trained policy against the bars
#
# A trained policy is one draw of its recipe: retrained with another seed, or on another CPU, the
# same recipe gives another policy. So the study evaluates *every* policy folder it ships
# (`data/policies/ppo_<recipe>` or `ppo_<recipe>_s<training seed>`) on the trials of the MPC's
# reliability study (notebook 06): ten 60 s walks on flat ground and the 150 N pushes along the
# four directions, on the evaluation seeds. The bars: no walk falls and each walk's mean vx is
# within 0.5 ± 0.05 m/s; at most 1 of the 40 pushes falls and vx is back within 0.1 m/s of the
# command within 2 s in at least 38; the heading drifts less than 3° over a walk on average. In
# full mode the table is `data/results/rl_policies.csv` (also written by
# `python -m go1study.experiments.policies`; `--merge --policies DIR,...` adds new folders without
# rerunning the others). The study's recipe is `longfall` (`rl.longfall()`, `rl.STUDY_RECIPE`);
# beside it stand the recipes it grew from, each with its own training seeds: `tuned` (`rl.tuned()`,
# the base and the study's first recipe), `heading` (`rl.heading()`: `tuned` with a heading penalty
# 20 times stronger, against the drift every `tuned` policy shows), `wide` (`rl.wide()`: `tuned`
# with each rollout collected from 32 envs × 128 steps and the policy update on both cores;
# `benchmarks/bench_train.py`) and `randomized` (`rl.randomized()`: trained on drawn physics and
# ground, the subject of notebook 11). `long` is `heading` trained for 7.5 million instead of 3.75
# million steps, with its checkpoint chosen on tuning seeds (below), and the study's recipe before
# `longfall`, which is `long` with a fall costing 300 instead of 2. Every policy also walks 20 s on
# the slippery floor and on uneven ground; the bars read the flat walks and the pushes only.

# %%
policy_table = policies.evaluate(POLICY_DIRS, seeds=POLICY_SEEDS, cfg=POLICY_TRIALS)
print("wrote", experiments.write_results("rl_policies", policy_table, config=POLICY_TRIALS,
                                         extra={"policies": [d.name for d in POLICY_DIRS]}))
policies.bars(policy_table)

# %% [markdown]
# ### Joint usage
#
# The paper finds its RL policy knee-dominant. RMS actuator torque per joint kind over the
# evaluation walks (all four legs pooled, start-up skipped), and the knee's share of the sum
# (1/3 would be balanced):

# %%
usage = pd.DataFrame([{"controller": traj.meta["label"], "seed": traj.meta["seed"],
                       **metrics.joint_usage(traj.frame, after_s=WALKS.warmup_s)} for traj in walks])
torque = usage.melt(id_vars=["controller", "seed"],
                    value_vars=["rms_torque_abduction_nm", "rms_torque_hip_nm", "rms_torque_knee_nm"],
                    var_name="joint kind", value_name="rms_torque_nm")
torque["joint kind"] = torque["joint kind"].str.removeprefix("rms_torque_").str.removesuffix("_nm")
fig, ax = plt.subplots(figsize=(7, 3.5))
sns.barplot(data=torque, x="joint kind", y="rms_torque_nm", hue="controller", ax=ax)
ax.set(xlabel="joint kind", ylabel="RMS torque (N·m)", title="PPO policy: RMS torque per joint kind, standardized walk")
plt.show()
usage.groupby("controller", sort=False)[["rms_torque_abduction_nm", "rms_torque_hip_nm", "rms_torque_knee_nm",
                                         "knee_torque_share", "knee_motion_share"]].mean().round(3)

# %% [markdown]
# ### The gait
#
# How the feet meet the ground over the same walks (`metrics.gait_pattern`): the fraction of time
# each foot is down (a trot: about 0.5 each), how often each diagonal pair agrees (a trot: near 1),
# and how often a foot follows the 2 Hz schedule of the reward's gait term.

# %%
cadence = rl.load_config(POLICY_DIR).env.reward.gait_cadence_hz
gait_rows = [{"controller": traj.meta["label"],
              **metrics.gait_pattern(traj.frame, after_s=WALKS.warmup_s, cadence_hz=cadence)} for traj in walks]
pd.DataFrame(gait_rows).groupby("controller", sort=False).mean().round(2)

# %% [markdown]
# ## Videos
#
# The policy walking (the first evaluation seed), then taking the +x push (from half a second
# before the push; the red arrow marks the push while it acts). Look for a gait: diagonal feet
# lifting together on the 2 Hz clock, no knee dragging.

# %%
media.show_video(experiments.video(walks[0], fps=VIDEO.fps, width=VIDEO.width, height=VIDEO.height,
                                   duration_s=VIDEO.duration_s), fps=VIDEO.fps)

# %%
videos = experiments.push_videos([t for t in pushed if t.meta["label"] == "policy"], seed=WALKS.seeds[0],
                                 direction="+x", fps=VIDEO.fps, size=VIDEO.size,
                                 duration_s=min(VIDEO.duration_s, 0.5 + PUSH.duration_push_s + 2.0))
media.show_videos(videos, fps=VIDEO.fps)

# %% [markdown]
# ## Tuning with Optuna
#
# The paper tuned PPO with Optuna through rl-zoo3. `tuning.tune_ppo` samples learning rate,
# rollout length, batch size, epochs, clip range, γ, GAE λ, entropy bonus and initial log std
# around `rl.tuned()` (the search space, `tuning.PPOSearchSpace`, below), trains each trial for a
# fixed number of steps and scores it by a short walk through the runner:
# `score = survived fraction × max(0, 1 − |mean vx − 0.5| / 0.5)` (1: perfect tracking without a
# fall). The study lives in an SQLite file under the cache, so it resumes after an interruption
# and several processes can share it:
# `python -m go1study.tuning ppo --trials 20 --timesteps 300000` in two shells works on one study.
# Here the study is filled up to `OPTUNA_TRIALS` finished trials (a rerun adds none).

# %%
configdoc.config_table(OPTUNA_SPACE)

# %%
import optuna  # noqa: E402  (the optional [tune] extra; `make venv` installs it)

optuna.logging.set_verbosity(optuna.logging.WARNING)
storage = tuning.default_storage("ppo_study")
study = tuning.tune_ppo(OPTUNA_TRIALS, OPTUNA_TIMESTEPS, storage=storage, study_name="ppo_study",
                        base=OPTUNA_BASE, space=OPTUNA_SPACE, eval_seeds=list(OPTUNA_SEEDS),
                        eval_duration_s=fastmode.pick(5.0, 1.0), max_total_trials=OPTUNA_TRIALS)
print(f"study in {storage}: {len(study.trials)} trials; best score {study.best_value:.3f} (trial "
      f"{study.best_trial.number})")
trials = tuning.trials_frame(study)
trials

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 3.5))
sns.scatterplot(data=trials, x="learning_rate", y="score", hue="n_steps", ax=axes[0])
axes[0].set(xscale="log", xlabel="learning rate", ylabel="score (0–1)", title="Optuna trials: score by learning rate")
sns.scatterplot(data=trials, x="number", y="score", ax=axes[1])
axes[1].set(xlabel="trial", ylabel="score (0–1)", title=f"Optuna trials of {OPTUNA_TIMESTEPS:,} steps each")
fig.tight_layout()
plt.show()

# %% [markdown]
# The best trial's config, ready to train for longer (`tuning.config_from_params`):

# %%
best_cfg = tuning.config_from_params(OPTUNA_BASE, study.best_params, timesteps=rl.tuned().total_timesteps)
pd.DataFrame({"field": list(study.best_params), "best trial": [getattr(best_cfg, k) for k in study.best_params],
              "rl.tuned()": [getattr(rl.tuned(), k) for k in study.best_params]}, dtype=object)

# %% [markdown]
# ## What was tried
#
# The reward terms, training pushes, training lengths, seeds and action modes measured before
# `rl.tuned()` was chosen, one row per trained variant (`data/ablations/ppo_recipe.csv`, written by
# `python -m go1study.ablations write`; its `.meta.json` says what each column means and how the
# rows were measured). `changed_fields` is relative to `rl.tuned()`; `chosen` marks the shipped
# recipe. Falls and the push bar are counts of the trials run (`walks_n`, `push_n`).

# %%
recipe = ablations.read("ppo_recipe")
recipe[["variant", "changed_fields", "total_timesteps", "seed", "action", "walks_n", "walk_falls", "push_n",
        "push_falls", "push_met_bar", "walk_vx_min_mps", "walk_vx_max_mps", "diag_pairs_fl_rr", "diag_pairs_fr_rl",
        "heldout_push_n", "heldout_push_falls", "chosen"]]

# %% [markdown]
# ### Choosing a checkpoint on tuning seeds
#
# Robustness to the 150 N pushes swings from one checkpoint of a run to the next, so the final
# weights are a draw too. `rl.chosen()` tries a rule fixed before training
# (`go1study.checkpoints`): save the policy after 2.5, 2.75, 3, 3.25 and 3.5 million steps beside
# the final one, run each candidate on five 60 s walks and 80 pushes of *tuning* seeds 0–19, and
# keep the one whose walks stand at 0.5 ± 0.05 m/s and drift under 3° in heading, with the fewest
# pushes missing the push bar (falls counted twice). `python -m go1study.checkpoints transfer` then runs every candidate on
# the evaluation seeds too (`data/ablations/ppo_checkpoints.csv`): the table shows whether the
# pick on tuning seeds carries over, the plot each candidate's penalty per push on both sets, and
# the test how well the tuning seeds rank the candidates. `rl.long()`, the study's recipe before
# `rl.longfall()`, is the same rule on a run twice as long: 7.5 million steps, candidates every 0.5
# million from 4 million on (`long` s0–s2, the shipped `ppo_long`, `_s1`, `_s2`; `longfall` s1 is
# the same with a fall costing 300). `heading` s0 is a 7.5-million-step run of
# `rl.heading()` with a snapshot every 0.5 million (`python -m go1study.rl train --preset heading
# --timesteps 7500000 --checkpoint-every 500000`, not shipped, trained on an earlier machine of this
# kind): the same measure against training length from the start.

# %%
from go1study import checkpoints  # noqa: E402

transfer = checkpoints.penalty_rates(pd.read_csv(checkpoints.TRANSFER_TABLE))
transfer[["recipe", "policy_seed", "candidate", "timesteps", "rank", "chosen", "final", "tuning_walk_falls",
          "tuning_push_falls", "tuning_push_missed", "evaluation_walk_falls", "evaluation_walk_vx_min_mps",
          "evaluation_walk_vx_max_mps", "evaluation_push_falls", "evaluation_push_missed"]]

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 4))
sns.scatterplot(data=transfer, x="tuning_penalty_per_push", y="evaluation_penalty_per_push", hue="recipe",
                style="chosen", s=70, ax=axes[0])
axes[0].plot([0, 1], [0, 1], color="grey", lw=0.8, ls="--")
axes[0].set(xlabel="tuning seeds: penalty per push", ylabel="evaluation seeds: penalty per push",
            title="each candidate on both sets of seeds")
for (recipe, pseed), g in transfer.sort_values("timesteps").groupby(["recipe", "policy_seed"]):
    axes[1].plot(g["timesteps"] / 1e6, g["evaluation_push_falls"] / g["evaluation_pushes_n"], marker="o",
                 label=f"{recipe} s{pseed}")
axes[1].axhline(1 / 40, color="grey", ls=":", label="bar: 1 of 40")
axes[1].set(xlabel="training steps (millions)", ylabel="share of evaluation pushes that fell",
            title="push falls against training length")
axes[1].legend(fontsize=8)
fig.tight_layout()
pd.DataFrame([checkpoints.transfer_agreement(transfer, measure=m) for m in checkpoints.AGREEMENT_MEASURES])

# %% [markdown]
# What the table shows, read from it: the ranking on the tuning seeds carries over (the rank
# correlation above is close to 1), but at 3.75 million steps no candidate is robust enough for
# the rule to find one, so `rl.chosen()`'s picks fail the push bar on the evaluation seeds for all
# three training seeds (and seed 2's pick fell in walks). Trained twice as long, the picks of
# `rl.long()` lost 1, 5 and 3 of the 40 evaluation pushes for training seeds 0, 1 and 2: only
# seed 0 is within the push bar (at most 1), though every pick walks at 0.5 ± 0.05 m/s and drifts
# under 2°. Pooled over the three seeds that is 9 of 120 pushes against the `tuned` recipe's 11 of
# 120 (the table of every policy above): twice the training bought the heading, not the pushes.
# Earlier 7.5-million-step runs with seeds 0 and 1 on another machine of this kind (not
# bit-identical to these) had lost 0 and 1 of 40 (this table at commit 9a943b6): the spread
# between draws of one recipe is as wide as the spread between recipes. Longer training also cost the policies their footing off flat
# ground: on the 20 s slippery and uneven walks of the table above, `long` s1 and s2 fell in all 10
# slippery walks and the three seeds in 10, 7 and 7 of 10 uneven ones, where `tuned` fell in none
# on the slippery floor.

# %% [markdown]
# Variants at `tuned()`'s length were screened with training seed 0 on the rule's own trials (5
# walks and 80 pushes of tuning seeds per candidate) before any further seed was trained:
# `heading()` with a step size that falls linearly to zero (`rl.annealed()`), with training pushes
# of 150–250 N (`rl.pushed()`), `wide()`'s 32 × 128 rollouts with the heading penalty
# (`rl.wideheading()`), `tuned()` with a milder heading penalty (`rl.softheading()`, seeds 0 and
# 1), `heading()` with a fall costing 300 instead of 2 (`rl.fallpenalty()`) and `heading()` with
# hidden layers of 256 units instead of 128 (`rl.net256()`) or trained on noisy observations
# (`rl.obsnoise()`). The rows of the
# ablation table below are their picks; `chosen()` with the
# same seed lost 2–6 of the 80 at the same candidates (the candidate table above, recipe `chosen`,
# which also holds the screened runs' candidates on the evaluation seeds).
#
# The last three rows are `rl.longfall()`: `long()`'s 7.5 million steps with `fallpenalty()`'s
# fall cost, trained with seeds 0, 1 and 2. Its picks lost 0, 0 and 1 of the 80 tuning pushes
# (`long()`'s 0, 3 and 6). In the table of every policy above, its rows (`ppo_longfall`, `_s1`,
# `_s2`) are the first recipe whose three seeds all meet the walk and push bars on the evaluation
# seeds (0, 0 and 1 of 40 pushes fell).
#
# The rule's first version gated on the walk bars' falls and speed only, and picked 7.0 million
# steps for seed 1, which drifts 3.5° over a 60 s evaluation walk, over the 3° heading bar. The
# rule now gates on the heading bar too (`checkpoints.rank`, on the tuning walks' mean absolute
# drift). That change was made after seed 1's drift was seen, so the cells below check it on
# every run of the candidate table rather than on seed 1 alone: how well the tuning walks' drift
# ranks the candidates as the evaluation walks' does, and which runs' picks the gate changes.

# %%
_cols = ["recipe", "policy_seed", "candidate", "tuning_heading_drift_deg", "evaluation_heading_drift_deg",
         "evaluation_push_falls", "evaluation_push_missed"]
gated = checkpoints.picks(transfer)[_cols].merge(
    checkpoints.picks(transfer, drift_limit_deg=float("inf"))[_cols], on=["recipe", "policy_seed"],
    suffixes=("", "_without_gate"))
gated[gated["candidate"] != gated["candidate_without_gate"]]

# %% [markdown]
# Read from the two tables above: over the 94 candidates, the tuning walks' drift ranks them as
# the evaluation walks' does (ρ 0.96, interval 0.92–0.97), as closely as the push penalty (ρ 0.97).
# The gate changes the pick of 2 of the 16 runs. For `longfall` seed 1 it trades a 3.5° drift
# for 2.7° at no cost in pushes (0 of 40 fell either way). For `softheading` seed 1, a screened
# recipe, it trades 4.0° for 1.7° at a large cost (16 of 40 pushes fell instead of 4): the gate
# ranks a candidate that walks straight above one that survives more pushes, and that run had no
# candidate that did both. Neither pick of that run meets every bar.

# %%
screened = ablations.read("ppo_recipe")
screened = screened[screened["push_n"].eq(80)]
screened[["variant", "walk_vx_min_mps", "walk_vx_max_mps", "push_falls", "push_n", "push_met_bar", "notes"]]

# %% [markdown]
# ## Try it
#
# 1. Evaluate a policy trained in notebook 02: set `POLICY_DIR` to its folder (printed there).
#    Predict first: does a shorter training run fail more pushes, or walk more slowly?
# 2. Push harder: `PUSH = dataclasses.replace(PUSH, force_n=250.0)`. Which direction fails first,
#    and does the sampled-action mode survive more pushes than the mean action?
# 3. Give the Optuna study more steps per trial (`OPTUNA_TIMESTEPS = 500_000`). Do the best
#    hyperparameters move towards `rl.tuned()`, or was the short budget deciding the winner?

# %% [markdown] tags=["solution"]
# ### Solutions
#
# 1. The cell below evaluates the smallest policy notebook 02 trains (`rl.fast()`, 2 048 steps;
#    it trains in seconds if it is not there yet) on the first walk: it falls or barely moves. A
#    longer run sits in between; shorter training fails pushes long before it slows the walk.
# 2. At 250 N the side pushes (±y) fail first: the stance is narrow across the trunk. Compare
#    the two action modes row by row: sampled actions add noise to every step, which can help or
#    hurt a recovery, so count the failures rather than trusting one seed.
# 3. With 500 000 steps a trial (about 10 minutes each on 2 cores) the score measures walking more
#    than early learning speed, so the winners move towards larger rollouts and smaller learning
#    rates, nearer `rl.tuned()`: the 200 000-step budget favours fast learners.

# %% tags=["solution"]
from go1study import paths
from go1study.io import config_hash

fast_policy, _ = tuning.ensure_trained(rl.fast(), paths.cache_dir() / "policies" / f"ppo_fast_{config_hash(rl.fast())}")
short = experiments.sweep([experiments.ppo(fast_policy, label="rl.fast(), 2 048 steps"), specs[0]], walk_scenarios[:1],
                          summarize=lambda traj: experiments.walk_summary(traj, after_s=WALKS.warmup_s))
short[["controller", "seed", "failed", "failure_time_s", "mean_vx_mps", "distance_m"]].round(3)

# %% tags=["solution"]
HARD_PUSH = dataclasses.replace(PUSH, force_n=250.0)
hard = experiments.sweep(specs, [HARD_PUSH.scenario(WALKS.seeds[0], d) for d in DIRECTIONS],
                         summarize=experiments.push_summary)
hard.pivot_table(index="direction", columns="controller", values="failed_after_push", aggfunc="sum").loc[list(DIRECTIONS)]
