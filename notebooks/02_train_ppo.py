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
# # 02 · Training the PPO walker
#
# **What you will learn.** How the RL side of the study is trained: PPO from stable-baselines3 on
# the env of notebook 01, with two named presets — `rl.paper()`, the hyperparameters the paper
# states, and `rl.tuned()`, what trains a walking, push-robust policy here in minutes — and the
# reward terms that decide the gait. You will see the training loop run, the learning curve of the
# shipped policy, how that policy does on the paper's standardized task and under 150 N pushes,
# which joints it works hardest, and a small Optuna study, the tuning method the paper used.
#
# **How long it takes.** Full mode retrains both presets from scratch: `rl.tuned()` (3.75 million
# steps, its envs stepped on both cores) took 15 minutes alone on this 2-core machine and
# reproduced the shipped weights exactly; `rl.paper()` (1 million steps, one env, so many small
# updates) about 17 minutes; the Optuna study (6 trials of 200 000 steps) about
# 12 minutes; evaluation and videos a few minutes more: **about 1 hour**. Finished trainings and
# trials are cached, so a rerun takes about a minute. Fast mode (`GO1STUDY_FAST=1`) trains for a
# couple of thousand steps and runs a 2-trial study: well under a minute.

# %% tags=["parameters"]
from go1study import fastmode

FAST = fastmode.is_fast()
#: Evaluation of each policy: runner seeds and walk length (simulated s), start-up skipped (s).
EVAL_SEEDS = fastmode.pick([0, 1, 2, 3, 4], [0])
EVAL_S = fastmode.pick(20.0, 4.0)
WARMUP_S = fastmode.pick(2.0, 1.0)
#: The pushes: force (N) and the earliest push start (s); the start is seed-dependent after that.
PUSH_FORCE_N = 150.0
PUSH_EARLIEST_S = fastmode.pick(4.0, 1.5)
#: Optuna: finished trials the study should hold, and training steps per trial.
OPTUNA_TRIALS = fastmode.pick(6, 2)
OPTUNA_TIMESTEPS = fastmode.pick(200_000, 512)
#: Videos: simulated seconds of the walk, frame rate, size in pixels (width, height).
VIDEO_S = fastmode.pick(6.0, 0.4)
VIDEO_FPS = fastmode.pick(20, 5)
VIDEO_SIZE = fastmode.pick((480, 360), (96, 72))

# %%
import dataclasses
import json

import matplotlib.pyplot as plt
import mediapy as media
import numpy as np
import pandas as pd
import seaborn as sns

from go1study import configdoc, experiments, metrics, paths, rl, tuning
from go1study.io import config_hash

pd.set_option("display.max_colwidth", 100)
sns.set_theme(style="whitegrid")
WIDTH, HEIGHT = VIDEO_SIZE
SHIPPED = paths.POLICY_DIR / "ppo_tuned"
#: Policies trained here: outputs/ in full mode (never data/, which holds the shipped one), the cache in fast mode.
TRAIN_ROOT = fastmode.pick(paths.output_dir() / "policies", paths.cache_dir() / "policies")

# %% [markdown]
# ## Hyperparameters
#
# One frozen dataclass, `rl.PPOConfig`, holds everything that defines a training run. The paper
# states four PPO settings (learning rate, rollout length, clip range, timesteps) and MlpPolicy;
# `rl.paper()` keeps stable-baselines3's defaults for the rest. `rl.tuned()` is ours, and the last
# column is what the shipped policy in `data/policies/ppo_tuned` was trained with (read from its
# `config.json`).

# %%
PAPER_STATES = {"learning_rate", "n_steps", "clip_range", "total_timesteps"}
shipped_cfg = rl.load_config(SHIPPED)
docs = configdoc.field_docs(rl.PPOConfig)
fields = [f.name for f in dataclasses.fields(rl.PPOConfig) if f.name != "env"]
pd.DataFrame({
    "field": fields,
    "stated by the paper": ["yes" if f in PAPER_STATES else "no (SB3 default)" for f in fields],
    "rl.paper()": [getattr(rl.paper(), f) for f in fields],
    "rl.tuned()": [getattr(rl.tuned(), f) for f in fields],
    "shipped policy": [getattr(shipped_cfg, f) for f in fields],
    "doc": [docs[f] for f in fields],
}, dtype=object)

# %% [markdown]
# Both presets train on `go1study/Go1Walk-v0`. `rl.paper()` uses the env's defaults; `rl.tuned()`
# adds random pushes during training, the main lever for push robustness (the paper does not say
# how its policy was made robust). The env settings that differ:

# %%
env_rows = []
for name in ("paper", "tuned", "shipped"):
    cfg = {"paper": rl.paper(), "tuned": rl.tuned(), "shipped": shipped_cfg}[name].env
    env_rows.append({"preset": name, "control_dt_s": cfg.control_dt_s, "action_scale_rad": cfg.action_scale_rad,
                     "episode_s": cfg.episode_s, "pushes": cfg.push.enabled, "push_max_force_n": cfg.push.max_force_n,
                     "push_duration_s": cfg.push.duration_s, "push_interval_s": cfg.push.interval_s,
                     "physics_step_s": cfg.model.timestep_s, "kp": cfg.model.kp})
pd.DataFrame(env_rows).set_index("preset").T

# %% [markdown]
# ## The reward
#
# The reward of each control step is a weighted sum of the terms below, clipped at zero (staying
# alive is always worth something), plus an `alive` bonus on top of the clip, so that surviving a
# push still pays while every other term is clipped away. A failure ends the episode with the
# `termination` penalty. A weight of 0 disables a term. Positive terms reward tracking the command
# (a wide velocity kernel that gets the robot moving and a narrow one, `tracking_fine`, that pays
# for the last few cm/s) and the trot schedule, twice: each foot's height against the schedule
# (`gait`) and each foot's load from its touch sensor (`contact_schedule`: loaded in the stance
# half, unloaded in the swing half). The feet follow the same 2 Hz clock the planner's gait cost
# uses, and the policy sees the clock in its observation. Negative terms penalize vertical bouncing, tilting,
# crouching, heading drift, torque, jerky actions and straying from the home pose. The values of
# the shipped policy, of `rl.tuned()` and what each term measures:

# %%
reward = configdoc.config_table(shipped_cfg.env.reward).rename(columns={"value": "shipped policy"})
reward.insert(2, "rl.tuned()", [getattr(rl.tuned().env.reward, f) for f in reward["field"]])
reward

# %% [markdown]
# ## Training
#
# `rl.train(cfg, out_dir)` builds the vectorized env, trains with a progress bar and writes a
# self-describing folder: `model.zip` (the SB3 model), `vecnormalize.pkl` (observation
# statistics, needed to run the policy), `config.json`, `meta.json` (seed, timesteps, wall time,
# versions, git commit) and `learning_curve.csv` (one row per rollout). The same from a shell:
# `python -m go1study.rl train --preset tuned --out DIR`.
#
# In fast mode the cell trains `rl.tuned()` shrunk to 2 envs and 2 048 steps (seconds), and
# `rl.paper()` for 256 steps: enough to prove the loop, not to walk. In full mode it trains both
# presets in full (about 15 and 17 minutes). `rl.tuned()` steps its 16 envs in two shares at once,
# one in this process and one in a worker process (`vec_env="workers"`, `go1study.vecenv`); that
# trains exactly what one process stepping all 16 would, 1.42 times faster here
# (`python benchmarks/bench_train.py --timesteps 200000 --vec-env dummy,workers`). A folder that already holds a policy trained with the
# same config is reused (`tuning.ensure_trained`).

# %%
tuned_cfg = fastmode.pick(rl.tuned(), dataclasses.replace(rl.tuned(), total_timesteps=2048, n_envs=2, n_steps=256,
                                                          batch_size=256))
paper_cfg = fastmode.pick(rl.paper(), dataclasses.replace(rl.paper(), total_timesteps=256))
trained = {}
for name, cfg in (("tuned", tuned_cfg), ("paper", paper_cfg)):
    out, now = tuning.ensure_trained(cfg, TRAIN_ROOT / f"ppo_{name}_{config_hash(cfg)}")
    meta = json.loads((out / "meta.json").read_text())
    trained[name] = out
    print(f"rl.{name}(): {'trained' if now else 'loaded from'} {out}: {meta['total_timesteps']:,} steps in "
          f"{meta['wall_time_s']:.0f} s ({meta['steps_per_s']:,.0f} steps/s)")

# %% [markdown]
# The shipped policy's own record (`meta.json`):

# %%
shipped_meta = json.loads((SHIPPED / "meta.json").read_text())
pd.Series(shipped_meta).to_frame("shipped policy")

# %% [markdown]
# ## Learning curves
#
# Mean episode return (reward summed over an episode, over the last 100 episodes) against
# training steps and wall time. Episodes last at most 20 s (1 000 steps): a rising return means
# longer episodes (fewer falls) and better tracking.

# %%
curves = [pd.read_csv(SHIPPED / "learning_curve.csv").assign(run="shipped (rl.tuned())")]
curves += [pd.read_csv(path / "learning_curve.csv").assign(run=f"trained here: rl.{name}()")
           for name, path in trained.items()]
curves = pd.concat(curves, ignore_index=True)
curves["wall_min"] = curves["wall_s"] / 60
fig, axes = plt.subplots(1, 2, figsize=(12, 4))
sns.lineplot(data=curves, x="timesteps", y="ep_reward_mean", hue="run", ax=axes[0])
sns.lineplot(data=curves, x="wall_min", y="ep_reward_mean", hue="run", ax=axes[1], legend=False)
axes[0].set(xlabel="environment steps", ylabel="mean episode return", title="PPO learning curves by steps")
axes[1].set(xlabel="wall time (min)", ylabel="mean episode return", title="PPO learning curves by wall time")
fig.tight_layout()
plt.show()

# %% [markdown]
# ## Evaluation through the runner
#
# A policy is evaluated exactly like the MPC: through `runner.run`, the same closed loop, pushes
# and logging (`rl.PPOController` builds the observation from the runner's simulation with the
# env's own code). A PPO policy is a Gaussian: the controller applies either its mean action or a
# sample of it, with the noise seeded by the trial's seed so that every trial is reproducible. The
# shipped policy's folder says which (`evaluation.json`); both are evaluated here. The
# standardized task: walk along +x at 0.5 m/s on flat ground, one walk per seed; statistics skip
# the start-up. The bars are a mean forward velocity within 0.5 ± 0.05 m/s and no failure;
# the paper's RL has a lateral velocity variance of 0.0012 m²/s².

# %%
evaluation = json.loads((SHIPPED / "evaluation.json").read_text())
print("evaluation.json of the shipped policy:", evaluation)
# The other action mode, for comparison.
other = "sampled actions" if evaluation["deterministic"] else "mean action"
specs = [experiments.ppo(SHIPPED, label="shipped"),
         experiments.ppo(SHIPPED, label=f"shipped, {other}", deterministic=not evaluation["deterministic"])]
specs += [experiments.ppo(path, label=f"rl.{name}() here") for name, path in trained.items()]
walks = []
walk_table = experiments.sweep(specs, [experiments.walk_scenario(s, duration_s=EVAL_S) for s in EVAL_SEEDS],
                               summarize=lambda traj: experiments.walk_summary(traj, after_s=WARMUP_S), keep=walks)
cols = ["controller", "seed", "failed", "failure_time_s", "mean_vx_mps", "vy_variance", "distance_m",
        "yaw_drift_deg", "mean_trunk_height_m", "cot_paper", "realtime_factor"]
walk_table[[c for c in cols if c in walk_table]].round(4)

# %%
paper_vy = experiments.PAPER["vy_variance"]["RL"]
command = experiments.PAPER["command_vx_mps"]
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
# seed-dependent time (the same for both controllers given the seed), then 2.5 s more of walking.
# The bar: no failure, and the forward velocity back within 0.1 m/s of the 0.5 m/s command within
# 2 s after the push ends (`vx_back_to_command_s`, `meets_push_bar`). The definitions of the other
# numbers, verbatim from the metrics module:

# %%
print(experiments.push_definitions())

# %%
push_scenarios = [experiments.push_scenario(s, d, force_n=PUSH_FORCE_N, earliest_s=PUSH_EARLIEST_S, duration_s=0.0)
                  for d in ("+x", "-x", "+y", "-y") for s in EVAL_SEEDS]
pushed = []
push_table = experiments.sweep(specs[:2], push_scenarios, summarize=experiments.push_summary, keep=pushed)
push_cols = ["controller", "direction", "seed", "push_start_s", "failed_after_push", "vx_back_to_command_s",
             "meets_push_bar", "velocity_overshoot_mps", "settling_time_s", "position_deviation_m"]
push_table[push_cols].round(3)

# %%
push_bars = push_table.groupby(["controller", "direction"], sort=False).agg(
    trials=("seed", "count"), failures=("failed_after_push", "sum"),
    meets_push_bar=("meets_push_bar", "sum"),
    mean_vx_back_to_command_s=("vx_back_to_command_s", lambda s: s[np.isfinite(s)].mean()))
push_bars

# %% [markdown]
# ### Joint usage
#
# The paper finds its RL policy knee-dominant. RMS actuator torque per joint kind over the
# evaluation walks (all four legs pooled, start-up skipped), and the knee's share of the sum
# (1/3 would be balanced):

# %%
usage = pd.DataFrame([{"controller": traj.meta["label"], "seed": traj.meta["seed"],
                       **experiments.joint_usage(traj.frame, after_s=WARMUP_S)} for traj in walks])
torque = usage.melt(id_vars=["controller", "seed"],
                    value_vars=["rms_torque_abduction_nm", "rms_torque_hip_nm", "rms_torque_knee_nm"],
                    var_name="joint kind", value_name="rms_torque_nm")
torque["joint kind"] = torque["joint kind"].str.removeprefix("rms_torque_").str.removesuffix("_nm")
fig, ax = plt.subplots(figsize=(7, 3.5))
sns.barplot(data=torque, x="joint kind", y="rms_torque_nm", hue="controller", ax=ax)
ax.set(xlabel="joint kind", ylabel="RMS torque (N·m)", title="PPO policies: RMS torque per joint kind, standardized walk")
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
gait_rows = [{"controller": traj.meta["label"], **metrics.gait_pattern(traj.frame, after_s=WARMUP_S, cadence_hz=2.0)}
             for traj in walks]
pd.DataFrame(gait_rows).groupby("controller", sort=False).mean().round(2)

# %% [markdown]
# ## Videos
#
# The shipped policy walking (the first evaluation seed), then taking the +x push (a window from
# 1 s before the push to 2 s after it; the red arrow marks the push while it acts). Look for a
# gait: diagonal feet lifting together on the 2 Hz clock, no knee dragging.

# %%
walk_traj = walks[0]
media.show_video(experiments.video(walk_traj, fps=VIDEO_FPS, width=WIDTH, height=HEIGHT, duration_s=VIDEO_S),
                 fps=VIDEO_FPS)

# %%
push_traj = next(t for t in pushed if t.meta["label"] == "shipped"
                 and experiments.push_direction(experiments.trial_push(t).force_n) == "+x")
push = experiments.trial_push(push_traj)
print(f"+x push at {push.start_s:.2f} s: failed {push_traj.failed} ({push_traj.failure_reason})")
before = fastmode.pick(1.0, 0.1)
media.show_video(experiments.video(push_traj, fps=VIDEO_FPS, width=WIDTH, height=HEIGHT, start_s=push.start_s - before,
                                   duration_s=before + push.duration_s + fastmode.pick(2.0, 0.2)), fps=VIDEO_FPS)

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
# Here the study is filled up to `OPTUNA_TRIALS` finished trials (a rerun adds none). In fast mode:
# 2 trials of 512 steps on 2 envs.

# %%
study_base = fastmode.pick(rl.tuned(), dataclasses.replace(rl.tuned(), n_envs=2, n_steps=128, batch_size=128))
study_space = fastmode.pick(tuning.PPOSearchSpace(),
                            tuning.PPOSearchSpace(n_steps=(64, 128), batch_size=(64, 128), n_epochs=(1, 2)))
configdoc.config_table(study_space)

# %%
import optuna  # noqa: E402  (the optional [tune] extra; `make venv` installs it)

optuna.logging.set_verbosity(optuna.logging.WARNING)
storage = tuning.default_storage("ppo_notebook02")
study = tuning.tune_ppo(OPTUNA_TRIALS, OPTUNA_TIMESTEPS, storage=storage, study_name="ppo_notebook02",
                        base=study_base, space=study_space, eval_seeds=EVAL_SEEDS[:1],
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
best_cfg = tuning.config_from_params(study_base, study.best_params, timesteps=rl.tuned().total_timesteps)
pd.DataFrame({"field": list(study.best_params), "best trial": [getattr(best_cfg, k) for k in study.best_params],
              "rl.tuned()": [getattr(rl.tuned(), k) for k in study.best_params]}, dtype=object)

# %% [markdown]
# ## Try it
#
# 1. Train `dataclasses.replace(rl.tuned(), env=dataclasses.replace(rl.tuned().env, push=go1env.PushConfig()))`
#    (no pushes during training; `from go1study import env as go1env`). Predict: does the
#    standardized walk change much, and which push directions start to fail?
# 2. Set the `gait` reward weight to 0 (`RewardConfig(gait=0.0)`) and retrain. Without the trot
#    schedule, what gait does PPO find — and what does the knee's share of torque do?
# 3. Give the Optuna study more steps per trial (`OPTUNA_TIMESTEPS = 500_000`). Do the best
#    hyperparameters move towards `rl.tuned()`, or was the short budget deciding the winner?
